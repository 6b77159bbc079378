//! The session pipeline: stages that turn a recording into tables, and the runner
//! that applies them to a session folder (the runner owns all I/O).
//!
//! Tour, in data-flow order:
//! * [`session`] — `session.toml` (subject, lab, model, trials, plate assignment);
//!   [`config`] — pipeline files (`pipelines/*.toml`, stage parameters).
//! * [`markers`] — model markers found in a recording (direct, renamed, virtual),
//!   lab → +z-up rotation, zero-phase marker filtering, residual-analysis cut-off.
//! * [`kinematics`] — calibration (segment lengths, marker layout), IK of a trial,
//!   optional coordinate filtering, tangent-space derivatives.
//! * [`cgm`] — the `cgm` model's direct (Plug-in Gait) kinematics after IK.
//! * [`filter`] — the zero-phase low-pass shared by markers, coordinates and loads.
//! * [`contacts`] — plate / GRF series at the marker rate and their bodies.
//! * [`com_fusion`] — optional: the root's translation acceleration corrected so the
//!   whole-body COM acceleration follows the plates above a crossover.
//! * [`dynamics`] — RNEA per frame: joint loads, root residual, COM, COP, base of
//!   support.
//! * [`ik`], [`loads_tables`] — results as tidy tables (DESIGN.md §6).
//! * [`id`] — coordinates from a `.mot` for `biodyn id`.
//! * [`trial`] — one trial through every stage, in memory.
//! * [`runner`] — plan, parallel run, atomic outputs, [`provenance`].

pub mod cgm;
pub mod com_fusion;
pub mod config;
pub mod contacts;
pub mod dynamics;
pub mod error;
pub mod filter;
pub mod id;
pub mod ik;
pub mod kinematics;
pub mod loads_tables;
pub mod markers;
pub mod provenance;
pub mod runner;
pub mod session;
pub mod trial;

pub use error::{PipelineError, Stage};

/// Version of the output tables' layout, recorded in `provenance.json`
/// (`output_format`) and bumped whenever a table gains, loses or changes a column, so
/// that readers of earlier outputs (`biodyn report sts`) know to re-run the pipeline.
/// 2: `marker_fit` holds the measured positions `x, y, z`.
pub const OUTPUT_FORMAT: u32 = 2;

/// Identification columns that start every table.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrialId {
    /// Subject identifier.
    pub subject: String,
    /// Trial name (usually the file stem).
    pub trial: String,
    /// Condition label (e.g. `slow`, `fast`).
    pub condition: String,
}
