//! The case generator: a seeded, deterministic list of [`CaseSpec`]s (what to inject
//! into which session) and [`build`], which makes a spec's synthetic session in
//! memory (`synth::session`: a static trial and two slow and two fast rises of a
//! drawn subject, marker noise drawn too), parses its C3D content, injects the
//! effect physically (`inject`) and returns the [`Case`]: what the diagnosis sees,
//! and the [`Truth`] kept apart.
//!
//! Magnitudes sit at ½, 1 and 2½ times each effect's detection limit ([`Limits`]):
//! the larger of its resolution floor and three twin SDs of its estimate on a clean
//! reference session (the held-out test accepts at `z_H > 3`), so they come from the
//! floors and the twin's noise, not from tuning on the bench.

use std::collections::BTreeMap;

use nalgebra::{Matrix3, Vector3};

use super::BenchError;
use super::inject;
use super::truth::{CaseKind, Level, Truth, TruthEffect, TruthParam, TruthSubject};
use crate::gap::GapContext;
use crate::gap::effects::library;
use crate::io::Trial;
use crate::io::c3d::{C3dOptions, parse_c3d};
use crate::kinematics::forward_kinematics;
use crate::model::bsp::Sex;
use crate::model::builtin::{self, Subject};
use crate::model::{Data, Model};
use crate::pipeline::config::PipelineConfig;
use crate::pipeline::markers::marker_targets;
use crate::synth::SynthTrial;
use crate::synth::rng::Rng;

/// Plate bodies of the synthetic sessions: FP1 left foot, FP2 right foot, FP3 seat.
pub const PLATE_BODIES: [(usize, &str); 3] = [(0, "foot_l"), (1, "foot_r"), (2, "pelvis")];

/// The seat plate (0-based).
pub const SEAT: usize = 2;

/// An injection, SI.
#[derive(Debug, Clone, PartialEq)]
pub enum Injection {
    /// Plate `plate` (all when `None`) lags the markers by `dt_s`.
    Lag { plate: Option<usize>, dt_s: f64 },
    /// Plate `plate`'s COP is measured `offset_m` (lab x, y) away.
    Cop { plate: usize, offset_m: [f64; 2] },
    /// Plate `plate` reads `1 + gain` times the load.
    Gain { plate: usize, gain: f64 },
    /// Plate `plate` reads the wrench rotated by `angle_rad` (lab rotation vector).
    Rotation { plate: usize, angle_rad: [f64; 3] },
    /// The subject is `delta_kg` heavier than the model (the generator's dynamics).
    BodyMass { delta_kg: f64 },
    /// A point mass `delta_kg` rides at the COM of `body` (its gravito-inertial
    /// wrench carried by the plates).
    SegmentMass { body: String, delta_kg: f64 },
    /// An unmeasured vertical support of `force_n` under `body`'s COM while the seat
    /// is loaded, taken off the seat plate.
    Contact { body: String, force_n: f64 },
    /// Out of library: a soft-tissue mass (`fraction` of `body`'s mass) on a
    /// spring-damper (`f_hz`, `zeta`) driven by the segment's acceleration.
    Wobble {
        body: String,
        fraction: f64,
        f_hz: f64,
        zeta: f64,
    },
    /// Out of library: the thigh and knee markers slide `amplitude_m` forward (lab
    /// x) while seated, back to 0 when standing (with the COM height).
    SoftTissue { amplitude_m: f64 },
    /// Out of library: plate `plate`'s gain grows with load, `1 + k·|F|/BW`.
    NonlinearPlate { plate: usize, k: f64 },
}

impl Injection {
    /// Short label (`lag:FP2`, `cop:FP1`, `wobble:trunk`).
    pub fn label(&self) -> String {
        let fp = |p: &usize| format!("FP{}", p + 1);
        match self {
            Injection::Lag { plate, .. } => {
                format!("time_offset:{}", plate.as_ref().map_or("all".into(), fp))
            }
            Injection::Cop { plate, .. } => format!("cop_offset:{}", fp(plate)),
            Injection::Gain { plate, .. } => format!("gain:{}", fp(plate)),
            Injection::Rotation { plate, .. } => format!("rotation:{}", fp(plate)),
            Injection::BodyMass { .. } => "mass_scale".into(),
            Injection::SegmentMass { body, .. } => format!("segment:{body}"),
            Injection::Contact { body, .. } => format!("contact:{body}"),
            Injection::Wobble { body, .. } => format!("wobbling_mass:{body}"),
            Injection::SoftTissue { .. } => "soft_tissue:thighs".into(),
            Injection::NonlinearPlate { plate, .. } => format!("nonlinear_gain:{}", fp(plate)),
        }
    }

    /// Whether the library has the effect.
    pub fn in_library(&self) -> bool {
        !matches!(
            self,
            Injection::Wobble { .. }
                | Injection::SoftTissue { .. }
                | Injection::NonlinearPlate { .. }
        )
    }
}

/// The library effects the single-effect cases draw from (in this order).
pub const SINGLE_KINDS: [&str; 9] = [
    "time_offset:all",
    "time_offset:FP2",
    "cop_offset:FP1",
    "gain:FP2",
    "gain:FP3",
    "rotation:FP1",
    "mass_scale",
    "segment:trunk",
    "contact:thigh_r",
];

/// Resolution floor of an effect's primary parameter (display units): Δt 1 ms, COP
/// 3 mm, mass 0.5 kg, gain 0.5 % (issue 16/17), rotation 0.5° (sim2real §3); 1 % BW
/// for a contact's force.
pub fn floor(kind: &str, body_weight_n: f64) -> f64 {
    match kind.split(':').next().unwrap_or("") {
        "time_offset" => 1.0,
        "cop_offset" => 3.0,
        "gain" => 0.5,
        "rotation" => 0.5,
        "mass_scale" | "segment" => 0.5,
        "contact" => 0.01 * body_weight_n,
        _ => 0.0,
    }
}

/// Detection limit per single-effect kind (display units of its primary parameter).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Limits {
    /// `SINGLE_KINDS` name → (limit, resolution floor, 3 × twin SD on the reference).
    pub by_kind: BTreeMap<String, (f64, f64, f64)>,
}

impl Limits {
    /// Limits from the twin SDs of the reference session's estimates (`sd` per kind,
    /// display units; NaN when unknown) and the floors.
    pub fn new(sd: &BTreeMap<String, f64>, body_weight_n: f64) -> Limits {
        let by_kind = SINGLE_KINDS
            .iter()
            .map(|k| {
                let fl = floor(k, body_weight_n);
                let z = 3.0 * sd.get(*k).copied().unwrap_or(f64::NAN);
                let lim = if z.is_finite() { fl.max(z) } else { fl };
                (k.to_string(), (lim, fl, z))
            })
            .collect();
        Limits { by_kind }
    }

    /// The limit of `kind`.
    pub fn of(&self, kind: &str) -> f64 {
        self.by_kind.get(kind).map_or(f64::NAN, |x| x.0)
    }
}

/// Where a case's data comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// A synthetic session of `subject`, session seed `seed`, marker noise (m).
    Synthetic {
        subject: Subject,
        seed: u64,
        marker_noise_m: f64,
    },
    /// Real session `index` of [`super::BenchOptions::real`].
    Real { index: usize },
}

/// What a case is, before it is built.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseSpec {
    /// Position in the set.
    pub index: usize,
    /// Seed of the case (every draw of the case comes from it).
    pub seed: u64,
    /// Kind.
    pub kind: CaseKind,
    /// Data.
    pub source: Source,
    /// Injections, each with its level on the limit grid (None off the grid).
    pub injections: Vec<(Injection, Option<Level>)>,
}

impl CaseSpec {
    /// `case_017`.
    pub fn id(&self) -> String {
        format!("case_{:03}", self.index)
    }
}

/// Seed of case `index` of a set with master seed `seed` (SplitMix64 of the two).
pub fn case_seed(seed: u64, index: usize) -> u64 {
    let mut z = seed
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(index as u64 + 1);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A subject drawn from `rng`: sex ½/½, stature 1.60–1.95 m (male) or 1.52–1.80 m
/// (female), BMI 19–30; marker noise 1.0–2.0 mm.
fn draw_subject(rng: &mut Rng) -> (Subject, f64) {
    let male = rng.uniform() < 0.5;
    let (lo, hi) = if male { (1.60, 1.95) } else { (1.52, 1.80) };
    let height = ((lo + (hi - lo) * rng.uniform()) * 100.0).round() / 100.0;
    let bmi = 19.0 + 11.0 * rng.uniform();
    let mass = (bmi * height * height * 10.0).round() / 10.0;
    let noise = (1.0 + rng.uniform()) * 1e-3;
    let sex = if male { Sex::Male } else { Sex::Female };
    (Subject { mass, height, sex }, noise)
}

/// The injection of single-effect kind `kind` with primary magnitude `m` (display
/// units), sign and secondary components drawn from `rng`.
fn injection_of(kind: &str, m: f64, rng: &mut Rng) -> Injection {
    let sign = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
    let angle = 2.0 * std::f64::consts::PI * rng.uniform();
    match kind {
        "time_offset:all" => Injection::Lag {
            plate: None,
            dt_s: m * 1e-3,
        },
        "time_offset:FP2" => Injection::Lag {
            plate: Some(1),
            dt_s: m * 1e-3,
        },
        // COP offset of magnitude m in a drawn direction.
        "cop_offset:FP1" => Injection::Cop {
            plate: 0,
            offset_m: [m * 1e-3 * angle.cos(), m * 1e-3 * angle.sin()],
        },
        "gain:FP2" => Injection::Gain {
            plate: 1,
            gain: sign * m * 1e-2,
        },
        "gain:FP3" => Injection::Gain {
            plate: SEAT,
            gain: sign * m * 1e-2,
        },
        // Rotation of magnitude m about a horizontal axis in a drawn direction.
        "rotation:FP1" => {
            let a = m.to_radians();
            Injection::Rotation {
                plate: 0,
                angle_rad: [a * angle.cos(), a * angle.sin(), 0.0],
            }
        }
        "mass_scale" => Injection::BodyMass { delta_kg: sign * m },
        "segment:trunk" => Injection::SegmentMass {
            body: "trunk".into(),
            delta_kg: m,
        },
        "contact:thigh_r" => Injection::Contact {
            body: "thigh_r".into(),
            force_n: m,
        },
        _ => unreachable!("kind {kind} is in SINGLE_KINDS"),
    }
}

/// The default set: `n` cases of master seed `seed`, in blocks of 20 — 8 single
/// effects (cycling through [`SINGLE_KINDS`] × [`Level::ALL`]), 4 pairs, 3 nulls, 3
/// out-of-library effects, 2 real-data injections (sim2real §4.5's mix: 40/20/15/15/10 %).
/// `limits` sets the magnitudes. The real slots inject into real session 0 of
/// [`super::BenchOptions::real`] at the plate it names (`plate` below is replaced by
/// it); they are skipped, with the reason, when no real session is given.
pub fn default_set(n: usize, seed: u64, limits: &Limits) -> Vec<CaseSpec> {
    // Combination c: kind c mod 9, level (c + c div 9) mod 3 — every (kind, level)
    // once in 27, the levels mixed within each block.
    let nk = SINGLE_KINDS.len();
    let combos: Vec<(&str, Level)> = (0..3 * nk)
        .map(|c| (SINGLE_KINDS[c % nk], Level::ALL[(c + c / nk) % 3]))
        .collect();
    (0..n)
        .map(|i| {
            let cs = case_seed(seed, i);
            let mut rng = Rng::new(cs);
            let (subject, noise) = draw_subject(&mut rng);
            let synthetic = Source::Synthetic {
                subject,
                seed: 1 + cs % 100_000,
                marker_noise_m: noise,
            };
            let (block, slot) = (i / 20, i % 20);
            let single = |k: &str, l: Level, rng: &mut Rng| {
                (injection_of(k, limits.of(k) * l.factor(), rng), Some(l))
            };
            let (kind, source, injections) = match slot {
                0..=7 => {
                    let (k, l) = combos[(block * 8 + slot) % combos.len()];
                    (CaseKind::Single, synthetic, vec![single(k, l, &mut rng)])
                }
                8..=11 => {
                    let pairs = [
                        ("time_offset:all", "cop_offset:FP1"),
                        ("gain:FP2", "mass_scale"),
                        ("time_offset:FP2", "gain:FP3"),
                        ("rotation:FP1", "segment:trunk"),
                    ];
                    let (a, b) = pairs[(block * 4 + slot - 8) % pairs.len()];
                    let inj = vec![
                        single(a, Level::Above, &mut rng),
                        single(b, Level::Above, &mut rng),
                    ];
                    (CaseKind::Pair, synthetic, inj)
                }
                12..=14 => (CaseKind::Null, synthetic, vec![]),
                15..=17 => {
                    let ool = [
                        Injection::Wobble {
                            body: "trunk".into(),
                            fraction: 0.25,
                            f_hz: 4.0,
                            zeta: 0.25,
                        },
                        Injection::SoftTissue { amplitude_m: 0.015 },
                        Injection::NonlinearPlate { plate: 1, k: 0.06 },
                    ];
                    let inj = ool[(block * 3 + slot - 15) % ool.len()].clone();
                    (CaseKind::OutOfLibrary, synthetic, vec![(inj, None)])
                }
                _ => {
                    let real = [
                        Injection::Lag {
                            plate: None,
                            dt_s: 0.010,
                        },
                        Injection::Cop {
                            plate: 0,
                            offset_m: [0.010, 0.0],
                        },
                        Injection::Gain {
                            plate: 0,
                            gain: 0.05,
                        },
                        Injection::Rotation {
                            plate: 0,
                            angle_rad: [0.0, 2f64.to_radians(), 0.0],
                        },
                    ];
                    let inj = real[(block * 2 + slot - 18) % real.len()].clone();
                    (CaseKind::Real, Source::Real { index: 0 }, vec![(inj, None)])
                }
            };
            CaseSpec {
                index: i,
                seed: cs,
                kind,
                source,
                injections,
            }
        })
        .collect()
}

/// One case, built: what the diagnosis sees, and the truth.
#[derive(Debug, Clone)]
pub struct Case {
    /// The spec.
    pub spec: CaseSpec,
    /// Pipeline context of the session.
    pub context: GapContext,
    /// Trials the diagnosis sees (name, file label, recording).
    pub trials: Vec<(String, String, Trial)>,
    /// The original recordings of a real case (before the injection).
    pub original: Option<Vec<(String, String, Trial)>>,
    /// The truth (never given to the diagnosis).
    pub truth: Truth,
}

/// A synthetic session in memory: context, trial names, parsed rises and their truths.
struct SynthSession {
    context: GapContext,
    names: Vec<String>,
    trials: Vec<Trial>,
    truths: Vec<SynthTrial>,
}

fn synth_session(
    subject: Subject,
    seed: u64,
    marker_noise_m: f64,
    model_subject: Subject,
    pipeline: &PipelineConfig,
) -> Result<SynthSession, BenchError> {
    let planned = crate::synth::session::plan(subject, seed, marker_noise_m);
    let all = crate::synth::session::generate_all(&planned)
        .map_err(|e| BenchError::Synth(e.to_string()))?;
    let parse = |t: &SynthTrial, name: &str| {
        parse_c3d(&t.c3d_bytes(), name, &C3dOptions::default())
            .map_err(|e| BenchError::Synth(format!("{name}: {e}")))
    };
    let model =
        builtin::by_name("sts13", &model_subject).map_err(|e| BenchError::Synth(e.to_string()))?;
    let static_trial = parse(&all[0], "static.c3d")?;
    let rename = BTreeMap::new();
    let static_targets = marker_targets(
        &model,
        &static_trial,
        "static.c3d",
        &rename,
        &Matrix3::identity(),
    )?;
    let context = GapContext {
        subject: "synth".into(),
        model,
        static_targets: Some(static_targets),
        pipeline: pipeline.clone(),
        rename,
        weights: BTreeMap::new(),
        lab_to_zup: Matrix3::identity(),
        plate_bodies: PLATE_BODIES
            .iter()
            .map(|(p, b)| (*p, b.to_string()))
            .collect(),
        height_m: model_subject.height,
    };
    let mut trials = Vec::new();
    let mut names = Vec::new();
    for (p, t) in planned[1..].iter().zip(&all[1..]) {
        trials.push(parse(t, &format!("{}.c3d", p.name))?);
        names.push(p.name.clone());
    }
    Ok(SynthSession {
        context,
        names,
        trials,
        truths: all[1..].to_vec(),
    })
}

/// World COM of body `name` at every frame of `truth` (the generator's exact `q`).
fn body_com(truth: &SynthTrial, name: &str) -> Result<(Vec<Vector3<f64>>, f64), BenchError> {
    let model: &Model = &truth.model;
    let b = model
        .body_index(name)
        .ok_or_else(|| BenchError::Inject(format!("the model has no body '{name}'")))?;
    let mut data = Data::new(model);
    let com = model.bodies()[b].inertia.com;
    let x = truth
        .q
        .iter()
        .map(|q| {
            forward_kinematics(model, &mut data, q);
            data.world_m_body[b].act_point(&com)
        })
        .collect();
    Ok((x, model.bodies()[b].inertia.mass))
}

/// Inject `inj` into rise `trial` (its generator truth `truth`).
fn inject_one(
    inj: &Injection,
    trial: &mut Trial,
    truth: &SynthTrial,
    body_weight_n: f64,
) -> Result<(), BenchError> {
    let rate = truth.spec.marker_rate_hz;
    let g = truth.model.gravity();
    match inj {
        Injection::Lag { plate, dt_s } => inject::lag(trial, *plate, *dt_s),
        Injection::Cop { plate, offset_m } => inject::cop_offset(trial, *plate, *offset_m),
        Injection::Gain { plate, gain } => inject::gain(trial, *plate, *gain),
        Injection::Rotation { plate, angle_rad } => inject::rotation(trial, *plate, *angle_rad),
        // Made by the generator (the subject is heavier than the model).
        Injection::BodyMass { .. } => Ok(()),
        Injection::SegmentMass { body, delta_kg } => {
            let (x, _) = body_com(truth, body)?;
            let a = inject::second_derivative(&x, rate);
            inject::add_carried(trial, 20.0, |t| {
                let c = inject::at_time(&x, rate, t);
                let f = (inject::at_time(&a, rate, t) - g) * *delta_kg;
                (f, c.cross(&f))
            })
        }
        Injection::Contact { body, force_n } => {
            let (x, _) = body_com(truth, body)?;
            let f = Vector3::new(0.0, 0.0, *force_n);
            // While the seat carries at least twice the support (it stays loaded).
            let n = inject::remove_from_plate(
                trial,
                SEAT,
                2.0 * force_n + 0.02 * body_weight_n,
                |t| (f, inject::at_time(&x, rate, t).cross(&f)),
            )?;
            if n == 0 {
                return Err(BenchError::Inject("the seat plate is never loaded".into()));
            }
            Ok(())
        }
        Injection::Wobble {
            body,
            fraction,
            f_hz,
            zeta,
        } => {
            let (x, mass) = body_com(truth, body)?;
            let a = inject::second_derivative(&x, rate);
            let rel = inject::wobble_response(&a, rate, *f_hz, *zeta);
            let m_w = fraction * mass;
            inject::add_carried(trial, 20.0, |t| {
                let c = inject::at_time(&x, rate, t);
                let f = inject::at_time(&rel, rate, t) * m_w;
                (f, c.cross(&f))
            })
        }
        Injection::SoftTissue { amplitude_m } => {
            let z: Vec<f64> = truth.com.iter().map(|c| c.z).collect();
            let (lo, hi) = z
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(*v), b.max(*v))
                });
            let span = (hi - lo).max(1e-6);
            let com_rate = truth.spec.marker_rate_hz;
            inject::move_markers(trial, &["LTHI", "RTHI", "LKNE", "RKNE"], |t| {
                let k = ((t * com_rate).round() as usize).min(z.len() - 1);
                let u = (z[k] - lo) / span;
                Vector3::new(amplitude_m * (1.0 - u), 0.0, 0.0)
            })
        }
        Injection::NonlinearPlate { plate, k } => {
            inject::nonlinear_gain(trial, *plate, *k, body_weight_n)
        }
    }
}

/// The truth of injection `inj` on `model` (the model the diagnosis is given).
pub(crate) fn truth_effect(
    inj: &Injection,
    level: Option<Level>,
    model: &Model,
    plates: &[usize],
    limits: &Limits,
) -> Option<TruthEffect> {
    if !inj.in_library() {
        return None;
    }
    let bw = model.total_mass() * model.gravity().norm();
    let name = inj.label();
    let (display, scored): (Vec<f64>, Vec<bool>) = match inj {
        Injection::Lag { dt_s, .. } => (vec![dt_s * 1e3], vec![true]),
        Injection::Cop { offset_m, .. } => {
            (vec![offset_m[0] * 1e3, offset_m[1] * 1e3], vec![true, true])
        }
        Injection::Gain { gain, .. } => (vec![gain * 100.0], vec![true]),
        Injection::Rotation { angle_rad, .. } => (
            angle_rad.iter().map(|a| a.to_degrees()).collect(),
            vec![true, true, true],
        ),
        // The library's `dm` is model − truth (its correction scales the model to
        // m − dm).
        Injection::BodyMass { delta_kg } => (vec![-delta_kg], vec![true]),
        // The segment's `dm` is truth − model (added to the body); a point mass at
        // the COM leaves the segment COM where it is.
        Injection::SegmentMass { delta_kg, .. } => (
            vec![*delta_kg, 0.0, 0.0, 0.0],
            vec![true, false, false, false],
        ),
        Injection::Contact { .. } => (vec![], vec![]),
        _ => return None,
    };
    let lib = library(model, plates, &[]);
    let effect = lib.iter().find(|e| e.name() == name);
    let params = effect.map(|e| e.params()).unwrap_or_default();
    let kind = name.split(':').next().unwrap_or("").to_string();
    let fl = floor(&name, bw);
    let tp: Vec<TruthParam> = params
        .iter()
        .zip(display.iter().zip(&scored))
        .map(|(p, (v, s))| TruthParam {
            name: p.name.clone(),
            value: *v,
            unit: p.unit.to_string(),
            floor: fl,
            scored: *s,
        })
        .collect();
    let correction_si = if kind == "contact" || params.is_empty() {
        None
    } else {
        Some(
            params
                .iter()
                .zip(&display)
                .map(|(p, v)| v * p.to_si)
                .collect(),
        )
    };
    let primary = match inj {
        Injection::Cop { offset_m, .. } => (offset_m[0].hypot(offset_m[1])) * 1e3,
        Injection::Rotation { angle_rad, .. } => Vector3::from(*angle_rad).norm().to_degrees(),
        Injection::Contact { force_n, .. } => *force_n,
        _ => display.first().map_or(f64::NAN, |v| v.abs()),
    };
    let lim = SINGLE_KINDS
        .iter()
        .find(|k| **k == name)
        .map_or(f64::NAN, |k| limits.of(k));
    Some(TruthEffect {
        effect: name,
        kind,
        level,
        magnitude: primary,
        limit_multiple: primary / lim,
        params: tp,
        correction_si,
    })
}

fn sex_name(s: Sex) -> String {
    match s {
        Sex::Male => "male".into(),
        Sex::Female => "female".into(),
    }
}

/// Build a synthetic case (a real one is built by [`super::real_case`]).
pub fn build(
    spec: &CaseSpec,
    pipeline: &PipelineConfig,
    limits: &Limits,
) -> Result<Case, BenchError> {
    let Source::Synthetic {
        subject,
        seed,
        marker_noise_m,
    } = &spec.source
    else {
        return Err(BenchError::Input(format!(
            "{}: not a synthetic case",
            spec.id()
        )));
    };
    // A heavier body is made by the generator: the subject is heavier than the model.
    let extra: f64 = spec
        .injections
        .iter()
        .map(|(i, _)| match i {
            Injection::BodyMass { delta_kg } => *delta_kg,
            _ => 0.0,
        })
        .sum();
    let generating = Subject {
        mass: subject.mass + extra,
        ..*subject
    };
    let mut s = synth_session(generating, *seed, *marker_noise_m, *subject, pipeline)?;
    let bw = s.context.model.total_mass() * s.context.model.gravity().norm();
    for (inj, _) in &spec.injections {
        for (t, truth) in s.trials.iter_mut().zip(&s.truths) {
            inject_one(inj, t, truth, bw)?;
        }
    }
    let effects = spec
        .injections
        .iter()
        .filter_map(|(i, l)| truth_effect(i, *l, &s.context.model, &[0, 1, 2], limits))
        .collect();
    let ool = spec
        .injections
        .iter()
        .find(|(i, _)| !i.in_library())
        .map(|(i, _)| i.label());
    let description = if spec.injections.is_empty() {
        "no injection".to_string()
    } else {
        spec.injections
            .iter()
            .map(|(i, _)| format!("{i:?}"))
            .collect::<Vec<_>>()
            .join("; ")
    };
    let truth = Truth {
        schema: "biodyn.gap_bench.truth/1",
        case: spec.id(),
        seed: spec.seed,
        kind: spec.kind,
        source: "synthetic".into(),
        subject: Some(TruthSubject {
            mass_kg: subject.mass,
            height_m: subject.height,
            sex: sex_name(subject.sex),
        }),
        marker_noise_mm: Some(marker_noise_m * 1e3),
        trials: s.names.clone(),
        effects,
        out_of_library: ool,
        description,
    };
    let trials = s
        .names
        .iter()
        .zip(s.trials)
        .map(|(n, t)| (n.clone(), format!("{n}.c3d"), t))
        .collect();
    Ok(Case {
        spec: spec.clone(),
        context: s.context,
        trials,
        original: None,
        truth,
    })
}
