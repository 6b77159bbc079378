//! Identification of seed 000's intention gains `k₁, c₁, k₂, c₂, τ` from measured
//! marker trajectories (seed 000 §2.2).
//!
//! Tour: [`identify`] minimises eq. 16, `Q = Σ_trials Σ_samples Σ_markers |x_meas − x_sim|²`
//! (the seed sums the squared differences of the tops of head, spine and pelvis; here
//! the model's marker frames, all coordinates), with argmin's Nelder–Mead from several
//! starts. Parameters are searched in bounded coordinates `p = lo·(hi/lo)^{σ(x)}`
//! (`σ` the logistic), so every trial simulation stays inside the scenario's bounds.
//! Trials are simulated in parallel (`std::thread::scope`), one per thread. The
//! uncertainty of each parameter is the linearised (Gauss–Newton, Wald) interval in
//! log-parameter space: `cov = s²(JᵀJ)⁻¹`, `s² = Q/(N − 5)`, `J` by central
//! differences — not a profile likelihood or a bootstrap. A parameter whose 95 %
//! interval spans more than a factor 1.5 either way is reported as poorly determined.
//! No I/O.

use argmin::core::{CostFunction, Error as ArgminError, Executor, State};
use argmin::solver::neldermead::NelderMead;
use nalgebra::{DMatrix, DVector, Vector3};

use super::scenario::{Built, Scenario};
use super::{SimError, simulate};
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
    /// 95 % interval of each parameter (linearised, log space).
    pub ci95: [[f64; 2]; 5],
    /// Whether the interval spans more than a factor 1.5 either way.
    pub poorly_determined: [bool; 5],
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
    let tr = simulate(
        &sim,
        &mut sd,
        &built.q0,
        &built.v0,
        &built.options,
        &mut |_| {},
    )?;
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
                .map(|tr| {
                    s.spawn(move || {
                        let mut sim = Vec::new();
                        simulate_markers(self.scenario, &tr.built, p, &mut sim).ok()?;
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
    if trials.is_empty() || spec.starts == 0 {
        return Err(SimError::BadParameter {
            what: "identification".into(),
            message: "needs at least one trial and one start".into(),
        });
    }
    let problem = Problem {
        scenario,
        trials,
        bounds,
        evaluations: 0.into(),
    };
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
        let solver = NelderMead::new(simplex)
            .with_sd_tolerance(1e-10)
            .map_err(|e| SimError::BadParameter {
                what: "nelder-mead".into(),
                message: e.to_string(),
            })?;
        let res = Executor::new(Cost(&problem), solver)
            .configure(|st| st.max_iters(spec.max_iters))
            .run()
            .map_err(|e| SimError::BadParameter {
                what: "nelder-mead".into(),
                message: e.to_string(),
            })?;
        let st = res.state();
        let c = st.get_best_cost();
        start_costs.push(c);
        if c < best {
            best = c;
            best_x = st.get_best_param().cloned().unwrap_or(x0);
        }
    }
    let params = to_params(&bounds, &best_x);
    let r0 = problem
        .residuals(params)
        .ok_or_else(|| SimError::BadParameter {
            what: "identification".into(),
            message: "the best parameters blow the simulation up".into(),
        })?;
    let n = r0.len();
    // Jacobian in log-parameters by central differences (step 1e-3).
    let mut jac = DMatrix::zeros(n, 5);
    for i in 0..5 {
        let h: f64 = 1e-3;
        let (mut pp, mut pm) = (params, params);
        pp[i] *= h.exp();
        pm[i] *= (-h).exp();
        let (rp, rm) = match (problem.residuals(pp), problem.residuals(pm)) {
            (Some(a), Some(b)) => (a, b),
            _ => continue,
        };
        for k in 0..n.min(rp.len()).min(rm.len()) {
            jac[(k, i)] = (rp[k] - rm[k]) / (2.0 * h);
        }
    }
    let cost: f64 = r0.iter().map(|e| e * e).sum();
    let s2 = cost / (n.saturating_sub(5)).max(1) as f64;
    let jtj = jac.transpose() * &jac;
    let cov = jtj
        .clone()
        .try_inverse()
        .unwrap_or_else(|| DMatrix::from_element(5, 5, f64::INFINITY));
    let mut ci95 = [[0.0; 2]; 5];
    let mut poorly = [false; 5];
    for i in 0..5 {
        let sd = (s2 * cov[(i, i)]).max(0.0).sqrt();
        let w = 1.96 * sd;
        ci95[i] = [params[i] * (-w).exp(), params[i] * w.exp()];
        poorly[i] = !(w < 1.5f64.ln());
    }
    Ok(Identified {
        params,
        ci95,
        poorly_determined: poorly,
        cost,
        rms_m: (cost / (n as f64).max(1.0)).sqrt(),
        start_costs,
        evaluations: problem
            .evaluations
            .load(std::sync::atomic::Ordering::Relaxed),
    })
}
