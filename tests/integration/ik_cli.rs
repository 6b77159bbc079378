//! `biodyn ik` end to end: a TRC of forward-kinematics markers (with the model's
//! markers moved by a few cm, as on a real subject) is calibrated and solved; outputs
//! are complete, atomic and never overwrite anything without `--force`.

use std::path::{Path, PathBuf};
use std::process::Command;

use biodyn::kinematics::{forward_kinematics, frame_position_world};
use biodyn::model::builtin::{self, Subject};
use biodyn::model::{Data, FrameKind};
use nalgebra::Vector3;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_biodyn"))
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("biodyn-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Write a TRC (mm) of `sts13` markers along the sit-to-stand motion, each marker
/// displaced on its segment by `offset(i)` (m) before forward kinematics.
fn write_trc(path: &Path, frames: usize, offset: impl Fn(usize) -> Vector3<f64>) -> Vec<String> {
    let model = builtin::sts13(&Subject::default()).unwrap();
    let ids = model.frames_of_kind(FrameKind::Marker);
    let names: Vec<String> = ids
        .iter()
        .map(|&i| model.frames()[i].name.clone())
        .collect();
    let moved = model.with_frame_positions(
        &ids.iter()
            .enumerate()
            .map(|(k, &f)| (f, model.frames()[f].placement.trans + offset(k)))
            .collect::<Vec<_>>(),
    );
    let mut data = Data::new(&moved);
    let mut s = format!("PathFileType\t4\t(X/Y/Z)\t{}\n", path.display());
    s += "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";
    s += &format!(
        "100\t100\t{frames}\t{}\tmm\t100\t1\t{frames}\n",
        names.len()
    );
    s += "Frame#\tTime";
    for n in &names {
        s += &format!("\t{n}\t\t");
    }
    s += "\n\t";
    for k in 1..=names.len() {
        s += &format!("\tX{k}\tY{k}\tZ{k}");
    }
    s += "\n\n";
    for k in 0..frames {
        let q = crate::ik::sts_pose(&moved, k as f64 / (frames - 1) as f64);
        forward_kinematics(&moved, &mut data, &q);
        s += &format!("{}\t{:.4}", k + 1, k as f64 / 100.0);
        for &f in &ids {
            let p = frame_position_world(&moved, &data, f) * 1000.0;
            s += &format!("\t{:.6}\t{:.6}\t{:.6}", p.x, p.y, p.z);
        }
        s += "\n";
    }
    std::fs::write(path, s).unwrap();
    names
}

#[test]
fn ik_command_calibrates_solves_and_writes_complete_tables() {
    let dir = tmpdir("ik");
    let trc = dir.join("sts.trc");
    // Markers sit up to 2 cm away from the model's default places.
    write_trc(&trc, 60, |k| {
        Vector3::new(
            ((k * 7) % 5) as f64 - 2.0,
            ((k * 3) % 5) as f64 - 2.0,
            ((k * 11) % 5) as f64 - 2.0,
        ) * 0.01
    });
    let out = dir.join("out");
    let run = bin()
        .args([
            "ik",
            "--model",
            "sts13",
            "--calibrate-from-motion",
            "--cutoff",
            "0",
            "--markers",
        ])
        .arg(&trc)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stdout}\n{stderr}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("ik_summary.json")).unwrap())
            .unwrap();
    let rms = summary["rms_error_m"]["mean"].as_f64().unwrap();
    let hist = summary["calibration"]["markers"]["rms_history_m"]
        .as_array()
        .unwrap();
    eprintln!(
        "ik CLI: calibration RMS {:?} → solved RMS {rms:.2e} m",
        hist.iter().map(|v| v.as_f64().unwrap()).collect::<Vec<_>>()
    );
    assert!(
        hist[0].as_f64().unwrap() > 0.005,
        "uncalibrated markers should fit poorly"
    );
    assert!(rms < 0.5e-3, "calibrated fit RMS {rms} m");
    // Tables: one kinematics row per frame × DOF, one marker_fit row per frame × marker.
    let kin = std::fs::read_to_string(out.join("kinematics.csv")).unwrap();
    assert!(kin.starts_with(
        "subject,trial,condition,frame,time_s,joint,dof,q,qd,qdd,euler_seq,euler_deg,ik_status"
    ));
    assert_eq!(kin.lines().count(), 1 + 60 * 42);
    let fit = std::fs::read_to_string(out.join("marker_fit.csv")).unwrap();
    assert_eq!(fit.lines().count(), 1 + 60 * 28);
    let mot = std::fs::read_to_string(out.join("sts_ik.mot")).unwrap();
    assert!(mot.contains("inDegrees=yes") && mot.contains("hip_r_ry"));
    assert!(std::fs::read_dir(&out).unwrap().all(|e| {
        !e.unwrap()
            .file_name()
            .to_string_lossy()
            .ends_with(".partial")
    }));
    // A second run refuses to overwrite; --force does.
    let again = bin()
        .args(["ik", "--model", "sts13", "--markers"])
        .arg(&trc)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    // Markers the model does not know: a clear error naming the file, exit 2.
    let other = dir.join("other.trc");
    std::fs::write(
        &other,
        std::fs::read_to_string(&trc)
            .unwrap()
            .replace("RASI", "XXA1")
            .replace("LASI", "XXA2")
            .replace("SACR", "XXA3"),
    )
    .unwrap();
    let model_file = dir.join("tiny.toml");
    std::fs::write(&model_file, "name = \"tiny\"\n[[body]]\nname = \"pelvis\"\njoint = { name = \"root\", type = \"free\" }\nmass = 10.0\ncom = [0.0, 0.0, 0.1]\ninertia = [0.1, 0.1, 0.1]\n[[frame]]\nname = \"RASI\"\nbody = \"pelvis\"\nkind = \"marker\"\nposition = [0.1, -0.1, 0.1]\n").unwrap();
    let bad = bin()
        .args(["ik", "--model"])
        .arg(&model_file)
        .arg("--markers")
        .arg(&other)
        .arg("--out")
        .arg(dir.join("o2"))
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    let msg = String::from_utf8_lossy(&bad.stderr);
    assert!(
        msg.contains("other.trc") && msg.contains("need ≥ 3"),
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ik_on_the_real_vaila_sit_to_stand() {
    let Some(shared) = crate::util::shared_dir() else {
        return;
    };
    let dir = tmpdir("vaila");
    let c3d = shared.join("data/real/vaila-sit-to-stand/sts_trial4_LC05.c3d");
    let run = bin()
        .args([
            "ik",
            "--model",
            "sts13",
            "--mass",
            "14.5",
            "--height",
            "1.03",
            "--calibrate-from-motion",
            "--markers",
        ])
        .arg(&c3d)
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("ik_summary.json")).unwrap())
            .unwrap();
    let rms = s["rms_error_m"]["mean"].as_f64().unwrap();
    let dirs: Vec<f64> = s["mean_abs_error_per_direction_m"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    eprintln!(
        "vaila trial 4: marker RMS {:.1} mm, mean |error| per direction {:?} mm",
        rms * 1e3,
        dirs.iter().map(|d| d * 1e3).collect::<Vec<_>>()
    );
    // OpenSim checklist: RMS < 2 cm; seed 001 reports ≈ 3.9 mm per direction.
    assert!(rms < 0.02 && dirs.iter().all(|d| *d < 0.004));
    assert_eq!(s["failed_frames"].as_array().unwrap().len(), 0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ik_with_plug_in_gait_joint_centres_on_the_real_vaila_trial() {
    let Some(shared) = crate::util::shared_dir() else {
        return;
    };
    let dir = tmpdir("vaila-pig");
    let c3d = shared.join("data/real/vaila-sit-to-stand/sts_trial5_LC05.c3d");
    let run = bin()
        .args([
            "ik",
            "--model",
            "sts13pig",
            "--mass",
            "14.5",
            "--height",
            "1.03",
            "--segment-lengths",
            "--calibrate-from-motion",
            "--markers",
        ])
        .arg(&c3d)
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("ik_summary.json")).unwrap())
            .unwrap();
    // Nexus's RKJC–RAJC distance of this child is about 0.20 m; sts13 scaled to 1.03 m says 0.26 m.
    let shank = s["calibration"]["segment_lengths"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["joint"] == "ankle_r")
        .unwrap();
    let len = shank["new_m"].as_f64().unwrap();
    assert!((0.18..0.23).contains(&len), "right shank {len} m");
    let rms = s["rms_error_m"]["mean"].as_f64().unwrap();
    eprintln!(
        "vaila trial 5 with sts13pig + joint centres: RMS {:.1} mm, right shank {:.1} mm",
        rms * 1e3,
        len * 1e3
    );
    assert!(rms < 0.01, "{rms}");
    assert!(
        s["markers_used"]
            .as_array()
            .unwrap()
            .iter()
            .any(|m| m == "RHJC")
    );
    let _ = std::fs::remove_dir_all(&dir);
}
