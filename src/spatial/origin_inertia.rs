//! Rigid-body spatial inertia about a frame's origin (the form CRBA sums).

use std::ops::AddAssign;

use nalgebra::{ArrayStorage, Matrix3, Matrix6, Vector3};

use super::{Force, Inertia, Motion, Transform, mat3_mul_cols};

/// Spatial inertia of a rigid body (or a rigid composite of bodies) in some frame,
/// stored as the 10 numbers of the 6 × 6 matrix `[[m 1, −[h]×], [[h]×, I_o]]`:
/// mass `mass` (kg), first moment `first_moment` `h = m c` (kg·m, frame axes) and the
/// rotational inertia `rot_origin` `I_o = I_c − m [c]×[c]×` about the frame
/// **origin** (kg·m², symmetric, frame axes).
///
/// Unlike [`Inertia`] (centre-of-mass form), sums are plain additions and a change of
/// frame needs no division, which is what the composite-rigid-body algorithm does per
/// body. Both forms describe the same matrix: [`InertiaAtOrigin::from_inertia`] and
/// [`InertiaAtOrigin::to_inertia`] convert exactly (up to rounding).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InertiaAtOrigin {
    /// Mass (kg).
    pub mass: f64,
    /// First moment of mass `m c` about the frame origin (kg·m).
    pub first_moment: Vector3<f64>,
    /// Rotational inertia about the frame origin, frame axes (kg·m²).
    pub rot_origin: Matrix3<f64>,
}

impl Default for InertiaAtOrigin {
    fn default() -> Self {
        InertiaAtOrigin::ZERO
    }
}

impl InertiaAtOrigin {
    /// Zero inertia (massless).
    pub const ZERO: InertiaAtOrigin = InertiaAtOrigin {
        mass: 0.0,
        first_moment: Vector3::new(0.0, 0.0, 0.0),
        rot_origin: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// From the centre-of-mass form: `h = m c`, `I_o = I_c − m [c]×[c]×`.
    #[inline]
    pub fn from_inertia(i: &Inertia) -> Self {
        let h = i.com * i.mass;
        InertiaAtOrigin {
            mass: i.mass,
            first_moment: h,
            rot_origin: i.inertia_com + parallel_axis(&i.com, &h),
        }
    }

    /// Back to the centre-of-mass form (`c = h / m`, `I_c = I_o + m [c]×[c]×`); a
    /// massless inertia gives [`Inertia::ZERO`].
    pub fn to_inertia(&self) -> Inertia {
        if !(self.mass > 0.0) {
            return Inertia::ZERO;
        }
        let c = self.first_moment / self.mass;
        Inertia {
            mass: self.mass,
            com: c,
            inertia_com: self.rot_origin - parallel_axis(&c, &self.first_moment),
        }
    }

    /// Momentum `I·v = (m v − h × ω, I_o ω + h × v)` of a body moving with twist `v`.
    #[inline(always)]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        Force {
            f: v.lin * self.mass - self.first_moment.cross(&v.ang),
            n: self.rot_origin * v.ang + self.first_moment.cross(&v.lin),
        }
    }

    /// The inertia expressed in frame `a` (about `a`'s origin) when `self` is given in
    /// `b` and `a_m_b = (R, t)` is the placement of `b` in `a`: `h' = R h + m t`,
    /// `I_o' = R I_o Rᵀ − (t h'ᵀ + h' tᵀ − m t tᵀ) + t·(h' + R h) 1`.
    ///
    /// The rotated block is formed on its upper triangle only (it is symmetric).
    #[inline(always)]
    pub fn transformed(&self, a_m_b: &Transform) -> InertiaAtOrigin {
        self.transformed_with(a_m_b, &mat3_mul_cols(&a_m_b.rot, &self.rot_origin))
    }

    /// [`InertiaAtOrigin::transformed`] given the product `r_io = R I_o` already
    /// formed by the caller (CRBA shares it with the transform of `F = I S`).
    #[inline(always)]
    pub(crate) fn transformed_with(
        &self,
        a_m_b: &Transform,
        r_io: &Matrix3<f64>,
    ) -> InertiaAtOrigin {
        let r = &a_m_b.rot;
        let t = &a_m_b.trans;
        let m = self.mass;
        let hr = r * self.first_moment;
        let h = hr + t * m;
        // (R I_o Rᵀ)_{rc} = Σ_k (R I_o)_{rk} R_{ck} on r ≤ c.
        let a = r_io;
        let d = t.dot(&(h + hr));
        let mut out = Matrix3::zeros();
        for c in 0..3 {
            for row in 0..=c {
                let rot =
                    a[(row, 0)] * r[(c, 0)] + a[(row, 1)] * r[(c, 1)] + a[(row, 2)] * r[(c, 2)];
                let s = t[row] * h[c] + h[row] * t[c] - m * t[row] * t[c];
                let mut x = rot - s;
                if row == c {
                    x += d;
                }
                out[(row, c)] = x;
                out[(c, row)] = x;
            }
        }
        InertiaAtOrigin {
            mass: m,
            first_moment: h,
            rot_origin: out,
        }
    }

    /// The 6×6 matrix form (ordering `[linear; angular]`).
    #[inline(always)]
    pub fn to_matrix(&self) -> Matrix6<f64> {
        let (m, h, io) = (self.mass, &self.first_moment, &self.rot_origin);
        // Column-major: a[c][r]. Columns 0..3: [m e_c; h × e_c]; 3..6: [e_c × h; I_o e_c].
        let mut a = [[0.0; 6]; 6];
        let hx = [[0.0, h.z, -h.y], [-h.z, 0.0, h.x], [h.y, -h.x, 0.0]];
        for c in 0..3 {
            a[c][c] = m;
            for r in 0..3 {
                a[c][3 + r] = hx[c][r];
                a[3 + c][r] = -hx[c][r];
                a[3 + c][3 + r] = io[(r, c)];
            }
        }
        Matrix6::from_array_storage(ArrayStorage(a))
    }
}

impl AddAssign for InertiaAtOrigin {
    /// Sum of two inertias given in the same frame (exact: every field adds).
    #[inline(always)]
    fn add_assign(&mut self, o: InertiaAtOrigin) {
        self.mass += o.mass;
        self.first_moment += o.first_moment;
        self.rot_origin += o.rot_origin;
    }
}

/// `−m [c]×[c]× = m (c·c 1 − c cᵀ)` with `h = m c`: `(c·h) 1 − c hᵀ`.
#[inline(always)]
fn parallel_axis(c: &Vector3<f64>, h: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::identity() * c.dot(h) - c * h.transpose()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{UnitQuaternion, Vector6};

    fn body() -> Inertia {
        let r = *UnitQuaternion::from_euler_angles(0.3, -0.7, 1.1)
            .to_rotation_matrix()
            .matrix();
        let d = Matrix3::from_diagonal(&Vector3::new(0.11, 0.07, 0.05));
        Inertia::new(3.2, Vector3::new(0.1, -0.25, 0.4), r * d * r.transpose())
    }

    fn placement() -> Transform {
        Transform::from_quaternion(
            &UnitQuaternion::from_euler_angles(-0.4, 0.9, 0.2),
            Vector3::new(0.3, 0.15, -0.6),
        )
    }

    #[test]
    fn matrix_form_equals_the_centre_of_mass_form() {
        let i = body();
        let o = InertiaAtOrigin::from_inertia(&i);
        assert!((o.to_matrix() - i.to_matrix()).abs().max() < 1e-14);
        let back = o.to_inertia();
        assert!((back.com - i.com).abs().max() < 1e-14);
        assert!((back.inertia_com - i.inertia_com).abs().max() < 1e-14);
        let v = Motion::new(Vector3::new(0.4, -1.0, 2.0), Vector3::new(-0.3, 0.8, 1.5));
        let want = i.mul_motion(&v).to_vector();
        assert!((o.mul_motion(&v).to_vector() - want).abs().max() < 1e-13);
    }

    #[test]
    fn change_of_frame_matches_the_dense_congruence_and_the_rigid_form() {
        let i = body();
        let x = placement();
        let got = InertiaAtOrigin::from_inertia(&i).transformed(&x);
        // Rigid form: parallel-axis composition in the new frame.
        let rigid = InertiaAtOrigin::from_inertia(&i.transformed(&x));
        assert!((got.to_matrix() - rigid.to_matrix()).abs().max() < 1e-13);
        // Dense: aXb⁻ᵀ I bXa with the 6×6 motion transforms.
        let xi = x.to_inverse_motion_matrix();
        let dense = xi.transpose() * i.to_matrix() * xi;
        assert!((got.to_matrix() - dense).abs().max() < 1e-13);
        // Momentum transforms as a force.
        let v_b = Motion::from_vector(&Vector6::new(0.2, 0.5, -0.1, 1.0, -2.0, 0.7));
        let want = x.act_force(&i.mul_motion(&v_b));
        let have = got.mul_motion(&x.act_motion(&v_b));
        assert!((have.to_vector() - want.to_vector()).abs().max() < 1e-13);
    }

    #[test]
    fn sums_are_the_parallel_axis_sums() {
        let a = body();
        let b = Inertia::new(
            1.1,
            Vector3::new(-0.2, 0.3, 0.05),
            Matrix3::from_diagonal(&Vector3::new(0.02, 0.03, 0.01)),
        );
        let mut s = InertiaAtOrigin::from_inertia(&a);
        s += InertiaAtOrigin::from_inertia(&b);
        let want = a.add(&b);
        let got = s.to_inertia();
        assert!((got.mass - want.mass).abs() < 1e-14);
        assert!((got.com - want.com).abs().max() < 1e-14);
        assert!((got.inertia_com - want.inertia_com).abs().max() < 1e-14);
        assert_eq!(InertiaAtOrigin::ZERO.to_inertia(), Inertia::ZERO);
    }
}
