//! Diagnosis: screening on the linear signatures, confounds, nonlinear refit,
//! held-out selection against the twin's null, verdict and shrinkage.
//!
//! Weighted least squares on the G2 residual `r(t) ≈ Σ_k J_k(t) θ_k`, weights
//! `w = 1/σ²` per trial, frame and component from the twin (variance over the
//! replicas, averaged over ±[`WEIGHT_HALF_WINDOW_S`]), a Gaussian prior per parameter
//! (its literature SD): `θ̂ = (Σ_u A_u + P)⁻¹ Σ_u b_u` with `A_u = JᵀWJ`, `b_u = JᵀWr`
//! over the held-out units `u` (the trials; [`TIME_BLOCKS`] time blocks for a
//! single-trial session). The held-out gain of an effect set is
//! `ΔH = Σ_u (2 θ̂₋ᵤᵀ b_u − θ̂₋ᵤᵀ A_u θ̂₋ᵤ)`, the weighted cost it removes from unit `u`
//! when fitted on the others. The same statistic on every twin replica (same
//! signatures, the replica's residual) is its null distribution; an effect is
//! accepted when `z_H = (ΔH − mean₀)/sd₀ >` [`DiagnosisOptions::z_accept`].

use super::channels::{
    Cell, TrialChannels, WRENCH, cells, line_of_action, root_positions, trial_channels,
};
use super::effects::{Param, SigInput, Signature, library};
use super::refit::{RefitInput, RefitSolver, pipeline_cost, refit};
use super::shapley::{HeldOutGame, shapley};
use super::twin::{NoiseModel, Twin, run_twin_with};
use super::wls::{Column, Data, SetStats, mean_sd, normal, prepare, principal_cos, stats};
pub use super::wls::{TIME_BLOCKS, WEIGHT_HALF_WINDOW_S};
use super::{GapError, GapSession};
use crate::synth::rng::Rng;

/// Principal-angle cosine above which two effects are reported as confounded.
pub const CONFOUND_COS: f64 = 0.9;

/// Options of a diagnosis.
#[derive(Debug, Clone)]
pub struct DiagnosisOptions {
    /// Twin replicas.
    pub replicas: usize,
    /// Threads.
    pub jobs: usize,
    /// Seed of the twin noise.
    pub seed: u64,
    /// Restrict the library to effects whose name starts with one of these.
    pub effects: Option<Vec<String>>,
    /// Held-out z-score (against the twin null) an effect needs to be accepted: 3
    /// (one-sided p ≈ 0.0013 per effect; with ~40 effects screened, ≈ 5 % of null
    /// sessions would see one false acceptance, sim2real §4.5's null target).
    pub z_accept: f64,
    /// Family-wise false-gap rate of the gap test on a session with nothing but
    /// noise: 0.01. The test has two gates, each at half of it: the session's weighted
    /// G2 cost and the largest G2 cell z of the gap map, each against its own
    /// distribution over the twin's replicas (leave-one-replica-out, so the thresholds
    /// come from the twin's noise floor and account for the number of cells; see
    /// [`GapThresholds`]).
    pub false_gap_rate: f64,
    /// Least fraction of the structured gap the selected effects must close on
    /// held-out units for the verdict `explained` (else the best candidate is reported
    /// as partial and the verdict is `unexplained, structured`).
    pub min_closed: f64,
    /// Cut-off of the twin's raw-band base fit as a multiple of the pipeline's
    /// ([`super::twin::RAW_BAND_FACTOR`]; 0 = the pipeline's own fit).
    pub twin_band_factor: f64,
    /// Under GCV marker smoothing: crossover (Hz) of the COM fusion that builds the
    /// twin's truth motion ([`super::twin::fused_fit`], default
    /// [`super::twin::TWIN_FUSION_HZ`]; 0 = the trial's own GCV fit).
    pub twin_fusion_hz: f64,
    /// 1-D solver of the coordinate-wise nonlinear refit.
    pub refit_solver: RefitSolver,
    /// Single effects paired in the pair screen.
    pub top_pairs: usize,
    /// Most effects selected together.
    pub max_selected: usize,
}

impl Default for DiagnosisOptions {
    fn default() -> Self {
        DiagnosisOptions {
            replicas: 30,
            jobs: 2,
            seed: 1,
            effects: None,
            z_accept: 3.0,
            false_gap_rate: 0.01,
            twin_band_factor: super::twin::RAW_BAND_FACTOR,
            twin_fusion_hz: super::twin::TWIN_FUSION_HZ,
            refit_solver: RefitSolver::Brent,
            min_closed: 0.5,
            top_pairs: 6,
            max_selected: 3,
        }
    }
}

/// The verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Verdict {
    /// Nothing beyond noise.
    #[serde(rename = "null")]
    Null,
    /// The accepted effects bring the gap to the noise floor.
    #[serde(rename = "explained")]
    Explained,
    /// A gap beyond noise that the library does not explain.
    #[serde(rename = "unexplained, structured")]
    UnexplainedStructured,
}

impl Verdict {
    /// As written in the tables.
    pub fn name(&self) -> &'static str {
        match self {
            Verdict::Null => "null",
            Verdict::Explained => "explained",
            Verdict::UnexplainedStructured => "unexplained, structured",
        }
    }
}

/// One parameter's estimate.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Estimate {
    /// The parameter.
    pub param: Param,
    /// Linear (screening) estimate, display units.
    pub linear: f64,
    /// Final estimate (after the nonlinear refit where there is one).
    pub value: f64,
    /// SD: the twin's spread of the estimate and the leave-one-out spread combined.
    pub sd: f64,
    /// Bound on the bias a structured residual left after the fit can cause:
    /// `√E₊ · σ_twin` (Cauchy–Schwarz: a residual `e` of weighted norm² `E₊` moves
    /// the whitened estimate by at most `‖e‖_W` along any direction), `E₊` the remaining
    /// weighted cost above the twin's mean after the fit (0 when at the noise floor).
    pub bias_bound: f64,
    /// 90 % interval: estimate ± (1.645 SD + bias bound).
    pub ci90: (f64, f64),
}

/// Screening result of one effect or pair.
#[derive(Debug, Clone, serde::Serialize)]
pub struct EffectResult {
    /// Effect name (`a + b` for a pair).
    pub name: String,
    /// Where it can act.
    pub acts: String,
    /// Estimates (single effects; for pairs both effects' parameters).
    pub estimates: Vec<Estimate>,
    /// In-sample weighted cost removed.
    pub delta_in: f64,
    /// Held-out weighted cost removed.
    pub delta_heldout: f64,
    /// Twin null of the held-out gain: mean and SD.
    pub null_mean: f64,
    /// See [`EffectResult::null_mean`].
    pub null_sd: f64,
    /// `z_H`.
    pub z_heldout: f64,
    /// Fraction of the structured gap (cost above the twin mean) closed held-out.
    pub closed_fraction: f64,
    /// Accepted (held-out gain beyond noise).
    pub accepted: bool,
    /// Selected into the final model.
    pub selected: bool,
    /// Nonlinear refit through the pipeline done.
    pub refit: bool,
    /// Shapley share of the held-out closure of the selected set (`φ_i / v(all)`,
    /// [`super::shapley`]); NaN for an effect that is not selected.
    pub shapley_share: f64,
}

/// One selected effect's Shapley attribution of the held-out gain of the selected set
/// ([`super::shapley`]).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Attribution {
    /// Effect.
    pub effect: String,
    /// Shapley value `φ_i`: the held-out weighted cost it removes, averaged over
    /// every order of adding the selected effects.
    pub shapley: f64,
    /// Share of the selected set's held-out gain `φ_i / v(all)` (the shares add up to 1).
    pub share: f64,
    /// `φ_i` over the structured gap (cost above the twin's mean): the fraction of the
    /// gap this effect closes (NaN where the structured gap is not positive).
    pub closed_fraction: f64,
}

/// Two near-collinear effects.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Confound {
    /// The effects.
    pub a: String,
    /// See [`Confound::a`].
    pub b: String,
    /// Cosine of the smallest principal angle between the whitened signatures.
    pub cosine: f64,
    /// Flagged (cosine > [`CONFOUND_COS`]).
    pub confounded: bool,
    /// What extra trial or sensor would separate them.
    pub separate_by: String,
}

/// Held-out gap of one unit and component before and after the selected effects.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Shrinkage {
    /// Held-out unit (trial, or trial block).
    pub unit: String,
    /// Channel component.
    pub component: String,
    /// Unit of the values.
    pub unit_of_value: &'static str,
    /// RMS before.
    pub before: f64,
    /// RMS after (effects fitted without this unit).
    pub after: f64,
    /// Twin RMS (the noise floor).
    pub twin: f64,
    /// Change of the marker RMS (mm): where the gap went (0 for effects that leave the
    /// motion untouched).
    pub delta_marker_rms_mm: f64,
}

/// One gap-map row.
#[derive(Debug, Clone, serde::Serialize)]
pub struct MapRow {
    /// Trial.
    pub trial: String,
    /// Channel.
    pub channel: &'static str,
    /// Component or segment.
    pub component: String,
    /// Phase.
    pub phase: String,
    /// Band.
    pub band: &'static str,
    /// Unit.
    pub unit: &'static str,
    /// Observed RMS.
    pub value: f64,
    /// Twin mean and SD.
    pub twin_mean: f64,
    /// See [`MapRow::twin_mean`].
    pub twin_sd: f64,
    /// z-score.
    pub z: f64,
}

/// Line of action of the mean residual over one phase of one trial.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LineOfAction {
    /// Trial.
    pub trial: String,
    /// Phase.
    pub phase: String,
    /// Unit direction (lab).
    pub direction: [f64; 3],
    /// Point of the line nearest the mean root position (m, lab).
    pub point_m: [f64; 3],
    /// Mean residual force (N).
    pub force_n: f64,
}

/// The root residual of one trial against time, with the leading effect's fitted
/// signature, for plots (`report::gap`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct TrialSeries {
    /// Trial.
    pub trial: String,
    /// Frame times (s).
    pub time_s: Vec<f64>,
    /// Phase index per frame (into `phase_names`).
    pub phase: Vec<usize>,
    /// Phase names.
    pub phase_names: Vec<String>,
    /// Root residual `Fx Fy Fz` (% BW) and `Mx My Mz` (% BW·height); NaN where invalid.
    pub residual: Vec<[f64; 6]>,
    /// The leading effect's (or selected set's) fitted signature `J θ̂`, same units.
    pub fitted: Vec<[f64; 6]>,
}

/// The diagnosis of a session.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Diagnosis {
    /// Verdict.
    pub verdict: Verdict,
    /// One paragraph a lab person can act on.
    pub text: String,
    /// Measured noise.
    pub noise: NoiseModel,
    /// Twin replicas.
    pub replicas: usize,
    /// Weighted G2 cost of the session and the twin's mean / SD.
    pub cost: f64,
    /// See [`Diagnosis::cost`].
    pub twin_cost_mean: f64,
    /// See [`Diagnosis::cost`].
    pub twin_cost_sd: f64,
    /// `(cost − twin mean)/twin SD` before and after the selected effects.
    pub z_gap: f64,
    /// See [`Diagnosis::z_gap`].
    pub z_after: f64,
    /// Largest G2 cell z of the gap map (over trials, components, phases, bands).
    pub max_cell_z: f64,
    /// The gap test's thresholds, from the twin.
    pub thresholds: GapThresholds,
    /// Selected effects, in selection order.
    pub selected: Vec<String>,
    /// Held-out structured-gap fraction closed by the selection, and its bootstrap
    /// 90 % interval over units.
    pub closed_fraction: f64,
    /// See [`Diagnosis::closed_fraction`].
    pub closed_ci90: (f64, f64),
    /// Shapley attribution of the selected set's held-out gain, in selection order.
    pub attribution: Vec<Attribution>,
    /// Whether [`Diagnosis::attribution`] is exact (all subsets) or sampled.
    pub attribution_exact: bool,
    /// Single effects ranked by `z_H`, then pairs.
    pub effects: Vec<EffectResult>,
    /// Pair screen.
    pub pairs: Vec<EffectResult>,
    /// Confound report.
    pub confounds: Vec<Confound>,
    /// Shrinkage per unit and component.
    pub shrinkage: Vec<Shrinkage>,
    /// The gap map.
    pub map: Vec<MapRow>,
    /// Line of action of the mean residual per trial and phase: trial, phase, unit
    /// direction, point nearest the root (m), mean force (N).
    pub lines_of_action: Vec<LineOfAction>,
    /// Residual and fitted signature per trial; `fitted_effect` names what is fitted
    /// (the selected set, else the top-ranked single effect).
    pub series: Vec<TrialSeries>,
    /// See [`Diagnosis::series`].
    pub fitted_effect: String,
    /// Pipeline re-runs (cost evaluations) and wall time of the nonlinear refit.
    pub refit_evaluations: usize,
    /// See [`Diagnosis::refit_evaluations`].
    pub refit_seconds: f64,
    /// Wall time of the twin and of the whole diagnosis (s).
    pub twin_seconds: f64,
    /// See [`Diagnosis::twin_seconds`].
    pub seconds: f64,
}

/// Thresholds of the gap test, derived from the twin's replicas (each replica is
/// scored against the others, leave-one-replica-out, exactly as the session is scored
/// against all of them).
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct GapThresholds {
    /// `z_gap` (and the remaining `z_after`) above which the weighted G2 cost is
    /// structured: the `1 − α/2` quantile of the replicas' leave-one-out cost z-scores
    /// (Gaussian fit to their mean and SD).
    pub cost_z: f64,
    /// Largest G2 cell z above which one cell of the map is structured: the `1 − α/2`
    /// quantile of the replicas' leave-one-out maxima over the same cells (Gumbel fit
    /// by moments, the law of a maximum over many cells), so the many cells are one
    /// family.
    pub cell_z: f64,
    /// Family-wise false-gap rate α the two gates share.
    pub false_gap_rate: f64,
}

/// Leave-one-out z-scores of `x` (each value against the others' mean and SD).
fn loo_z(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    if n < 3 {
        return vec![];
    }
    let (s, ss) = x.iter().fold((0.0, 0.0), |(s, ss), v| (s + v, ss + v * v));
    x.iter()
        .map(|v| {
            let m = (s - v) / (n - 1) as f64;
            let var = ((ss - v * v) - (n - 1) as f64 * m * m) / (n - 2) as f64;
            (v - m) / var.max(0.0).sqrt()
        })
        .filter(|z| z.is_finite())
        .collect()
}

/// Standard normal quantile (Acklam's rational approximation, |error| < 1.2e-9).
fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549671010739409,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// The gap test's thresholds from the twin: `null_costs` the weighted G2 cost of each
/// null replica, `cell_maxima` each replica's largest leave-one-out G2 cell z.
pub fn gap_thresholds(null_costs: &[f64], cell_maxima: &[f64], alpha: f64) -> GapThresholds {
    let q = 1.0 - 0.5 * alpha.clamp(1e-6, 0.5);
    let (m, sd) = mean_sd(&loo_z(null_costs));
    let cost_z = m + normal_quantile(q) * sd;
    let (mm, msd) = mean_sd(cell_maxima);
    let beta = msd * 6f64.sqrt() / std::f64::consts::PI;
    let mu = mm - 0.577_215_664_9 * beta;
    let cell_z = mu - beta * (-q.ln()).ln();
    GapThresholds {
        cost_z,
        cell_z,
        false_gap_rate: alpha,
    }
}

/// Suggest what separates two effect kinds.
fn separate_by(a: &str, b: &str) -> String {
    let has = |k: &str| a == k || b == k;
    if has("time_offset") {
        "a sharp load edge on the plate (a foot stamp or a ball drop, van den Bogert 2000) separates a time offset from slower effects".into()
    } else if has("contact") {
        "instrument the candidate support (a load cell on the seat, handle or thigh), or record a trial without it".into()
    } else if has("gain") && (has("mass_scale") || has("segment")) {
        "a trial with a known added mass, or faster rises (larger vertical COM accelerations than body weight changes)".into()
    } else if has("cop_offset") && has("segment") {
        "a trial in which the plate load shifts while the posture does not (weight shifts between the feet), or a static trial with a known COM".into()
    } else if has("rotation") {
        "loads with large horizontal components on that plate (push / pull or a brisk start)".into()
    } else {
        "a trial of another speed or task that moves the two signatures apart".into()
    }
}

/// Diagnose a session with the default library (restricted by `opts.effects`).
pub fn diagnose(session: &GapSession, opts: &DiagnosisOptions) -> Result<Diagnosis, GapError> {
    let t0 = std::time::Instant::now();
    let thr = session.context.pipeline.forces.cop_threshold_n;
    let roots: Vec<_> = session
        .trials
        .iter()
        .map(|t| root_positions(&t.solved))
        .collect();
    let ch: Vec<TrialChannels> = session
        .trials
        .iter()
        .zip(&roots)
        .map(|(t, r)| trial_channels(&t.solved, &t.solved.dynamics, r, thr))
        .collect();
    let mut phases: Vec<String> = Vec::new();
    for c in &ch {
        for p in &c.phase_names {
            if !phases.contains(p) && !p.starts_with("transition") {
                phases.push(p.clone());
            }
        }
    }
    let s0 = &session.trials[0].solved;
    let assigned: Vec<usize> = s0
        .assignments
        .iter()
        .filter(|a| a.body.is_some())
        .map(|a| a.plate)
        .collect();
    let mut lib = library(&s0.model, &assigned, &phases);
    if let Some(names) = &opts.effects {
        let known: Vec<String> = lib.iter().map(|e| e.name()).collect();
        for n in names {
            if !known.iter().any(|k| k.starts_with(n.as_str())) {
                return Err(GapError::UnknownEffect {
                    name: n.clone(),
                    known: known.join(", "),
                });
            }
        }
        lib.retain(|e| names.iter().any(|n| e.name().starts_with(n.as_str())));
    }
    let twin = run_twin_with(
        session,
        opts.replicas.max(4),
        opts.jobs,
        opts.seed,
        opts.twin_band_factor,
        opts.twin_fusion_hz,
    )?;
    let data = prepare(session, &ch, &twin);
    // Signatures.
    let mut sigs: Vec<Vec<Signature>> = Vec::with_capacity(lib.len());
    for e in &lib {
        let mut per = Vec::with_capacity(ch.len());
        for (i, t) in session.trials.iter().enumerate() {
            per.push(e.signature(&SigInput {
                context: &session.context,
                name: &t.name,
                file: &t.file,
                solved: &t.solved,
                channels: &ch[i],
                phases: &phases,
            })?);
        }
        sigs.push(per);
    }
    let set_cols = |set: &[usize]| -> (Vec<Column>, Vec<f64>, Vec<(usize, Param)>) {
        let mut cols = Vec::new();
        let mut prior = Vec::new();
        let mut params = Vec::new();
        for &e in set {
            for (pi, p) in lib[e].params().into_iter().enumerate() {
                cols.push((sigs[e].as_slice(), pi, p.to_si));
                prior.push(p.prior_sd);
                params.push((e, p));
            }
        }
        (cols, prior, params)
    };
    // Session cost and its twin distribution.
    let nu = data.units.len();
    let empty = normal(&data, &[], &[]);
    let cost: f64 = empty.c.iter().sum();
    let twin_costs: Vec<f64> = empty.ct.iter().map(|c| c.iter().sum()).collect();
    let (tc_mean, tc_sd) = mean_sd(&twin_costs);
    let unit_twin_mean: Vec<f64> = (0..nu)
        .map(|u| empty.ct.iter().map(|c| c[u]).sum::<f64>() / empty.ct.len() as f64)
        .collect();
    // The structured gap: the cost above the twin's mean. It can be ≤ 0 when the gap was
    // found by the cell test alone (a few cells far above the twin while the session's
    // total cost lies within the twin's spread); the share of it an effect closes is then
    // undefined (NaN), not infinite.
    let structured = cost - tc_mean;
    let share = |dh: f64| {
        if structured > 0.0 {
            dh / structured
        } else {
            f64::NAN
        }
    };
    let z_gap = (cost - tc_mean) / tc_sd;
    let (map, cell_maxima) = gap_map(session, &ch, &twin);
    let max_cell_z = map
        .iter()
        .filter(|r| r.channel == "G2" && r.z.is_finite())
        .map(|r| r.z)
        .fold(f64::NEG_INFINITY, f64::max);
    let thresholds = gap_thresholds(&twin_costs, &cell_maxima, opts.false_gap_rate);
    let is_structured = z_gap > thresholds.cost_z || max_cell_z > thresholds.cell_z;
    let make_result = |set: &[usize], st: &SetStats| -> EffectResult {
        let (_, _, params) = set_cols(set);
        let excess = (cost - st.delta_in - mean_sd(&st.cost_after_twin).0).max(0.0);
        let estimates = params
            .into_iter()
            .enumerate()
            .map(|(i, (_, p))| {
                let sd = st.theta_twin_sd[i].hypot(st.theta_jack_sd[i]);
                let bias_bound = excess.sqrt() * st.theta_twin_sd[i];
                let half = 1.645 * sd + bias_bound;
                Estimate {
                    linear: st.theta[i],
                    value: st.theta[i],
                    sd,
                    bias_bound,
                    ci90: (st.theta[i] - half, st.theta[i] + half),
                    param: p,
                }
            })
            .collect();
        let z = (st.dh - st.null_mean) / st.null_sd.max(1e-12);
        EffectResult {
            name: set
                .iter()
                .map(|&e| lib[e].name())
                .collect::<Vec<_>>()
                .join(" + "),
            acts: set
                .iter()
                .map(|&e| lib[e].acts())
                .collect::<Vec<_>>()
                .join("; "),
            estimates,
            delta_in: st.delta_in,
            delta_heldout: st.dh,
            null_mean: st.null_mean,
            null_sd: st.null_sd,
            z_heldout: z,
            closed_fraction: share(st.dh),
            // Accepted: held-out gain beyond the twin null, estimates inside the
            // parameters' physical bounds (G7 plausibility).
            accepted: z > opts.z_accept
                && st.dh > 0.0
                && set_cols(set)
                    .2
                    .iter()
                    .zip(st.theta.iter())
                    .all(|((_, p), v)| *v >= p.bounds.0 && *v <= p.bounds.1),
            selected: false,
            refit: false,
            shapley_share: f64::NAN,
        }
    };
    // Single effects.
    let mut singles: Vec<(usize, SetStats, EffectResult)> = (0..lib.len())
        .map(|e| {
            let (cols, prior, _) = set_cols(&[e]);
            let st = stats(&normal(&data, &cols, &prior));
            let r = make_result(&[e], &st);
            (e, st, r)
        })
        .collect();
    // Rank: accepted effects first, by held-out gain beyond the gain the effect makes
    // on the twin's noise alone (`ΔH − null mean`: an effect whose signature fits the
    // pipeline's own systematic residual — the filter mismatch fits the smoothing's
    // seat-off residual, null mean ≈ 260 — is not credited with it); among accepted
    // effects within one twin-cost SD of the best (differences the noise cannot
    // resolve), the one with the fewest parameters leads.
    let excess = |r: &EffectResult| r.delta_heldout - r.null_mean;
    singles.sort_by(|a, b| {
        b.2.accepted
            .cmp(&a.2.accepted)
            .then(excess(&b.2).total_cmp(&excess(&a.2)))
    });
    if let Some(best) = singles
        .first()
        .filter(|s| s.2.accepted)
        .map(|s| excess(&s.2))
    {
        let np = |e: usize| lib[e].params().len();
        if let Some(lead) = (0..singles.len())
            .filter(|&i| singles[i].2.accepted && excess(&singles[i].2) >= best - tc_sd)
            .min_by_key(|&i| (np(singles[i].0), i))
        {
            let s = singles.remove(lead);
            singles.insert(0, s);
        }
    }
    // Pairs of the leading singles.
    let top: Vec<usize> = singles.iter().take(opts.top_pairs).map(|s| s.0).collect();
    let mut pairs = Vec::new();
    for i in 0..top.len() {
        for j in i + 1..top.len() {
            let set = [top[i], top[j]];
            let (cols, prior, _) = set_cols(&set);
            let st = stats(&normal(&data, &cols, &prior));
            pairs.push(make_result(&set, &st));
        }
    }
    pairs.sort_by(|a, b| b.z_heldout.total_cmp(&a.z_heldout));
    // Forward selection, only when the gap is beyond the noise floor: add the
    // accepted effect with the largest held-out gain over the current set while the
    // remaining gap is still structured and the increment is beyond the twin null.
    let z_of = |st: &SetStats| {
        let (m, sd) = mean_sd(&st.cost_after_twin);
        (cost - st.delta_in - m) / sd
    };
    let mut selected: Vec<usize> = Vec::new();
    let mut current: Option<SetStats> = None;
    let first = singles.iter().position(|s| s.2.accepted);
    if let (true, Some(fi)) = (is_structured, first) {
        selected.push(singles[fi].0);
        let (cols, prior, _) = set_cols(&selected);
        current = Some(stats(&normal(&data, &cols, &prior)));
        while selected.len() < opts.max_selected
            && z_of(current.as_ref().expect("set")) > thresholds.cost_z
        {
            let base = current.as_ref().expect("set");
            let mut best: Option<(usize, f64, SetStats)> = None;
            // An effect confounded with the selected set (principal-angle cosine
            // above CONFOUND_COS) cannot be told apart from it in this session: it is
            // not added (the confound report names the pair).
            let sel_cols = set_cols(&selected).0;
            for s in singles.iter().filter(|s| {
                s.2.accepted
                    && !selected.contains(&s.0)
                    && principal_cos(&data, &sel_cols, &set_cols(&[s.0]).0) <= CONFOUND_COS
            }) {
                let mut set = selected.clone();
                set.push(s.0);
                let (cols, prior, _) = set_cols(&set);
                let st = stats(&normal(&data, &cols, &prior));
                // Null of the increment: the two nulls' difference (SDs combined).
                let inc = st.dh - base.dh - (st.null_mean - base.null_mean);
                let null_inc_sd = (st.null_sd.powi(2) + base.null_sd.powi(2)).sqrt();
                let z = inc / null_inc_sd.max(1e-12);
                let plausible = set_cols(&set)
                    .2
                    .iter()
                    .zip(st.theta.iter())
                    .all(|((_, p), v)| *v >= p.bounds.0 && *v <= p.bounds.1);
                if plausible && z > opts.z_accept && best.as_ref().is_none_or(|b| inc > b.1) {
                    best = Some((s.0, inc, st));
                }
            }
            match best {
                Some((e, _, st)) => {
                    selected.push(e);
                    current = Some(st);
                }
                None => break,
            }
        }
        // Parsimony over sets: greedy selection can take a many-parameter effect that
        // absorbs parts of two real ones (a thigh COM shift for a COP offset and a
        // gain). When the selection explains the gap, the set that also explains it —
        // held-out gain within one twin-cost SD of the selection's (a difference the
        // noise cannot resolve), remaining cost within the threshold, plausible, no
        // confounded pair, every member's increment beyond its null — with the fewest
        // parameters is kept (the rule the single-effect ranking uses).
        if selected.len() >= 2 && z_of(current.as_ref().expect("set")) <= thresholds.cost_z {
            let mut pool: Vec<usize> = selected.clone();
            for s in singles.iter().filter(|s| s.2.accepted).take(opts.top_pairs) {
                if !pool.contains(&s.0) {
                    pool.push(s.0);
                }
            }
            let np = |set: &[usize]| set.iter().map(|&e| lib[e].params().len()).sum::<usize>();
            let base_dh = current.as_ref().map(|c| c.dh - c.null_mean).expect("set");
            let mut cache: std::collections::HashMap<Vec<usize>, SetStats> = Default::default();
            let mut stats_of = |set: &[usize]| -> SetStats {
                let mut key = set.to_vec();
                key.sort_unstable();
                cache
                    .entry(key)
                    .or_insert_with(|| {
                        let (cols, prior, _) = set_cols(set);
                        stats(&normal(&data, &cols, &prior))
                    })
                    .clone()
            };
            let mut best: (Vec<usize>, usize, f64) = (selected.clone(), np(&selected), base_dh);
            // The pool is the selection plus a few leading effects; 2ⁿ subsets.
            let n = pool.len().min(16);
            for mask in 1u32..(1 << n) {
                let set: Vec<usize> = (0..n)
                    .filter(|i| mask & (1 << i) != 0)
                    .map(|i| pool[i])
                    .collect();
                if set.len() > selected.len() || np(&set) >= best.1 {
                    continue;
                }
                let st = stats_of(&set);
                let plausible = set_cols(&set)
                    .2
                    .iter()
                    .zip(st.theta.iter())
                    .all(|((_, p), v)| *v >= p.bounds.0 && *v <= p.bounds.1);
                if !plausible
                    || st.dh - st.null_mean < base_dh - tc_sd
                    || z_of(&st) > thresholds.cost_z
                {
                    continue;
                }
                let members_count = set.iter().all(|&m| {
                    let rest: Vec<usize> = set.iter().copied().filter(|&x| x != m).collect();
                    if rest.is_empty() {
                        return true;
                    }
                    let r = stats_of(&rest);
                    let sd = (st.null_sd.powi(2) + r.null_sd.powi(2)).sqrt();
                    ((st.dh - r.dh) - (st.null_mean - r.null_mean)) / sd.max(1e-12) > opts.z_accept
                });
                let unconfounded = set.iter().enumerate().all(|(i, &a)| {
                    set[i + 1..].iter().all(|&b| {
                        principal_cos(&data, &set_cols(&[a]).0, &set_cols(&[b]).0) <= CONFOUND_COS
                    })
                });
                if members_count && unconfounded {
                    best = (set.clone(), np(&set), st.dh - st.null_mean);
                }
            }
            if best.0 != selected {
                current = Some(stats_of(&best.0));
                selected = best.0;
            }
        }
    }
    // Final set: estimates, nonlinear refit, remaining gap.
    let mut final_result = None;
    let mut z_after = z_gap;
    let mut closed_fraction = 0.0;
    let mut closed_ci90 = (0.0, 0.0);
    let mut shrinkage = Vec::new();
    let (mut refit_evaluations, mut refit_seconds) = (0usize, 0.0);
    if let Some(st) = &current {
        let mut res = make_result(&selected, st);
        let (cols, _, params) = set_cols(&selected);
        // Nonlinear refit of the effects whose signature is first order.
        let mut theta: Vec<f64> = st.theta.iter().copied().collect();
        let needs_refit = selected.iter().any(|&e| !lib[e].exact());
        if needs_refit {
            let t_refit = std::time::Instant::now();
            let (th, evals) = refit(
                &RefitInput {
                    session,
                    lib: &lib,
                    selected: &selected,
                    params: &params,
                    d: &data,
                    sigs: &sigs,
                },
                theta,
                &res.estimates.iter().map(|e| e.sd).collect::<Vec<_>>(),
                opts.refit_solver,
            );
            theta = th;
            refit_evaluations = evals;
            refit_seconds = t_refit.elapsed().as_secs_f64();
            res.refit = true;
        }
        let cost_after = if needs_refit {
            pipeline_cost(
                &RefitInput {
                    session,
                    lib: &lib,
                    selected: &selected,
                    params: &params,
                    d: &data,
                    sigs: &sigs,
                },
                &theta,
            )
        } else {
            cost - st.delta_in
        };
        let (ca_mean, ca_sd) = mean_sd(&st.cost_after_twin);
        let excess = (cost_after - ca_mean).max(0.0);
        for (i, est) in res.estimates.iter_mut().enumerate() {
            est.value = theta[i];
            est.bias_bound = excess.sqrt() * st.theta_twin_sd[i];
            let half = 1.645 * est.sd + est.bias_bound;
            est.ci90 = (theta[i] - half, theta[i] + half);
        }
        z_after = (cost_after - ca_mean) / ca_sd;
        closed_fraction = share(st.dh);
        // Bootstrap over units.
        let mut rng = Rng::new(opts.seed ^ 0xB007);
        // A draw whose resampled units hold no cost above the twin's has no defined
        // fraction and is left out.
        let mut fr: Vec<f64> = (0..2000)
            .filter_map(|_| {
                let (mut g, mut s) = (0.0, 0.0);
                for _ in 0..nu {
                    let u = ((rng.uniform() * nu as f64) as usize).min(nu - 1);
                    g += st.dh_units[u];
                    s += empty.c[u] - unit_twin_mean[u];
                }
                (s > 0.0).then_some(g / s)
            })
            .collect();
        fr.sort_by(f64::total_cmp);
        if !fr.is_empty() && closed_fraction.is_finite() {
            let q = |p: f64| fr[((p * fr.len() as f64) as usize).min(fr.len() - 1)];
            closed_ci90 = (q(0.05), q(0.95));
        } else {
            closed_ci90 = (f64::NAN, f64::NAN);
        }
        shrinkage = shrink_rows(&data, &ch, &cols, st);
        final_result = Some(res);
    }
    let verdict = if !is_structured {
        Verdict::Null
    } else if selected.is_empty()
        || z_after > thresholds.cost_z
        || closed_fraction < opts.min_closed
    {
        Verdict::UnexplainedStructured
    } else {
        Verdict::Explained
    };
    // Shapley attribution of the selected set's held-out gain: v(S) the held-out gain
    // of each subset S, from one set of normal equations over the set's columns.
    let (attribution, attribution_exact) = if selected.is_empty() {
        (Vec::new(), true)
    } else {
        let (cols, prior, _) = set_cols(&selected);
        let nm = normal(&data, &cols, &prior);
        let sizes: Vec<usize> = selected.iter().map(|&e| lib[e].params().len()).collect();
        let game = HeldOutGame::new(&nm, &sizes);
        let (phi, exact) = shapley(game.players(), &mut |m| game.value(m), opts.seed);
        let total: f64 = phi.iter().sum();
        let rows = selected
            .iter()
            .zip(&phi)
            .map(|(&e, &p)| Attribution {
                effect: lib[e].name(),
                shapley: p,
                share: p / total,
                closed_fraction: share(p),
            })
            .collect();
        (rows, exact)
    };
    // Rank list: singles, the selected flagged; the final set's refit estimates replace
    // the single's when one effect was selected.
    let mut effects: Vec<EffectResult> = singles.iter().map(|s| s.2.clone()).collect();
    for e in &mut effects {
        e.selected = selected.iter().any(|&s| lib[s].name() == e.name);
    }
    if let (Some(fr), 1) = (&final_result, selected.len())
        && let Some(e) = effects.iter_mut().find(|e| e.name == fr.name)
    {
        *e = fr.clone();
        e.selected = true;
    }
    for e in &mut effects {
        if let Some(a) = attribution.iter().find(|a| a.effect == e.name) {
            e.shapley_share = a.share;
        }
    }
    // Confounds among the leading singles (and the selected).
    let mut conf_set: Vec<usize> = singles.iter().take(opts.top_pairs).map(|s| s.0).collect();
    for &s in &selected {
        if !conf_set.contains(&s) {
            conf_set.push(s);
        }
    }
    let mut confounds = Vec::new();
    for i in 0..conf_set.len() {
        for j in i + 1..conf_set.len() {
            let (a, b) = (conf_set[i], conf_set[j]);
            let cosine = principal_cos(&data, &set_cols(&[a]).0, &set_cols(&[b]).0);
            confounds.push(Confound {
                a: lib[a].name(),
                b: lib[b].name(),
                cosine,
                confounded: cosine > CONFOUND_COS,
                separate_by: separate_by(lib[a].kind(), lib[b].kind()),
            });
        }
    }
    confounds.sort_by(|a, b| b.cosine.total_cmp(&a.cosine));
    let mut lines = Vec::new();
    for (t, c) in session.trials.iter().zip(&ch) {
        for (pi, p) in c.phase_names.iter().enumerate() {
            if let Some((u, x, f)) = line_of_action(c, pi) {
                lines.push(LineOfAction {
                    trial: t.name.clone(),
                    phase: p.clone(),
                    direction: [u.x, u.y, u.z],
                    point_m: [x.x, x.y, x.z],
                    force_n: f,
                });
            }
        }
    }
    // Residual series with the leading effect's fitted signature.
    let (fit_set, fit_theta): (Vec<usize>, Vec<f64>) = match &final_result {
        Some(r) => (
            selected.clone(),
            r.estimates.iter().map(|e| e.value).collect(),
        ),
        None => match singles.first() {
            Some(s) => (vec![s.0], s.1.theta.iter().copied().collect()),
            None => (vec![], vec![]),
        },
    };
    let fit_cols = set_cols(&fit_set).0;
    let series = session
        .trials
        .iter()
        .zip(&ch)
        .enumerate()
        .map(|(ti, (t, c))| {
            let (bw, bwh) = (c.body_weight_n, c.body_weight_n * c.height_m);
            let scale = |j: usize| if j < 3 { 100.0 / bw } else { 100.0 / bwh };
            let fitted = (0..c.n_frames())
                .map(|k| {
                    std::array::from_fn(|j| {
                        scale(j)
                            * fit_cols
                                .iter()
                                .zip(&fit_theta)
                                .map(|((sig, pi, si), th)| sig[ti][*pi][k][j] * si * th)
                                .sum::<f64>()
                    })
                })
                .collect();
            TrialSeries {
                trial: t.name.clone(),
                time_s: t.solved.time.clone(),
                phase: c.phase.clone(),
                phase_names: c.phase_names.clone(),
                residual: c
                    .residual
                    .iter()
                    .map(|r| std::array::from_fn(|j| r[j] * scale(j)))
                    .collect(),
                fitted,
            }
        })
        .collect();
    let fitted_effect = fit_set
        .iter()
        .map(|&e| lib[e].name())
        .collect::<Vec<_>>()
        .join(" + ");
    let text = verdict_text(
        verdict,
        final_result.as_ref(),
        (max_cell_z, &thresholds),
        z_gap,
        z_after,
        closed_fraction,
        closed_ci90,
        &map,
    );
    Ok(Diagnosis {
        verdict,
        text,
        noise: twin.noise.clone(),
        replicas: twin.replicas.len(),
        cost,
        twin_cost_mean: tc_mean,
        twin_cost_sd: tc_sd,
        z_gap,
        z_after,
        max_cell_z,
        thresholds,
        selected: selected.iter().map(|&e| lib[e].name()).collect(),
        closed_fraction,
        closed_ci90,
        attribution,
        attribution_exact,
        effects,
        pairs,
        confounds,
        shrinkage,
        map,
        lines_of_action: lines,
        series,
        fitted_effect,
        refit_evaluations,
        refit_seconds,
        twin_seconds: twin.seconds,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

fn shrink_rows(d: &Data, ch: &[TrialChannels], cols: &[Column], st: &SetStats) -> Vec<Shrinkage> {
    let mut out = Vec::new();
    for (u, (ti, range, name)) in d.units.iter().enumerate() {
        let th = &st.theta_loo[u];
        let c = &ch[*ti];
        let (bw, bwh) = (c.body_weight_n, c.body_weight_n * c.height_m);
        for comp in 0..6 {
            let scale = if comp < 3 { 100.0 / bw } else { 100.0 / bwh };
            let (mut b2, mut a2, mut t2, mut n) = (0.0, 0.0, 0.0, 0usize);
            for k in range.clone() {
                if d.w[*ti][k][comp] == 0.0 {
                    continue;
                }
                let r = d.r[*ti][k][comp];
                let fit: f64 = cols
                    .iter()
                    .enumerate()
                    .map(|(j, (sig, pi, s))| sig[*ti][*pi][k][comp] * s * th[j])
                    .sum();
                b2 += r * r;
                a2 += (r - fit).powi(2);
                t2 += d.rt.iter().map(|rt| rt[*ti][k][comp].powi(2)).sum::<f64>()
                    / d.rt.len().max(1) as f64;
                n += 1;
            }
            if n == 0 {
                continue;
            }
            let rms = |x: f64| scale * (x / n as f64).sqrt();
            out.push(Shrinkage {
                unit: name.clone(),
                component: WRENCH[comp].to_string(),
                unit_of_value: if comp < 3 { "%BW" } else { "%BW·H" },
                before: rms(b2),
                after: rms(a2),
                twin: rms(t2),
                delta_marker_rms_mm: 0.0,
            });
        }
    }
    out
}

/// The gap map, and per replica the largest leave-one-replica-out z over the G2 cells
/// (the null distribution of [`Diagnosis::max_cell_z`]).
fn gap_map(session: &GapSession, ch: &[TrialChannels], twin: &Twin) -> (Vec<MapRow>, Vec<f64>) {
    let mut out = Vec::new();
    let mut maxima = vec![f64::NEG_INFINITY; twin.replicas.len()];
    for (i, c) in ch.iter().enumerate() {
        let obs = cells(c);
        let reps: Vec<Vec<Cell>> = twin.replicas.iter().map(|r| cells(&r[i])).collect();
        for cell in obs {
            let vals: Vec<f64> = reps
                .iter()
                .filter_map(|rc| {
                    rc.iter()
                        .find(|x| {
                            x.channel == cell.channel
                                && x.component == cell.component
                                && x.phase == cell.phase
                                && x.band == cell.band
                        })
                        .map(|x| x.value)
                })
                .collect();
            let (m, s) = mean_sd(&vals);
            if cell.channel == "G2" && vals.len() == maxima.len() {
                for (mx, z) in maxima.iter_mut().zip(loo_z(&vals)) {
                    *mx = mx.max(z);
                }
            }
            out.push(MapRow {
                trial: session.trials[i].name.clone(),
                channel: cell.channel,
                component: cell.component,
                phase: cell.phase,
                band: cell.band,
                unit: cell.unit,
                value: cell.value,
                twin_mean: m,
                twin_sd: s,
                z: (cell.value - m) / s,
            });
        }
    }
    maxima.retain(|x| x.is_finite());
    (out, maxima)
}

#[allow(clippy::too_many_arguments)]
fn verdict_text(
    v: Verdict,
    r: Option<&EffectResult>,
    (max_cell, th): (f64, &GapThresholds),
    z_gap: f64,
    z_after: f64,
    closed: f64,
    ci: (f64, f64),
    map: &[MapRow],
) -> String {
    let worst = |n: usize| -> String {
        let mut m: Vec<&MapRow> = map
            .iter()
            .filter(|r| r.z.is_finite() && r.channel == "G2")
            .collect();
        m.sort_by(|a, b| b.z.total_cmp(&a.z));
        m.iter()
            .take(n)
            .map(|r| {
                format!(
                    "{} {} in {} ({}) of {}: {:.2} {} vs noise {:.2} (z = {:.1})",
                    r.channel,
                    r.component,
                    r.phase,
                    r.band,
                    r.trial,
                    r.value,
                    r.unit,
                    r.twin_mean,
                    r.z
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    };
    let est = |r: &EffectResult| {
        r.estimates
            .iter()
            .map(|e| {
                format!(
                    "{} = {:.2} {} (90 % CI {:.2} to {:.2})",
                    e.param.name, e.value, e.param.unit, e.ci90.0, e.ci90.1
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    match (v, r) {
        (Verdict::Null, _) => format!(
            "Nothing beyond noise: the root residual is within the synthetic twin's noise floor (cost z = {z_gap:.1}, threshold {:.1}; largest cell z = {max_cell:.1}, threshold {:.1}).",
            th.cost_z, th.cell_z
        ),
        (Verdict::Explained, Some(r)) => format!(
            "{}: {}. Modelling it removes {:.0} % ({:.0}–{:.0} %) of the held-out structured root-residual gap; what remains is within the noise floor (z = {z_after:.1}).",
            r.name,
            est(r),
            100.0 * closed,
            100.0 * ci.0,
            100.0 * ci.1
        ),
        (_, Some(r)) => format!(
            "Unexplained, structured: the gap is beyond noise (cost z = {z_gap:.1}, largest cell z = {max_cell:.1}); the best candidate {} ({}) removes {:.0} % of it held-out but {:.1} SD of structure remain. Largest cells: {}.",
            r.name,
            est(r),
            100.0 * closed,
            z_after,
            worst(3)
        ),
        _ => format!(
            "Unexplained, structured: the gap is beyond noise (cost z = {z_gap:.1}, largest cell z = {max_cell:.1}) and no effect of the library shrinks it held-out. Largest cells: {}.",
            worst(3)
        ),
    }
}
