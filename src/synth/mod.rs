//! Synthetic, dynamically consistent recordings made from biodyn's own models.
//!
//! Tour:
//! * [`sts`] — a sit-to-stand session of `sts13`: [`sts::generate`] (one rise, slow or
//!   fast) and [`sts::generate_static`] (standing calibration trial) return a
//!   [`sts::SynthTrial`] holding the C3D content (markers with noise, three type-2
//!   force plates, events) and the truth that made it (q, v, a, generating torques,
//!   plate wrenches, COM, events).
//! * [`session`] — the five trials of a session (static, two slow, two fast) with
//!   their seeds and rise durations.
//! * [`design`] — the movement design (postures, peaks, timing) and its per-trial
//!   variation; [`profile`] — C² quintic Hermite profiles; [`motion`] — exact
//!   kinematics with the feet planted; [`planar`] — the centre of mass as a function of
//!   the segment angles and the trunk angle that follows a COM path; [`loads`] — splitting the required external
//!   wrench over feet and seat (minimum-norm COP solution); [`geometry`] — contact
//!   polygons, plates and seat; [`c3d`] — the C3D description; [`rng`] — seedable noise.
//!
//! Nothing here touches the filesystem (`biodyn synth sts` writes the files). Methods:
//! `docs/methods/synth.md`.

pub mod c3d;
pub mod design;
pub mod geometry;
pub mod loads;
pub mod motion;
pub mod planar;
pub mod polygon;
pub mod profile;
mod record;
pub mod rng;
pub mod session;
pub mod sts;
pub mod sweep;
pub mod trial;

pub use design::{
    MovementTimes, QUIET_COM_SPEED_M_S, RISE_QUIET_S, RISE_SPEED_FRACTION, StsDesign, StsEvents,
};
pub use sts::{
    PlateTruth, StsSpec, SynthTrial, froude, generate, generate_static, generate_with_design,
};

/// Speed condition of a sit-to-stand.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Condition {
    /// Self-selected slow rise (≈ 2.5–3 s).
    Slow,
    /// Fast rise (≈ 1.1–1.4 s).
    Fast,
}

impl Condition {
    /// Lower-case name used in file and table names (`slow`, `fast`).
    pub fn name(&self) -> &'static str {
        match self {
            Condition::Slow => "slow",
            Condition::Fast => "fast",
        }
    }
}

/// Errors of the synthetic-data generators.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// A spec value is out of range.
    #[error("synthetic trial spec: {what}")]
    Spec { what: String },
    /// The model is not one the generator can drive.
    #[error("synthetic trial model: {what}")]
    Model { what: String },
    /// The movement design is inconsistent.
    #[error("synthetic trial design: {what}")]
    Design { what: String },
    /// The loads cannot be made physical at some instant.
    #[error("synthetic trial at t = {time_s:.3} s: {what}")]
    Infeasible { time_s: f64, what: String },
    /// A value does not fit the chosen C3D storage.
    #[error("synthetic trial C3D storage: {what}")]
    Range { what: String },
    /// An internal consistency check failed (a bug).
    #[error("synthetic trial consistency check failed: {what}")]
    Consistency { what: String },
}
