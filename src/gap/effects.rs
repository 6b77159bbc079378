//! The effect library: unmodelled effects as one trait, each with named parameters
//! (units, bounds, priors from sim2real.md §2), an `apply` that corrects the loads or
//! the model by a given magnitude, and a linear signature in the G2 channel.
//!
//! Signatures `J = ∂R/∂θ` (root residual per unit of the effect present in the data;
//! world axes, moment about the root joint centre `p`; `W_p = (F_p, M_p)` is plate
//! p's load with the moment about the lab origin, `move(F, M) = (F, M − p × F)`):
//!
//! | effect | parameter (the data's error) | signature |
//! |---|---|---|
//! | time offset | plates lag the markers by Δt | `+ move(Ẇ_p)` |
//! | COP offset | measured COP = true + (c_x, c_y) | `−(0, e_i × F_p)` |
//! | plate gain | measured = (1 + g) true | `− move(W_p)` (on the measured load: first order) |
//! | plate rotation | measured = (1 + [δ]×) true about the plate centre `c₀` | `− move(e_i × F_p, c₀ × (e_i × F_p) + e_i × M_{p,c₀})` |
//! | lab tilt | true gravity = g + δ × g | `(m e_i × g, (x_COM − p) × m e_i × g)` |
//! | mass scale | model mass exceeds the true one by Δm | `(R + Σ move(W_p)) / M` (the model's own gravito-inertial wrench per kg) |
//! | segment mass, COM | the segment is Δm heavier, its COM Δc further (segment axes) | mass: `−(a_c − g, (x_c − p) × (a_c − g))`; COM: `−∂R/∂c` by central differences through the dynamics |
//! | unmeasured contact | a force f on the body (at its COM), constant per phase | `(e_i, (x_c − p) × e_i)` in the phase |
//! | filter mismatch | the motion is band-limited at f_k below the loads' band; amplitude a | `move(L_fk W − W)` (grid over f_k) |
//!
//! Every signature is exact for effects linear in the loads or in the inertial
//! parameters (the motion is fixed); time offset, gain and rotation are first order
//! and are refitted through the pipeline ([`super::diagnose`]).

use nalgebra::{Rotation3, Vector3};

use super::GapContext;
use super::channels::TrialChannels;
use super::twin::plate_centre;
use crate::model::Model;
use crate::pipeline::contacts::PlateSeries;
use crate::pipeline::trial::{SolvedTrial, redo_dynamics};

/// Candidate kinematic cut-offs of the filter-mismatch effect (Hz).
pub const FILTER_MISMATCH_GRID_HZ: [f64; 3] = [1.5, 2.0, 3.0];

/// One parameter of an effect.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Param {
    /// Name (`dt`, `cx`, …).
    pub name: String,
    /// Display unit (`ms`, `mm`, `%`, `kg`, `deg`, `N`).
    pub unit: &'static str,
    /// SI value of one display unit.
    pub to_si: f64,
    /// Bounds (display units).
    pub bounds: (f64, f64),
    /// Prior standard deviation (display units): the literature's typical range.
    pub prior_sd: f64,
    /// Literature range (sim2real.md §2).
    pub literature: &'static str,
}

/// What a signature sees of one trial.
pub struct SigInput<'a> {
    /// The session context.
    pub context: &'a GapContext,
    /// Trial name and file (for messages).
    pub name: &'a str,
    /// See [`SigInput::name`].
    pub file: &'a str,
    /// The solved trial.
    pub solved: &'a SolvedTrial,
    /// Its channels.
    pub channels: &'a TrialChannels,
    /// The session's phase names (signatures keyed by phase use these).
    pub phases: &'a [String],
}

impl SigInput<'_> {
    /// Plate `p`'s load moved to the root, per frame.
    fn plate_at_root(&self, p: usize) -> Vec<[f64; 6]> {
        let pl = &self.solved.plates[p];
        (0..pl.len())
            .map(|k| {
                let (f, m) = (
                    pl.force[k],
                    pl.moment_origin[k] - self.channels.root[k].cross(&pl.force[k]),
                );
                [f.x, f.y, f.z, m.x, m.y, m.z]
            })
            .collect()
    }

    /// Plate `p`'s load rate moved to the root (central differences; N/s, N·m/s).
    fn plate_rate_at_root(&self, p: usize) -> Vec<[f64; 6]> {
        let pl = &self.solved.plates[p];
        let n = pl.len();
        let fs = self.channels.rate_hz;
        (0..n)
            .map(|k| {
                let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
                let h = (b - a).max(1) as f64 / fs;
                let df = (pl.force[b] - pl.force[a]) / h;
                let dm = (pl.moment_origin[b] - pl.moment_origin[a]) / h
                    - self.channels.root[k].cross(&df);
                [df.x, df.y, df.z, dm.x, dm.y, dm.z]
            })
            .collect()
    }

    fn assigned(&self) -> Vec<usize> {
        self.solved
            .assignments
            .iter()
            .filter(|a| a.body.is_some())
            .map(|a| a.plate)
            .collect()
    }
}

/// A per-parameter, per-frame signature (SI: residual per SI unit of the parameter).
pub type Signature = Vec<Vec<[f64; 6]>>;

/// An unmodelled effect.
pub trait Effect: Send + Sync {
    /// Unique name (`time_offset:FP2`).
    fn name(&self) -> String;
    /// Kind (`time_offset`, `cop_offset`, …), for the confound suggestions.
    fn kind(&self) -> &'static str;
    /// Parameters.
    fn params(&self) -> Vec<Param>;
    /// Where it can act (phases, plates).
    fn acts(&self) -> String;
    /// Linear signature per parameter on one trial.
    fn signature(&self, t: &SigInput) -> Result<Signature, super::GapError>;
    /// Whether the signature is exact (no nonlinear refit needed).
    fn exact(&self) -> bool {
        true
    }
    /// Correct the raw loads or the model for the effect of magnitude `theta` (SI);
    /// `false` when the effect cannot be applied through the pipeline (its signature
    /// is exact, so the linear correction is the applied one).
    fn apply(
        &self,
        theta: &[f64],
        rate_hz: f64,
        raw: &mut [PlateSeries],
        model: &mut Model,
    ) -> bool;
}

fn plate_label(p: usize) -> String {
    format!("FP{}", p + 1)
}

/// Time offset of some plates behind the markers.
pub struct TimeOffset {
    /// Plates (0-based); all assigned plates when empty.
    pub plates: Vec<usize>,
}

impl Effect for TimeOffset {
    fn name(&self) -> String {
        if self.plates.is_empty() {
            "time_offset:all".into()
        } else {
            format!(
                "time_offset:{}",
                self.plates
                    .iter()
                    .map(|p| plate_label(*p))
                    .collect::<Vec<_>>()
                    .join("+")
            )
        }
    }
    fn kind(&self) -> &'static str {
        "time_offset"
    }
    fn params(&self) -> Vec<Param> {
        vec![Param {
            name: "dt".into(),
            unit: "ms",
            to_si: 1e-3,
            bounds: (-50.0, 50.0),
            prior_sd: 10.0,
            literature: "2.1 ± 0.3 ms video lag; ~10 ms processing latencies (sim2real §2A)",
        }]
    }
    fn acts(&self) -> String {
        "loading edges (transitions), where the plate load changes".into()
    }
    fn signature(&self, t: &SigInput) -> Result<Signature, super::GapError> {
        let plates = if self.plates.is_empty() {
            t.assigned()
        } else {
            self.plates.clone()
        };
        let n = t.channels.n_frames();
        let mut j = vec![[0.0; 6]; n];
        for p in plates {
            for (k, w) in t.plate_rate_at_root(p).iter().enumerate() {
                for c in 0..6 {
                    j[k][c] += w[c];
                }
            }
        }
        Ok(vec![j])
    }
    fn exact(&self) -> bool {
        false
    }
    fn apply(
        &self,
        theta: &[f64],
        rate_hz: f64,
        raw: &mut [PlateSeries],
        _model: &mut Model,
    ) -> bool {
        // measured(t) = true(t − Δt) ⇒ true(t) = measured(t + Δt), linear
        // interpolation between frames.
        let shift_frames = theta[0] * rate_hz;
        let all: Vec<usize> = (0..raw.len()).collect();
        let plates = if self.plates.is_empty() {
            &all
        } else {
            &self.plates
        };
        for &p in plates {
            let pl = &mut raw[p];
            let n = pl.len();
            let (f0, m0) = (pl.force.clone(), pl.moment_origin.clone());
            for k in 0..n {
                let x = (k as f64 + shift_frames).clamp(0.0, (n - 1) as f64);
                let i = (x.floor() as usize).min(n - 1);
                let j = (i + 1).min(n - 1);
                let u = x - i as f64;
                pl.force[k] = f0[i] * (1.0 - u) + f0[j] * u;
                pl.moment_origin[k] = m0[i] * (1.0 - u) + m0[j] * u;
            }
        }
        true
    }
}

/// Centre-of-pressure offset of one plate (2-D, in the plate plane).
pub struct CopOffset {
    /// Plate (0-based).
    pub plate: usize,
}

impl Effect for CopOffset {
    fn name(&self) -> String {
        format!("cop_offset:{}", plate_label(self.plate))
    }
    fn kind(&self) -> &'static str {
        "cop_offset"
    }
    fn params(&self) -> Vec<Param> {
        ["cx", "cy"]
            .iter()
            .map(|n| Param {
                name: n.to_string(),
                unit: "mm",
                to_si: 1e-3,
                bounds: (-50.0, 50.0),
                prior_sd: 10.0,
                literature: "2.3–14 mm before, 0.5–2.3 mm after recalibration (Cedraro 2011)",
            })
            .collect()
    }
    fn acts(&self) -> String {
        format!("while {} is loaded", plate_label(self.plate))
    }
    fn signature(&self, t: &SigInput) -> Result<Signature, super::GapError> {
        let pl = &t.solved.plates[self.plate];
        let jx = pl
            .force
            .iter()
            .map(|f| [0.0, 0.0, 0.0, 0.0, f.z, -f.y])
            .collect();
        let jy = pl
            .force
            .iter()
            .map(|f| [0.0, 0.0, 0.0, -f.z, 0.0, f.x])
            .collect();
        Ok(vec![jx, jy])
    }
    fn apply(
        &self,
        theta: &[f64],
        _rate_hz: f64,
        raw: &mut [PlateSeries],
        _model: &mut Model,
    ) -> bool {
        let c = Vector3::new(theta[0], theta[1], 0.0);
        let pl = &mut raw[self.plate];
        for k in 0..pl.len() {
            pl.moment_origin[k] -= c.cross(&pl.force[k]);
        }
        true
    }
}

/// Gain error of one plate.
pub struct Gain {
    /// Plate (0-based).
    pub plate: usize,
}

impl Effect for Gain {
    fn name(&self) -> String {
        format!("gain:{}", plate_label(self.plate))
    }
    fn kind(&self) -> &'static str {
        "gain"
    }
    fn params(&self) -> Vec<Param> {
        vec![Param {
            name: "g".into(),
            unit: "%",
            to_si: 1e-2,
            bounds: (-20.0, 20.0),
            prior_sd: 2.0,
            literature: "±1–5 % (sim2real §4.5 injection grid); PILS cut force errors > 20 %",
        }]
    }
    fn acts(&self) -> String {
        format!(
            "while {} is loaded, in proportion to its load",
            plate_label(self.plate)
        )
    }
    fn signature(&self, t: &SigInput) -> Result<Signature, super::GapError> {
        Ok(vec![
            t.plate_at_root(self.plate)
                .iter()
                .map(|w| w.map(|x| -x))
                .collect(),
        ])
    }
    /// The signature is taken on the measured load, `(1 + g)` times the true one, so
    /// the linear estimate is `g / (1 + g)`: refitted through the pipeline.
    fn exact(&self) -> bool {
        false
    }
    fn apply(
        &self,
        theta: &[f64],
        _rate_hz: f64,
        raw: &mut [PlateSeries],
        _model: &mut Model,
    ) -> bool {
        let s = 1.0 / (1.0 + theta[0]);
        let pl = &mut raw[self.plate];
        for k in 0..pl.len() {
            pl.force[k] *= s;
            pl.moment_origin[k] *= s;
        }
        true
    }
}

/// Small rotation of one plate about its centre.
pub struct PlateRotation {
    /// Plate (0-based).
    pub plate: usize,
}

impl Effect for PlateRotation {
    fn name(&self) -> String {
        format!("rotation:{}", plate_label(self.plate))
    }
    fn kind(&self) -> &'static str {
        "rotation"
    }
    fn params(&self) -> Vec<Param> {
        ["rx", "ry", "rz"]
            .iter()
            .map(|n| Param {
                name: n.to_string(),
                unit: "deg",
                to_si: std::f64::consts::PI / 180.0,
                bounds: (-10.0, 10.0),
                prior_sd: 1.0,
                literature: "0.5–2° plate–lab misalignment (sim2real §4.5)",
            })
            .collect()
    }
    fn acts(&self) -> String {
        format!("while {} is loaded", plate_label(self.plate))
    }
    fn signature(&self, t: &SigInput) -> Result<Signature, super::GapError> {
        let pl = &t.solved.plates[self.plate];
        let c0 = plate_centre(pl);
        let root = &t.channels.root;
        Ok((0..3)
            .map(|i| {
                let e = Vector3::ith(i, 1.0);
                (0..pl.len())
                    .map(|k| {
                        let f = pl.force[k];
                        let mc = pl.moment_origin[k] - c0.cross(&f);
                        let df = e.cross(&f);
                        let dm_o = c0.cross(&df) + e.cross(&mc);
                        let dm = dm_o - root[k].cross(&df);
                        [-df.x, -df.y, -df.z, -dm.x, -dm.y, -dm.z]
                    })
                    .collect()
            })
            .collect())
    }
    fn exact(&self) -> bool {
        false
    }
    fn apply(
        &self,
        theta: &[f64],
        _rate_hz: f64,
        raw: &mut [PlateSeries],
        _model: &mut Model,
    ) -> bool {
        let r = Rotation3::new(-Vector3::new(theta[0], theta[1], theta[2]));
        let pl = &mut raw[self.plate];
        let c0 = plate_centre(pl);
        for k in 0..pl.len() {
            let f = pl.force[k];
            let mc = pl.moment_origin[k] - c0.cross(&f);
            let (f2, mc2) = (r * f, r * mc);
            pl.force[k] = f2;
            pl.moment_origin[k] = mc2 + c0.cross(&f2);
        }
        true
    }
}

/// Tilt of the lab vertical against gravity.
pub struct LabTilt;

impl Effect for LabTilt {
    fn name(&self) -> String {
        "lab_tilt".into()
    }
    fn kind(&self) -> &'static str {
        "lab_tilt"
    }
    fn params(&self) -> Vec<Param> {
        ["tx", "ty"]
            .iter()
            .map(|n| Param {
                name: n.to_string(),
                unit: "deg",
                to_si: std::f64::consts::PI / 180.0,
                bounds: (-5.0, 5.0),
                prior_sd: 0.5,
                literature: "lab vertical vs gravity, a few tenths of a degree",
            })
            .collect()
    }
    fn acts(&self) -> String {
        "every frame, constant force m·δ×g".into()
    }
    fn signature(&self, t: &SigInput) -> Result<Signature, super::GapError> {
        let model = &t.solved.model;
        let (m, g) = (model.total_mass(), model.gravity());
        Ok((0..2)
            .map(|i| {
                let f = m * Vector3::ith(i, 1.0).cross(&g);
                (0..t.channels.n_frames())
                    .map(|k| {
                        let mo = (t.channels.com[k] - t.channels.root[k]).cross(&f);
                        [f.x, f.y, f.z, mo.x, mo.y, mo.z]
                    })
                    .collect()
            })
            .collect())
    }
    fn apply(
        &self,
        theta: &[f64],
        _rate_hz: f64,
        _raw: &mut [PlateSeries],
        model: &mut Model,
    ) -> bool {
        let g = model.gravity;
        let d = Vector3::new(theta[0], theta[1], 0.0);
        model.gravity = (g + d.cross(&g)).normalize() * g.norm();
        true
    }
}

/// Whole-body mass scale.
pub struct MassScale;

impl Effect for MassScale {
    fn name(&self) -> String {
        "mass_scale".into()
    }
    fn kind(&self) -> &'static str {
        "mass_scale"
    }
    fn params(&self) -> Vec<Param> {
        vec![Param {
            name: "dm".into(),
            unit: "kg",
            to_si: 1.0,
            bounds: (-20.0, 20.0),
            prior_sd: 2.0,
            literature: "scale weighing ±0.5 kg; clothing, shoes 1–2 kg",
        }]
    }
    fn acts(&self) -> String {
        "every frame, in proportion to the model's gravito-inertial wrench".into()
    }
    fn signature(&self, t: &SigInput) -> Result<Signature, super::GapError> {
        let mass = t.solved.model.total_mass();
        let plates: Vec<Vec<[f64; 6]>> = t.assigned().iter().map(|&p| t.plate_at_root(p)).collect();
        Ok(vec![
            (0..t.channels.n_frames())
                .map(|k| {
                    let mut w = t.channels.residual[k];
                    for p in &plates {
                        for c in 0..6 {
                            w[c] += p[k][c];
                        }
                    }
                    w.map(|x| x / mass)
                })
                .collect(),
        ])
    }
    fn apply(
        &self,
        theta: &[f64],
        _rate_hz: f64,
        _raw: &mut [PlateSeries],
        model: &mut Model,
    ) -> bool {
        let m = model.total_mass();
        let s = (m - theta[0]) / m;
        for b in &mut model.bodies {
            b.inertia.mass *= s;
            b.inertia.inertia_com *= s;
        }
        true
    }
}

/// One segment's mass and centre of mass.
pub struct SegmentInertia {
    /// Body index.
    pub body: usize,
    /// Body name.
    pub body_name: String,
}

impl Effect for SegmentInertia {
    fn name(&self) -> String {
        format!("segment:{}", self.body_name)
    }
    fn kind(&self) -> &'static str {
        "segment"
    }
    fn params(&self) -> Vec<Param> {
        let mut p = vec![Param {
            name: "dm".into(),
            unit: "kg",
            to_si: 1.0,
            bounds: (-10.0, 10.0),
            prior_sd: 1.0,
            literature: "segment-mass tables disagree by 10–40 % of a segment",
        }];
        for n in ["dcx", "dcy", "dcz"] {
            p.push(Param {
                name: n.to_string(),
                unit: "mm",
                to_si: 1e-3,
                bounds: (-50.0, 50.0),
                prior_sd: 20.0,
                literature: "segment COM tables disagree by 1–4 % of the segment length",
            });
        }
        p
    }
    fn acts(&self) -> String {
        format!(
            "every frame, through {}'s gravito-inertial wrench",
            self.body_name
        )
    }
    fn signature(&self, t: &SigInput) -> Result<Signature, super::GapError> {
        let s = t.solved;
        let d = &s.dynamics;
        let nb = s.model.nbodies();
        let g = s.model.gravity();
        let n = d.n_frames;
        let mass: Vec<[f64; 6]> = (0..n)
            .map(|k| {
                let [x, _, a] = d.body_com[k * nb + self.body];
                let f = a - g;
                let m = (x - t.channels.root[k]).cross(&f);
                [-f.x, -f.y, -f.z, -m.x, -m.y, -m.z]
            })
            .collect();
        let mut out = vec![mass];
        let h = 0.01;
        let inp = t.context.inputs(t.name, t.file);
        for i in 0..3 {
            let mut r = [Vec::new(), Vec::new()];
            for (j, sign) in [1.0, -1.0].iter().enumerate() {
                let mut m = s.model.clone();
                m.bodies[self.body].inertia.com[i] += sign * h;
                let (_, dd) = redo_dynamics(&inp, s, s.raw_plates.clone(), Some(&m))?;
                r[j] = dd.residual;
            }
            out.push(
                (0..n)
                    .map(|k| {
                        let df = (r[0][k].0 - r[1][k].0) / (2.0 * h);
                        let dm = (r[0][k].1 - r[1][k].1) / (2.0 * h);
                        [-df.x, -df.y, -df.z, -dm.x, -dm.y, -dm.z]
                    })
                    .collect(),
            );
        }
        Ok(out)
    }
    fn apply(
        &self,
        theta: &[f64],
        _rate_hz: f64,
        _raw: &mut [PlateSeries],
        model: &mut Model,
    ) -> bool {
        let b = &mut model.bodies[self.body].inertia;
        b.mass += theta[0];
        b.com += Vector3::new(theta[1], theta[2], theta[3]);
        true
    }
}

/// An unmeasured contact force on a body (at its COM), constant in each phase.
pub struct UnmeasuredContact {
    /// Body index.
    pub body: usize,
    /// Body name.
    pub body_name: String,
    /// The session's phase names.
    pub phases: Vec<String>,
}

impl Effect for UnmeasuredContact {
    fn name(&self) -> String {
        format!("contact:{}", self.body_name)
    }
    fn kind(&self) -> &'static str {
        "contact"
    }
    fn params(&self) -> Vec<Param> {
        let mut p = Vec::new();
        for ph in &self.phases {
            for a in ["fx", "fy", "fz"] {
                p.push(Param {
                    name: format!("{a}[{ph}]"),
                    unit: "N",
                    to_si: 1.0,
                    bounds: (-2000.0, 2000.0),
                    prior_sd: 100.0,
                    literature: "hand on thigh / uninstrumented seat: up to tens of % BW",
                });
            }
        }
        p
    }
    fn acts(&self) -> String {
        format!(
            "through {}'s COM, constant within each phase",
            self.body_name
        )
    }
    fn signature(&self, t: &SigInput) -> Result<Signature, super::GapError> {
        let s = t.solved;
        let nb = s.model.nbodies();
        let ch = t.channels;
        let mut out = Vec::new();
        for ph in &self.phases {
            let pi = ch.phase_names.iter().position(|x| x == ph);
            for i in 0..3 {
                let e = Vector3::ith(i, 1.0);
                out.push(
                    (0..ch.n_frames())
                        .map(|k| {
                            if Some(ch.phase[k]) != pi {
                                return [0.0; 6];
                            }
                            let x = s.dynamics.body_com[k * nb + self.body][0];
                            let m = (x - ch.root[k]).cross(&e);
                            [e.x, e.y, e.z, m.x, m.y, m.z]
                        })
                        .collect(),
                );
            }
        }
        Ok(out)
    }
    fn apply(
        &self,
        _theta: &[f64],
        _rate_hz: f64,
        _raw: &mut [PlateSeries],
        _model: &mut Model,
    ) -> bool {
        false
    }
}

/// Kinematic-vs-force filter mismatch: the motion carries a narrower band than the
/// loads (markers smoothed before biodyn, or a lower effective kinematic bandwidth),
/// as if low-passed at `cutoff_hz`. One instance per candidate cut-off (the grid of
/// sim2real §1.3); its parameter is the amplitude `a` of the correction, the loads
/// blended towards their own low-pass at `cutoff_hz`: `W ← W + a (L_fk W − W)`
/// (`a = 1`: the full mismatch). Signature `move(L_fk W − W)`.
pub struct FilterMismatch {
    /// Candidate kinematic cut-off (Hz).
    pub cutoff_hz: f64,
}

impl FilterMismatch {
    fn lowpassed(&self, plates: &[PlateSeries], rate_hz: f64) -> Vec<PlateSeries> {
        let mut out = plates.to_vec();
        // Unloaded frames are zero already (zeroed before the pipeline's low-pass).
        let _ = crate::pipeline::contacts::filter_plates(
            &mut out,
            self.cutoff_hz,
            rate_hz,
            crate::pipeline::config::EndPaddingSetting::Odd,
            "filter mismatch",
        );
        out
    }
}

impl Effect for FilterMismatch {
    fn name(&self) -> String {
        format!("filter_mismatch:{}Hz", self.cutoff_hz)
    }
    fn kind(&self) -> &'static str {
        "filter"
    }
    fn params(&self) -> Vec<Param> {
        vec![Param {
            name: "a".into(),
            unit: "1",
            to_si: 1.0,
            bounds: (-0.5, 1.5),
            prior_sd: 1.0,
            literature: "motion and loads low-passed at different cut-offs give spurious joint moments at load changes (pipelines/sts.toml, sim2real §1.3)",
        }]
    }
    fn acts(&self) -> String {
        format!("where the loads change faster than {} Hz", self.cutoff_hz)
    }
    fn signature(&self, t: &SigInput) -> Result<Signature, super::GapError> {
        let fs = t.channels.rate_hz;
        let low = self.lowpassed(&t.solved.plates, fs);
        let n = t.channels.n_frames();
        let mut j = vec![[0.0; 6]; n];
        for p in t.assigned() {
            for k in 0..n {
                let df = low[p].force[k] - t.solved.plates[p].force[k];
                let dm = low[p].moment_origin[k]
                    - t.solved.plates[p].moment_origin[k]
                    - t.channels.root[k].cross(&df);
                let w = [df.x, df.y, df.z, dm.x, dm.y, dm.z];
                for c in 0..6 {
                    j[k][c] += w[c];
                }
            }
        }
        Ok(vec![j])
    }
    fn exact(&self) -> bool {
        false
    }
    fn apply(
        &self,
        theta: &[f64],
        rate_hz: f64,
        raw: &mut [PlateSeries],
        _model: &mut Model,
    ) -> bool {
        // Raw frames below the unloaded threshold are zeroed by the pipeline after
        // this blend; the blend is applied to the raw series as they are.
        let low = self.lowpassed(raw, rate_hz);
        for (pl, lo) in raw.iter_mut().zip(&low) {
            for k in 0..pl.len() {
                let (f, m) = (pl.force[k], pl.moment_origin[k]);
                pl.force[k] = f + theta[0] * (lo.force[k] - f);
                pl.moment_origin[k] = m + theta[0] * (lo.moment_origin[k] - m);
            }
        }
        true
    }
}

/// The default library for a session with `n_plates` plates (those assigned), the
/// model's bodies and the session's phases.
pub fn library(
    model: &Model,
    assigned_plates: &[usize],
    phases: &[String],
) -> Vec<Box<dyn Effect>> {
    let mut lib: Vec<Box<dyn Effect>> = vec![Box::new(TimeOffset { plates: vec![] })];
    for &p in assigned_plates {
        lib.push(Box::new(TimeOffset { plates: vec![p] }));
    }
    for &p in assigned_plates {
        lib.push(Box::new(CopOffset { plate: p }));
        lib.push(Box::new(Gain { plate: p }));
        lib.push(Box::new(PlateRotation { plate: p }));
    }
    for cutoff_hz in FILTER_MISMATCH_GRID_HZ {
        lib.push(Box::new(FilterMismatch { cutoff_hz }));
    }
    lib.push(Box::new(LabTilt));
    lib.push(Box::new(MassScale));
    for (i, b) in model.bodies().iter().enumerate() {
        if b.inertia.mass > 0.5 {
            lib.push(Box::new(SegmentInertia {
                body: i,
                body_name: b.name.clone(),
            }));
        }
    }
    for (i, b) in model.bodies().iter().enumerate() {
        if b.inertia.mass > 0.5 {
            lib.push(Box::new(UnmeasuredContact {
                body: i,
                body_name: b.name.clone(),
                phases: phases.to_vec(),
            }));
        }
    }
    lib
}
