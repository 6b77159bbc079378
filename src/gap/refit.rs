//! Nonlinear refit of the selected effects through the pipeline: the weighted G2 cost
//! with the effects applied by `Effect::apply` and the contacts and dynamics stages
//! re-run (`pipeline::trial::redo_dynamics`), minimised coordinate-wise (two sweeps)
//! over each first-order parameter in its linear estimate ± max(4 SD, ½ prior SD),
//! inside its bounds, by Brent's method (`argmin`'s `BrentOpt`: parabolic steps with
//! golden-section safeguards) or, for comparison, a plain golden section.

use std::cell::Cell;

use argmin::core::{CostFunction, Error, Executor, State};
use argmin::solver::brent::BrentOpt;

use super::GapSession;
use super::effects::{Effect, Param, Signature};
use super::wls::{Data, clean};
use crate::pipeline::trial::redo_dynamics;

/// 1-D solver of the refit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RefitSolver {
    /// Brent's method (`argmin`).
    Brent,
    /// Golden-section search.
    Golden,
}

/// What the refit's cost needs.
pub(super) struct RefitInput<'a> {
    pub(super) session: &'a GapSession,
    pub(super) lib: &'a [Box<dyn Effect>],
    pub(super) selected: &'a [usize],
    pub(super) params: &'a [(usize, Param)],
    pub(super) d: &'a Data,
    pub(super) sigs: &'a [Vec<Signature>],
}

/// Weighted G2 cost of the session with the selected effects applied through the
/// pipeline (effects that cannot be applied are subtracted linearly); `theta` in
/// display units.
pub(super) fn pipeline_cost(r: &RefitInput, theta: &[f64]) -> f64 {
    let mut total = 0.0;
    for (ti, t) in r.session.trials.iter().enumerate() {
        let s = &t.solved;
        let mut raw = s.raw_plates.clone();
        let mut model = s.model.clone();
        let mut linear: Vec<(usize, usize, f64)> = Vec::new();
        let mut off = 0;
        for &e in r.selected {
            let np = r.lib[e].params().len();
            let th: Vec<f64> = (0..np)
                .map(|i| theta[off + i] * r.params[off + i].1.to_si)
                .collect();
            if !r.lib[e].apply(&th, s.targets.rate_hz, &mut raw, &mut model) {
                for (i, x) in th.iter().enumerate() {
                    linear.push((e, i, *x));
                }
            }
            off += np;
        }
        let inp = r.session.context.inputs(&t.name, &t.file);
        let res = match redo_dynamics(&inp, s, raw, Some(&model)) {
            Ok((_, dd)) => dd.residual,
            Err(_) => return f64::INFINITY,
        };
        for (uti, range, _) in &r.d.units {
            if *uti != ti {
                continue;
            }
            for k in range.clone() {
                let (f, m) = res[k];
                let mut x = clean(&[f.x, f.y, f.z, m.x, m.y, m.z]);
                for &(e, i, th) in &linear {
                    for (c, xc) in x.iter_mut().enumerate() {
                        *xc -= r.sigs[e][ti][i][k][c] * th;
                    }
                }
                for (c, xc) in x.iter().enumerate() {
                    total += r.d.w[ti][k][c] * xc * xc;
                }
            }
        }
    }
    total
}

/// One coordinate of the refit as an `argmin` cost.
struct Coordinate<'a, F: Fn(f64) -> f64> {
    f: &'a F,
}

impl<F: Fn(f64) -> f64> CostFunction for Coordinate<'_, F> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, x: &f64) -> Result<f64, Error> {
        Ok((self.f)(*x))
    }
}

/// Minimise `f` on `[a, b]` to an interval of `tol` (at most 30 iterations).
fn minimise(f: &impl Fn(f64) -> f64, a: f64, b: f64, tol: f64, solver: RefitSolver) -> f64 {
    match solver {
        RefitSolver::Brent => {
            let brent = BrentOpt::new(a, b).set_tolerance(f64::EPSILON.sqrt(), tol / 3.0);
            Executor::new(Coordinate { f }, brent)
                .configure(|s| s.max_iters(30))
                .run()
                .ok()
                .and_then(|r| r.state().get_best_param().copied())
                .unwrap_or(0.5 * (a + b))
        }
        RefitSolver::Golden => {
            let g = (5f64.sqrt() - 1.0) / 2.0;
            let (mut a, mut b) = (a, b);
            let (mut x1, mut x2) = (b - g * (b - a), a + g * (b - a));
            let (mut f1, mut f2) = (f(x1), f(x2));
            for _ in 0..30 {
                if f1 < f2 {
                    b = x2;
                    x2 = x1;
                    f2 = f1;
                    x1 = b - g * (b - a);
                    f1 = f(x1);
                } else {
                    a = x1;
                    x1 = x2;
                    f1 = f2;
                    x2 = a + g * (b - a);
                    f2 = f(x2);
                }
                if (b - a).abs() < tol {
                    break;
                }
            }
            0.5 * (a + b)
        }
    }
}

/// Coordinate-wise refit of the selected effects' first-order parameters through the
/// pipeline, each searched in ± max(4 `sd`, ½ prior SD) of its linear estimate; returns the parameters (display units) and the number of pipeline cost
/// evaluations.
pub(super) fn refit(
    r: &RefitInput,
    mut theta: Vec<f64>,
    sd: &[f64],
    solver: RefitSolver,
) -> (Vec<f64>, usize) {
    let evals = Cell::new(0usize);
    for _ in 0..2 {
        for i in 0..theta.len() {
            if r.lib[r.params[i].0].exact() {
                continue;
            }
            let p = &r.params[i].1;
            let half = (4.0 * sd[i]).max(0.5 * p.prior_sd);
            let (a, b) = (
                (theta[i] - half).max(p.bounds.0),
                (theta[i] + half).min(p.bounds.1),
            );
            let f = |x: f64| {
                evals.set(evals.get() + 1);
                let mut th = theta.clone();
                th[i] = x;
                pipeline_cost(r, &th)
            };
            theta[i] = minimise(&f, a, b, 1e-3 * p.prior_sd, solver);
        }
    }
    (theta, evals.get())
}
