//! Issue 14's measurement: how well the session pipeline's filtering recovers the joint
//! moments of biodyn's synthetic sit-to-stand, slow and fast, noise-free and noisy, for
//! several filtering schemes (docs/methods/signal.md §7 holds the numbers).
//!
//! `cargo run --release --example sts_filter_study -- [SCHEME ...]`
//!
//! Each trial is generated in memory (`synth::generate`: 75 kg, 1.75 m male, seeds
//! 1–3, rise 2.7 s slow, 1.25 s and 1.1 s fast, 0 and 1.5 mm marker noise), written to
//! C3D bytes and read back, and run through the pipeline (`solve_prepared`) with the
//! generator's own model (calibration "none", so only the filtering differs). Printed
//! per scheme and case: the RMS of the 3-D moment error as % of the joint's peak, and
//! the relative error of the peak, for hip, knee, ankle (left) and lumbar (sacrum),
//! and the RMS root residual force (N).
//!
//! Schemes (`NAME` or `NAME:ARG`):
//! * `bw:FC` — markers and plates low-passed at FC Hz (the shipped pipeline's filter);
//! * `auto` — markers and plates at the markers' residual-analysis cut-off;
//! * `gcv` — markers smoothed by the GCV spline (per coordinate), plates unfiltered;
//! * `post:FIN:FOUT` — markers and plates at FIN Hz, then every generalised force and
//!   the residual low-passed at FOUT Hz after inverse dynamics (Edwards et al. 2011);
//! * `gcvband` — markers GCV, plates the spline at the markers' median GCV cut-off;
//! * `gcv:K` — markers GCV with λ × K, plates unfiltered;
//! * `gcvpipe:FP` — the pipeline's `cutoff_hz = "gcv"` for markers, plates at FP Hz
//!   (`gcvpipe:20` is the `sts` default since issue 14);
//! * `fuse:FX[:FP]` — `gcvpipe:FP` (FP default 20) with the plate-informed COM
//!   acceleration above FX Hz (`[forces] com_fusion_hz`, `pipeline::com_fusion`);
//! * `gcvq:FP` — the GCV spline on the joint coordinates after IK, plates at FP Hz;
//! * `postauto:FIN` — ID at FIN Hz, each generalised force at its own residual-analysis
//!   cut-off;
//! * `pipeline` — the built-in `sts` pipeline as it is (with calibration "none").
//!
//! Environment: `SEEDS=1,2` (default 1,2,3); `VERBOSE=1` prints the GCV cut-offs, the
//! output cut-offs and where the root residual peaks; `DUMP=RISE_S` prints the fast
//! trial's COP, plate loads and ankle moment; `SCAN=1` scans fast designs (variables
//! `RISE`, `F`, `RHO`, `BETA`, `ARM`, `DU`, `GAM`, `PW`, `USO`, `SCF`: comma lists) and
//! prints the COP sweep in 0.3 s, the ankle peak and the 4 Hz errors (synth.md §3).

#![allow(clippy::needless_range_loop)]

use std::collections::BTreeMap;

use biodyn::io::c3d::{C3dOptions, parse_c3d};
use biodyn::model::builtin::Subject;
use biodyn::pipeline::TrialId;
use biodyn::pipeline::config::{CalibrationFrom, CutoffSetting, PipelineConfig};
use biodyn::pipeline::contacts::PlateSeries;
use biodyn::pipeline::markers::marker_targets;
use biodyn::pipeline::trial::{RawLoads, TrialInputs, solve_prepared};
use biodyn::signal::{Butterworth, ButterworthSpec, FilterWorkspace, ShortRunPolicy};
use biodyn::synth::{Condition, StsSpec, generate};
use nalgebra::Matrix3;

thread_local! {
    /// Peak root residual force (N) and RMS residual moment (N·m) of the last case.
    static RES: std::cell::Cell<(f64, f64)> = const { std::cell::Cell::new((0.0, 0.0)) };
}

const JOINTS: [&str; 4] = ["hip_l", "knee_l", "ankle_l", "sacrum"];

struct Case {
    condition: Condition,
    rise_s: f64,
    seed: u64,
    noise_mm: f64,
}

fn lp(fc: f64, fs: f64) -> Butterworth {
    Butterworth::new(ButterworthSpec::lowpass(2, fc).zero_phase_3db(), fs).unwrap()
}

fn filter_series(f: &Butterworth, x: &mut [f64]) {
    let mut ws = FilterWorkspace::with_capacity(f, x.len());
    let mut y = vec![0.0; x.len()];
    f.filtfilt_gaps_into(x, &mut y, &mut ws, ShortRunPolicy::KeepRaw)
        .unwrap();
    x.copy_from_slice(&y);
}

/// Per joint (RMS % of peak, peak error %) and the RMS residual force (N).
fn run_case(scheme: &str, case: &Case) -> (Vec<(f64, f64)>, f64) {
    let mut spec = StsSpec::new(Subject::default(), case.condition);
    spec.rise_duration_s = case.rise_s;
    spec.seed = case.seed;
    spec.marker_noise_m = case.noise_mm * 1e-3;
    let synth = generate(&spec).expect("generates");
    run_synth(scheme, &synth)
}

fn run_synth(scheme: &str, synth: &biodyn::synth::SynthTrial) -> (Vec<(f64, f64)>, f64) {
    let bytes = synth.c3d_bytes();
    let trial = parse_c3d(&bytes, "synth", &C3dOptions::default()).unwrap();
    let builtin = biodyn::pipeline::config::BUILTIN_PIPELINES[0].1;
    let mut cfg = PipelineConfig::parse(builtin, "builtin:sts").unwrap();
    cfg.calibration.markers = CalibrationFrom::None;
    let parts: Vec<&str> = scheme.split(':').collect();
    let arg = |i: usize| parts[i].parse::<f64>().unwrap();
    let mut post = None;
    let mut gcv = false;
    match parts[0] {
        "bw" => {
            cfg.markers.cutoff_hz = CutoffSetting::Hz(arg(1));
            cfg.forces.cutoff_hz = CutoffSetting::Hz(arg(1));
        }
        "auto" => {
            cfg.markers.cutoff_hz = CutoffSetting::Word(biodyn::pipeline::config::AutoWord::Auto);
            cfg.forces.cutoff_hz = CutoffSetting::Word(biodyn::pipeline::config::AutoWord::Auto);
        }
        "gcv" | "gcvband" => {
            cfg.markers.cutoff_hz = CutoffSetting::Hz(0.0);
            cfg.forces.cutoff_hz = CutoffSetting::Hz(0.0);
            gcv = true;
        }
        "post" => {
            cfg.markers.cutoff_hz = CutoffSetting::Hz(arg(1));
            cfg.forces.cutoff_hz = CutoffSetting::Hz(arg(1));
            post = Some(arg(2));
        }
        "postauto" => {
            cfg.markers.cutoff_hz = CutoffSetting::Hz(arg(1));
            cfg.forces.cutoff_hz = CutoffSetting::Hz(arg(1));
            post = Some(-1.0);
        }
        "gcvpipe" => {
            cfg.markers.cutoff_hz = CutoffSetting::Word(biodyn::pipeline::config::AutoWord::Gcv);
            cfg.forces.cutoff_hz = CutoffSetting::Hz(arg(1));
        }
        "fuse" => {
            cfg.markers.cutoff_hz = CutoffSetting::Word(biodyn::pipeline::config::AutoWord::Gcv);
            cfg.forces.cutoff_hz = CutoffSetting::Hz(if parts.len() > 2 { arg(2) } else { 20.0 });
            cfg.forces.com_fusion_hz = arg(1);
        }
        "gcvq" => {
            cfg.markers.cutoff_hz = CutoffSetting::Word(biodyn::pipeline::config::AutoWord::Gcv);
            cfg.markers.filter = biodyn::pipeline::config::FilterTarget::Coordinates;
            cfg.forces.cutoff_hz = CutoffSetting::Hz(arg(1));
        }
        "pipeline" => {}
        other => panic!("unknown scheme {other}"),
    }
    let model = synth.model.clone();
    let (rename, weights, plates) = (BTreeMap::new(), BTreeMap::new(), BTreeMap::new());
    let inp = TrialInputs {
        id: TrialId {
            subject: "s".into(),
            trial: "t".into(),
            condition: "c".into(),
        },
        file: "synth".into(),
        model: &model,
        static_targets: None,
        pipeline: &cfg,
        rename: &rename,
        weights: &weights,
        lab_to_zup: Matrix3::identity(),
        plate_bodies: &plates,
        height_m: 1.75,
    };
    let mut targets =
        marker_targets(&model, &trial, "synth", &rename, &Matrix3::identity()).unwrap();
    let fs = targets.rate_hz;
    let mut cutoffs = Vec::new();
    if gcv {
        let (n, m) = (targets.n_frames, targets.n_markers());
        let mut sp = biodyn::signal::SmoothingSpline::new(fs).unwrap();
        let (mut x, mut s, mut d1, mut d2) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for c in 0..m {
            for a in 0..3 {
                for k in 0..n {
                    x[k] = targets.positions[k * m + c][a];
                }
                let fit = sp
                    .smooth_into(
                        &x,
                        biodyn::signal::SplineSmoothing::Gcv,
                        &mut s,
                        &mut d1,
                        &mut d2,
                    )
                    .unwrap();
                cutoffs.push(fit.cutoff_hz);
                if parts.len() > 1 && parts[0] == "gcv" {
                    sp.smooth_into(
                        &x,
                        biodyn::signal::SplineSmoothing::Lambda(fit.lambda * arg(1)),
                        &mut s,
                        &mut d1,
                        &mut d2,
                    )
                    .unwrap();
                }
                for k in 0..n {
                    targets.positions[k * m + c][a] = s[k];
                }
            }
        }
    }
    let mut raw: Vec<PlateSeries> =
        biodyn::pipeline::contacts::plates_from_trial(&trial, &Matrix3::identity(), "synth")
            .unwrap();
    if parts[0] == "gcvband" && !cutoffs.is_empty() {
        cutoffs.sort_by(f64::total_cmp);
        let fc = cutoffs[cutoffs.len() / 2];
        if std::env::var("VERBOSE").is_ok() {
            println!(
                "    median GCV cut-off {fc:.2} Hz (range {:.2}–{:.2})",
                cutoffs[0],
                cutoffs[cutoffs.len() - 1]
            );
        }
        biodyn::pipeline::contacts::zero_unloaded(&mut raw, 20.0);
        if fc < 0.4 * fs {
            let n = raw[0].len();
            let mut sp = biodyn::signal::SmoothingSpline::new(fs).unwrap();
            let (mut x, mut y, mut d1, mut d2) =
                (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            for p in raw.iter_mut() {
                for series in [&mut p.force, &mut p.moment_origin] {
                    for a in 0..3 {
                        for k in 0..n {
                            x[k] = series[k][a];
                        }
                        sp.smooth_into(
                            &x,
                            biodyn::signal::SplineSmoothing::Cutoff(fc),
                            &mut y,
                            &mut d1,
                            &mut d2,
                        )
                        .unwrap();
                        for k in 0..n {
                            series[k][a] = y[k];
                        }
                    }
                }
            }
        }
    }
    let mut s = solve_prepared(
        &inp,
        targets,
        RawLoads::Series(raw),
        0.0,
        Default::default(),
    )
    .expect("pipeline");
    let mut chosen_all: Vec<f64> = Vec::new();
    if let Some(fout) = post {
        let f = lp(fout.max(1.0), fs);
        let n = s.dynamics.tau.len();
        let nv = model.nv();
        let mut x = vec![0.0; n];
        let mut chosen = Vec::new();
        for c in 0..nv {
            for k in 0..n {
                x[k] = s.dynamics.tau[k][c];
            }
            if fout < 0.0 {
                let r = biodyn::signal::residual_analysis(&x, fs, &Default::default()).unwrap();
                chosen.push(r.cutoff_hz);
                filter_series(&lp(r.cutoff_hz, fs), &mut x);
            } else {
                filter_series(&f, &mut x);
            }
            for k in 0..n {
                s.dynamics.tau[k][c] = x[k];
            }
        }
        chosen_all = chosen;
        for a in 0..3 {
            for k in 0..n {
                x[k] = s.dynamics.residual[k].0[a];
            }
            filter_series(&f, &mut x);
            for k in 0..n {
                s.dynamics.residual[k].0[a] = x[k];
            }
        }
    }
    let mut out = Vec::new();
    if std::env::var("VERBOSE").is_ok() && !chosen_all.is_empty() {
        println!(
            "    output cut-offs (Hz, sagittal dof) {}",
            JOINTS
                .iter()
                .map(|j| {
                    let b = model.joint_index(j).unwrap();
                    format!("{j} {:.1}", chosen_all[model.bodies()[b].joint.idx_v + 1])
                })
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    for j in JOINTS {
        let b = model.joint_index(j).unwrap();
        let iv = model.bodies()[b].joint.idx_v;
        let (mut se, mut peak_t, mut peak_r) = (0.0, 0.0f64, 0.0f64);
        let n = synth.tau.len();
        for k in 0..n {
            let t = synth.tau[k].rows(iv, 3).into_owned();
            let r = s.dynamics.tau[k].rows(iv, 3).into_owned();
            se += (&t - &r).norm_squared();
            peak_t = peak_t.max(t.norm());
            peak_r = peak_r.max(r.norm());
        }
        let rms = (se / n as f64).sqrt();
        out.push((100.0 * rms / peak_t, 100.0 * (peak_r / peak_t - 1.0)));
    }
    if std::env::var("VERBOSE").is_ok() {
        let (k, f) = s
            .dynamics
            .residual
            .iter()
            .map(|r| r.0.norm())
            .enumerate()
            .fold((0, 0.0), |a, (k, f)| if f > a.1 { (k, f) } else { a });
        let ev = synth.events.unwrap();
        println!(
            "    residual peak {f:.1} N at {:.2} s (seat-off {:.2} s, rise onset {:.2} s, standing {:.2} s)",
            k as f64 / fs,
            ev.seat_off_s,
            ev.rise_onset_s,
            ev.standing_s
        );
    }
    let res = s.dynamics.residual.iter().map(|r| r.0.norm_squared());
    let rres = (res.sum::<f64>() / s.dynamics.residual.len() as f64).sqrt();
    let peak = s
        .dynamics
        .residual
        .iter()
        .map(|r| r.0.norm())
        .fold(0.0, f64::max);
    let mres = s
        .dynamics
        .residual
        .iter()
        .map(|r| r.1.norm_squared())
        .sum::<f64>();
    let mres = (mres / s.dynamics.residual.len() as f64).sqrt();
    RES.with(|c| c.set((peak, mres)));
    (out, rres)
}

fn dump(rise_s: f64) {
    let mut spec = StsSpec::new(Subject::default(), Condition::Fast);
    spec.rise_duration_s = rise_s;
    let t = generate(&spec).expect("generates");
    let b = t.model.joint_index("ankle_l").unwrap();
    let iv = t.model.bodies()[b].joint.idx_v;
    let ev = t.events.unwrap();
    println!("events {:?}", ev);
    for k in (0..t.n_frames()).step_by(2) {
        println!(
            "{:.2} copx {:7.4} fz1 {:6.1} fz3 {:6.1} ankle {:6.1}",
            t.time_s[k],
            t.plates[0].cop_world[k].x,
            t.plates[0].wrench_world[k].f.z,
            t.plates[2].wrench_world[k].f.z,
            t.tau[k][iv + 1]
        );
    }
}

fn scan() {
    use biodyn::synth::{StsDesign, generate_with_design};
    let v = |k: &str, d: Vec<f64>| {
        std::env::var(k)
            .ok()
            .map(|s| s.split(',').map(|x| x.parse().unwrap()).collect())
            .unwrap_or(d)
    };
    for rise in v("RISE", vec![1.1, 1.25]) {
        for beta in v("BETA", vec![-0.856]) {
            for rho in v("RHO", vec![1.62]) {
                for arm in v("ARM", vec![-50.0]) {
                    for f in v("F", vec![0.122]) {
                        for du in v("DU", vec![0.06]) {
                            for gam in v("GAM", vec![-1.5]) {
                                for pw in v("PW", vec![4.0]) {
                                    for uso in v("USO", vec![0.349]) {
                                        for scf in v("SCF", vec![0.47]) {
                                            let mut spec =
                                                StsSpec::new(Subject::default(), Condition::Fast);
                                            spec.rise_duration_s = rise;
                                            spec.marker_noise_m = 0.0;
                                            let mut d = StsDesign::nominal(Condition::Fast);
                                            d.com_seat_off = (f, rho, beta);
                                            d.arm_peak.0 = arm.to_radians();
                                            d.com_brake =
                                                if du > 0.0 { Some((du, gam)) } else { None };
                                            d.seat_unload_power = pw;
                                            d.seat_off_u = uso;
                                            d.seat_cop_fraction = scf;
                                            d.arm_peak.1 = (arm - 10.0).to_radians();
                                            match generate_with_design(&spec, &d) {
                                                Err(e) => {
                                                    if std::env::var("ERR").is_ok() {
                                                        println!(
                                                            "rise {rise} f {f} beta {beta} rho {rho} arm {arm} du {du} gam {gam} pw {pw} uso {uso} scf {scf}: {e}"
                                                        )
                                                    }
                                                }
                                                Ok(t) => {
                                                    let so = (t.events.unwrap().seat_off_s * 100.0)
                                                        .round()
                                                        as usize;
                                                    let c: Vec<f64> = t.plates[0]
                                                        .cop_world
                                                        .iter()
                                                        .map(|c| c.x)
                                                        .collect();
                                                    let mut sweep = 0.0f64;
                                                    for a in so.saturating_sub(30)..so + 30 {
                                                        if c[a].is_finite()
                                                            && c[(a + 30).min(c.len() - 1)]
                                                                .is_finite()
                                                        {
                                                            sweep = sweep.max(
                                                                c[(a + 30).min(c.len() - 1)] - c[a],
                                                            );
                                                        }
                                                    }
                                                    let b = t.model.joint_index("ankle_l").unwrap();
                                                    let iv = t.model.bodies()[b].joint.idx_v;
                                                    let pk = t
                                                        .tau
                                                        .iter()
                                                        .map(|x| x[iv + 1])
                                                        .fold(0.0, f64::max);
                                                    let (e, _) = run_synth("bw:4", &t);
                                                    println!(
                                                        "rise {rise} f {f} beta {beta} rho {rho} arm {arm} du {du} gam {gam} pw {pw} uso {uso} scf {scf}: sweep {:.0} mm, ankle peak {pk:.1}; bw4 {:.2} {:.2} {:.2} {:.2} ankle peak err {:.1}",
                                                        sweep * 1e3,
                                                        e[0].0,
                                                        e[1].0,
                                                        e[2].0,
                                                        e[3].0,
                                                        e[2].1
                                                    );
                                                }
                                            }
                                        }
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}

fn main() {
    if std::env::var("SCAN").is_ok() {
        scan();
        return;
    }
    if let Ok(r) = std::env::var("DUMP") {
        dump(r.parse().unwrap());
        return;
    }
    let schemes: Vec<String> = std::env::args().skip(1).collect();
    let schemes = if schemes.is_empty() {
        vec!["bw:4".to_string()]
    } else {
        schemes
    };
    let seeds: Vec<u64> = std::env::var("SEEDS")
        .ok()
        .map(|s| s.split(',').map(|x| x.parse().unwrap()).collect())
        .unwrap_or(vec![1, 2, 3]);
    let mut cases = Vec::new();
    for noise_mm in [0.0, 1.5] {
        for (condition, rise_s) in [
            (Condition::Slow, 2.7),
            (Condition::Fast, 1.25),
            (Condition::Fast, 1.1),
        ] {
            for &seed in &seeds {
                cases.push(Case {
                    condition,
                    rise_s,
                    seed,
                    noise_mm,
                });
            }
        }
    }
    for scheme in &schemes {
        println!("scheme {scheme}: RMS % of peak (peak error %) hip knee ankle lumbar, residual N");
        let mut worst = [0.0f64; 4];
        let mut worst_peak = [0.0f64; 4];
        for case in &cases {
            let (j, res) = run_case(scheme, case);
            let cells: Vec<String> = j
                .iter()
                .map(|(r, p)| format!("{r:5.2} ({p:+5.1})"))
                .collect();
            let (rpk, rm) = RES.with(|c| c.get());
            println!(
                "  {:4} {:.2} s seed {} {:.1} mm: {}  res {res:6.2} N (peak {rpk:6.1} N) moment {rm:5.2} N·m",
                case.condition.name(),
                case.rise_s,
                case.seed,
                case.noise_mm,
                cells.join(" ")
            );
            for i in 0..4 {
                worst[i] = worst[i].max(j[i].0);
                worst_peak[i] = worst_peak[i].max(j[i].1.abs());
            }
        }
        println!(
            "  worst: RMS {:.2} {:.2} {:.2} {:.2} %, |peak| {:.1} {:.1} {:.1} {:.1} %",
            worst[0],
            worst[1],
            worst[2],
            worst[3],
            worst_peak[0],
            worst_peak[1],
            worst_peak[2],
            worst_peak[3]
        );
    }
}
