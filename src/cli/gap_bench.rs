//! `biodyn gap bench`: the withheld-effect benchmark of the gap diagnosis
//! (`biodyn::gap::bench`, `docs/methods/gap_bench.md`). Reads the real sessions
//! (`--real-data`, default `../shared/data/real`), runs the fixed case set on
//! `--jobs` threads with a progress bar, and writes `bench_cases`, `bench_scores`,
//! `bench_confusion` (CSV + Parquet), `report.html`, `limits.json` and one
//! `cases/case_NNN/truth.json` per case (the sessions stay in memory: the truth is
//! never next to anything the diagnosis reads).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::gap::GapContext;
use crate::gap::bench::cases::{Case, default_set};
use crate::gap::bench::score::{Scored, aggregate, confusion};
use crate::gap::bench::{BenchOptions, CaseRecord, RealSession, Status, calibrate, run_bench};
use crate::io::read_trial;
use crate::pipeline::config::resolve_pipeline;
use crate::pipeline::runner::{plan, session_calibration};
use crate::report::page::{Page, escape, three_significant};
use crate::table::{Column, Table};

/// Subcommands of `biodyn gap`.
#[derive(Debug, Subcommand)]
pub enum GapCommand {
    /// Withheld-effect benchmark: diagnose cases whose injected cause only the scorer
    /// knows, and score the diagnosis (issue 17).
    Bench(BenchArgs),
}

/// Arguments of `biodyn gap bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Number of cases of the fixed set (blocks of 20: 8 singles, 4 pairs, 3 nulls,
    /// 3 out-of-library, 2 real-data injections).
    #[arg(long, default_value_t = 200)]
    pub cases: usize,
    /// Master seed of the set.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Cases run in parallel.
    #[arg(long, default_value_t = 2)]
    pub jobs: usize,
    /// Output folder (default `biodyn-out/gap-bench`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Twin replicas per diagnosis.
    #[arg(long, default_value_t = 30)]
    pub replicas: usize,
    /// Folder of the real data (`vaila-sit-to-stand/` inside).
    #[arg(long, default_value = "../shared/data/real")]
    pub real_data: PathBuf,
    /// Skip the oracle closure (one pipeline solve and diagnosis less per case).
    #[arg(long)]
    pub no_oracle: bool,
}

/// The vaila sit-to-stand session (docs/validation.md "Gap diagnosis on real data"):
/// `sts13pig`, the `sts` pipeline with motion calibration and segment lengths from
/// joint centres, markers and plates at 4 Hz, FP3 → `foot_l`.
fn vaila_session(real: &Path, work: &Path) -> Result<RealSession> {
    let dir = real.join("vaila-sit-to-stand");
    let files = ["sts_trial4_LC05.c3d", "sts_trial5_LC05.c3d"];
    for f in files {
        if !dir.join(f).is_file() {
            bail!("{} is missing", dir.join(f).display());
        }
    }
    std::fs::create_dir_all(work).with_context(|| format!("cannot create {}", work.display()))?;
    let pipeline = crate::pipeline::config::BUILTIN_PIPELINES
        .iter()
        .find(|(n, _)| *n == "sts")
        .map(|(_, t)| t.to_string())
        .context("builtin pipeline sts")?;
    let pipeline = pipeline
        .replace("cutoff_hz = \"gcv\"", "cutoff_hz = 4.0")
        .replace("cutoff_hz = 20.0", "cutoff_hz = 4.0")
        .replace("markers = \"static\"", "markers = \"motion\"")
        .replace("segment_lengths = false", "segment_lengths = true");
    std::fs::write(work.join("sts_vaila.toml"), pipeline)?;
    let mut toml = String::from(
        "pipeline = \"sts_vaila.toml\"\n[subject]\nid = \"LC05\"\nmass_kg = 14.5\nheight_m = 1.03\nsex = \"female\"\n[model]\nname = \"sts13pig\"\n",
    );
    for f in files {
        let p = std::fs::canonicalize(dir.join(f))?;
        toml.push_str(&format!(
            "[[trial]]\nfile = \"{}\"\ncondition = \"sts\"\n",
            p.display()
        ));
    }
    toml.push_str("[[plate]]\nnumber = 3\nbody = \"foot_l\"\n");
    std::fs::write(work.join("session.toml"), toml)?;
    let p = plan(work, Some(&work.join("out")))?;
    let calibration = session_calibration(&p)?.map(|(t, m, _)| (t, m));
    let context = GapContext::from_plan(&p, calibration);
    let mut trials = Vec::new();
    for t in &p.trials {
        let r = read_trial(&t.file).with_context(|| format!("reading {}", t.file.display()))?;
        trials.push((t.name.clone(), t.file.display().to_string(), r));
    }
    Ok(RealSession::new("vaila", context, trials, 2))
}

fn strs(v: impl Iterator<Item = String>) -> Column {
    Column::Str(v.collect())
}

fn opt_bool(b: Option<bool>) -> String {
    match b {
        Some(true) => "yes".into(),
        Some(false) => "no".into(),
        None => String::new(),
    }
}

/// The `bench_cases` table.
pub fn cases_table(recs: &[CaseRecord]) -> Table {
    let truth_s = |f: &dyn Fn(&crate::gap::bench::truth::Truth) -> String| {
        strs(
            recs.iter()
                .map(|r| r.truth.as_ref().map(f).unwrap_or_default()),
        )
    };
    let first = |r: &CaseRecord| r.truth.as_ref().and_then(|t| t.effects.first().cloned());
    let mag = |r: &CaseRecord| r.score.as_ref().and_then(|s| s.magnitude.first().cloned());
    let f64s = |f: &dyn Fn(&CaseRecord) -> Option<f64>| {
        Column::F64(recs.iter().map(|r| f(r).unwrap_or(f64::NAN)).collect())
    };
    let mut t = Table::new("bench_cases");
    t.push("case", strs(recs.iter().map(|r| r.spec.id())))
        .push("seed", strs(recs.iter().map(|r| r.spec.seed.to_string())))
        .push(
            "kind",
            strs(recs.iter().map(|r| r.spec.kind.name().to_string())),
        )
        .push(
            "status",
            strs(recs.iter().map(|r| r.status.name().to_string())),
        )
        .push(
            "error",
            strs(recs.iter().map(|r| match &r.status {
                Status::Scored => String::new(),
                Status::Skipped(m) | Status::Failed(m) => m.clone(),
            })),
        )
        .push("source", truth_s(&|t| t.source.clone()))
        .push("truth", truth_s(&|t| t.label()))
        .push(
            "level",
            strs(recs.iter().map(|r| {
                first(r)
                    .and_then(|e| e.level)
                    .map_or(String::new(), |l| l.name().into())
            })),
        )
        .push("magnitude", f64s(&|r| first(r).map(|e| e.magnitude)))
        .push(
            "limit_multiple",
            f64s(&|r| first(r).map(|e| e.limit_multiple)),
        )
        .push(
            "subject_mass_kg",
            f64s(&|r| r.truth.as_ref()?.subject.as_ref().map(|s| s.mass_kg)),
        )
        .push(
            "subject_height_m",
            f64s(&|r| r.truth.as_ref()?.subject.as_ref().map(|s| s.height_m)),
        )
        .push(
            "marker_noise_mm",
            f64s(&|r| r.truth.as_ref()?.marker_noise_mm),
        )
        .push(
            "verdict",
            strs(recs.iter().map(|r| {
                r.outcome
                    .as_ref()
                    .map_or(String::new(), |o| o.verdict.name().into())
            })),
        )
        .push(
            "claim",
            strs(
                recs.iter()
                    .map(|r| r.score.as_ref().map_or(String::new(), |s| s.claim.clone())),
            ),
        )
        .push(
            "top1_effect",
            strs(recs.iter().map(|r| {
                r.score
                    .as_ref()
                    .map_or(String::new(), |s| s.top1_name.clone())
            })),
        )
        .push(
            "top1",
            strs(
                recs.iter()
                    .map(|r| opt_bool(r.score.as_ref().and_then(|s| s.top1))),
            ),
        )
        .push(
            "top3",
            strs(
                recs.iter()
                    .map(|r| opt_bool(r.score.as_ref().and_then(|s| s.top3))),
            ),
        )
        .push(
            "top1_kind",
            strs(
                recs.iter()
                    .map(|r| opt_bool(r.score.as_ref().and_then(|s| s.top1_kind))),
            ),
        )
        .push("estimate", f64s(&|r| mag(r).map(|m| m.estimate)))
        .push("abs_error", f64s(&|r| mag(r).map(|m| m.abs_error)))
        .push("rel_error", f64s(&|r| mag(r).map(|m| m.rel_error)))
        .push(
            "within",
            strs(recs.iter().map(|r| opt_bool(mag(r).map(|m| m.within)))),
        )
        .push(
            "ci90_covers",
            strs(recs.iter().map(|r| opt_bool(mag(r).map(|m| m.covered)))),
        )
        .push(
            "closed_fraction",
            f64s(&|r| r.outcome.as_ref().map(|o| o.closed_fraction)),
        )
        .push(
            "oracle_closed",
            f64s(&|r| r.outcome.as_ref().map(|o| o.oracle_closed)),
        )
        .push("closure_ratio", f64s(&|r| r.score.as_ref()?.closure_ratio))
        .push(
            "pair_ok",
            strs(
                recs.iter()
                    .map(|r| opt_bool(r.score.as_ref().and_then(|s| s.pair_ok))),
            ),
        )
        .push("seconds", f64s(&|r| Some(r.seconds)))
        .push("description", truth_s(&|t| t.description.clone()));
    t
}

/// The `bench_scores` and `bench_confusion` tables (and their rows for the page).
type Confusion = std::collections::BTreeMap<(String, String), usize>;

fn score_tables(
    recs: &[CaseRecord],
) -> (
    Table,
    Table,
    Vec<crate::gap::bench::score::ScoreRow>,
    Confusion,
) {
    let scored: Vec<Scored> = recs
        .iter()
        .filter_map(|r| {
            Some(Scored {
                truth: r.truth.as_ref()?,
                score: r.score.as_ref()?,
            })
        })
        .collect();
    let rows = aggregate(&scored);
    let mut s = Table::new("bench_scores");
    s.push("metric", strs(rows.iter().map(|r| r.metric.clone())))
        .push("scope", strs(rows.iter().map(|r| r.scope.clone())))
        .push("value", Column::F64(rows.iter().map(|r| r.value).collect()))
        .push("n", Column::I64(rows.iter().map(|r| r.n as i64).collect()))
        .push("target", strs(rows.iter().map(|r| r.target.clone())))
        .push("met", strs(rows.iter().map(|r| opt_bool(r.met))));
    let conf = confusion(&scored);
    let mut c = Table::new("bench_confusion");
    c.push("truth", strs(conf.keys().map(|k| k.0.clone())))
        .push("claim", strs(conf.keys().map(|k| k.1.clone())))
        .push(
            "count",
            Column::I64(conf.values().map(|v| *v as i64).collect()),
        );
    (s, c, rows, conf)
}

fn page(
    recs: &[CaseRecord],
    rows: &[crate::gap::bench::score::ScoreRow],
    conf: &Confusion,
    args: &BenchArgs,
    wall_s: f64,
) -> String {
    let mut p = Page::new("biodyn gap bench");
    p.style("table{border-collapse:collapse;margin:8px 0 18px}td,th{border:1px solid #ccc;padding:2px 6px;font-size:13px}td.no{background:#fde2e2}td.yes{background:#e2f5e2}");
    let n_ok = recs.iter().filter(|r| r.status == Status::Scored).count();
    p.push(&format!(
        "<h1>Withheld-effect benchmark of the gap diagnosis</h1><p>{} cases (seed {}, {} twin replicas, {} jobs): {} scored, {} skipped, {} failed; {:.0} s wall.</p>",
        recs.len(),
        args.seed,
        args.replicas,
        args.jobs,
        n_ok,
        recs.iter().filter(|r| matches!(r.status, Status::Skipped(_))).count(),
        recs.iter().filter(|r| matches!(r.status, Status::Failed(_))).count(),
        wall_s
    ));
    p.push("<h2>Scores</h2><table><tr><th>metric</th><th>scope</th><th>value</th><th>n</th><th>target</th><th>met</th></tr>");
    for r in rows {
        let met = opt_bool(r.met);
        p.push(&format!(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"{met}\">{met}</td></tr>",
            escape(&r.metric),
            escape(&r.scope),
            if r.value.is_finite() { three_significant(r.value) } else { "—".into() },
            r.n,
            escape(&r.target)
        ));
    }
    p.push("</table><h2>Confusion (truth × claim)</h2><table><tr><th>truth</th><th>claim</th><th>count</th></tr>");
    for ((a, b), n) in conf {
        p.push(&format!(
            "<tr><td>{}</td><td>{}</td><td>{n}</td></tr>",
            escape(a),
            escape(b)
        ));
    }
    p.push("</table><h2>Cases not scored</h2><table><tr><th>case</th><th>seed</th><th>status</th><th>reason</th></tr>");
    for r in recs.iter().filter(|r| r.status != Status::Scored) {
        let (Status::Skipped(m) | Status::Failed(m)) = &r.status else {
            continue;
        };
        p.push(&format!(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            r.spec.id(),
            r.spec.seed,
            r.status.name(),
            escape(m)
        ));
    }
    p.push("</table><p>Tables: bench_cases, bench_scores, bench_confusion (CSV + Parquet); method: docs/methods/gap_bench.md.</p>");
    p.finish()
}

fn write_json(path: &Path, v: &impl serde::Serialize) -> Result<()> {
    crate::table::atomic_write(path, |f| {
        use std::io::Write;
        f.write_all(serde_json::to_string_pretty(v).expect("json").as_bytes())
            .map_err(|source| crate::table::TableError::Io {
                path: path.display().to_string(),
                source,
            })
    })?;
    Ok(())
}

pub fn run(args: &BenchArgs) -> Result<ExitCode> {
    if args.cases == 0 {
        bail!("--cases must be at least 1");
    }
    if args.replicas < 4 {
        bail!(
            "--replicas must be at least 4 (half weigh, half give the null), got {}",
            args.replicas
        );
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("biodyn-out/gap-bench"));
    std::fs::create_dir_all(out.join("cases"))
        .with_context(|| format!("cannot create {}", out.display()))?;
    let t0 = std::time::Instant::now();
    let (real, real_missing) =
        match vaila_session(&args.real_data, &out.join("real_sessions/vaila")) {
            Ok(s) => (vec![s], String::new()),
            Err(e) => (vec![], format!("no real session: {e:#}")),
        };
    if real.is_empty() && std::env::var("CI").is_ok_and(|v| v == "true") {
        bail!("CI=true and the real data is missing: {real_missing}");
    }
    let opts = BenchOptions {
        seed: args.seed,
        jobs: args.jobs.max(1),
        replicas: args.replicas,
        pipeline: resolve_pipeline("sts", Path::new("."))?.config,
        real,
        real_missing,
        oracle: !args.no_oracle,
    };
    eprintln!("calibrating the detection limits on a clean reference session …");
    let (limits, reference) = calibrate(&opts)?;
    write_json(
        &out.join("limits.json"),
        &serde_json::json!({
            "schema": "biodyn.gap_bench.limits/1",
            "limits": limits,
            "reference_verdict": reference.outcome.as_ref().map(|o| o.verdict.name()),
            "reference_seconds": reference.seconds,
        }),
    )?;
    let specs = default_set(args.cases, args.seed, &limits);
    let bar = if std::env::var("BIODYN_NO_PROGRESS").is_ok() {
        ProgressBar::hidden()
    } else {
        let b =
            ProgressBar::with_draw_target(Some(specs.len() as u64), ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template(
                "{msg} [{bar:30}] {pos}/{len} cases ({elapsed}, eta {eta})",
            )
            .expect("template")
            .progress_chars("=> "),
        );
        b.set_message("gap bench");
        b
    };
    let write_errors: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let done = |rec: &CaseRecord, case: Option<&Case>| {
        if let Status::Failed(m) = &rec.status {
            bar.println(format!("{} failed ({m})", rec.spec.id()));
        }
        if let Some(t) = case.map(|c| &c.truth).or(rec.truth.as_ref()) {
            let dir = out.join("cases").join(rec.spec.id());
            let r = std::fs::create_dir_all(&dir)
                .map_err(anyhow::Error::from)
                .and_then(|_| write_json(&dir.join("truth.json"), t));
            if let Err(e) = r {
                write_errors
                    .lock()
                    .expect("errors")
                    .push(format!("{}: {e:#}", rec.spec.id()));
            }
        }
        bar.inc(1);
    };
    let recs = run_bench(&specs, &opts, &limits, &done);
    bar.finish_and_clear();
    if let Some(e) = write_errors.into_inner().expect("errors").first() {
        bail!("writing a truth.json: {e}");
    }
    let wall = t0.elapsed().as_secs_f64();
    let cases = cases_table(&recs);
    let (scores, conf_table, rows, conf) = score_tables(&recs);
    for t in [&cases, &scores, &conf_table] {
        t.write_csv(&out.join(format!("{}.csv", t.name)))?;
        t.write_parquet(&out.join(format!("{}.parquet", t.name)))?;
    }
    let html = page(&recs, &rows, &conf, args, wall);
    crate::table::atomic_write(&out.join("report.html"), |f| {
        use std::io::Write;
        f.write_all(html.as_bytes())
            .map_err(|source| crate::table::TableError::Io {
                path: out.join("report.html").display().to_string(),
                source,
            })
    })?;
    let failed = recs
        .iter()
        .filter(|r| matches!(r.status, Status::Failed(_)))
        .count();
    let skipped = recs
        .iter()
        .filter(|r| matches!(r.status, Status::Skipped(_)))
        .count();
    for r in rows.iter().filter(|r| r.met.is_some()) {
        println!(
            "{:<34} {:<16} {:>8} (n {:>3}, target {}) {}",
            r.metric,
            r.scope,
            three_significant(r.value),
            r.n,
            r.target,
            if r.met == Some(true) { "met" } else { "MISSED" }
        );
    }
    println!(
        "{} cases: {} scored, {skipped} skipped, {failed} failed; {wall:.1} s → {}",
        recs.len(),
        recs.len() - skipped - failed,
        out.display()
    );
    if std::env::var("CI").is_ok_and(|v| v == "true") && skipped > 0 {
        bail!("CI=true: {skipped} case(s) skipped");
    }
    Ok(ExitCode::SUCCESS)
}
