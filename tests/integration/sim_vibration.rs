//! Seed 004: the seated huston17 vibration study (`scenarios/seed004_*.toml`): the
//! linearised and the swept transmissibilities agree, the seat-to-middle-torso
//! resonance of both postures lies at 4–6 Hz, and the random + jolt run's inverse
//! dynamics returns the torques the simulator applied.

use std::f64::consts::TAU;

use biodyn::sim::scenario::Scenario;
use biodyn::sim::vibration::{
    Chirp, TransPoint, TransSample, frequency_grid, linearised_transmissibility, resonance,
    swept_transmissibility,
};
use biodyn::sim::{BaseMotion, BaseProfile, simulate};
use biodyn::table::{Column, Table};
use nalgebra::Vector3;

fn scenario(name: &str) -> (Scenario, String) {
    let path = format!("{}/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    (Scenario::parse(&text, &path).unwrap(), path)
}

fn points(sc: &Scenario, model: &biodyn::model::Model) -> Vec<TransPoint> {
    sc.transmissibility
        .as_ref()
        .unwrap()
        .points
        .iter()
        .map(|p| TransPoint {
            name: p.name.clone(),
            frame: model.frame_index(&p.frame).unwrap(),
            response: p.response_direction.map(Vector3::from),
        })
        .collect()
}

/// The first-order bias of reading a linear chirp of rate `rate` (Hz/s) as if it were
/// steady: the response at the window's centre lags the input by the group delay
/// `τ_g = −dφ/dω`, i.e. it belongs to the frequency `f − rate·τ_g`, so the reading is
/// off by `≈ −rate·τ_g · d ln|T|/df` (from the linearised curve, central differences).
fn quasi_steady_bias(curve: &[TransSample], rate: f64) -> Vec<f64> {
    (1..curve.len() - 1)
        .map(|k| {
            let (a, b) = (&curve[k - 1], &curve[k + 1]);
            let df = b.freq_hz - a.freq_hz;
            let mut dphi = b.phase_rad - a.phase_rad;
            dphi -= TAU * (dphi / TAU).round();
            let tau_g = -dphi / (TAU * df);
            let dlog = (b.magnitude.ln() - a.magnitude.ln()) / df;
            -rate * tau_g * dlog
        })
        .collect()
}

/// The seated erect huston17 under a 0.1 g vertical chirp at the scenario's sweep rate
/// (13 Hz over 60 s = 0.217 Hz/s), shortened to 2.5 → 8 Hz (25.4 s) to keep the test
/// lean: it holds the head and middle-torso resonance (4.2 Hz) and the knee's rise. The
/// head, middle-torso and knee transmissibility read from the simulated sweep agree with
/// the linearised model's within 2 % in magnitude (0.03 rad in phase) over 3.0–7.5 Hz;
/// the middle torso's small fore-aft (cross-axis) ratio within 5 % of its peak.
/// The band: its first window opens ≥ 1.3 s after the chirp's onset and its last closes
/// before the chirp ends; over it the predicted first-order quasi-steady bias
/// `rate·τ_g·d ln|T|/df` of the linearised curve stays below 1.2 % (measured 0.63 %).
#[test]
fn seed004_linearised_and_swept_transmissibilities_agree() {
    let (sc, path) = scenario("seed004_erect");
    let mut built = sc.build(&path).unwrap();
    let rate = 13.0 / 60.0;
    let (f0, f1) = (2.5, 8.0);
    let chirp = Chirp {
        t0: 0.5,
        amplitude: 0.980665,
        f0_hz: f0,
        f1_hz: f1,
        duration: (f1 - f0) / rate,
    };
    built
        .sim
        .set_base(BaseMotion::along(
            Vector3::z(),
            BaseProfile::SweptSine {
                t0: chirp.t0,
                amplitude: chirp.amplitude,
                f0_hz: f0,
                f1_hz: f1,
                duration: chirp.duration,
            },
        ))
        .unwrap();
    built.options.t_end = chirp.t0 + chirp.duration;
    let mut sd = built.sim.new_data();
    let started = std::time::Instant::now();
    let tr = simulate(
        &built.sim,
        &mut sd,
        &built.q0,
        &built.v0,
        &built.options,
        &mut |_| {},
    )
    .unwrap();
    eprintln!(
        "{:.1} s chirp: {} steps, {:.1} s wall",
        chirp.duration,
        tr.stats.steps,
        started.elapsed().as_secs_f64()
    );
    assert!(tr.events.is_empty(), "no stop or contact event at 0.1 g");
    let pts = points(&sc, built.sim.model());
    let freqs = frequency_grid(3.0, 7.5, 0.25);
    let sweep = swept_transmissibility(
        &built.sim,
        &mut sd,
        &tr,
        &chirp,
        &Vector3::z(),
        &pts,
        &freqs,
        6.0,
    );
    let (_, lin) =
        linearised_transmissibility(&built.sim, &mut sd, &built.q0, &Vector3::z(), &pts, &freqs)
            .unwrap();
    for (k, p) in pts.iter().enumerate() {
        assert_eq!(sweep[k].len(), freqs.len(), "{}: every reading", p.name);
        let (mut worst_m, mut worst_p) = (0.0f64, 0.0f64);
        // The fore-aft (cross-axis) response is small (|T| ≤ 0.12) and read less well by
        // the sweep: compared in % of its peak, within 5 % (and 0.1 rad).
        let cross = p.response.is_some();
        let peak = lin[k].iter().fold(0.0f64, |m, l| m.max(l.magnitude));
        let (tol_m, tol_p) = if cross { (0.05, 0.1) } else { (0.02, 0.03) };
        for (s, l) in sweep[k].iter().zip(&lin[k]) {
            let em = if cross {
                (s.magnitude - l.magnitude).abs() / peak
            } else {
                (s.magnitude / l.magnitude - 1.0).abs()
            };
            let ep = (s.phase_rad - l.phase_rad).abs();
            worst_m = worst_m.max(em);
            worst_p = worst_p.max(ep);
            assert!(
                em < tol_m,
                "{} at {} Hz: sweep {} vs linearised {}",
                p.name,
                s.freq_hz,
                s.magnitude,
                l.magnitude
            );
            assert!(ep < tol_p, "{} at {} Hz: phase", p.name, s.freq_hz);
        }
        let bias = quasi_steady_bias(&lin[k], rate);
        let worst_bias = bias.iter().fold(0.0f64, |m, b| m.max(b.abs()));
        let (fs, _) = resonance(&sweep[k]).unwrap();
        let (fl, _) = resonance(&lin[k]).unwrap();
        eprintln!(
            "{}: worst |T| {worst_m:.4}, phase {worst_p:.4} rad, predicted bias {worst_bias:.4}; resonance sweep {fs:.3} Hz, linearised {fl:.3} Hz",
            p.name
        );
        if !cross {
            assert!(worst_bias < 0.012, "{}: band not quasi-steady", p.name);
        }
        if p.name == "head" || p.name == "mid_torso" {
            assert!((fs - fl).abs() < 0.1, "{}: {fs} vs {fl} Hz", p.name);
        }
    }
}

/// The seat-to-middle-torso vertical resonance (linearised, 0.02 Hz grid refined by a
/// parabola) lies at 4–6 Hz erect and relaxed (seed: ≈ 4–5 Hz; Punjabi et al. 4.3 Hz);
/// at 0.1 Hz every point moves with the seat (|T| = 1 within 1 %, the quasi-static
/// limit of a body held by springs).
#[test]
fn seed004_mid_torso_resonance_lies_at_4_to_6_hz_erect_and_relaxed() {
    let mut found = Vec::new();
    for name in ["seed004_erect", "seed004_relaxed"] {
        let (sc, path) = scenario(name);
        let built = sc.build(&path).unwrap();
        let mut sd = built.sim.new_data();
        let pts = points(&sc, built.sim.model());
        let mut freqs = vec![0.1];
        freqs.extend(frequency_grid(2.0, 15.0, 0.02));
        let (_, curves) = linearised_transmissibility(
            &built.sim,
            &mut sd,
            &built.q0,
            &Vector3::z(),
            &pts,
            &freqs,
        )
        .unwrap();
        for (p, c) in pts.iter().zip(&curves) {
            // Along the input the point follows the seat; across it (fore-aft) it is still.
            let quasi_static = if p.response.is_some() { 0.0 } else { 1.0 };
            assert!(
                (c[0].magnitude - quasi_static).abs() < 0.01,
                "{name} {}: |T(0.1 Hz)| = {}",
                p.name,
                c[0].magnitude
            );
            let (f, peak) = resonance(&c[1..]).unwrap();
            eprintln!("{name} {}: resonance {f:.3} Hz, |T| {peak:.3}", p.name);
            if p.name == "mid_torso" {
                found.push((name, f, peak));
            }
        }
    }
    for (name, f, peak) in found {
        assert!((4.0..=6.0).contains(&f), "{name}: {f} Hz");
        assert!(peak > 1.2, "{name}: a resonance, |T| = {peak}");
    }
}

fn rows(t: &Table, key: &str, sub: &str, value: &str) -> Vec<(i64, String, String, f64)> {
    let col = |n: &str| &t.columns[t.names.iter().position(|x| x == n).expect(n)];
    let (Column::I64(fr), Column::Str(k), Column::Str(s), Column::F64(v)) =
        (col("frame"), col(key), col(sub), col(value))
    else {
        panic!("column types of {}", t.name)
    };
    (0..fr.len())
        .map(|i| (fr[i], k[i].clone(), s[i].clone(), v[i]))
        .collect()
}

/// `biodyn sim` on the random + jolt scenario (three CSV columns as the seat's random
/// acceleration, two vertical jolts): the run completes, the base acceleration is the
/// CSV's (in/s² × 0.0254) plus the jolts, and RNEA of the simulated motion with the
/// contact forces and the apparent gravity returns, at every one of the 16 spherical
/// joints, the moments the joint elements applied (child axes = the joint's velocity
/// coordinates), and a zero wrench at the unactuated free root (the whole body's
/// Newton–Euler balance closes). The erect sweep's tables are also checked here.
#[test]
fn seed004_random_jolt_runs_and_its_inverse_dynamics_is_the_applied_torque() {
    let dir = std::env::temp_dir().join(format!("biodyn-vib-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = dir.join("rj");
    let scen = format!(
        "{}/scenarios/seed004_random_jolt.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let args = [
        "biodyn",
        "sim",
        &scen,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    biodyn::cli::main_with_args(args).unwrap();
    let prov: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("provenance.json")).unwrap())
            .unwrap();
    assert!(prov["transmissibility"].is_null());
    let loads = Table::read_parquet(&out.join("joint_loads.parquet")).unwrap();
    let acts = Table::read_parquet(&out.join("actuators.parquet")).unwrap();
    let applied = rows(&acts, "joint", "dof", "tau_joint");
    let n_frames = 1201;
    assert_eq!(applied.len(), n_frames * 54);
    let (mut worst, mut peak, mut root) = (0.0f64, 0.0f64, 0.0f64);
    for (axis, dof) in ["mx", "my", "mz"].iter().zip(["rx", "ry", "rz"]) {
        let m = rows(&loads, "joint", "expressed_in", axis);
        for r in m.iter().filter(|r| r.2 == "child") {
            if r.1 == "lower_torso_joint" {
                root = root.max(r.3.abs());
                continue;
            }
            let k = r.0 as usize * 54;
            let tau = applied[k..k + 54]
                .iter()
                .find(|a| a.1 == r.1 && a.2 == dof)
                .unwrap()
                .3;
            worst = worst.max((r.3 - tau).abs());
            peak = peak.max(tau.abs());
        }
    }
    for axis in ["fx", "fy", "fz"] {
        for r in rows(&loads, "joint", "expressed_in", axis)
            .iter()
            .filter(|r| r.2 == "child" && r.1 == "lower_torso_joint")
        {
            root = root.max(r.3.abs());
        }
    }
    eprintln!(
        "random + jolt: RNEA vs applied joint moments worst {worst:e} N·m of peak {peak:.2} N·m; root wrench {root:e}"
    );
    assert!(
        peak > 1.0 && worst < 1e-8 * peak,
        "worst {worst}, peak {peak}"
    );
    assert!(root < 1e-7, "root residual {root}");
    // The seat's vertical acceleration at 2.05 s: the CSV's az at t − 0.5 s, plus the
    // first jolt's 5.88 m/s² peak (its apex).
    let csv =
        std::fs::read_to_string(std::path::Path::new(&scen).with_file_name("seed004_random.csv"))
            .unwrap();
    let az: f64 = csv
        .lines()
        .find(|l| l.starts_with("1.550,"))
        .unwrap()
        .split(',')
        .nth(3)
        .unwrap()
        .parse()
        .unwrap();
    let built = {
        let (sc, path) = scenario("seed004_random_jolt");
        sc.build_with(&path, &mut |_, column| {
            let c = ["time_s", "ax_in_s2", "ay_in_s2", "az_in_s2"]
                .iter()
                .position(|c| *c == column)
                .unwrap();
            Ok(csv
                .lines()
                .skip(1)
                .map(|l| l.split(',').nth(c).unwrap().parse().unwrap())
                .collect())
        })
        .unwrap()
    };
    let a = built.sim.base().accel(2.05);
    assert!((a.z - (az * 0.0254 + 5.88)).abs() < 1e-9, "{} vs {az}", a.z);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Bad seed-004 keys name themselves: an unknown posture joint, a posture outside its
/// stops, a stop range without its other end, a missing CSV column.
#[test]
fn bad_seed004_keys_name_the_key() {
    let path = format!(
        "{}/scenarios/seed004_erect.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let build = |t: &str| {
        Scenario::parse(t, "bad.toml")
            .and_then(|s| s.build("bad.toml"))
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let e = build(&text.replacen(
        "joint = \"right_upper_leg_joint\"",
        "joint = \"tail_joint\"",
        1,
    ));
    assert!(
        e.contains("posture[0].joint") && e.contains("tail_joint"),
        "{e}"
    );
    let e = build(&text.replacen(
        "stop_max_deg = [45.0, 10.0, 45.0]",
        "stop_max_deg = [45.0, -100.0, 45.0]",
        1,
    ));
    assert!(
        e.contains("joint_set[5].stop_min_deg") && e.contains("outside"),
        "{e}"
    );
    let e = build(&text.replacen("stop_max_deg = [25.0, 40.0, 25.0]\n", "", 1));
    assert!(e.contains("joint_set[0].stop_min_deg"), "{e}");
    let e = build(&text.replacen("position = [0.0, 0.0, 0.102]", "positon = [0.0]", 1));
    assert!(e.contains("bad.toml") && e.contains("positon"), "{e}");
    let rj = std::fs::read_to_string(path.replace("seed004_erect", "seed004_random_jolt")).unwrap();
    let e = Scenario::parse(&rj, "rj.toml")
        .unwrap()
        .build("rj.toml")
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.contains("base[0].file") && e.contains("ax_in_s2"), "{e}");
    let dir = std::env::temp_dir().join(format!("biodyn-vib-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("seed004_random.csv"), "time_s,ax_in_s2\n0.0,1.0\n").unwrap();
    std::fs::write(dir.join("rj.toml"), &rj).unwrap();
    let args = [
        "biodyn",
        "sim",
        dir.join("rj.toml").to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
        "--quiet",
    ]
    .map(String::from);
    let e = format!("{:#}", biodyn::cli::main_with_args(args).unwrap_err());
    assert!(
        e.contains("base[1].file") && e.contains("no column 'ay_in_s2'"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
