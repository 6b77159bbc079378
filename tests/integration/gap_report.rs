//! `biodyn gap`'s HTML report and `biodyn run --correct` on a synthetic sit-to-stand
//! session written to disk whose force plates all lag the markers by 8 ms (the
//! analog channels shifted by 8 samples at 1 kHz before the C3D files are written):
//! the report's verdict carries the numbers of `gap_summary.json`, the page is
//! self-contained and renders in Chromium, and the correction the report prints
//! brings the root residual of `biodyn run` back to the clean session's level.

use std::path::{Path, PathBuf};
use std::process::Command;

use biodyn::model::bsp::Sex;
use biodyn::model::builtin::Subject;
use biodyn::synth::session::{generate_all, plan};

/// Write a 4-rise session (male, seed 1, 1.5 mm marker noise) to `dir`, every plate
/// lagging by `lag` analog samples; `corrections` is appended to session.toml.
fn write_session(dir: &Path, lag: usize, corrections: &str) {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir).unwrap();
    let subject = Subject {
        mass: 75.0,
        height: 1.75,
        sex: Sex::Male,
    };
    let planned = plan(subject, 1, 0.0015);
    let all = generate_all(&planned).unwrap();
    let mut toml = String::from(
        "pipeline = \"sts\"\nstatic = \"static.c3d\"\n\n[subject]\nid = \"lag\"\nmass_kg = 75.0\nheight_m = 1.75\nsex = \"male\"\n\n[model]\nname = \"sts13\"\n\n",
    );
    for (i, t) in all.iter().enumerate() {
        let mut spec = t.c3d.clone();
        let n = spec.n_frames * spec.samples_per_frame;
        for c in 0..spec.analog_labels.len() {
            let x = spec.analog_raw[c * n..(c + 1) * n].to_vec();
            for s in 0..n {
                spec.analog_raw[c * n + s] = x[s.saturating_sub(lag)];
            }
        }
        let name = if i == 0 {
            "static.c3d".to_string()
        } else {
            format!("rise_{i}.c3d")
        };
        std::fs::write(dir.join(&name), biodyn::io::c3d::writer::write_c3d(&spec)).unwrap();
        if i > 0 {
            toml.push_str(&format!("[[trial]]\nfile = \"{name}\"\n\n"));
        }
    }
    toml.push_str("[[plate]]\nnumber = 1\nbody = \"foot_l\"\n\n[[plate]]\nnumber = 2\nbody = \"foot_r\"\n\n[[plate]]\nnumber = 3\nbody = \"pelvis\"\n\n");
    toml.push_str(corrections);
    std::fs::write(dir.join("session.toml"), toml).unwrap();
}

fn biodyn(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_biodyn"))
        .args(args)
        .output()
        .unwrap()
}

fn tmp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("biodyn-gap-report-{name}-{}", std::process::id()))
}

/// Mean over trials of the RMS root-residual force (N) of a `biodyn run` output.
fn mean_rms_force(out: &Path) -> f64 {
    let mut v = Vec::new();
    for e in std::fs::read_dir(out).unwrap() {
        let p = e.unwrap().path().join("summary.json");
        if p.is_file() {
            let s: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
            v.push(s["residual"]["rms_force_n"].as_f64().unwrap());
        }
    }
    assert_eq!(v.len(), 4, "four trials in {}", out.display());
    v.iter().sum::<f64>() / v.len() as f64
}

fn run_ok(args: &[&str]) -> std::process::Output {
    let o = biodyn(args);
    assert!(
        o.status.success(),
        "biodyn {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

#[test]
fn gap_report_and_correction_of_an_injected_lag() {
    let dir = tmp("lagged");
    write_session(&dir, 8, "");
    let d = dir.to_str().unwrap();
    let gap_out = dir.join("out-gap");
    run_ok(&[
        "gap",
        d,
        "--replicas",
        "12",
        "--out",
        gap_out.to_str().unwrap(),
    ]);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(gap_out.join("gap_summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["verdict"], "explained", "{summary}");
    let sel = &summary["selected_estimates"][0];
    assert_eq!(sel["effect"], "time_offset:all");
    let dt = sel["estimates"][0]["value"].as_f64().unwrap();
    let sd = sel["estimates"][0]["sd"].as_f64().unwrap();
    assert!((dt - 8.0).abs() <= 1.0, "dt {dt} ms");
    // The page: self-contained, the verdict paragraph with the summary's numbers.
    let html = std::fs::read_to_string(gap_out.join("report.html")).unwrap();
    let para = summary["verdict_paragraph"].as_str().unwrap();
    assert!(
        html.contains(&biodyn::report::page::escape(para)),
        "the summary's paragraph is on the page"
    );
    let three = biodyn::report::page::three_significant;
    let lag_text = format!(
        "the force plates lag the markers by {} ± {} ms",
        three(dt),
        three(sd)
    );
    assert!(para.starts_with("The force plates lag"), "{para}");
    assert!(
        para.to_lowercase().contains(&lag_text.to_lowercase()),
        "{para} / {lag_text}"
    );
    let closed = summary["closed_fraction"].as_f64().unwrap();
    let ci = &summary["closed_ci90"];
    let pct = format!(
        "removes {:.0} % ({:.0}–{:.0} %)",
        100.0 * closed,
        100.0 * ci[0].as_f64().unwrap(),
        100.0 * ci[1].as_f64().unwrap()
    );
    assert!(para.contains(&pct), "{para} / {pct}");
    let correct = sel["correct"].as_str().unwrap().to_string();
    assert!(para.contains(&format!("--correct {correct}")), "{para}");
    for id in [
        "fig-gap-map-g2-figure",
        "fig-gap-map-g1-figure",
        "fig-gap-residual-figure",
        "fig-gap-bars-figure",
        "id=\"confounds\"",
        "id=\"effects\"",
    ] {
        assert!(html.contains(id), "{id} on the page");
    }
    let outside = html.replace("http://www.w3.org/2000/svg", "");
    for bad in ["http://", "https://", "<link", "src=\""] {
        assert!(
            !outside.contains(bad),
            "the page refers outside itself: {bad}"
        );
    }
    check_in_chromium(
        &gap_out.join("report.html"),
        html.matches("<figure class=\"report-figure\"").count(),
    );

    // The correction the report prints, applied by `biodyn run`, brings the root
    // residual back to the clean session's.
    let clean = tmp("clean");
    write_session(&clean, 0, "");
    let o_clean = clean.join("out");
    run_ok(&[
        "run",
        clean.to_str().unwrap(),
        "--quiet",
        "--out",
        o_clean.to_str().unwrap(),
    ]);
    let o_lag = dir.join("out-run");
    run_ok(&["run", d, "--quiet", "--out", o_lag.to_str().unwrap()]);
    let o_fix = dir.join("out-fixed");
    run_ok(&[
        "run",
        d,
        "--quiet",
        "--correct",
        &correct,
        "--out",
        o_fix.to_str().unwrap(),
    ]);
    let (rc, rl, rf) = (
        mean_rms_force(&o_clean),
        mean_rms_force(&o_lag),
        mean_rms_force(&o_fix),
    );
    eprintln!("RMS root residual force: clean {rc:.3} N, lagged {rl:.3} N, corrected {rf:.3} N");
    // (The clean residual is the generator's and the filter's; the lag adds ~20 %.)
    assert!(rl > 1.1 * rc, "the lag raises the residual: {rl} vs {rc}");
    assert!(rf < 1.02 * rc, "corrected {rf} vs clean {rc}");
    let prov: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o_fix.join("provenance.json")).unwrap())
            .unwrap();
    assert_eq!(prov["corrections"][0]["effect"], "time_offset:all");
    assert_eq!(prov["corrections"][0]["source"], "--correct");
    let v = prov["corrections"][0]["values_si"][0].as_f64().unwrap();
    assert!((v - 1e-3 * dt).abs() < 1e-6, "{v}");
    // The same correction from session.toml's [corrections] table.
    write_session(
        &dir,
        8,
        &format!("[corrections]\n\"time_offset:all\" = {}\n", 1e-3 * dt),
    );
    let o_tab = dir.join("out-table");
    run_ok(&["run", d, "--quiet", "--out", o_tab.to_str().unwrap()]);
    let rt = mean_rms_force(&o_tab);
    // The two entry points may differ by one ulp in the value (ms on the command line,
    // s in the table); IK converges to its step tolerance, so the runs agree to far
    // below the correction's effect (the lag raised the residual by > 10 %), not bit
    // for bit.
    assert!((rt - rf).abs() < 1e-6 * rf.max(1.0), "{rt} vs {rf}");
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&clean);
}

/// Bad corrections are errors naming the key.
#[test]
fn gap_bad_corrections_are_errors_naming_the_key() {
    let dir = tmp("bad");
    write_session(&dir, 0, "");
    let d = dir.to_str().unwrap();
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    for (arg, want) in [
        ("wobble=1", "'wobble': unknown effect"),
        ("time_offset:FP2", "expected EFFECT=VALUE"),
        ("time_offset:FP2=abc", "'abc' is not a finite number"),
        ("cop_offset:FP1=0.01", "2 value(s) expected"),
        ("time_offset:FP2=5", "outside the plausible range"),
        ("time_offset:FP7=0.001", "the recording has 3 plate(s)"),
    ] {
        let r = biodyn(&["run", d, "--quiet", "--correct", arg, "--out", o]);
        assert!(!r.status.success(), "{arg} accepted");
        let e = String::from_utf8_lossy(&r.stderr);
        assert!(e.contains(want), "{arg}: {e}");
    }
    write_session(&dir, 0, "[corrections]\n\"gain:FP9x\" = 0.01\n");
    let r = biodyn(&["run", d, "--quiet", "--out", o]);
    let e = String::from_utf8_lossy(&r.stderr);
    assert!(
        !r.status.success()
            && e.contains("[corrections] 'gain:FP9x': unknown effect")
            && e.contains("session.toml"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn check_in_chromium(page: &Path, n_fig: usize) {
    let chromium = ["chromium", "chromium-browser"]
        .into_iter()
        .find(|c| Command::new(c).arg("--version").output().is_ok());
    let Some(chromium) = chromium else {
        if std::env::var("CI").map(|v| v == "true").unwrap_or(false) {
            panic!("chromium is not installed and CI=true: the report check cannot be skipped");
        }
        eprintln!("skipping the browser check: chromium not found");
        return;
    };
    let dom = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--virtual-time-budget=5000",
            "--dump-dom",
        ])
        .arg(page)
        .output()
        .unwrap();
    let dom = String::from_utf8_lossy(&dom.stdout);
    let body = &dom[dom.find("<body").expect("a body in the DOM")..];
    let body = &body[..body.find('>').unwrap()];
    assert!(
        body.contains(&format!("data-figures=\"{n_fig}/{n_fig}\""))
            && body.contains("data-report-ready=\"ok\""),
        "figures rendered by Chromium: {body}"
    );
}
