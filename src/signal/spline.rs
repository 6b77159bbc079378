//! Natural cubic smoothing spline on a uniform grid with generalised cross-validation
//! (the criterion of Woltring's GCVSPL, 1986).
//!
//! The spline `s` minimises `Σᵢ (yᵢ − s(tᵢ))² + λ ∫ s''(t)² dt` (SciPy's
//! `make_smoothing_spline` with unit weights). Reinsch form (Green & Silverman 1994,
//! §2.3): with `g` the values and `γ` the second derivatives at the interior knots,
//! `(R + α QᵀQ) γ = Qᵀ y`, `g = y − α Q γ`, where on a grid of unit spacing `Q` is the
//! second-difference matrix `(1, −2, 1)`, `R` is tridiagonal `(1/6, 2/3, 1/6)` and
//! `α = λ / h³`. The pentadiagonal system is solved by a banded LDLᵀ in O(n).
//!
//! GCV: `V(α) = n · RSS / tr(I − A)²` with `tr(I − A) = α tr((R + αQᵀQ)⁻¹ QᵀQ)`; the
//! needed band of the inverse comes from the LDLᵀ factors by the Hutchinson–de Hoog
//! (1985) recursion, so each evaluation is O(n). `V` is minimised over `log α` by a
//! grid scan followed by Brent's method.
//!
//! Frequency response in the interior (infinite grid), `ω` in rad/sample:
//! `H(ω) = 1 / (1 + α (2 − 2cos ω)² / ((4 + 2cos ω)/6))` ≈ `1 / (1 + α ω⁴)`: the
//! amplitude response of a zero-phase 2nd-order Butterworth applied forward and
//! backward (gain 0.5 at its cut-off). [`SplineSmoothing::Cutoff`] uses this exactly.

use std::cell::RefCell;

use argmin::core::{CostFunction, Error as ArgminError, Executor, State};
use argmin::solver::brent::BrentOpt;

use super::{FilterReport, SignalError, check_fs, finite_runs};

/// How much to smooth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SplineSmoothing {
    /// Choose λ by minimising the GCV criterion (Woltring's GCVSPL mode 2).
    Gcv,
    /// The penalty weight λ of `Σ (y − s)² + λ ∫ s''(t)² dt`, with `t` in seconds
    /// (SciPy's `lam` for `x = t`).
    Lambda(f64),
    /// The frequency (Hz) at which the interior amplitude gain is exactly 0.5, like the
    /// cut-off of a 2nd-order Butterworth applied forward-backward (`PerPass`
    /// convention). For −3 dB at `fc` ask for `fc / 0.802` instead.
    Cutoff(f64),
}

/// What a fit used and found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplineFit {
    /// λ with `t` in seconds.
    pub lambda: f64,
    /// GCV score `n · RSS / tr(I − A)²` at that λ.
    pub gcv: f64,
    /// Residual sum of squares `Σ (y − s)²`.
    pub rss: f64,
    /// Effective degrees of freedom `tr(A)` (n for interpolation, 2 for a straight line).
    pub edf: f64,
    /// Frequency (Hz) at which the interior gain is 0.5 (see [`SplineSmoothing::Cutoff`]).
    pub cutoff_hz: f64,
}

/// Smoothing parameter λ (seconds units) whose interior gain is 0.5 at `cutoff_hz`.
pub fn spline_lambda_for_cutoff(cutoff_hz: f64, fs: f64) -> Result<f64, SignalError> {
    check_fs(fs)?;
    if !(cutoff_hz.is_finite() && cutoff_hz > 0.0) {
        return Err(SignalError::BadCutoff { cutoff_hz });
    }
    if cutoff_hz >= 0.5 * fs {
        return Err(SignalError::CutoffAboveNyquist {
            cutoff_hz,
            design_cutoff_hz: cutoff_hz,
            nyquist_hz: 0.5 * fs,
            fs,
        });
    }
    let w = 2.0 * std::f64::consts::PI * cutoff_hz / fs;
    let c = w.cos();
    let q = 2.0 - 2.0 * c;
    let alpha = ((4.0 + 2.0 * c) / 6.0) / (q * q);
    let h = 1.0 / fs;
    Ok(alpha * h * h * h)
}

/// Half-gain frequency (Hz) of the interior response for `alpha` (sample units).
fn cutoff_of_alpha(alpha: f64, fs: f64) -> f64 {
    // 12α c² − (24α + 1) c + (12α − 2) = 0, root nearest 1.
    let c = (24.0 * alpha + 1.0 - (144.0 * alpha + 1.0).sqrt()) / (24.0 * alpha);
    c.clamp(-1.0, 1.0).acos() * fs / (2.0 * std::f64::consts::PI)
}

/// Natural cubic smoothing spline for uniformly sampled channels. Holds the banded
/// factors and scratch; reuse one per thread for many channels (buffers grow to the
/// longest channel and are then reused without allocating).
#[derive(Debug, Clone)]
pub struct SmoothingSpline {
    fs: f64,
    d: Vec<f64>,
    l1: Vec<f64>,
    l2: Vec<f64>,
    gamma: Vec<f64>,
    g: Vec<f64>,
    s0: Vec<f64>,
    s1: Vec<f64>,
    s2: Vec<f64>,
    /// Per-row `[d, l1, l2, w]` of [`Self::score`]'s forward sweep (one stream).
    rows: Vec<[f64; 4]>,
    /// Score the GCV search with the plain [`Self::evaluate`] instead of the fused
    /// [`Self::score`] (unit tests compare the two paths).
    reference: bool,
}

/// Bounds of the GCV search in log10 α (sample units): from (almost) interpolation to
/// (almost) a straight line.
const LOG_ALPHA_MIN: f64 = -6.0;
const LOG_ALPHA_MAX: f64 = 14.0;
const LOG_ALPHA_STEP: f64 = 1.0;
/// Absolute tolerance (log10 α) of the Brent refinement: λ to ≈ 0.002 %, far below
/// where the GCV curve is flat.
const LOG_ALPHA_TOL: f64 = 1e-5;
/// Brent iterations allowed (it converges superlinearly in ≈ 8–12 on GCV curves).
const BRENT_MAX_ITERS: u64 = 40;

impl SmoothingSpline {
    /// A spline smoother for signals sampled at `fs` Hz.
    pub fn new(fs: f64) -> Result<Self, SignalError> {
        check_fs(fs)?;
        Ok(Self {
            fs,
            d: Vec::new(),
            l1: Vec::new(),
            l2: Vec::new(),
            gamma: Vec::new(),
            g: Vec::new(),
            s0: Vec::new(),
            s1: Vec::new(),
            s2: Vec::new(),
            rows: Vec::new(),
            reference: false,
        })
    }

    /// Sampling rate (Hz).
    pub fn fs(&self) -> f64 {
        self.fs
    }

    /// Smooth `x` (all finite, at least 5 samples) and write the spline's values, first
    /// and second derivatives (per second) at the samples into `s`, `d1`, `d2`.
    pub fn smooth_into(
        &mut self,
        x: &[f64],
        smoothing: SplineSmoothing,
        s: &mut [f64],
        d1: &mut [f64],
        d2: &mut [f64],
    ) -> Result<SplineFit, SignalError> {
        let n = x.len();
        for (what, len) in [
            ("spline values", s.len()),
            ("spline d1", d1.len()),
            ("spline d2", d2.len()),
        ] {
            super::butterworth::check_len(what, n, len)?;
        }
        if n < 5 {
            return Err(SignalError::TooShort {
                what: "smoothing spline",
                start: 0,
                len: n,
                min: 5,
            });
        }
        if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SignalError::NonFinite {
                what: "smoothing spline (split the signal at gaps first)",
                index,
                value,
            });
        }
        let h = 1.0 / self.fs;
        let h3 = h * h * h;
        self.resize(n);
        let alpha = match smoothing {
            SplineSmoothing::Lambda(lam) => {
                if !(lam.is_finite() && lam >= 0.0) {
                    return Err(SignalError::BadConfig {
                        what: "smoothing spline",
                        message: format!("lambda must be finite and >= 0, got {lam}"),
                    });
                }
                lam / h3
            }
            SplineSmoothing::Cutoff(fc) => spline_lambda_for_cutoff(fc, self.fs)? / h3,
            SplineSmoothing::Gcv => self.gcv_search(x),
        };
        let (gcv, rss, tr_ia) = self.evaluate(x, alpha);
        // Values, then derivatives from the piecewise cubic (unit spacing, then scaled).
        s.copy_from_slice(&self.g[..n]);
        let c = |j: usize| -> f64 {
            if j == 0 || j == n - 1 {
                0.0
            } else {
                self.gamma[j - 1]
            }
        };
        let g = &self.g;
        for j in 0..n - 1 {
            d1[j] = ((g[j + 1] - g[j]) - (2.0 * c(j) + c(j + 1)) / 6.0) / h;
        }
        d1[n - 1] = ((g[n - 1] - g[n - 2]) + (c(n - 2) + 2.0 * c(n - 1)) / 6.0) / h;
        for (j, v) in d2.iter_mut().enumerate() {
            *v = c(j) / (h * h);
        }
        Ok(SplineFit {
            lambda: alpha * h3,
            gcv,
            rss,
            edf: n as f64 - tr_ia,
            cutoff_hz: cutoff_of_alpha(alpha, self.fs),
        })
    }

    /// Gap-aware form of [`Self::smooth_into`]: every contiguous run of finite samples
    /// is fitted on its own (with its own GCV choice when `smoothing` is
    /// [`SplineSmoothing::Gcv`]); non-finite samples and runs shorter than 5 samples
    /// come out as NaN in `s`, `d1` and `d2`. The report counts runs as for filtering
    /// (`filtered_runs` = runs fitted, `short_runs` = runs set to NaN).
    pub fn smooth_gaps_into(
        &mut self,
        x: &[f64],
        smoothing: SplineSmoothing,
        s: &mut [f64],
        d1: &mut [f64],
        d2: &mut [f64],
    ) -> Result<FilterReport, SignalError> {
        let n = x.len();
        for (what, len) in [
            ("spline values", s.len()),
            ("spline d1", d1.len()),
            ("spline d2", d2.len()),
        ] {
            super::butterworth::check_len(what, n, len)?;
        }
        s.fill(f64::NAN);
        d1.fill(f64::NAN);
        d2.fill(f64::NAN);
        let mut report = FilterReport {
            nan_samples: x.iter().filter(|v| !v.is_finite()).count(),
            ..FilterReport::default()
        };
        for r in finite_runs(x) {
            report.runs += 1;
            if r.len() >= 5 {
                self.smooth_into(
                    &x[r.clone()],
                    smoothing,
                    &mut s[r.clone()],
                    &mut d1[r.clone()],
                    &mut d2[r],
                )?;
                report.filtered_runs += 1;
            } else {
                report.short_runs += 1;
                report.short_samples += r.len();
            }
        }
        Ok(report)
    }

    fn resize(&mut self, n: usize) {
        let m = n - 2;
        for v in [
            &mut self.d,
            &mut self.l1,
            &mut self.l2,
            &mut self.gamma,
            &mut self.s0,
            &mut self.s1,
            &mut self.s2,
        ] {
            v.clear();
            v.resize(m, 0.0);
        }
        self.g.clear();
        self.g.resize(n, 0.0);
        self.rows.clear();
        self.rows.resize(m, [0.0; 4]);
    }

    /// Minimise GCV over log10 α: a coarse grid (the GCV curve can have a spurious
    /// local minimum near interpolation, so the global bracket comes from the grid), then
    /// Brent's method (`argmin`'s `BrentOpt`: parabolic steps with a golden-section
    /// fallback) inside the two grid intervals around the best grid point.
    fn gcv_search(&mut self, x: &[f64]) -> f64 {
        let steps = ((LOG_ALPHA_MAX - LOG_ALPHA_MIN) / LOG_ALPHA_STEP).round() as usize;
        let (mut best_k, mut best_v) = (0usize, f64::INFINITY);
        for k in 0..=steps {
            let la = LOG_ALPHA_MIN + k as f64 * LOG_ALPHA_STEP;
            let v = self.v(x, 10f64.powf(la));
            if v < best_v {
                best_v = v;
                best_k = k;
            }
        }
        let best_grid = LOG_ALPHA_MIN + best_k as f64 * LOG_ALPHA_STEP;
        let a = LOG_ALPHA_MIN + best_k.saturating_sub(1) as f64 * LOG_ALPHA_STEP;
        let b = LOG_ALPHA_MIN + (best_k + 1).min(steps) as f64 * LOG_ALPHA_STEP;
        let cost = GcvCost {
            spline: RefCell::new(self),
            y: x,
        };
        let brent = BrentOpt::new(a, b).set_tolerance(0.0, LOG_ALPHA_TOL);
        let found = Executor::new(cost, brent)
            .configure(|s| s.max_iters(BRENT_MAX_ITERS))
            .run()
            .ok()
            .and_then(|r| {
                let st = r.state();
                Some((st.get_best_param().copied()?, st.get_best_cost()))
            });
        match found {
            Some((la, v)) if v.is_finite() && v <= best_v => 10f64.powf(la),
            _ => 10f64.powf(best_grid),
        }
    }

    /// Factor, solve and score for one α (unit spacing). Leaves `g` and `gamma` set.
    /// Returns (GCV, RSS, tr(I − A)).
    fn evaluate(&mut self, y: &[f64], alpha: f64) -> (f64, f64, f64) {
        let n = y.len();
        let m = n - 2;
        let (m0, m1, m2) = (2.0 / 3.0 + 6.0 * alpha, 1.0 / 6.0 - 4.0 * alpha, alpha);
        let (d, l1, l2) = (&mut self.d, &mut self.l1, &mut self.l2);
        // Banded LDLᵀ of M = R + α QᵀQ (constant bands m0, m1, m2).
        for i in 0..m {
            l2[i] = if i >= 2 { m2 / d[i - 2] } else { 0.0 };
            l1[i] = if i >= 1 {
                let t = if i >= 2 {
                    l2[i] * d[i - 2] * l1[i - 1]
                } else {
                    0.0
                };
                (m1 - t) / d[i - 1]
            } else {
                0.0
            };
            let mut di = m0;
            if i >= 1 {
                di -= l1[i] * l1[i] * d[i - 1];
            }
            if i >= 2 {
                di -= l2[i] * l2[i] * d[i - 2];
            }
            d[i] = di;
        }
        // Solve M γ = Qᵀ y.
        let gamma = &mut self.gamma;
        for i in 0..m {
            let mut z = y[i] - 2.0 * y[i + 1] + y[i + 2];
            if i >= 1 {
                z -= l1[i] * gamma[i - 1];
            }
            if i >= 2 {
                z -= l2[i] * gamma[i - 2];
            }
            gamma[i] = z;
        }
        for i in 0..m {
            gamma[i] /= d[i];
        }
        for i in (0..m).rev() {
            let mut v = gamma[i];
            if i + 1 < m {
                v -= l1[i + 1] * gamma[i + 1];
            }
            if i + 2 < m {
                v -= l2[i + 2] * gamma[i + 2];
            }
            gamma[i] = v;
        }
        // g = y − α Q γ, (Qγ)_j = γ_j − 2γ_{j−1} + γ_{j−2} (γ outside 0..m is 0).
        let gk = |k: isize| -> f64 {
            if k >= 0 && (k as usize) < m {
                gamma[k as usize]
            } else {
                0.0
            }
        };
        let resid = |j: usize| -> f64 {
            let ji = j as isize;
            alpha * (gk(ji) - 2.0 * gk(ji - 1) + gk(ji - 2))
        };
        for (j, (gj, yj)) in self.g.iter_mut().zip(y).enumerate() {
            *gj = yj - resid(j);
        }
        // RSS summed from the last sample back (the order of `score`'s sweep, so both
        // paths give bit-identical scores and the search takes the same steps).
        let mut rss = 0.0;
        for j in (0..n).rev() {
            let r = resid(j);
            rss += r * r;
        }
        // Band of S = M⁻¹ (Hutchinson & de Hoog): s0 = S_ii, s1 = S_i,i+1, s2 = S_i,i+2.
        let (s0, s1, s2) = (&mut self.s0, &mut self.s1, &mut self.s2);
        for i in (0..m).rev() {
            let a1 = if i + 1 < m { l1[i + 1] } else { 0.0 };
            let a2 = if i + 2 < m { l2[i + 2] } else { 0.0 };
            let s11 = if i + 1 < m { s0[i + 1] } else { 0.0 };
            let s12 = if i + 2 < m { s1[i + 1] } else { 0.0 };
            let s22 = if i + 2 < m { s0[i + 2] } else { 0.0 };
            s2[i] = -(a1 * s12 + a2 * s22);
            s1[i] = -(a1 * s11 + a2 * s12);
            s0[i] = 1.0 / d[i] - (a1 * s1[i] + a2 * s2[i]);
        }
        // tr(S P), P = QᵀQ with bands (6, −4, 1).
        // (Out of the band's reach s1, s2 are ±0, so the terms vanish.) Summed backwards.
        let mut tr = 0.0;
        for i in (0..m).rev() {
            tr += 6.0 * s0[i] - 8.0 * s1[i] + 2.0 * s2[i];
        }
        let tr_ia = alpha * tr;
        let gcv = n as f64 * rss / (tr_ia * tr_ia);
        (gcv, rss, tr_ia)
    }

    /// The GCV score at `alpha` by the search's chosen path.
    fn v(&mut self, y: &[f64], alpha: f64) -> f64 {
        if self.reference {
            self.evaluate(y, alpha).0
        } else {
            self.score(y, alpha)
        }
    }

    /// GCV score alone for one α (unit spacing), the same arithmetic as
    /// [`Self::evaluate`] fused into two sweeps over one row stream `[d, l1, l2, w]`: a
    /// forward sweep factors `M = LDLᵀ` and solves `L D w = Qᵀy`; a backward sweep
    /// finishes `γ = L⁻ᵀ w`, accumulates the residuals `α (Qγ)ⱼ` into RSS and runs the
    /// Hutchinson–de Hoog recursion on rolling scalars, summing `tr(S QᵀQ)` as it goes.
    /// Every operation and both sums' order match [`Self::evaluate`], so the score is
    /// bit-identical and the search takes the same steps. Leaves `g` untouched.
    fn score(&mut self, y: &[f64], alpha: f64) -> f64 {
        let n = y.len();
        let m = n - 2;
        let (m0, m1, m2) = (2.0 / 3.0 + 6.0 * alpha, 1.0 / 6.0 - 4.0 * alpha, alpha);
        let rows = &mut self.rows[..m];
        // Forward sweep; rows 0 and 1 have no (or one) sub-diagonal neighbour.
        let q = |i: usize| y[i] - 2.0 * y[i + 1] + y[i + 2];
        let mut dm2 = m0;
        let mut zm2 = q(0);
        let mut l1m1 = (m1 - 0.0) / dm2;
        rows[0] = [dm2, 0.0, 0.0, zm2 / dm2];
        let mut dm1 = m0;
        dm1 -= l1m1 * l1m1 * dm2;
        let mut zm1 = q(1) - l1m1 * zm2;
        rows[1] = [dm1, l1m1, 0.0, zm1 / dm1];
        for (row, yw) in rows[2..].iter_mut().zip(y[2..].windows(3)) {
            let l2i = m2 / dm2;
            let t = l2i * dm2 * l1m1;
            let l1i = (m1 - t) / dm1;
            let mut di = m0;
            di -= l1i * l1i * dm1;
            di -= l2i * l2i * dm2;
            let z = (yw[0] - 2.0 * yw[1] + yw[2]) - l1i * zm1 - l2i * zm2;
            *row = [di, l1i, l2i, z / di];
            (dm2, dm1, zm2, zm1, l1m1) = (dm1, di, zm1, z, l1i);
        }
        // Backward sweep: γᵢ, residual α(Qγ)_{i+2}, band of S = M⁻¹, tr(S QᵀQ).
        let (mut g1, mut g2) = (0.0, 0.0); // γ_{i+1}, γ_{i+2}
        let (mut a1, mut a2, mut b1) = (0.0, 0.0, 0.0); // l1_{i+1}, l2_{i+2}, l2_{i+1}
        let (mut s11, mut s12, mut s22) = (0.0, 0.0, 0.0); // S_{i+1,i+1}, S_{i+1,i+2}, S_{i+2,i+2}
        let (mut rss, mut tr) = (0.0, 0.0);
        for &[di, l1i, l2i, wi] in rows.iter().rev() {
            let gi = wi - a1 * g1 - a2 * g2;
            let r = alpha * (g2 - 2.0 * g1 + gi);
            rss += r * r;
            let s2 = -(a1 * s12 + a2 * s22);
            let s1 = -(a1 * s11 + a2 * s12);
            let s0 = 1.0 / di - (a1 * s1 + a2 * s2);
            tr += 6.0 * s0 - 8.0 * s1 + 2.0 * s2;
            (g2, g1) = (g1, gi);
            (s22, s11, s12) = (s11, s0, s1);
            (a2, b1, a1) = (b1, l2i, l1i);
        }
        // Residuals 1 and 0 (γ₋₁ = γ₋₂ = 0); g1 = γ₀, g2 = γ₁.
        let r1 = alpha * (g2 - 2.0 * g1);
        let r0 = alpha * g1;
        rss += r1 * r1;
        rss += r0 * r0;
        let tr_ia = alpha * tr;
        n as f64 * rss / (tr_ia * tr_ia)
    }
}

/// The GCV score of one series as a function of log10 α, for `argmin`'s Brent
/// search (its cost takes `&self`; the spline's work buffers need `&mut`).
struct GcvCost<'a, 'y> {
    spline: RefCell<&'a mut SmoothingSpline>,
    y: &'y [f64],
}

impl CostFunction for GcvCost<'_, '_> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, log_alpha: &f64) -> Result<f64, ArgminError> {
        Ok(self.spline.borrow_mut().v(self.y, 10f64.powf(*log_alpha)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Smooth movement plus optional uniform noise (xorshift), NaN gaps optional.
    fn signal(n: usize, noise_m: f64, gaps: bool) -> Vec<f64> {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut x: Vec<f64> = (0..n)
            .map(|k| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                let u = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                let t = k as f64 / 100.0;
                0.4 * (1.3 * t).sin() + 0.1 * (4.1 * t).cos() + noise_m * u
            })
            .collect();
        if gaps {
            x[n / 3..n / 3 + 7].fill(f64::NAN);
            x[n / 2..n / 2 + 3].fill(f64::NAN); // a 3-sample run then another gap
            x[n / 2 + 6..n / 2 + 9].fill(f64::NAN);
        }
        x
    }

    fn rel(a: &[f64], b: &[f64]) -> f64 {
        let scale = b
            .iter()
            .filter(|v| v.is_finite())
            .fold(0f64, |m, v| m.max(v.abs()));
        a.iter().zip(b).fold(0f64, |m, (p, q)| {
            assert_eq!(p.is_finite(), q.is_finite(), "NaN pattern differs");
            if p.is_finite() {
                m.max((p - q).abs() / scale)
            } else {
                m
            }
        })
    }

    #[test]
    fn fused_gcv_score_equals_the_reference_evaluation() {
        let mut sp = SmoothingSpline::new(100.0).unwrap();
        for (n, noise) in [(5, 0.0), (6, 1e-3), (40, 1e-3), (400, 0.0), (400, 2e-3)] {
            let x = signal(n, noise, false);
            sp.resize(n);
            for k in -12..=28 {
                let alpha = 10f64.powf(0.5 * k as f64);
                let fast = sp.score(&x, alpha);
                let reference = sp.evaluate(&x, alpha).0;
                let e = ((fast - reference) / reference).abs();
                assert!(
                    e < 1e-9,
                    "n {n}, alpha {alpha:e}: V {fast:e} vs {reference:e}"
                );
            }
        }
    }

    #[test]
    fn fast_gcv_path_equals_reference_path_with_and_without_noise_and_gaps() {
        for (noise, gaps) in [(0.0, false), (1.5e-3, false), (0.0, true), (1.5e-3, true)] {
            let x = signal(700, noise, gaps);
            let mut out = Vec::new();
            for reference in [false, true] {
                let mut sp = SmoothingSpline::new(100.0).unwrap();
                sp.reference = reference;
                let (mut s, mut d1, mut d2) = (vec![0.0; 700], vec![0.0; 700], vec![0.0; 700]);
                let rep = sp.smooth_gaps_into(&x, SplineSmoothing::Gcv, &mut s, &mut d1, &mut d2);
                let rep = rep.unwrap();
                assert_eq!(rep.filtered_runs, if gaps { 3 } else { 1 });
                out.push((s, d1, d2));
            }
            let (f, r) = (&out[0], &out[1]);
            let (es, e1, e2) = (rel(&f.0, &r.0), rel(&f.1, &r.1), rel(&f.2, &r.2));
            assert!(
                es < 1e-9 && e1 < 1e-9 && e2 < 1e-9,
                "noise {noise}, gaps {gaps}: rel diff s {es:e}, d1 {e1:e}, d2 {e2:e}"
            );
        }
    }
}
