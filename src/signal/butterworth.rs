//! Butterworth design (via `sci-rs`) and zero-phase forward-backward filtering.

use nalgebra::DMatrix;
use sci_rs::signal::filter::design::{DigitalFilter, FilterBandType, FilterOutputType, butter_dyn};

use super::{SignalError, check_fs, finite_runs};

/// Highest supported order of one pass.
const MAX_ORDER: usize = 12;

/// Low-pass or high-pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FilterKind {
    /// Keep frequencies below the cut-off.
    #[default]
    LowPass,
    /// Keep frequencies above the cut-off.
    HighPass,
}

/// What the cut-off frequency of a [`ButterworthSpec`] means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CutoffConvention {
    /// SciPy's convention: the cut-off is that of *one* pass, `|H(fc)|² = 1/2`
    /// (−3 dB per pass). After the forward and the backward pass the amplitude gain at
    /// the cut-off is `|H(fc)|² = 0.5` (−6 dB). `butter(N, fc)` + `sosfiltfilt` exactly.
    #[default]
    PerPass,
    /// Winter's correction for the double pass: the design cut-off is moved so that
    /// the *forward-backward* amplitude gain is `1/√2` (−3 dB) at the requested cut-off.
    /// For a 2nd-order design and fc ≪ fs this is the familiar `fc / 0.802`; biodyn uses
    /// the exact bilinear-transform form, see [`zero_phase_design_cutoff`].
    ZeroPhase3dB,
}

/// A Butterworth filter request: order of one pass, cut-off in Hz, kind, convention.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ButterworthSpec {
    /// Order N of one pass (SciPy's `N`). The zero-phase result has order 2N:
    /// the classic biomechanics "4th-order zero-lag Butterworth" is `order = 2`.
    pub order: usize,
    /// Cut-off frequency (Hz), meaning given by `convention`.
    pub cutoff_hz: f64,
    /// Low- or high-pass.
    pub kind: FilterKind,
    /// Meaning of `cutoff_hz`.
    pub convention: CutoffConvention,
}

impl ButterworthSpec {
    /// Low-pass, SciPy convention (cut-off of one pass).
    pub fn lowpass(order: usize, cutoff_hz: f64) -> Self {
        Self {
            order,
            cutoff_hz,
            kind: FilterKind::LowPass,
            convention: CutoffConvention::PerPass,
        }
    }

    /// High-pass, SciPy convention (cut-off of one pass).
    pub fn highpass(order: usize, cutoff_hz: f64) -> Self {
        Self {
            order,
            cutoff_hz,
            kind: FilterKind::HighPass,
            convention: CutoffConvention::PerPass,
        }
    }

    /// The same filter with Winter's −3 dB zero-phase convention.
    pub fn zero_phase_3db(mut self) -> Self {
        self.convention = CutoffConvention::ZeroPhase3dB;
        self
    }
}

/// What to do with a run of finite samples (between NaN gaps, or the whole signal)
/// that is not longer than the filter's padding (SciPy refuses those too).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ShortRunPolicy {
    /// Return [`SignalError::TooShort`] naming the run (the default).
    #[default]
    Error,
    /// Copy the run unfiltered and count it in the [`FilterReport`].
    KeepRaw,
    /// Replace the run by NaN (it becomes part of the gap) and count it in the report.
    SetNan,
}

/// What a gap-aware filtering call did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FilterReport {
    /// Contiguous runs of finite samples found.
    pub runs: usize,
    /// Runs that were filtered.
    pub filtered_runs: usize,
    /// Runs too short to filter (left raw or set to NaN, per the policy).
    pub short_runs: usize,
    /// Samples in those short runs.
    pub short_samples: usize,
    /// Non-finite input samples (passed through as NaN).
    pub nan_samples: usize,
}

/// How a run of samples is extended at each end before the forward-backward pass.
///
/// The extension decides what the filter "sees" beyond the data and therefore the
/// filtered values, rates and accelerations near the ends.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum EndPadding {
    /// SciPy's `sosfiltfilt` default: point reflection `2·x[0] − x[k]` about the end
    /// sample over `padlen` samples. The end sample's own noise offsets the whole
    /// extension (a step of twice the noise), and the reflection turns the local
    /// curvature over, so filtered accelerations are pulled towards zero at the ends.
    #[default]
    Odd,
    /// Reflection about a local least-squares trend: a polynomial `P` of `degree`
    /// (0–2) fitted to the `window` samples at each end, the extension
    /// `P(−k) + (P(k) − x[k])` (the trend continued, the residuals point-reflected)
    /// for `k ≤ window`, then the tangent line of `P` at `−window`, over `len` samples
    /// (at least `padlen`, at most the run length − 1). The pivot's noise falls with
    /// √window and, with `degree = 2`, the local acceleration carries on through the
    /// end instead of being reflected to zero.
    Trend {
        /// Degree of the local trend (0 constant, 1 line, 2 parabola).
        degree: usize,
        /// Samples fitted at each end.
        window: usize,
        /// Samples of extension at each end.
        len: usize,
    },
}

impl EndPadding {
    /// The trend extension sized to a cut-off: the trend fitted to one cut-off period
    /// (`rate/cutoff` samples) at each end and the extension two periods long. A
    /// parabola (`degree` 2) becomes a line when the period is shorter than 8 samples,
    /// where it would follow the noise.
    pub fn trend_for_cutoff(degree: usize, cutoff_hz: f64, rate_hz: f64) -> EndPadding {
        let window = (rate_hz / cutoff_hz).round().max(1.0) as usize;
        EndPadding::Trend {
            degree: if window >= 8 {
                degree.min(2)
            } else {
                degree.min(1)
            },
            window,
            len: 2 * window,
        }
    }
}

/// Scratch memory for filtering, reusable across channels and filters. It grows to the
/// longest (run + 2·padding) seen and is never shrunk.
#[derive(Debug, Clone, Default)]
pub struct FilterWorkspace {
    ext: Vec<f64>,
    input: Vec<f64>,
}

impl FilterWorkspace {
    /// Empty workspace.
    pub fn new() -> Self {
        Self::default()
    }

    /// Workspace preallocated for signals of up to `n` samples with `filter`.
    pub fn with_capacity(filter: &Butterworth, n: usize) -> Self {
        Self {
            ext: Vec::with_capacity(n + 2 * filter.pad_for(n.max(filter.padlen() + 1))),
            input: Vec::with_capacity(n),
        }
    }
}

/// One second-order section `[b0, b1, b2, 1, a1, a2]` with its steady-state initial
/// conditions for a unit step (SciPy's `sosfilt_zi`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Section {
    b: [f64; 3],
    a: [f64; 3],
    zi: [f64; 2],
}

/// A designed Butterworth filter, applied forward and backward (zero phase).
///
/// Immutable once built (`Send + Sync`); scratch lives in a [`FilterWorkspace`].
#[derive(Debug, Clone, PartialEq)]
pub struct Butterworth {
    spec: ButterworthSpec,
    fs: f64,
    design_cutoff_hz: f64,
    sections: Vec<Section>,
    padlen: usize,
    padding: EndPadding,
}

/// Winter's correction factor `C = (2^(1/2) − 1)^(1/(2N))` for a forward-backward
/// Butterworth of order N per pass (0.802 for N = 2, 0.896 for N = 4).
pub fn zero_phase_correction_factor(order: usize) -> f64 {
    (std::f64::consts::SQRT_2 - 1.0).powf(1.0 / (2.0 * order as f64))
}

/// The cut-off to *design* with so that the forward-backward response has amplitude
/// `1/√2` at `cutoff_hz` (exact for the bilinear-transform Butterworth):
///
/// low-pass `fd = fs/π · atan(tan(π fc/fs) / C)`, high-pass `fd = fs/π · atan(tan(π fc/fs) · C)`,
/// with `C` = [`zero_phase_correction_factor`]. For fc ≪ fs the low-pass case is `fc / C`.
pub fn zero_phase_design_cutoff(order: usize, cutoff_hz: f64, fs: f64, kind: FilterKind) -> f64 {
    let c = zero_phase_correction_factor(order);
    let w = (std::f64::consts::PI * cutoff_hz / fs).tan();
    let wd = match kind {
        FilterKind::LowPass => w / c,
        FilterKind::HighPass => w * c,
    };
    fs / std::f64::consts::PI * wd.atan()
}

impl Butterworth {
    /// Design the filter for sampling rate `fs` (Hz). Validates the order, the cut-off
    /// (finite, > 0, and below Nyquist, also after Winter's correction) and the rate.
    pub fn new(spec: ButterworthSpec, fs: f64) -> Result<Self, SignalError> {
        check_fs(fs)?;
        if spec.order == 0 || spec.order > MAX_ORDER {
            return Err(SignalError::BadOrder {
                order: spec.order,
                max: MAX_ORDER,
            });
        }
        if !(spec.cutoff_hz.is_finite() && spec.cutoff_hz > 0.0) {
            return Err(SignalError::BadCutoff {
                cutoff_hz: spec.cutoff_hz,
            });
        }
        let nyquist_hz = 0.5 * fs;
        let above = |design_cutoff_hz: f64| SignalError::CutoffAboveNyquist {
            cutoff_hz: spec.cutoff_hz,
            design_cutoff_hz,
            nyquist_hz,
            fs,
        };
        if spec.cutoff_hz >= nyquist_hz {
            return Err(above(spec.cutoff_hz));
        }
        let design_cutoff_hz = match spec.convention {
            CutoffConvention::PerPass => spec.cutoff_hz,
            CutoffConvention::ZeroPhase3dB => {
                zero_phase_design_cutoff(spec.order, spec.cutoff_hz, fs, spec.kind)
            }
        };
        // sci-rs (like SciPy) needs 0 < Wn < 1 strictly; keep a hair of margin so that the
        // bilinear pre-warp tan(π fd / fs) stays finite.
        if !(design_cutoff_hz > 0.0 && design_cutoff_hz < nyquist_hz * (1.0 - 1e-9)) {
            return Err(above(design_cutoff_hz));
        }
        let band = match spec.kind {
            FilterKind::LowPass => FilterBandType::Lowpass,
            FilterKind::HighPass => FilterBandType::Highpass,
        };
        let designed = butter_dyn::<f64>(
            spec.order,
            vec![design_cutoff_hz],
            Some(band),
            Some(false),
            Some(FilterOutputType::Sos),
            Some(fs),
        );
        let DigitalFilter::Sos(sos) = designed else {
            unreachable!("butter_dyn was asked for second-order sections")
        };
        let mut sections: Vec<Section> = sos
            .sos
            .iter()
            .map(|s| {
                // sci-rs returns a0 = 1 (as SciPy); normalise anyway.
                let a0 = s.a[0];
                Section {
                    b: [s.b[0] / a0, s.b[1] / a0, s.b[2] / a0],
                    a: [1.0, s.a[1] / a0, s.a[2] / a0],
                    zi: [0.0; 2],
                }
            })
            .collect();
        // SciPy's sosfilt_zi: each section's lfilter_zi (steady state of a unit step),
        // scaled by the DC gain of the sections before it. For a biquad in transposed
        // direct form II with a0 = 1 and DC gain G = Σb / Σa the steady state is
        // z1 = b2 − a2·G, z0 = b1 − a1·G + z1.
        let mut scale = 1.0;
        for s in &mut sections {
            let g = (s.b[0] + s.b[1] + s.b[2]) / (s.a[0] + s.a[1] + s.a[2]);
            let z1 = s.b[2] - s.a[2] * g;
            let z0 = s.b[1] - s.a[1] * g + z1;
            s.zi = [scale * z0, scale * z1];
            scale *= g;
        }
        // SciPy's default padlen for sosfiltfilt.
        let nsec = sections.len();
        let bz = sections.iter().filter(|s| s.b[2] == 0.0).count();
        let az = sections.iter().filter(|s| s.a[2] == 0.0).count();
        let padlen = 3 * (2 * nsec + 1 - bz.min(az));
        Ok(Self {
            spec,
            fs,
            design_cutoff_hz,
            sections,
            padlen,
            padding: EndPadding::Odd,
        })
    }

    /// The same filter with another end extension (see [`EndPadding`]). Degrees
    /// above 2 are clamped to 2; a zero window to 1.
    pub fn with_padding(mut self, padding: EndPadding) -> Self {
        self.padding = match padding {
            EndPadding::Odd => EndPadding::Odd,
            EndPadding::Trend {
                degree,
                window,
                len,
            } => EndPadding::Trend {
                degree: degree.min(2),
                window: window.max(1),
                len: len.max(self.padlen),
            },
        };
        self
    }

    /// How runs are extended at their ends.
    pub fn padding(&self) -> EndPadding {
        self.padding
    }

    /// Samples of extension at each end of a run of `n > padlen` samples.
    fn pad_for(&self, n: usize) -> usize {
        match self.padding {
            EndPadding::Odd => self.padlen,
            EndPadding::Trend { len, .. } => len.min(n - 1),
        }
    }

    /// The request this filter was built from.
    pub fn spec(&self) -> &ButterworthSpec {
        &self.spec
    }

    /// Sampling rate (Hz).
    pub fn fs(&self) -> f64 {
        self.fs
    }

    /// The cut-off the sections were designed with (Hz): `spec.cutoff_hz` for
    /// [`CutoffConvention::PerPass`], Winter-corrected for
    /// [`CutoffConvention::ZeroPhase3dB`].
    pub fn design_cutoff_hz(&self) -> f64 {
        self.design_cutoff_hz
    }

    /// Odd-extension length at each end (SciPy's default `padlen`). A run must have
    /// more than this many samples to be filtered.
    pub fn padlen(&self) -> usize {
        self.padlen
    }

    /// Shortest run that can be filtered (`padlen + 1`).
    pub fn min_len(&self) -> usize {
        self.padlen + 1
    }

    /// The second-order sections as rows `[b0, b1, b2, a0, a1, a2]` (SciPy's `sos`).
    pub fn sos(&self) -> Vec<[f64; 6]> {
        self.sections
            .iter()
            .map(|s| [s.b[0], s.b[1], s.b[2], s.a[0], s.a[1], s.a[2]])
            .collect()
    }

    /// Complex frequency response `H(e^{jω})` of one pass at `f_hz`, as (re, im).
    pub fn response(&self, f_hz: f64) -> (f64, f64) {
        let w = 2.0 * std::f64::consts::PI * f_hz / self.fs;
        let (mut hr, mut hi) = (1.0, 0.0);
        for s in &self.sections {
            // z^{-1} = e^{-jω}
            let (c1, s1) = (w.cos(), -w.sin());
            let (c2, s2) = ((2.0 * w).cos(), -(2.0 * w).sin());
            let nr = s.b[0] + s.b[1] * c1 + s.b[2] * c2;
            let ni = s.b[1] * s1 + s.b[2] * s2;
            let dr = s.a[0] + s.a[1] * c1 + s.a[2] * c2;
            let di = s.a[1] * s1 + s.a[2] * s2;
            let d2 = dr * dr + di * di;
            let qr = (nr * dr + ni * di) / d2;
            let qi = (ni * dr - nr * di) / d2;
            let (r, i) = (hr * qr - hi * qi, hr * qi + hi * qr);
            hr = r;
            hi = i;
        }
        (hr, hi)
    }

    /// Amplitude gain of the zero-phase (forward-backward) filter at `f_hz`: `|H|²`.
    pub fn zero_phase_gain(&self, f_hz: f64) -> f64 {
        let (r, i) = self.response(f_hz);
        r * r + i * i
    }

    /// Zero-phase filter of one all-finite signal: with [`EndPadding::Odd`] (the
    /// default) exactly SciPy's `sosfiltfilt(sos, x)` (odd extension of `padlen`
    /// samples at both ends, initial conditions from `sosfilt_zi`). `x.len()` must exceed [`Self::padlen`]; NaN input
    /// is an error here (use [`Self::filtfilt_gaps_into`] for signals with gaps).
    pub fn filtfilt_into(
        &self,
        x: &[f64],
        out: &mut [f64],
        ws: &mut FilterWorkspace,
    ) -> Result<(), SignalError> {
        check_len("zero-phase filter", x.len(), out.len())?;
        if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SignalError::NonFinite {
                what: "zero-phase filter (use filtfilt_gaps_into for gaps)",
                index,
                value,
            });
        }
        if x.len() <= self.padlen {
            return Err(SignalError::TooShort {
                what: "zero-phase filter",
                start: 0,
                len: x.len(),
                min: self.min_len(),
            });
        }
        self.run(x, out, ws);
        Ok(())
    }

    /// Zero-phase filter of a signal that may contain NaN gaps: each contiguous run of
    /// finite samples is filtered on its own (as its own `sosfiltfilt`), non-finite
    /// samples come out as NaN, nothing leaks across a gap. Runs not longer than
    /// [`Self::padlen`] are handled by `policy`.
    pub fn filtfilt_gaps_into(
        &self,
        x: &[f64],
        out: &mut [f64],
        ws: &mut FilterWorkspace,
        policy: ShortRunPolicy,
    ) -> Result<FilterReport, SignalError> {
        check_len("zero-phase filter", x.len(), out.len())?;
        if policy == ShortRunPolicy::Error {
            if let Some(r) = finite_runs(x).find(|r| r.len() <= self.padlen) {
                return Err(SignalError::TooShort {
                    what: "zero-phase filter, run of finite samples between gaps",
                    start: r.start,
                    len: r.len(),
                    min: self.min_len(),
                });
            }
        }
        let mut report = FilterReport::default();
        for (o, v) in out.iter_mut().zip(x) {
            if !v.is_finite() {
                *o = f64::NAN;
                report.nan_samples += 1;
            }
        }
        for r in finite_runs(x) {
            report.runs += 1;
            if r.len() > self.padlen {
                self.run(&x[r.clone()], &mut out[r], ws);
                report.filtered_runs += 1;
            } else {
                report.short_runs += 1;
                report.short_samples += r.len();
                match policy {
                    ShortRunPolicy::KeepRaw => out[r.clone()].copy_from_slice(&x[r]),
                    _ => out[r].fill(f64::NAN),
                }
            }
        }
        Ok(report)
    }

    /// Convenience: allocate and return the zero-phase filtered signal (gap-aware,
    /// short runs are an error).
    pub fn filtfilt(&self, x: &[f64]) -> Result<Vec<f64>, SignalError> {
        let mut out = vec![0.0; x.len()];
        let mut ws = FilterWorkspace::new();
        self.filtfilt_gaps_into(x, &mut out, &mut ws, ShortRunPolicy::Error)?;
        Ok(out)
    }

    /// Filter every column of `m` in place (one channel per column, frames as rows),
    /// gap-aware. Returns the combined report. Columns are contiguous in nalgebra, so
    /// only the workspace is used as scratch.
    pub fn filtfilt_columns_mut(
        &self,
        m: &mut DMatrix<f64>,
        ws: &mut FilterWorkspace,
        policy: ShortRunPolicy,
    ) -> Result<FilterReport, SignalError> {
        let mut total = FilterReport::default();
        for mut col in m.column_iter_mut() {
            let col = col.as_mut_slice();
            // In place: the channel is copied to the workspace's input buffer first.
            let mut input = std::mem::take(&mut ws.input);
            input.clear();
            input.extend_from_slice(col);
            let rep = self.filtfilt_gaps_into(&input, col, ws, policy);
            ws.input = input;
            let rep = rep?;
            total.runs += rep.runs;
            total.filtered_runs += rep.filtered_runs;
            total.short_runs += rep.short_runs;
            total.short_samples += rep.short_samples;
            total.nan_samples += rep.nan_samples;
        }
        Ok(total)
    }

    /// Forward-backward filter of one finite run with `x.len() > padlen`.
    fn run(&self, x: &[f64], out: &mut [f64], ws: &mut FilterWorkspace) {
        let n = x.len();
        let p = self.pad_for(n);
        let ext = &mut ws.ext;
        ext.clear();
        ext.reserve(n + 2 * p);
        match self.padding {
            // Odd extension: 2·x[0] − x[p..1], x, 2·x[n−1] − x[n−2..n−2−p].
            EndPadding::Odd => {
                let (x0, xn) = (x[0], x[n - 1]);
                ext.extend((1..=p).rev().map(|i| 2.0 * x0 - x[i]));
                ext.extend_from_slice(x);
                ext.extend((1..=p).map(|i| 2.0 * xn - x[n - 1 - i]));
            }
            EndPadding::Trend { degree, window, .. } => {
                let w = window.min(n);
                // Trend at the start in k = distance from x[0]; at the end from x[n−1].
                let head = Trend::fit(x[..w].iter().copied(), degree);
                let tail = Trend::fit(x[n - w..].iter().rev().copied(), degree);
                ext.extend((1..=p).rev().map(|k| head.reflect(k, x[k], w)));
                ext.extend_from_slice(x);
                ext.extend((1..=p).map(|k| tail.reflect(k, x[n - 1 - k], w)));
            }
        }

        // Forward pass, initial state zi · ext[0].
        let e0 = ext[0];
        for s in &self.sections {
            let (mut z0, mut z1) = (s.zi[0] * e0, s.zi[1] * e0);
            let [b0, b1, b2] = s.b;
            let (a1, a2) = (s.a[1], s.a[2]);
            for v in ext.iter_mut() {
                let xi = *v;
                let yi = b0 * xi + z0;
                z0 = b1 * xi - a1 * yi + z1;
                z1 = b2 * xi - a2 * yi;
                *v = yi;
            }
        }
        // Backward pass over the reversed sequence, initial state zi · y[last]; done in
        // place from the end, so the result is already back in forward order.
        let el = ext[ext.len() - 1];
        for s in &self.sections {
            let (mut z0, mut z1) = (s.zi[0] * el, s.zi[1] * el);
            let [b0, b1, b2] = s.b;
            let (a1, a2) = (s.a[1], s.a[2]);
            for v in ext.iter_mut().rev() {
                let xi = *v;
                let yi = b0 * xi + z0;
                z0 = b1 * xi - a1 * yi + z1;
                z1 = b2 * xi - a2 * yi;
                *v = yi;
            }
        }
        out.copy_from_slice(&ext[p..p + n]);
    }
}

/// A local polynomial trend `c0 + c1 k + c2 k²` in the distance `k` (samples) from a
/// run's end, fitted by least squares.
#[derive(Debug, Clone, Copy)]
struct Trend([f64; 3]);

impl Trend {
    /// Fit `degree` (0–2) to the samples `y` at k = 0, 1, 2, … (reduced to what the
    /// number of samples supports).
    fn fit(y: impl Iterator<Item = f64> + Clone, degree: usize) -> Trend {
        let n = y.clone().count();
        let d = degree.min(n.saturating_sub(1)).min(2);
        // Normal equations in u = (k − kc)/s, centred and scaled to [−1, 1], so they stay
        // well conditioned for long windows.
        let kc = (n as f64 - 1.0) / 2.0;
        let s = kc.max(1.0);
        let mut ata = nalgebra::Matrix3::<f64>::zeros();
        let mut atb = nalgebra::Vector3::<f64>::zeros();
        for (i, v) in y.enumerate() {
            let u = (i as f64 - kc) / s;
            let basis = [1.0, u, u * u];
            for r in 0..=d {
                atb[r] += basis[r] * v;
                for c in 0..=d {
                    ata[(r, c)] += basis[r] * basis[c];
                }
            }
        }
        for r in d + 1..3 {
            ata[(r, r)] = 1.0;
        }
        let mut b = ata.lu().solve(&atb).unwrap_or_default();
        // Back to powers of k: u = (k − kc)/s.
        b[1] /= s;
        b[2] /= s * s;
        Trend([
            b[0] - b[1] * kc + b[2] * kc * kc,
            b[1] - 2.0 * b[2] * kc,
            b[2],
        ])
    }

    fn at(&self, k: f64) -> f64 {
        self.0[0] + k * (self.0[1] + k * self.0[2])
    }

    /// Extension sample at distance `k` beyond the end, from the data sample at `k`
    /// inside: within the fitted `window`, the trend continued plus the residual
    /// reflected; further out the tangent line of the trend at `−window`, without
    /// residuals (the data there were not fitted, and a parabola extrapolated far
    /// grows quadratically).
    fn reflect(&self, k: usize, x_k: f64, window: usize) -> f64 {
        if k <= window {
            let k = k as f64;
            return self.at(-k) + self.at(k) - x_k;
        }
        let w = window as f64;
        let slope = self.0[1] - 2.0 * self.0[2] * w; // dP/dk at k = −w
        self.at(-w) - slope * (k as f64 - w)
    }
}

pub(crate) fn check_len(what: &'static str, input: usize, out: usize) -> Result<(), SignalError> {
    if input == out {
        Ok(())
    } else {
        Err(SignalError::LengthMismatch { what, input, out })
    }
}
