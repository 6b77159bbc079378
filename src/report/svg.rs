//! SVG figures (plotters' SVG backend): small multiples of line plots, grouped bar
//! charts with error bars and sagittal stick figures. Every function returns one
//! `<svg>` element as text, sized by its `viewBox` so the page can scale it.

use plotters::coord::Shift;
use plotters::prelude::*;

/// Slow is drawn green and fast blue (seed 001); other conditions take the next
/// colours of this list.
pub const CONDITION_COLOURS: [RGBColor; 6] = [
    RGBColor(34, 139, 34),
    RGBColor(31, 90, 200),
    RGBColor(214, 110, 20),
    RGBColor(150, 60, 170),
    RGBColor(180, 40, 60),
    RGBColor(90, 90, 90),
];

/// Colour of `condition` given the report's condition order.
pub fn condition_colour(condition: &str, order: &[String]) -> RGBColor {
    match condition {
        "slow" => CONDITION_COLOURS[0],
        "fast" => CONDITION_COLOURS[1],
        _ => {
            let others: Vec<&String> = order
                .iter()
                .filter(|c| c.as_str() != "slow" && c.as_str() != "fast")
                .collect();
            let i = others
                .iter()
                .position(|c| c.as_str() == condition)
                .unwrap_or(0);
            // Without a slow/fast pair the first condition still takes green.
            let has_pair = order.iter().any(|c| c == "slow" || c == "fast");
            let base = if has_pair { 2 } else { 0 };
            CONDITION_COLOURS[(base + i).min(CONDITION_COLOURS.len() - 1)]
        }
    }
}

/// Hex form `#rrggbb`.
pub fn hex(c: RGBColor) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

/// A polyline (NaN points split it).
#[derive(Debug, Clone)]
pub struct Line {
    /// Points `(x, y)`.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub colour: RGBColor,
    /// Stroke width (px).
    pub width: u32,
    /// Opacity 0–1.
    pub opacity: f64,
}

/// Marker shapes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Filled circle.
    Dot,
    /// Cross.
    Cross,
    /// Triangle.
    Triangle,
}

/// A point marker.
#[derive(Debug, Clone)]
pub struct Mark {
    /// Position.
    pub at: (f64, f64),
    /// Colour.
    pub colour: RGBColor,
    /// Shape.
    pub shape: Shape,
    /// Size (px).
    pub size: u32,
}

/// A vertical band `[x0, x1]`.
#[derive(Debug, Clone)]
pub struct Band {
    /// Start.
    pub x0: f64,
    /// End.
    pub x1: f64,
    /// Fill.
    pub colour: RGBColor,
    /// Opacity.
    pub opacity: f64,
}

/// One legend entry: text, colour, line (true) or marker.
#[derive(Debug, Clone)]
pub struct LegendEntry {
    /// Text.
    pub text: String,
    /// Colour.
    pub colour: RGBColor,
    /// Drawn as a line (else as a filled square).
    pub line: bool,
}

/// One chart of a small-multiples figure.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    /// Title above the chart.
    pub title: String,
    /// x-axis label (with unit).
    pub x_label: String,
    /// y-axis label (with unit).
    pub y_label: String,
    /// Lines.
    pub lines: Vec<Line>,
    /// Markers.
    pub marks: Vec<Mark>,
    /// Vertical bands (drawn first).
    pub bands: Vec<Band>,
    /// Vertical lines `(x, colour)`.
    pub vlines: Vec<(f64, RGBColor)>,
    /// Legend (top right).
    pub legend: Vec<LegendEntry>,
    /// Text labels at data points `(x, y, text, colour)`.
    pub labels: Vec<(f64, f64, String, RGBColor)>,
    /// Fixed x range.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range.
    pub y_range: Option<(f64, f64)>,
    /// Equal scales on both axes (trajectories).
    pub equal_aspect: bool,
}

fn finite_range(v: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.filter(|x| x.is_finite()) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if lo > hi {
        return None;
    }
    if hi - lo < 1e-12 {
        let d = if lo.abs() > 1e-9 { 0.1 * lo.abs() } else { 1.0 };
        return Some((lo - d, hi + d));
    }
    Some((lo, hi))
}

fn pad((lo, hi): (f64, f64), f: f64) -> (f64, f64) {
    let d = (hi - lo) * f;
    (lo - d, hi + d)
}

/// Split at non-finite points.
fn pieces(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out = vec![];
    let mut cur = vec![];
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            cur.push((x, y));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Wrap a plotters SVG string: `viewBox`, full width, an id, a class and a title.
fn finish(svg: String, id: &str, title: &str, w: u32, h: u32) -> String {
    let head_end = svg.find('>').unwrap_or(0);
    let body = &svg[head_end + 1..];
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"{id}\" class=\"figure-svg\" viewBox=\"0 0 {w} {h}\" width=\"{w}\" height=\"{h}\" style=\"max-width:100%;height:auto\" role=\"img\"><title>{}</title>{body}",
        super::html::escape(title)
    )
}

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

fn draw_panel(area: &Area, p: &Panel) -> Result<(), String> {
    let e = |x: &dyn std::fmt::Debug| format!("{x:?}");
    let xr = p
        .x_range
        .or_else(|| {
            finite_range(
                p.lines
                    .iter()
                    .flat_map(|l| l.points.iter().map(|q| q.0))
                    .chain(p.marks.iter().map(|m| m.at.0)),
            )
            .map(|r| pad(r, 0.02))
        })
        .unwrap_or((0.0, 1.0));
    let mut yr = p
        .y_range
        .or_else(|| {
            finite_range(
                p.lines
                    .iter()
                    .flat_map(|l| l.points.iter().map(|q| q.1))
                    .chain(p.marks.iter().map(|m| m.at.1)),
            )
            .map(|r| pad(r, 0.06))
        })
        .unwrap_or((0.0, 1.0));
    let mut xr = xr;
    let (w, h) = area.dim_in_pixel();
    let (lm, bm, tm, rm) = (62u32, 42u32, 30u32, 12u32);
    if p.equal_aspect {
        let pw = (w.saturating_sub(lm + rm)).max(1) as f64;
        let ph = (h.saturating_sub(bm + tm)).max(1) as f64;
        let (sx, sy) = ((xr.1 - xr.0) / pw, (yr.1 - yr.0) / ph);
        if sx > sy {
            let c = 0.5 * (yr.0 + yr.1);
            let half = 0.5 * sx * ph;
            yr = (c - half, c + half);
        } else {
            let c = 0.5 * (xr.0 + xr.1);
            let half = 0.5 * sy * pw;
            xr = (c - half, c + half);
        }
    }
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 15).into_font().color(&BLACK))
        .margin_top(4)
        .margin_right(rm)
        .x_label_area_size(bm)
        .y_label_area_size(lm)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .x_labels(6)
        .y_labels(6)
        .max_light_lines(1)
        .light_line_style(RGBColor(242, 242, 242))
        .bold_line_style(RGBColor(218, 218, 218))
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()
        .map_err(|x| e(&x))?;
    for b in &p.bands {
        let (x0, x1) = (b.x0.max(xr.0), b.x1.min(xr.1));
        if x1 > x0 {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x0, yr.0), (x1, yr.1)],
                    b.colour.mix(b.opacity).filled(),
                )))
                .map_err(|x| e(&x))?;
        }
    }
    for &(x, c) in &p.vlines {
        if x.is_finite() && x >= xr.0 && x <= xr.1 {
            chart
                .draw_series(LineSeries::new(
                    vec![(x, yr.0), (x, yr.1)],
                    c.mix(0.55).stroke_width(1),
                ))
                .map_err(|x| e(&x))?;
        }
    }
    for l in &p.lines {
        for piece in pieces(&l.points) {
            chart
                .draw_series(LineSeries::new(
                    piece,
                    l.colour.mix(l.opacity).stroke_width(l.width),
                ))
                .map_err(|x| e(&x))?;
        }
    }
    for m in &p.marks {
        if !(m.at.0.is_finite() && m.at.1.is_finite()) {
            continue;
        }
        let s = m.size as i32;
        match m.shape {
            Shape::Dot => chart
                .draw_series(std::iter::once(Circle::new(m.at, s, m.colour.filled())))
                .map(|_| ()),
            Shape::Cross => chart
                .draw_series(std::iter::once(Cross::new(
                    m.at,
                    s,
                    m.colour.stroke_width(2),
                )))
                .map(|_| ()),
            Shape::Triangle => chart
                .draw_series(std::iter::once(TriangleMarker::new(
                    m.at,
                    s,
                    m.colour.filled(),
                )))
                .map(|_| ()),
        }
        .map_err(|x| e(&x))?;
    }
    for (x, y, text, c) in &p.labels {
        if x.is_finite() && y.is_finite() {
            chart
                .draw_series(std::iter::once(Text::new(
                    text.clone(),
                    (*x, *y),
                    ("sans-serif", 12).into_font().color(c),
                )))
                .map_err(|x| e(&x))?;
        }
    }
    if !p.legend.is_empty() {
        draw_legend(area, &p.legend, w, tm)?;
    }
    Ok(())
}

/// Legend box in the top right corner of `area` (pixel coordinates).
fn draw_legend(area: &Area, entries: &[LegendEntry], w: u32, top: u32) -> Result<(), String> {
    let e = |x: &dyn std::fmt::Debug| format!("{x:?}");
    let longest = entries
        .iter()
        .map(|l| l.text.chars().count())
        .max()
        .unwrap_or(0) as i32;
    let bw = 30 + 7 * longest;
    let bh = 6 + 17 * entries.len() as i32;
    let x0 = w as i32 - bw - 16;
    let y0 = top as i32 + 6;
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + bw, y0 + bh)],
        WHITE.mix(0.85).filled(),
    ))
    .map_err(|x| e(&x))?;
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + bw, y0 + bh)],
        RGBColor(180, 180, 180).stroke_width(1),
    ))
    .map_err(|x| e(&x))?;
    for (i, l) in entries.iter().enumerate() {
        let y = y0 + 12 + 17 * i as i32;
        if l.line {
            area.draw(&PathElement::new(
                vec![(x0 + 6, y), (x0 + 24, y)],
                l.colour.stroke_width(3),
            ))
            .map_err(|x| e(&x))?;
        } else {
            area.draw(&Rectangle::new(
                [(x0 + 8, y - 5), (x0 + 20, y + 5)],
                l.colour.filled(),
            ))
            .map_err(|x| e(&x))?;
        }
        area.draw(&Text::new(
            l.text.clone(),
            (x0 + 29, y - 7),
            ("sans-serif", 12).into_font().color(&BLACK),
        ))
        .map_err(|x| e(&x))?;
    }
    Ok(())
}

/// Tick text: at most 3 significant decimals, no trailing zeros.
pub fn tick(v: f64) -> String {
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
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" { "0".into() } else { s }
}

/// Positions `(x, y)` (px) of figure-legend entries, wrapped to `width`.
fn legend_layout(legend: &[LegendEntry], width: u32) -> Vec<(i32, i32)> {
    let (mut x, mut y) = (12i32, 0i32);
    legend
        .iter()
        .map(|l| {
            let w = 44 + 7 * l.text.chars().count() as i32;
            if x > 12 && x + w > width as i32 - 8 {
                x = 12;
                y += 22;
            }
            let at = (x, y);
            x += w;
            at
        })
        .collect()
}

fn draw_legend_row(
    top: &Area,
    legend: &[LegendEntry],
    placed: &[(i32, i32)],
) -> Result<(), String> {
    let e = |x: &dyn std::fmt::Debug| format!("{x:?}");
    for (l, &(x, y)) in legend.iter().zip(placed) {
        if l.line {
            top.draw(&PathElement::new(
                vec![(x, y + 14), (x + 22, y + 14)],
                l.colour.stroke_width(3),
            ))
            .map_err(|x| e(&x))?;
        } else {
            top.draw(&Rectangle::new(
                [(x + 4, y + 8), (x + 18, y + 20)],
                l.colour.filled(),
            ))
            .map_err(|x| e(&x))?;
        }
        top.draw(&Text::new(
            l.text.clone(),
            (x + 28, y + 7),
            ("sans-serif", 13).into_font().color(&BLACK),
        ))
        .map_err(|x| e(&x))?;
    }
    Ok(())
}

/// Small multiples: `panels` on a grid of `cols` columns, each `pw × ph` px, with an
/// optional figure-wide legend row on top.
pub fn panels(
    id: &str,
    title: &str,
    panels: &[Panel],
    cols: usize,
    (pw, ph): (u32, u32),
    legend: &[LegendEntry],
) -> Result<String, String> {
    let cols = cols.max(1).min(panels.len().max(1));
    let rows = panels.len().div_ceil(cols).max(1);
    let w = pw * cols as u32;
    let placed = legend_layout(legend, w);
    let lh = placed.iter().map(|p| p.1 + 24).max().unwrap_or(0) as u32;
    let h = ph * rows as u32 + lh;
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| format!("{x:?}"))?;
        let (top, body) = root.split_vertically(lh);
        draw_legend_row(&top, legend, &placed)?;
        let areas = body.split_evenly((rows, cols));
        for (a, p) in areas.iter().zip(panels) {
            draw_panel(a, p)?;
        }
        root.present().map_err(|x| format!("{x:?}"))?;
    }
    Ok(finish(buf, id, title, w, h))
}

/// One group of a bar chart: its label and per-condition `(mean, sd)`.
#[derive(Debug, Clone)]
pub struct BarGroup {
    /// Label under the group.
    pub label: String,
    /// Per condition (in `colours` order): mean and SD (NaN: no error bar).
    pub values: Vec<(f64, f64)>,
}

/// Grouped bars with ±SD error bars, one chart per `(title, groups)`.
pub fn bars(
    id: &str,
    title: &str,
    charts: &[(String, String, Vec<BarGroup>)],
    colours: &[RGBColor],
    legend: &[LegendEntry],
    (pw, ph): (u32, u32),
) -> Result<String, String> {
    let e = |x: &dyn std::fmt::Debug| format!("{x:?}");
    let cols = charts.len().clamp(1, 2);
    let rows = charts.len().div_ceil(cols).max(1);
    let w = pw * cols as u32;
    let placed = legend_layout(legend, w);
    let lh = placed.iter().map(|p| p.1 + 24).max().unwrap_or(0) as u32;
    let h = ph * rows as u32 + lh;
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let (top, body) = root.split_vertically(lh);
        draw_legend_row(&top, legend, &placed)?;
        let areas = body.split_evenly((rows, cols));
        for (area, (ctitle, ylabel, groups)) in areas.iter().zip(charts) {
            let nc = colours.len().max(1);
            let ymax = groups
                .iter()
                .flat_map(|g| g.values.iter())
                .map(|(m, s)| m + if s.is_finite() { *s } else { 0.0 })
                .filter(|v| v.is_finite())
                .fold(0.0f64, f64::max);
            let ymin = groups
                .iter()
                .flat_map(|g| g.values.iter())
                .map(|(m, s)| m - if s.is_finite() { *s } else { 0.0 })
                .filter(|v| v.is_finite())
                .fold(0.0f64, f64::min);
            let span = (ymax - ymin).max(1e-9);
            let ng = groups.len().max(1);
            let mut chart = ChartBuilder::on(area)
                .caption(ctitle, ("sans-serif", 15).into_font().color(&BLACK))
                .margin_top(4)
                .margin_right(12)
                .x_label_area_size(58)
                .y_label_area_size(62)
                .build_cartesian_2d(0.0..ng as f64, (ymin - 0.05 * span)..(ymax + 0.1 * span))
                .map_err(|x| e(&x))?;
            let labels: Vec<String> = groups.iter().map(|g| g.label.clone()).collect();
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(ng * 2 + 1)
                .x_label_formatter(&|v| {
                    let i = (v - 0.5).round();
                    if (v - 0.5 - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
                        labels[i as usize].clone()
                    } else {
                        String::new()
                    }
                })
                .y_desc(ylabel)
                .y_label_formatter(&|v| tick(*v))
                .label_style(("sans-serif", 12))
                .axis_desc_style(("sans-serif", 13))
                .max_light_lines(1)
                .light_line_style(RGBColor(242, 242, 242))
                .bold_line_style(RGBColor(218, 218, 218))
                .draw()
                .map_err(|x| e(&x))?;
            let bw = 0.8 / nc as f64;
            for (gi, g) in groups.iter().enumerate() {
                for (ci, (m, s)) in g.values.iter().enumerate() {
                    if !m.is_finite() {
                        continue;
                    }
                    let x0 = gi as f64 + 0.1 + bw * ci as f64;
                    let c = colours.get(ci).copied().unwrap_or(BLACK);
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(x0 + 0.05 * bw, 0.0), (x0 + 0.95 * bw, *m)],
                            c.mix(0.85).filled(),
                        )))
                        .map_err(|x| e(&x))?;
                    if s.is_finite() {
                        let xc = x0 + 0.5 * bw;
                        let seg = vec![
                            vec![(xc, m - s), (xc, m + s)],
                            vec![(xc - 0.2 * bw, m + s), (xc + 0.2 * bw, m + s)],
                            vec![(xc - 0.2 * bw, m - s), (xc + 0.2 * bw, m - s)],
                        ];
                        for sgm in seg {
                            chart
                                .draw_series(LineSeries::new(sgm, BLACK.stroke_width(1)))
                                .map_err(|x| e(&x))?;
                        }
                    }
                }
            }
        }
        root.present().map_err(|x| e(&x))?;
    }
    Ok(finish(buf, id, title, w, h))
}

/// A stick-figure segment: from, to (forward, up; m), colour, width (px).
pub type StickSegment = ((f64, f64), (f64, f64), RGBColor, u32);

/// A stick-figure frame in sagittal coordinates (forward, up; m).
#[derive(Debug, Clone)]
pub struct StickFrame {
    /// Title (time, phase).
    pub title: String,
    /// Segments `(from, to, colour, width)`.
    pub segments: Vec<StickSegment>,
    /// Joint centres with torque magnitude (N·m) and label.
    pub joints: Vec<((f64, f64), f64, String)>,
    /// Whole-body COM.
    pub com: (f64, f64),
    /// Global COP (on the floor or the seat), if loaded.
    pub cop: Option<(f64, f64)>,
    /// Floor height.
    pub floor: f64,
}

/// A five-pointed star of outer radius `r` px around (0, 0), as pixel offsets.
pub fn star(r: f64) -> Vec<(i32, i32)> {
    (0..10)
        .map(|i| {
            let a = std::f64::consts::PI * (i as f64 / 5.0 - 0.5);
            let rr = if i % 2 == 0 { r } else { 0.42 * r };
            ((rr * a.cos()).round() as i32, (rr * a.sin()).round() as i32)
        })
        .collect()
}

/// Stick figures side by side with common axes; torque circles have area ∝ |M|
/// (radius `r_max` px at `m_max` N·m).
pub fn sticks(
    id: &str,
    title: &str,
    frames: &[StickFrame],
    (xr, yr): ((f64, f64), (f64, f64)),
    m_max: f64,
    (pw, ph): (u32, u32),
) -> Result<String, String> {
    let e = |x: &dyn std::fmt::Debug| format!("{x:?}");
    let n = frames.len().max(1);
    let lh = 28;
    let (w, h) = (pw * n as u32, ph + lh);
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let (top, body) = root.split_vertically(lh);
        let legend = [
            ("segments (fitted model)", RGBColor(31, 90, 200), 0),
            ("joint torque |M| (circle area)", BLACK, 1),
            ("GCOM", RGBColor(220, 30, 30), 2),
            ("GCOP", RGBColor(20, 150, 40), 3),
        ];
        let mut x = 12;
        for (text, c, kind) in legend {
            match kind {
                0 => top.draw(&PathElement::new(
                    vec![(x, 14), (x + 22, 14)],
                    c.stroke_width(3),
                )),
                1 => top.draw(&Circle::new((x + 11, 14), 7, c.stroke_width(2))),
                2 => top.draw(&Circle::new((x + 11, 14), 5, c.filled())),
                _ => top
                    .draw(&(EmptyElement::at((x + 11, 14)) + Polygon::new(star(8.0), c.filled()))),
            }
            .map_err(|x| e(&x))?;
            top.draw(&Text::new(
                text.to_string(),
                (x + 28, 7),
                ("sans-serif", 13).into_font().color(&BLACK),
            ))
            .map_err(|x| e(&x))?;
            x += 44 + 7 * text.chars().count() as i32;
        }
        let areas = body.split_evenly((1, n));
        for (area, f) in areas.iter().zip(frames) {
            let (aw, ah) = area.dim_in_pixel();
            let (lm, bm, tm, rm) = (54u32, 40u32, 28u32, 8u32);
            // Equal scales.
            let pwid = (aw - lm - rm) as f64;
            let phei = (ah - bm - tm) as f64;
            let (mut xr, mut yr) = (xr, yr);
            let (sx, sy) = ((xr.1 - xr.0) / pwid, (yr.1 - yr.0) / phei);
            if sx > sy {
                let c = 0.5 * (yr.0 + yr.1);
                yr = (c - 0.5 * sx * phei, c + 0.5 * sx * phei);
            } else {
                let c = 0.5 * (xr.0 + xr.1);
                xr = (c - 0.5 * sy * pwid, c + 0.5 * sy * pwid);
            }
            let mut chart = ChartBuilder::on(area)
                .caption(&f.title, ("sans-serif", 14).into_font().color(&BLACK))
                .margin_top(4)
                .margin_right(rm)
                .x_label_area_size(bm)
                .y_label_area_size(lm)
                .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
                .map_err(|x| e(&x))?;
            chart
                .configure_mesh()
                .x_desc("forward (m)")
                .y_desc("up (m)")
                .x_labels(5)
                .y_labels(6)
                .max_light_lines(1)
                .light_line_style(RGBColor(240, 240, 240))
                .bold_line_style(RGBColor(220, 220, 220))
                .label_style(("sans-serif", 11))
                .axis_desc_style(("sans-serif", 12))
                .x_label_formatter(&|v| tick(*v))
                .y_label_formatter(&|v| tick(*v))
                .draw()
                .map_err(|x| e(&x))?;
            chart
                .draw_series(LineSeries::new(
                    vec![(xr.0, f.floor), (xr.1, f.floor)],
                    RGBColor(120, 120, 120).stroke_width(2),
                ))
                .map_err(|x| e(&x))?;
            for (a, b, c, wd) in &f.segments {
                chart
                    .draw_series(LineSeries::new(vec![*a, *b], c.stroke_width(*wd)))
                    .map_err(|x| e(&x))?;
            }
            let rmax = 22.0;
            for (p, m, _) in &f.joints {
                if m.is_finite() && *m > 0.0 && m_max > 0.0 {
                    let r = (rmax * (m / m_max).sqrt()).max(1.5);
                    chart
                        .draw_series(std::iter::once(Circle::new(
                            *p,
                            r as i32,
                            BLACK.stroke_width(2),
                        )))
                        .map_err(|x| e(&x))?;
                }
                chart
                    .draw_series(std::iter::once(Circle::new(*p, 3, BLACK.filled())))
                    .map_err(|x| e(&x))?;
            }
            chart
                .draw_series(std::iter::once(Circle::new(
                    f.com,
                    6,
                    RGBColor(220, 30, 30).filled(),
                )))
                .map_err(|x| e(&x))?;
            if let Some(c) = f.cop {
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at(c)
                            + Polygon::new(star(9.0), RGBColor(20, 150, 40).filled()),
                    ))
                    .map_err(|x| e(&x))?;
            }
        }
        root.present().map_err(|x| e(&x))?;
    }
    Ok(finish(buf, id, title, w, h))
}
