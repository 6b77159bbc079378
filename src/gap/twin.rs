//! The noise floor by a synthetic twin (sim2real.md §4.1).
//!
//! 1. **Measured noise.** Marker noise σ_m from the session's own markers: the RMS
//!    of raw − low-passed target coordinates, divided by `√(1 − B)` where `B` is the
//!    fraction of white-noise variance the pipeline's zero-phase low-pass passes
//!    (`B = (2/f_s) ∫₀^{f_s/2} G(f)² df` with `G` its zero-phase gain), so that the part
//!    of the noise inside the pass band is counted too. Plate noise σ_F, σ_M (per
//!    component, at the marker rate, moment about the plate centre) from the frames
//!    whose raw vertical force is below the unloaded threshold, at least
//!    [`QUIET_MARGIN_S`] from any loaded frame (an unloaded plate measures noise only;
//!    a plate reading exactly constant there was zeroed by the acquisition software and
//!    is skipped); if fewer than [`MIN_QUIET_FRAMES`] exist, from second
//!    differences, `σ² = E[(Δ²x)²] / 6`.
//! 2. **Re-synthesis.** Markers at the fitted model's marker frames on the IK motion;
//!    plate loads = the filtered loads the dynamics used plus the root residual shared
//!    over the loaded plates in proportion to their vertical force (which makes them
//!    consistent with the motion: the residual of the re-synthesised trial is zero
//!    before noise), zero on the frames the real plate was unloaded.
//! 3. **Replicas.** Fresh Gaussian noise with the measured σ on every marker
//!    coordinate and plate channel, and the same in-memory pipeline
//!    ([`crate::pipeline::trial::solve_prepared`]) on each replica, in parallel.

use nalgebra::Vector3;

use super::channels::{TrialChannels, root_positions, trial_channels, wrench_at};
use super::{GapError, GapSession};
use crate::kinematics::{forward_kinematics, frame_position_world};
use crate::model::Data;
use crate::pipeline::contacts::PlateSeries;
use crate::pipeline::filter::{Signal, lowpass};
use crate::pipeline::markers::MarkerTargets;
use crate::pipeline::trial::{RawLoads, SolvedTrial, solve_prepared};
use crate::synth::rng::Rng;

/// Fewest unloaded frames for the plate-noise estimate from quiet intervals.
pub const MIN_QUIET_FRAMES: usize = 20;
/// Distance of a quiet plate frame from any loaded one (s).
pub const QUIET_MARGIN_S: f64 = 0.3;

/// The session's measurement noise.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NoiseModel {
    /// Marker noise, SD per coordinate (m).
    pub marker_sd_m: f64,
    /// Plate force noise, SD per component at the marker rate (N).
    pub force_sd_n: f64,
    /// Plate moment noise about the plate centre, SD per component (N·m).
    pub moment_sd_nm: f64,
    /// How the marker noise was measured.
    pub marker_source: String,
    /// How the plate noise was measured.
    pub plate_source: String,
}

/// Fraction of white-noise variance passed by the pipeline's zero-phase low-pass at
/// `cutoff_hz` (`1` when there is no filter).
pub fn noise_bandwidth(cutoff_hz: f64, rate_hz: f64) -> f64 {
    if !(cutoff_hz > 0.0 && cutoff_hz < 0.5 * rate_hz) {
        return 1.0;
    }
    let Ok(f) = lowpass(
        cutoff_hz,
        rate_hz,
        crate::pipeline::config::EndPaddingSetting::Odd,
        Signal::Motion,
    ) else {
        return 1.0;
    };
    let n = 4000;
    let df = 0.5 * rate_hz / n as f64;
    let s: f64 = (0..n)
        .map(|i| f.zero_phase_gain((i as f64 + 0.5) * df).powi(2))
        .sum();
    s * df / (0.5 * rate_hz)
}

/// Whether the session's pipeline smooths the markers by the GCV spline
/// (`[markers] cutoff_hz = "gcv"`, before IK).
pub fn uses_gcv(session: &GapSession) -> bool {
    use crate::pipeline::config::{AutoWord, CutoffSetting, FilterTarget};
    let m = &session.context.pipeline.markers;
    m.cutoff_hz == CutoffSetting::Word(AutoWord::Gcv) && m.filter == FilterTarget::Markers
}

/// The GCV spline's median and largest equivalent cut-off (Hz) on trial `s`'s raw
/// markers: the same smoothing the pipeline applied, run again on a copy (the solved
/// trial keeps only its rule text). `None` if no coordinate could be fitted.
pub fn gcv_cutoffs(s: &SolvedTrial) -> Option<(f64, f64)> {
    let mut p = s.raw_targets.positions.clone();
    let g = crate::pipeline::filter::gcv_smooth_targets(
        &mut p,
        &s.raw_targets.names,
        s.raw_targets.rate_hz,
        "twin",
    )
    .ok()?;
    (g.median_cutoff_hz.is_finite() && g.median_cutoff_hz > 0.0)
        .then_some((g.median_cutoff_hz, g.cutoff_range_hz.1))
}

/// Centre of a plate (m): its corners' mean, else 0 at the surface height.
pub(super) fn plate_centre(p: &PlateSeries) -> Vector3<f64> {
    match p.corners {
        Some(c) => (c[0] + c[1] + c[2] + c[3]) / 4.0,
        None => Vector3::new(0.0, 0.0, p.surface_z),
    }
}

/// Measure the marker and plate noise of a session.
pub fn measure_noise(session: &GapSession) -> NoiseModel {
    let cfg = &session.context.pipeline;
    // Markers.
    let (mut s2, mut c) = (0.0, 0usize);
    let mut bw = 1.0;
    let gcv = uses_gcv(session);
    for t in &session.trials {
        let s = &t.solved;
        // The band the markers were smoothed to: the low-pass's cut-off, or the GCV
        // spline's median equivalent cut-off (its gain has the same shape).
        let fc = if gcv {
            gcv_cutoffs(s).map_or(0.0, |c| c.0)
        } else {
            s.marker_filter.cutoff_hz
        };
        if fc > 0.0 {
            // Each trial's squared differences are divided by its own stop-band share
            // (trials may differ in rate or cut-off).
            bw = noise_bandwidth(fc, s.targets.rate_hz);
            for (a, b) in s.raw_targets.positions.iter().zip(&s.targets.positions) {
                for i in 0..3 {
                    let d = a[i] - b[i];
                    if d.is_finite() && bw < 1.0 {
                        s2 += d * d / (1.0 - bw);
                        c += 1;
                    }
                }
            }
        }
    }
    let (marker_sd_m, marker_source) = if c > 0 && bw < 1.0 {
        (
            (s2 / c as f64).sqrt(),
            format!(
                "raw − low-passed marker coordinates ({c} samples), / √(1 − {bw:.3}) for the pass band"
            ),
        )
    } else {
        // No marker filter: the IK residual is the best available measure.
        let (mut s2, mut c) = (0.0, 0usize);
        for t in &session.trials {
            for r in &t.solved.solved.trajectory.residuals {
                for i in 0..3 {
                    if r[i].is_finite() {
                        s2 += r[i] * r[i];
                        c += 1;
                    }
                }
            }
        }
        (
            (s2 / c.max(1) as f64).sqrt(),
            "IK marker residuals (the markers are not low-passed)".to_string(),
        )
    };
    // Plates: quiet (unloaded) frames.
    let thr = cfg.forces.cop_threshold_n;
    let (mut f2, mut m2, mut nq) = (0.0, 0.0, 0usize);
    for t in &session.trials {
        let s = &t.solved;
        for (p, raw) in s.raw_plates.iter().enumerate() {
            let c0 = plate_centre(raw);
            // Unloaded, and at least QUIET_MARGIN_S away from any loaded frame (a
            // fading load below the threshold is not noise).
            let n = raw.len();
            let margin = (QUIET_MARGIN_S * s.targets.rate_hz).round() as usize;
            let loaded: Vec<bool> = (0..n).map(|k| !(s.raw_fz[p][k] < thr)).collect();
            let mut near = vec![false; n];
            for k in (0..n).filter(|&k| loaded[k]) {
                for x in &mut near[k.saturating_sub(margin)..(k + margin + 1).min(n)] {
                    *x = true;
                }
            }
            let quiet: Vec<usize> = (0..n)
                .filter(|&k| !near[k] && raw.force[k].iter().all(|x| x.is_finite()))
                .collect();
            if quiet.len() < MIN_QUIET_FRAMES {
                continue;
            }
            let mc = |k: usize| raw.moment_origin[k] - c0.cross(&raw.force[k]);
            let mean_f: Vector3<f64> =
                quiet.iter().map(|&k| raw.force[k]).sum::<Vector3<f64>>() / quiet.len() as f64;
            let mean_m: Vector3<f64> =
                quiet.iter().map(|&k| mc(k)).sum::<Vector3<f64>>() / quiet.len() as f64;
            let (mut pf2, mut pm2) = (0.0, 0.0);
            for &k in &quiet {
                pf2 += (raw.force[k] - mean_f).norm_squared();
                pm2 += (mc(k) - mean_m).norm_squared();
            }
            // A plate that reads exactly the same on every quiet frame was zeroed by
            // the acquisition software (Vicon Nexus does this); it measures no noise.
            if pf2 == 0.0 {
                continue;
            }
            f2 += pf2;
            m2 += pm2;
            nq += quiet.len();
        }
    }
    let (force_sd_n, moment_sd_nm, plate_source) = if nq >= MIN_QUIET_FRAMES {
        (
            (f2 / (3 * nq) as f64).sqrt(),
            (m2 / (3 * nq) as f64).sqrt(),
            format!("{nq} unloaded plate frames (raw F_z below {thr} N)"),
        )
    } else {
        let (mut f2, mut m2, mut n2) = (0.0, 0.0, 0usize);
        for t in &session.trials {
            for raw in &t.solved.raw_plates {
                let c0 = plate_centre(raw);
                let (mut pf2, mut pm2, mut pn) = (0.0, 0.0, 0usize);
                for k in 1..raw.len().saturating_sub(1) {
                    let d2f = raw.force[k + 1] - 2.0 * raw.force[k] + raw.force[k - 1];
                    let mc = |j: usize| raw.moment_origin[j] - c0.cross(&raw.force[j]);
                    let d2m = mc(k + 1) - 2.0 * mc(k) + mc(k - 1);
                    if d2f.iter().chain(d2m.iter()).all(|x| x.is_finite()) {
                        pf2 += d2f.norm_squared();
                        pm2 += d2m.norm_squared();
                        pn += 1;
                    }
                }
                // A plate zeroed by the acquisition software has no noise to measure.
                if pf2 > 0.0 {
                    f2 += pf2;
                    m2 += pm2;
                    n2 += pn;
                }
            }
        }
        let n3 = (18 * n2.max(1)) as f64;
        (
            (f2 / n3).sqrt(),
            (m2 / n3).sqrt(),
            "second differences of the plate channels (no unloaded interval)".to_string(),
        )
    };
    NoiseModel {
        marker_sd_m,
        force_sd_n,
        moment_sd_nm,
        marker_source,
        plate_source,
    }
}

/// The noise-free re-synthesis of one trial.
#[derive(Debug, Clone)]
pub struct TwinBase {
    /// Marker targets at the fitted model's markers on the IK motion (m).
    pub targets: MarkerTargets,
    /// Plate loads consistent with the motion (raw, before zeroing and filtering).
    pub plates: Vec<PlateSeries>,
    /// Time of the first frame (s).
    pub t_first: f64,
}

/// Re-synthesise trial `s` without noise.
pub fn twin_base(s: &SolvedTrial, threshold_n: f64) -> TwinBase {
    let model = &s.model;
    let n = s.targets.n_frames;
    let nm = s.targets.n_markers();
    let mut targets = s.raw_targets.clone();
    let frames: Vec<Option<usize>> = s
        .targets
        .names
        .iter()
        .map(|m| model.frame_index(m))
        .collect();
    let mut data = Data::new(model);
    for k in 0..n {
        let ok = s.solved.valid[k];
        if ok {
            forward_kinematics(model, &mut data, &s.solved.trajectory.q[k]);
        }
        for m in 0..nm {
            let i = k * nm + m;
            if !targets.positions[i].iter().all(|x| x.is_finite()) {
                continue;
            }
            targets.positions[i] = match (ok, frames[m]) {
                (true, Some(f)) => frame_position_world(model, &data, f),
                _ => s.targets.positions[i],
            };
        }
    }
    let root = root_positions(s);
    let mut plates = s.plates.clone();
    for k in 0..n {
        let loaded: Vec<usize> = s
            .assignments
            .iter()
            .filter(|a| a.body.is_some())
            .map(|a| a.plate)
            .filter(|&p| s.raw_fz[p][k] >= threshold_n && s.plates[p].force[k].z > 0.0)
            .collect();
        let fz: f64 = loaded.iter().map(|&p| s.plates[p].force[k].z).sum();
        let (rf, rm) = (s.dynamics.residual[k].0, s.dynamics.residual[k].1);
        let r = [rf.x, rf.y, rf.z, rm.x, rm.y, rm.z];
        let consistent = r.iter().all(|x| x.is_finite()) && fz > 0.0;
        let (f_o, m_o) = wrench_at(&r, &root[k], &Vector3::zeros());
        for (p, pl) in plates.iter_mut().enumerate() {
            if s.raw_fz[p][k] < threshold_n {
                pl.force[k] = Vector3::zeros();
                pl.moment_origin[k] = Vector3::zeros();
            } else if consistent && loaded.contains(&p) {
                let w = s.plates[p].force[k].z / fz;
                pl.force[k] += w * f_o;
                pl.moment_origin[k] += w * m_o;
            }
        }
    }
    TwinBase {
        targets,
        plates,
        t_first: s.time.first().copied().unwrap_or(0.0),
    }
}

/// The raw-band cut-off of the twin's base fit, as a multiple of the pipeline's
/// cut-offs (docs/methods/gap.md §3: 2–5 bring the clean sessions' cost z to the
/// twin's own spread; 10 over-fills the base with noise).
pub const RAW_BAND_FACTOR: f64 = 3.0;

/// Trial `t` solved again with the marker and force low-passes at `factor` × the
/// pipeline's cut-offs (at most 0.4 × the frame rate): the "raw-band" fit the twin is
/// re-synthesised from, which keeps the motion's and the loads' content above the
/// pipeline's cut-off, so that twin and trial go through the pipeline's filter once.
pub fn raw_band_fit(
    session: &GapSession,
    t: &super::GapTrial,
    factor: f64,
) -> Result<SolvedTrial, GapError> {
    use crate::pipeline::config::CutoffSetting;
    let s = &t.solved;
    let fs = s.targets.rate_hz;
    let mut cfg = session.context.pipeline.clone();
    let band = |f: f64| {
        if f > 0.0 {
            CutoffSetting::Hz((factor * f).min(0.4 * fs))
        } else {
            CutoffSetting::Hz(0.0)
        }
    };
    // Under GCV the pipeline records no marker cut-off (0): the raw band is `factor` ×
    // the spline's median equivalent cut-off, as for a low-pass (no filter at all
    // would carry the full marker noise, twice differentiated, into the twin's plate
    // loads; docs/methods/gap.md "Twin under GCV smoothing"). The replicas then go
    // through the same GCV smoothing as the trial.
    let marker_fc = if uses_gcv(session) {
        gcv_cutoffs(s).map_or(0.0, |c| c.0)
    } else {
        s.marker_cutoff_hz
    };
    cfg.markers.cutoff_hz = band(marker_fc);
    cfg.forces.cutoff_hz = band(s.force_cutoff_hz);
    let mut inp = session
        .context
        .inputs(&t.name, &format!("{} (twin raw-band fit)", t.file));
    inp.pipeline = &cfg;
    let t_first = s.time.first().copied().unwrap_or(0.0);
    Ok(solve_prepared(
        &inp,
        s.raw_targets.clone(),
        RawLoads::Series(s.raw_plates.clone()),
        t_first,
        Default::default(),
    )?)
}

/// Crossover (Hz) of the COM fusion that builds the twin's truth motion under GCV
/// smoothing ([`fused_fit`]): the `sts` pipeline's `[forces] com_fusion_hz`.
pub const TWIN_FUSION_HZ: f64 = 1.0;

/// The twin's truth motion under GCV smoothing: trial `t`'s fit with the whole-body
/// translation corrected by the COM fusion (`pipeline::com_fusion`) at `crossover_hz`,
/// so that the motion's COM acceleration above the crossover is the plates' (the
/// seat-off braking pulse the GCV spline removed from the markers is back in the
/// motion, as a rigid translation of about a millimetre), and the dynamics re-run on
/// it. Re-synthesised from it ([`twin_base`]), the twin's markers carry that pulse and
/// its consistent loads keep it; the replicas' GCV smoothing then removes it again as
/// it did from the trial, so the twin reproduces the smoothing's seat-off residual
/// (docs/methods/gap.md "Twin under GCV smoothing"). The fusion is used for the twin
/// only: the diagnosed trial stays unfused. `None` when the fusion refuses the trial
/// (no free root, an unapplied loaded plate, a low-band disagreement above
/// `[residuals] max_force_n`, runs too short): the twin then uses the trial's own fit.
pub fn fused_fit(
    session: &GapSession,
    t: &super::GapTrial,
    crossover_hz: f64,
) -> Result<Option<SolvedTrial>, GapError> {
    use crate::pipeline::com_fusion::{FusionSettings, fuse_com_acceleration};
    let s = &t.solved;
    let cfg = &session.context.pipeline;
    let settings = FusionSettings {
        crossover_hz,
        cop_threshold_n: cfg.forces.cop_threshold_n,
        max_low_band_force_n: cfg.residuals.max_force_n,
    };
    let mut f = s.clone();
    let file = format!("{} (twin truth motion)", t.file);
    let outcome = fuse_com_acceleration(
        &s.model,
        &mut f.solved.trajectory.q,
        &mut f.v,
        &mut f.a,
        &s.plates,
        &s.assignments,
        s.targets.rate_hz,
        &settings,
        &file,
    )?;
    if outcome.skipped.is_some() {
        return Ok(None);
    }
    let inp = session.context.inputs(&t.name, &file);
    let (plates, dynamics) =
        crate::pipeline::trial::redo_dynamics(&inp, &f, s.raw_plates.clone(), None)?;
    f.plates = plates;
    f.dynamics = dynamics;
    Ok(Some(f))
}

/// One noisy replica of a twin base.
pub fn replica(
    base: &TwinBase,
    noise: &NoiseModel,
    seed: u64,
) -> (MarkerTargets, Vec<PlateSeries>) {
    let mut rng = Rng::new(seed);
    let mut t = base.targets.clone();
    for p in &mut t.positions {
        if p.iter().all(|x| x.is_finite()) {
            for i in 0..3 {
                p[i] += noise.marker_sd_m * rng.normal();
            }
        }
    }
    let mut plates = base.plates.clone();
    for pl in &mut plates {
        let c0 = plate_centre(pl);
        for k in 0..pl.len() {
            let df = Vector3::from_fn(|_, _| noise.force_sd_n * rng.normal());
            let dm = Vector3::from_fn(|_, _| noise.moment_sd_nm * rng.normal());
            pl.force[k] += df;
            pl.moment_origin[k] += dm + c0.cross(&df);
        }
    }
    (t, plates)
}

/// The twin of a session: the noise model and, per replica and trial, the channels.
#[derive(Debug, Clone)]
pub struct Twin {
    /// Measured noise.
    pub noise: NoiseModel,
    /// `replicas[r][trial]`.
    pub replicas: Vec<Vec<TrialChannels>>,
    /// Wall time (s).
    pub seconds: f64,
}

/// Run `n_replicas` twin replicas of every trial with `jobs` threads, re-synthesised
/// from the raw-band fit at `band_factor` × the pipeline's cut-offs
/// ([`raw_band_fit`]; 0: from the pipeline's own, already low-passed fit).
pub fn run_twin(
    session: &GapSession,
    n_replicas: usize,
    jobs: usize,
    seed: u64,
    band_factor: f64,
) -> Result<Twin, GapError> {
    run_twin_with(session, n_replicas, jobs, seed, band_factor, TWIN_FUSION_HZ)
}

/// [`run_twin`], with the crossover of the COM fusion that builds the twin's truth
/// motion under GCV smoothing ([`fused_fit`]; 0: the trial's own GCV fit).
pub fn run_twin_with(
    session: &GapSession,
    n_replicas: usize,
    jobs: usize,
    seed: u64,
    band_factor: f64,
    fusion_hz: f64,
) -> Result<Twin, GapError> {
    let t0 = std::time::Instant::now();
    let noise = measure_noise(session);
    let thr = session.context.pipeline.forces.cop_threshold_n;
    let mut bases: Vec<TwinBase> = Vec::with_capacity(session.trials.len());
    for t in &session.trials {
        // Under GCV the raw-band fit carries the marker noise, twice differentiated,
        // into the consistent plate loads, which the plates' 20 Hz band keeps (twin
        // cost 30× a clean trial's, docs/methods/gap.md "Twin under GCV smoothing"):
        // the twin is re-synthesised from the pipeline's own GCV fit, its whole-body
        // translation made to follow the plates above `fusion_hz` (`fused_fit`).
        let gcv = uses_gcv(session);
        bases.push(if band_factor > 0.0 && !gcv {
            let hi = raw_band_fit(session, t, band_factor)?;
            twin_base(&hi, thr)
        } else if gcv && fusion_hz > 0.0 {
            match fused_fit(session, t, fusion_hz)? {
                Some(f) => twin_base(&f, thr),
                None => twin_base(&t.solved, thr),
            }
        } else {
            twin_base(&t.solved, thr)
        });
    }
    let nt = session.trials.len();
    let tasks = n_replicas * nt;
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: std::sync::Mutex<Vec<Option<Result<TrialChannels, GapError>>>> =
        std::sync::Mutex::new((0..tasks).map(|_| None).collect());
    std::thread::scope(|sc| {
        for _ in 0..jobs.clamp(1, tasks.max(1)) {
            sc.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    if i >= tasks {
                        break;
                    }
                    let (r, ti) = (i / nt, i % nt);
                    let t = &session.trials[ti];
                    let rseed = seed
                        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                        .wrapping_add((r as u64) << 16 | ti as u64);
                    let (targets, plates) = replica(&bases[ti], &noise, rseed);
                    let inp = session
                        .context
                        .inputs(&t.name, &format!("{} (twin replica {r})", t.file));
                    let out = solve_prepared(
                        &inp,
                        targets,
                        RawLoads::Series(plates),
                        bases[ti].t_first,
                        Default::default(),
                    )
                    .map_err(GapError::from)
                    .map(|s| {
                        let root = root_positions(&s);
                        trial_channels(&s, &s.dynamics, &root, thr)
                    });
                    results.lock().expect("no poisoned lock")[i] = Some(out);
                }
            });
        }
    });
    let mut flat = results.into_inner().expect("no poisoned lock").into_iter();
    let mut replicas = Vec::with_capacity(n_replicas);
    for _ in 0..n_replicas {
        let mut row = Vec::with_capacity(nt);
        for _ in 0..nt {
            row.push(flat.next().flatten().expect("every task ran")?);
        }
        replicas.push(row);
    }
    Ok(Twin {
        noise,
        replicas,
        seconds: t0.elapsed().as_secs_f64(),
    })
}
