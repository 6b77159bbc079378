//! Inverse kinematics over a whole trial, and the fit-quality measures of seed 001
//! and OpenSim's checklist.
//!
//! Each frame is warm-started from the previous solution, extrapolated on the Lie
//! group with the previous frame-to-frame velocity (`q_k ⊕ (q_k ⊖ q_{k−1})`, which
//! halves the first Gauss–Newton step on smooth motion) or to second order, whichever
//! predicted the previous frame better (second order wins on filtered markers and saves
//! about a quarter of the IK work there; see `Tracker::extrapolate`). The first frame and frames
//! after `reinit_after` consecutive unsolved frames (default 1) start from the SVD
//! segment poses ([`IkSolver::initialize`]). Every frame's status is kept: failed
//! frames are reported, never silently used. Long trials are split between two
//! threads, the second half solved from its own initialisation and joined only where
//! both threads agree (see [`track`]).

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
    /// Threads: with 2 or more (and a trial of at least [`MIN_PARALLEL_FRAMES`]
    /// frames) the second half is solved on its own thread, see [`track`].
    pub threads: usize,
}

impl Default for TrackSettings {
    fn default() -> Self {
        TrackSettings {
            extrapolate: true,
            reinit_after: 1,
            threads: 2,
        }
    }
}

/// Shortest trial split between two threads (shorter ones are solved serially).
pub const MIN_PARALLEL_FRAMES: usize = 200;
/// Frames the second thread solves before the split point, to reach the first
/// thread's solution from its own initialisation.
const OVERLAP_FRAMES: usize = 12;
/// Largest tangent-space difference (rad or m) between the two threads' solutions of
/// the frame before the split for the halves to be joined: converged solutions of the
/// same minimum agree to about the step tolerance (1e-6), a different local minimum
/// differs by orders of magnitude more.
const JOIN_TOLERANCE: f64 = 1e-4;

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
    /// First frame taken from the second thread's solve (`None`: solved serially, or
    /// the halves did not agree and the first thread carried on; see [`track`]).
    pub joined_at: Option<usize>,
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
///
/// With `settings.threads ≥ 2` and at least [`MIN_PARALLEL_FRAMES`] frames, a second
/// thread solves the second half from its own initialisation, starting a few frames
/// before the split point; the halves are joined only if both threads solved every
/// frame of that overlap and agree on the frame before the split (to well below the
/// marker noise's effect, see `JOIN_TOLERANCE`). Otherwise the first thread carries on
/// through the second half as if serial, so the result never depends on a worse start.
/// A joined trajectory equals the serial one to the solver's step tolerance, not bit
/// for bit. `solver` and `data` are scratch afterwards (they hold whichever frame was
/// solved last on this thread).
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
        joined_at: None,
    };
    let mut first = Tracker::new(q0, model.nv());
    if settings.threads < 2 || n < MIN_PARALLEL_FRAMES {
        first.run(model, solver, data, targets, 0..n, settings, &mut out);
        return out;
    }
    let mid = n / 2;
    let start = mid - OVERLAP_FRAMES;
    let mut second_solver = solver.clone();
    let mut second_data = data.clone();
    let mut second = IkTrajectory {
        q: Vec::with_capacity(n - start),
        reports: Vec::with_capacity(n - start),
        residuals: vec![Vector3::repeat(f64::NAN); (n - start) * m],
        measured: Vec::new(),
        n_markers: m,
        joined_at: None,
    };
    std::thread::scope(|sc| {
        let handle = sc.spawn(|| {
            let mut t = Tracker::new(q0, model.nv());
            t.run(
                model,
                &mut second_solver,
                &mut second_data,
                &targets[start * m..],
                0..n - start,
                settings,
                &mut second,
            );
        });
        first.run(model, solver, data, targets, 0..mid, settings, &mut out);
        handle.join().expect("the IK thread does not panic");
    });
    let overlap_ok =
        (start..mid).all(|k| out.reports[k].status_ok() && second.reports[k - start].status_ok());
    let agree = overlap_ok && {
        let d = model.difference(&out.q[mid - 1], &second.q[mid - 1 - start]);
        d.amax() <= JOIN_TOLERANCE
    };
    if agree {
        out.q.extend(second.q.drain(mid - start..));
        out.reports.extend(second.reports.drain(mid - start..));
        out.residuals[mid * m..].copy_from_slice(&second.residuals[(mid - start) * m..]);
        out.joined_at = Some(mid);
    } else {
        first.run(model, solver, data, targets, mid..n, settings, &mut out);
    }
    out
}

/// The frame-to-frame state of [`track`]: warm start, velocity estimate, and how many
/// frames in a row are unsolved.
struct Tracker {
    q: DVector<f64>,
    prev: Option<DVector<f64>>,
    velocity: DVector<f64>,
    /// The previous extrapolation's velocity `δ_{k−1}`, valid if `have_last_velocity`.
    last_velocity: DVector<f64>,
    have_last_velocity: bool,
    /// Warm-start predictions of first and second order, and which one is used.
    pred1: DVector<f64>,
    pred2: DVector<f64>,
    second_order: bool,
    scratch: DVector<f64>,
    unsolved: usize,
}

impl Tracker {
    fn new(q0: &DVector<f64>, nv: usize) -> Self {
        Tracker {
            q: q0.clone(),
            prev: None,
            velocity: DVector::zeros(nv),
            last_velocity: DVector::zeros(nv),
            have_last_velocity: false,
            pred1: q0.clone(),
            pred2: q0.clone(),
            second_order: false,
            scratch: q0.clone(),
            // Force an initialisation on the first frame.
            unsolved: usize::MAX,
        }
    }

    /// Solve `frames` of `targets` (frame indices into `targets` and `out`, which
    /// must already hold the frames before them) and append them to `out`.
    #[allow(clippy::too_many_arguments)]
    fn run(
        &mut self,
        model: &Model,
        solver: &mut IkSolver,
        data: &mut Data,
        targets: &[Vector3<f64>],
        frames: std::ops::Range<usize>,
        settings: &TrackSettings,
        out: &mut IkTrajectory,
    ) {
        let m = solver.len();
        let mut q = std::mem::replace(&mut self.q, DVector::zeros(0));
        let q = &mut q;
        for k in frames {
            let t = &targets[k * m..(k + 1) * m];
            let mut predicted_both = false;
            if self.unsolved >= settings.reinit_after {
                solver.initialize(data, t, q);
                self.prev = None;
                self.have_last_velocity = false;
                self.second_order = false;
            } else if settings.extrapolate {
                predicted_both = self.extrapolate(model, q);
            }
            let r = solver.solve(data, t, q);
            let ok = matches!(r.status, IkStatus::Converged | IkStatus::IterationLimit);
            if ok && predicted_both {
                // Keep the order whose prediction landed nearer this frame's solution.
                model.difference_into(&self.pred1, q, &mut self.velocity);
                let e1 = self.velocity.norm_squared();
                model.difference_into(&self.pred2, q, &mut self.velocity);
                self.second_order = self.velocity.norm_squared() < e1;
            }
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
                match (prev_solved, &mut self.prev, out.q.last()) {
                    (true, Some(p), Some(last)) => p.copy_from(last),
                    (true, None, Some(last)) => self.prev = Some(last.clone()),
                    _ => self.prev = None,
                }
                self.unsolved = 0;
            } else {
                // Keep the last good configuration, flag the frame.
                if let Some(last) = out.q.last() {
                    q.copy_from(last);
                }
                self.prev = None;
                self.unsolved = self.unsolved.saturating_add(1);
            }
            out.q.push(q.clone());
            out.reports.push(r);
        }
        self.q = std::mem::replace(q, DVector::zeros(0));
    }

    /// Move the warm start `q` (the last solution) ahead by one frame: first order
    /// `q_k ⊕ δ_k` with `δ_k = q_k ⊖ q_{k−1}`, or second order `q_k ⊕ (2δ_k − δ_{k−1})`
    /// (the two tangents live at neighbouring frames; the mismatch is of higher order and
    /// only affects the warm start). The second order predicts smooth (filtered) marker
    /// data better, the first order raw noisy data (it amplifies the noise less), so
    /// both are formed and the one that was nearer on the previous frame is used.
    /// Returns whether both were formed.
    fn extrapolate(&mut self, model: &Model, q: &mut DVector<f64>) -> bool {
        let Some(p) = &self.prev else {
            self.have_last_velocity = false;
            return false;
        };
        model.difference_into(p, q, &mut self.velocity);
        self.scratch.copy_from(q);
        model.integrate_into(&self.scratch, &self.velocity, 1.0, &mut self.pred1);
        let both = self.have_last_velocity;
        if both {
            self.last_velocity.axpy(2.0, &self.velocity, -1.0);
            model.integrate_into(&self.scratch, &self.last_velocity, 1.0, &mut self.pred2);
            q.copy_from(if self.second_order {
                &self.pred2
            } else {
                &self.pred1
            });
        } else {
            q.copy_from(&self.pred1);
        }
        self.last_velocity.copy_from(&self.velocity);
        self.have_last_velocity = true;
        both
    }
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
