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
//! # model "cgm" only, all optional (they override the static C3D's PROCESSING values):
//! # leg_length_m = 0.92     # one number for both sides or [left, right]
//! # knee_width_m = [0.102, 0.100]
//! # ankle_width_m = 0.07
//! # marker_diameter_m = 0.014
//! # inter_asis_m = 0.245
//! # asis_trochanter_m = 0.07
//! # tibial_torsion_deg = 0
//!
//! [lab]
//! up_axis = "+z"            # +z (C3D default) | +y (OpenSim) | -z | ±x | -y
//!
//! [model]
//! name = "sts13"            # built-in model or a TOML model file beside session.toml
//! bsp = "dempster"          # cgm only: dempster (default, as Plug-in Gait) | deleva
//! hip = "davis"             # cgm only: davis (default) | harrington
//! flat_foot = true          # cgm only: heel at the toe's height in the static foot
//! static_frame = 90         # cgm only: calibrate from this frame of the static (0-based)
//! foot_offsets = "static"   # cgm only: static (heel/toe of the static) | processing (PROCESSING:L/RStaticPlantFlex, L/RStaticRotOff)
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
    /// CGM: leg length, ASIS to medial malleolus (m).
    #[serde(default)]
    pub leg_length_m: Option<SidedValue>,
    /// CGM: knee width (m).
    #[serde(default)]
    pub knee_width_m: Option<SidedValue>,
    /// CGM: ankle width (m).
    #[serde(default)]
    pub ankle_width_m: Option<SidedValue>,
    /// CGM: marker diameter (m).
    #[serde(default)]
    pub marker_diameter_m: Option<f64>,
    /// CGM: inter-ASIS distance (m).
    #[serde(default)]
    pub inter_asis_m: Option<f64>,
    /// CGM: ASIS–greater-trochanter distance (m).
    #[serde(default)]
    pub asis_trochanter_m: Option<SidedValue>,
    /// CGM: tibial torsion (degrees, external positive).
    #[serde(default)]
    pub tibial_torsion_deg: Option<SidedValue>,
}

/// One value for both sides, or `[left, right]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum SidedValue {
    /// The same value on both sides.
    Both(f64),
    /// `[left, right]`.
    Each([f64; 2]),
}

impl SidedValue {
    fn pair(v: Option<SidedValue>, scale: f64) -> [Option<f64>; 2] {
        match v {
            None => [None, None],
            Some(SidedValue::Both(x)) => [Some(x * scale); 2],
            Some(SidedValue::Each([l, r])) => [Some(l * scale), Some(r * scale)],
        }
    }
}

impl SubjectSection {
    /// The CGM measurements given in the session (override the C3D's PROCESSING).
    pub fn cgm_values(&self) -> crate::model::cgm::MeasurementValues {
        crate::model::cgm::MeasurementValues {
            leg_length: SidedValue::pair(self.leg_length_m, 1.0),
            knee_width: SidedValue::pair(self.knee_width_m, 1.0),
            ankle_width: SidedValue::pair(self.ankle_width_m, 1.0),
            marker_diameter: self.marker_diameter_m,
            inter_asis: self.inter_asis_m,
            asis_trochanter: SidedValue::pair(self.asis_trochanter_m, 1.0),
            tibial_torsion: SidedValue::pair(self.tibial_torsion_deg, 1.0_f64.to_radians()),
        }
    }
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
    /// `cgm`: segment-parameter table (`dempster`, the default, or `deleva`).
    #[serde(default)]
    pub bsp: Option<crate::model::cgm::BspTable>,
    /// `cgm`: hip-centre regression (`davis`, the default, or `harrington`).
    #[serde(default)]
    pub hip: Option<crate::model::cgm::HipRegression>,
    /// `cgm`: flat-foot static (default true).
    #[serde(default)]
    pub flat_foot: Option<bool>,
    /// `cgm`: where the static foot offsets come from: `static` (the static trial's
    /// heel and toe, default) or `processing` (the static C3D's
    /// `PROCESSING:L/RStaticPlantFlex` and `L/RStaticRotOff`, Nexus's own calibration).
    #[serde(default)]
    pub foot_offsets: Option<FootOffsets>,
    /// `cgm`: calibrate from this one frame of the static file (0-based) instead of
    /// the mean of all its frames — e.g. a standing frame of a motion trial when the
    /// session has no static trial.
    #[serde(default)]
    pub static_frame: Option<usize>,
}

/// `[model] foot_offsets`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FootOffsets {
    /// From the static trial's heel and toe markers.
    Static,
    /// Nexus's values in the static C3D's `PROCESSING` group.
    Processing,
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
        if c.model.name == "cgm" && c.static_trial.is_none() {
            return err(
                "model \"cgm\" is calibrated from a static trial: add `static = \"…\"` (the standing trial of the session)".into(),
            );
        }
        if c.model.name != "cgm"
            && (c.model.bsp.is_some()
                || c.model.hip.is_some()
                || c.model.flat_foot.is_some()
                || c.model.static_frame.is_some()
                || c.model.foot_offsets.is_some())
        {
            return err(format!(
                "model.bsp / model.hip / model.flat_foot / model.static_frame / model.foot_offsets apply to model \"cgm\" only (model is \"{}\")",
                c.model.name
            ));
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

/// The CGM's static calibration of a session: the static trial's mean marker
/// positions (renamed, +z up), the measurements of its `PROCESSING` group (a C3D)
/// overridden by the session's `[subject]` values, and the `[model]` options.
pub fn cgm_calibration(
    session: &Session,
    static_path: &Path,
    trial: &crate::io::Trial,
    lab_to_zup: &nalgebra::Matrix3<f64>,
) -> Result<crate::model::cgm::CgmCalibration, PipelineError> {
    use super::error::Stage;
    use crate::model::cgm::{self, CgmOptions, MeasurementValues, Measurements};
    let file = static_path.display().to_string();
    let is_c3d = static_path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("c3d"));
    let params = if is_c3d {
        Some(
            crate::io::c3d::read_c3d_parameters(static_path)
                .map_err(|e| PipelineError::trial(&file, Stage::Calibrate, e.to_string()))?,
        )
    } else {
        None
    };
    let processing = params
        .as_ref()
        .map_or_else(MeasurementValues::default, |p| {
            MeasurementValues::from_processing(|n| p.f64("PROCESSING", n))
        });
    let foot_offsets = match session.config.model.foot_offsets {
        Some(FootOffsets::Processing) => {
            let mut v = [[0.0; 2]; 2];
            for (i, s) in ["L", "R"].into_iter().enumerate() {
                for (j, n) in ["StaticPlantFlex", "StaticRotOff"].into_iter().enumerate() {
                    v[j][i] = params
                        .as_ref()
                        .and_then(|p| p.f64("PROCESSING", &format!("{s}{n}")))
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| {
                            PipelineError::trial(
                                &file,
                                Stage::Calibrate,
                                format!(
                                    "model.foot_offsets = \"processing\", but the static trial has no PROCESSING:{s}{n} (rad)"
                                ),
                            )
                        })?;
                }
            }
            Some(v)
        }
        _ => None,
    };
    let values = session.config.subject.cgm_values().or(&processing);
    let mut notes = Vec::new();
    let meas = Measurements::resolve(
        &values,
        &format!("{file} / {}", session.file.display()),
        &mut notes,
    )
    .map_err(|e| PipelineError::trial(&file, Stage::Calibrate, e.to_string()))?;
    // Mean static marker positions (NaN frames skipped), or one chosen frame.
    let rename = &session.config.markers.rename;
    let frames = match session.config.model.static_frame {
        Some(k) if k >= trial.markers.n_frames => {
            return Err(PipelineError::trial(
                &file,
                Stage::Calibrate,
                format!(
                    "model.static_frame = {k}, but the static trial has {} frames (0-based)",
                    trial.markers.n_frames
                ),
            ));
        }
        Some(k) => k..k + 1,
        None => 0..trial.markers.n_frames,
    };
    if let Some(k) = session.config.model.static_frame {
        notes.push(format!("static calibration from frame {k} of {file}"));
    }
    let mut mean = std::collections::BTreeMap::new();
    for (c, label) in trial.markers.labels.iter().enumerate() {
        let name = rename.get(label).cloned().unwrap_or_else(|| label.clone());
        let (mut sum, mut n) = (nalgebra::Vector3::zeros(), 0usize);
        for k in frames.clone() {
            if let Some(p) = trial.markers.get(k, c)
                && p.iter().all(|v| v.is_finite())
            {
                sum += lab_to_zup * p;
                n += 1;
            }
        }
        if n > 0 {
            mean.insert(name, sum / n as f64);
        }
    }
    let m = &session.config.model;
    let opts = CgmOptions {
        bsp: m.bsp.unwrap_or_default(),
        hip: m.hip.unwrap_or_default(),
        flat_foot: m.flat_foot.unwrap_or(true),
        foot_offsets,
    };
    let sub = session.subject();
    let subject = cgm::CgmSubject {
        mass: sub.mass,
        height: sub.height,
        sex: sub.sex,
    };
    let mut cal = cgm::calibrate(&mean, &meas, &subject, &opts, &file)
        .map_err(|e| PipelineError::trial(&file, Stage::Calibrate, e.to_string()))?;
    notes.append(&mut cal.notes);
    cal.notes = notes;
    Ok(cal)
}
