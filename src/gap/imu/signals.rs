//! G4 signals of one arm trial: what the fitted planar arm predicts each sensor
//! measures, the residual (measured − model), the phases, the measured noise and the
//! re-synthesised sensors of the twin.
//!
//! Model at the sensor pose (lab frame `L`: x forward in the plane of motion, z up;
//! segment k at the absolute angle `φ_k = q₁ + … + q_k`, turning about `−y_L`):
//! * orientation `R_ES = R_EL · R_y(−φ_k) · R_SBᵀ` (calibrated `R_EL`, `R_SB`),
//! * angular rate `ω_S = R_ESᵀ R_EL (−ŷ φ̇_k)` (rad/s),
//! * specific force `f_S = R_ESᵀ (R_EL a_L + g ẑ_E)` (m/s², `g` = 9.81 as in `arm3`),
//!   `a_L = Σ_{j<k} l_j (e⊥(φ_j) φ̈_j − e(φ_j) φ̇_j²) + x (e⊥ φ̈_k − e φ̇_k²) + z (−e φ̈_k − e⊥ φ̇_k²)`,
//!   `e(φ) = (cos φ, 0, sin φ)`, `e⊥(φ) = (−sin φ, 0, cos φ)`, `(x, z)` the sensor's
//!   in-plane position on its segment.
//!
//! `study.toml` does not give where a sensor sits on its segment, so `(x, z)` is part of
//! the fitted model: linear least squares of the accelerometer on the two lever-arm
//! columns, with a weak prior at `(l/2, 0)` (the out-of-plane offset does not act in a
//! planar motion).

use nalgebra::{Matrix2, UnitQuaternion, Vector2, Vector3};

use super::{ArmFit, N_COMP, SensorSeries};
use crate::imu::calibration::planar_segment;
use crate::imu::sync::slerp;
use crate::io::imu::{ImuSensor, Stream3};

/// Gravity of the model (m/s²; `arm3`'s).
pub const G_MODEL: f64 = 9.81;
/// A frame is `moving` when the fastest segment turns faster than this fraction of
/// the trial's peak segment rate.
pub const MOVING_FRACTION: f64 = 0.15;
/// Phase names.
pub const PHASES: [&str; 2] = ["still", "moving"];

fn e(phi: f64) -> Vector3<f64> {
    Vector3::new(phi.cos(), 0.0, phi.sin())
}
fn eperp(phi: f64) -> Vector3<f64> {
    Vector3::new(-phi.sin(), 0.0, phi.cos())
}

/// Absolute segment angle, rate and angular acceleration of segment `k` at frame `f`.
fn absolute(fit: &ArmFit, k: usize, f: usize) -> (f64, f64, f64) {
    let (mut p, mut w, mut a) = (0.0, 0.0, 0.0);
    for j in 0..=k {
        p += fit.q[j][f];
        w += fit.qd[j][f];
        a += fit.qdd[j][f];
    }
    (p, w, a)
}

/// The model's prediction of one sensor per frame.
#[derive(Debug, Clone)]
pub struct ModelSensor {
    /// Angular rate (rad/s, sensor axes).
    pub gyro: Vec<Vector3<f64>>,
    /// Specific force (m/s², sensor axes).
    pub acc: Vec<Vector3<f64>>,
    /// Orientation sensor → earth.
    pub quat: Vec<UnitQuaternion<f64>>,
    /// Fitted in-plane position `(x, z)` on the segment (m).
    pub position_m: [f64; 2],
}

/// The model's sensors of a fitted trial (sensor positions fitted to `measured`).
pub fn model_sensors(fit: &ArmFit, measured: &[SensorSeries; 3]) -> [ModelSensor; 3] {
    let n = fit.time_s.len();
    let r_el = fit.lab_in_earth;
    std::array::from_fn(|k| {
        let r_bs = fit.sensor_to_segment[k].inverse();
        let mut quat = Vec::with_capacity(n);
        let mut gyro = Vec::with_capacity(n);
        // Specific force without the lever arm, and the two lever-arm columns.
        let mut f0 = Vec::with_capacity(n);
        let mut cu = Vec::with_capacity(n);
        let mut cv = Vec::with_capacity(n);
        for f in 0..n {
            let mut a = Vector3::zeros();
            for j in 0..k {
                let (p, w, al) = absolute(fit, j, f);
                a += (eperp(p) * al - e(p) * w * w) * fit.lengths_m[j];
            }
            let (p, w, al) = absolute(fit, k, f);
            let r_es = r_el * planar_segment(p) * r_bs;
            let r_se = r_es.inverse();
            quat.push(r_es);
            gyro.push(r_se * (r_el * (-Vector3::y() * w)));
            f0.push(r_se * (r_el * a + Vector3::z() * G_MODEL));
            cu.push(r_se * (r_el * (eperp(p) * al - e(p) * w * w)));
            cv.push(r_se * (r_el * (-e(p) * al - eperp(p) * w * w)));
        }
        // Lever arm by least squares with a weak prior at (l/2, 0): the prior carries
        // the weight of 1 % of a frame of 1 rad/s² per metre, so it only decides when
        // the trial does not move.
        let p0 = Vector2::new(0.5 * fit.lengths_m[k], 0.0);
        let lam = 1e-2;
        let mut a = Matrix2::identity() * lam;
        let mut b = p0 * lam;
        for f in 0..n {
            let d = measured[k].acc[f] - f0[f];
            if !d.iter().all(|x| x.is_finite()) {
                continue;
            }
            a[(0, 0)] += cu[f].dot(&cu[f]);
            a[(0, 1)] += cu[f].dot(&cv[f]);
            a[(1, 1)] += cv[f].dot(&cv[f]);
            b[0] += cu[f].dot(&d);
            b[1] += cv[f].dot(&d);
        }
        a[(1, 0)] = a[(0, 1)];
        let p = a.lu().solve(&b).unwrap_or(p0);
        let acc = (0..n)
            .map(|f| f0[f] + cu[f] * p[0] + cv[f] * p[1])
            .collect();
        ModelSensor {
            gyro,
            acc,
            quat,
            position_m: [p[0], p[1]],
        }
    })
}

/// Residual `measured − model` per frame, `[6k + c]`: sensor k, `c` 0–2 gyro (rad/s),
/// 3–5 specific force (m/s²), sensor axes; NaN where the measurement is not finite.
pub fn residual(measured: &[SensorSeries; 3], model: &[ModelSensor; 3]) -> Vec<[f64; N_COMP]> {
    let n = model[0].gyro.len();
    (0..n)
        .map(|f| {
            let mut r = [f64::NAN; N_COMP];
            for k in 0..3 {
                let dg = measured[k].gyro[f] - model[k].gyro[f];
                let da = measured[k].acc[f] - model[k].acc[f];
                for c in 0..3 {
                    r[6 * k + c] = dg[c];
                    r[6 * k + 3 + c] = da[c];
                }
            }
            r
        })
        .collect()
}

/// Phase index per frame (into [`PHASES`]) from the fitted motion.
pub fn phases(fit: &ArmFit) -> Vec<usize> {
    let n = fit.time_s.len();
    let speed: Vec<f64> = (0..n)
        .map(|f| {
            (0..3)
                .map(|k| absolute(fit, k, f).1.abs())
                .fold(0.0, f64::max)
        })
        .collect();
    let peak = speed.iter().cloned().fold(0.0, f64::max);
    speed
        .iter()
        .map(|s| usize::from(peak > 0.0 && *s > MOVING_FRACTION * peak))
        .collect()
}

/// White noise of one sensor measured on the reference (still) interval.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SensorNoise {
    /// Gyroscope SD per axis (rad/s).
    pub gyro: [f64; 3],
    /// Accelerometer SD per axis (m/s²).
    pub acc: [f64; 3],
    /// Orientation white noise per axis (rad).
    pub quat: f64,
}

/// `σ² = E[(x_{i+1} − x_i)²] / 2` over the raw samples (time order) of `s` stamped in
/// the reference interval `[t0, t1]` (device clock, s): white noise, insensitive to
/// a slow drift of the posture. Raw samples, not the synchronised ones: resampling
/// onto the common clock averages neighbours and colours the noise.
pub fn measure_noise(s: &ImuSensor, t0: f64, t1: f64) -> SensorNoise {
    fn in_window<T: Clone>(t: &[f64], v: &[T], t0: f64, t1: f64) -> Vec<T> {
        let mut idx: Vec<usize> = (0..t.len().min(v.len()))
            .filter(|&i| t[i] >= t0 && t[i] <= t1)
            .collect();
        idx.sort_by(|&a, &b| t[a].total_cmp(&t[b]));
        idx.into_iter().map(|i| v[i].clone()).collect()
    }
    let sd = |st: &Option<Stream3>| -> [f64; 3] {
        let Some(st) = st else { return [0.0; 3] };
        let v = in_window(&st.time_s, &st.values, t0, t1);
        std::array::from_fn(|c| {
            let (mut ss, mut m) = (0.0, 0usize);
            for w in v.windows(2) {
                let d = w[1][c] - w[0][c];
                if d.is_finite() {
                    ss += d * d;
                    m += 1;
                }
            }
            (ss / (2.0 * m.max(1) as f64)).sqrt()
        })
    };
    let quat = s.quaternion.as_ref().map_or(0.0, |(t, q)| {
        let v = in_window(t, q, t0, t1);
        let (mut ss, mut m) = (0.0, 0usize);
        for w in v.windows(2) {
            ss += (w[0].inverse() * w[1]).scaled_axis().norm_squared();
            m += 1;
        }
        (ss / (6.0 * m.max(1) as f64)).sqrt()
    });
    SensorNoise {
        gyro: sd(&s.gyro),
        acc: sd(&s.acc),
        quat,
    }
}

/// SplitMix64 with Box–Muller normals (deterministic replicas).
pub struct Rng(u64);

impl Rng {
    /// A generator for `seed`.
    pub fn new(seed: u64) -> Rng {
        Rng(seed ^ 0x6A09_E667_F3BC_C908)
    }
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// A standard normal deviate.
    pub fn normal(&mut self) -> f64 {
        let u1 = ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64).max(1e-300);
        let u2 = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
    fn vec(&mut self, sd: &[f64; 3]) -> Vector3<f64> {
        Vector3::new(
            sd[0] * self.normal(),
            sd[1] * self.normal(),
            sd[2] * self.normal(),
        )
    }
}

/// Catmull–Rom value of the grid series `v` at fractional index `x` (held at the ends).
fn cubic(v: &[Vector3<f64>], x: f64) -> Vector3<f64> {
    let n = v.len();
    let x = x.clamp(0.0, (n - 1) as f64);
    let i = (x.floor() as usize).min(n.saturating_sub(2));
    let u = x - i as f64;
    let at = |j: isize| v[j.clamp(0, n as isize - 1) as usize];
    let (p0, p1, p2, p3) = (
        at(i as isize - 1),
        at(i as isize),
        at(i as isize + 1),
        at(i as isize + 2),
    );
    let (u2, u3) = (u * u, u * u * u);
    (p1 * 2.0
        + (p2 - p0) * u
        + (p0 * 2.0 - p1 * 5.0 + p2 * 4.0 - p3) * u2
        + (p1 * 3.0 - p0 - p2 * 3.0 + p3) * u3)
        * 0.5
}

/// One twin sensor: the model's signals at the recording's own raw time stamps (so
/// the synchronisation resamples the twin exactly as it resampled the recording),
/// plus fresh white noise with the measured SDs (gyroscope, accelerometer,
/// orientation). No magnetometer.
pub fn twin_sensor(
    like: &ImuSensor,
    fit: &ArmFit,
    model: &ModelSensor,
    noise: &SensorNoise,
    rng: &mut Rng,
) -> ImuSensor {
    let idx = |t: f64| (t - fit.start_device_s) * fit.rate_hz;
    let stream = |st: &Option<Stream3>, series: &[Vector3<f64>], sd: &[f64; 3], rng: &mut Rng| {
        st.as_ref().map(|st| Stream3 {
            time_s: st.time_s.clone(),
            values: st
                .time_s
                .iter()
                .map(|&t| cubic(series, idx(t)) + rng.vec(sd))
                .collect(),
            unit: st.unit.clone(),
        })
    };
    let gyro = stream(&like.gyro, &model.gyro, &noise.gyro, rng);
    let acc = stream(&like.acc, &model.acc, &noise.acc, rng);
    let q = [noise.quat; 3];
    let n = model.quat.len();
    let quaternion = like.quaternion.as_ref().map(|(t, _)| {
        let v = t
            .iter()
            .map(|&t| {
                let x = idx(t).clamp(0.0, (n - 1) as f64);
                let i = (x.floor() as usize).min(n.saturating_sub(2));
                let r = slerp(
                    &model.quat[i],
                    &model.quat[(i + 1).min(n - 1)],
                    x - i as f64,
                );
                r * UnitQuaternion::from_scaled_axis(rng.vec(&q))
            })
            .collect();
        (t.clone(), v)
    });
    ImuSensor {
        name: like.name.clone(),
        device: like.device,
        gyro,
        acc,
        mag: None,
        high_g: None,
        quaternion,
    }
}
