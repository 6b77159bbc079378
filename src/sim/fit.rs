//! Levenberg–Marquardt on a residual vector, the polish and the profile re-optimiser of
//! the identification ([`super::identify`]).
//!
//! Tour: [`levenberg_marquardt`] minimises `C(x) = |r(x)|²` over a box `lo ≤ x ≤ hi`,
//! moving only the coordinates listed as free (the others stay fixed: a profile);
//! [`jacobian`] is the finite-difference Jacobian of `r` on those coordinates (central
//! or forward, one-sided at a bound). The step solves
//! `(JᵀJ + λ·diag(JᵀJ)) δ = −Jᵀr` (Marquardt's scaling), accepted when `C` drops
//! (λ ÷ 3) and retried with λ × 4 otherwise; it stops when an accepted step lowers `C`
//! by less than `rel_tol·C`, after `max_iters` Jacobians, or when λ exceeds 1e10. A
//! residual function returning `None` (a simulation that blew up) is a rejected step.
//! No I/O; the residual function owns the work.

use nalgebra::{DMatrix, DVector};

/// A residual function: `None` when it cannot be evaluated at that point.
pub type Residuals<'a> = dyn Fn(&[f64]) -> Option<Vec<f64>> + 'a;

/// Settings of [`levenberg_marquardt`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LmOptions {
    /// Largest number of Jacobians (iterations).
    pub max_iters: usize,
    /// Finite-difference step (in the units of `x`).
    pub fd_step: f64,
    /// Central (2 evaluations per coordinate) or forward (1) differences.
    pub central: bool,
    /// Stop when an accepted step lowers the cost by less than this fraction.
    pub rel_tol: f64,
}

/// The result of [`levenberg_marquardt`].
#[derive(Debug, Clone, PartialEq)]
pub struct LmResult {
    pub x: Vec<f64>,
    /// Residuals and cost `|r|²` at `x`.
    pub r: Vec<f64>,
    pub cost: f64,
    /// Jacobians computed (iterations).
    pub iterations: usize,
    /// Residual evaluations, including the Jacobians'.
    pub evaluations: usize,
}

fn cost_of(r: &[f64]) -> f64 {
    r.iter().map(|e| e * e).sum()
}

/// Finite-difference Jacobian of `f` at `x` (residuals `r0` there) on the `free`
/// coordinates (one column each, in that order); one-sided where a central step would
/// leave `[lo, hi]`. `None` if an evaluation fails. Adds the evaluations to `evals`.
#[allow(clippy::too_many_arguments)]
pub fn jacobian(
    f: &Residuals,
    x: &[f64],
    r0: &[f64],
    free: &[usize],
    lo: &[f64],
    hi: &[f64],
    h: f64,
    central: bool,
    evals: &mut usize,
) -> Option<DMatrix<f64>> {
    let n = r0.len();
    let mut jac = DMatrix::zeros(n, free.len());
    let mut xp = x.to_vec();
    for (c, &i) in free.iter().enumerate() {
        let (up, down) = (x[i] + h <= hi[i], x[i] - h >= lo[i]);
        xp[i] = if up { x[i] + h } else { x[i] - h };
        let rp = f(&xp)?;
        *evals += 1;
        let (rm, span) = if central && up && down {
            xp[i] = x[i] - h;
            *evals += 1;
            (f(&xp)?, 2.0 * h)
        } else {
            (r0.to_vec(), if up { h } else { -h })
        };
        xp[i] = x[i];
        if rp.len() != n || rm.len() != n {
            return None;
        }
        for k in 0..n {
            jac[(k, c)] = (rp[k] - rm[k]) / span;
        }
    }
    Some(jac)
}

/// Minimise `|f(x)|²` from `x0` over the box `[lo, hi]`, moving the `free` coordinates.
/// `None` if `f` fails at `x0`.
pub fn levenberg_marquardt(
    f: &Residuals,
    x0: &[f64],
    free: &[usize],
    lo: &[f64],
    hi: &[f64],
    opts: &LmOptions,
) -> Option<LmResult> {
    let mut x: Vec<f64> = x0
        .iter()
        .zip(lo.iter().zip(hi))
        .map(|(v, (l, h))| v.clamp(*l, *h))
        .collect();
    let mut r = f(&x)?;
    let mut evaluations = 1;
    let mut cost = cost_of(&r);
    let mut lambda = 1e-3;
    let mut iterations = 0;
    let m = free.len();
    'outer: while iterations < opts.max_iters && m > 0 {
        let Some(jac) = jacobian(
            f,
            &x,
            &r,
            free,
            lo,
            hi,
            opts.fd_step,
            opts.central,
            &mut evaluations,
        ) else {
            break;
        };
        iterations += 1;
        let a = jac.transpose() * &jac;
        let g = jac.transpose() * DVector::from_column_slice(&r);
        let dmax = (0..m).map(|i| a[(i, i)]).fold(0.0, f64::max);
        if dmax <= 0.0 {
            break;
        }
        loop {
            let mut lhs = a.clone();
            for i in 0..m {
                lhs[(i, i)] += lambda * a[(i, i)].max(1e-12 * dmax);
            }
            let Some(delta) = lhs.cholesky().map(|c| c.solve(&(-&g))) else {
                lambda *= 4.0;
                if lambda > 1e10 {
                    break 'outer;
                }
                continue;
            };
            let mut xn = x.clone();
            for (c, &i) in free.iter().enumerate() {
                xn[i] = (x[i] + delta[c]).clamp(lo[i], hi[i]);
            }
            evaluations += 1;
            match f(&xn) {
                Some(rn) if rn.len() == r.len() && cost_of(&rn) < cost => {
                    let cn = cost_of(&rn);
                    let gain = cost - cn;
                    (x, r, cost) = (xn, rn, cn);
                    lambda = (lambda / 3.0).max(1e-9);
                    if gain < opts.rel_tol * cost {
                        break 'outer;
                    }
                    break;
                }
                _ => {
                    lambda *= 4.0;
                    if lambda > 1e10 {
                        break 'outer;
                    }
                }
            }
        }
    }
    Some(LmResult {
        x,
        r,
        cost,
        iterations,
        evaluations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rosenbrock as residuals `(1 − x, 10(y − x²))`: LM reaches the minimum (1, 1);
    /// with `y` fixed at 4 it reaches the profile's minimiser `x = 2`; a central
    /// Jacobian equals the analytic one.
    #[test]
    fn lm_solves_rosenbrock_and_its_profile() {
        let f = |x: &[f64]| Some(vec![1.0 - x[0], 10.0 * (x[1] - x[0] * x[0])]);
        let (lo, hi) = ([-5.0, -5.0], [5.0, 5.0]);
        let opts = LmOptions {
            max_iters: 200,
            fd_step: 1e-6,
            central: true,
            rel_tol: 1e-15,
        };
        let res = levenberg_marquardt(&f, &[-1.2, 1.0], &[0, 1], &lo, &hi, &opts).unwrap();
        assert!(
            (res.x[0] - 1.0).abs() < 1e-6 && (res.x[1] - 1.0).abs() < 1e-6,
            "{:?}",
            res.x
        );
        let prof = levenberg_marquardt(&f, &[0.5, 4.0], &[0], &lo, &hi, &opts).unwrap();
        assert_eq!(prof.x[1], 4.0);
        assert!((prof.x[0] - 2.0).abs() < 1e-3, "{:?}", prof.x);
        let x = [0.3, -0.7];
        let r0 = f(&x).unwrap();
        let mut n = 0;
        let j = jacobian(&f, &x, &r0, &[0, 1], &lo, &hi, 1e-5, true, &mut n).unwrap();
        assert_eq!(n, 4);
        let exact = [[-1.0, 0.0], [-20.0 * x[0], 10.0]];
        for i in 0..2 {
            for k in 0..2 {
                assert!((j[(i, k)] - exact[i][k]).abs() < 1e-8);
            }
        }
        // At the upper bound the difference is one-sided, inside the box.
        let mut n = 0;
        let jb = jacobian(
            &f,
            &[5.0, 0.0],
            &f(&[5.0, 0.0]).unwrap(),
            &[0],
            &lo,
            &hi,
            1e-6,
            true,
            &mut n,
        )
        .unwrap();
        assert_eq!(n, 1);
        assert!((jb[(1, 0)] + 100.0).abs() < 1e-3, "{}", jb[(1, 0)]);
    }
}
