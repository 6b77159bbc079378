//! Complementary fusion of a measured velocity with an integrated acceleration.
//!
//! A velocity differentiated from positions (markers → COM) is right at low
//! frequencies and noisy at high ones; the integral of an acceleration known from
//! forces (`a = ΣF/m + g`, force plates) is right at high frequencies and drifts at
//! low ones (any force bias or mass error integrates to a ramp). Their complementary
//! combination with a crossover `f_c`
//!
//! ```text
//! I(t) = ∫₀ᵗ a dτ                     (trapezoid rule)
//! v    = I + LP_fc(v_meas − I)         (= LP_fc(v_meas) + HP_fc(I))
//! ```
//!
//! keeps the measured velocity below `f_c` and the integrated acceleration above it.
//! A constant bias of `a` makes `v_meas − I` a ramp, which the zero-phase low-pass
//! (2nd order per pass, Winter-corrected, trend end extension) passes unchanged, so
//! it cancels exactly.

use super::{Butterworth, ButterworthSpec, EndPadding, SignalError};

/// The complementary velocity `I + LP_fc(v_meas − I)` of one channel, `I` the
/// trapezoid integral of `accel` (units of `v_meas` per second), sampled at `fs` Hz,
/// crossover `crossover_hz`. Every sample of both inputs must be finite (the integral
/// cannot cross a gap).
pub fn complementary_velocity(
    v_meas: &[f64],
    accel: &[f64],
    fs: f64,
    crossover_hz: f64,
) -> Result<Vec<f64>, SignalError> {
    let n = v_meas.len();
    if accel.len() != n {
        return Err(SignalError::LengthMismatch {
            what: "complementary velocity (acceleration)",
            input: n,
            out: accel.len(),
        });
    }
    for (what, x) in [
        ("complementary velocity (velocity)", v_meas),
        ("complementary velocity (acceleration)", accel),
    ] {
        if let Some(index) = x.iter().position(|v| !v.is_finite()) {
            return Err(SignalError::NonFinite {
                what,
                index,
                value: x[index],
            });
        }
    }
    let lp = Butterworth::new(
        ButterworthSpec::lowpass(2, crossover_hz).zero_phase_3db(),
        fs,
    )?
    // A line through each end: a ramp (constant bias) passes unchanged.
    .with_padding(EndPadding::trend_for_cutoff(1, crossover_hz, fs));
    let dt = 1.0 / fs;
    let mut integral = vec![0.0; n];
    for k in 1..n {
        integral[k] = integral[k - 1] + 0.5 * dt * (accel[k - 1] + accel[k]);
    }
    let diff: Vec<f64> = v_meas.iter().zip(&integral).map(|(v, i)| v - i).collect();
    let low = lp.filtfilt(&diff)?;
    Ok(integral.iter().zip(&low).map(|(i, l)| i + l).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A velocity with broadband noise and an acceleration with a bias: the fusion
    /// recovers the true velocity far better than the noisy one, and the bias cancels.
    #[test]
    fn fusion_removes_high_frequency_noise_and_a_constant_bias() {
        let fs = 100.0;
        let n = 600;
        let t: Vec<f64> = (0..n).map(|k| k as f64 / fs).collect();
        let w = 2.0 * std::f64::consts::PI * 0.4;
        let v_true: Vec<f64> = t.iter().map(|&x| 0.3 * (w * x).sin()).collect();
        let bias = 0.2; // m/s²
        let accel: Vec<f64> = t.iter().map(|&x| 0.3 * w * (w * x).cos() + bias).collect();
        // Noise like that of a 4 Hz-filtered marker velocity: 2.5 and 3.5 Hz.
        let noise: Vec<f64> = t
            .iter()
            .map(|&x| {
                let f = |hz: f64, ph: f64| (2.0 * std::f64::consts::PI * hz * x + ph).sin();
                0.01 * (f(2.5, 0.3) + f(3.5, 1.1))
            })
            .collect();
        let v_meas: Vec<f64> = v_true.iter().zip(&noise).map(|(v, e)| v + e).collect();
        let fused = complementary_velocity(&v_meas, &accel, fs, 1.0).unwrap();
        let rms = |a: &[f64]| {
            (a.iter()
                .zip(&v_true)
                .map(|(x, y)| (x - y).powi(2))
                .sum::<f64>()
                / n as f64)
                .sqrt()
        };
        let (before, after) = (rms(&v_meas), rms(&fused));
        assert!(after < 0.15 * before, "RMS error {before} → {after}");
        // Exact data in, exact data out (up to the integration rule).
        let exact = complementary_velocity(&v_true, &accel, fs, 1.0).unwrap();
        assert!(rms(&exact) < 2e-4, "{}", rms(&exact));
    }

    #[test]
    fn gaps_and_length_mismatch_are_errors() {
        let v = vec![0.0; 50];
        let mut a = vec![0.0; 50];
        a[10] = f64::NAN;
        assert!(matches!(
            complementary_velocity(&v, &a, 100.0, 1.0),
            Err(SignalError::NonFinite { index: 10, .. })
        ));
        assert!(matches!(
            complementary_velocity(&v, &a[..40], 100.0, 1.0),
            Err(SignalError::LengthMismatch { .. })
        ));
    }
}
