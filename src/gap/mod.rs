//! Sim-to-real gap diagnosis on inverse (marker + force-plate) sessions: **where** the
//! model and the measurements disagree, **which** unmodelled effect causes it, and
//! **how far** the held-out gap shrinks once that effect is modelled
//! (`docs/methods/gap.md`, `../shared/reference/sim2real.md` §1–4).
//!
//! Tour, in the order of a diagnosis:
//! * [`GapSession`] — the session in memory: the pipeline context (model, pipeline
//!   parameters, static targets, plate bodies) and every trial solved by
//!   [`crate::pipeline::trial::solve_trial`].
//! * [`channels`] — G1 marker residual per segment (mm) and G2 root residual wrench
//!   (N, N·m, % BW, % BW·height, line of action, equivalent COP error), phases
//!   (contact states), bands (< 2, 2–10, > 10 Hz) and the gap map cells.
//! * [`twin`] — the noise floor: the session's own marker and plate noise measured,
//!   each trial re-synthesised from its fitted motion with loads made consistent, and
//!   N replicas run through the same in-memory pipeline; every cell becomes a z-score.
//! * [`effects`] — the effect library (one trait): parameters with units, bounds and
//!   priors, `apply` to the loads or the model, the linear signature in G2 (closed
//!   form where sim2real.md §1.3 gives one, central differences through the dynamics
//!   otherwise) and where each effect can act.
//! * `wls` — the whitened least squares under it: twin weights, normal equations per
//!   held-out unit and replica, held-out gain and its null, principal angles.
//! * [`diagnose`] — weighted least-squares screening (single effects and pairs),
//!   confound report, nonlinear refit through the pipeline, leave-one-trial-out (or
//!   time-block) selection against the twin's null, and the verdict: `null`,
//!   `explained` or `unexplained, structured`.
//! * [`shapley`] — Shapley attribution of the held-out closure over the selected
//!   effects (exact up to six, sampled permutations beyond).
//!
//! * [`correct`] — accepted effects applied before `biodyn run` processes a session
//!   (`--correct`, `[corrections]`), through the pipeline's `TrialCorrection` hook.
//!
//! * [`imu`] — G4, the IMU gap of the arm study (measured specific force and rate
//!   against the fitted arm at each sensor's pose), with its own effect library.
//!
//! No file is read or written here: `biodyn gap` (the CLI) owns the I/O.

pub mod bench;
pub mod channels;
pub mod correct;
pub mod diagnose;
pub mod effects;
pub mod imu;
mod refit;
pub mod shapley;
pub mod twin;
mod wls;

use std::collections::BTreeMap;

use nalgebra::Matrix3;

use crate::io::Trial;
use crate::model::Model;
use crate::pipeline::config::PipelineConfig;
use crate::pipeline::markers::MarkerTargets;
use crate::pipeline::runner::Plan;
use crate::pipeline::trial::{ExternalLoads, SolvedTrial, TrialInputs, solve_trial};
use crate::pipeline::{PipelineError, TrialId};

pub use diagnose::{Diagnosis, DiagnosisOptions, Verdict, diagnose};
pub use refit::RefitSolver;

/// Errors of the gap diagnosis.
#[derive(Debug, thiserror::Error)]
pub enum GapError {
    /// A pipeline stage failed on a trial or a twin replica.
    #[error("gap: {0}")]
    Pipeline(#[from] PipelineError),
    /// The session cannot be diagnosed (what is missing).
    #[error("gap: {0}")]
    Input(String),
    /// An effect name of `--effects` is not in the library.
    #[error("gap: unknown effect '{name}' (library: {known})")]
    UnknownEffect {
        /// The name given.
        name: String,
        /// The names the library knows.
        known: String,
    },
}

/// The pipeline context shared by every trial of a session (owned, so that twin
/// replicas can be solved from any thread).
#[derive(Debug, Clone)]
pub struct GapContext {
    /// Subject identifier.
    pub subject: String,
    /// The subject's model before the per-trial calibration.
    pub model: Model,
    /// Static-trial targets (when the pipeline calibrates from a static trial).
    pub static_targets: Option<MarkerTargets>,
    /// Pipeline parameters.
    pub pipeline: PipelineConfig,
    /// File label → model marker.
    pub rename: BTreeMap<String, String>,
    /// IK weights.
    pub weights: BTreeMap<String, f64>,
    /// Lab → +z-up rotation.
    pub lab_to_zup: Matrix3<f64>,
    /// Plate (0-based) → body / `auto` / `none`.
    pub plate_bodies: BTreeMap<usize, String>,
    /// Subject height (m).
    pub height_m: f64,
}

impl GapContext {
    /// The context of a planned session: its subject, pipeline parameters, marker
    /// renames, IK weights, lab axes and plate assignments, with `calibration` — the
    /// static-trial targets and the calibrated model of
    /// `pipeline::runner::session_calibration` — or the plan's model when the pipeline
    /// does not calibrate from a static trial. (The caller reads the files.)
    pub fn from_plan(plan: &Plan, calibration: Option<(MarkerTargets, Model)>) -> GapContext {
        let (static_targets, model) = match calibration {
            Some((t, m)) => (Some(t), m),
            None => (None, plan.model.clone()),
        };
        let cfg = &plan.session.config;
        GapContext {
            subject: cfg.subject.id.clone(),
            model,
            static_targets,
            pipeline: plan.pipeline.config.clone(),
            rename: cfg.markers.rename.clone(),
            weights: plan.weights.clone(),
            lab_to_zup: plan.lab_to_zup,
            plate_bodies: plan.plate_bodies.clone(),
            height_m: cfg.subject.height_m,
        }
    }

    /// The pipeline inputs of trial `name`.
    pub fn inputs<'a>(&'a self, name: &str, file: &str) -> TrialInputs<'a> {
        TrialInputs {
            id: TrialId {
                subject: self.subject.clone(),
                trial: name.to_string(),
                condition: String::new(),
            },
            file: file.to_string(),
            model: &self.model,
            static_targets: self.static_targets.as_ref(),
            pipeline: &self.pipeline,
            rename: &self.rename,
            weights: &self.weights,
            lab_to_zup: self.lab_to_zup,
            plate_bodies: &self.plate_bodies,
            height_m: self.height_m,
        }
    }
}

/// One solved trial of a session.
#[derive(Debug, Clone)]
pub struct GapTrial {
    /// Trial name.
    pub name: String,
    /// Recording (for messages).
    pub file: String,
    /// The pipeline's in-memory result.
    pub solved: SolvedTrial,
}

/// A session ready for diagnosis.
#[derive(Debug, Clone)]
pub struct GapSession {
    /// Shared pipeline context.
    pub context: GapContext,
    /// Trials, session order.
    pub trials: Vec<GapTrial>,
}

impl GapSession {
    /// Solve `trials` (name, file label, recording) with `context` through the
    /// in-memory pipeline (plate loads from each recording).
    pub fn solve(
        mut context: GapContext,
        trials: &[(String, String, &Trial)],
    ) -> Result<Self, GapError> {
        // The diagnosis reads the disagreement of motion and loads; the COM fusion
        // (`pipeline::com_fusion`) would move its high band into the kinematics.
        context.pipeline.forces.com_fusion_hz = 0.0;
        if trials.is_empty() {
            return Err(GapError::Input("the session has no trial".into()));
        }
        let mut out = Vec::with_capacity(trials.len());
        for (name, file, t) in trials {
            let inp = context.inputs(name, file);
            let solved = solve_trial(&inp, t, ExternalLoads::Plates, Default::default())?;
            out.push(GapTrial {
                name: name.clone(),
                file: file.clone(),
                solved,
            });
        }
        Ok(GapSession {
            context,
            trials: out,
        })
    }

    /// Body weight of the (uncalibrated) model (N).
    pub fn body_weight_n(&self) -> f64 {
        self.context.model.total_mass() * self.context.model.gravity().norm()
    }
}
