//! Sensor-to-segment calibration of the three arm IMUs from the reference posture,
//! with the plane of motion found from the data.
//!
//! Frames: earth E (NWU, z up, from the fusion), lab L of `arm3` (x forward in the
//! plane of motion, z up, y = z × x; the hinges turn about −y), segment B_i (x along
//! the segment towards its distal end, y = the lab's y when the arm is in the plane),
//! sensor S_i. `R_ES` is the sensor's orientation; the segment's is
//! `R_EB = R_ES R_SB` with the constant mounting `R_SB` (columns: the segment axes in
//! sensor coordinates).
//!
//! 1. **Reference orientation**: the mean quaternion of each sensor over the reference
//!    interval (Markley's eigenvector mean).
//! 2. **Plane of motion**: the earth-frame rotation of a segment since the reference,
//!    `ΔR_i(t) = R_ES,i(t) R_ES,i(ref)ᵀ = R_EB,i(t) R_EB,i(ref)ᵀ`, does not depend on the
//!    mounting. In planar motion every `ΔR_i(t)` turns about the plane normal `n`, so
//!    `n` is the principal axis (largest eigenvalue of `Σ w v vᵀ`) of their rotation
//!    vectors `v = log ΔR` (rotations under 2° left out), found by iteratively
//!    reweighted PCA with Cauchy weights `w = 1/(1 + |v − (v·n)n|²/(2°)²)` so that one
//!    segment leaving the plane does not tilt it; `planarity = λ₁ / Σλ` of the
//!    unweighted sum (1 for a perfect plane). Its sign is
//!    taken so that `n` is close to the nominal hinge axis (−y of the segment as the
//!    nominal mounting says); the lab frame is then `y_L = −n_h` (the horizontal part of
//!    `n`; the seed's plane is vertical, its tilt is reported), `z_L = up`.
//! 3. **Mounting**: with the reference joint angles `q_ref` (given by the protocol or,
//!    when absent, measured with the nominal mounting) the segment orientations at the
//!    reference are known, `R_EB,i(ref) = R_EL R_y(−φ_ref,i)`, `φ = cumulative q`, hence
//!    `R_SB,i = R_ES,i(ref)ᵀ R_EB,i(ref)`. This removes any mounting misalignment,
//!    including a rotation about the hinge axis (which only a known posture reveals).

use nalgebra::{Matrix3, Matrix4, Rotation3, SymmetricEigen, Unit, UnitQuaternion, Vector3};
use serde::Serialize;

use super::ImuError;

/// Markley's average of unit quaternions: the dominant eigenvector of `Σ q qᵀ`
/// (sign-invariant, the chordal L2 mean).
pub fn mean_orientation(q: &[UnitQuaternion<f64>]) -> Option<UnitQuaternion<f64>> {
    if q.is_empty() {
        return None;
    }
    let mut m = Matrix4::zeros();
    for x in q {
        let c = x.coords;
        m += c * c.transpose();
    }
    let e = SymmetricEigen::new(m);
    let k = e.eigenvalues.imax();
    let v = e.eigenvectors.column(k).into_owned();
    Some(UnitQuaternion::from_quaternion(nalgebra::Quaternion::from(
        v,
    )))
}

/// A sensor mounting written as the sensor axes lying along the segment's x and y:
/// e.g. `("+x", "+y")` is the identity, `("-z", "+x")` a sensor whose −z points
/// distally and whose +x points along the segment's y.
pub fn mounting_from_axes(x: &str, y: &str) -> Result<UnitQuaternion<f64>, String> {
    let axis = |s: &str| -> Result<Vector3<f64>, String> {
        let s = s.trim();
        let (sign, name) = match s.as_bytes().first() {
            Some(b'-') => (-1.0, &s[1..]),
            Some(b'+') => (1.0, &s[1..]),
            _ => (1.0, s),
        };
        let v = match name {
            "x" | "X" => Vector3::x(),
            "y" | "Y" => Vector3::y(),
            "z" | "Z" => Vector3::z(),
            _ => {
                return Err(format!(
                    "{s:?} is not a sensor axis (use +x, -x, +y, -y, +z, -z)"
                ));
            }
        };
        Ok(v * sign)
    };
    let (ax, ay) = (axis(x)?, axis(y)?);
    if ax.dot(&ay).abs() > 0.5 {
        return Err(format!("axes {x:?} and {y:?} are not perpendicular"));
    }
    let r = Matrix3::from_columns(&[ax, ay, ax.cross(&ay)]);
    Ok(UnitQuaternion::from_rotation_matrix(
        &Rotation3::from_matrix_unchecked(r),
    ))
}

/// The plane of motion found from the data.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PlaneEstimate {
    /// Positive hinge axis in earth axes (unit; a positive joint angle turns about it).
    pub normal_earth: [f64; 3],
    /// Angle of the normal from the horizontal (deg): 0 for a vertical plane.
    pub tilt_deg: f64,
    /// λ₁ / (λ₁ + λ₂ + λ₃) of the rotation vectors (unweighted): 1 for perfectly planar
    /// motion.
    pub planarity: f64,
    /// Rotation vectors used (samples rotated more than 2° from the reference).
    pub samples: usize,
}

/// One sensor's calibration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SegmentCalibration {
    /// Mounting `R_SB` as a quaternion `[w, x, y, z]`.
    pub sensor_to_segment: [f64; 4],
    /// Angle between the calibrated and the nominal mounting (deg).
    pub misalignment_deg: f64,
    /// Absolute segment angle in the reference posture (rad, from the lab's +x,
    /// positive upwards).
    pub reference_angle_rad: f64,
}

/// Calibration of the three arm sensors.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmCalibration {
    /// Lab frame in earth axes `R_EL` as `[w, x, y, z]`.
    pub lab_in_earth: [f64; 4],
    /// Plane of motion.
    pub plane: PlaneEstimate,
    /// Upper arm, lower arm, hand.
    pub segments: [SegmentCalibration; 3],
    /// Whether the reference angles were given (`true`) or measured with the
    /// nominal mounting.
    pub reference_given: bool,
}

pub(crate) fn uq(c: &[f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(c[0], c[1], c[2], c[3]))
}

pub(crate) fn coords(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

impl ArmCalibration {
    /// `R_EL`.
    pub fn r_el(&self) -> UnitQuaternion<f64> {
        uq(&self.lab_in_earth)
    }
    /// `R_SB` of segment `k`.
    pub fn r_sb(&self, k: usize) -> UnitQuaternion<f64> {
        uq(&self.segments[k].sensor_to_segment)
    }
}

/// Segment orientation in the lab for an absolute planar angle φ (rotation about −y).
pub fn planar_segment(phi: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Unit::new_unchecked(-Vector3::y()), phi)
}

/// Estimate the plane of motion from the three sensors' orientations, given their
/// reference orientations and the nominal mountings (for the sign of the normal).
pub fn estimate_plane(
    orient: [&[UnitQuaternion<f64>]; 3],
    reference: &[UnitQuaternion<f64>; 3],
    nominal: &[UnitQuaternion<f64>; 3],
) -> Result<PlaneEstimate, ImuError> {
    let min_angle = 2f64.to_radians();
    let mut vs: Vec<Vector3<f64>> = Vec::new();
    for k in 0..3 {
        let inv = reference[k].inverse();
        for q in orient[k] {
            let v = (q * inv).scaled_axis();
            if v.norm() > min_angle {
                vs.push(v);
            }
        }
    }
    let samples = vs.len();
    if samples < 3 {
        return Err(ImuError::Calibration(
            "the arm hardly moves (no segment turns more than 2° from the reference posture): the plane of motion cannot be found".into(),
        ));
    }
    let principal = |w: &dyn Fn(&Vector3<f64>) -> f64| {
        let mut m = Matrix3::zeros();
        for v in &vs {
            m += v * v.transpose() * w(v);
        }
        let e = SymmetricEigen::new(m);
        let k = e.eigenvalues.imax();
        let total: f64 = e.eigenvalues.iter().map(|x| x.max(0.0)).sum();
        (
            e.eigenvectors.column(k).into_owned(),
            e.eigenvalues[k] / total,
        )
    };
    // Planarity of all rotations (unweighted); the axis itself by iteratively
    // reweighted PCA with Cauchy weights on the off-axis part (scale 2°), so a segment
    // that leaves the plane (a twisting hand) does not tilt the plane of the others.
    let (mut n, planarity): (Vector3<f64>, f64) = principal(&|_| 1.0);
    let c2 = 2f64.to_radians().powi(2);
    for _ in 0..10 {
        let n0 = n;
        n = principal(&|v: &Vector3<f64>| {
            let off = (v - n0 * v.dot(&n0)).norm_squared();
            1.0 / (1.0 + off / c2)
        })
        .0;
        if n.dot(&n0).abs() > 1.0 - 1e-14 {
            break;
        }
    }
    // Sign: along the nominal hinge axis (−y of each segment) at the reference.
    let hinge: Vector3<f64> = (0..3)
        .map(|k| reference[k] * (nominal[k] * -Vector3::y()))
        .sum();
    if n.dot(&hinge) < 0.0 {
        n = -n;
    }
    Ok(PlaneEstimate {
        normal_earth: [n.x, n.y, n.z],
        tilt_deg: n.z.abs().min(1.0).asin().to_degrees(),
        planarity,
        samples,
    })
}

/// Calibrate from the reference interval `reference` (sample indices).
/// `nominal[k]` is the nominal mounting `R_SB` of each sensor; `reference_joint_angles`
/// the protocol's reference posture (rad: shoulder, elbow, wrist, arm3 convention) or
/// `None` to measure it with the nominal mounting.
pub fn calibrate_arm(
    orient: [&[UnitQuaternion<f64>]; 3],
    reference: std::ops::Range<usize>,
    nominal: &[UnitQuaternion<f64>; 3],
    reference_joint_angles: Option<[f64; 3]>,
) -> Result<ArmCalibration, ImuError> {
    let n = orient.iter().map(|o| o.len()).min().unwrap_or(0);
    if reference.start >= reference.end || reference.end > n {
        return Err(ImuError::Calibration(format!(
            "reference interval (samples {}..{}) is empty or outside the recording ({} samples)",
            reference.start, reference.end, n
        )));
    }
    let refq: [UnitQuaternion<f64>; 3] = std::array::from_fn(|k| {
        mean_orientation(&orient[k][reference.clone()]).expect("non-empty interval")
    });
    let plane = estimate_plane(orient, &refq, nominal)?;
    let nv = Vector3::from(plane.normal_earth);
    let nh = Vector3::new(nv.x, nv.y, 0.0);
    let Some(nh) = nh.try_normalize(1e-6) else {
        return Err(ImuError::Calibration(
            "the plane of motion is horizontal (its normal is vertical): the arm3 model needs a vertical plane".into(),
        ));
    };
    let y_l = -nh;
    let z_l = Vector3::z();
    let x_l = y_l.cross(&z_l);
    let r_el = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
        Matrix3::from_columns(&[x_l, y_l, z_l]),
    ));
    // Absolute reference angles.
    let phi_ref: [f64; 3] = match reference_joint_angles {
        Some(q) => [q[0], q[0] + q[1], q[0] + q[1] + q[2]],
        None => std::array::from_fn(|k| {
            let x = r_el.inverse() * (refq[k] * (nominal[k] * Vector3::x()));
            x.z.atan2(x.x)
        }),
    };
    let segments = std::array::from_fn(|k| {
        let r_eb = r_el * planar_segment(phi_ref[k]);
        let r_sb = refq[k].inverse() * r_eb;
        SegmentCalibration {
            sensor_to_segment: coords(&r_sb),
            misalignment_deg: r_sb.angle_to(&nominal[k]).to_degrees(),
            reference_angle_rad: phi_ref[k],
        }
    });
    Ok(ArmCalibration {
        lab_in_earth: coords(&r_el),
        plane,
        segments,
        reference_given: reference_joint_angles.is_some(),
    })
}
