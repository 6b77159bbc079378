//! Put several IMUs on one clock: clean each stream's time stamps (sort out-of-order
//! samples, drop duplicates and non-finite rows, count dropped samples from the gaps),
//! then resample every stream onto a common grid over the interval all sensors cover
//! (linear interpolation for vectors, shortest-path slerp for quaternions).
//!
//! Unlike [`crate::io::imu::synchronise`], which refuses unordered time stamps, this
//! repairs and reports them, and it carries the magnetometer.

use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

use super::ImuError;
use crate::io::imu::{ImuSensor, Stream3};

/// What was found in one stream's time stamps.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StreamReport {
    /// Sensor name.
    pub sensor: String,
    /// `gyroscope`, `accelerometer`, `magnetometer` or `quaternion`.
    pub stream: &'static str,
    /// Rows in the file.
    pub samples: usize,
    /// Median sample rate (Hz) after sorting.
    pub rate_hz: f64,
    /// Rows whose time stamp is earlier than the previous row's (sorted back).
    pub out_of_order: usize,
    /// Rows repeating an earlier time stamp (dropped, the first kept).
    pub duplicates: usize,
    /// Rows with a non-finite value (dropped).
    pub non_finite: usize,
    /// Samples missing from the gaps longer than 1.5 median steps.
    pub dropped: usize,
    /// Longest interval between consecutive time stamps (s).
    pub max_gap_s: f64,
}

/// Per sensor: the worst of its streams (streams of one device usually share their
/// time stamps, so their defects are not added up).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorSyncSummary {
    /// Sensor name.
    pub sensor: String,
    /// Out-of-order samples.
    pub out_of_order: usize,
    /// Duplicate time stamps.
    pub duplicates: usize,
    /// Non-finite rows.
    pub non_finite: usize,
    /// Dropped samples.
    pub dropped: usize,
    /// Longest gap (s).
    pub max_gap_s: f64,
}

/// Summarise stream reports per sensor (in first-appearance order).
pub fn summarise(reports: &[StreamReport]) -> Vec<SensorSyncSummary> {
    let mut out: Vec<SensorSyncSummary> = Vec::new();
    for r in reports {
        let k = match out.iter().position(|s| s.sensor == r.sensor) {
            Some(k) => k,
            None => {
                out.push(SensorSyncSummary {
                    sensor: r.sensor.clone(),
                    out_of_order: 0,
                    duplicates: 0,
                    non_finite: 0,
                    dropped: 0,
                    max_gap_s: 0.0,
                });
                out.len() - 1
            }
        };
        let s = &mut out[k];
        s.out_of_order = s.out_of_order.max(r.out_of_order);
        s.duplicates = s.duplicates.max(r.duplicates);
        s.non_finite = s.non_finite.max(r.non_finite);
        // The magnetometer often runs slower: its gaps are not the inertial ones.
        if r.stream != "magnetometer" {
            s.dropped = s.dropped.max(r.dropped);
            s.max_gap_s = s.max_gap_s.max(r.max_gap_s);
        }
    }
    out
}

/// One sensor on the common grid.
#[derive(Debug, Clone, PartialEq)]
pub struct SyncedSensor {
    /// Sensor name.
    pub name: String,
    /// Angular rate (rad/s).
    pub gyro: Vec<Vector3<f64>>,
    /// Specific force (m/s²).
    pub acc: Vec<Vector3<f64>>,
    /// Magnetic field (µT or a.u.), when the sensor has a magnetometer.
    pub mag: Option<Vec<Vector3<f64>>>,
    /// On-board orientation (sensor → earth), when the device reports one.
    pub quat: Option<Vec<UnitQuaternion<f64>>>,
}

/// Sensors resampled on one grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Synced {
    /// Time (s) from the first common sample.
    pub time_s: Vec<f64>,
    /// Device-clock time (s) of the first common sample.
    pub start_device_s: f64,
    /// Grid rate (Hz).
    pub rate_hz: f64,
    /// Sensors in input order.
    pub sensors: Vec<SyncedSensor>,
    /// One report per input stream.
    pub reports: Vec<StreamReport>,
}

/// Sort by time, drop duplicates and non-finite rows; report.
fn clean<T: Clone>(
    sensor: &str,
    stream: &'static str,
    t: &[f64],
    v: &[T],
    finite: impl Fn(&T) -> bool,
) -> (Vec<f64>, Vec<T>, StreamReport) {
    let out_of_order = t.windows(2).filter(|w| w[1] < w[0]).count();
    let mut idx: Vec<usize> = (0..t.len().min(v.len()))
        .filter(|&i| t[i].is_finite())
        .collect();
    idx.sort_by(|&a, &b| t[a].total_cmp(&t[b]));
    // Duplicates and gaps from the time stamps alone; rows with non-finite values are
    // removed after that (counted once, as non-finite, not again as dropped).
    let mut kept: Vec<usize> = Vec::with_capacity(idx.len());
    let mut duplicates = 0;
    for i in idx {
        if kept.last().is_some_and(|&j| t[j] == t[i]) {
            duplicates += 1;
        } else {
            kept.push(i);
        }
    }
    let stamps: Vec<f64> = kept.iter().map(|&i| t[i]).collect();
    let mut dts: Vec<f64> = stamps.windows(2).map(|w| w[1] - w[0]).collect();
    let max_gap_s = dts.iter().cloned().fold(0.0, f64::max);
    dts.sort_by(f64::total_cmp);
    let med = dts.get(dts.len() / 2).copied().unwrap_or(f64::NAN);
    let dropped = if med > 0.0 {
        stamps
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|&d| d > 1.5 * med)
            .map(|d| ((d / med).round() as usize).saturating_sub(1))
            .sum()
    } else {
        0
    };
    let non_finite = t.len().min(v.len())
        - t.iter().take(v.len()).filter(|x| x.is_finite()).count()
        + kept.iter().filter(|&&i| !finite(&v[i])).count();
    let (ts, vs): (Vec<f64>, Vec<T>) = kept
        .iter()
        .filter(|&&i| finite(&v[i]))
        .map(|&i| (t[i], v[i].clone()))
        .unzip();
    let report = StreamReport {
        sensor: sensor.to_string(),
        stream,
        samples: t.len(),
        rate_hz: 1.0 / med,
        out_of_order,
        duplicates,
        non_finite,
        dropped,
        max_gap_s,
    };
    (ts, vs, report)
}

fn interp_index(t: &[f64], x: f64) -> (usize, f64) {
    let j = t.partition_point(|&v| v <= x).clamp(1, t.len() - 1);
    let (a, b) = (t[j - 1], t[j]);
    (
        j - 1,
        if b > a {
            ((x - a) / (b - a)).clamp(0.0, 1.0)
        } else {
            0.0
        },
    )
}

/// Shortest-path spherical interpolation.
pub fn slerp(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, u: f64) -> UnitQuaternion<f64> {
    let qa = a.into_inner();
    let mut qb = b.into_inner();
    let mut d = qa.coords.dot(&qb.coords);
    if d < 0.0 {
        qb = -qb;
        d = -d;
    }
    let q = if d > 0.9995 {
        qa * (1.0 - u) + qb * u
    } else {
        let th = d.min(1.0).acos();
        (qa * ((1.0 - u) * th).sin() + qb * (u * th).sin()) / th.sin()
    };
    UnitQuaternion::from_quaternion(q)
}

struct Clean3 {
    t: Vec<f64>,
    v: Vec<Vector3<f64>>,
}

fn clean3(
    sensor: &str,
    stream: &'static str,
    s: &Stream3,
    reports: &mut Vec<StreamReport>,
) -> Clean3 {
    let (t, v, r) = clean(sensor, stream, &s.time_s, &s.values, |x: &Vector3<f64>| {
        x.iter().all(|c| c.is_finite())
    });
    reports.push(r);
    Clean3 { t, v }
}

/// Resample `sensors` onto a common grid at `rate_hz` over the interval they all
/// cover. Every sensor needs a gyroscope and an accelerometer, unless
/// `quaternion_only` is set, in which case only the on-board quaternions are needed.
pub fn synchronise(
    sensors: &[ImuSensor],
    rate_hz: f64,
    quaternion_only: bool,
) -> Result<Synced, ImuError> {
    if sensors.is_empty() || !(rate_hz > 0.0) || !rate_hz.is_finite() {
        return Err(ImuError::Sync(
            "need at least one sensor and a positive sample rate".into(),
        ));
    }
    let mut reports = Vec::new();
    struct C {
        gyro: Option<Clean3>,
        acc: Option<Clean3>,
        mag: Option<Clean3>,
        quat: Option<(Vec<f64>, Vec<UnitQuaternion<f64>>)>,
    }
    let mut cleaned = Vec::new();
    let (mut start, mut end) = (f64::NEG_INFINITY, f64::INFINITY);
    for s in sensors {
        let gyro = s
            .gyro
            .as_ref()
            .map(|g| clean3(&s.name, "gyroscope", g, &mut reports));
        let acc = s
            .acc
            .as_ref()
            .map(|g| clean3(&s.name, "accelerometer", g, &mut reports));
        let mag = s
            .mag
            .as_ref()
            .map(|g| clean3(&s.name, "magnetometer", g, &mut reports));
        let quat = s.quaternion.as_ref().map(|(t, q)| {
            let (t, q, r) = clean(&s.name, "quaternion", t, q, |q: &UnitQuaternion<f64>| {
                q.coords.iter().all(|c| c.is_finite())
            });
            reports.push(r);
            (t, q)
        });
        let need_raw = !quaternion_only;
        let mut spans: Vec<&[f64]> = Vec::new();
        if need_raw {
            match (&gyro, &acc) {
                (Some(g), Some(a)) => {
                    spans.push(&g.t);
                    spans.push(&a.t);
                }
                _ => {
                    return Err(ImuError::Sync(format!(
                        "sensor {}: no gyroscope or accelerometer stream (needed for fusion)",
                        s.name
                    )));
                }
            }
        } else {
            match &quat {
                Some((t, _)) => spans.push(t),
                None => {
                    return Err(ImuError::Sync(format!(
                        "sensor {}: no on-board quaternions",
                        s.name
                    )));
                }
            }
        }
        for t in spans {
            if t.len() < 2 {
                return Err(ImuError::Sync(format!(
                    "sensor {}: fewer than 2 valid samples",
                    s.name
                )));
            }
            start = start.max(t[0]);
            end = end.min(t[t.len() - 1]);
        }
        cleaned.push(C {
            gyro,
            acc,
            mag,
            quat,
        });
    }
    if !(end > start) {
        return Err(ImuError::Sync(format!(
            "the sensors' recordings do not overlap (latest start {start} s, earliest end {end} s)"
        )));
    }
    let n = ((end - start) * rate_hz + 1e-9).floor() as usize + 1;
    let grid: Vec<f64> = (0..n).map(|i| start + i as f64 / rate_hz).collect();
    let lin = |c: &Clean3| -> Vec<Vector3<f64>> {
        if c.t.len() < 2 {
            return vec![Vector3::repeat(f64::NAN); n];
        }
        grid.iter()
            .map(|&x| {
                let (j, u) = interp_index(&c.t, x);
                c.v[j] * (1.0 - u) + c.v[j + 1] * u
            })
            .collect()
    };
    let out = sensors
        .iter()
        .zip(&cleaned)
        .map(|(s, c)| SyncedSensor {
            name: s.name.clone(),
            gyro: c
                .gyro
                .as_ref()
                .map(&lin)
                .unwrap_or_else(|| vec![Vector3::repeat(f64::NAN); n]),
            acc: c
                .acc
                .as_ref()
                .map(&lin)
                .unwrap_or_else(|| vec![Vector3::repeat(f64::NAN); n]),
            mag: c.mag.as_ref().filter(|m| m.t.len() >= 2).map(&lin),
            quat: c.quat.as_ref().filter(|(t, _)| t.len() >= 2).map(|(t, q)| {
                grid.iter()
                    .map(|&x| {
                        let (j, u) = interp_index(t, x);
                        slerp(&q[j], &q[j + 1], u)
                    })
                    .collect()
            }),
        })
        .collect();
    Ok(Synced {
        time_s: grid.iter().map(|t| t - start).collect(),
        start_device_s: start,
        rate_hz,
        sensors: out,
        reports,
    })
}
