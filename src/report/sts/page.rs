//! The self-contained HTML page of the STS report, built with
//! [`crate::report::page::Page`]: the summary, the tables' numbers (see
//! [`super::cells`]), the figures of [`super::figures`] and [`super::sticks`] inline,
//! the animation player; the page's check sets `data-report-ready` and
//! `data-figures` on `<body>` after loading.

use std::fmt::Write as _;

use super::analysis::{Align, ComparisonRow, EXTENSORS, GROUPS, SummaryRow, TrialAnalysis};
use super::cells::{Rows, fmt_num, num};
use super::figures::{self, Context};
use super::phases::{Boundary, Phase, SeatSource};
use super::sticks;
use super::summary::summary_items;
use crate::pipeline::config::ComVelocity;
use crate::pipeline::runner::Plan;
use crate::report::figure::animation::ANIMATION_SCRIPT;
use crate::report::figure::palette::{condition_colour, hex};
use crate::report::figure::{Figure, FigureError};
use crate::report::page::{Page, escape, figure, plain_text};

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

/// The STS page's own rules (tables, swatches, the player's controls).
const CSS: &str = r#"
table{border-collapse:collapse;margin:8px 0 14px;font-size:13px}
th,td{border:1px solid #ddd;padding:3px 7px;text-align:right;vertical-align:top}
th{background:#f2f2f2}td.l,th.l{text-align:left}
.swatch{display:inline-block;width:12px;height:12px;border-radius:2px;margin-right:4px;vertical-align:-1px}
#summary-list li{margin:4px 0}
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

    fn rows(&self) -> Rows<'_> {
        Rows {
            summary: self.summary,
            comparison: self.comparison,
        }
    }

    fn row(&self, cond: &str, metric: &str, phase: &str, joint: &str) -> Option<&SummaryRow> {
        self.rows().row(cond, metric, phase, joint)
    }

    fn mean_sd(&self, cond: &str, metric: &str, phase: &str, joint: &str) -> String {
        self.rows().mean_sd(cond, metric, phase, joint)
    }

    fn swatch(&self, cond: &str) -> String {
        format!(
            "<span class=\"swatch\" style=\"background:{}\"></span>{}",
            hex(condition_colour(cond, self.conditions)),
            escape(cond)
        )
    }

    fn trials_table(&self) -> String {
        let mut s = String::from(
            "<table id=\"tab-trials\"><tr><th class=\"l\">trial</th><th class=\"l\">condition</th><th>frames</th><th>rate (Hz)</th><th>rise onset (s)</th><th>seat-off (s)</th><th>standing (s)</th><th class=\"l\">seat load</th></tr>",
        );
        for t in self.trials {
            let ev = |b: &Option<Boundary>, ph: Phase, stat: &str| match b {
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
                    SeatSource::Plate(n, name) => format!("plate {n} ({})", escape(name)),
                    SeatSource::Estimated => "estimated (no seat plate)".to_string(),
                    SeatSource::None => "none".to_string(),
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

    /// Build the page.
    pub fn build(&self) -> Result<Built, FigureError> {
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
                "Sacrum (pelvis → trunk), Raison et al. 2012, Fig. 8",
                "fig-sacrum",
            ),
            (
                "elbow_r",
                "Right elbow (upper arm → forearm), Raison et al. 2012, Fig. 9",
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
        if let Some(f) = sticks::snapshots(self.trials)? {
            figs.push(f);
        }
        let anim =
            sticks::animation(self.trials).map(|f| figure(&f.id, &f.heading, &f.svg, &f.caption));
        let summary = summary_items(&self.rows(), self.trials, self.conditions);
        let summary_text: Vec<String> = summary.iter().map(|s| plain_text(s)).collect();
        let fig = |id: &str| {
            figs.iter()
                .find(|f| f.id == id)
                .map(|f| figure(&f.id, &f.heading, &f.svg, &f.caption))
                .unwrap_or_default()
        };
        let s = self.plan.session.config.subject.clone();
        let prov = self.provenance;
        let mut h = String::with_capacity(1 << 20);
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
            "<section id=\"phases\"><h2>1. Phases</h2><p>Raison et al. 2012, §2.2: initial seated equilibrium; transient 1 (rising, thighs still on the seat); transient 2 (rising without seat contact); final standing equilibrium. Thresholds from the pipeline's <code>[phases]</code>: seat-off when the seat load falls below {} N; the rise from the COM speed reaching {} % of its peak to standing, where it falls below that again; quiet below {} m/s; phases at least {} s. COM velocity: {}.</p>{}<h3>Phase durations by condition (complete phases only)</h3>{}<h3>Per trial</h3>{}</section>",
            ph.seat_off_fz_n,
            100.0 * ph.rise_com_speed_fraction,
            ph.quiet_com_speed_m_s,
            ph.min_phase_s,
            match ph.com_velocity {
                ComVelocity::Fused => format!(
                    "kinematic below {} Hz and the integrated plate forces above, where a seat plate and floor plates measure every support (each trial's notes say which velocity was used)",
                    ph.fusion_crossover_hz
                ),
                ComVelocity::Kinematic => {
                    "kinematic (from the markers; with the pipeline's COM fusion, plate-informed above its crossover)".to_string()
                }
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
        for e in EXTENSORS {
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
        let mut page = Page::new(&format!("biodyn sit-to-stand report — {}", s.id));
        page.style(CSS).push(&h).script(ANIMATION_SCRIPT);
        Ok(Built {
            html: page.finish(),
            figures: figs,
            summary_text,
        })
    }
}
