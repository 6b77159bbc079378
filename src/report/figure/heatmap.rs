//! Heat maps: a grid of cells (rows × columns, each with a label) coloured by value on
//! a diverging scale centred on zero, with the value printed in each cell and a colour
//! bar. Missing cells (NaN) are left blank. Used for the gap map (z-scores per
//! channel component × phase and band).

use plotters::prelude::*;

use super::FigureError;
use crate::report::page::escape;

/// A heat map's data: `values[row][col]`.
#[derive(Debug, Clone)]
pub struct HeatMap {
    /// Row labels (left).
    pub rows: Vec<String>,
    /// Column labels (top).
    pub cols: Vec<String>,
    /// Values, one row per label (NaN: blank).
    pub values: Vec<Vec<f64>>,
    /// Magnitude at which the colour saturates (the scale runs `−limit … +limit`).
    pub limit: f64,
    /// A value printed with its cell is marked bold above this (e.g. a threshold).
    pub mark_above: f64,
    /// What the values are (colour-bar label, with unit).
    pub value_label: String,
}

/// Colour of `v` on the diverging blue–white–red scale saturating at `limit`.
pub fn diverging(v: f64, limit: f64) -> RGBColor {
    if !v.is_finite() {
        return RGBColor(255, 255, 255);
    }
    let t = (v / limit.max(1e-12)).clamp(-1.0, 1.0);
    let mix = |a: u8, b: u8, s: f64| (a as f64 + (b as f64 - a as f64) * s).round() as u8;
    if t >= 0.0 {
        RGBColor(mix(255, 200, t), mix(255, 30, t), mix(255, 30, t))
    } else {
        RGBColor(mix(255, 30, -t), mix(255, 90, -t), mix(255, 200, -t))
    }
}

/// The heat map as one `<svg>` (`id`, accessible `title`), cells `cell_w × cell_h` px.
pub fn heatmap(
    id: &str,
    title: &str,
    map: &HeatMap,
    (cell_w, cell_h): (u32, u32),
) -> Result<String, FigureError> {
    if map.rows.is_empty() || map.cols.is_empty() {
        return Err(FigureError::Missing(format!(
            "heat map '{title}' has no cells"
        )));
    }
    let label_w = 8 * map
        .rows
        .iter()
        .map(|r| r.chars().count())
        .max()
        .unwrap_or(4) as u32
        + 16;
    let head_h = 8 * map
        .cols
        .iter()
        .map(|c| c.chars().count())
        .max()
        .unwrap_or(4) as u32
        + 16;
    let bar_h = 46u32;
    let w = label_w + cell_w * map.cols.len() as u32 + 12;
    let h = head_h + cell_h * map.rows.len() as u32 + bar_h;
    let e = FigureError::draw;
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(e)?;
        let font = ("sans-serif", 12).into_font();
        for (ci, c) in map.cols.iter().enumerate() {
            let x = (label_w + cell_w * ci as u32 + cell_w / 2) as i32;
            let style = font
                .clone()
                .transform(FontTransform::Rotate270)
                .color(&BLACK);
            root.draw(&Text::new(c.clone(), (x - 6, head_h as i32 - 6), style))
                .map_err(e)?;
        }
        for (ri, r) in map.rows.iter().enumerate() {
            let y = (head_h + cell_h * ri as u32) as i32;
            root.draw(&Text::new(
                r.clone(),
                (6, y + cell_h as i32 / 2 - 6),
                font.clone().color(&BLACK),
            ))
            .map_err(e)?;
            for ci in 0..map.cols.len() {
                let v = map.values.get(ri).and_then(|x| x.get(ci)).copied();
                let v = v.unwrap_or(f64::NAN);
                let x = (label_w + cell_w * ci as u32) as i32;
                root.draw(&Rectangle::new(
                    [(x, y), (x + cell_w as i32 - 1, y + cell_h as i32 - 1)],
                    diverging(v, map.limit).filled(),
                ))
                .map_err(e)?;
                if v.is_finite() {
                    let txt = format!("{v:.1}");
                    let f = if v > map.mark_above {
                        ("sans-serif", 11).into_font().style(FontStyle::Bold)
                    } else {
                        ("sans-serif", 10).into_font()
                    };
                    root.draw(&Text::new(
                        txt,
                        (x + 3, y + cell_h as i32 / 2 - 5),
                        f.color(&BLACK),
                    ))
                    .map_err(e)?;
                }
            }
        }
        // Colour bar.
        let y0 = (head_h + cell_h * map.rows.len() as u32 + 10) as i32;
        let (bx, bw) = (label_w as i32, (w - label_w - 12) as i32);
        let steps = 40;
        for s in 0..steps {
            let v = map.limit * (2.0 * (s as f64 + 0.5) / steps as f64 - 1.0);
            let x = bx + bw * s / steps;
            root.draw(&Rectangle::new(
                [(x, y0), (bx + bw * (s + 1) / steps, y0 + 10)],
                diverging(v, map.limit).filled(),
            ))
            .map_err(e)?;
        }
        for (frac, v) in [(0.0, -map.limit), (0.5, 0.0), (1.0, map.limit)] {
            root.draw(&Text::new(
                format!("{v:.0}"),
                (bx + (frac * bw as f64) as i32 - 6, y0 + 13),
                font.clone().color(&BLACK),
            ))
            .map_err(e)?;
        }
        root.draw(&Text::new(
            map.value_label.clone(),
            (6, y0),
            font.clone().color(&BLACK),
        ))
        .map_err(e)?;
        root.present().map_err(e)?;
    }
    let head_end = buf.find('>').unwrap_or(0);
    Ok(format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"{}\" class=\"figure-svg\" viewBox=\"0 0 {w} {h}\" width=\"{w}\" height=\"{h}\" style=\"max-width:100%;height:auto\" role=\"img\"><title>{}</title>{}",
        escape(id),
        escape(title),
        &buf[head_end + 1..]
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diverging_scale_is_white_at_zero_and_saturates_symmetrically() {
        assert_eq!(diverging(0.0, 5.0), RGBColor(255, 255, 255));
        assert_eq!(diverging(5.0, 5.0), diverging(50.0, 5.0));
        assert_eq!(diverging(-5.0, 5.0), RGBColor(30, 90, 200));
        assert_eq!(diverging(f64::NAN, 5.0), RGBColor(255, 255, 255));
        // Red grows with the value.
        assert!(diverging(2.0, 5.0).1 > diverging(4.0, 5.0).1);
    }

    #[test]
    fn heatmap_draws_every_cell_and_its_labels() {
        let m = HeatMap {
            rows: vec!["Fz".into(), "My".into()],
            cols: vec!["rise <2".into(), "rise 2-10".into(), "stand <2".into()],
            values: vec![vec![1.0, 7.5, f64::NAN], vec![-2.0, 0.0, 3.0]],
            limit: 6.0,
            mark_above: 5.0,
            value_label: "z".into(),
        };
        let s = heatmap("fig-h", "gap <map>", &m, (60, 24)).unwrap();
        assert!(s.starts_with("<svg") && s.contains("id=\"fig-h\""));
        assert!(s.contains("<title>gap &lt;map&gt;</title>"));
        for t in ["Fz", "My", "rise 2-10", "7.5", "-2.0", "3.0"] {
            assert!(s.contains(t), "{t}");
        }
        // Five finite cells print their value; the NaN cell prints none.
        assert_eq!(s.matches(">NaN<").count(), 0);
        assert!(heatmap("x", "t", &HeatMap { rows: vec![], ..m }, (60, 24)).is_err());
    }
}
