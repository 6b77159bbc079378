//! Session folders: `session.toml` (subject, lab, model, trials, plate assignment).
//!
//! ```toml
//! pipeline = "sts"          # built-in pipeline or a .toml file beside session.toml
//! static = "static.c3d"     # optional static trial for marker calibration
//!
//! [subject]
//! id = "S01"
//! mass_kg = 75.0
//! height_m = 1.75
//! sex = "male"              # male | female (de Leva table)
//! age_years = 30            # optional
//!
//! [lab]
//! up_axis = "+z"            # +z (C3D default) | +y (OpenSim) | -z | ±x | -y
//!
//! [model]
//! name = "sts13"            # built-in model or a TOML model file beside session.toml
//!
//! [markers]                 # optional
//! rename = { "R.ASIS" = "RASI" }   # file label → model marker
//! weights = { RASI = 2.0 }         # IK weights (override the pipeline's)
//!
//! [[trial]]
//! file = "slow_1.c3d"
//! condition = "slow"
//! forces = "slow_1_grf.mot" # optional OpenSim GRF file instead of the C3D plates
//!
//! [[plate]]                 # optional; plates not listed are assigned `auto`
//! number = 1                # 1-based plate (C3D order, or GRF set order)
//! body = "foot_l"           # a model body, "auto" or "none"
//! ```
//!
//! Paths are relative to the session folder. Unknown keys are errors.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::error::PipelineError;
use crate::model::bsp::Sex;

/// `[subject]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SubjectSection {
    /// Identifier written in every table.
    pub id: String,
    /// Body mass (kg).
    pub mass_kg: f64,
    /// Stature (m).
    pub height_m: f64,
    /// Sex (selects the de Leva table).
    pub sex: Sex,
    /// Age (years), informative.
    #[serde(default)]
    pub age_years: Option<f64>,
}

/// `[lab]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabSection {
    /// Vertical axis of the recordings (`+z`, `+y`, …).
    #[serde(default = "default_up")]
    pub up_axis: String,
}

fn default_up() -> String {
    "+z".into()
}

impl Default for LabSection {
    fn default() -> Self {
        LabSection {
            up_axis: default_up(),
        }
    }
}

/// `[model]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSection {
    /// Built-in model name or TOML model file (relative to the session folder).
    pub name: String,
}

/// `[markers]`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerSection {
    /// File label → model marker name.
    #[serde(default)]
    pub rename: BTreeMap<String, String>,
    /// IK weights by model marker (override the pipeline's).
    #[serde(default)]
    pub weights: BTreeMap<String, f64>,
}

/// `[[trial]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialEntry {
    /// Recording (C3D, TRC, marker CSV), relative to the session folder.
    pub file: String,
    /// Condition label (`slow`, `fast`, …).
    #[serde(default)]
    pub condition: String,
    /// Optional OpenSim GRF `.mot` with the external loads.
    #[serde(default)]
    pub forces: Option<String>,
}

/// `[[plate]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlateEntry {
    /// 1-based plate number.
    pub number: usize,
    /// Body name, `auto` or `none`.
    pub body: String,
}

/// A `session.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SessionConfig {
    /// Pipeline name or file.
    pub pipeline: String,
    /// Static trial.
    #[serde(default, rename = "static")]
    pub static_trial: Option<String>,
    /// Subject.
    pub subject: SubjectSection,
    /// Lab conventions.
    #[serde(default)]
    pub lab: LabSection,
    /// Model.
    pub model: ModelSection,
    /// Marker renames and weights.
    #[serde(default)]
    pub markers: MarkerSection,
    /// Trials.
    #[serde(default)]
    pub trial: Vec<TrialEntry>,
    /// Plate assignment.
    #[serde(default)]
    pub plate: Vec<PlateEntry>,
    /// Corrections applied before processing (`[corrections]`: effect name → SI value
    /// or values, e.g. `"time_offset:FP2" = 0.008`; applied by `biodyn run`).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub corrections: BTreeMap<String, CorrectionValue>,
}

/// A `[corrections]` value: one number or a list (parameter order), SI.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum CorrectionValue {
    /// One parameter.
    One(f64),
    /// Several parameters.
    Many(Vec<f64>),
}

impl CorrectionValue {
    /// The values.
    pub fn values(&self) -> Vec<f64> {
        match self {
            CorrectionValue::One(x) => vec![*x],
            CorrectionValue::Many(v) => v.clone(),
        }
    }
}

/// A session folder with its parsed configuration.
#[derive(Debug, Clone)]
pub struct Session {
    /// The folder.
    pub dir: PathBuf,
    /// `dir/session.toml`.
    pub file: PathBuf,
    /// Parsed configuration.
    pub config: SessionConfig,
    /// SHA-256 of `session.toml`.
    pub sha256: String,
}

impl Session {
    /// Read `dir/session.toml` and check it (files exist, values sane). Reports
    /// the first problem with the file and key it concerns.
    pub fn open(dir: &Path) -> Result<Session, PipelineError> {
        let file = dir.join("session.toml");
        let text = std::fs::read_to_string(&file).map_err(|e| {
            PipelineError::config(
                file.display(),
                format!("cannot read the session file ({e}); a session folder needs a session.toml (see docs/formats.md)"),
            )
        })?;
        let config: SessionConfig = toml::from_str(&text)
            .map_err(|e| PipelineError::config(file.display(), e.to_string()))?;
        let s = Session {
            dir: dir.to_path_buf(),
            sha256: super::provenance::sha256_hex(text.as_bytes()),
            file,
            config,
        };
        s.check()?;
        Ok(s)
    }

    fn check(&self) -> Result<(), PipelineError> {
        let c = &self.config;
        let err = |m: String| Err(PipelineError::config(self.file.display(), m));
        let sub = &c.subject;
        if !(sub.mass_kg.is_finite() && sub.mass_kg > 0.0 && sub.mass_kg < 500.0) {
            return err(format!(
                "subject.mass_kg = {}: give the body mass in kg",
                sub.mass_kg
            ));
        }
        if !(sub.height_m.is_finite() && sub.height_m > 0.3 && sub.height_m < 3.0) {
            return err(format!(
                "subject.height_m = {}: give the stature in metres (e.g. 1.75)",
                sub.height_m
            ));
        }
        if super::markers::up_axis_rotation(&c.lab.up_axis).is_none() {
            return err(format!(
                "lab.up_axis = \"{}\": use one of +x, -x, +y, -y, +z, -z",
                c.lab.up_axis
            ));
        }
        if c.trial.is_empty() {
            return err("no [[trial]] listed".into());
        }
        let mut names = std::collections::BTreeSet::new();
        for t in &c.trial {
            if !self.path(&t.file).is_file() {
                return err(format!("trial file '{}' does not exist", t.file));
            }
            if let Some(f) = &t.forces
                && !self.path(f).is_file()
            {
                return err(format!(
                    "forces file '{f}' of trial '{}' does not exist",
                    t.file
                ));
            }
            if !names.insert(trial_name(&t.file)) {
                return err(format!(
                    "two trials are named '{}' (output folders would collide)",
                    trial_name(&t.file)
                ));
            }
        }
        if let Some(s) = &c.static_trial
            && !self.path(s).is_file()
        {
            return err(format!("static trial '{s}' does not exist"));
        }
        let mut seen = std::collections::BTreeSet::new();
        for p in &c.plate {
            if p.number == 0 {
                return err("plate numbers are 1-based".into());
            }
            if !seen.insert(p.number) {
                return err(format!("plate {} is assigned twice", p.number));
            }
        }
        Ok(())
    }

    /// A path relative to the session folder.
    pub fn path(&self, rel: &str) -> PathBuf {
        self.dir.join(rel)
    }

    /// The model spec: a built-in name, or the file path relative to the folder.
    pub fn model_spec(&self) -> String {
        let name = &self.config.model.name;
        let p = self.path(name);
        if p.is_file() {
            p.display().to_string()
        } else {
            name.clone()
        }
    }

    /// Subject anthropometry for the model builder.
    pub fn subject(&self) -> crate::model::builtin::Subject {
        let s = &self.config.subject;
        crate::model::builtin::Subject {
            mass: s.mass_kg,
            height: s.height_m,
            sex: s.sex,
        }
    }
}

/// Output folder name of a trial: its file stem.
pub fn trial_name(file: &str) -> String {
    Path::new(file)
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| file.to_string())
}
