//! What the scorer knows and the diagnosis never sees: the case's kind, the injected
//! effects with their magnitudes in the library's display units (ms, mm, %, deg, kg),
//! the resolution floor each magnitude is judged against, and the SI values that
//! correct it through `gap::correct` (the oracle). Serialised as the case's
//! `truth.json`, written by the CLI next to — never inside — the session it describes.

use serde::Serialize;

/// Magnitude of an injection relative to its detection limit
/// ([`super::cases::Limits`]): ½, 1 and 2½ times it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub enum Level {
    /// Half the detection limit.
    #[serde(rename = "below")]
    Below,
    /// At the detection limit.
    #[serde(rename = "near")]
    Near,
    /// 2.5 times the detection limit (sim2real §4.5 scores top-1 at ≥ 2×).
    #[serde(rename = "above")]
    Above,
}

impl Level {
    /// All levels, ascending.
    pub const ALL: [Level; 3] = [Level::Below, Level::Near, Level::Above];

    /// Multiple of the detection limit.
    pub fn factor(&self) -> f64 {
        match self {
            Level::Below => 0.5,
            Level::Near => 1.0,
            Level::Above => 2.5,
        }
    }

    /// As written in the tables.
    pub fn name(&self) -> &'static str {
        match self {
            Level::Below => "below",
            Level::Near => "near",
            Level::Above => "above",
        }
    }
}

/// Kind of a case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub enum CaseKind {
    /// No injection.
    #[serde(rename = "null")]
    Null,
    /// One library effect.
    #[serde(rename = "single")]
    Single,
    /// Two library effects at once.
    #[serde(rename = "pair")]
    Pair,
    /// An effect the library does not have.
    #[serde(rename = "out_of_library")]
    OutOfLibrary,
    /// A measurement effect injected into a real session (scored on the change).
    #[serde(rename = "real")]
    Real,
}

impl CaseKind {
    /// As written in the tables.
    pub fn name(&self) -> &'static str {
        match self {
            CaseKind::Null => "null",
            CaseKind::Single => "single",
            CaseKind::Pair => "pair",
            CaseKind::OutOfLibrary => "out_of_library",
            CaseKind::Real => "real",
        }
    }
}

/// One true parameter, display units of the library's parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TruthParam {
    /// Library parameter name (`dt`, `cx`, `g`, `dm`, …).
    pub name: String,
    /// True value (display units).
    pub value: f64,
    /// Display unit (`ms`, `mm`, `%`, `deg`, `kg`).
    pub unit: String,
    /// Resolution floor of the magnitude score (display units): Δt 1 ms, COP 3 mm,
    /// mass 0.5 kg, gain 0.5 % (issue 16/17), rotation 0.5° (sim2real §3).
    pub floor: f64,
    /// Whether the magnitude is scored (a segment's COM shift of 0 is not).
    pub scored: bool,
}

/// One injected library effect.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TruthEffect {
    /// Library effect name (`time_offset:FP2`, `mass_scale`, `contact:thigh_l`).
    pub effect: String,
    /// Effect kind (`time_offset`, `cop_offset`, …).
    pub kind: String,
    /// Magnitude level, when drawn on the limit grid.
    pub level: Option<Level>,
    /// Magnitude of the primary parameter (display units: the norm of a COP offset or
    /// a rotation, N for a contact's force).
    pub magnitude: f64,
    /// Magnitude in units of its detection limit.
    pub limit_multiple: f64,
    /// Parameters.
    pub params: Vec<TruthParam>,
    /// SI values in the library's parameter order that correct the effect
    /// (`gap::correct`), or `None` where the pipeline cannot apply it (contacts).
    pub correction_si: Option<Vec<f64>>,
}

/// The subject of a case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TruthSubject {
    /// Body mass (kg).
    pub mass_kg: f64,
    /// Stature (m).
    pub height_m: f64,
    /// `male` / `female`.
    pub sex: String,
}

/// The truth of one case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Truth {
    /// Schema.
    pub schema: &'static str,
    /// Case identifier (`case_017`).
    pub case: String,
    /// The case's seed (re-run a case with `--seed` and its index).
    pub seed: u64,
    /// Kind.
    pub kind: CaseKind,
    /// `synthetic` or `real:<session>`.
    pub source: String,
    /// Subject (synthetic cases).
    pub subject: Option<TruthSubject>,
    /// Marker noise SD (mm; synthetic cases).
    pub marker_noise_mm: Option<f64>,
    /// Trials given to the diagnosis.
    pub trials: Vec<String>,
    /// Injected library effects (empty for nulls and out-of-library cases).
    pub effects: Vec<TruthEffect>,
    /// Out-of-library effect (name), if any.
    pub out_of_library: Option<String>,
    /// One line for a person.
    pub description: String,
}

impl Truth {
    /// The label the confusion matrix uses for the truth: the effect name of a single
    /// or real case, `a + b` for a pair, the out-of-library effect, or `null`.
    pub fn label(&self) -> String {
        match self.kind {
            CaseKind::Null => "null".into(),
            CaseKind::OutOfLibrary => format!(
                "ool:{}",
                self.out_of_library.as_deref().unwrap_or("unknown")
            ),
            _ => self
                .effects
                .iter()
                .map(|e| e.effect.as_str())
                .collect::<Vec<_>>()
                .join(" + "),
        }
    }
}
