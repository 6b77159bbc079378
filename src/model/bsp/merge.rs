//! Merging rigid bodies (seed 003 eqs. 1–5).
//!
//! Two bodies rigidly fixed to each other (e.g. forearm and hand with the wrist
//! locked) are replaced by one with
//! * mass `m = m₁ + m₂` (eq. 1),
//! * centre of mass `c = (m₁ c₁ + m₂ c₂) / m` (eq. 2),
//! * inertia about `c`: `I = Σ Rₖ Iₖ Rₖᵀ + mₖ (|dₖ|² E − dₖ dₖᵀ)`, `dₖ = cₖ − c`
//!   (eqs. 3–5: rotation of each inertia into the common frame and Steiner's
//!   parallel-axis term).

use crate::spatial::{Inertia, Transform};

/// Merge bodies given by their inertias (each in its own frame) and the placements of
/// those frames in a common target frame; returns the merged inertia in the target
/// frame.
pub fn merge(parts: &[(Inertia, Transform)]) -> Inertia {
    parts
        .iter()
        .fold(Inertia::ZERO, |acc, (i, t)| acc.add(&i.transformed(t)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::skew;
    use nalgebra::{Matrix3, Rotation3, Vector3};

    /// Seed 003 eqs. 1–5 written out literally: `c_B`, `I_B` are given in each body's own
    /// frame with the inertia about that frame's origin; `(R, r)` places B₂'s frame in
    /// B₁'s. Returns mass, COM and inertia about the merged COM, all in B₁'s frame.
    #[allow(clippy::too_many_arguments)]
    fn seed_eqs(
        m1: f64,
        c1: Vector3<f64>,
        i1_origin: Matrix3<f64>,
        m2: f64,
        c2: Vector3<f64>,
        i2_origin: Matrix3<f64>,
        r: Matrix3<f64>,
        t: Vector3<f64>,
    ) -> (f64, Vector3<f64>, Matrix3<f64>) {
        let cx = |c: &Vector3<f64>| skew(c) * skew(c).transpose();
        let m = m1 + m2; // (1)
        let c2_hat = r * c2 + t; // (2): the seed's R^T maps B₂ coordinates into B₁
        let c = (m1 * c1 + m2 * c2_hat) / m; // (3)
        let i2_hat = r * (i2_origin - m2 * cx(&c2)) * r.transpose() + m2 * cx(&c2_hat); // (4)
        let i = i1_origin + i2_hat - m * cx(&c); // (5)
        (m, c, i)
    }

    /// A cloud of point masses: mass, COM and inertia about the COM computed directly.
    fn cloud(points: &[(f64, Vector3<f64>)]) -> (f64, Vector3<f64>, Matrix3<f64>) {
        let m: f64 = points.iter().map(|p| p.0).sum();
        let c = points.iter().map(|p| p.0 * p.1).sum::<Vector3<f64>>() / m;
        let i = points.iter().fold(Matrix3::zeros(), |acc, (mk, p)| {
            let d = p - c;
            acc + *mk * (Matrix3::identity() * d.norm_squared() - d * d.transpose())
        });
        (m, c, i)
    }

    #[test]
    fn merge_equals_seed_eqs_1_to_5_and_a_direct_point_mass_computation() {
        // Two bodies each made of point masses in their own frames.
        let b1: Vec<(f64, Vector3<f64>)> = vec![
            (0.7, Vector3::new(0.1, 0.0, -0.05)),
            (1.1, Vector3::new(-0.02, 0.04, 0.12)),
            (0.4, Vector3::new(0.0, -0.08, 0.3)),
            (0.9, Vector3::new(0.05, 0.02, 0.0)),
        ];
        let b2: Vec<(f64, Vector3<f64>)> = vec![
            (0.3, Vector3::new(0.0, 0.01, -0.1)),
            (0.5, Vector3::new(0.03, -0.02, -0.2)),
            (0.2, Vector3::new(-0.04, 0.0, -0.05)),
        ];
        let rot = *Rotation3::from_euler_angles(0.3, -0.7, 1.1).matrix();
        let trans = Vector3::new(0.02, -0.03, -0.28);
        let place = Transform::new(rot, trans);
        let (m1, c1, i1) = cloud(&b1);
        let (m2, c2, i2) = cloud(&b2);
        let merged = merge(&[
            (Inertia::new(m1, c1, i1), Transform::IDENTITY),
            (Inertia::new(m2, c2, i2), place),
        ]);
        // Direct: all points expressed in B₁'s frame.
        let all: Vec<(f64, Vector3<f64>)> = b1
            .iter()
            .cloned()
            .chain(b2.iter().map(|(m, p)| (*m, rot * p + trans)))
            .collect();
        let (m, c, i) = cloud(&all);
        assert!((merged.mass - m).abs() < 1e-14);
        assert!((merged.com - c).amax() < 1e-14);
        assert!((merged.inertia_com - i).amax() < 1e-14, "{merged:?} vs {i}");
        // The seed's formulation (inertias about the frame origins).
        let origin = |mk: f64, ck: Vector3<f64>, ik: Matrix3<f64>| {
            ik + mk * skew(&ck) * skew(&ck).transpose()
        };
        let (ms, cs, is) = seed_eqs(
            m1,
            c1,
            origin(m1, c1, i1),
            m2,
            c2,
            origin(m2, c2, i2),
            rot,
            trans,
        );
        assert!((ms - m).abs() < 1e-14 && (cs - c).amax() < 1e-14);
        assert!((is - i).amax() < 1e-14, "seed eqs: {is} vs {i}");
    }
}
