//! Scenario files: a versioned TOML description of one simulation (model, base motion,
//! contacts, joint elements, controller, integrator, identification bounds), parsed
//! from text (the CLI reads the file) and built into a [`SimModel`] with its initial
//! state and options.
//!
//! Every key is documented in `docs/formats.md` ("Scenario files"). Unknown keys are
//! errors (serde `deny_unknown_fields`, the message names the key and the line); bad
//! values are [`SimError::Scenario`] naming the key path (`contact[1].stiffness`).

use nalgebra::{DVector, Vector3};
use serde::Deserialize;

use super::base::{BaseMotion, BaseProfile, Jolt};
use super::control::{Controller, Intention, JointPd};
use super::forces::{ContactKind, JointCoord, JointLaw};
use super::integrate::{Integrator, SimOptions};
use super::{SimError, SimModel};
use crate::kinematics::{forward_kinematics, frame_position_world};
use crate::model::bsp::Sex;
use crate::model::builtin::{self, Subject};
use crate::model::{Data, Model};

/// The only format version this build reads.
pub const SCENARIO_VERSION: u32 = 1;

/// A parsed scenario file.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Must be `"biodyn-scenario"`.
    pub format: String,
    /// Must be [`SCENARIO_VERSION`].
    pub version: u32,
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Subject and condition labels of the output tables.
    #[serde(default)]
    pub subject: String,
    #[serde(default)]
    pub condition: String,
    pub model: ModelSpec,
    #[serde(default)]
    pub base: Vec<ProfileSpec>,
    #[serde(default)]
    pub jolt: Vec<JoltSpec>,
    #[serde(default)]
    pub contact: Vec<ContactSpec>,
    #[serde(default)]
    pub element: Vec<LawSpec>,
    pub controller: Option<ControllerSpec>,
    #[serde(default)]
    pub initial: InitialSpec,
    pub sim: SimSpec,
    pub identify: Option<IdentifySpec>,
    /// `[[frame]]`: frames added to the built-in model (seat and foot contact points,
    /// response points), in the model-file syntax.
    #[serde(default)]
    pub frame: Vec<crate::model::file::FrameEntry>,
    /// `[[posture]]`: joint rotations of the initial posture (seed 004's seated postures).
    #[serde(default)]
    pub posture: Vec<PostureSpec>,
    /// `[[joint_set]]`: spring–dampers about the posture (and optional stops, eq. 8-13)
    /// on all three axes of spherical joints.
    #[serde(default)]
    pub joint_set: Vec<JointSetSpec>,
    /// `[transmissibility]`: seat-to-point transmissibility tables (seed 004).
    pub transmissibility: Option<TransmissibilitySpec>,
    /// `[[bushing]]`: frames welded to the base (seed 003's hand on the rail).
    #[serde(default)]
    pub bushing: Vec<BushingSpec>,
    /// `[[pd_set]]`: PD posture control about the initial posture.
    #[serde(default)]
    pub pd_set: Vec<PdSetSpec>,
}

/// `[[bushing]]`: weld `frame` to its pose in the initial posture (see
/// [`super::bushing`]): `stiffness` N/m, `damping` N·s/m, `rot_stiffness` N·m/rad,
/// `rot_damping` N·m·s/rad.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BushingSpec {
    pub name: String,
    pub frame: String,
    pub stiffness: f64,
    pub damping: f64,
    pub rot_stiffness: f64,
    pub rot_damping: f64,
}

/// `[[pd_set]]`: on every coordinate of each of `joints` (revolute, universal,
/// spherical), a PD posture controller `M = k_p(θ₀ − θ) − k_d θ̇` about the initial
/// posture's angle θ₀ (N·m/rad, N·m·s/rad) — a spring–damper joint element.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PdSetSpec {
    pub joints: Vec<String>,
    pub kp: f64,
    pub kd: f64,
}

/// `[[posture]]`: the rotation of one joint in the initial posture, as a rotation vector
/// `φ` (deg, joint frame; `q = exp(φ)`), and for the free root joint optionally its
/// position (m).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PostureSpec {
    pub joint: String,
    pub rotation_deg: [f64; 3],
    pub position_m: Option<[f64; 3]>,
}

/// `[[joint_set]]`: on each of `joints` (spherical), a spring–damper on every
/// rotation-vector axis about the posture's angle (N·m/rad, N·m·s/rad per axis x, y, z)
/// and, with `stop_min_deg`/`stop_max_deg`, one-way stops (Huston eq. 8-13) per axis.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct JointSetSpec {
    pub joints: Vec<String>,
    pub stiffness: [f64; 3],
    pub damping: [f64; 3],
    pub stop_min_deg: Option<[f64; 3]>,
    pub stop_max_deg: Option<[f64; 3]>,
    #[serde(default)]
    pub stop_stiffness: f64,
    #[serde(default)]
    pub stop_damping: f64,
}

/// `[transmissibility]`: which points, along which direction, at which frequencies.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TransmissibilitySpec {
    /// Input and response direction (base frame), default vertical.
    #[serde(default = "up")]
    pub direction: [f64; 3],
    pub points: Vec<TransPointSpec>,
    /// Reading grid: `from_hz`, `to_hz`, `step_hz`.
    pub from_hz: f64,
    pub to_hz: f64,
    pub step_hz: f64,
    /// Periods per sweep-reading window.
    #[serde(default = "cycles")]
    pub sweep_cycles: f64,
}

fn cycles() -> f64 {
    6.0
}

/// `[[transmissibility.points]]`: a response point (a model frame).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TransPointSpec {
    pub name: String,
    pub frame: String,
    /// Direction the response is read along (base frame), default the input's.
    pub response_direction: Option<[f64; 3]>,
}

/// `[model]`: a built-in model scaled to a subject.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ModelSpec {
    pub builtin: String,
    pub mass_kg: Option<f64>,
    pub height_m: Option<f64>,
    pub sex: Option<String>,
}

/// `[[base]]`: one component of the base acceleration along `direction` (m/s², s, Hz),
/// selected by `profile = "..."`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(tag = "profile", rename_all = "snake_case", deny_unknown_fields)]
pub enum ProfileSpec {
    Constant {
        direction: [f64; 3],
        accel: f64,
    },
    Step {
        direction: [f64; 3],
        t0_s: f64,
        accel: f64,
    },
    JerkRamp {
        direction: [f64; 3],
        t0_s: f64,
        accel: f64,
        jerk: f64,
        speed: f64,
    },
    Sine {
        direction: [f64; 3],
        amplitude: f64,
        freq_hz: f64,
        #[serde(default)]
        phase_rad: f64,
    },
    SweptSine {
        direction: [f64; 3],
        t0_s: f64,
        amplitude: f64,
        f0_hz: f64,
        f1_hz: f64,
        duration_s: f64,
    },
    /// A column of a CSV file (path relative to the scenario file) sampled at
    /// `rate_hz` from `t0_s`, times `scale` (to m/s²); read by the CLI.
    Samples {
        direction: [f64; 3],
        file: String,
        column: String,
        rate_hz: f64,
        #[serde(default)]
        t0_s: f64,
        #[serde(default = "one")]
        scale: f64,
    },
}

fn one() -> f64 {
    1.0
}

impl ProfileSpec {
    fn direction(&self) -> [f64; 3] {
        match *self {
            ProfileSpec::Constant { direction, .. }
            | ProfileSpec::Step { direction, .. }
            | ProfileSpec::JerkRamp { direction, .. }
            | ProfileSpec::Sine { direction, .. }
            | ProfileSpec::SweptSine { direction, .. }
            | ProfileSpec::Samples { direction, .. } => direction,
        }
    }
}

/// `[[jolt]]`: a triangular pulse.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct JoltSpec {
    pub direction: [f64; 3],
    pub t0_s: f64,
    pub duration_s: f64,
    pub peak: f64,
}

/// `[[contact]]`: a contact point on a model frame.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    pub frame: String,
    /// `"seat"` or `"floor"`.
    pub kind: String,
    /// Surface normal (base frame), default +z.
    #[serde(default = "up")]
    pub normal: [f64; 3],
    /// Penetration of the point at the initial posture (m): places the surface.
    pub initial_penetration_m: f64,
    pub stiffness: f64,
    pub exponent: f64,
    pub damping: f64,
    #[serde(default)]
    pub tangential_stiffness: f64,
    #[serde(default)]
    pub tangential_damping: f64,
    #[serde(default)]
    pub friction: f64,
    #[serde(default = "slip")]
    pub slip_speed: f64,
    pub max_penetration_m: f64,
}

fn up() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}
fn slip() -> f64 {
    0.01
}

/// `[[element]]`: a passive joint element `name` on coordinate `axis` of `joint`,
/// its law selected by `law = "..."`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(tag = "law", rename_all = "snake_case", deny_unknown_fields)]
pub enum LawSpec {
    SpringDamper {
        name: String,
        joint: String,
        #[serde(default)]
        axis: usize,
        stiffness: f64,
        damping: f64,
        #[serde(default)]
        neutral: f64,
    },
    Stop {
        name: String,
        joint: String,
        #[serde(default)]
        axis: usize,
        min: f64,
        max: f64,
        stiffness: f64,
        damping: f64,
    },
    Passive {
        name: String,
        joint: String,
        #[serde(default)]
        axis: usize,
        k1: f64,
        k2: f64,
        theta1: f64,
        k3: f64,
        k4: f64,
        theta2: f64,
        damping: f64,
    },
}

impl LawSpec {
    fn target(&self) -> (&str, &str, usize) {
        match self {
            LawSpec::SpringDamper {
                name, joint, axis, ..
            }
            | LawSpec::Stop {
                name, joint, axis, ..
            }
            | LawSpec::Passive {
                name, joint, axis, ..
            } => (name, joint, *axis),
        }
    }
}

/// `[controller]`, selected by `kind = "..."`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ControllerSpec {
    Intention {
        /// The controlled point is this joint's centre, on its parent body.
        point_joint: String,
        angle_body: String,
        axis: [f64; 3],
        angle_ref: [f64; 3],
        actuated: Vec<String>,
        k1: f64,
        c1: f64,
        k2: f64,
        c2: f64,
        tau: f64,
    },
    Pd {
        joint: Vec<PdSpec>,
    },
}

/// `[[controller.joint]]` of a PD controller.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PdSpec {
    pub joint: String,
    #[serde(default)]
    pub axis: usize,
    pub kp: f64,
    pub kd: f64,
    pub target: f64,
    #[serde(default)]
    pub feedforward: f64,
}

/// `[initial]`: the initial state (default: the model's neutral posture at rest).
#[derive(Debug, Clone, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    pub q: Option<Vec<f64>>,
    pub v: Option<Vec<f64>>,
    /// Start from the static equilibrium near the initial posture (base at rest),
    /// found by Newton's method ([`super::equilibrium`]).
    #[serde(default)]
    pub equilibrium: bool,
    /// Start from the built-in's standing posture (passenger40: seed 003 §2.5).
    #[serde(default)]
    pub stance: bool,
}

/// `[sim]`: span, output rate and integrator.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SimSpec {
    pub t_end_s: f64,
    pub output_rate_hz: f64,
    /// `"dopri5"` or `"rk4"`.
    pub integrator: String,
    pub rtol: Option<f64>,
    pub atol: Option<f64>,
    pub h_max_s: Option<f64>,
    pub dt_s: Option<f64>,
}

/// `[identify]`: bounds `[low, high]` of the identified parameters and the search.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct IdentifySpec {
    pub k1: [f64; 2],
    pub c1: [f64; 2],
    pub k2: [f64; 2],
    pub c2: [f64; 2],
    pub tau: [f64; 2],
    #[serde(default = "starts")]
    pub starts: usize,
    #[serde(default = "iters")]
    pub max_iters: u64,
    /// Fixed RK4 step (s) the identification simulates with instead of `[sim]`'s
    /// integrator (a cost smooth in the parameters); `None` = `[sim]`'s.
    pub dt_s: Option<f64>,
    /// Levenberg–Marquardt iterations polishing the best Nelder–Mead point.
    #[serde(default = "polish_iters")]
    pub polish_iters: usize,
    /// Profile-likelihood 95 % intervals (re-optimising the other parameters).
    #[serde(default = "yes")]
    pub profile: bool,
}

fn polish_iters() -> usize {
    30
}
fn yes() -> bool {
    true
}

fn starts() -> usize {
    4
}
fn iters() -> u64 {
    300
}

/// Reads a `samples` profile's column: `(file, column)` → its values, or a message.
pub type ColumnReader<'a> = dyn FnMut(&str, &str) -> Result<Vec<f64>, String> + 'a;

/// A scenario built: the simulation, its initial state and options.
#[derive(Debug, Clone)]
pub struct Built {
    pub sim: SimModel,
    pub q0: DVector<f64>,
    pub v0: DVector<f64>,
    pub options: SimOptions,
    /// Subject height (m), for normalised tables.
    pub height_m: f64,
}

fn err(origin: &str, key: impl Into<String>, message: impl Into<String>) -> SimError {
    SimError::Scenario {
        origin: origin.into(),
        key: key.into(),
        message: message.into(),
    }
}

/// A finite vector from a TOML triple, non-zero when `nonzero`.
fn vec3(origin: &str, key: &str, x: [f64; 3], nonzero: bool) -> Result<Vector3<f64>, SimError> {
    let v = Vector3::from(x);
    if !v.iter().all(|c| c.is_finite()) || (nonzero && v.norm() == 0.0) {
        return Err(err(origin, key, "must be a finite, non-zero vector"));
    }
    Ok(v)
}

impl Scenario {
    /// Parse scenario text; `origin` (the file name) prefixes every error.
    pub fn parse(text: &str, origin: &str) -> Result<Scenario, SimError> {
        let s: Scenario = toml::from_str(text).map_err(|e| SimError::Scenario {
            origin: origin.into(),
            key: e.span().map_or(String::new(), |r| key_at(text, r.start)),
            message: e.message().to_string(),
        })?;
        if s.format != "biodyn-scenario" {
            return Err(err(origin, "format", "must be \"biodyn-scenario\""));
        }
        if s.version != SCENARIO_VERSION {
            return Err(err(
                origin,
                "version",
                format!(
                    "version {} is not readable (this build reads {SCENARIO_VERSION})",
                    s.version
                ),
            ));
        }
        Ok(s)
    }

    /// The subject of `[model]` (default: 75 kg, 1.75 m, male).
    pub fn subject(&self, origin: &str) -> Result<Subject, SimError> {
        let d = Subject::default();
        let sex = match self.model.sex.as_deref() {
            None | Some("male") => Sex::Male,
            Some("female") => Sex::Female,
            Some(o) => {
                return Err(err(
                    origin,
                    "model.sex",
                    format!("'{o}' is not male or female"),
                ));
            }
        };
        Ok(Subject {
            mass: self.model.mass_kg.unwrap_or(d.mass),
            height: self.model.height_m.unwrap_or(d.height),
            sex,
        })
    }

    /// The model of `[model]`, with the frames of `[[frame]]` added.
    pub fn build_model(&self, origin: &str) -> Result<Model, SimError> {
        let m = builtin::by_name(&self.model.builtin, &self.subject(origin)?)
            .map_err(|e| err(origin, "model", e.to_string()))?;
        if self.frame.is_empty() {
            return Ok(m);
        }
        let mut file = crate::model::file::ModelFile::from_model(&m);
        file.frames.extend(self.frame.iter().cloned());
        file.build(origin)
            .map_err(|e| err(origin, "frame", e.to_string()))
    }

    /// The `(file, column)` pairs of the `samples` base profiles, for the caller to read.
    pub fn sample_columns(&self) -> Vec<(String, String)> {
        self.base
            .iter()
            .filter_map(|b| match b {
                ProfileSpec::Samples { file, column, .. } => Some((file.clone(), column.clone())),
                _ => None,
            })
            .collect()
    }

    /// Build the simulation, with the controller gains of the file. A `samples` base
    /// profile needs its column read: use [`Scenario::build_with`].
    pub fn build(&self, origin: &str) -> Result<Built, SimError> {
        self.build_with(origin, &mut |file: &str, column: &str| {
            Err(format!(
                "column '{column}' of {file} was not read (the caller supplies sample columns)"
            ))
        })
    }

    /// [`Scenario::build`] with `columns(file, column)` returning the values of a
    /// `samples` profile's column (before `scale`), or a message naming the problem.
    pub fn build_with(
        &self,
        origin: &str,
        columns: &mut ColumnReader<'_>,
    ) -> Result<Built, SimError> {
        let model = self.build_model(origin)?;
        let nv = model.nv();
        let q0 = match &self.initial.q {
            Some(q) if q.len() == model.nq() && q.iter().all(|x| x.is_finite()) => {
                DVector::from_column_slice(q)
            }
            Some(q) => {
                return Err(err(
                    origin,
                    "initial.q",
                    format!("needs {} finite values, got {}", model.nq(), q.len()),
                ));
            }
            None => model.neutral(),
        };
        let mut q0 = q0;
        if let Some(q) = self.stance_q(origin, &model)? {
            q0 = q;
        }
        let posture = self.apply_posture(origin, &model, &mut q0)?;
        let v0 = match &self.initial.v {
            Some(v) if v.len() == nv && v.iter().all(|x| x.is_finite()) => {
                DVector::from_column_slice(v)
            }
            Some(v) => {
                return Err(err(
                    origin,
                    "initial.v",
                    format!("needs {nv} finite values, got {}", v.len()),
                ));
            }
            None => DVector::zeros(nv),
        };
        let mut sim = SimModel::new(model.clone());
        // Errors of the set-up calls name the scenario key they came from.
        let at = |key: String| move |e: SimError| err(origin, key, e.to_string());
        let mut base = BaseMotion::default();
        for (i, b) in self.base.iter().enumerate() {
            let d = vec3(origin, &format!("base[{i}].direction"), b.direction(), true)?;
            let p = match *b {
                ProfileSpec::Constant { accel, .. } => BaseProfile::Constant { accel },
                ProfileSpec::Step { t0_s, accel, .. } => BaseProfile::Step { t0: t0_s, accel },
                ProfileSpec::JerkRamp {
                    t0_s,
                    accel,
                    jerk,
                    speed,
                    ..
                } => BaseProfile::JerkRamp {
                    t0: t0_s,
                    accel,
                    jerk,
                    speed,
                },
                ProfileSpec::Sine {
                    amplitude,
                    freq_hz,
                    phase_rad,
                    ..
                } => BaseProfile::Sine {
                    amplitude,
                    freq_hz,
                    phase: phase_rad,
                },
                ProfileSpec::SweptSine {
                    t0_s,
                    amplitude,
                    f0_hz,
                    f1_hz,
                    duration_s,
                    ..
                } => BaseProfile::SweptSine {
                    t0: t0_s,
                    amplitude,
                    f0_hz,
                    f1_hz,
                    duration: duration_s,
                },
                ProfileSpec::Samples {
                    ref file,
                    ref column,
                    rate_hz,
                    t0_s,
                    scale,
                    ..
                } => {
                    let values = columns(file, column)
                        .map_err(|m| err(origin, format!("base[{i}].file"), m))?;
                    if !scale.is_finite() {
                        return Err(err(origin, format!("base[{i}].scale"), "must be finite"));
                    }
                    BaseProfile::Samples {
                        t0: t0_s,
                        rate: rate_hz,
                        values: values.into_iter().map(|x| x * scale).collect(),
                    }
                }
            };
            p.validate().map_err(at(format!("base[{i}]")))?;
            base.components.push((nalgebra::Unit::new_normalize(d), p));
        }
        for (i, j) in self.jolt.iter().enumerate() {
            let d = vec3(origin, &format!("jolt[{i}].direction"), j.direction, true)?;
            base.jolts.push(Jolt {
                direction: nalgebra::Unit::new_normalize(d),
                t0: j.t0_s,
                duration: j.duration_s,
                peak: j.peak,
            });
        }
        sim.set_base(base).map_err(at("base".into()))?;
        let mut data = Data::new(&model);
        forward_kinematics(&model, &mut data, &q0);
        for (i, c) in self.contact.iter().enumerate() {
            let key = |k: &str| format!("contact[{i}].{k}");
            let n = vec3(origin, &key("normal"), c.normal, true)?.normalize();
            let f = model.frame_index(&c.frame).ok_or_else(|| {
                err(
                    origin,
                    key("frame"),
                    format!("no frame '{}' in model '{}'", c.frame, model.name()),
                )
            })?;
            if !(c.initial_penetration_m.is_finite() && c.initial_penetration_m.abs() < 0.5) {
                return Err(err(
                    origin,
                    key("initial_penetration_m"),
                    "must be finite, |d| < 0.5 m",
                ));
            }
            let kind = match c.kind.as_str() {
                "seat" => ContactKind::Seat {
                    stiffness: c.stiffness,
                    exponent: c.exponent,
                    damping: c.damping,
                    tangential_stiffness: c.tangential_stiffness,
                    tangential_damping: c.tangential_damping,
                },
                "floor" => ContactKind::Floor {
                    stiffness: c.stiffness,
                    exponent: c.exponent,
                    damping: c.damping,
                    friction: c.friction,
                    slip_speed: c.slip_speed,
                },
                o => {
                    return Err(err(
                        origin,
                        key("kind"),
                        format!("'{o}' is not seat or floor"),
                    ));
                }
            };
            let p = frame_position_world(&model, &data, f);
            let surface = p + n * c.initial_penetration_m;
            sim.add_contact(&c.frame, surface, n, kind, c.max_penetration_m)
                .map_err(at(format!("contact[{i}]")))?;
        }
        sim.anchor_contacts(&q0);
        self.add_bushings(origin, &q0, &mut sim)?;
        for (i, e) in self.element.iter().enumerate() {
            let (name, joint, axis) = e.target();
            let law = match *e {
                LawSpec::SpringDamper {
                    stiffness,
                    damping,
                    neutral,
                    ..
                } => JointLaw::SpringDamper {
                    stiffness,
                    damping,
                    neutral,
                },
                LawSpec::Stop {
                    min,
                    max,
                    stiffness,
                    damping,
                    ..
                } => JointLaw::Stop {
                    min,
                    max,
                    stiffness,
                    damping,
                },
                LawSpec::Passive {
                    k1,
                    k2,
                    theta1,
                    k3,
                    k4,
                    theta2,
                    damping,
                    ..
                } => JointLaw::Passive {
                    k1,
                    k2,
                    theta1,
                    k3,
                    k4,
                    theta2,
                    damping,
                },
            };
            sim.add_element(name, joint, axis, law)
                .map_err(at(format!("element[{i}]")))?;
        }
        self.add_joint_sets(origin, &model, &posture, &mut sim)?;
        self.add_pd_sets(origin, &model, &q0, &mut sim)?;
        if let Some(c) = &self.controller {
            let ctrl = self.controller_from(c, &model, &q0, origin, None)?;
            sim.set_controller(Some(ctrl))
                .map_err(at("controller".into()))?;
        }
        if self.initial.equilibrium {
            if v0.iter().any(|x| *x != 0.0) {
                return Err(err(
                    origin,
                    "initial.equilibrium",
                    "a static equilibrium starts at rest: remove initial.v",
                ));
            }
            let mut sd = sim.new_data();
            q0 = super::equilibrium::static_equilibrium(&sim, &mut sd, &q0)
                .map_err(|e| err(origin, "initial.equilibrium", e.to_string()))?
                .q;
        }
        let options = self.options(origin)?;
        Ok(Built {
            sim,
            q0,
            v0,
            options,
            height_m: self.subject(origin)?.height,
        })
    }

    /// The controller of `spec`; `gains` (k1, c1, k2, c2, τ) replace the file's
    /// intention gains when given (identification).
    pub fn controller_from(
        &self,
        spec: &ControllerSpec,
        model: &Model,
        q0: &DVector<f64>,
        origin: &str,
        gains: Option<[f64; 5]>,
    ) -> Result<Controller, SimError> {
        let body = |key: &str, name: &str| {
            model.body_index(name).ok_or_else(|| {
                err(
                    origin,
                    key,
                    format!("no body '{name}' in model '{}'", model.name()),
                )
            })
        };
        match spec {
            ControllerSpec::Intention {
                point_joint,
                angle_body,
                axis,
                angle_ref,
                actuated,
                k1,
                c1,
                k2,
                c2,
                tau,
            } => {
                let jb = model.joint_index(point_joint).ok_or_else(|| {
                    err(
                        origin,
                        "controller.point_joint",
                        format!("no joint '{point_joint}' in model '{}'", model.name()),
                    )
                })?;
                let parent = model.bodies()[jb].parent.ok_or_else(|| {
                    err(
                        origin,
                        "controller.point_joint",
                        format!("'{point_joint}' is the root joint: it has no parent body"),
                    )
                })?;
                let point = model.bodies()[jb].joint.placement.trans;
                let ab = body("controller.angle_body", angle_body)?;
                let ax = vec3(origin, "controller.axis", *axis, true)?;
                let rf = vec3(origin, "controller.angle_ref", *angle_ref, true)?;
                let names: Vec<&str> = actuated.iter().map(String::as_str).collect();
                let g = gains.unwrap_or([*k1, *c1, *k2, *c2, *tau]);
                Intention::new(model, q0, parent, point, ab, ax, rf, &names, g)
                    .map(Controller::Intention)
                    .map_err(|e| err(origin, "controller", e.to_string()))
            }
            ControllerSpec::Pd { joint } => {
                let mut pds = Vec::with_capacity(joint.len());
                for (i, p) in joint.iter().enumerate() {
                    let b = model.joint_index(&p.joint).ok_or_else(|| {
                        err(
                            origin,
                            format!("controller.joint[{i}].joint"),
                            format!("no joint '{}'", p.joint),
                        )
                    })?;
                    if p.axis >= model.bodies()[b].joint.nv() {
                        return Err(err(
                            origin,
                            format!("controller.joint[{i}].axis"),
                            "beyond the joint's coordinates",
                        ));
                    }
                    pds.push(JointPd {
                        name: p.joint.clone(),
                        coord: JointCoord {
                            body: b,
                            axis: p.axis,
                        },
                        kp: p.kp,
                        kd: p.kd,
                        target: p.target,
                        feedforward: p.feedforward,
                    });
                }
                let c = Controller::Pd(pds);
                c.validate(model)
                    .map_err(|e| err(origin, "controller.joint", e.to_string()))?;
                Ok(c)
            }
        }
    }

    /// Simulation options of `[sim]`.
    pub fn options(&self, origin: &str) -> Result<SimOptions, SimError> {
        let s = &self.sim;
        let pos = |key: &str, x: f64| {
            if x > 0.0 && x.is_finite() {
                Ok(x)
            } else {
                Err(err(origin, format!("sim.{key}"), "must be > 0"))
            }
        };
        let need = |key: &str, x: Option<f64>| {
            x.ok_or_else(|| {
                err(
                    origin,
                    format!("sim.{key}"),
                    format!("is required by integrator '{}'", s.integrator),
                )
            })
            .and_then(|x| pos(key, x))
        };
        let integrator = match s.integrator.as_str() {
            "dopri5" => Integrator::DormandPrince {
                rtol: need("rtol", s.rtol)?,
                atol: need("atol", s.atol)?,
                h_max: need("h_max_s", s.h_max_s)?,
            },
            "rk4" => Integrator::Rk4 {
                dt: need("dt_s", s.dt_s)?,
            },
            o => {
                return Err(err(
                    origin,
                    "sim.integrator",
                    format!("'{o}' is not dopri5 or rk4"),
                ));
            }
        };
        Ok(SimOptions {
            t_end: pos("t_end_s", s.t_end_s)?,
            output_rate: pos("output_rate_hz", s.output_rate_hz)?,
            integrator,
        })
    }
}

/// The dotted key path at byte `pos` of TOML `text` (best effort: the table header
/// above and the key on that line), for parse errors.
fn key_at(text: &str, pos: usize) -> String {
    let pos = pos.min(text.len());
    let before = &text[..pos];
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[pos..].find('\n').map_or(text.len(), |i| pos + i);
    let line = text[line_start..line_end].trim();
    let table = before[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').to_string());
    let key = line.split('=').next().unwrap_or("").trim();
    let key = if line.starts_with('[') {
        line.trim_matches(|c| c == '[' || c == ']').to_string()
    } else {
        key.to_string()
    };
    match table {
        Some(t) if !line.starts_with('[') && !key.is_empty() => format!("{t}.{key}"),
        _ => key,
    }
}
