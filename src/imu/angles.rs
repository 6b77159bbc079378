//! Joint angles of the calibrated arm: the planar 3-DOF angles of `arm3` (projections
//! onto the plane of motion), the out-of-plane motion that tells when the planar
//! assumption fails, and a 3-D option with the full relative rotations.
//!
//! With the segment orientation in the lab `R_LB,i = R_ELᵀ R_ES,i R_SB,i`:
//! * absolute segment angle `φ_i = atan2(x_B · z_L, x_B · x_L)` (the segment's long axis
//!   projected onto the plane, from the horizontal, positive upwards), unwrapped in
//!   time; joint angles `q₁ = φ₁, q₂ = φ₂ − φ₁, q₃ = φ₃ − φ₂`;
//! * out-of-plane angle of a segment: the angle between its hinge axis `y_B` and the
//!   plane normal `y_L` (`acos(y_B · y_L)`): 0 in planar motion, it grows with any
//!   rotation about an in-plane axis (the long axis leaving the plane or axial twist);
//! * 3-D joint angles: the relative rotation of each segment to its parent (the lab
//!   for the upper arm) as the Cardan sequence flexion about −y, then abduction about
//!   the new z, then axial rotation about the new x: `R = R_y(−α) R_z(β) R_x(γ)`.
//!   For planar motion `α = q` and `β = γ = 0`.

use nalgebra::{UnitQuaternion, Vector3};

use super::calibration::ArmCalibration;

/// Planar angles and out-of-plane motion per frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlanarAngles {
    /// Absolute segment angles φ (rad), upper arm, lower arm, hand.
    pub phi: [Vec<f64>; 3],
    /// Joint angles q (rad): shoulder, elbow, wrist.
    pub q: [Vec<f64>; 3],
    /// Out-of-plane angle of each segment (rad).
    pub out_of_plane: [Vec<f64>; 3],
}

/// Segment orientations in the lab frame, one list per segment.
pub fn segment_orientations(
    orient: [&[UnitQuaternion<f64>]; 3],
    cal: &ArmCalibration,
) -> [Vec<UnitQuaternion<f64>>; 3] {
    let r_le = cal.r_el().inverse();
    std::array::from_fn(|k| {
        let r_sb = cal.r_sb(k);
        orient[k].iter().map(|q| r_le * q * r_sb).collect()
    })
}

/// Remove 2π jumps from an angle series in place.
pub fn unwrap(x: &mut [f64]) {
    let tau = std::f64::consts::TAU;
    for i in 1..x.len() {
        let d = x[i] - x[i - 1];
        x[i] -= tau * (d / tau).round();
    }
}

/// Planar joint angles and out-of-plane angles from lab-frame segment orientations.
/// The absolute angles are unwrapped so the first frame lies within ±π.
pub fn planar_angles(seg: &[Vec<UnitQuaternion<f64>>; 3]) -> PlanarAngles {
    let mut out = PlanarAngles::default();
    for k in 0..3 {
        let mut phi: Vec<f64> = seg[k]
            .iter()
            .map(|r| {
                let x = r * Vector3::x();
                x.z.atan2(x.x)
            })
            .collect();
        unwrap(&mut phi);
        out.phi[k] = phi;
        out.out_of_plane[k] = seg[k]
            .iter()
            .map(|r| (r * Vector3::y()).y.clamp(-1.0, 1.0).acos())
            .collect();
    }
    out.q[0] = out.phi[0].clone();
    for k in 1..3 {
        out.q[k] = out.phi[k]
            .iter()
            .zip(&out.phi[k - 1])
            .map(|(a, b)| a - b)
            .collect();
    }
    out
}

/// Cardan angles `(α, β, γ)` of `R = R_y(−α) R_z(β) R_x(γ)` (flexion about −y,
/// abduction about z', axial rotation about x'').
pub fn cardan_flexion_first(r: &UnitQuaternion<f64>) -> [f64; 3] {
    let m = r.to_rotation_matrix();
    let m = m.matrix();
    let beta = m[(1, 0)].clamp(-1.0, 1.0).asin();
    let alpha = m[(2, 0)].atan2(m[(0, 0)]);
    let gamma = (-m[(1, 2)]).atan2(m[(1, 1)]);
    [alpha, beta, gamma]
}

/// 3-D joint angles per frame: `[joint][frame] = [flexion, abduction, rotation]` (rad),
/// each segment relative to its parent (the lab for the upper arm).
pub fn joint_angles_3d(seg: &[Vec<UnitQuaternion<f64>>; 3]) -> [Vec<[f64; 3]>; 3] {
    let n = seg[0].len();
    let mut out: [Vec<[f64; 3]>; 3] = Default::default();
    for f in 0..n {
        out[0].push(cardan_flexion_first(&seg[0][f]));
        out[1].push(cardan_flexion_first(&(seg[0][f].inverse() * seg[1][f])));
        out[2].push(cardan_flexion_first(&(seg[1][f].inverse() * seg[2][f])));
    }
    for j in 0..3 {
        let mut a: Vec<f64> = out[j].iter().map(|x| x[0]).collect();
        unwrap(&mut a);
        for (x, v) in out[j].iter_mut().zip(a) {
            x[0] = v;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Unit;

    #[test]
    fn cardan_round_trip() {
        let (a, b, g) = (0.7, -0.2, 0.35);
        let r = UnitQuaternion::from_axis_angle(&Unit::new_unchecked(-Vector3::y()), a)
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), b)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), g);
        let c = cardan_flexion_first(&r);
        assert!((c[0] - a).abs() < 1e-12 && (c[1] - b).abs() < 1e-12 && (c[2] - g).abs() < 1e-12);
    }
}
