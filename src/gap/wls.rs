//! Whitened least squares on the G2 residual: the twin's weights, the normal
//! equations of an effect set on every held-out unit and replica, the fit with its
//! prior, the held-out gain and its null, and principal angles between signature sets
//! (`docs/methods/gap.md` §5).

use nalgebra::{DMatrix, DVector};

use super::GapSession;
use super::channels::TrialChannels;
use super::effects::Signature;
use super::twin::Twin;

/// Half-width of the moving average of the twin variance (s).
pub const WEIGHT_HALF_WINDOW_S: f64 = 0.1;
/// Time blocks of a single-trial session.
pub const TIME_BLOCKS: usize = 4;
/// One column of a stacked effect set: the effect's signature per trial, the
/// parameter index and its display → SI scale.
pub(super) type Column<'a> = (&'a [Signature], usize, f64);

/// Whitened data of a session.
pub(super) struct Data {
    /// Weights per trial, frame, component (0 where invalid).
    pub(super) w: Vec<Vec<[f64; 6]>>,
    /// Observed residual (0 where invalid).
    pub(super) r: Vec<Vec<[f64; 6]>>,
    /// Twin residuals `[replica][trial]`.
    pub(super) rt: Vec<Vec<Vec<[f64; 6]>>>,
    /// Held-out units: trial and frame range.
    pub(super) units: Vec<(usize, std::ops::Range<usize>, String)>,
}

pub(super) fn clean(r: &[f64; 6]) -> [f64; 6] {
    r.map(|x| if x.is_finite() { x } else { 0.0 })
}

pub(super) fn prepare(session: &GapSession, ch: &[TrialChannels], twin: &Twin) -> Data {
    let nt = ch.len();
    // The first half of the replicas gives the weights, the second half the null
    // statistics: a cost weighted by variances estimated from the same replicas would
    // be biased low against the observed one (E[1/σ̂²] > 1/σ²).
    let nw = twin.replicas.len() / 2;
    let (for_weights, for_null) = twin.replicas.split_at(nw);
    let mut w = Vec::with_capacity(nt);
    let mut r = Vec::with_capacity(nt);
    for (i, c) in ch.iter().enumerate() {
        let n = c.n_frames();
        let mut var = vec![[0.0; 6]; n];
        let mut ok = vec![false; n];
        for k in 0..n {
            ok[k] = c.valid(k)
                && twin.replicas.iter().all(|rep| {
                    rep[i]
                        .residual
                        .get(k)
                        .is_some_and(|x| x.iter().all(|v| v.is_finite()))
                });
            if ok[k] {
                for rep in for_weights {
                    for j in 0..6 {
                        var[k][j] += rep[i].residual[k][j].powi(2) / nw as f64;
                    }
                }
            }
        }
        let half = (WEIGHT_HALF_WINDOW_S * c.rate_hz).round() as usize;
        let mut wt = vec![[0.0; 6]; n];
        for k in 0..n {
            if !ok[k] {
                continue;
            }
            let (a, b) = (k.saturating_sub(half), (k + half + 1).min(n));
            for j in 0..6 {
                let (mut s, mut m) = (0.0, 0usize);
                for kk in a..b {
                    if ok[kk] {
                        s += var[kk][j];
                        m += 1;
                    }
                }
                let v = s / m.max(1) as f64;
                wt[k][j] = if v > 0.0 { 1.0 / v } else { 0.0 };
            }
        }
        w.push(wt);
        r.push(c.residual.iter().map(clean).collect());
    }
    let rt = for_null
        .iter()
        .map(|rep| {
            rep.iter()
                .map(|c| c.residual.iter().map(clean).collect())
                .collect()
        })
        .collect();
    let units = if nt >= 2 {
        (0..nt)
            .map(|i| (i, 0..ch[i].n_frames(), session.trials[i].name.clone()))
            .collect()
    } else {
        let n = ch[0].n_frames();
        (0..TIME_BLOCKS)
            .map(|b| {
                (
                    0,
                    b * n / TIME_BLOCKS..(b + 1) * n / TIME_BLOCKS,
                    format!("{} block {}", session.trials[0].name, b + 1),
                )
            })
            .collect()
    };
    Data { w, r, rt, units }
}

/// Normal equations of one effect set on every unit: `A_u`, `b_u`, `c_u`, and per
/// replica `b_uρ`, `c_uρ`.
pub(super) struct Normal {
    pub(super) a: Vec<DMatrix<f64>>,
    pub(super) b: Vec<DVector<f64>>,
    pub(super) c: Vec<f64>,
    pub(super) bt: Vec<Vec<DVector<f64>>>,
    pub(super) ct: Vec<Vec<f64>>,
    pub(super) prior: DVector<f64>,
}

pub(super) fn normal(d: &Data, cols: &[Column], prior_sd: &[f64]) -> Normal {
    // cols: (signature per trial, parameter index, display→SI scale)
    let p = cols.len();
    let nu = d.units.len();
    let nr = d.rt.len();
    let mut out = Normal {
        a: vec![DMatrix::zeros(p, p); nu],
        b: vec![DVector::zeros(p); nu],
        c: vec![0.0; nu],
        bt: vec![vec![DVector::zeros(p); nu]; nr],
        ct: vec![vec![0.0; nu]; nr],
        prior: DVector::from_iterator(p, prior_sd.iter().map(|s| 1.0 / (s * s))),
    };
    let mut jk = vec![[0.0; 6]; p];
    for (u, (ti, range, _)) in d.units.iter().enumerate() {
        for k in range.clone() {
            let w = d.w[*ti][k];
            if w.iter().all(|x| *x == 0.0) {
                continue;
            }
            for (j, (sig, pi, s)) in cols.iter().enumerate() {
                jk[j] = sig[*ti][*pi][k].map(|x| x * s);
            }
            let r = d.r[*ti][k];
            for c in 0..6 {
                out.c[u] += w[c] * r[c] * r[c];
                for i in 0..p {
                    let wi = w[c] * jk[i][c];
                    out.b[u][i] += wi * r[c];
                    for j in 0..=i {
                        out.a[u][(i, j)] += wi * jk[j][c];
                    }
                }
                for (rep, rt) in d.rt.iter().enumerate() {
                    let x = rt[*ti][k][c];
                    out.ct[rep][u] += w[c] * x * x;
                    for i in 0..p {
                        out.bt[rep][u][i] += w[c] * jk[i][c] * x;
                    }
                }
            }
        }
        for i in 0..p {
            for j in 0..i {
                out.a[u][(j, i)] = out.a[u][(i, j)];
            }
        }
    }
    out
}

pub(super) fn solve_sym(a: &DMatrix<f64>, b: &DVector<f64>) -> DVector<f64> {
    a.clone()
        .cholesky()
        .map(|c| c.solve(b))
        .or_else(|| a.clone().lu().solve(b))
        .unwrap_or_else(|| DVector::zeros(b.len()))
}

#[derive(Clone)]
pub(super) struct SetStats {
    pub(super) theta: DVector<f64>,
    pub(super) theta_twin_sd: DVector<f64>,
    pub(super) theta_jack_sd: DVector<f64>,
    pub(super) delta_in: f64,
    pub(super) dh: f64,
    pub(super) dh_units: Vec<f64>,
    pub(super) theta_loo: Vec<DVector<f64>>,
    pub(super) null_mean: f64,
    pub(super) null_sd: f64,
    pub(super) cost_after_twin: Vec<f64>,
}

pub(super) fn stats(nm: &Normal) -> SetStats {
    let nu = nm.a.len();
    let p = nm.prior.len();
    let a_all =
        nm.a.iter()
            .fold(DMatrix::from_diagonal(&nm.prior), |acc, a| acc + a);
    let sum_b = |b: &[DVector<f64>], skip: Option<usize>| {
        b.iter()
            .enumerate()
            .filter(|(u, _)| Some(*u) != skip)
            .fold(DVector::zeros(p), |acc, (_, x)| acc + x)
    };
    let gain =
        |th: &DVector<f64>, a: &DMatrix<f64>, b: &DVector<f64>| 2.0 * th.dot(b) - th.dot(&(a * th));
    let theta = solve_sym(&a_all, &sum_b(&nm.b, None));
    let delta_in: f64 = (0..nu).map(|u| gain(&theta, &nm.a[u], &nm.b[u])).sum();
    let mut theta_loo = Vec::with_capacity(nu);
    let mut a_loo = Vec::with_capacity(nu);
    for u in 0..nu {
        let a = &a_all - &nm.a[u];
        theta_loo.push(solve_sym(&a, &sum_b(&nm.b, Some(u))));
        a_loo.push(a);
    }
    let dh_units: Vec<f64> = (0..nu)
        .map(|u| gain(&theta_loo[u], &nm.a[u], &nm.b[u]))
        .collect();
    let dh = dh_units.iter().sum();
    // Twin null.
    let mut null = Vec::with_capacity(nm.bt.len());
    let mut twin_theta = Vec::with_capacity(nm.bt.len());
    let mut cost_after_twin = Vec::with_capacity(nm.bt.len());
    for (bt, ct) in nm.bt.iter().zip(&nm.ct) {
        let mut h = 0.0;
        for u in 0..nu {
            let th = solve_sym(&a_loo[u], &sum_b(bt, Some(u)));
            h += gain(&th, &nm.a[u], &bt[u]);
        }
        null.push(h);
        let th = solve_sym(&a_all, &sum_b(bt, None));
        let g: f64 = (0..nu).map(|u| gain(&th, &nm.a[u], &bt[u])).sum();
        cost_after_twin.push(ct.iter().sum::<f64>() - g);
        twin_theta.push(th);
    }
    let (null_mean, null_sd) = mean_sd(&null);
    let theta_twin_sd = DVector::from_fn(p, |i, _| {
        mean_sd(&twin_theta.iter().map(|t| t[i]).collect::<Vec<_>>()).1
    });
    let theta_jack_sd = DVector::from_fn(p, |i, _| {
        if nu < 2 {
            return 0.0;
        }
        let m = theta_loo.iter().map(|t| t[i]).sum::<f64>() / nu as f64;
        ((nu - 1) as f64 / nu as f64 * theta_loo.iter().map(|t| (t[i] - m).powi(2)).sum::<f64>())
            .sqrt()
    });
    SetStats {
        theta,
        theta_twin_sd,
        theta_jack_sd,
        delta_in,
        dh,
        dh_units,
        theta_loo,
        null_mean,
        null_sd,
        cost_after_twin,
    }
}

/// Mean and SD (n − 1).
pub fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    if x.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let m = x.iter().sum::<f64>() / n;
    let v = if x.len() > 1 {
        x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (m, v.sqrt())
}

/// Largest canonical correlation between two whitened signature sets (pooled over
/// units).
pub(super) fn principal_cos(d: &Data, a: &[Column], b: &[Column]) -> f64 {
    let mut cols = a.to_vec();
    cols.extend_from_slice(b);
    let nm = normal(
        &Data {
            w: d.w.clone(),
            r: d.r.clone(),
            rt: vec![],
            units: d.units.clone(),
        },
        &cols,
        &vec![1.0; cols.len()],
    );
    let g =
        nm.a.iter()
            .fold(DMatrix::zeros(cols.len(), cols.len()), |acc, x| acc + x);
    let (pa, pb) = (a.len(), b.len());
    let gaa = g.view((0, 0), (pa, pa)).into_owned();
    let gbb = g.view((pa, pa), (pb, pb)).into_owned();
    let gab = g.view((0, pa), (pa, pb)).into_owned();
    let (Some(ca), Some(cb)) = (gaa.cholesky(), gbb.cholesky()) else {
        return f64::NAN;
    };
    let la_inv = ca
        .l()
        .try_inverse()
        .unwrap_or_else(|| DMatrix::zeros(pa, pa));
    let lb_inv = cb
        .l()
        .try_inverse()
        .unwrap_or_else(|| DMatrix::zeros(pb, pb));
    let m = la_inv * gab * lb_inv.transpose();
    m.singular_values()
        .iter()
        .copied()
        .fold(0.0, f64::max)
        .min(1.0)
}
