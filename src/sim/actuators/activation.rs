//! Activation dynamics bounds (seed 003 eq. 20, after Winters): with activation time
//! constant `T_a` and deactivation time constant `T_d` (s), an activation `u ∈ [0, 1]`
//! may change at most as fast as
//!
//! `−u/T_d ≤ u̇ ≤ (1 − u)/T_a`.
//!
//! In the optimal control problem these are linear constraints on the control grid;
//! in forward simulation [`ActivationBounds::step`] moves an activation toward a
//! requested one within them. An explicit Euler step with `Δt ≤ min(T_a, T_d)` keeps
//! `u` in `[0, 1]`: `u + Δt(1 − u)/T_a ≤ 1` and `u − Δt u/T_d ≥ 0` (tested).

use super::super::SimError;

/// `T_a`, `T_d` of eq. 20 (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActivationBounds {
    pub t_act: f64,
    pub t_deact: f64,
}

impl Default for ActivationBounds {
    /// `T_a = 15 ms`, `T_d = 50 ms` (Winters & Stark; the seed does not print its values).
    fn default() -> Self {
        ActivationBounds {
            t_act: 0.015,
            t_deact: 0.050,
        }
    }
}

impl ActivationBounds {
    /// Check `T_a, T_d > 0` and finite.
    pub fn validate(&self) -> Result<(), SimError> {
        if [self.t_act, self.t_deact]
            .iter()
            .all(|t| t.is_finite() && *t > 0.0)
        {
            Ok(())
        } else {
            Err(SimError::BadParameter {
                what: "activation dynamics".into(),
                message: "T_a and T_d must be > 0 and finite".into(),
            })
        }
    }

    /// `(u̇_min, u̇_max) = (−u/T_d, (1 − u)/T_a)` (1/s).
    pub fn rate_bounds(&self, u: f64) -> (f64, f64) {
        (-u / self.t_deact, (1.0 - u) / self.t_act)
    }

    /// Whether `u̇` satisfies eq. 20 at `u` (within `tol`, 1/s).
    pub fn admits(&self, u: f64, udot: f64, tol: f64) -> bool {
        let (lo, hi) = self.rate_bounds(u);
        udot >= lo - tol && udot <= hi + tol
    }

    /// One explicit step of length `dt` (s) from `u` toward `target`: the rate
    /// `(target − u)/dt` clamped to eq. 20's bounds.
    pub fn step(&self, u: f64, target: f64, dt: f64) -> f64 {
        // An activation stays in [0, 1] (above T_d/(T_d − T_a) the bounds would cross).
        let u = if u.is_nan() { 0.0 } else { u.clamp(0.0, 1.0) };
        if !(dt > 0.0) || target.is_nan() {
            return u;
        }
        let (lo, hi) = self.rate_bounds(u);
        u + dt * ((target - u) / dt).clamp(lo.min(hi), hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn activation_bounds_follow_eq_20_and_keep_u_in_the_unit_interval() {
        let b = ActivationBounds {
            t_act: 0.02,
            t_deact: 0.06,
        };
        b.validate().unwrap();
        for u in [0.0, 0.2, 0.5, 0.9, 1.0] {
            let (lo, hi) = b.rate_bounds(u);
            assert!((lo + u / 0.06).abs() < 1e-15 && (hi - (1.0 - u) / 0.02).abs() < 1e-15);
            assert!(b.admits(u, 0.0, 0.0));
        }
        // Fully off cannot deactivate further; fully on cannot activate further.
        assert!(!b.admits(0.0, -1e-3, 0.0) && !b.admits(1.0, 1e-3, 0.0));
        // From 0 to full activation: the bounded step rises as 1 − (1 − Δt/T_a)^n.
        let dt = 0.005;
        let mut u = 0.0;
        for n in 1..=20 {
            u = b.step(u, 1.0, dt);
            let e = 1.0 - (1.0 - dt / 0.02f64).powi(n);
            assert!((u - e).abs() < 1e-12, "step {n}: {u} vs {e}");
            assert!((0.0..=1.0).contains(&u));
        }
        // And down: u (1 − Δt/T_d)^n, never below 0 (Δt ≤ T_d).
        let top = u;
        for n in 1..=20 {
            u = b.step(u, 0.0, dt);
            assert!((u - top * (1.0 - dt / 0.06f64).powi(n)).abs() < 1e-12);
        }
        // A target within the bounds is reached in one step.
        assert!((b.step(0.5, 0.52, dt) - 0.52).abs() < 1e-15);
        assert!(
            ActivationBounds {
                t_act: 0.0,
                t_deact: 0.05
            }
            .validate()
            .is_err()
        );
    }
}
