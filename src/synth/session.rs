//! A synthetic sit-to-stand session: one static calibration trial and two slow and
//! two fast rises of the same subject in the same lab layout.
//!
//! Per-trial seeds are `1000 · seed + k` (k = 0 static, 1–4 the rises, in file
//! order); rise durations are drawn from the session seed, uniformly in 2.6–2.9 s
//! (slow) and 1.10–1.40 s (fast) for a 1.75 m subject, scaled by `√(height / 1.75 m)`
//! (see [`froude`]), inside the ranges the nominal designs are verified for.

use super::rng::Rng;
use super::sts::{StsSpec, SynthTrial, froude, generate, generate_static};
use super::{Condition, SynthError};
use crate::model::builtin::Subject;

/// Range of the slow rise durations of a session for a 1.75 m subject (s).
pub const SLOW_RISE_S: (f64, f64) = (2.6, 2.9);

/// Range of the fast rise durations of a session for a 1.75 m subject (s): down to
/// 1.1 s, the fastest rise the fast design is verified for (docs/methods/synth.md).
pub const FAST_RISE_S: (f64, f64) = (1.10, 1.40);

/// Static trial duration (s).
pub const STATIC_DURATION_S: f64 = 2.0;

/// One planned trial.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedTrial {
    /// File stem (`static`, `slow_1`, …).
    pub name: String,
    /// `None` for the static trial.
    pub condition: Option<Condition>,
    /// The spec (for the static trial: subject, noise, rates and seed).
    pub spec: StsSpec,
}

/// The five trials of a session for `subject`, `seed` and marker noise (m).
pub fn plan(subject: Subject, seed: u64, marker_noise_m: f64) -> Vec<PlannedTrial> {
    let mut rng = Rng::new(seed);
    let mut out = Vec::with_capacity(5);
    let mut make = |k: u64, name: &str, condition: Option<Condition>, rise: Option<f64>| {
        let mut spec = StsSpec::new(subject, condition.unwrap_or(Condition::Slow));
        spec.seed = seed.wrapping_mul(1000).wrapping_add(k);
        spec.marker_noise_m = marker_noise_m;
        if let Some(r) = rise {
            spec.rise_duration_s = (r * 100.0).round() / 100.0;
        }
        out.push(PlannedTrial {
            name: name.to_string(),
            condition,
            spec,
        });
    };
    make(0, "static", None, None);
    for (k, name, cond, (lo, hi)) in [
        (1, "slow_1", Condition::Slow, SLOW_RISE_S),
        (2, "slow_2", Condition::Slow, SLOW_RISE_S),
        (3, "fast_1", Condition::Fast, FAST_RISE_S),
        (4, "fast_2", Condition::Fast, FAST_RISE_S),
    ] {
        let r = froude(&subject) * (lo + (hi - lo) * rng.uniform());
        make(k, name, Some(cond), Some(r));
    }
    out
}

/// Generate every planned trial (the static one with [`STATIC_DURATION_S`]).
pub fn generate_all(plan: &[PlannedTrial]) -> Result<Vec<SynthTrial>, SynthError> {
    plan.iter()
        .map(|p| match p.condition {
            None => generate_static(&p.spec, STATIC_DURATION_S),
            Some(_) => generate(&p.spec),
        })
        .collect()
}
