//! `biodyn report sts`: the page opens in headless Chromium without script errors,
//! every figure is drawn, every number printed in the page equals the summary tables,
//! the phases match the synthetic session's generating events, and the real vailá
//! trials (no seat plate, recordings starting mid-rise) degrade gracefully.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use biodyn::table::{Column, Table};

/// Figures every report has.
const FIGURES: [&str; 13] = [
    "fig-phases",
    "fig-fit",
    "fig-com-path",
    "fig-com-kinematics",
    "fig-sacrum",
    "fig-elbow",
    "fig-flexion",
    "fig-torques",
    "fig-forces",
    "fig-extensors",
    "fig-peaks",
    "fig-snapshots",
    "fig-animation",
];

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_biodyn"))
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("biodyn-report-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ci() -> bool {
    std::env::var("CI").map(|v| v == "true").unwrap_or(false)
}

/// The synthetic session (slow ×2, fast ×2, seat plate, generating events).
fn synthetic_session() -> Option<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_data/sts_session");
    if d.join("session.toml").is_file() {
        return Some(d);
    }
    if ci() {
        panic!("sample_data/sts_session is missing and CI=true");
    }
    eprintln!("skipping: sample_data/sts_session not found");
    None
}

/// `chromium` on PATH (`.ci/run` installs it); `None` (skip) outside CI.
fn chromium() -> Option<PathBuf> {
    for dir in std::env::var("PATH").unwrap_or_default().split(':') {
        let p = Path::new(dir).join("chromium");
        if p.is_file() {
            return Some(p);
        }
    }
    if ci() {
        panic!("chromium is not installed and CI=true (.ci/run installs it)");
    }
    eprintln!("skipping the browser checks: chromium not found");
    None
}

/// Run `biodyn report sts` and return (stdout, report folder).
fn report(session: &Path, work: &Path) -> (String, PathBuf) {
    let out = work.join("report");
    let o = bin()
        .args(["report", "sts"])
        .arg(session)
        .arg("--run-out")
        .arg(work.join("run"))
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        o.status.success(),
        "report failed: {stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    (stdout, out)
}

/// Load the page in headless Chromium: the DOM after the scripts ran, and the
/// browser's log. Also writes a screenshot next to the page (for people).
fn render(chrome: &Path, html: &Path) -> (String, String) {
    let url = format!("file://{}", html.canonicalize().unwrap().display());
    let o = Command::new(chrome)
        .args([
            "--headless",
            "--disable-gpu",
            "--no-sandbox",
            "--enable-logging=stderr",
            "--v=0",
            "--virtual-time-budget=3000",
            "--dump-dom",
        ])
        .arg(&url)
        .output()
        .unwrap();
    assert!(o.status.success(), "chromium failed");
    let shot = html.with_file_name("screenshot.png");
    let s = Command::new(chrome)
        .args([
            "--headless",
            "--disable-gpu",
            "--no-sandbox",
            "--hide-scrollbars",
            "--window-size=1400,3000",
        ])
        .arg(format!("--screenshot={}", shot.display()))
        .arg(&url)
        .output()
        .unwrap();
    assert!(s.status.success() && std::fs::metadata(&shot).unwrap().len() > 10_000);
    (
        String::from_utf8_lossy(&o.stdout).to_string(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

/// Attributes of every element with `class="num"` and its text.
fn numbers(dom: &str) -> Vec<(BTreeMap<String, String>, String)> {
    let mut out = Vec::new();
    let mut rest = dom;
    while let Some(i) = rest.find("<span class=\"num\"") {
        rest = &rest[i..];
        let end = rest.find('>').unwrap();
        let tag = &rest[..end];
        let close = rest.find("</span>").unwrap();
        let text = rest[end + 1..close].to_string();
        let mut attrs = BTreeMap::new();
        let mut t = tag;
        while let Some(a) = t.find(" data-") {
            t = &t[a + 6..];
            let eq = t.find("=\"").unwrap();
            let name = t[..eq].to_string();
            let v_end = t[eq + 2..].find('"').unwrap();
            let value = t[eq + 2..eq + 2 + v_end]
                .replace("&amp;", "&")
                .replace("&quot;", "\"")
                .replace("&lt;", "<")
                .replace("&gt;", ">");
            attrs.insert(name, value);
            t = &t[eq + 2 + v_end..];
        }
        out.push((attrs, text));
        rest = &rest[close..];
    }
    out
}

fn strs<'t>(t: &'t Table, name: &str) -> &'t [String] {
    match &t.columns[t.names.iter().position(|n| n == name).unwrap()] {
        Column::Str(v) => v,
        _ => panic!("{name}"),
    }
}

fn value(t: &Table, name: &str, row: usize) -> f64 {
    match &t.columns[t.names.iter().position(|n| n == name).unwrap()] {
        Column::F64(v) => v[row],
        Column::I64(v) => v[row] as f64,
        _ => panic!("{name}"),
    }
}

/// Every printed number equals its table cell: the exact value in `data-value`, and
/// the text rounded from it.
fn check_numbers(dom: &str, dir: &Path) -> usize {
    let tables: BTreeMap<&str, Table> = ["sts_summary", "sts_comparison", "sts_phases"]
        .into_iter()
        .map(|n| {
            (
                n,
                Table::read_parquet(&dir.join(format!("{n}.parquet"))).unwrap(),
            )
        })
        .collect();
    let nums = numbers(dom);
    assert!(!nums.is_empty(), "the page prints no table numbers");
    for (a, text) in &nums {
        let t = &tables[a["table"].as_str()];
        let keys: Vec<&str> = match a["table"].as_str() {
            "sts_phases" => vec!["trial", "phase"],
            _ => vec!["condition", "metric", "phase", "joint"],
        };
        let rows: Vec<usize> = (0..t.n_rows())
            .filter(|&r| keys.iter().all(|k| strs(t, k)[r] == a[*k]))
            .collect();
        assert_eq!(rows.len(), 1, "{a:?} matches {} rows", rows.len());
        let col = match a["stat"].as_str() {
            "start_s" | "end_s" | "duration_s" | "mean" | "sd" | "n" | "percent" | "difference"
            | "reference_mean" => a["stat"].as_str(),
            s => panic!("unknown stat {s}"),
        };
        let want = value(t, col, rows[0]);
        let shown: f64 = a["value"].parse().unwrap_or(f64::NAN);
        assert!(
            shown == want || (shown.is_nan() && want.is_nan()),
            "{a:?}: page {shown} vs table {want}"
        );
        if want.is_finite() {
            let decimals = text.split('.').nth(1).map(|d| d.len()).unwrap_or(0) as i32;
            let printed: f64 = text.parse().unwrap_or_else(|_| panic!("text {text:?}"));
            assert!(
                (printed - want).abs() <= 0.5 * 10f64.powi(-decimals) * (1.0 + 1e-9),
                "{a:?}: text {text} vs {want}"
            );
        } else {
            assert_eq!(text, "–", "{a:?}");
        }
    }
    nums.len()
}

/// The page loaded without script errors and every figure has a drawn `<svg>`.
fn check_page(dom: &str, log: &str) {
    assert!(
        dom.contains("data-report-ready=\"ok\""),
        "page not ready: {}",
        &dom[..dom.len().min(400)]
    );
    assert!(!dom.contains("data-js-errors=\""), "script errors");
    if let Some(line) = log.lines().find(|l| l.contains("CONSOLE")) {
        panic!("browser console: {line}");
    }
    let drawn = format!("data-figures=\"{n}/{n}\"", n = FIGURES.len());
    assert!(dom.contains(&drawn), "not every figure drawn ({drawn})");
    for id in FIGURES {
        let at = dom
            .find(&format!("id=\"{id}\""))
            .unwrap_or_else(|| panic!("{id} missing"));
        let fig = &dom[at..];
        let fig = &fig[..fig.find("</figure>").unwrap()];
        let bbox = fig
            .split("data-bbox=\"")
            .nth(1)
            .or_else(|| dom[..at].rfind("data-bbox=\"").map(|b| &dom[b + 11..]))
            .unwrap();
        let (w, h) = bbox[..bbox.find('"').unwrap()].split_once('x').unwrap();
        assert!(
            w.parse::<f64>().unwrap() > 100.0 && h.parse::<f64>().unwrap() > 100.0,
            "{id}: empty bounding box {w}×{h}"
        );
        let drawn_elements = fig.matches("<polyline").count()
            + fig.matches("<line").count()
            + fig.matches("<rect").count();
        assert!(drawn_elements > 5, "{id}: only {drawn_elements} elements");
    }
}

fn phase_row(t: &Table, trial: &str, phase: &str) -> usize {
    (0..t.n_rows())
        .find(|&r| strs(t, "trial")[r] == trial && strs(t, "phase")[r] == phase)
        .unwrap_or_else(|| panic!("{trial} {phase}"))
}

#[test]
fn synthetic_session_report_opens_and_matches_its_tables_and_events() {
    let Some(session) = synthetic_session() else {
        return;
    };
    let work = tmpdir("synthetic");
    let (stdout, out) = report(&session, &work);
    assert!(stdout.contains("pipeline run into"), "{stdout}");
    // A second call finds the outputs fresh.
    let (again, _) = report(&session, &work);
    assert!(again.contains("are fresh"), "{again}");
    for t in [
        "sts_phases",
        "sts_peaks",
        "sts_metrics",
        "sts_summary",
        "sts_comparison",
    ] {
        for ext in ["csv", "parquet"] {
            assert!(out.join(format!("{t}.{ext}")).is_file(), "{t}.{ext}");
        }
    }
    // Phase boundaries vs the generating events (C3D), within 2 frames.
    let phases = Table::read_parquet(&out.join("sts_phases.parquet")).unwrap();
    let cfg: toml::Value =
        toml::from_str(&std::fs::read_to_string(session.join("session.toml")).unwrap()).unwrap();
    let mut worst: f64 = 0.0;
    let mut report_lines = Vec::new();
    for tr in cfg["trial"].as_array().unwrap() {
        let file = tr["file"].as_str().unwrap();
        let name = Path::new(file)
            .file_stem()
            .unwrap()
            .to_string_lossy()
            .to_string();
        let trial = biodyn::io::read_trial(session.join(file)).unwrap();
        let rate = trial.point_rate_hz;
        let ev = |label: &str| {
            trial
                .events
                .iter()
                .find(|e| e.label == label)
                .unwrap_or_else(|| panic!("{name}: no event {label}"))
                .time_s
        };
        for (label, phase, col) in [
            ("Rise onset", "transient_1", "start_s"),
            ("Seat-off", "transient_2", "start_s"),
            ("Standing", "standing", "start_s"),
        ] {
            let r = phase_row(&phases, &name, phase);
            let got = value(&phases, col, r);
            let d = (got - ev(label)) * rate;
            report_lines.push(format!("{name} {label}: {d:+.2} frames"));
            worst = worst.max(d.abs());
            assert!(
                d.abs() <= 2.0,
                "{name} {label}: detected {got:.4} s, event {:.4} s ({d:+.2} frames)",
                ev(label)
            );
            assert_eq!(strs(&phases, "status")[r], "complete", "{name} {phase}");
        }
    }
    eprintln!(
        "phase boundaries vs events: worst {worst:.2} frames\n{}",
        report_lines.join("\n")
    );
    // Fast needs larger hip + knee extensor peaks than slow.
    let cmp = Table::read_parquet(&out.join("sts_comparison.parquet")).unwrap();
    let r = (0..cmp.n_rows())
        .find(|&r| {
            strs(&cmp, "metric")[r] == "peak_extensor_moment"
                && strs(&cmp, "phase")[r] == "rise"
                && strs(&cmp, "joint")[r] == "hips+knees"
        })
        .expect("fast vs slow comparison");
    assert_eq!(strs(&cmp, "condition")[r], "fast");
    assert_eq!(strs(&cmp, "reference")[r], "slow");
    assert!(value(&cmp, "percent", r) > 0.0);
    let Some(chrome) = chromium() else {
        return;
    };
    let (dom, log) = render(&chrome, &out.join("sts_report.html"));
    check_page(&dom, &log);
    let n = check_numbers(&dom, &out);
    assert!(n > 100, "only {n} numbers");
    assert!(dom.contains("slow") && dom.contains("fast"));
    // Slow green, fast blue.
    assert!(dom.contains("#228b22") && dom.contains("#1f5ac8"));
}

/// A session folder for the two vailá trials (child, 14.5 kg, 1.03 m; both feet on
/// plate 3, assigned to the left foot; no seat plate).
fn vaila_session(shared: &Path, dir: &Path) {
    let src = shared.join("data/real/vaila-sit-to-stand");
    for f in ["sts_trial4_LC05.c3d", "sts_trial5_LC05.c3d"] {
        std::fs::copy(src.join(f), dir.join(f)).unwrap();
    }
    let sts = biodyn::pipeline::config::BUILTIN_PIPELINES
        .iter()
        .find(|(n, _)| *n == "sts")
        .unwrap()
        .1;
    std::fs::write(
        dir.join("pipe.toml"),
        sts.replace("markers = \"static\"", "markers = \"motion\"")
            .replace("segment_lengths = false", "segment_lengths = true"),
    )
    .unwrap();
    let mut s = String::from(
        "pipeline = \"pipe.toml\"\n[subject]\nid = \"LC05\"\nmass_kg = 14.5\nheight_m = 1.03\nsex = \"male\"\n[model]\nname = \"sts13pig\"\n",
    );
    for f in ["sts_trial4_LC05.c3d", "sts_trial5_LC05.c3d"] {
        s += &format!("[[trial]]\nfile = \"{f}\"\ncondition = \"self-paced\"\n");
    }
    s += "[[plate]]\nnumber = 3\nbody = \"foot_l\"\n";
    for p in [1, 2, 4] {
        s += &format!("[[plate]]\nnumber = {p}\nbody = \"none\"\n");
    }
    std::fs::write(dir.join("session.toml"), s).unwrap();
}

#[test]
fn real_vaila_trials_without_a_seat_plate_degrade_gracefully() {
    let Some(shared) = crate::util::shared_dir() else {
        return;
    };
    let work = tmpdir("vaila");
    let session = work.join("session");
    std::fs::create_dir_all(&session).unwrap();
    vaila_session(&shared, &session);
    let (stdout, out) = report(&session, &work);
    assert!(stdout.contains("no seat plate"), "{stdout}");
    assert!(stdout.contains("Only one condition"), "{stdout}");
    let phases = Table::read_parquet(&out.join("sts_phases.parquet")).unwrap();
    for trial in ["sts_trial4_LC05", "sts_trial5_LC05"] {
        // The recordings start mid-rise with the seat already unloaded.
        for (phase, status) in [
            ("seated", "missing"),
            ("transient_1", "missing"),
            ("transient_2", "partial"),
            ("standing", "complete"),
        ] {
            let r = phase_row(&phases, trial, phase);
            assert_eq!(strs(&phases, "status")[r], status, "{trial} {phase}");
        }
    }
    // One condition: a summary, no comparison.
    let cmp = Table::read_parquet(&out.join("sts_comparison.parquet")).unwrap();
    assert_eq!(cmp.n_rows(), 0);
    let sum = Table::read_parquet(&out.join("sts_summary.parquet")).unwrap();
    let r = (0..sum.n_rows())
        .find(|&r| {
            strs(&sum, "metric")[r] == "peak_extensor_moment"
                && strs(&sum, "phase")[r] == "transient_2"
                && strs(&sum, "joint")[r] == "hips+knees"
        })
        .unwrap();
    assert_eq!(value(&sum, "n", r), 2.0);
    let peak = value(&sum, "mean", r);
    assert!(
        peak > 0.5 && peak < 5.0,
        "hip + knee extensor peak {peak} N·m/kg"
    );
    // Stale outputs are re-run: change the pipeline file.
    let pipe = session.join("pipe.toml");
    let text = std::fs::read_to_string(&pipe).unwrap();
    std::fs::write(&pipe, text + "\n# edited\n").unwrap();
    let (again, _) = report(&session, &work);
    assert!(
        again.contains("pipeline run into") && again.contains("changed"),
        "{again}"
    );
    let Some(chrome) = chromium() else {
        return;
    };
    let (dom, log) = render(&chrome, &out.join("sts_report.html"));
    check_page(&dom, &log);
    check_numbers(&dom, &out);
}
