//! The subject measurements of the CGM: what Plug-in Gait reads from the C3D
//! `PROCESSING` group (or biodyn from the session's `[subject]` table), checked and
//! completed with Plug-in Gait's defaults.

use super::CgmError;

/// A value per side: `[left, right]`.
pub type Sided = [f64; 2];

/// The subject measurements of the CGM (m, rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurements {
    /// Leg length, ASIS to medial malleolus `[left, right]` (m).
    pub leg_length: Sided,
    /// Knee width across the epicondyles (m).
    pub knee_width: Sided,
    /// Ankle width across the malleoli (m).
    pub ankle_width: Sided,
    /// Marker diameter (m; Plug-in Gait's default 14 mm).
    pub marker_diameter: f64,
    /// Inter-ASIS distance (m); `None`: measured from the static markers.
    pub inter_asis: Option<f64>,
    /// ASIS–greater-trochanter distance (m); `None`: Davis's regression on leg length.
    pub asis_trochanter: [Option<f64>; 2],
    /// Tibial torsion (rad, external positive): rotation of the ankle axis about the
    /// shank's long axis relative to the knee axis.
    pub tibial_torsion: Sided,
}

/// Measurement values as given (all optional), from one source.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeasurementValues {
    /// `[left, right]` leg length (m).
    pub leg_length: [Option<f64>; 2],
    /// Knee width (m).
    pub knee_width: [Option<f64>; 2],
    /// Ankle width (m).
    pub ankle_width: [Option<f64>; 2],
    /// Marker diameter (m).
    pub marker_diameter: Option<f64>,
    /// Inter-ASIS distance (m).
    pub inter_asis: Option<f64>,
    /// ASIS–trochanter distance (m).
    pub asis_trochanter: [Option<f64>; 2],
    /// Tibial torsion (rad).
    pub tibial_torsion: [Option<f64>; 2],
}

impl MeasurementValues {
    /// The values of a Vicon `PROCESSING` group (`get(name)` returns the parameter,
    /// in mm and degrees as Nexus writes them). Zeros count as not entered.
    pub fn from_processing(get: impl Fn(&str) -> Option<f64>) -> Self {
        let mm = |n: &str| {
            get(n)
                .filter(|v| v.is_finite() && *v != 0.0)
                .map(|v| v / 1000.0)
        };
        let both = |n: &str| [mm(&format!("L{n}")), mm(&format!("R{n}"))];
        let deg = |n: &str| get(n).filter(|v| v.is_finite()).map(f64::to_radians);
        MeasurementValues {
            leg_length: both("LEGLENGTH"),
            knee_width: both("KNEEWIDTH"),
            ankle_width: both("ANKLEWIDTH"),
            marker_diameter: mm("MARKERDIAMETER"),
            inter_asis: mm("INTERASISDISTANCE"),
            asis_trochanter: both("ASISTROCANTERDISTANCE"),
            tibial_torsion: [deg("LTIBIALTORSION"), deg("RTIBIALTORSION")],
        }
    }

    /// `self` where given, else `other`.
    pub fn or(&self, other: &MeasurementValues) -> MeasurementValues {
        let p = |a: [Option<f64>; 2], b: [Option<f64>; 2]| [a[0].or(b[0]), a[1].or(b[1])];
        MeasurementValues {
            leg_length: p(self.leg_length, other.leg_length),
            knee_width: p(self.knee_width, other.knee_width),
            ankle_width: p(self.ankle_width, other.ankle_width),
            marker_diameter: self.marker_diameter.or(other.marker_diameter),
            inter_asis: self.inter_asis.or(other.inter_asis),
            asis_trochanter: p(self.asis_trochanter, other.asis_trochanter),
            tibial_torsion: p(self.tibial_torsion, other.tibial_torsion),
        }
    }
}

impl Measurements {
    /// Check and complete `v`; `source_name` (file or session) names it in errors.
    /// Leg lengths and knee and ankle widths are required; the marker diameter
    /// defaults to 14 mm, torsion to 0 (each default is reported in `notes`).
    pub fn resolve(
        v: &MeasurementValues,
        source_name: &str,
        notes: &mut Vec<String>,
    ) -> Result<Measurements, CgmError> {
        let need = |x: [Option<f64>; 2], what: &str, proc: &str, key: &str, lo: f64, hi: f64| {
            let mut out = [0.0; 2];
            for (i, side) in ["left", "right"].iter().enumerate() {
                let Some(val) = x[i] else {
                    return Err(CgmError::MissingMeasurement {
                        source_name: source_name.into(),
                        what: format!("{side} {what}"),
                        processing: format!("{}{proc}", if i == 0 { "L" } else { "R" }),
                        key: key.into(),
                    });
                };
                if !(val > lo && val < hi) {
                    return Err(CgmError::BadMeasurement {
                        source_name: source_name.into(),
                        what: format!("{side} {what}"),
                        value: val,
                        hint: format!("expected {lo}–{hi} m"),
                    });
                }
                out[i] = val;
            }
            Ok(out)
        };
        let leg_length = need(
            v.leg_length,
            "leg length",
            "LEGLENGTH",
            "leg_length_m",
            0.2,
            1.5,
        )?;
        let knee_width = need(
            v.knee_width,
            "knee width",
            "KNEEWIDTH",
            "knee_width_m",
            0.02,
            0.3,
        )?;
        let ankle_width = need(
            v.ankle_width,
            "ankle width",
            "ANKLEWIDTH",
            "ankle_width_m",
            0.01,
            0.25,
        )?;
        let marker_diameter = v.marker_diameter.unwrap_or_else(|| {
            notes.push("marker diameter not given: Plug-in Gait's 14 mm".into());
            0.014
        });
        if !(marker_diameter > 0.0 && marker_diameter < 0.05) {
            return Err(CgmError::BadMeasurement {
                source_name: source_name.into(),
                what: "marker diameter".into(),
                value: marker_diameter,
                hint: "expected 0–0.05 m".into(),
            });
        }
        Ok(Measurements {
            leg_length,
            knee_width,
            ankle_width,
            marker_diameter,
            inter_asis: v.inter_asis,
            asis_trochanter: v.asis_trochanter,
            tibial_torsion: [
                v.tibial_torsion[0].unwrap_or(0.0),
                v.tibial_torsion[1].unwrap_or(0.0),
            ],
        })
    }
}
