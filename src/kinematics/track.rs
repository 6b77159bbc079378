//! Inverse kinematics over a whole trial, and the fit-quality measures of seed 001
//! and OpenSim's checklist.
//!
//! Each frame is warm-started from the previous solution, extrapolated with the
//! previous frame-to-frame velocity on the Lie group (`q_k ⊕ (q_k ⊖ q_{k−1})`), which
//! halves the first Gauss–Newton step on smooth motion. The first frame and frames
//! after `reinit_after` consecutive unsolved frames (default 1) start from the SVD
//! segment poses ([`IkSolver::initialize`]). Every frame's status is kept: failed
//! frames are reported, never silently used.

use nalgebra::{DVector, Vector3};

use super::ik::{IkReport, IkSolver, IkStatus};
use crate::model::{Data, Model};

/// Trial-level settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackSettings {
    /// Extrapolate the warm start with the previous frame-to-frame velocity.
    pub extrapolate: bool,
    /// Re-initialise from the markers after this many consecutive unsolved frames.
    pub reinit_after: usize,
}

impl Default for TrackSettings {
    fn default() -> Self {
        TrackSettings {
            extrapolate: true,
            reinit_after: 1,
        }
    }
}

/// IK result for a trial.
#[derive(Debug, Clone)]
pub struct IkTrajectory {
    /// Configuration per frame (the last good one is repeated in failed frames; check
    /// `reports[k].status`).
    pub q: Vec<DVector<f64>>,
    /// Per-frame report.
    pub reports: Vec<IkReport>,
    /// Model-minus-measured marker offsets, `frame * n_markers + marker` (m, world);
    /// NaN where the marker was missing or has weight 0.
    pub residuals: Vec<Vector3<f64>>,
    /// Measured marker positions (copied, for relative errors).
    pub measured: Vec<Vector3<f64>>,
    /// Number of markers.
    pub n_markers: usize,
}

/// Fit-quality summary of a trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct FitQuality {
    /// Mean absolute error per lab direction over all markers and solved frames
    /// (m) — seed 001 reports 3.8–3.9 mm.
    pub mean_abs_per_direction: [f64; 3],
    /// Global relative error per frame (%): `100 ‖X_mod − X_exp‖ / ‖X_exp‖` over the
    /// stacked coordinates of the present markers (seed 001 Fig. 6).
    pub global_relative_error_pct: Vec<f64>,
    /// RMS marker distance per frame (m) — OpenSim: < 2 cm.
    pub rms_per_frame: Vec<f64>,
    /// Largest marker distance per frame (m) — OpenSim: < 4 cm.
    pub max_per_frame: Vec<f64>,
    /// Mean distance per marker over the solved frames (m).
    pub mean_per_marker: Vec<f64>,
    /// Frames whose solve failed (status not converged / iteration limit).
    pub failed_frames: Vec<usize>,
}

/// Solve every frame of `targets` (`n_frames × solver.len()` world positions, m, NaN
/// for gaps) starting from `q0`.
pub fn track(
    model: &Model,
    solver: &mut IkSolver,
    data: &mut Data,
    targets: &[Vector3<f64>],
    q0: &DVector<f64>,
    settings: &TrackSettings,
) -> IkTrajectory {
    let m = solver.len();
    assert!(
        m > 0 && targets.len() % m == 0,
        "targets must be frames × markers"
    );
    let n = targets.len() / m;
    let mut out = IkTrajectory {
        q: Vec::with_capacity(n),
        reports: Vec::with_capacity(n),
        residuals: vec![Vector3::repeat(f64::NAN); n * m],
        measured: targets.to_vec(),
        n_markers: m,
    };
    let mut q = q0.clone();
    let mut prev: Option<DVector<f64>> = None;
    let mut velocity = DVector::zeros(model.nv());
    let mut scratch = q0.clone();
    let mut unsolved = usize::MAX; // force an initialisation on the first frame
    for k in 0..n {
        let t = &targets[k * m..(k + 1) * m];
        if unsolved >= settings.reinit_after {
            solver.initialize(data, t, &mut q);
            prev = None;
        } else if settings.extrapolate {
            if let Some(p) = &prev {
                model.difference_into(p, &q, &mut velocity);
                scratch.copy_from(&q);
                model.integrate_into(&scratch, &velocity, 1.0, &mut q);
            }
        }
        let r = solver.solve(data, t, &mut q);
        let ok = matches!(r.status, IkStatus::Converged | IkStatus::IterationLimit);
        if ok {
            for (i, p) in solver.predicted().iter().enumerate() {
                // Zero-weight markers are not fitted: they get no residual (NaN), so
                // they stay out of the fit statistics, as in OpenSim.
                if solver.weight(i) > 0.0 && t[i].iter().all(|x| x.is_finite()) {
                    out.residuals[k * m + i] = p - t[i];
                }
            }
            // The velocity estimate needs the previous frame solved too; after a gap
            // `out.q.last()` is the pose from before the gap.
            let prev_solved = k > 0 && out.reports[k - 1].status_ok();
            match (prev_solved, &mut prev, out.q.last()) {
                (true, Some(p), Some(last)) => p.copy_from(last),
                (true, None, Some(last)) => prev = Some(last.clone()),
                _ => prev = None,
            }
            unsolved = 0;
        } else {
            // Keep the last good configuration, flag the frame.
            if let Some(last) = out.q.last() {
                q.copy_from(last);
            }
            prev = None;
            unsolved = unsolved.saturating_add(1);
        }
        out.q.push(q.clone());
        out.reports.push(r);
    }
    out
}

impl IkTrajectory {
    /// Fit-quality measures over the solved frames.
    pub fn quality(&self) -> FitQuality {
        let (m, n) = (self.n_markers, self.reports.len());
        let mut abs = [0.0; 3];
        let mut count = 0usize;
        let mut per_marker = vec![(0.0, 0usize); m];
        let mut q = FitQuality {
            mean_abs_per_direction: [0.0; 3],
            global_relative_error_pct: vec![f64::NAN; n],
            rms_per_frame: vec![f64::NAN; n],
            max_per_frame: vec![f64::NAN; n],
            mean_per_marker: vec![f64::NAN; m],
            failed_frames: Vec::new(),
        };
        for k in 0..n {
            if !matches!(
                self.reports[k].status,
                IkStatus::Converged | IkStatus::IterationLimit
            ) {
                q.failed_frames.push(k);
                continue;
            }
            let (mut e2, mut x2, mut mx, mut c) = (0.0, 0.0, 0.0f64, 0usize);
            for i in 0..m {
                let e = self.residuals[k * m + i];
                if !e.iter().all(|v| v.is_finite()) {
                    continue;
                }
                for a in 0..3 {
                    abs[a] += e[a].abs();
                }
                count += 1;
                e2 += e.norm_squared();
                x2 += self.measured[k * m + i].norm_squared();
                mx = mx.max(e.norm());
                c += 1;
                per_marker[i].0 += e.norm();
                per_marker[i].1 += 1;
            }
            if c > 0 {
                q.global_relative_error_pct[k] = 100.0 * (e2 / x2).sqrt();
                q.rms_per_frame[k] = (e2 / c as f64).sqrt();
                q.max_per_frame[k] = mx;
            }
        }
        if count > 0 {
            q.mean_abs_per_direction = [
                abs[0] / count as f64,
                abs[1] / count as f64,
                abs[2] / count as f64,
            ];
        }
        for (i, (s, c)) in per_marker.iter().enumerate() {
            if *c > 0 {
                q.mean_per_marker[i] = s / *c as f64;
            }
        }
        q
    }
}
