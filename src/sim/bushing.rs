//! Bushings: a stiff six-axis spring–damper that welds a model frame to a pose fixed
//! in the base — the regularised form of a closed kinematic loop (seed 003 eq. 9, the
//! right hand held rigidly on the bus rail) in plain forward simulation.
//!
//! With the frame at position `p` and rotation `R` (base frame), its anchor at
//! `p₀`, `R₀`, the linear velocity `ṗ` and angular velocity `ω` (base frame), the
//! bushing applies on the body at `p`
//!
//! * force `F = −k (p − p₀) − c ṗ` (N),
//! * moment `M = −k_r e − c_r ω` (N·m), `e = log(R R₀ᵀ)` the rotation vector of the
//!   orientation error (base frame, rad).
//!
//! The elastic parts derive from `U = ½k|p − p₀|² + ½k_r|e|²` up to `O(|e|²)` in the
//! moment (the exact gradient carries `J_l⁻ᵀ(e)`; a weld stays within milliradians).
//! The wrench is what the rail does to the hand; the hand force of the seed is its
//! negative. The stiffer the bushing, the closer to the seed's hard constraint and the
//! smaller the integrator's step: `docs/methods/sim.md` gives the values and the
//! measured drift of the weld.

use nalgebra::{Matrix3, Vector3};

use super::SimError;
use crate::spatial::so3;

/// A bushing between model frame `frame` and an anchor pose fixed in the base.
#[derive(Debug, Clone, PartialEq)]
pub struct Bushing {
    pub name: String,
    /// Model frame index.
    pub frame: usize,
    /// Anchor position, base frame (m).
    pub anchor_position: Vector3<f64>,
    /// Anchor rotation (frame axes in the base frame).
    pub anchor_rotation: Matrix3<f64>,
    /// `k` (N/m), `c` (N·s/m), `k_r` (N·m/rad), `c_r` (N·m·s/rad).
    pub stiffness: f64,
    pub damping: f64,
    pub rot_stiffness: f64,
    pub rot_damping: f64,
}

/// The wrench a bushing applies on its body (base frame), at the frame's origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BushingForce {
    /// Force on the body (N).
    pub force: Vector3<f64>,
    /// Moment on the body about the frame origin (N·m).
    pub moment: Vector3<f64>,
    /// Position error `|p − p₀|` (m) and rotation error `|e|` (rad).
    pub position_error: f64,
    pub rotation_error: f64,
}

impl BushingForce {
    /// No wrench (before the first evaluation).
    pub const ZERO: BushingForce = BushingForce {
        force: Vector3::new(0.0, 0.0, 0.0),
        moment: Vector3::new(0.0, 0.0, 0.0),
        position_error: 0.0,
        rotation_error: 0.0,
    };
}

impl Bushing {
    /// Check the gains: finite, `k, k_r > 0`, dampings ≥ 0, anchor finite.
    pub fn validate(&self) -> Result<(), SimError> {
        let ok = [self.stiffness, self.rot_stiffness]
            .iter()
            .all(|x| x.is_finite() && *x > 0.0)
            && [self.damping, self.rot_damping]
                .iter()
                .all(|x| x.is_finite() && *x >= 0.0)
            && self.anchor_position.iter().all(|x| x.is_finite())
            && self.anchor_rotation.iter().all(|x| x.is_finite());
        if !ok {
            return Err(SimError::BadParameter {
                what: format!("bushing '{}'", self.name),
                message: "stiffness and rot_stiffness must be > 0, dampings ≥ 0, all finite".into(),
            });
        }
        Ok(())
    }

    /// The wrench at frame position `p`, rotation `r`, velocity `pdot` and angular
    /// velocity `omega` (all base frame).
    pub fn wrench(
        &self,
        p: &Vector3<f64>,
        r: &Matrix3<f64>,
        pdot: &Vector3<f64>,
        omega: &Vector3<f64>,
    ) -> BushingForce {
        let dp = p - self.anchor_position;
        let rot = nalgebra::Rotation3::from_matrix_unchecked(r * self.anchor_rotation.transpose());
        let e = so3::log3_quat(&nalgebra::UnitQuaternion::from_rotation_matrix(&rot));
        BushingForce {
            force: -self.stiffness * dp - self.damping * pdot,
            moment: -self.rot_stiffness * e - self.rot_damping * omega,
            position_error: dp.norm(),
            rotation_error: e.norm(),
        }
    }

    /// Elastic potential (J): `½k|p − p₀|² + ½k_r|e|²`.
    pub fn potential(&self, p: &Vector3<f64>, r: &Matrix3<f64>) -> f64 {
        let w = self.wrench(p, r, &Vector3::zeros(), &Vector3::zeros());
        0.5 * self.stiffness * w.position_error.powi(2)
            + 0.5 * self.rot_stiffness * w.rotation_error.powi(2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn bushing() -> Bushing {
        Bushing {
            name: "grip".into(),
            frame: 0,
            anchor_position: Vector3::new(0.3, -0.2, 1.4),
            anchor_rotation: *Rotation3::from_euler_angles(0.1, 0.2, -0.3).matrix(),
            stiffness: 2.0e5,
            damping: 500.0,
            rot_stiffness: 400.0,
            rot_damping: 2.0,
        }
    }

    #[test]
    fn bushing_force_is_the_spring_damper_law_and_zero_at_the_anchor() {
        let b = bushing();
        b.validate().unwrap();
        let at = b.wrench(
            &b.anchor_position,
            &b.anchor_rotation,
            &Vector3::zeros(),
            &Vector3::zeros(),
        );
        assert!(at.force.norm() < 1e-12 && at.moment.norm() < 1e-12);
        // A small rotation δ about a base axis: M = −k_r δ, exactly for a pure rotation.
        let delta = Vector3::new(0.004, -0.002, 0.003);
        let r = *Rotation3::new(delta).matrix() * b.anchor_rotation;
        let p = b.anchor_position + Vector3::new(0.001, 0.0, -0.002);
        let v = Vector3::new(0.1, 0.0, 0.0);
        let w = Vector3::new(0.0, 0.5, 0.0);
        let f = b.wrench(&p, &r, &v, &w);
        let ef: Vector3<f64> = -2.0e5 * Vector3::new(0.001, 0.0, -0.002) - 500.0 * v;
        assert!((f.force - ef).norm() < 1e-9);
        assert!((f.moment - (-400.0 * delta - 2.0 * w)).norm() < 1e-9);
        // The elastic force is minus the gradient of the potential (translation).
        let h = 1e-7;
        for k in 0..3 {
            let mut e = Vector3::zeros();
            e[k] = h;
            let du = (b.potential(&(p + e), &r) - b.potential(&(p - e), &r)) / (2.0 * h);
            let fs = b.wrench(&p, &r, &Vector3::zeros(), &Vector3::zeros()).force;
            assert!((fs[k] + du).abs() < 1e-4, "axis {k}");
        }
        let bad = Bushing {
            stiffness: 0.0,
            ..bushing()
        };
        assert!(bad.validate().is_err());
    }
}
