//! Spatial algebra (Featherstone, in Pinocchio's conventions).
//!
//! Tour:
//! * [`Motion`] — a spatial motion vector (twist or spatial acceleration): linear part
//!   first, angular part second, both expressed in one frame and taken at that frame's
//!   origin. Units: m/s and rad/s (or m/s², rad/s²).
//! * [`Force`] — a spatial force vector (wrench): force (N) first, moment (N·m) about
//!   the frame origin second.
//! * [`Transform`] — a rigid placement `aMb` (rotation + translation) mapping
//!   coordinates of frame `b` into frame `a`: `p_a = R p_b + t`. It acts on points,
//!   motions and forces.
//! * [`Inertia`] — a rigid-body spatial inertia stored as mass, centre of mass and
//!   rotational inertia about the centre of mass; exact composition (parallel axis)
//!   and change of frame.
//! * [`InertiaAtOrigin`] — the same inertia as mass, first moment and rotational
//!   inertia about the frame origin: sums are additions and a change of frame needs no
//!   division (the composite-rigid-body algorithm's form).
//! * [`EulerSequence`] — Cardan-angle views of rotations (output only).
//! * [`so3`] — exponential and logarithm maps on SO(3) and SE(3) used by the Lie-group
//!   joints.
//!
//! Ordering of 6-vectors and 6×6 matrices is always `[linear; angular]`.

pub mod euler;
mod force;
mod inertia;
mod motion;
mod origin_inertia;
pub mod so3;
mod transform;

pub use euler::EulerSequence;
pub use force::Force;
pub use inertia::Inertia;
pub use motion::Motion;
pub use origin_inertia::InertiaAtOrigin;
pub use transform::Transform;
pub(crate) use transform::mat3_mul;

use nalgebra::{Matrix3, Vector3};

/// Skew-symmetric matrix `[v]×` such that `[v]× w = v × w`.
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// `R S Rᵀ` for a symmetric `S`, formed on its upper triangle (45 multiplications
/// instead of 54) and mirrored.
#[inline(always)]
pub(crate) fn rotate_symmetric(r: &Matrix3<f64>, s: &Matrix3<f64>) -> Matrix3<f64> {
    let a = mat3_mul(r, s);
    let mut out = Matrix3::zeros();
    for c in 0..3 {
        for row in 0..=c {
            let x = a[(row, 0)] * r[(c, 0)] + a[(row, 1)] * r[(c, 1)] + a[(row, 2)] * r[(c, 2)];
            out[(row, c)] = x;
            out[(c, row)] = x;
        }
    }
    out
}

/// `A B` for 3 × 3 matrices as three column combinations `A b_c = Σ_k a_k b_kc`
/// (the same operations in the same order as [`mat3_mul`], arranged so that the
/// compiler keeps the columns of `A` in registers).
#[inline(always)]
pub(crate) fn mat3_mul_cols(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Matrix3<f64> {
    let (a0, a1, a2) = (a.column(0), a.column(1), a.column(2));
    let b = b.as_slice();
    Matrix3::from_columns(&[
        a0 * b[0] + a1 * b[1] + a2 * b[2],
        a0 * b[3] + a1 * b[4] + a2 * b[5],
        a0 * b[6] + a1 * b[7] + a2 * b[8],
    ])
}
