//! Scoring: each case's [`Outcome`] (what the diagnosis said, reduced to what the
//! scorer needs) against its [`Truth`] → a [`CaseScore`]; the cases together → the
//! [`ScoreRow`]s of `bench_scores` (top-1 / top-3 accuracy, magnitude error against
//! 20 % or the resolution floor, 90 % CI coverage, false attribution on nulls,
//! held-out closure relative to the oracle, detection limit per effect, pair and
//! out-of-library verdicts) and the confusion matrix of `bench_confusion`.

use std::collections::BTreeMap;

use super::truth::{CaseKind, Level, Truth, TruthEffect};
use crate::gap::{Diagnosis, Verdict};

/// One parameter estimate of a ranked effect (display units).
#[derive(Debug, Clone, PartialEq)]
pub struct RankedEstimate {
    /// Parameter name.
    pub name: String,
    /// Estimate.
    pub value: f64,
    /// 90 % interval.
    pub ci90: (f64, f64),
}

/// One effect of the ranking.
#[derive(Debug, Clone, PartialEq)]
pub struct Ranked {
    /// Library name.
    pub name: String,
    /// Held-out z against the twin null (for a real case: its change).
    pub z_heldout: f64,
    /// Estimates.
    pub estimates: Vec<RankedEstimate>,
}

/// What a diagnosis said, as the scorer reads it.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Verdict.
    pub verdict: Verdict,
    /// Selected effects, in order.
    pub selected: Vec<String>,
    /// Ranking, best first.
    pub ranked: Vec<Ranked>,
    /// Effect pairs reported as confounded.
    pub confounded: Vec<(String, String)>,
    /// Held-out structured-gap fraction closed by the selection (NaN: undefined).
    pub closed_fraction: f64,
    /// The same fraction when the true effects are corrected at their true magnitude
    /// (`gap::correct`; NaN when not computed or not applicable).
    pub oracle_closed: f64,
    /// Verdict sentence.
    pub text: String,
}

impl Outcome {
    /// The outcome of a diagnosis (oracle not yet known).
    pub fn from_diagnosis(d: &Diagnosis) -> Outcome {
        Outcome {
            verdict: d.verdict,
            selected: d.selected.clone(),
            ranked: d
                .effects
                .iter()
                .map(|e| Ranked {
                    name: e.name.clone(),
                    z_heldout: e.z_heldout,
                    estimates: e
                        .estimates
                        .iter()
                        .map(|x| RankedEstimate {
                            name: x.param.name.clone(),
                            value: x.value,
                            ci90: x.ci90,
                        })
                        .collect(),
                })
                .collect(),
            confounded: d
                .confounds
                .iter()
                .filter(|c| c.confounded)
                .map(|c| (c.a.clone(), c.b.clone()))
                .collect(),
            closed_fraction: d.closed_fraction,
            oracle_closed: f64::NAN,
            text: d.text.clone(),
        }
    }

    /// A real case's outcome: the change from `original` to `injected` — the ranking
    /// by the increase of the held-out z, each estimate the injected one minus the
    /// original (its interval shifted by the original estimate); verdict, selection
    /// and closure of the injected copy.
    pub fn change(original: &Outcome, injected: &Outcome) -> Outcome {
        let mut ranked: Vec<Ranked> = injected
            .ranked
            .iter()
            .map(|e| {
                let o = original.ranked.iter().find(|x| x.name == e.name);
                let z0 = o.map_or(0.0, |x| x.z_heldout);
                Ranked {
                    name: e.name.clone(),
                    z_heldout: e.z_heldout - if z0.is_finite() { z0 } else { 0.0 },
                    estimates: e
                        .estimates
                        .iter()
                        .map(|x| {
                            let v0 = o
                                .and_then(|o| o.estimates.iter().find(|y| y.name == x.name))
                                .map_or(0.0, |y| y.value);
                            RankedEstimate {
                                name: x.name.clone(),
                                value: x.value - v0,
                                ci90: (x.ci90.0 - v0, x.ci90.1 - v0),
                            }
                        })
                        .collect(),
                }
            })
            .collect();
        ranked.sort_by(|a, b| b.z_heldout.total_cmp(&a.z_heldout));
        Outcome {
            ranked,
            ..injected.clone()
        }
    }

    /// The claim: `null`, `unexplained` or the selected effects (`a + b`).
    pub fn claim(&self) -> String {
        match self.verdict {
            Verdict::Null => "null".into(),
            Verdict::UnexplainedStructured => "unexplained".into(),
            Verdict::Explained => self.selected.join(" + "),
        }
    }
}

/// The magnitude score of one true effect.
#[derive(Debug, Clone, PartialEq)]
pub struct MagnitudeScore {
    /// Effect.
    pub effect: String,
    /// ‖estimate − truth‖ over the scored parameters (display units).
    pub abs_error: f64,
    /// `abs_error / ‖truth‖`.
    pub rel_error: f64,
    /// Within 20 % or, per parameter, within the resolution floor.
    pub within: bool,
    /// Every scored parameter's 90 % interval covers its truth.
    pub covered: bool,
    /// The estimate of the primary parameter (display units).
    pub estimate: f64,
}

/// The score of one case.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseScore {
    /// Truth label (confusion row).
    pub truth_label: String,
    /// Claim (confusion column).
    pub claim: String,
    /// Top-ranked effect.
    pub top1_name: String,
    /// Single / real: the true effect ranks first.
    pub top1: Option<bool>,
    /// Single / real: the true effect ranks in the first three.
    pub top3: Option<bool>,
    /// Single / real: the first-ranked effect is of the true kind.
    pub top1_kind: Option<bool>,
    /// Magnitude of the true effect(s), where ranked and scored.
    pub magnitude: Vec<MagnitudeScore>,
    /// Diagnosed closure / oracle closure.
    pub closure_ratio: Option<f64>,
    /// Null: an effect was claimed (`explained`).
    pub false_attribution: Option<bool>,
    /// Null: a gap was reported (`explained` or `unexplained`).
    pub false_gap: Option<bool>,
    /// Out of library: called `unexplained, structured`.
    pub ool_unexplained: Option<bool>,
    /// Out of library: a library effect was claimed.
    pub ool_misattributed: Option<bool>,
    /// Pair: both in the top 3, or flagged as confounded with each other.
    pub pair_ok: Option<bool>,
}

fn rank_of(o: &Outcome, name: &str) -> Option<usize> {
    o.ranked.iter().position(|r| r.name == name)
}

/// Magnitude score of `t` from its entry in the ranking (`None` when not ranked or
/// nothing is scored).
pub fn magnitude(o: &Outcome, t: &TruthEffect) -> Option<MagnitudeScore> {
    let r = o.ranked.iter().find(|r| r.name == t.effect)?;
    let (mut e2, mut t2) = (0.0, 0.0);
    let (mut floor_ok, mut covered, mut any) = (true, true, false);
    let mut primary = f64::NAN;
    for p in t.params.iter().filter(|p| p.scored) {
        let est = r.estimates.iter().find(|x| x.name == p.name)?;
        any = true;
        if primary.is_nan() {
            primary = est.value;
        }
        let e = est.value - p.value;
        e2 += e * e;
        t2 += p.value * p.value;
        floor_ok &= e.abs() <= p.floor;
        covered &= est.ci90.0 <= p.value && p.value <= est.ci90.1;
    }
    if !any {
        return None;
    }
    let abs_error = e2.sqrt();
    let rel_error = abs_error / t2.sqrt();
    Some(MagnitudeScore {
        effect: t.effect.clone(),
        abs_error,
        rel_error,
        within: rel_error <= 0.2 || floor_ok,
        covered,
        estimate: primary,
    })
}

fn kind_of(name: &str) -> &str {
    name.split(':').next().unwrap_or(name)
}

/// Score one case.
pub fn score_case(truth: &Truth, o: &Outcome) -> CaseScore {
    let top1_name = o.ranked.first().map(|r| r.name.clone()).unwrap_or_default();
    let single = matches!(truth.kind, CaseKind::Single | CaseKind::Real);
    let first = truth.effects.first();
    let (top1, top3, top1_kind) = match (single, first) {
        (true, Some(t)) => {
            let r = rank_of(o, &t.effect);
            (
                Some(r == Some(0)),
                Some(r.is_some_and(|r| r < 3)),
                Some(kind_of(&top1_name) == t.kind),
            )
        }
        _ => (None, None, None),
    };
    let magnitude: Vec<MagnitudeScore> = truth
        .effects
        .iter()
        .filter_map(|t| magnitude(o, t))
        .collect();
    let closure_ratio = if matches!(truth.kind, CaseKind::Single | CaseKind::Pair)
        && o.oracle_closed.is_finite()
        && o.oracle_closed > 0.0
    {
        let got = if o.closed_fraction.is_finite() && o.verdict != Verdict::Null {
            o.closed_fraction
        } else {
            0.0
        };
        Some(got / o.oracle_closed)
    } else {
        None
    };
    let is = |k: CaseKind| truth.kind == k;
    let pair_ok = if is(CaseKind::Pair) && truth.effects.len() == 2 {
        let (a, b) = (&truth.effects[0].effect, &truth.effects[1].effect);
        let in3 = |n: &str| rank_of(o, n).is_some_and(|r| r < 3);
        let flagged = o
            .confounded
            .iter()
            .any(|(x, y)| (x == a && y == b) || (x == b && y == a));
        Some((in3(a) && in3(b)) || flagged)
    } else {
        None
    };
    CaseScore {
        truth_label: truth.label(),
        claim: o.claim(),
        top1_name,
        top1,
        top3,
        top1_kind,
        magnitude,
        closure_ratio,
        false_attribution: is(CaseKind::Null).then_some(o.verdict == Verdict::Explained),
        false_gap: is(CaseKind::Null).then_some(o.verdict != Verdict::Null),
        ool_unexplained: is(CaseKind::OutOfLibrary)
            .then_some(o.verdict == Verdict::UnexplainedStructured),
        ool_misattributed: is(CaseKind::OutOfLibrary).then_some(o.verdict == Verdict::Explained),
        pair_ok,
    }
}

/// One row of `bench_scores`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScoreRow {
    /// Metric name.
    pub metric: String,
    /// Scope (`all`, an effect, `effect/level`).
    pub scope: String,
    /// Value (a fraction, a ratio, or display units for detection limits).
    pub value: f64,
    /// Cases it is computed over.
    pub n: usize,
    /// Target as text (`≥ 0.90`), empty when none.
    pub target: String,
    /// Whether the target is met (`None`: no target or no case).
    pub met: Option<bool>,
}

/// A scored case, as the aggregation needs it.
#[derive(Debug, Clone)]
pub struct Scored<'a> {
    /// Truth.
    pub truth: &'a Truth,
    /// Score.
    pub score: &'a CaseScore,
}

fn fraction(x: impl Iterator<Item = bool>) -> (f64, usize) {
    let (mut k, mut n) = (0usize, 0usize);
    for b in x {
        n += 1;
        k += usize::from(b);
    }
    (if n > 0 { k as f64 / n as f64 } else { f64::NAN }, n)
}

fn median(mut x: Vec<f64>) -> f64 {
    x.retain(|v| v.is_finite());
    if x.is_empty() {
        return f64::NAN;
    }
    x.sort_by(f64::total_cmp);
    let n = x.len();
    if n % 2 == 1 {
        x[n / 2]
    } else {
        0.5 * (x[n / 2 - 1] + x[n / 2])
    }
}

/// Target comparison.
#[derive(Debug, Clone, Copy)]
enum Target {
    AtLeast(f64),
    AtMost(f64),
    Within(f64, f64),
    None,
}

fn row(metric: &str, scope: &str, (value, n): (f64, usize), t: Target) -> ScoreRow {
    let (target, met) = match t {
        Target::AtLeast(x) => (format!(">= {x}"), Some(value >= x)),
        Target::AtMost(x) => (format!("<= {x}"), Some(value <= x)),
        Target::Within(a, b) => (format!("{a}-{b}"), Some(value >= a && value <= b)),
        Target::None => (String::new(), None),
    };
    ScoreRow {
        metric: metric.into(),
        scope: scope.into(),
        value,
        n,
        target,
        met: if n > 0 && value.is_finite() {
            met
        } else {
            None
        },
    }
}

fn level_of(t: &Truth) -> Option<Level> {
    t.effects.first().and_then(|e| e.level)
}

/// The scores of a set (issue 17's and sim2real §4.5's targets).
pub fn aggregate(cases: &[Scored]) -> Vec<ScoreRow> {
    let kind = |k: CaseKind| cases.iter().filter(move |c| c.truth.kind == k);
    let singles_above =
        || kind(CaseKind::Single).filter(|c| level_of(c.truth) == Some(Level::Above));
    let mut rows = vec![
        row(
            "top1",
            "single/above",
            fraction(singles_above().filter_map(|c| c.score.top1)),
            Target::AtLeast(0.9),
        ),
        row(
            "top3",
            "single/above",
            fraction(singles_above().filter_map(|c| c.score.top3)),
            Target::AtLeast(0.98),
        ),
        row(
            "top1_kind",
            "single/above",
            fraction(singles_above().filter_map(|c| c.score.top1_kind)),
            Target::None,
        ),
        row(
            "top1",
            "single/all",
            fraction(kind(CaseKind::Single).filter_map(|c| c.score.top1)),
            Target::None,
        ),
    ];
    // Magnitude and coverage where the true effect is top-1 (near and above).
    let found = || {
        kind(CaseKind::Single)
            .filter(|c| c.score.top1 == Some(true) && level_of(c.truth) != Some(Level::Below))
            .flat_map(|c| c.score.magnitude.iter())
    };
    rows.push(row(
        "magnitude_within_20pct_or_floor",
        "single/top1",
        fraction(found().map(|m| m.within)),
        Target::AtLeast(0.9),
    ));
    rows.push(row(
        "magnitude_median_rel_error",
        "single/top1",
        (
            median(found().map(|m| m.rel_error).collect()),
            found().count(),
        ),
        Target::None,
    ));
    rows.push(row(
        "ci90_coverage",
        "single/top1",
        fraction(found().map(|m| m.covered)),
        Target::Within(0.85, 0.95),
    ));
    rows.push(row(
        "null_false_attribution",
        "null",
        fraction(kind(CaseKind::Null).filter_map(|c| c.score.false_attribution)),
        Target::AtMost(0.05),
    ));
    rows.push(row(
        "null_false_gap",
        "null",
        fraction(kind(CaseKind::Null).filter_map(|c| c.score.false_gap)),
        Target::None,
    ));
    let ratios: Vec<f64> = singles_above()
        .filter_map(|c| c.score.closure_ratio)
        .collect();
    let nr = ratios.len();
    rows.push(row(
        "closure_vs_oracle_median",
        "single/above",
        (median(ratios), nr),
        Target::AtLeast(0.8),
    ));
    rows.push(row(
        "pair_both_top3_or_confounded",
        "pair",
        fraction(kind(CaseKind::Pair).filter_map(|c| c.score.pair_ok)),
        Target::AtLeast(0.8),
    ));
    rows.push(row(
        "ool_unexplained",
        "out_of_library",
        fraction(kind(CaseKind::OutOfLibrary).filter_map(|c| c.score.ool_unexplained)),
        Target::AtLeast(0.8),
    ));
    rows.push(row(
        "ool_misattributed",
        "out_of_library",
        fraction(kind(CaseKind::OutOfLibrary).filter_map(|c| c.score.ool_misattributed)),
        Target::AtMost(0.2),
    ));
    rows.push(row(
        "top1_change",
        "real",
        fraction(kind(CaseKind::Real).filter_map(|c| c.score.top1)),
        Target::AtLeast(0.8),
    ));
    let real_mag: Vec<bool> = kind(CaseKind::Real)
        .flat_map(|c| c.score.magnitude.iter().map(|m| m.within))
        .collect();
    rows.push(row(
        "magnitude_within_20pct_or_floor",
        "real",
        fraction(real_mag.into_iter()),
        Target::None,
    ));
    // Per out-of-library effect.
    let mut ool: BTreeMap<String, Vec<bool>> = BTreeMap::new();
    for c in kind(CaseKind::OutOfLibrary) {
        if let Some(b) = c.score.ool_unexplained {
            ool.entry(c.truth.label()).or_default().push(b);
        }
    }
    for (k, v) in ool {
        rows.push(row(
            "ool_unexplained",
            &k,
            fraction(v.into_iter()),
            Target::None,
        ));
    }
    // Per effect and level; the detection limit.
    let mut by: BTreeMap<(String, Level), (Vec<bool>, f64)> = BTreeMap::new();
    for c in kind(CaseKind::Single) {
        if let (Some(t), Some(b)) = (c.truth.effects.first(), c.score.top1)
            && let Some(l) = t.level
        {
            let e = by.entry((t.effect.clone(), l)).or_insert((Vec::new(), 0.0));
            e.0.push(b);
            e.1 = e.1.max(t.magnitude);
        }
    }
    // Per effect: (magnitude, top-1 fraction, cases) of each level.
    let mut levels: BTreeMap<String, Vec<(f64, f64, usize)>> = BTreeMap::new();
    for ((effect, level), (v, mag)) in &by {
        let f = fraction(v.iter().copied());
        rows.push(row(
            "top1",
            &format!("{effect}/{}", level.name()),
            f,
            Target::None,
        ));
        levels
            .entry(effect.clone())
            .or_default()
            .push((*mag, f.0, v.len()));
    }
    for (effect, mut ls) in levels {
        // The detection limit is the smallest magnitude from which every larger level
        // is found too (≥ 90 % top-1): a lucky small level under a failing larger one
        // is no limit.
        ls.sort_by(|a, b| a.0.total_cmp(&b.0));
        let n = ls.iter().map(|l| l.2).sum();
        let mut limit = f64::NAN;
        for &(mag, f, _) in ls.iter().rev() {
            if f >= 0.9 {
                limit = mag;
            } else {
                break;
            }
        }
        rows.push(row("detection_limit", &effect, (limit, n), Target::None));
    }
    rows
}

/// The confusion matrix: (truth label, claim) → count.
pub fn confusion(cases: &[Scored]) -> BTreeMap<(String, String), usize> {
    let mut m = BTreeMap::new();
    for c in cases {
        *m.entry((c.score.truth_label.clone(), c.score.claim.clone()))
            .or_insert(0) += 1;
    }
    m
}

#[cfg(test)]
mod tests;
