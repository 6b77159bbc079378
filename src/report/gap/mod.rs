//! `gap/report.html`, the page of `biodyn gap`: one self-contained HTML file built on
//! the shared [`crate::report::page`] and [`crate::report::figure`] layers from a
//! [`Diagnosis`] (no file is read here; the CLI writes the page).
//!
//! Tour of the page, top to bottom:
//! * the verdict, one paragraph a lab person can act on ([`verdict_paragraph`]: what
//!   is wrong in lab terms, magnitude ± SD, how much of the held-out gap correcting
//!   it removes, and the `biodyn run --correct` line that applies it);
//! * the gap map as two heat maps of z-scores (G2 root-residual components and G1
//!   marker segments × phase and band, the largest z over trials);
//! * the root residual against time per trial, phases shaded, the leading effect's
//!   fitted signature overlaid;
//! * held-out before/after bars per G2 component with 90 % bootstrap intervals over
//!   the held-out units, and the twin's noise floor;
//! * the ranked effects and the confound table.

mod text;

use plotters::style::RGBColor;

pub use text::{correct_argument, verdict_paragraph};

use crate::gap::channels::WRENCH;
use crate::gap::diagnose::{Diagnosis, Verdict};
use crate::report::figure::FigureError;
use crate::report::figure::bars::{BarChart, BarGroup, bars};
use crate::report::figure::heatmap::{HeatMap, heatmap};
use crate::report::figure::legend::{Key, LegendEntry};
use crate::report::figure::palette::{DARK_GREY, PHASE_COLOURS, REFERENCE_GREY};
use crate::report::figure::panel::{Panel, panels};
use crate::report::figure::series::{Band, Line, Rule};
use crate::report::page::{Page, escape, figure, three_significant};
use crate::synth::rng::Rng;

/// Errors of the gap report.
#[derive(Debug, thiserror::Error)]
pub enum GapReportError {
    /// A figure could not be drawn.
    #[error("gap report: {0}")]
    Figure(#[from] FigureError),
}

/// What the page says about where the diagnosis came from.
#[derive(Debug, Clone)]
pub struct ReportInfo {
    /// Session folder (as given).
    pub session: String,
    /// biodyn version.
    pub version: String,
}

const CSS: &str = "table{border-collapse:collapse;font-size:13px;margin:8px 0}td,th{border:1px solid #ddd;padding:3px 7px;text-align:left}th{background:#f3f3f3}.verdict{font-size:17px;background:#f5f8ff;border-left:4px solid #3a6ee8;padding:10px 14px}.num{font-variant-numeric:tabular-nums}";

/// Short phase labels `P1 …` for the heat-map columns, in first-seen order.
fn phase_labels(d: &Diagnosis) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for r in &d.map {
        if !out.contains(&r.phase) {
            out.push(r.phase.clone());
        }
    }
    out
}

/// One heat map of channel `channel`: rows its components, columns phase × band, the
/// largest z over trials.
fn map_of(d: &Diagnosis, channel: &str, phases: &[String]) -> Option<HeatMap> {
    let mut rows: Vec<String> = Vec::new();
    for r in d.map.iter().filter(|r| r.channel == channel) {
        if !rows.contains(&r.component) {
            rows.push(r.component.clone());
        }
    }
    if rows.is_empty() {
        return None;
    }
    let bands = ["<2Hz", "2-10Hz", ">10Hz"];
    let mut cols = Vec::new();
    let mut keys = Vec::new();
    for (pi, p) in phases.iter().enumerate() {
        for b in bands {
            if d.map.iter().any(|r| r.phase == *p && r.band == b) {
                cols.push(format!("P{} {b}", pi + 1));
                keys.push((p.clone(), b));
            }
        }
    }
    let values = rows
        .iter()
        .map(|row| {
            keys.iter()
                .map(|(p, b)| {
                    d.map
                        .iter()
                        .filter(|r| {
                            r.channel == channel
                                && r.component == *row
                                && r.phase == *p
                                && r.band == *b
                                && r.z.is_finite()
                        })
                        .map(|r| r.z)
                        .fold(f64::NAN, f64::max)
                })
                .collect()
        })
        .collect();
    Some(HeatMap {
        rows,
        cols,
        values,
        limit: (2.0 * d.thresholds.cell_z).max(6.0),
        mark_above: d.thresholds.cell_z,
        value_label: "z (bold: beyond the family-wise threshold)".into(),
    })
}

/// The G2 component drawn against time: the one with the largest cell z.
fn shown_component(d: &Diagnosis) -> usize {
    d.map
        .iter()
        .filter(|r| r.channel == "G2" && r.z.is_finite())
        .filter_map(|r| {
            WRENCH
                .iter()
                .position(|w| *w == r.component)
                .map(|i| (i, r.z))
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|x| x.0)
        .unwrap_or(2)
}

fn residual_figure(d: &Diagnosis, comp: usize) -> Result<String, FigureError> {
    let unit = if comp < 3 { "% BW" } else { "% BW·height" };
    let mut ps = Vec::new();
    let mut all_phases: Vec<String> = Vec::new();
    for s in &d.series {
        let mut p = Panel {
            title: s.trial.clone(),
            x_label: "time (s)".into(),
            y_label: format!("{} residual ({unit})", WRENCH[comp]),
            ..Panel::default()
        };
        // Phase shading: one band per run of frames in the same phase.
        let mut k0 = 0;
        for k in 1..=s.phase.len() {
            if k == s.phase.len() || s.phase[k] != s.phase[k0] {
                let name = &s.phase_names[s.phase[k0]];
                let idx = match all_phases.iter().position(|x| x == name) {
                    Some(i) => i,
                    None => {
                        all_phases.push(name.clone());
                        all_phases.len() - 1
                    }
                };
                p.bands.push(Band {
                    x0: s.time_s[k0],
                    x1: s.time_s[k - 1],
                    colour: PHASE_COLOURS[idx % PHASE_COLOURS.len()],
                    opacity: 0.18,
                });
                k0 = k;
            }
        }
        let pts = |f: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
            (0..s.time_s.len()).map(|k| (s.time_s[k], f(k))).collect()
        };
        p.lines
            .push(Line::new(pts(&|k| s.residual[k][comp]), DARK_GREY, 0.9));
        if !d.fitted_effect.is_empty() {
            p.lines.push(Line::new(
                pts(&|k| {
                    if s.residual[k][comp].is_finite() {
                        s.fitted[k][comp]
                    } else {
                        f64::NAN
                    }
                }),
                RGBColor(200, 30, 30),
                0.9,
            ));
        }
        p.hrules.push(Rule {
            at: 0.0,
            colour: REFERENCE_GREY,
            width: 1,
            opacity: 0.8,
        });
        ps.push(p);
    }
    let mut legend = vec![LegendEntry::new("root residual", DARK_GREY, Key::Line)];
    if !d.fitted_effect.is_empty() {
        legend.push(LegendEntry::new(
            format!("fitted signature of {}", d.fitted_effect),
            RGBColor(200, 30, 30),
            Key::Line,
        ));
    }
    for (i, ph) in all_phases.iter().enumerate() {
        legend.push(LegendEntry::new(
            ph.clone(),
            PHASE_COLOURS[i % PHASE_COLOURS.len()],
            Key::Square,
        ));
    }
    panels(
        "fig-gap-residual",
        "root residual against time",
        &ps,
        2,
        (560, 260),
        &legend,
    )
}

/// Mean over units and its 90 % bootstrap interval (1000 draws, fixed seed).
pub fn mean_ci90(x: &[f64], seed: u64) -> (f64, f64, f64) {
    let n = x.len();
    if n == 0 {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let m = x.iter().sum::<f64>() / n as f64;
    let mut rng = Rng::new(seed);
    let mut draws: Vec<f64> = (0..1000)
        .map(|_| {
            (0..n)
                .map(|_| x[((rng.uniform() * n as f64) as usize).min(n - 1)])
                .sum::<f64>()
                / n as f64
        })
        .collect();
    draws.sort_by(f64::total_cmp);
    (m, draws[50], draws[949])
}

fn bars_figure(d: &Diagnosis) -> Result<Option<String>, FigureError> {
    if d.shrinkage.is_empty() {
        return Ok(None);
    }
    let mut charts = Vec::new();
    for (unit, comps) in [("% BW", &WRENCH[..3]), ("% BW·height", &WRENCH[3..])] {
        let mut groups = Vec::new();
        for c in comps {
            let rows: Vec<_> = d.shrinkage.iter().filter(|r| r.component == *c).collect();
            let vals = |f: &dyn Fn(&crate::gap::diagnose::Shrinkage) -> f64, seed| {
                let x: Vec<f64> = rows.iter().map(|r| f(r)).collect();
                let (m, lo, hi) = mean_ci90(&x, seed);
                (m, 0.5 * (hi - lo))
            };
            groups.push(BarGroup {
                label: c.to_string(),
                values: vec![
                    vals(&|r| r.before, 1),
                    vals(&|r| r.after, 2),
                    vals(&|r| r.twin, 3),
                ],
            });
        }
        charts.push(BarChart {
            title: format!("held-out RMS ({unit})"),
            y_label: format!("RMS ({unit})"),
            groups,
        });
    }
    let colours = [
        RGBColor(120, 120, 120),
        RGBColor(58, 110, 232),
        RGBColor(200, 200, 200),
    ];
    let legend = vec![
        LegendEntry::new("before", colours[0], Key::Square),
        LegendEntry::new(
            format!("after {}", d.selected.join(" + ")),
            colours[1],
            Key::Square,
        ),
        LegendEntry::new("twin (noise floor)", colours[2], Key::Square),
    ];
    Ok(Some(bars(
        "fig-gap-bars",
        "held-out residual before and after",
        &charts,
        &colours,
        &legend,
        (520, 300),
    )?))
}

fn cell(s: &str) -> String {
    format!("<td>{}</td>", escape(s))
}

fn num(v: f64) -> String {
    format!("<td class=\"num\">{}</td>", escape(&three_significant(v)))
}

/// The HTML page of a diagnosis.
pub fn page(d: &Diagnosis, info: &ReportInfo) -> Result<String, GapReportError> {
    let mut p = Page::new(&format!("biodyn gap — {}", info.session));
    p.style(CSS);
    p.push(&format!(
        "<h1>Sim-to-real gap: {}</h1><p class=\"meta\">biodyn {} · {} twin replicas · measured noise: markers {:.2} mm, plate force {:.3} N, moment {:.3} N·m · {:.1} s</p>",
        escape(&info.session),
        escape(&info.version),
        d.replicas,
        1e3 * d.noise.marker_sd_m,
        d.noise.force_sd_n,
        d.noise.moment_sd_nm,
        d.seconds
    ));
    p.push(&format!(
        "<h2>Verdict: {}</h2><p class=\"verdict\" id=\"verdict\">{}</p><p class=\"meta\">{}</p>",
        escape(d.verdict.name()),
        escape(&verdict_paragraph(d)),
        escape(&d.text)
    ));
    p.push(&format!(
        "<p class=\"meta\">Gap test (thresholds from the twin, family-wise false-gap rate {:.0} %): weighted root-residual cost z = {:.2} (threshold {:.2}); largest map cell z = {:.2} (threshold {:.2}).</p>",
        100.0 * d.thresholds.false_gap_rate,
        d.z_gap,
        d.thresholds.cost_z,
        d.max_cell_z,
        d.thresholds.cell_z
    ));
    // Gap map.
    p.push("<h2>Where: the gap map</h2>");
    let phases = phase_labels(d);
    for (ch, id, what) in [
        ("G2", "fig-gap-map-g2", "root residual components"),
        ("G1", "fig-gap-map-g1", "marker residual per segment"),
    ] {
        if let Some(m) = map_of(d, ch, &phases) {
            let svg = heatmap(id, &format!("gap map {ch}"), &m, (58, 22))?;
            p.push(&figure(
                &format!("{id}-figure"),
                &format!("{ch}: {what}"),
                &svg,
                "z-score of each cell's RMS against the synthetic twin (largest over trials); columns: phase × band.",
            ));
        }
    }
    p.push("<table><tr><th>column</th><th>phase</th></tr>");
    for (i, ph) in phases.iter().enumerate() {
        p.push(&format!(
            "<tr>{}{}</tr>",
            cell(&format!("P{}", i + 1)),
            cell(ph)
        ));
    }
    p.push("</table>");
    // Residual vs time.
    let comp = shown_component(d);
    p.push("<h2>Root residual against time</h2>");
    p.push(&figure(
        "fig-gap-residual-figure",
        "",
        &residual_figure(d, comp)?,
        &format!(
            "{} component of the root residual (the component with the largest cell z), phases shaded; red: the fitted signature of {}.",
            WRENCH[comp],
            if d.fitted_effect.is_empty() {
                "no effect"
            } else {
                &d.fitted_effect
            }
        ),
    ));
    // Before / after.
    if let Some(svg) = bars_figure(d)? {
        p.push("<h2>How far it shrinks (held-out)</h2>");
        p.push(&figure(
            "fig-gap-bars-figure",
            "",
            &svg,
            "RMS of each root-residual component on held-out units (the effects fitted without the unit), mean over units with 90 % bootstrap intervals; grey: the twin's noise floor.",
        ));
    }
    // Effects.
    p.push("<h2>Which: ranked effects</h2><table id=\"effects\"><tr><th>rank</th><th>effect</th><th>estimate (90 % CI)</th><th>z held-out</th><th>accepted</th><th>selected</th></tr>");
    for (i, e) in d.effects.iter().take(12).enumerate() {
        let est = e
            .estimates
            .iter()
            .map(|x| {
                format!(
                    "{} = {} {} ({} to {})",
                    x.param.name,
                    three_significant(x.value),
                    x.param.unit,
                    three_significant(x.ci90.0),
                    three_significant(x.ci90.1)
                )
            })
            .collect::<Vec<_>>()
            .join("; ");
        p.push(&format!(
            "<tr>{}{}{}{}{}{}</tr>",
            cell(&(i + 1).to_string()),
            cell(&e.name),
            cell(&est),
            num(e.z_heldout),
            cell(if e.accepted { "yes" } else { "no" }),
            cell(if e.selected { "yes" } else { "no" })
        ));
    }
    p.push("</table>");
    p.push("<h2>Confounds</h2><table id=\"confounds\"><tr><th>effect</th><th>effect</th><th>cosine</th><th>confounded</th><th>what would separate them</th></tr>");
    for c in &d.confounds {
        p.push(&format!(
            "<tr>{}{}{}{}{}</tr>",
            cell(&c.a),
            cell(&c.b),
            num(c.cosine),
            cell(if c.confounded { "yes" } else { "no" }),
            cell(&c.separate_by)
        ));
    }
    p.push("</table>");
    if d.verdict == Verdict::Null {
        p.push("<p class=\"meta\">A null verdict: the ranked effects above are what the screening saw in noise; none is applied.</p>");
    }
    Ok(p.finish())
}
