//! The synthetic trial's types: what defines it ([`StsSpec`]) and what it holds — the
//! file content and the truth that made it ([`SynthTrial`], [`PlateTruth`]). Below both
//! the generator ([`super::sts`]) and the trial assembly (`super::record`), which share them.

use nalgebra::{DVector, Vector3};

use super::c3d::{PlateGeometry, Storage};
use super::design::{StsDesign, StsEvents};
use super::motion::StsMotion;
use super::{Condition, SynthError};
use crate::dynamics::ExternalWrench;
use crate::io::c3d::writer::{C3dSpec, write_c3d};
use crate::model::Model;
use crate::model::builtin::Subject;
use crate::spatial::Force;

/// Everything that defines one synthetic trial.
#[derive(Debug, Clone, PartialEq)]
pub struct StsSpec {
    /// Subject (mass kg, stature m, sex); `sts13` is scaled to it.
    pub subject: Subject,
    /// Slow or fast rise.
    pub condition: Condition,
    /// Rise duration, movement start (trunk flexion) to movement end (every segment at
    /// rest) (s).
    pub rise_duration_s: f64,
    /// Seated hold before the rise (s).
    pub seated_hold_s: f64,
    /// Standing hold after the rise (s).
    pub standing_hold_s: f64,
    /// Marker noise, standard deviation per coordinate (m).
    pub marker_noise_m: f64,
    /// Plate force noise, standard deviation per channel and analog sample (N).
    pub plate_force_noise_n: f64,
    /// Plate moment noise, standard deviation per channel and analog sample (N·m).
    pub plate_moment_noise_nm: f64,
    /// Marker frame rate (Hz).
    pub marker_rate_hz: f64,
    /// Analog (force-plate) rate (Hz), an integer multiple of the marker rate.
    pub analog_rate_hz: f64,
    /// Seed of the per-trial variation and of the noise.
    pub seed: u64,
    /// Scale of the per-trial variation of the design (0 = nominal design; 1 = the
    /// standard deviations listed in [`StsDesign::varied`]).
    pub variation: f64,
    /// C3D storage format.
    pub storage: Storage,
}

impl StsSpec {
    /// Defaults for `condition`: rise 2.7 s (slow) or 1.25 s (fast) for a 1.75 m
    /// subject, scaled by `√(height / 1.75 m)` (Froude scaling: `sts13` scales its
    /// geometry with stature, so rises of any height are then dynamically similar);
    /// 1 s holds, 1.5 mm marker noise, 0.5 N / 0.1 N·m plate noise, 100 Hz markers,
    /// 1000 Hz plates, seed 1, variation 1, float storage.
    pub fn new(subject: Subject, condition: Condition) -> Self {
        StsSpec {
            subject,
            condition,
            rise_duration_s: froude(&subject)
                * match condition {
                    Condition::Slow => 2.7,
                    Condition::Fast => 1.25,
                },
            seated_hold_s: 1.0,
            standing_hold_s: 1.0,
            marker_noise_m: 0.0015,
            plate_force_noise_n: 0.5,
            plate_moment_noise_nm: 0.1,
            marker_rate_hz: 100.0,
            analog_rate_hz: 1000.0,
            seed: 1,
            variation: 1.0,
            storage: Storage::Float,
        }
    }

    /// Analog samples per marker frame, checking the rates.
    pub(crate) fn samples_per_frame(&self) -> Result<usize, SynthError> {
        let r = self.analog_rate_hz / self.marker_rate_hz;
        let spf = r.round();
        let ok = self.marker_rate_hz.is_finite()
            && self.marker_rate_hz >= 10.0
            && (r - spf).abs() < 1e-9
            && (1.0..=100.0).contains(&spf);
        if !ok {
            return Err(SynthError::Spec {
                what: format!(
                    "analog rate {} Hz must be 1–100 times the marker rate {} Hz (≥ 10 Hz)",
                    self.analog_rate_hz, self.marker_rate_hz
                ),
            });
        }
        Ok(spf as usize)
    }

    pub(crate) fn check(&self) -> Result<usize, SynthError> {
        let bad = |what: String| Err(SynthError::Spec { what });
        let nonneg = [
            ("seated hold", self.seated_hold_s),
            ("standing hold", self.standing_hold_s),
            ("marker noise", self.marker_noise_m),
            ("plate force noise", self.plate_force_noise_n),
            ("plate moment noise", self.plate_moment_noise_nm),
            ("variation", self.variation),
        ];
        for (name, x) in nonneg {
            if !(x >= 0.0 && x.is_finite()) {
                return bad(format!("{name} must be finite and ≥ 0, got {x}"));
            }
        }
        if !(self.rise_duration_s >= 0.5 && self.rise_duration_s <= 10.0) {
            return bad(format!(
                "rise duration must be 0.5–10 s, got {} s",
                self.rise_duration_s
            ));
        }
        if self.seated_hold_s < 0.2 || self.standing_hold_s < 0.2 {
            return bad("seated and standing holds must last at least 0.2 s".into());
        }
        self.samples_per_frame()
    }
}

/// Time scale of a subject relative to the 1.75 m reference: `√(height / 1.75 m)`.
pub fn froude(subject: &Subject) -> f64 {
    (subject.height / 1.75).sqrt()
}

/// Truth of one force plate.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateTruth {
    /// Plate number in the file (1-based).
    pub number: usize,
    /// Body the plate's load acts on (`foot_l`, `foot_r`, `pelvis`).
    pub body: String,
    /// Surface and size.
    pub geometry: PlateGeometry,
    /// Load on the subject at each frame: world axes, moment about the world origin.
    pub wrench_world: Vec<Force>,
    /// Centre of pressure at each frame (m, world, on the surface); NaN while unloaded.
    pub cop_world: Vec<Vector3<f64>>,
    /// Free moment about +z at each frame (N·m).
    pub free_moment: Vec<f64>,
}

/// One synthetic trial: the file content and the truth that generated it.
#[derive(Debug, Clone)]
pub struct SynthTrial {
    /// The spec it was made from.
    pub spec: StsSpec,
    /// The movement design after variation.
    pub design: StsDesign,
    /// The model (`sts13` scaled to the subject).
    pub model: Model,
    /// The kinematics (call [`StsMotion::state`] for any time).
    pub motion: StsMotion,
    /// Frame times (s), first frame at 0.
    pub time_s: Vec<f64>,
    /// Configuration per frame (nq).
    pub q: Vec<DVector<f64>>,
    /// Tangent velocity per frame (nv).
    pub v: Vec<DVector<f64>>,
    /// Tangent acceleration per frame (nv).
    pub a: Vec<DVector<f64>>,
    /// Generating generalised forces per frame (nv): RNEA with the plate wrenches.
    pub tau: Vec<DVector<f64>>,
    /// Plates 1 (left foot), 2 (right foot), 3 (seat).
    pub plates: Vec<PlateTruth>,
    /// Whole-body centre of mass per frame (m, world).
    pub com: Vec<Vector3<f64>>,
    /// Its velocity (m/s) and acceleration (m/s²).
    pub com_velocity: Vec<Vector3<f64>>,
    /// Centre-of-mass acceleration (m/s², without gravity).
    pub com_acceleration: Vec<Vector3<f64>>,
    /// Events (`None` for a static trial).
    pub events: Option<StsEvents>,
    /// Seat surface height (m).
    pub seat_height_m: f64,
    /// Seat load while seated as a fraction of body weight.
    pub seat_fraction: f64,
    /// Variation scale of the design actually used (see [`generate`]); the spec's
    /// `variation` unless that design was infeasible.
    pub variation_used: f64,
    /// What the C3D file holds.
    pub c3d: C3dSpec,
}

impl SynthTrial {
    /// Number of frames.
    pub fn n_frames(&self) -> usize {
        self.time_s.len()
    }

    /// The C3D file's bytes.
    pub fn c3d_bytes(&self) -> Vec<u8> {
        write_c3d(&self.c3d)
    }

    /// The plate loads of `frame` as RNEA external wrenches (feet and pelvis).
    pub fn external_wrenches(&self, frame: usize) -> Vec<ExternalWrench> {
        self.plates
            .iter()
            .map(|p| ExternalWrench {
                body: self.model.body_index(&p.body).expect("plate body exists"),
                wrench_world: p.wrench_world[frame],
            })
            .collect()
    }
}
