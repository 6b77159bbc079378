//! IPOPT (tested with 3.11.9 only) through its C interface `IpStdCInterface.h`, linked from the
//! system library (`-lipopt`; Debian `coinor-libipopt-dev`). The declarations below
//! are the seven functions and five callback types biodyn uses; [`solve`] is the safe
//! wrapper. The Hessian is IPOPT's limited-memory quasi-Newton approximation.

use std::ffi::{CString, c_int, c_void};

use super::{Iteration, Nlp, OcpError, Solution, violation};

type Number = f64;
type Index = c_int;
type Bool = c_int;

#[repr(C)]
struct ProblemInfo {
    _private: [u8; 0],
}

type EvalF = extern "C" fn(Index, *mut Number, Bool, *mut Number, *mut c_void) -> Bool;
type EvalGradF = extern "C" fn(Index, *mut Number, Bool, *mut Number, *mut c_void) -> Bool;
type EvalG = extern "C" fn(Index, *mut Number, Bool, Index, *mut Number, *mut c_void) -> Bool;
type EvalJacG = extern "C" fn(
    Index,
    *mut Number,
    Bool,
    Index,
    Index,
    *mut Index,
    *mut Index,
    *mut Number,
    *mut c_void,
) -> Bool;
type EvalH = extern "C" fn(
    Index,
    *mut Number,
    Bool,
    Number,
    Index,
    *mut Number,
    Bool,
    Index,
    *mut Index,
    *mut Index,
    *mut Number,
    *mut c_void,
) -> Bool;
type Intermediate = extern "C" fn(
    Index,
    Index,
    Number,
    Number,
    Number,
    Number,
    Number,
    Number,
    Number,
    Number,
    Index,
    *mut c_void,
) -> Bool;

#[link(name = "ipopt")]
unsafe extern "C" {
    fn CreateIpoptProblem(
        n: Index,
        x_l: *mut Number,
        x_u: *mut Number,
        m: Index,
        g_l: *mut Number,
        g_u: *mut Number,
        nele_jac: Index,
        nele_hess: Index,
        index_style: Index,
        eval_f: EvalF,
        eval_g: EvalG,
        eval_grad_f: EvalGradF,
        eval_jac_g: EvalJacG,
        eval_h: EvalH,
    ) -> *mut ProblemInfo;
    fn FreeIpoptProblem(p: *mut ProblemInfo);
    fn AddIpoptStrOption(p: *mut ProblemInfo, key: *const i8, val: *const i8) -> Bool;
    fn AddIpoptNumOption(p: *mut ProblemInfo, key: *const i8, val: Number) -> Bool;
    fn AddIpoptIntOption(p: *mut ProblemInfo, key: *const i8, val: c_int) -> Bool;
    fn SetIntermediateCallback(p: *mut ProblemInfo, cb: Intermediate) -> Bool;
    fn IpoptSolve(
        p: *mut ProblemInfo,
        x: *mut Number,
        g: *mut Number,
        obj_val: *mut Number,
        mult_g: *mut Number,
        mult_x_l: *mut Number,
        mult_x_u: *mut Number,
        user_data: *mut c_void,
    ) -> c_int;
}

/// Options of [`solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct IpoptOptions {
    /// Convergence tolerance (`tol`).
    pub tol: f64,
    /// Constraint violation tolerance (`constr_viol_tol`).
    pub constraint_tol: f64,
    pub max_iter: usize,
    /// IPOPT's own console output level (0 = silent).
    pub print_level: i32,
}

impl Default for IpoptOptions {
    fn default() -> Self {
        IpoptOptions {
            tol: 1e-8,
            constraint_tol: 1e-8,
            max_iter: 3000,
            print_level: 0,
        }
    }
}

struct Ctx<'a> {
    nlp: &'a mut dyn Nlp,
    pattern: Vec<(usize, usize)>,
    progress: &'a mut dyn FnMut(&Iteration),
    last: Iteration,
}

fn ctx<'a>(ud: *mut c_void) -> &'a mut Ctx<'a> {
    // SAFETY: `solve` passes a pointer to its live `Ctx` as user data.
    unsafe { &mut *(ud as *mut Ctx<'a>) }
}

fn slice<'a>(p: *mut Number, n: Index) -> &'a mut [Number] {
    if n <= 0 || p.is_null() {
        // An empty array may come as NULL, which `from_raw_parts_mut` does not allow.
        return &mut [];
    }
    // SAFETY: IPOPT passes arrays of the announced lengths.
    unsafe { std::slice::from_raw_parts_mut(p, n as usize) }
}

extern "C" fn eval_f(
    n: Index,
    x: *mut Number,
    _new: Bool,
    f: *mut Number,
    ud: *mut c_void,
) -> Bool {
    match ctx(ud).nlp.objective(slice(x, n)) {
        Some(v) => {
            // SAFETY: `f` points to one Number.
            unsafe { *f = v };
            1
        }
        None => 0,
    }
}

extern "C" fn eval_grad_f(
    n: Index,
    x: *mut Number,
    _new: Bool,
    g: *mut Number,
    ud: *mut c_void,
) -> Bool {
    ctx(ud).nlp.gradient(slice(x, n), slice(g, n)) as Bool
}

extern "C" fn eval_g(
    n: Index,
    x: *mut Number,
    _new: Bool,
    m: Index,
    g: *mut Number,
    ud: *mut c_void,
) -> Bool {
    ctx(ud).nlp.constraints(slice(x, n), slice(g, m)) as Bool
}

extern "C" fn eval_jac_g(
    n: Index,
    x: *mut Number,
    _new: Bool,
    _m: Index,
    nele: Index,
    rows: *mut Index,
    cols: *mut Index,
    values: *mut Number,
    ud: *mut c_void,
) -> Bool {
    let c = ctx(ud);
    if values.is_null() {
        if nele <= 0 || rows.is_null() || cols.is_null() {
            return 1;
        }
        // SAFETY: IPOPT passes index arrays of length `nele` when asking for the pattern.
        let (r, k) = unsafe {
            (
                std::slice::from_raw_parts_mut(rows, nele as usize),
                std::slice::from_raw_parts_mut(cols, nele as usize),
            )
        };
        for (i, (row, col)) in c.pattern.iter().enumerate() {
            r[i] = *row as Index;
            k[i] = *col as Index;
        }
        1
    } else {
        c.nlp.jacobian(slice(x, n), slice(values, nele)) as Bool
    }
}

/// Never called: the Hessian is approximated (`hessian_approximation = limited-memory`).
extern "C" fn eval_h(
    _n: Index,
    _x: *mut Number,
    _new_x: Bool,
    _obj_factor: Number,
    _m: Index,
    _lambda: *mut Number,
    _new_lambda: Bool,
    _nele: Index,
    _rows: *mut Index,
    _cols: *mut Index,
    _values: *mut Number,
    _ud: *mut c_void,
) -> Bool {
    0
}

extern "C" fn intermediate(
    _alg_mod: Index,
    iter: Index,
    obj: Number,
    inf_pr: Number,
    inf_du: Number,
    _mu: Number,
    _d_norm: Number,
    _reg: Number,
    _alpha_du: Number,
    _alpha_pr: Number,
    _ls: Index,
    ud: *mut c_void,
) -> Bool {
    let c = ctx(ud);
    c.last = Iteration {
        iteration: iter as usize,
        objective: obj,
        inf_primal: inf_pr,
        inf_dual: inf_du,
    };
    (c.progress)(&c.last);
    1
}

fn status_message(s: c_int) -> &'static str {
    match s {
        0 => "solve succeeded",
        1 => "solved to acceptable level",
        2 => "infeasible problem detected",
        3 => "search direction becomes too small",
        4 => "diverging iterates",
        5 => "user requested stop",
        6 => "feasible point found",
        -1 => "maximum number of iterations exceeded",
        -2 => "restoration failed",
        -3 => "error in step computation",
        -4 => "maximum CPU time exceeded",
        -10 => "not enough degrees of freedom",
        -11 => "invalid problem definition",
        -12 => "invalid option",
        -13 => "invalid number detected",
        _ => "internal error",
    }
}

/// Solve `nlp` from `x0` with IPOPT; `progress` is called once per iteration.
/// Errors name the IPOPT status, the iteration count and the constraint violation.
pub fn solve(
    nlp: &mut dyn Nlp,
    x0: &[f64],
    opts: &IpoptOptions,
    progress: &mut dyn FnMut(&Iteration),
) -> Result<Solution, OcpError> {
    let (n, m) = nlp.dims();
    if x0.len() != n || x0.iter().any(|v| !v.is_finite()) {
        return Err(OcpError::BadProblem(format!(
            "start has {} values (finite ones needed: {n})",
            x0.len()
        )));
    }
    let (mut xl, mut xu, mut gl, mut gu) = (vec![0.0; n], vec![0.0; n], vec![0.0; m], vec![0.0; m]);
    nlp.bounds(&mut xl, &mut xu, &mut gl, &mut gu);
    let big = |v: &mut Vec<f64>| v.iter_mut().for_each(|x| *x = x.clamp(-2e19, 2e19));
    big(&mut xl);
    big(&mut xu);
    big(&mut gl);
    big(&mut gu);
    let pattern = nlp.jacobian_pattern();
    if let Some((r, c)) = pattern.iter().find(|(r, c)| *r >= m || *c >= n) {
        return Err(OcpError::BadProblem(format!(
            "Jacobian entry ({r}, {c}) outside {m} × {n}"
        )));
    }
    let nele = pattern.len() as Index;
    let mut c = Ctx {
        nlp,
        pattern,
        progress,
        last: Iteration {
            iteration: 0,
            objective: f64::NAN,
            inf_primal: f64::NAN,
            inf_dual: f64::NAN,
        },
    };
    let mut x = x0.to_vec();
    let (mut g, mut lam) = (vec![0.0; m], vec![0.0; m]);
    let (mut zl, mut zu) = (vec![0.0; n], vec![0.0; n]);
    let mut obj = 0.0;
    let key = |s: &str| CString::new(s).expect("option name");
    // SAFETY: the arrays outlive the calls; `c` outlives `IpoptSolve`, which is the
    // only place the callbacks run; the problem is freed before returning.
    let status = unsafe {
        let p = CreateIpoptProblem(
            n as Index,
            xl.as_mut_ptr(),
            xu.as_mut_ptr(),
            m as Index,
            gl.as_mut_ptr(),
            gu.as_mut_ptr(),
            nele,
            0,
            0,
            eval_f,
            eval_g,
            eval_grad_f,
            eval_jac_g,
            eval_h,
        );
        if p.is_null() {
            return Err(OcpError::BadProblem("IPOPT refused the problem".into()));
        }
        let (hk, hv) = (key("hessian_approximation"), key("limited-memory"));
        AddIpoptStrOption(p, hk.as_ptr(), hv.as_ptr());
        AddIpoptNumOption(p, key("tol").as_ptr(), opts.tol);
        AddIpoptNumOption(p, key("constr_viol_tol").as_ptr(), opts.constraint_tol);
        AddIpoptIntOption(p, key("max_iter").as_ptr(), opts.max_iter as c_int);
        AddIpoptIntOption(p, key("print_level").as_ptr(), opts.print_level);
        let (sk, sv) = (key("sb"), key("yes"));
        AddIpoptStrOption(p, sk.as_ptr(), sv.as_ptr());
        SetIntermediateCallback(p, intermediate);
        let s = IpoptSolve(
            p,
            x.as_mut_ptr(),
            g.as_mut_ptr(),
            &mut obj,
            lam.as_mut_ptr(),
            zl.as_mut_ptr(),
            zu.as_mut_ptr(),
            &mut c as *mut Ctx as *mut c_void,
        );
        FreeIpoptProblem(p);
        s
    };
    let viol = violation(&g, &gl, &gu);
    if status == 0 || status == 1 {
        Ok(Solution {
            x,
            objective: obj,
            g,
            lambda: lam,
            iterations: c.last.iteration,
            constraint_violation: viol,
        })
    } else {
        Err(OcpError::SolverFailed {
            status,
            message: status_message(status).into(),
            iterations: c.last.iteration,
            constraint_violation: viol,
            objective: obj,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hock–Schittkowski 71: `min x₁x₄(x₁+x₂+x₃) + x₃`, `x₁x₂x₃x₄ ≥ 25`, `Σxᵢ² = 40`,
    /// `1 ≤ x ≤ 5`; optimum 17.0140171451 at (1, 4.7429994, 3.8211503, 1.3794082).
    struct Hs071 {
        /// With `infeasible`, `Σxᵢ² = 400` cannot hold inside the box.
        infeasible: bool,
    }

    impl Nlp for Hs071 {
        fn dims(&self) -> (usize, usize) {
            (4, 2)
        }
        fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
            xl.fill(1.0);
            xu.fill(5.0);
            let r = if self.infeasible { 400.0 } else { 40.0 };
            gl.copy_from_slice(&[25.0, r]);
            gu.copy_from_slice(&[f64::INFINITY, r]);
        }
        fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
            (0..8).map(|k| (k / 4, k % 4)).collect()
        }
        fn objective(&mut self, x: &[f64]) -> Option<f64> {
            Some(x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2])
        }
        fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> bool {
            let s = x[0] + x[1] + x[2];
            g.copy_from_slice(&[
                x[3] * s + x[0] * x[3],
                x[0] * x[3],
                x[0] * x[3] + 1.0,
                x[0] * s,
            ]);
            true
        }
        fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> bool {
            g[0] = x.iter().product();
            g[1] = x.iter().map(|v| v * v).sum();
            true
        }
        fn jacobian(&mut self, x: &[f64], v: &mut [f64]) -> bool {
            let p: f64 = x.iter().product();
            for k in 0..4 {
                v[k] = p / x[k];
                v[4 + k] = 2.0 * x[k];
            }
            true
        }
    }

    #[test]
    fn ipopt_solves_hs071_and_reports_an_infeasible_problem() {
        let mut iters = 0;
        let s = solve(
            &mut Hs071 { infeasible: false },
            &[1.0, 5.0, 5.0, 1.0],
            &IpoptOptions {
                tol: 1e-10,
                constraint_tol: 1e-10,
                ..IpoptOptions::default()
            },
            &mut |_| iters += 1,
        )
        .unwrap();
        assert!(
            (s.objective - 17.014_017_145_1).abs() < 1e-6,
            "{}",
            s.objective
        );
        let x = [1.0, 4.742_999_6, 3.821_150_3, 1.379_408_2];
        for k in 0..4 {
            assert!((s.x[k] - x[k]).abs() < 1e-5, "x{k} = {}", s.x[k]);
        }
        // IPOPT relaxes bounds by `bound_relax_factor` (1e-8 relative): g₁ ≥ 25 − 2.5e-7.
        assert!(s.constraint_violation < 1e-6, "{}", s.constraint_violation);
        println!(
            "HS071: f = {:.10}, {} iterations, violation {:.2e}",
            s.objective, s.iterations, s.constraint_violation
        );
        assert!(iters > 3 && s.iterations + 1 == iters);
        let e = solve(
            &mut Hs071 { infeasible: true },
            &[1.0, 5.0, 5.0, 1.0],
            &IpoptOptions::default(),
            &mut |_| {},
        )
        .unwrap_err();
        match e {
            OcpError::SolverFailed {
                constraint_violation,
                iterations,
                ..
            } => assert!(constraint_violation > 1.0 && iterations > 0, "{e}"),
            other => panic!("{other}"),
        }
    }
}
