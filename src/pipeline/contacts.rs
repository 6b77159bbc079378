//! Contacts: force-plate (or OpenSim GRF) series at the marker rate in the +z-up lab,
//! and their assignment to the bodies they push on.
//!
//! Each plate's wrench on the subject is kept as `(force, moment about the world
//! origin)` so that RNEA can apply it to any body. Frames whose *raw* vertical force is
//! below the threshold are zeroed before the low-pass ([`zero_unloaded`]), so an
//! unloaded plate's offset never reaches a body while the filtered load fades out
//! exactly as the equally filtered motion does (a seat at seat-off; thresholding after
//! the filter would drop up to the threshold's worth of real load). The COP is NaN
//! where the filtered vertical force is below the threshold.
//! `auto` assignment picks the body with the most contact points (model frames of kind
//! `Contact`) over the plate's surface while it is loaded, and refuses ties.

use super::config::EndPaddingSetting;
use super::filter::{Signal, lowpass};
use nalgebra::{DVector, Matrix3, Vector3};

use super::error::{PipelineError, Stage};
use crate::forceplate::PlateOptions;
use crate::io::Trial;
use crate::io::mot::GrfSet;
use crate::kinematics::{forward_kinematics, frame_position_world};
use crate::model::{Data, FrameKind, Model};
use crate::signal::{FilterWorkspace, ShortRunPolicy};

/// One plate's loads at the marker rate, lab frame with +z up.
#[derive(Debug, Clone)]
pub struct PlateSeries {
    /// Plate name (`FP1`, or the GRF column prefix such as `1_ground`).
    pub name: String,
    /// Force on the subject (N), per frame.
    pub force: Vec<Vector3<f64>>,
    /// Moment of the plate's wrench on the subject about the world origin (N·m).
    pub moment_origin: Vec<Vector3<f64>>,
    /// Surface corners (m), when the plate geometry is known.
    pub corners: Option<[Vector3<f64>; 4]>,
    /// Height of the plate surface (m).
    pub surface_z: f64,
}

impl PlateSeries {
    /// Number of frames.
    pub fn len(&self) -> usize {
        self.force.len()
    }

    /// True when there is no frame.
    pub fn is_empty(&self) -> bool {
        self.force.is_empty()
    }

    /// Whether frame `k` is loaded (`F_z` at or above `threshold_n`).
    pub fn loaded(&self, k: usize, threshold_n: f64) -> bool {
        self.force[k].z >= threshold_n
    }

    /// Centre of pressure on the surface plane `z = surface_z` (m) and the vertical
    /// free moment (N·m) at frame k; NaN when unloaded.
    pub fn cop(&self, k: usize, threshold_n: f64) -> (Vector3<f64>, f64) {
        if !self.loaded(k, threshold_n) {
            return (Vector3::repeat(f64::NAN), f64::NAN);
        }
        let (f, m) = (self.force[k], self.moment_origin[k]);
        // Moment about the point (0, 0, h): M' = M − (0,0,h) × F; on that plane the
        // COP solves M' = p × F + τ e_z with p = (x, y, 0).
        let h = self.surface_z;
        let mx = m.x + h * f.y;
        let my = m.y - h * f.x;
        let x = -my / f.z;
        let y = mx / f.z;
        let tau = m.z - (x * f.y - y * f.x);
        (Vector3::new(x, y, h), tau)
    }
}

/// Plates of a C3D trial at the marker rate (analog samples averaged per frame),
/// rotated by `lab_to_zup`.
pub fn plates_from_trial(
    trial: &Trial,
    lab_to_zup: &Matrix3<f64>,
    file: &str,
) -> Result<Vec<PlateSeries>, PipelineError> {
    let opts = PlateOptions::default();
    let n = trial.markers.n_frames;
    let mut out = Vec::new();
    for (i, plate) in trial.plates.iter().enumerate() {
        let w = trial.plate_wrenches_at_frames(i, &opts).map_err(|e| {
            PipelineError::trial(file, Stage::Contacts, format!("plate {}: {e}", i + 1))
        })?;
        let centre = lab_to_zup * w.centre;
        let mut force = Vec::with_capacity(n);
        let mut moment = Vec::with_capacity(n);
        for k in 0..n {
            let (f, m) = if k < w.len() {
                (lab_to_zup * w.force[k], lab_to_zup * w.moment[k])
            } else {
                (Vector3::repeat(f64::NAN), Vector3::repeat(f64::NAN))
            };
            force.push(f);
            moment.push(m + centre.cross(&f));
        }
        let corners = plate.corners_m().map(|c| lab_to_zup * c);
        out.push(PlateSeries {
            name: if plate.name.is_empty() {
                format!("FP{}", i + 1)
            } else {
                plate.name.clone()
            },
            force,
            moment_origin: moment,
            corners: Some(corners),
            surface_z: centre.z,
        });
    }
    Ok(out)
}

/// Ground-reaction sets of an OpenSim GRF `.mot` (force, point of application, free
/// torque), linearly interpolated at the marker frame times `t0 + k / rate_hz`.
pub fn plates_from_grf(
    sets: &[GrfSet],
    grf_time: &[f64],
    n_frames: usize,
    t0: f64,
    rate_hz: f64,
    lab_to_zup: &Matrix3<f64>,
) -> Vec<PlateSeries> {
    let interp = |v: &[Vector3<f64>], t: f64| -> Vector3<f64> {
        let n = grf_time.len();
        if n == 0 || !(t >= grf_time[0] - 1e-9 && t <= grf_time[n - 1] + 1e-9) {
            return Vector3::repeat(f64::NAN);
        }
        let j = grf_time.partition_point(|&x| x <= t).clamp(1, n - 1);
        let (ta, tb) = (grf_time[j - 1], grf_time[j]);
        let u = if tb > ta {
            ((t - ta) / (tb - ta)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        v[j - 1] * (1.0 - u) + v[j] * u
    };
    sets.iter()
        .map(|s| {
            // Moment about the origin per sample first (interpolating p and F
            // separately would not be linear in the wrench).
            let m: Vec<Vector3<f64>> = (0..s.force.len())
                .map(|j| {
                    let p = if s.point[j].iter().all(|x| x.is_finite()) {
                        s.point[j]
                    } else {
                        Vector3::zeros()
                    };
                    p.cross(&s.force[j]) + s.torque[j]
                })
                .collect();
            let heights: Vec<f64> = s
                .point
                .iter()
                .zip(&s.force)
                .filter(|(_, f)| f.norm() > 20.0)
                .map(|(p, _)| (lab_to_zup * p).z)
                .collect();
            let surface_z = if heights.is_empty() {
                0.0
            } else {
                heights.iter().sum::<f64>() / heights.len() as f64
            };
            let mut force = Vec::with_capacity(n_frames);
            let mut moment = Vec::with_capacity(n_frames);
            for k in 0..n_frames {
                let t = t0 + k as f64 / rate_hz;
                force.push(lab_to_zup * interp(&s.force, t));
                moment.push(lab_to_zup * interp(&m, t));
            }
            PlateSeries {
                name: s.name.clone(),
                force,
                moment_origin: moment,
                corners: None,
                surface_z,
            }
        })
        .collect()
}

/// Zero the wrench of every frame whose vertical force is below `threshold_n` (raw,
/// before filtering; see the module notes). Returns each plate's raw vertical force
/// per frame (N), as it was before the zeroing, for the `cop` table's `fz_raw`.
pub fn zero_unloaded(plates: &mut [PlateSeries], threshold_n: f64) -> Vec<Vec<f64>> {
    plates
        .iter_mut()
        .map(|p| {
            let raw: Vec<f64> = p.force.iter().map(|f| f.z).collect();
            for (f, m) in p.force.iter_mut().zip(p.moment_origin.iter_mut()) {
                if f.z < threshold_n {
                    *f = Vector3::zeros();
                    *m = Vector3::zeros();
                }
            }
            raw
        })
        .collect()
}

/// Zero-phase low-pass of every force and moment component (2nd order, −3 dB at
/// `cutoff_hz` after both passes), the same filter as the markers so that the motion
/// and the loads keep the same bandwidth (mismatched cut-offs create spurious joint
/// moments at impacts).
pub fn filter_plates(
    plates: &mut [PlateSeries],
    cutoff_hz: f64,
    rate_hz: f64,
    padding: EndPaddingSetting,
    file: &str,
) -> Result<(), PipelineError> {
    let Some(n) = plates.first().map(|p| p.len()) else {
        return Ok(());
    };
    if cutoff_hz <= 0.0 || n <= 3 * 9 {
        return Ok(());
    }
    let f = lowpass(cutoff_hz, rate_hz, padding, Signal::Load)
        .map_err(|e| PipelineError::trial(file, Stage::Contacts, format!("plate filter: {e}")))?;
    let mut ws = FilterWorkspace::with_capacity(&f, n);
    let (mut x, mut y) = (vec![0.0; n], vec![0.0; n]);
    for p in plates.iter_mut() {
        for series in [&mut p.force, &mut p.moment_origin] {
            for a in 0..3 {
                for k in 0..n {
                    x[k] = series[k][a];
                }
                f.filtfilt_gaps_into(&x, &mut y, &mut ws, ShortRunPolicy::KeepRaw)
                    .map_err(|e| {
                        PipelineError::trial(file, Stage::Contacts, format!("{}: {e}", p.name))
                    })?;
                for k in 0..n {
                    series[k][a] = y[k];
                }
            }
        }
    }
    Ok(())
}

/// How a plate got its body.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Assignment {
    /// Plate index (0-based).
    pub plate: usize,
    /// Body index, `None` = the plate is ignored.
    pub body: Option<usize>,
    /// `"given"` or `"auto"`.
    pub how: &'static str,
    /// For `auto`: contact-point hits per body name, over the sampled loaded frames.
    pub evidence: Vec<(String, usize)>,
}

/// Plates that carry load (peak vertical force at or above `threshold_n`, N) but are
/// applied to no body, with that peak: their load is missing from the dynamics.
pub fn loaded_unapplied(
    plates: &[PlateSeries],
    assignments: &[Assignment],
    threshold_n: f64,
) -> Vec<(usize, f64)> {
    assignments
        .iter()
        .filter(|a| a.body.is_none())
        .filter_map(|a| {
            let peak = plates[a.plate]
                .force
                .iter()
                .map(|f| f.z)
                .fold(f64::NAN, f64::max);
            (peak >= threshold_n).then_some((a.plate, peak))
        })
        .collect()
}

/// Choose the body of `plate` by which body's contact points lie over its surface
/// (within 0.15 m above it) in the loaded frames (every 5th sampled).
pub fn assign_auto(
    model: &Model,
    q: &[DVector<f64>],
    valid: &[bool],
    plates: &[PlateSeries],
    plate: usize,
    threshold_n: f64,
    file: &str,
) -> Result<Assignment, PipelineError> {
    let p = &plates[plate];
    let Some(corners) = p.corners else {
        return Err(PipelineError::trial(
            file,
            Stage::Contacts,
            format!(
                "plate {} ({}) has no geometry; assign its body explicitly",
                plate + 1,
                p.name
            ),
        ));
    };
    let contacts = model.frames_of_kind(FrameKind::Contact);
    let mut hits = vec![0usize; model.nbodies()];
    let mut data = Data::new(model);
    for k in (0..q.len().min(p.len())).step_by(5) {
        if !valid[k] || !p.loaded(k, threshold_n) {
            continue;
        }
        forward_kinematics(model, &mut data, &q[k]);
        for &c in &contacts {
            let x = frame_position_world(model, &data, c);
            let above = x.z - p.surface_z;
            if (-0.05..=0.15).contains(&above) && inside_quad(&corners, &x) {
                hits[model.frames()[c].body] += 1;
            }
        }
    }
    let mut ranked: Vec<(usize, usize)> = hits
        .iter()
        .enumerate()
        .filter(|(_, h)| **h > 0)
        .map(|(b, h)| (b, *h))
        .collect();
    ranked.sort_by_key(|r| std::cmp::Reverse(r.1));
    let evidence = ranked
        .iter()
        .map(|(b, h)| (model.bodies()[*b].name.clone(), *h))
        .collect();
    if let [(_, h0), (_, h1), ..] = ranked.as_slice()
        && h0 == h1
    {
        let tied: Vec<&str> = ranked
            .iter()
            .filter(|r| r.1 == *h0)
            .map(|r| model.bodies()[r.0].name.as_str())
            .collect();
        return Err(PipelineError::trial(
            file,
            Stage::Contacts,
            format!(
                "plate {} ({}): bodies {} tie for it ({h0} contact-point hits each); assign it explicitly in session.toml",
                plate + 1,
                p.name,
                tied.join(", ")
            ),
        ));
    }
    Ok(Assignment {
        plate,
        body: ranked.first().map(|r| r.0),
        how: "auto",
        evidence,
    })
}

/// Whether `x` projects (along z) inside the convex quadrilateral `c`.
fn inside_quad(c: &[Vector3<f64>; 4], x: &Vector3<f64>) -> bool {
    let mut sign = 0.0;
    for i in 0..4 {
        let (a, b) = (c[i], c[(i + 1) % 4]);
        let cross = (b.x - a.x) * (x.y - a.y) - (b.y - a.y) * (x.x - a.x);
        if cross.abs() < 1e-12 {
            continue;
        }
        if sign == 0.0 {
            sign = cross.signum();
        } else if cross.signum() != sign {
            return false;
        }
    }
    true
}
