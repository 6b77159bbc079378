//! The IMU effect library: what a sensor can do that the fitted arm does not model.
//! Every effect acts on the raw sensor streams of one sensor ([`ImuEffect::apply`],
//! the data as the effect would have made them); its linear signature is the central
//! difference of the whole residual (re-synchronised, re-calibrated, re-fitted) in each
//! parameter, so what the calibration and the fit absorb is in the signature.
//!
//! * `gyro_bias:SENSOR` — `ω' = ω + b` (3 parameters, °/s).
//! * `accel_bias:SENSOR` — `f' = f + b` (3, mg).
//! * `misalignment:SENSOR` — the inertial axes turned by a small rotation `δ` from the
//!   frame the orientation (and so the calibration) refers to: `ω' = R(δ)ᵀω`,
//!   `f' = R(δ)ᵀf` (3, deg; first order `r = −δ × s`). With orientations fused from the
//!   same gyroscope and accelerometer the calibration absorbs it (signature ≈ 0: the
//!   confound report says so).
//! * `time_offset:SENSOR` — the sensor's samples are late by `τ` against the common
//!   clock: the value stamped `t` is the motion at `t − τ` (1, ms; first order
//!   `r = −τ ṡ`). A common offset of all sensors is invisible (the model is fitted to
//!   the same data), so the first sensor (upper arm) is the time reference and the
//!   other two carry the offsets, relative to it.

use nalgebra::{UnitQuaternion, Vector3};

use crate::gap::effects::Param;
use crate::imu::sync::slerp;
use crate::io::imu::{ImuSensor, Stream3};

/// Effect kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum ImuEffectKind {
    /// Gyroscope bias.
    GyroBias,
    /// Accelerometer bias.
    AccelBias,
    /// Inertial axes misaligned with the orientation frame.
    Misalignment,
    /// Time offset of one sensor against the others.
    TimeOffset,
}

impl ImuEffectKind {
    /// Name prefix.
    pub fn name(&self) -> &'static str {
        match self {
            ImuEffectKind::GyroBias => "gyro_bias",
            ImuEffectKind::AccelBias => "accel_bias",
            ImuEffectKind::Misalignment => "misalignment",
            ImuEffectKind::TimeOffset => "time_offset",
        }
    }
}

/// One effect on one sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct ImuEffect {
    /// Kind.
    pub kind: ImuEffectKind,
    /// Sensor index (upper arm, lower arm, hand).
    pub sensor: usize,
    /// Sensor name.
    pub sensor_name: String,
}

fn p(
    name: &str,
    unit: &'static str,
    to_si: f64,
    bound: f64,
    prior_sd: f64,
    lit: &'static str,
) -> Param {
    Param {
        name: name.to_string(),
        unit,
        to_si,
        bounds: (-bound, bound),
        prior_sd,
        literature: lit,
    }
}

const XYZ: [&str; 3] = ["x", "y", "z"];

impl ImuEffect {
    /// `kind:sensor`.
    pub fn name(&self) -> String {
        format!("{}:{}", self.kind.name(), self.sensor_name)
    }

    /// Where it acts.
    pub fn acts(&self) -> String {
        match self.kind {
            ImuEffectKind::GyroBias => format!("{} gyroscope, all frames", self.sensor_name),
            ImuEffectKind::AccelBias => format!("{} accelerometer, all frames", self.sensor_name),
            ImuEffectKind::Misalignment => format!(
                "{} gyroscope and accelerometer, ∝ the signal (gravity at rest)",
                self.sensor_name
            ),
            ImuEffectKind::TimeOffset => format!(
                "{} and the sensors it moves relative to, ∝ the rate of change (movements)",
                self.sensor_name
            ),
        }
    }

    /// Parameters (display units, bounds, priors and the literature's range).
    pub fn params(&self) -> Vec<Param> {
        let deg = std::f64::consts::PI / 180.0;
        match self.kind {
            ImuEffectKind::GyroBias => XYZ
                .iter()
                .map(|a| {
                    p(
                        &format!("b{a}"),
                        "deg/s",
                        deg,
                        10.0,
                        1.0,
                        "MEMS gyroscope turn-on bias 0.1–1 °/s (x-IMU3 datasheet ±0.5 °/s typical after calibration)",
                    )
                })
                .collect(),
            ImuEffectKind::AccelBias => XYZ
                .iter()
                .map(|a| {
                    p(
                        &format!("b{a}"),
                        "mg",
                        1e-3 * crate::io::imu::G,
                        200.0,
                        20.0,
                        "MEMS accelerometer zero-g offset 5–60 mg (consumer to tactical grade)",
                    )
                })
                .collect(),
            ImuEffectKind::Misalignment => XYZ
                .iter()
                .map(|a| {
                    p(
                        &format!("d{a}"),
                        "deg",
                        deg,
                        15.0,
                        2.0,
                        "inertial-axis to AHRS-frame misalignment 0.1–1°; calibration-posture errors 2–10° (Picerno 2017)",
                    )
                })
                .collect(),
            ImuEffectKind::TimeOffset => vec![p(
                "dt",
                "ms",
                1e-3,
                200.0,
                20.0,
                "unsynchronised wireless IMUs: 5–50 ms between devices (UDP/BLE latency)",
            )],
        }
    }

    /// Central-difference step (SI) per parameter.
    pub fn step_si(&self) -> f64 {
        match self.kind {
            ImuEffectKind::GyroBias => 0.2f64.to_radians(),
            ImuEffectKind::AccelBias => 5e-3 * crate::io::imu::G,
            ImuEffectKind::Misalignment => 0.5f64.to_radians(),
            ImuEffectKind::TimeOffset => 2e-3,
        }
    }

    /// The sensor as the effect with parameters `theta_si` (SI) would have recorded
    /// it. `apply(apply(s, θ), −θ)` is `s` (exactly for biases and misalignment, up to
    /// interpolation for a time offset): the correction of an effect is `−θ`.
    pub fn apply(&self, s: &ImuSensor, theta_si: &[f64]) -> ImuSensor {
        let mut out = s.clone();
        let v3 = |t: &[f64]| Vector3::new(t[0], t[1], t[2]);
        let map = |st: &mut Option<Stream3>, f: &dyn Fn(Vector3<f64>) -> Vector3<f64>| {
            if let Some(st) = st {
                for v in &mut st.values {
                    *v = f(*v);
                }
            }
        };
        match self.kind {
            ImuEffectKind::GyroBias => {
                let b = v3(theta_si);
                map(&mut out.gyro, &|w| w + b);
            }
            ImuEffectKind::AccelBias => {
                let b = v3(theta_si);
                map(&mut out.acc, &|f| f + b);
            }
            ImuEffectKind::Misalignment => {
                let r = UnitQuaternion::from_scaled_axis(v3(theta_si)).inverse();
                map(&mut out.gyro, &|w| r * w);
                map(&mut out.acc, &|f| r * f);
            }
            ImuEffectKind::TimeOffset => {
                let tau = theta_si[0];
                for st in [&mut out.gyro, &mut out.acc, &mut out.mag, &mut out.high_g]
                    .into_iter()
                    .flatten()
                {
                    st.values = delay(&st.time_s, &st.values, tau, |a, b, u| a + (b - a) * u);
                }
                if let Some((t, q)) = &mut out.quaternion {
                    *q = delay(t, q, tau, slerp);
                }
            }
        }
        out
    }
}

/// Values at `t_i − τ` for every stamp `t_i` (stamps may be out of order or
/// repeated: the series is interpolated in time order, held at its ends).
fn delay<T: Clone>(t: &[f64], v: &[T], tau: f64, lerp: impl Fn(&T, &T, f64) -> T) -> Vec<T> {
    let n = t.len().min(v.len());
    let mut idx: Vec<usize> = (0..n).filter(|&i| t[i].is_finite()).collect();
    idx.sort_by(|&a, &b| t[a].total_cmp(&t[b]));
    let ts: Vec<f64> = idx.iter().map(|&i| t[i]).collect();
    (0..n)
        .map(|i| {
            if idx.is_empty() || !t[i].is_finite() {
                return v[i].clone();
            }
            let x = t[i] - tau;
            let j = ts.partition_point(|&s| s <= x);
            if j == 0 {
                v[idx[0]].clone()
            } else if j >= ts.len() {
                v[idx[ts.len() - 1]].clone()
            } else {
                let (a, b) = (ts[j - 1], ts[j]);
                let u = if b > a { (x - a) / (b - a) } else { 0.0 };
                lerp(&v[idx[j - 1]], &v[idx[j]], u)
            }
        })
        .collect()
}

/// The library for three sensors named `names`, restricted to the effects whose name
/// starts with one of `only` (all when `None`).
pub fn library(names: &[String; 3], only: Option<&[String]>) -> Vec<ImuEffect> {
    let mut out = Vec::new();
    for kind in [
        ImuEffectKind::GyroBias,
        ImuEffectKind::AccelBias,
        ImuEffectKind::Misalignment,
        ImuEffectKind::TimeOffset,
    ] {
        for (k, n) in names.iter().enumerate() {
            // The first sensor is the time reference: a common offset of all
            // sensors is invisible, so only the others' offsets relative to it are
            // parameters (three would be exactly degenerate).
            if kind == ImuEffectKind::TimeOffset && k == 0 {
                continue;
            }
            let e = ImuEffect {
                kind,
                sensor: k,
                sensor_name: n.clone(),
            };
            if only.is_none_or(|o| o.iter().any(|x| e.name().starts_with(x.as_str()))) {
                out.push(e);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delay_shifts_a_ramp_and_undoes_itself() {
        let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
        let v: Vec<f64> = t.iter().map(|x| 3.0 * x).collect();
        let d = delay(&t, &v, 0.025, |a, b, u| a + (b - a) * u);
        // Interior: 3 (t − τ).
        for i in 5..100 {
            assert!((d[i] - 3.0 * (t[i] - 0.025)).abs() < 1e-12);
        }
        let back = delay(&t, &d, -0.025, |a, b, u| a + (b - a) * u);
        for i in 5..95 {
            assert!((back[i] - v[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn misalignment_turns_gravity_by_the_rotation() {
        let e = ImuEffect {
            kind: ImuEffectKind::Misalignment,
            sensor: 0,
            sensor_name: "a".into(),
        };
        let s = ImuSensor {
            name: "a".into(),
            device: crate::io::imu::ImuDevice::XImu3,
            gyro: None,
            acc: Some(Stream3 {
                time_s: vec![0.0],
                values: vec![Vector3::new(0.0, 0.0, 9.81)],
                unit: "m/s^2".into(),
            }),
            mag: None,
            high_g: None,
            quaternion: None,
        };
        let d = 0.01;
        let out = e.apply(&s, &[d, 0.0, 0.0]);
        // First order: f' = f − δ × f = (0, δ g, g).
        let f = out.acc.unwrap().values[0];
        assert!((f.y - d * 9.81).abs() < 1e-3 * d * 9.81);
        assert!((f.norm() - 9.81).abs() < 1e-12);
    }
}
