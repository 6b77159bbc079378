//! The pipeline's smoothing of motion and loads.
//!
//! * [`lowpass`] — the zero-phase low-pass: one definition for markers, coordinates
//!   and plate loads, so that motion and loads keep the same band and end handling.
//! * [`gcv_smooth_targets`] — `[markers] cutoff_hz = "gcv"`: each marker coordinate
//!   smoothed by the GCV cubic smoothing spline, its band chosen from its own data.

use crate::signal::{
    Butterworth, ButterworthSpec, EndPadding, SignalError, SmoothingSpline, SplineSmoothing,
    finite_runs,
};

use nalgebra::Vector3;

use super::config::EndPaddingSetting;
use super::error::{PipelineError, Stage};

/// What a [`lowpass`] filters: smooth motion or loads that may step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    /// Marker positions, joint coordinates: the trend extension continues the local
    /// parabola, so end accelerations are not pulled to zero.
    Motion,
    /// Plate forces and moments: a straight-line trend, because a load may step (a
    /// heel strike) inside the fitted window, where a parabola would overshoot.
    Load,
}

/// 2nd-order Butterworth applied forward and backward, −3 dB at `cutoff_hz` after both
/// passes (Winter), at `rate_hz`. With [`EndPaddingSetting::Trend`] each run is
/// extended by reflection about a local trend fitted to one cut-off period
/// (`rate/cutoff` samples) at each end, continued by its tangent line to two periods
/// (at least SciPy's `padlen`): a parabola for [`Signal::Motion`] (a line when the
/// period is shorter than 8 samples, where a parabola would follow the noise), a line
/// for [`Signal::Load`].
pub fn lowpass(
    cutoff_hz: f64,
    rate_hz: f64,
    padding: EndPaddingSetting,
    signal: Signal,
) -> Result<Butterworth, SignalError> {
    let f = Butterworth::new(
        ButterworthSpec::lowpass(2, cutoff_hz).zero_phase_3db(),
        rate_hz,
    )?;
    Ok(match padding {
        EndPaddingSetting::Odd => f,
        EndPaddingSetting::Trend => {
            let degree = match signal {
                Signal::Motion => 2,
                Signal::Load => 1,
            };
            f.with_padding(EndPadding::trend_for_cutoff(degree, cutoff_hz, rate_hz))
        }
    })
}

/// What [`gcv_smooth_targets`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct GcvOutcome {
    /// Median over the fitted runs of the spline's equivalent cut-off (Hz: where its
    /// interior gain is ½, like a 2nd-order Butterworth applied forward and backward).
    pub median_cutoff_hz: f64,
    /// Smallest and largest equivalent cut-off (Hz).
    pub cutoff_range_hz: (f64, f64),
    /// Runs fitted.
    pub runs: usize,
    /// Samples dropped (NaN) because their run between gaps was shorter than 5.
    pub dropped_samples: usize,
}

/// Smooth every marker coordinate of `t` in place with the natural cubic smoothing
/// spline whose λ minimises the GCV score (Woltring 1986; `signal::SmoothingSpline`),
/// each run between gaps on its own. A coordinate that holds still gets a heavy
/// smoothing, a fast one a light one, and noise-free data come back (almost)
/// unchanged: the band follows the data instead of one cut-off for all. Runs shorter
/// than 5 samples become gaps. The coordinates are shared between two threads (each
/// with its own spline workspace). `positions` is `frame * names.len() + marker` (m,
/// NaN for gaps, as in `MarkerTargets::positions`), sampled at `rate_hz`;
/// `names` and `file` name errors.
pub fn gcv_smooth_targets(
    positions_mut: &mut [Vector3<f64>],
    names: &[String],
    rate_hz: f64,
    file: &str,
) -> Result<GcvOutcome, PipelineError> {
    let m = names.len();
    let n = positions_mut.len().checked_div(m).unwrap_or(0);
    let channels = 3 * m;
    let positions = &*positions_mut;
    let rate = rate_hz;
    // One thread's share: channels c ≡ part (mod 2); returns (channel, smoothed series)
    // and the fitted runs' equivalent cut-offs.
    type Share = (Vec<(usize, Vec<f64>)>, Vec<f64>, usize);
    let work = |part: usize| -> Result<Share, PipelineError> {
        let mut spline = SmoothingSpline::new(rate)
            .map_err(|e| PipelineError::trial(file, Stage::Ik, format!("GCV spline: {e}")))?;
        let (mut x, mut d1, mut d2) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut out, mut cutoffs, mut dropped) = (Vec::new(), Vec::new(), 0);
        for c in (part..channels).step_by(2) {
            let (i, a) = (c / 3, c % 3);
            for k in 0..n {
                x[k] = positions[k * m + i][a];
            }
            let mut s = vec![f64::NAN; n];
            for r in finite_runs(&x) {
                if r.len() < 5 {
                    dropped += r.len();
                    continue;
                }
                let fit = spline
                    .smooth_into(
                        &x[r.clone()],
                        SplineSmoothing::Gcv,
                        &mut s[r.clone()],
                        &mut d1[r.clone()],
                        &mut d2[r],
                    )
                    .map_err(|e| {
                        PipelineError::trial(
                            file,
                            Stage::Ik,
                            format!("GCV spline of marker {}: {e}", names[i]),
                        )
                    })?;
                cutoffs.push(fit.cutoff_hz);
            }
            out.push((c, s));
        }
        Ok((out, cutoffs, dropped))
    };
    let (a, b) = std::thread::scope(|sc| {
        let other = sc.spawn(|| work(1));
        let mine = work(0);
        (mine, other.join().expect("the GCV thread does not panic"))
    });
    let (mut cutoffs, mut dropped) = (Vec::new(), 0);
    for share in [a?, b?] {
        for (c, s) in share.0 {
            let (i, ax) = (c / 3, c % 3);
            for (k, v) in s.into_iter().enumerate() {
                positions_mut[k * m + i][ax] = v;
            }
        }
        cutoffs.extend(share.1);
        dropped += share.2;
    }
    cutoffs.sort_by(f64::total_cmp);
    let median = cutoffs.get(cutoffs.len() / 2).copied().unwrap_or(f64::NAN);
    Ok(GcvOutcome {
        median_cutoff_hz: median,
        cutoff_range_hz: (
            cutoffs.first().copied().unwrap_or(f64::NAN),
            cutoffs.last().copied().unwrap_or(f64::NAN),
        ),
        runs: cutoffs.len(),
        dropped_samples: dropped,
    })
}

/// The `marker_cutoff_rule` text of a GCV run (summary and provenance).
pub fn gcv_rule(g: &GcvOutcome) -> String {
    format!(
        "GCV smoothing spline per coordinate: equivalent cut-off median {:.2} Hz (range {:.2}–{:.2} Hz over {} runs)",
        g.median_cutoff_hz, g.cutoff_range_hz.0, g.cutoff_range_hz.1, g.runs
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Uniform noise of standard deviation `sd` from a xorshift64 stream.
    struct Noise(u64);
    impl Noise {
        fn next(&mut self, sd: f64) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            let u = (self.0 >> 11) as f64 / (1u64 << 53) as f64;
            sd * 3f64.sqrt() * (2.0 * u - 1.0)
        }
    }

    /// Positions of a moving and a still marker (1 mm noise, a 5-frame gap and a
    /// 3-frame island), 400 frames at 100 Hz, and the truth.
    fn targets() -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
        let (n, fs) = (400, 100.0);
        let mut rng = Noise(0x9E37_79B9_7F4A_7C15);
        let mut truth = Vec::new();
        let mut positions = Vec::new();
        for k in 0..n {
            let t = k as f64 / fs;
            let moving = Vector3::new(0.2 * (std::f64::consts::TAU * t).sin(), 0.1, 0.9);
            let still = Vector3::new(0.3, -0.1, 1.2);
            for p in [moving, still] {
                truth.push(p);
                let mut q = p + Vector3::new(rng.next(1e-3), rng.next(1e-3), rng.next(1e-3));
                if (100..105).contains(&k) || k == 108 {
                    q = Vector3::repeat(f64::NAN);
                }
                positions.push(q);
            }
        }
        (positions, truth)
    }

    #[test]
    fn gcv_targets_remove_noise_keep_the_movement_and_respect_gaps() {
        let (mut positions, truth) = targets();
        let names = ["A".to_string(), "B".to_string()];
        let g = gcv_smooth_targets(&mut positions, &names, 100.0, "test").unwrap();
        // Frames 105–107 are a 3-frame island between gaps: dropped in all 6 channels.
        assert_eq!(g.dropped_samples, 6 * 3);
        assert_eq!(g.runs, 6 * 2);
        let (mut se_moving, mut se_still, mut count) = (0.0, 0.0, 0);
        for k in 0..400 {
            for i in 0..2 {
                let p = positions[k * 2 + i];
                if (100..109).contains(&k) {
                    assert!(p.iter().all(|v| v.is_nan()), "frame {k}: gap or island");
                    continue;
                }
                let e = (p - truth[k * 2 + i]).norm_squared() / 3.0;
                if i == 0 {
                    se_moving += e;
                } else {
                    se_still += e;
                }
                count += usize::from(i == 0);
            }
        }
        let (rms_moving, rms_still) = (
            (se_moving / count as f64).sqrt(),
            (se_still / count as f64).sqrt(),
        );
        // 1 mm noise per coordinate: GCV keeps a 1 Hz, 200 mm movement while removing
        // most of it, and smooths the still marker hardest.
        assert!(rms_moving < 0.5e-3, "moving marker: {rms_moving:e} m");
        assert!(rms_still < 0.3e-3, "still marker: {rms_still:e} m");
        // The still coordinates get (almost) straight lines, the moving x a band above 1 Hz.
        assert!(
            g.cutoff_range_hz.0 < 0.5 && g.cutoff_range_hz.1 > 1.0,
            "{g:?}"
        );
    }
}
