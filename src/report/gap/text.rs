//! The verdict in a lab person's words: what is wrong with which instrument or model
//! part, by how much (estimate ± SD), how much of the held-out gap correcting it
//! removes, and the `biodyn run --correct` argument that applies it.

use crate::gap::diagnose::{Diagnosis, EffectResult, Estimate, Verdict};
use crate::report::page::three_significant;

/// `FP2` → `plate 2`.
fn plate(target: &str) -> String {
    match target.strip_prefix("FP") {
        Some(n) => format!("plate {n}"),
        None => target.to_string(),
    }
}

fn pm(e: &Estimate) -> String {
    format!(
        "{} ± {} {}",
        three_significant(e.value.abs()),
        three_significant(e.sd),
        e.param.unit
    )
}

/// One effect in lab terms (`plate 2 lags the markers by 11 ± 2 ms`).
pub fn effect_phrase(r: &EffectResult) -> String {
    let (kind, target) = r.name.split_once(':').unwrap_or((r.name.as_str(), ""));
    let e = &r.estimates;
    let first = e.first();
    match (kind, first) {
        ("time_offset", Some(x)) => {
            let who = if target == "all" {
                "the force plates".to_string()
            } else {
                plate(target)
            };
            let verb = match (target == "all", x.value >= 0.0) {
                (true, true) => "lag",
                (true, false) => "lead",
                (false, true) => "lags",
                (false, false) => "leads",
            };
            format!("{who} {verb} the markers by {}", pm(x))
        }
        ("cop_offset", Some(_)) => format!(
            "the centre of pressure of {} is offset by {}",
            plate(target),
            e.iter()
                .map(|x| format!("{} = {}{}", x.param.name, sign(x.value), pm(x)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        ("gain", Some(x)) => format!(
            "{} reads {} {}",
            plate(target),
            pm(x),
            if x.value >= 0.0 { "high" } else { "low" }
        ),
        ("rotation", Some(_)) => format!(
            "{} is rotated by {}",
            plate(target),
            e.iter()
                .map(|x| format!("{} {}{}", x.param.name, sign(x.value), pm(x)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        ("mass_scale", Some(x)) => format!(
            "the model is {} {} than the subject",
            pm(x),
            if x.value >= 0.0 { "heavier" } else { "lighter" }
        ),
        ("lab_tilt", Some(_)) => format!(
            "the lab's vertical is tilted by {}",
            e.iter()
                .map(|x| format!("{} {}{}", x.param.name, sign(x.value), pm(x)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        ("filter_mismatch", Some(x)) => format!(
            "the markers were smoothed more than the loads (near {target}; amplitude {})",
            pm(x)
        ),
        ("contact", Some(_)) => format!(
            "an unmeasured contact acts on {target} ({})",
            e.iter()
                .map(|x| format!("{} {}{}", x.param.name, sign(x.value), pm(x)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        _ => format!(
            "{}: {}",
            r.name,
            e.iter()
                .map(|x| format!("{} = {}{}", x.param.name, sign(x.value), pm(x)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

fn sign(v: f64) -> &'static str {
    if v < 0.0 { "−" } else { "" }
}

/// The `--correct` argument that applies the selected effect `r` (SI values, the
/// parameters in order): `time_offset:FP2=0.00774`.
pub fn correct_argument(r: &EffectResult) -> String {
    format!(
        "{}={}",
        r.name,
        r.estimates
            .iter()
            .map(|x| format!("{:.6e}", x.value * x.param.to_si))
            .map(|s| trim_exp(&s))
            .collect::<Vec<_>>()
            .join(",")
    )
}

/// `7.740000e-3` → `0.00774`.
fn trim_exp(s: &str) -> String {
    let v: f64 = s.parse().unwrap_or(f64::NAN);
    let mut t = format!("{v:.9}");
    if t.contains('.') {
        t = t.trim_end_matches('0').trim_end_matches('.').to_string();
    }
    t
}

/// The verdict paragraph: the numbers are the diagnosis's (the same as in
/// `gap_summary.json`), rounded to three significant digits.
pub fn verdict_paragraph(d: &Diagnosis) -> String {
    let fz = |f: fn(&crate::gap::diagnose::Shrinkage) -> f64| {
        let v: Vec<f64> = d
            .shrinkage
            .iter()
            .filter(|r| r.component == "Fz")
            .map(f)
            .collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    let selected: Vec<&EffectResult> = d
        .selected
        .iter()
        .filter_map(|s| d.effects.iter().find(|e| &e.name == s))
        .collect();
    match d.verdict {
        Verdict::Null => format!(
            "Nothing beyond noise: the root residual of this session is within the noise floor of its synthetic twin (weighted cost z = {:.1}, threshold {:.1}; largest map cell z = {:.1}, threshold {:.1}). No correction is indicated.",
            d.z_gap, d.thresholds.cost_z, d.max_cell_z, d.thresholds.cell_z
        ),
        Verdict::Explained => {
            let what = selected
                .iter()
                .map(|r| effect_phrase(r))
                .collect::<Vec<_>>()
                .join("; and ");
            let them = if selected.len() > 1 { "them" } else { "it" };
            let mut s = if d.closed_fraction.is_finite() {
                format!(
                    "{}{}; correcting {them} removes {:.0} % ({:.0}–{:.0} %) of the held-out structured root residual",
                    what[..1].to_uppercase(),
                    &what[1..],
                    100.0 * d.closed_fraction,
                    100.0 * d.closed_ci90.0,
                    100.0 * d.closed_ci90.1
                )
            } else {
                format!(
                    "{}{}; correcting {them} removes the held-out gap found in the gap map's cells (the session's total cost lies within the twin's spread, so no share of it is defined)",
                    what[..1].to_uppercase(),
                    &what[1..],
                )
            };
            if d.attribution.len() > 1 {
                s.push_str(&format!(
                    " (Shapley shares of that closure: {})",
                    d.attribution
                        .iter()
                        .map(|a| format!("{} {:.0} %", a.effect, 100.0 * a.share))
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
            if d.shrinkage.iter().any(|r| r.component == "Fz") {
                s.push_str(&format!(
                    " (held-out vertical residual {} → {} % BW RMS; noise floor {} % BW)",
                    three_significant(fz(|r| r.before)),
                    three_significant(fz(|r| r.after)),
                    three_significant(fz(|r| r.twin))
                ));
            }
            s.push_str(&format!(
                ". Apply it with `biodyn run SESSION {}`.",
                selected
                    .iter()
                    .map(|r| format!("--correct {}", correct_argument(r)))
                    .collect::<Vec<_>>()
                    .join(" ")
            ));
            s
        }
        Verdict::UnexplainedStructured => {
            let worst = d
                .map
                .iter()
                .filter(|r| r.channel == "G2" && r.z.is_finite())
                .max_by(|a, b| a.z.total_cmp(&b.z));
            let mut s =
                "A structured gap remains that none of biodyn's effects explains".to_string();
            if let Some(w) = worst {
                s.push_str(&format!(
                    ": it is largest in the {} root residual during {} ({}, {} {} against a noise floor of {}, z = {:.1})",
                    w.component,
                    w.phase,
                    w.band,
                    three_significant(w.value),
                    w.unit,
                    three_significant(w.twin_mean),
                    w.z
                ));
            }
            if let Some(r) = selected.first().copied().or(d.effects.first()) {
                let removed = if r.closed_fraction.is_finite() {
                    format!("removes {:.0} % held-out", 100.0 * r.closed_fraction)
                } else {
                    "removes part of the held-out gap".to_string()
                };
                s.push_str(&format!(
                    ". The best partial candidate is that {} ({removed}, not enough to reach the noise floor); check the instruments and the model for an effect outside the library",
                    effect_phrase(r),
                ));
            }
            s.push('.');
            s
        }
    }
}
