//! Inverse dynamics on real recordings against two independent implementations
//! (docs/validation.md, "Inverse dynamics on real recordings"):
//!
//! * vaila sit-to-stand (Vicon Nexus, child, both feet on plate 3): biodyn's left hip,
//!   knee and ankle sagittal moments against the Plug-in Gait moments stored in the C3D;
//! * OpenSim subject01 walking: biodyn's ankle, knee and hip flexion/extension moments
//!   (both sides) against OpenSim's ID tool result (`inverse_dynamics.sto`).
//!
//! Each test builds a session folder in a temporary directory (absolute paths into
//! `../shared`), runs the session pipeline through the library (`plan` + `run`), reads
//! the written `joint_loads.parquet` back and prints correlation, RMS difference and
//! peaks. The thresholds are the measured values with a margin, so a change in any
//! stage (markers, calibration, IK, derivatives, contacts, RNEA, tables) that moves the
//! moments is caught. For subject01 it also prints diagnostics (biodyn's moment on
//! OpenSim's own joint axes, segment inclinations against OpenSim's IK, residual forces)
//! and unchecked sensitivity runs (other marker calibrations, unit weights).
//!
//! Conventions established here (see the docs for the evidence):
//! * biodyn's segment axes are x forward, y left, z up in the reference pose; `my` in
//!   `child` axes is the sagittal moment the parent exerts on the child about the
//!   child's medio-lateral axis. +my flexes the hip backwards (extensor), flexes the knee
//!   (flexor) and lowers the toes (plantarflexor).
//! * Plug-in Gait `L*Moment` X is the sagittal moment in the distal segment's axes,
//!   extensor (hip, knee) and plantarflexor (ankle) positive, in N·mm per kg of body
//!   mass although `POINT:MOMENT_UNITS` says `Nmm`: PiG hip X = +my, knee X = −my,
//!   ankle X = +my (child axes) / mass / 1000.
//! * OpenSim's generalised forces act about the coordinate axes, which point to the
//!   subject's right (−y in biodyn): hip flexion, knee extension and ankle dorsiflexion
//!   positive = −my (child axes) for every joint and both sides.

use std::path::{Path, PathBuf};
use std::time::Instant;

use biodyn::forceplate::PlateOptions;
use biodyn::io::mot::{MotTable, read_mot};
use biodyn::io::read_trial;
use biodyn::pipeline::markers::up_axis_rotation;
use biodyn::pipeline::runner::{RunOptions, plan, run};
use biodyn::table::{Column, Table};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("biodyn-valid-id-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn col<'t>(t: &'t Table, name: &str) -> &'t Column {
    let i = t.names.iter().position(|n| n == name);
    &t.columns[i.unwrap_or_else(|| panic!("table {} has no column {name}", t.name))]
}

fn f64s<'t>(t: &'t Table, name: &str) -> &'t [f64] {
    match col(t, name) {
        Column::F64(v) => v,
        _ => panic!("{name} is not a float column"),
    }
}

fn strs<'t>(t: &'t Table, name: &str) -> Vec<&'t str> {
    col(t, name)
        .texts()
        .unwrap_or_else(|| panic!("{name} is not a text column"))
}

fn i64s<'t>(t: &'t Table, name: &str) -> &'t [i64] {
    match col(t, name) {
        Column::I64(v) => v,
        _ => panic!("{name} is not an integer column"),
    }
}

/// Value column `comp` of `joint_loads` for one joint and axes, indexed by frame
/// (NaN for frames without a row).
fn load_component(t: &Table, joint: &str, axes: &str, comp: &str) -> Vec<f64> {
    let frame = i64s(t, "frame");
    let (j, e, v) = (strs(t, "joint"), strs(t, "expressed_in"), f64s(t, comp));
    let n = frame.iter().copied().max().map_or(0, |m| m as usize + 1);
    let mut out = vec![f64::NAN; n];
    for i in 0..frame.len() {
        if j[i] == joint && e[i] == axes {
            out[frame[i] as usize] = v[i];
        }
    }
    assert!(
        out.iter().any(|x| x.is_finite()),
        "no {joint}/{axes}/{comp} values"
    );
    out
}

fn load_vec(t: &Table, joint: &str, axes: &str, what: &str) -> Vec<Vector3<f64>> {
    let c = |a: &str| load_component(t, joint, axes, &format!("{what}{a}"));
    let (x, y, z) = (c("x"), c("y"), c("z"));
    (0..x.len())
        .map(|k| Vector3::new(x[k], y[k], z[k]))
        .collect()
}

fn scaled(v: &[f64], s: f64) -> Vec<f64> {
    v.iter().map(|x| s * x).collect()
}

/// Agreement of `a` (biodyn) with `b` (reference) over the samples where both are
/// finite: Pearson r, RMS difference, peaks, and the least-squares scale a ≈ s·b.
#[derive(Debug, Clone, Copy)]
struct Agreement {
    n: usize,
    r: f64,
    rms: f64,
    scale: f64,
    a_max: f64,
    a_min: f64,
    b_max: f64,
    b_min: f64,
}

fn agreement(a: &[f64], b: &[f64]) -> Agreement {
    assert_eq!(a.len(), b.len());
    let p: Vec<(f64, f64)> = a
        .iter()
        .zip(b)
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(x, y)| (*x, *y))
        .collect();
    let n = p.len();
    assert!(n >= 10, "only {n} comparable samples");
    let nf = n as f64;
    let ma = p.iter().map(|q| q.0).sum::<f64>() / nf;
    let mb = p.iter().map(|q| q.1).sum::<f64>() / nf;
    let (mut sab, mut saa, mut sbb, mut sd, mut sxy, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for (x, y) in &p {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
        sd += (x - y) * (x - y);
        sxy += x * y;
        syy += y * y;
    }
    let max = |it: &mut dyn Iterator<Item = f64>| it.fold(f64::NEG_INFINITY, f64::max);
    let min = |it: &mut dyn Iterator<Item = f64>| it.fold(f64::INFINITY, f64::min);
    Agreement {
        n,
        r: sab / (saa * sbb).sqrt(),
        rms: (sd / nf).sqrt(),
        scale: sxy / syy,
        a_max: max(&mut p.iter().map(|q| q.0)),
        a_min: min(&mut p.iter().map(|q| q.0)),
        b_max: max(&mut p.iter().map(|q| q.1)),
        b_min: min(&mut p.iter().map(|q| q.1)),
    }
}

fn run_session(dir: &Path, out: &Path) -> f64 {
    let t0 = Instant::now();
    let p = plan(dir, Some(out)).unwrap_or_else(|e| panic!("plan {}: {e}", dir.display()));
    let rep = run(
        &p,
        &RunOptions {
            jobs: 2,
            progress: false,
        },
    )
    .unwrap_or_else(|e| panic!("run {}: {e}", dir.display()));
    for t in &rep.trials {
        match &t.result {
            Ok(failed) => assert!(
                failed.is_empty(),
                "{}: IK failed on frames {failed:?}",
                t.name
            ),
            Err(e) => panic!("{}: {e}", t.name),
        }
    }
    t0.elapsed().as_secs_f64()
}

fn trial_loads(out: &Path, trial: &str) -> Table {
    Table::read_parquet(&out.join(trial).join("joint_loads.parquet")).unwrap()
}

// ---------------------------------------------------------------------------------
// vaila sit-to-stand vs Plug-in Gait
// ---------------------------------------------------------------------------------

const VAILA_MASS_KG: f64 = 14.5;

/// `biodyn run` session for both vaila trials: sts13pig with Nexus's joint centres,
/// markers and segment lengths calibrated on each motion, the `sts` filters (GCV
/// markers, 20 Hz plates),
/// plate 3 (both feet) on the left foot as Nexus assigned it.
fn vaila_session(shared: &Path) -> PathBuf {
    let dir = tmpdir("vaila");
    let data = shared.join("data/real/vaila-sit-to-stand");
    let mut s = format!(
        "pipeline = \"sts_vaila.toml\"\n[subject]\nid = \"LC05\"\nmass_kg = {VAILA_MASS_KG}\nheight_m = 1.03\nsex = \"female\"\n[model]\nname = \"sts13pig\"\n"
    );
    for t in ["sts_trial4_LC05.c3d", "sts_trial5_LC05.c3d"] {
        s += &format!(
            "[[trial]]\nfile = \"{}\"\ncondition = \"sts\"\n",
            data.join(t).display()
        );
    }
    s += "[[plate]]\nnumber = 3\nbody = \"foot_l\"\n";
    std::fs::write(dir.join("session.toml"), s).unwrap();
    let sts = std::fs::read_to_string(repo().join("pipelines/sts.toml")).unwrap();
    let pipe = sts
        .replace("name = \"sts\"", "name = \"sts-vaila\"")
        .replace("markers = \"static\"", "markers = \"motion\"")
        .replace("segment_lengths = false", "segment_lengths = true");
    assert!(
        pipe.contains("markers = \"motion\"")
            && pipe.contains("segment_lengths = true")
            && pipe.contains("cutoff_hz = \"gcv\"")
            && pipe.contains("cutoff_hz = 20.0"),
        "pipelines/sts.toml changed: update this test's edits"
    );
    std::fs::write(dir.join("sts_vaila.toml"), pipe).unwrap();
    dir
}

/// Per trial and joint: minimum r and maximum RMS difference (N·m) accepted, from the
/// measured values (docs/validation.md) with a margin.
const VAILA_LIMITS: [(&str, &str, f64, f64); 6] = [
    ("sts_trial4_LC05", "hip_l", 0.98, 3.8),
    ("sts_trial4_LC05", "knee_l", 0.98, 1.5),
    ("sts_trial4_LC05", "ankle_l", 0.98, 0.7),
    ("sts_trial5_LC05", "hip_l", 0.98, 1.6),
    ("sts_trial5_LC05", "knee_l", 0.97, 1.2),
    ("sts_trial5_LC05", "ankle_l", 0.97, 1.0),
];

#[test]
fn vaila_sit_to_stand_sagittal_moments_match_plug_in_gait() {
    let Some(shared) = crate::util::shared_dir() else {
        return;
    };
    let t0 = Instant::now();
    let mut failures = Vec::new();
    let dir = vaila_session(&shared);
    let out = dir.join("out");
    let run_s = run_session(&dir, &out);
    println!(
        "vaila sit-to-stand vs Plug-in Gait (left side, sagittal, N·m; PiG N·mm/kg × 14.5 / 1000)"
    );
    println!(
        "{:16} {:8} {:>4} {:>6} {:>7} {:>9} {:>6} {:>16} {:>16} {:>8}",
        "trial",
        "joint",
        "n",
        "r",
        "RMS",
        "RMS/kg",
        "scale",
        "biodyn min/max",
        "PiG min/max",
        "r prox.",
    );
    for trial in ["sts_trial4_LC05", "sts_trial5_LC05"] {
        let loads = trial_loads(&out, trial);
        let rec = read_trial(
            shared
                .join("data/real/vaila-sit-to-stand")
                .join(format!("{trial}.c3d")),
        )
        .unwrap();
        let mo = &rec.model_outputs;
        let n = rec.markers.n_frames;
        let pig = |label: &str| -> Vec<Vector3<f64>> {
            let i = mo
                .index(label)
                .unwrap_or_else(|| panic!("{trial}: no {label}"));
            assert_eq!(mo.units[i], "Nmm", "{label}: POINT:MOMENT_UNITS");
            (0..n)
                .map(|k| mo.get(k, i).unwrap_or(Vector3::repeat(f64::NAN)))
                .collect()
        };
        // Units: the quasi-static ankle moment straight from plate 3 and Nexus's own
        // ankle centre (foot weight and inertia, < 0.1 N·m here, neglected) — no biodyn
        // model involved. Its magnitude, axis-free, over |PiG| / 1000.
        let w = rec
            .plate_wrenches_at_frames(2, &PlateOptions::default())
            .unwrap();
        let ajc = rec.markers.index("LAJC").expect("LAJC in the file");
        let pig_ankle = pig("LAnkleMoment");
        let mut ratios: Vec<f64> = (0..n.min(w.len()))
            .filter(|&k| w.force[k].z > 50.0)
            .filter_map(|k| {
                let a = rec.markers.get(k, ajc)?;
                let m = w.moment[k] + (w.centre - a).cross(&w.force[k]);
                let p = pig_ankle[k].norm() / 1000.0;
                (p.is_finite() && p > 0.05).then(|| m.norm() / p)
            })
            .collect();
        ratios.sort_by(f64::total_cmp);
        assert!(ratios.len() > 40, "{trial}: {} loaded frames", ratios.len());
        let median = ratios[ratios.len() / 2];
        println!(
            "{trial}: |M_ankle| from plate 3 and LAJC / (|LAnkleMoment| / 1000) = {median:.2} (median over {} frames; body mass {VAILA_MASS_KG} kg)",
            ratios.len()
        );
        assert!(
            (median / VAILA_MASS_KG - 1.0).abs() < 0.1,
            "PiG moments are not N·mm/kg: ratio {median:.2}"
        );
        for (label, joint, sign) in [
            ("LHipMoment", "hip_l", 1.0),
            ("LKneeMoment", "knee_l", -1.0),
            ("LAnkleMoment", "ankle_l", 1.0),
        ] {
            // PiG X (sagittal) in N·m: N·mm/kg → N·m/kg → N·m.
            let reference: Vec<f64> = pig(label)
                .iter()
                .map(|v| v.x / 1000.0 * VAILA_MASS_KG)
                .collect();
            let child = scaled(&load_component(&loads, joint, "child", "my"), sign);
            let parent = scaled(&load_component(&loads, joint, "parent", "my"), sign);
            let g = agreement(&child, &reference);
            let gp = agreement(&parent, &reference);
            println!(
                "{trial:16} {joint:8} {:4} {:6.3} {:7.2} {:9.3} {:6.2} {:7.2}/{:7.2}  {:7.2}/{:7.2} {:8.3}",
                g.n,
                g.r,
                g.rms,
                g.rms / VAILA_MASS_KG,
                g.scale,
                g.a_min,
                g.a_max,
                g.b_min,
                g.b_max,
                gp.r,
            );
            let (_, _, r_min, rms_max) = VAILA_LIMITS
                .iter()
                .find(|l| l.0 == trial && l.1 == joint)
                .copied()
                .unwrap();
            if g.r < r_min {
                failures.push(format!("{trial} {joint}: r {:.3} < {r_min}", g.r));
            }
            if g.rms > rms_max {
                failures.push(format!("{trial} {joint}: RMS {:.2} N·m > {rms_max}", g.rms));
            }
            // Same units and magnitude: biodyn ≈ PiG × 14.5 / 1000 within 20 %.
            if (g.scale - 1.0).abs() > 0.2 {
                failures.push(format!("{trial} {joint}: scale {:.2}", g.scale));
            }
            // PiG uses the distal segment's axes: at the ankle (large frontal moment,
            // the combined COP lies medial of the left foot) the shank's axes do not fit.
            if joint == "ankle_l" && g.r < gp.r + 0.2 {
                failures.push(format!(
                    "{trial} ankle: distal r {:.3}, proximal r {:.3}",
                    g.r, gp.r
                ));
            }
        }
    }
    println!(
        "vaila: pipeline {run_s:.2} s, whole test {:.2} s",
        t0.elapsed().as_secs_f64()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------
// OpenSim subject01 walking vs OpenSim ID
// ---------------------------------------------------------------------------------

/// OpenSim's IK marker weights (`subject01_Setup_IK.xml`); the 10 TRC markers OpenSim
/// does not use (not in Gait2354) get weight 0.
const OPENSIM_WEIGHTS: &[(&str, f64)] = &[
    ("Sternum", 1.0),
    ("R.Acromium", 0.5),
    ("L.Acromium", 0.5),
    ("Top.Head", 0.1),
    ("R.ASIS", 10.0),
    ("L.ASIS", 10.0),
    ("V.Sacral", 10.0),
    ("R.Heel", 10.0),
    ("L.Heel", 10.0),
    ("R.Toe.Tip", 10.0),
    ("L.Toe.Tip", 10.0),
    ("R.Bicep", 0.0),
    ("L.Bicep", 0.0),
    ("R.Elbow", 0.0),
    ("L.Elbow", 0.0),
    ("R.Wrist.Med", 0.0),
    ("L.Wrist.Med", 0.0),
    ("R.Wrist.Lat", 0.0),
    ("L.Wrist.Lat", 0.0),
    ("R.Temple", 0.0),
    ("L.Temple", 0.0),
];

#[derive(Debug, Clone, Copy, PartialEq)]
enum Filtering {
    /// The built-in `gait` pipeline: markers and GRF low-passed at 6 Hz.
    Gait,
    /// OpenSim's ID setup: coordinates low-passed at 6 Hz, GRF unfiltered.
    OpenSim,
}

/// One subject01 run: the marker calibration source (`static`, `none`, `motion`),
/// OpenSim's marker weights or none, and the filtering.
#[derive(Debug, Clone, Copy, PartialEq)]
struct OpenSimRun {
    calibration: &'static str,
    opensim_weights: bool,
    filtering: Filtering,
}

impl OpenSimRun {
    fn label(&self) -> String {
        format!(
            "calibration {}, {} weights, {:?} filtering",
            self.calibration,
            if self.opensim_weights {
                "OpenSim's"
            } else {
                "unit"
            },
            self.filtering
        )
    }
}

/// Session for subject01: `models/sts13_subject01.toml` (TRC marker names, so no
/// renames), y-up lab, GRF `.mot` sets 1 → foot_r, 2 → foot_l. The built-in `gait`
/// pipeline (static calibration, 6 Hz markers and GRF) unless `run` asks otherwise.
fn opensim_session(shared: &Path, run: &OpenSimRun) -> PathBuf {
    let dir = tmpdir(&format!(
        "subject01-{}-{}-{:?}",
        run.calibration, run.opensim_weights, run.filtering
    ));
    let e = shared.join("data/real/opensim-models/ExperimentalData");
    let builtin = run.calibration == "static" && run.filtering == Filtering::Gait;
    let mut s = format!(
        "pipeline = \"{}\"\n",
        if builtin { "gait" } else { "pipe.toml" }
    );
    if run.calibration == "static" {
        s += &format!(
            "static = \"{}\"\n",
            e.join("subject01_static.trc").display()
        );
    }
    s += &format!(
        "[subject]\nid = \"subject01\"\nmass_kg = 72.6\nheight_m = 1.8034\nsex = \"male\"\n[lab]\nup_axis = \"+y\"\n[model]\nname = \"{}\"\n",
        repo().join("models/sts13_subject01.toml").display()
    );
    if run.opensim_weights {
        let weights: Vec<String> = OPENSIM_WEIGHTS
            .iter()
            .map(|(m, w)| format!("\"{m}\" = {w:.1}"))
            .collect();
        s += &format!("[markers]\nweights = {{ {} }}\n", weights.join(", "));
    }
    s += &format!(
        "[[trial]]\nfile = \"{}\"\ncondition = \"walk\"\nforces = \"{}\"\n[[plate]]\nnumber = 1\nbody = \"foot_r\"\n[[plate]]\nnumber = 2\nbody = \"foot_l\"\n",
        e.join("subject01_walk1.trc").display(),
        e.join("subject01_walk1_grf.mot").display(),
    );
    std::fs::write(dir.join("session.toml"), s).unwrap();
    if !builtin {
        let gait = std::fs::read_to_string(repo().join("pipelines/gait.toml")).unwrap();
        let mut pipe = gait
            .replace("name = \"gait\"", "name = \"gait-variant\"")
            .replace(
                "markers = \"static\"",
                &format!("markers = \"{}\"", run.calibration),
            );
        if run.filtering == Filtering::OpenSim {
            pipe = pipe.replace("filter = \"markers\"", "filter = \"coordinates\"");
            // The GRF unfiltered: the cut-off of the [forces] section.
            if let Some(f) = pipe.find("[forces]") {
                let tail = pipe[f..].replacen("cutoff_hz = 6.0", "cutoff_hz = 0.0", 1);
                pipe = format!("{}{tail}", &pipe[..f]);
            }
            assert!(
                pipe.contains("filter = \"coordinates\"") && pipe.contains("cutoff_hz = 0.0"),
                "pipelines/gait.toml changed: update this test's edits"
            );
        }
        assert!(pipe.contains(&format!("markers = \"{}\"", run.calibration)));
        std::fs::write(dir.join("pipe.toml"), pipe).unwrap();
    }
    dir
}

fn rot(axis: Vector3<f64>, deg: f64) -> Matrix3<f64> {
    *Rotation3::from_axis_angle(&Unit::new_normalize(axis), deg.to_radians()).matrix()
}

/// Gait2354 segment orientations (OpenSim lab) from OpenSim's IK coordinates at row
/// `k`: `[femur, tibia]` of `side` and the pelvis. CustomJoint rotations are body-fixed
/// in the order listed in `subject01_simbody.osim`: pelvis tilt (z), list (x), rotation
/// (y); hip flexion (z), adduction (±x), rotation (±y), minus signs on the left; knee
/// about the femur's z. Joint frame orientations are all zero in that model.
struct Gait2354Pose {
    pelvis: Matrix3<f64>,
    femur: Matrix3<f64>,
    tibia: Matrix3<f64>,
}

fn gait2354_pose(ik: &MotTable, k: usize, side: &str) -> Gait2354Pose {
    let c = |n: &str| ik.column(n).unwrap_or_else(|| panic!("IK has no {n}"))[k];
    let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
    let sg = if side == "r" { 1.0 } else { -1.0 };
    let pelvis = rot(z, c("pelvis_tilt")) * rot(x, c("pelvis_list")) * rot(y, c("pelvis_rotation"));
    let femur = pelvis
        * rot(z, c(&format!("hip_flexion_{side}")))
        * rot(sg * x, c(&format!("hip_adduction_{side}")))
        * rot(sg * y, c(&format!("hip_rotation_{side}")));
    let tibia = femur * rot(z, c(&format!("knee_angle_{side}")));
    Gait2354Pose {
        pelvis,
        femur,
        tibia,
    }
}

/// Child-segment orientation in the lab, recovered from the joint wrench given both in
/// lab and in child axes (`lab = R · child` for force and moment alike).
fn child_rotation(
    f_lab: Vector3<f64>,
    n_lab: Vector3<f64>,
    f_child: Vector3<f64>,
    n_child: Vector3<f64>,
) -> Option<Matrix3<f64>> {
    let triad = |a: Vector3<f64>, b: Vector3<f64>| {
        let e1 = a.try_normalize(1e-9)?;
        let e2 = a.cross(&b).try_normalize(1e-9)?;
        Some(Matrix3::from_columns(&[e1, e2, e1.cross(&e2)]))
    };
    Some(triad(f_lab, n_lab)? * triad(f_child, n_child)?.transpose())
}

/// Sagittal inclination of a segment's long axis (deg, + = top forward of bottom).
fn inclination(axis: Vector3<f64>) -> f64 {
    axis.x.atan2(axis.z).to_degrees()
}

/// Per joint: minimum r and maximum RMS difference (N·m) accepted, for the `gait`
/// pipeline and for OpenSim's filtering.
const OPENSIM_LIMITS: [(&str, [(f64, f64); 2]); 6] = [
    ("hip_r", [(0.93, 9.5), (0.955, 7.5)]),
    ("knee_r", [(0.98, 8.5), (0.98, 8.5)]),
    ("ankle_r", [(0.998, 3.2), (0.998, 3.0)]),
    ("hip_l", [(0.91, 10.5), (0.94, 9.0)]),
    ("knee_l", [(0.84, 20.0), (0.84, 20.0)]),
    ("ankle_l", [(0.998, 2.2), (0.998, 2.0)]),
];

#[test]
fn opensim_walking_sagittal_moments_match_opensim_inverse_dynamics() {
    let Some(shared) = crate::util::shared_dir() else {
        return;
    };
    let t0 = Instant::now();
    let (mut failures, mut dirs) = (Vec::new(), Vec::new());
    let refdir = shared.join("data/real/opensim-models/Gait2354_Simbody/OutputReference");
    let id = read_mot(refdir.join("inverse_dynamics.sto")).unwrap();
    let ik = read_mot(refdir.join("subject01_walk1_ik.mot")).unwrap();
    assert_eq!(id.in_degrees, Some(false));
    assert_eq!((id.time.len(), ik.time.len()), (73, 73));
    let osim_to_lab = up_axis_rotation("+y").unwrap();
    // Marker frames of OpenSim's rows: the TRC is 60 Hz from t = 0.
    let frames: Vec<usize> = id
        .time
        .iter()
        .map(|t| (t * 60.0).round() as usize)
        .collect();
    for (k, t) in id.time.iter().enumerate() {
        assert!((ik.time[k] - t).abs() < 1e-3 && (frames[k] as f64 / 60.0 - t).abs() < 1e-3);
    }
    let joints = [
        ("hip_r", "hip_flexion_r_moment"),
        ("knee_r", "knee_angle_r_moment"),
        ("ankle_r", "ankle_angle_r_moment"),
        ("hip_l", "hip_flexion_l_moment"),
        ("knee_l", "knee_angle_l_moment"),
        ("ankle_l", "ankle_angle_l_moment"),
    ];
    let checked = [Filtering::Gait, Filtering::OpenSim].map(|filtering| OpenSimRun {
        calibration: "static",
        opensim_weights: true,
        filtering,
    });
    // Sensitivity runs (printed, not checked): other calibrations, unit weights.
    let mut runs = checked.to_vec();
    for (calibration, opensim_weights) in [
        ("none", true),
        ("motion", true),
        ("static", false),
        ("none", false),
        ("motion", false),
    ] {
        runs.push(OpenSimRun {
            calibration,
            opensim_weights,
            filtering: Filtering::Gait,
        });
    }
    for (v, run) in runs.iter().enumerate() {
        let filtering = run.filtering;
        let dir = opensim_session(&shared, run);
        dirs.push(dir.clone());
        let out = dir.join("out");
        let run_s = run_session(&dir, &out);
        let loads = trial_loads(&out, "subject01_walk1");
        let at = |s: &[f64]| -> Vec<f64> { frames.iter().map(|&f| s[f]).collect() };
        println!(
            "subject01 walking vs OpenSim ID, {} (0.4–1.6 s, {} rows; pipeline {run_s:.2} s)",
            run.label(),
            id.time.len()
        );
        println!(
            "{:8} {:>6} {:>6} {:>8} {:>15} {:>15} | on OpenSim's axis: {:>6} {:>6}",
            "joint", "r", "RMS", "RMS/kg", "biodyn min/max", "OpenSim min/max", "r", "RMS"
        );
        for (joint, os) in joints {
            let reference = id.column(os).unwrap();
            let own = at(&scaled(&load_component(&loads, joint, "child", "my"), -1.0));
            let g = agreement(&own, reference);
            // Diagnostic: biodyn's moment vector on OpenSim's own coordinate axis
            // (hip: pelvis z; knee: femur z; ankle: Gait2354's oblique talocrural axis).
            let lab = load_vec(&loads, joint, "lab", "m");
            let side = &joint[joint.len() - 1..];
            let on_axis: Vec<f64> = (0..frames.len())
                .map(|k| {
                    let p = gait2354_pose(&ik, k, side);
                    let sg = if side == "r" { 1.0 } else { -1.0 };
                    let axis = match &joint[..joint.len() - 2] {
                        "hip" => p.pelvis * Vector3::z(),
                        "knee" => p.femur * Vector3::z(),
                        _ => p.tibia * Vector3::new(-0.10501355 * sg, -0.17402245 * sg, 0.97912632),
                    };
                    lab[frames[k]].dot(&(osim_to_lab * axis.normalize()))
                })
                .collect();
            let ga = agreement(&on_axis, reference);
            println!(
                "{joint:8} {:6.4} {:6.1} {:8.3} {:7.1}/{:7.1} {:7.1}/{:7.1} | {:>25.4} {:6.1}",
                g.r,
                g.rms,
                g.rms / 72.6,
                g.a_min,
                g.a_max,
                g.b_min,
                g.b_max,
                ga.r,
                ga.rms
            );
            if v >= checked.len() {
                continue;
            }
            let (r_min, rms_max) = OPENSIM_LIMITS.iter().find(|l| l.0 == joint).unwrap().1[v];
            if g.r < r_min {
                failures.push(format!("{filtering:?} {joint}: r {:.3} < {r_min}", g.r));
            }
            if g.rms > rms_max {
                failures.push(format!(
                    "{filtering:?} {joint}: RMS {:.1} N·m > {rms_max}",
                    g.rms
                ));
            }
        }
        if v != 0 {
            continue;
        }
        // Where the left knee and hip differ: the segments' sagittal inclination in
        // biodyn's IK against OpenSim's IK (long axes: biodyn z, Gait2354 y) while that
        // foot is on the ground (GRF set F_z > 50 N in the `cop` table).
        let cop = Table::read_parquet(&out.join("subject01_walk1/cop.parquet")).unwrap();
        let (cf, cp, cz) = (i64s(&cop, "frame"), strs(&cop, "plate"), f64s(&cop, "fz"));
        let mut worst = 0.0_f64;
        for (side, plate) in [("r", "ground"), ("l", "1_ground")] {
            let stance = |f: usize| {
                (0..cf.len()).any(|i| cf[i] as usize == f && cp[i] == plate && cz[i] > 50.0)
            };
            let (mut d_thigh, mut d_shank) = (Vec::new(), Vec::new());
            for (joint, seg, d) in [
                ("hip", "thigh", &mut d_thigh),
                ("knee", "shank", &mut d_shank),
            ] {
                let j = format!("{joint}_{side}");
                let (fl, nl) = (
                    load_vec(&loads, &j, "lab", "f"),
                    load_vec(&loads, &j, "lab", "m"),
                );
                let (fc, nc) = (
                    load_vec(&loads, &j, "child", "f"),
                    load_vec(&loads, &j, "child", "m"),
                );
                for (k, &f) in frames.iter().enumerate() {
                    if !stance(f) {
                        continue;
                    }
                    let r = child_rotation(fl[f], nl[f], fc[f], nc[f]).expect("finite loads");
                    let p = gait2354_pose(&ik, k, side);
                    let os_axis =
                        osim_to_lab * if seg == "thigh" { p.femur } else { p.tibia } * Vector3::y();
                    d.push(inclination(r * Vector3::z()) - inclination(os_axis));
                }
            }
            let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
            let maxabs = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            println!(
                "side {side}, {} stance rows: sagittal inclination biodyn − OpenSim IK: thigh mean {:+.1}° (max |·| {:.1}°), shank mean {:+.1}° (max |·| {:.1}°)",
                d_thigh.len(),
                mean(&d_thigh),
                maxabs(&d_thigh),
                mean(&d_shank),
                maxabs(&d_shank)
            );
            if side == "r" {
                worst = worst.max(mean(&d_thigh).abs()).max(mean(&d_shank).abs());
            }
        }
        if worst > 1.5 {
            failures.push(format!(
                "right thigh/shank inclination in stance differs from OpenSim's IK by {worst:.1}° on average"
            ));
        }
        // Root residual force against OpenSim's pelvis residual forces (ground axes).
        let res = Table::read_parquet(&out.join("subject01_walk1/residuals.parquet")).unwrap();
        let lab_of = |c: &str| -> Vec<f64> {
            let v = f64s(&res, c);
            frames.iter().map(|&f| v[f]).collect()
        };
        for (os, c, s) in [
            ("pelvis_tx_force", "fx", 1.0),
            ("pelvis_ty_force", "fz", 1.0),
            ("pelvis_tz_force", "fy", -1.0),
        ] {
            let g = agreement(&scaled(&lab_of(c), s), id.column(os).unwrap());
            println!(
                "residual {os} vs biodyn {}{c}: r {:.2}, RMS {:.1} N, biodyn {:.0}/{:.0} N, OpenSim {:.0}/{:.0} N",
                if s < 0.0 { "−" } else { "" },
                g.r,
                g.rms,
                g.a_min,
                g.a_max,
                g.b_min,
                g.b_max
            );
        }
    }
    println!("subject01: whole test {:.2} s", t0.elapsed().as_secs_f64());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    for d in dirs {
        let _ = std::fs::remove_dir_all(d);
    }
}
