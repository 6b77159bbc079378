//! Issue 5's accuracy goals on biodyn's own synthetic sit-to-stand: `biodyn synth sts`
//! (the shipped sample session's defaults: 75 kg, 1.75 m, seed 1, 1.5 mm marker noise)
//! is processed by `biodyn run` with the built-in `sts` pipeline, and the joint moments
//! are compared with the generating torques in `truth/`.
//!
//! * Joint torques: RMS of the 3-D moment error ≤ 2 % of the joint's peak moment for
//!   the joints that carry the rise (hips, knees, ankles, lumbar); the neck and arm
//!   joints (peaks of 1–13 N·m) are held to 0.35 N·m or 5 % of their peak RMS,
//!   whichever is larger (issue 14's arm swing raised their peaks from 1–9 N·m).
//! * Root residual at the noise floor (the default COM fusion, `[forces]
//!   com_fusion_hz`): without marker noise the residual force stays below 0.1 % of
//!   body weight RMS and 0.5 % peak (the raw seat frame under the 20 N threshold at
//!   seat-off is zeroed; through the fusion's 1 Hz low band that is ≤ 0.6 N), so what
//!   remains with noise is noise; with noise it is no larger at the trial ends than in
//!   the middle (no filter end effects), with the peak under the OpenSim checklist's
//!   25 N on every rise.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use biodyn::table::{Column, Table};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_biodyn"))
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("biodyn-recovery-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn f64s<'t>(t: &'t Table, name: &str) -> &'t [f64] {
    match &t.columns[t.names.iter().position(|n| n == name).unwrap()] {
        Column::F64(v) => v,
        _ => panic!("{name} is not a float column"),
    }
}

fn ints<'t>(t: &'t Table, name: &str) -> &'t [i64] {
    match &t.columns[t.names.iter().position(|n| n == name).unwrap()] {
        Column::I64(v) => v,
        _ => panic!("{name} is not an integer column"),
    }
}

fn strs<'t>(t: &'t Table, name: &str) -> &'t [String] {
    match &t.columns[t.names.iter().position(|n| n == name).unwrap()] {
        Column::Str(v) => v,
        _ => panic!("{name} is not a text column"),
    }
}

/// Generate a session (with truth) and run the pipeline on it; returns the folder.
fn synth_and_run(tag: &str, noise_mm: f64) -> PathBuf {
    let dir = tmpdir(tag);
    let out = bin()
        .args(["synth", "sts", "--noise-mm", &noise_mm.to_string(), "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = bin().arg("run").arg(&dir).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir
}

const TRIALS: [&str; 4] = ["slow_1", "slow_2", "fast_1", "fast_2"];

/// Generating moments by joint: frame → [rx, ry, rz] (N·m, child axes).
fn truth_moments(path: &Path) -> BTreeMap<String, Vec<[f64; 3]>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let h = r.headers().unwrap().clone();
    let at = |n: &str| h.iter().position(|x| x == n).unwrap();
    let (fi, ji, di, ti) = (at("frame"), at("joint"), at("dof"), at("tau"));
    let mut m: BTreeMap<String, Vec<[f64; 3]>> = BTreeMap::new();
    for rec in r.records() {
        let rec = rec.unwrap();
        let axis = match &rec[di] {
            "rx" => 0,
            "ry" => 1,
            "rz" => 2,
            _ => continue,
        };
        let frame: usize = rec[fi].parse().unwrap();
        let v = m.entry(rec[ji].to_string()).or_default();
        if v.len() <= frame {
            v.resize(frame + 1, [f64::NAN; 3]);
        }
        v[frame][axis] = rec[ti].parse().unwrap();
    }
    m
}

/// Moments recovered by the pipeline by joint (child axes).
fn recovered_moments(path: &Path) -> BTreeMap<String, Vec<[f64; 3]>> {
    let t = Table::read_parquet(path).unwrap();
    let (frame, joint, axes) = (
        ints(&t, "frame"),
        strs(&t, "joint"),
        strs(&t, "expressed_in"),
    );
    let (mx, my, mz) = (f64s(&t, "mx"), f64s(&t, "my"), f64s(&t, "mz"));
    let mut m: BTreeMap<String, Vec<[f64; 3]>> = BTreeMap::new();
    for i in 0..frame.len() {
        if axes[i] != "child" {
            continue;
        }
        let v = m.entry(joint[i].clone()).or_default();
        let k = frame[i] as usize;
        if v.len() <= k {
            v.resize(k + 1, [f64::NAN; 3]);
        }
        v[k] = [mx[i], my[i], mz[i]];
    }
    m
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// Residual force magnitude per frame (N) and body weight (N).
fn residual_force(dir: &Path, trial: &str) -> Vec<f64> {
    let t =
        Table::read_parquet(&dir.join("biodyn-out").join(trial).join("residuals.parquet")).unwrap();
    let f = f64s(&t, "f_norm").to_vec();
    assert!(
        !f.is_empty() && f.iter().all(|x| x.is_finite()),
        "{trial}: residuals must be finite on every frame"
    );
    f
}

const LOAD_BEARING: [&str; 7] = [
    "hip_l", "hip_r", "knee_l", "knee_r", "ankle_l", "ankle_r", "sacrum",
];

#[test]
fn synthetic_sts_torques_are_recovered_within_two_percent_of_peak() {
    let dir = synth_and_run("noisy", 1.5);
    let mut lines = Vec::new();
    let mut failures = Vec::new();
    let mut worst: f64 = 0.0;
    for trial in TRIALS {
        let truth = truth_moments(&dir.join("truth").join(format!("{trial}_truth.csv")));
        let got = recovered_moments(
            &dir.join("biodyn-out")
                .join(trial)
                .join("joint_loads.parquet"),
        );
        let mut line = format!("{trial}:");
        for joint in LOAD_BEARING {
            assert!(
                truth.contains_key(joint) && got.contains_key(joint),
                "{trial}: no {joint}"
            );
        }
        for (joint, tau) in &truth {
            if joint == "root" {
                continue;
            }
            let m = &got[joint];
            assert_eq!(m.len(), tau.len(), "{trial} {joint}: frames");
            let err: Vec<f64> = m
                .iter()
                .zip(tau)
                .map(|(a, b)| norm([a[0] - b[0], a[1] - b[1], a[2] - b[2]]))
                .collect();
            let peak = tau.iter().map(|v| norm(*v)).fold(0.0, f64::max);
            let e = rms(&err);
            assert!(
                e.is_finite() && peak > 0.0,
                "{trial} {joint}: RMS {e}, peak {peak}"
            );
            let pct = 100.0 * e / peak;
            line += &format!(" {joint} {pct:.2} % ({e:.2} of {peak:.0} N·m)");
            if LOAD_BEARING.contains(&joint.as_str()) {
                worst = worst.max(pct);
                if pct > 2.0 {
                    failures.push(format!(
                        "{trial} {joint}: RMS error {pct:.2} % of peak {peak:.1} N·m"
                    ));
                }
            } else if e > 0.35f64.max(0.05 * peak) {
                failures.push(format!(
                    "{trial} {joint}: RMS error {e:.3} N·m (peak {peak:.1} N·m)"
                ));
            }
        }
        lines.push(line);
    }
    eprintln!(
        "torque recovery (RMS of the 3-D moment error, % of peak): worst load-bearing {worst:.2} %\n{}",
        lines.join("\n")
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // Root residual with noise: no end effects, peak within the checklist. The end
    // windows hold few independent samples at 4 Hz, so the ratio is pooled over the
    // trials (SciPy's odd extension gives 1.3–2.0 per trial, 1.55 pooled).
    let (mut sum_end, mut sum_mid) = (0.0, 0.0);
    for trial in TRIALS {
        let f = residual_force(&dir, trial);
        let n = f.len();
        let k = 30; // 0.3 s at 100 Hz
        let ends: Vec<f64> = f[..k].iter().chain(&f[n - k..]).copied().collect();
        let (r_end, r_mid) = (rms(&ends), rms(&f[k..n - k]));
        let peak = f.iter().copied().fold(0.0, f64::max);
        eprintln!(
            "{trial}: residual force RMS {:.2} N (ends {r_end:.2}, middle {r_mid:.2}), peak {peak:.2} N",
            rms(&f)
        );
        assert!(
            r_end <= 1.5 * r_mid,
            "{trial}: ends {r_end:.2} N vs middle {r_mid:.2} N"
        );
        // OpenSim's checklist (25 N). Before the COM fusion (`[forces]
        // com_fusion_hz`) the fast rises' COM braking pulse, in the 20 Hz plates but
        // below what the GCV spline resolves in 1.5 mm of marker noise, left 55–81 N
        // at seat-off.
        assert!(peak <= 25.0, "{trial}: peak residual force {peak:.1} N");
        sum_end += r_end * r_end;
        sum_mid += r_mid * r_mid;
    }
    // The cop table's raw seat force is the generator's seat load: seated ≈ 86–90 % of
    // body weight (the static balance of the seated posture), 0 from seat-off (to the
    // plates' analog noise, SD ≈ 0.16 N: < 1 N).
    let bw = 75.0 * 9.80665;
    for trial in TRIALS {
        let cop =
            Table::read_parquet(&dir.join("biodyn-out").join(trial).join("cop.parquet")).unwrap();
        let (plate, time, raw) = (
            strs(&cop, "plate"),
            f64s(&cop, "time_s"),
            f64s(&cop, "fz_raw"),
        );
        let c3d = biodyn::io::read_trial(dir.join(format!("{trial}.c3d"))).unwrap();
        let seat_off = c3d
            .events
            .iter()
            .find(|e| e.label == "Seat-off")
            .unwrap()
            .time_s;
        let seat: Vec<(f64, f64)> = (0..plate.len())
            .filter(|&r| plate[r] == "FP3")
            .map(|r| (time[r], raw[r]))
            .collect();
        assert!(!seat.is_empty(), "{trial}: no FP3 rows");
        let seated = seat[0].1 / bw;
        assert!(
            (0.85..0.91).contains(&seated),
            "{trial}: seated seat load {seated:.3} BW"
        );
        for &(t, f) in seat.iter().filter(|(t, _)| *t > seat_off + 1e-9) {
            assert!(
                f.abs() < 1.0,
                "{trial}: seat force {f} N at {t} s, after seat-off {seat_off} s"
            );
        }
    }
    let pooled = (sum_end / sum_mid).sqrt();
    eprintln!("residual force, ends / middle RMS pooled over the trials: {pooled:.2}");
    assert!(pooled <= 1.2, "pooled ends/middle {pooled:.2}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn synthetic_sts_root_residual_without_noise_is_below_a_tenth_of_a_percent_of_body_weight_rms() {
    // What the pipeline itself adds (the seat load's last raw frame under the unloaded
    // threshold, zeroed; the smoothing of the motion; IK): with noise-free markers the
    // root residual is the systematic part. With the COM fusion the residual force is
    // the low band (below 1 Hz) of the disagreement of motion and loads, and the
    // zeroed frame (< 20 N for 0.01 s) contributes at most 20 N · h · 2.22 f_d ≈ 0.55 N
    // there (f_d = 1.25 Hz, the low-pass's design cut-off): RMS ≤ 0.1 % BW, peak
    // ≤ 0.5 % BW (the bounds before issue 14, at 4 Hz).
    let dir = synth_and_run("clean", 0.0);
    let bw = 75.0 * 9.80665;
    for trial in TRIALS {
        let f = residual_force(&dir, trial);
        let peak = f.iter().copied().fold(0.0, f64::max);
        eprintln!(
            "{trial}: noise-free residual force RMS {:.2} N, peak {peak:.2} N ({:.2} % BW)",
            rms(&f),
            100.0 * peak / bw
        );
        assert!(
            rms(&f) <= 0.001 * bw && peak <= 0.005 * bw,
            "{trial}: RMS {:.2} N, peak {peak:.2} N",
            rms(&f)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
