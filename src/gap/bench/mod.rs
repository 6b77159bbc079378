//! The withheld-effect benchmark of the gap diagnosis (`biodyn gap bench`, issue 17,
//! `docs/methods/gap_bench.md`, `../shared/reference/sim2real.md` §4.5): cases whose
//! cause only the scorer knows, diagnosed through the public API and scored.
//!
//! Tour, in the order of a bench:
//! * [`calibrate`] — one clean reference session diagnosed: the twin SD of each
//!   effect's estimate sets, with the resolution floors, the detection limits
//!   ([`cases::Limits`]) the magnitudes are drawn at.
//! * [`cases`] — the seeded case list ([`cases::default_set`]: singles at ½ / 1 / 2½
//!   limits, pairs, nulls, out-of-library effects, real-data injections) and the
//!   synthetic sessions built in memory with the effect injected physically
//!   ([`inject`]); [`truth`] — what is kept apart.
//! * [`run_case`] — solve, diagnose, and (the oracle) re-solve with the true effect
//!   corrected through `gap::correct` to get the closure the true model gives;
//!   a real case diagnoses the original and the injected copy.
//! * [`run_bench`] — the cases on `jobs` threads; a case that fails to build or to
//!   diagnose is recorded with its seed and the bench goes on.
//! * [`score`] — per-case scores, the aggregate table and the confusion matrix.
//!
//! No file is read or written here: the CLI (`src/cli/gap_bench.rs`) reads the real
//! sessions and writes the tables, the page and each case's `truth.json`.

pub mod cases;
pub mod inject;
pub mod score;
pub mod truth;

use std::collections::BTreeMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use cases::{Case, CaseSpec, Injection, Limits, SINGLE_KINDS, Source};
use score::{CaseScore, Outcome, score_case};
use truth::{CaseKind, Truth};

use super::correct::Corrections;
use super::{DiagnosisOptions, GapContext, GapError, GapSession, GapTrial, diagnose};
use crate::io::Trial;
use crate::pipeline::PipelineError;
use crate::pipeline::config::PipelineConfig;
use crate::pipeline::markers::marker_targets;
use crate::pipeline::runner::TrialCorrection;
use crate::pipeline::trial::{RawLoads, solve_prepared};

/// Errors of the benchmark.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// The synthetic generator failed.
    #[error("bench: synthetic session: {0}")]
    Synth(String),
    /// An injection cannot be made.
    #[error("bench: injection: {0}")]
    Inject(String),
    /// Bad options or a case that cannot be built.
    #[error("bench: {0}")]
    Input(String),
    /// The diagnosis failed.
    #[error("bench: {0}")]
    Gap(#[from] GapError),
    /// A pipeline stage failed.
    #[error("bench: {0}")]
    Pipeline(#[from] PipelineError),
}

/// A real session given to the bench (read by the CLI).
#[derive(Debug, Clone)]
pub struct RealSession {
    /// Name (`vaila`).
    pub name: String,
    /// Pipeline context.
    pub context: GapContext,
    /// Trials (name, file label, recording).
    pub trials: Vec<(String, String, Trial)>,
    /// The plate (0-based) plate injections go to: a loaded, assigned one.
    pub plate: usize,
    /// The original's outcome (diagnosed once, with the master seed's twin).
    pub original: std::sync::OnceLock<Result<Outcome, String>>,
}

impl RealSession {
    /// A real session; plate injections go to `plate` (0-based).
    pub fn new(
        name: &str,
        context: GapContext,
        trials: Vec<(String, String, Trial)>,
        plate: usize,
    ) -> Self {
        RealSession {
            name: name.into(),
            context,
            trials,
            plate,
            original: Default::default(),
        }
    }
}

/// Options of a bench.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// Master seed of the case list (and of the reference session).
    pub seed: u64,
    /// Threads (cases run in parallel, one thread each).
    pub jobs: usize,
    /// Twin replicas per diagnosis.
    pub replicas: usize,
    /// Pipeline parameters of the synthetic sessions.
    pub pipeline: PipelineConfig,
    /// Real sessions (index 0 is used by the real cases); empty: real cases skipped.
    pub real: Vec<RealSession>,
    /// Why there is no real session (for the skipped cases).
    pub real_missing: String,
    /// Compute the oracle closure (a second pipeline solve and diagnosis per case
    /// whose truth can be corrected).
    pub oracle: bool,
}

/// Status of a case.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// Diagnosed and scored.
    Scored,
    /// Not run (why).
    Skipped(String),
    /// Failed to build or diagnose (the error).
    Failed(String),
}

impl Status {
    /// `scored`, `skipped`, `failed`.
    pub fn name(&self) -> &'static str {
        match self {
            Status::Scored => "scored",
            Status::Skipped(_) => "skipped",
            Status::Failed(_) => "failed",
        }
    }
}

/// One case's record.
#[derive(Debug, Clone)]
pub struct CaseRecord {
    /// The spec.
    pub spec: CaseSpec,
    /// Status.
    pub status: Status,
    /// Truth (when built).
    pub truth: Option<Truth>,
    /// What the diagnosis said.
    pub outcome: Option<Outcome>,
    /// Its score.
    pub score: Option<CaseScore>,
    /// Wall time (s).
    pub seconds: f64,
}

/// The reference session's diagnosis options.
fn diagnosis_options(opts: &BenchOptions, seed: u64) -> DiagnosisOptions {
    DiagnosisOptions {
        replicas: opts.replicas,
        jobs: 1,
        seed,
        ..DiagnosisOptions::default()
    }
}

fn solve(
    context: &GapContext,
    trials: &[(String, String, Trial)],
) -> Result<GapSession, BenchError> {
    let named: Vec<(String, String, &Trial)> = trials
        .iter()
        .map(|(n, f, t)| (n.clone(), f.clone(), t))
        .collect();
    Ok(GapSession::solve(context.clone(), &named)?)
}

/// The detection limits: a clean session of a 75 kg, 1.75 m male (session seed
/// `opts.seed`, 1.5 mm markers) diagnosed; each single-effect kind's limit is the
/// larger of its resolution floor and 3 twin SDs of its primary estimate (the
/// largest SD of a COP offset's or rotation's horizontal components; of a contact's
/// vertical forces).
pub fn calibrate(opts: &BenchOptions) -> Result<(Limits, CaseRecord), BenchError> {
    let spec = CaseSpec {
        index: 0,
        seed: opts.seed,
        kind: CaseKind::Null,
        source: Source::Synthetic {
            subject: crate::model::builtin::Subject {
                mass: 75.0,
                height: 1.75,
                sex: crate::model::bsp::Sex::Male,
            },
            seed: opts.seed,
            marker_noise_m: 0.0015,
        },
        injections: vec![],
    };
    let t0 = Instant::now();
    let empty = Limits::new(&BTreeMap::new(), 0.0);
    let case = cases::build(&spec, &opts.pipeline, &empty)?;
    let session = solve(&case.context, &case.trials)?;
    let d = diagnose(&session, &diagnosis_options(opts, opts.seed))?;
    let mut sd = BTreeMap::new();
    for k in SINGLE_KINDS {
        let Some(e) = d.effects.iter().find(|e| e.name == k) else {
            continue;
        };
        let pick = |names: &[&str]| {
            e.estimates
                .iter()
                .filter(|x| {
                    names
                        .iter()
                        .any(|n| x.param.name == *n || x.param.name.starts_with(&format!("{n}[")))
                })
                .map(|x| x.sd)
                .fold(f64::NAN, f64::max)
        };
        let v = match k.split(':').next().unwrap_or("") {
            "cop_offset" => pick(&["cx", "cy"]),
            "rotation" => pick(&["rx", "ry"]),
            "contact" => pick(&["fz"]),
            "time_offset" => pick(&["dt"]),
            "gain" => pick(&["g"]),
            _ => pick(&["dm"]),
        };
        sd.insert(k.to_string(), v);
    }
    let limits = Limits::new(&sd, session.body_weight_n());
    let outcome = Outcome::from_diagnosis(&d);
    let score = score_case(&case.truth, &outcome);
    Ok((
        limits,
        CaseRecord {
            spec,
            status: Status::Scored,
            truth: Some(case.truth),
            outcome: Some(outcome),
            score: Some(score),
            seconds: t0.elapsed().as_secs_f64(),
        },
    ))
}

/// `session` re-solved with `corrections` applied to every trial's raw plates and
/// model (what `biodyn run --correct` does to a session).
fn corrected_session(
    session: &GapSession,
    trials: &[(String, String, Trial)],
    corrections: &Corrections,
) -> Result<GapSession, BenchError> {
    let ctx = &session.context;
    let mut model = ctx.model.clone();
    let mut out = Vec::with_capacity(session.trials.len());
    for (gt, (_, _, rec)) in session.trials.iter().zip(trials) {
        let mut raw = gt.solved.raw_plates.clone();
        let mut m = ctx.model.clone();
        corrections
            .apply(rec.point_rate_hz, &mut raw, &mut m)
            .map_err(|e| BenchError::Input(format!("oracle correction of {}: {e}", gt.name)))?;
        model = m;
        let mut c = ctx.clone();
        c.model = model.clone();
        let inp = c.inputs(&gt.name, &gt.file);
        let targets = marker_targets(&c.model, rec, &gt.file, &c.rename, &c.lab_to_zup)?;
        let t_first = rec.first_frame.saturating_sub(1) as f64 / targets.rate_hz;
        let solved = solve_prepared(
            &inp,
            targets,
            RawLoads::Series(raw),
            t_first,
            Default::default(),
        )?;
        out.push(GapTrial {
            name: gt.name.clone(),
            file: gt.file.clone(),
            solved,
        });
    }
    let mut context = ctx.clone();
    context.model = model;
    Ok(GapSession {
        context,
        trials: out,
    })
}

/// The closure the true effects give: the share of the session's structured gap
/// (`cost − twin mean`) the truth's correction removes, from a diagnosis of the
/// corrected session with the same twin seed and replicas (its own twin; one
/// effect screened, the cost is what is read). NaN when a true effect cannot be
/// corrected through the pipeline (an unmeasured contact) or there is no gap.
fn oracle_closure(
    case: &Case,
    session: &GapSession,
    d: &crate::gap::Diagnosis,
    dopts: &DiagnosisOptions,
) -> Result<f64, BenchError> {
    let structured = d.cost - d.twin_cost_mean;
    if case.truth.effects.is_empty() || !(structured > 0.0) {
        return Ok(f64::NAN);
    }
    let mut list = Vec::new();
    for e in &case.truth.effects {
        let Some(v) = &e.correction_si else {
            return Ok(f64::NAN);
        };
        list.push((e.effect.clone(), v.clone(), "bench truth".to_string()));
    }
    let corr = Corrections::resolve(&session.context.model, &list)?;
    let fixed = corrected_session(session, &case.trials, &corr)?;
    let o = DiagnosisOptions {
        effects: Some(vec!["lab_tilt".into()]),
        ..dopts.clone()
    };
    let d2 = diagnose(&fixed, &o)?;
    Ok((d.cost - d2.cost) / structured)
}

/// A real case: the injection on a copy of real session `spec.source`'s trials.
fn real_case(spec: &CaseSpec, opts: &BenchOptions, limits: &Limits) -> Result<Case, String> {
    let Source::Real { index } = spec.source else {
        return Err("not a real case".into());
    };
    let r = opts
        .real
        .get(index)
        .ok_or_else(|| opts.real_missing.clone())?;
    let mut trials = r.trials.clone();
    let mut effects = Vec::new();
    for (inj, level) in &spec.injections {
        // Plate injections go to the session's loaded, assigned plate.
        let inj = match inj.clone() {
            Injection::Cop { offset_m, .. } => Injection::Cop {
                plate: r.plate,
                offset_m,
            },
            Injection::Gain { gain, .. } => Injection::Gain {
                plate: r.plate,
                gain,
            },
            Injection::Rotation { angle_rad, .. } => Injection::Rotation {
                plate: r.plate,
                angle_rad,
            },
            Injection::Lag {
                plate: Some(_),
                dt_s,
            } => Injection::Lag {
                plate: Some(r.plate),
                dt_s,
            },
            other => other,
        };
        for (_, _, t) in &mut trials {
            let res = match &inj {
                Injection::Lag { plate, dt_s } => inject::lag(t, *plate, *dt_s),
                Injection::Cop { plate, offset_m } => inject::cop_offset(t, *plate, *offset_m),
                Injection::Gain { plate, gain } => inject::gain(t, *plate, *gain),
                Injection::Rotation { plate, angle_rad } => inject::rotation(t, *plate, *angle_rad),
                other => Err(BenchError::Inject(format!(
                    "{other:?} is not a real-data injection"
                ))),
            };
            res.map_err(|e| e.to_string())?;
        }
        let plates: Vec<usize> = r.context.plate_bodies.keys().copied().collect();
        if let Some(te) = cases::truth_effect(&inj, *level, &r.context.model, &plates, limits) {
            effects.push(te);
        }
    }
    let truth = Truth {
        schema: "biodyn.gap_bench.truth/1",
        case: spec.id(),
        seed: spec.seed,
        kind: CaseKind::Real,
        source: format!("real:{}", r.name),
        subject: None,
        marker_noise_mm: None,
        trials: r.trials.iter().map(|t| t.0.clone()).collect(),
        effects,
        out_of_library: None,
        description: spec
            .injections
            .iter()
            .map(|(i, _)| format!("{i:?}"))
            .collect::<Vec<_>>()
            .join("; "),
    };
    Ok(Case {
        spec: spec.clone(),
        context: r.context.clone(),
        trials,
        original: Some(r.trials.clone()),
        truth,
    })
}

/// Build, diagnose and score one case (never panics: a panic is a failed case).
pub fn run_case(
    spec: &CaseSpec,
    opts: &BenchOptions,
    limits: &Limits,
) -> (CaseRecord, Option<Case>) {
    let t0 = Instant::now();
    let mut rec = CaseRecord {
        spec: spec.clone(),
        status: Status::Scored,
        truth: None,
        outcome: None,
        score: None,
        seconds: 0.0,
    };
    let result = catch_unwind(AssertUnwindSafe(
        || -> Result<Option<(Case, Outcome)>, BenchError> {
            let case = match spec.source {
                Source::Real { .. } => match real_case(spec, opts, limits) {
                    Ok(c) => c,
                    Err(reason) => return Err(BenchError::Input(format!("skip: {reason}"))),
                },
                Source::Synthetic { .. } => cases::build(spec, &opts.pipeline, limits)?,
            };
            // Real cases: the master seed's twin for the original and every injected copy.
            let real = match spec.source {
                Source::Real { index } => opts.real.get(index),
                Source::Synthetic { .. } => None,
            };
            let dopts = diagnosis_options(opts, if real.is_some() { opts.seed } else { spec.seed });
            let session = solve(&case.context, &case.trials)?;
            let d = diagnose(&session, &dopts)?;
            let mut outcome = Outcome::from_diagnosis(&d);
            if let (Some(r), Some(orig)) = (real, &case.original) {
                let o0 = r.original.get_or_init(|| {
                    solve(&case.context, orig)
                        .and_then(|s| Ok(diagnose(&s, &dopts)?))
                        .map(|d0| Outcome::from_diagnosis(&d0))
                        .map_err(|e| e.to_string())
                });
                let o0 = o0
                    .as_ref()
                    .map_err(|e| BenchError::Input(format!("the original real session: {e}")))?;
                outcome = Outcome::change(o0, &outcome);
            } else if opts.oracle {
                outcome.oracle_closed = oracle_closure(&case, &session, &d, &dopts)?;
            }
            Ok(Some((case, outcome)))
        },
    ));
    let mut built = None;
    match result {
        Ok(Ok(Some((case, outcome)))) => {
            rec.score = Some(score_case(&case.truth, &outcome));
            rec.truth = Some(case.truth.clone());
            rec.outcome = Some(outcome);
            built = Some(case);
        }
        Ok(Ok(None)) => rec.status = Status::Skipped("nothing to run".into()),
        Ok(Err(BenchError::Input(m))) if m.starts_with("skip: ") => {
            rec.status = Status::Skipped(m["skip: ".len()..].to_string());
        }
        Ok(Err(e)) => rec.status = Status::Failed(format!("seed {}: {e}", spec.seed)),
        Err(p) => {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "panic".into());
            rec.status = Status::Failed(format!("seed {}: panic: {msg}", spec.seed));
        }
    }
    rec.seconds = t0.elapsed().as_secs_f64();
    (rec, built)
}

/// Run `specs` on `opts.jobs` threads; `done` is called after each case (from the
/// worker thread) with the record and the built case (for its truth and inputs).
/// Records come back in spec order.
pub fn run_bench(
    specs: &[CaseSpec],
    opts: &BenchOptions,
    limits: &Limits,
    done: &(dyn Fn(&CaseRecord, Option<&Case>) + Sync),
) -> Vec<CaseRecord> {
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<Option<CaseRecord>>> = Mutex::new(vec![None; specs.len()]);
    std::thread::scope(|s| {
        for _ in 0..opts.jobs.max(1).min(specs.len().max(1)) {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= specs.len() {
                        break;
                    }
                    let (rec, case) = run_case(&specs[i], opts, limits);
                    done(&rec, case.as_ref());
                    out.lock().expect("bench results")[i] = Some(rec);
                }
            });
        }
    });
    out.into_inner()
        .expect("bench results")
        .into_iter()
        .map(|r| r.expect("every case ran"))
        .collect()
}
