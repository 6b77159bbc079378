//! Corrections: accepted effects of the library applied to a session's data or model
//! before `biodyn run` processes it (`--correct EFFECT=VALUE`, the `[corrections]`
//! table of `session.toml`). The values are SI (`time_offset:FP2=0.008` is 8 ms),
//! several values of one effect in its parameter order (`cop_offset:FP1=0.010,-0.006`);
//! each value is the data's error as `gap_effects` reports it, and applying it
//! removes that error (the same `Effect::apply` the diagnosis refits through).

use std::collections::BTreeMap;

use super::GapError;
use super::effects::{Effect, library};
use crate::model::Model;
use crate::pipeline::contacts::PlateSeries;
use crate::pipeline::runner::TrialCorrection;

/// One resolved correction.
struct Item {
    /// The effect.
    effect: Box<dyn Effect>,
    /// SI values, parameter order.
    values: Vec<f64>,
    /// Highest 0-based plate the effect touches (plate effects).
    plate: Option<usize>,
    /// Where it was given (`--correct`, `session.toml [corrections]`).
    source: String,
}

/// The corrections of one run.
pub struct Corrections {
    items: Vec<Item>,
}

/// Parse `EFFECT=V1[,V2…]` (a `--correct` argument).
pub fn parse_argument(arg: &str) -> Result<(String, Vec<f64>), GapError> {
    let bad = |m: String| GapError::Input(format!("--correct {arg}: {m}"));
    let (name, vals) = arg
        .split_once('=')
        .ok_or_else(|| bad("expected EFFECT=VALUE (e.g. time_offset:FP2=0.008)".into()))?;
    let values = vals
        .split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| bad(format!("'{v}' is not a finite number (SI units)")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((name.trim().to_string(), values))
}

/// `kind:FPn` → plate n − 1.
fn plate_of(name: &str) -> Option<usize> {
    let (_, target) = name.split_once(':')?;
    target
        .strip_prefix("FP")?
        .parse::<usize>()
        .ok()
        .filter(|n| *n >= 1)
        .map(|n| n - 1)
}

impl Corrections {
    /// Resolve `list` (effect name, SI values, where it was given) against the
    /// library of `model` with the plates the names refer to. Unknown names, a wrong
    /// number of values and values outside the effect's physical bounds are errors
    /// naming the key; effects the pipeline cannot apply (unmeasured contacts) too.
    pub fn resolve(model: &Model, list: &[(String, Vec<f64>, String)]) -> Result<Self, GapError> {
        let mut plates: Vec<usize> = list.iter().filter_map(|(n, _, _)| plate_of(n)).collect();
        plates.sort_unstable();
        plates.dedup();
        let mut lib = library(model, &plates, &[]);
        let known = lib.iter().map(|e| e.name()).collect::<Vec<_>>();
        let mut items = Vec::new();
        for (name, values, source) in list {
            let err = |m: String| GapError::Input(format!("{source} '{name}': {m}"));
            let Some(i) = lib.iter().position(|e| e.name() == *name) else {
                return Err(GapError::Input(format!(
                    "{source} '{name}': unknown effect (known: {}, with FPn any plate number)",
                    known.join(", ")
                )));
            };
            let effect = lib.remove(i);
            let params = effect.params();
            if params.is_empty() || effect.kind() == "contact" {
                return Err(err(
                    "an unmeasured contact cannot be applied to the data; instrument the support instead".into(),
                ));
            }
            if values.len() != params.len() {
                return Err(err(format!(
                    "{} value(s) expected ({}), got {}",
                    params.len(),
                    params
                        .iter()
                        .map(|p| format!("{} in SI for {}", p.name, p.unit))
                        .collect::<Vec<_>>()
                        .join(", "),
                    values.len()
                )));
            }
            for (p, v) in params.iter().zip(values) {
                let d = v / p.to_si;
                if !(d >= p.bounds.0 && d <= p.bounds.1) {
                    return Err(err(format!(
                        "{} = {v} (SI) is {d} {}, outside the plausible range {} to {} {}",
                        p.name, p.unit, p.bounds.0, p.bounds.1, p.unit
                    )));
                }
            }
            items.push(Item {
                plate: plate_of(name),
                effect,
                values: values.clone(),
                source: source.clone(),
            });
        }
        Ok(Corrections { items })
    }

    /// No correction.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
}

impl TrialCorrection for Corrections {
    fn apply(
        &self,
        rate_hz: f64,
        plates: &mut [PlateSeries],
        model: &mut Model,
    ) -> Result<(), String> {
        for it in &self.items {
            if let Some(p) = it.plate
                && p >= plates.len()
            {
                return Err(format!(
                    "correction '{}' ({}): the recording has {} plate(s)",
                    it.effect.name(),
                    it.source,
                    plates.len()
                ));
            }
            if !it.effect.apply(&it.values, rate_hz, plates, model) {
                return Err(format!(
                    "correction '{}' cannot be applied through the pipeline",
                    it.effect.name()
                ));
            }
        }
        Ok(())
    }

    fn record(&self) -> serde_json::Value {
        serde_json::Value::Array(
            self.items
                .iter()
                .map(|it| {
                    let params: BTreeMap<String, serde_json::Value> = it
                        .effect
                        .params()
                        .iter()
                        .zip(&it.values)
                        .map(|(p, v)| {
                            (
                                p.name.clone(),
                                serde_json::json!({"si": v, "display": v / p.to_si, "unit": p.unit}),
                            )
                        })
                        .collect();
                    serde_json::json!({
                        "effect": it.effect.name(),
                        "values_si": it.values,
                        "parameters": params,
                        "source": it.source,
                    })
                })
                .collect(),
        )
    }
}
