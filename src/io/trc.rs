//! OpenSim / Motion Analysis `.trc` marker files.
//!
//! Layout: line 1 `PathFileType 4 (X/Y/Z) name`; line 2 header keys; line 3 their
//! values (`DataRate CameraRate NumFrames NumMarkers Units …`); line 4
//! `Frame# Time M1 (tab tab) M2 …`; line 5 `X1 Y1 Z1 …`; then one row per frame.
//! Empty fields are gaps. The unit comes from the `Units` key (or the caller); the
//! marker count is whatever the label row and the data rows really hold — a header
//! `NumMarkers` that disagrees is reported as a warning, not trusted.

use std::path::Path;

use super::text::{TextError, parse_num, read_to_string, split_fields};
use super::units::LengthUnit;
use super::{PointSet, Trial};

/// Read a `.trc` file. `units` overrides the file's `Units` key.
pub fn read_trc(path: impl AsRef<Path>, units: Option<LengthUnit>) -> Result<Trial, TextError> {
    let (file, text) = read_to_string(path.as_ref())?;
    parse_trc(&text, &file, units)
}

/// Parse `.trc` text.
pub fn parse_trc(text: &str, file: &str, units: Option<LengthUnit>) -> Result<Trial, TextError> {
    let lines: Vec<&str> = text.lines().collect();
    let hdr = |line: usize, reason: &str| TextError::Header {
        file: file.into(),
        line,
        reason: reason.into(),
    };
    if lines.is_empty() || text.trim().is_empty() {
        return Err(TextError::NoData { file: file.into() });
    }
    if !lines[0].starts_with("PathFileType") {
        return Err(hdr(
            1,
            "not a TRC file (the first line does not start with PathFileType)",
        ));
    }
    if lines.len() < 5 {
        return Err(hdr(lines.len(), "TRC header needs 5 lines"));
    }
    let keys: Vec<&str> = split_fields(lines[1]).into_iter().map(str::trim).collect();
    let vals: Vec<&str> = split_fields(lines[2]).into_iter().map(str::trim).collect();
    let get = |k: &str| {
        keys.iter()
            .position(|x| x.eq_ignore_ascii_case(k))
            .and_then(|i| vals.get(i).copied())
    };
    let rate: f64 = get("DataRate")
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| hdr(3, "DataRate missing or not a number"))?;
    let mut warnings = Vec::new();
    let unit = match units {
        Some(u) => u,
        None => {
            let u = get("Units").ok_or_else(|| TextError::MissingUnits { file: file.into() })?;
            u.parse::<LengthUnit>().map_err(|e| TextError::Units {
                file: file.into(),
                field: "Units".into(),
                reason: e.to_string(),
            })?
        }
    };
    let label_fields = split_fields(lines[3]);
    let mut labels: Vec<String> = label_fields
        .iter()
        .skip(2)
        .map(|s| s.trim())
        .filter(|s| !s.is_empty())
        .map(String::from)
        .collect();
    let header_markers: Option<usize> = get("NumMarkers").and_then(|v| v.parse().ok());
    let header_frames: Option<usize> = get("NumFrames").and_then(|v| v.parse().ok());
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut frame_numbers = Vec::new();
    let mut times = Vec::new();
    for (li, line) in lines.iter().enumerate().skip(5) {
        if line.trim().is_empty() {
            continue;
        }
        let f = split_fields(line);
        let mut row = Vec::with_capacity(f.len());
        for (ci, v) in f.iter().enumerate() {
            let x = parse_num(v).ok_or_else(|| TextError::Number {
                file: file.into(),
                line: li + 1,
                column: ci + 1,
                field: if ci == 0 {
                    "Frame#".into()
                } else if ci == 1 {
                    "Time".into()
                } else {
                    format!("coordinate {}", ci - 1)
                },
                value: v.to_string(),
            })?;
            row.push(x);
        }
        if row.len() < 2 {
            return Err(hdr(li + 1, "a data row needs Frame# and Time"));
        }
        frame_numbers.push(row[0]);
        times.push(row[1]);
        row.drain(..2);
        // Trailing empty field from a trailing tab.
        while row.len() % 3 != 0 && row.last().is_some_and(|x| x.is_nan()) {
            row.pop();
        }
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(TextError::NoData { file: file.into() });
    }
    // Markers really present: up to the last column holding a value in any row.
    let data_markers = rows
        .iter()
        .filter_map(|r| r.iter().rposition(|v| v.is_finite()))
        .max()
        .map_or(0, |i| i / 3 + 1);
    let n = labels.len().max(data_markers);
    if header_markers.is_some_and(|h| h != labels.len()) || data_markers != labels.len() {
        warnings.push(format!(
            "NumMarkers says {}, the label row names {}, the data rows hold {data_markers}; reading {n} markers",
            header_markers.map_or("nothing".into(), |h| h.to_string()),
            labels.len()
        ));
    }
    for k in labels.len()..n {
        labels.push(format!("M{}", k + 1));
    }
    let s = unit.to_m();
    let mut data = vec![f64::NAN; rows.len() * n * 3];
    let mut any = false;
    for (fi, row) in rows.iter().enumerate() {
        for (j, &v) in row.iter().enumerate().take(n * 3) {
            data[fi * n * 3 + j] = v * s;
            any |= v.is_finite();
        }
    }
    if !any {
        return Err(TextError::AllMissing { file: file.into() });
    }
    // A marker is a gap in a frame when any coordinate is missing.
    for chunk in data.chunks_exact_mut(3) {
        if chunk.iter().any(|c| !c.is_finite()) {
            chunk.fill(f64::NAN);
        }
    }
    let first_frame = frame_numbers
        .first()
        .copied()
        .filter(|f| f.is_finite() && *f >= 0.0)
        .unwrap_or(1.0) as u32;
    // Fewer rows than announced: the file was cut short.
    let truncated = header_frames
        .filter(|&h| h > rows.len())
        .map(|h| (rows.len(), h));
    if let Some((got, want)) = truncated {
        warnings.push(format!(
            "NumFrames says {want} but the file holds {got} rows (truncated?)"
        ));
    }
    Ok(Trial {
        source: file.into(),
        format: "TRC".into(),
        point_rate_hz: rate,
        first_frame,
        markers: PointSet {
            descriptions: vec![String::new(); n],
            units: vec!["m".into(); n],
            labels,
            n_frames: rows.len(),
            data,
        },
        point_unit: (unit.symbol().into(), s),
        warnings,
        truncated,
        ..Default::default()
    })
}
