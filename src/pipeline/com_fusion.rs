//! Plate-informed whole-body COM acceleration: the root's translational velocity and
//! acceleration corrected so that the model's COM acceleration follows the markers
//! below a crossover and the measured loads above it (`[forces] com_fusion_hz`).
//!
//! Tour:
//! * Newton for the whole body: `m a_COM = Σ F_plates + m g`. The plates measure the
//!   COM acceleration with a bias that is nearly constant (mass, plate offsets) but
//!   without the marker noise that differentiation amplifies; the markers give it with
//!   no bias at low frequencies but, through a smoothing that must keep 1–3 mm noise
//!   out of the second derivative, miss short pulses (the braking of the COM at
//!   seat-off of a fast rise).
//! * Complementary fusion of the two (as `signal::complementary_velocity` does for the
//!   COM velocity): `a_fused = LP(a_markers) + HP(a_plates)` with one zero-phase
//!   2nd-order Butterworth pair at the crossover, so exact data come back unchanged.
//!   The correction `δa = a_fused − a_markers = HP(a_plates − a_markers)`, its
//!   integral `δv = HP(∫(a_plates − a_markers))`.
//! * Applied as a rigid translation of the whole body: the root's (free joint's)
//!   linear velocity and acceleration get `δv` and `δa` (world), so every body's COM
//!   and the whole-body COM get exactly `δv`, `δa`; rotations and joint coordinates
//!   are untouched. Positions are kept: the correction's displacement is the double
//!   integral of a band above the crossover (≈ δa / (2π f)² — about 1 mm for a 1 m/s²
//!   pulse at 5 Hz), below the marker noise.
//! * What it does to the root residual: its force becomes `m LP(a_markers − a_plates)`
//!   — only the low-band disagreement of motion and loads is left — while the
//!   high-band disagreement is read as motion. This is the principle of RRA's pelvis
//!   adjustment (Delp et al. 2007), done in closed form for the translation only; it
//!   hides a plate error above the crossover (a time offset) from the residual, so
//!   the diagnosis of plate errors (`biodyn gap`) must not rely on the residual force
//!   above the crossover of a fused trial.
//!
//! Preconditions: a free root and every loaded plate assigned to a body (an unassigned
//! load, or a support that is not measured, would be read as a COM acceleration);
//! otherwise the trial is left unchanged and the outcome says why.

use nalgebra::{DVector, Vector3};

use super::config::EndPaddingSetting;
use super::contacts::{Assignment, PlateSeries};
use super::error::{PipelineError, Stage};
use super::filter::{Signal, lowpass};
use crate::dynamics::center_of_mass;
use crate::model::{Data, JointKind, Model};
use crate::signal::{FilterWorkspace, ShortRunPolicy};

/// What [`fuse_com_acceleration`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct FusionOutcome {
    /// Frames whose root velocity and acceleration were corrected.
    pub corrected_frames: usize,
    /// RMS and largest magnitude of the acceleration correction `δa` (m/s²).
    pub rms_correction_m_s2: f64,
    /// See [`FusionOutcome::rms_correction_m_s2`].
    pub max_correction_m_s2: f64,
    /// Why nothing was corrected, when nothing was.
    pub skipped: Option<String>,
}

impl FusionOutcome {
    fn skipped(why: String) -> Self {
        Self {
            corrected_frames: 0,
            rms_correction_m_s2: 0.0,
            max_correction_m_s2: 0.0,
            skipped: Some(why),
        }
    }

    /// One line for the trial's notes.
    pub fn note(&self, crossover_hz: f64) -> String {
        match &self.skipped {
            Some(why) => format!("COM fusion not applied: {why}"),
            None => format!(
                "COM fusion at {crossover_hz} Hz: root acceleration corrected on {} frames by {:.3} m/s² RMS (max {:.3} m/s²) so that the COM acceleration above the crossover follows the plates",
                self.corrected_frames, self.rms_correction_m_s2, self.max_correction_m_s2
            ),
        }
    }
}

/// Correct the root's tangent velocity `v` and acceleration `a` (in place) so that the
/// model's whole-body COM acceleration is the markers' below `crossover_hz` and the
/// plates' (`Σ F / m + g`, the `plates` the dynamics applies, through `assignments`)
/// above it. `q`, `v`, `a` per frame as the dynamics stage takes them (NaN where a
/// frame is invalid; such frames split the runs and stay as they are), sampled at
/// `rate_hz`. Allocates per trial, not per frame.
#[allow(clippy::too_many_arguments)]
pub fn fuse_com_acceleration(
    model: &Model,
    q: &[DVector<f64>],
    v: &mut [DVector<f64>],
    a: &mut [DVector<f64>],
    plates: &[PlateSeries],
    assignments: &[Assignment],
    rate_hz: f64,
    crossover_hz: f64,
    cop_threshold_n: f64,
    file: &str,
) -> Result<FusionOutcome, PipelineError> {
    let n = q.len();
    if !matches!(model.bodies()[0].joint.kind, JointKind::Free) {
        return Ok(FusionOutcome::skipped(
            "the root joint is not free".to_string(),
        ));
    }
    for asg in assignments {
        if asg.body.is_none() {
            let peak = plates[asg.plate]
                .force
                .iter()
                .map(|f| f.z)
                .fold(0.0, f64::max);
            if peak >= cop_threshold_n {
                return Ok(FusionOutcome::skipped(format!(
                    "plate {} is loaded but not applied to a body",
                    asg.plate + 1
                )));
            }
        }
    }
    let used: Vec<&PlateSeries> = assignments
        .iter()
        .filter(|s| s.body.is_some())
        .map(|s| &plates[s.plate])
        .collect();
    if used.is_empty() {
        return Ok(FusionOutcome::skipped("no plate is applied".to_string()));
    }
    let f = lowpass(
        crossover_hz,
        rate_hz,
        EndPaddingSetting::Trend,
        Signal::Motion,
    )
    .map_err(|e| PipelineError::trial(file, Stage::Dynamics, format!("COM fusion: {e}")))?;
    let mass = model.total_mass();
    let g = model.gravity();
    let mut data = Data::new(model);
    // e = a_plates − a_markers per frame and axis (NaN where a frame cannot be used).
    let mut e = [vec![f64::NAN; n], vec![f64::NAN; n], vec![f64::NAN; n]];
    let mut root_rot = vec![nalgebra::Matrix3::identity(); n];
    for k in 0..n {
        let kin_ok = v[k].iter().chain(a[k].iter()).all(|x| x.is_finite());
        let mut sum = Vector3::zeros();
        let mut loads_ok = true;
        for p in &used {
            match p.force.get(k) {
                Some(x) if x.iter().all(|c| c.is_finite()) => sum += x,
                _ => loads_ok = false,
            }
        }
        if !(kin_ok && loads_ok) {
            continue;
        }
        center_of_mass(model, &mut data, &q[k], &v[k], &a[k]);
        root_rot[k] = data.world_m_body[0].rot;
        let d = sum / mass + g - data.com_acceleration_world;
        for c in 0..3 {
            e[c][k] = d[c];
        }
    }
    // δa = e − LP(e); δv = I − LP(I) with I the trapezoid integral of e per run.
    let mut ws = FilterWorkspace::with_capacity(&f, n);
    let (mut low, mut integral) = (vec![0.0; n], vec![0.0; n]);
    let mut da = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    let mut dv = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    let dt = 1.0 / rate_hz;
    for c in 0..3 {
        let map = |err| PipelineError::trial(file, Stage::Dynamics, format!("COM fusion: {err}"));
        f.filtfilt_gaps_into(&e[c], &mut low, &mut ws, ShortRunPolicy::KeepRaw)
            .map_err(map)?;
        for k in 0..n {
            da[c][k] = e[c][k] - low[k];
        }
        let mut acc = 0.0;
        for k in 0..n {
            if !e[c][k].is_finite() {
                integral[k] = f64::NAN;
                acc = 0.0;
                continue;
            }
            if k > 0 && e[c][k - 1].is_finite() {
                acc += 0.5 * dt * (e[c][k] + e[c][k - 1]);
            }
            integral[k] = acc;
        }
        f.filtfilt_gaps_into(&integral, &mut low, &mut ws, ShortRunPolicy::KeepRaw)
            .map_err(map)?;
        for k in 0..n {
            dv[c][k] = integral[k] - low[k];
        }
    }
    // Apply as a rigid translation: the free root's tangent is the body twist
    // (linear part in body axes); the world acceleration of its origin is
    // R (a_lin + ω × v_lin), so adding δv to the world velocity and δa to the world
    // acceleration takes v_lin += Rᵀ δv, a_lin += Rᵀ (δa − ω_w × δv).
    let iv = model.bodies()[0].joint.idx_v;
    let (mut se, mut max, mut count) = (0.0, 0.0f64, 0usize);
    for k in 0..n {
        let dak = Vector3::new(da[0][k], da[1][k], da[2][k]);
        let dvk = Vector3::new(dv[0][k], dv[1][k], dv[2][k]);
        if !(dak.iter().chain(dvk.iter()).all(|x| x.is_finite())) {
            continue;
        }
        let r = root_rot[k];
        let w_world = r * Vector3::new(v[k][iv + 3], v[k][iv + 4], v[k][iv + 5]);
        let dv_body = r.transpose() * dvk;
        let da_body = r.transpose() * (dak - w_world.cross(&dvk));
        for c in 0..3 {
            v[k][iv + c] += dv_body[c];
            a[k][iv + c] += da_body[c];
        }
        se += dak.norm_squared();
        max = max.max(dak.norm());
        count += 1;
    }
    Ok(FusionOutcome {
        corrected_frames: count,
        rms_correction_m_s2: if count > 0 {
            (se / count as f64).sqrt()
        } else {
            0.0
        },
        max_correction_m_s2: max,
        skipped: None,
    })
}
