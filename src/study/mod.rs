//! The IMU arm study of seed 002: study folder format, runner, tables, comparison,
//! HTML report and the synthetic study generator.
//!
//! Tour:
//! * [`config`] — `study.toml` (subjects with their Table II segments, trials, which
//!   sensor file is on which segment, the reference posture), validated up front.
//! * [`process`] — one trial, no files: sync → orientation → calibration → angles →
//!   filtering → RNEA and closed-form torques ([`crate::imu`] does the algorithms).
//! * [`tables`] — per-frame tidy tables, Table I (peak torque per subject × trial ×
//!   joint), per-subject consistency (mean, SD, CV) and the ranking.
//! * [`runner`] — reads the files, isolates failing trials, writes everything
//!   atomically into the output folder (never over the inputs).
//! * [`report`] / [`figures`] — self-contained HTML with inline SVG figures.
//! * [`synth`] — the synthetic study (`biodyn arm synth`).

pub mod config;
pub mod figures;
pub mod process;
pub mod report;
pub mod runner;
pub mod synth;
pub mod tables;

/// Errors of the study runner. Trial errors do not stop the other trials; they are
/// collected in the run report.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// `study.toml` is wrong: every problem is listed, each naming subject, trial and field.
    #[error("{file}: {}", problems.join("; "))]
    Config { file: String, problems: Vec<String> },
    /// The output folder cannot be used.
    #[error("output folder {path}: {message}")]
    Output { path: String, message: String },
    /// Writing an output failed.
    #[error("cannot write {path}: {message}")]
    Write { path: String, message: String },
}
