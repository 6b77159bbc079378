//! A Hill-type line muscle (seed 003 eq. 6): a contractile element in parallel with a
//! linear elastic element, acting along the straight line from an origin point on one
//! body to an insertion point on another.
//!
//! `f = α F_max f_l(l) f_v(v) + f_PE`, with
//! * force–length `f_l(l) = exp(−((l/l₀ − 1)/w)²)` (peak 1 at the optimal length `l₀`),
//! * force–velocity `f_v` = [`super::mtg::hill_velocity`] of the shortening speed
//!   `−v/v_max` (`v = l̇`, positive = lengthening; `f_v(0) = 1`),
//! * parallel elastic `f_PE = k (l − l₀)` for `l > l₀`, 0 when slack (a parallel
//!   fibre does not push; the seed writes `k(l − l₀)` without saying so).
//!
//! The tension `f ≥ 0` pulls origin and insertion toward each other: force `f u` on
//! the origin body at the origin, `−f u` on the insertion body at the insertion,
//! `u` the unit vector from origin to insertion. Its generalised force is
//! `−f ∂l/∂q` (virtual work), which the unit test checks on the passenger's elbow.

use nalgebra::Vector3;

use super::super::SimError;
use super::mtg::hill_velocity;
use crate::dynamics::ExternalWrench;
use crate::kinematics::{frame_position_world, frame_velocity_world};
use crate::model::{Data, Model};
use crate::spatial::Force;

/// Parameters of a line muscle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MuscleParams {
    /// Maximum isometric force `F_max` (N).
    pub f_max: f64,
    /// Optimal length `l₀` (m) and width `w` (–) of the force–length curve.
    pub l_opt: f64,
    pub width: f64,
    /// Maximum shortening speed `v_max` (m/s).
    pub v_max: f64,
    /// Hill curvature `κ` and eccentric plateau `f_ecc` (as for MTGs).
    pub curvature: f64,
    pub eccentric: f64,
    /// Parallel-elastic stiffness `k` (N/m).
    pub k_pe: f64,
}

impl MuscleParams {
    /// Check: finite, `F_max, l₀, w, v_max, κ > 0`, `f_ecc > 1`, `k ≥ 0`.
    pub fn validate(&self, name: &str) -> Result<(), SimError> {
        let p = [
            self.f_max,
            self.l_opt,
            self.width,
            self.v_max,
            self.curvature,
        ];
        let ok = p.iter().all(|x| x.is_finite() && *x > 0.0)
            && self.eccentric.is_finite()
            && self.eccentric > 1.0
            && self.k_pe.is_finite()
            && self.k_pe >= 0.0;
        if ok {
            Ok(())
        } else {
            Err(SimError::BadParameter {
                what: format!("muscle '{name}'"),
                message: "needs f_max, l_opt, width, v_max, curvature > 0, eccentric > 1, k_pe ≥ 0 (finite)".into(),
            })
        }
    }

    /// `f_l(l)` (–).
    pub fn force_length(&self, l: f64) -> f64 {
        (-((l / self.l_opt - 1.0) / self.width).powi(2)).exp()
    }

    /// `f_v(v)` (–), `v = l̇` (m/s, positive = lengthening).
    pub fn force_velocity(&self, v: f64) -> f64 {
        hill_velocity(-v / self.v_max, self.curvature, self.eccentric)
    }

    /// Parallel-elastic force (N).
    pub fn passive(&self, l: f64) -> f64 {
        (self.k_pe * (l - self.l_opt)).max(0.0)
    }

    /// `(f_CC, f_PE)` (N) at activation `α`, length `l`, lengthening speed `v`.
    pub fn force(&self, alpha: f64, l: f64, v: f64) -> (f64, f64) {
        (
            alpha * self.f_max * self.force_length(l) * self.force_velocity(v),
            self.passive(l),
        )
    }
}

/// A line muscle from frame `origin` to frame `insertion` (model frame indices).
#[derive(Debug, Clone, PartialEq)]
pub struct LineMuscle {
    pub name: String,
    pub origin: usize,
    pub insertion: usize,
    pub params: MuscleParams,
}

/// The state of a line muscle at some kinematics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MuscleState {
    /// Length (m) and lengthening speed (m/s).
    pub length: f64,
    pub speed: f64,
    /// Unit vector from origin to insertion (base frame).
    pub direction: Vector3<f64>,
    pub origin: Vector3<f64>,
    pub insertion: Vector3<f64>,
}

impl LineMuscle {
    /// Length, speed and line of action at the kinematics in `data` (after
    /// [`crate::kinematics::forward_kinematics_va`]).
    pub fn state(&self, model: &Model, data: &Data) -> MuscleState {
        let (po, pi) = (
            frame_position_world(model, data, self.origin),
            frame_position_world(model, data, self.insertion),
        );
        let (vo, vi) = (
            frame_velocity_world(model, data, self.origin),
            frame_velocity_world(model, data, self.insertion),
        );
        let d = pi - po;
        let l = d.norm();
        let u = d / l;
        MuscleState {
            length: l,
            speed: u.dot(&(vi - vo)),
            direction: u,
            origin: po,
            insertion: pi,
        }
    }

    /// Tension `f` (N) at activation `alpha` and the two wrenches it applies, pushed
    /// onto `ext`.
    pub fn apply(
        &self,
        model: &Model,
        data: &Data,
        alpha: f64,
        ext: &mut Vec<ExternalWrench>,
    ) -> f64 {
        let (cc, pe) = self.apply_state(model, &self.state(model, data), alpha, ext);
        (cc + pe).max(0.0)
    }

    /// [`Self::apply`] at an already computed state `s`; returns the contractile and
    /// passive forces `(f_CE, f_PE)` (N).
    pub fn apply_state(
        &self,
        model: &Model,
        s: &MuscleState,
        alpha: f64,
        ext: &mut Vec<ExternalWrench>,
    ) -> (f64, f64) {
        let (cc, pe) = self.params.force(alpha, s.length, s.speed);
        let f = (cc + pe).max(0.0);
        let fu = s.direction * f;
        ext.push(ExternalWrench {
            body: model.frames()[self.origin].body,
            wrench_world: Force::at_point(fu, &s.origin, Vector3::zeros()),
        });
        ext.push(ExternalWrench {
            body: model.frames()[self.insertion].body,
            wrench_world: Force::at_point(-fu, &s.insertion, Vector3::zeros()),
        });
        (cc, pe)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{forward_kinematics, forward_kinematics_va};
    use crate::model::builtin::{THUMS_AM50, passenger40, passenger40_stance};
    use crate::model::file::{FrameEntry, ModelFile};

    fn biceps() -> MuscleParams {
        MuscleParams {
            f_max: 800.0,
            l_opt: 0.30,
            width: 0.45,
            v_max: 3.0,
            curvature: 0.25,
            eccentric: 1.5,
            k_pe: 2000.0,
        }
    }

    #[test]
    fn hill_muscle_curves_equal_eq_6_and_peak_at_the_optimal_length() {
        let p = biceps();
        p.validate("biceps").unwrap();
        assert_eq!(p.force_length(0.30), 1.0);
        for l in [0.2, 0.27, 0.3 - 1e-6, 0.3 + 1e-6, 0.33, 0.4] {
            assert!(p.force_length(l) < 1.0);
            let e = (-((l / 0.3 - 1.0) / 0.45f64).powi(2)).exp();
            assert!((p.force_length(l) - e).abs() < 1e-15);
        }
        assert_eq!(p.force_velocity(0.0), 1.0);
        assert_eq!(p.force_velocity(-3.0), 0.0);
        assert!(p.force_velocity(0.5) > 1.0 && p.force_velocity(-0.5) < 1.0);
        assert_eq!(p.passive(0.29), 0.0);
        assert!((p.passive(0.32) - 2000.0 * 0.02).abs() < 1e-12);
        let (cc, pe) = p.force(0.3, 0.32, -0.6);
        let e = 0.3 * 800.0 * p.force_length(0.32) * super::hill_velocity(0.2, 0.25, 1.5);
        assert!((cc - e).abs() < 1e-12 && (pe - 40.0).abs() < 1e-12);
        assert!(
            MuscleParams {
                l_opt: 0.0,
                ..biceps()
            }
            .validate("x")
            .is_err()
        );
    }

    #[test]
    fn line_muscle_generalised_force_is_minus_tension_times_dl_dq() {
        // A flexor from the front of the upper arm to the front of the forearm.
        let m = passenger40(&THUMS_AM50).unwrap();
        let mut file = ModelFile::from_model(&m);
        for (name, body, p) in [
            ("bic_o", "upperarm_r", [0.03, 0.0, -0.05]),
            ("bic_i", "forearm_r", [0.02, 0.0, -0.05]),
        ] {
            file.frames.push(FrameEntry {
                name: name.into(),
                body: body.into(),
                position: p,
                rotation: None,
                kind: crate::model::FrameKind::Point,
            });
        }
        let m = file.build("test").unwrap();
        let mus = LineMuscle {
            name: "biceps".into(),
            origin: m.frame_index("bic_o").unwrap(),
            insertion: m.frame_index("bic_i").unwrap(),
            params: biceps(),
        };
        let q = passenger40_stance(&m, &THUMS_AM50).unwrap();
        let el = m.joint_index("elbow_r").unwrap();
        let iq = m.bodies()[el].joint.idx_q;
        let mut d = Data::new(&m);
        let v = nalgebra::DVector::zeros(m.nv());
        forward_kinematics_va(&m, &mut d, &q, &v, &v);
        let mut ext = Vec::new();
        let f = mus.apply(&m, &d, 0.5, &mut ext);
        assert!(f > 100.0);
        // Elbow torque of the wrench on the forearm about the elbow axis (world).
        let x = &d.world_m_body[el];
        let axis = x.rot * Vector3::new(0.0, -1.0, 0.0);
        let w = ext.iter().find(|e| e.body == el).unwrap().wrench_world;
        let tau = axis.dot(&(w.n - x.trans.cross(&w.f)));
        let len = |qe: f64| {
            let mut qq = q.clone();
            qq[iq] = qe;
            let mut dd = Data::new(&m);
            forward_kinematics(&m, &mut dd, &qq);
            (frame_position_world(&m, &dd, mus.insertion)
                - frame_position_world(&m, &dd, mus.origin))
            .norm()
        };
        let h = 1e-6;
        let dl = (len(q[iq] + h) - len(q[iq] - h)) / (2.0 * h);
        assert!(dl < 0.0, "a flexor shortens as the elbow flexes");
        assert!(
            (tau + f * dl).abs() < 1e-6 * f,
            "τ {tau} vs −f dl/dθ {}",
            -f * dl
        );
    }
}
