//! Gap channels of one solved trial and the gap map cells.
//!
//! * **G2** — the root residual wrench `R(t)`: what the world would have to add at the
//!   root so that motion and measured loads agree (lab axes, moment about the root
//!   joint centre, N and N·m; normalised by body weight `BW` and `BW·height`). Its
//!   line of action per phase (the point of the line nearest the root) and, where the
//!   plates carry at least half the body weight, the equivalent COP error of the
//!   summed plate load, `δx = M_y / F_z`, `δy = −M_x / F_z` about the floor point
//!   below the root (mm; Hansen et al. 2017).
//! * **G1** — the IK marker residual (model − measured), per segment (mm).
//! * **Phases** — contact states (which assigned plates are loaded) with a
//!   `transition` window of ±[`TRANSITION_S`] around each change; runs shorter than
//!   [`MIN_PHASE_S`] join their neighbour.
//! * **Bands** — zero-phase 2nd-order low-passes at 2 and 10 Hz split every series
//!   into `< 2`, `2–10` and `> 10` Hz (the three add up to the series).
//! * **Cells** — RMS of each channel component over a phase and band.

use nalgebra::Vector3;

use crate::kinematics::forward_kinematics;
use crate::model::Data;
use crate::pipeline::config::EndPaddingSetting;
use crate::pipeline::dynamics::TrialDynamics;
use crate::pipeline::filter::{Signal, lowpass};
use crate::pipeline::trial::SolvedTrial;
use crate::signal::{FilterWorkspace, ShortRunPolicy};
use crate::spatial::{Force, Transform};

/// Half-width of the transition window around a contact change (s).
pub const TRANSITION_S: f64 = 0.25;
/// Shortest contact state kept as its own phase (s).
pub const MIN_PHASE_S: f64 = 0.1;
/// Band edges (Hz).
pub const BAND_EDGES_HZ: [f64; 2] = [2.0, 10.0];
/// Band names, low to high.
pub const BANDS: [&str; 3] = ["<2Hz", "2-10Hz", ">10Hz"];
/// G2 component names (force N, moment N·m about the root joint centre, lab axes).
pub const WRENCH: [&str; 6] = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"];

/// The channels of one trial, per frame.
#[derive(Debug, Clone)]
pub struct TrialChannels {
    /// Frame rate (Hz).
    pub rate_hz: f64,
    /// Root residual per frame (N, N·m about the root joint centre); NaN where invalid.
    pub residual: Vec<[f64; 6]>,
    /// Root joint centre per frame (m, lab).
    pub root: Vec<Vector3<f64>>,
    /// Whole-body COM per frame (m, lab).
    pub com: Vec<Vector3<f64>>,
    /// Summed vertical force of the assigned plates (N).
    pub fz_total: Vec<f64>,
    /// Phase index per frame.
    pub phase: Vec<usize>,
    /// Phase names.
    pub phase_names: Vec<String>,
    /// Marker residual (model − measured, m), `frame * n_markers + marker`.
    pub marker_residual: Vec<Vector3<f64>>,
    /// Segment index of each marker (into `segments`).
    pub marker_segment: Vec<usize>,
    /// Segment (body) names that carry markers.
    pub segments: Vec<String>,
    /// Body weight (N) and height (m) for normalisation.
    pub body_weight_n: f64,
    /// See [`TrialChannels::body_weight_n`].
    pub height_m: f64,
}

impl TrialChannels {
    /// Number of frames.
    pub fn n_frames(&self) -> usize {
        self.residual.len()
    }

    /// Whether frame `k` has a finite residual.
    pub fn valid(&self, k: usize) -> bool {
        self.residual[k].iter().all(|x| x.is_finite())
    }
}

/// Root joint centre of every frame (m, lab).
pub fn root_positions(s: &SolvedTrial) -> Vec<Vector3<f64>> {
    let mut data = Data::new(&s.model);
    s.solved
        .trajectory
        .q
        .iter()
        .map(|q| {
            forward_kinematics(&s.model, &mut data, q);
            data.world_m_body[0].trans
        })
        .collect()
}

/// Channels of `s` with the dynamics `d` (the trial's own, or a re-run with an effect
/// applied) and the root positions `root`.
pub fn trial_channels(
    s: &SolvedTrial,
    d: &TrialDynamics,
    root: &[Vector3<f64>],
    threshold_n: f64,
) -> TrialChannels {
    let n = d.n_frames;
    let residual: Vec<[f64; 6]> = d
        .residual
        .iter()
        .map(|(f, m)| [f.x, f.y, f.z, m.x, m.y, m.z])
        .collect();
    let assigned: Vec<usize> = s
        .assignments
        .iter()
        .filter(|a| a.body.is_some())
        .map(|a| a.plate)
        .collect();
    let fz_total: Vec<f64> = (0..n)
        .map(|k| assigned.iter().map(|&p| s.plates[p].force[k].z).sum())
        .collect();
    let (phase, phase_names) = contact_phases(s, &assigned, threshold_n);
    // Markers by segment.
    let traj = &s.solved.trajectory;
    let nm = traj.n_markers;
    let mut segments: Vec<String> = Vec::new();
    let mut marker_segment = Vec::with_capacity(nm);
    for name in &s.targets.names {
        let body = s
            .model
            .frame_index(name)
            .map(|f| s.model.bodies()[s.model.frames()[f].body].name.clone())
            .unwrap_or_else(|| "virtual".to_string());
        let i = segments.iter().position(|b| *b == body).unwrap_or_else(|| {
            segments.push(body);
            segments.len() - 1
        });
        marker_segment.push(i);
    }
    TrialChannels {
        rate_hz: s.targets.rate_hz,
        residual,
        root: root.to_vec(),
        com: d.com.iter().map(|c| c[0]).collect(),
        fz_total,
        phase,
        phase_names,
        marker_residual: traj.residuals.clone(),
        marker_segment,
        segments,
        body_weight_n: d.body_weight_n,
        height_m: d.height_m,
    }
}

/// Contact-state phases: the set of loaded assigned plates per frame, short runs
/// merged into the previous run, and a transition window around every change.
fn contact_phases(s: &SolvedTrial, assigned: &[usize], thr: f64) -> (Vec<usize>, Vec<String>) {
    let n = s.dynamics.n_frames;
    let fs = s.targets.rate_hz;
    let state: Vec<u32> = (0..n)
        .map(|k| {
            assigned.iter().fold(0u32, |acc, &p| {
                acc | (u32::from(s.plates[p].force[k].z >= thr) << p)
            })
        })
        .collect();
    // Runs, short ones merged.
    let min_run = ((MIN_PHASE_S * fs).round() as usize).max(1);
    let mut runs: Vec<(usize, usize, u32)> = Vec::new();
    let mut start = 0;
    for k in 1..=n {
        if k == n || state[k] != state[start] {
            runs.push((start, k, state[start]));
            start = k;
        }
    }
    let mut merged: Vec<(usize, usize, u32)> = Vec::new();
    for r in runs {
        match merged.last_mut() {
            Some(last) if r.1 - r.0 < min_run || last.2 == r.2 => last.1 = r.1,
            _ => merged.push(r),
        }
    }
    let label = |st: u32| -> String {
        let bodies: Vec<String> = s
            .assignments
            .iter()
            .filter(|a| st & (1 << a.plate) != 0)
            .filter_map(|a| a.body.map(|b| s.model.bodies()[b].name.clone()))
            .collect();
        if bodies.is_empty() {
            "no contact".to_string()
        } else {
            bodies.join("+")
        }
    };
    let mut names: Vec<String> = Vec::new();
    let mut idx = |name: String| -> usize {
        names.iter().position(|x| *x == name).unwrap_or_else(|| {
            names.push(name);
            names.len() - 1
        })
    };
    let mut phase = vec![0usize; n];
    for r in &merged {
        let i = idx(label(r.2));
        phase[r.0..r.1].iter_mut().for_each(|p| *p = i);
    }
    let half = (TRANSITION_S * fs).round() as usize;
    for w in merged.windows(2) {
        let i = idx(format!("transition {}→{}", label(w[0].2), label(w[1].2)));
        let c = w[1].0;
        for p in &mut phase[c.saturating_sub(half)..(c + half).min(n)] {
            *p = i;
        }
    }
    (phase, names)
}

/// Split `x` (NaN where invalid) into the three bands. Each finite run is filtered on
/// its own (`filtfilt_gaps_into`: nothing leaks across a gap; runs too short to filter
/// are kept as they are), so the bands are NaN exactly where `x` is.
pub fn bands(x: &[f64], rate_hz: f64) -> [Vec<f64>; 3] {
    let mut ws = FilterWorkspace::new();
    let mut lp = |fc: f64| -> Vec<f64> {
        let mut out = vec![f64::NAN; x.len()];
        let filtered = fc < 0.5 * rate_hz
            && lowpass(fc, rate_hz, EndPaddingSetting::Odd, Signal::Load)
                .ok()
                .and_then(|f| {
                    f.filtfilt_gaps_into(x, &mut out, &mut ws, ShortRunPolicy::KeepRaw)
                        .ok()
                })
                .is_some();
        if !filtered {
            out.copy_from_slice(x);
        }
        out
    };
    let l2 = lp(BAND_EDGES_HZ[0]);
    let l10 = lp(BAND_EDGES_HZ[1]);
    let mid: Vec<f64> = l10.iter().zip(&l2).map(|(a, b)| a - b).collect();
    let high: Vec<f64> = x.iter().zip(&l10).map(|(a, b)| a - b).collect();
    [l2, mid, high]
}

/// One cell of the gap map: a channel component's RMS over a phase and band.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// `G1` or `G2`.
    pub channel: &'static str,
    /// Wrench component (`Fx` … `Mz`, `COPx`, `COPy`) or segment name.
    pub component: String,
    /// Phase name.
    pub phase: String,
    /// Band name.
    pub band: &'static str,
    /// Unit of `value`.
    pub unit: &'static str,
    /// RMS over the phase's valid frames.
    pub value: f64,
}

/// The gap map cells of one trial.
pub fn cells(ch: &TrialChannels) -> Vec<Cell> {
    let n = ch.n_frames();
    let mut out = Vec::new();
    let bw = ch.body_weight_n;
    let bwh = bw * ch.height_m;
    let mut push =
        |channel, component: String, unit, series: &[f64], ok: &dyn Fn(usize) -> bool| {
            let b = bands(series, ch.rate_hz);
            for (bi, band) in b.iter().enumerate() {
                for (pi, pname) in ch.phase_names.iter().enumerate() {
                    let (mut s2, mut c) = (0.0, 0usize);
                    for k in 0..n {
                        if ch.phase[k] == pi && ok(k) && band[k].is_finite() {
                            s2 += band[k] * band[k];
                            c += 1;
                        }
                    }
                    if c > 0 {
                        out.push(Cell {
                            channel,
                            component: component.clone(),
                            phase: pname.clone(),
                            band: BANDS[bi],
                            unit,
                            value: (s2 / c as f64).sqrt(),
                        });
                    }
                }
            }
        };
    let valid = |k: usize| ch.valid(k);
    for (c, name) in WRENCH.iter().enumerate() {
        let (scale, unit) = if c < 3 {
            (100.0 / bw, "%BW")
        } else {
            (100.0 / bwh, "%BW·H")
        };
        let s: Vec<f64> = ch.residual.iter().map(|r| r[c] * scale).collect();
        push("G2", name.to_string(), unit, &s, &valid);
    }
    // Equivalent COP error where the plates carry ≥ half the body weight.
    let cop_ok = |k: usize| ch.valid(k) && ch.fz_total[k] >= 0.5 * bw;
    let (mut dx, mut dy) = (vec![f64::NAN; n], vec![f64::NAN; n]);
    for k in 0..n {
        if cop_ok(k) {
            let (_, m) = wrench_at(
                &ch.residual[k],
                &ch.root[k],
                &Vector3::new(ch.root[k].x, ch.root[k].y, 0.0),
            );
            dx[k] = 1e3 * m.y / ch.fz_total[k];
            dy[k] = -1e3 * m.x / ch.fz_total[k];
        }
    }
    push("G2", "COPx".into(), "mm", &dx, &cop_ok);
    push("G2", "COPy".into(), "mm", &dy, &cop_ok);
    // G1: per segment, RMS over the segment's markers and the three coordinates
    // (each coordinate split into bands).
    let nm = ch.marker_segment.len();
    for (si, seg) in ch.segments.iter().enumerate() {
        let markers: Vec<usize> = (0..nm).filter(|&m| ch.marker_segment[m] == si).collect();
        let mut banded: Vec<[Vec<f64>; 3]> = Vec::new();
        for &m in &markers {
            for a in 0..3 {
                let s: Vec<f64> = (0..n)
                    .map(|k| 1e3 * ch.marker_residual[k * nm + m][a])
                    .collect();
                banded.push(bands(&s, ch.rate_hz));
            }
        }
        for bi in 0..3 {
            for (pi, pname) in ch.phase_names.iter().enumerate() {
                let (mut s2, mut c) = (0.0, 0usize);
                for b in &banded {
                    for k in 0..n {
                        if ch.phase[k] == pi && b[bi][k].is_finite() {
                            s2 += b[bi][k] * b[bi][k];
                            c += 1;
                        }
                    }
                }
                if c > 0 {
                    out.push(Cell {
                        channel: "G1",
                        component: seg.clone(),
                        phase: pname.clone(),
                        band: BANDS[bi],
                        unit: "mm",
                        value: (s2 / c as f64 * 3.0).sqrt(),
                    });
                }
            }
        }
    }
    out
}

/// A wrench given about `from` moved to be about `to`: `(F, M + (from − to) × F)`.
pub fn wrench_at(
    r: &[f64; 6],
    from: &Vector3<f64>,
    to: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let w = Transform::from_translation(from - to).act_force(&Force {
        f: Vector3::new(r[0], r[1], r[2]),
        n: Vector3::new(r[3], r[4], r[5]),
    });
    (w.f, w.n)
}

/// Line of action of the mean residual over phase `phase`: unit direction, the point
/// of the line nearest the mean root position (m, lab), and the mean force (N).
/// `None` when the mean force is below 1 N.
pub fn line_of_action(
    ch: &TrialChannels,
    phase: usize,
) -> Option<(Vector3<f64>, Vector3<f64>, f64)> {
    let (mut f, mut m, mut p, mut c) = (Vector3::zeros(), Vector3::zeros(), Vector3::zeros(), 0.0);
    for k in 0..ch.n_frames() {
        if ch.phase[k] == phase && ch.valid(k) {
            let r = &ch.residual[k];
            // About the world origin first (the root moves).
            let (fk, mk) = wrench_at(r, &ch.root[k], &Vector3::zeros());
            f += fk;
            m += mk;
            p += ch.root[k];
            c += 1.0;
        }
    }
    if c == 0.0 {
        return None;
    }
    let (f, m, p) = (f / c, m / c, p / c);
    if f.norm() < 1.0 {
        return None;
    }
    // Points x on the line satisfy M_origin = x × F (+ a pure couple along F).
    let x0 = f.cross(&m) / f.norm_squared();
    let u = f / f.norm();
    let x = x0 + u * (p - x0).dot(&u);
    Some((u, x, f.norm()))
}
