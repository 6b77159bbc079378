//! The self-contained HTML page of the STS report: inline SVG figures, the summary
//! tables' numbers (each printed number carries the table, key and exact value it
//! comes from in `data-*` attributes, so a test can check the page against the
//! tables), a small animation player, no network access.
//!
//! After loading, the page's script sets `data-report-ready="ok"` on `<body>` (or
//! `"error"`, with the messages in `data-js-errors`) and `data-figures="N/M"`: the
//! number of figures whose `<svg>` has a non-empty bounding box.

use std::fmt::Write as _;

use super::figures::{self, Context, Figure};
use super::phases::{Phase, Status};
use super::sts::{Align, ComparisonRow, GROUPS, SummaryRow, TrialAnalysis};
use super::svg::{condition_colour, hex};
use crate::pipeline::config::ComVelocity;
use crate::pipeline::runner::Plan;

/// Escape text for HTML.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Printed form of a number: 3 significant digits (0 decimals from 100, 1 from 10,
/// 2 from 1, else 3); `–` when not finite.
pub fn fmt_num(v: f64) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    let a = v.abs();
    let s = if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    };
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// A number taken from a table: `<span class="num" data-table=… data-key… data-value=…>`.
fn num(table: &str, attrs: &[(&str, &str)], stat: &str, v: f64, signed: bool) -> String {
    let mut a = String::new();
    for (k, val) in attrs {
        let _ = write!(a, " data-{k}=\"{}\"", escape(val));
    }
    let text = if signed && v.is_finite() && v > 0.0 {
        format!("+{}", fmt_num(v))
    } else {
        fmt_num(v)
    };
    format!(
        "<span class=\"num\" data-table=\"{table}\"{a} data-stat=\"{stat}\" data-value=\"{}\">{text}</span>",
        if v.is_finite() {
            format!("{v:?}")
        } else {
            "NaN".into()
        }
    )
}

fn summary_num(r: &SummaryRow, stat: &str) -> String {
    let v = match stat {
        "mean" => r.mean,
        "sd" => r.sd,
        _ => r.n as f64,
    };
    num(
        "sts_summary",
        &[
            ("condition", &r.condition),
            ("metric", &r.metric),
            ("phase", &r.phase),
            ("joint", &r.joint),
        ],
        stat,
        v,
        false,
    )
}

fn comparison_num(r: &ComparisonRow, stat: &str) -> String {
    let v = match stat {
        "percent" => r.percent,
        "difference" => r.difference,
        "mean" => r.mean,
        _ => r.reference_mean,
    };
    num(
        "sts_comparison",
        &[
            ("condition", &r.condition),
            ("metric", &r.metric),
            ("phase", &r.phase),
            ("joint", &r.joint),
        ],
        stat,
        v,
        matches!(stat, "percent" | "difference"),
    )
}

/// Everything the page shows.
pub struct StsPage<'a> {
    /// The resolved session.
    pub plan: &'a Plan,
    /// The pipeline outputs' provenance.
    pub provenance: &'a serde_json::Value,
    /// Trials.
    pub trials: &'a [TrialAnalysis],
    /// Conditions in report order.
    pub conditions: &'a [String],
    /// `sts_summary` rows.
    pub summary: &'a [SummaryRow],
    /// `sts_comparison` rows.
    pub comparison: &'a [ComparisonRow],
    /// Trials that could not be reported.
    pub failed: &'a [(String, String)],
    /// Why the pipeline was re-run.
    pub reran: &'a [String],
}

/// The built page.
pub struct Built {
    /// HTML text.
    pub html: String,
    /// Figures (also inline in the page).
    pub figures: Vec<Figure>,
    /// Summary sentences as plain text.
    pub summary_text: Vec<String>,
}

const CSS: &str = r#"
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,"DejaVu Sans",sans-serif;margin:0;color:#1b1b1b;background:#fafafa}
main{max-width:1240px;margin:0 auto;padding:18px 28px 60px;background:#fff}
h1{font-size:26px;margin:8px 0 4px}h2{font-size:21px;margin:34px 0 8px;border-bottom:2px solid #ddd;padding-bottom:4px}
h3{font-size:16px;margin:18px 0 6px}
p,li{font-size:15px;line-height:1.45}
.meta{color:#555;font-size:13px}
table{border-collapse:collapse;margin:8px 0 14px;font-size:13px}
th,td{border:1px solid #ddd;padding:3px 7px;text-align:right;vertical-align:top}
th{background:#f2f2f2}td.l,th.l{text-align:left}
figure{margin:14px 0 22px}figcaption{font-size:13px;color:#444;margin-top:4px;max-width:1100px}
.swatch{display:inline-block;width:12px;height:12px;border-radius:2px;margin-right:4px;vertical-align:-1px}
.note{color:#7a4b00}
#summary-list li{margin:4px 0}
nav a{margin-right:12px;font-size:14px}
.controls{font-size:14px;margin:6px 0}.controls button{font-size:14px;padding:2px 10px}
"#;

impl StsPage<'_> {
    fn ctx(&self) -> Context<'_> {
        Context {
            trials: self.trials,
            conditions: self.conditions,
            align: Align::common(self.trials),
            body_weight_n: self.plan.session.config.subject.mass_kg
                * self.plan.model.gravity().norm(),
        }
    }

    fn row(&self, cond: &str, metric: &str, phase: &str, joint: &str) -> Option<&SummaryRow> {
        self.summary.iter().find(|r| {
            r.condition == cond && r.metric == metric && r.phase == phase && r.joint == joint
        })
    }

    fn cmp(&self, cond: &str, metric: &str, phase: &str, joint: &str) -> Option<&ComparisonRow> {
        self.comparison.iter().find(|r| {
            r.condition == cond && r.metric == metric && r.phase == phase && r.joint == joint
        })
    }

    fn swatch(&self, cond: &str) -> String {
        format!(
            "<span class=\"swatch\" style=\"background:{}\"></span>{}",
            hex(condition_colour(cond, self.conditions)),
            escape(cond)
        )
    }

    /// `mean ± sd` of a summary row, or `–`.
    fn mean_sd(&self, cond: &str, metric: &str, phase: &str, joint: &str) -> String {
        match self.row(cond, metric, phase, joint) {
            Some(r) if r.n > 1 => format!("{} ± {}", summary_num(r, "mean"), summary_num(r, "sd")),
            Some(r) => summary_num(r, "mean"),
            None => "–".into(),
        }
    }

    /// Summary sentences (HTML).
    fn summary_items(&self) -> Vec<String> {
        let mut out = Vec::new();
        let conds = self.conditions;
        let n_complete = self
            .trials
            .iter()
            .filter(|t| t.phases.span(Phase::Rise).status == Status::Complete)
            .count();
        out.push(format!(
            "{} trial(s) in {} condition(s) ({}); all four phases found in {} of them{}.",
            self.trials.len(),
            conds.len(),
            conds
                .iter()
                .map(|c| format!(
                    "{}: {}",
                    escape(c),
                    self.trials
                        .iter()
                        .filter(|t| &t.data.condition == c)
                        .count()
                ))
                .collect::<Vec<_>>()
                .join(", "),
            n_complete,
            if n_complete < self.trials.len() {
                " (see the notes for what the others lack)"
            } else {
                ""
            }
        ));
        let group_label = |k: &str| {
            GROUPS
                .iter()
                .find(|g| g.0 == k)
                .map(|g| g.1)
                .unwrap_or(k)
                .to_string()
        };
        if conds.len() >= 2 {
            let rf = &conds[0];
            for c in &conds[1..] {
                if let Some(r) = self.cmp(c, "duration", "rise", "-") {
                    out.push(format!(
                        "Rise (onset → standing): {c} {} s vs {rf} {} s ({} %).",
                        comparison_num(r, "mean"),
                        comparison_num(r, "reference_mean"),
                        comparison_num(r, "percent"),
                    ));
                }
                for k in ["hips", "knees", "ankles", "lumbar"] {
                    let Some(r) = self.cmp(c, "peak_extensor_moment", "rise", k) else {
                        continue;
                    };
                    let larger = if r.percent.abs() < 1.0 {
                        "neither condition".to_string()
                    } else if r.mean > r.reference_mean {
                        c.clone()
                    } else {
                        rf.clone()
                    };
                    let where_peak = |cond: &str| {
                        let t1 = self
                            .row(cond, "peak_extensor_moment", "transient_1", k)
                            .map(|x| x.mean);
                        let t2 = self
                            .row(cond, "peak_extensor_moment", "transient_2", k)
                            .map(|x| x.mean);
                        match (t1, t2) {
                            (Some(a), Some(b)) if a.is_finite() && b.is_finite() => {
                                if a >= b {
                                    "transient 1"
                                } else {
                                    "transient 2"
                                }
                            }
                            _ => "the rise",
                        }
                    };
                    out.push(format!(
                        "Peak {} extensor moment in the rise: {c} {} vs {rf} {} N·m/kg ({} %, {} N·m/kg) — {} needs a larger peak (by ≥ 1 %); it falls in {} ({c}) and {} ({rf}).",
                        group_label(k),
                        comparison_num(r, "mean"),
                        comparison_num(r, "reference_mean"),
                        comparison_num(r, "percent"),
                        comparison_num(r, "difference"),
                        escape(&larger),
                        where_peak(c),
                        where_peak(rf),
                    ));
                }
                if let (Some(i), Some(p)) = (
                    self.cmp(c, "extensor_impulse", "rise", "hips+knees"),
                    self.cmp(c, "peak_extensor_moment", "rise", "hips+knees"),
                ) {
                    out.push(format!(
                        "Total hip + knee extensor effort (FRSTST measure) over the rise: impulse {c} {} vs {rf} {} N·m·s/kg ({} %); peak {c} {} vs {rf} {} N·m/kg ({} %).",
                        comparison_num(i, "mean"),
                        comparison_num(i, "reference_mean"),
                        comparison_num(i, "percent"),
                        comparison_num(p, "mean"),
                        comparison_num(p, "reference_mean"),
                        comparison_num(p, "percent"),
                    ));
                }
                // Largest relative increase of a peak over the transients.
                let best = self
                    .comparison
                    .iter()
                    .filter(|r| {
                        &r.condition == c
                            && r.metric == "peak_extensor_moment"
                            && (r.phase == "transient_1" || r.phase == "transient_2")
                            && ["hips", "knees", "ankles", "lumbar"].contains(&r.joint.as_str())
                            && r.percent.is_finite()
                            && r.reference_mean > 0.0
                    })
                    .max_by(|a, b| a.percent.total_cmp(&b.percent));
                if let Some(b) = best {
                    out.push(format!(
                        "Largest relative change of a peak extensor moment: {} in {} ({} %, {c} {} vs {rf} {} N·m/kg).",
                        group_label(&b.joint),
                        b.phase.replace('_', " "),
                        comparison_num(b, "percent"),
                        comparison_num(b, "mean"),
                        comparison_num(b, "reference_mean"),
                    ));
                }
                if let (Some(s), Some(a)) = (
                    self.cmp(c, "com_peak_speed", "rise", "-"),
                    self.cmp(c, "com_peak_acceleration", "rise", "up"),
                ) {
                    out.push(format!(
                        "COM: peak speed {c} {} vs {rf} {} m/s ({} %); peak upward acceleration {c} {} vs {rf} {} m/s² ({} %).",
                        comparison_num(s, "mean"),
                        comparison_num(s, "reference_mean"),
                        comparison_num(s, "percent"),
                        comparison_num(a, "mean"),
                        comparison_num(a, "reference_mean"),
                        comparison_num(a, "percent"),
                    ));
                }
            }
        } else if let Some(c) = conds.first() {
            out.push(format!(
                "Only one condition ({}) in this session: the report describes it; there is no slow-vs-fast comparison.",
                escape(c)
            ));
            for k in ["hips", "knees", "ankles", "lumbar", "hips+knees"] {
                let phase = ["rise", "transient_2", "transient_1"]
                    .into_iter()
                    .find(|ph| self.row(c, "peak_extensor_moment", ph, k).is_some());
                if let Some(ph) = phase {
                    let edge = self
                        .trials
                        .iter()
                        .filter(|t| {
                            t.peaks
                                .iter()
                                .any(|r| r.joint == k && r.phase.key() == ph && r.peak_at_edge)
                        })
                        .count();
                    out.push(format!(
                        "Peak {} extensor moment ({}): {} N·m/kg; impulse {} N·m·s/kg{}.",
                        group_label(k),
                        ph.replace('_', " "),
                        self.mean_sd(c, "peak_extensor_moment", ph, k),
                        self.mean_sd(c, "extensor_impulse", ph, k),
                        if edge > 0 {
                            format!(
                                " (in {edge} trial(s) the peak is on the recording's first or last frame: the true peak may lie outside)"
                            )
                        } else {
                            String::new()
                        }
                    ));
                }
            }
            if self.row(c, "com_peak_speed", "rise", "-").is_some() {
                out.push(format!(
                    "COM: peak speed {} m/s, peak upward velocity {} m/s, peak upward acceleration {} m/s².",
                    self.mean_sd(c, "com_peak_speed", "rise", "-"),
                    self.mean_sd(c, "com_peak_velocity", "rise", "up"),
                    self.mean_sd(c, "com_peak_acceleration", "rise", "up"),
                ));
            }
        }
        let fit: Vec<String> = conds
            .iter()
            .map(|c| {
                format!(
                    "{} {} % (max {} %), mean absolute error x/y/z {} / {} / {} mm",
                    escape(c),
                    self.mean_sd(c, "fit_global_relative_error_mean", "trial", "-"),
                    self.mean_sd(c, "fit_global_relative_error_max", "trial", "-"),
                    self.mean_sd(c, "fit_mean_abs_error", "trial", "x"),
                    self.mean_sd(c, "fit_mean_abs_error", "trial", "y"),
                    self.mean_sd(c, "fit_mean_abs_error", "trial", "z"),
                )
            })
            .collect();
        out.push(format!(
            "Kinematic fit, mean global relative error: {} (seed 001: 0.31–0.33 %, 3.8–3.9 mm).",
            fit.join("; ")
        ));
        out
    }

    fn trials_table(&self) -> String {
        let mut s = String::from(
            "<table id=\"tab-trials\"><tr><th class=\"l\">trial</th><th class=\"l\">condition</th><th>frames</th><th>rate (Hz)</th><th>rise onset (s)</th><th>seat-off (s)</th><th>standing (s)</th><th class=\"l\">seat load</th></tr>",
        );
        for t in self.trials {
            let ev = |b: &Option<super::phases::Boundary>, ph: Phase, stat: &str| match b {
                Some(b) => num(
                    "sts_phases",
                    &[("trial", &t.data.name), ("phase", ph.key())],
                    stat,
                    b.time_s,
                    false,
                ),
                None => "–".into(),
            };
            let _ = write!(
                s,
                "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"l\">{}</td></tr>",
                escape(&t.data.name),
                self.swatch(&t.data.condition),
                t.data.n_frames(),
                fmt_num(t.data.rate_hz),
                ev(&t.phases.onset, Phase::Transient1, "start_s"),
                ev(&t.phases.seat_off, Phase::Transient2, "start_s"),
                ev(&t.phases.standing, Phase::Standing, "start_s"),
                match &t.phases.seat_source {
                    super::phases::SeatSource::Plate(n, name) =>
                        format!("plate {n} ({})", escape(name)),
                    super::phases::SeatSource::Estimated => "estimated (no seat plate)".to_string(),
                    super::phases::SeatSource::None => "none".to_string(),
                }
            );
        }
        for (n, e) in self.failed {
            let _ = write!(
                s,
                "<tr><td class=\"l\">{}</td><td class=\"l note\" colspan=\"7\">not reported: {}</td></tr>",
                escape(n),
                escape(e)
            );
        }
        s.push_str("</table>");
        s
    }

    fn phase_table(&self) -> String {
        let mut s = String::from(
            "<table id=\"tab-phases\"><tr><th class=\"l\">trial</th><th class=\"l\">phase</th><th class=\"l\">status</th><th>start (s)</th><th>end (s)</th><th>duration (s)</th></tr>",
        );
        for t in self.trials {
            for sp in &t.phases.spans {
                let a = [("trial", t.data.name.as_str()), ("phase", sp.phase.key())];
                let _ = write!(
                    s,
                    "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\" title=\"{}\">{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                    escape(&t.data.name),
                    sp.phase.label(),
                    escape(&sp.note),
                    sp.status.key(),
                    num("sts_phases", &a, "start_s", sp.start_s, false),
                    num("sts_phases", &a, "end_s", sp.end_s, false),
                    num(
                        "sts_phases",
                        &a,
                        "duration_s",
                        if sp.present() {
                            sp.duration_s()
                        } else {
                            f64::NAN
                        },
                        false
                    ),
                );
            }
        }
        s.push_str("</table>");
        s
    }

    /// A condition × row table of `mean ± sd` cells.
    fn cond_table(&self, id: &str, head: &str, rows: &[(String, &str, &str, &str)]) -> String {
        let mut s = format!("<table id=\"{id}\"><tr><th class=\"l\">{head}</th>");
        for c in self.conditions {
            let _ = write!(s, "<th>{} (mean ± SD)</th>", self.swatch(c));
        }
        s.push_str("</tr>");
        for (label, metric, phase, joint) in rows {
            if !self
                .conditions
                .iter()
                .any(|c| self.row(c, metric, phase, joint).is_some())
            {
                continue;
            }
            let _ = write!(s, "<tr><td class=\"l\">{}</td>", label);
            for c in self.conditions {
                let _ = write!(s, "<td>{}</td>", self.mean_sd(c, metric, phase, joint));
            }
            s.push_str("</tr>");
        }
        s.push_str("</table>");
        s
    }

    fn figure(f: &Figure) -> String {
        format!(
            "<figure class=\"report-figure\" id=\"{}\">{}<figcaption>{}</figcaption></figure>",
            f.id,
            f.svg,
            escape(&f.caption)
        )
    }

    /// Build the page.
    pub fn build(&self) -> Result<Built, String> {
        let c = self.ctx();
        let ph = &self.plan.pipeline.config.phases;
        let mut figs = vec![
            figures::phases(
                &c,
                ph.quiet_com_speed_m_s,
                ph.rise_com_speed_fraction,
                ph.seat_off_fz_n,
            )?,
            figures::fit(&c)?,
            figures::com_path(&c)?,
            figures::com_kinematics(&c)?,
        ];
        for (j, label, id) in [
            (
                "sacrum",
                "Sacrum (pelvis → trunk), seed 001 Fig. 8",
                "fig-sacrum",
            ),
            (
                "elbow_r",
                "Right elbow (upper arm → forearm), seed 001 Fig. 9",
                "fig-elbow",
            ),
        ] {
            match figures::cardan(&c, j, label, id) {
                Ok(f) => figs.push(f),
                Err(e) => eprintln!("report: {e}"),
            }
        }
        figs.push(figures::flexions(&c)?);
        figs.push(figures::torques(&c)?);
        figs.push(figures::forces(&c)?);
        figs.push(figures::extensors(&c)?);
        figs.push(figures::peak_bars(&c, self.summary)?);
        if let Some(f) = figures::snapshots(&c)? {
            figs.push(f);
        }
        let anim = animation(&c);
        let summary = self.summary_items();
        let summary_text: Vec<String> = summary.iter().map(|s| strip_tags(s)).collect();
        let fig = |id: &str| {
            figs.iter()
                .find(|f| f.id == id)
                .map(Self::figure)
                .unwrap_or_default()
        };
        let s = self.plan.session.config.subject.clone();
        let prov = self.provenance;
        let mut h = String::with_capacity(1 << 20);
        let _ = write!(
            h,
            "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>biodyn sit-to-stand report — {}</title><style>{CSS}</style><script>window.__reportErrors=[];window.addEventListener('error',function(e){{window.__reportErrors.push(String(e.message||e));}});</script></head><body data-report-ready=\"pending\"><main>",
            escape(&s.id)
        );
        let _ = write!(
            h,
            "<h1>Sit-to-stand report: {}</h1><p class=\"meta\">subject {} · {:.1} kg · {:.2} m · model {} · pipeline {} (sha256 {}) · biodyn {} · pipeline outputs {}{}</p>",
            self.conditions
                .iter()
                .map(|c| escape(c))
                .collect::<Vec<_>>()
                .join(" vs "),
            escape(&s.id),
            s.mass_kg,
            s.height_m,
            escape(self.plan.model.name()),
            escape(&self.plan.pipeline.source),
            &self.plan.pipeline.sha256[..12.min(self.plan.pipeline.sha256.len())],
            env!("CARGO_PKG_VERSION"),
            escape(&self.plan.out_dir.display().to_string()),
            if self.reran.is_empty() {
                " (fresh)".to_string()
            } else {
                format!(" (re-run: {})", escape(&self.reran.join("; ")))
            }
        );
        h.push_str("<nav><a href=\"#summary\">Summary</a><a href=\"#phases\">1 Phases</a><a href=\"#fit\">2 Fit</a><a href=\"#com\">3 COM</a><a href=\"#kinematics\">4 Joint kinematics</a><a href=\"#efforts\">5 Joint efforts</a><a href=\"#snapshots\">6 Stick figures</a><a href=\"#notes\">Notes</a></nav>");
        let _ = write!(
            h,
            "<section id=\"summary\"><h2>Summary</h2><ul id=\"summary-list\">{}</ul>{}</section>",
            summary
                .iter()
                .map(|s| format!("<li>{s}</li>"))
                .collect::<String>(),
            self.trials_table()
        );
        // 1. Phases.
        let phase_rows: Vec<(String, &str, &str, &str)> = [
            Phase::Seated,
            Phase::Transient1,
            Phase::Transient2,
            Phase::Standing,
            Phase::Rise,
        ]
        .iter()
        .map(|p| (format!("{} (s)", p.label()), "duration", p.key(), "-"))
        .collect();
        let _ = write!(
            h,
            "<section id=\"phases\"><h2>1. Phases</h2><p>Seed 001 §2.2: initial seated equilibrium; transient 1 (rising, thighs still on the seat); transient 2 (rising without seat contact); final standing equilibrium. Thresholds from the pipeline's <code>[phases]</code>: seat-off when the seat load falls below {} N; the rise from the COM speed reaching {} % of its peak to standing, where it falls below that again; quiet below {} m/s; phases at least {} s. COM velocity: {}.</p>{}<h3>Phase durations by condition (complete phases only)</h3>{}<h3>Per trial</h3>{}</section>",
            ph.seat_off_fz_n,
            100.0 * ph.rise_com_speed_fraction,
            ph.quiet_com_speed_m_s,
            ph.min_phase_s,
            match ph.com_velocity {
                ComVelocity::Fused => format!(
                    "kinematic below {} Hz and the integrated plate forces above, where a seat plate and floor plates measure every support (each trial's notes say which velocity was used)",
                    ph.fusion_crossover_hz
                ),
                ComVelocity::Kinematic => "kinematic (from the markers)".to_string(),
            },
            fig("fig-phases"),
            self.cond_table("tab-durations", "phase", &phase_rows),
            self.phase_table()
        );
        // 2. Fit.
        let fit_rows: Vec<(String, &str, &str, &str)> = vec![
            (
                "global relative error, mean (%)".into(),
                "fit_global_relative_error_mean",
                "trial",
                "-",
            ),
            (
                "global relative error, max (%)".into(),
                "fit_global_relative_error_max",
                "trial",
                "-",
            ),
            (
                "mean absolute error x (mm)".into(),
                "fit_mean_abs_error",
                "trial",
                "x",
            ),
            (
                "mean absolute error y (mm)".into(),
                "fit_mean_abs_error",
                "trial",
                "y",
            ),
            (
                "mean absolute error z (mm)".into(),
                "fit_mean_abs_error",
                "trial",
                "z",
            ),
            (
                "RMS marker error, mean (mm)".into(),
                "fit_rms_marker_error_mean",
                "trial",
                "-",
            ),
            (
                "root residual force, peak (N)".into(),
                "residual_peak_force",
                "trial",
                "-",
            ),
            (
                "root residual moment, peak (N·m)".into(),
                "residual_peak_moment",
                "trial",
                "-",
            ),
        ];
        let _ = write!(
            h,
            "<section id=\"fit\"><h2>2. Kinematic fit</h2>{}{}</section>",
            fig("fig-fit"),
            self.cond_table("tab-fit", "fit measure (lab axes)", &fit_rows)
        );
        // 3. COM.
        let com_rows: Vec<(String, &str, &str, &str)> = vec![
            ("peak speed (m/s)".into(), "com_peak_speed", "rise", "-"),
            (
                "peak forward velocity (m/s)".into(),
                "com_peak_velocity",
                "rise",
                "forward",
            ),
            (
                "peak upward velocity (m/s)".into(),
                "com_peak_velocity",
                "rise",
                "up",
            ),
            (
                "peak |acceleration| (m/s²)".into(),
                "com_peak_acceleration",
                "rise",
                "magnitude",
            ),
            (
                "peak forward acceleration (m/s²)".into(),
                "com_peak_acceleration",
                "rise",
                "forward",
            ),
            (
                "peak upward acceleration (m/s²)".into(),
                "com_peak_acceleration",
                "rise",
                "up",
            ),
            (
                "peak downward acceleration (m/s²)".into(),
                "com_peak_deceleration",
                "rise",
                "up",
            ),
            (
                "vertical excursion (m)".into(),
                "com_vertical_excursion",
                "rise",
                "up",
            ),
        ];
        let _ = write!(
            h,
            "<section id=\"com\"><h2>3. Centre of mass</h2>{}{}<h3>COM peaks during the rise</h3>{}</section>",
            fig("fig-com-path"),
            fig("fig-com-kinematics"),
            self.cond_table("tab-com", "COM (whole body)", &com_rows)
        );
        // 4. Kinematics.
        let kin_rows: Vec<(String, &str, &str, &str)> = vec![
            (
                "right hip flexion, peak (deg)".into(),
                "peak_flexion",
                "rise",
                "hip_r",
            ),
            (
                "left hip flexion, peak (deg)".into(),
                "peak_flexion",
                "rise",
                "hip_l",
            ),
            (
                "right knee flexion, peak (deg)".into(),
                "peak_flexion",
                "rise",
                "knee_r",
            ),
            (
                "left knee flexion, peak (deg)".into(),
                "peak_flexion",
                "rise",
                "knee_l",
            ),
            (
                "right ankle dorsiflexion, peak (deg)".into(),
                "peak_dorsiflexion",
                "rise",
                "ankle_r",
            ),
            (
                "left ankle dorsiflexion, peak (deg)".into(),
                "peak_dorsiflexion",
                "rise",
                "ankle_l",
            ),
        ];
        let _ = write!(
            h,
            "<section id=\"kinematics\"><h2>4. Joint kinematics</h2>{}{}{}{}</section>",
            fig("fig-sacrum"),
            fig("fig-elbow"),
            fig("fig-flexion"),
            self.cond_table("tab-kinematics", "joint angle during the rise", &kin_rows)
        );
        // 5. Efforts.
        let mut peak_rows: Vec<(String, &str, &str, &str)> = Vec::new();
        for p in [Phase::Transient1, Phase::Transient2, Phase::Rise] {
            for (k, label, _) in GROUPS {
                peak_rows.push((
                    format!("{label}, {}: peak (N·m/kg)", p.short()),
                    "peak_extensor_moment",
                    p.key(),
                    k,
                ));
                peak_rows.push((
                    format!("{label}, {}: impulse (N·m·s/kg)", p.short()),
                    "extensor_impulse",
                    p.key(),
                    k,
                ));
            }
        }
        let mut side_rows: Vec<(String, &str, &str, &str)> = Vec::new();
        for e in super::sts::EXTENSORS {
            side_rows.push((
                format!("{}: peak in the rise (N·m/kg)", e.label),
                "peak_extensor_moment",
                "rise",
                e.joint,
            ));
        }
        let _ = write!(
            h,
            "<section id=\"efforts\"><h2>5. Joint efforts</h2>{}{}{}{}<h3>Extensor moments per phase (normalised to body mass)</h3>{}<h3>Per joint side</h3>{}</section>",
            fig("fig-torques"),
            fig("fig-forces"),
            fig("fig-extensors"),
            fig("fig-peaks"),
            self.cond_table("tab-peaks", "extensor moment", &peak_rows),
            self.cond_table("tab-peaks-sides", "joint", &side_rows),
        );
        // 6. Snapshots and animation.
        let _ = write!(
            h,
            "<section id=\"snapshots\"><h2>6. Stick figures</h2>{}{}</section>",
            fig("fig-snapshots"),
            anim.as_deref()
                .unwrap_or("<p>No stick figure: the model could not be rebuilt.</p>")
        );
        // Notes.
        h.push_str("<section id=\"notes\"><h2>Notes</h2><ul>");
        for t in self.trials {
            for n in &t.notes {
                let _ = write!(
                    h,
                    "<li class=\"note\">{}: {}</li>",
                    escape(&t.data.name),
                    escape(n)
                );
            }
            if let Some(sk) = &t.skeleton {
                let _ = write!(
                    h,
                    "<li>{}: stick-figure model rebuilt from the session and the calibration record; its COM is within {:.2} mm of the com table.</li>",
                    escape(&t.data.name),
                    1e3 * sk.com_mismatch_m
                );
            }
        }
        let _ = write!(
            h,
            "<li>Extensor moments: component my of the parent-on-child joint moment in the parent's axes (x forward, y left, z up in the neutral pose), signed hip +, knee −, ankle +, lumbar − so that extension is positive (docs/methods/report.md). Tables: sts_phases, sts_peaks, sts_metrics, sts_summary, sts_comparison (CSV and Parquet beside this page). Pipeline outputs written {}.</li></ul></section>",
            prov["finished_unix_s"]
                .as_u64()
                .map(|s| format!("at unix time {s}"))
                .unwrap_or_else(|| "(time unknown)".into())
        );
        h.push_str("</main>");
        h.push_str(SCRIPT);
        h.push_str("</body></html>");
        Ok(Built {
            html: h,
            figures: figs,
            summary_text,
        })
    }
}

fn strip_tags(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut in_tag = false;
    for ch in s.chars() {
        match ch {
            '<' => in_tag = true,
            '>' => in_tag = false,
            c if !in_tag => out.push(c),
            _ => {}
        }
    }
    out.replace("&amp;", "&")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
}

/// The animated stick figure of the snapshot trial: an inline SVG drawn at the first
/// frame, the frames as JSON, a play/pause button and a slider (script below).
fn animation(c: &Context) -> Option<String> {
    let i = figures::snapshot_trial(c.trials);
    let t = &c.trials[i];
    t.skeleton.as_ref()?;
    let n = t.data.n_frames();
    let step = (n / 250).max(1);
    let frames: Vec<(usize, super::svg::StickFrame)> = (0..n)
        .step_by(step)
        .filter_map(|k| figures::stick_frame(t, k, String::new()).map(|f| (k, f)))
        .collect();
    let (_, f0) = frames.first()?;
    let all: Vec<super::svg::StickFrame> = frames.iter().map(|f| f.1.clone()).collect();
    let ((x0, x1), (y0, y1)) = figures::stick_ranges(&all);
    let (w, hgt) = (760.0, 520.0);
    let s = ((w - 40.0) / (x1 - x0)).min((hgt - 50.0) / (y1 - y0));
    let px = |x: f64| 20.0 + (x - x0) * s;
    let py = |y: f64| hgt - 30.0 - (y - y0) * s;
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"anim-svg\" class=\"figure-svg\" viewBox=\"0 0 {w} {hgt}\" width=\"760\" role=\"img\"><title>Animated stick figure</title><rect x=\"0\" y=\"0\" width=\"{w}\" height=\"{hgt}\" fill=\"white\"/>"
    );
    let _ = write!(
        svg,
        "<line x1=\"0\" x2=\"{w}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"#777\" stroke-width=\"2\"/>",
        py(f0.floor),
        py(f0.floor)
    );
    for (j, (a, b, col, wd)) in f0.segments.iter().enumerate() {
        let _ = write!(
            svg,
            "<line id=\"anim-seg-{j}\" x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"{}\" stroke-width=\"{wd}\" stroke-linecap=\"round\"/>",
            px(a.0),
            py(a.1),
            px(b.0),
            py(b.1),
            hex(*col)
        );
    }
    let _ = write!(
        svg,
        "<circle id=\"anim-com\" cx=\"{:.1}\" cy=\"{:.1}\" r=\"6\" fill=\"#dc1e1e\"/><polygon id=\"anim-cop\" points=\"{}\" fill=\"#149628\"/><text id=\"anim-time\" x=\"16\" y=\"24\" font-size=\"15\" font-family=\"sans-serif\">t = {:.2} s</text></svg>",
        px(f0.com.0),
        py(f0.com.1),
        f0.cop
            .map(|c| {
                super::svg::star(9.0)
                    .iter()
                    .map(|(dx, dy)| {
                        format!("{:.1},{:.1}", px(c.0) + *dx as f64, py(c.1) + *dy as f64)
                    })
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .unwrap_or_default(),
        t.data.time[frames[0].0]
    );
    // Frames as JSON: [time, [x1,y1,x2,y2,…], comx, comy, copx|null, copy|null].
    let mut js = String::from("[");
    for (fi, (k, f)) in frames.iter().enumerate() {
        if fi > 0 {
            js.push(',');
        }
        let _ = write!(js, "[{:.3},[", t.data.time[*k]);
        for (si, (a, b, _, _)) in f.segments.iter().enumerate() {
            if si > 0 {
                js.push(',');
            }
            let _ = write!(
                js,
                "{:.1},{:.1},{:.1},{:.1}",
                px(a.0),
                py(a.1),
                px(b.0),
                py(b.1)
            );
        }
        let _ = write!(js, "],{:.1},{:.1},", px(f.com.0), py(f.com.1));
        match f.cop {
            Some(c) => {
                let _ = write!(js, "{:.1},{:.1}]", px(c.0), py(c.1));
            }
            None => js.push_str("null,null]"),
        }
    }
    js.push(']');
    Some(format!(
        "<figure class=\"report-figure\" id=\"fig-animation\">{svg}<div class=\"controls\"><button id=\"anim-play\" type=\"button\">play</button> <input id=\"anim-slider\" type=\"range\" min=\"0\" max=\"{}\" value=\"0\" style=\"width:520px\"></div><script type=\"application/json\" id=\"anim-data\">{js}</script><figcaption>{}</figcaption></figure>",
        frames.len() - 1,
        escape(&format!(
            "Animated sagittal stick figure of {} ({}), real time; GCOM red, GCOP green.",
            t.data.name, t.data.condition
        ))
    ))
}

const SCRIPT: &str = r#"<script>
(function(){
  function setup(){
    var dataEl=document.getElementById('anim-data');
    if(dataEl){
      var frames=JSON.parse(dataEl.textContent);
      var slider=document.getElementById('anim-slider');
      var btn=document.getElementById('anim-play');
      var com=document.getElementById('anim-com');
      var cop=document.getElementById('anim-cop');
      var label=document.getElementById('anim-time');
      var segs=[];
      for(var j=0;;j++){var e=document.getElementById('anim-seg-'+j);if(!e)break;segs.push(e);}
      var show=function(i){
        var f=frames[i];if(!f)return;
        var p=f[1];
        for(var j=0;j<segs.length&&4*j+3<p.length;j++){
          segs[j].setAttribute('x1',p[4*j]);segs[j].setAttribute('y1',p[4*j+1]);
          segs[j].setAttribute('x2',p[4*j+2]);segs[j].setAttribute('y2',p[4*j+3]);
        }
        com.setAttribute('cx',f[2]);com.setAttribute('cy',f[3]);
        if(f[4]===null){cop.setAttribute('points','');}
        else{var x=f[4],y=f[5],pts=[];for(var q=0;q<10;q++){var a=Math.PI*(q/5-0.5),r=(q%2?0.42:1)*9;pts.push((x+r*Math.cos(a)).toFixed(1)+','+(y+r*Math.sin(a)).toFixed(1));}cop.setAttribute('points',pts.join(' '));}
        label.textContent='t = '+f[0].toFixed(2)+' s';
        slider.value=i;
      };
      var playing=false,startWall=0,startT=0,idx=0;
      var tick=function(now){
        if(!playing)return;
        var t=startT+(now-startWall)/1000;
        while(idx<frames.length-1&&frames[idx+1][0]<=t)idx++;
        show(idx);
        if(idx>=frames.length-1){playing=false;btn.textContent='play';return;}
        window.requestAnimationFrame(tick);
      };
      btn.addEventListener('click',function(){
        if(playing){playing=false;btn.textContent='play';return;}
        if(idx>=frames.length-1)idx=0;
        playing=true;btn.textContent='pause';
        startWall=performance.now();startT=frames[idx][0];
        window.requestAnimationFrame(tick);
      });
      slider.addEventListener('input',function(){playing=false;btn.textContent='play';idx=parseInt(slider.value,10);show(idx);});
      show(0);
    }
    var figs=document.querySelectorAll('figure.report-figure');
    var ok=0,sizes=[];
    for(var i=0;i<figs.length;i++){
      var s=figs[i].querySelector('svg');
      var b=s&&s.getBBox?s.getBBox():null;
      var good=!!(b&&b.width>0&&b.height>0&&s.childElementCount>1);
      figs[i].setAttribute('data-bbox',b?(Math.round(b.width)+'x'+Math.round(b.height)):'none');
      if(good)ok++;
    }
    document.body.setAttribute('data-figures',ok+'/'+figs.length);
    var errs=window.__reportErrors||[];
    if(errs.length)document.body.setAttribute('data-js-errors',errs.join(' | '));
    document.body.setAttribute('data-report-ready',errs.length?'error':'ok');
  }
  try{setup();}catch(e){(window.__reportErrors=window.__reportErrors||[]).push(String(e));document.body.setAttribute('data-js-errors',String(e));document.body.setAttribute('data-report-ready','error');}
})();
</script>"#;
