//! `biodyn synth sts`: write a synthetic sit-to-stand session folder (C3D trials, the
//! truth as tidy CSV tables, `session.toml`, `README.md`).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};

use super::model::{SexArg, SubjectArgs};
use crate::model::{JointKind, Model, quat_from_slice};
use crate::pipeline::ik::dof_names;
use crate::spatial::so3;
use crate::synth::SynthTrial;
use crate::synth::c3d::Storage;
use crate::synth::session::{self, PlannedTrial, STATIC_DURATION_S};
use crate::table::{Column, Table, TableError, atomic_write};

/// Synthetic recordings made from biodyn's own models.
#[derive(Debug, Args)]
pub struct SynthArgs {
    #[command(subcommand)]
    pub command: SynthCommand,
}

#[derive(Debug, Subcommand)]
pub enum SynthCommand {
    /// A dynamically consistent sit-to-stand session of sts13: static.c3d, slow_1/2,
    /// fast_1/2 (28 markers at 100 Hz, 3 force plates at 1000 Hz, events), the
    /// generating kinematics and torques in truth/, session.toml and README.md.
    Sts(StsArgs),
}

#[derive(Debug, Args)]
pub struct StsArgs {
    /// Output folder (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub subject: SubjectArgs,
    /// Session seed: per-trial variation, rise durations and noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Marker noise, standard deviation per coordinate (mm).
    #[arg(long, default_value_t = 1.5)]
    pub noise_mm: f64,
    /// Store points and analog channels as 32-bit floats instead of 16-bit integers
    /// (0.1 mm, 0.1 N, 10 N·mm per bit: below the noise, half the file size).
    #[arg(long)]
    pub float: bool,
    /// Overwrite existing files.
    #[arg(long)]
    pub force: bool,
    /// Do not write truth/ (the shipped sample session: the truth is 5 MB of CSV and
    /// the same command without this flag regenerates it).
    #[arg(long)]
    pub no_truth: bool,
}

/// Subject identifier written to the tables and `session.toml`.
const SUBJECT_ID: &str = "synth01";

pub fn run(args: SynthArgs) -> Result<()> {
    match args.command {
        SynthCommand::Sts(a) => run_sts(&a),
    }
}

fn run_sts(a: &StsArgs) -> Result<()> {
    if !(a.noise_mm >= 0.0 && a.noise_mm <= 20.0) {
        bail!("--noise-mm must be between 0 and 20 mm, got {}", a.noise_mm);
    }
    let subject = a.subject.subject();
    let mut plan = session::plan(subject, a.seed, a.noise_mm * 1e-3);
    for p in &mut plan {
        p.spec.storage = if a.float {
            Storage::Float
        } else {
            Storage::INTEGER
        };
    }
    let truth_dir = a.out.join("truth");
    let mut targets: Vec<PathBuf> = Vec::new();
    for p in &plan {
        targets.push(a.out.join(format!("{}.c3d", p.name)));
        if !a.no_truth {
            targets.push(truth_dir.join(format!("{}_truth.csv", p.name)));
        }
    }
    targets.push(a.out.join("session.toml"));
    targets.push(a.out.join("README.md"));
    let existing: Vec<String> = targets
        .iter()
        .filter(|p| p.exists())
        .map(|p| p.display().to_string())
        .collect();
    if !existing.is_empty() && !a.force {
        bail!(
            "{} output file(s) already exist ({}{}); pass --force to overwrite",
            existing.len(),
            existing[..existing.len().min(3)].join(", "),
            if existing.len() > 3 { ", …" } else { "" }
        );
    }
    eprintln!(
        "generating {} trials for a {} kg, {} m {} subject (seed {}) …",
        plan.len(),
        subject.mass,
        subject.height,
        sex_name(a.subject.sex),
        a.seed
    );
    let trials = session::generate_all(&plan).context("generating the synthetic session")?;
    let dir = if a.no_truth { &a.out } else { &truth_dir };
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    for (p, t) in plan.iter().zip(&trials) {
        let c3d = a.out.join(format!("{}.c3d", p.name));
        let bytes = t.c3d_bytes();
        write_bytes(&c3d, &bytes)?;
        let cond = p.condition.map(|c| c.name()).unwrap_or("static");
        if !a.no_truth {
            truth_table(t, &p.name, cond)
                .write_csv(&truth_dir.join(format!("{}_truth.csv", p.name)))
                .with_context(|| format!("writing the truth of {}", p.name))?;
        }
        eprintln!(
            "  {}: {} frames, {:.1} kB",
            c3d.display(),
            t.n_frames(),
            bytes.len() as f64 / 1e3
        );
    }
    write_bytes(
        &a.out.join("session.toml"),
        session_toml(a, &plan).as_bytes(),
    )?;
    write_bytes(
        &a.out.join("README.md"),
        readme(a, &plan, &trials).as_bytes(),
    )?;
    eprintln!("wrote {}", a.out.display());
    Ok(())
}

fn write_bytes(path: &Path, bytes: &[u8]) -> Result<()> {
    atomic_write(path, |f| {
        f.write_all(bytes).map_err(|source| TableError::Io {
            path: path.display().to_string(),
            source,
        })
    })
    .with_context(|| format!("writing {}", path.display()))
}

fn sex_name(s: SexArg) -> &'static str {
    match s {
        SexArg::Male => "male",
        SexArg::Female => "female",
    }
}

/// Tidy truth: one row per frame × joint × tangent DOF. `q` as in the `kinematics`
/// table (translation in m; rotations as the components of the rotation vector
/// `log R_J`, rad), `qd`/`qdd` the tangent velocity and acceleration, `tau` the
/// generating generalised force (N for translations, N·m for rotations). Values are
/// rounded to 9 significant digits and |values| below 1e-9 written as 0 (the root
/// residual is zero to that level), which keeps the CSV compact.
pub fn truth_table(t: &SynthTrial, trial: &str, condition: &str) -> Table {
    let m: &Model = &t.model;
    let n = t.n_frames() * m.nv();
    let mut cols = TruthCols::with_capacity(n);
    for k in 0..t.n_frames() {
        let q = t.q[k].as_slice();
        for b in m.bodies() {
            let j = &b.joint;
            let qj = &q[j.idx_q..j.idx_q + j.nq()];
            let coords: Vec<f64> = match j.kind {
                JointKind::Free => {
                    let r = so3::log3_quat(&quat_from_slice(&qj[3..7]));
                    vec![qj[0], qj[1], qj[2], r.x, r.y, r.z]
                }
                JointKind::Spherical => so3::log3_quat(&quat_from_slice(qj))
                    .iter()
                    .copied()
                    .collect(),
                _ => qj.to_vec(),
            };
            for (d, name) in dof_names(&j.kind).iter().enumerate() {
                let i = j.idx_v + d;
                cols.frame.push(k as i64);
                cols.time.push(t.time_s[k]);
                cols.joint.push(j.name.clone());
                cols.dof.push(name.to_string());
                cols.q.push(compact(coords[d]));
                cols.qd.push(compact(t.v[k][i]));
                cols.qdd.push(compact(t.a[k][i]));
                cols.tau.push(compact(t.tau[k][i]));
            }
        }
    }
    let rows = cols.frame.len();
    let mut tab = Table::new("truth");
    tab.push("subject", Column::Str(vec![SUBJECT_ID.to_string(); rows]))
        .push("trial", Column::Str(vec![trial.to_string(); rows]))
        .push("condition", Column::Str(vec![condition.to_string(); rows]))
        .push("frame", Column::I64(cols.frame))
        .push("time_s", Column::F64(cols.time))
        .push("joint", Column::Str(cols.joint))
        .push("dof", Column::Str(cols.dof))
        .push("q", Column::F64(cols.q))
        .push("qd", Column::F64(cols.qd))
        .push("qdd", Column::F64(cols.qdd))
        .push("tau", Column::F64(cols.tau));
    tab
}

/// `x` rounded to 9 significant digits, 0 below 1e-9 in magnitude.
fn compact(x: f64) -> f64 {
    if x.abs() < 1e-9 {
        0.0
    } else {
        format!("{x:.8e}").parse().unwrap_or(x)
    }
}

struct TruthCols {
    frame: Vec<i64>,
    time: Vec<f64>,
    joint: Vec<String>,
    dof: Vec<String>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    tau: Vec<f64>,
}

impl TruthCols {
    fn with_capacity(n: usize) -> Self {
        TruthCols {
            frame: Vec::with_capacity(n),
            time: Vec::with_capacity(n),
            joint: Vec::with_capacity(n),
            dof: Vec::with_capacity(n),
            q: Vec::with_capacity(n),
            qd: Vec::with_capacity(n),
            qdd: Vec::with_capacity(n),
            tau: Vec::with_capacity(n),
        }
    }
}

/// `session.toml` in the format the session pipeline reads.
fn session_toml(a: &StsArgs, plan: &[PlannedTrial]) -> String {
    let s = a.subject.subject();
    let mut out =
        String::from("# biodyn session — written by `biodyn synth sts` (see README.md)\n");
    out += "pipeline = \"sts\"\nstatic = \"static.c3d\"\n\n";
    out += &format!(
        "[subject]\nid = \"{SUBJECT_ID}\"\nmass_kg = {:?}\nheight_m = {:?}\nsex = \"{}\"\nage_years = 30\n\n",
        s.mass,
        s.height,
        sex_name(a.subject.sex)
    );
    out += "[lab]\nup_axis = \"+z\"\n\n[model]\nname = \"sts13\"\n";
    for p in plan.iter().filter(|p| p.condition.is_some()) {
        out += &format!(
            "\n[[trial]]\nfile = \"{}.c3d\"\ncondition = \"{}\"\n",
            p.name,
            p.condition.map(|c| c.name()).unwrap_or_default()
        );
    }
    for (n, body) in [(1, "foot_l"), (2, "foot_r"), (3, "pelvis")] {
        out += &format!("\n[[plate]]\nnumber = {n}\nbody = \"{body}\"\n");
    }
    out
}

/// A README describing exactly how the folder was made and what it holds.
fn readme(a: &StsArgs, plan: &[PlannedTrial], trials: &[SynthTrial]) -> String {
    let s = a.subject.subject();
    let mut cmd = format!(
        "biodyn synth sts --out {} --mass {} --height {} --sex {} --seed {} --noise-mm {}",
        a.out.display(),
        s.mass,
        s.height,
        sex_name(a.subject.sex),
        a.seed,
        a.noise_mm
    );
    if a.float {
        cmd += " --float";
    }
    let t0 = &trials[0];
    let mut r = String::new();
    r += "# Synthetic sit-to-stand session\n\n";
    r += &format!(
        "Written by biodyn {} with\n\n```bash\n{cmd}\n```\n\n",
        env!("CARGO_PKG_VERSION")
    );
    r += "Everything here is generated by biodyn's own `sts13` model (13 bodies, 42 DOF, de Leva \
          1996 parameters scaled to the subject); no recording of a person is involved. The \
          motion, the plate loads and the joint torques are exactly consistent: inverse dynamics \
          of the true motion with the true plate wrenches leaves no root residual. Method: \
          `docs/methods/synth.md`.\n\n";
    r += &format!(
        "Subject `{SUBJECT_ID}`: {} kg, {} m, {} (model mass {:.2} kg).\n\n",
        s.mass,
        s.height,
        sex_name(a.subject.sex),
        t0.model.total_mass()
    );
    r += "| file | trial | seed | rise (s) | movement start (s) | rise onset (s) | seat-off (s) | standing (s) | movement end (s) | frames | seat load seated (%BW) | variation used |\n";
    r += "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (p, t) in plan.iter().zip(trials) {
        let (rise, ev) = match t.events {
            Some(e) => (
                format!("{:.2}", p.spec.rise_duration_s),
                e.labelled().map(|(_, x)| format!("{x:.2}")),
            ),
            None => ("—".into(), std::array::from_fn(|_| "—".to_string())),
        };
        r += &format!(
            "| `{}.c3d` | {} | {} | {rise} | {} | {} | {} | {} | {} | {} | {:.1} | {} |\n",
            p.name,
            p.condition
                .map(|c| c.name())
                .unwrap_or("static (standing, calibration)"),
            p.spec.seed,
            ev[0],
            ev[1],
            ev[2],
            ev[3],
            ev[4],
            t.n_frames(),
            100.0 * t.seat_fraction,
            if p.condition.is_some() {
                format!("{}", t.variation_used)
            } else {
                "—".into()
            }
        );
    }
    let storage = if a.float {
        "32-bit floats"
    } else {
        "16-bit integers (POINT:SCALE 0.1 mm; ANALOG:SCALE 0.1 N and 10 N·mm), below the noise"
    };
    r += &format!(
        "\n## What the C3D files hold\n\n\
         - 28 markers (the model's own marker set: `biodyn model show sts13`) at 100 Hz in mm, \
           lab frame +x forward, +y left, +z up, with Gaussian noise of SD {} mm per coordinate.\n\
         - 3 type-2 force plates at 1000 Hz, channels `Fx Fy Fz Mx My Mz` (N, N·mm) at the \
           transducer origin, plate axes as on AMTI plates (x = lab x, z down), `ORIGIN = (0, 0, −40)` mm; \
           noise SD 0.5 N and 0.1 N·m per channel and sample. Plate 1: left foot, plate 2: right foot \
           (floor, 0.50 × 0.40 m), plate 3: seat (0.40 × 0.40 m, surface {:.3} m above the floor, \
           under the pelvis and thighs). Analog samples are centred on the frame times and their \
           mean over a frame is exactly that frame's wrench.\n\
         - Events, context `General`: `Movement start` (trunk flexion starts), `Rise onset` (the \
           whole-body COM speed first reaches {pct} % of its peak), `Seat-off` (seat force reaches \
           zero; a frame time), `Standing` (the COM speed falls below {pct} % of its peak and then stays \
           still, below that or {quiet} m/s, for {hold} s), `Movement end` (every segment at its standing posture). The movement starts and \
           ends with zero acceleration, so the COM moves less than 3 mm in its first and last 0.1 s \
           and about 2 mm between `Standing` and `Movement end`: the rise is therefore timed by the \
           COM-speed convention, on the noise-free COM (the rule `biodyn report sts` applies to the measured one, `[phases] \
           rise_com_speed_fraction`).\n\
         - Storage: {storage}.\n\n",
        a.noise_mm,
        t0.seat_height_m,
        pct = 100.0 * crate::synth::RISE_SPEED_FRACTION,
        quiet = crate::synth::QUIET_COM_SPEED_M_S,
        hold = crate::synth::RISE_QUIET_S
    );
    r += &format!(
        "The static trial is {STATIC_DURATION_S} s of quiet standing in the standing posture of the rises, \
         feet on plates 1 and 2, seat plate unloaded.\n\n"
    );
    r += "## Truth (`truth/<trial>_truth.csv`)\n\n";
    if a.no_truth {
        r += &format!(
            "Not written here (`--no-truth`; 5 MB of CSV): the same command without `--no-truth` \
             (`biodyn synth sts --out DIR --mass {} --height {} --sex {} --seed {} --noise-mm {}{}`) \
             regenerates this session exactly, with `truth/`.\n\n",
            a.subject.mass,
            a.subject.height,
            sex_name(a.subject.sex),
            a.seed,
            a.noise_mm,
            if a.float { " --float" } else { "" }
        );
    }
    r += "Tidy CSV, one row per frame × joint × tangent DOF: `subject, trial, condition, frame, time_s, \
          joint, dof, q, qd, qdd, tau`. `frame` counts from 0 at `time_s = 0` (the first C3D frame). \
          `q` is the joint coordinate as in biodyn's `kinematics` table (root translation `tx ty tz` in m; \
          rotations as the components `rx ry rz` of the rotation vector of the joint rotation, rad), \
          `qd`, `qdd` the tangent-space velocity and acceleration (child-frame angular velocity, rad/s, \
          rad/s²; root linear velocity in the pelvis frame, m/s, m/s²), `tau` the generating generalised \
          force: inverse dynamics with the three plate wrenches applied to `foot_l`, `foot_r` and `pelvis` \
          (N·m; the six root rows are the root residual, zero to 1e-9). Values are rounded to 9 \
          significant digits; magnitudes below 1e-9 are written as 0.\n\n\
          `session.toml` lists the trials, the subject and which body each plate loads, for `biodyn run`.\n";
    r
}
