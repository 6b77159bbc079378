//! Marker targets for IK: which model markers the recording has (directly, renamed,
//! or computed as virtual markers), their per-frame positions, and zero-phase
//! low-pass filtering of them.

use std::collections::BTreeMap;

use super::config::EndPaddingSetting;
use super::filter::{Signal, lowpass};
use nalgebra::{Matrix3, Vector3};

use super::error::{PipelineError, Stage};
use crate::io::Trial;
use crate::model::{FrameKind, Model};
use crate::signal::{
    FilterWorkspace, ResidualConfig, ShortRunPolicy, finite_runs, residual_analysis,
};

/// Where an IK target comes from.
#[derive(Debug, Clone, PartialEq)]
enum Source {
    /// A column of the recording.
    File(usize),
    /// A virtual marker of the model (index) from these recording columns.
    Virtual(usize, Vec<usize>),
}

/// Per-frame target positions of the model markers found in a recording.
#[derive(Debug, Clone)]
pub struct MarkerTargets {
    /// Model marker / point names, one per target column.
    pub names: Vec<String>,
    /// Names computed as virtual markers (subset of `names`).
    pub virtual_names: Vec<String>,
    /// Model markers the recording lacks.
    pub missing: Vec<String>,
    /// Positions, `frame * names.len() + column` (m, lab frame with +z up); NaN for gaps.
    pub positions: Vec<Vector3<f64>>,
    /// Number of frames.
    pub n_frames: usize,
    /// Frame rate (Hz).
    pub rate_hz: f64,
}

impl MarkerTargets {
    /// Number of target columns.
    pub fn n_markers(&self) -> usize {
        self.names.len()
    }

    /// Names as `&str` (what the IK solver takes).
    pub fn name_refs(&self) -> Vec<&str> {
        self.names.iter().map(String::as_str).collect()
    }
}

/// Rotation taking lab coordinates with `up` (`"+z"`, `"+y"`, `"-x"`, …) as the
/// vertical to biodyn's +z-up lab: the smallest rotation carrying `up` onto +z
/// (for `+y`, OpenSim's convention: x stays forward, y → z, z → −y).
pub fn up_axis_rotation(up: &str) -> Option<Matrix3<f64>> {
    let r = match up.trim() {
        "+z" | "z" => Matrix3::identity(),
        "-z" => Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0),
        "+y" | "y" => Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0),
        "-y" => Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0),
        "+x" | "x" => Matrix3::new(0.0, 0.0, -1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0),
        "-x" => Matrix3::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0),
        _ => return None,
    };
    Some(r)
}

/// Collect the targets of `model`'s markers from `trial`. `rename` maps recording
/// labels to model marker names (applied first); `lab_to_zup` rotates the recording's
/// lab frame to +z up. Fails when fewer than 3 markers are found.
pub fn marker_targets(
    model: &Model,
    trial: &Trial,
    file: &str,
    rename: &BTreeMap<String, String>,
    lab_to_zup: &Matrix3<f64>,
) -> Result<MarkerTargets, PipelineError> {
    let fs = trial.point_rate_hz;
    if !(fs.is_finite() && fs > 0.0) {
        return Err(PipelineError::trial(
            file,
            Stage::Ingest,
            format!("marker rate {fs} Hz is not usable"),
        ));
    }
    let labels: Vec<&str> = trial
        .markers
        .labels
        .iter()
        .map(|l| rename.get(l).map(String::as_str).unwrap_or(l.as_str()))
        .collect();
    let col = |name: &str| labels.iter().position(|l| *l == name);
    let (mut names, mut sources, mut missing, mut virtual_names) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for f in model.frames() {
        if !matches!(f.kind, FrameKind::Marker | FrameKind::Point) {
            continue;
        }
        let name = &f.name;
        if let Some(c) = col(name) {
            names.push(name.clone());
            sources.push(Source::File(c));
        } else if let Some(v) = model.virtual_markers().iter().position(|v| &v.name == name) {
            let inputs: Option<Vec<usize>> = model.virtual_markers()[v]
                .inputs()
                .iter()
                .map(|n| col(n))
                .collect();
            match inputs {
                Some(cols) => {
                    names.push(name.clone());
                    virtual_names.push(name.clone());
                    sources.push(Source::Virtual(v, cols));
                }
                None => missing.push(name.clone()),
            }
        } else if f.kind == FrameKind::Marker {
            missing.push(name.clone());
        }
    }
    if names.len() < 3 {
        return Err(PipelineError::trial(
            file,
            Stage::Ingest,
            format!(
                "only {} of the model's markers are in the file (need ≥ 3); model markers missing: {}; file labels: {}",
                names.len(),
                missing.join(" "),
                labels.join(" ")
            ),
        ));
    }
    let n = trial.markers.n_frames;
    let m = names.len();
    let nan = Vector3::repeat(f64::NAN);
    let mut positions = vec![nan; n * m];
    let mut inputs = Vec::new();
    for k in 0..n {
        for (i, src) in sources.iter().enumerate() {
            let p = match src {
                Source::File(c) => trial.markers.get(k, *c).unwrap_or(nan),
                Source::Virtual(v, cols) => {
                    inputs.clear();
                    inputs.extend(cols.iter().map(|c| trial.markers.get(k, *c).unwrap_or(nan)));
                    model.virtual_markers()[*v].compute(&inputs)
                }
            };
            positions[k * m + i] = lab_to_zup * p;
        }
    }
    Ok(MarkerTargets {
        names,
        virtual_names,
        missing,
        positions,
        n_frames: n,
        rate_hz: fs,
    })
}

/// What [`filter_targets`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterOutcome {
    /// Cut-off applied (Hz); 0 when the trial was too short or filtering was off.
    pub cutoff_hz: f64,
    /// Samples dropped (NaN) because their run between gaps was too short to filter.
    pub dropped_samples: usize,
}

/// Zero-phase 2nd-order Butterworth (−3 dB at `cutoff_hz` after both passes) of every
/// target coordinate, run by run between gaps. `cutoff_hz = 0` leaves them raw; trials
/// too short for the zero-phase padding are left raw (reported as cut-off 0).
pub fn filter_targets(
    t: &mut MarkerTargets,
    cutoff_hz: f64,
    padding: EndPaddingSetting,
    file: &str,
) -> Result<FilterOutcome, PipelineError> {
    let n = t.n_frames;
    if cutoff_hz <= 0.0 || n <= 3 * 9 {
        return Ok(FilterOutcome {
            cutoff_hz: 0.0,
            dropped_samples: 0,
        });
    }
    let f = lowpass(cutoff_hz, t.rate_hz, padding, Signal::Motion)
        .map_err(|e| PipelineError::trial(file, Stage::Ik, format!("marker filter: {e}")))?;
    let m = t.n_markers();
    let mut ws = FilterWorkspace::with_capacity(&f, n);
    let (mut x, mut y) = (vec![0.0; n], vec![0.0; n]);
    let mut dropped = 0;
    for i in 0..m {
        for a in 0..3 {
            for k in 0..n {
                x[k] = t.positions[k * m + i][a];
            }
            // Runs too short to filter are dropped (NaN) rather than kept raw.
            let rep = f
                .filtfilt_gaps_into(&x, &mut y, &mut ws, ShortRunPolicy::SetNan)
                .map_err(|e| {
                    PipelineError::trial(
                        file,
                        Stage::Ik,
                        format!("filtering marker {}: {e}", t.names[i]),
                    )
                })?;
            dropped += rep.short_samples;
            for k in 0..n {
                t.positions[k * m + i][a] = y[k];
            }
        }
    }
    Ok(FilterOutcome {
        cutoff_hz,
        dropped_samples: dropped,
    })
}

/// Median of Winter's residual-analysis cut-off over every target coordinate (longest
/// gap-free run of each, ≥ 64 samples): `(cut-off Hz, coordinates used)`. Falls back
/// to 6 Hz when no coordinate qualifies.
pub fn residual_cutoff(t: &MarkerTargets, padding: EndPaddingSetting) -> (f64, usize) {
    let cfg = ResidualConfig {
        trend_degree: match padding {
            EndPaddingSetting::Odd => None,
            // Marker positions: the parabola of `filter::Signal::Motion`.
            EndPaddingSetting::Trend => Some(2),
        },
        ..ResidualConfig::default()
    };
    let (n, m) = (t.n_frames, t.n_markers());
    let mut found = Vec::new();
    let mut x = vec![0.0; n];
    for i in 0..m {
        for a in 0..3 {
            for k in 0..n {
                x[k] = t.positions[k * m + i][a];
            }
            let Some(run) = finite_runs(&x).max_by_key(|r| r.len()) else {
                continue;
            };
            if run.len() < 64 {
                continue;
            }
            if let Ok(r) = residual_analysis(&x[run.start..run.start + run.len()], t.rate_hz, &cfg)
                && r.cutoff_hz.is_finite()
            {
                found.push(r.cutoff_hz);
            }
        }
    }
    if found.is_empty() {
        return (6.0, 0);
    }
    found.sort_by(|a, b| a.total_cmp(b));
    (found[found.len() / 2], found.len())
}
