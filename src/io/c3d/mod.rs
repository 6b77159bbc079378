//! C3D reading: header, parameter section and data section, faithful to the file.
//!
//! A short tour:
//!
//! * [`read_c3d_parameters`] returns the parameter section alone (`PROCESSING`).
//! * [`read_c3d`] / [`parse_c3d`] return a [`Trial`] — markers in
//!   metres with NaN gaps, model outputs in their own units, scaled analog channels,
//!   events, rates, first frame and the force plates of `FORCE_PLATFORM`.
//! * [`bytes`] decodes Intel, DEC and SGI/MIPS numbers; [`params`] parses the
//!   parameter section; `data` decodes the frames; `meta` builds events and plates;
//!   [`writer`] writes small Intel/float files (sample data, tests).
//!
//! biodyn parses C3D itself rather than through c3dio 0.8: c3dio drops
//! `FORCE_PLATFORM:CAL_MATRIX` and the parameter-section events, decodes UNSIGNED
//! analog data and the float-format residual word as signed, rejects files without
//! `POINT:UNITS`, and panics (index and subtraction overflows) on malformed files.
//! The reasons and the tests that demonstrate each defect are in
//! `docs/methods/ingest.md`. Where the C3D specification leaves room, biodyn follows
//! ezc3d 1.7.2 (which parameter wins over the header, the `ORIGIN` sign rule), so that
//! results can be compared with it to 1e-6.

pub mod bytes;
mod data;
mod meta;
pub mod params;
pub mod writer;

use std::path::Path;

use crate::io::units::LengthUnit;
use crate::io::{AnalogSet, PointSet, Trial};
use bytes::{Processor, b2};
pub use params::{Param, ParamData, Parameters};

/// Errors of the C3D reader. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum C3dError {
    /// The file could not be read.
    #[error("{file}: cannot read the file: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// Zero-length file.
    #[error("{file}: the file is empty (0 bytes), not a C3D file")]
    Empty { file: String },
    /// Not a C3D file (bad key byte, processor byte, block pointers).
    #[error("{file}: not a C3D file: {reason}")]
    NotC3d { file: String, reason: String },
    /// A section is malformed.
    #[error("{file}: malformed {section} section at byte {offset}: {reason}")]
    Malformed {
        file: String,
        section: &'static str,
        offset: usize,
        reason: String,
    },
    /// The data section holds fewer frames than the header and parameters announce.
    #[error(
        "{file}: truncated data section: {expected_frames} frames of {frame_bytes} bytes announced, \
         only {available_bytes} bytes after byte {data_start} (room for {complete_frames} frames)"
    )]
    Truncated {
        file: String,
        expected_frames: usize,
        frame_bytes: usize,
        data_start: usize,
        available_bytes: usize,
        complete_frames: usize,
    },
    /// A unit string is not understood.
    #[error(
        "{file}: {field} = {value:?} is not a length unit (expected m, cm, mm or in); pass the unit explicitly"
    )]
    Units {
        file: String,
        field: &'static str,
        value: String,
    },
}

/// Options of the C3D reader.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct C3dOptions {
    /// Length unit of the points, overriding `POINT:UNITS` (needed for files whose
    /// `POINT:UNITS` is missing or wrong).
    pub point_units: Option<LengthUnit>,
}

/// Read a C3D file.
pub fn read_c3d(path: impl AsRef<Path>, opts: &C3dOptions) -> Result<Trial, C3dError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| C3dError::Io {
        file: file.clone(),
        source,
    })?;
    parse_c3d(&bytes, &file, opts)
}

/// Read only the parameter section of a C3D file (e.g. the subject values Vicon Nexus
/// stores in `PROCESSING`). Duplicate definitions keep the first, as [`read_c3d`].
pub fn read_c3d_parameters(path: impl AsRef<Path>) -> Result<Parameters, C3dError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| C3dError::Io {
        file: file.clone(),
        source,
    })?;
    let not_c3d = |reason: String| C3dError::NotC3d {
        file: file.clone(),
        reason,
    };
    if bytes.len() < 512 || bytes[1] != 0x50 || bytes[0] == 0 {
        return Err(not_c3d(
            "no C3D header (key byte 0x50 and a parameter pointer)".into(),
        ));
    }
    let pstart = (bytes[0] as usize - 1) * 512;
    let processor = bytes
        .get(pstart + 3)
        .and_then(|&b| Processor::from_byte(b))
        .ok_or_else(|| not_c3d("no processor type in the parameter section".into()))?;
    let header = read_header(&bytes, processor);
    params::parse(&bytes, pstart, processor, Some(header.data_block))
        .map(|(p, _)| p)
        .map_err(|(offset, reason)| C3dError::Malformed {
            file: file.clone(),
            section: "parameter",
            offset,
            reason,
        })
}

/// Header fields (512-byte block 1), decoded with the file's processor type.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Header {
    pub param_block: usize,
    pub n_points: usize,
    pub n_analog_measurements: usize,
    pub first_frame: u16,
    pub last_frame: u16,
    pub scale: f32,
    pub data_block: usize,
    pub analog_per_frame: usize,
    pub frame_rate: f32,
    /// Header events `(time s, label, displayed)`.
    pub events: Vec<(f32, String, bool)>,
}

fn read_header(bytes: &[u8], p: Processor) -> Header {
    let w = |pos: usize| b2(bytes, pos).map(|b| p.u16(b)).unwrap_or(0);
    let f = |pos: usize| params::f32_at(bytes, pos, p).unwrap_or(0.0);
    let mut events = Vec::new();
    if w(298) == 12345 {
        let n = (w(300) as usize).min(18);
        for i in 0..n {
            let label: String = bytes[396 + 4 * i..400 + 4 * i]
                .iter()
                .map(|&b| b as char)
                .collect();
            events.push((
                f(304 + 4 * i),
                label.trim_end_matches([' ', '\0']).to_string(),
                bytes[376 + i] == 0,
            ));
        }
    }
    Header {
        param_block: bytes[0] as usize,
        n_points: w(2) as usize,
        n_analog_measurements: w(4) as usize,
        first_frame: w(6),
        last_frame: w(8),
        scale: f(12),
        data_block: w(16) as usize,
        analog_per_frame: w(18) as usize,
        frame_rate: f(20),
        events,
    }
}

/// Parse a C3D file held in memory. `file` names it in errors.
pub fn parse_c3d(bytes: &[u8], file: &str, opts: &C3dOptions) -> Result<Trial, C3dError> {
    let not_c3d = |reason: String| C3dError::NotC3d {
        file: file.to_string(),
        reason,
    };
    if bytes.is_empty() {
        return Err(C3dError::Empty {
            file: file.to_string(),
        });
    }
    if bytes.len() < 512 {
        return Err(not_c3d(format!(
            "only {} bytes, a C3D header alone is 512",
            bytes.len()
        )));
    }
    if bytes[1] != 0x50 {
        return Err(not_c3d(format!(
            "byte 2 is 0x{:02X}, a C3D file has the key 0x50 there",
            bytes[1]
        )));
    }
    let pblock = bytes[0] as usize;
    if pblock == 0 {
        return Err(not_c3d(
            "the parameter section pointer (byte 1) is 0".into(),
        ));
    }
    let pstart = (pblock - 1) * 512;
    let proc_byte = *bytes.get(pstart + 3).ok_or_else(|| {
        not_c3d(format!(
            "the parameter section (block {pblock}) lies beyond the end of the file"
        ))
    })?;
    let processor = Processor::from_byte(proc_byte)
        .ok_or_else(|| not_c3d(format!("unknown processor type 0x{proc_byte:02X} (expected 0x54 Intel, 0x55 DEC, 0x56 SGI/MIPS)")))?;
    let header = read_header(bytes, processor);
    let (params, mut warnings) = params::parse(bytes, pstart, processor, Some(header.data_block))
        .map_err(|(offset, reason)| C3dError::Malformed {
        file: file.to_string(),
        section: "parameter",
        offset,
        reason,
    })?;
    let layout = data::Layout::resolve(&header, &params, bytes.len(), &mut warnings);
    if params.has_group("ROTATION") {
        warnings.push(
            "ROTATION group present (rigid-body rotation data stored after the frames); not read"
                .into(),
        );
    }
    let (unit, unit_to_m) = point_unit(&params, file, opts, &mut warnings)?;
    let decoded = data::decode(
        bytes,
        file,
        processor,
        &layout,
        &params,
        unit_to_m,
        &mut warnings,
    )?;
    let events = meta::events(&params, &header);
    let plates = meta::plates(&params, unit_to_m, decoded.analog.len(), &mut warnings);
    let format = format!(
        "C3D ({}, {})",
        processor.name(),
        if layout.float { "float" } else { "integer" }
    );
    let point_order = decoded.point_order;
    let truncated = decoded.truncated;
    let (markers, model_outputs, analog): (PointSet, PointSet, AnalogSet) =
        (decoded.markers, decoded.model_outputs, decoded.analog);
    Ok(Trial {
        source: file.to_string(),
        format,
        point_rate_hz: layout.point_rate,
        first_frame: header.first_frame as u32,
        markers,
        model_outputs,
        analog,
        events,
        plates,
        point_order,
        point_unit: (unit, unit_to_m),
        warnings,
        truncated,
    })
}

/// The points' length unit: the override, else `POINT:UNITS`, else millimetres with a warning.
fn point_unit(
    params: &Parameters,
    file: &str,
    opts: &C3dOptions,
    warnings: &mut Vec<String>,
) -> Result<(String, f64), C3dError> {
    if let Some(u) = opts.point_units {
        return Ok((u.symbol().to_string(), u.to_m()));
    }
    match params.string("POINT", "UNITS") {
        Some(s) if !s.trim().is_empty() => match s.parse::<LengthUnit>() {
            Ok(u) => Ok((u.symbol().to_string(), u.to_m())),
            Err(_) => Err(C3dError::Units {
                file: file.to_string(),
                field: "POINT:UNITS",
                value: s,
            }),
        },
        _ => {
            warnings.push("POINT:UNITS is missing; assuming millimetres (the C3D default)".into());
            Ok(("mm".into(), 0.001))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::writer::{C3dSpec, write_c3d};
    use super::*;

    #[test]
    fn header_events_are_used_without_an_event_group() {
        let mut b = write_c3d(&C3dSpec {
            point_rate_hz: 50.0,
            n_frames: 10,
            ..Default::default()
        });
        let put = |b: &mut Vec<u8>, pos: usize, v: &[u8]| b[pos..pos + v.len()].copy_from_slice(v);
        put(&mut b, 298, &12345u16.to_le_bytes());
        put(&mut b, 300, &2u16.to_le_bytes());
        put(&mut b, 304, &0.25f32.to_le_bytes());
        put(&mut b, 308, &0.5f32.to_le_bytes());
        put(&mut b, 396, b"RHS LTO ");
        let t = parse_c3d(&b, "events.c3d", &C3dOptions::default()).unwrap();
        let got: Vec<(String, f64)> = t
            .events
            .iter()
            .map(|e| (e.label.clone(), e.time_s))
            .collect();
        assert_eq!(
            got,
            vec![("RHS".to_string(), 0.25), ("LTO".to_string(), 0.5)]
        );
        assert_eq!(t.n_frames(), 10);
    }

    #[test]
    fn unknown_point_unit_is_an_error_naming_it() {
        let b = write_c3d(&C3dSpec {
            point_rate_hz: 50.0,
            n_frames: 1,
            point_units: Some("furlong".into()),
            ..Default::default()
        });
        let e = parse_c3d(&b, "u.c3d", &C3dOptions::default()).unwrap_err();
        assert!(
            e.to_string().contains("furlong") && e.to_string().contains("u.c3d"),
            "{e}"
        );
        let t = parse_c3d(
            &b,
            "u.c3d",
            &C3dOptions {
                point_units: Some(LengthUnit::Mm),
            },
        )
        .unwrap();
        assert_eq!(t.point_unit.0, "mm");
    }
}
