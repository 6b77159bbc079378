//! Turning the truth of a synthetic trial into a C3D description: markers (mm) with
//! Gaussian noise, three type-2 force plates with AMTI-style axes, events.
//!
//! Plates: corners in the order `c1 − c2 ∥ +x`, `c1 − c4 ∥ −y` (lab), so the plate axes
//! are lab `(x, −y, −z)` — plate z points down as on AMTI plates. `ORIGIN = (0, 0, −40)`
//! mm: the transducer origin lies 40 mm below the surface centre `C`. Channels
//! `Fx Fy Fz Mx My Mz` (N, N·mm) hold, in plate axes, the force on the subject and the
//! moment about the transducer origin `O = C − R·ORIGIN`:
//! `F_p = Rᵀ F`, `M_p = Rᵀ (n₀ − O × F)` for a wrench `(F, n₀)` about the lab origin.

use nalgebra::{Matrix3, Vector3};

use super::SynthError;
use crate::io::c3d::writer::{C3dSpec, Value};
use crate::spatial::Force;

/// Height of the plate surface above its transducer origin (m), the `ORIGIN` z.
pub const ORIGIN_DEPTH_M: f64 = 0.040;

/// A rectangular plate: surface centre (m, lab), half sizes along lab x and y (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateGeometry {
    /// Centre of the working surface (m, lab).
    pub centre: Vector3<f64>,
    /// Half length along lab x (m).
    pub half_x: f64,
    /// Half width along lab y (m).
    pub half_y: f64,
}

impl PlateGeometry {
    /// Corners in C3D order (m, lab).
    pub fn corners(&self) -> [Vector3<f64>; 4] {
        let c = self.centre;
        let (hx, hy) = (self.half_x, self.half_y);
        [
            Vector3::new(c.x + hx, c.y - hy, c.z),
            Vector3::new(c.x - hx, c.y - hy, c.z),
            Vector3::new(c.x - hx, c.y + hy, c.z),
            Vector3::new(c.x + hx, c.y + hy, c.z),
        ]
    }

    /// Plate axes in the lab (columns): lab x, −y, −z.
    pub fn rotation() -> Matrix3<f64> {
        Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0))
    }

    /// Channel values `[Fx, Fy, Fz (N), Mx, My, Mz (N·mm)]` of a wrench on the subject
    /// (lab axes, about the lab origin).
    pub fn channels(&self, w: &Force) -> [f64; 6] {
        let r = Self::rotation();
        let origin = self.centre - r * Vector3::new(0.0, 0.0, -ORIGIN_DEPTH_M);
        let f = r.transpose() * w.f;
        let m = r.transpose() * (w.n - origin.cross(&w.f)) * 1000.0;
        [f.x, f.y, f.z, m.x, m.y, m.z]
    }
}

/// C3D storage of points and analog channels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Storage {
    /// 32-bit floats.
    Float,
    /// 16-bit integers: points at `point_mm` mm per bit, forces at `force_n` N per bit,
    /// moments at `moment_nmm` N·mm per bit.
    Integer {
        /// Point resolution (mm per bit).
        point_mm: f32,
        /// Force resolution (N per bit).
        force_n: f32,
        /// Moment resolution (N·mm per bit).
        moment_nmm: f32,
    },
}

impl Storage {
    /// 0.1 mm, 0.1 N and 10 N·mm per bit: ±3.2 m, ±3.2 kN, ±327 N·m.
    pub const INTEGER: Storage = Storage::Integer {
        point_mm: 0.1,
        force_n: 0.1,
        moment_nmm: 10.0,
    };
}

/// What goes into one file.
pub struct C3dContent<'a> {
    /// Marker rate (Hz).
    pub rate_hz: f64,
    /// Analog samples per frame.
    pub samples_per_frame: usize,
    /// Marker labels.
    pub labels: Vec<String>,
    /// Noisy marker positions (m), index `(frame * n + marker) * 3 + axis`.
    pub markers_m: Vec<f64>,
    /// Plates in file order.
    pub plates: &'a [PlateGeometry],
    /// Channel values per plate, `[plate][sample] = [Fx..Mz]` (N, N·mm), analog rate.
    pub channels: Vec<Vec<[f64; 6]>>,
    /// Events `(label, time s)`, context `General`.
    pub events: Vec<(String, f64)>,
    /// Storage format.
    pub storage: Storage,
}

/// Assemble the writer's description.
pub fn c3d_spec(c: &C3dContent) -> Result<C3dSpec, SynthError> {
    let n_frames = c.markers_m.len() / (3 * c.labels.len().max(1));
    let spf = c.samples_per_frame;
    let n = n_frames * spf;
    let np = c.plates.len();
    let mut labels = Vec::with_capacity(6 * np);
    let mut units = Vec::with_capacity(6 * np);
    let mut raw = Vec::with_capacity(6 * np * n);
    let mut scale = Vec::with_capacity(6 * np);
    for (p, ch) in c.channels.iter().enumerate() {
        if ch.len() != n {
            return Err(SynthError::Consistency {
                what: format!("plate {} has {} samples, expected {n}", p + 1, ch.len()),
            });
        }
        for (k, name) in ["Fx", "Fy", "Fz", "Mx", "My", "Mz"].iter().enumerate() {
            labels.push(format!("{name}{}", p + 1));
            units.push(if k < 3 { "N" } else { "Nmm" }.to_string());
            let s = match c.storage {
                Storage::Float => 1.0,
                Storage::Integer {
                    force_n,
                    moment_nmm,
                    ..
                } => {
                    if k < 3 {
                        force_n
                    } else {
                        moment_nmm
                    }
                }
            };
            scale.push(s);
            for (i, v) in ch.iter().enumerate() {
                let x = v[k] / s as f64;
                if matches!(c.storage, Storage::Integer { .. }) && x.abs() > 32767.0 {
                    return Err(SynthError::Range {
                        what: format!(
                            "plate {} channel {name} = {} at sample {i} does not fit 16-bit storage at {s} per bit",
                            p + 1,
                            v[k]
                        ),
                    });
                }
                raw.push(x);
            }
        }
    }
    let points: Vec<f64> = c.markers_m.iter().map(|x| x * 1000.0).collect();
    let integer_scale = match c.storage {
        Storage::Float => None,
        Storage::Integer { point_mm, .. } => {
            if let Some(x) = points.iter().find(|x| x.abs() / point_mm as f64 > 32767.0) {
                return Err(SynthError::Range {
                    what: format!(
                        "marker coordinate {x} mm does not fit 16-bit storage at {point_mm} mm per bit"
                    ),
                });
            }
            Some(point_mm)
        }
    };
    let fp = |name: &str, v: Value| ("FORCE_PLATFORM".to_string(), name.to_string(), v);
    let corners: Vec<f32> = c
        .plates
        .iter()
        .flat_map(|p| p.corners())
        .flat_map(|v| [v.x * 1000.0, v.y * 1000.0, v.z * 1000.0])
        .map(|x| x as f32)
        .collect();
    let origin: Vec<f32> = (0..np)
        .flat_map(|_| [0.0, 0.0, -(ORIGIN_DEPTH_M * 1000.0) as f32])
        .collect();
    let ev = |name: &str, v: Value| ("EVENT".to_string(), name.to_string(), v);
    let ne = c.events.len();
    let mut extra = vec![
        fp("USED", Value::Int(vec![], vec![np as i16])),
        fp("TYPE", Value::Int(vec![np], vec![2; np])),
        fp("CORNERS", Value::Float(vec![3, 4, np], corners)),
        fp("ORIGIN", Value::Float(vec![3, np], origin)),
        fp(
            "CHANNEL",
            Value::Int(vec![6, np], (1..=(6 * np) as i16).collect()),
        ),
        ev("USED", Value::Int(vec![], vec![ne as i16])),
    ];
    if ne > 0 {
        extra.push(ev(
            "LABELS",
            Value::Strs(c.events.iter().map(|e| e.0.clone()).collect()),
        ));
        extra.push(ev("CONTEXTS", Value::Strs(vec!["General".into(); ne])));
        extra.push(ev(
            "TIMES",
            Value::Float(
                vec![2, ne],
                c.events.iter().flat_map(|e| [0.0, e.1 as f32]).collect(),
            ),
        ));
    }
    let mf = |name: &str, v: &str| {
        (
            "MANUFACTURER".to_string(),
            name.to_string(),
            Value::Str(v.into()),
        )
    };
    extra.push(mf("COMPANY", "biodyn"));
    extra.push(mf("SOFTWARE", "biodyn synth sts"));
    extra.push(mf("VERSION_LABEL", env!("CARGO_PKG_VERSION")));
    Ok(C3dSpec {
        point_rate_hz: c.rate_hz as f32,
        samples_per_frame: spf,
        first_frame: 1,
        n_frames,
        point_labels: c.labels.clone(),
        point_units: Some("mm".into()),
        points,
        integer_scale,
        analog_labels: labels,
        analog_units: units,
        analog_raw: raw,
        analog_scale: scale,
        analog_offset: Vec::new(),
        analog_unsigned: false,
        extra,
    })
}
