//! Sensor fusion: Madgwick's gradient-descent MARG/IMU filter, the initial orientation
//! from one accelerometer + magnetometer sample, and the gyroscope bias at rest.
//!
//! Orientation `q` rotates sensor-frame vectors into the earth frame
//! (`v_E = q v_S q*`), the convention of Madgwick's report and of the x-IMU3/NGIMU
//! quaternion outputs. The earth frame is x = magnetic north (horizontal component),
//! y = west, z = up (NWU): an accelerometer at rest reads `+g ẑ` in earth axes.
//!
//! The filter (Madgwick 2010, eqs. 42–44) integrates `q̇ = ½ q ⊗ (0, ω) − β ∇f/|∇f|`
//! (gyroscope step first, the gradient step at the propagated orientation)
//! where `f` stacks the gravity and magnetic objective functions
//! `f_d(q) = q* ⊗ d ⊗ q − s` (`d` earth reference, `s` measured, both unit vectors).
//! The gradient `∇f = Jᵀ f` of `½|f|²` is computed here in vector form rather than
//! with the expanded polynomials: with `v = R(q)ᵀ d` (the predicted sensor-frame
//! direction) it is
//!
//! ```text
//! ∇f = Σ_d [ 2 (1 − s·v) q + 2 q ⊗ (0, v × s) ]
//! ```
//!
//! (radial part from `f`'s `|q|²` scaling, tangent part from a sensor-frame rotation
//! perturbation): the exact gradient of the quaternion-product form of his objective
//! (his eq. 25); the test `gradient_matches_numerical_jacobian` checks it against
//! central differences of `f`. His listing's expanded polynomials (eqs. 29–31) use
//! `|q| = 1` inside `f`, which leaves the tangent part unchanged but not the radial one,
//! so the normalised step of the listing is slightly different.
//! The earth magnetic reference is `b = (√(h_x² + h_y²), 0, h_z)` with `h = R(q) m`
//! (his eq. 45–46), so the magnetometer only informs heading and the local dip.

use nalgebra::{Quaternion, Rotation3, UnitQuaternion, Vector3};

/// Madgwick filter settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MadgwickConfig {
    /// Gain β (rad/s, in quaternion-rate units): the largest correction rate is 2β
    /// rad/s. Madgwick suggests √(3/4)·(gyroscope error); 0.02 suits slow arm motion
    /// after the gyroscope bias has been removed.
    pub beta: f64,
    /// Gain at the first sample, ramped linearly down to `beta` over `init_s`
    /// seconds (like x-io Fusion's start-up), so a wrong start converges quickly.
    /// Off by default: the start comes from the sensors (TRIAD), and a large
    /// normalised-gradient gain chatters by `2 β_init / rate` rad per sample.
    pub beta_init: f64,
    /// Length of the start-up ramp (s); 0 = no ramp.
    pub init_s: f64,
    /// Use the magnetometer (MARG) when it is present; `false` gives the IMU
    /// (gyroscope + accelerometer) filter whose heading drifts.
    pub use_magnetometer: bool,
    /// Start from the orientation of the first accelerometer/magnetometer sample
    /// (`false`: start from the identity).
    pub init_from_sensors: bool,
}

impl Default for MadgwickConfig {
    fn default() -> Self {
        MadgwickConfig {
            beta: 0.02,
            beta_init: 0.5,
            init_s: 0.0,
            use_magnetometer: true,
            init_from_sensors: true,
        }
    }
}

/// Madgwick's MARG/IMU orientation filter (state: one quaternion).
#[derive(Debug, Clone)]
pub struct Madgwick {
    /// Settings.
    pub cfg: MadgwickConfig,
    q: Quaternion<f64>,
    t: f64,
}

fn qmul_pure(q: &Quaternion<f64>, v: &Vector3<f64>) -> Quaternion<f64> {
    q * Quaternion::from_imag(*v)
}

/// `R(q)ᵀ d` for a unit quaternion: an earth direction in sensor axes.
fn to_sensor(q: &Quaternion<f64>, d: &Vector3<f64>) -> Vector3<f64> {
    (q.conjugate() * Quaternion::from_imag(*d) * q).imag()
}

/// `R(q) s`: a sensor direction in earth axes.
fn to_earth(q: &Quaternion<f64>, s: &Vector3<f64>) -> Vector3<f64> {
    (q * Quaternion::from_imag(*s) * q.conjugate()).imag()
}

/// Madgwick's objective gradient `Jᵀ f` of `½|q* d q − s|²` (4-vector, `q` unit).
pub fn objective_gradient(
    q: &Quaternion<f64>,
    d: &Vector3<f64>,
    s: &Vector3<f64>,
) -> Quaternion<f64> {
    let v = to_sensor(q, d);
    q * (2.0 * (1.0 - s.dot(&v))) + qmul_pure(q, &(v.cross(s) * 2.0))
}

impl Madgwick {
    /// A filter starting at orientation `q0`.
    pub fn new(cfg: MadgwickConfig, q0: UnitQuaternion<f64>) -> Self {
        Madgwick {
            cfg,
            q: q0.into_inner(),
            t: 0.0,
        }
    }

    /// Current orientation (sensor → earth).
    pub fn orientation(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::new_unchecked(self.q)
    }

    /// Gain in force now (start-up ramp, then `beta`).
    pub fn gain(&self) -> f64 {
        let c = &self.cfg;
        if c.init_s > 0.0 && self.t < c.init_s {
            c.beta_init + (c.beta - c.beta_init) * (self.t / c.init_s)
        } else {
            c.beta
        }
    }

    /// One update with angular rate `gyro` (rad/s), specific force `acc` (any unit),
    /// magnetic field `mag` (any unit, optional) over `dt` seconds. A zero or
    /// non-finite accelerometer sample skips the correction; a zero or non-finite
    /// magnetometer sample falls back to the IMU correction.
    pub fn update(
        &mut self,
        gyro: &Vector3<f64>,
        acc: &Vector3<f64>,
        mag: Option<&Vector3<f64>>,
        dt: f64,
    ) {
        // Propagate with the gyroscope first, then correct at the propagated
        // orientation: the measurements of this sample belong to the end of the step
        // (Madgwick's listing evaluates the gradient at the previous orientation, a lag
        // of one step that biases the estimate by about half a step's rotation).
        let qp = self.q + qmul_pure(&self.q, gyro) * (0.5 * dt);
        let q = qp / qp.norm();
        let mut qdot = Quaternion::new(0.0, 0.0, 0.0, 0.0);
        let an = acc.norm();
        if an > 0.0 && an.is_finite() {
            let a = acc / an;
            let mut grad = objective_gradient(&q, &Vector3::z(), &a);
            if let Some(m) = mag.filter(|_| self.cfg.use_magnetometer) {
                let mn = m.norm();
                if mn > 0.0 && mn.is_finite() {
                    let m = m / mn;
                    let h = to_earth(&q, &m);
                    let b = Vector3::new(h.x.hypot(h.y), 0.0, h.z);
                    grad += objective_gradient(&q, &b, &m);
                }
            }
            let gn = grad.norm();
            if gn > 0.0 {
                qdot -= grad * (self.gain() / gn);
            }
        }
        let qn = q + qdot * dt;
        self.q = qn / qn.norm();
        self.t += dt;
    }
}

/// Orientation (sensor → earth, NWU) from one accelerometer sample and, when given,
/// one magnetometer sample (TRIAD: up from the accelerometer, west = up × m). Without
/// a magnetometer the heading is the one of the smallest rotation taking sensor z to
/// up.
pub fn initial_orientation(acc: &Vector3<f64>, mag: Option<&Vector3<f64>>) -> UnitQuaternion<f64> {
    let Some(up) = acc.try_normalize(1e-12) else {
        return UnitQuaternion::identity();
    };
    if let Some(m) = mag
        && let Some(west) = up.cross(m).try_normalize(1e-9)
    {
        let north = west.cross(&up);
        // Columns: earth axes in sensor coordinates → R_SE; R_ES is its transpose.
        let r_se =
            Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[north, west, up]));
        return UnitQuaternion::from_rotation_matrix(&r_se.inverse());
    }
    // R_ES maps `up` (sensor) to z (earth).
    UnitQuaternion::rotation_between(&up, &Vector3::z()).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    })
}

/// Fuse uniformly sampled streams (`rate_hz`) into orientations, one per sample.
/// `gyro_bias` (rad/s) is subtracted from every gyroscope sample.
pub fn fuse(
    gyro: &[Vector3<f64>],
    acc: &[Vector3<f64>],
    mag: Option<&[Vector3<f64>]>,
    rate_hz: f64,
    gyro_bias: &Vector3<f64>,
    cfg: &MadgwickConfig,
) -> Vec<UnitQuaternion<f64>> {
    let n = gyro.len().min(acc.len());
    if n == 0 {
        return Vec::new();
    }
    let mag = mag.filter(|m| m.len() >= n && cfg.use_magnetometer);
    let q0 = if cfg.init_from_sensors {
        initial_orientation(&acc[0], mag.map(|m| &m[0]))
    } else {
        UnitQuaternion::identity()
    };
    fuse_from(gyro, acc, mag, rate_hz, gyro_bias, cfg, q0)
}

/// [`fuse`] from a given initial orientation `q0` (e.g. from the mean accelerometer
/// and magnetometer readings of a rest interval, see [`initial_orientation`]).
pub fn fuse_from(
    gyro: &[Vector3<f64>],
    acc: &[Vector3<f64>],
    mag: Option<&[Vector3<f64>]>,
    rate_hz: f64,
    gyro_bias: &Vector3<f64>,
    cfg: &MadgwickConfig,
    q0: UnitQuaternion<f64>,
) -> Vec<UnitQuaternion<f64>> {
    let n = gyro.len().min(acc.len());
    if n == 0 {
        return Vec::new();
    }
    let mag = mag.filter(|m| m.len() >= n && cfg.use_magnetometer);
    let mut f = Madgwick::new(*cfg, q0);
    let dt = 1.0 / rate_hz;
    let mut out = Vec::with_capacity(n);
    out.push(q0);
    for i in 1..n {
        // Rate over the interval (i−1, i]: the mean of its end samples.
        let w = (gyro[i - 1] + gyro[i]) * 0.5 - gyro_bias;
        f.update(&w, &acc[i], mag.map(|m| &m[i]), dt);
        out.push(f.orientation());
    }
    out
}

/// Mean gyroscope reading over `samples` (rad/s): the bias when the sensor is at rest.
pub fn gyro_bias(gyro: &[Vector3<f64>], samples: std::ops::Range<usize>) -> Vector3<f64> {
    let s = &gyro[samples.start.min(gyro.len())..samples.end.min(gyro.len())];
    if s.is_empty() {
        return Vector3::zeros();
    }
    s.iter().sum::<Vector3<f64>>() / s.len() as f64
}

/// Geodesic angle (rad, in [0, π]) between two orientations.
pub fn angle_between(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    let d = a.coords.dot(&b.coords).abs().min(1.0);
    2.0 * d.acos()
}

/// Inclination difference (rad): the angle between the two orientations' estimates
/// of the vertical in sensor axes. Independent of heading (and of the earth frame's
/// heading convention).
pub fn tilt_between(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    let za = a.inverse_transform_vector(&Vector3::z());
    let zb = b.inverse_transform_vector(&Vector3::z());
    za.dot(&zb).clamp(-1.0, 1.0).acos()
}

/// How a fused orientation compares with a device's own quaternions.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DeviceComparison {
    /// Samples compared (after the start-up ramp).
    pub samples: usize,
    /// RMS geodesic angle between fused and device orientation (deg).
    pub rms_angle_deg: f64,
    /// RMS geodesic angle after removing the best constant rotation between the two
    /// earth frames (deg): the device may reference heading differently.
    pub rms_angle_aligned_deg: f64,
    /// Angle of that constant earth-frame rotation (deg).
    pub earth_offset_deg: f64,
    /// RMS inclination difference (deg; heading-independent).
    pub rms_tilt_deg: f64,
    /// Largest inclination difference (deg).
    pub max_tilt_deg: f64,
    /// `true` when the device's quaternions had to be conjugated (earth → sensor
    /// convention, as the original x-IMU exports).
    pub device_conjugated: bool,
}

/// Compare fused orientations with the device's (same grid), skipping the first
/// `skip` samples. The device convention (sensor → earth or its conjugate) is the one
/// that agrees better once the constant offset between the two earth frames is removed.
pub fn compare_with_device(
    fused: &[UnitQuaternion<f64>],
    device: &[UnitQuaternion<f64>],
    skip: usize,
) -> DeviceComparison {
    let n = fused.len().min(device.len());
    let f = &fused[skip.min(n)..n];
    let one = |conj: bool| -> DeviceComparison {
        let dev: Vec<UnitQuaternion<f64>> = device[skip.min(n)..n]
            .iter()
            .map(|d| if conj { d.inverse() } else { *d })
            .collect();
        let m = f.len().max(1) as f64;
        let rms = |off: &UnitQuaternion<f64>| -> f64 {
            let s: f64 = f
                .iter()
                .zip(&dev)
                .map(|(a, d)| angle_between(a, &(off * d)).powi(2))
                .sum();
            (s / m).sqrt()
        };
        let offsets: Vec<UnitQuaternion<f64>> =
            f.iter().zip(&dev).map(|(a, d)| a * d.inverse()).collect();
        let off = crate::imu::calibration::mean_orientation(&offsets).unwrap_or_default();
        let tilts: Vec<f64> = f
            .iter()
            .zip(&dev)
            .map(|(a, d)| tilt_between(a, d))
            .collect();
        DeviceComparison {
            samples: f.len(),
            rms_angle_deg: rms(&UnitQuaternion::identity()).to_degrees(),
            rms_angle_aligned_deg: rms(&off).to_degrees(),
            earth_offset_deg: off.angle().to_degrees(),
            rms_tilt_deg: (tilts.iter().map(|t| t * t).sum::<f64>() / m)
                .sqrt()
                .to_degrees(),
            max_tilt_deg: tilts.iter().cloned().fold(0.0, f64::max).to_degrees(),
            device_conjugated: conj,
        }
    };
    let (a, b) = (one(false), one(true));
    if b.rms_angle_aligned_deg < a.rms_angle_aligned_deg {
        b
    } else {
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f_obj(q: &Quaternion<f64>, d: &Vector3<f64>, s: &Vector3<f64>) -> Vector3<f64> {
        // Non-normalised q on purpose: this is Madgwick's f(q) as a polynomial.
        (q.conjugate() * Quaternion::from_imag(*d) * q).imag() - s
    }

    #[test]
    fn gradient_matches_numerical_jacobian() {
        let q = UnitQuaternion::from_euler_angles(0.3, -0.7, 1.9).into_inner();
        let d = Vector3::new(0.4, 0.0, -0.9).normalize();
        let s = Vector3::new(0.1, 0.5, 0.8).normalize();
        let g = objective_gradient(&q, &d, &s);
        let h = 1e-7;
        let f0 = |q: &Quaternion<f64>| 0.5 * f_obj(q, &d, &s).norm_squared();
        for k in 0..4 {
            let mut qp = q;
            let mut qm = q;
            qp.coords[k] += h;
            qm.coords[k] -= h;
            let num = (f0(&qp) - f0(&qm)) / (2.0 * h);
            assert!(
                (num - g.coords[k]).abs() < 1e-6,
                "component {k}: {num} vs {}",
                g.coords[k]
            );
        }
    }

    #[test]
    fn initial_orientation_maps_gravity_and_north() {
        let truth = UnitQuaternion::from_euler_angles(0.2, -0.4, 2.5);
        let m_e = Vector3::new(0.5, 0.0, -0.866);
        let acc = truth.inverse_transform_vector(&Vector3::z());
        let mag = truth.inverse_transform_vector(&m_e);
        let q = initial_orientation(&acc, Some(&mag));
        assert!(angle_between(&q, &truth) < 1e-9);
    }
}
