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
            let qn = m.integrate(&q, &(&step * s), 1.0);
            if residual(sim, sd, &qn, &zero, &mut rp).is_ok() && rp.amax() < norm {
                q = qn;
                let mut qn = q.clone();
                m.normalize(&mut qn);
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
