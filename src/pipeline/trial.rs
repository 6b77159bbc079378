//! One trial through every stage, in memory: ingest → calibrate → IK → derivatives →
//! contacts → dynamics → tables. No file is written here (the runner owns output).

use std::collections::BTreeMap;

use nalgebra::Matrix3;

use super::TrialId;
use super::config::{CalibrationFrom, CutoffSetting, FilterTarget, PipelineConfig};
use super::contacts::{
    Assignment, PlateSeries, assign_auto, filter_plates, plates_from_grf, plates_from_trial,
    zero_unloaded,
};
use super::dynamics::{DynamicsOptions, TrialDynamics, inverse_dynamics};
use super::error::{PipelineError, Stage};
use super::ik::{kinematics_table, marker_fit_table, mot_columns};
use super::kinematics::{
    CalibrationOptions, MarkerCalibrationSource, Solved, align_static, calibrate, derivatives,
    filter_coordinates, fit_summary, marker_weights, solve,
};
use super::loads_tables::{
    com_table, cop_table, joint_angles_table, joint_loads_table, joint_moments_table,
    loads_sto_columns, residuals_table,
};
use super::markers::{MarkerTargets, filter_targets, marker_targets, residual_cutoff};
use super::provenance::StageTimes;
use crate::io::Trial;
use crate::kinematics::IkSettings;
use crate::model::Model;
use crate::table::Table;

/// Everything a trial needs besides its recording.
#[derive(Debug, Clone)]
pub struct TrialInputs<'a> {
    /// Table identification.
    pub id: TrialId,
    /// Recording path (for messages).
    pub file: String,
    /// The subject's model (segment lengths from a static trial already applied).
    pub model: &'a Model,
    /// Static-trial targets, when the pipeline calibrates from a static trial.
    pub static_targets: Option<&'a MarkerTargets>,
    /// Pipeline parameters.
    pub pipeline: &'a PipelineConfig,
    /// File label → model marker.
    pub rename: &'a BTreeMap<String, String>,
    /// IK weights (pipeline's merged with the session's).
    pub weights: &'a BTreeMap<String, f64>,
    /// Lab → +z-up rotation.
    pub lab_to_zup: Matrix3<f64>,
    /// Plate number (0-based) → body name / `auto` / `none`.
    pub plate_bodies: &'a BTreeMap<usize, String>,
    /// Subject height for normalisation (m).
    pub height_m: f64,
}

/// The loads of a trial, when they do not come from its own file.
#[derive(Debug, Clone)]
pub enum ExternalLoads<'a> {
    /// The C3D force plates of the recording.
    Plates,
    /// An OpenSim GRF table (column sets and time).
    Grf(&'a [crate::io::mot::GrfSet], &'a [f64]),
}

/// An OpenSim `.mot` / `.sto` file to write.
#[derive(Debug, Clone)]
pub struct OpenSimFile {
    /// File name.
    pub name: String,
    /// Header title.
    pub title: String,
    /// Column labels after `time`.
    pub labels: Vec<String>,
    /// One row per frame.
    pub rows: Vec<Vec<f64>>,
    /// Angles in degrees.
    pub in_degrees: bool,
}

/// A processed trial: its tables and summary, ready to write.
#[derive(Debug, Clone)]
pub struct TrialResult {
    /// Tables by name.
    pub tables: Vec<Table>,
    /// OpenSim `.mot` / `.sto` files.
    pub opensim: Vec<OpenSimFile>,
    /// Frame times (s).
    pub time: Vec<f64>,
    /// Summary record (fit quality, residual peaks, assignment, parameters).
    pub summary: serde_json::Value,
    /// Frames IK could not solve.
    pub failed_frames: Vec<usize>,
    /// Notes for the user.
    pub notes: Vec<String>,
    /// Wall time per stage.
    pub times: StageTimes,
    /// The model the trial was solved with (after calibration: segment lengths and
    /// marker layout), written as `model.toml` beside the tables.
    pub model: Model,
}

/// Process one recording (already read) through every stage.
pub fn process_trial(
    inp: &TrialInputs,
    trial: &Trial,
    loads: ExternalLoads,
    times: StageTimes,
) -> Result<TrialResult, PipelineError> {
    let solved = solve_trial(inp, trial, loads, times)?;
    Ok(tabulate(inp, solved))
}

/// A correction of the raw plate series (marker rate `f64` Hz) and the model.
pub type PlateCorrection<'a> =
    dyn Fn(f64, &mut [PlateSeries], &mut Model) -> Result<(), String> + 'a;

/// [`process_trial`] with `correct` applied to the raw plate series (marker rate,
/// +z-up lab, before zeroing and filtering) and to a copy of the model before the
/// stages run (`biodyn run --correct`; the corrections are implemented outside the
/// pipeline). An error of `correct` is reported at the contacts stage.
pub fn process_corrected(
    inp: &TrialInputs,
    trial: &Trial,
    loads: ExternalLoads,
    times: StageTimes,
    correct: &PlateCorrection<'_>,
) -> Result<TrialResult, PipelineError> {
    let targets = marker_targets(inp.model, trial, &inp.file, inp.rename, &inp.lab_to_zup)?;
    let (fs, n) = (targets.rate_hz, targets.n_frames);
    let t_first = trial.first_frame.saturating_sub(1) as f64 / fs;
    let mut raw = match loads {
        ExternalLoads::Plates => plates_from_trial(trial, &inp.lab_to_zup, &inp.file)?,
        ExternalLoads::Grf(sets, t) => plates_from_grf(sets, t, n, t_first, fs, &inp.lab_to_zup),
    };
    let mut model = inp.model.clone();
    correct(fs, &mut raw, &mut model)
        .map_err(|m| PipelineError::trial(&inp.file, Stage::Contacts, m))?;
    let corrected = TrialInputs {
        model: &model,
        ..inp.clone()
    };
    let s = solve_prepared(&corrected, targets, RawLoads::Series(raw), t_first, times)?;
    Ok(tabulate(&corrected, s))
}

/// Where a trial's plate loads come from when [`solve_prepared`] reaches the contacts
/// stage.
#[derive(Debug, Clone)]
pub enum RawLoads<'a> {
    /// Read from the recording (its C3D plates or an OpenSim GRF table).
    Trial(&'a Trial, ExternalLoads<'a>),
    /// Already at the marker rate in the +z-up lab, before the unloaded-frame zeroing
    /// and the low-pass (what [`SolvedTrial::raw_plates`] holds).
    Series(Vec<PlateSeries>),
}

/// Everything the stages computed for one trial, in memory and before tabulation:
/// what [`process_trial`] turns into tables, and what `biodyn::gap` re-runs the
/// contacts and dynamics stages on.
#[derive(Debug, Clone)]
pub struct SolvedTrial {
    /// The model the trial was solved with (after calibration).
    pub model: Model,
    /// Marker targets as read (before the marker low-pass), lab +z up (m).
    pub raw_targets: MarkerTargets,
    /// Marker targets IK saw (after the low-pass when the pipeline filters markers).
    pub targets: MarkerTargets,
    /// IK solution.
    pub solved: Solved,
    /// Tangent velocities and accelerations per frame.
    pub v: Vec<nalgebra::DVector<f64>>,
    /// See [`SolvedTrial::v`].
    pub a: Vec<nalgebra::DVector<f64>>,
    /// Frame times (s).
    pub time: Vec<f64>,
    /// Plate loads at the marker rate before zeroing and filtering (N, N·m about the
    /// lab origin).
    pub raw_plates: Vec<PlateSeries>,
    /// Plate loads the dynamics used (zeroed where unloaded, low-passed).
    pub plates: Vec<PlateSeries>,
    /// Raw vertical force per plate and frame (N).
    pub raw_fz: Vec<Vec<f64>>,
    /// Plate → body assignments.
    pub assignments: Vec<Assignment>,
    /// Inverse-dynamics results.
    pub dynamics: TrialDynamics,
    /// Marker cut-off used (Hz) and the rule that chose it.
    pub marker_cutoff_hz: f64,
    /// See [`SolvedTrial::marker_cutoff_hz`].
    pub cutoff_rule: String,
    /// Plate-load cut-off (Hz).
    pub force_cutoff_hz: f64,
    /// Outcome of the marker low-pass.
    pub marker_filter: super::markers::FilterOutcome,
    /// Calibration record.
    pub calibration: serde_json::Value,
    /// Frames IK could not solve.
    pub failed_frames: Vec<usize>,
    /// Notes for the user.
    pub notes: Vec<String>,
    /// Wall time per stage.
    pub times: StageTimes,
}

/// Run one recording (already read) through every stage up to the dynamics, in
/// memory (no tables).
pub fn solve_trial(
    inp: &TrialInputs,
    trial: &Trial,
    loads: ExternalLoads,
    times: StageTimes,
) -> Result<SolvedTrial, PipelineError> {
    let targets = marker_targets(inp.model, trial, &inp.file, inp.rename, &inp.lab_to_zup)?;
    let t_first = trial.first_frame.saturating_sub(1) as f64 / targets.rate_hz;
    solve_prepared(inp, targets, RawLoads::Trial(trial, loads), t_first, times)
}

/// [`solve_trial`] from marker targets already in the +z-up lab (unfiltered) and the
/// loads; `t_first` is the time of the first frame (s).
pub fn solve_prepared(
    inp: &TrialInputs,
    mut targets: MarkerTargets,
    loads: RawLoads,
    t_first: f64,
    mut times: StageTimes,
) -> Result<SolvedTrial, PipelineError> {
    let file = inp.file.as_str();
    let cfg = inp.pipeline;
    let mut notes = Vec::new();
    let raw_targets = targets.clone();
    let fs = targets.rate_hz;
    if !targets.missing.is_empty() {
        notes.push(format!(
            "model markers not in the file: {}",
            targets.missing.join(" ")
        ));
    }
    // Cut-offs.
    let gcv = cfg.markers.cutoff_hz == CutoffSetting::Word(super::config::AutoWord::Gcv);
    let t_gcv = std::time::Instant::now();
    let gcv_fit = if gcv && cfg.markers.filter == FilterTarget::Markers {
        let rate = targets.rate_hz;
        Some(super::filter::gcv_smooth_targets(
            &mut targets.positions,
            &targets.names,
            rate,
            file,
        )?)
    } else {
        None
    };
    let gcv_s = t_gcv.elapsed().as_secs_f64();
    let (marker_cutoff, rule) = match (cfg.markers.cutoff_hz, &gcv_fit) {
        (CutoffSetting::Hz(f), _) => (f, "given".to_string()),
        (_, Some(g)) => (0.0, super::filter::gcv_rule(g)),
        (CutoffSetting::Word(super::config::AutoWord::Gcv), None) => (
            -1.0,
            "GCV smoothing spline per coordinate after IK".to_string(),
        ),
        (CutoffSetting::Word(_), None) => {
            let (fc, used) = residual_cutoff(&targets, cfg.markers.end_padding);
            (
                fc,
                format!("residual analysis (Winter), median over {used} coordinates"),
            )
        }
    };
    let force_cutoff = match cfg.forces.cutoff_hz {
        CutoffSetting::Hz(f) => f,
        CutoffSetting::Word(_) => gcv_fit
            .as_ref()
            .map_or(marker_cutoff, |g| g.median_cutoff_hz),
    };
    // Marker filtering (before calibration, which then sees the same targets as IK).
    let t0 = std::time::Instant::now();
    let marker_filter = if cfg.markers.filter == FilterTarget::Markers {
        filter_targets(&mut targets, marker_cutoff, cfg.markers.end_padding, file)?
    } else {
        super::markers::FilterOutcome {
            cutoff_hz: 0.0,
            dropped_samples: 0,
        }
    };
    let filter_s = gcv_s + t0.elapsed().as_secs_f64();
    if marker_filter.dropped_samples > 0 {
        notes.push(format!(
            "{} marker samples lay in runs between gaps too short to filter and were dropped",
            marker_filter.dropped_samples
        ));
    }
    // Calibration (marker layout) — segment lengths were set on the static trial, or
    // are set here from the motion.
    let calibrated = times.time(Stage::Calibrate, || {
        let static_aligned = inp.static_targets.map(|s| align_static(s, &targets));
        let markers = match (cfg.calibration.markers, &static_aligned) {
            (CalibrationFrom::Static, Some(s)) => MarkerCalibrationSource::Static(s),
            (CalibrationFrom::Static, None) => MarkerCalibrationSource::None,
            (CalibrationFrom::Motion, _) => MarkerCalibrationSource::Motion,
            (CalibrationFrom::None, _) => MarkerCalibrationSource::None,
        };
        let opts = CalibrationOptions {
            markers,
            anchor: cfg.calibration.anchor,
            segment_lengths: cfg.calibration.segment_lengths && inp.static_targets.is_none(),
        };
        calibrate(inp.model, &targets, &opts, file)
    })?;
    notes.extend(calibrated.log.iter().cloned());
    let model = &calibrated.model;
    // IK.
    let weights = marker_weights(&targets, inp.weights, file)?;
    let settings = IkSettings {
        max_iterations: cfg.ik.max_iterations,
        max_rms_error: cfg.ik.max_rms_error_m,
        ..IkSettings::default()
    };
    let t1 = std::time::Instant::now();
    let mut solved = solve(model, &targets, &weights, settings, file)?;
    if cfg.ik.method == super::config::IkMethod::Direct {
        let built = super::cgm::apply_direct(model, &targets, &weights, &mut solved, file)?;
        notes.push(format!(
            "direct kinematics (Plug-in Gait's segment construction): {built} of {} frames; the rest keep the least-squares fit",
            targets.n_frames
        ));
    }
    times.add(Stage::Ik, filter_s + t1.elapsed().as_secs_f64());
    let failed: Vec<usize> = (0..solved.valid.len())
        .filter(|&k| !solved.valid[k])
        .collect();
    if failed.len() == solved.valid.len() {
        return Err(PipelineError::trial(
            file,
            Stage::Ik,
            format!(
                "no frame could be solved (first: {:?})",
                solved.trajectory.reports.first().map(|r| r.status)
            ),
        ));
    }
    // Derivatives.
    let (v, a) = times.time(Stage::Derivatives, || -> Result<_, PipelineError> {
        if cfg.markers.filter == FilterTarget::Coordinates {
            filter_coordinates(
                model,
                &mut solved.trajectory.q,
                &solved.valid,
                marker_cutoff,
                fs,
                cfg.markers.end_padding,
                file,
            )?;
        }
        Ok(derivatives(model, &solved.trajectory.q, &solved.valid, fs))
    })?;
    let n = targets.n_frames;
    let time: Vec<f64> = (0..n).map(|k| t_first + k as f64 / fs).collect();
    // Contacts (the raw vertical forces are kept for the `cop` table).
    let raw_plates = times.time(Stage::Contacts, || -> Result<_, PipelineError> {
        Ok(match loads {
            RawLoads::Trial(trial, ExternalLoads::Plates) => {
                plates_from_trial(trial, &inp.lab_to_zup, file)?
            }
            RawLoads::Trial(_, ExternalLoads::Grf(sets, t)) => {
                plates_from_grf(sets, t, n, t_first, fs, &inp.lab_to_zup)
            }
            RawLoads::Series(s) => s,
        })
    })?;
    let (plates, raw_fz, assignments) = times.time(Stage::Contacts, || {
        contacts_stage(
            inp,
            model,
            &solved.trajectory.q,
            &solved.valid,
            raw_plates.clone(),
            force_cutoff,
            fs,
            None,
        )
    })?;
    for (plate, peak) in
        super::contacts::loaded_unapplied(&plates, &assignments, cfg.forces.cop_threshold_n)
    {
        let auto = assignments
            .iter()
            .any(|a| a.plate == plate && a.how == "auto");
        notes.push(format!(
            "plate {} ({}) is loaded (peak F_z {peak:.0} N) but {}; its load is not applied — assign it in session.toml if a body stands on it",
            plate + 1,
            plates[plate].name,
            if auto {
                "no body's contact points lie over it"
            } else {
                "the session marks it `none`"
            }
        ));
    }
    // Plate-informed COM acceleration (`[forces] com_fusion_hz`).
    let (mut v, mut a) = (v, a);
    if let Some(set) = super::com_fusion::FusionSettings::from_config(cfg) {
        let (q, asg) = (&mut solved.trajectory.q, &assignments);
        let f = super::com_fusion::fuse_com_acceleration(
            model, q, &mut v, &mut a, &plates, asg, fs, &set, file,
        )?;
        notes.push(f.note(set.crossover_hz));
    }
    // Dynamics.
    let dynamics = times.time(Stage::Dynamics, || {
        inverse_dynamics(
            model,
            &solved.trajectory.q,
            &v,
            &a,
            &plates,
            &assignments,
            &DynamicsOptions {
                cop_threshold_n: cfg.forces.cop_threshold_n,
                height_m: inp.height_m,
            },
        )
    });
    Ok(SolvedTrial {
        model: calibrated.model,
        raw_targets,
        targets,
        solved,
        v,
        a,
        time,
        raw_plates,
        plates,
        raw_fz,
        assignments,
        dynamics,
        marker_cutoff_hz: marker_cutoff,
        cutoff_rule: rule,
        force_cutoff_hz: force_cutoff,
        marker_filter,
        calibration: calibrated.record,
        failed_frames: failed,
        notes,
        times,
    })
}

/// Filtered plates, raw vertical forces per plate and frame (N), assignments.
type ContactsOutput = (Vec<PlateSeries>, Vec<Vec<f64>>, Vec<Assignment>);

/// The contacts stage on raw plate series: check the session's plate numbers, zero
/// unloaded frames, low-pass, and assign bodies (or keep `assignments` when given).
/// Returns the filtered plates, the raw vertical forces and the assignments.
#[allow(clippy::too_many_arguments)]
fn contacts_stage(
    inp: &TrialInputs,
    model: &Model,
    q: &[nalgebra::DVector<f64>],
    valid: &[bool],
    mut plates: Vec<PlateSeries>,
    force_cutoff: f64,
    fs: f64,
    assignments: Option<&[Assignment]>,
) -> Result<ContactsOutput, PipelineError> {
    let file = inp.file.as_str();
    let cfg = inp.pipeline;
    for p in inp.plate_bodies.keys() {
        if *p >= plates.len() {
            return Err(PipelineError::trial(
                file,
                Stage::Contacts,
                format!(
                    "session assigns plate {} but the recording has {} plate(s)",
                    p + 1,
                    plates.len()
                ),
            ));
        }
    }
    let raw_fz = zero_unloaded(&mut plates, cfg.forces.cop_threshold_n);
    filter_plates(&mut plates, force_cutoff, fs, cfg.forces.end_padding, file)?;
    if let Some(a) = assignments {
        return Ok((plates, raw_fz, a.to_vec()));
    }
    let thr = cfg.forces.cop_threshold_n;
    let mut asg = Vec::with_capacity(plates.len());
    for p in 0..plates.len() {
        let spec = inp
            .plate_bodies
            .get(&p)
            .map(String::as_str)
            .unwrap_or("auto");
        asg.push(match spec {
            "none" => Assignment {
                plate: p,
                body: None,
                how: "given",
                evidence: vec![],
            },
            "auto" => assign_auto(model, q, valid, &plates, p, thr, file)?,
            name => Assignment {
                plate: p,
                body: Some(model.body_index(name).ok_or_else(|| {
                    PipelineError::trial(
                        file,
                        Stage::Contacts,
                        format!("plate {}: model has no body '{name}'", p + 1),
                    )
                })?),
                how: "given",
                evidence: vec![],
            },
        });
    }
    Ok((plates, raw_fz, asg))
}

/// Re-run the contacts and dynamics stages of a solved trial with other raw plate
/// loads and/or another model (same motion, same assignments, same cut-off): what an
/// effect applied to the loads or to the inertial parameters changes. `model` must
/// have the solved model's structure (only inertial parameters may differ).
pub fn redo_dynamics(
    inp: &TrialInputs,
    s: &SolvedTrial,
    raw_plates: Vec<PlateSeries>,
    model: Option<&Model>,
) -> Result<(Vec<PlateSeries>, TrialDynamics), PipelineError> {
    let model = model.unwrap_or(&s.model);
    let (plates, _, assignments) = contacts_stage(
        inp,
        model,
        &s.solved.trajectory.q,
        &s.solved.valid,
        raw_plates,
        s.force_cutoff_hz,
        s.targets.rate_hz,
        Some(&s.assignments),
    )?;
    let dynamics = inverse_dynamics(
        model,
        &s.solved.trajectory.q,
        &s.v,
        &s.a,
        &plates,
        &assignments,
        &DynamicsOptions {
            cop_threshold_n: inp.pipeline.forces.cop_threshold_n,
            height_m: inp.height_m,
        },
    );
    Ok((plates, dynamics))
}

/// Turn a solved trial into its tables, OpenSim files and summary.
pub fn tabulate(inp: &TrialInputs, s: SolvedTrial) -> TrialResult {
    let cfg = inp.pipeline;
    let mut times = s.times;
    let model = &s.model;
    let (targets, dynamics, plates, time) = (&s.targets, &s.dynamics, &s.plates, &s.time);
    let raw_fz = &s.raw_fz;
    // Tables (in memory).
    let t0 = std::time::Instant::now();
    let id = &inp.id;
    let traj = &s.solved.trajectory;
    let (v, a) = (&s.v, &s.a);
    let plate_names: Vec<String> = plates.iter().map(|p| p.name.clone()).collect();
    // Two halves of similar size built side by side (the runner then writes them from
    // two threads as well).
    let tables = std::thread::scope(|sc| {
        let motion = sc.spawn(|| {
            [
                kinematics_table(model, id, traj, v, a, time),
                marker_fit_table(model, id, traj, &targets.names, time),
            ]
        });
        let loads = [
            joint_loads_table(model, id, dynamics, time),
            joint_moments_table(model, id, dynamics, &traj.q, time),
            joint_angles_table(model, id, &traj.q, time),
            com_table(model, id, dynamics, time),
            cop_table(id, &plate_names, raw_fz, dynamics, time),
            residuals_table(id, dynamics, time),
        ];
        let mut all: Vec<Table> = motion
            .join()
            .expect("table building does not panic")
            .into_iter()
            .collect();
        all.extend(loads);
        all
    });
    let (ik_labels, ik_rows) = mot_columns(model, traj);
    let (sto_labels, sto_rows) = loads_sto_columns(model, dynamics);
    let opensim = vec![
        OpenSimFile {
            name: format!("{}_ik.mot", id.trial),
            title: format!("{} (biodyn run, model {})", id.trial, model.name()),
            labels: ik_labels,
            rows: ik_rows,
            in_degrees: true,
        },
        OpenSimFile {
            name: format!("{}_loads.sto", id.trial),
            title: format!(
                "{} joint loads, parent axes (biodyn run, model {})",
                id.trial,
                model.name()
            ),
            labels: sto_labels,
            rows: sto_rows,
            in_degrees: false,
        },
    ];
    let summary = summarise(
        model,
        targets,
        traj,
        dynamics,
        &s.assignments,
        plates,
        cfg,
        SummaryParams {
            marker_cutoff: match cfg.markers.filter {
                FilterTarget::Markers => s.marker_filter.cutoff_hz,
                FilterTarget::Coordinates => s.marker_cutoff_hz,
            },
            rule: &s.cutoff_rule,
            force_cutoff: s.force_cutoff_hz,
            calibration: &s.calibration,
            solve_seconds: s.solved.seconds,
        },
    );
    times.add(Stage::Tables, t0.elapsed().as_secs_f64());
    TrialResult {
        tables,
        opensim,
        time: s.time,
        summary,
        failed_frames: s.failed_frames,
        notes: s.notes,
        times,
        model: s.model,
    }
}

struct SummaryParams<'a> {
    marker_cutoff: f64,
    rule: &'a str,
    force_cutoff: f64,
    calibration: &'a serde_json::Value,
    solve_seconds: f64,
}

#[allow(clippy::too_many_arguments)]
fn summarise(
    model: &Model,
    targets: &MarkerTargets,
    traj: &crate::kinematics::IkTrajectory,
    d: &TrialDynamics,
    assignments: &[Assignment],
    plates: &[PlateSeries],
    cfg: &PipelineConfig,
    p: SummaryParams,
) -> serde_json::Value {
    let finite = |v: &[f64]| {
        v.iter()
            .copied()
            .filter(|x| x.is_finite())
            .collect::<Vec<_>>()
    };
    let peak = |v: &[f64]| v.iter().copied().fold(f64::NAN, f64::max);
    let fres: Vec<f64> = finite(&d.residual.iter().map(|r| r.0.norm()).collect::<Vec<_>>());
    let mres: Vec<f64> = finite(&d.residual.iter().map(|r| r.1.norm()).collect::<Vec<_>>());
    let (pf, pm) = (peak(&fres), peak(&mres));
    let verdict = |x: f64, lim: f64| {
        if !x.is_finite() {
            "n/a"
        } else if x <= lim {
            "ok"
        } else {
            "above threshold"
        }
    };
    let plates_json: Vec<serde_json::Value> = assignments
        .iter()
        .map(|a| {
            serde_json::json!({
                "plate": a.plate + 1,
                "name": plates[a.plate].name,
                "body": a.body.map(|b| model.bodies()[b].name.clone()),
                "how": a.how,
                "evidence": a.evidence,
                "peak_fz_n": plates[a.plate].force.iter().map(|f| f.z).fold(f64::NAN, f64::max),
            })
        })
        .collect();
    serde_json::json!({
        "model": model.name(),
        "frames": traj.reports.len(),
        "rate_hz": targets.rate_hz,
        "markers_used": targets.names,
        "markers_virtual": targets.virtual_names,
        "markers_missing_from_file": targets.missing,
        "marker_cutoff_hz": p.marker_cutoff,
        "marker_cutoff_rule": p.rule,
        "filter_applied_to": cfg.markers.filter,
        "marker_end_padding": cfg.markers.end_padding,
        "force_cutoff_hz": p.force_cutoff,
        "force_end_padding": cfg.forces.end_padding,
        "calibration": p.calibration,
        "failed_frames": traj.quality().failed_frames,
        "fit": fit_summary(model, &targets.names, traj),
        "plates": plates_json,
        "residual": {
            "peak_force_n": pf,
            "peak_moment_nm": pm,
            "rms_force_n": (fres.iter().map(|x| x * x).sum::<f64>() / fres.len().max(1) as f64).sqrt(),
            "rms_moment_nm": (mres.iter().map(|x| x * x).sum::<f64>() / mres.len().max(1) as f64).sqrt(),
            "peak_force_pct_bw": 100.0 * pf / d.body_weight_n,
            "peak_moment_pct_bw_height": 100.0 * pm / (d.body_weight_n * d.height_m),
            "force_check": verdict(pf, cfg.residuals.max_force_n),
            "moment_check": verdict(pm, cfg.residuals.max_moment_nm),
            "thresholds": {"max_force_n": cfg.residuals.max_force_n, "max_moment_nm": cfg.residuals.max_moment_nm},
        },
        "ik_seconds": p.solve_seconds,
        "ik_frames_per_second": traj.reports.len() as f64 / p.solve_seconds,
    })
}
