//! G4 — the IMU gap of the arm study: where the measured specific force and angular
//! rate disagree with what the fitted planar arm (`arm3`) predicts at each sensor's
//! pose, which IMU effect causes it, and how far the held-out gap shrinks once it is
//! modelled (`docs/methods/gap.md` §G4).
//!
//! Tour, in the order of a diagnosis:
//! * [`ArmFitter`] — the trial processing, passed in by the caller (the arm study's
//!   `process_trial` lives in the report room, which this module must not import):
//!   raw sensors in, an [`ArmFit`] out (fitted joint motion, calibration, the measured
//!   signals on the same clock).
//! * [`signals`] — the model's gyroscope, accelerometer and orientation at the sensor
//!   pose (the sensor's in-plane position fitted), the residual, phases (`still`,
//!   `moving`), the measured white noise, the twin's re-synthesised sensors.
//! * [`effects`] — the IMU effect library: gyroscope and accelerometer bias,
//!   misalignment, time offset per sensor; `apply` on the raw streams, signatures by
//!   central differences through the whole processing.
//! * [`diagnose`] — twin (≥ 30 replicas in memory), z-scored gap map per trial ×
//!   sensor × quantity × phase × band, whitened least squares with the twin's
//!   variances, greedy selection on leave-one-trial-out gain against the twin's null,
//!   Gauss–Newton refit through the processing, confounds, shrinkage and the verdict.
//!
//! No file is read or written here: `biodyn gap STUDY_DIR` (the CLI) owns the I/O.

pub mod diagnose;
pub mod effects;
pub mod signals;

use nalgebra::{UnitQuaternion, Vector3};

use crate::io::imu::ImuSensor;

pub use diagnose::{ArmDiagnosis, ImuDiagnosisOptions, diagnose_arm};

/// Residual components per frame: 3 sensors × (gyro xyz, specific force xyz).
pub const N_COMP: usize = 18;
/// Quantity names and display units.
pub const QUANTITIES: [(&str, &str); 2] = [("gyro", "deg/s"), ("acc", "mg")];

/// Errors of the IMU gap diagnosis.
#[derive(Debug, thiserror::Error)]
pub enum ImuGapError {
    /// The trial processing failed (trial, message).
    #[error("gap (IMU): trial {trial}: {message}")]
    Fit {
        /// Trial name.
        trial: String,
        /// What failed.
        message: String,
    },
    /// The study cannot be diagnosed.
    #[error("gap (IMU): {0}")]
    Input(String),
}

/// One sensor's measured signals on the trial's common clock.
#[derive(Debug, Clone)]
pub struct SensorSeries {
    /// Angular rate (rad/s, sensor axes).
    pub gyro: Vec<Vector3<f64>>,
    /// Specific force (m/s², sensor axes).
    pub acc: Vec<Vector3<f64>>,
    /// On-board orientation sensor → earth, when the device reports one.
    pub quat: Option<Vec<UnitQuaternion<f64>>>,
}

/// A processed arm trial: the fitted motion and calibration, and the measurements on
/// the same clock.
#[derive(Debug, Clone)]
pub struct ArmFit {
    /// Time from the first common sample (s).
    pub time_s: Vec<f64>,
    /// Device-clock time of the first common sample (s).
    pub start_device_s: f64,
    /// Common clock (Hz).
    pub rate_hz: f64,
    /// Fitted joint angles, velocities, accelerations (rad, rad/s, rad/s²).
    pub q: [Vec<f64>; 3],
    /// See [`ArmFit::q`].
    pub qd: [Vec<f64>; 3],
    /// See [`ArmFit::q`].
    pub qdd: [Vec<f64>; 3],
    /// Lab in earth `R_EL`.
    pub lab_in_earth: UnitQuaternion<f64>,
    /// Calibrated mountings `R_SB` (segment axes in sensor coordinates).
    pub sensor_to_segment: [UnitQuaternion<f64>; 3],
    /// Segment lengths (m).
    pub lengths_m: [f64; 3],
    /// Reference (still) frames.
    pub reference: std::ops::Range<usize>,
    /// Measured signals, segment order.
    pub measured: [SensorSeries; 3],
}

/// The arm trial processing: raw sensors (upper arm, lower arm, hand) of trial
/// `trial` (index into the study) → [`ArmFit`].
pub trait ArmFitter: Sync {
    /// Process one trial's sensors.
    fn fit(&self, trial: usize, sensors: &[ImuSensor; 3]) -> Result<ArmFit, String>;
}

/// One trial of the study as recorded.
#[derive(Debug, Clone)]
pub struct ArmGapTrial {
    /// `subject/trial`.
    pub name: String,
    /// Raw sensors, segment order.
    pub sensors: [ImuSensor; 3],
}
