//! Actuators of the standing passenger (seed 003 §2.2): muscle torque generators,
//! motors, Hill-type line muscles, and the bounds of activation dynamics.
//!
//! Tour:
//! * [`mtg`] — eq. 7: `τ = τ_max(α f_a(θ) f_v(ω) + f_p(θ)(1 − β ω/ω_max))` on one
//!   joint coordinate in one direction, and eq. 8's motor `τ = α τ_max`.
//! * [`muscle`] — eq. 6: `f = α F_max f_l(l) f_v(v) + k(l − l₀)` along a line from
//!   origin to insertion, applied as a pair of point forces.
//! * [`activation`] — eq. 20: `−u/T_d ≤ u̇ ≤ (1 − u)/T_a`.
//! * [`ActuatorSet`] — a model's actuators, two opposing ones per actuated coordinate
//!   (the seed: "2 motors actuate 1 DoF"), evaluated at the kinematics in `Data` for an
//!   activation vector `α` (one entry per actuator, order of [`ActuatorSet::names`]).
//!   [`ActuatorSet::passenger40`] is a layout after the seed's on `passenger40` (the seed
//!   has 8 MTGs and 29 line muscles per arm; docs/methods/sim.md): MTGs on the
//!   legs, trunk and neck, motors on the shoulders, forearm rotation, wrists and the
//!   free elbow, two line muscles (flexor, extensor) on the holding elbow.
//!
//! Coordinates are those of [`super::JointElement`]: a revolute or universal joint's
//! angle, or a component of a spherical joint's rotation vector `φ = log q` with rate
//! `(J_r⁻¹(φ) ω)[axis]` and generalised force `J_r⁻ᵀ e_axis τ` (exact virtual work).
//! Nothing here allocates per evaluation.

pub mod activation;
pub mod mtg;
pub mod muscle;
mod passenger;

pub use activation::ActivationBounds;
pub use mtg::{MtgParams, hill_velocity};
pub use muscle::{LineMuscle, MuscleParams, MuscleState};

use nalgebra::{DVector, Vector3};

use super::SimError;
use super::forces::{JointCoord, spherical_force_direction};
use super::lie::right_jacobian_inverse;
use crate::dynamics::ExternalWrench;
use crate::model::{Data, JointKind, Model, quat_from_slice};
use crate::spatial::so3;

/// What drives a coordinate actuator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CoordLaw {
    /// Muscle torque generator (eq. 7).
    Mtg(MtgParams),
    /// Torque source `α τ_max` (eq. 8), `τ_max` in N·m.
    Motor { tau_max: f64 },
}

/// An actuator on one joint coordinate in direction `sign` (±1).
#[derive(Debug, Clone, PartialEq)]
pub struct CoordActuator {
    pub name: String,
    pub coord: JointCoord,
    pub sign: f64,
    pub law: CoordLaw,
}

/// The output of one actuator at one evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ActuatorOutput {
    /// Active torque (N·m) or tension (N), a magnitude ≥ 0 in the actuator's direction.
    pub active: f64,
    /// Passive torque (N·m) or parallel-elastic force (N).
    pub passive: f64,
}

/// A model's actuators: coordinate actuators first, then line muscles.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ActuatorSet {
    pub coord: Vec<CoordActuator>,
    pub muscles: Vec<LineMuscle>,
}

/// `(θ, θ̇)` of coordinate `c` at `(q, v)` and, for spherical joints, the generalised
/// force direction of a unit moment on it (`J_r⁻ᵀ e_axis`).
pub fn coordinate(
    model: &Model,
    c: &JointCoord,
    q: &[f64],
    v: &[f64],
) -> (f64, f64, Option<Vector3<f64>>) {
    let j = &model.bodies()[c.body].joint;
    match j.kind {
        JointKind::Spherical => {
            let phi = so3::log3_quat(&quat_from_slice(&q[j.idx_q..j.idx_q + 4]));
            let jr = right_jacobian_inverse(&phi);
            let w = Vector3::new(v[j.idx_v], v[j.idx_v + 1], v[j.idx_v + 2]);
            let rate = (jr * w)[c.axis];
            (
                phi[c.axis],
                rate,
                Some(spherical_force_direction(&jr, c.axis)),
            )
        }
        _ => (q[j.idx_q + c.axis], v[j.idx_v + c.axis], None),
    }
}

/// Add moment `m` (N·m) on coordinate `c` to the generalised forces `tau`.
pub fn add_moment(
    model: &Model,
    c: &JointCoord,
    dir: Option<Vector3<f64>>,
    m: f64,
    tau: &mut DVector<f64>,
) {
    let j = &model.bodies()[c.body].joint;
    match dir {
        Some(d) => {
            for i in 0..3 {
                tau[j.idx_v + i] += d[i] * m;
            }
        }
        None => tau[j.idx_v + c.axis] += m,
    }
}

impl ActuatorSet {
    /// Number of actuators `N_a` (the length of an activation vector).
    pub fn len(&self) -> usize {
        self.coord.len() + self.muscles.len()
    }

    /// Whether there are no actuators.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Actuator names in activation order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.coord
            .iter()
            .map(|a| a.name.as_str())
            .chain(self.muscles.iter().map(|m| m.name.as_str()))
    }

    /// Check every actuator's parameters and coordinates against `model`.
    pub fn validate(&self, model: &Model) -> Result<(), SimError> {
        for a in &self.coord {
            let j = &model.bodies()[a.coord.body].joint;
            if a.coord.axis >= j.nv() || matches!(j.kind, JointKind::Free | JointKind::Fixed) {
                return Err(SimError::BadParameter {
                    what: format!("actuator '{}'", a.name),
                    message: format!("coordinate {} of a {} joint", a.coord.axis, j.kind.name()),
                });
            }
            if a.sign.abs() != 1.0 {
                return Err(SimError::BadParameter {
                    what: format!("actuator '{}'", a.name),
                    message: "sign must be +1 or −1".into(),
                });
            }
            match a.law {
                CoordLaw::Mtg(p) => p.validate(&a.name)?,
                CoordLaw::Motor { tau_max } => {
                    if !(tau_max.is_finite() && tau_max > 0.0) {
                        return Err(SimError::BadParameter {
                            what: format!("motor '{}'", a.name),
                            message: "tau_max must be > 0".into(),
                        });
                    }
                }
            }
        }
        for m in &self.muscles {
            m.params.validate(&m.name)?;
        }
        Ok(())
    }

    /// Evaluate all actuators at activations `alpha` (`len()` entries in `[0, 1]`) and
    /// the kinematics with velocities in `data` (and `q`, `v`): adds the coordinate
    /// actuators' generalised forces to `tau`, pushes the muscles' point forces onto
    /// `ext`, writes each actuator's output to `out` (`len()` entries).
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate(
        &self,
        model: &Model,
        data: &Data,
        q: &[f64],
        v: &[f64],
        alpha: &[f64],
        tau: &mut DVector<f64>,
        ext: &mut Vec<ExternalWrench>,
        out: &mut [ActuatorOutput],
    ) {
        for (k, a) in self.coord.iter().enumerate() {
            let (th, rate, dir) = coordinate(model, &a.coord, q, v);
            let (act, pas) = match a.law {
                CoordLaw::Mtg(p) => p.torque(alpha[k], th, rate, a.sign),
                CoordLaw::Motor { tau_max } => (alpha[k] * tau_max, 0.0),
            };
            out[k] = ActuatorOutput {
                active: act,
                passive: pas,
            };
            add_moment(model, &a.coord, dir, a.sign * (act + pas), tau);
        }
        let n = self.coord.len();
        for (i, m) in self.muscles.iter().enumerate() {
            let s = m.state(model, data);
            let (cc, pe) = m.apply_state(model, &s, alpha[n + i], ext);
            out[n + i] = ActuatorOutput {
                active: cc,
                passive: pe,
            };
        }
    }
}
