//! Marker calibration: marker positions in their segment frames from a static trial
//! or from the motion itself (seed 001's pre-process; OpenSim's marker placement).
//!
//! Alternates two steps: solve IK with the current marker positions, then move each
//! marker to the mean, over the solved frames, of its measured position expressed in
//! its body frame (`ʷT_b⁻¹ x_exp`). Each step lowers the summed squared marker error
//! (the second is its exact minimiser for fixed poses); the loop stops when a pass
//! no longer improves the mean error by 1 %. On a static trial one pass already reproduces the measured
//! marker positions; on a motion the frames together pin the markers down.

use nalgebra::Vector3;

use super::ik::{IkSettings, IkSolver, IkStatus};
use super::track::{IkTrajectory, TrackSettings, track};
use crate::model::{Data, Model};

/// Result of a calibration.
#[derive(Debug, Clone)]
pub struct MarkerCalibration {
    /// The calibrated model (a new `Model`; the input is unchanged).
    pub model: Model,
    /// Mean RMS marker error (m) after each IK pass, first = before calibration.
    pub rms_history: Vec<f64>,
    /// Largest marker move of the last pass (m).
    pub last_move: f64,
}

/// Calibrate the positions of `markers` on `model` from `targets`
/// (`frames × markers`, m, NaN gaps) with `passes` alternations (≥ 1).
///
/// Marker positions and segment poses share a gauge freedom: rotating a segment's
/// marker cluster on the segment while rotating the segment back fits equally well,
/// so an unanchored calibration lets segment frames drift (seen on OpenSim subject01:
/// pelvis tilt off by 14–32°). With `anchor`, each pass removes the rotation (about
/// the joint centre at the body origin) that best maps each segment's original
/// marker cluster onto its update, so the segment frames keep the orientation the
/// model's marker layout gives them.
pub fn calibrate_markers(
    model: &Model,
    markers: &[&str],
    targets: &[Vector3<f64>],
    passes: usize,
    anchor: bool,
) -> MarkerCalibration {
    let m = markers.len();
    let frames: Vec<usize> = markers
        .iter()
        .map(|n| model.frame_index(n).expect("markers are model frames"))
        .collect();
    let mut current = model.clone();
    let mut hist = Vec::new();
    let mut last_move = 0.0;
    for _ in 0..passes.max(1) {
        let (traj, mut data) = solve_all(&current, markers, targets);
        hist.push(mean_rms(&traj.reports));
        let mut sums = vec![(Vector3::zeros(), 0usize); m];
        for (k, q) in traj.q.iter().enumerate() {
            // Frames whose error is large *because* the markers are not calibrated yet
            // are exactly the ones to learn from; only unsolvable frames are skipped.
            if traj.reports[k].status == IkStatus::TooFewMarkers {
                continue;
            }
            crate::kinematics::forward_kinematics(&current, &mut data, q);
            for i in 0..m {
                let x = targets[k * m + i];
                if x.iter().all(|v| v.is_finite()) {
                    let b = current.frames()[frames[i]].body;
                    sums[i].0 += data.world_m_body[b].inv_act_point(&x);
                    sums[i].1 += 1;
                }
            }
        }
        let mut updates: Vec<(usize, Vector3<f64>)> = (0..m)
            // Joint-centre points (and other named points) define the segments: fixed.
            .filter(|&i| {
                sums[i].1 > 0 && current.frames()[frames[i]].kind == crate::model::FrameKind::Marker
            })
            .map(|i| (frames[i], sums[i].0 / sums[i].1 as f64))
            .collect();
        if anchor {
            remove_segment_drift(&current, model, &mut updates);
        }
        last_move = updates
            .iter()
            .map(|(f, p)| (current.frames()[*f].placement.trans - p).norm())
            .fold(0.0, f64::max);
        current = current.with_frame_positions(&updates);
    }
    // Error with the final markers.
    let (traj, _) = solve_all(&current, markers, targets);
    hist.push(mean_rms(&traj.reports));
    MarkerCalibration {
        model: current,
        rms_history: hist,
        last_move,
    }
}

/// Remove, per body, the rotation about the body origin that best maps the *original*
/// marker positions (of `reference`) onto the updated ones (a uniform shift of the
/// cluster relative to the joint centre is information and is kept).
fn remove_segment_drift(current: &Model, reference: &Model, updates: &mut [(usize, Vector3<f64>)]) {
    for b in 0..current.nbodies() {
        let idx: Vec<usize> = (0..updates.len())
            .filter(|&u| current.frames()[updates[u].0].body == b)
            .collect();
        if idx.is_empty() {
            continue;
        }
        // Best rotation about the body origin (the joint centre, held fixed) taking
        // the original cluster onto the updated one: Kabsch without centroids.
        let mut h = nalgebra::Matrix3::zeros();
        for &u in &idx {
            h += reference.frames()[updates[u].0].placement.trans * updates[u].1.transpose();
        }
        let svd = h.svd(true, true);
        let (Some(uu), Some(vt)) = (svd.u, svd.v_t) else {
            continue;
        };
        let mut sv: Vec<f64> = svd.singular_values.iter().copied().collect();
        sv.sort_by(|a, b| b.total_cmp(a));
        // Fewer than two independent directions: the rotation is undefined.
        if !(sv[1] > 1e-9 * sv[0].max(1e-300)) {
            continue;
        }
        let v = vt.transpose();
        let d = (v * uu.transpose()).determinant().signum();
        let r = v * nalgebra::Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * uu.transpose();
        for &u in &idx {
            updates[u].1 = r.transpose() * updates[u].1;
        }
    }
}

/// IK of the whole trial with `model`'s current markers.
fn solve_all(model: &Model, markers: &[&str], targets: &[Vector3<f64>]) -> (IkTrajectory, Data) {
    let mut data = Data::new(model);
    let mut solver = IkSolver::new(model, markers, None, IkSettings::default())
        .expect("markers are model frames");
    let traj = track(
        model,
        &mut solver,
        &mut data,
        targets,
        &model.neutral(),
        &TrackSettings::default(),
    );
    (traj, data)
}

fn mean_rms(reports: &[super::ik::IkReport]) -> f64 {
    let v: Vec<f64> = reports
        .iter()
        .map(|r| r.rms_error)
        .filter(|x| x.is_finite())
        .collect();
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// Mean over frames of the finite marker positions (a static trial as one frame).
pub fn mean_frame(targets: &[Vector3<f64>], m: usize) -> Vec<Vector3<f64>> {
    let n = targets.len() / m.max(1);
    (0..m)
        .map(|i| {
            let (s, c) = (0..n)
                .map(|k| targets[k * m + i])
                .filter(|x| x.iter().all(|v| v.is_finite()))
                .fold((Vector3::zeros(), 0usize), |(s, c), x| (s + x, c + 1));
            if c > 0 {
                s / c as f64
            } else {
                Vector3::repeat(f64::NAN)
            }
        })
        .collect()
}

/// One segment-length change made by [`calibrate_segment_lengths`].
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentChange {
    /// Joint whose offset in its parent changed.
    pub joint: String,
    /// Previous joint-to-joint distance (m).
    pub old: f64,
    /// Mean measured distance (m).
    pub new: f64,
    /// Frames used.
    pub frames: usize,
}

/// Seed 001's pre-process: a rigid model cannot change size, so each segment length
/// is set to the mean over the trial of the distance between measured joint centres.
///
/// Joint-centre points are the model frames sitting at a body origin (e.g. `RKJC` at
/// the shank's knee) that appear in `names` (`targets` is `frames × names`).
/// A joint whose own centre and its parent's centre are measured gets its offset
/// rescaled (direction kept) — when the parent is a chain segment (one child) the
/// whole parent segment is stretched ([`Model::with_stretched_segment`]: centre of
/// mass, inertia and markers follow the new length); two mirrored children of a parent without a measured
/// centre (the hips on the pelvis) get their lateral offsets set to half the measured
/// distance between them. Returns a new model and the changes made.
pub fn calibrate_segment_lengths(
    model: &Model,
    names: &[&str],
    targets: &[Vector3<f64>],
) -> (Model, Vec<SegmentChange>) {
    let m = names.len();
    let n = targets.len().checked_div(m).unwrap_or(0);
    // Measured joint centre (column) of each body, if any.
    let mut jc: Vec<Option<usize>> = vec![None; model.nbodies()];
    for (c, name) in names.iter().enumerate() {
        if let Some(f) = model.frame_index(name) {
            let fr = &model.frames()[f];
            if fr.placement.trans.norm() < 1e-12 {
                jc[fr.body] = Some(c);
            }
        }
    }
    let mean_dist = |a: usize, b: usize| -> (f64, usize) {
        let (mut s, mut c) = (0.0, 0usize);
        for k in 0..n {
            let (p, q) = (targets[k * m + a], targets[k * m + b]);
            if p.iter().chain(q.iter()).all(|v| v.is_finite()) {
                s += (p - q).norm();
                c += 1;
            }
        }
        (if c > 0 { s / c as f64 } else { f64::NAN }, c)
    };
    let mut updates = Vec::new();
    let mut stretches = Vec::new();
    let mut changes = Vec::new();
    for (i, b) in model.bodies().iter().enumerate() {
        let (Some(ci), Some(p)) = (jc[i], b.parent) else {
            continue;
        };
        let off = b.joint.placement.trans;
        if let Some(cp) = jc[p] {
            let (d, c) = mean_dist(ci, cp);
            if c > 0 && off.norm() > 1e-9 && d.is_finite() {
                if model.children(p).len() == 1 {
                    // A chain segment (thigh, shank, upper arm, forearm): stretch it
                    // whole, so its centre of mass, inertia and markers follow.
                    stretches.push((p, off, d / off.norm()));
                } else {
                    updates.push((i, off.normalize() * d));
                }
                changes.push(SegmentChange {
                    joint: b.joint.name.clone(),
                    old: off.norm(),
                    new: d,
                    frames: c,
                });
            }
            continue;
        }
        // Mirrored sibling with a measured centre (handle each pair once).
        for &j in model.children(p) {
            if j <= i {
                continue;
            }
            let (Some(cj), o2) = (jc[j], model.bodies()[j].joint.placement.trans) else {
                continue;
            };
            let mirrored = (off.x - o2.x).abs() < 1e-12
                && (off.z - o2.z).abs() < 1e-12
                && (off.y + o2.y).abs() < 1e-12
                && off.y.abs() > 1e-9;
            if !mirrored {
                continue;
            }
            let (d, c) = mean_dist(ci, cj);
            if c > 0 && d.is_finite() {
                let half = d / 2.0;
                updates.push((i, Vector3::new(off.x, off.y.signum() * half, off.z)));
                updates.push((j, Vector3::new(o2.x, o2.y.signum() * half, o2.z)));
                for (body, o) in [(i, off), (j, o2)] {
                    changes.push(SegmentChange {
                        joint: model.bodies()[body].joint.name.clone(),
                        old: o.y.abs(),
                        new: half,
                        frames: c,
                    });
                }
            }
        }
    }
    let mut out = model.with_joint_offsets(&updates);
    for (p, axis, factor) in stretches {
        out = out.with_stretched_segment(p, &axis, factor);
    }
    (out, changes)
}
