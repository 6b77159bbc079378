//! `biodyn::synth::sts`: a dynamically consistent synthetic sit-to-stand of `sts13`.
//!
//! [`generate`] builds one trial from an [`StsSpec`]: the movement design
//! ([`StsDesign`], nominal per condition plus seeded variation) becomes C² angle
//! profiles, the profiles become exact `q, v, a` with the feet planted
//! ([`StsMotion`]), RNEA without external loads gives the wrench the environment must
//! supply, [`loads::split`](super::loads::split) shares it over the left foot, right
//! foot and seat plates, and RNEA with those three plate wrenches gives the generating
//! joint torques. Markers are the model's own marker frames plus noise; the plates
//! are sampled at the analog rate. Everything stays in memory (no file access).

use super::design::StsDesign;
use super::motion::{LegGeometry, StsMotion, leg_geometry};
use super::planar::PlanarCom;
use super::record::{Scene, SeatLoad, build_trial};
use super::rng::Rng;
use super::{SynthError, geometry};
use crate::model::builtin::{self, Subject};
use crate::model::{Data, Model};

pub use super::trial::{PlateTruth, StsSpec, SynthTrial, froude};

/// The planar COM function of `model` with the ankles at x = 0.
fn planar_for(model: &Model) -> Result<(LegGeometry, PlanarCom), SynthError> {
    let legs = leg_geometry(model)?;
    let planar = PlanarCom::new(model, 0.0, legs.thigh, legs.shank)?;
    Ok((legs, planar))
}

fn build_model(subject: &Subject) -> Result<Model, SynthError> {
    builtin::by_name("sts13", subject).map_err(|e| SynthError::Model {
        what: e.to_string(),
    })
}

/// Generate one sit-to-stand trial (design: the nominal design of the spec's
/// condition with the spec's variation, drawn from its seed).
///
/// Should a varied design need a centre of pressure off its contact polygon (it did
/// not happen in 600 trials: male 1.75 m and 1.95 m, female 1.65 m, slow and fast,
/// seeds 1–100), the same random draws are applied at half, a quarter and zero of the
/// variation until the trial is feasible; [`SynthTrial::variation_used`] says which
/// was used.
pub fn generate(spec: &StsSpec) -> Result<SynthTrial, SynthError> {
    let mut last = None;
    for k in 0..4 {
        let scale = if k == 3 {
            0.0
        } else {
            spec.variation / f64::from(1 << k)
        };
        let design = StsDesign::varied(spec.condition, scale, &mut Rng::new(spec.seed));
        match generate_with_design(spec, &design) {
            Ok(mut t) => {
                t.variation_used = scale;
                return Ok(t);
            }
            Err(e @ SynthError::Infeasible { .. }) => last = Some(e),
            Err(e) => return Err(e),
        }
        if scale == 0.0 {
            break;
        }
    }
    Err(last.expect("at least one attempt"))
}

/// Noise generator of a trial: a stream separate from the design variation's.
fn noise_rng(seed: u64) -> Rng {
    Rng::new(seed ^ 0x6E6F_6973_655F_7331)
}

/// Generate one sit-to-stand trial with an explicit movement design (the spec's
/// `variation` is not used; its seed drives the noise).
pub fn generate_with_design(spec: &StsSpec, design: &StsDesign) -> Result<SynthTrial, SynthError> {
    let spf = spec.check()?;
    let model = build_model(&spec.subject)?;
    let design = design.clone();
    let rate = spec.marker_rate_hz;
    let onset = (spec.seated_hold_s * rate).round() / rate;
    let (legs, planar) = planar_for(&model)?;
    let (profiles, times) =
        design.profiles(&legs, &planar, 0.0, onset, spec.rise_duration_s, rate)?;
    let motion = StsMotion::new(&model, profiles, 0.0)?;
    let mut data = Data::new(&model);
    let layout = geometry::Layout::new(&model, &mut data, &motion, design.foot_cop_x)?;
    let seated_n = match design.seat_fraction {
        Some(s) => s,
        None => layout.seated_balance(&model, &mut data, &motion, &design)?,
    } * model.total_mass()
        * model.gravity().norm();
    let scene = Scene {
        model,
        motion,
        layout,
        seat: Some(SeatLoad {
            seated_n,
            power: design.seat_unload_power,
            onset_s: times.start_s,
            seat_off_s: times.seat_off_s,
        }),
        design,
    };
    let total = times.end_s + spec.standing_hold_s;
    let n_frames = (total * rate).round() as usize + 1;
    build_trial(
        spec,
        scene,
        Some(times),
        n_frames,
        spf,
        noise_rng(spec.seed),
    )
}

/// Generate a static standing trial of `duration_s` (≥ 0.5 s) for calibration: the
/// standing posture of the spec's design, feet on plates 1 and 2, seat plate unloaded.
pub fn generate_static(spec: &StsSpec, duration_s: f64) -> Result<SynthTrial, SynthError> {
    let spf = spec.check()?;
    if !(0.5..=60.0).contains(&duration_s) {
        return Err(SynthError::Spec {
            what: format!("static trial duration must be 0.5–60 s, got {duration_s} s"),
        });
    }
    let model = build_model(&spec.subject)?;
    let design = StsDesign::varied(spec.condition, spec.variation, &mut Rng::new(spec.seed));
    // The seat geometry comes from the seated posture of the same design.
    let rate = spec.marker_rate_hz;
    let (legs, planar) = planar_for(&model)?;
    let (sit, _) = design.profiles(&legs, &planar, 0.0, 1.0, spec.rise_duration_s, rate)?;
    let seated = StsMotion::new(&model, sit, 0.0)?;
    let mut data = Data::new(&model);
    let layout = geometry::Layout::new(&model, &mut data, &seated, design.foot_cop_x)?;
    let motion = StsMotion::new(&model, design.standing_profiles(&legs, &planar), 0.0)?;
    let scene = Scene {
        model,
        motion,
        layout,
        seat: None,
        design,
    };
    let n_frames = (duration_s * rate).round() as usize + 1;
    build_trial(spec, scene, None, n_frames, spf, noise_rng(spec.seed))
}
