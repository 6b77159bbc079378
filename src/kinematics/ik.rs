//! Per-frame inverse kinematics: weighted marker least squares on the Lie group.
//!
//! Minimises `Σₙ wₙ ‖x_mod,n(q) − x_exp,n‖²` over `q` by Levenberg–Marquardt with the
//! analytic marker Jacobians (seed 001 §2.4.1). Increments live in the tangent space
//! and are applied with `integrate`, so spherical joints never meet an Euler-angle
//! singularity. Each marker depends only on the joints of its chain, so the normal
//! equations `JᵀJ` are assembled chain by chain (≤ 15 DOF per marker on `sts13`
//! instead of 42). Missing markers (NaN) drop out of the sum.
//!
//! [`IkSolver::solve`] refines a warm start (the previous frame); [`IkSolver::initialize`]
//! builds a start from each segment's own markers ([`fit_pose`]) for the first frame
//! and after gaps or failures. Nothing here allocates per frame.

use nalgebra::{DMatrix, DVector, Vector3};

use super::pose_fit::fit_pose;
use super::{compute_joint_jacobians, forward_kinematics, frame_position_world};
use crate::model::{Data, JointKind, Model, TreeSymmetric, write_quat};
use crate::spatial::{Force, Inertia, Motion, Transform};

/// Errors setting up inverse kinematics.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum IkError {
    #[error("model '{model}' has no marker called '{marker}'")]
    UnknownMarker { model: String, marker: String },
    #[error("marker weights: {given} weights for {markers} markers")]
    WeightCount { given: usize, markers: usize },
    #[error("marker '{marker}' has weight {weight}; weights must be finite and ≥ 0")]
    BadWeight { marker: String, weight: f64 },
}

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSettings {
    /// Maximum Levenberg–Marquardt iterations per frame.
    pub max_iterations: usize,
    /// Converged when the largest accepted tangent-space step is below this (rad or
    /// m). Gauss–Newton converges quadratically near the solution, so the error left
    /// after a step of 1e-6 is of order 1e-12.
    pub step_tolerance: f64,
    /// Initial damping, relative to the diagonal of `JᵀJ`.
    pub initial_damping: f64,
    /// A frame whose RMS marker error exceeds this (m) is reported as failed.
    pub max_rms_error: f64,
    /// Also converged when an accepted step lowers the cost by less than this
    /// fraction: with large residuals (skin motion, calibration errors) Gauss–Newton
    /// converges only linearly and the step criterion may need many iterations
    /// for no visible change in the fit.
    pub relative_cost_tolerance: f64,
}

impl Default for IkSettings {
    fn default() -> Self {
        IkSettings {
            max_iterations: 30,
            step_tolerance: 1e-6,
            initial_damping: 1e-6,
            max_rms_error: 0.05,
            relative_cost_tolerance: 1e-10,
        }
    }
}

/// Outcome of one frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IkStatus {
    /// Step below tolerance.
    Converged,
    /// Iteration limit reached; the solution may still be usable (see the errors).
    IterationLimit,
    /// RMS marker error above the limit: the frame is not trusted.
    LargeError,
    /// Too few markers present to solve.
    TooFewMarkers,
}

/// Per-frame fit report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkReport {
    /// Outcome.
    pub status: IkStatus,
    /// Iterations used.
    pub iterations: usize,
    /// Markers present (finite) in this frame.
    pub markers_used: usize,
    /// Root-mean-square marker distance (m).
    pub rms_error: f64,
    /// Largest marker distance (m).
    pub max_error: f64,
}

impl IkReport {
    /// Whether the frame's solution is usable (converged or at the iteration limit).
    pub fn status_ok(&self) -> bool {
        matches!(self.status, IkStatus::Converged | IkStatus::IterationLimit)
    }
}

/// Inverse-kinematics solver for one model and marker set; holds all work buffers.
#[derive(Debug, Clone)]
pub struct IkSolver<'m> {
    model: &'m Model,
    /// Model frame of each marker column.
    frames: Vec<usize>,
    /// Weight of each marker.
    weights: Vec<f64>,
    settings: IkSettings,
    jtj: TreeSymmetric,
    grad: DVector<f64>,
    step: DVector<f64>,
    a: TreeSymmetric,
    q_trial: DVector<f64>,
    /// Per-body marker "inertias" (point masses = weights at marker positions, world).
    phi: Vec<Inertia>,
    /// Per-body weighted residual wrenches (world, about the origin).
    wrench: Vec<Force>,
    /// Pose-fit buffers of `initialize` (body points, world points, weights).
    fit_p: Vec<Vector3<f64>>,
    fit_x: Vec<Vector3<f64>>,
    fit_w: Vec<f64>,
    /// Model-predicted marker positions of the last evaluated configuration (m).
    predicted: Vec<Vector3<f64>>,
}

impl<'m> IkSolver<'m> {
    /// A solver for the markers `names` (model frames) with optional weights.
    pub fn new(
        model: &'m Model,
        names: &[&str],
        weights: Option<&[f64]>,
        settings: IkSettings,
    ) -> Result<Self, IkError> {
        let mut frames = Vec::with_capacity(names.len());
        for n in names {
            frames.push(model.frame_index(n).ok_or_else(|| IkError::UnknownMarker {
                model: model.name().to_string(),
                marker: n.to_string(),
            })?);
        }
        let weights = match weights {
            None => vec![1.0; names.len()],
            Some(w) if w.len() != names.len() => {
                return Err(IkError::WeightCount {
                    given: w.len(),
                    markers: names.len(),
                });
            }
            Some(w) => {
                for (k, x) in w.iter().enumerate() {
                    if !(x.is_finite() && *x >= 0.0) {
                        return Err(IkError::BadWeight {
                            marker: names[k].to_string(),
                            weight: *x,
                        });
                    }
                }
                w.to_vec()
            }
        };
        let nv = model.nv();
        Ok(IkSolver {
            model,
            weights,
            settings,
            jtj: TreeSymmetric::new(model),
            grad: DVector::zeros(nv),
            step: DVector::zeros(nv),
            a: TreeSymmetric::new(model),
            q_trial: DVector::zeros(model.nq()),
            phi: vec![Inertia::ZERO; model.nbodies()],
            wrench: vec![Force::ZERO; model.nbodies()],
            fit_p: Vec::with_capacity(16),
            fit_x: Vec::with_capacity(16),
            fit_w: Vec::with_capacity(16),
            predicted: vec![Vector3::zeros(); frames.len()],
            frames,
        })
    }

    /// Number of markers.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// Whether the marker set is empty.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// Weight of marker column `i`.
    pub fn weight(&self, i: usize) -> f64 {
        self.weights[i]
    }

    /// Model-predicted marker positions after the last `solve` (m, world).
    pub fn predicted(&self) -> &[Vector3<f64>] {
        &self.predicted
    }

    /// Weighted cost and marker errors at `q` (fills `predicted`).
    fn cost(
        &mut self,
        data: &mut Data,
        q: &DVector<f64>,
        targets: &[Vector3<f64>],
    ) -> (f64, f64, f64, usize) {
        forward_kinematics(self.model, data, q);
        let (mut c, mut sq, mut mx, mut n) = (0.0, 0.0, 0.0f64, 0);
        for (k, &f) in self.frames.iter().enumerate() {
            let p = frame_position_world(self.model, data, f);
            self.predicted[k] = p;
            let t = &targets[k];
            if t.iter().all(|x| x.is_finite()) && self.weights[k] > 0.0 {
                let e2 = (p - t).norm_squared();
                c += self.weights[k] * e2;
                sq += e2;
                mx = mx.max(e2);
                n += 1;
            }
        }
        let rms = if n > 0 {
            (sq / n as f64).sqrt()
        } else {
            f64::NAN
        };
        (c, rms, mx.sqrt(), n)
    }

    /// Refine `q` (warm start, e.g. the previous frame) to fit `targets` (one world
    /// position per marker, m; NaN components mark a missing marker).
    pub fn solve(
        &mut self,
        data: &mut Data,
        targets: &[Vector3<f64>],
        q: &mut DVector<f64>,
    ) -> IkReport {
        assert_eq!(targets.len(), self.frames.len(), "one target per marker");
        let model = self.model;
        let (mut cost, rms0, max0, used) = self.cost(data, q, targets);
        if used < 3 {
            return IkReport {
                status: IkStatus::TooFewMarkers,
                iterations: 0,
                markers_used: used,
                rms_error: rms0,
                max_error: max0,
            };
        }
        let mut lambda = self.settings.initial_damping;
        let mut status = IkStatus::IterationLimit;
        let mut converged_on_cost = false;
        let mut it = 0;
        while it < self.settings.max_iterations && !converged_on_cost {
            it += 1;
            // Normal equations JᵀWJ δ = −JᵀW e without forming J. A marker column is
            // J_k = [I, −[p]×] S_k (S_k the world-frame motion of DOF k), so
            // Σ w J_kᵀ J_l = S_kᵀ Φ S_l with Φ the spatial inertia of point masses w at
            // the marker positions, and Jᵀ w e = Sᵀ (w e, p × w e). Summing Φ and the
            // wrenches over subtrees (all in world axes) gives every entry as in CRBA:
            // H_kl = S_kᵀ Φ_subtree(body(l)) S_l for k supporting l.
            compute_joint_jacobians(model, data, q);
            let nb = model.nbodies();
            for b in 0..nb {
                self.phi[b] = Inertia::ZERO;
                self.wrench[b] = Force::ZERO;
            }
            for (k, &f) in self.frames.iter().enumerate() {
                let t = &targets[k];
                let w = self.weights[k];
                if !(t.iter().all(|x| x.is_finite()) && w > 0.0) {
                    continue;
                }
                let p = frame_position_world(model, data, f);
                let b = model.frames()[f].body;
                self.phi[b] = self.phi[b].add(&Inertia::point_mass(w, p));
                self.wrench[b] += Force::at_point((p - t) * w, &p, Vector3::zeros());
            }
            for b in (0..nb).rev() {
                if let Some(pb) = model.bodies()[b].parent {
                    let (phi, wr) = (self.phi[b], self.wrench[b]);
                    self.phi[pb] = self.phi[pb].add(&phi);
                    self.wrench[pb] += wr;
                }
            }
            self.jtj.fill_zero();
            for l in 0..model.nv() {
                let bl = model.body_of_dof(l);
                let sl = world_motion(&data.jacobian_world, l);
                let fl = self.phi[bl].mul_motion(&sl);
                self.grad[l] = sl.dot(&self.wrench[bl]);
                // Row l: l itself and every DOF supporting it.
                let (jtj, jac) = (&mut self.jtj, &data.jacobian_world);
                let n_row = jtj.row_indices(l).len();
                for t in 0..n_row {
                    let k = jtj.row_indices(l)[t];
                    jtj.row_mut(l)[t] = world_motion(jac, k).dot(&fl);
                }
            }
            let nv = model.nv();
            // Try damped steps until the cost decreases. JᵀJ has the tree pattern
            // (DOFs share a marker only along a chain), so LᵀDL has no fill-in.
            let mut accepted = false;
            while lambda < 1e12 {
                self.a.copy_from(&self.jtj);
                for i in 0..nv {
                    let d = self.jtj.diag(i);
                    self.a.add_diag(i, lambda * d.max(1e-9) + 1e-12);
                }
                if !self.a.factor() {
                    lambda *= 10.0;
                    continue;
                }
                self.step.copy_from(&self.grad);
                self.a.solve(&mut self.step);
                model.integrate_into(q, &self.step, -1.0, &mut self.q_trial);
                if self.step.amax() < self.settings.step_tolerance {
                    // In the quadratic regime: take the tiny step without a cost
                    // check (round-off would make that check reject it).
                    q.copy_from(&self.q_trial);
                    accepted = true;
                    break;
                }
                // Borrow the trial buffer out of `self` for the cost evaluation.
                let trial = std::mem::replace(&mut self.q_trial, DVector::zeros(0));
                let (c, _, _, _) = self.cost(data, &trial, targets);
                self.q_trial = trial;
                if c <= cost {
                    q.copy_from(&self.q_trial);
                    if cost - c <= self.settings.relative_cost_tolerance * cost {
                        status = IkStatus::Converged;
                        converged_on_cost = true;
                    }
                    cost = c;
                    lambda = (lambda * 0.1).max(1e-9);
                    accepted = true;
                    break;
                }
                lambda *= 10.0;
            }
            let step_size = self.step.amax();
            if !accepted || step_size < self.settings.step_tolerance {
                status = IkStatus::Converged;
                break;
            }
        }
        // Errors and model-predicted markers of the returned q.
        let (_, rms, max, _) = self.cost(data, q, targets);
        if rms > self.settings.max_rms_error || !rms.is_finite() {
            status = IkStatus::LargeError;
        }
        IkReport {
            status,
            iterations: it,
            markers_used: used,
            rms_error: rms,
            max_error: max,
        }
    }

    /// Build a starting configuration from each segment's own markers (weighted SVD
    /// pose fit), root first; a segment's joint centre, known once its parent is
    /// placed, joins its markers. Free roots take the fitted pose, spherical joints the
    /// fitted rotation; other joints and segments with too few markers keep `q`.
    /// Returns the number of segments fitted.
    pub fn initialize(
        &mut self,
        data: &mut Data,
        targets: &[Vector3<f64>],
        q: &mut DVector<f64>,
    ) -> usize {
        let model = self.model;
        forward_kinematics(model, data, q);
        let mut fitted = 0;
        // Reuse the solver's buffers (initialise runs on every frame of a gap).
        let (mut p, mut x, mut w) = (
            std::mem::take(&mut self.fit_p),
            std::mem::take(&mut self.fit_x),
            std::mem::take(&mut self.fit_w),
        );
        for i in 0..model.nbodies() {
            let b = &model.bodies()[i];
            let parent_world = match b.parent {
                Some(pp) => data.world_m_body[pp] * b.joint.placement,
                None => b.joint.placement,
            };
            p.clear();
            x.clear();
            w.clear();
            for (k, &f) in self.frames.iter().enumerate() {
                let fr = &model.frames()[f];
                if fr.body == i && targets[k].iter().all(|v| v.is_finite()) && self.weights[k] > 0.0
                {
                    p.push(fr.placement.trans);
                    x.push(targets[k]);
                    w.push(self.weights[k]);
                }
            }
            if b.parent.is_some() && !matches!(b.joint.kind, JointKind::Free) {
                // The joint centre (body origin) is where the parent puts it.
                p.push(Vector3::zeros());
                x.push(parent_world.trans);
                w.push(1.0);
            }
            if let Some(t) = fit_pose(&p, &x, &w) {
                let j = &b.joint;
                let qj = &mut q.as_mut_slice()[j.idx_q..j.idx_q + j.nq()];
                let local: Transform = parent_world.inverse() * t;
                match j.kind {
                    JointKind::Free => {
                        qj[0..3].copy_from_slice(local.trans.as_slice());
                        write_quat(&local.quaternion(), &mut qj[3..7]);
                        fitted += 1;
                    }
                    JointKind::Spherical => {
                        write_quat(&local.quaternion(), &mut qj[0..4]);
                        fitted += 1;
                    }
                    _ => {}
                }
            }
            // Update this body's world placement from the (possibly new) q.
            let j = &b.joint;
            let xj = j.kind.transform(&q.as_slice()[j.idx_q..j.idx_q + j.nq()]);
            data.world_m_body[i] = parent_world * xj;
        }
        (self.fit_p, self.fit_x, self.fit_w) = (p, x, w);
        fitted
    }
}

/// Column `k` of the world-frame joint Jacobian as a motion.
#[inline(always)]
fn world_motion(j: &DMatrix<f64>, k: usize) -> Motion {
    let c = j.column(k);
    Motion::new(
        Vector3::new(c[0], c[1], c[2]),
        Vector3::new(c[3], c[4], c[5]),
    )
}
