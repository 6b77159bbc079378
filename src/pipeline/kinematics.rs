//! Calibration, inverse kinematics and coordinate derivatives of one trial — the
//! kinematic half of the session pipeline, shared by `biodyn ik` and `biodyn run`.

use std::collections::BTreeMap;
use std::time::Instant;

use super::config::EndPaddingSetting;
use super::filter::{Signal, lowpass};
use nalgebra::{DVector, Vector3};

use super::error::{PipelineError, Stage};
use super::markers::MarkerTargets;
use crate::kinematics::{
    IkSettings, IkSolver, IkTrajectory, TrackSettings, calibrate_markers,
    calibrate_segment_lengths, mean_frame, tangent_derivatives, track,
};
use crate::model::{Data, JointKind, Model};
use crate::signal::{FilterWorkspace, ShortRunPolicy, SmoothingSpline, SplineSmoothing};

/// How marker positions on the segments are calibrated.
#[derive(Debug, Clone, Copy)]
pub enum MarkerCalibrationSource<'a> {
    /// Keep the model's marker layout.
    None,
    /// From the mean pose of a static trial (targets in the motion's column order).
    Static(&'a MarkerTargets),
    /// From the motion itself.
    Motion,
}

/// Calibration settings.
#[derive(Debug, Clone, Copy)]
pub struct CalibrationOptions<'a> {
    /// Marker positions source.
    pub markers: MarkerCalibrationSource<'a>,
    /// Remove the rigid part of each segment's marker update (see
    /// [`calibrate_markers`]).
    pub anchor: bool,
    /// Seed 001's mean segment lengths from measured joint centres.
    pub segment_lengths: bool,
}

/// The calibrated model and what was done (JSON for summaries and provenance).
#[derive(Debug, Clone)]
pub struct Calibrated {
    /// Model with calibrated segment lengths and marker positions.
    pub model: Model,
    /// Human-readable lines of what changed.
    pub log: Vec<String>,
    /// Machine-readable record.
    pub record: serde_json::Value,
}

/// Reorder `static_targets` into the column order of `motion` (NaN where the static
/// trial lacks a marker).
pub fn align_static(static_targets: &MarkerTargets, motion: &MarkerTargets) -> MarkerTargets {
    let (ns, m) = (static_targets.n_frames, motion.n_markers());
    let ms = static_targets.n_markers();
    let cols: Vec<Option<usize>> = motion
        .names
        .iter()
        .map(|n| static_targets.names.iter().position(|s| s == n))
        .collect();
    let mut positions = vec![Vector3::repeat(f64::NAN); ns * m];
    for k in 0..ns {
        for (i, c) in cols.iter().enumerate() {
            if let Some(c) = c {
                positions[k * m + i] = static_targets.positions[k * ms + c];
            }
        }
    }
    MarkerTargets {
        names: motion.names.clone(),
        virtual_names: motion.virtual_names.clone(),
        missing: Vec::new(),
        positions,
        n_frames: ns,
        rate_hz: static_targets.rate_hz,
    }
}

/// Calibrate `model` to the subject: segment lengths first (they change where the
/// markers sit), then marker positions.
pub fn calibrate(
    model: &Model,
    motion: &MarkerTargets,
    opts: &CalibrationOptions,
    file: &str,
) -> Result<Calibrated, PipelineError> {
    let refs = motion.name_refs();
    let mut log = Vec::new();
    let mut record = serde_json::Map::new();
    let mut model = model.clone();
    if opts.segment_lengths {
        let (calibrated, changes) = calibrate_segment_lengths(&model, &refs, &motion.positions);
        if changes.is_empty() {
            return Err(PipelineError::trial(
                file,
                Stage::Calibrate,
                "segment-length calibration needs measured joint centres (e.g. RHJC, RKJC, RAJC for sts13pig); none found",
            ));
        }
        for c in &changes {
            log.push(format!(
                "segment length at {}: {:.1} mm → {:.1} mm ({} frames)",
                c.joint,
                1e3 * c.old,
                1e3 * c.new,
                c.frames
            ));
        }
        record.insert(
            "segment_lengths".into(),
            serde_json::json!(changes.iter().map(|c| serde_json::json!({"joint": c.joint, "old_m": c.old, "new_m": c.new, "frames": c.frames})).collect::<Vec<_>>()),
        );
        model = calibrated;
    }
    // The static trial's mean pose, or the whole motion.
    let (from, marker_targets): (&str, Option<Vec<Vector3<f64>>>) = match opts.markers {
        MarkerCalibrationSource::None => ("none", None),
        MarkerCalibrationSource::Motion => ("motion", Some(motion.positions.clone())),
        MarkerCalibrationSource::Static(st) => {
            let mean = mean_frame(&st.positions, st.n_markers());
            let present = mean
                .iter()
                .filter(|p| p.iter().all(|v| v.is_finite()))
                .count();
            if present < 3 {
                return Err(PipelineError::trial(
                    file,
                    Stage::Calibrate,
                    format!(
                        "static trial: only {present} of the {} markers used for the motion are present (need ≥ 3)",
                        st.n_markers()
                    ),
                ));
            }
            ("static", Some(mean))
        }
    };
    if let Some(targets) = marker_targets {
        let c = calibrate_markers(&model, &refs, &targets, 30, opts.anchor);
        log.push(format!(
            "marker calibration ({from}): RMS {:.1} mm → {:.1} mm",
            1e3 * c.rms_history[0],
            1e3 * c.rms_history.last().copied().unwrap_or(f64::NAN)
        ));
        record.insert(
            "markers".into(),
            serde_json::json!({"from": from, "anchor": opts.anchor, "rms_history_m": c.rms_history}),
        );
        model = c.model;
    }
    Ok(Calibrated {
        model,
        log,
        record: serde_json::Value::Object(record),
    })
}

/// Per-marker weights in the target column order from a name → weight map (default 1).
pub fn marker_weights(
    targets: &MarkerTargets,
    weights: &BTreeMap<String, f64>,
    file: &str,
) -> Result<Vec<f64>, PipelineError> {
    for (name, w) in weights {
        if !targets.names.contains(name) && !targets.missing.contains(name) {
            return Err(PipelineError::config(
                file,
                format!(
                    "IK weight for '{name}', which is not a marker of the model (markers: {})",
                    targets.names.join(" ")
                ),
            ));
        }
        if !(w.is_finite() && *w >= 0.0) {
            return Err(PipelineError::config(
                file,
                format!("IK weight of '{name}' is {w}; weights must be finite and ≥ 0"),
            ));
        }
    }
    Ok(targets
        .names
        .iter()
        .map(|n| weights.get(n).copied().unwrap_or(1.0))
        .collect())
}

/// IK of a whole trial.
#[derive(Debug, Clone)]
pub struct Solved {
    /// Per-frame solutions and reports.
    pub trajectory: IkTrajectory,
    /// `valid[k]`: frame k was solved.
    pub valid: Vec<bool>,
    /// Wall time of the solve (s).
    pub seconds: f64,
}

/// Solve every frame of `targets` (warm-started, see [`track`]).
pub fn solve(
    model: &Model,
    targets: &MarkerTargets,
    weights: &[f64],
    settings: IkSettings,
    file: &str,
) -> Result<Solved, PipelineError> {
    let refs = targets.name_refs();
    let mut solver = IkSolver::new(model, &refs, Some(weights), settings)
        .map_err(|e| PipelineError::trial(file, Stage::Ik, e.to_string()))?;
    let mut data = Data::new(model);
    let t0 = Instant::now();
    let trajectory = track(
        model,
        &mut solver,
        &mut data,
        &targets.positions,
        &model.neutral(),
        &TrackSettings::default(),
    );
    let seconds = t0.elapsed().as_secs_f64();
    let valid = trajectory.reports.iter().map(|r| r.status_ok()).collect();
    Ok(Solved {
        trajectory,
        valid,
        seconds,
    })
}

/// Zero-phase low-pass of the configuration trajectory (2nd order, −3 dB at
/// `cutoff_hz` after both passes; `cutoff_hz < 0`: the GCV smoothing spline of each
/// coordinate, `[markers] cutoff_hz = "gcv"`), for pipelines that filter coordinates after IK
/// instead of markers before it. Quaternion blocks are made sign-continuous, filtered
/// component-wise and renormalised (to first order the same as filtering in the
/// tangent space for the smooth, slow rotations of human motion); invalid frames split
/// the runs and keep their value. Returns the number of samples left unfiltered
/// because their run was too short.
pub fn filter_coordinates(
    model: &Model,
    q: &mut [DVector<f64>],
    valid: &[bool],
    cutoff_hz: f64,
    rate_hz: f64,
    padding: EndPaddingSetting,
    file: &str,
) -> Result<usize, PipelineError> {
    let n = q.len();
    if cutoff_hz == 0.0 || n <= 3 * 9 {
        return Ok(0);
    }
    // cutoff_hz < 0: the GCV spline per coordinate (`[markers] cutoff_hz = "gcv"`).
    let gcv = cutoff_hz < 0.0;
    let f = lowpass(
        if gcv { 1.0 } else { cutoff_hz },
        rate_hz,
        padding,
        Signal::Motion,
    )
    .map_err(|e| {
        PipelineError::trial(file, Stage::Derivatives, format!("coordinate filter: {e}"))
    })?;
    let mut spline = SmoothingSpline::new(rate_hz)
        .map_err(|e| PipelineError::trial(file, Stage::Derivatives, e.to_string()))?;
    let (mut d1, mut d2) = (vec![0.0; n], vec![0.0; n]);
    // Quaternion sign continuity (q and −q are the same rotation).
    for b in model.bodies() {
        let j = &b.joint;
        let qs = match j.kind {
            JointKind::Free => j.idx_q + 3,
            JointKind::Spherical => j.idx_q,
            _ => continue,
        };
        for k in 1..n {
            let dot: f64 = (0..4).map(|c| q[k][qs + c] * q[k - 1][qs + c]).sum();
            if dot < 0.0 {
                for c in 0..4 {
                    q[k][qs + c] = -q[k][qs + c];
                }
            }
        }
    }
    let mut ws = FilterWorkspace::with_capacity(&f, n);
    let (mut x, mut y) = (vec![0.0; n], vec![0.0; n]);
    let mut raw = 0;
    for c in 0..model.nq() {
        for k in 0..n {
            x[k] = if valid[k] { q[k][c] } else { f64::NAN };
        }
        let rep = if gcv {
            spline.smooth_gaps_into(&x, SplineSmoothing::Gcv, &mut y, &mut d1, &mut d2)
        } else {
            f.filtfilt_gaps_into(&x, &mut y, &mut ws, ShortRunPolicy::KeepRaw)
        }
        .map_err(|e| PipelineError::trial(file, Stage::Derivatives, e.to_string()))?;
        raw += rep.short_samples;
        if gcv {
            // Runs under 5 samples come back NaN: keep them raw.
            for k in 0..n {
                if !y[k].is_finite() {
                    y[k] = x[k];
                }
            }
        }
        for k in 0..n {
            if valid[k] {
                q[k][c] = y[k];
            }
        }
    }
    for qk in q.iter_mut() {
        model.normalize(qk);
    }
    Ok(raw)
}

/// Tangent-space velocities and accelerations of the solved trajectory (central
/// differences on the Lie group; NaN next to unsolved frames).
pub fn derivatives(
    model: &Model,
    q: &[DVector<f64>],
    valid: &[bool],
    rate_hz: f64,
) -> (Vec<DVector<f64>>, Vec<DVector<f64>>) {
    tangent_derivatives(model, q, valid, 1.0 / rate_hz)
}

/// Fit-quality record of a solved trajectory (seed 001 and OpenSim measures): mean
/// absolute error per direction, RMS / max marker error (mean over frames and worst
/// frame), global relative error (%), mean error per marker and per segment, and the
/// OpenSim checklist flags (RMS < 2 cm, max < 4 cm).
pub fn fit_summary(model: &Model, names: &[String], traj: &IkTrajectory) -> serde_json::Value {
    let q = traj.quality();
    let finite = |v: &[f64]| {
        v.iter()
            .copied()
            .filter(|x| x.is_finite())
            .collect::<Vec<_>>()
    };
    let mean = |v: &[f64]| {
        if v.is_empty() {
            f64::NAN
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    let peak = |v: &[f64]| v.iter().copied().fold(f64::NAN, f64::max);
    let rms = finite(&q.rms_per_frame);
    let mx = finite(&q.max_per_frame);
    let gre = finite(&q.global_relative_error_pct);
    let per_marker: serde_json::Map<String, serde_json::Value> = names
        .iter()
        .zip(&q.mean_per_marker)
        .map(|(n, e)| (n.clone(), serde_json::json!(e)))
        .collect();
    // Mean marker error per segment (markers grouped by the body carrying them).
    let mut seg: BTreeMap<String, (f64, usize)> = BTreeMap::new();
    for (name, e) in names.iter().zip(&q.mean_per_marker) {
        if e.is_finite() {
            let f = model
                .frame_index(name)
                .expect("IK markers are model frames");
            let body = model.bodies()[model.frames()[f].body].name.clone();
            let entry = seg.entry(body).or_insert((0.0, 0));
            entry.0 += e;
            entry.1 += 1;
        }
    }
    let per_segment: serde_json::Map<String, serde_json::Value> = seg
        .iter()
        .map(|(b, (s, c))| (b.clone(), serde_json::json!(s / *c as f64)))
        .collect();
    serde_json::json!({
        "failed_frames": q.failed_frames,
        "mean_abs_error_per_direction_m": q.mean_abs_per_direction,
        "rms_error_m": {"mean": mean(&rms), "max": peak(&rms)},
        "max_marker_error_m": {"mean": mean(&mx), "max": peak(&mx)},
        "global_relative_error_pct": {"mean": mean(&gre), "max": peak(&gre)},
        "mean_error_per_marker_m": per_marker,
        "mean_error_per_segment_m": per_segment,
        "opensim_rms_below_2cm": peak(&rms) < 0.02,
        "opensim_max_below_4cm": peak(&mx) < 0.04,
    })
}
