//! Real-data inverse-dynamics validation (docs/validation.md, "Inverse dynamics").
//!
//! EXPLORATION VERSION (to be replaced).

use std::path::{Path, PathBuf};
use std::time::Instant;

use biodyn::forceplate::PlateOptions;
use biodyn::io::mot::read_mot;
use biodyn::io::read_trial;
use biodyn::pipeline::runner::{RunOptions, plan, run};
use biodyn::table::{Column, Table};
use nalgebra::Vector3;

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("biodyn-valid-{tag}-{}", std::process::id()));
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

fn strs<'t>(t: &'t Table, name: &str) -> &'t [String] {
    match col(t, name) {
        Column::Str(v) => v,
        _ => panic!("{name} is not a text column"),
    }
}

fn i64s<'t>(t: &'t Table, name: &str) -> &'t [i64] {
    match col(t, name) {
        Column::I64(v) => v,
        _ => panic!("{name} is not an integer column"),
    }
}

/// One component of a joint load by frame: `(time_s, value)` per frame index.
fn load_series(t: &Table, joint: &str, axes: &str, comp: &str) -> Vec<(f64, f64)> {
    let (frame, time) = (i64s(t, "frame"), f64s(t, "time_s"));
    let (j, e, v) = (strs(t, "joint"), strs(t, "expressed_in"), f64s(t, comp));
    let n = frame.iter().copied().max().unwrap_or(-1) + 1;
    let mut out = vec![(f64::NAN, f64::NAN); n as usize];
    for i in 0..frame.len() {
        if j[i] == joint && e[i] == axes {
            out[frame[i] as usize] = (time[i], v[i]);
        }
    }
    out
}

/// Agreement of `a` (biodyn) with `b` (reference) over the frames where both are finite.
#[derive(Debug, Clone, Copy)]
struct Agreement {
    n: usize,
    r: f64,
    rms: f64,
    a_max: f64,
    a_min: f64,
    b_max: f64,
    b_min: f64,
}

fn agreement(a: &[f64], b: &[f64]) -> Agreement {
    let pairs: Vec<(f64, f64)> = a
        .iter()
        .zip(b)
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(x, y)| (*x, *y))
        .collect();
    let n = pairs.len();
    let nf = n as f64;
    let (ma, mb) = (
        pairs.iter().map(|p| p.0).sum::<f64>() / nf,
        pairs.iter().map(|p| p.1).sum::<f64>() / nf,
    );
    let (mut sab, mut saa, mut sbb, mut sd) = (0.0, 0.0, 0.0, 0.0);
    for (x, y) in &pairs {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
        sd += (x - y) * (x - y);
    }
    let fold =
        |it: &mut dyn Iterator<Item = f64>, f: fn(f64, f64) -> f64, init: f64| it.fold(init, f);
    Agreement {
        n,
        r: sab / (saa * sbb).sqrt(),
        rms: (sd / nf).sqrt(),
        a_max: fold(&mut pairs.iter().map(|p| p.0), f64::max, f64::NEG_INFINITY),
        a_min: fold(&mut pairs.iter().map(|p| p.0), f64::min, f64::INFINITY),
        b_max: fold(&mut pairs.iter().map(|p| p.1), f64::max, f64::NEG_INFINITY),
        b_min: fold(&mut pairs.iter().map(|p| p.1), f64::min, f64::INFINITY),
    }
}

fn run_session(dir: &Path, out: &Path) {
    let p = plan(dir, Some(out)).unwrap_or_else(|e| panic!("plan: {e}"));
    let rep = run(
        &p,
        &RunOptions {
            jobs: 2,
            progress: false,
        },
    )
    .unwrap_or_else(|e| panic!("run: {e}"));
    for t in &rep.trials {
        assert!(t.result.is_ok(), "{}: {:?}", t.name, t.result);
        for n in &t.notes {
            println!("  {}: {n}", t.name);
        }
    }
}

const VAILA_MASS: f64 = 14.5;

fn vaila_session(shared: &Path, tag: &str, pipe_extra: &[(&str, &str)]) -> PathBuf {
    let dir = tmpdir(tag);
    let v = shared.join("data/real/vaila-sit-to-stand");
    let mut s = format!(
        "pipeline = \"pipe.toml\"\n[subject]\nid = \"LC05\"\nmass_kg = {VAILA_MASS}\nheight_m = 1.03\nsex = \"female\"\n[model]\nname = \"sts13pig\"\n"
    );
    for t in ["sts_trial4_LC05.c3d", "sts_trial5_LC05.c3d"] {
        s += &format!(
            "[[trial]]\nfile = \"{}\"\ncondition = \"sts\"\n",
            v.join(t).display()
        );
    }
    s += "[[plate]]\nnumber = 3\nbody = \"foot_l\"\n";
    std::fs::write(dir.join("session.toml"), s).unwrap();
    let mut pipe =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("pipelines/sts.toml"))
            .unwrap()
            .replace("name = \"sts\"", "name = \"sts-vaila\"")
            .replace("markers = \"static\"", "markers = \"motion\"")
            .replace("segment_lengths = false", "segment_lengths = true");
    for (a, b) in pipe_extra {
        pipe = pipe.replace(a, b);
    }
    std::fs::write(dir.join("pipe.toml"), pipe).unwrap();
    dir
}

#[test]
fn explore_vaila() {
    let Some(shared) = crate::util::shared_dir() else {
        return;
    };
    let t0 = Instant::now();
    for (tag, extra) in [
        ("vaila", vec![]),
        ("vaila-anchor", vec![("anchor = false", "anchor = true")]),
    ] {
        println!("=== {tag}");
        let dir = vaila_session(&shared, tag, &extra);
        let out = dir.join("out");
        run_session(&dir, &out);
        for trial in ["sts_trial4_LC05", "sts_trial5_LC05"] {
            let t = Table::read_parquet(&out.join(trial).join("joint_loads.parquet")).unwrap();
            let rec = read_trial(
                shared
                    .join("data/real/vaila-sit-to-stand")
                    .join(format!("{trial}.c3d")),
            )
            .unwrap();
            let mo = &rec.model_outputs;
            // direct ankle
            let w = rec
                .plate_wrenches_at_frames(2, &PlateOptions::default())
                .unwrap();
            let ajc = rec.markers.index("LAJC").expect("LAJC");
            let (la, ra) = (
                rec.markers.index("LASI").unwrap(),
                rec.markers.index("RASI").unwrap(),
            );
            let n = rec.markers.n_frames;
            let mut direct = vec![f64::NAN; n];
            for k in 0..n.min(w.len()) {
                let (Some(a), Some(l), Some(r)) = (
                    rec.markers.get(k, ajc),
                    rec.markers.get(k, la),
                    rec.markers.get(k, ra),
                ) else {
                    continue;
                };
                let mut e = l - r;
                e.z = 0.0;
                let e = e.normalize();
                let m_about = w.moment[k] + (w.centre - a).cross(&w.force[k]);
                direct[k] = -m_about.dot(&e);
            }
            println!(
                "{trial}: frames {n}, first_frame {}, units of LAnkleMoment {:?}",
                rec.first_frame,
                mo.index("LAnkleMoment").map(|i| mo.units[i].clone())
            );
            for (pig, joint) in [
                ("LHipMoment", "hip_l"),
                ("LKneeMoment", "knee_l"),
                ("LAnkleMoment", "ankle_l"),
            ] {
                let i = mo.index(pig).unwrap();
                for c in 0..3 {
                    let p: Vec<f64> = (0..n)
                        .map(|k| mo.get(k, i).map(|v| v[c] / 1000.0).unwrap_or(f64::NAN))
                        .collect();
                    let mut line = format!("  {pig}[{c}] (N·m/kg?): ");
                    for axes in ["lab", "parent", "child"] {
                        for comp in ["mx", "my", "mz"] {
                            let b: Vec<f64> = load_series(&t, joint, axes, comp)
                                .iter()
                                .map(|x| x.1)
                                .collect();
                            let g = agreement(&b, &p);
                            line += &format!("{axes}.{comp} r={:+.2} ", g.r);
                        }
                    }
                    println!("{line}");
                    if c == 0 {
                        for (axes, comp) in [("child", "my"), ("parent", "my")] {
                            let b: Vec<f64> = load_series(&t, joint, axes, comp)
                                .iter()
                                .map(|x| x.1)
                                .collect();
                            let g = agreement(&b, &p);
                            println!(
                                "    vs {axes}.{comp}: r {:+.3}, biodyn {:.2}..{:.2} N·m, PiG {:.3}..{:.3}; ratio of ranges {:.2}",
                                g.r,
                                g.a_min,
                                g.a_max,
                                g.b_min,
                                g.b_max,
                                (g.a_max - g.a_min) / (g.b_max - g.b_min)
                            );
                        }
                        if pig == "LAnkleMoment" {
                            let g = agreement(&direct, &p);
                            println!(
                                "    direct quasi-static ankle vs PiG: r {:+.3}, direct {:.2}..{:.2} N·m, ratio {:.2}",
                                g.r,
                                g.a_min,
                                g.a_max,
                                (g.a_max - g.a_min) / (g.b_max - g.b_min)
                            );
                            let b: Vec<f64> = load_series(&t, joint, "child", "my")
                                .iter()
                                .map(|x| x.1)
                                .collect();
                            let g = agreement(&b, &direct);
                            println!(
                                "    biodyn child.my vs direct: r {:+.3}, rms {:.2}",
                                g.r, g.rms
                            );
                        }
                    }
                }
            }
            let _ = Vector3::<f64>::zeros();
        }
    }
    println!("vaila exploration took {:.1} s", t0.elapsed().as_secs_f64());
}

const OS_WEIGHTS: &str = "[markers]\nweights = { \"Sternum\" = 1.0, \"R.Acromium\" = 0.5, \"L.Acromium\" = 0.5, \"Top.Head\" = 0.1, \"R.ASIS\" = 10.0, \"L.ASIS\" = 10.0, \"V.Sacral\" = 10.0, \"R.Heel\" = 10.0, \"L.Heel\" = 10.0, \"R.Toe.Tip\" = 10.0, \"L.Toe.Tip\" = 10.0, \"R.Bicep\" = 0.0, \"L.Bicep\" = 0.0, \"R.Elbow\" = 0.0, \"L.Elbow\" = 0.0, \"R.Wrist.Med\" = 0.0, \"L.Wrist.Med\" = 0.0, \"R.Wrist.Lat\" = 0.0, \"L.Wrist.Lat\" = 0.0, \"R.Temple\" = 0.0, \"L.Temple\" = 0.0 }\n";

fn opensim_session(
    shared: &Path,
    tag: &str,
    calib: &str,
    force_cut: &str,
    marker_cut: &str,
) -> PathBuf {
    let weighted = tag.contains("-w");
    let dir = tmpdir(tag);
    let e = shared.join("data/real/opensim-models/ExperimentalData");
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/sts13_subject01.toml");
    let mut s = String::from("pipeline = \"pipe.toml\"\n");
    if calib == "static" {
        s += &format!(
            "static = \"{}\"\n",
            e.join("subject01_static.trc").display()
        );
    }
    s += &format!(
        "[subject]\nid = \"subject01\"\nmass_kg = 72.6\nheight_m = 1.8034\nsex = \"male\"\n[lab]\nup_axis = \"+y\"\n[model]\nname = \"{}\"\n",
        model.display()
    );
    if weighted {
        s += OS_WEIGHTS;
    }
    s += &format!(
        "[[trial]]\nfile = \"{}\"\ncondition = \"walk\"\nforces = \"{}\"\n",
        e.join("subject01_walk1.trc").display(),
        e.join("subject01_walk1_grf.mot").display()
    );
    s += "[[plate]]\nnumber = 1\nbody = \"foot_r\"\n[[plate]]\nnumber = 2\nbody = \"foot_l\"\n";
    std::fs::write(dir.join("session.toml"), s).unwrap();
    let pipe = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("pipelines/gait.toml"),
    )
    .unwrap()
    .replace("markers = \"static\"", &format!("markers = \"{calib}\""))
    .replace("[forces]\n# Low-pass of the plate forces and moments: the same cut-off as the markers keeps\n# motion and loads in the same band.\ncutoff_hz = 6.0", &format!("[forces]\ncutoff_hz = {force_cut}"))
    .replace("filter = \"markers\"", &format!("filter = \"{marker_cut}\""));
    std::fs::write(dir.join("pipe.toml"), pipe).unwrap();
    dir
}

#[test]
fn explore_opensim() {
    let Some(shared) = crate::util::shared_dir() else {
        return;
    };
    let refp = shared
        .join("data/real/opensim-models/Gait2354_Simbody/OutputReference/inverse_dynamics.sto");
    let r = read_mot(&refp).unwrap();
    for (calib, fc, filt) in [
        ("none", "6.0", "markers"),
        ("static", "6.0", "markers"),
        ("motion", "6.0", "markers"),
        ("none", "0.0", "coordinates"),
        ("static", "0.0", "coordinates"),
        ("motion", "0.0", "coordinates"),
    ] {
        let tag = format!("os-w-{calib}-{fc}-{filt}");
        println!("=== {tag}");
        let dir = opensim_session(&shared, &tag, calib, fc, filt);
        let out = dir.join("out");
        run_session(&dir, &out);
        let t =
            Table::read_parquet(&out.join("subject01_walk1").join("joint_loads.parquet")).unwrap();
        let summary = std::fs::read_to_string(out.join("subject01_walk1/summary.json")).unwrap();
        let sj: serde_json::Value = serde_json::from_str(&summary).unwrap();
        println!(
            "  fit rms {} residual {}",
            sj["fit"]["rms_error_m"], sj["residual"]
        );
        for (os, joint) in [
            ("hip_flexion_r_moment", "hip_r"),
            ("knee_angle_r_moment", "knee_r"),
            ("ankle_angle_r_moment", "ankle_r"),
            ("hip_flexion_l_moment", "hip_l"),
            ("knee_angle_l_moment", "knee_l"),
            ("ankle_angle_l_moment", "ankle_l"),
        ] {
            let refv = r.column(os).unwrap();
            let mut line = format!("  {os:22}");
            for axes in ["lab", "parent", "child"] {
                for comp in ["mx", "my", "mz"] {
                    let s = load_series(&t, joint, axes, comp);
                    // match times
                    let b: Vec<f64> = r
                        .time
                        .iter()
                        .map(|&tt| {
                            s.iter()
                                .find(|(ts, _)| (ts - tt).abs() < 2e-3)
                                .map(|x| x.1)
                                .unwrap_or(f64::NAN)
                        })
                        .collect();
                    let g = agreement(&b, refv);
                    if axes == "child" && comp == "my" || axes == "parent" && comp == "my" {
                        let neg: Vec<f64> = b.iter().map(|x| -x).collect();
                        let g2 = agreement(&neg, refv);
                        line += &format!(
                            "[{axes}.{comp}: n {} r {:+.3} rms(-my) {:.1} -my {:.1}..{:.1} os {:.1}..{:.1}] ",
                            g.n, g.r, g2.rms, g2.a_min, g2.a_max, g2.b_min, g2.b_max
                        );
                    } else {
                        line += &format!("{axes}.{comp} {:+.2} ", g.r);
                    }
                }
            }
            println!("{line}");
        }
    }
}

#[test]
fn explore_opensim_series() {
    let Some(shared) = crate::util::shared_dir() else {
        return;
    };
    let refp = shared
        .join("data/real/opensim-models/Gait2354_Simbody/OutputReference/inverse_dynamics.sto");
    let r = read_mot(&refp).unwrap();
    let g =
        read_mot(shared.join("data/real/opensim-models/ExperimentalData/subject01_walk1_grf.mot"))
            .unwrap();
    let dir = opensim_session(&shared, "series", "none", "0.0", "coordinates");
    let out = dir.join("out");
    run_session(&dir, &out);
    let t = Table::read_parquet(&out.join("subject01_walk1").join("joint_loads.parquet")).unwrap();
    let names = [
        "hip_flexion_r_moment",
        "knee_angle_r_moment",
        "ankle_angle_r_moment",
        "hip_flexion_l_moment",
        "knee_angle_l_moment",
        "ankle_angle_l_moment",
    ];
    let joints = ["hip_r", "knee_r", "ankle_r", "hip_l", "knee_l", "ankle_l"];
    let series: Vec<Vec<(f64, f64)>> = joints
        .iter()
        .map(|j| load_series(&t, j, "child", "my"))
        .collect();
    println!("time  FyR FyL | hipR os/bd kneeR ankR | hipL kneeL ankL");
    for (i, &tt) in r.time.iter().enumerate() {
        let gi = g
            .time
            .iter()
            .position(|&x| (x - tt).abs() < 1e-3)
            .unwrap_or(0);
        let mut line = format!(
            "{tt:.3} {:4.0} {:4.0} |",
            g.column("ground_force_vy").unwrap()[gi],
            g.column("1_ground_force_vy").unwrap()[gi]
        );
        for (c, s) in names.iter().zip(&series) {
            let b = s
                .iter()
                .find(|(ts, _)| (ts - tt).abs() < 2e-3)
                .map(|x| -x.1)
                .unwrap_or(f64::NAN);
            line += &format!(" {:6.1}/{:6.1}", r.column(c).unwrap()[i], b);
        }
        println!("{line}");
    }
}

#[test]
fn explore_opensim_axis_scan() {
    let Some(shared) = crate::util::shared_dir() else {
        return;
    };
    let refp = shared
        .join("data/real/opensim-models/Gait2354_Simbody/OutputReference/inverse_dynamics.sto");
    let r = read_mot(&refp).unwrap();
    for (tag, calib) in [("scan-none", "none"), ("scan-w-static", "static")] {
        let dir = opensim_session(&shared, tag, calib, "0.0", "coordinates");
        let out = dir.join("out");
        run_session(&dir, &out);
        let t =
            Table::read_parquet(&out.join("subject01_walk1").join("joint_loads.parquet")).unwrap();
        println!("=== {tag}");
        for (os, joint) in [
            ("hip_flexion_r_moment", "hip_r"),
            ("knee_angle_r_moment", "knee_r"),
            ("hip_flexion_l_moment", "hip_l"),
            ("knee_angle_l_moment", "knee_l"),
        ] {
            let refv = r.column(os).unwrap();
            let pick = |comp: &str| -> Vec<f64> {
                let s = load_series(&t, joint, "lab", comp);
                r.time
                    .iter()
                    .map(|&tt| {
                        s.iter()
                            .find(|(ts, _)| (ts - tt).abs() < 2e-3)
                            .map(|x| x.1)
                            .unwrap_or(f64::NAN)
                    })
                    .collect()
            };
            let (mx, my) = (pick("mx"), pick("my"));
            let mut line = format!("  {os:22}");
            for deg in (-40..=40).step_by(10) {
                let ph = (deg as f64).to_radians();
                let v: Vec<f64> = mx
                    .iter()
                    .zip(&my)
                    .map(|(a, b)| -(b * ph.cos() + a * ph.sin()))
                    .collect();
                let g = agreement(&v, refv);
                line += &format!(" {deg:+}°: {:.3}/{:.1}", g.r, g.rms);
            }
            println!("{line}");
        }
    }
}

fn rot(axis: Vector3<f64>, deg: f64) -> nalgebra::Matrix3<f64> {
    *nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), deg.to_radians()).matrix()
}

#[test]
fn explore_opensim_axes() {
    let Some(shared) = crate::util::shared_dir() else {
        return;
    };
    let base = shared.join("data/real/opensim-models/Gait2354_Simbody/OutputReference");
    let r = read_mot(base.join("inverse_dynamics.sto")).unwrap();
    let ik = read_mot(base.join("subject01_walk1_ik.mot")).unwrap();
    let c = |n: &str| ik.column(n).unwrap();
    let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
    let to_bd = nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0);
    // axes per frame: hip_r knee_r ankle_r hip_l knee_l ankle_l
    let mut axes: Vec<[Vector3<f64>; 6]> = Vec::new();
    for k in 0..ik.time.len() {
        let rp = rot(z, c("pelvis_tilt")[k]) * rot(x, c("pelvis_list")[k]) * rot(y, c("pelvis_rotation")[k]);
        let mut a = [Vector3::zeros(); 6];
        for (i, s, sg) in [(0, "r", 1.0), (3, "l", -1.0)] {
            let rh = rot(z, c(&format!("hip_flexion_{s}"))[k]) * rot(sg * x, c(&format!("hip_adduction_{s}"))[k]) * rot(sg * y, c(&format!("hip_rotation_{s}"))[k]);
            let rf = rp * rh;
            let rt = rf * rot(z, c(&format!("knee_angle_{s}"))[k]);
            a[i] = to_bd * (rp * z);
            a[i + 1] = to_bd * (rf * z);
            a[i + 2] = to_bd * (rt * Vector3::new(-0.10501355 * sg, -0.17402245 * sg, 0.97912632).normalize());
        }
        axes.push(a);
    }
    for (tag, calib) in [("ax-none", "none"), ("ax-w-none", "none"), ("ax-w-static", "static"), ("ax-w-motion", "motion")] {
        let dir = opensim_session(&shared, tag, calib, "0.0", "coordinates");
        let out = dir.join("out");
        run_session(&dir, &out);
        let t = Table::read_parquet(&out.join("subject01_walk1").join("joint_loads.parquet")).unwrap();
        println!("=== {tag}");
        for (i, (os, joint)) in [
            ("hip_flexion_r_moment", "hip_r"),
            ("knee_angle_r_moment", "knee_r"),
            ("ankle_angle_r_moment", "ankle_r"),
            ("hip_flexion_l_moment", "hip_l"),
            ("knee_angle_l_moment", "knee_l"),
            ("ankle_angle_l_moment", "ankle_l"),
        ].iter().enumerate() {
            let refv = r.column(os).unwrap();
            let pick = |axes_: &str, comp: &str| -> Vec<f64> {
                let s = load_series(&t, joint, axes_, comp);
                r.time.iter().map(|&tt| s.iter().find(|(ts, _)| (ts - tt).abs() < 2e-3).map(|x| x.1).unwrap_or(f64::NAN)).collect()
            };
            let (mx, my, mz) = (pick("lab", "mx"), pick("lab", "my"), pick("lab", "mz"));
            let proj: Vec<f64> = (0..r.time.len()).map(|k| {
                let kk = ik.time.iter().position(|&tt| (tt - r.time[k]).abs() < 2e-3).unwrap();
                Vector3::new(mx[k], my[k], mz[k]).dot(&axes[kk][i])
            }).collect();
            let own: Vec<f64> = pick("child", "my").iter().map(|v| -v).collect();
            let g1 = agreement(&own, refv);
            let g2 = agreement(&proj, refv);
            let horiz = |v: Vector3<f64>| (v.x.atan2(-v.y)).to_degrees();
            let ang: Vec<f64> = axes.iter().map(|a| horiz(a[i])).collect();
            println!("  {os:22} own -my child: r {:.3} rms {:5.1} | on OpenSim axis: r {:.3} rms {:5.1} | OS axis yaw {:.0}..{:.0}°", g1.r, g1.rms, g2.r, g2.rms,
                ang.iter().cloned().fold(f64::INFINITY, f64::min), ang.iter().cloned().fold(f64::NEG_INFINITY, f64::max));
        }
    }
}

fn world_rot_from_loads(t: &Table, joint: &str) -> Vec<Option<nalgebra::Matrix3<f64>>> {
    let g = |axes: &str, c: &str| load_series(t, joint, axes, c);
    let (lf, ln) = ([g("lab", "fx"), g("lab", "fy"), g("lab", "fz")], [g("lab", "mx"), g("lab", "my"), g("lab", "mz")]);
    let (cf, cn) = ([g("child", "fx"), g("child", "fy"), g("child", "fz")], [g("child", "mx"), g("child", "my"), g("child", "mz")]);
    (0..lf[0].len()).map(|k| {
        let v = |s: &[Vec<(f64, f64)>; 3]| Vector3::new(s[0][k].1, s[1][k].1, s[2][k].1);
        let triad = |a: Vector3<f64>, b: Vector3<f64>| {
            let e1 = a.normalize();
            let e2 = a.cross(&b).normalize();
            let e3 = e1.cross(&e2);
            nalgebra::Matrix3::from_columns(&[e1, e2, e3])
        };
        let (tl, tc) = (triad(v(&lf), v(&ln)), triad(v(&cf), v(&cn)));
        let r = tl * tc.transpose();
        r.iter().all(|x| x.is_finite()).then_some(r)
    }).collect()
}

#[test]
fn explore_opensim_shank() {
    let Some(shared) = crate::util::shared_dir() else {
        return;
    };
    let base = shared.join("data/real/opensim-models/Gait2354_Simbody/OutputReference");
    let ik = read_mot(base.join("subject01_walk1_ik.mot")).unwrap();
    let c = |n: &str| ik.column(n).unwrap();
    let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
    let to_bd = nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0);
    let dir = opensim_session(&shared, "shank", "none", "0.0", "coordinates");
    let out = dir.join("out");
    run_session(&dir, &out);
    let t = Table::read_parquet(&out.join("subject01_walk1").join("joint_loads.parquet")).unwrap();
    let incl = |v: Vector3<f64>| v.x.atan2(v.z).to_degrees();
    for (s, sg) in [("r", 1.0), ("l", -1.0)] {
        let rs = world_rot_from_loads(&t, &format!("knee_{s}"));
        let rth = world_rot_from_loads(&t, &format!("hip_{s}"));
        let mut d_sh = vec![]; let mut d_th = vec![];
        for k in 0..ik.time.len() {
            let rp = rot(z, c("pelvis_tilt")[k]) * rot(x, c("pelvis_list")[k]) * rot(y, c("pelvis_rotation")[k]);
            let rf = rp * rot(z, c(&format!("hip_flexion_{s}"))[k]) * rot(sg * x, c(&format!("hip_adduction_{s}"))[k]) * rot(sg * y, c(&format!("hip_rotation_{s}"))[k]);
            let rt = rf * rot(z, c(&format!("knee_angle_{s}"))[k]);
            let frame = (ik.time[k] * 60.0).round() as usize;
            if let (Some(r1), Some(r2)) = (rs[frame], rth[frame]) {
                let a = incl(r1 * z) - incl(to_bd * (rt * y));
                let b = incl(r2 * z) - incl(to_bd * (rf * y));
                d_sh.push(a); d_th.push(b);
                if k % 6 == 0 { println!("{s} t {:.2}: shank incl biodyn {:6.1} os {:6.1} | thigh {:6.1} os {:6.1}", ik.time[k], incl(r1*z), incl(to_bd*(rt*y)), incl(r2*z), incl(to_bd*(rf*y))); }
            }
        }
        let m = |v: &Vec<f64>| v.iter().sum::<f64>() / v.len() as f64;
        println!("side {s}: mean shank inclination diff {:.1}°, thigh {:.1}°", m(&d_sh), m(&d_th));
    }
}
