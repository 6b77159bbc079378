//! Identification of seed 000's intention gains `k₁, c₁, k₂, c₂, τ` from measured
//! marker trajectories (seed 000 §2.2).
//!
//! Tour: [`identify`] minimises eq. 16, `Q = Σ_trials Σ_samples Σ_markers |x_meas − x_sim|²`
//! (the seed sums the squared differences of the tops of head, spine and pelvis; here
//! the model's marker frames, all coordinates) in three stages:
//! 1. argmin's Nelder–Mead from several deterministic starts, in bounded coordinates
//!    `p = lo·(hi/lo)^{σ(x)}` (`σ` the logistic), so every trial simulation stays inside
//!    the scenario's bounds;
//! 2. a Levenberg–Marquardt polish ([`super::fit`]) of the best point on the residual
//!    vector in log-parameters `ln p` (central differences), which converges where the
//!    simplex crawls along the k₁–c₁–τ valley;
//! 3. the uncertainty: the linearised (Wald) interval `cov = s²(JᵀJ)⁻¹` in log space
//!    (`s² = Q/(N − 5)`, the noise variance), and — the interval — the profile
//!    likelihood: for each parameter the cost minimised over the other four at fixed
//!    values, the 95 % interval where it rises by `χ²₁(0.95)·s² = 3.841·s²` above the
//!    optimum (found by secant steps on `√ΔQ`, linear in the offset near the optimum).
//!    A profile that stays below the threshold up to a bound leaves the parameter
//!    undetermined on that side.
//!
//! Trials are simulated in parallel (`std::thread::scope`), one per thread; with
//! `[identify] dt_s` the simulations use fixed-step RK4 (a cost smooth in the
//! parameters, needed by finite differences). No I/O.

use argmin::core::{CostFunction, Error as ArgminError, Executor, State};
use argmin::solver::neldermead::NelderMead;
use nalgebra::{DMatrix, DVector, Vector3};

use super::fit::{LmOptions, jacobian, levenberg_marquardt};
use super::scenario::{Built, Scenario};
use super::{Integrator, SimError, simulate};
use crate::kinematics::{forward_kinematics, frame_position_world};
use crate::model::{Data, FrameKind};

/// Names of the identified parameters, in order.
pub const PARAMS: [&str; 5] = ["k1", "c1", "k2", "c2", "tau"];

/// One measured trial: a built scenario (its base motion, initial state, output rate
/// = the capture rate) and the measured markers at its output times.
#[derive(Debug, Clone)]
pub struct Trial {
    pub name: String,
    pub built: Built,
    /// Measured positions of the model's marker frames, `sample * n_markers + marker`
    /// (m, base frame); NaN = missing.
    pub markers: Vec<Vector3<f64>>,
}

/// The result of an identification.
#[derive(Debug, Clone, PartialEq)]
pub struct Identified {
    /// Best parameters (k₁ N/m, c₁ N·s/m, k₂ N·m/rad, c₂ N·m·s/rad, τ s).
    pub params: [f64; 5],
    /// 95 % profile-likelihood interval of each parameter (the Wald one when profiles
    /// are off); an end at a bound = undetermined on that side.
    pub ci95: [[f64; 2]; 5],
    /// 95 % linearised (Wald, log space) interval.
    pub wald95: [[f64; 2]; 5],
    /// Whether `ci95` reaches a bound or spans more than a factor 1.5 either way.
    pub poorly_determined: [bool; 5],
    /// Cost of the best Nelder–Mead point (before the polish, m²).
    pub nm_cost: f64,
    /// Levenberg–Marquardt iterations of the polish.
    pub lm_iterations: usize,
    /// Eq. 16 at the optimum (m²) and the RMS error per marker coordinate (m).
    pub cost: f64,
    pub rms_m: f64,
    /// Best cost of each start.
    pub start_costs: Vec<f64>,
    /// Cost evaluations (each = one simulation per trial).
    pub evaluations: usize,
}

/// Marker positions of a simulation of `built` with `gains` at its output times.
pub fn simulate_markers(
    scenario: &Scenario,
    built: &Built,
    gains: [f64; 5],
    out: &mut Vec<Vector3<f64>>,
) -> Result<(), SimError> {
    simulate_markers_with(scenario, built, &built.options, gains, out)
}

/// [`simulate_markers`] with other simulation options (span, rate, integrator).
pub fn simulate_markers_with(
    scenario: &Scenario,
    built: &Built,
    options: &super::SimOptions,
    gains: [f64; 5],
    out: &mut Vec<Vector3<f64>>,
) -> Result<(), SimError> {
    let spec = scenario
        .controller
        .as_ref()
        .ok_or_else(|| SimError::Scenario {
            origin: scenario.name.clone(),
            key: "controller".into(),
            message: "identification needs an intention controller".into(),
        })?;
    let model = built.sim.model();
    let ctrl = scenario.controller_from(spec, model, &built.q0, &scenario.name, Some(gains))?;
    let mut sim = built.sim.clone();
    sim.set_controller(Some(ctrl))?;
    let mut sd = sim.new_data();
    let tr = simulate(&sim, &mut sd, &built.q0, &built.v0, options, &mut |_| {})?;
    let markers = model.frames_of_kind(FrameKind::Marker);
    let mut data = Data::new(model);
    out.clear();
    for q in &tr.q {
        forward_kinematics(model, &mut data, q);
        out.extend(
            markers
                .iter()
                .map(|&m| frame_position_world(model, &data, m)),
        );
    }
    Ok(())
}

struct Problem<'a> {
    scenario: &'a Scenario,
    trials: &'a [Trial],
    bounds: [[f64; 2]; 5],
    options: Vec<super::SimOptions>,
    evaluations: std::sync::atomic::AtomicUsize,
}

fn to_params(bounds: &[[f64; 2]; 5], x: &DVector<f64>) -> [f64; 5] {
    std::array::from_fn(|i| {
        let s = 1.0 / (1.0 + (-x[i]).exp());
        let [lo, hi] = bounds[i];
        lo * (hi / lo).powf(s)
    })
}

impl Problem<'_> {
    /// Residuals of every trial (measured − simulated, per coordinate), trials in
    /// parallel; `None` when a simulation blows up.
    fn residuals(&self, p: [f64; 5]) -> Option<Vec<f64>> {
        self.evaluations
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let parts: Vec<Option<Vec<f64>>> = std::thread::scope(|s| {
            let hs: Vec<_> = self
                .trials
                .iter()
                .zip(&self.options)
                .map(|(tr, opts)| {
                    s.spawn(move || {
                        let mut sim = Vec::new();
                        simulate_markers_with(self.scenario, &tr.built, opts, p, &mut sim).ok()?;
                        let mut r = Vec::with_capacity(3 * sim.len());
                        for (a, b) in tr.markers.iter().zip(&sim) {
                            if a.iter().all(|x| x.is_finite()) {
                                r.extend((a - b).iter());
                            }
                        }
                        Some(r)
                    })
                })
                .collect();
            hs.into_iter()
                .map(|h| h.join().expect("trial thread"))
                .collect()
        });
        let mut all = Vec::new();
        for p in parts {
            all.extend(p?);
        }
        Some(all)
    }
}

struct Cost<'p, 'a>(&'p Problem<'a>);

impl CostFunction for Cost<'_, '_> {
    type Param = DVector<f64>;
    type Output = f64;
    fn cost(&self, x: &Self::Param) -> Result<f64, ArgminError> {
        Ok(match self.0.residuals(to_params(&self.0.bounds, x)) {
            Some(r) => r.iter().map(|e| e * e).sum(),
            // A gain set that blows the simulation up is far worse than any fit.
            None => 1e12,
        })
    }
}

/// `χ²₁` 95 % quantile: the profile threshold in units of the noise variance.
const CHI2_1_95: f64 = 3.841_458_820_694_124;

fn bad_id(message: String) -> SimError {
    SimError::BadParameter {
        what: "identification".into(),
        message,
    }
}

/// Fit the intention gains of `scenario` (bounds from its `[identify]`) to `trials`.
pub fn identify(scenario: &Scenario, trials: &[Trial]) -> Result<Identified, SimError> {
    let spec = scenario
        .identify
        .as_ref()
        .ok_or_else(|| SimError::Scenario {
            origin: scenario.name.clone(),
            key: "identify".into(),
            message: "the scenario has no [identify] bounds".into(),
        })?;
    let bounds = [spec.k1, spec.c1, spec.k2, spec.c2, spec.tau];
    for (i, b) in bounds.iter().enumerate() {
        if !(b[0] > 0.0 && b[1] > b[0] && b[1].is_finite()) {
            return Err(SimError::Scenario {
                origin: scenario.name.clone(),
                key: format!("identify.{}", PARAMS[i]),
                message: "needs 0 < low < high".into(),
            });
        }
    }
    if let Some(dt) = spec.dt_s {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(SimError::Scenario {
                origin: scenario.name.clone(),
                key: "identify.dt_s".into(),
                message: format!("must be > 0 (got {dt})"),
            });
        }
    }
    if trials.is_empty() || spec.starts == 0 {
        return Err(bad_id("needs at least one trial and one start".into()));
    }
    let options = trials
        .iter()
        .map(|t| {
            let mut o = t.built.options;
            if let Some(dt) = spec.dt_s {
                o.integrator = Integrator::Rk4 { dt };
            }
            o
        })
        .collect();
    let problem = Problem {
        scenario,
        trials,
        bounds,
        options,
        evaluations: 0.into(),
    };
    // 1. Nelder–Mead from spread starts.
    let (mut best_x, mut best) = (DVector::zeros(5), f64::INFINITY);
    let mut start_costs = Vec::with_capacity(spec.starts);
    for s in 0..spec.starts {
        // Deterministic, spread starts (golden-ratio sequence per coordinate) in the
        // middle 70 % of each bounded range.
        let x0 = DVector::from_fn(5, |i, _| {
            let u = 0.15 + 0.7 * ((s as f64 + 0.5) * (0.618_034 + 0.137 * i as f64)).fract();
            (u / (1.0 - u)).ln()
        });
        let mut simplex = vec![x0.clone()];
        for i in 0..5 {
            let mut v = x0.clone();
            v[i] += 0.8;
            simplex.push(v);
        }
        let nm_err = |e: ArgminError| SimError::BadParameter {
            what: "nelder-mead".into(),
            message: e.to_string(),
        };
        let solver = NelderMead::new(simplex)
            .with_sd_tolerance(1e-10)
            .map_err(nm_err)?;
        let res = Executor::new(Cost(&problem), solver)
            .configure(|st| st.max_iters(spec.max_iters))
            .run()
            .map_err(nm_err)?;
        let st = res.state();
        let c = st.get_best_cost();
        start_costs.push(c);
        if c < best {
            best = c;
            best_x = st.get_best_param().cloned().unwrap_or(x0);
        }
    }
    // 2. Levenberg–Marquardt polish in log-parameters.
    let lo: Vec<f64> = bounds.iter().map(|b| b[0].ln()).collect();
    let hi: Vec<f64> = bounds.iter().map(|b| b[1].ln()).collect();
    let resid = |x: &[f64]| problem.residuals(std::array::from_fn(|i| x[i].exp()));
    let x_nm: Vec<f64> = to_params(&bounds, &best_x).iter().map(|p| p.ln()).collect();
    let polish = LmOptions {
        max_iters: spec.polish_iters,
        fd_step: 1e-4,
        central: true,
        rel_tol: 1e-7,
    };
    let all = [0, 1, 2, 3, 4];
    let fit = levenberg_marquardt(&resid, &x_nm, &all, &lo, &hi, &polish)
        .ok_or_else(|| bad_id("the best parameters blow the simulation up".into()))?;
    let (x, r0, cost) = (fit.x, fit.r, fit.cost);
    let params: [f64; 5] = std::array::from_fn(|i| x[i].exp());
    let n = r0.len();
    let s2 = cost / (n.saturating_sub(5)).max(1) as f64;
    // 3a. Wald intervals from the Jacobian at the optimum (log space).
    let mut evals = 0;
    let jac = jacobian(&resid, &x, &r0, &all, &lo, &hi, 1e-4, true, &mut evals)
        .unwrap_or_else(|| DMatrix::zeros(n, 5));
    let jtj = jac.transpose() * &jac;
    let cov = jtj
        .clone()
        .try_inverse()
        .unwrap_or_else(|| DMatrix::from_element(5, 5, f64::INFINITY));
    let mut wald95 = [[0.0; 2]; 5];
    let mut half = [0.0; 5];
    for i in 0..5 {
        // A negative or non-finite variance (a near-singular JᵀJ) means the data do not
        // determine the parameter: an unbounded interval, never a zero-width one.
        let var = s2 * cov[(i, i)];
        let w = if var.is_finite() && var > 0.0 {
            1.96 * var.sqrt()
        } else {
            f64::INFINITY
        };
        half[i] = w;
        wald95[i] = [params[i] * (-w).exp(), params[i] * w.exp()];
    }
    // 3b. Profile likelihood.
    let thr = CHI2_1_95 * s2;
    let mut ci95 = wald95;
    let mut at_bound = [false; 5];
    if spec.profile {
        for i in 0..5 {
            for (side, sign) in [(0usize, -1.0f64), (1, 1.0)] {
                let room = if sign > 0.0 {
                    hi[i] - x[i]
                } else {
                    x[i] - lo[i]
                };
                let (end, open) = profile_end(
                    &resid, &x, &jtj, i, sign, room, half[i], cost, thr, &lo, &hi,
                );
                ci95[i][side] = end.exp();
                at_bound[i] |= open;
            }
        }
    }
    let mut poorly = [false; 5];
    for i in 0..5 {
        let span = (ci95[i][1] / params[i]).max(params[i] / ci95[i][0]);
        poorly[i] = at_bound[i] || !(span < 1.5);
    }
    Ok(Identified {
        params,
        ci95,
        wald95,
        poorly_determined: poorly,
        cost,
        rms_m: (cost / (n as f64).max(1.0)).sqrt(),
        start_costs,
        nm_cost: best,
        lm_iterations: fit.iterations,
        evaluations: problem
            .evaluations
            .load(std::sync::atomic::Ordering::Relaxed),
    })
}

/// One end of parameter `i`'s profile-likelihood interval (log space) on the side
/// `sign`: the offset `d` where `ΔQ(d) = min_{others} Q − Q̂` reaches `thr`, by secant
/// steps on `√ΔQ` from the Wald half-width. The others start at their linearised
/// conditional optimum `−(J_oᵀJ_o)⁻¹J_oᵀJ_i·d` and are re-optimised by a short LM.
/// Returns the end and whether it is the bound (undetermined on that side).
/// Cost evaluations (each a short re-optimisation) allowed per profile end.
const PROFILE_PASSES: usize = 6;

#[allow(clippy::too_many_arguments)]
fn profile_end(
    resid: &super::fit::Residuals,
    x: &[f64],
    jtj: &DMatrix<f64>,
    i: usize,
    sign: f64,
    room: f64,
    wald_half: f64,
    cost: f64,
    thr: f64,
    lo: &[f64],
    hi: &[f64],
) -> (f64, bool) {
    let others: Vec<usize> = (0..5).filter(|&k| k != i).collect();
    let a_oo = DMatrix::from_fn(4, 4, |r, c| jtj[(others[r], others[c])]);
    let a_oi = DVector::from_fn(4, |r, _| jtj[(others[r], i)]);
    let slope = a_oo
        .cholesky()
        .map(|ch| -ch.solve(&a_oi))
        .unwrap_or_else(|| DVector::zeros(4));
    // The threshold is 3.8·Q̂/N (≈ 3e-4·Q̂ for three 5 s trials): the re-optimisation
    // must converge far below that, or the profile is too high and the interval too
    // narrow.
    let opts = LmOptions {
        max_iters: 4,
        fd_step: 1e-4,
        central: false,
        rel_tol: 1e-8,
    };
    let target = thr.sqrt();
    let g_at = |d: f64| {
        let mut x0 = x.to_vec();
        x0[i] += sign * d;
        for (r, &k) in others.iter().enumerate() {
            x0[k] += slope[r] * sign * d;
        }
        match levenberg_marquardt(resid, &x0, &others, lo, hi, &opts) {
            Some(p) => (p.cost - cost).max(0.0).sqrt(),
            // A blown-up simulation: far outside the interval.
            None => f64::INFINITY,
        }
    };
    let mut d = if wald_half.is_finite() {
        wald_half.clamp(0.01, 1.5)
    } else {
        1.5
    }
    .min(room);
    // Bracket of the crossing: `inside` (g below the target; d = 0 at the optimum) and
    // `outside` (g at or above it, or a blown-up run), both tested points.
    let mut inside = (0.0, 0.0);
    let mut outside: Option<(f64, f64)> = None;
    for _ in 0..PROFILE_PASSES {
        let g = g_at(d);
        if (g / target - 1.0).abs() < 0.05 {
            return (x[i] + sign * d, false);
        }
        if g < target {
            if d >= room - 1e-12 {
                // The cost stays below the threshold up to the bound.
                return (x[i] + sign * room, true);
            }
            inside = (d, g);
        } else {
            outside = Some((d, g));
        }
        d = match outside {
            // Regula falsi on g(d) inside the bracket (bisection if the outer g is a
            // blow-up), kept off the bracket's ends.
            Some((d_out, g_out)) => {
                let (d_in, g_in) = inside;
                let t = if g_out.is_finite() && g_out > g_in {
                    (target - g_in) / (g_out - g_in)
                } else {
                    0.5
                };
                d_in + t.clamp(0.1, 0.9) * (d_out - d_in)
            }
            // Not bracketed yet: extrapolate g ∝ d (the profile is quadratic in d near
            // the optimum), at least doubling the step, at most to the bound.
            None => {
                let (d_in, g_in) = inside;
                let grow = if g_in > 0.0 { target / g_in } else { 4.0 };
                (d_in * grow.clamp(2.0, 4.0)).min(room)
            }
        };
    }
    match outside {
        // The nearest tested point at or beyond the threshold: a conservative end.
        Some((d_out, _)) => (x[i] + sign * d_out, false),
        // Never above the threshold within the passes: not determined on this side.
        None => (x[i] + sign * room, true),
    }
}

#[cfg(test)]
mod profile_tests {
    use super::*;

    /// On linear residuals the profile likelihood is exactly quadratic: each end lies
    /// at the Wald half-width `1.96 s √cov_ii`; a parameter the residuals do not see
    /// stays open to its bound.
    #[test]
    fn profile_ends_equal_wald_on_linear_residuals_and_stay_open_when_undetermined() {
        let n = 40;
        // Residual rows: parameters 0, 1, 3, 4 enter with different weights (2 and 3
        // correlated); parameter 2 not at all.
        let row = |k: usize| {
            let t = k as f64 / n as f64;
            [
                1.0 + t,
                (3.0 * t).sin(),
                0.0,
                0.5 * t * t,
                t + 0.3 * (5.0 * t).cos(),
            ]
        };
        let noise = |k: usize| 0.01 * ((k * 7919) % 13) as f64 - 0.06;
        let resid = |x: &[f64]| -> Option<Vec<f64>> {
            Some(
                (0..n)
                    .map(|k| {
                        let r = row(k);
                        (0..5).map(|i| r[i] * x[i]).sum::<f64>() - noise(k)
                    })
                    .collect(),
            )
        };
        // Optimum of the four determined parameters by least squares; x2 anywhere.
        let a = DMatrix::from_fn(n, 5, |k, i| row(k)[i]);
        let b = DVector::from_fn(n, |k, _| noise(k));
        let keep = [0usize, 1, 3, 4];
        let a4 = DMatrix::from_fn(n, 4, |k, j| a[(k, keep[j])]);
        let sol = (a4.transpose() * &a4)
            .cholesky()
            .unwrap()
            .solve(&(a4.transpose() * &b));
        let mut x = vec![0.0; 5];
        for (j, &i) in keep.iter().enumerate() {
            x[i] = sol[j];
        }
        let r0 = resid(&x).unwrap();
        let cost: f64 = r0.iter().map(|v| v * v).sum();
        let s2 = cost / (n - 4) as f64;
        let thr = CHI2_1_95 * s2;
        let jtj = a.transpose() * &a;
        let cov4 = (a4.transpose() * &a4).try_inverse().unwrap();
        let (lo, hi) = (vec![-10.0; 5], vec![10.0; 5]);
        for (j, &i) in keep.iter().enumerate() {
            let wald = 1.96 * (s2 * cov4[(j, j)]).sqrt();
            for sign in [-1.0, 1.0] {
                let room = if sign > 0.0 {
                    hi[i] - x[i]
                } else {
                    x[i] - lo[i]
                };
                // Start the search away from the answer (half the Wald width).
                let (end, open) = profile_end(
                    &resid,
                    &x,
                    &jtj,
                    i,
                    sign,
                    room,
                    0.5 * wald,
                    cost,
                    thr,
                    &lo,
                    &hi,
                );
                let d = (end - x[i]) * sign;
                assert!(!open, "parameter {i}");
                // The search stops within 5 % of the threshold on √ΔQ = d / (1.96…).
                assert!(
                    (d / wald - 1.0).abs() < 0.06,
                    "parameter {i}: {d} vs {wald}"
                );
            }
        }
        let room = hi[2] - x[2];
        let (end, open) = profile_end(&resid, &x, &jtj, 2, 1.0, room, 1.0, cost, thr, &lo, &hi);
        assert!(open && (end - hi[2]).abs() < 1e-12, "{end} {open}");
    }
}
