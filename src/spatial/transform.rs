//! Rigid placements (elements of SE(3)).

use std::ops::Mul;

use nalgebra::{Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector3};

use super::{Force, Motion, skew};

/// Rigid placement `aMb`: maps coordinates in frame `b` to frame `a`,
/// `p_a = rot · p_b + trans`.
///
/// `rot` is a proper rotation matrix, `trans` (m) is the origin of `b` in `a`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Rotation from `b` axes to `a` axes.
    pub rot: Matrix3<f64>,
    /// Origin of `b` expressed in `a` (m).
    pub trans: Vector3<f64>,
}

impl Default for Transform {
    fn default() -> Self {
        Transform::IDENTITY
    }
}

impl Transform {
    /// The identity placement.
    pub const IDENTITY: Transform = Transform {
        rot: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        trans: Vector3::new(0.0, 0.0, 0.0),
    };

    /// Build from rotation and translation.
    #[inline]
    pub fn new(rot: Matrix3<f64>, trans: Vector3<f64>) -> Self {
        Transform { rot, trans }
    }

    /// A pure translation.
    #[inline]
    pub fn from_translation(trans: Vector3<f64>) -> Self {
        Transform {
            rot: Matrix3::identity(),
            trans,
        }
    }

    /// From a unit quaternion and a translation.
    #[inline]
    pub fn from_quaternion(q: &UnitQuaternion<f64>, trans: Vector3<f64>) -> Self {
        Transform {
            rot: *q.to_rotation_matrix().matrix(),
            trans,
        }
    }

    /// The rotation as a unit quaternion.
    pub fn quaternion(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(self.rot))
    }

    /// Inverse placement `bMa`.
    #[inline]
    pub fn inverse(&self) -> Transform {
        let rt = self.rot.transpose();
        Transform {
            rot: rt,
            trans: -(rt * self.trans),
        }
    }

    /// Map a point from `b` to `a` coordinates.
    #[inline]
    pub fn act_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot * p + self.trans
    }

    /// Map a point from `a` to `b` coordinates.
    #[inline]
    pub fn inv_act_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot.tr_mul(&(p - self.trans))
    }

    /// Express a motion given in `b` (at `b`'s origin) in `a` (at `a`'s origin).
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let ang = self.rot * m.ang;
        Motion {
            lin: self.rot * m.lin + self.trans.cross(&ang),
            ang,
        }
    }

    /// Express a motion given in `a` in `b`.
    #[inline]
    pub fn inv_act_motion(&self, m: &Motion) -> Motion {
        Motion {
            lin: self.rot.tr_mul(&(m.lin - self.trans.cross(&m.ang))),
            ang: self.rot.tr_mul(&m.ang),
        }
    }

    /// Express a wrench given in `b` (about `b`'s origin) in `a` (about `a`'s origin).
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let ff = self.rot * f.f;
        Force {
            f: ff,
            n: self.rot * f.n + self.trans.cross(&ff),
        }
    }

    /// Express a wrench given in `a` in `b`.
    #[inline]
    pub fn inv_act_force(&self, f: &Force) -> Force {
        Force {
            f: self.rot.tr_mul(&f.f),
            n: self.rot.tr_mul(&(f.n - self.trans.cross(&f.f))),
        }
    }

    /// Express a 6×6 spatial inertia given in `b` (rigid or articulated; ordering
    /// `[linear; angular]`, about `b`'s origin) in `a`, about `a`'s origin:
    /// `aXb⁻ᵀ I bXa`, in 3 × 3 blocks.
    ///
    /// With `I = [[M, Hᵀ], [H, J]]`, the blocks are first rotated (`R B Rᵀ`), then
    /// shifted to `a`'s origin: `H_a = H' + [t]× M'`, `J_a = J' + [t]× H_aᵀ − H' [t]×`.
    /// About a quarter of the work of the two dense 6 × 6 products.
    pub fn act_inertia_matrix(&self, i: &Matrix6<f64>) -> Matrix6<f64> {
        let rot = |b: Matrix3<f64>| mat3_mul(&mat3_mul(&self.rot, &b), &self.rot.transpose());
        let m = rot(i.fixed_view::<3, 3>(0, 0).into_owned());
        let h = rot(i.fixed_view::<3, 3>(3, 0).into_owned());
        let j = rot(i.fixed_view::<3, 3>(3, 3).into_owned());
        let tx = skew(&self.trans);
        let h_a = h + mat3_mul(&tx, &m);
        let j_a = j + mat3_mul(&tx, &h_a.transpose()) - mat3_mul(&h, &tx);
        let mut out = Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&m);
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&h_a);
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&h_a.transpose());
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&j_a);
        out
    }

    /// The 6×6 motion transform `[R, [t]×R; 0, R]` (ordering `[linear; angular]`).
    pub fn to_motion_matrix(&self) -> Matrix6<f64> {
        let mut x = Matrix6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rot);
        x.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(skew(&self.trans) * self.rot));
        x
    }

    /// The 6×6 motion transform of the inverse, `bXa`.
    pub fn to_inverse_motion_matrix(&self) -> Matrix6<f64> {
        self.inverse().to_motion_matrix()
    }
}

impl Mul for Transform {
    type Output = Transform;
    /// Composition `aMb * bMc = aMc`.
    #[inline]
    fn mul(self, o: Transform) -> Transform {
        (&self).mul(&o)
    }
}

impl Mul<&Transform> for &Transform {
    type Output = Transform;
    #[inline]
    fn mul(self, o: &Transform) -> Transform {
        Transform {
            rot: mat3_mul(&self.rot, &o.rot),
            trans: self.rot * o.trans + self.trans,
        }
    }
}

/// 3×3 product written out: measured faster than nalgebra's generic product in the
/// RNEA forward pass (`cargo run --release --example rnea_loop`).
#[inline(always)]
pub(crate) fn mat3_mul(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Matrix3<f64> {
    let a = a.as_slice();
    let b = b.as_slice();
    // Column-major: element (r, c) at index r + 3c.
    let mut out = [0.0; 9];
    for c in 0..3 {
        let (b0, b1, b2) = (b[3 * c], b[3 * c + 1], b[3 * c + 2]);
        for r in 0..3 {
            out[r + 3 * c] = a[r] * b0 + a[r + 3] * b1 + a[r + 6] * b2;
        }
    }
    Matrix3::from_column_slice(&out)
}
