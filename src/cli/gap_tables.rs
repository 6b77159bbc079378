//! The gap tables shared by `biodyn gap` on a session (`cli::gap`) and on an IMU arm
//! study (`cli::gap_arm`): `gap_effects`, `gap_shrinkage`, `gap_confounds`.

use crate::gap::diagnose::{Confound, EffectResult, Shrinkage};
use crate::table::{Column, Table};

pub(super) fn strs<'a>(it: impl Iterator<Item = &'a str>) -> Column {
    Column::Str(it.map(str::to_string).collect())
}

/// `gap_effects` (one row per ranked effect and parameter), `gap_shrinkage` and
/// `gap_confounds` of a diagnosis — the same schema for a session and an IMU arm study.
pub(super) fn result_tables(
    effects: &[EffectResult],
    verdict: &str,
    shrinkage: &[Shrinkage],
    confounds: &[Confound],
) -> [Table; 3] {
    // One row per effect and parameter, ranked.
    let mut rows = Vec::new();
    for (rank, e) in effects.iter().enumerate() {
        for p in &e.estimates {
            rows.push((rank + 1, e, p));
        }
    }
    let mut eff = Table::new("gap_effects");
    eff.push(
        "rank",
        Column::I64(rows.iter().map(|r| r.0 as i64).collect()),
    )
    .push("effect", strs(rows.iter().map(|r| r.1.name.as_str())))
    .push("acts", strs(rows.iter().map(|r| r.1.acts.as_str())))
    .push(
        "parameter",
        strs(rows.iter().map(|r| r.2.param.name.as_str())),
    )
    .push("unit", strs(rows.iter().map(|r| r.2.param.unit)))
    .push(
        "estimate",
        Column::F64(rows.iter().map(|r| r.2.value).collect()),
    )
    .push(
        "linear_estimate",
        Column::F64(rows.iter().map(|r| r.2.linear).collect()),
    )
    .push("sd", Column::F64(rows.iter().map(|r| r.2.sd).collect()))
    .push(
        "bias_bound",
        Column::F64(rows.iter().map(|r| r.2.bias_bound).collect()),
    )
    .push(
        "ci90_low",
        Column::F64(rows.iter().map(|r| r.2.ci90.0).collect()),
    )
    .push(
        "ci90_high",
        Column::F64(rows.iter().map(|r| r.2.ci90.1).collect()),
    )
    .push(
        "prior_sd",
        Column::F64(rows.iter().map(|r| r.2.param.prior_sd).collect()),
    )
    .push(
        "bound_low",
        Column::F64(rows.iter().map(|r| r.2.param.bounds.0).collect()),
    )
    .push(
        "bound_high",
        Column::F64(rows.iter().map(|r| r.2.param.bounds.1).collect()),
    )
    .push(
        "literature",
        strs(rows.iter().map(|r| r.2.param.literature)),
    )
    .push(
        "delta_heldout",
        Column::F64(rows.iter().map(|r| r.1.delta_heldout).collect()),
    )
    .push(
        "null_mean",
        Column::F64(rows.iter().map(|r| r.1.null_mean).collect()),
    )
    .push(
        "null_sd",
        Column::F64(rows.iter().map(|r| r.1.null_sd).collect()),
    )
    .push(
        "z_heldout",
        Column::F64(rows.iter().map(|r| r.1.z_heldout).collect()),
    )
    .push(
        "closed_fraction",
        Column::F64(rows.iter().map(|r| r.1.closed_fraction).collect()),
    )
    .push(
        "shapley_share",
        Column::F64(rows.iter().map(|r| r.1.shapley_share).collect()),
    )
    .push(
        "accepted",
        strs(rows.iter().map(|r| if r.1.accepted { "yes" } else { "no" })),
    )
    .push(
        "selected",
        strs(rows.iter().map(|r| if r.1.selected { "yes" } else { "no" })),
    )
    .push(
        "refit",
        strs(rows.iter().map(|r| if r.1.refit { "yes" } else { "no" })),
    )
    .push("verdict", strs(rows.iter().map(|_| verdict)));
    let s = shrinkage;
    let mut sh = Table::new("gap_shrinkage");
    sh.push("unit", strs(s.iter().map(|r| r.unit.as_str())))
        .push("component", strs(s.iter().map(|r| r.component.as_str())))
        .push("value_unit", strs(s.iter().map(|r| r.unit_of_value)))
        .push("before", Column::F64(s.iter().map(|r| r.before).collect()))
        .push("after", Column::F64(s.iter().map(|r| r.after).collect()))
        .push("twin", Column::F64(s.iter().map(|r| r.twin).collect()))
        .push(
            "delta_marker_rms_mm",
            Column::F64(s.iter().map(|r| r.delta_marker_rms_mm).collect()),
        );
    let c = confounds;
    let mut cf = Table::new("gap_confounds");
    cf.push("effect_a", strs(c.iter().map(|r| r.a.as_str())))
        .push("effect_b", strs(c.iter().map(|r| r.b.as_str())))
        .push("cosine", Column::F64(c.iter().map(|r| r.cosine).collect()))
        .push(
            "confounded",
            strs(c.iter().map(|r| if r.confounded { "yes" } else { "no" })),
        )
        .push(
            "separate_by",
            strs(c.iter().map(|r| r.separate_by.as_str())),
        );
    [eff, sh, cf]
}
