//! The CGM / Plug-in Gait model on the btk-data PiG recordings (Vicon Nexus, with
//! Nexus's own PiG outputs stored in the files; docs/validation.md, "CGM vs Plug-in
//! Gait"):
//!
//! * static calibration: biodyn's hip, knee and ankle centres against the PiG segment
//!   origins Nexus wrote (`*FEP` hip end of the femur, `*FEO` femur origin = knee
//!   centre, `*TIO` tibia origin = ankle centre), and the static foot offsets against
//!   `PROCESSING:*STATICPLANTFLEX`;
//! * `biodyn run` with `model = "cgm"`, the `cgm` pipeline (direct, Plug-in Gait
//!   kinematics) and `auto` plates on each static + walking pair: stance-phase sagittal moments and sagittal angles against
//!   PiG's, and the lower-body model's root residual.
//!
//! Thresholds are the measured values with a margin (see the docs for the numbers).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use biodyn::io::read_trial;
use biodyn::model::bsp::Sex;
use biodyn::model::cgm::{self, CgmOptions, CgmSubject, MeasurementValues, Measurements};
use biodyn::pipeline::runner::{RunOptions, plan, run};
use biodyn::table::{Column, Table};
use nalgebra::Vector3;

use super::util::shared_dir;

const PAIRS: [(&str, &str, f64, f64); 2] = [
    ("PiG_Calibration3_FF.c3d", "PiG_Motion3_FF.c3d", 74.0, 1.76),
    (
        "PiG_Calibration-FlatFoot-Full.c3d",
        "PiG_Motion-FlatFoot-Full.c3d",
        47.5,
        1.505,
    ),
];

fn mean_markers(path: &Path) -> BTreeMap<String, Vector3<f64>> {
    let t = read_trial(path).unwrap();
    let mut out = BTreeMap::new();
    for (c, l) in t.markers.labels.iter().enumerate() {
        let pts: Vec<_> = (0..t.markers.n_frames)
            .filter_map(|k| t.markers.get(k, c))
            .collect();
        if !pts.is_empty() {
            out.insert(
                l.clone(),
                pts.iter().sum::<Vector3<f64>>() / pts.len() as f64,
            );
        }
    }
    out
}

#[test]
fn cgm_static_joint_centres_vs_plug_in_gait() {
    let Some(shared) = shared_dir() else { return };
    let dir = shared.join("data/real/btk-data");
    for (stat, _, mass, height) in PAIRS {
        let path = dir.join(stat);
        let markers = mean_markers(&path);
        let p = biodyn::io::c3d::read_c3d_parameters(&path).unwrap();
        let values = MeasurementValues::from_processing(|n| p.f64("PROCESSING", n));
        let meas = Measurements::resolve(&values, stat, &mut vec![]).unwrap();
        let subject = CgmSubject {
            mass,
            height,
            sex: Sex::Male,
        };
        let cal = cgm::calibrate(&markers, &meas, &subject, &CgmOptions::default(), stat).unwrap();
        let mut worst: f64 = 0.0;
        for s in ["L", "R"] {
            for (jc, pig) in [("HJC", "FEP"), ("KJC", "FEO"), ("AJC", "TIO")] {
                let ours = cal.joint_centres[&format!("{s}{jc}")];
                let theirs = markers[&format!("{s}{pig}")];
                let d = 1e3 * (ours - theirs).norm();
                println!("{stat} {s}{jc} vs PiG {s}{pig}: {d:.2} mm");
                worst = worst.max(d);
            }
        }
        for (i, s) in ["L", "R"].iter().enumerate() {
            let pig_pf = p.f64("PROCESSING", &format!("{s}STATICPLANTFLEX")).unwrap();
            let pig_rot = p.f64("PROCESSING", &format!("{s}STATICROTOFF")).unwrap();
            println!(
                "{stat} {s} static plantarflexion {:.4} rad (PiG {:.4}), rotation offset {:.4} rad (PiG {:.4})",
                cal.static_plantarflexion[i], pig_pf, cal.static_rotation[i], pig_rot
            );
            assert!(
                (cal.static_plantarflexion[i] - pig_pf).abs() < 0.01,
                "{stat} {s} plantarflexion offset"
            );
            // Measured: within 0.0003–0.008 rad.
            assert!(
                (cal.static_rotation[i] - pig_rot).abs() < 0.012,
                "{stat} {s} rotation offset"
            );
        }
        // Measured: 0.00 mm (lower-body static), 1.00–1.03 mm (full-body static).
        assert!(
            worst < 1.5,
            "{stat}: a joint centre is {worst:.2} mm from PiG's"
        );
    }
}

fn f64s<'t>(t: &'t Table, name: &str) -> &'t [f64] {
    let i = t.names.iter().position(|n| n == name).unwrap();
    match &t.columns[i] {
        Column::F64(v) => v,
        _ => panic!("{name}"),
    }
}

fn strs<'t>(t: &'t Table, name: &str) -> Vec<&'t str> {
    let i = t.names.iter().position(|n| n == name).unwrap();
    t.columns[i].texts().unwrap()
}

fn frames(t: &Table) -> Vec<usize> {
    let i = t.names.iter().position(|n| n == "frame").unwrap();
    match &t.columns[i] {
        Column::I64(v) => v.iter().map(|x| *x as usize).collect(),
        _ => panic!("frame"),
    }
}

/// Measured agreement per recording, side and joint (from this test's own output,
/// docs/validation.md): stance sagittal moment `(r, RMS % of PiG's peak)` and sagittal
/// angle RMS (deg, all frames), in the order hip, knee, ankle, left then right.
/// The test allows r 0.01 lower, 1.5 points more RMS and 0.5° more angle RMS (and
/// asserts the issue's 3° for every angle).
/// `(r, RMS % of PiG peak, angle RMS °)` of one joint.
type Agreement = (f64, f64, f64);

const MEASURED: [(&str, [Agreement; 6]); 2] = [
    (
        "PiG_Motion3_FF.c3d",
        [
            (0.990, 8.1, 0.01),
            (0.995, 6.5, 0.02),
            (0.998, 2.5, 0.30),
            (0.982, 10.1, 0.01),
            (0.988, 10.5, 0.03),
            (0.998, 2.3, 0.18),
        ],
    ),
    (
        "PiG_Motion-FlatFoot-Full.c3d",
        [
            (0.966, 11.7, 0.18),
            (0.989, 6.3, 0.14),
            (0.999, 2.0, 0.28),
            (0.979, 9.5, 0.11),
            (0.981, 11.7, 0.16),
            (0.998, 2.3, 0.63),
        ],
    ),
];

/// Pearson r and RMS difference over the finite pairs.
fn agree(a: &[f64], b: &[f64]) -> (usize, f64, f64) {
    let p: Vec<(f64, f64)> = a
        .iter()
        .zip(b)
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(x, y)| (*x, *y))
        .collect();
    let n = p.len() as f64;
    let (ma, mb) = (
        p.iter().map(|q| q.0).sum::<f64>() / n,
        p.iter().map(|q| q.1).sum::<f64>() / n,
    );
    let (mut sab, mut saa, mut sbb, mut sd) = (0.0, 0.0, 0.0, 0.0);
    for (x, y) in &p {
        sab += (x - ma) * (y - mb);
        saa += (x - ma).powi(2);
        sbb += (y - mb).powi(2);
        sd += (x - y).powi(2);
    }
    (p.len(), sab / (saa * sbb).sqrt(), (sd / n).sqrt())
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("biodyn-cgm-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn cgm_walking_vs_plug_in_gait() {
    let Some(shared) = shared_dir() else { return };
    let dir = shared.join("data/real/btk-data");
    for (stat, motion, mass, height) in PAIRS {
        let sess = tmpdir(motion.trim_end_matches(".c3d"));
        std::fs::write(
            sess.join("session.toml"),
            format!(
                "pipeline = \"cgm\"\nstatic = \"{}\"\n[subject]\nid = \"S\"\nmass_kg = {mass}\nheight_m = {height}\nsex = \"male\"\n[model]\nname = \"cgm\"\n[[trial]]\nfile = \"{}\"\n",
                dir.join(stat).display(),
                dir.join(motion).display()
            ),
        )
        .unwrap();
        let out = sess.join("out");
        let p = plan(&sess, Some(&out)).unwrap();
        let rep = run(
            &p,
            &RunOptions {
                jobs: 1,
                progress: false,
            },
        )
        .unwrap();
        let name = motion.trim_end_matches(".c3d");
        for t in &rep.trials {
            if let Err(e) = &t.result {
                panic!("{}: {e}", t.name);
            }
            println!("{motion} notes: {:?}", t.notes);
        }
        let jm = Table::read_parquet(&out.join(name).join("joint_moments.parquet")).unwrap();
        let rec = read_trial(dir.join(motion)).unwrap();
        let mo = &rec.model_outputs;
        let n = rec.markers.n_frames;
        let pig = |label: &str, comp: usize| -> Vec<f64> {
            let i = mo
                .index(label)
                .or_else(|| rec.markers.index(label).map(|_| usize::MAX))
                .unwrap_or_else(|| panic!("{motion}: no {label}"));
            (0..n)
                .map(|k| {
                    if i == usize::MAX {
                        let j = rec.markers.index(label).unwrap();
                        rec.markers.get(k, j).map_or(f64::NAN, |v| v[comp])
                    } else {
                        mo.get(k, i).map_or(f64::NAN, |v| v[comp])
                    }
                })
                .collect()
        };
        let ja = Table::read_parquet(&out.join(name).join("joint_angles.parquet")).unwrap();
        let (afr, ajn, aflex) = (frames(&ja), strs(&ja, "joint"), f64s(&ja, "flexion_deg"));
        let measured = MEASURED.iter().find(|(m, _)| *m == motion).unwrap().1;
        let mut target_misses = Vec::new();
        let (fr, jn, ax, sag) = (
            frames(&jm),
            strs(&jm, "joint"),
            strs(&jm, "expressed_in"),
            f64s(&jm, "sagittal_nm"),
        );
        for (si, (s, lo)) in [("L", "l"), ("R", "r")].into_iter().enumerate() {
            // Stance on a plate: PiG's own ground reaction on this foot (N/kg, as Nexus
            // writes it) above 0.25 N/kg (18 N at 74 kg).
            let grf = pig(&format!("{s}GroundReactionForce"), 2);
            let stance: Vec<bool> = grf.iter().map(|f| f.abs() > 0.25).collect();

            for (ji, (joint, pig_name)) in [
                ("hip", "HipMoment"),
                ("knee", "KneeMoment"),
                ("ankle", "AnkleMoment"),
            ]
            .into_iter()
            .enumerate()
            {
                let jname = format!("{joint}_{lo}");
                let mut ours = vec![f64::NAN; n];
                for r in 0..fr.len() {
                    if jn[r] == jname && ax[r] == "distal" && fr[r] < n {
                        ours[fr[r]] = sag[r];
                    }
                }
                let theirs: Vec<f64> = pig(&format!("{s}{pig_name}"), 0)
                    .iter()
                    .map(|m| m / 1000.0 * mass)
                    .collect();
                let mask = |v: &[f64]| -> Vec<f64> {
                    v.iter()
                        .zip(&stance)
                        .map(|(x, st)| if *st { *x } else { f64::NAN })
                        .collect()
                };
                let (a, b) = (mask(&ours), mask(&theirs));
                let peak = b
                    .iter()
                    .filter(|x| x.is_finite())
                    .fold(0.0_f64, |m, x| m.max(x.abs()));
                let (cnt, r, rms) = agree(&a, &b);
                let pct = 100.0 * rms / peak;
                // Sagittal angle: Plug-in Gait's X (flexion, ankle dorsiflexion).
                let mut ang = vec![f64::NAN; n];
                for r in 0..afr.len() {
                    if ajn[r] == jname && afr[r] < n {
                        ang[afr[r]] = aflex[r];
                    }
                }
                let label = format!("{s}{}Angles", ["Hip", "Knee", "Ankle"][ji]);
                let label = if mo.index(&label).is_some() || rec.markers.index(&label).is_some() {
                    label
                } else {
                    format!("{label}V")
                };
                let (_, ar, arms) = agree(&ang, &pig(&label, 0));
                println!(
                    "{motion} {jname}: stance sagittal moment n {cnt} r {r:.3} RMS {rms:.2} N·m = {pct:.1} % of PiG peak {peak:.1} N·m; sagittal angle r {ar:.3} RMS {arms:.2}°"
                );
                let (mr, mpct, mang) = measured[3 * si + ji];
                assert!(r >= mr - 0.01, "{motion} {jname}: r {r:.3} < {mr} − 0.01");
                assert!(
                    pct <= mpct + 1.5,
                    "{motion} {jname}: RMS {pct:.1} % > {mpct} + 1.5"
                );
                assert!(
                    arms <= mang + 0.5 && arms <= 3.0,
                    "{motion} {jname}: angle RMS {arms:.2}° > {mang} + 0.5 or the issue's 3°"
                );
                if r < 0.95 || pct > 10.0 || arms > 3.0 {
                    target_misses.push(format!("{jname} (r {r:.3}, {pct:.1} %, {arms:.2}°)"));
                }
            }
        }
        // Root residual where every foot on the ground is on a plate: a foot is on the
        // ground when its heel or toe marker is below 50 mm, covered when PiG gives it a
        // ground reaction.
        let covered: Vec<bool> = (0..n)
            .map(|k| {
                let mut any = false;
                for s in ["L", "R"] {
                    let z = |m: &str| {
                        let i = rec.markers.index(&format!("{s}{m}")).unwrap();
                        rec.markers.get(k, i).map_or(f64::NAN, |v| v.z)
                    };
                    let on_plate = pig(&format!("{s}GroundReactionForce"), 2)[k].abs() > 0.25;
                    let grounded = z("HEE").min(z("TOE")) < 0.05;
                    if grounded && !on_plate {
                        return false;
                    }
                    any |= on_plate;
                }
                any
            })
            .collect();
        println!(
            "{motion}: issue-19 targets (r ≥ 0.95, RMS ≤ 10 %, angle ≤ 3°) missed by: {}",
            if target_misses.is_empty() {
                "none".to_string()
            } else {
                target_misses.join(", ")
            }
        );
        let res = Table::read_parquet(&out.join(name).join("residuals.parquet")).unwrap();
        let keep = |v: &[f64]| -> Vec<f64> {
            v.iter()
                .zip(&covered)
                .map(|(x, c)| if *c { *x } else { f64::NAN })
                .collect()
        };
        let (f, m) = (keep(f64s(&res, "f_norm")), keep(f64s(&res, "m_norm")));
        let (hz, vt): (Vec<f64>, Vec<f64>) = {
            let (fx, fy, fz) = (
                keep(f64s(&res, "fx")),
                keep(f64s(&res, "fy")),
                keep(f64s(&res, "fz")),
            );
            (0..fx.len())
                .map(|k| (fx[k].hypot(fy[k]), fz[k].abs()))
                .unzip()
        };
        let (f, m) = (&f[..], &m[..]);
        println!(
            "{motion}: {} frames with every grounded foot on a plate",
            covered.iter().filter(|c| **c).count()
        );
        let pk = |v: &[f64]| {
            v.iter()
                .filter(|x| x.is_finite())
                .fold(0.0_f64, |a, x| a.max(*x))
        };
        let rmsv = |v: &[f64]| {
            let w: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
            (w.iter().map(|x| x * x).sum::<f64>() / w.len() as f64).sqrt()
        };
        println!(
            "{motion} root residual force: horizontal RMS {:.0} N peak {:.0} N, vertical RMS {:.0} N peak {:.0} N",
            rmsv(&hz),
            pk(&hz),
            rmsv(&vt),
            pk(&vt)
        );
        println!(
            "{motion} root residual: force peak {:.0} N RMS {:.0} N, moment peak {:.0} N·m RMS {:.0} N·m (BW {:.0} N)",
            pk(f),
            rmsv(f),
            pk(m),
            rmsv(m),
            mass * 9.81
        );
        // Measured (peak, RMS): force 186 / 69 N and 125 / 66 N, moment 53 / 19 and
        // 42 / 16 N·m. Above the OpenSim checklist's 10–25 N force range, within its
        // 75 N·m moment limit.
        let (fpk, frms, mpk) = match motion {
            "PiG_Motion3_FF.c3d" => (186.0, 69.0, 53.0),
            _ => (125.0, 66.0, 42.0),
        };
        assert!(
            pk(f) <= fpk * 1.1 && rmsv(f) <= frms * 1.1,
            "{motion}: residual force"
        );
        assert!(
            pk(m) <= mpk * 1.1 && pk(m) < 75.0,
            "{motion}: residual moment"
        );
    }
}

#[test]
fn cgm_session_errors_name_what_is_missing() {
    let Some(shared) = shared_dir() else { return };
    let dir = shared.join("data/real/btk-data");
    let sess = tmpdir("errors");
    let write = |extra: &str, stat: Option<&Path>| {
        let mut s = String::from("pipeline = \"cgm\"\n");
        if let Some(p) = stat {
            s += &format!("static = \"{}\"\n", p.display());
        }
        s += "[subject]\nid = \"S\"\nmass_kg = 74\nheight_m = 1.76\nsex = \"male\"\n";
        s += extra;
        s += &format!(
            "[[trial]]\nfile = \"{}\"\n",
            dir.join("PiG_Motion3_FF.c3d").display()
        );
        std::fs::write(sess.join("session.toml"), s).unwrap();
    };
    // No static trial.
    write("[model]\nname = \"cgm\"\n", None);
    let e = plan(&sess, None).unwrap_err().to_string();
    assert!(e.contains("static") && e.contains("cgm"), "{e}");
    // CGM options on another model.
    write(
        "[model]\nname = \"sts13\"\nbsp = \"dempster\"\n",
        Some(&dir.join("PiG_Calibration3_FF.c3d")),
    );
    let e = plan(&sess, None).unwrap_err().to_string();
    assert!(e.contains("model.bsp") && e.contains("sts13"), "{e}");
    write(
        "[model]\nname = \"sts13\"\nstatic_frame = 3\n",
        Some(&dir.join("PiG_Calibration3_FF.c3d")),
    );
    let e = plan(&sess, None).unwrap_err().to_string();
    assert!(
        e.contains("model.static_frame") && e.contains("sts13"),
        "{e}"
    );
    // A static frame past the static trial's end (95 frames) fails the calibration.
    write(
        "[model]\nname = \"cgm\"\nstatic_frame = 95\n",
        Some(&dir.join("PiG_Calibration3_FF.c3d")),
    );
    let out95 = sess.join("out95");
    let rep = run(
        &plan(&sess, Some(&out95)).unwrap(),
        &RunOptions {
            jobs: 1,
            progress: false,
        },
    )
    .unwrap();
    let e = rep.trials[0].result.as_ref().unwrap_err().to_string();
    assert!(
        e.contains("static_frame = 95") && e.contains("95 frames"),
        "{e}"
    );
    // A static without PROCESSING (a TRC): the trial fails at calibration, naming the
    // first missing measurement, its PROCESSING parameter and the session key.
    write("[model]\nname = \"cgm\"\n", Some(&dir.join("Gait.trc")));
    let out = sess.join("out");
    let rep = run(
        &plan(&sess, Some(&out)).unwrap(),
        &RunOptions {
            jobs: 1,
            progress: false,
        },
    )
    .unwrap();
    let e = rep.trials[0].result.as_ref().unwrap_err().to_string();
    assert!(
        e.contains("left leg length") && e.contains("LLEGLENGTH") && e.contains("leg_length_m"),
        "{e}"
    );
    // Given in the session instead, the next missing one is named.
    write(
        "leg_length_m = 0.92\nknee_width_m = [0.102, 0.102]\nankle_width_m = 0.07\n[model]\nname = \"cgm\"\n",
        Some(&dir.join("Gait.trc")),
    );
    let _ = std::fs::remove_dir_all(&out);
    let rep = run(
        &plan(&sess, Some(&out)).unwrap(),
        &RunOptions {
            jobs: 1,
            progress: false,
        },
    )
    .unwrap();
    let e = rep.trials[0].result.as_ref().unwrap_err().to_string();
    assert!(e.contains("lacks marker") && e.contains("LASI"), "{e}");
}

/// vaila sit-to-stand (Vicon Nexus, PiG outputs in the files, no static trial): the
/// `cgm` calibrated from one standing frame of trial 4 (`model.static_frame`), the
/// subject values from that file's `PROCESSING`; left sagittal moments (plate 3, both
/// feet, assigned to the left foot as Nexus did) and sagittal angles against PiG's.
#[test]
fn cgm_vaila_sts_vs_plug_in_gait() {
    let Some(shared) = shared_dir() else { return };
    let dir = shared.join("data/real/vaila-sit-to-stand");
    let (mass, frame) = (14.5, 90);
    // The calibration from that frame against Nexus's joint centres at that frame and
    // its static foot offsets.
    let stat = dir.join("sts_trial4_LC05.c3d");
    let t = read_trial(&stat).unwrap();
    let mut markers = BTreeMap::new();
    for (c, l) in t.markers.labels.iter().enumerate() {
        if let Some(p) = t.markers.get(frame, c) {
            markers.insert(l.clone(), p);
        }
    }
    let p = biodyn::io::c3d::read_c3d_parameters(&stat).unwrap();
    let values = MeasurementValues::from_processing(|n| p.f64("PROCESSING", n));
    let meas = Measurements::resolve(&values, "vaila", &mut vec![]).unwrap();
    let subject = CgmSubject {
        mass,
        height: 1.03,
        sex: Sex::Female,
    };
    let cal = cgm::calibrate(&markers, &meas, &subject, &CgmOptions::default(), "vaila").unwrap();
    let mut worst: f64 = 0.0;
    for s in ["L", "R"] {
        for jc in ["HJC", "KJC", "AJC"] {
            let d = 1e3
                * (cal.joint_centres[&format!("{s}{jc}")] - markers[&format!("{s}{jc}")]).norm();
            println!("vaila frame {frame}: {s}{jc} {d:.2} mm from Nexus's");
            worst = worst.max(d);
        }
    }
    for (i, s) in ["L", "R"].iter().enumerate() {
        println!(
            "vaila frame {frame}: {s} static plantarflexion {:.4} rad (PROCESSING {:.4}), rotation {:.4} (PROCESSING {:.4})",
            cal.static_plantarflexion[i],
            p.f64("PROCESSING", &format!("{s}STATICPLANTFLEX")).unwrap(),
            cal.static_rotation[i],
            p.f64("PROCESSING", &format!("{s}STATICROTOFF")).unwrap()
        );
    }
    let sess = tmpdir("vaila");
    let mut toml = format!(
        "pipeline = \"cgm\"\nstatic = \"{}\"\n[subject]\nid = \"LC05\"\nmass_kg = {mass}\nheight_m = 1.03\nsex = \"female\"\n[model]\nname = \"cgm\"\nstatic_frame = {frame}\nfoot_offsets = \"processing\"\n",
        stat.display()
    );
    for f in ["sts_trial4_LC05.c3d", "sts_trial5_LC05.c3d"] {
        toml += &format!("[[trial]]\nfile = \"{}\"\n", dir.join(f).display());
    }
    toml += "[[plate]]\nnumber = 3\nbody = \"foot_l\"\n";
    std::fs::write(sess.join("session.toml"), toml).unwrap();
    let out = sess.join("out");
    let rep = run(
        &plan(&sess, Some(&out)).unwrap(),
        &RunOptions {
            jobs: 1,
            progress: false,
        },
    )
    .unwrap();
    for t in &rep.trials {
        if let Err(e) = &t.result {
            panic!("{}: {e}", t.name);
        }
    }
    for f in ["sts_trial4_LC05.c3d", "sts_trial5_LC05.c3d"] {
        let name = f.trim_end_matches(".c3d");
        let rec = read_trial(dir.join(f)).unwrap();
        let n = rec.markers.n_frames;
        let pig = |label: &str| -> Vec<f64> {
            let i = rec
                .model_outputs
                .index(label)
                .unwrap_or_else(|| panic!("{f}: no {label}"));
            (0..n)
                .map(|k| rec.model_outputs.get(k, i).map_or(f64::NAN, |v| v[0]))
                .collect()
        };
        let jm = Table::read_parquet(&out.join(name).join("joint_moments.parquet")).unwrap();
        let ja = Table::read_parquet(&out.join(name).join("joint_angles.parquet")).unwrap();
        let (fr, jn, ax, sag) = (
            frames(&jm),
            strs(&jm, "joint"),
            strs(&jm, "expressed_in"),
            f64s(&jm, "sagittal_nm"),
        );
        let (afr, ajn, aflex) = (frames(&ja), strs(&ja, "joint"), f64s(&ja, "flexion_deg"));
        for (s, lo) in [("L", "l"), ("R", "r")] {
            for (joint, pname) in [("hip", "Hip"), ("knee", "Knee"), ("ankle", "Ankle")] {
                let jname = format!("{joint}_{lo}");
                let mut ang = vec![f64::NAN; n];
                for r in 0..afr.len() {
                    if ajn[r] == jname && afr[r] < n {
                        ang[afr[r]] = aflex[r];
                    }
                }
                let (_, ar, arms) = agree(&ang, &pig(&format!("{s}{pname}Angles")));
                let mut line = format!("{f} {jname}: sagittal angle r {ar:.3} RMS {arms:.2}°");
                let mut moment = (f64::NAN, f64::NAN);
                if s == "L" {
                    let mut ours = vec![f64::NAN; n];
                    for r in 0..fr.len() {
                        if jn[r] == jname && ax[r] == "distal" && fr[r] < n {
                            ours[fr[r]] = sag[r];
                        }
                    }
                    let theirs: Vec<f64> = pig(&format!("{s}{pname}Moment"))
                        .iter()
                        .map(|m| m / 1000.0 * mass)
                        .collect();
                    let peak = theirs
                        .iter()
                        .filter(|x| x.is_finite())
                        .fold(0.0_f64, |m, x| m.max(x.abs()));
                    let (cnt, r, rms) = agree(&ours, &theirs);
                    moment = (r, 100.0 * rms / peak);
                    line += &format!(
                        "; moment n {cnt} r {r:.3} RMS {rms:.2} N·m = {:.1} % of PiG peak {peak:.1} N·m",
                        100.0 * rms / peak
                    );
                }
                println!("{line}");
                // Measured: hips and knees 0.00–0.02°, right ankle 1.08° / 2.86°,
                // left ankle 9.35° / 10.74° (trial 4 / 5; docs/validation.md).
                let allowed = if jname == "ankle_l" { 11.3 } else { 3.0 };
                assert!(arms <= allowed, "{f} {jname}: angle RMS {arms:.2}°");
                if s == "L" {
                    let (r, pct) = moment;
                    // Measured: hip r 1.000 / 0.999, 1.8 / 2.0 %; knee 0.996 / 0.983,
                    // 9.8 / 7.7 %; ankle 0.985 / 0.978, 33.1 / 28.8 % of a 5 N·m peak.
                    let (rmin, pmax) = if joint == "ankle" {
                        (0.97, 35.0)
                    } else {
                        (0.95, 10.0)
                    };
                    assert!(
                        r >= rmin && pct <= pmax,
                        "{f} {jname}: moment r {r:.3}, {pct:.1} %"
                    );
                }
            }
        }
    }
    // Measured: 0.00 mm for all six.
    assert!(worst < 0.05, "a joint centre is {worst:.3} mm from Nexus's");
}
