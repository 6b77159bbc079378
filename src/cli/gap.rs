//! `biodyn gap SESSION_DIR`: diagnose the sim-to-real gap of a session (where the
//! model and the measurements disagree, which unmodelled effect causes it, how far the
//! held-out gap shrinks) and write `gap_map`, `gap_effects`, `gap_shrinkage`,
//! `gap_confounds` (CSV + Parquet), `gap_summary.json` and the HTML page
//! `report.html` (`report::gap`). The session is solved in
//! memory by the same pipeline as `biodyn run` (no table of an earlier run is read).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::Args;

use super::gap_tables::{result_tables, strs};
use crate::gap::diagnose::Diagnosis;
use crate::gap::{DiagnosisOptions, GapContext, GapSession, diagnose};
use crate::io::read_trial;
use crate::pipeline::runner::{plan, session_calibration};
use crate::table::{Column, Table};

/// Arguments of `biodyn gap`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct GapArgs {
    /// `bench`: the withheld-effect benchmark (a session folder named `bench` is
    /// given as `./bench`).
    #[command(subcommand)]
    pub command: Option<super::gap_bench::GapCommand>,
    /// Session folder holding `session.toml`, or an IMU arm study folder holding
    /// `study.toml` (G4: the IMU gap).
    #[arg(required = true)]
    pub session: Option<PathBuf>,
    /// Output folder (default `SESSION/biodyn-out/gap`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Comma-separated effect names or prefixes (`time_offset,cop_offset:FP1`);
    /// default: the whole library.
    #[arg(long, value_delimiter = ',')]
    pub effects: Option<Vec<String>>,
    /// Synthetic-twin replicas (half for the weights, half for the null).
    #[arg(long, default_value_t = 30)]
    pub replicas: usize,
    /// Threads for the twin.
    #[arg(long, default_value_t = 2)]
    pub jobs: usize,
}

pub fn run(args: &GapArgs) -> Result<ExitCode> {
    if let Some(super::gap_bench::GapCommand::Bench(b)) = &args.command {
        return super::gap_bench::run(b);
    }
    let Some(session_dir) = &args.session else {
        bail!("biodyn gap: a session folder (or `bench`) is required");
    };
    if args.replicas < 4 {
        bail!(
            "--replicas must be at least 4 (half weigh, half give the null), got {}",
            args.replicas
        );
    }
    if session_dir.join("study.toml").is_file() && !session_dir.join("session.toml").is_file() {
        super::gap_arm::run_study(
            session_dir,
            args.out.as_deref(),
            &crate::gap::imu::ImuDiagnosisOptions {
                replicas: args.replicas,
                jobs: args.jobs.max(1),
                effects: args.effects.clone(),
                ..Default::default()
            },
        )?;
        return Ok(ExitCode::SUCCESS);
    }
    let p = plan(session_dir, None)?;
    if let Some(t) = p.trials.iter().find(|t| t.forces.is_some()) {
        bail!(
            "trial {}: loads from an OpenSim GRF file are not supported by `biodyn gap` yet (only the recording's force plates)",
            t.name
        );
    }
    let calibration = session_calibration(&p)?.map(|(t, m, _)| (t, m));
    let context = GapContext::from_plan(&p, calibration);
    let mut recordings = Vec::with_capacity(p.trials.len());
    for t in &p.trials {
        let r = read_trial(&t.file).with_context(|| format!("reading {}", t.file.display()))?;
        recordings.push((t.name.clone(), t.file.display().to_string(), r));
    }
    let named: Vec<(String, String, &crate::io::Trial)> = recordings
        .iter()
        .map(|(n, f, r)| (n.clone(), f.clone(), r))
        .collect();
    let session = GapSession::solve(context, &named)?;
    let d = diagnose(
        &session,
        &DiagnosisOptions {
            replicas: args.replicas,
            jobs: args.jobs.max(1),
            effects: args.effects.clone(),
            ..DiagnosisOptions::default()
        },
    )?;
    let out = args.out.clone().unwrap_or_else(|| p.out_dir.join("gap"));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    for t in tables(&d) {
        t.write_csv(&out.join(format!("{}.csv", t.name)))?;
        t.write_parquet(&out.join(format!("{}.parquet", t.name)))?;
    }
    let summary = serde_json::json!({
        "schema": "biodyn.gap/1",
        "session": p.session.file.display().to_string(),
        "verdict": d.verdict,
        "text": d.text,
        "selected": d.selected,
        "closed_fraction": d.closed_fraction,
        "closed_ci90": d.closed_ci90,
        "z_gap": d.z_gap,
        "z_after": d.z_after,
        "verdict_paragraph": crate::report::gap::verdict_paragraph(&d),
        "attribution": d.attribution,
        "attribution_exact": d.attribution_exact,
        "selected_estimates": d.selected.iter().filter_map(|s| d.effects.iter().find(|e| &e.name == s)).map(|e| serde_json::json!({
            "effect": e.name,
            "correct": crate::report::gap::correct_argument(e),
            "estimates": e.estimates,
        })).collect::<Vec<_>>(),
        "max_cell_z": d.max_cell_z,
        "thresholds": d.thresholds,
        "cost": d.cost,
        "twin_cost_mean": d.twin_cost_mean,
        "twin_cost_sd": d.twin_cost_sd,
        "noise": d.noise,
        "replicas": d.replicas,
        "lines_of_action": d.lines_of_action,
        "pairs": d.pairs,
        "refit_evaluations": d.refit_evaluations,
        "refit_seconds": d.refit_seconds,
        "twin_seconds": d.twin_seconds,
        "seconds": d.seconds,
    });
    crate::table::atomic_write(&out.join("gap_summary.json"), |f| {
        use std::io::Write;
        f.write_all(
            serde_json::to_string_pretty(&summary)
                .expect("json")
                .as_bytes(),
        )
        .map_err(|source| crate::table::TableError::Io {
            path: out.join("gap_summary.json").display().to_string(),
            source,
        })
    })?;
    let html = crate::report::gap::page(
        &d,
        &crate::report::gap::ReportInfo {
            session: session_dir.display().to_string(),
            version: env!("CARGO_PKG_VERSION").to_string(),
        },
    )?;
    let report = out.join("report.html");
    crate::table::atomic_write(&report, |f| {
        use std::io::Write;
        f.write_all(html.as_bytes())
            .map_err(|source| crate::table::TableError::Io {
                path: report.display().to_string(),
                source,
            })
    })?;
    println!("{}: {}", d.verdict.name(), d.text);
    println!(
        "{:.1} s ({} twin replicas, {:.1} s) → {}",
        d.seconds,
        d.replicas,
        d.twin_seconds,
        out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// The four tables of a diagnosis.
pub fn tables(d: &Diagnosis) -> Vec<Table> {
    let mut map = Table::new("gap_map");
    map.push("trial", strs(d.map.iter().map(|r| r.trial.as_str())))
        .push("channel", strs(d.map.iter().map(|r| r.channel)))
        .push(
            "component",
            strs(d.map.iter().map(|r| r.component.as_str())),
        )
        .push("phase", strs(d.map.iter().map(|r| r.phase.as_str())))
        .push("band", strs(d.map.iter().map(|r| r.band)))
        .push("unit", strs(d.map.iter().map(|r| r.unit)))
        .push(
            "value",
            Column::F64(d.map.iter().map(|r| r.value).collect()),
        )
        .push(
            "twin_mean",
            Column::F64(d.map.iter().map(|r| r.twin_mean).collect()),
        )
        .push(
            "twin_sd",
            Column::F64(d.map.iter().map(|r| r.twin_sd).collect()),
        )
        .push("z", Column::F64(d.map.iter().map(|r| r.z).collect()));
    let [eff, sh, cf] = result_tables(&d.effects, d.verdict.name(), &d.shrinkage, &d.confounds);
    vec![map, eff, sh, cf]
}
