//! Signal processing for kinematic data: zero-phase Butterworth filtering, finite
//! differences, cut-off selection and a GCV smoothing spline.
//!
//! This module knows no physics and touches no files. Everything works on slices
//! (`&[f64]`, one channel, uniformly sampled at `fs` Hz) or on the columns of a
//! nalgebra `DMatrix<f64>` (one column per channel, one row per frame). Objects that
//! need coefficients or scratch memory are built once and reused for every channel.
//!
//! Tour:
//! * [`Butterworth`] — an N-th order low- or high-pass Butterworth filter designed with
//!   `sci-rs` (`butter(N, fc, output='sos')`, bit-compatible with SciPy) and applied
//!   forward and backward ([`Butterworth::filtfilt_into`], SciPy's `sosfiltfilt` with
//!   odd padding). [`CutoffConvention::ZeroPhase3dB`] applies Winter's correction so
//!   that the *forward-backward* response is −3 dB at the requested cut-off. NaN gaps
//!   are filtered run by run ([`ShortRunPolicy`]), NaN is never smeared.
//! * [`first_derivative_into`], [`second_derivative_into`] — central differences,
//!   second-order one-sided formulas at the ends and at gap edges.
//! * [`residual_analysis`] — Winter's residual analysis: residual RMS against cut-off,
//!   straight-line fit of the noise region, intercept → cut-off.
//! * [`level_span`] — the stretch of a signal above a level around a peak, ends
//!   interpolated between samples, short dips bridged (movement start and end from a
//!   speed threshold).
//! * [`complementary_velocity`] — a measured velocity below a crossover, the integral
//!   of a force-derived acceleration above it (COM speed from markers and plates).
//! * [`SmoothingSpline`] — a natural cubic smoothing spline (Reinsch form, banded
//!   LDLᵀ solve, Hutchinson–de Hoog trace), smoothing chosen by generalised
//!   cross-validation (Woltring's GCVSPL criterion), a given λ, or an equivalent cut-off;
//!   returns values and first and second derivatives (gap-aware variant
//!   [`SmoothingSpline::smooth_gaps_into`]).
//!
//! Units: sampling rate and cut-offs in Hz, derivatives per second. See
//! `docs/methods/signal.md` for the equations and the recommended defaults.
//!
//! ```
//! use biodyn::signal::{
//!     Butterworth, ButterworthSpec, FilterWorkspace, ShortRunPolicy, first_derivative_into,
//! };
//! let fs = 100.0;
//! // "4th-order zero-lag Butterworth at 6 Hz": order 2 per pass, −3 dB of the double pass at 6 Hz.
//! let filter = Butterworth::new(ButterworthSpec::lowpass(2, 6.0).zero_phase_3db(), fs)?;
//! let mut ws = FilterWorkspace::with_capacity(&filter, 500);
//! let (mut smooth, mut vel) = (vec![0.0; 500], vec![0.0; 500]);
//! for channel in 0..3 {
//!     let mut x: Vec<f64> = (0..500).map(|i| (0.02 * i as f64 + channel as f64).sin()).collect();
//!     x[200..210].fill(f64::NAN); // a marker gap: filtered run by run, NaN stays NaN
//!     let report = filter.filtfilt_gaps_into(&x, &mut smooth, &mut ws, ShortRunPolicy::Error)?;
//!     assert_eq!(report.filtered_runs, 2);
//!     first_derivative_into(&smooth, 1.0 / fs, &mut vel)?;
//!     assert!(vel[205].is_nan() && vel[100].is_finite());
//! }
//! # Ok::<(), biodyn::signal::SignalError>(())
//! ```

mod butterworth;
mod derivative;
mod fusion;
mod level_span;
mod residual;
mod runs;
mod spline;

pub use butterworth::{
    Butterworth, ButterworthSpec, CutoffConvention, EndPadding, FilterKind, FilterReport,
    FilterWorkspace, ShortRunPolicy, zero_phase_correction_factor, zero_phase_design_cutoff,
};
pub use derivative::{
    first_derivative, first_derivative_columns, first_derivative_into, second_derivative,
    second_derivative_columns, second_derivative_into,
};
pub use fusion::complementary_velocity;
pub use level_span::{LevelSpan, climb_to_peak, level_span};
pub use residual::{ResidualAnalysis, ResidualConfig, residual_analysis};
pub use runs::finite_runs;
pub use spline::{SmoothingSpline, SplineFit, SplineSmoothing, spline_lambda_for_cutoff};

/// Errors of the signal module. Messages name the offending quantity and value.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SignalError {
    /// The sampling rate is not a finite positive number.
    #[error("sampling rate must be finite and > 0 Hz, got {fs}")]
    BadSampleRate { fs: f64 },
    /// The filter order is outside the supported range.
    #[error("Butterworth order must be between 1 and {max} (per pass), got {order}")]
    BadOrder { order: usize, max: usize },
    /// The cut-off is not finite and positive.
    #[error("cut-off must be finite and > 0 Hz, got {cutoff_hz}")]
    BadCutoff { cutoff_hz: f64 },
    /// The cut-off (possibly after Winter's correction) is at or above Nyquist.
    #[error(
        "cut-off {cutoff_hz} Hz (design cut-off {design_cutoff_hz} Hz) must be below the Nyquist \
         frequency {nyquist_hz} Hz (sampling rate {fs} Hz)"
    )]
    CutoffAboveNyquist {
        cutoff_hz: f64,
        design_cutoff_hz: f64,
        nyquist_hz: f64,
        fs: f64,
    },
    /// A signal (or a contiguous run of finite samples between gaps) is too short.
    #[error(
        "{what}: {len} samples starting at sample {start} is too short, at least {min} are needed"
    )]
    TooShort {
        what: &'static str,
        start: usize,
        len: usize,
        min: usize,
    },
    /// Input and output lengths differ.
    #[error("{what}: output has {out} samples but the input has {input}")]
    LengthMismatch {
        what: &'static str,
        input: usize,
        out: usize,
    },
    /// A sample is NaN or infinite where the method needs finite data.
    #[error("{what}: sample {index} is not finite ({value})")]
    NonFinite {
        what: &'static str,
        index: usize,
        value: f64,
    },
    /// A configuration value is invalid.
    #[error("{what}: {message}")]
    BadConfig { what: &'static str, message: String },
}

pub(crate) fn check_fs(fs: f64) -> Result<(), SignalError> {
    if fs.is_finite() && fs > 0.0 {
        Ok(())
    } else {
        Err(SignalError::BadSampleRate { fs })
    }
}
