//! `biodyn identify SCENARIO --trial MARKERS.trc [--trial …] [--out DIR]`: fit seed 000's
//! intention gains `k₁, c₁, k₂, c₂, τ` to the measured trials of one condition (the
//! scenario's base motion, bounds from its `[identify]`), and write the table in the
//! structure of seed 000 Tables 3–4 (`identify.csv`, `identify.parquet`: one row per
//! parameter with the value, its 95 % profile-likelihood and Wald intervals and whether
//! it is poorly determined).
//! Trials are TRC files with the model's marker names in the base (seat) frame, sampled
//! at the scenario's output rate from t = 0 (as `biodyn sim` writes them).

use std::path::PathBuf;

use anyhow::{Context, bail};
use nalgebra::Vector3;

use crate::model::FrameKind;
use crate::sim::identify::{PARAMS, Trial, identify};
use crate::sim::scenario::Scenario;
use crate::table::{Column, Table};

/// Arguments of `biodyn identify`.
#[derive(Debug, clap::Args)]
pub struct IdentifyArgs {
    /// Scenario file with an `[identify]` section.
    pub scenario: PathBuf,
    /// A measured trial (TRC), repeatable.
    #[arg(long = "trial", required = true)]
    pub trials: Vec<PathBuf>,
    /// Output folder (default: the current folder).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Run `biodyn identify`.
pub fn run(args: &IdentifyArgs) -> anyhow::Result<()> {
    let origin = args.scenario.display().to_string();
    let text = std::fs::read_to_string(&args.scenario)
        .with_context(|| format!("cannot read scenario {origin}"))?;
    let sc = Scenario::parse(&text, &origin)?;
    let built = sc.build(&origin)?;
    let model = built.sim.model();
    let markers = model.frames_of_kind(FrameKind::Marker);
    let n_out = (built.options.t_end * built.options.output_rate + 1e-9).floor() as usize + 1;
    let mut trials = Vec::new();
    for path in &args.trials {
        let file = path.display().to_string();
        let trc =
            crate::io::trc::read_trc(path, None).with_context(|| format!("cannot read {file}"))?;
        let mut idx = Vec::new();
        for &m in &markers {
            let name = &model.frames()[m].name;
            idx.push(trc.markers.index(name).with_context(|| {
                format!("{file}: no marker '{name}' (the model's markers are needed)")
            })?);
        }
        if trc.markers.n_frames < n_out {
            bail!(
                "{file}: {} frames, the scenario simulates {n_out}",
                trc.markers.n_frames
            );
        }
        let mut pos = Vec::with_capacity(n_out * idx.len());
        for k in 0..n_out {
            for &i in &idx {
                pos.push(trc.markers.get(k, i).unwrap_or(Vector3::repeat(f64::NAN)));
            }
        }
        trials.push(Trial {
            name: file,
            built: built.clone(),
            markers: pos,
        });
    }
    let fit = identify(&sc, &trials)?;
    let mut t = Table::new("identify");
    let cond = vec![sc.condition.clone(); 5];
    t.push("condition", Column::Str(cond))
        .push(
            "parameter",
            Column::Str(PARAMS.iter().map(|s| s.to_string()).collect()),
        )
        .push("value", Column::F64(fit.params.to_vec()))
        .push(
            "ci95_low",
            Column::F64(fit.ci95.iter().map(|c| c[0]).collect()),
        )
        .push(
            "ci95_high",
            Column::F64(fit.ci95.iter().map(|c| c[1]).collect()),
        )
        .push(
            "wald95_low",
            Column::F64(fit.wald95.iter().map(|c| c[0]).collect()),
        )
        .push(
            "wald95_high",
            Column::F64(fit.wald95.iter().map(|c| c[1]).collect()),
        )
        .push(
            "poorly_determined",
            Column::Str(
                fit.poorly_determined
                    .iter()
                    .map(|b| b.to_string())
                    .collect(),
            ),
        );
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("."));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    t.write_csv(&out.join("identify.csv"))?;
    t.write_parquet(&out.join("identify.parquet"))?;
    println!("parameter        value   95 % profile likelihood   95 % Wald (linearised)");
    for i in 0..5 {
        println!(
            "{:>9} {:12.4}   [{:.4}, {:.4}]   [{:.4}, {:.4}]{}",
            PARAMS[i],
            fit.params[i],
            fit.ci95[i][0],
            fit.ci95[i][1],
            fit.wald95[i][0],
            fit.wald95[i][1],
            if fit.poorly_determined[i] {
                "  poorly determined"
            } else {
                ""
            }
        );
    }
    println!(
        "eq. 16 cost {:.4e} m² (Nelder–Mead {:.4e}, then {} Levenberg–Marquardt iterations), RMS {:.3} mm, {} evaluations over {} trial(s)",
        fit.cost,
        fit.nm_cost,
        fit.lm_iterations,
        fit.rms_m * 1e3,
        fit.evaluations,
        trials.len()
    );
    Ok(())
}
