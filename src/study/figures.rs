//! SVG figures of the arm report, drawn with `plotters` (SVG backend only).
//!
//! A figure is a stack of panels sharing a width; each panel has a title, axis labels
//! with units, line series and point series, and a legend when any series is labelled.

use plotters::prelude::*;

/// Subject colours (colour-blind-safe Tableau 10 order).
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// One line (or set of points).
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label (`None`: not in the legend).
    pub label: Option<String>,
    /// Colour.
    pub color: RGBColor,
    /// Opacity 0–1.
    pub alpha: f64,
    /// Line width (px).
    pub width: u32,
    /// Draw points (circles) instead of a line.
    pub points_only: bool,
    /// (x, y) values; non-finite ones break the line.
    pub xy: Vec<(f64, f64)>,
}

impl Series {
    /// A line.
    pub fn line(label: Option<String>, color: RGBColor, alpha: f64, xy: Vec<(f64, f64)>) -> Self {
        Series {
            label,
            color,
            alpha,
            width: 2,
            points_only: false,
            xy,
        }
    }
}

/// One panel.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    /// Title above the panel.
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Series.
    pub series: Vec<Series>,
    /// Category names for an integer x axis (points at 1, 2, …); empty for numeric x.
    pub x_categories: Vec<String>,
}

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        let d = if lo.abs() > 1e-9 { 0.1 * lo.abs() } else { 1.0 };
        return (lo - d, hi + d);
    }
    (lo, hi)
}

/// Render panels stacked vertically into one SVG document (`width` px wide,
/// `panel_height` px per panel).
pub fn render(panels: &[Panel], width: u32, panel_height: u32) -> String {
    let mut svg = String::new();
    {
        let h = panel_height * panels.len().max(1) as u32;
        let root = SVGBackend::with_string(&mut svg, (width, h)).into_drawing_area();
        let _ = root.fill(&WHITE);
        let areas = root.split_evenly((panels.len().max(1), 1));
        for (area, p) in areas.iter().zip(panels) {
            let _ = draw_panel(area, p);
        }
        let _ = root.present();
    }
    svg
}

fn draw_panel(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    p: &Panel,
) -> Result<(), String> {
    let (mut x0, mut x1) = range(p.series.iter().flat_map(|s| s.xy.iter().map(|v| v.0)));
    let (y0, y1) = range(p.series.iter().flat_map(|s| s.xy.iter().map(|v| v.1)));
    let pad = 0.06 * (y1 - y0);
    let (y0, y1) = (y0 - pad, y1 + pad);
    if !p.x_categories.is_empty() {
        x0 = 0.5;
        x1 = p.x_categories.len() as f64 + 0.5;
    }
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    let cats = p.x_categories.clone();
    let fmt = move |x: &f64| -> String {
        if cats.is_empty() {
            let a = x.abs();
            if a != 0.0 && a < 0.01 {
                format!("{x:.3}")
            } else if a < 10.0 {
                format!("{x:.2}")
                    .trim_end_matches('0')
                    .trim_end_matches('.')
                    .to_string()
            } else {
                format!("{x:.0}")
            }
        } else {
            let k = x.round();
            if (x - k).abs() < 1e-6 && k >= 1.0 && (k as usize) <= cats.len() {
                cats[k as usize - 1].clone()
            } else {
                String::new()
            }
        }
    };
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .x_label_formatter(&fmt)
        .light_line_style(RGBColor(235, 235, 235));
    if !p.x_categories.is_empty() {
        mesh.x_labels(p.x_categories.len() + 1);
    }
    mesh.draw().map_err(|e| e.to_string())?;
    let mut any_label = false;
    for s in &p.series {
        let style = ShapeStyle::from(&s.color.mix(s.alpha)).stroke_width(s.width);
        let anno = if s.points_only {
            let fill = ShapeStyle::from(&s.color.mix(s.alpha)).filled();
            chart
                .draw_series(
                    s.xy.iter()
                        .filter(|v| v.0.is_finite() && v.1.is_finite())
                        .map(move |&v| Circle::new(v, 4, fill)),
                )
                .map_err(|e| e.to_string())?
        } else {
            // Break the line at non-finite values.
            let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
            for &v in &s.xy {
                if v.0.is_finite() && v.1.is_finite() {
                    runs.last_mut().expect("non-empty").push(v);
                } else if !runs.last().expect("non-empty").is_empty() {
                    runs.push(Vec::new());
                }
            }
            chart
                .draw_series(
                    runs.into_iter()
                        .filter(|r| r.len() > 1)
                        .map(move |r| PathElement::new(r, style)),
                )
                .map_err(|e| e.to_string())?
        };
        if let Some(l) = &s.label {
            any_label = true;
            let legend_style = ShapeStyle::from(&s.color.mix(s.alpha.max(0.8))).stroke_width(3);
            anno.label(l.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], legend_style));
        }
    }
    if any_label {
        // The legend goes into the corner with the fewest data points.
        let corner = |right: bool, top: bool| -> usize {
            let (fx, fy) = (0.3, 0.4);
            p.series
                .iter()
                .flat_map(|s| s.xy.iter())
                .filter(|(x, y)| {
                    let u = (x - x0) / (x1 - x0);
                    let v = (y - y0) / (y1 - y0);
                    (if right { u > 1.0 - fx } else { u < fx })
                        && (if top { v > 1.0 - fy } else { v < fy })
                })
                .count()
        };
        let pos = [
            (SeriesLabelPosition::UpperRight, corner(true, true)),
            (SeriesLabelPosition::UpperLeft, corner(false, true)),
            (SeriesLabelPosition::LowerRight, corner(true, false)),
            (SeriesLabelPosition::LowerLeft, corner(false, false)),
        ]
        .into_iter()
        .min_by_key(|c| c.1)
        .map(|c| c.0)
        .unwrap_or(SeriesLabelPosition::UpperRight);
        chart
            .configure_series_labels()
            .position(pos)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(150, 150, 150))
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}
