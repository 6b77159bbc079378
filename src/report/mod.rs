//! Reports built from the pipeline's tables (DESIGN.md §2: `report` reads tables and
//! calls the algorithms, never the other way round).
//!
//! `biodyn report sts SESSION_DIR` — the sit-to-stand comparison of seed 001:
//!
//! 1. [`sts_report`] resolves the session's plan (`pipeline::runner::plan`), checks
//!    that the pipeline outputs exist and are fresh ([`staleness`]: the outputs'
//!    `provenance.json` against the current session, pipeline and input hashes and the
//!    biodyn version) and re-runs the pipeline through `pipeline::runner::run` when not;
//! 2. [`data`] reads each processed trial's Parquet tables and `summary.json`;
//! 3. [`phases`] detects the four phases of seed 001 §2.2 from the seat load, the feet
//!    load and the COM velocity with the pipeline's `[phases]` thresholds;
//! 4. [`sts`] computes per-trial metrics (phase durations, fit errors, COM peaks,
//!    joint angles, extensor moment peaks and impulses per phase, the FRSTST measure)
//!    and their mean ± SD per condition; [`pose`] rebuilds joint centres for the stick
//!    figures;
//! 5. [`figures`] draws the SVG figures ([`svg`], plotters' SVG backend) and [`html`]
//!    writes one self-contained page (inline SVG, no network) next to the summary
//!    tables (CSV + Parquet).
//!
//! Methods and equations: `docs/methods/report.md`.

pub mod data;
pub mod figures;
pub mod html;
pub mod phases;
pub mod pose;
pub mod sts;
pub mod svg;

use std::path::{Path, PathBuf};

use crate::pipeline::PipelineError;
use crate::pipeline::provenance::file_hash;
use crate::pipeline::runner::{Plan, RunOptions, plan, run};
use crate::table::{Column, Table, TableError};

use data::TrialData;
use phases::{Phase, detect};
use sts::{ComparisonRow, SummaryRow, TrialAnalysis};

/// Errors of the report commands.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The session or pipeline could not be planned or run.
    #[error(transparent)]
    Pipeline(#[from] PipelineError),
    /// A pipeline output could not be read.
    #[error("cannot read {path}: {message}")]
    Input {
        /// File.
        path: String,
        /// Why.
        message: String,
    },
    /// Writing the report failed.
    #[error(transparent)]
    Table(#[from] TableError),
    /// Writing the report failed.
    #[error("cannot write {path}: {message}")]
    Output {
        /// File.
        path: String,
        /// Why.
        message: String,
    },
    /// No trial could be reported.
    #[error("{0}")]
    Nothing(String),
}

/// Options of `biodyn report sts`.
#[derive(Debug, Clone)]
pub struct StsOptions {
    /// Report folder (default `<pipeline outputs>/report_sts`).
    pub out: Option<PathBuf>,
    /// Pipeline output folder (default `SESSION_DIR/biodyn-out`).
    pub run_out: Option<PathBuf>,
    /// Re-run the pipeline even when its outputs are fresh.
    pub rerun: bool,
    /// Trials processed in parallel when the pipeline runs.
    pub jobs: usize,
    /// Progress bars while the pipeline runs.
    pub progress: bool,
}

impl Default for StsOptions {
    fn default() -> Self {
        StsOptions {
            out: None,
            run_out: None,
            rerun: false,
            jobs: 1,
            progress: false,
        }
    }
}

/// What `biodyn report sts` did.
#[derive(Debug, Clone)]
pub struct StsOutcome {
    /// Report folder.
    pub out_dir: PathBuf,
    /// The HTML page.
    pub html: PathBuf,
    /// Pipeline output folder.
    pub run_out: PathBuf,
    /// Why the pipeline was (re-)run; empty if its outputs were fresh.
    pub reran: Vec<String>,
    /// Trials reported.
    pub trials: Vec<String>,
    /// Trials that could not be reported, with the reason.
    pub failed: Vec<(String, String)>,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Notes (per trial and overall).
    pub notes: Vec<String>,
    /// The summary sentences (plain text).
    pub summary: Vec<String>,
}

fn canon(p: &Path) -> PathBuf {
    p.canonicalize().unwrap_or_else(|_| p.to_path_buf())
}

/// Why the pipeline outputs in `plan.out_dir` are missing or stale (empty = fresh):
/// no `provenance.json`, another biodyn version or table layout
/// ([`crate::pipeline::OUTPUT_FORMAT`]), a changed session file, pipeline or input
/// (SHA-256), or a trial folder missing for a trial the provenance lists as done.
pub fn staleness(plan: &Plan) -> Vec<String> {
    let prov_path = plan.out_dir.join("provenance.json");
    let prov: serde_json::Value = match std::fs::read_to_string(&prov_path)
        .ok()
        .and_then(|s| serde_json::from_str(&s).ok())
    {
        Some(p) => p,
        None => return vec![format!("no pipeline outputs in {}", plan.out_dir.display())],
    };
    let mut why = Vec::new();
    let v = prov["biodyn_version"].as_str().unwrap_or("?");
    if v != env!("CARGO_PKG_VERSION") {
        why.push(format!(
            "outputs written by biodyn {v}, this is {}",
            env!("CARGO_PKG_VERSION")
        ));
    }
    let format = prov["output_format"].as_u64().unwrap_or(1);
    if format != u64::from(crate::pipeline::OUTPUT_FORMAT) {
        why.push(format!(
            "outputs in table layout {format}, this biodyn writes layout {}",
            crate::pipeline::OUTPUT_FORMAT
        ));
    }
    if prov["session"]["sha256"].as_str() != Some(plan.session.sha256.as_str()) {
        why.push("session.toml changed".into());
    }
    if prov["pipeline"]["sha256"].as_str() != Some(plan.pipeline.sha256.as_str()) {
        why.push(format!("pipeline {} changed", plan.pipeline.source));
    }
    let recorded: Vec<(PathBuf, String)> = prov["inputs"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|i| {
                    Some((
                        canon(Path::new(i["file"].as_str()?)),
                        i["sha256"].as_str()?.to_string(),
                    ))
                })
                .collect()
        })
        .unwrap_or_default();
    let mut inputs: Vec<&Path> = vec![plan.session.file.as_path()];
    inputs.extend(plan.static_trial.as_deref());
    for t in &plan.trials {
        inputs.push(&t.file);
        inputs.extend(t.forces.as_deref());
    }
    for f in inputs {
        let c = canon(f);
        match recorded.iter().find(|(p, _)| *p == c) {
            None => why.push(format!("input {} is new", f.display())),
            Some((_, h)) => match file_hash(f) {
                Ok((now, _)) if &now == h => {}
                _ => why.push(format!("input {} changed", f.display())),
            },
        }
    }
    for t in &plan.trials {
        let rec = prov["trials"]
            .as_array()
            .and_then(|a| a.iter().find(|r| r["name"].as_str() == Some(&t.name)));
        match rec {
            None => why.push(format!("trial {} was not processed", t.name)),
            Some(r) => {
                let ok = r["status"].as_str().unwrap_or("").starts_with("ok");
                if ok && !plan.out_dir.join(&t.name).join("summary.json").is_file() {
                    why.push(format!("the outputs of trial {} are missing", t.name));
                }
            }
        }
    }
    why
}

/// Build the sit-to-stand report of `session_dir`.
pub fn sts_report(session_dir: &Path, opts: &StsOptions) -> Result<StsOutcome, ReportError> {
    let p = plan(session_dir, opts.run_out.as_deref())?;
    let mut reran = staleness(&p);
    if opts.rerun && reran.is_empty() {
        reran.push("--rerun".into());
    }
    if !reran.is_empty() {
        run(
            &p,
            &RunOptions {
                jobs: opts.jobs.max(1),
                progress: opts.progress,
            },
        )?;
    }
    let prov: serde_json::Value = std::fs::read_to_string(p.out_dir.join("provenance.json"))
        .ok()
        .and_then(|s| serde_json::from_str(&s).ok())
        .unwrap_or(serde_json::Value::Null);
    let session_notes: Vec<String> = prov["session_notes"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|s| s.as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default();
    let out_dir = opts
        .out
        .clone()
        .unwrap_or_else(|| p.out_dir.join("report_sts"));
    if canon(&out_dir) == canon(&p.session.dir) {
        return Err(ReportError::Output {
            path: out_dir.display().to_string(),
            message: "the report folder cannot be the session folder".into(),
        });
    }
    std::fs::create_dir_all(&out_dir).map_err(|e| ReportError::Output {
        path: out_dir.display().to_string(),
        message: e.to_string(),
    })?;
    // Trials.
    let cfg = &p.pipeline.config.phases;
    let mass = p.session.config.subject.mass_kg;
    let g = p.model.gravity().norm();
    let mut trials = Vec::new();
    let mut failed = Vec::new();
    for t in &p.trials {
        let rec = prov["trials"]
            .as_array()
            .and_then(|a| a.iter().find(|r| r["name"].as_str() == Some(&t.name)));
        if let Some(r) = rec
            && r["status"] == "failed"
        {
            failed.push((
                t.name.clone(),
                r["error"]["message"]
                    .as_str()
                    .unwrap_or("failed in the pipeline")
                    .to_string(),
            ));
            continue;
        }
        match TrialData::load(&p.out_dir.join(&t.name)) {
            Ok(d) => {
                // The model's mass: the residual is m a_COM − ΣF − m g of that model
                // (equal to the subject's for the scaled sts13 models).
                let ph = detect(&d, cfg, p.model.total_mass(), g);
                let sk = pose::Skeleton::new(&p.model, &d, &session_notes);
                trials.push(TrialAnalysis::new(d, ph, mass, Some(sk)));
            }
            Err(e) => failed.push((t.name.clone(), e.to_string())),
        }
    }
    if trials.is_empty() {
        return Err(ReportError::Nothing(format!(
            "no trial of {} could be reported: {}",
            session_dir.display(),
            failed
                .iter()
                .map(|(n, e)| format!("{n}: {e}"))
                .collect::<Vec<_>>()
                .join("; ")
        )));
    }
    let conditions = sts::condition_order(&trials);
    let summary = sts::summarise(&trials);
    let comparison = sts::compare(&summary, &conditions);
    // Tables.
    let id = p.session.config.subject.id.clone();
    let tables = vec![
        phases_table(&id, &trials),
        peaks_table(&id, &trials),
        metrics_table(&id, &trials),
        summary_table(&id, &summary),
        comparison_table(&id, &comparison),
    ];
    let mut files = Vec::new();
    for t in &tables {
        let csv = out_dir.join(format!("{}.csv", t.name));
        let pq = out_dir.join(format!("{}.parquet", t.name));
        t.write_csv(&csv)?;
        t.write_parquet(&pq)?;
        files.push(csv);
        files.push(pq);
    }
    // Page.
    let page = html::StsPage {
        plan: &p,
        provenance: &prov,
        trials: &trials,
        conditions: &conditions,
        summary: &summary,
        comparison: &comparison,
        failed: &failed,
        reran: &reran,
    };
    let built = page.build().map_err(|m| ReportError::Output {
        path: out_dir.display().to_string(),
        message: format!("figure: {m}"),
    })?;
    let fig_dir = out_dir.join("figures");
    std::fs::create_dir_all(&fig_dir).map_err(|e| ReportError::Output {
        path: fig_dir.display().to_string(),
        message: e.to_string(),
    })?;
    for f in &built.figures {
        let path = fig_dir.join(format!("{}.svg", f.id));
        write_text(&path, &f.svg)?;
        files.push(path);
    }
    let html_path = out_dir.join("sts_report.html");
    write_text(&html_path, &built.html)?;
    files.push(html_path.clone());
    let mut notes = Vec::new();
    for t in &trials {
        for n in &t.notes {
            notes.push(format!("{}: {n}", t.data.name));
        }
    }
    Ok(StsOutcome {
        out_dir,
        html: html_path,
        run_out: p.out_dir.clone(),
        reran,
        trials: trials.iter().map(|t| t.data.name.clone()).collect(),
        failed,
        files,
        notes,
        summary: built.summary_text,
    })
}

fn write_text(path: &Path, text: &str) -> Result<(), ReportError> {
    crate::table::atomic_write(path, |f| {
        use std::io::Write;
        f.write_all(text.as_bytes())
            .map_err(|source| TableError::Io {
                path: path.display().to_string(),
                source,
            })
    })?;
    Ok(())
}

struct Cols {
    subject: Vec<String>,
    trial: Vec<String>,
    condition: Vec<String>,
}

impl Cols {
    fn new() -> Self {
        Cols {
            subject: vec![],
            trial: vec![],
            condition: vec![],
        }
    }
    fn push(&mut self, s: &str, t: &str, c: &str) {
        self.subject.push(s.into());
        self.trial.push(t.into());
        self.condition.push(c.into());
    }
    fn into_table(self, name: &str) -> Table {
        let mut t = Table::new(name);
        t.push("subject", Column::Str(self.subject))
            .push("trial", Column::Str(self.trial))
            .push("condition", Column::Str(self.condition));
        t
    }
}

/// `sts_phases`: one row per trial × phase (`seated`, `transient_1`, `transient_2`,
/// `standing`, `rise`): start, end and duration (s; NaN when missing), `status`
/// (`complete`, `partial`: a boundary is the recording's edge, `missing`) and the rule.
pub fn phases_table(subject: &str, trials: &[TrialAnalysis]) -> Table {
    let mut id = Cols::new();
    let (mut ph, mut st, mut a, mut b, mut d, mut fa, mut fb, mut note) = (
        vec![],
        vec![],
        vec![],
        vec![],
        vec![],
        vec![],
        vec![],
        vec![],
    );
    for t in trials {
        let t0 = t.data.time.first().copied().unwrap_or(0.0);
        let fs = t.data.rate_hz;
        for s in &t.phases.spans {
            id.push(subject, &t.data.name, &t.data.condition);
            ph.push(s.phase.key().to_string());
            st.push(s.status.key().to_string());
            a.push(s.start_s);
            b.push(s.end_s);
            d.push(if s.present() {
                s.duration_s()
            } else {
                f64::NAN
            });
            fa.push((s.start_s - t0) * fs);
            fb.push((s.end_s - t0) * fs);
            note.push(s.note.clone());
        }
    }
    let mut t = id.into_table("sts_phases");
    t.push("phase", Column::Str(ph))
        .push("status", Column::Str(st))
        .push("start_s", Column::F64(a))
        .push("end_s", Column::F64(b))
        .push("duration_s", Column::F64(d))
        .push("start_frame", Column::F64(fa))
        .push("end_frame", Column::F64(fb))
        .push("rule", Column::Str(note));
    t
}

/// `sts_peaks`: one row per trial × phase × joint (or group): peak extensor moment and
/// its time, impulse — per kg and absolute; `peak_at_recording_edge` = `yes` when the
/// peak of a partial phase sits on the recording's first or last frame.
pub fn peaks_table(subject: &str, trials: &[TrialAnalysis]) -> Table {
    let mut id = Cols::new();
    let mut c: (Vec<String>, Vec<String>, Vec<String>, Vec<String>) =
        (vec![], vec![], vec![], vec![]);
    let mut v: [Vec<f64>; 5] = Default::default();
    for t in trials {
        for r in &t.peaks {
            id.push(subject, &t.data.name, &t.data.condition);
            c.0.push(r.phase.key().into());
            c.1.push(r.status.key().into());
            c.2.push(r.joint.clone());
            c.3.push(if r.peak_at_edge { "yes" } else { "no" }.into());
            v[0].push(r.peak_nm_per_kg);
            v[1].push(r.peak_time_s);
            v[2].push(r.impulse_nms_per_kg);
            v[3].push(r.peak_nm);
            v[4].push(r.impulse_nms);
        }
    }
    let mut t = id.into_table("sts_peaks");
    t.push("phase", Column::Str(c.0))
        .push("phase_status", Column::Str(c.1))
        .push("joint", Column::Str(c.2))
        .push("peak_at_recording_edge", Column::Str(c.3));
    for (name, col) in [
        "peak_nm_per_kg",
        "peak_time_s",
        "impulse_nms_per_kg",
        "peak_nm",
        "impulse_nms",
    ]
    .iter()
    .zip(v)
    {
        t.push(name, Column::F64(col));
    }
    t
}

/// `sts_metrics`: every per-trial scalar (metric, phase, joint, unit, value).
pub fn metrics_table(subject: &str, trials: &[TrialAnalysis]) -> Table {
    let mut id = Cols::new();
    let (mut m, mut p, mut j, mut u, mut v) = (vec![], vec![], vec![], vec![], vec![]);
    for t in trials {
        for r in &t.metrics {
            id.push(subject, &t.data.name, &t.data.condition);
            m.push(r.metric.clone());
            p.push(r.phase.clone());
            j.push(r.joint.clone());
            u.push(r.unit.clone());
            v.push(r.value);
        }
    }
    let mut t = id.into_table("sts_metrics");
    t.push("metric", Column::Str(m))
        .push("phase", Column::Str(p))
        .push("joint", Column::Str(j))
        .push("unit", Column::Str(u))
        .push("value", Column::F64(v));
    t
}

/// `sts_summary`: per condition × metric × phase × joint: mean, SD (n − 1), n; the
/// `trial` column lists the trials aggregated (`+`-joined).
pub fn summary_table(subject: &str, rows: &[SummaryRow]) -> Table {
    let mut id = Cols::new();
    let (mut m, mut p, mut j, mut u, mut mean, mut sd, mut n) =
        (vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
    for r in rows {
        id.push(subject, &r.trials.join("+"), &r.condition);
        m.push(r.metric.clone());
        p.push(r.phase.clone());
        j.push(r.joint.clone());
        u.push(r.unit.clone());
        mean.push(r.mean);
        sd.push(r.sd);
        n.push(r.n as i64);
    }
    let mut t = id.into_table("sts_summary");
    t.push("metric", Column::Str(m))
        .push("phase", Column::Str(p))
        .push("joint", Column::Str(j))
        .push("unit", Column::Str(u))
        .push("mean", Column::F64(mean))
        .push("sd", Column::F64(sd))
        .push("n", Column::I64(n));
    t
}

/// `sts_comparison`: each condition against the reference (the first: `slow`) —
/// means, difference and percent change.
pub fn comparison_table(subject: &str, rows: &[ComparisonRow]) -> Table {
    let mut id = Cols::new();
    let (mut rf, mut m, mut p, mut j, mut u) = (vec![], vec![], vec![], vec![], vec![]);
    let mut v: [Vec<f64>; 4] = Default::default();
    for r in rows {
        id.push(subject, "all", &r.condition);
        rf.push(r.reference.clone());
        m.push(r.metric.clone());
        p.push(r.phase.clone());
        j.push(r.joint.clone());
        u.push(r.unit.clone());
        v[0].push(r.reference_mean);
        v[1].push(r.mean);
        v[2].push(r.difference);
        v[3].push(r.percent);
    }
    let mut t = id.into_table("sts_comparison");
    t.push("reference", Column::Str(rf))
        .push("metric", Column::Str(m))
        .push("phase", Column::Str(p))
        .push("joint", Column::Str(j))
        .push("unit", Column::Str(u));
    for (name, col) in ["reference_mean", "mean", "difference", "percent"]
        .iter()
        .zip(v)
    {
        t.push(name, Column::F64(col));
    }
    t
}

/// The phases, in report order (for callers that iterate).
pub const PHASES: [Phase; 5] = sts::PEAK_PHASES;
