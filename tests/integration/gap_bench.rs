//! The withheld-effect benchmark (`biodyn::gap::bench`, `biodyn gap bench`): the
//! injections act on the recordings as the generator's truth says they should, the
//! case list is deterministic, a broken case is recorded with its seed without
//! stopping the others, and a smoke subset of the default set scores its gross
//! targets (the scoring itself is unit-tested on hand-made diagnoses in
//! `src/gap/bench/score/tests.rs`).

use std::collections::BTreeMap;
use std::path::Path;

use biodyn::gap::bench::cases::{CaseSpec, Injection, Limits, Source, default_set};
use biodyn::gap::bench::inject::{self, lab_wrench, plate_frames};
use biodyn::gap::bench::score::{Scored, aggregate};
use biodyn::gap::bench::truth::{CaseKind, Level};
use biodyn::gap::bench::{BenchOptions, Status, run_bench};
use biodyn::io::c3d::{C3dOptions, parse_c3d};
use biodyn::model::bsp::Sex;
use biodyn::model::builtin::Subject;
use biodyn::pipeline::config::resolve_pipeline;
use nalgebra::Vector3;

fn male() -> Subject {
    Subject {
        mass: 75.0,
        height: 1.75,
        sex: Sex::Male,
    }
}

/// A fast rise of the generator and its parsed recording.
fn rise() -> (biodyn::synth::SynthTrial, biodyn::io::Trial) {
    let planned = biodyn::synth::session::plan(male(), 3, 0.0015);
    let t = biodyn::synth::generate(&planned[3].spec).unwrap();
    let parsed = parse_c3d(&t.c3d_bytes(), "fast_1.c3d", &C3dOptions::default()).unwrap();
    (t, parsed)
}

/// Mean lab wrench of plate `p` over the analog samples of frame `k`.
fn frame_wrench(t: &biodyn::io::Trial, p: usize, k: usize) -> (Vector3<f64>, Vector3<f64>) {
    let f = &plate_frames(t).unwrap()[p];
    let spf = t.analog.samples_per_frame;
    let (mut a, mut b) = (Vector3::zeros(), Vector3::zeros());
    for s in k * spf..(k + 1) * spf {
        let (x, y) = lab_wrench(t, f, s);
        a += x;
        b += y;
    }
    (a / spf as f64, b / spf as f64)
}

#[test]
fn bench_injections_act_on_the_recorded_plates_as_the_truth_says() {
    let (truth, rec) = rise();
    // The channel → lab conversion reproduces the generator's plate wrenches (load on
    // the subject, moment about the world origin) to the plate noise.
    let k = truth.n_frames() / 2;
    for p in 0..3 {
        let (f, m) = frame_wrench(&rec, p, k);
        let w = &truth.plates[p].wrench_world[k];
        assert!((f - w.f).norm() < 1.0, "plate {p}: {f} vs {}", w.f);
        assert!((m - w.n).norm() < 1.0, "plate {p}: {m} vs {}", w.n);
    }
    // A COP offset moves plate 1's COP by exactly the offset (force unchanged).
    let mut moved = rec.clone();
    inject::cop_offset(&mut moved, 0, [0.010, -0.004]).unwrap();
    let cop = |t: &biodyn::io::Trial| {
        let (f, m) = frame_wrench(t, 0, k);
        let z = truth.plates[0].cop_world[k].z;
        // COP on the surface z: M = r × F + τ ẑ ⇒ x = (z F_x − M_y)/F_z, y = (z F_y + M_x)/F_z.
        Vector3::new((z * f.x - m.y) / f.z, (z * f.y + m.x) / f.z, z)
    };
    let d = cop(&moved) - cop(&rec);
    assert!(
        (d.x - 0.010).abs() < 1e-9 && (d.y + 0.004).abs() < 1e-9,
        "{d}"
    );
    assert!((cop(&rec) - truth.plates[0].cop_world[k]).norm() < 0.002);
    // A gain scales force and moment; a lag of a whole number of samples shifts them.
    let mut g = rec.clone();
    inject::gain(&mut g, 1, 0.03).unwrap();
    let ((f0, m0), (f1, m1)) = (frame_wrench(&rec, 1, k), frame_wrench(&g, 1, k));
    assert!((f1 - f0 * 1.03).norm() < 1e-9 && (m1 - m0 * 1.03).norm() < 1e-9);
    let mut l = rec.clone();
    inject::lag(&mut l, Some(1), 5.0 / rec.analog.rate_hz).unwrap();
    let n = rec.analog.n_samples;
    let ch = rec.plates[1].channels[2];
    for s in [100, n / 2, n - 1] {
        assert!((l.analog.data[ch * n + s] - rec.analog.data[ch * n + s - 5]).abs() < 1e-9);
    }
    // A rotation keeps the force's norm and turns it by the angle.
    let mut r = rec.clone();
    inject::rotation(&mut r, 1, [0.0, 2f64.to_radians(), 0.0]).unwrap();
    let (f2, _) = frame_wrench(&r, 1, k);
    assert!((f2.norm() - f0.norm()).abs() < 1e-9);
    assert!(
        (f2.angle(&f0).to_degrees() - 2.0).abs() < 0.05,
        "{}",
        f2.angle(&f0).to_degrees()
    );
}

#[test]
fn bench_case_list_is_deterministic_and_mixed() {
    let limits = Limits::new(&BTreeMap::new(), 735.0);
    let a = default_set(40, 7, &limits);
    assert_eq!(a, default_set(40, 7, &limits));
    assert_ne!(a, default_set(40, 8, &limits));
    let count = |k: CaseKind| a.iter().filter(|c| c.kind == k).count();
    assert_eq!(
        [
            CaseKind::Single,
            CaseKind::Pair,
            CaseKind::Null,
            CaseKind::OutOfLibrary,
            CaseKind::Real
        ]
        .map(count),
        [16, 8, 6, 6, 4]
    );
    // Each block of singles mixes the levels, and the magnitudes follow the limits
    // (floors here: Δt 1 ms → 0.5, 1, 2.5 ms).
    let levels: Vec<Level> = a[..8].iter().map(|c| c.injections[0].1.unwrap()).collect();
    assert!(Level::ALL.iter().all(|l| levels.contains(l)), "{levels:?}");
    for c in a.iter().filter(|c| c.kind == CaseKind::Single) {
        if let Injection::Lag { dt_s, .. } = &c.injections[0].0 {
            let f = c.injections[0].1.unwrap().factor();
            assert!((dt_s * 1e3 - f).abs() < 1e-12, "{dt_s} {f}");
        }
    }
    let mut seeds: Vec<u64> = a.iter().map(|c| c.seed).collect();
    seeds.sort_unstable();
    seeds.dedup();
    assert_eq!(seeds.len(), a.len());
}

/// The 20-case smoke subset of the default set (seed 1), without its two real-data
/// cases (the CLI bench runs them): 12 twin replicas, floors as the limits, no
/// oracle except on the cases that need it; plus one broken case (a support under a
/// body the model lacks), which must fail with its seed and not stop the others.
#[test]
fn bench_smoke_subset_scores_its_gross_targets() {
    let limits = Limits::new(&BTreeMap::new(), 75.0 * 9.81);
    let mut specs: Vec<CaseSpec> = default_set(20, 1, &limits)
        .into_iter()
        .filter(|c| c.kind != CaseKind::Real)
        .collect();
    let broken = CaseSpec {
        index: 99,
        seed: 4242,
        kind: CaseKind::Single,
        source: Source::Synthetic {
            subject: male(),
            seed: 5,
            marker_noise_m: 0.0015,
        },
        injections: vec![(
            Injection::Contact {
                body: "tail".into(),
                force_n: 30.0,
            },
            None,
        )],
    };
    specs.push(broken);
    let opts = BenchOptions {
        seed: 1,
        jobs: 2,
        replicas: 12,
        pipeline: resolve_pipeline("sts", Path::new(".")).unwrap().config,
        real: vec![],
        real_missing: "smoke subset".into(),
        oracle: true,
    };
    let t0 = std::time::Instant::now();
    let recs = run_bench(&specs, &opts, &limits, &|_, _| {});
    eprintln!(
        "{} cases in {:.1} s",
        recs.len(),
        t0.elapsed().as_secs_f64()
    );
    for r in &recs {
        let s = r.score.as_ref();
        eprintln!(
            "{} {:?} {} → {} | top1 {:?} {:?} | {:.1} s",
            r.spec.id(),
            r.status,
            r.truth.as_ref().map(|t| t.label()).unwrap_or_default(),
            s.map(|s| s.claim.clone()).unwrap_or_default(),
            s.and_then(|s| s.top1),
            s.map(|s| s.magnitude.clone()),
            r.seconds
        );
    }
    let last = recs.last().unwrap();
    match &last.status {
        Status::Failed(m) => assert!(m.contains("seed 4242") && m.contains("tail"), "{m}"),
        s => panic!("the broken case was {s:?}"),
    }
    let scored: Vec<Scored> = recs
        .iter()
        .filter_map(|r| {
            Some(Scored {
                truth: r.truth.as_ref()?,
                score: r.score.as_ref()?,
            })
        })
        .collect();
    assert_eq!(scored.len(), specs.len() - 1, "every other case is scored");
    let rows = aggregate(&scored);
    let get = |m: &str, s: &str| {
        rows.iter()
            .find(|r| r.metric == m && r.scope == s)
            .unwrap()
            .clone()
    };
    for r in &rows {
        eprintln!(
            "{} {} {:.3} n {} {} {:?}",
            r.metric, r.scope, r.value, r.n, r.target, r.met
        );
    }
    // Gross targets: most nulls are not attributed, most singles above the limit are
    // named, out-of-library effects are not all given a library name.
    assert!(get("null_false_attribution", "null").value <= 1.0 / 3.0 + 1e-9);
    let top = get("top1", "single/above");
    assert!(top.n >= 2 && top.value >= 0.5, "{top:?}");
    assert!(get("ool_misattributed", "out_of_library").value < 1.0);
    // The oracle closes the gap of a correctable single effect above its limit.
    let oracle: Vec<f64> = recs
        .iter()
        .filter(|r| r.spec.kind == CaseKind::Single)
        .filter_map(|r| r.outcome.as_ref().map(|o| o.oracle_closed))
        .filter(|x| x.is_finite())
        .collect();
    assert!(
        !oracle.is_empty() && oracle.iter().any(|x| *x > 0.5),
        "{oracle:?}"
    );
    // Truth is serialisable as the CLI writes it.
    let j = serde_json::to_value(scored[0].truth).unwrap();
    assert_eq!(j["schema"], "biodyn.gap_bench.truth/1");
}

/// `biodyn gap bench` writes the three tables (CSV + Parquet), the page, the limits
/// and one `truth.json` per case; `biodyn gap bench --cases 0` is a clear error.
#[test]
fn bench_cli_writes_the_tables_and_the_truths() {
    let out = std::env::temp_dir().join(format!("biodyn-gap-bench-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let real = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/real");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_biodyn"))
        .args([
            "gap",
            "bench",
            "--cases",
            "1",
            "--replicas",
            "8",
            "--jobs",
            "1",
            "--no-oracle",
            "--real-data",
        ])
        .arg(&real)
        .arg("--out")
        .arg(&out)
        .env("BIODYN_NO_PROGRESS", "1")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for t in ["bench_cases", "bench_scores", "bench_confusion"] {
        for ext in ["csv", "parquet"] {
            assert!(out.join(format!("{t}.{ext}")).is_file(), "{t}.{ext}");
        }
    }
    assert!(out.join("report.html").is_file() && out.join("limits.json").is_file());
    let truth: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("cases/case_000/truth.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(truth["kind"], "single", "{truth}");
    let cases = std::fs::read_to_string(out.join("bench_cases.csv")).unwrap();
    assert_eq!(cases.lines().count(), 2, "{cases}");
    assert!(
        cases.lines().nth(1).unwrap().contains(",scored,"),
        "{cases}"
    );
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_biodyn"))
        .args(["gap", "bench", "--cases", "0"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--cases must be at least 1"));
    let _ = std::fs::remove_dir_all(&out);
}
