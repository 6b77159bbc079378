//! Nonlinear programs for seed 003's optimal control problems, and the NLP solver.
//!
//! Tour:
//! * [`Nlp`] — a nonlinear program `min f(x)` s.t. `g_lo ≤ g(x) ≤ g_hi`,
//!   `x_lo ≤ x ≤ x_hi` with a sparse constraint Jacobian (pattern given once,
//!   values per call). The OCP transcriptions (static stance, drive-away) implement it.
//! * `ipopt` (cargo feature `ipopt`) — IPOPT through its C interface (Debian's
//!   `coinor-libipopt-dev`; the choice and its measurements: `docs/methods/ocp.md`),
//!   with a limited-memory Hessian, a per-iteration progress callback and a
//!   [`OcpError::SolverFailed`] report (status, iterations, constraint violation).
//!
//! Status: the solver interface is built and tested on Hock–Schittkowski 71; the
//! stance and drive-away problems are not yet.

#[cfg(feature = "ipopt")]
pub mod ipopt;

/// Errors of the NLP layer.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum OcpError {
    /// The problem's sizes, bounds or start are inconsistent.
    #[error("bad problem: {0}")]
    BadProblem(String),
    /// The solver stopped without an optimal point.
    #[error(
        "NLP solver failed: {message} (status {status}) after {iterations} iterations, constraint violation {constraint_violation:.3e}, objective {objective:.6e}"
    )]
    SolverFailed {
        status: i32,
        message: String,
        iterations: usize,
        constraint_violation: f64,
        objective: f64,
    },
}

/// A nonlinear program with `n` variables and `m` constraints. Evaluations return
/// `false` when the point cannot be evaluated (the solver then backtracks).
pub trait Nlp {
    /// `(n, m)`.
    fn dims(&self) -> (usize, usize);
    /// Variable and constraint bounds (`±f64::INFINITY` for none).
    fn bounds(&self, x_lo: &mut [f64], x_hi: &mut [f64], g_lo: &mut [f64], g_hi: &mut [f64]);
    /// The structurally non-zero entries `(row, column)` of `∂g/∂x`, in the order
    /// [`Nlp::jacobian`] fills them.
    fn jacobian_pattern(&self) -> Vec<(usize, usize)>;
    /// `f(x)`.
    fn objective(&mut self, x: &[f64]) -> Option<f64>;
    /// `∇f(x)` into `grad` (n).
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> bool;
    /// `g(x)` into `g` (m).
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> bool;
    /// The Jacobian's values in the pattern's order.
    fn jacobian(&mut self, x: &[f64], values: &mut [f64]) -> bool;
}

/// One solver iteration, for progress displays.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iteration {
    pub iteration: usize,
    pub objective: f64,
    /// Primal (constraint) and dual infeasibility.
    pub inf_primal: f64,
    pub inf_dual: f64,
}

/// A solved NLP.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    pub x: Vec<f64>,
    pub objective: f64,
    /// `g(x)` at the solution.
    pub g: Vec<f64>,
    /// Multipliers of the constraints.
    pub lambda: Vec<f64>,
    pub iterations: usize,
    /// Largest bound violation of `g` at the solution.
    pub constraint_violation: f64,
}

/// Largest violation of `lo ≤ g ≤ hi`.
pub fn violation(g: &[f64], lo: &[f64], hi: &[f64]) -> f64 {
    g.iter()
        .zip(lo.iter().zip(hi))
        // A NaN constraint is an infinite violation (`f64::max` would drop it).
        .map(|(v, (l, h))| {
            if v.is_finite() {
                (l - v).max(v - h).max(0.0)
            } else {
                f64::INFINITY
            }
        })
        .fold(0.0, f64::max)
}
