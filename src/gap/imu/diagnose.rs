//! The G4 diagnosis of an arm study: twin, gap map, screening on held-out trials,
//! refit through the processing, confounds, shrinkage and the verdict.
//!
//! The whitened least squares mirror `gap::wls` on 18 components per frame (3
//! sensors × gyroscope and accelerometer axes) instead of the 6 of the root residual:
//! weights `1/σ²` per frame and component from the first half of the twin's replicas
//! (moving average over ±0.1 s), the null statistics from the second half; held-out
//! units are trials (leave-one-trial-out) or, for a single trial, four time blocks.

use nalgebra::{DMatrix, DVector};

use super::effects::{ImuEffect, library};
use super::signals::{
    ModelSensor, PHASES, Rng, SensorNoise, measure_noise, model_sensors, phases, residual,
    twin_sensor,
};
use super::{ArmFitter, ArmGapTrial, ImuGapError, N_COMP, QUANTITIES};
use crate::gap::channels::{BANDS, bands};
use crate::gap::diagnose::{
    Confound, EffectResult, Estimate, GapThresholds, MapRow, Shrinkage, Verdict, gap_thresholds,
};
use crate::io::imu::{G, ImuSensor};

/// Half-width of the moving average of the twin variance (s).
pub const WEIGHT_HALF_WINDOW_S: f64 = 0.1;
/// Time blocks of a single-trial study.
pub const TIME_BLOCKS: usize = 4;
/// Relative model error added to every 90 % half-width, times the norm of the
/// effect's estimate: the refit estimates of effects injected into synthetic studies
/// came within 0.5 % (biases), 0.8 % (misalignment) and 5.7 % (a 15 ms time offset)
/// of the truth while their noise SDs were 0.1–2 % (`tests/integration/gap_imu.rs`;
/// the fitted motion and sensor position absorb part of each effect, and a time offset
/// is resolved through the 128 Hz resampling); 10 % covers the worst of them.
pub const MODEL_ERROR: f64 = 0.10;
/// Principal-angle cosine above which two effects are reported as confounded.
pub const CONFOUND_COS: f64 = 0.9;

/// Options of an IMU diagnosis.
#[derive(Debug, Clone)]
pub struct ImuDiagnosisOptions {
    /// Twin replicas (half weigh, half give the null).
    pub replicas: usize,
    /// Threads for the twin and the signatures.
    pub jobs: usize,
    /// Seed of the twin noise.
    pub seed: u64,
    /// Restrict the library to effects whose name starts with one of these.
    pub effects: Option<Vec<String>>,
    /// Held-out z (against the twin's null) an effect needs to be accepted (3, as the
    /// inverse diagnosis).
    pub z_accept: f64,
    /// Family-wise false-gap rate of the gap test (cost gate and cell gate, each at
    /// half of it; `gap::diagnose::gap_thresholds`).
    pub false_gap_rate: f64,
    /// Least held-out fraction of the structured gap the selection must close for
    /// `explained`.
    pub min_closed: f64,
    /// Most effects selected together.
    pub max_selected: usize,
    /// Gauss–Newton (chord) iterations of the refit through the processing.
    pub refit_iterations: usize,
}

impl Default for ImuDiagnosisOptions {
    fn default() -> Self {
        ImuDiagnosisOptions {
            replicas: 30,
            jobs: 2,
            seed: 16,
            effects: None,
            z_accept: 3.0,
            false_gap_rate: 0.01,
            min_closed: 0.5,
            max_selected: 3,
            refit_iterations: 3,
        }
    }
}

/// The IMU diagnosis of a study.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ArmDiagnosis {
    /// Verdict.
    pub verdict: Verdict,
    /// One paragraph a lab person can act on.
    pub text: String,
    /// Measured white noise per trial and sensor.
    pub noise: Vec<[SensorNoise; 3]>,
    /// Fitted in-plane sensor positions per trial and sensor (m).
    pub sensor_positions_m: Vec<[[f64; 2]; 3]>,
    /// Twin replicas.
    pub replicas: usize,
    /// Weighted cost and the twin's mean / SD.
    pub cost: f64,
    /// See [`ArmDiagnosis::cost`].
    pub twin_cost_mean: f64,
    /// See [`ArmDiagnosis::cost`].
    pub twin_cost_sd: f64,
    /// Cost z before and after the selected effects.
    pub z_gap: f64,
    /// See [`ArmDiagnosis::z_gap`].
    pub z_after: f64,
    /// Largest cell z of the gap map.
    pub max_cell_z: f64,
    /// Largest cell z after the selected effects are corrected.
    pub max_cell_z_after: f64,
    /// Gap-test thresholds from the twin.
    pub thresholds: GapThresholds,
    /// Selected effects in selection order.
    pub selected: Vec<String>,
    /// Held-out structured-gap fraction closed by the selection.
    pub closed_fraction: f64,
    /// Single effects ranked by held-out z (the selected ones carry the refit).
    pub effects: Vec<EffectResult>,
    /// Confound report.
    pub confounds: Vec<Confound>,
    /// Held-out shrinkage per unit, sensor and quantity.
    pub shrinkage: Vec<Shrinkage>,
    /// Gap map.
    pub map: Vec<MapRow>,
    /// Cells after the correction (same order as `map`).
    pub map_after: Vec<MapRow>,
    /// Processing runs and wall times (s).
    pub fits: usize,
    /// See [`ArmDiagnosis::fits`].
    pub twin_seconds: f64,
    /// See [`ArmDiagnosis::fits`].
    pub seconds: f64,
}

type Res = Vec<[f64; N_COMP]>;

struct Base {
    model: [ModelSensor; 3],
    r: Res,
    phase: Vec<usize>,
    noise: [SensorNoise; 3],
    rate_hz: f64,
}

fn run_fit(
    fitter: &dyn ArmFitter,
    i: usize,
    name: &str,
    sensors: &[ImuSensor; 3],
) -> Result<(super::ArmFit, [ModelSensor; 3], Res), ImuGapError> {
    let fit = fitter.fit(i, sensors).map_err(|message| ImuGapError::Fit {
        trial: name.to_string(),
        message,
    })?;
    let model = model_sensors(&fit, &fit.measured);
    let r = residual(&fit.measured, &model);
    Ok((fit, model, r))
}

fn residual_of(
    fitter: &dyn ArmFitter,
    i: usize,
    name: &str,
    sensors: &[ImuSensor; 3],
    n: usize,
) -> Result<Res, ImuGapError> {
    let (_, _, r) = run_fit(fitter, i, name, sensors)?;
    if r.len() != n {
        return Err(ImuGapError::Input(format!(
            "trial {name}: a perturbed run has {} frames, the trial {n} (the common clock moved)",
            r.len()
        )));
    }
    Ok(r)
}

/// Run `f` on `0..n` with `jobs` threads, results in order.
fn par_map<T: Send>(
    n: usize,
    jobs: usize,
    f: impl Fn(usize) -> Result<T, ImuGapError> + Sync,
) -> Result<Vec<T>, ImuGapError> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let mut out: Vec<Option<Result<T, ImuGapError>>> = (0..n).map(|_| None).collect();
    let slots = std::sync::Mutex::new(&mut out);
    std::thread::scope(|s| {
        for _ in 0..jobs.clamp(1, n.max(1)) {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    if k >= n {
                        break;
                    }
                    let v = f(k);
                    slots.lock().expect("no panic")[k] = Some(v);
                }
            });
        }
    });
    out.into_iter()
        .map(|x| x.expect("every item ran"))
        .collect()
}

fn clean(r: &[f64; N_COMP]) -> [f64; N_COMP] {
    r.map(|x| if x.is_finite() { x } else { 0.0 })
}

/// Mean and SD (n − 1).
fn mean_sd(x: &[f64]) -> (f64, f64) {
    crate::gap::wls::mean_sd(x)
}

/// Display scale of component `c` (SI → deg/s or mg).
fn display(c: usize) -> f64 {
    if c % 6 < 3 {
        180.0 / std::f64::consts::PI
    } else {
        1.0 / (1e-3 * G)
    }
}

/// Whitened data.
struct Wls {
    w: Vec<Vec<[f64; N_COMP]>>,
    r: Vec<Res>,
    rt: Vec<Vec<Res>>,
    units: Vec<(usize, std::ops::Range<usize>, String)>,
}

fn prepare(names: &[String], base: &[Base], twin: &[Vec<Res>]) -> Wls {
    let nw = twin.len() / 2;
    let (for_w, for_null) = twin.split_at(nw);
    let mut w = Vec::new();
    let mut r = Vec::new();
    for (i, b) in base.iter().enumerate() {
        let n = b.r.len();
        let mut var = vec![[0.0; N_COMP]; n];
        let mut ok = vec![[false; N_COMP]; n];
        for f in 0..n {
            for c in 0..N_COMP {
                ok[f][c] = b.r[f][c].is_finite() && twin.iter().all(|rep| rep[i][f][c].is_finite());
                if ok[f][c] {
                    var[f][c] = for_w.iter().map(|rep| rep[i][f][c].powi(2)).sum::<f64>()
                        / nw.max(1) as f64;
                }
            }
        }
        let half = (WEIGHT_HALF_WINDOW_S * b.rate_hz).round() as usize;
        let mut wt = vec![[0.0; N_COMP]; n];
        for f in 0..n {
            let (a, e) = (f.saturating_sub(half), (f + half + 1).min(n));
            for c in 0..N_COMP {
                if !ok[f][c] {
                    continue;
                }
                let (mut s, mut m) = (0.0, 0usize);
                for ff in a..e {
                    if ok[ff][c] {
                        s += var[ff][c];
                        m += 1;
                    }
                }
                let v = s / m.max(1) as f64;
                wt[f][c] = if v > 0.0 { 1.0 / v } else { 0.0 };
            }
        }
        w.push(wt);
        r.push(b.r.iter().map(clean).collect());
    }
    let rt = for_null
        .iter()
        .map(|rep| rep.iter().map(|t| t.iter().map(clean).collect()).collect())
        .collect();
    let units = if base.len() >= 2 {
        (0..base.len())
            .map(|i| (i, 0..base[i].r.len(), names[i].clone()))
            .collect()
    } else {
        let n = base[0].r.len();
        (0..TIME_BLOCKS)
            .map(|k| {
                (
                    0,
                    k * n / TIME_BLOCKS..(k + 1) * n / TIME_BLOCKS,
                    format!("{} block {}", names[0], k + 1),
                )
            })
            .collect()
    };
    Wls { w, r, rt, units }
}

/// One column: per trial the signature (residual per unit display parameter).
type Col = Vec<Res>;

struct Normal {
    a: Vec<DMatrix<f64>>,
    b: Vec<DVector<f64>>,
    c: Vec<f64>,
    bt: Vec<Vec<DVector<f64>>>,
    ct: Vec<Vec<f64>>,
    prior: DVector<f64>,
}

fn normal(d: &Wls, cols: &[&Col], prior_sd: &[f64]) -> Normal {
    let m = cols.len();
    let nr = d.rt.len();
    let mut out = Normal {
        a: vec![],
        b: vec![],
        c: vec![],
        bt: vec![],
        ct: vec![],
        prior: DVector::from_iterator(m, prior_sd.iter().map(|s| 1.0 / (s * s))),
    };
    for (i, range, _) in &d.units {
        let mut a = DMatrix::zeros(m, m);
        let mut b = DVector::zeros(m);
        let mut c = 0.0;
        let mut bt = vec![DVector::zeros(m); nr];
        let mut ct = vec![0.0; nr];
        for f in range.clone() {
            for k in 0..N_COMP {
                let w = d.w[*i][f][k];
                if w == 0.0 {
                    continue;
                }
                let r = d.r[*i][f][k];
                c += w * r * r;
                for (rho, rep) in d.rt.iter().enumerate() {
                    let x = rep[*i][f][k];
                    ct[rho] += w * x * x;
                }
                for p in 0..m {
                    let jp = cols[p][*i][f][k];
                    if jp == 0.0 {
                        continue;
                    }
                    b[p] += w * jp * r;
                    for (rho, rep) in d.rt.iter().enumerate() {
                        bt[rho][p] += w * jp * rep[*i][f][k];
                    }
                    for q in p..m {
                        a[(p, q)] += w * jp * cols[q][*i][f][k];
                    }
                }
            }
        }
        for p in 0..m {
            for q in 0..p {
                a[(p, q)] = a[(q, p)];
            }
        }
        out.a.push(a);
        out.b.push(b);
        out.c.push(c);
        out.bt.push(bt);
        out.ct.push(ct);
    }
    out
}

fn solve(a: &DMatrix<f64>, b: &DVector<f64>) -> DVector<f64> {
    a.clone()
        .cholesky()
        .map(|c| c.solve(b))
        .or_else(|| a.clone().pseudo_inverse(1e-12).ok().map(|p| p * b))
        .unwrap_or_else(|| DVector::zeros(b.len()))
}

/// Fit and held-out statistics of one set.
struct SetStats {
    theta: DVector<f64>,
    theta_twin: Vec<DVector<f64>>,
    theta_loo: Vec<DVector<f64>>,
    /// Held-out gain, observed and per null replica.
    gain: f64,
    gain_twin: Vec<f64>,
    /// In-sample cost removed.
    delta_in: f64,
    /// Per unit held-out `θ_{−u}`.
    a_tot: DMatrix<f64>,
}

fn stats(nm: &Normal) -> SetStats {
    let m = nm.prior.len();
    let nr = nm.ct.first().map_or(0, |c| c.len());
    let mut a_tot = DMatrix::from_diagonal(&nm.prior);
    let mut b_tot = DVector::zeros(m);
    let mut bt_tot = vec![DVector::zeros(m); nr];
    for u in 0..nm.a.len() {
        a_tot += &nm.a[u];
        b_tot += &nm.b[u];
        for rho in 0..nr {
            bt_tot[rho] += &nm.bt[u][rho];
        }
    }
    let theta = solve(&a_tot, &b_tot);
    let theta_twin: Vec<DVector<f64>> = bt_tot.iter().map(|b| solve(&a_tot, b)).collect();
    let delta_in = (2.0 * theta.dot(&b_tot)
        - (theta.transpose() * (&a_tot - DMatrix::from_diagonal(&nm.prior)) * &theta)[0])
        .max(0.0);
    let mut gain = 0.0;
    let mut gain_twin = vec![0.0; nr];
    let mut theta_loo = Vec::new();
    for u in 0..nm.a.len() {
        let a = &a_tot - &nm.a[u];
        let th = solve(&a, &(&b_tot - &nm.b[u]));
        gain += 2.0 * th.dot(&nm.b[u]) - (th.transpose() * &nm.a[u] * &th)[0];
        for rho in 0..nr {
            let t = solve(&a, &(&bt_tot[rho] - &nm.bt[u][rho]));
            gain_twin[rho] += 2.0 * t.dot(&nm.bt[u][rho]) - (t.transpose() * &nm.a[u] * &t)[0];
        }
        theta_loo.push(th);
    }
    SetStats {
        theta,
        theta_twin,
        theta_loo,
        gain,
        gain_twin,
        delta_in,
        a_tot,
    }
}

/// The gap gate's statistic of one trial: per sensor and quantity, the residual's
/// energy below 10 Hz over its energy above 10 Hz, summed. The IMU effects act below
/// 10 Hz (biases, misalignment, offsets of a motion filtered at 8 Hz), the white noise
/// everywhere; the ratio does not depend on the noise level, so an error of the
/// measured noise SD (a few % from a short still interval) does not open the gate,
/// as it would on the weighted cost (its twin SD is `√(2N)/N`, 0.7 % for 40 000
/// residual values).
fn band_ratio(r: &Res, rate_hz: f64) -> f64 {
    let mut total = 0.0;
    for k in 0..3 {
        for q in 0..2 {
            let (mut lo, mut hi) = (0.0, 0.0);
            for a in 0..3 {
                let c = 6 * k + 3 * q + a;
                let x: Vec<f64> = r.iter().map(|v| v[c]).collect();
                let b = bands(&x, rate_hz);
                for f in 0..x.len() {
                    let (l, h) = (b[0][f] + b[1][f], b[2][f]);
                    if l.is_finite() && h.is_finite() {
                        lo += l * l;
                        hi += h * h;
                    }
                }
            }
            if hi > 0.0 {
                total += lo / hi;
            }
        }
    }
    total
}

/// Largest canonical correlation between two whitened column sets.
fn principal_cos(d: &Wls, a: &[&Col], b: &[&Col]) -> f64 {
    let rows: usize = d.w.iter().map(|w| w.len() * N_COMP).sum();
    let build = |cols: &[&Col]| {
        let mut m = DMatrix::zeros(rows, cols.len());
        let mut row = 0;
        for (i, w) in d.w.iter().enumerate() {
            for f in 0..w.len() {
                for k in 0..N_COMP {
                    let s = w[f][k].sqrt();
                    for (j, c) in cols.iter().enumerate() {
                        m[(row, j)] = s * c[i][f][k];
                    }
                    row += 1;
                }
            }
        }
        m
    };
    let qa = build(a).qr().q();
    let qb = build(b).qr().q();
    let s = (qa.transpose() * qb).singular_values();
    s.iter().cloned().fold(0.0, f64::max).min(1.0)
}

/// RMS of the 3 axes of (sensor, quantity) over frames where `mask`.
fn cells_of(r: &Res, phase: &[usize], rate_hz: f64) -> Vec<f64> {
    // Bands of every component.
    let comp_bands: Vec<[Vec<f64>; 3]> = (0..N_COMP)
        .map(|c| {
            let x: Vec<f64> = r.iter().map(|v| v[c]).collect();
            bands(&x, rate_hz)
        })
        .collect();
    let mut out = Vec::with_capacity(6 * PHASES.len() * 3);
    for k in 0..3 {
        for q in 0..2 {
            for p in 0..PHASES.len() {
                for b in 0..3 {
                    let (mut s, mut m) = (0.0, 0usize);
                    for f in 0..r.len() {
                        if phase[f] != p {
                            continue;
                        }
                        let mut e = 0.0;
                        let mut ok = true;
                        for a in 0..3 {
                            let c = 6 * k + 3 * q + a;
                            let v = comp_bands[c][b][f] * display(c);
                            ok &= v.is_finite();
                            e += v * v;
                        }
                        if ok {
                            s += e;
                            m += 1;
                        }
                    }
                    out.push(if m > 0 {
                        (s / m as f64).sqrt()
                    } else {
                        f64::NAN
                    });
                }
            }
        }
    }
    out
}

fn cell_labels() -> Vec<(usize, usize, usize, usize)> {
    let mut v = Vec::new();
    for k in 0..3 {
        for q in 0..2 {
            for p in 0..PHASES.len() {
                for b in 0..3 {
                    v.push((k, q, p, b));
                }
            }
        }
    }
    v
}

fn separate_by(a: &ImuEffect, b: &ImuEffect) -> String {
    use super::effects::ImuEffectKind::*;
    let has = |k| a.kind == k || b.kind == k;
    if has(Misalignment) && has(AccelBias) {
        "a trial that holds two different postures (turn the segment by ≥ 45° between rests): a bias stays, the misaligned gravity turns".into()
    } else if has(TimeOffset) {
        "a sharp common event (a tap on all sensors, a fast swing) separates a time offset from slower effects".into()
    } else if has(GyroBias) && has(Misalignment) {
        "movements about more than one axis (the misaligned rate follows the motion, a bias does not)".into()
    } else {
        "a trial of another speed or posture range that moves the two signatures apart".into()
    }
}

/// Diagnose the IMU gap of an arm study.
pub fn diagnose_arm(
    trials: &[ArmGapTrial],
    fitter: &dyn ArmFitter,
    opts: &ImuDiagnosisOptions,
) -> Result<ArmDiagnosis, ImuGapError> {
    let t0 = std::time::Instant::now();
    if trials.is_empty() {
        return Err(ImuGapError::Input("the study has no trial".into()));
    }
    if opts.replicas < 4 {
        return Err(ImuGapError::Input(format!(
            "replicas must be at least 4 (half weigh, half give the null), got {}",
            opts.replicas
        )));
    }
    let names: Vec<String> = trials.iter().map(|t| t.name.clone()).collect();
    let jobs = opts.jobs.max(1);
    let mut fits = 0usize;
    // 1. The fitted trials.
    let mut base = Vec::new();
    let mut base_fits = Vec::new();
    for (i, t) in trials.iter().enumerate() {
        let (fit, model, r) = run_fit(fitter, i, &t.name, &t.sensors)?;
        fits += 1;
        if fit.reference.end <= fit.reference.start + 4 {
            return Err(ImuGapError::Input(format!(
                "trial {}: the reference interval holds fewer than 5 frames (the noise is measured there)",
                t.name
            )));
        }
        let t_ref = (
            fit.start_device_s + fit.reference.start as f64 / fit.rate_hz,
            fit.start_device_s + (fit.reference.end - 1) as f64 / fit.rate_hz,
        );
        let noise = std::array::from_fn(|k| measure_noise(&t.sensors[k], t_ref.0, t_ref.1));
        base.push(Base {
            phase: phases(&fit),
            rate_hz: fit.rate_hz,
            model,
            r,
            noise,
        });
        // The fit gives the twin its clock.
        base_fits.push(fit);
    }
    let nt = trials.len();
    // The fitted model's own noise-free recording (the model at the raw time stamps):
    // signatures and the nonlinear refit are taken on it, so that neither
    // interpolates measured noise (a fractional time shift of white noise changes it
    // by a good part of its SD, a "signature" of pure noise).
    let quiet = SensorNoise {
        gyro: [0.0; 3],
        acc: [0.0; 3],
        quat: 0.0,
    };
    let twin0: Vec<[ImuSensor; 3]> = (0..nt)
        .map(|i| {
            let mut rng = Rng::new(0);
            std::array::from_fn(|k| {
                twin_sensor(
                    &trials[i].sensors[k],
                    &base_fits[i],
                    &base[i].model[k],
                    &quiet,
                    &mut rng,
                )
            })
        })
        .collect();
    let res0 = par_map(nt, jobs, |i| {
        residual_of(fitter, i, &names[i], &twin0[i], base[i].r.len())
    })?;
    fits += nt;
    // 2. The twin.
    let tt = std::time::Instant::now();
    let twin_flat = par_map(opts.replicas * nt, jobs, |job| {
        let (rho, i) = (job / nt, job % nt);
        let mut rng = Rng::new(
            opts.seed.wrapping_mul(1_000_003) ^ (job as u64 + 1).wrapping_mul(0x9E37_79B9),
        );
        let sensors: [ImuSensor; 3] = std::array::from_fn(|k| {
            twin_sensor(
                &trials[i].sensors[k],
                &base_fits[i],
                &base[i].model[k],
                &base[i].noise[k],
                &mut rng,
            )
        });
        let _ = rho;
        residual_of(fitter, i, &names[i], &sensors, base[i].r.len())
    })?;
    fits += opts.replicas * nt;
    let mut twin: Vec<Vec<Res>> = Vec::with_capacity(opts.replicas);
    let mut it = twin_flat.into_iter();
    for _ in 0..opts.replicas {
        twin.push((0..nt).map(|_| it.next().expect("n")).collect());
    }
    let twin_seconds = tt.elapsed().as_secs_f64();
    let mut d = prepare(&names, &base, &twin);
    // 3. Gap map.
    let labels = cell_labels();
    let obs_cells: Vec<Vec<f64>> = base
        .iter()
        .map(|b| cells_of(&b.r, &b.phase, b.rate_hz))
        .collect();
    let twin_cells: Vec<Vec<Vec<f64>>> = twin
        .iter()
        .map(|rep| {
            rep.iter()
                .zip(&base)
                .map(|(r, b)| cells_of(r, &b.phase, b.rate_hz))
                .collect()
        })
        .collect();
    let mut map = Vec::new();
    let mut cell_stats = Vec::new();
    for i in 0..nt {
        for (j, &(k, q, p, b)) in labels.iter().enumerate() {
            let tv: Vec<f64> = twin_cells
                .iter()
                .map(|rep| rep[i][j])
                .filter(|x| x.is_finite())
                .collect();
            let (m, sd) = mean_sd(&tv);
            let v = obs_cells[i][j];
            let z = (v - m) / sd;
            cell_stats.push((m, sd));
            map.push(MapRow {
                trial: names[i].clone(),
                channel: if q == 0 { "G4 gyro" } else { "G4 acc" },
                component: trials[i].sensors[k].name.clone(),
                phase: PHASES[p].to_string(),
                band: BANDS[b],
                unit: QUANTITIES[q].1,
                value: v,
                twin_mean: m,
                twin_sd: sd,
                z: if z.is_finite() { z } else { f64::NAN },
            });
        }
    }
    let max_cell_z = map
        .iter()
        .map(|r| r.z)
        .filter(|z| z.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    // Leave-one-replica-out maxima for the cell gate.
    let nr_all = twin.len();
    let cell_maxima: Vec<f64> = (0..nr_all)
        .map(|rho| {
            let mut mx = f64::NEG_INFINITY;
            for i in 0..nt {
                for j in 0..labels.len() {
                    let others: Vec<f64> = (0..nr_all)
                        .filter(|&x| x != rho)
                        .map(|x| twin_cells[x][i][j])
                        .filter(|x| x.is_finite())
                        .collect();
                    let (m, sd) = mean_sd(&others);
                    let z = (twin_cells[rho][i][j] - m) / sd;
                    if z.is_finite() {
                        mx = mx.max(z);
                    }
                }
            }
            mx
        })
        .collect();
    // 4. Costs.
    let cost: f64 =
        d.r.iter()
            .zip(&d.w)
            .map(|(r, w)| {
                r.iter()
                    .zip(w)
                    .map(|(a, b)| (0..N_COMP).map(|k| b[k] * a[k] * a[k]).sum::<f64>())
                    .sum::<f64>()
            })
            .sum();
    let null_costs: Vec<f64> =
        d.rt.iter()
            .map(|rep| {
                rep.iter()
                    .zip(&d.w)
                    .map(|(r, w)| {
                        r.iter()
                            .zip(w)
                            .map(|(a, b)| (0..N_COMP).map(|k| b[k] * a[k] * a[k]).sum::<f64>())
                            .sum::<f64>()
                    })
                    .sum()
            })
            .collect();
    let (twin_cost_mean, twin_cost_sd) = mean_sd(&null_costs);
    // The gap gate: the band ratio (see [`band_ratio`]), free of the noise level.
    let ratio_obs: f64 = base.iter().map(|b| band_ratio(&b.r, b.rate_hz)).sum();
    let ratio_twin: Vec<f64> = twin
        .iter()
        .map(|rep| {
            rep.iter()
                .zip(&base)
                .map(|(r, b)| band_ratio(r, b.rate_hz))
                .sum()
        })
        .collect();
    let thresholds = gap_thresholds(&ratio_twin, &cell_maxima, opts.false_gap_rate);
    let (ratio_mean, ratio_sd) = mean_sd(&ratio_twin);
    let z_gap = (ratio_obs - ratio_mean) / ratio_sd;
    // 5. Signatures by central differences through the processing.
    let lib = library(
        &std::array::from_fn(|k| trials[0].sensors[k].name.clone()),
        opts.effects.as_deref(),
    );
    if lib.is_empty() {
        return Err(ImuGapError::Input(format!(
            "--effects {:?} selects no IMU effect (library: gyro_bias, accel_bias, misalignment, time_offset, each :SENSOR)",
            opts.effects.clone().unwrap_or_default()
        )));
    }
    let jobs_list: Vec<(usize, usize, usize)> = lib
        .iter()
        .enumerate()
        .flat_map(|(e, eff)| {
            (0..eff.params().len()).flat_map(move |p| (0..nt).map(move |i| (e, p, i)))
        })
        .collect();
    let sig_flat = par_map(jobs_list.len(), jobs, |j| {
        let (e, p, i) = jobs_list[j];
        let eff = &lib[e];
        let par = eff.params();
        let h = eff.step_si();
        let run = |sgn: f64| {
            let mut th = vec![0.0; par.len()];
            th[p] = sgn * h;
            let mut s = twin0[i].clone();
            s[eff.sensor] = eff.apply(&s[eff.sensor], &th);
            residual_of(fitter, i, &names[i], &s, base[i].r.len())
        };
        let (rp, rm) = (run(1.0)?, run(-1.0)?);
        let scale = par[p].to_si / (2.0 * h);
        Ok(rp
            .iter()
            .zip(&rm)
            .map(|(a, b)| {
                std::array::from_fn(|k| {
                    let v = (a[k] - b[k]) * scale;
                    if v.is_finite() { v } else { 0.0 }
                })
            })
            .collect::<Res>())
    })?;
    fits += 2 * jobs_list.len();
    // sig[e][p][i]
    let mut sig: Vec<Vec<Col>> = lib
        .iter()
        .map(|e| vec![Vec::new(); e.params().len()])
        .collect();
    for ((e, p, _), s) in jobs_list.iter().zip(sig_flat) {
        sig[*e][*p].push(s);
    }
    let cols_of = |set: &[usize]| -> (Vec<&Col>, Vec<f64>) {
        let mut c = Vec::new();
        let mut ps = Vec::new();
        for &e in set {
            for (p, par) in lib[e].params().iter().enumerate() {
                c.push(&sig[e][p]);
                ps.push(par.prior_sd);
            }
        }
        (c, ps)
    };
    let set_stats = |d: &Wls, set: &[usize]| {
        let (c, ps) = cols_of(set);
        stats(&normal(d, &c, &ps))
    };
    let structured = (cost - twin_cost_mean).max(0.0);
    let gap = z_gap > thresholds.cost_z || max_cell_z > thresholds.cell_z;
    // 6. Screening of single effects.
    let z_of = |g: f64, gt: &[f64]| {
        let (m, sd) = mean_sd(gt);
        ((g - m) / sd, m, sd)
    };
    let mut singles: Vec<(usize, SetStats, f64, f64, f64)> = (0..lib.len())
        .map(|e| {
            let s = set_stats(&d, &[e]);
            let (z, m, sd) = z_of(s.gain, &s.gain_twin);
            (e, s, z, m, sd)
        })
        .collect();
    singles.sort_by(|a, b| b.2.total_cmp(&a.2));
    // The nonlinear response through the processing: `S(θ) = res(model recording
    // with the effects θ) − res(model recording)`, and `r − S(θ)`.
    let response = |set: &[usize], theta: &DVector<f64>, i: usize| -> Result<Res, ImuGapError> {
        let mut s = twin0[i].clone();
        let mut off = 0;
        for &e in set {
            let pars = lib[e].params();
            let th: Vec<f64> = (0..pars.len())
                .map(|p| theta[off + p] * pars[p].to_si)
                .collect();
            s[lib[e].sensor] = lib[e].apply(&s[lib[e].sensor], &th);
            off += pars.len();
        }
        let r = residual_of(fitter, i, &names[i], &s, base[i].r.len())?;
        Ok(base[i]
            .r
            .iter()
            .zip(&r)
            .zip(&res0[i])
            .map(|((m, x), z)| std::array::from_fn(|k| m[k] - (x[k] - z[k])))
            .collect())
    };
    // 7. Refit through the processing: θ minimises the weighted misfit of
    // `r − S(θ)` (chord iterations from the linear estimate, the linear normal
    // matrix as the chord).
    let refit = |d: &Wls,
                 set: &[usize],
                 st: &SetStats,
                 fits: &mut usize|
     -> Result<(DVector<f64>, Vec<Res>), ImuGapError> {
        let (cols, prior_sd) = cols_of(set);
        let prior = DVector::from_iterator(prior_sd.len(), prior_sd.iter().map(|s| 1.0 / (s * s)));
        let m = st.theta.len();
        let sds: Vec<f64> = (0..m)
            .map(|p| mean_sd(&st.theta_twin.iter().map(|t| t[p]).collect::<Vec<_>>()).1)
            .collect();
        let mut theta = st.theta.clone();
        for _ in 0..opts.refit_iterations.max(1) {
            let after = par_map(nt, jobs, |i| response(set, &theta, i))?;
            *fits += nt;
            let mut b = DVector::zeros(m);
            for (i, r) in after.iter().enumerate() {
                for f in 0..r.len() {
                    for k in 0..N_COMP {
                        let w = d.w[i][f][k];
                        let x = r[f][k];
                        if w == 0.0 || !x.is_finite() {
                            continue;
                        }
                        for p in 0..m {
                            b[p] += w * cols[p][i][f][k] * x;
                        }
                    }
                }
            }
            let step = solve(&st.a_tot, &(b - prior.component_mul(&theta)));
            theta += &step;
            if step
                .iter()
                .zip(&sds)
                .all(|(s, sd)| s.abs() < 0.05 * sd.max(1e-12))
            {
                break;
            }
        }
        let after = par_map(nt, jobs, |i| response(set, &theta, i))?;
        *fits += nt;
        Ok((theta, after))
    };
    // Greedy selection (only when the gap test fires): the best conditional held-out
    // gain against its twin null; after each acceptance the set is refitted through
    // the processing and the next candidate is judged on what the refit leaves (so a
    // nonlinearity of an accepted effect is not taken for a second effect).
    let r_orig = d.r.clone();
    let mut selected: Vec<usize> = Vec::new();
    let mut theta = DVector::zeros(0);
    let mut after: Vec<Res> = base.iter().map(|b| b.r.clone()).collect();
    while gap && selected.len() < opts.max_selected {
        let cur = (!selected.is_empty()).then(|| set_stats(&d, &selected));
        let mut best: Option<(usize, f64)> = None;
        for &(e, ..) in &singles {
            if selected.contains(&e) {
                continue;
            }
            let mut set = selected.clone();
            set.push(e);
            let s = set_stats(&d, &set);
            let (g0, gt0): (f64, Vec<f64>) = match &cur {
                Some(c) => (c.gain, c.gain_twin.clone()),
                None => (0.0, vec![0.0; s.gain_twin.len()]),
            };
            let dg = s.gain - g0;
            let dgt: Vec<f64> = s.gain_twin.iter().zip(&gt0).map(|(a, b)| a - b).collect();
            let (z, ..) = z_of(dg, &dgt);
            if z.is_finite() && best.is_none_or(|b| z > b.1) {
                best = Some((e, z));
            }
        }
        match best {
            Some((e, z)) if z > opts.z_accept => {
                selected.push(e);
                d.r = r_orig.clone();
                let st = set_stats(&d, &selected);
                let (th, af) = refit(&d, &selected, &st, &mut fits)?;
                theta = th;
                d.r = af.iter().map(|r| r.iter().map(clean).collect()).collect();
                after = af;
            }
            _ => break,
        }
    }
    d.r = r_orig;
    let current = (!selected.is_empty()).then(|| set_stats(&d, &selected));
    let (sel_cols, _) = cols_of(&selected);
    let cost_after: f64 = after
        .iter()
        .zip(&d.w)
        .map(|(r, w)| {
            r.iter()
                .zip(w)
                .map(|(a, b)| {
                    (0..N_COMP)
                        .filter(|&k| a[k].is_finite())
                        .map(|k| b[k] * a[k] * a[k])
                        .sum::<f64>()
                })
                .sum::<f64>()
        })
        .sum();
    let null_after: Vec<f64> = match &current {
        Some(s) => {
            let (c, ps) = cols_of(&selected);
            let nm = normal(&d, &c, &ps);
            let a: DMatrix<f64> =
                nm.a.iter()
                    .fold(DMatrix::zeros(theta.len(), theta.len()), |acc, x| acc + x);
            (0..null_costs.len())
                .map(|rho| {
                    let bt: DVector<f64> = nm
                        .bt
                        .iter()
                        .fold(DVector::zeros(theta.len()), |acc, x| acc + &x[rho]);
                    let t = &s.theta_twin[rho];
                    null_costs[rho] - 2.0 * t.dot(&bt) + (t.transpose() * &a * t)[0]
                })
                .collect()
        }
        None => null_costs.clone(),
    };
    let (ma, _) = mean_sd(&null_after);
    // The gate after the correction: the band ratio of `r − S(θ̂)` against the null
    // replicas with their own fit of the same set removed (linear).
    let ratio_after: f64 = after
        .iter()
        .zip(&base)
        .map(|(r, b)| band_ratio(r, b.rate_hz))
        .sum();
    let ratio_null_after: Vec<f64> = (0..d.rt.len())
        .map(|rho| {
            (0..nt)
                .map(|i| {
                    let r: Res = d.rt[rho][i]
                        .iter()
                        .enumerate()
                        .map(|(f, x)| {
                            std::array::from_fn(|k| {
                                let fitted: f64 = current.as_ref().map_or(0.0, |s| {
                                    (0..sel_cols.len())
                                        .map(|p| s.theta_twin[rho][p] * sel_cols[p][i][f][k])
                                        .sum()
                                });
                                if d.w[i][f][k] == 0.0 {
                                    f64::NAN
                                } else {
                                    x[k] - fitted
                                }
                            })
                        })
                        .collect();
                    band_ratio(&r, base[i].rate_hz)
                })
                .sum()
        })
        .collect();
    let (ram, ras) = mean_sd(&ratio_null_after);
    let z_after = if selected.is_empty() {
        z_gap
    } else {
        (ratio_after - ram) / ras
    };
    let after_cells: Vec<Vec<f64>> = after
        .iter()
        .zip(&base)
        .map(|(r, b)| cells_of(r, &b.phase, b.rate_hz))
        .collect();
    let mut map_after = Vec::new();
    for i in 0..nt {
        for j in 0..labels.len() {
            let mut row = map[i * labels.len() + j].clone();
            let (m, sd) = cell_stats[i * labels.len() + j];
            row.value = after_cells[i][j];
            row.z = (row.value - m) / sd;
            map_after.push(row);
        }
    }
    let max_cell_z_after = map_after
        .iter()
        .map(|r| r.z)
        .filter(|z| z.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    // 8. Effect results (singles ranked; the selected carry the refit values).
    let sd_combined = |s: &SetStats, p: usize| {
        let tw: Vec<f64> = s.theta_twin.iter().map(|t| t[p]).collect();
        let lo: Vec<f64> = s.theta_loo.iter().map(|t| t[p]).collect();
        let n = lo.len() as f64;
        let (_, sd_t) = mean_sd(&tw);
        let (_, sd_l) = mean_sd(&lo);
        // Jackknife SD: √((n−1)/n Σ(θ₋ᵤ − θ̄)²) = sd_l (n−1)/√n.
        let jack = if n > 1.0 {
            sd_l * (n - 1.0) / n.sqrt()
        } else {
            0.0
        };
        (sd_t * sd_t + jack * jack).sqrt()
    };
    // Structured cost left after the fit (0 at the noise floor).
    let remaining = if z_after > thresholds.cost_z {
        (cost_after - ma).max(0.0)
    } else {
        0.0
    };
    let mut effects = Vec::new();
    for (e, s, z, m, sd) in &singles {
        let pars = lib[*e].params();
        let sel_pos = selected.iter().position(|x| x == e);
        let mut off = 0;
        if let Some(pos) = sel_pos {
            for &x in &selected[..pos] {
                off += lib[x].params().len();
            }
        }
        let cur = current.as_ref();
        // Norm of the effect's estimate (display units), for the model-error term.
        let norm = (0..pars.len())
            .map(|p| match (sel_pos, cur) {
                (Some(_), Some(_)) => theta[off + p].powi(2),
                _ => s.theta[p].powi(2),
            })
            .sum::<f64>()
            .sqrt();
        let estimates = pars
            .iter()
            .enumerate()
            .map(|(p, par)| {
                let (value, sdv) = match (sel_pos, cur) {
                    (Some(_), Some(c)) => (theta[off + p], sd_combined(c, off + p)),
                    _ => (s.theta[p], sd_combined(s, p)),
                };
                let sd_twin = mean_sd(&s.theta_twin.iter().map(|t| t[p]).collect::<Vec<_>>()).1;
                // √E₊ · σ_twin (as the inverse diagnosis): a structured residual of
                // weighted norm² E₊ left after the fit moves the whitened estimate by
                // at most ‖e‖_W along any direction.
                let bias_bound = if sel_pos.is_some() {
                    remaining.sqrt() * sd_twin
                } else {
                    0.0
                };
                let half = 1.645 * sdv + bias_bound + MODEL_ERROR * norm;
                Estimate {
                    param: par.clone(),
                    linear: s.theta[p],
                    value,
                    sd: sdv,
                    bias_bound,
                    ci90: (value - half, value + half),
                }
            })
            .collect();
        effects.push(EffectResult {
            // The IMU diagnosis has no Shapley attribution yet.
            shapley_share: f64::NAN,
            name: lib[*e].name(),
            acts: lib[*e].acts(),
            estimates,
            delta_in: s.delta_in,
            delta_heldout: s.gain,
            null_mean: *m,
            null_sd: *sd,
            z_heldout: *z,
            closed_fraction: if structured > 0.0 {
                s.gain / structured
            } else {
                0.0
            },
            accepted: *z > opts.z_accept,
            selected: sel_pos.is_some(),
            refit: sel_pos.is_some(),
        });
    }
    let closed_fraction = match &current {
        Some(s) if structured > 0.0 => s.gain / structured,
        _ => 0.0,
    };
    // 9. Confounds among the top effects.
    let mut confounds = Vec::new();
    let top: Vec<usize> = singles.iter().take(6).map(|s| s.0).collect();
    for (x, &a) in top.iter().enumerate() {
        for &b in &top[x + 1..] {
            let (ca, _) = cols_of(&[a]);
            let (cb, _) = cols_of(&[b]);
            let cosine = principal_cos(&d, &ca, &cb);
            confounds.push(Confound {
                a: lib[a].name(),
                b: lib[b].name(),
                cosine,
                confounded: cosine > CONFOUND_COS,
                separate_by: separate_by(&lib[a], &lib[b]),
            });
        }
    }
    // 10. Shrinkage per unit, sensor, quantity.
    let mut shrinkage = Vec::new();
    for (u, (i, range, uname)) in d.units.iter().enumerate() {
        let th_u = current.as_ref().map(|s| s.theta_loo[u].clone());
        for k in 0..3 {
            for q in 0..2 {
                let (mut sb, mut sa, mut st, mut m) = (0.0, 0.0, 0.0, 0usize);
                for f in range.clone() {
                    for a in 0..3 {
                        let c = 6 * k + 3 * q + a;
                        if d.w[*i][f][c] == 0.0 {
                            continue;
                        }
                        let s = display(c);
                        let r = d.r[*i][f][c];
                        let fitted = th_u.as_ref().map_or(0.0, |t| {
                            (0..t.len()).map(|p| t[p] * sel_cols[p][*i][f][c]).sum()
                        });
                        sb += (r * s).powi(2);
                        sa += ((r - fitted) * s).powi(2);
                        st +=
                            d.rt.iter()
                                .map(|rep| (rep[*i][f][c] * s).powi(2))
                                .sum::<f64>()
                                / d.rt.len() as f64;
                        m += 1;
                    }
                }
                let mm = (m / 3).max(1) as f64;
                shrinkage.push(Shrinkage {
                    unit: uname.clone(),
                    component: format!("{} {}", trials[*i].sensors[k].name, QUANTITIES[q].0),
                    unit_of_value: QUANTITIES[q].1,
                    before: (sb / mm).sqrt(),
                    after: (sa / mm).sqrt(),
                    twin: (st / mm).sqrt(),
                    delta_marker_rms_mm: 0.0,
                });
            }
        }
    }
    // 11. Verdict.
    let verdict = if !gap {
        Verdict::Null
    } else if !selected.is_empty()
        && z_after <= thresholds.cost_z
        && max_cell_z_after <= thresholds.cell_z
        && (closed_fraction >= opts.min_closed || !gap)
    {
        Verdict::Explained
    } else {
        Verdict::UnexplainedStructured
    };
    let text = verdict_text(
        verdict,
        &effects,
        &map,
        &map_after,
        z_gap,
        z_after,
        closed_fraction,
    );
    let noise = base.iter().map(|b| b.noise).collect();
    let sensor_positions_m = base
        .iter()
        .map(|b| std::array::from_fn(|k| b.model[k].position_m))
        .collect();
    Ok(ArmDiagnosis {
        verdict,
        text,
        noise,
        sensor_positions_m,
        replicas: opts.replicas,
        cost,
        twin_cost_mean,
        twin_cost_sd,
        z_gap,
        z_after,
        max_cell_z,
        max_cell_z_after,
        thresholds,
        selected: selected.iter().map(|&e| lib[e].name()).collect(),
        closed_fraction,
        effects,
        confounds,
        shrinkage,
        map,
        map_after,
        fits,
        twin_seconds,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

fn worst_cell(map: &[MapRow]) -> String {
    map.iter()
        .filter(|r| r.z.is_finite())
        .max_by(|a, b| a.z.total_cmp(&b.z))
        .map(|r| {
            format!(
                "{} {} of {}, {} phase, {} band: {:.3} {} RMS against a noise floor of {:.3} (z {:.1})",
                r.component, r.channel, r.trial, r.phase, r.band, r.value, r.unit, r.twin_mean, r.z
            )
        })
        .unwrap_or_default()
}

fn verdict_text(
    v: Verdict,
    effects: &[EffectResult],
    map: &[MapRow],
    map_after: &[MapRow],
    z_gap: f64,
    z_after: f64,
    closed: f64,
) -> String {
    let sel: Vec<String> = effects
        .iter()
        .filter(|e| e.selected)
        .map(|e| {
            let parts: Vec<String> = e
                .estimates
                .iter()
                .map(|p| {
                    format!(
                        "{} = {:.3} {} (90 % CI {:.3} to {:.3})",
                        p.param.name, p.value, p.param.unit, p.ci90.0, p.ci90.1
                    )
                })
                .collect();
            format!("{}: {}", e.name, parts.join(", "))
        })
        .collect();
    match v {
        Verdict::Null => format!(
            "the IMU signals agree with the fitted arm within the twin's noise floor (cost z {z_gap:.1}); no IMU effect shrinks the held-out gap beyond noise"
        ),
        Verdict::Explained => format!(
            "{}; correcting it removes {:.0} % of the held-out structured gap (cost z {z_gap:.1} → {z_after:.1})",
            sel.join("; "),
            100.0 * closed
        ),
        Verdict::UnexplainedStructured => {
            let mut s = format!(
                "a structured IMU gap beyond noise (cost z {z_gap:.1}) that the IMU effect library does not close; the largest remaining cell: {}",
                worst_cell(if sel.is_empty() { map } else { map_after })
            );
            if !sel.is_empty() {
                s.push_str(&format!(
                    " (after {}: cost z {z_after:.1}, {:.0} % closed)",
                    sel.join("; "),
                    100.0 * closed
                ));
            }
            s
        }
    }
}
