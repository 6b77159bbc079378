//! Pipeline files (`pipelines/*.toml`): the stage parameters of a session run.
//!
//! The shipped pipelines are compiled in (so an installed binary has them); a session
//! may also name its own file. Every key is checked (`deny_unknown_fields`) and every
//! value validated before any frame is solved.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::error::PipelineError;

/// The pipelines shipped in `pipelines/`, by name.
pub const BUILTIN_PIPELINES: &[(&str, &str)] = &[
    ("sts", include_str!("../../pipelines/sts.toml")),
    ("gait", include_str!("../../pipelines/gait.toml")),
    ("cgm", include_str!("../../pipelines/cgm.toml")),
];

/// A marker or force cut-off: a frequency (Hz, 0 = off), `"auto"` or (markers only)
/// `"gcv"`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum CutoffSetting {
    /// Given frequency (Hz).
    Hz(f64),
    /// `"auto"`: Winter's residual analysis; `"gcv"`: GCV smoothing spline.
    Word(AutoWord),
}

/// The words a cut-off may be instead of a frequency.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AutoWord {
    /// Choose by residual analysis (Winter); for the forces: the markers' cut-off.
    Auto,
    /// Markers only: every marker coordinate smoothed by the cubic smoothing spline
    /// whose smoothing minimises generalised cross-validation (Woltring), each run
    /// between gaps on its own — a per-signal, data-chosen band instead of one
    /// cut-off (`docs/methods/signal.md` §7).
    Gcv,
}

/// Where the kinematic low-pass filter is applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FilterTarget {
    /// Marker coordinates before IK.
    Markers,
    /// Joint coordinates after IK.
    Coordinates,
}

/// How a filtered series is extended at its ends (see
/// [`crate::signal::EndPadding`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum EndPaddingSetting {
    /// SciPy's odd extension about the end sample (the default of version-1 files
    /// that do not name it).
    #[default]
    Odd,
    /// Reflection about a local parabola fitted to one cut-off period at each end,
    /// extended by two cut-off periods.
    Trend,
}

/// Source of the marker calibration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CalibrationFrom {
    /// The session's static trial.
    Static,
    /// Each trial's own motion.
    Motion,
    /// The model's marker layout.
    None,
}

/// `[markers]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerStage {
    /// Low-pass cut-off (Hz, 0 = off, or `"auto"`).
    pub cutoff_hz: CutoffSetting,
    /// Where the low-pass is applied.
    #[serde(default = "default_filter")]
    pub filter: FilterTarget,
    /// End extension of the low-pass.
    #[serde(default)]
    pub end_padding: EndPaddingSetting,
}

fn default_filter() -> FilterTarget {
    FilterTarget::Markers
}

/// `[calibration]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationStage {
    /// Marker positions source.
    pub markers: CalibrationFrom,
    /// Keep segment orientations from the model's marker layout.
    #[serde(default)]
    pub anchor: bool,
    /// Mean segment lengths from measured joint centres.
    #[serde(default)]
    pub segment_lengths: bool,
}

/// `[ik]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IkStage {
    /// Maximum Levenberg–Marquardt iterations per frame.
    #[serde(default = "default_iterations")]
    pub max_iterations: usize,
    /// RMS marker error above which a frame is failed (m).
    #[serde(default = "default_max_rms")]
    pub max_rms_error_m: f64,
    /// Per-marker weights (default 1).
    #[serde(default)]
    pub weights: BTreeMap<String, f64>,
    /// How joint coordinates come from the markers: `fit` (least squares, every
    /// model) or `direct` (model `cgm` only: Plug-in Gait's per-frame segment
    /// construction, [`crate::model::cgm::direct`]).
    #[serde(default)]
    pub method: IkMethod,
}

/// `[ik] method`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum IkMethod {
    /// Least-squares fit of the model's markers, frame by frame.
    #[default]
    Fit,
    /// The `cgm` model's segment frames built from their markers as Plug-in Gait does.
    Direct,
}

fn default_iterations() -> usize {
    30
}
fn default_max_rms() -> f64 {
    0.05
}

/// `[forces]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceStage {
    /// Low-pass cut-off of plate forces and moments (Hz, 0 = off, `"auto"` = the
    /// markers' cut-off).
    pub cutoff_hz: CutoffSetting,
    /// Vertical force below which a plate is unloaded (N).
    pub cop_threshold_n: f64,
    /// End extension of the low-pass.
    #[serde(default)]
    pub end_padding: EndPaddingSetting,
    /// Crossover (Hz) of the plate-informed COM acceleration
    /// (`pipeline::com_fusion`): above it the whole-body COM acceleration follows
    /// `Σ F / m + g` of the applied plates, below it the markers; 0 (default) = off.
    #[serde(default)]
    pub com_fusion_hz: f64,
}

/// `[residuals]`: OpenSim checklist thresholds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResidualStage {
    /// Peak residual force considered acceptable (N).
    pub max_force_n: f64,
    /// Peak residual moment considered acceptable (N·m).
    pub max_moment_nm: f64,
}

/// `[phases]`: sit-to-stand phase detection (seed 001 §2.2), used by the STS report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseStage {
    /// Seat vertical force below which the seat is unloaded: seat-off (N).
    #[serde(default = "default_seat_off")]
    pub seat_off_fz_n: f64,
    /// Whole-body COM speed below which the subject is in equilibrium (m/s): the end
    /// of the initial seated phase and the start of final standing.
    #[serde(default = "default_quiet_speed")]
    pub quiet_com_speed_m_s: f64,
    /// Fraction of the peak whole-body COM speed of the rise that times it: rise
    /// onset where the speed first reaches it, standing reached where it falls below
    /// it for at least `min_phase_s` (dimensionless, 0–1).
    #[serde(default = "default_rise_fraction")]
    pub rise_com_speed_fraction: f64,
    /// Minimum duration of a detected phase (s); shorter excursions are ignored.
    #[serde(default = "default_min_phase")]
    pub min_phase_s: f64,
    /// COM velocity the speed rules use: `fused` (kinematic below
    /// `fusion_crossover_hz`, integrated plate forces above, when a seat plate and
    /// floor plates measure every support) or `kinematic`.
    #[serde(default)]
    pub com_velocity: ComVelocity,
    /// Crossover of the fused COM velocity (Hz).
    #[serde(default = "default_fusion_crossover")]
    pub fusion_crossover_hz: f64,
}

/// `[phases] com_velocity`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ComVelocity {
    /// Kinematic below the crossover, integrated plate forces above it.
    #[default]
    Fused,
    /// The kinematic COM velocity of the `com` table.
    Kinematic,
}

fn default_seat_off() -> f64 {
    20.0
}
fn default_quiet_speed() -> f64 {
    0.05
}
fn default_rise_fraction() -> f64 {
    0.05
}
fn default_min_phase() -> f64 {
    0.1
}
fn default_fusion_crossover() -> f64 {
    1.0
}

impl Default for PhaseStage {
    fn default() -> Self {
        PhaseStage {
            seat_off_fz_n: default_seat_off(),
            quiet_com_speed_m_s: default_quiet_speed(),
            rise_com_speed_fraction: default_rise_fraction(),
            min_phase_s: default_min_phase(),
            com_velocity: ComVelocity::default(),
            fusion_crossover_hz: default_fusion_crossover(),
        }
    }
}

/// A whole pipeline file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PipelineConfig {
    /// Pipeline name.
    pub name: String,
    /// Format version (1).
    pub version: u32,
    /// Marker filtering.
    pub markers: MarkerStage,
    /// Calibration.
    pub calibration: CalibrationStage,
    /// Inverse kinematics.
    pub ik: IkStage,
    /// Force plates.
    pub forces: ForceStage,
    /// Residual thresholds.
    pub residuals: ResidualStage,
    /// Phase detection (sit-to-stand).
    #[serde(default)]
    pub phases: PhaseStage,
}

/// A resolved pipeline: its configuration, where it came from and the hash of its
/// text.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedPipeline {
    /// Parsed configuration.
    pub config: PipelineConfig,
    /// `builtin:sts` or the file path.
    pub source: String,
    /// SHA-256 of the file text (hex).
    pub sha256: String,
}

impl PipelineConfig {
    /// Parse and validate pipeline text; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self, PipelineError> {
        let c: PipelineConfig =
            toml::from_str(text).map_err(|e| PipelineError::config(origin, e.to_string()))?;
        c.validate(origin)?;
        Ok(c)
    }

    fn validate(&self, origin: &str) -> Result<(), PipelineError> {
        let bad = |m: String| Err(PipelineError::config(origin, m));
        if self.version != 1 {
            return bad(format!(
                "version {} is not supported (this biodyn reads version 1)",
                self.version
            ));
        }
        for (what, c) in [
            ("markers.cutoff_hz", self.markers.cutoff_hz),
            ("forces.cutoff_hz", self.forces.cutoff_hz),
        ] {
            if let CutoffSetting::Hz(f) = c
                && !(f.is_finite() && f >= 0.0)
            {
                return bad(format!("{what} = {f}: give a frequency ≥ 0 Hz or \"auto\""));
            }
        }
        if self.forces.cutoff_hz == CutoffSetting::Word(AutoWord::Gcv) {
            return bad(
                "forces.cutoff_hz = \"gcv\": the GCV spline is for markers; give the plates a frequency (Hz), 0 or \"auto\" (the markers' cut-off)".into(),
            );
        }
        let fx = self.forces.com_fusion_hz;
        if !(fx.is_finite() && fx >= 0.0) {
            return bad(format!(
                "forces.com_fusion_hz = {fx}: give a crossover frequency > 0 Hz, or 0 for no COM fusion"
            ));
        }
        if !(self.forces.cop_threshold_n.is_finite() && self.forces.cop_threshold_n > 0.0) {
            return bad(format!(
                "forces.cop_threshold_n = {} N: must be > 0",
                self.forces.cop_threshold_n
            ));
        }
        if self.ik.max_iterations == 0 {
            return bad("ik.max_iterations must be ≥ 1".into());
        }
        if !(self.ik.max_rms_error_m > 0.0) {
            return bad(format!(
                "ik.max_rms_error_m = {} m: must be > 0",
                self.ik.max_rms_error_m
            ));
        }
        for (m, w) in &self.ik.weights {
            if !(w.is_finite() && *w >= 0.0) {
                return bad(format!(
                    "ik.weights.{m} = {w}: weights must be finite and ≥ 0"
                ));
            }
        }
        let ph = &self.phases;
        if !(ph.seat_off_fz_n > 0.0 && ph.quiet_com_speed_m_s > 0.0 && ph.min_phase_s >= 0.0) {
            return bad("phases thresholds must be > 0 (min_phase_s ≥ 0)".into());
        }
        if !(ph.rise_com_speed_fraction > 0.0 && ph.rise_com_speed_fraction < 1.0) {
            return bad(format!(
                "phases.rise_com_speed_fraction = {}: a fraction of the peak COM speed, between 0 and 1 (exclusive)",
                ph.rise_com_speed_fraction
            ));
        }
        if !(ph.fusion_crossover_hz > 0.0 && ph.fusion_crossover_hz.is_finite()) {
            return bad(format!(
                "phases.fusion_crossover_hz = {}: must be a frequency > 0 Hz",
                ph.fusion_crossover_hz
            ));
        }
        if !(self.residuals.max_force_n > 0.0 && self.residuals.max_moment_nm > 0.0) {
            return bad("residuals thresholds must be > 0".into());
        }
        Ok(())
    }
}

/// Resolve a session's `pipeline = …`: a built-in name (`sts`, `gait`) or a `.toml`
/// path relative to `base`.
pub fn resolve_pipeline(spec: &str, base: &Path) -> Result<ResolvedPipeline, PipelineError> {
    if let Some((name, text)) = BUILTIN_PIPELINES.iter().find(|(n, _)| *n == spec) {
        let source = format!("builtin:{name}");
        return Ok(ResolvedPipeline {
            config: PipelineConfig::parse(text, &source)?,
            source,
            sha256: super::provenance::sha256_hex(text.as_bytes()),
        });
    }
    let path = base.join(spec);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        PipelineError::config(
            path.display(),
            format!(
                "pipeline '{spec}' is neither built in ({}) nor a readable file: {e}",
                BUILTIN_PIPELINES
                    .iter()
                    .map(|(n, _)| *n)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )
    })?;
    let source = path.display().to_string();
    Ok(ResolvedPipeline {
        config: PipelineConfig::parse(&text, &source)?,
        source,
        sha256: super::provenance::sha256_hex(text.as_bytes()),
    })
}
