//! `biodyn sim SCENARIO [--out DIR]`: run a scenario file forward and write the inverse
//! pipeline's tables for the simulated motion.
//!
//! Tables (CSV + Parquet, the same writers and columns as `biodyn run`): `kinematics`
//! (the `ik_status` column says `converged`: the motion is exact), `joint_loads`,
//! `com`, `cop` (one "plate" per contact point, `global` = all of them) — all from RNEA
//! of the simulated `q, q̇, q̈` with the contact forces and the apparent gravity
//! `g − a_base(t)`, so "lab" axes are the base (seat) frame — plus the simulator's own
//! `contacts` (force, normal force, penetration, point per contact and sample) and
//! `actuators` (per DOF: all joint generalised forces and the controller's share).
//! Virtual markers (the model's marker frames, base frame, mm) go to `markers.trc`, so
//! the simulated trial can be fed back through `biodyn run`. Everything is written
//! into `DIR.partial` and renamed to `DIR` at the end: a simulation that blows up
//! stops with the time and the body and writes nothing.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use nalgebra::Vector3;

use crate::kinematics::{forward_kinematics, frame_position_world};
use crate::model::{Data, FrameKind, Model};
use crate::pipeline::TrialId;
use crate::pipeline::contacts::{Assignment, PlateSeries};
use crate::pipeline::dynamics::{DynamicsOptions, TrialDynamics, inverse_dynamics};
use crate::pipeline::ik::{id_columns, kinematics_table};
use crate::pipeline::loads_tables::{com_table, cop_table, joint_loads_table};
use crate::pipeline::provenance::{git_commit, sha256_hex};
use crate::sim::scenario::{Built, Scenario, TransmissibilitySpec};
use crate::sim::vibration::{
    Chirp, TransPoint, TransSample, frequency_grid, linearised_transmissibility, resonance,
    swept_transmissibility,
};
use crate::sim::{BaseProfile, Trajectory, simulate};
use crate::table::{Column, Dict, Table};

/// Arguments of `biodyn sim`.
#[derive(Debug, clap::Args)]
pub struct SimArgs {
    /// Scenario file (`scenarios/*.toml`, format in docs/formats.md).
    pub scenario: PathBuf,
    /// Output folder (default: `biodyn-sim/<scenario name>` in the current folder).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Run `biodyn sim`.
pub fn run(args: &SimArgs) -> anyhow::Result<()> {
    let origin = args.scenario.display().to_string();
    let text = std::fs::read_to_string(&args.scenario)
        .with_context(|| format!("cannot read scenario {origin}"))?;
    let sc = Scenario::parse(&text, &origin)?;
    let dir = args
        .scenario
        .parent()
        .unwrap_or(Path::new("."))
        .to_path_buf();
    let built = sc.build_with(&origin, &mut |file: &str, column: &str| {
        read_csv_column(&dir.join(file), column)
    })?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("biodyn-sim").join(&sc.name));
    if out.is_dir() && !out.join("provenance.json").is_file() {
        bail!(
            "{}: exists and was not written by biodyn sim (no provenance.json); choose another --out",
            out.display()
        );
    }
    let started = Instant::now();
    // Samples at t = 0, 1/rate, …, t_end: one more than the intervals.
    let n_out = (built.options.t_end * built.options.output_rate + 1e-9).floor() as u64 + 1;
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::with_draw_target(Some(n_out), ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} samples ({elapsed})")
                .expect("template")
                .progress_chars("=> "),
        );
        b.set_message(format!("sim {}", sc.name));
        b
    };
    let mut sd = built.sim.new_data();
    let rate = built.options.output_rate;
    let tr = simulate(
        &built.sim,
        &mut sd,
        &built.q0,
        &built.v0,
        &built.options,
        &mut |t| bar.set_position((t * rate).round() as u64),
    );
    bar.finish_and_clear();
    let tr = tr.with_context(|| format!("simulation of {origin} failed; nothing was written"))?;
    let sim_seconds = started.elapsed().as_secs_f64();
    let id = TrialId {
        subject: sc.subject.clone(),
        trial: sc.name.clone(),
        condition: sc.condition.clone(),
    };
    let mut tables = sim_tables(&built, &id, &tr);
    let vib = match &sc.transmissibility {
        Some(spec) => {
            let v = transmissibility(&sc, spec, &built, &tr, &origin)?;
            tables.push(transmissibility_table(&id, &v));
            Some(v)
        }
        None => None,
    };
    let partial = out.with_extension("partial");
    if partial.exists() {
        std::fs::remove_dir_all(&partial)
            .with_context(|| format!("cannot clear {}", partial.display()))?;
    }
    std::fs::create_dir_all(&partial)
        .with_context(|| format!("cannot create {}", partial.display()))?;
    let written = write_all(
        &partial,
        &tables,
        &built,
        &tr,
        &sc,
        &text,
        &origin,
        sim_seconds,
        vib.as_ref(),
    );
    if let Err(e) = written {
        let _ = std::fs::remove_dir_all(&partial);
        return Err(e);
    }
    if let Some(v) = &vib {
        for r in &v.resonances {
            eprintln!(
                "{} {}: resonance {:.3} Hz, |T| = {:.3}",
                r.point, r.source, r.freq_hz, r.peak
            );
        }
    }
    if out.exists() {
        std::fs::remove_dir_all(&out)
            .with_context(|| format!("cannot replace {}", out.display()))?;
    }
    std::fs::rename(&partial, &out).with_context(|| format!("cannot create {}", out.display()))?;
    eprintln!(
        "{}: {} samples, {} steps ({} rejected), {} events, {:.2} s → {}",
        sc.name,
        tr.t.len(),
        tr.stats.steps,
        tr.stats.rejected,
        tr.events.len(),
        sim_seconds,
        out.display()
    );
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn write_all(
    dir: &Path,
    tables: &[Table],
    built: &Built,
    tr: &Trajectory,
    sc: &Scenario,
    text: &str,
    origin: &str,
    sim_seconds: f64,
    vib: Option<&Vibration>,
) -> anyhow::Result<()> {
    for t in tables {
        t.write_csv(&dir.join(format!("{}.csv", t.name)))?;
        t.write_parquet(&dir.join(format!("{}.parquet", t.name)))?;
    }
    let trc = markers_trc(built.sim.model(), tr);
    std::fs::write(dir.join("markers.trc"), trc).context("cannot write markers.trc")?;
    let model = built.sim.model();
    let prov = serde_json::json!({
        "schema": "biodyn.provenance/1",
        "biodyn_version": env!("CARGO_PKG_VERSION"),
        "output_format": crate::pipeline::OUTPUT_FORMAT,
        "git_commit": git_commit(),
        "command": std::env::args().collect::<Vec<_>>(),
        "finished_unix_s": std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0),
        "scenario": {"file": origin, "sha256": sha256_hex(text.as_bytes()), "name": sc.name, "description": sc.description, "version": sc.version},
        "model": {"builtin": sc.model.builtin, "name": model.name(), "mass_kg": model.total_mass(), "dof": model.nv()},
        "integrator": format!("{:?}", built.options.integrator),
        "t_end_s": built.options.t_end,
        "output_rate_hz": built.options.output_rate,
        "stats": {"steps": tr.stats.steps, "rejected": tr.stats.rejected, "evaluations": tr.stats.evaluations, "h_min_s": tr.stats.h_min, "h_max_s": tr.stats.h_max},
        "events": tr.events.iter().map(|e| serde_json::json!({"time_s": e.time, "kind": format!("{:?}", e.kind), "name": e.name})).collect::<Vec<_>>(),
        "wall_seconds": {"simulate": sim_seconds},
        "transmissibility": vib.map(|v| v.summary()),
        "outputs": tables.iter().map(|t| t.name.clone()).chain(["markers.trc".to_string()]).collect::<Vec<_>>(),
    });
    std::fs::write(
        dir.join("provenance.json"),
        serde_json::to_string_pretty(&prov).expect("json"),
    )
    .context("cannot write provenance.json")?;
    Ok(())
}

/// The tables of a simulated trajectory.
pub fn sim_tables(built: &Built, id: &TrialId, tr: &Trajectory) -> Vec<Table> {
    let model = built.sim.model();
    let n = tr.t.len();
    let traj = crate::kinematics::IkTrajectory {
        q: tr.q.clone(),
        reports: vec![
            crate::kinematics::IkReport {
                status: crate::kinematics::IkStatus::Converged,
                iterations: 0,
                markers_used: 0,
                rms_error: 0.0,
                max_error: 0.0,
            };
            n
        ],
        residuals: Vec::new(),
        measured: Vec::new(),
        n_markers: 0,
        joined_at: None,
    };
    let kin = kinematics_table(model, id, &traj, &tr.v, &tr.a, &tr.t);
    let d = dynamics(model, built, tr);
    let names: Vec<String> = built
        .sim
        .contacts()
        .iter()
        .map(|c| c.name.clone())
        .collect();
    let raw: Vec<Vec<f64>> = (0..names.len())
        .map(|c| tr.contact.iter().map(|f| f[c].force.z).collect())
        .collect();
    let mut out = vec![
        kin,
        joint_loads_table(model, id, &d, &tr.t),
        com_table(model, id, &d, &tr.t),
        cop_table(id, &names, &raw, &d, &tr.t),
        contacts_table(built, id, tr),
        actuators_table(model, id, tr),
    ];
    if !built.sim.bushings().is_empty() {
        out.push(bushing_table(built, id, tr));
    }
    if built.sim.contacts().len() >= 3 {
        out.push(support_table(built, id, tr));
    }
    out
}

/// `bushing`: per sample and bushing, the wrench the bushing applies on its body (N,
/// N·m about the frame, base frame) — for the hand on the rail, minus the hand force —
/// its magnitude `hand_force_n`, and the weld's position and rotation errors.
fn bushing_table(built: &Built, id: &TrialId, tr: &Trajectory) -> Table {
    let bs = built.sim.bushings();
    let rows = tr.t.len() * bs.len();
    let (mut frames, mut times) = (Vec::with_capacity(rows), Vec::with_capacity(rows));
    let mut names = Dict::with_capacity(rows);
    let mut c: [Vec<f64>; 9] = std::array::from_fn(|_| Vec::with_capacity(rows));
    for k in 0..tr.t.len() {
        for (i, b) in bs.iter().enumerate() {
            frames.push(k as i64);
            times.push(tr.t[k]);
            names.push(&b.name);
            let w = &tr.bushing[k][i];
            for (j, x) in [
                w.force.x,
                w.force.y,
                w.force.z,
                w.moment.x,
                w.moment.y,
                w.moment.z,
                w.force.norm(),
                w.position_error,
                w.rotation_error,
            ]
            .into_iter()
            .enumerate()
            {
                c[j].push(x);
            }
        }
    }
    let mut t = Table::new("bushing");
    id_columns(&mut t, id, &frames, &times);
    t.push("bushing", Column::Dict(names));
    for (name, col) in [
        "fx",
        "fy",
        "fz",
        "mx",
        "my",
        "mz",
        "hand_force_n",
        "position_error_m",
        "rotation_error_rad",
    ]
    .iter()
    .zip(c)
    {
        t.push(name, Column::F64(col));
    }
    t
}

/// `support`: per sample, the combined centre of pressure of the contact points (base
/// frame x, y; m), their total normal force (N), the signed distance of the CoP to the
/// edge of the base of support (convex hull of the contact points; m, > 0 inside) and
/// the largest friction use `max |F_t|/(μ N)` over the floor contacts.
fn support_table(built: &Built, id: &TrialId, tr: &Trajectory) -> Table {
    use crate::sim::ContactKind;
    use crate::sim::support::{center_of_pressure, convex_hull_into, signed_distance};
    let n = tr.t.len();
    let cs = built.sim.contacts();
    let (mut frames, mut times) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let mut c: [Vec<f64>; 5] = std::array::from_fn(|_| Vec::with_capacity(n));
    let (mut pts, mut scratch, mut hull) = (Vec::new(), Vec::new(), Vec::new());
    let mut normals = Vec::with_capacity(cs.len());
    for k in 0..n {
        frames.push(k as i64);
        times.push(tr.t[k]);
        pts.clear();
        normals.clear();
        let mut use_max: f64 = 0.0;
        for (i, ct) in cs.iter().enumerate() {
            let p = tr.contact_point[k][i];
            let f = &tr.contact[k][i];
            // The base of support is the hull of the points that touch the floor
            // (seed 003 §2.4): a lifted point does not widen it.
            if f.normal > 0.0 && matches!(ct.kind, ContactKind::Floor { .. }) {
                pts.push(nalgebra::Vector2::new(p.x, p.y));
            }
            normals.push(f.normal);
            if let ContactKind::Floor { friction, .. } = ct.kind {
                if f.normal > 0.0 {
                    let nrm = ct.normal.as_ref();
                    let ft = f.force - nrm * nrm.dot(&f.force);
                    use_max = use_max.max(ft.norm() / (friction * f.normal));
                }
            }
        }
        convex_hull_into(&pts, &mut scratch, &mut hull);
        let cop = center_of_pressure(&tr.contact_point[k], &normals);
        let (x, y, dist) = match cop {
            Some(p) => (p.x, p.y, signed_distance(&hull, &p)),
            None => (f64::NAN, f64::NAN, f64::NAN),
        };
        for (j, v) in [x, y, normals.iter().sum(), dist, use_max]
            .into_iter()
            .enumerate()
        {
            c[j].push(v);
        }
    }
    let mut t = Table::new("support");
    id_columns(&mut t, id, &frames, &times);
    for (name, col) in [
        "cop_x",
        "cop_y",
        "normal_total_n",
        "cop_bos_distance_m",
        "friction_use",
    ]
    .iter()
    .zip(c)
    {
        t.push(name, Column::F64(col));
    }
    t
}

/// RNEA of the simulated motion, frame by frame under that frame's apparent gravity
/// `g − a_base(t)` (exact in the translating base frame), with the contact forces as
/// plate wrenches on their bodies.
fn dynamics(model: &Model, built: &Built, tr: &Trajectory) -> TrialDynamics {
    let n = tr.t.len();
    let contacts = built.sim.contacts();
    let asg: Vec<Assignment> = contacts
        .iter()
        .enumerate()
        .map(|(p, c)| Assignment {
            plate: p,
            body: Some(model.frames()[c.frame].body),
            how: "given",
            evidence: Vec::new(),
        })
        .collect();
    let opts = DynamicsOptions {
        cop_threshold_n: 1e-9,
        height_m: built.height_m,
    };
    let nb = model.nbodies();
    let nan3 = Vector3::repeat(f64::NAN);
    let mut out = TrialDynamics {
        n_frames: n,
        tau: Vec::with_capacity(n),
        joint_lab: Vec::with_capacity(n * nb),
        joint_parent: Vec::with_capacity(n * nb),
        joint_child: Vec::with_capacity(n * nb),
        residual: Vec::with_capacity(n),
        com: Vec::with_capacity(n),
        body_com: Vec::with_capacity(n * nb),
        cop: vec![(nan3, f64::NAN, f64::NAN); contacts.len() * n],
        global_cop: Vec::with_capacity(n),
        feet_cop: Vec::with_capacity(n),
        body_weight_n: model.total_mass() * model.gravity().norm(),
        height_m: built.height_m,
    };
    let mut mk = model.clone();
    for k in 0..n {
        mk.gravity = model.gravity() - tr.base_accel[k];
        let plates: Vec<PlateSeries> = contacts
            .iter()
            .enumerate()
            .map(|(c, ct)| {
                let f = tr.contact[k][c].force;
                let p = tr.contact_point[k][c];
                PlateSeries {
                    name: ct.name.clone(),
                    force: vec![f],
                    moment_origin: vec![p.cross(&f)],
                    corners: None,
                    surface_z: ct.surface_point.z,
                }
            })
            .collect();
        let d = inverse_dynamics(
            &mk,
            std::slice::from_ref(&tr.q[k]),
            std::slice::from_ref(&tr.v[k]),
            std::slice::from_ref(&tr.a[k]),
            &plates,
            &asg,
            &opts,
        );
        out.tau.extend(d.tau);
        out.joint_lab.extend(d.joint_lab);
        out.joint_parent.extend(d.joint_parent);
        out.joint_child.extend(d.joint_child);
        out.residual.extend(d.residual);
        out.com.extend(d.com);
        out.body_com.extend(d.body_com);
        out.global_cop.extend(d.global_cop);
        out.feet_cop.extend(d.feet_cop);
        for c in 0..contacts.len() {
            out.cop[c * n + k] = d.cop[c];
        }
    }
    out
}

/// `contacts`: per sample and contact, the force on the body (N, base frame), its
/// normal part (N), the penetration (m) and the contact point (m).
fn contacts_table(built: &Built, id: &TrialId, tr: &Trajectory) -> Table {
    let model = built.sim.model();
    let cs = built.sim.contacts();
    let rows = tr.t.len() * cs.len();
    let (mut frames, mut times) = (Vec::with_capacity(rows), Vec::with_capacity(rows));
    let (mut names, mut bodies) = (Dict::with_capacity(rows), Dict::with_capacity(rows));
    let mut c: [Vec<f64>; 8] = std::array::from_fn(|_| Vec::with_capacity(rows));
    for k in 0..tr.t.len() {
        for (i, ct) in cs.iter().enumerate() {
            frames.push(k as i64);
            times.push(tr.t[k]);
            names.push(&ct.name);
            bodies.push(&model.bodies()[model.frames()[ct.frame].body].name);
            let f = &tr.contact[k][i];
            let p = tr.contact_point[k][i];
            for (j, x) in [
                f.force.x,
                f.force.y,
                f.force.z,
                f.normal,
                f.penetration,
                p.x,
                p.y,
                p.z,
            ]
            .into_iter()
            .enumerate()
            {
                c[j].push(x);
            }
        }
    }
    let mut t = Table::new("contacts");
    id_columns(&mut t, id, &frames, &times);
    t.push("contact", Column::Dict(names))
        .push("body", Column::Dict(bodies));
    for (name, col) in [
        "fx",
        "fy",
        "fz",
        "normal_n",
        "penetration_m",
        "px",
        "py",
        "pz",
    ]
    .iter()
    .zip(c)
    {
        t.push(name, Column::F64(col));
    }
    t
}

/// `actuators`: per sample and DOF, the generalised force of all joint elements and
/// actuators (`tau_joint`) and the controller's share (`tau_actuator`), N or N·m.
fn actuators_table(model: &Model, id: &TrialId, tr: &Trajectory) -> Table {
    let nv = model.nv();
    let rows = tr.t.len() * nv;
    let (mut frames, mut times) = (Vec::with_capacity(rows), Vec::with_capacity(rows));
    let (mut joints, mut dofs) = (Dict::with_capacity(rows), Dict::with_capacity(rows));
    let (mut tj, mut ta) = (Vec::with_capacity(rows), Vec::with_capacity(rows));
    for k in 0..tr.t.len() {
        for b in model.bodies() {
            let j = &b.joint;
            for (d, name) in crate::pipeline::ik::dof_names(&j.kind).iter().enumerate() {
                frames.push(k as i64);
                times.push(tr.t[k]);
                joints.push(&j.name);
                dofs.push(name);
                tj.push(tr.tau_joint[k][j.idx_v + d]);
                ta.push(tr.tau_act[k][j.idx_v + d]);
            }
        }
    }
    let mut t = Table::new("actuators");
    id_columns(&mut t, id, &frames, &times);
    t.push("joint", Column::Dict(joints))
        .push("dof", Column::Dict(dofs))
        .push("tau_joint", Column::F64(tj))
        .push("tau_actuator", Column::F64(ta));
    t
}

/// The model's marker frames over the trajectory as an OpenSim TRC (mm, base frame).
fn markers_trc(model: &Model, tr: &Trajectory) -> String {
    use std::fmt::Write;
    let markers = model.frames_of_kind(FrameKind::Marker);
    let n = tr.t.len();
    let rate = if n > 1 {
        1.0 / (tr.t[1] - tr.t[0])
    } else {
        1.0
    };
    let mut s = String::new();
    let _ = writeln!(s, "PathFileType\t4\t(X/Y/Z)\tmarkers.trc");
    let _ = writeln!(
        s,
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames"
    );
    let _ = writeln!(
        s,
        "{rate}\t{rate}\t{n}\t{}\tmm\t{rate}\t1\t{n}",
        markers.len()
    );
    s.push_str("Frame#\tTime");
    for &m in &markers {
        let _ = write!(s, "\t{}\t\t", model.frames()[m].name);
    }
    s.push_str("\n\t");
    for i in 1..=markers.len() {
        let _ = write!(s, "\tX{i}\tY{i}\tZ{i}");
    }
    s.push_str("\n\n");
    let mut data = Data::new(model);
    for k in 0..n {
        forward_kinematics(model, &mut data, &tr.q[k]);
        let _ = write!(s, "{}\t{:.6}", k + 1, tr.t[k]);
        for &m in &markers {
            let p = frame_position_world(model, &data, m) * 1000.0;
            let _ = write!(s, "\t{:.6}\t{:.6}\t{:.6}", p.x, p.y, p.z);
        }
        s.push('\n');
    }
    s
}

/// A column of a CSV file with a header line (comma-separated numbers below it): the
/// values of `column`; errors name the file, the column and the line.
fn read_csv_column(path: &Path, column: &str) -> Result<Vec<f64>, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines
        .next()
        .ok_or_else(|| format!("{}: empty file", path.display()))?;
    let col = header
        .split(',')
        .position(|h| h.trim() == column)
        .ok_or_else(|| {
            format!(
                "{}: no column '{column}' (header: {header})",
                path.display()
            )
        })?;
    lines
        .map(|(i, l)| {
            let field = l.split(',').nth(col).map(str::trim).unwrap_or("");
            field.parse::<f64>().map_err(|_| {
                format!(
                    "{} line {}: column '{column}' value '{field}' is not a number",
                    path.display(),
                    i + 1
                )
            })
        })
        .collect()
}

/// Transmissibility of one point from one source.
pub struct Curve {
    pub point: String,
    pub frame: String,
    /// `"sweep"` or `"linearised"`.
    pub source: &'static str,
    pub samples: Vec<TransSample>,
}

/// A curve's resonance.
pub struct Resonance {
    pub point: String,
    pub source: &'static str,
    pub freq_hz: f64,
    pub peak: f64,
}

/// The transmissibility curves of a run and their resonances.
pub struct Vibration {
    pub curves: Vec<Curve>,
    pub resonances: Vec<Resonance>,
    /// The sweep read, if the base motion is one swept sine.
    pub chirp: Option<Chirp>,
}

impl Vibration {
    fn summary(&self) -> serde_json::Value {
        serde_json::json!({
            "chirp": self.chirp.map(|c| serde_json::json!({"t0_s": c.t0, "amplitude_m_s2": c.amplitude, "f0_hz": c.f0_hz, "f1_hz": c.f1_hz, "duration_s": c.duration})),
            "resonances": self.resonances.iter().map(|r| serde_json::json!({"point": r.point, "source": r.source, "resonance_hz": r.freq_hz, "peak": r.peak})).collect::<Vec<_>>(),
        })
    }
}

/// Seat-to-point transmissibility of a `[transmissibility]` scenario: linearised about
/// the starting equilibrium, and read from the sweep when the base is one swept sine.
fn transmissibility(
    sc: &Scenario,
    spec: &TransmissibilitySpec,
    built: &Built,
    tr: &Trajectory,
    origin: &str,
) -> anyhow::Result<Vibration> {
    if !sc.initial.equilibrium {
        bail!(
            "{origin}: `transmissibility` needs `initial.equilibrium = true` (the linearisation is about the starting equilibrium)"
        );
    }
    let model = built.sim.model();
    let mut points = Vec::with_capacity(spec.points.len());
    for (i, p) in spec.points.iter().enumerate() {
        let frame = model.frame_index(&p.frame).ok_or_else(|| {
            anyhow::anyhow!(
                "{origin}: `transmissibility.points[{i}].frame`: no frame '{}' in model '{}'",
                p.frame,
                model.name()
            )
        })?;
        let response = match p.response_direction {
            Some(r) => {
                let r = Vector3::from(r);
                if !(r.norm() > 0.0 && r.iter().all(|x| x.is_finite())) {
                    bail!(
                        "{origin}: `transmissibility.points[{i}].response_direction`: must be a finite, non-zero vector"
                    );
                }
                Some(r.normalize())
            }
            None => None,
        };
        points.push(TransPoint {
            name: p.name.clone(),
            frame,
            response,
        });
    }
    let grid_ok = spec.step_hz > 0.0 && spec.from_hz > 0.0 && spec.to_hz >= spec.from_hz;
    if !(grid_ok && spec.to_hz.is_finite() && spec.sweep_cycles > 0.0) {
        bail!(
            "{origin}: `transmissibility`: needs 0 < from_hz ≤ to_hz, step_hz > 0 and sweep_cycles > 0"
        );
    }
    let dir = Vector3::from(spec.direction);
    if !(dir.norm() > 0.0 && dir.iter().all(|x| x.is_finite())) {
        bail!("{origin}: `transmissibility.direction`: must be a finite, non-zero vector");
    }
    let dir = dir.normalize();
    let freqs = frequency_grid(spec.from_hz, spec.to_hz, spec.step_hz);
    let mut sd = built.sim.new_data();
    let (_, lin) =
        linearised_transmissibility(&built.sim, &mut sd, &built.q0, &dir, &points, &freqs)
            .with_context(|| format!("{origin}: linearised transmissibility"))?;
    // The sweep: a single swept-sine component along the response direction, no jolts.
    let base = built.sim.base();
    let chirp = match (base.components.as_slice(), base.jolts.is_empty()) {
        (
            [
                (
                    d,
                    BaseProfile::SweptSine {
                        t0,
                        amplitude,
                        f0_hz,
                        f1_hz,
                        duration,
                    },
                ),
            ],
            true,
        ) if (d.as_ref() - dir).norm() < 1e-12 => Some(Chirp {
            t0: *t0,
            amplitude: *amplitude,
            f0_hz: *f0_hz,
            f1_hz: *f1_hz,
            duration: *duration,
        }),
        _ => None,
    };
    let swept = chirp.map(|c| {
        swept_transmissibility(
            &built.sim,
            &mut sd,
            tr,
            &c,
            &dir,
            &points,
            &freqs,
            spec.sweep_cycles,
        )
    });
    let mut curves = Vec::new();
    for (k, p) in spec.points.iter().enumerate() {
        if let Some(sw) = &swept {
            curves.push(Curve {
                point: p.name.clone(),
                frame: p.frame.clone(),
                source: "sweep",
                samples: sw[k].clone(),
            });
        }
        curves.push(Curve {
            point: p.name.clone(),
            frame: p.frame.clone(),
            source: "linearised",
            samples: lin[k].clone(),
        });
    }
    let resonances = curves
        .iter()
        .filter_map(|c| {
            resonance(&c.samples).map(|(f, peak)| Resonance {
                point: c.point.clone(),
                source: c.source,
                freq_hz: f,
                peak,
            })
        })
        .collect();
    Ok(Vibration {
        curves,
        resonances,
        chirp,
    })
}

/// `transmissibility`: per source (`sweep`, `linearised`), point and frequency, the
/// magnitude (acceleration ratio) and phase (rad) of the point's absolute acceleration
/// along the input direction over the seat's.
fn transmissibility_table(id: &TrialId, v: &Vibration) -> Table {
    let rows: usize = v.curves.iter().map(|c| c.samples.len()).sum();
    let (mut src, mut pt, mut fr) = (
        Dict::with_capacity(rows),
        Dict::with_capacity(rows),
        Dict::with_capacity(rows),
    );
    let (mut f, mut m, mut ph) = (
        Vec::with_capacity(rows),
        Vec::with_capacity(rows),
        Vec::with_capacity(rows),
    );
    for c in &v.curves {
        for s in &c.samples {
            src.push(c.source);
            pt.push(&c.point);
            fr.push(&c.frame);
            f.push(s.freq_hz);
            m.push(s.magnitude);
            ph.push(s.phase_rad);
        }
    }
    let mut t = Table::new("transmissibility");
    t.push("subject", Column::Dict(Dict::repeat(&id.subject, rows)))
        .push("trial", Column::Dict(Dict::repeat(&id.trial, rows)))
        .push("condition", Column::Dict(Dict::repeat(&id.condition, rows)))
        .push("source", Column::Dict(src))
        .push("point", Column::Dict(pt))
        .push("frame_name", Column::Dict(fr))
        .push("freq_hz", Column::F64(f))
        .push("magnitude", Column::F64(m))
        .push("phase_rad", Column::F64(ph));
    t
}
