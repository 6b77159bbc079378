//! Instruction-count driver for the COM fusion (`[forces] com_fusion_hz`): one
//! synthetic fast sit-to-stand (1.5 mm noise) through the `sts` pipeline, with the
//! fusion at the default crossover or off (`FUSION=0`). Run both under
//! `valgrind --tool=callgrind` and compare the totals (docs/methods/signal.md §7).

use std::collections::BTreeMap;

use biodyn::io::c3d::{C3dOptions, parse_c3d};
use biodyn::model::builtin::Subject;
use biodyn::pipeline::TrialId;
use biodyn::pipeline::config::{BUILTIN_PIPELINES, CalibrationFrom, PipelineConfig};
use biodyn::pipeline::contacts::plates_from_trial;
use biodyn::pipeline::markers::marker_targets;
use biodyn::pipeline::trial::{RawLoads, TrialInputs, solve_prepared};
use biodyn::synth::{Condition, StsSpec, generate};
use nalgebra::Matrix3;

fn main() {
    let mut spec = StsSpec::new(Subject::default(), Condition::Fast);
    spec.rise_duration_s = 1.25;
    spec.marker_noise_m = 1.5e-3;
    let synth = generate(&spec).expect("generates");
    let trial = parse_c3d(&synth.c3d_bytes(), "synth", &C3dOptions::default()).unwrap();
    let mut cfg = PipelineConfig::parse(BUILTIN_PIPELINES[0].1, "builtin:sts").unwrap();
    cfg.calibration.markers = CalibrationFrom::None;
    if let Ok(f) = std::env::var("FUSION") {
        cfg.forces.com_fusion_hz = f.parse().unwrap();
    }
    let model = synth.model.clone();
    let (rename, weights, plates) = (BTreeMap::new(), BTreeMap::new(), BTreeMap::new());
    let inp = TrialInputs {
        id: TrialId::default(),
        file: "synth".into(),
        model: &model,
        static_targets: None,
        pipeline: &cfg,
        rename: &rename,
        weights: &weights,
        lab_to_zup: Matrix3::identity(),
        plate_bodies: &plates,
        height_m: 1.75,
    };
    let targets = marker_targets(&model, &trial, "synth", &rename, &Matrix3::identity()).unwrap();
    let raw = plates_from_trial(&trial, &Matrix3::identity(), "synth").unwrap();
    let n = targets.n_frames;
    let s = solve_prepared(
        &inp,
        targets,
        RawLoads::Series(raw),
        0.0,
        Default::default(),
    )
    .expect("pipeline");
    println!(
        "{n} frames, fusion {} Hz: {}",
        cfg.forces.com_fusion_hz,
        s.notes.last().cloned().unwrap_or_default()
    );
}
