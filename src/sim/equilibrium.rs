//! Static equilibrium of a simulation model with the base at rest: the configuration
//! `q*` near a starting posture at which `v̇(q*, v = 0) = 0` (gravity balanced by the
//! joint elements and the contacts).
//!
//! Newton's method in the chart `q = q_k ⊕ δ`: the residual is the acceleration
//! `r(δ) = v̇(q_k ⊕ δ, 0)` (1/s², m/s²), its Jacobian `∂r/∂δ` by central differences
//! (step 1e-7), the step `Δ = −J⁻¹r` halved until `‖r‖∞` decreases (at most 30
//! halvings), then `q_{k+1} = q_k ⊕ Δ`. Converged when `‖r‖∞ < tol`. The
//! linearisation of [`super::response`] is taken about this `q*`, and a sweep that
//! starts from it has no settling transient.

use nalgebra::DVector;

use super::{SimData, SimError, SimModel};

/// A static equilibrium found by [`static_equilibrium`].
#[derive(Debug, Clone, PartialEq)]
pub struct Equilibrium {
    /// Configuration at equilibrium.
    pub q: DVector<f64>,
    /// `‖v̇‖∞` there (1/s² or m/s² by DOF).
    pub residual: f64,
    /// Newton iterations.
    pub iterations: usize,
}

/// Residual tolerance `‖v̇‖∞` of [`static_equilibrium`].
pub const EQUILIBRIUM_TOL: f64 = 1e-9;

fn residual(
    sim: &SimModel,
    sd: &mut SimData,
    q: &DVector<f64>,
    zero: &DVector<f64>,
    out: &mut DVector<f64>,
) -> Result<(), SimError> {
    sim.eval_with_base(sd, 0.0, q, zero, None, &nalgebra::Vector3::zeros())?;
    out.copy_from(&sd.data.ddq);
    Ok(())
}

/// The static equilibrium nearest (by Newton's method) to `q_start`, base at rest,
/// no controller torques. Errors when a contact blows up on the way or Newton does
/// not converge in 50 iterations.
pub fn static_equilibrium(
    sim: &SimModel,
    sd: &mut SimData,
    q_start: &DVector<f64>,
) -> Result<Equilibrium, SimError> {
    let m = sim.model();
    let nv = m.nv();
    let zero = DVector::zeros(nv);
    let mut q = q_start.clone();
    let mut r = DVector::zeros(nv);
    residual(sim, sd, &q, &zero, &mut r)?;
    let (mut rp, mut rm) = (DVector::zeros(nv), DVector::zeros(nv));
    let mut jac = nalgebra::DMatrix::zeros(nv, nv);
    let eps = 1e-7;
    for it in 0..50 {
        let norm = r.amax();
        if norm < EQUILIBRIUM_TOL {
            return Ok(Equilibrium {
                q,
                residual: norm,
                iterations: it,
            });
        }
        let mut d = DVector::zeros(nv);
        for k in 0..nv {
            d[k] = eps;
            residual(sim, sd, &m.integrate(&q, &d, 1.0), &zero, &mut rp)?;
            d[k] = -eps;
            residual(sim, sd, &m.integrate(&q, &d, 1.0), &zero, &mut rm)?;
            d[k] = 0.0;
            jac.set_column(k, &((&rp - &rm) / (2.0 * eps)));
        }
        let step = jac
            .clone()
            .lu()
            .solve(&(-&r))
            .ok_or_else(|| SimError::BadParameter {
                what: "static equilibrium".into(),
                message: format!(
                    "the stiffness is singular at iteration {it} (a DOF without spring or contact)"
                ),
            })?;
        let mut s = 1.0;
        let mut accepted = false;
        for _ in 0..30 {
            let mut qn = m.integrate(&q, &(&step * s), 1.0);
            m.normalize(&mut qn);
            if residual(sim, sd, &qn, &zero, &mut rp).is_ok() && rp.amax() < norm {
                q = qn;
                r.copy_from(&rp);
                accepted = true;
                break;
            }
            s *= 0.5;
        }
        if !accepted {
            break;
        }
    }
    Err(SimError::BadParameter {
        what: "static equilibrium".into(),
        message: format!(
            "Newton's method did not reach ‖v̇‖∞ < {EQUILIBRIUM_TOL:e} (last {:.3e}); check that every contact carries load and every DOF has a spring",
            r.amax()
        ),
    })
}

#[cfg(test)]
mod tests {
    use nalgebra::{DVector, Matrix3, Vector3};

    use super::*;
    use crate::model::{FrameKind, JointKind, ModelBuilder};
    use crate::sim::ContactKind;
    use crate::spatial::{Inertia, Transform};

    /// A block on a Hertzian seat point sinks to `d = (m g / k)^(1/e)`; started 1 cm
    /// above it, Newton lands there.
    #[test]
    fn block_on_a_hertz_seat_sinks_to_the_analytic_depth() {
        let (mass, k, e) = (60.0, 8.0e4, 1.5);
        let plane = Transform::new(
            *nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2)
                .matrix(),
            Vector3::zeros(),
        );
        let mut b = ModelBuilder::new("block");
        b.body(
            "block",
            None,
            "slide",
            JointKind::Planar,
            plane,
            Inertia::new(mass, Vector3::zeros(), Matrix3::identity() * 0.5),
        );
        b.frame("bottom", "block", Transform::IDENTITY, FrameKind::Contact);
        let mut sim = SimModel::new(b.build().unwrap());
        let seat = ContactKind::Seat {
            stiffness: k,
            exponent: e,
            damping: 100.0,
            tangential_stiffness: 1000.0,
            tangential_damping: 10.0,
        };
        sim.add_contact("bottom", Vector3::zeros(), Vector3::z(), seat, 0.1)
            .unwrap();
        // Planar joint in the x-z plane: q = (x, z, θ); the rotation needs a spring.
        sim.add_element(
            "tilt",
            "slide",
            2,
            crate::sim::JointLaw::SpringDamper {
                stiffness: 50.0,
                damping: 1.0,
                neutral: 0.0,
            },
        )
        .unwrap();
        let mut sd = sim.new_data();
        let q0 = DVector::from_vec(vec![0.0, -0.001, 0.0]);
        let eq = static_equilibrium(&sim, &mut sd, &q0).unwrap();
        let depth = (mass * 9.81 / k).powf(1.0 / e);
        assert!(eq.residual < EQUILIBRIUM_TOL);
        assert!((eq.q[1] + depth).abs() < 1e-9, "{} vs {}", eq.q[1], -depth);
        assert!(eq.q[0].abs() < 1e-12 && eq.q[2].abs() < 1e-12);
    }
}
