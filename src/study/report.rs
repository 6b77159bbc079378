//! The arm study report: one self-contained HTML file with inline SVG figures, built
//! from the same values as the tables (every number in a table cell carries the
//! table's exact value in `data-v`, written like the CSV writer writes it).

use std::fmt::Write;

use super::config::Study;
use super::figures::{PALETTE, Panel, Series, render};
use super::process::{JOINTS, SEGMENTS};
use super::tables::{Comparison, RANKING_CRITERION, TrialRun};

/// What the report is built from.
pub struct ReportInput<'a> {
    /// The study.
    pub study: &'a Study,
    /// Trials in study order.
    pub trials: &'a [TrialRun],
    /// Table I, consistency, ranking.
    pub comparison: &'a Comparison,
}

/// HTML-escape text.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A number as the CSV writer writes it (shortest round trip; empty for NaN).
pub fn exact(v: f64) -> String {
    if v.is_finite() {
        zmij::Buffer::new().format_finite(v).to_string()
    } else {
        String::new()
    }
}

fn td(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!(
            "<td class=\"num\" data-v=\"{}\">{:.*}</td>",
            exact(v),
            decimals,
            v
        )
    } else {
        "<td class=\"num\" data-v=\"\">—</td>".to_string()
    }
}

const JOINT_TITLE: [&str; 3] = ["Shoulder", "Elbow", "Wrist"];

fn subject_index(study: &Study, id: &str) -> usize {
    study
        .config
        .subjects
        .iter()
        .position(|s| s.id == id)
        .unwrap_or(0)
}

fn trial_alpha(k: usize) -> f64 {
    [1.0, 0.7, 0.45, 0.3][k.min(3)]
}

/// Figures: (id, title, caption, svg).
pub fn figures(inp: &ReportInput) -> Vec<(String, String, String, String)> {
    let study = inp.study;
    let ok: Vec<&TrialRun> = inp.trials.iter().filter(|t| t.result.is_ok()).collect();
    let mut out = Vec::new();
    let mut trial_no = std::collections::BTreeMap::<String, usize>::new();
    let mut order = Vec::new();
    for t in &ok {
        let n = trial_no.entry(t.planned.subject_id.clone()).or_insert(0);
        order.push(*n);
        *n += 1;
    }
    let series_for = |get: &dyn Fn(&TrialRun, usize) -> f64| -> Vec<Series> {
        ok.iter()
            .zip(&order)
            .map(|(t, &k)| {
                let o = t.result.as_ref().expect("ok");
                let si = subject_index(study, &t.planned.subject_id);
                let xy = (0..o.time_s.len())
                    .map(|f| (o.time_s[f], get(t, f)))
                    .collect();
                Series::line(
                    (k == 0).then(|| t.planned.subject_id.clone()),
                    PALETTE[si % PALETTE.len()],
                    trial_alpha(k),
                    xy,
                )
            })
            .collect()
    };
    for j in 0..3 {
        let panel = Panel {
            title: format!("{} joint torque, all subjects and trials", JOINT_TITLE[j]),
            x_label: "time from the first common sample (s)".into(),
            y_label: format!("{} torque (N·m)", JOINTS[j]),
            series: series_for(&|t, f| t.result.as_ref().expect("ok").torques[f].rnea[j]),
            ..Default::default()
        };
        out.push((
            format!("fig-torque-{}", JOINTS[j]),
            format!("{} torque: subjects compared (cf. seed 002 Fig. {})", JOINT_TITLE[j], 8 + j),
            format!(
                "RNEA {} torque of arm3 with each subject's Table II parameters (and the held object). One colour per subject; trial 1 opaque, trials 2 and 3 lighter. Positive torque raises the distal segment.",
                JOINTS[j]
            ),
            render(&[panel], 1100, 380),
        ));
    }
    let panels: Vec<Panel> = (0..3)
        .map(|j| Panel {
            title: format!("{} angle (planar, filtered)", JOINT_TITLE[j]),
            x_label: "time from the first common sample (s)".into(),
            y_label: format!("{} angle (deg)", JOINTS[j]),
            series: series_for(&|t, f| t.result.as_ref().expect("ok").q[j][f].to_degrees()),
            ..Default::default()
        })
        .collect();
    out.push((
        "fig-angles".into(),
        "Joint angles".into(),
        "Planar arm3 joint angles from the calibrated IMUs after the zero-phase low-pass: shoulder from the horizontal, elbow and wrist relative to the proximal segment, positive raising the distal end.".into(),
        render(&panels, 1100, 300),
    ));
    if let Some(t) = ok.first() {
        let o = t.result.as_ref().expect("ok");
        let panels: Vec<Panel> = (0..3)
            .map(|j| {
                let tt = |g: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
                    (0..o.time_s.len()).map(|f| (o.time_s[f], g(f))).collect()
                };
                let every: Vec<(f64, f64)> = (0..o.time_s.len())
                    .step_by(6)
                    .map(|f| (o.time_s[f], o.torques[f].closed[j]))
                    .collect();
                Panel {
                    title: format!("{} torque and its parts", JOINT_TITLE[j]),
                    x_label: "time from the first common sample (s)".into(),
                    y_label: "torque (N·m)".into(),
                    series: vec![
                        Series::line(
                            Some("RNEA".into()),
                            PALETTE[0],
                            1.0,
                            tt(&|f| o.torques[f].rnea[j]),
                        ),
                        Series {
                            label: Some("closed form B q̈ + C q̇ + g".into()),
                            color: PALETTE[3],
                            alpha: 0.9,
                            width: 1,
                            points_only: true,
                            xy: every,
                        },
                        Series::line(
                            Some("gravity g(q)".into()),
                            PALETTE[2],
                            0.9,
                            tt(&|f| o.torques[f].gravity[j]),
                        ),
                        Series::line(
                            Some("inertial B(q) q̈".into()),
                            PALETTE[1],
                            0.9,
                            tt(&|f| o.torques[f].inertial[j]),
                        ),
                        Series::line(
                            Some("Coriolis/centrifugal C q̇".into()),
                            PALETTE[4],
                            0.9,
                            tt(&|f| o.torques[f].coriolis[j]),
                        ),
                    ],
                    ..Default::default()
                }
            })
            .collect();
        out.push((
            "fig-parts".into(),
            format!(
                "RNEA vs closed form, subject {} trial {} (cf. seed 002 Figs. 5–7)",
                t.planned.subject_id, t.planned.trial_id
            ),
            format!(
                "Seed 002 compares its LifeMOD simulation with its Newton–Euler model; here the recursive Newton–Euler torques of arm3 are compared with the independently derived closed form (points, every 6th frame; largest difference {:.1e} N·m), with the gravity, inertial and Coriolis parts.",
                o.closed_vs_rnea_nm
            ),
            render(&panels, 1100, 320),
        ));
    }
    let cats: Vec<String> = study.config.subjects.iter().map(|s| s.id.clone()).collect();
    let panels: Vec<Panel> = (0..3)
        .map(|j| {
            let mut series = Vec::new();
            for (si, s) in study.config.subjects.iter().enumerate() {
                let pts: Vec<f64> = inp
                    .comparison
                    .peaks
                    .iter()
                    .filter(|p| p.subject == s.id && p.joint == JOINTS[j])
                    .map(|p| p.peak_nm)
                    .collect();
                let n = pts.len().max(1) as f64;
                let xy = pts
                    .iter()
                    .enumerate()
                    .map(|(k, &v)| (si as f64 + 1.0 + 0.12 * (k as f64 - 0.5 * (n - 1.0)), v))
                    .collect();
                series.push(Series {
                    label: None,
                    color: PALETTE[si % PALETTE.len()],
                    alpha: 1.0,
                    width: 1,
                    points_only: true,
                    xy,
                });
                if let Some(c) = inp
                    .comparison
                    .consistency
                    .iter()
                    .find(|c| c.subject == s.id && c.joint == JOINTS[j])
                {
                    let x = si as f64 + 1.0;
                    series.push(Series::line(
                        None,
                        RGBColor(60, 60, 60),
                        1.0,
                        vec![(x - 0.3, c.mean_nm), (x + 0.3, c.mean_nm)],
                    ));
                }
            }
            Panel {
                title: format!(
                    "{} peak |torque| per trial (bar: subject mean)",
                    JOINT_TITLE[j]
                ),
                x_label: "subject".into(),
                y_label: "peak |torque| (N·m)".into(),
                series,
                x_categories: cats.clone(),
            }
        })
        .collect();
    out.push((
        "fig-peaks".into(),
        "Peak torques and consistency (Table I)".into(),
        "Each dot is one trial's peak |torque| (Table I); the grey bar is the subject's mean. A tight cluster means a consistent subject.".into(),
        render(&panels, 1100, 260),
    ));
    let panels: Vec<Panel> = (0..3)
        .map(|k| Panel {
            title: format!("{} out-of-plane angle", SEGMENTS[k].replace('_', " ")),
            x_label: "time from the first common sample (s)".into(),
            y_label: "out of plane (deg)".into(),
            series: series_for(&|t, f| {
                t.result.as_ref().expect("ok").raw.out_of_plane[k][f].to_degrees()
            }),
            ..Default::default()
        })
        .collect();
    out.push((
        "fig-out-of-plane".into(),
        "Out-of-plane motion".into(),
        format!(
            "Angle between each segment's hinge axis and the normal of the plane of motion found from the data. The planar arm3 angles are projections; above {:.0}° a trial is flagged.",
            study.config.study.out_of_plane_warn_deg
        ),
        render(&panels, 1100, 240),
    ));
    out
}

use plotters::style::RGBColor;

/// Render the report.
pub fn render_html(inp: &ReportInput) -> String {
    let study = inp.study;
    let c = inp.comparison;
    let mut h = String::new();
    let name = esc(&study.config.study.name);
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{name} — biodyn arm report</title>\n<style>\n\
         body{{font-family:sans-serif;max-width:1180px;margin:1.5em auto;padding:0 1em;color:#222;line-height:1.4}}\n\
         table{{border-collapse:collapse;margin:0.8em 0 1.4em}} th,td{{border:1px solid #bbb;padding:3px 8px}}\n\
         th{{background:#eef2f7}} td.num{{text-align:right;font-variant-numeric:tabular-nums}}\n\
         figure{{margin:1.2em 0 2em}} figure svg{{max-width:100%;height:auto;border:1px solid #ddd}}\n\
         figcaption{{font-size:0.92em;color:#444;margin-top:0.3em}} .bad{{color:#b00020}} .note{{color:#8a5a00}}\n\
         code{{background:#f3f3f3;padding:0 3px}}\n</style></head><body>\n\
         <h1>{name}</h1>\n<p>{}</p>\n",
        esc(&study.config.study.description)
    );
    let n_ok = inp.trials.iter().filter(|t| t.result.is_ok()).count();
    let _ = writeln!(
        h,
        "<p id=\"summary\">{} of {} trials processed; {} subjects; common clock {} Hz; orientation source <code>{}</code>; joint rates from <code>{}</code>; low-pass {} Hz (zero-phase Butterworth, order {} per pass). Written by biodyn {} (<code>biodyn arm report</code>).</p>",
        n_ok,
        inp.trials.len(),
        study.config.subjects.len(),
        study.config.study.rate_hz,
        format!("{:?}", study.config.study.orientation).to_lowercase(),
        format!("{:?}", study.config.study.derivatives).to_lowercase(),
        study.config.study.cutoff_hz,
        study.config.study.filter_order,
        env!("CARGO_PKG_VERSION")
    );
    let failed: Vec<&TrialRun> = inp.trials.iter().filter(|t| t.result.is_err()).collect();
    if !failed.is_empty() {
        let _ = writeln!(h, "<h2 class=\"bad\">Failed trials</h2><ul id=\"failed\">");
        for t in failed {
            let _ = writeln!(
                h,
                "<li class=\"bad\">{}</li>",
                esc(t.result.as_ref().expect_err("failed trial"))
            );
        }
        let _ = writeln!(h, "</ul>");
    }
    // Table I.
    let mut trial_ids: Vec<String> = Vec::new();
    for t in inp.trials {
        if !trial_ids.contains(&t.planned.trial_id) {
            trial_ids.push(t.planned.trial_id.clone());
        }
    }
    let nt = trial_ids.len();
    let _ = writeln!(
        h,
        "<h2>Table I — peak joint torque (N·m) for each trial of each subject</h2>\n<p>Peak of |τ| over the trial (RNEA on arm3), as in seed 002 Table I. Columns T1…T{nt} are the trials.</p>\n<table id=\"table-i\"><thead><tr><th rowspan=\"2\">Sub</th>"
    );
    for jt in JOINT_TITLE {
        let _ = write!(h, "<th colspan=\"{nt}\">{jt}</th>");
    }
    let _ = write!(h, "</tr><tr>");
    for _ in 0..3 {
        for t in &trial_ids {
            let _ = write!(h, "<th>{}</th>", esc(t));
        }
    }
    let _ = writeln!(h, "</tr></thead><tbody>");
    for s in &study.config.subjects {
        let _ = write!(h, "<tr data-subject=\"{0}\"><th>{0}</th>", esc(&s.id));
        for j in JOINTS {
            for t in &trial_ids {
                let v = c
                    .peaks
                    .iter()
                    .find(|p| p.subject == s.id && &p.trial == t && p.joint == j)
                    .map(|p| p.peak_nm)
                    .unwrap_or(f64::NAN);
                h.push_str(&td(v, 2).replacen(
                    "<td",
                    &format!("<td data-trial=\"{}\" data-joint=\"{}\"", esc(t), j),
                    1,
                ));
            }
        }
        let _ = writeln!(h, "</tr>");
    }
    let _ = writeln!(h, "</tbody></table>");
    // Consistency.
    let _ = writeln!(
        h,
        "<h2>Consistency across trials</h2>\n<p>Mean, sample standard deviation and coefficient of variation (CV = SD / mean) of each subject's peak |torque| across trials.</p>\n<table id=\"consistency\"><thead><tr><th rowspan=\"2\">Sub</th>"
    );
    for jt in JOINT_TITLE {
        let _ = write!(h, "<th colspan=\"3\">{jt}</th>");
    }
    let _ = write!(h, "</tr><tr>");
    for _ in 0..3 {
        let _ = write!(h, "<th>mean (N·m)</th><th>SD (N·m)</th><th>CV (%)</th>");
    }
    let _ = writeln!(h, "</tr></thead><tbody>");
    for s in &study.config.subjects {
        let _ = write!(h, "<tr data-subject=\"{0}\"><th>{0}</th>", esc(&s.id));
        for j in JOINTS {
            if let Some(r) = c
                .consistency
                .iter()
                .find(|r| r.subject == s.id && r.joint == j)
            {
                h.push_str(&td(r.mean_nm, 3));
                h.push_str(&td(r.sd_nm, 3));
                h.push_str(&td(r.cv_percent, 1));
            }
        }
        let _ = writeln!(h, "</tr>");
    }
    let _ = writeln!(h, "</tbody></table>");
    // Ranking.
    let _ = writeln!(
        h,
        "<h2>Ranking by effort and consistency</h2>\n<p id=\"criterion\"><b>Criterion.</b> {}</p>\n<table id=\"ranking\"><thead><tr><th>overall rank</th><th>subject</th><th>effort (N·m)</th><th>consistency: mean CV (%)</th><th>effort rank</th><th>consistency rank</th></tr></thead><tbody>",
        esc(RANKING_CRITERION)
    );
    let mut rk: Vec<_> = c.ranking.iter().collect();
    rk.sort_by_key(|r| r.rank_overall);
    for r in rk {
        let _ = writeln!(
            h,
            "<tr data-subject=\"{0}\"><td class=\"num\">{1}</td><th>{0}</th>{2}{3}<td class=\"num\">{4}</td><td class=\"num\">{5}</td></tr>",
            esc(&r.subject),
            r.rank_overall,
            td(r.effort_nm, 3),
            td(r.consistency_cv_percent, 1),
            r.rank_effort,
            r.rank_consistency
        );
    }
    let _ = writeln!(h, "</tbody></table>");
    // Figures.
    let figs = figures(inp);
    let _ = writeln!(h, "<h2>Figures</h2>");
    for (id, title, caption, svg) in &figs {
        let _ = writeln!(
            h,
            "<figure id=\"{id}\" class=\"fig\"><h3>{}</h3>\n{svg}\n<figcaption>{}</figcaption></figure>",
            esc(title),
            esc(caption)
        );
    }
    // Quality.
    let _ = writeln!(
        h,
        "<h2>Trials: orientation, calibration, plane of motion, synchronisation</h2>\n<table id=\"quality\"><thead><tr><th>subject</th><th>trial</th><th>status</th><th>frames</th><th>orientation / rates</th><th>planarity</th><th>plane tilt (deg)</th><th>max out-of-plane (deg)</th><th>misalignment UA/LA/H (deg)</th><th>dropped / out-of-order samples</th><th>|closed form − RNEA| (N·m)</th></tr></thead><tbody>"
    );
    for t in inp.trials {
        match &t.result {
            Ok(o) => {
                let oop = o.out_of_plane_deg.iter().map(|x| x.1).fold(0.0, f64::max);
                let m = o.calibration.segments.map(|s| s.misalignment_deg);
                let _ = writeln!(
                    h,
                    "<tr><td>{}</td><td>{}</td><td>ok</td><td class=\"num\">{}</td><td>{} / {}</td>{}{}{}<td class=\"num\">{:.1} / {:.1} / {:.1}</td><td class=\"num\">{} / {}</td><td class=\"num\">{:.1e}</td></tr>",
                    esc(&t.planned.subject_id),
                    esc(&t.planned.trial_id),
                    o.time_s.len(),
                    o.orientation_used,
                    o.derivatives_used,
                    td(o.calibration.plane.planarity, 4),
                    td(o.calibration.plane.tilt_deg, 2),
                    td(oop, 2),
                    m[0],
                    m[1],
                    m[2],
                    o.sync_sensors.iter().map(|r| r.dropped).sum::<usize>(),
                    o.sync_sensors.iter().map(|r| r.out_of_order).sum::<usize>(),
                    o.closed_vs_rnea_nm
                );
            }
            Err(e) => {
                let _ = writeln!(
                    h,
                    "<tr class=\"bad\"><td>{}</td><td>{}</td><td colspan=\"9\">failed: {}</td></tr>",
                    esc(&t.planned.subject_id),
                    esc(&t.planned.trial_id),
                    esc(e)
                );
            }
        }
    }
    let _ = writeln!(h, "</tbody></table>");
    let notes: Vec<String> = inp
        .trials
        .iter()
        .filter_map(|t| t.result.as_ref().ok().map(|o| (t, o)))
        .flat_map(|(t, o)| {
            o.notes
                .iter()
                .map(move |n| format!("{} {}: {}", t.planned.subject_id, t.planned.trial_id, n))
        })
        .collect();
    if !notes.is_empty() {
        let _ = writeln!(h, "<h3>Notes</h3><ul>");
        for n in notes {
            let _ = writeln!(h, "<li class=\"note\">{}</li>", esc(&n));
        }
        let _ = writeln!(h, "</ul>");
    }
    let _ = writeln!(
        h,
        "<h2>Method</h2>\n<p>Sensors are resampled onto one clock by their time stamps (out-of-order samples sorted, duplicates dropped, gaps interpolated and counted). Orientations are the devices' quaternions when every sensor has them, otherwise Madgwick MARG fusion (gain β = {}, gyroscope bias from the reference posture). Each sensor's mounting on its segment is calibrated from the reference posture; the plane of motion is the principal axis of the segments' rotations since the reference. The planar shoulder, elbow and wrist angles are the segments' long axes projected onto that plane; torques come from RNEA on arm3 with each subject's Table II segments, cross-checked against the closed form B(q)q̈ + C(q,q̇)q̇ + g(q). Details: <code>docs/methods/imu.md</code>. Tables: <code>arm_angles</code>, <code>arm_torques</code>, <code>arm_peaks</code>, <code>arm_consistency</code>, <code>arm_ranking</code>, <code>arm_quality</code> (CSV and Parquet beside this file).</p>",
        study.config.fusion.beta
    );
    let _ = writeln!(
        h,
        "<p id=\"figure-check\" data-figures=\"{}\" data-rendered=\"\"></p>\n<script>\n(function(){{var f=document.querySelectorAll('figure.fig');var ok=0;f.forEach(function(x){{var s=x.querySelector('svg');if(s){{var b=s.getBBox();if(b.width>100&&b.height>100&&s.querySelectorAll('text').length>3)ok++;}}}});var p=document.getElementById('figure-check');p.setAttribute('data-rendered',String(ok));p.textContent=ok+' of '+f.length+' figures rendered';}})();\n</script>\n</body></html>",
        figs.len()
    );
    h
}
