//! The session pipeline: stage composition against exact dynamics, session and
//! pipeline file errors, and a corrupt trial inside a session.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use biodyn::dynamics::{ExternalWrench, rnea};
use biodyn::io::mot::GrfSet;
use biodyn::io::{PointSet, Trial};
use biodyn::kinematics::{forward_kinematics, frame_position_world};
use biodyn::model::builtin::{self, Subject};
use biodyn::model::{Data, FrameKind, Model};
use biodyn::pipeline::TrialId;
use biodyn::pipeline::config::{BUILTIN_PIPELINES, PipelineConfig};
use biodyn::pipeline::dynamics::signed_distance_to_hull;
use biodyn::pipeline::markers::up_axis_rotation;
use biodyn::pipeline::provenance::StageTimes;
use biodyn::pipeline::trial::{ExternalLoads, TrialInputs, process_trial};
use biodyn::spatial::Force;
use biodyn::table::{Column, Table};
use nalgebra::{DVector, Matrix3, Vector3};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_biodyn"))
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("biodyn-pipe-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn col<'t>(t: &'t Table, name: &str) -> &'t Column {
    &t.columns[t.names.iter().position(|n| n == name).unwrap()]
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

/// Smooth STS-like motion: configuration at time t (s) over a 2 s trial.
fn pose(model: &Model, t: f64) -> DVector<f64> {
    let u = (t / 2.0).clamp(0.0, 1.0);
    let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
    crate::ik::sts_pose(model, s)
}

/// Exact tangent velocity and acceleration of [`pose`] by fine central differences.
fn exact_va(model: &Model, t: f64) -> (DVector<f64>, DVector<f64>) {
    let h = 1e-4;
    let (qm, q0, qp) = (pose(model, t - h), pose(model, t), pose(model, t + h));
    let dp = model.difference(&q0, &qp);
    let dm = model.difference(&q0, &qm);
    ((&dp - &dm) / (2.0 * h), (&dp + &dm) / (h * h))
}

/// The world wrench (about the origin) that makes the root residual of `q, v, a`
/// vanish when applied to any body.
fn required_wrench(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: &DVector<f64>,
) -> Force {
    rnea(model, data, q, v, a, &[]);
    forward_kinematics(model, data, q);
    let x = data.world_m_body[0];
    let f = x.rot * Vector3::new(data.tau[0], data.tau[1], data.tau[2]);
    let n = x.rot * Vector3::new(data.tau[3], data.tau[4], data.tau[5]);
    Force::new(f, n + x.trans.cross(&f))
}

fn pipeline_without_calibration() -> PipelineConfig {
    let text = BUILTIN_PIPELINES
        .iter()
        .find(|(n, _)| *n == "sts")
        .unwrap()
        .1;
    assert!(
        text.contains("cutoff_hz = \"gcv\"") && text.contains("cutoff_hz = 20.0"),
        "pipelines/sts.toml changed: update this test's edits"
    );
    let text = text
        .replace("markers = \"static\"", "markers = \"none\"")
        .replace("cutoff_hz = \"gcv\"", "cutoff_hz = 0")
        .replace("cutoff_hz = 20.0", "cutoff_hz = 0");
    PipelineConfig::parse(&text, "test").unwrap()
}

/// Exact markers and an exactly consistent external wrench through every stage:
/// IK recovers q, the derivatives are second-order finite differences, so joint
/// loads match the exact inverse dynamics to the finite-difference error and the
/// root residual is at that floor.
#[test]
fn stages_reproduce_exact_inverse_dynamics() {
    let model = builtin::sts13(&Subject::default()).unwrap();
    let fs = 100.0;
    let n = 201;
    let markers = model.frames_of_kind(FrameKind::Marker);
    let mut data = Data::new(&model);
    let mut pts = PointSet {
        labels: markers
            .iter()
            .map(|&f| model.frames()[f].name.clone())
            .collect(),
        descriptions: vec![String::new(); markers.len()],
        units: vec!["m".into(); markers.len()],
        n_frames: n,
        data: Vec::with_capacity(n * markers.len() * 3),
    };
    let (mut force, mut point, mut torque) = (vec![], vec![], vec![]);
    let mut truth = Vec::new(); // (frame, knee_l moment parent axes, hip_l, ankle_l)
    let foot_l = model.body_index("foot_l").unwrap();
    for k in 0..n {
        let t = k as f64 / fs;
        let q = pose(&model, t);
        forward_kinematics(&model, &mut data, &q);
        for &f in &markers {
            pts.data
                .extend(frame_position_world(&model, &data, f).iter());
        }
        let (v, a) = exact_va(&model, t);
        let w = required_wrench(&model, &mut data, &q, &v, &a);
        force.push(w.f);
        point.push(Vector3::zeros());
        torque.push(w.n);
        rnea(
            &model,
            &mut data,
            &q,
            &v,
            &a,
            &[ExternalWrench {
                body: foot_l,
                wrench_world: w,
            }],
        );
        assert!(
            data.tau.rows(0, 6).norm() < 1e-8,
            "the wrench closes the root residual"
        );
        truth.push(["hip_l", "knee_l", "ankle_l", "sacrum"].map(|j| {
            biodyn::dynamics::joint_wrench_parent(&data, model.joint_index(j).unwrap()).1
        }));
    }
    let trial = Trial {
        source: "exact".into(),
        point_rate_hz: fs,
        first_frame: 1,
        markers: pts,
        ..Default::default()
    };
    let grf = [GrfSet {
        name: "ground".into(),
        force,
        point,
        torque,
    }];
    let time: Vec<f64> = (0..n).map(|k| k as f64 / fs).collect();
    let cfg = pipeline_without_calibration();
    let (rename, weights) = (BTreeMap::new(), BTreeMap::new());
    let mut plates = BTreeMap::new();
    plates.insert(0usize, "foot_l".to_string());
    let inputs = TrialInputs {
        id: TrialId {
            subject: "s".into(),
            trial: "exact".into(),
            condition: "c".into(),
        },
        file: "exact".into(),
        model: &model,
        static_targets: None,
        pipeline: &cfg,
        rename: &rename,
        weights: &weights,
        lab_to_zup: Matrix3::identity(),
        plate_bodies: &plates,
        height_m: 1.75,
    };
    let r = process_trial(
        &inputs,
        &trial,
        ExternalLoads::Grf(&grf, &time),
        StageTimes::default(),
    )
    .unwrap();
    assert!(r.failed_frames.is_empty());
    // The solved-with model (written as model.toml) rebuilds to the same frames.
    let text = biodyn::model::file::ModelFile::from_model(&r.model).to_toml();
    let rebuilt = biodyn::model::file::ModelFile::parse(&text, "model.toml")
        .unwrap()
        .build("model.toml")
        .unwrap();
    assert_eq!(rebuilt.nbodies(), r.model.nbodies());
    let q = pose(&r.model, 0.7);
    let (mut d1, mut d2) = (Data::new(&r.model), Data::new(&rebuilt));
    forward_kinematics(&r.model, &mut d1, &q);
    forward_kinematics(&rebuilt, &mut d2, &q);
    for f in 0..r.model.frames().len() {
        let e = (frame_position_world(&r.model, &d1, f) - frame_position_world(&rebuilt, &d2, f))
            .norm();
        assert!(e < 1e-9, "frame {}: {e:e} m", r.model.frames()[f].name);
    }
    let table = |name: &str| r.tables.iter().find(|t| t.name == name).unwrap();
    // Root residual at the finite-difference floor (ends excluded: one-sided stencils).
    let res = table("residuals");
    let fnorm = f64s(res, "f_norm");
    let bw = model.total_mass() * 9.81;
    let peak = fnorm[2..n - 2].iter().copied().fold(0.0, f64::max);
    eprintln!(
        "exact pipeline: peak residual force {peak:.3e} N ({:.2e} %BW)",
        100.0 * peak / bw
    );
    assert!(peak < 0.005 * bw, "residual {peak} N");
    // Joint moments (parent axes) vs the exact ones.
    let jl = table("joint_loads");
    let (joints, axes) = (strs(jl, "joint"), strs(jl, "expressed_in"));
    let (mx, my, mz) = (f64s(jl, "mx"), f64s(jl, "my"), f64s(jl, "mz"));
    let nb = model.nbodies();
    for (ji, name) in ["hip_l", "knee_l", "ankle_l", "sacrum"].iter().enumerate() {
        let (mut se, mut peak) = (0.0, 0.0f64);
        let mut count = 0;
        for k in 2..n - 2 {
            let row = (k * nb..(k + 1) * nb)
                .flat_map(|b| [3 * b, 3 * b + 1, 3 * b + 2])
                .find(|&r| joints[r] == *name && axes[r] == "parent")
                .unwrap();
            let got = Vector3::new(mx[row], my[row], mz[row]);
            let want = truth[k][ji];
            se += (got - want).norm_squared();
            peak = peak.max(want.norm());
            count += 1;
        }
        let rms = (se / count as f64).sqrt();
        eprintln!("exact pipeline: {name} moment RMS error {rms:.3e} N·m of peak {peak:.1} N·m");
        assert!(rms < 0.005 * peak, "{name}: RMS {rms} vs peak {peak}");
    }
    // marker_fit holds the measured positions the fit used (unfiltered here): exactly
    // the input markers, and model = measured + offset.
    let mf = table("marker_fit");
    let (mframe, mname) = (col(mf, "frame"), strs(mf, "marker"));
    let (px, py, pz) = (f64s(mf, "x"), f64s(mf, "y"), f64s(mf, "z"));
    let (dx, dy, dz) = (f64s(mf, "dx"), f64s(mf, "dy"), f64s(mf, "dz"));
    let Column::I64(mframe) = mframe else {
        panic!("frame column")
    };
    let mut worst: f64 = 0.0;
    for r in 0..mf.n_rows() {
        let k = mframe[r] as usize;
        let i = markers
            .iter()
            .position(|&f| model.frames()[f].name == mname[r])
            .unwrap();
        let input = &trial.markers.data[3 * (k * markers.len() + i)..][..3];
        assert_eq!(
            [px[r], py[r], pz[r]],
            [input[0], input[1], input[2]],
            "row {r}"
        );
        worst = worst.max(Vector3::new(dx[r], dy[r], dz[r]).norm());
    }
    assert!(worst < 1e-6, "exact markers fit to {worst:e} m");
    // Every segment's (and the whole body's) COM velocity and acceleration in the com
    // table are the time derivatives of its COM position there: central differences
    // of the positions agree to their O(dt²) error.
    let com = table("com");
    let (cframe, cbody) = (col(com, "frame"), strs(com, "body"));
    let Column::I64(cframe) = cframe else {
        panic!("frame column")
    };
    let pos = ["x", "y", "z"].map(|c| f64s(com, c));
    let vel = ["vx", "vy", "vz"].map(|c| f64s(com, c));
    let acc = ["ax", "ay", "az"].map(|c| f64s(com, c));
    let mut by_body: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for r in 0..com.n_rows() {
        let rows = by_body
            .entry(cbody[r])
            .or_insert_with(|| vec![usize::MAX; n]);
        rows[cframe[r] as usize] = r;
    }
    assert_eq!(by_body.len(), nb + 1, "whole + every body");
    let (mut worst_v, mut worst_a): (f64, f64) = (0.0, 0.0);
    for (body, rows) in &by_body {
        assert!(
            rows.iter().all(|&r| r != usize::MAX),
            "{body}: a frame is missing"
        );
        let (mut peak_v, mut peak_a, mut err_v, mut err_a) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for k in 3..n - 3 {
            for c in 0..3 {
                let p = |j: usize| pos[c][rows[j]];
                let fd_v = (p(k + 1) - p(k - 1)) * fs / 2.0;
                let fd_a = (p(k + 1) - 2.0 * p(k) + p(k - 1)) * fs * fs;
                err_v = err_v.max((vel[c][rows[k]] - fd_v).abs());
                err_a = err_a.max((acc[c][rows[k]] - fd_a).abs());
                peak_v = peak_v.max(vel[c][rows[k]].abs());
                peak_a = peak_a.max(acc[c][rows[k]].abs());
            }
        }
        worst_v = worst_v.max(err_v / peak_v.max(0.05));
        worst_a = worst_a.max(err_a / peak_a.max(0.5));
        assert!(
            err_v <= 0.01 * peak_v.max(0.05) && err_a <= 0.02 * peak_a.max(0.5),
            "{body}: COM velocity error {err_v:.2e} m/s (peak {peak_v:.3}), acceleration {err_a:.2e} m/s² (peak {peak_a:.3})"
        );
    }
    eprintln!(
        "exact pipeline: COM v, a vs central differences of the COM positions, worst {:.2e} / {:.2e} of peak",
        worst_v, worst_a
    );
    // Tables are tidy and complete: frame × body for com, plates + global + feet for cop.
    assert_eq!(table("com").n_rows(), n * (nb + 1));
    assert_eq!(table("cop").n_rows(), n * 3);
    for t in &r.tables {
        t.validate().unwrap();
        assert_eq!(
            &t.names[..5],
            ["subject", "trial", "condition", "frame", "time_s"]
        );
    }
}

#[test]
fn up_axis_rotations_are_proper_and_bring_up_to_z() {
    for (up, v) in [
        ("+z", Vector3::z()),
        ("-z", -Vector3::z()),
        ("+y", Vector3::y()),
        ("-y", -Vector3::y()),
        ("+x", Vector3::x()),
        ("-x", -Vector3::x()),
    ] {
        let r = up_axis_rotation(up).unwrap();
        assert!((r.determinant() - 1.0).abs() < 1e-12, "{up}");
        assert!((r * r.transpose() - Matrix3::identity()).norm() < 1e-12);
        assert!((r * v - Vector3::z()).norm() < 1e-12, "{up}");
    }
    // OpenSim: x forward stays forward.
    assert!((up_axis_rotation("+y").unwrap() * Vector3::x() - Vector3::x()).norm() < 1e-12);
    assert!(up_axis_rotation("up").is_none());
}

#[test]
fn base_of_support_distance_is_signed_and_exact_on_a_square() {
    let mut sq = vec![(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (0.5, 0.5)];
    assert!((signed_distance_to_hull(&mut sq, (0.5, 0.5)) - 0.5).abs() < 1e-12);
    assert!((signed_distance_to_hull(&mut sq, (0.9, 0.5)) - 0.1).abs() < 1e-12);
    assert!((signed_distance_to_hull(&mut sq, (1.3, 0.5)) + 0.3).abs() < 1e-12);
    assert!((signed_distance_to_hull(&mut sq, (2.0, 2.0)) + 2f64.sqrt()).abs() < 1e-12);
    let mut line = vec![(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)];
    assert!(signed_distance_to_hull(&mut line, (0.5, 0.0)).is_nan());
}

/// A session folder with `trials` (name → file bytes) using the shipped sample C3D.
fn session(tag: &str, extra: &str, trials: &[(&str, Vec<u8>)]) -> PathBuf {
    let dir = tmpdir(tag);
    let mut s = String::from(
        "pipeline = \"pipe.toml\"\n[subject]\nid = \"S1\"\nmass_kg = 70.0\nheight_m = 1.75\nsex = \"male\"\n[model]\nname = \"sts13\"\n",
    );
    for (name, bytes) in trials {
        std::fs::write(dir.join(name), bytes).unwrap();
        s += &format!("[[trial]]\nfile = \"{name}\"\ncondition = \"c\"\n");
    }
    s += extra;
    std::fs::write(dir.join("session.toml"), s).unwrap();
    let text = BUILTIN_PIPELINES
        .iter()
        .find(|(n, _)| *n == "sts")
        .unwrap()
        .1;
    std::fs::write(
        dir.join("pipe.toml"),
        text.replace("markers = \"static\"", "markers = \"none\""),
    )
    .unwrap();
    dir
}

fn sample_c3d() -> Vec<u8> {
    std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_data/sts_synthetic.c3d"))
        .unwrap()
}

#[test]
fn a_corrupt_trial_fails_alone_and_leaves_no_output_that_looks_complete() {
    let good = sample_c3d();
    let bad = good[..good.len() / 3].to_vec();
    // Plate 1 is the seat, plate 2 carries both feet (assigned to one, as Nexus does).
    let plates =
        "[[plate]]\nnumber = 1\nbody = \"pelvis\"\n[[plate]]\nnumber = 2\nbody = \"foot_l\"\n";
    let dir = session(
        "corrupt",
        plates,
        &[("good.c3d", good.clone()), ("bad.c3d", bad)],
    );
    let out = dir.join("out");
    let o = bin()
        .arg("run")
        .arg(&dir)
        .arg("--out")
        .arg(&out)
        .args(["--jobs", "2"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "stderr: {stderr}");
    assert!(
        stderr.contains("bad.c3d") && stderr.contains("ingest"),
        "{stderr}"
    );
    for f in [
        "kinematics.csv",
        "kinematics.parquet",
        "joint_loads.csv",
        "com.parquet",
        "cop.csv",
        "residuals.csv",
        "marker_fit.csv",
        "summary.json",
        "good_ik.mot",
        "good_loads.sto",
        "model.toml",
    ] {
        assert!(out.join("good").join(f).is_file(), "{f}");
    }
    assert!(!out.join("bad").exists() && !out.join("bad.partial").exists());
    let prov: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("provenance.json")).unwrap())
            .unwrap();
    let trials = prov["trials"].as_array().unwrap();
    // (The made-up sample markers do not fit sts13 everywhere: some frames are unsolved.)
    assert!(trials[0]["status"].as_str().unwrap().starts_with("ok"));
    assert_eq!(trials[1]["status"], "failed");
    assert_eq!(trials[1]["error"]["stage"], "ingest");
    assert_eq!(prov["inputs"].as_array().unwrap().len(), 3);
    assert!(prov["pipeline"]["sha256"].as_str().unwrap().len() == 64);
    // A model file is an input too: with `[model] name = "sts13.toml"` its SHA-256
    // is recorded with the recordings'.
    let toml_model = bin()
        .args(["model", "export", "sts13", "--format", "toml", "--out"])
        .arg(dir.join("sts13.toml"))
        .output()
        .unwrap();
    assert!(
        toml_model.status.success(),
        "{}",
        String::from_utf8_lossy(&toml_model.stderr)
    );
    let text = std::fs::read_to_string(dir.join("session.toml")).unwrap();
    std::fs::write(
        dir.join("session.toml"),
        text.replace("name = \"sts13\"", "name = \"sts13.toml\""),
    )
    .unwrap();
    let out_m = dir.join("out_model");
    let o3 = bin()
        .arg("run")
        .arg(&dir)
        .arg("--out")
        .arg(&out_m)
        .output()
        .unwrap();
    assert_eq!(o3.status.code(), Some(2));
    let prov: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_m.join("provenance.json")).unwrap())
            .unwrap();
    let inputs = prov["inputs"].as_array().unwrap();
    assert_eq!(inputs.len(), 4, "{inputs:?}");
    assert!(
        inputs
            .iter()
            .any(|i| i["file"].as_str().unwrap().ends_with("sts13.toml")
                && i["sha256"].as_str().unwrap().len() == 64),
        "{inputs:?}"
    );
    // Inputs untouched; a second run replaces the outputs.
    assert_eq!(std::fs::read(dir.join("good.c3d")).unwrap(), good);
    let o2 = bin()
        .arg("run")
        .arg(&dir)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o2.status.code(), Some(2));
    assert!(out.join("good/kinematics.csv").is_file() && !out.join("good.old").exists());
}

#[test]
fn session_and_pipeline_mistakes_are_named_before_anything_runs() {
    let good = sample_c3d();
    let cases: [(&str, &str, &str); 4] = [
        (
            "unknown-key",
            "[lab]\nup_axis = \"+z\"\ncolour = 1\n",
            "colour",
        ),
        (
            "bad-body",
            "[[plate]]\nnumber = 1\nbody = \"hoof\"\n",
            "hoof",
        ),
        ("bad-up", "[lab]\nup_axis = \"up\"\n", "up_axis"),
        (
            "twice",
            "[[plate]]\nnumber = 1\nbody = \"auto\"\n[[plate]]\nnumber = 1\nbody = \"none\"\n",
            "twice",
        ),
    ];
    for (tag, extra, needle) in cases {
        let dir = session(tag, extra, &[("good.c3d", good.clone())]);
        let o = bin().arg("plan").arg(&dir).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{tag}");
        assert!(
            stderr.contains(needle) && stderr.contains("session.toml"),
            "{tag}: {stderr}"
        );
        let o = bin().arg("run").arg(&dir).output().unwrap();
        assert!(
            !o.status.success() && !dir.join("biodyn-out").exists(),
            "{tag}: nothing computed"
        );
    }
    // A pipeline file with an unknown key, and a missing trial file.
    let dir = session("pipe-key", "", &[("good.c3d", good.clone())]);
    let p = std::fs::read_to_string(dir.join("pipe.toml")).unwrap();
    std::fs::write(
        dir.join("pipe.toml"),
        p.replace("[ik]\n", "[ik]\nmax_iter = 3\n"),
    )
    .unwrap();
    let o = bin().arg("plan").arg(&dir).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && stderr.contains("max_iter") && stderr.contains("pipe.toml"),
        "{stderr}"
    );
    // A rise fraction that is not a fraction.
    let dir = session("pipe-frac", "", &[("good.c3d", good.clone())]);
    let p = std::fs::read_to_string(dir.join("pipe.toml")).unwrap();
    std::fs::write(
        dir.join("pipe.toml"),
        p.replace(
            "rise_com_speed_fraction = 0.05",
            "rise_com_speed_fraction = 5.0",
        ),
    )
    .unwrap();
    let o = bin().arg("plan").arg(&dir).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success()
            && stderr.contains("rise_com_speed_fraction = 5")
            && stderr.contains("pipe.toml"),
        "{stderr}"
    );
    let dir = session("missing", "", &[("good.c3d", good)]);
    std::fs::remove_file(dir.join("good.c3d")).unwrap();
    let o = bin().arg("plan").arg(&dir).output().unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).contains("good.c3d"));
    // The plan of a good session names every resolved parameter.
    let dir = session(
        "plan",
        "[[plate]]\nnumber = 1\nbody = \"pelvis\"\n",
        &[("good.c3d", sample_c3d())],
    );
    let o = bin().arg("plan").arg(&dir).output().unwrap();
    assert!(o.status.success());
    let plan: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(plan["model"]["dof"], 42);
    assert_eq!(
        plan["pipeline"]["config"]["forces"]["cop_threshold_n"],
        20.0
    );
    assert_eq!(plan["plates"][0]["body"], "pelvis");
    assert!(!dir.join("biodyn-out").exists(), "plan computes nothing");
}

/// Filtering joint coordinates after IK: quaternion sign flips in the input do not
/// matter, a slow rotation passes unchanged and a 25 Hz wobble is removed.
#[test]
fn coordinate_filter_is_sign_safe_and_low_pass() {
    use biodyn::pipeline::kinematics::filter_coordinates;
    use nalgebra::UnitQuaternion;
    let model = builtin::sts13(&Subject::default()).unwrap();
    let j = model.bodies()[model.joint_index("knee_l").unwrap()]
        .joint
        .clone();
    let fs = 100.0;
    let n = 300;
    let slow = |t: f64| 0.8 * (2.0 * std::f64::consts::PI * 0.5 * t).sin();
    let mut q: Vec<DVector<f64>> = (0..n)
        .map(|k| {
            let t = k as f64 / fs;
            let wobble = 0.05 * (2.0 * std::f64::consts::PI * 25.0 * t).sin();
            let mut qk = model.neutral();
            let u = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, slow(t) + wobble, 0.0));
            biodyn::model::write_quat(&u, &mut qk.as_mut_slice()[j.idx_q..j.idx_q + 4]);
            if k % 7 == 3 {
                // The same rotation, other sign.
                for c in 0..4 {
                    qk[j.idx_q + c] = -qk[j.idx_q + c];
                }
            }
            qk
        })
        .collect();
    let valid = vec![true; n];
    filter_coordinates(
        &model,
        &mut q,
        &valid,
        6.0,
        fs,
        biodyn::pipeline::config::EndPaddingSetting::Trend,
        "test",
    )
    .unwrap();
    let mut worst = 0.0f64;
    for k in 20..n - 20 {
        let got = biodyn::model::quat_from_slice(&q[k].as_slice()[j.idx_q..j.idx_q + 4]);
        let want = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, slow(k as f64 / fs), 0.0));
        worst = worst.max(got.angle_to(&want));
    }
    eprintln!("coordinate filter: worst angle error {worst:.2e} rad (wobble 5e-2 rad at 25 Hz)");
    assert!(worst < 3e-3, "{worst}");
}

/// A zero IK weight removes a marker from the fit: displacing it changes nothing.
#[test]
fn marker_weights_change_the_fit() {
    use biodyn::kinematics::IkSettings;
    use biodyn::pipeline::kinematics::{marker_weights, solve};
    use biodyn::pipeline::markers::MarkerTargets;
    let model = builtin::sts13(&Subject::default()).unwrap();
    let ids = model.frames_of_kind(FrameKind::Marker);
    let names: Vec<String> = ids
        .iter()
        .map(|&f| model.frames()[f].name.clone())
        .collect();
    let mut data = Data::new(&model);
    let n = 20;
    let mut positions = Vec::new();
    for k in 0..n {
        let q = pose(&model, k as f64 / 10.0);
        forward_kinematics(&model, &mut data, &q);
        for (i, &f) in ids.iter().enumerate() {
            let mut p = frame_position_world(&model, &data, f);
            if names[i] == "RTOE" {
                p.z += 0.03;
            }
            positions.push(p);
        }
    }
    let t = MarkerTargets {
        names: names.clone(),
        virtual_names: vec![],
        missing: vec![],
        positions,
        n_frames: n,
        rate_hz: 100.0,
    };
    let rtoe = names.iter().position(|n| n == "RTOE").unwrap();
    let m = names.len();
    let fit = |w: &BTreeMap<String, f64>| {
        let weights = marker_weights(&t, w, "test").unwrap();
        let s = solve(&model, &t, &weights, IkSettings::default(), "test").unwrap();
        let others: f64 = (0..n)
            .flat_map(|k| (0..m).filter(|&i| i != rtoe).map(move |i| k * m + i))
            .map(|r| s.trajectory.residuals[r].norm())
            .fold(0.0, f64::max);
        (others, s.trajectory.residuals[rtoe].norm())
    };
    let (others_1, _) = fit(&BTreeMap::new());
    let mut zero = BTreeMap::new();
    zero.insert("RTOE".to_string(), 0.0);
    let (others_0, rtoe_0) = fit(&zero);
    eprintln!(
        "weights: other markers' worst error {others_1:.2e} m (RTOE weight 1) → {others_0:.2e} m (weight 0); RTOE {rtoe_0:.3} m"
    );
    assert!(others_1 > 1e-3, "a displaced marker pulls the fit");
    assert!(others_0 < 1e-8, "with weight 0 it is ignored");
    assert!(
        rtoe_0.is_nan(),
        "an unfitted marker has no residual (kept out of the fit statistics)"
    );
    let mut bad = BTreeMap::new();
    bad.insert("NOPE".to_string(), 1.0);
    assert!(marker_weights(&t, &bad, "test").is_err());
}

/// A plate's COP and free moment are recovered exactly from its wrench about the
/// origin (seed 001 eq. 2 on a raised surface), and an unloaded plate has none.
#[test]
fn plate_cop_and_free_moment_from_a_known_point_load() {
    use biodyn::pipeline::contacts::PlateSeries;
    let (f, p, tau) = (
        Vector3::new(10.0, -5.0, 700.0),
        Vector3::new(0.1, 0.2, 0.45),
        3.0,
    );
    let s = PlateSeries {
        name: "seat".into(),
        force: vec![f, Vector3::new(1.0, 0.0, 5.0)],
        moment_origin: vec![p.cross(&f) + Vector3::new(0.0, 0.0, tau); 2],
        corners: None,
        surface_z: 0.45,
    };
    let (c, t) = s.cop(0, 20.0);
    assert!((c - p).norm() < 1e-12, "{c}");
    assert!((t - tau).abs() < 1e-12);
    let (c, t) = s.cop(1, 20.0);
    assert!(
        c.x.is_nan() && t.is_nan(),
        "below the threshold: undefined, not 0"
    );
}

#[test]
fn unloaded_plate_frames_are_zeroed_before_filtering_and_the_raw_force_is_kept() {
    use biodyn::pipeline::contacts::{PlateSeries, zero_unloaded};
    // A seat unloading linearly from 100 N to 0 over 11 frames, with a moment.
    let force: Vec<Vector3<f64>> = (0..11)
        .map(|k| Vector3::new(1.0, -2.0, 100.0 - 10.0 * k as f64))
        .collect();
    let moment: Vec<Vector3<f64>> = force
        .iter()
        .map(|f| Vector3::new(0.4, 0.1, 0.0) * f.z)
        .collect();
    let mut plates = vec![PlateSeries {
        name: "FP1".into(),
        force: force.clone(),
        moment_origin: moment.clone(),
        corners: None,
        surface_z: 0.45,
    }];
    let raw = zero_unloaded(&mut plates, 20.0);
    assert_eq!(raw, vec![force.iter().map(|f| f.z).collect::<Vec<_>>()]);
    for k in 0..11 {
        let p = &plates[0];
        if force[k].z < 20.0 {
            assert_eq!(
                (p.force[k], p.moment_origin[k]),
                (Vector3::zeros(), Vector3::zeros()),
                "frame {k}"
            );
        } else {
            assert_eq!(
                (p.force[k], p.moment_origin[k]),
                (force[k], moment[k]),
                "frame {k}"
            );
        }
    }
}

/// `body = "auto"` on a recording with plate geometry: the two floor plates go to the
/// feet standing on them and the seat plate to the pelvis sitting on it, the evidence
/// (contact-point hits per body) is recorded, and the ankle moments equal those of
/// the explicit assignment.
#[test]
fn auto_plate_assignment_finds_the_feet_and_the_seat() {
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_data/sts_session");
    let trial = std::fs::read(sample.join("fast_1.c3d")).unwrap();
    let run = |tag: &str, bodies: [&str; 3]| -> (PathBuf, serde_json::Value) {
        let plates: String = bodies
            .iter()
            .enumerate()
            .map(|(i, b)| format!("[[plate]]\nnumber = {}\nbody = \"{b}\"\n", i + 1))
            .collect();
        let dir = session(tag, &plates, &[("fast_1.c3d", trial.clone())]);
        let out = dir.join("out");
        let o = bin()
            .arg("run")
            .arg(&dir)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{tag}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join("fast_1/summary.json")).unwrap(),
        )
        .unwrap();
        (out.join("fast_1"), summary)
    };
    let (auto_dir, auto) = run("plates-auto", ["auto", "auto", "auto"]);
    let plates = auto["plates"].as_array().unwrap();
    let body = |i: usize| plates[i]["body"].as_str().unwrap_or("none").to_string();
    eprintln!("auto assignment: {plates:?}");
    // The generator seats the pelvis on plate 3 (its contact points outnumber each
    // thigh's 2:1 over the seat).
    assert_eq!(
        [body(0), body(1), body(2)],
        ["foot_l", "foot_r", "pelvis"].map(String::from)
    );
    for p in plates {
        assert_eq!(p["how"], "auto");
        let evidence = p["evidence"].as_array().unwrap();
        assert!(!evidence.is_empty(), "{p}");
        assert_eq!(evidence[0][0].as_str(), p["body"].as_str(), "{p}");
    }
    // The feet carry the same wrenches either way: the ankle moments agree.
    let (given_dir, _) = run("plates-given", ["foot_l", "foot_r", "pelvis"]);
    let ankle = |dir: &Path| -> Vec<f64> {
        let t = Table::read_parquet(&dir.join("joint_loads.parquet")).unwrap();
        let (j, e) = (strs(&t, "joint"), strs(&t, "expressed_in"));
        let my = f64s(&t, "my");
        (0..t.n_rows())
            .filter(|&r| j[r] == "ankle_l" && e[r] == "parent")
            .map(|r| my[r])
            .collect()
    };
    let (a, g) = (ankle(&auto_dir), ankle(&given_dir));
    assert!(!a.is_empty() && a.len() == g.len());
    assert!(
        a.iter()
            .zip(&g)
            .all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
    );
}
