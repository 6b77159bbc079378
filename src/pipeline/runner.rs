//! The session runner: resolves a plan (every user error before any frame is
//! solved), processes the trials — in parallel with `jobs` workers — and writes each
//! trial's outputs atomically (`<trial>.partial/` renamed to `<trial>/` when complete),
//! then `provenance.json` and `session_summary.json`. A failing trial is reported and
//! the others finish.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use nalgebra::Matrix3;

use super::TrialId;
use super::config::{CalibrationFrom, ResolvedPipeline, resolve_pipeline};
use super::error::{PipelineError, Stage};
use super::kinematics::{CalibrationOptions, MarkerCalibrationSource, calibrate};
use super::markers::{MarkerTargets, marker_targets, up_axis_rotation};
use super::provenance::{StageTimes, file_hash, git_commit, sha256_hex};
use super::session::{Session, trial_name};
use super::trial::{ExternalLoads, TrialInputs, TrialResult, process_trial};
use crate::io::read_trial;
use crate::model::Model;
use crate::model::file::load_model;

/// One trial of the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedTrial {
    /// Output folder name (file stem).
    pub name: String,
    /// Recording.
    pub file: PathBuf,
    /// Condition label.
    pub condition: String,
    /// OpenSim GRF file, if the loads do not come from the recording.
    pub forces: Option<PathBuf>,
}

/// A resolved session run.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The session.
    pub session: Session,
    /// The pipeline.
    pub pipeline: ResolvedPipeline,
    /// The subject's model (before calibration).
    pub model: Model,
    /// Output folder.
    pub out_dir: PathBuf,
    /// Trials in session order.
    pub trials: Vec<PlannedTrial>,
    /// Static trial.
    pub static_trial: Option<PathBuf>,
    /// Lab → +z-up rotation.
    pub lab_to_zup: Matrix3<f64>,
    /// IK weights (pipeline's, overridden by the session's).
    pub weights: BTreeMap<String, f64>,
    /// Plate (0-based) → body / `auto` / `none`.
    pub plate_bodies: BTreeMap<usize, String>,
}

/// Resolve `session_dir` into a plan: read and check the session and pipeline files,
/// build the model, check plate bodies and weight names against it.
pub fn plan(session_dir: &Path, out_dir: Option<&Path>) -> Result<Plan, PipelineError> {
    let session = Session::open(session_dir)?;
    let cfg = &session.config;
    let pipeline = resolve_pipeline(&cfg.pipeline, &session.dir)?;
    let model = load_model(&session.model_spec(), &session.subject())
        .map_err(|e| PipelineError::config(session.file.display(), format!("model: {e}")))?;
    let sfile = session.file.display().to_string();
    let mut plate_bodies = BTreeMap::new();
    for p in &cfg.plate {
        if !matches!(p.body.as_str(), "auto" | "none") && model.body_index(&p.body).is_none() {
            return Err(PipelineError::config(
                &sfile,
                format!(
                    "plate {}: model '{}' has no body '{}' (bodies: {})",
                    p.number,
                    model.name(),
                    p.body,
                    model
                        .bodies()
                        .iter()
                        .map(|b| b.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ));
        }
        plate_bodies.insert(p.number - 1, p.body.clone());
    }
    let mut weights = pipeline.config.ik.weights.clone();
    weights.extend(cfg.markers.weights.clone());
    for name in weights.keys() {
        if model.frame_index(name).is_none() {
            return Err(PipelineError::config(
                &sfile,
                format!(
                    "IK weight for '{name}', which is not a frame of model '{}'",
                    model.name()
                ),
            ));
        }
    }
    if pipeline.config.calibration.markers == CalibrationFrom::Static && cfg.static_trial.is_none()
    {
        return Err(PipelineError::config(
            &sfile,
            format!(
                "pipeline {} calibrates markers from a static trial but the session names none (add `static = \"…\"` or use a pipeline with calibration.markers = \"motion\" or \"none\")",
                pipeline.source
            ),
        ));
    }
    let out_dir = out_dir
        .map(Path::to_path_buf)
        .unwrap_or_else(|| session.dir.join("biodyn-out"));
    let trials = cfg
        .trial
        .iter()
        .map(|t| PlannedTrial {
            name: trial_name(&t.file),
            file: session.path(&t.file),
            condition: t.condition.clone(),
            forces: t.forces.as_ref().map(|f| session.path(f)),
        })
        .collect();
    Ok(Plan {
        lab_to_zup: up_axis_rotation(&cfg.lab.up_axis).expect("checked by Session::open"),
        static_trial: cfg.static_trial.as_ref().map(|s| session.path(s)),
        model,
        out_dir,
        trials,
        weights,
        plate_bodies,
        pipeline,
        session,
    })
}

impl Plan {
    /// The plan as JSON (what `biodyn plan` prints).
    pub fn to_json(&self) -> serde_json::Value {
        let c = &self.session.config;
        serde_json::json!({
            "session": self.session.file.display().to_string(),
            "subject": c.subject,
            "lab_up_axis": c.lab.up_axis,
            "model": {
                "spec": c.model.name,
                "name": self.model.name(),
                "bodies": self.model.nbodies(),
                "dof": self.model.nv(),
                "mass_kg": self.model.total_mass(),
            },
            "pipeline": {"source": self.pipeline.source, "sha256": self.pipeline.sha256, "config": self.pipeline.config},
            "static_trial": self.static_trial.as_ref().map(|p| p.display().to_string()),
            "trials": self.trials.iter().map(|t| serde_json::json!({
                "name": t.name, "file": t.file.display().to_string(), "condition": t.condition,
                "forces": t.forces.as_ref().map(|p| p.display().to_string()),
            })).collect::<Vec<_>>(),
            "plates": self.plate_bodies.iter().map(|(p, b)| serde_json::json!({"number": p + 1, "body": b})).collect::<Vec<_>>(),
            "plates_not_listed": "auto",
            "marker_renames": c.markers.rename,
            "ik_weights": self.weights,
            "stages": ["ingest", "calibrate", "ik", "derivatives", "contacts", "dynamics", "tables"],
            "out_dir": self.out_dir.display().to_string(),
        })
    }
}

/// Run options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    /// Trials processed in parallel (≥ 1).
    pub jobs: usize,
    /// Draw progress bars (on a terminal).
    pub progress: bool,
}

/// Outcome of one trial.
#[derive(Debug)]
pub struct TrialOutcome {
    /// Trial name.
    pub name: String,
    /// Recording.
    pub file: PathBuf,
    /// `Ok(frames IK could not solve)` or the error.
    pub result: Result<Vec<usize>, PipelineError>,
    /// Wall time per stage.
    pub times: StageTimes,
    /// Notes for the user.
    pub notes: Vec<String>,
    /// Summary record (when processed).
    pub summary: serde_json::Value,
}

/// The whole run.
#[derive(Debug)]
pub struct RunReport {
    /// Per trial, session order.
    pub trials: Vec<TrialOutcome>,
    /// Total wall time (s).
    pub seconds: f64,
    /// Output folder.
    pub out_dir: PathBuf,
}

impl RunReport {
    /// Trials that failed.
    pub fn failed(&self) -> usize {
        self.trials.iter().filter(|t| t.result.is_err()).count()
    }
}

/// Refuse output folders that are (or contain) inputs, or that hold files biodyn
/// did not write.
fn check_out_dir(plan: &Plan) -> Result<(), PipelineError> {
    let out = &plan.out_dir;
    let canon = |p: &Path| p.canonicalize().unwrap_or_else(|_| p.to_path_buf());
    let out_c = canon(out);
    if out_c == canon(&plan.session.dir) {
        return Err(PipelineError::Output {
            path: out.display().to_string(),
            message: "the output folder cannot be the session folder itself (inputs would be mixed with outputs)".into(),
        });
    }
    let mut inputs: Vec<&Path> = plan.trials.iter().map(|t| t.file.as_path()).collect();
    inputs.extend(plan.trials.iter().filter_map(|t| t.forces.as_deref()));
    inputs.extend(plan.static_trial.as_deref());
    inputs.push(&plan.session.file);
    for i in inputs {
        if canon(i).starts_with(&out_c) {
            return Err(PipelineError::Output {
                path: out.display().to_string(),
                message: format!("input {} lies inside the output folder", i.display()),
            });
        }
    }
    if out.is_dir() && !out.join("provenance.json").is_file() {
        let non_empty = std::fs::read_dir(out)
            .map(|mut d| d.next().is_some())
            .unwrap_or(false);
        if non_empty {
            return Err(PipelineError::Output {
                path: out.display().to_string(),
                message: "exists, is not empty and was not written by biodyn (no provenance.json); choose another --out".into(),
            });
        }
    }
    Ok(())
}

/// Session-level calibration input: the static trial's targets, or `None`. Errors
/// here fail every trial (each reports it).
fn static_targets(
    plan: &Plan,
) -> Result<Option<(MarkerTargets, Model, Vec<String>)>, PipelineError> {
    let cfg = &plan.pipeline.config;
    let Some(path) = &plan.static_trial else {
        return Ok(None);
    };
    if cfg.calibration.markers != CalibrationFrom::Static {
        return Ok(None);
    }
    let file = path.display().to_string();
    let trial =
        read_trial(path).map_err(|e| PipelineError::trial(&file, Stage::Ingest, e.to_string()))?;
    // The CGM is built from the static trial itself (anatomical calibration).
    let (base, mut log) = if plan.model.name() == "cgm" {
        let c = super::session::cgm_calibration(&plan.session, path, &trial, &plan.lab_to_zup)?;
        (c.model, c.notes)
    } else {
        (plan.model.clone(), Vec::new())
    };
    let mut targets = marker_targets(
        &base,
        &trial,
        &file,
        &plan.session.config.markers.rename,
        &plan.lab_to_zup,
    )?;
    // `cgm` with `model.static_frame`: the marker layout comes from that frame too
    // (its range was checked by the calibration above).
    if plan.model.name() == "cgm"
        && let Some(k) = plan.session.config.model.static_frame
    {
        let m = targets.n_markers();
        targets.positions = targets.positions[k * m..(k + 1) * m].to_vec();
        targets.n_frames = 1;
    }
    // Segment lengths from the static trial (seed 001's pre-process), once.
    let model = if cfg.calibration.segment_lengths {
        let c = calibrate(
            &base,
            &targets,
            &CalibrationOptions {
                markers: MarkerCalibrationSource::None,
                anchor: false,
                segment_lengths: true,
            },
            &file,
        )?;
        log.extend(c.log);
        c.model
    } else {
        base
    };
    Ok(Some((targets, model, log)))
}

/// The session-level calibration input of a plan, as [`run`] uses it: the static
/// trial's marker targets and the model with the static trial's segment lengths (when
/// the pipeline calibrates from a static trial), with the calibration log; `None`
/// otherwise. For in-memory users of the plan (`biodyn gap`).
pub fn session_calibration(
    plan: &Plan,
) -> Result<Option<(MarkerTargets, Model, Vec<String>)>, PipelineError> {
    static_targets(plan)
}

/// Corrections applied to every trial's raw plate loads and model before it is
/// processed (`biodyn run --correct`, `[corrections]`); implemented outside the
/// pipeline (`gap::correct`).
pub trait TrialCorrection: Sync {
    /// Correct the raw plate series (marker rate `rate_hz`, +z-up lab, N and N·m
    /// about the lab origin, before zeroing and filtering) and the model.
    fn apply(
        &self,
        rate_hz: f64,
        plates: &mut [super::contacts::PlateSeries],
        model: &mut Model,
    ) -> Result<(), String>;
    /// What is applied, for `provenance.json`.
    fn record(&self) -> serde_json::Value;
}

/// Process every trial and write the outputs.
pub fn run(plan: &Plan, opts: &RunOptions) -> Result<RunReport, PipelineError> {
    run_corrected(plan, opts, None)
}

/// [`run`] with `correction` applied to every trial (recorded in `provenance.json`
/// under `corrections`).
pub fn run_corrected(
    plan: &Plan,
    opts: &RunOptions,
    correction: Option<&dyn TrialCorrection>,
) -> Result<RunReport, PipelineError> {
    let t_start = Instant::now();
    check_out_dir(plan)?;
    std::fs::create_dir_all(&plan.out_dir).map_err(|e| PipelineError::Output {
        path: plan.out_dir.display().to_string(),
        message: e.to_string(),
    })?;
    let mp = MultiProgress::with_draw_target(if opts.progress {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    });
    let overall = mp.add(ProgressBar::new(plan.trials.len() as u64));
    overall.set_style(
        ProgressStyle::with_template("{prefix:>12} [{bar:30}] {pos}/{len} trials {msg}")
            .expect("template")
            .progress_chars("=> "),
    );
    overall.set_prefix("session");
    let static_cal = static_targets(plan);
    let session_notes: Vec<String> = match &static_cal {
        Ok(Some((_, _, log))) => log.clone(),
        _ => vec![],
    };
    let next = AtomicUsize::new(0);
    let outcomes: Mutex<Vec<Option<TrialOutcome>>> =
        Mutex::new((0..plan.trials.len()).map(|_| None).collect());
    let jobs = opts.jobs.clamp(1, plan.trials.len().max(1));
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    if i >= plan.trials.len() {
                        break;
                    }
                    let t = &plan.trials[i];
                    let bar = mp.add(ProgressBar::new_spinner());
                    bar.set_prefix(t.name.clone());
                    bar.set_style(
                        ProgressStyle::with_template("{prefix:>12} {spinner} {msg}")
                            .expect("template"),
                    );
                    bar.enable_steady_tick(std::time::Duration::from_millis(120));
                    bar.set_message("processing");
                    let outcome = run_trial(plan, t, &static_cal, correction);
                    bar.finish_with_message(match &outcome.result {
                        Ok(f) if f.is_empty() => "done".to_string(),
                        Ok(f) => format!("done, {} frames unsolved", f.len()),
                        Err(e) => format!(
                            "FAILED at {}",
                            e.stage().map(|s| s.name()).unwrap_or("setup")
                        ),
                    });
                    overall.inc(1);
                    outcomes.lock().expect("no poisoned lock")[i] = Some(outcome);
                }
            });
        }
    });
    overall.finish_with_message("done");
    let trials: Vec<TrialOutcome> = outcomes
        .into_inner()
        .expect("no poisoned lock")
        .into_iter()
        .map(|o| o.expect("every trial ran"))
        .collect();
    let report = RunReport {
        trials,
        seconds: t_start.elapsed().as_secs_f64(),
        out_dir: plan.out_dir.clone(),
    };
    write_provenance(
        plan,
        &report,
        &session_notes,
        correction.map(|c| c.record()),
    )?;
    Ok(report)
}

type StaticCal = Result<Option<(MarkerTargets, Model, Vec<String>)>, PipelineError>;

fn run_trial(
    plan: &Plan,
    t: &PlannedTrial,
    static_cal: &StaticCal,
    correction: Option<&dyn TrialCorrection>,
) -> TrialOutcome {
    let mut times = StageTimes::default();
    let file = t.file.display().to_string();
    let mut outcome = TrialOutcome {
        name: t.name.clone(),
        file: t.file.clone(),
        result: Ok(vec![]),
        times: StageTimes::default(),
        notes: vec![],
        summary: serde_json::Value::Null,
    };
    let result = (|| -> Result<TrialResult, PipelineError> {
        let (static_targets, model) = match static_cal {
            Ok(Some((tg, m, _))) => (Some(tg), m),
            Ok(None) => (None, &plan.model),
            Err(e) => {
                return Err(PipelineError::trial(
                    &file,
                    Stage::Calibrate,
                    format!("static trial: {e}"),
                ));
            }
        };
        let trial = times
            .time(Stage::Ingest, || read_trial(&t.file))
            .map_err(|e| PipelineError::trial(&file, Stage::Ingest, e.to_string()))?;
        if let Some((got, want)) = trial.truncated {
            return Err(PipelineError::at_frame(
                &file,
                Stage::Ingest,
                got,
                format!(
                    "the file ends after {got} of its {want} announced frames (truncated); not processed"
                ),
            ));
        }
        let grf = match &t.forces {
            Some(f) => Some(
                times
                    .time(Stage::Ingest, || crate::io::mot::read_mot(f))
                    .map_err(|e| {
                        PipelineError::trial(
                            &file,
                            Stage::Ingest,
                            format!("forces {}: {e}", f.display()),
                        )
                    })?,
            ),
            None => None,
        };
        let sets = grf.as_ref().map(|g| g.grf());
        let loads = match (&grf, &sets) {
            (Some(g), Some(s)) => ExternalLoads::Grf(s, &g.time),
            _ => ExternalLoads::Plates,
        };
        let inputs = TrialInputs {
            id: TrialId {
                subject: plan.session.config.subject.id.clone(),
                trial: t.name.clone(),
                condition: t.condition.clone(),
            },
            file: file.clone(),
            model,
            static_targets,
            pipeline: &plan.pipeline.config,
            rename: &plan.session.config.markers.rename,
            weights: &plan.weights,
            lab_to_zup: plan.lab_to_zup,
            plate_bodies: &plan.plate_bodies,
            height_m: plan.session.config.subject.height_m,
        };
        let times = std::mem::take(&mut times);
        match correction {
            None => process_trial(&inputs, &trial, loads, times),
            Some(c) => {
                super::trial::process_corrected(&inputs, &trial, loads, times, &|fs, p, m| {
                    c.apply(fs, p, m)
                })
            }
        }
    })();
    match result {
        Ok(r) => {
            outcome.notes = r.notes.clone();
            outcome.summary = r.summary.clone();
            let mut times = r.times.clone();
            let t0 = Instant::now();
            let written = write_trial(plan, t, &r);
            times.add(Stage::Tables, t0.elapsed().as_secs_f64());
            outcome.times = times;
            outcome.result = written.map(|()| r.failed_frames.clone());
        }
        Err(e) => {
            outcome.times = times;
            outcome.result = Err(e);
        }
    }
    outcome
}

/// Write a trial's outputs into `<out>/<trial>.partial/`, then rename it to
/// `<out>/<trial>/` (replacing an earlier run's folder) — a folder named after the
/// trial is always complete.
fn write_trial(plan: &Plan, t: &PlannedTrial, r: &TrialResult) -> Result<(), PipelineError> {
    let io = |p: &Path, e: std::io::Error| PipelineError::Output {
        path: p.display().to_string(),
        message: e.to_string(),
    };
    let final_dir = plan.out_dir.join(&t.name);
    let partial = plan.out_dir.join(format!("{}.partial", t.name));
    if partial.exists() {
        std::fs::remove_dir_all(&partial).map_err(|e| io(&partial, e))?;
    }
    std::fs::create_dir_all(&partial).map_err(|e| io(&partial, e))?;
    // Tables and OpenSim files are independent: write them from two threads (CSV and
    // `.mot` formatting and Parquet encoding are CPU-bound).
    let next = AtomicUsize::new(0);
    let first_error: Mutex<Option<PipelineError>> = Mutex::new(None);
    let record = |res: Result<(), crate::table::TableError>| {
        if let Err(e) = res {
            first_error
                .lock()
                .expect("no poisoned lock")
                .get_or_insert(e.into());
        }
    };
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(table) = r.tables.get(i / 2) else {
                        let Some(f) = r.opensim.get(i - 2 * r.tables.len()) else {
                            break;
                        };
                        let mot = crate::table::MotFile {
                            title: &f.title,
                            time: &r.time,
                            labels: &f.labels,
                            rows: &f.rows,
                            in_degrees: f.in_degrees,
                        };
                        record(write_in_folder(&partial.join(&f.name), |file, p| {
                            mot.write_to(file, p)
                        }));
                        continue;
                    };
                    record(if i % 2 == 0 {
                        write_in_folder(&partial.join(format!("{}.csv", table.name)), |f, p| {
                            table.write_csv_to(f, p)
                        })
                    } else {
                        write_in_folder(&partial.join(format!("{}.parquet", table.name)), |f, p| {
                            table.write_parquet_to(f, p)
                        })
                    });
                }
            });
        }
    });
    if let Some(e) = first_error.into_inner().expect("no poisoned lock") {
        let _ = std::fs::remove_dir_all(&partial);
        return Err(e);
    }
    // The calibrated model, in biodyn's model format (`biodyn model show FILE`).
    let model_file = partial.join("model.toml");
    std::fs::write(
        &model_file,
        crate::model::file::ModelFile::from_model(&r.model).to_toml(),
    )
    .map_err(|e| io(&model_file, e))?;
    let summary = partial.join("summary.json");
    std::fs::write(
        &summary,
        serde_json::to_string_pretty(&r.summary).expect("json"),
    )
    .map_err(|e| io(&summary, e))?;
    if final_dir.exists() {
        let old = plan.out_dir.join(format!("{}.old", t.name));
        if old.exists() {
            std::fs::remove_dir_all(&old).map_err(|e| io(&old, e))?;
        }
        std::fs::rename(&final_dir, &old).map_err(|e| io(&final_dir, e))?;
        std::fs::rename(&partial, &final_dir).map_err(|e| io(&final_dir, e))?;
        std::fs::remove_dir_all(&old).map_err(|e| io(&old, e))?;
    } else {
        std::fs::rename(&partial, &final_dir).map_err(|e| io(&final_dir, e))?;
    }
    Ok(())
}

/// Create `path` (inside a `.partial` folder, so no per-file rename is needed) and
/// write it with `body`.
fn write_in_folder(
    path: &Path,
    body: impl FnOnce(&mut std::fs::File, &Path) -> Result<(), crate::table::TableError>,
) -> Result<(), crate::table::TableError> {
    let mut f = std::fs::File::create(path).map_err(|source| crate::table::TableError::Io {
        path: path.display().to_string(),
        source,
    })?;
    body(&mut f, path)
}

fn write_provenance(
    plan: &Plan,
    report: &RunReport,
    session_notes: &[String],
    corrections: Option<serde_json::Value>,
) -> Result<(), PipelineError> {
    let mut inputs = Vec::new();
    let mut files: Vec<&Path> = vec![plan.session.file.as_path()];
    // A model file (not a built-in name) is an input like the recordings.
    let model_file = PathBuf::from(plan.session.model_spec());
    if model_file.is_file() {
        files.push(&model_file);
    }
    files.extend(plan.static_trial.as_deref());
    for t in &plan.trials {
        files.push(&t.file);
        files.extend(t.forces.as_deref());
    }
    for f in files {
        let (hash, bytes) = file_hash(f).unwrap_or_else(|e| (format!("unreadable: {e}"), 0));
        inputs.push(
            serde_json::json!({"file": f.display().to_string(), "sha256": hash, "bytes": bytes}),
        );
    }
    let trials: Vec<serde_json::Value> = report
        .trials
        .iter()
        .map(|t| {
            let (status, error, unsolved) = match &t.result {
                Ok(f) if f.is_empty() => ("ok", serde_json::Value::Null, 0),
                Ok(f) => ("ok, with unsolved frames", serde_json::Value::Null, f.len()),
                Err(e) => (
                    "failed",
                    serde_json::json!({"stage": e.stage().map(|s| s.name()), "frame": e.frame(), "message": e.to_string()}),
                    0,
                ),
            };
            serde_json::json!({
                "name": t.name,
                "file": t.file.display().to_string(),
                "status": status,
                "unsolved_frames": unsolved,
                "error": error,
                "wall_seconds": t.times.to_json(),
                "notes": t.notes,
                "outputs": if t.result.is_ok() { serde_json::json!(format!("{}/", t.name)) } else { serde_json::Value::Null },
            })
        })
        .collect();
    let mut prov = serde_json::json!({
        "schema": "biodyn.provenance/1",
        "biodyn_version": env!("CARGO_PKG_VERSION"),
        "output_format": super::OUTPUT_FORMAT,
        "git_commit": git_commit(),
        "command": std::env::args().collect::<Vec<_>>(),
        "finished_unix_s": std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0),
        "session": {"file": plan.session.file.display().to_string(), "sha256": plan.session.sha256},
        "pipeline": {"source": plan.pipeline.source, "sha256": plan.pipeline.sha256, "parameters": plan.pipeline.config},
        "model": {"spec": plan.session.config.model.name, "name": plan.model.name(), "mass_kg": plan.model.total_mass(), "dof": plan.model.nv()},
        "subject": plan.session.config.subject,
        "plate_assignment": plan.plate_bodies.iter().map(|(p, b)| (format!("{}", p + 1), b.clone())).collect::<BTreeMap<_, _>>(),
        "ik_weights": plan.weights,
        "inputs": inputs,
        "session_notes": session_notes,
        "trials": trials,
        "wall_seconds_total": report.seconds,
        "plan_sha256": sha256_hex(plan.to_json().to_string().as_bytes()),
    });
    if let Some(c) = corrections {
        prov["corrections"] = c;
    }
    let path = plan.out_dir.join("provenance.json");
    crate::table::atomic_write(&path, |f| {
        use std::io::Write;
        f.write_all(
            serde_json::to_string_pretty(&prov)
                .expect("json")
                .as_bytes(),
        )
        .map_err(|source| crate::table::TableError::Io {
            path: path.display().to_string(),
            source,
        })
    })?;
    Ok(())
}
