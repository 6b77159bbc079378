//! `biodyn run` and `biodyn plan`: process a session folder.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::Args;

use crate::gap::correct::{Corrections, parse_argument};
use crate::pipeline::runner::{RunOptions, TrialCorrection, plan, run_corrected};

/// Process a session folder (`session.toml`): calibrate, IK, derivatives, contacts,
/// inverse dynamics, COM/COP and residuals for every trial; tidy tables (CSV +
/// Parquet), OpenSim `.mot`/`.sto` and `provenance.json` in the output folder.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Session folder holding `session.toml`.
    pub session: PathBuf,
    /// Output folder (default `SESSION/biodyn-out`). Never inside the inputs.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Trials processed in parallel.
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// Apply an effect of `biodyn gap`'s library before processing, SI values in
    /// parameter order (`time_offset:FP2=0.008`, `cop_offset:FP1=0.010,-0.006`);
    /// repeatable; overrides the same effect in session.toml's `[corrections]`.
    #[arg(long = "correct", value_name = "EFFECT=VALUE")]
    pub correct: Vec<String>,
}

/// Print the resolved plan of a session without computing anything.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Session folder holding `session.toml`.
    pub session: PathBuf,
    /// Output folder the run would use.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(args: &RunArgs) -> Result<ExitCode> {
    let p = plan(&args.session, args.out.as_deref())?;
    // Corrections: session.toml's table, then --correct (which wins for the same name).
    let mut list: Vec<(String, Vec<f64>, String)> = p
        .session
        .config
        .corrections
        .iter()
        .map(|(k, v)| {
            (
                k.clone(),
                v.values(),
                format!("{} [corrections]", p.session.file.display()),
            )
        })
        .collect();
    for a in &args.correct {
        let (name, values) = parse_argument(a)?;
        list.retain(|(n, _, _)| *n != name);
        list.push((name, values, "--correct".to_string()));
    }
    let corrections = Corrections::resolve(&p.model, &list)?;
    let report = run_corrected(
        &p,
        &RunOptions {
            jobs: args.jobs.max(1),
            progress: !args.quiet && std::io::stderr().is_terminal(),
        },
        (!corrections.is_empty()).then_some(&corrections as &dyn TrialCorrection),
    )?;
    for t in &report.trials {
        match &t.result {
            Ok(unsolved) => {
                let s = &t.summary;
                println!(
                    "{}: {} frames, marker RMS {:.1} mm, residual peak {:.1} N / {:.1} N·m ({} / {}){}",
                    t.name,
                    s["frames"],
                    1e3 * s["fit"]["rms_error_m"]["mean"].as_f64().unwrap_or(f64::NAN),
                    s["residual"]["peak_force_n"].as_f64().unwrap_or(f64::NAN),
                    s["residual"]["peak_moment_nm"].as_f64().unwrap_or(f64::NAN),
                    s["residual"]["force_check"].as_str().unwrap_or("?"),
                    s["residual"]["moment_check"].as_str().unwrap_or("?"),
                    if unsolved.is_empty() {
                        String::new()
                    } else {
                        format!(
                            "; {} frames unsolved (NaN rows, listed in summary.json)",
                            unsolved.len()
                        )
                    }
                );
                for n in &t.notes {
                    println!("  note: {n}");
                }
            }
            Err(e) => eprintln!("error: trial {}: {e}", t.name),
        }
    }
    let failed = report.failed();
    println!(
        "{} of {} trials processed in {:.2} s → {}",
        report.trials.len() - failed,
        report.trials.len(),
        report.seconds,
        report.out_dir.display()
    );
    Ok(if failed > 0 {
        eprintln!("{failed} trial(s) failed (see above and provenance.json)");
        ExitCode::from(2)
    } else {
        ExitCode::SUCCESS
    })
}

pub fn plan_cmd(args: &PlanArgs) -> Result<()> {
    let p = plan(&args.session, args.out.as_deref())?;
    println!("{}", serde_json::to_string_pretty(&p.to_json())?);
    Ok(())
}
