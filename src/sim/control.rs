//! Controllers: seed 000's intention control with the torque adjustment of eq. 15, and
//! a plain joint PD baseline.
//!
//! Tour:
//! * [`Intention`] — Kawaguchi & Takehara 2018 §1.4–1.5. Two "intention" forces pull
//!   the body toward its target posture (eq. 13, written with the restoring sign):
//!   a force on the spine's upper end `f₁ = −k₁(p − p*) − c₁ṗ` (N, base frame) and a
//!   moment on the head `f₂ = −k₂(θ − θ*) − c₂θ̇` (N·m about the plane's normal). The
//!   inverse model turns them into joint torques by the Jacobian transpose,
//!   `n = J_pᵀ f₁ + J_θᵀ f₂`, restricted to the actuated joints (lumbar, neck): the
//!   torques that exert `f₁`, `f₂` on the spine and head with the reaction on the
//!   pelvis (the root is not actuated; the seat holds it). Eq. 15,
//!   `τ dv/dt = −v − K₃ ∂U/∂v + n(v)`, becomes the first-order lag `τ v̇ = n − v`
//!   with `v` the applied torques as extra state (the seed defines neither `K₃` nor
//!   `U_forward`; `K₃ = 0`). `τ = 0` applies `n` at once (no state).
//! * [`JointPd`] — `M = k_p(θ* − θ) − k_d θ̇ + M_ff` on one joint coordinate (N·m), the
//!   baseline the seed's model is compared with.
//!
//! Targets are fixed in the base frame: the posture at `t = 0` (the seed's subjects
//! "extended their spines to the target posture, and maintained their posture").
//! Evaluation needs the forward kinematics with velocities of the state (placements,
//! subspaces, twists in `data`) and allocates nothing.

use nalgebra::{DVector, Unit, Vector3};

use super::SimError;
use super::forces::JointCoord;
use crate::model::{Data, JointKind, Model};

/// A joint PD controller on one coordinate (revolute, universal or planar joints).
#[derive(Debug, Clone, PartialEq)]
pub struct JointPd {
    pub name: String,
    pub coord: JointCoord,
    /// Proportional gain `k_p` (N·m/rad).
    pub kp: f64,
    /// Derivative gain `k_d` (N·m·s/rad).
    pub kd: f64,
    /// Target angle `θ*` (rad).
    pub target: f64,
    /// Constant feed-forward moment `M_ff` (N·m).
    pub feedforward: f64,
}

impl JointPd {
    /// `M = k_p(θ* − θ) − k_d θ̇ + M_ff` (N·m).
    pub fn moment(&self, theta: f64, rate: f64) -> f64 {
        self.kp * (self.target - theta) - self.kd * rate + self.feedforward
    }
}

/// Seed 000's intention controller with the torque lag of eq. 15.
#[derive(Debug, Clone, PartialEq)]
pub struct Intention {
    /// Body carrying the controlled point (the spine).
    pub point_body: usize,
    /// The point in that body's frame (m): the spine's upper end.
    pub point_local: Vector3<f64>,
    /// Body whose angle is controlled (the head).
    pub angle_body: usize,
    /// Axis of the controlled angle, base frame (the sagittal plane's normal).
    pub axis: Unit<Vector3<f64>>,
    /// A direction fixed in the angle body (its frame) whose angle about `axis` is θ.
    pub angle_ref_local: Vector3<f64>,
    /// Actuated velocity coordinates (the lumbar and neck hinges; for `trunk3` also the
    /// pelvis rotation, the hip moment against the thighs on the seat).
    pub actuated: Vec<usize>,
    /// Gains of eq. 13: `k₁` (N/m), `c₁` (N·s/m), `k₂` (N·m/rad), `c₂` (N·m·s/rad).
    pub k1: f64,
    pub c1: f64,
    pub k2: f64,
    pub c2: f64,
    /// Time constant `τ` of eq. 15 (s); 0 = no lag.
    pub tau: f64,
    /// Target position of the point, base frame (m).
    pub p_target: Vector3<f64>,
    /// Target direction of `angle_ref_local`, base frame (θ* = 0 is this direction).
    pub dir_target: Vector3<f64>,
}

/// The quantities the intention controller feeds back, for tests and tables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntentionState {
    /// Point position and velocity, base frame (m, m/s).
    pub p: Vector3<f64>,
    pub pdot: Vector3<f64>,
    /// Angle from the target direction about the axis (rad) and its rate (rad/s).
    pub theta: f64,
    pub theta_dot: f64,
}

/// A controller of a [`super::SimModel`].
#[derive(Debug, Clone, PartialEq)]
pub enum Controller {
    /// Independent joint PD controllers.
    Pd(Vec<JointPd>),
    /// Seed 000's intention control.
    Intention(Intention),
}

fn bad(what: &str, message: String) -> SimError {
    SimError::BadParameter {
        what: what.into(),
        message,
    }
}

impl Intention {
    /// An intention controller for `model` whose targets are the posture `q0`:
    /// the point `point_local` on `point_body`, the angle of `angle_ref_local` on
    /// `angle_body` about `axis`, torques on the joints named in `actuated`
    /// (one-coordinate joints).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        model: &Model,
        q0: &DVector<f64>,
        point_body: usize,
        point_local: Vector3<f64>,
        angle_body: usize,
        axis: Vector3<f64>,
        angle_ref_local: Vector3<f64>,
        actuated: &[&str],
        gains: [f64; 5],
    ) -> Result<Self, SimError> {
        let what = "intention controller";
        let [k1, c1, k2, c2, tau] = gains;
        if !gains.iter().all(|g| g.is_finite() && *g >= 0.0) {
            return Err(bad(
                what,
                format!("gains k1, c1, k2, c2 and tau must be finite and ≥ 0 (got {gains:?})"),
            ));
        }
        if point_body >= model.nbodies() || angle_body >= model.nbodies() {
            return Err(bad(what, "body index out of range".into()));
        }
        if !(axis.norm() > 0.0 && angle_ref_local.norm() > 0.0) {
            return Err(bad(
                what,
                "axis and reference direction must be non-zero".into(),
            ));
        }
        let mut dofs = Vec::with_capacity(actuated.len());
        for name in actuated {
            let b = model
                .joint_index(name)
                .ok_or_else(|| SimError::UnknownName {
                    what: "joint",
                    name: (*name).into(),
                    model: model.name().into(),
                })?;
            let j = &model.bodies()[b].joint;
            match j.kind {
                JointKind::Revolute { .. } => dofs.push(j.idx_v),
                // The rotation of a planar joint (its third coordinate).
                JointKind::Planar => dofs.push(j.idx_v + 2),
                _ => {
                    return Err(bad(
                        what,
                        format!(
                            "actuated joint '{name}' is {}; only revolute joints and the rotation of planar joints are actuated",
                            j.kind.name()
                        ),
                    ));
                }
            }
        }
        let mut c = Intention {
            point_body,
            point_local,
            angle_body,
            axis: Unit::new_normalize(axis),
            angle_ref_local: angle_ref_local.normalize(),
            actuated: dofs,
            k1,
            c1,
            k2,
            c2,
            tau,
            p_target: Vector3::zeros(),
            dir_target: Vector3::x(),
        };
        let mut data = Data::new(model);
        let zero = DVector::zeros(model.nv());
        crate::kinematics::forward_kinematics_va(model, &mut data, q0, &zero, &zero);
        c.p_target = data.world_m_body[point_body].act_point(&point_local);
        c.dir_target = c.direction(&data);
        Ok(c)
    }

    /// World direction of the reference axis, projected on the plane ⟂ axis.
    fn direction(&self, data: &Data) -> Vector3<f64> {
        let u = data.world_m_body[self.angle_body].rot * self.angle_ref_local;
        let n = self.axis.as_ref();
        u - n * n.dot(&u)
    }

    /// Feedback quantities at the kinematics in `data` (after `forward_kinematics_va`).
    pub fn state(&self, data: &Data) -> IntentionState {
        let x = &data.world_m_body[self.point_body];
        let tw = &data.v_local[self.point_body];
        let p = x.act_point(&self.point_local);
        let pdot = x.rot * tw.point_velocity(&self.point_local);
        let u = self.direction(data);
        let n = self.axis.as_ref();
        let theta = n
            .dot(&self.dir_target.cross(&u))
            .atan2(self.dir_target.dot(&u));
        let w = data.world_m_body[self.angle_body].rot * data.v_local[self.angle_body].ang;
        IntentionState {
            p,
            pdot,
            theta,
            theta_dot: n.dot(&w),
        }
    }

    /// Eq. 13: the force on the point (N) and the moment on the angle body (N·m).
    pub fn intention(&self, s: &IntentionState) -> (Vector3<f64>, f64) {
        let f1 = -self.k1 * (s.p - self.p_target) - self.c1 * s.pdot;
        let f2 = -self.k2 * s.theta - self.c2 * s.theta_dot;
        (f1, f2)
    }

    /// The inverse model: `n = J_pᵀ f₁ + J_θᵀ f₂` on the actuated coordinates, written
    /// into `n` (one entry per actuated coordinate, N·m).
    pub fn inverse_model(&self, model: &Model, data: &Data, n: &mut [f64]) {
        let s = self.state(data);
        let (f1, f2) = self.intention(&s);
        let moment = self.axis.as_ref() * f2;
        for (slot, &k) in n.iter_mut().zip(&self.actuated) {
            let b = model.body_of_dof(k);
            let j = &model.bodies()[b].joint;
            let col = data.world_m_body[b].act_motion(&data.subspace[b][k - j.idx_v]);
            let mut g = 0.0;
            if model.is_ancestor(b, self.point_body) {
                g += (col.lin + col.ang.cross(&s.p)).dot(&f1);
            }
            if model.is_ancestor(b, self.angle_body) {
                g += col.ang.dot(&moment);
            }
            *slot = g;
        }
    }
}

impl Controller {
    /// Number of controller states (the lagged torques of eq. 15).
    pub fn n_state(&self) -> usize {
        match self {
            Controller::Intention(c) if c.tau > 0.0 => c.actuated.len(),
            _ => 0,
        }
    }

    /// Check the PD parameters against `model`.
    pub fn validate(&self, model: &Model) -> Result<(), SimError> {
        if let Controller::Pd(pds) = self {
            for p in pds {
                let ok = [p.kp, p.kd].iter().all(|x| x.is_finite() && *x >= 0.0)
                    && p.target.is_finite()
                    && p.feedforward.is_finite();
                if !ok {
                    return Err(bad(
                        &format!("pd controller '{}'", p.name),
                        "kp, kd must be ≥ 0 and target, feedforward finite".into(),
                    ));
                }
                let kind = model.bodies()[p.coord.body].joint.kind;
                if matches!(
                    kind,
                    JointKind::Spherical | JointKind::Free | JointKind::Fixed
                ) {
                    return Err(bad(
                        &format!("pd controller '{}'", p.name),
                        format!(
                            "acts on revolute, universal or planar coordinates, not {}",
                            kind.name()
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Initial controller state at the kinematics in `data`: the lagged torques start
    /// at the inverse model's output (zero at the target posture at rest).
    pub fn initial_state(&self, model: &Model, data: &Data, z: &mut [f64]) {
        if let Controller::Intention(c) = self {
            if c.tau > 0.0 {
                c.inverse_model(model, data, z);
            }
        }
    }

    /// Add the actuator generalised forces to `tau` (nv) and write the state rates to
    /// `zdot`, at state `(q, v, z)` whose kinematics are in `data`. `scratch` holds one
    /// entry per actuated coordinate.
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate(
        &self,
        model: &Model,
        data: &Data,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        tau: &mut DVector<f64>,
        zdot: &mut [f64],
        scratch: &mut [f64],
    ) {
        match self {
            Controller::Pd(pds) => {
                for p in pds {
                    let j = &model.bodies()[p.coord.body].joint;
                    let (th, rate) = (q[j.idx_q + p.coord.axis], v[j.idx_v + p.coord.axis]);
                    tau[j.idx_v + p.coord.axis] += p.moment(th, rate);
                }
            }
            Controller::Intention(c) => {
                c.inverse_model(model, data, scratch);
                if c.tau > 0.0 {
                    for (i, &k) in c.actuated.iter().enumerate() {
                        tau[k] += z[i];
                        zdot[i] = (scratch[i] - z[i]) / c.tau;
                    }
                } else {
                    for (i, &k) in c.actuated.iter().enumerate() {
                        tau[k] += scratch[i];
                    }
                }
            }
        }
    }

    /// Number of actuated coordinates (size of the scratch `evaluate` needs).
    pub fn n_actuated(&self) -> usize {
        match self {
            Controller::Pd(p) => p.len(),
            Controller::Intention(c) => c.actuated.len(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::forward_kinematics_va;
    use crate::model::builtin::{Subject, trunk3};

    fn spine_head(model: &Model, q0: &DVector<f64>, gains: [f64; 5]) -> Intention {
        let spine = model.body_index("spine").unwrap();
        let head = model.body_index("head").unwrap();
        let neck_at = model.bodies()[head].joint.placement.trans;
        Intention::new(
            model,
            q0,
            spine,
            neck_at,
            head,
            -Vector3::y(),
            Vector3::y(),
            &["lumbar", "neck"],
            gains,
        )
        .unwrap()
    }

    fn kin(model: &Model, q: &DVector<f64>, v: &DVector<f64>) -> Data {
        let mut d = Data::new(model);
        forward_kinematics_va(model, &mut d, q, v, &DVector::zeros(model.nv()));
        d
    }

    /// Eq. 13 with the restoring sign, and the inverse model equal to the virtual work
    /// of the intention force and moment, `n_k = f₁·∂p/∂q_k + f₂ ∂θ/∂q_k`
    /// (central differences on the actuated hinges).
    #[test]
    fn intention_forces_follow_eq_13_and_the_jacobian_transpose() {
        let model = trunk3(&Subject::default()).unwrap();
        let q0 = model.neutral();
        let c = spine_head(&model, &q0, [545.2, 146.1, 44.3, 9.9, 1.5]);
        // Target = the posture it was built at.
        let s0 = c.state(&kin(&model, &q0, &DVector::zeros(5)));
        assert!(s0.theta.abs() < 1e-15 && (s0.p - c.p_target).norm() < 1e-15);
        let q = DVector::from_vec(vec![0.03, -0.01, 0.12, -0.2, 0.15]);
        let v = DVector::from_vec(vec![0.2, 0.05, -0.4, 0.7, -0.3]);
        let d = kin(&model, &q, &v);
        let s = c.state(&d);
        let (f1, f2) = c.intention(&s);
        assert!((f1 - (-545.2 * (s.p - c.p_target) - 146.1 * s.pdot)).norm() < 1e-12);
        assert!((f2 - (-44.3 * s.theta - 9.9 * s.theta_dot)).abs() < 1e-12);
        // Planar chain: the head angle is the sum of the pelvis, lumbar and neck angles
        // (about −y, i.e. positive backward), its rate the sum of their rates.
        assert!((s.theta - (0.12 - 0.2 + 0.15)).abs() < 1e-12);
        assert!((s.theta_dot - (-0.4 + 0.7 - 0.3)).abs() < 1e-12);
        let mut n = [0.0; 2];
        c.inverse_model(&model, &d, &mut n);
        let zero = DVector::zeros(5);
        for (i, &k) in c.actuated.iter().enumerate() {
            let h = 1e-6;
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[k] += h;
            qm[k] -= h;
            let (sp, sm) = (
                c.state(&kin(&model, &qp, &zero)),
                c.state(&kin(&model, &qm, &zero)),
            );
            let work = f1.dot(&(sp.p - sm.p)) / (2.0 * h) + f2 * (sp.theta - sm.theta) / (2.0 * h);
            assert!(
                (n[i] - work).abs() < 1e-6 * (1.0 + work.abs()),
                "dof {k}: {} vs {work}",
                n[i]
            );
        }
    }

    /// Eq. 15 with K₃ = 0: the applied torque is the state, its rate `(n − v)/τ`; with
    /// τ = 0 the inverse model's torque is applied directly.
    #[test]
    fn torque_adjustment_is_a_first_order_lag() {
        let model = trunk3(&Subject::default()).unwrap();
        let q0 = model.neutral();
        let q = DVector::from_vec(vec![0.0, 0.0, 0.05, -0.1, 0.2]);
        let v = DVector::from_vec(vec![0.1, 0.0, 0.2, -0.3, 0.1]);
        let d = kin(&model, &q, &v);
        let lag = Controller::Intention(spine_head(&model, &q0, [500.0, 100.0, 40.0, 10.0, 0.8]));
        let Controller::Intention(c) = &lag else {
            unreachable!()
        };
        assert_eq!(lag.n_state(), 2);
        let mut n = [0.0; 2];
        c.inverse_model(&model, &d, &mut n);
        let z = [3.0, -1.5];
        let (mut tau, mut zdot, mut scratch) = (DVector::zeros(5), [0.0; 2], [0.0; 2]);
        lag.evaluate(
            &model,
            &d,
            q.as_slice(),
            v.as_slice(),
            &z,
            &mut tau,
            &mut zdot,
            &mut scratch,
        );
        for i in 0..2 {
            let k = c.actuated[i];
            assert_eq!(tau[k], z[i]);
            assert!((zdot[i] - (n[i] - z[i]) / 0.8).abs() < 1e-12);
        }
        assert_eq!(
            tau.rows(0, 3).amax(),
            0.0,
            "the pelvis (root) is not actuated"
        );
        let direct = Controller::Intention(Intention {
            tau: 0.0,
            ..c.clone()
        });
        assert_eq!(direct.n_state(), 0);
        tau.fill(0.0);
        direct.evaluate(
            &model,
            &d,
            q.as_slice(),
            v.as_slice(),
            &[],
            &mut tau,
            &mut [],
            &mut scratch,
        );
        assert_eq!((tau[c.actuated[0]], tau[c.actuated[1]]), (n[0], n[1]));
        // Initial state: the inverse model's output; zero at the target at rest.
        let mut z0 = [1.0; 2];
        lag.initial_state(&model, &kin(&model, &q0, &DVector::zeros(5)), &mut z0);
        assert_eq!(z0, [0.0, 0.0]);
        // Bad gains and unknown joints are errors naming them.
        let spine = model.body_index("spine").unwrap();
        let e = Intention::new(
            &model,
            &q0,
            spine,
            Vector3::zeros(),
            spine,
            Vector3::z(),
            Vector3::y(),
            &["lumbar"],
            [1.0, -1.0, 0.0, 0.0, 0.0],
        )
        .unwrap_err();
        assert!(e.to_string().contains("gains"), "{e}");
        let e = Intention::new(
            &model,
            &q0,
            spine,
            Vector3::zeros(),
            spine,
            Vector3::z(),
            Vector3::y(),
            &["knee"],
            [1.0; 5],
        )
        .unwrap_err();
        assert!(e.to_string().contains("knee"), "{e}");
        let e = Intention::new(
            &model,
            &q0,
            spine,
            Vector3::zeros(),
            spine,
            Vector3::z(),
            Vector3::y(),
            &["seat_plane"],
            [1.0; 5],
        )
        .unwrap();
        assert_eq!(
            e.actuated,
            [2],
            "a planar joint is actuated in its rotation"
        );
    }

    #[test]
    fn joint_pd_follows_its_formula() {
        let pd = JointPd {
            name: "p".into(),
            coord: JointCoord { body: 0, axis: 0 },
            kp: 20.0,
            kd: 3.0,
            target: 0.4,
            feedforward: 1.5,
        };
        assert!((pd.moment(0.1, -0.2) - (20.0 * 0.3 + 0.6 + 1.5)).abs() < 1e-12);
    }
}
