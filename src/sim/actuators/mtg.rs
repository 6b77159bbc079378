//! Muscle torque generators (seed 003 eq. 7) and motors (eq. 8): actuators on one
//! joint coordinate in one direction.
//!
//! An MTG of direction `d = ±1` on a coordinate with angle `θ` (rad) and rate `ω`
//! (rad/s) applies the generalised force `d·τ` with
//!
//! `τ = τ_max (α f_a(θ) f_v(ω̂) + f_p(θ) (1 − β ω̂))`, `ω̂ = d ω / ω_max`,
//!
//! * active torque–angle multiplier `f_a(θ) = exp(−((θ − θ_opt)/w)²)` (1 at `θ_opt`);
//! * torque–velocity multiplier `f_v(ω̂)`: Hill's hyperbola while shortening,
//!   `(1 − ω̂)/(1 + ω̂/κ)` for `0 ≤ ω̂ ≤ 1` (0 beyond `ω_max`), and
//!   `f_ecc − (f_ecc − 1)/(1 − a ω̂)` while lengthening (`ω̂ < 0`), rising to `f_ecc`,
//!   with `a = (1 + 1/κ)/(f_ecc − 1)` so that `f_v` is C¹ at 0 (`f_v(0) = 1`);
//! * passive multiplier, exponential in the stretch `s = d (θ_p − θ)` past the
//!   slack angle `θ_p`: `f_p = p₁ (e^{p₂ s} − 1)` for `s > 0`, else 0 — it pushes in
//!   direction `d` when the joint is moved the other way;
//! * passive damping `(1 − β ω̂)` (seed: "to reduce oscillations").
//!
//! The seed takes the curves of RBDL's Millard 2016 MTGs (quintic Bézier fits to
//! dynamometer data); biodyn uses the closed forms above, which have the same shape
//! and the named parameters; the values are in `docs/methods/sim.md`.
//!
//! A motor (eq. 8) applies `d·α τ_max`.

use super::super::SimError;

/// Parameters of one MTG (eq. 7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MtgParams {
    /// Maximum isometric torque `τ_max` (N·m).
    pub tau_max: f64,
    /// Angle of maximum active torque `θ_opt` (rad) and width `w` (rad).
    pub theta_opt: f64,
    pub width: f64,
    /// Maximum shortening speed `ω_max` (rad/s).
    pub omega_max: f64,
    /// Hill curvature `κ` (–) and eccentric plateau `f_ecc` (> 1).
    pub curvature: f64,
    pub eccentric: f64,
    /// Passive slack angle `θ_p` (rad), scale `p₁` (–), rate `p₂` (1/rad).
    pub theta_passive: f64,
    pub p1: f64,
    pub p2: f64,
    /// Passive damping factor `β` (–).
    pub beta: f64,
}

impl MtgParams {
    /// Check the parameters: finite, `τ_max, w, ω_max, κ > 0`, `f_ecc > 1`, `p₁, p₂, β ≥ 0`.
    pub fn validate(&self, name: &str) -> Result<(), SimError> {
        let all = [
            self.tau_max,
            self.theta_opt,
            self.width,
            self.omega_max,
            self.curvature,
            self.eccentric,
            self.theta_passive,
            self.p1,
            self.p2,
            self.beta,
        ];
        let ok = all.iter().all(|x| x.is_finite())
            && self.tau_max > 0.0
            && self.width > 0.0
            && self.omega_max > 0.0
            && self.curvature > 0.0
            && self.eccentric > 1.0
            && self.p1 >= 0.0
            && self.p2 >= 0.0
            && self.beta >= 0.0;
        if ok {
            Ok(())
        } else {
            Err(SimError::BadParameter {
                what: format!("muscle torque generator '{name}'"),
                message: "needs finite values, tau_max, width, omega_max, curvature > 0, eccentric > 1, p1, p2, beta ≥ 0".into(),
            })
        }
    }

    /// `f_a(θ)` (–).
    pub fn active_angle(&self, theta: f64) -> f64 {
        (-((theta - self.theta_opt) / self.width).powi(2)).exp()
    }

    /// `f_v(ω̂)` (–), `ω̂ = dω/ω_max` (positive = shortening).
    pub fn velocity(&self, w_hat: f64) -> f64 {
        hill_velocity(w_hat, self.curvature, self.eccentric)
    }

    /// `f_p(θ)` (–) for direction `d`.
    pub fn passive(&self, theta: f64, d: f64) -> f64 {
        let s = d * (self.theta_passive - theta);
        if s > 0.0 {
            self.p1 * ((self.p2 * s).exp() - 1.0)
        } else {
            0.0
        }
    }

    /// `(τ_active, τ_passive)` (N·m, ≥ 0 magnitudes in direction `d`) at activation
    /// `α`, angle `θ`, rate `ω`.
    pub fn torque(&self, alpha: f64, theta: f64, omega: f64, d: f64) -> (f64, f64) {
        let w_hat = d * omega / self.omega_max;
        let active = self.tau_max * alpha * self.active_angle(theta) * self.velocity(w_hat);
        let passive = self.tau_max * self.passive(theta, d) * (1.0 - self.beta * w_hat);
        (active, passive)
    }
}

/// Hill's torque– (force–) velocity multiplier, shared by MTGs and line muscles:
/// `(1 − x)/(1 + x/κ)` for `0 ≤ x ≤ 1`, 0 for `x > 1`, `f_ecc − (f_ecc − 1)/(1 − a x)`
/// for `x < 0`, `a = (1 + 1/κ)/(f_ecc − 1)`; `x` = normalised shortening speed.
pub fn hill_velocity(x: f64, kappa: f64, f_ecc: f64) -> f64 {
    if x >= 1.0 {
        0.0
    } else if x >= 0.0 {
        (1.0 - x) / (1.0 + x / kappa)
    } else {
        let a = (1.0 + 1.0 / kappa) / (f_ecc - 1.0);
        f_ecc - (f_ecc - 1.0) / (1.0 - a * x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn knee_extensor() -> MtgParams {
        MtgParams {
            tau_max: 250.0,
            theta_opt: 1.0,
            width: 0.9,
            omega_max: 12.0,
            curvature: 0.25,
            eccentric: 1.5,
            theta_passive: -0.1,
            p1: 0.02,
            p2: 4.0,
            beta: 0.5,
        }
    }

    #[test]
    fn mtg_curves_equal_their_formulas() {
        let p = knee_extensor();
        p.validate("knee_ext").unwrap();
        for th in [-0.5, 0.0, 0.4, 1.0, 1.7, 2.3] {
            let e = (-((th - 1.0) / 0.9f64).powi(2)).exp();
            assert!((p.active_angle(th) - e).abs() < 1e-15);
        }
        assert_eq!(p.active_angle(1.0), 1.0);
        // Velocity: 1 at rest, 0 at ω_max, Hill's hyperbola in between, f_ecc far out.
        assert_eq!(p.velocity(0.0), 1.0);
        assert_eq!(p.velocity(1.0), 0.0);
        assert_eq!(p.velocity(1.7), 0.0);
        for x in [0.1, 0.3, 0.6, 0.9] {
            assert!((p.velocity(x) - (1.0 - x) / (1.0 + x / 0.25)).abs() < 1e-15);
        }
        let a: f64 = (1.0 + 4.0) / 0.5;
        for x in [-0.05, -0.3, -1.0] {
            assert!((p.velocity(x) - (1.5 - 0.5 / (1.0 - a * x))).abs() < 1e-15);
        }
        assert!((p.velocity(-1e9) - 1.5).abs() < 1e-6);
        // C¹ at zero speed.
        let h = 1e-7;
        let left = (p.velocity(0.0) - p.velocity(-h)) / h;
        let right = (p.velocity(h) - p.velocity(0.0)) / h;
        assert!(
            (left - right).abs() < 1e-4 * right.abs(),
            "{left} vs {right}"
        );
        // Passive: zero on the slack side, exponential beyond θ_p against direction d.
        for d in [1.0, -1.0] {
            for th in [-1.0, -0.3, -0.1, 0.2, 0.8] {
                let s: f64 = d * (-0.1 - th);
                let e = if s > 0.0 {
                    0.02 * ((4.0 * s).exp() - 1.0)
                } else {
                    0.0
                };
                assert!((p.passive(th, d) - e).abs() < 1e-15, "d {d} θ {th}");
            }
        }
        // Eq. 7 assembled, with the damping factor on the passive part.
        let (alpha, th, om, d) = (0.4, -0.4, 2.0, 1.0);
        let wh = d * om / 12.0;
        let (act, pas) = p.torque(alpha, th, om, d);
        assert!((act - 250.0 * alpha * p.active_angle(th) * p.velocity(wh)).abs() < 1e-12);
        assert!((pas - 250.0 * p.passive(th, d) * (1.0 - 0.5 * wh)).abs() < 1e-12);
        assert!(pas > 0.0);
        let bad = MtgParams {
            eccentric: 1.0,
            ..p
        };
        assert!(bad.validate("x").is_err());
    }
}
