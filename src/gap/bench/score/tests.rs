//! The scoring on hand-made diagnoses: each metric can fail.

use super::*;
use crate::gap::bench::truth::{TruthParam, TruthSubject};

fn param(name: &str, value: f64, floor: f64) -> TruthParam {
    TruthParam {
        name: name.into(),
        value,
        unit: "ms".into(),
        floor,
        scored: true,
    }
}

fn truth(kind: CaseKind, effects: Vec<TruthEffect>) -> Truth {
    Truth {
        schema: "biodyn.gap_bench.truth/1",
        case: "case_000".into(),
        seed: 1,
        kind,
        source: "synthetic".into(),
        subject: Some(TruthSubject {
            mass_kg: 75.0,
            height_m: 1.75,
            sex: "male".into(),
        }),
        marker_noise_mm: Some(1.5),
        trials: vec![],
        effects,
        out_of_library: (kind == CaseKind::OutOfLibrary).then(|| "wobbling_mass:trunk".into()),
        description: String::new(),
    }
}

fn lag(dt: f64, level: Level) -> TruthEffect {
    TruthEffect {
        effect: "time_offset:FP2".into(),
        kind: "time_offset".into(),
        level: Some(level),
        magnitude: dt,
        limit_multiple: level.factor(),
        params: vec![param("dt", dt, 1.0)],
        correction_si: Some(vec![dt * 1e-3]),
    }
}

fn ranked(name: &str, value: f64, half: f64) -> Ranked {
    Ranked {
        name: name.into(),
        z_heldout: 10.0,
        estimates: vec![RankedEstimate {
            name: "dt".into(),
            value,
            ci90: (value - half, value + half),
        }],
    }
}

fn outcome(verdict: Verdict, ranked: Vec<Ranked>) -> Outcome {
    Outcome {
        selected: match verdict {
            Verdict::Explained => vec![ranked[0].name.clone()],
            _ => vec![],
        },
        verdict,
        ranked,
        confounded: vec![],
        closed_fraction: 0.72,
        oracle_closed: 0.90,
        text: String::new(),
    }
}

#[test]
fn a_correct_diagnosis_scores_top1_within_covered_and_its_closure_ratio() {
    let t = truth(CaseKind::Single, vec![lag(10.0, Level::Above)]);
    let o = outcome(
        Verdict::Explained,
        vec![
            ranked("time_offset:FP2", 9.2, 1.5),
            ranked("gain:FP2", 1.0, 0.1),
        ],
    );
    let s = score_case(&t, &o);
    assert_eq!(
        (s.top1, s.top3, s.top1_kind),
        (Some(true), Some(true), Some(true))
    );
    let m = &s.magnitude[0];
    assert!((m.abs_error - 0.8).abs() < 1e-12 && (m.rel_error - 0.08).abs() < 1e-12);
    assert!(m.within && m.covered);
    assert!((s.closure_ratio.unwrap() - 0.8).abs() < 1e-12);
    assert_eq!(s.claim, "time_offset:FP2");
    assert_eq!(s.truth_label, "time_offset:FP2");
}

#[test]
fn a_wrong_or_imprecise_diagnosis_fails_each_metric() {
    let t = truth(CaseKind::Single, vec![lag(10.0, Level::Above)]);
    // Second place, 30 % low (3 ms > the 1 ms floor), interval too narrow.
    let o = outcome(
        Verdict::Explained,
        vec![
            ranked("time_offset:all", 7.0, 0.5),
            ranked("time_offset:FP2", 7.0, 0.5),
        ],
    );
    let s = score_case(&t, &o);
    assert_eq!(
        (s.top1, s.top3, s.top1_kind),
        (Some(false), Some(true), Some(true))
    );
    assert!(!s.magnitude[0].within && !s.magnitude[0].covered);
    // Within the floor though above 20 %: a 2 ms lag read as 2.8 ms is within.
    let t2 = truth(CaseKind::Single, vec![lag(2.0, Level::Near)]);
    let o2 = outcome(
        Verdict::Explained,
        vec![ranked("time_offset:FP2", 2.8, 0.1)],
    );
    let m2 = &score_case(&t2, &o2).magnitude[0];
    assert!(m2.rel_error > 0.2 && m2.within && !m2.covered);
    // A null verdict closes nothing.
    let o3 = outcome(Verdict::Null, vec![ranked("time_offset:FP2", 10.0, 2.0)]);
    assert_eq!(score_case(&t, &o3).closure_ratio, Some(0.0));
}

#[test]
fn nulls_and_out_of_library_cases_score_their_verdicts() {
    let null = truth(CaseKind::Null, vec![]);
    let named = outcome(Verdict::Explained, vec![ranked("gain:FP2", 1.0, 0.2)]);
    let s = score_case(&null, &named);
    assert_eq!((s.false_attribution, s.false_gap), (Some(true), Some(true)));
    assert_eq!(s.top1, None);
    let quiet = outcome(Verdict::Null, vec![ranked("gain:FP2", 0.1, 0.2)]);
    let s = score_case(&null, &quiet);
    assert_eq!(
        (s.false_attribution, s.false_gap),
        (Some(false), Some(false))
    );
    assert_eq!(s.claim, "null");
    let ool = truth(CaseKind::OutOfLibrary, vec![]);
    let s = score_case(&ool, &named);
    assert_eq!(
        (s.ool_unexplained, s.ool_misattributed),
        (Some(false), Some(true))
    );
    let s = score_case(
        &ool,
        &outcome(
            Verdict::UnexplainedStructured,
            vec![ranked("gain:FP2", 1.0, 0.2)],
        ),
    );
    assert_eq!(
        (s.ool_unexplained, s.ool_misattributed),
        (Some(true), Some(false))
    );
    assert_eq!(s.truth_label, "ool:wobbling_mass:trunk");
}

#[test]
fn a_pair_counts_when_both_rank_in_the_top3_or_are_flagged_confounded() {
    let mut gain = lag(2.0, Level::Above);
    gain.effect = "gain:FP2".into();
    gain.kind = "gain".into();
    let t = truth(CaseKind::Pair, vec![lag(10.0, Level::Above), gain]);
    let mut o = outcome(
        Verdict::Explained,
        vec![
            ranked("time_offset:FP2", 10.0, 1.0),
            ranked("mass_scale", 1.0, 1.0),
            ranked("cop_offset:FP1", 1.0, 1.0),
            ranked("gain:FP2", 2.0, 1.0),
        ],
    );
    assert_eq!(score_case(&t, &o).pair_ok, Some(false));
    o.confounded
        .push(("gain:FP2".into(), "time_offset:FP2".into()));
    assert_eq!(score_case(&t, &o).pair_ok, Some(true));
    assert_eq!(score_case(&t, &o).truth_label, "time_offset:FP2 + gain:FP2");
}

#[test]
fn aggregation_finds_the_detection_limit_and_checks_the_targets() {
    // Below: 0 of 2 top-1; near: 2 of 2; above: 2 of 2 → the limit is the near magnitude.
    let mut truths = Vec::new();
    let mut outcomes = Vec::new();
    for (dt, level, hit) in [
        (0.5, Level::Below, false),
        (0.5, Level::Below, false),
        (1.0, Level::Near, true),
        (1.0, Level::Near, true),
        (2.5, Level::Above, true),
        (2.5, Level::Above, true),
    ] {
        truths.push(truth(CaseKind::Single, vec![lag(dt, level)]));
        let name = if hit { "time_offset:FP2" } else { "gain:FP2" };
        outcomes.push(outcome(Verdict::Explained, vec![ranked(name, dt, 0.5)]));
    }
    // One null misattributed of two: 50 % > 5 %.
    truths.push(truth(CaseKind::Null, vec![]));
    outcomes.push(outcome(
        Verdict::Explained,
        vec![ranked("gain:FP2", 1.0, 0.2)],
    ));
    truths.push(truth(CaseKind::Null, vec![]));
    outcomes.push(outcome(Verdict::Null, vec![ranked("gain:FP2", 0.0, 0.2)]));
    let scores: Vec<CaseScore> = truths
        .iter()
        .zip(&outcomes)
        .map(|(t, o)| score_case(t, o))
        .collect();
    let scored: Vec<Scored> = truths
        .iter()
        .zip(&scores)
        .map(|(truth, score)| Scored { truth, score })
        .collect();
    let rows = aggregate(&scored);
    let get = |m: &str, s: &str| {
        rows.iter()
            .find(|r| r.metric == m && r.scope == s)
            .unwrap()
            .clone()
    };
    let lim = get("detection_limit", "time_offset:FP2");
    assert_eq!((lim.value, lim.n), (1.0, 6));
    let top = get("top1", "single/above");
    assert_eq!((top.value, top.n, top.met), (1.0, 2, Some(true)));
    assert_eq!(get("top1", "time_offset:FP2/below").value, 0.0);
    let fa = get("null_false_attribution", "null");
    assert_eq!((fa.value, fa.n, fa.met), (0.5, 2, Some(false)));
    // Closure 0.72 / 0.90 on the two above cases.
    assert!((get("closure_vs_oracle_median", "single/above").value - 0.8).abs() < 1e-12);
    let c = confusion(&scored);
    assert_eq!(
        c[&("time_offset:FP2".to_string(), "gain:FP2".to_string())],
        2
    );
    assert_eq!(c[&("null".to_string(), "null".to_string())], 1);
    // No out-of-library case: no verdict on that target.
    assert_eq!(get("ool_unexplained", "out_of_library").met, None);
}

#[test]
fn a_lucky_small_level_under_a_failing_larger_one_is_no_detection_limit() {
    // Below: found; near: missed; above: found → the limit is the above magnitude.
    let truths: Vec<Truth> = [(0.5, Level::Below), (1.0, Level::Near), (2.5, Level::Above)]
        .into_iter()
        .map(|(dt, level)| truth(CaseKind::Single, vec![lag(dt, level)]))
        .collect();
    let outcomes: Vec<Outcome> = [true, false, true]
        .into_iter()
        .zip([0.5, 1.0, 2.5])
        .map(|(hit, dt)| {
            let name = if hit { "time_offset:FP2" } else { "gain:FP2" };
            outcome(Verdict::Explained, vec![ranked(name, dt, 0.5)])
        })
        .collect();
    let scores: Vec<CaseScore> = truths
        .iter()
        .zip(&outcomes)
        .map(|(t, o)| score_case(t, o))
        .collect();
    let scored: Vec<Scored> = truths
        .iter()
        .zip(&scores)
        .map(|(truth, score)| Scored { truth, score })
        .collect();
    let rows = aggregate(&scored);
    let lim = rows
        .iter()
        .find(|r| r.metric == "detection_limit" && r.scope == "time_offset:FP2")
        .unwrap();
    assert_eq!((lim.value, lim.n), (2.5, 3));
}
