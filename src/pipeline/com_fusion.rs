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
//!   The correction `δa = a_fused − a_markers = HP(a_plates − a_markers)` is formed
//!   in the position domain: `δc = HP(E)` with `D²E = a_plates − a_markers`, then
//!   `δv = D δc`, `δa = D² δc` by the pipeline's differences.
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
//! Preconditions: runs of valid frames at least two crossover periods long; a free root and every loaded plate assigned to a body (an unassigned
//! load, or a support that is not measured, would be read as a COM acceleration).
//! A support that is not measured (a seat without a plate, hands on a rail) shows as a
//! low-band disagreement: the fused trial's residual force `m LP(a_markers −
//! a_plates)` would exceed `max_low_band_force_n` (the pipeline passes the residual
//! checklist's `[residuals] max_force_n`). In either case the trial is left unchanged
//! and the outcome says why.

use nalgebra::{DVector, Vector3};

use super::config::EndPaddingSetting;
use super::contacts::{Assignment, PlateSeries};
use super::error::{PipelineError, Stage};
use super::filter::{Signal, lowpass};
use crate::dynamics::center_of_mass;
use crate::model::{Data, JointKind, Model};
use crate::signal::{
    FilterWorkspace, ShortRunPolicy, first_derivative_into, second_derivative_into,
};

/// Parameters of [`fuse_com_acceleration`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FusionSettings {
    /// Crossover of the complementary pair (Hz).
    pub crossover_hz: f64,
    /// Vertical force above which a plate counts as loaded (N).
    pub cop_threshold_n: f64,
    /// Largest low-band disagreement `m |LP(a_markers − a_plates)|` accepted (N).
    pub max_low_band_force_n: f64,
}

impl FusionSettings {
    /// From a pipeline's `[forces] com_fusion_hz` (None when 0: no fusion),
    /// `cop_threshold_n` and `[residuals] max_force_n`.
    pub fn from_config(cfg: &super::config::PipelineConfig) -> Option<Self> {
        (cfg.forces.com_fusion_hz > 0.0).then_some(Self {
            crossover_hz: cfg.forces.com_fusion_hz,
            cop_threshold_n: cfg.forces.cop_threshold_n,
            max_low_band_force_n: cfg.residuals.max_force_n,
        })
    }
}

/// What [`fuse_com_acceleration`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct FusionOutcome {
    /// Frames whose root velocity and acceleration were corrected.
    pub corrected_frames: usize,
    /// RMS and largest magnitude of the acceleration correction `δa` (m/s²).
    pub rms_correction_m_s2: f64,
    /// See [`FusionOutcome::rms_correction_m_s2`].
    pub max_correction_m_s2: f64,
    /// Largest root translation `|δc|` added to the configuration (m).
    pub max_position_correction_m: f64,
    /// Why nothing was corrected, when nothing was.
    pub skipped: Option<String>,
}

impl FusionOutcome {
    fn skipped(why: String) -> Self {
        Self {
            corrected_frames: 0,
            rms_correction_m_s2: 0.0,
            max_correction_m_s2: 0.0,
            max_position_correction_m: 0.0,
            skipped: Some(why),
        }
    }

    /// One line for the trial's notes.
    pub fn note(&self, crossover_hz: f64) -> String {
        match &self.skipped {
            Some(why) => format!("COM fusion not applied: {why}"),
            None => format!(
                "COM fusion at {crossover_hz} Hz: root acceleration corrected on {} frames by {:.3} m/s² RMS (max {:.3} m/s²; root translation moved by at most {:.1} mm) so that the COM acceleration above the crossover follows the plates; the kinematics, com, joint and residual tables carry the fused motion (the marker_fit table the unfused IK)",
                self.corrected_frames,
                self.rms_correction_m_s2,
                self.max_correction_m_s2,
                1e3 * self.max_position_correction_m
            ),
        }
    }
}

/// Correct the root's translation in `q`, its tangent velocity `v` and acceleration `a`
/// (in place, one rigid translation `δc(t)` of the whole body) so that the
/// model's whole-body COM acceleration is the markers' below the crossover and the
/// plates' (`Σ F / m + g`, the `plates` the dynamics applies, through `assignments`)
/// above it (`settings.crossover_hz`). `q`, `v`, `a` per frame as the dynamics stage takes them (NaN where a
/// frame is invalid; such frames split the runs and stay as they are), sampled at
/// `rate_hz`. Allocates per trial, not per frame.
#[allow(clippy::too_many_arguments)]
pub fn fuse_com_acceleration(
    model: &Model,
    q: &mut [DVector<f64>],
    v: &mut [DVector<f64>],
    a: &mut [DVector<f64>],
    plates: &[PlateSeries],
    assignments: &[Assignment],
    rate_hz: f64,
    settings: &FusionSettings,
    file: &str,
) -> Result<FusionOutcome, PipelineError> {
    let FusionSettings {
        crossover_hz,
        cop_threshold_n,
        max_low_band_force_n,
    } = *settings;
    let n = q.len();
    if !matches!(model.bodies()[0].joint.kind, JointKind::Free) {
        return Ok(FusionOutcome::skipped(
            "the root joint is not free".to_string(),
        ));
    }
    if let Some(&(plate, _)) =
        super::contacts::loaded_unapplied(plates, assignments, cop_threshold_n).first()
    {
        return Ok(FusionOutcome::skipped(format!(
            "plate {} is loaded but not applied to a body",
            plate + 1
        )));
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
    // A run shorter than two crossover periods is all end: the low-pass's end trends
    // (one period each) overlap and the low band is extrapolated, not measured. Such
    // runs are left uncorrected.
    let min_run = (2.0 * rate_hz / crossover_hz).ceil() as usize;
    let runs: Vec<std::ops::Range<usize>> = crate::signal::finite_runs(&e[0]).collect();
    for r in runs {
        if r.len() < min_run {
            for c in 0..3 {
                e[c][r.clone()].fill(f64::NAN);
            }
        }
    }
    if e[0].iter().all(|x| !x.is_finite()) {
        return Ok(FusionOutcome::skipped(format!(
            "no run of valid frames is two crossover periods ({min_run} frames) long"
        )));
    }
    // In the position domain, where a movement's pulse integrates to a ramp and a
    // constant bias to a parabola, both of which the low-pass with its parabolic end
    // trend passes exactly (no end effects): E with D²E = e (the double sum
    // E[k+1] = 2E[k] − E[k−1] + h² e[k] per run, so the pipeline's second difference
    // returns e), δc = E − LP(E), δv = D δc, δa = D² δc (the pipeline's differences).
    let mut ws = FilterWorkspace::with_capacity(&f, n);
    let (mut low, mut integral) = (vec![0.0; n], vec![0.0; n]);
    let mut dc = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    let mut da = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    let mut dv = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    let dt = 1.0 / rate_hz;
    let mut low_band = vec![Vector3::zeros(); n];
    let map = |err| PipelineError::trial(file, Stage::Dynamics, format!("COM fusion: {err}"));
    for c in 0..3 {
        let mut run = 0usize;
        for k in 0..n {
            if !e[c][k].is_finite() {
                integral[k] = f64::NAN;
                run = 0;
                continue;
            }
            integral[k] = if run < 2 {
                0.0
            } else {
                2.0 * integral[k - 1] - integral[k - 2] + dt * dt * e[c][k - 1]
            };
            run += 1;
        }
        f.filtfilt_gaps_into(&integral, &mut low, &mut ws, ShortRunPolicy::KeepRaw)
            .map_err(map)?;
        for k in 0..n {
            dc[c][k] = integral[k] - low[k];
        }
        first_derivative_into(&dc[c], dt, &mut dv[c]).map_err(map)?;
        second_derivative_into(&dc[c], dt, &mut da[c]).map_err(map)?;
        for k in 0..n {
            low_band[k][c] = e[c][k] - da[c][k];
        }
    }
    // The residual force the fused trial will have: m LP(a_markers − a_plates).
    let (k_max, f_max) = low_band
        .iter()
        .map(|x| mass * x.norm())
        .enumerate()
        .filter(|(_, f)| f.is_finite())
        .fold((0, 0.0), |b, (k, f)| if f > b.1 { (k, f) } else { b });
    if f_max > max_low_band_force_n {
        return Ok(FusionOutcome::skipped(format!(
            "motion and plates disagree below {crossover_hz} Hz by {f_max:.0} N at frame {k_max} (> {max_low_band_force_n} N): a support may be unmeasured or a plate wrong"
        )));
    }
    // Apply as a rigid translation: the free root's tangent is the body twist
    // (linear part in body axes); the world acceleration of its origin is
    // R (a_lin + ω × v_lin), so adding δv to the world velocity and δa to the world
    // acceleration takes v_lin += Rᵀ δv, a_lin += Rᵀ (δa − ω_w × δv).
    // The position moves by δc too (the root's translation is in world axes), so q, v
    // and a stay one trajectory: lever arms, COM and COP use the fused position.
    let (iq, iv) = (model.bodies()[0].joint.idx_q, model.bodies()[0].joint.idx_v);
    let (mut se, mut max, mut count, mut max_dc) = (0.0, 0.0f64, 0usize, 0.0f64);
    for k in 0..n {
        let dak = Vector3::new(da[0][k], da[1][k], da[2][k]);
        let dvk = Vector3::new(dv[0][k], dv[1][k], dv[2][k]);
        let dck = Vector3::new(dc[0][k], dc[1][k], dc[2][k]);
        if !(dak
            .iter()
            .chain(dvk.iter())
            .chain(dck.iter())
            .all(|x| x.is_finite()))
        {
            continue;
        }
        for c in 0..3 {
            q[k][iq + c] += dck[c];
        }
        max_dc = max_dc.max(dck.norm());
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
        max_position_correction_m: max_dc,
        skipped: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::tangent_derivatives;
    use crate::model::builtin::{Subject, sts13};

    /// A smooth rise-like motion of sts13 (root translating and pitching, hips and
    /// knees moving), 3 s at 100 Hz, with its tangent derivatives.
    type Series = Vec<DVector<f64>>;

    fn motion(model: &Model) -> (Series, Series, Series) {
        let n = 300;
        let q0 = model.neutral();
        let q: Vec<DVector<f64>> = (0..n)
            .map(|k| {
                let t = k as f64 / 100.0;
                let mut v = DVector::zeros(model.nv());
                v[0] = 0.3 * (1.0 - (0.8 * t).cos());
                v[2] = 0.9 + 0.2 * (0.5 * t).sin();
                v[4] = 0.3 * (1.3 * t).sin();
                for i in 6..model.nv() {
                    v[i] = 0.1 * (0.7 * t + i as f64).sin();
                }
                model.integrate(&q0, &v, 1.0)
            })
            .collect();
        let (v, a) = tangent_derivatives(model, &q, &vec![true; n], 0.01);
        (q, v, a)
    }

    /// COM accelerations of every frame (NaN-free interior).
    fn com_acc(
        model: &Model,
        q: &[DVector<f64>],
        v: &[DVector<f64>],
        a: &[DVector<f64>],
    ) -> Vec<Vector3<f64>> {
        let mut data = Data::new(model);
        (0..q.len())
            .map(|k| {
                center_of_mass(model, &mut data, &q[k], &v[k], &a[k]);
                data.com_acceleration_world
            })
            .collect()
    }

    fn plate(force: Vec<Vector3<f64>>) -> PlateSeries {
        let n = force.len();
        PlateSeries {
            name: "FP1".into(),
            force,
            moment_origin: vec![Vector3::zeros(); n],
            corners: None,
            surface_z: 0.0,
        }
    }

    fn settings() -> FusionSettings {
        FusionSettings {
            crossover_hz: 1.0,
            cop_threshold_n: 20.0,
            max_low_band_force_n: 25.0,
        }
    }

    #[test]
    fn the_com_follows_the_plates_above_the_crossover_and_the_markers_below() {
        let model = sts13(&Subject::default()).unwrap();
        let (mut q, mut v, mut a) = motion(&model);
        let n = q.len();
        let m = model.total_mass();
        let a_m = com_acc(&model, &q, &v, &a);
        // What the markers missed: a 6 Hz burst of 1 m/s² around 1.5 s (high band),
        // and a plate bias of 0.1 m/s² (the low band, e.g. a 1 % mass error).
        let pulse = |k: usize| {
            let t = k as f64 / 100.0 - 1.5;
            Vector3::new(1.0, 0.0, 0.5)
                * (std::f64::consts::TAU * 6.0 * t).sin()
                * (-(t / 0.15).powi(2)).exp()
        };
        let bias = Vector3::new(0.0, 0.0, 0.1);
        let force: Vec<Vector3<f64>> = (0..n)
            .map(|k| m * (a_m[k] + pulse(k) + bias - model.gravity()))
            .collect();
        let plates = [plate(force)];
        let asg = [Assignment {
            plate: 0,
            body: Some(model.body_index("foot_l").unwrap()),
            how: "given",
            evidence: vec![],
        }];
        let out = fuse_com_acceleration(
            &model,
            &mut q,
            &mut v,
            &mut a,
            &plates,
            &asg,
            100.0,
            &settings(),
            "test",
        )
        .unwrap();
        assert!(out.skipped.is_none(), "{out:?}");
        assert_eq!(out.corrected_frames, n);
        let a_f = com_acc(&model, &q, &v, &a);
        // The pulse is recovered, the bias is not followed (away from the ends).
        let (mut se, mut sp) = (0.0, 0.0);
        for k in 50..n - 50 {
            se += (a_f[k] - a_m[k] - pulse(k)).norm_squared();
            sp += pulse(k).norm_squared();
        }
        let rel = (se / sp).sqrt();
        assert!(rel < 0.05, "pulse recovered to {rel:.3} of its RMS");
        // The residual force m a_COM − ΣF − m g is the low band only: −m·bias.
        for k in 50..n - 50 {
            let r = m * a_f[k] - plates[0].force[k] - m * model.gravity();
            assert!(
                (r + m * bias).norm() < 0.1 * m * 0.1 + 0.15 * m * pulse(k).norm(),
                "frame {k}: {r}"
            );
        }
    }

    #[test]
    fn exact_data_are_unchanged_and_disagreeing_or_unassigned_loads_are_refused() {
        let model = sts13(&Subject::default()).unwrap();
        let (mut q, v0, a0) = motion(&model);
        let n = q.len();
        let m = model.total_mass();
        let a_m = com_acc(&model, &q, &v0, &a0);
        let body = Some(model.body_index("foot_l").unwrap());
        let asg = |body| Assignment {
            plate: 0,
            body,
            how: "given",
            evidence: vec![],
        };
        // Exact loads: nothing to correct.
        let exact = [plate(
            (0..n).map(|k| m * (a_m[k] - model.gravity())).collect(),
        )];
        let (mut v, mut a) = (v0.clone(), a0.clone());
        let out = fuse_com_acceleration(
            &model,
            &mut q,
            &mut v,
            &mut a,
            &exact,
            &[asg(body)],
            100.0,
            &settings(),
            "t",
        )
        .unwrap();
        assert!(out.max_correction_m_s2 < 1e-6, "{out:?}");
        // A missing support of 200 N under the markers' motion: refused, unchanged.
        let short = [plate(
            (0..n)
                .map(|k| m * (a_m[k] - model.gravity()) - Vector3::new(0.0, 0.0, 200.0))
                .collect(),
        )];
        let out = fuse_com_acceleration(
            &model,
            &mut q,
            &mut v,
            &mut a,
            &short,
            &[asg(body)],
            100.0,
            &settings(),
            "t",
        )
        .unwrap();
        assert!(
            out.skipped.as_deref().unwrap().contains("disagree"),
            "{out:?}"
        );
        // A loaded plate applied to no body: refused.
        let out = fuse_com_acceleration(
            &model,
            &mut q,
            &mut v,
            &mut a,
            &exact,
            &[asg(None)],
            100.0,
            &settings(),
            "t",
        )
        .unwrap();
        assert!(
            out.skipped.as_deref().unwrap().contains("not applied"),
            "{out:?}"
        );
        assert!(
            v.iter()
                .zip(&v0)
                .chain(a.iter().zip(&a0))
                .all(|(x, y)| (x - y).norm() < 1e-6)
        );
    }
}
