//! `biodyn id`: inverse dynamics from a coordinates file and external loads.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;

use super::model::SubjectArgs;
use crate::io::mot::read_mot;
use crate::model::file::load_model;
use crate::pipeline::TrialId;
use crate::pipeline::contacts::{
    Assignment, filter_plates, plates_from_grf, plates_from_trial, zero_unloaded,
};
use crate::pipeline::dynamics::{DynamicsOptions, inverse_dynamics};
use crate::pipeline::id::coordinates_from_mot;
use crate::pipeline::kinematics::{derivatives, filter_coordinates};
use crate::pipeline::loads_tables::{
    com_table, cop_table, joint_loads_table, loads_sto_columns, residuals_table,
};
use crate::pipeline::markers::up_axis_rotation;

/// Inverse dynamics like OpenSim's ID tool: joint coordinates (a `.mot` as `biodyn ik`
/// writes it) and external loads (an OpenSim GRF `.mot`) → joint loads, root residual,
/// COM and COP tables and a `.sto` of the joint loads.
#[derive(Debug, Args)]
pub struct IdArgs {
    /// Built-in model name or TOML model file.
    #[arg(long)]
    pub model: String,
    /// Coordinates `.mot` (columns named as `biodyn ik` writes them).
    #[arg(long)]
    pub coordinates: PathBuf,
    /// External loads: an OpenSim GRF `.mot` (`<set>force_v*`, `<set>force_p*`,
    /// `<set>torque_*`) or a C3D with force plates (same frames as the coordinates).
    #[arg(long)]
    pub loads: Option<PathBuf>,
    /// Apply a load set to a body, `SET=BODY` (GRF prefix such as `ground=foot_r`,
    /// `1_ground=foot_l`, a C3D plate name or 1-based number such as `3=foot_l`);
    /// repeat per set. Sets not named are ignored (and listed).
    #[arg(long = "apply", value_name = "SET=BODY")]
    pub apply: Vec<String>,
    /// Vertical axis of the loads file (`+z`, `+y` for OpenSim files, …).
    #[arg(long, default_value = "+z")]
    pub loads_up_axis: String,
    /// Zero-phase low-pass of the coordinates and loads (Hz; 0 = off). OpenSim's ID
    /// tool uses 6 Hz on the coordinates.
    #[arg(long, default_value_t = 6.0)]
    pub cutoff: f64,
    /// End extension of the low-pass (`trend` or `odd`, as in `biodyn ik`).
    #[arg(long, value_enum, default_value = "trend")]
    pub end_padding: super::ik::PaddingArg,
    /// Vertical force below which a load set is ignored (N).
    #[arg(long, default_value_t = 20.0)]
    pub cop_threshold: f64,
    /// Output folder (default `<coordinates stem>-id` beside the file).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite existing outputs.
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub subject: SubjectArgs,
}

pub fn run(args: IdArgs) -> Result<()> {
    let subject = args.subject.subject();
    let model = load_model(&args.model, &subject)?;
    let file = args.coordinates.display().to_string();
    let mot = read_mot(&args.coordinates).with_context(|| format!("reading {file}"))?;
    let mut q = coordinates_from_mot(&model, &mot)?;
    let n = q.len();
    let fs = mot.rate_hz();
    if !(fs.is_finite() && fs > 0.0) || n < 3 {
        bail!("{file}: needs ≥ 3 rows with increasing time (rate {fs} Hz, {n} rows)");
    }
    let valid = vec![true; n];
    filter_coordinates(
        &model,
        &mut q,
        &valid,
        args.cutoff,
        fs,
        args.end_padding.into(),
        &file,
    )?;
    let (v, a) = derivatives(&model, &q, &valid, fs);
    let t0 = mot.time[0];
    let mut plates = Vec::new();
    let mut raw_fz: Vec<Vec<f64>> = Vec::new();
    let mut assignments = Vec::new();
    if let Some(lf) = &args.loads {
        let rot = up_axis_rotation(&args.loads_up_axis).with_context(|| {
            format!(
                "--loads-up-axis {}: use +x, -x, +y, -y, +z or -z",
                args.loads_up_axis
            )
        })?;
        let is_c3d = lf
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("c3d"));
        plates = if is_c3d {
            let trial = crate::io::read_trial(lf)
                .with_context(|| format!("reading loads {}", lf.display()))?;
            if trial.plates.is_empty() {
                bail!("{}: no force plates", lf.display());
            }
            if trial.markers.n_frames != n || (trial.point_rate_hz - fs).abs() > 1e-6 * fs {
                bail!(
                    "{}: {} frames at {} Hz, but the coordinates have {n} rows at {fs:.3} Hz; plates are averaged to the C3D frame rate, so both must match",
                    lf.display(),
                    trial.markers.n_frames,
                    trial.point_rate_hz
                );
            }
            plates_from_trial(&trial, &rot, &lf.display().to_string())?
        } else {
            let grf = read_mot(lf).with_context(|| format!("reading loads {}", lf.display()))?;
            let sets = grf.grf();
            if sets.is_empty() {
                bail!(
                    "{}: no force sets (<prefix>force_vx/vy/vz and force_px/py/pz columns)",
                    lf.display()
                );
            }
            plates_from_grf(&sets, &grf.time, n, t0, fs, &rot)
        };
        raw_fz = zero_unloaded(&mut plates, args.cop_threshold);
        filter_plates(
            &mut plates,
            args.cutoff,
            fs,
            args.end_padding.into(),
            &lf.display().to_string(),
        )?;
        for spec in &args.apply {
            let Some((set, body)) = spec.split_once('=') else {
                bail!("--apply {spec}: write SET=BODY");
            };
            // A set by name (`ground`, `FP3`) or by 1-based number.
            let by_number = set
                .parse::<usize>()
                .ok()
                .filter(|k| (1..=plates.len()).contains(k));
            let Some(p) = plates
                .iter()
                .position(|p| p.name == set)
                .or(by_number.map(|k| k - 1))
            else {
                bail!(
                    "--apply {spec}: no set '{set}' in {} (sets: {})",
                    lf.display(),
                    plates
                        .iter()
                        .map(|p| p.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            };
            let Some(b) = model.body_index(body) else {
                bail!(
                    "--apply {spec}: model '{}' has no body '{body}'",
                    model.name()
                );
            };
            assignments.push(Assignment {
                plate: p,
                body: Some(b),
                how: "given",
                evidence: vec![],
            });
        }
        let unused: Vec<&str> = plates
            .iter()
            .enumerate()
            .filter(|(i, _)| !assignments.iter().any(|a| a.plate == *i))
            .map(|(_, p)| p.name.as_str())
            .collect();
        if !unused.is_empty() {
            eprintln!(
                "note: load sets not applied (no --apply): {}",
                unused.join(", ")
            );
        }
    }
    let d = inverse_dynamics(
        &model,
        &q,
        &v,
        &a,
        &plates,
        &assignments,
        &DynamicsOptions {
            cop_threshold_n: args.cop_threshold,
            height_m: subject.height,
        },
    );
    let stem = args
        .coordinates
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "trial".into());
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.coordinates.with_file_name(format!("{stem}-id")));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let time: Vec<f64> = (0..n).map(|k| t0 + k as f64 / fs).collect();
    let id = TrialId {
        subject: String::new(),
        trial: stem.clone(),
        condition: String::new(),
    };
    let names: Vec<String> = plates.iter().map(|p| p.name.clone()).collect();
    let tables = [
        joint_loads_table(&model, &id, &d, &time),
        residuals_table(&id, &d, &time),
        com_table(&model, &id, &d, &time),
        cop_table(&id, &names, &raw_fz, &d, &time),
    ];
    let sto = out.join(format!("{stem}_loads.sto"));
    let mut paths = vec![sto.clone()];
    for t in &tables {
        paths.push(out.join(format!("{}.csv", t.name)));
        paths.push(out.join(format!("{}.parquet", t.name)));
    }
    for p in &paths {
        let inputs = [Some(&args.coordinates), args.loads.as_ref()];
        if inputs.iter().flatten().any(|i| same_file(p, i)) {
            bail!("refusing to write {} over an input", p.display());
        }
        if p.exists() && !args.force {
            bail!("{} exists; not overwriting it (use --force)", p.display());
        }
    }
    for t in &tables {
        t.write_csv(&out.join(format!("{}.csv", t.name)))?;
        t.write_parquet(&out.join(format!("{}.parquet", t.name)))?;
    }
    let (labels, rows) = loads_sto_columns(&model, &d);
    crate::table::MotFile {
        title: &format!(
            "{stem} joint loads, parent axes (biodyn id, model {})",
            model.name()
        ),
        time: &time,
        labels: &labels,
        rows: &rows,
        in_degrees: false,
    }
    .write(&sto)?;
    let peak_f = d
        .residual
        .iter()
        .map(|r| r.0.norm())
        .filter(|x| x.is_finite())
        .fold(f64::NAN, f64::max);
    let peak_m = d
        .residual
        .iter()
        .map(|r| r.1.norm())
        .filter(|x| x.is_finite())
        .fold(f64::NAN, f64::max);
    println!(
        "{file}: {n} frames at {fs:.1} Hz; root residual peak {peak_f:.1} N / {peak_m:.1} N·m; wrote {}",
        out.display()
    );
    Ok(())
}

fn same_file(a: &std::path::Path, b: &std::path::Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}
