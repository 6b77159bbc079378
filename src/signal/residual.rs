//! Winter's residual analysis for choosing a low-pass cut-off.
//!
//! For each trial cut-off `fc` on a grid the signal is low-pass filtered (zero phase)
//! and the residual `R(fc) = sqrt(mean((x − x̂_fc)²))` is computed. Above the signal's
//! bandwidth the residual is (almost) only noise and falls roughly linearly with `fc`;
//! a straight line fitted to that noise region, extrapolated to `fc = 0`, has intercept
//! `a`, an estimate of the noise RMS. The chosen cut-off is where the residual curve
//! comes down to `a` (Winter, *Biomechanics and Motor Control of Human Movement*, 4th
//! ed., 2009, §3.4.4.3): at that cut-off the signal distortion let through equals the
//! noise kept out.

use super::{
    Butterworth, ButterworthSpec, CutoffConvention, EndPadding, FilterKind, FilterWorkspace,
    ShortRunPolicy, SignalError, check_fs,
};

/// Grid, fit region and filter used by [`residual_analysis`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResidualConfig {
    /// Order of one pass of the zero-phase Butterworth (default 2, i.e. "4th-order
    /// zero-lag").
    pub order: usize,
    /// Cut-off convention of the trial filters, and so of the result (default
    /// Winter's [`CutoffConvention::ZeroPhase3dB`]).
    pub convention: CutoffConvention,
    /// Lowest trial cut-off (Hz), default 0.5.
    pub f_min_hz: f64,
    /// Highest trial cut-off (Hz); `None` = 0.4·fs.
    pub f_max_hz: Option<f64>,
    /// Grid step (Hz), default 0.25.
    pub step_hz: f64,
    /// Noise region for the straight-line fit, lower end (Hz); `None` = half of the
    /// highest trial cut-off.
    pub fit_from_hz: Option<f64>,
    /// Noise region upper end (Hz); `None` = the highest trial cut-off.
    pub fit_to_hz: Option<f64>,
    /// End extension of the trial filters: `None` = SciPy's odd extension (default);
    /// `Some(degree)` = [`EndPadding::trend_for_cutoff`] of that degree at each trial
    /// cut-off, as the filter that will be applied with the result (otherwise the odd
    /// extension's end distortion adds to the residual at every cut-off).
    pub trend_degree: Option<usize>,
}

impl Default for ResidualConfig {
    fn default() -> Self {
        Self {
            order: 2,
            convention: CutoffConvention::ZeroPhase3dB,
            f_min_hz: 0.5,
            f_max_hz: None,
            step_hz: 0.25,
            fit_from_hz: None,
            fit_to_hz: None,
            trend_degree: None,
        }
    }
}

/// Result of [`residual_analysis`]: the curve, the line and the chosen cut-off.
#[derive(Debug, Clone, PartialEq)]
pub struct ResidualAnalysis {
    /// Trial cut-offs (Hz).
    pub cutoffs_hz: Vec<f64>,
    /// Residual RMS at each trial cut-off (signal units).
    pub residuals: Vec<f64>,
    /// Noise region used for the fit (Hz).
    pub fit_range_hz: (f64, f64),
    /// Slope of the fitted line (units per Hz).
    pub slope: f64,
    /// Intercept `a` of the fitted line at 0 Hz: the noise RMS estimate.
    pub intercept: f64,
    /// The chosen cut-off (Hz), linearly interpolated between grid points.
    pub cutoff_hz: f64,
    /// The filter to apply with that cut-off (same order and convention as the scan).
    pub spec: ButterworthSpec,
}

/// Winter's residual analysis of one channel `x` sampled at `fs` Hz (NaN gaps allowed:
/// runs too short to filter are left out of the residual).
pub fn residual_analysis(
    x: &[f64],
    fs: f64,
    cfg: &ResidualConfig,
) -> Result<ResidualAnalysis, SignalError> {
    check_fs(fs)?;
    let bad = |message: String| SignalError::BadConfig {
        what: "residual analysis",
        message,
    };
    let f_max = cfg.f_max_hz.unwrap_or(0.4 * fs);
    if !(cfg.f_min_hz > 0.0 && f_max > cfg.f_min_hz && cfg.step_hz > 0.0) {
        return Err(bad(format!(
            "need 0 < f_min ({}) < f_max ({}) and step > 0 ({})",
            cfg.f_min_hz, f_max, cfg.step_hz
        )));
    }
    let fit_from = cfg.fit_from_hz.unwrap_or(0.5 * f_max);
    let fit_to = cfg.fit_to_hz.unwrap_or(f_max);
    if fit_to.is_nan() || fit_from.is_nan() || fit_to <= fit_from {
        return Err(bad(format!(
            "noise region {fit_from}..{fit_to} Hz is empty"
        )));
    }
    let nsteps = ((f_max - cfg.f_min_hz) / cfg.step_hz + 1e-9).floor() as usize + 1;
    let cutoffs_hz: Vec<f64> = (0..nsteps)
        .map(|k| cfg.f_min_hz + k as f64 * cfg.step_hz)
        .collect();
    let mut residuals = Vec::with_capacity(nsteps);
    let mut ws = FilterWorkspace::new();
    let mut y = vec![0.0; x.len()];
    let spec_at = |fc: f64| ButterworthSpec {
        order: cfg.order,
        cutoff_hz: fc,
        kind: FilterKind::LowPass,
        convention: cfg.convention,
    };
    for &fc in &cutoffs_hz {
        let mut filter = Butterworth::new(spec_at(fc), fs)?;
        if let Some(d) = cfg.trend_degree {
            filter = filter.with_padding(EndPadding::trend_for_cutoff(d, fc, fs));
        }
        filter.filtfilt_gaps_into(x, &mut y, &mut ws, ShortRunPolicy::SetNan)?;
        let (mut ss, mut n) = (0.0, 0usize);
        for (a, b) in x.iter().zip(&y) {
            if b.is_finite() {
                ss += (a - b) * (a - b);
                n += 1;
            }
        }
        if n == 0 {
            return Err(SignalError::TooShort {
                what: "residual analysis (no run long enough to filter)",
                start: 0,
                len: x.len(),
                min: filter.min_len(),
            });
        }
        residuals.push((ss / n as f64).sqrt());
    }
    // Least-squares line through the noise region.
    let (mut s1, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (&f, &r) in cutoffs_hz.iter().zip(&residuals) {
        if f >= fit_from - 1e-12 && f <= fit_to + 1e-12 {
            s1 += 1.0;
            sx += f;
            sy += r;
            sxx += f * f;
            sxy += f * r;
        }
    }
    if s1 < 2.0 {
        return Err(bad(format!(
            "fewer than 2 trial cut-offs in the noise region {fit_from}..{fit_to} Hz"
        )));
    }
    let det = s1 * sxx - sx * sx;
    let slope = (s1 * sxy - sx * sy) / det;
    let intercept = (sy - slope * sx) / s1;
    // First crossing of the residual curve down to the intercept.
    let k = residuals
        .iter()
        .position(|&r| r <= intercept)
        .ok_or_else(|| {
            bad(format!(
                "the residual never falls to the noise intercept {intercept:.6e} in {}..{} Hz; \
             widen the scan",
                cfg.f_min_hz, f_max
            ))
        })?;
    let cutoff_hz = if k == 0 {
        cutoffs_hz[0]
    } else {
        let (r0, r1) = (residuals[k - 1], residuals[k]);
        let t = if r0 > r1 {
            (r0 - intercept) / (r0 - r1)
        } else {
            1.0
        };
        cutoffs_hz[k - 1] + t * (cutoffs_hz[k] - cutoffs_hz[k - 1])
    };
    Ok(ResidualAnalysis {
        cutoffs_hz,
        residuals,
        fit_range_hz: (fit_from, fit_to),
        slope,
        intercept,
        cutoff_hz,
        spec: spec_at(cutoff_hz),
    })
}
