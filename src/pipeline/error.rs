//! The pipeline's error type: every message names the file, the stage and, where
//! there is one, the frame.

use std::fmt;

/// A processing stage (for error messages and per-stage wall times).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Stage {
    /// Reading the recording.
    Ingest,
    /// Marker and segment-length calibration.
    Calibrate,
    /// Marker filtering and inverse kinematics.
    Ik,
    /// Velocities and accelerations.
    Derivatives,
    /// Force plates → body wrenches.
    Contacts,
    /// Inverse dynamics, COM, COP, residuals.
    Dynamics,
    /// Writing tables.
    Tables,
}

impl Stage {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Ingest => "ingest",
            Stage::Calibrate => "calibrate",
            Stage::Ik => "ik",
            Stage::Derivatives => "derivatives",
            Stage::Contacts => "contacts",
            Stage::Dynamics => "dynamics",
            Stage::Tables => "tables",
        }
    }
}

impl fmt::Display for Stage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Errors of the session pipeline.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// A session or pipeline file is wrong (unknown key, missing file, bad value).
    #[error("{file}: {message}")]
    Config { file: String, message: String },
    /// A trial could not be processed.
    #[error("{file}: {stage}{}: {message}", frame.map(|k| format!(", frame {k}")).unwrap_or_default())]
    Trial {
        file: String,
        stage: Stage,
        frame: Option<usize>,
        message: String,
    },
    /// Writing an output failed.
    #[error("writing {path}: {message}")]
    Output { path: String, message: String },
    /// A table could not be written (the message names the file).
    #[error(transparent)]
    Table(#[from] crate::table::TableError),
}

impl PipelineError {
    /// A configuration error.
    pub fn config(file: impl fmt::Display, message: impl Into<String>) -> Self {
        PipelineError::Config {
            file: file.to_string(),
            message: message.into(),
        }
    }

    /// A trial error at `stage` (no particular frame).
    pub fn trial(file: impl fmt::Display, stage: Stage, message: impl Into<String>) -> Self {
        PipelineError::Trial {
            file: file.to_string(),
            stage,
            frame: None,
            message: message.into(),
        }
    }

    /// A trial error at `stage`, frame `frame` (0-based).
    pub fn at_frame(
        file: impl fmt::Display,
        stage: Stage,
        frame: usize,
        message: impl Into<String>,
    ) -> Self {
        PipelineError::Trial {
            file: file.to_string(),
            stage,
            frame: Some(frame),
            message: message.into(),
        }
    }

    /// The stage of a trial error.
    pub fn stage(&self) -> Option<Stage> {
        match self {
            PipelineError::Trial { stage, .. } => Some(*stage),
            PipelineError::Output { .. } | PipelineError::Table(_) => Some(Stage::Tables),
            PipelineError::Config { .. } => None,
        }
    }

    /// The frame of a trial error, if any.
    pub fn frame(&self) -> Option<usize> {
        match self {
            PipelineError::Trial { frame, .. } => *frame,
            _ => None,
        }
    }
}
