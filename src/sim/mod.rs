//! Forward simulation of a [`Model`](crate::model::Model): seated occupants on a moving
//! seat (seeds 000, 004).
//!
//! Tour:
//! * [`SimModel`] — a model plus force elements ([`JointElement`]: spring–dampers about
//!   a neutral angle, one-way joint stops, nonlinear passive resistance), contact points
//!   ([`Contact`]: seat `N = k·yᵉ + c·ẏ` with a tangential spring–damper, or floor
//!   contact with regularised Coulomb friction) and a moving base ([`BaseMotion`]).
//! * [`control`] — controllers: seed 000's intention forces (eq. 13) through the
//!   inverse model (Jacobian transpose) with the torque lag of eq. 15, and a joint PD.
//! * [`base`] — prescribed base accelerations: constant, step, jerk-limited ramp, sine,
//!   swept sine, sampled column, triangular jolts superimposed.
//! * [`forces`] — the force laws, each a pure function of the kinematics.
//! * [`lie`] — the chart `q = q₀ ⊕ δ` and its derivative `δ̇ = dexp⁻¹_δ(v)` on each joint's
//!   Lie group, which lets Runge–Kutta methods act on configurations with quaternions.
//! * [`integrate`] — fixed-step RK4 and adaptive Dormand–Prince 5(4) (error control,
//!   steps that land on output times), event location and blow-up detection:
//!   [`simulate`] returns a [`Trajectory`].
//! * [`response`] — linearisation about an equilibrium (finite-difference state matrix)
//!   and its frequency response, harmonic fits of simulated responses: transmissibility.
//! * [`scenario`] — versioned TOML scenario files (parsed from text) built into a
//!   simulation, its initial state and options.
//! * [`identify`] — seed 000's intention gains fitted to measured markers (eq. 16,
//!   Nelder–Mead, multi-start, trials in parallel, linearised intervals).
//! * [`equilibrium`] — the static equilibrium near a posture (Newton), which the
//!   linearisation and the vibration runs start from.
//! * [`vibration`] — seat-to-point transmissibility from the linearised model and from
//!   a chirp response, and resonance peaks (seed 004).
//! * [`actuators`] — seed 003's muscle torque generators (eq. 7), motors (eq. 8),
//!   Hill-type line muscles (eq. 6) and activation bounds (eq. 20).
//! * [`bushing`] — a stiff six-axis spring–damper welding a frame to the base (the
//!   passenger's hand on the rail, seed 003 eq. 9), its wrench reported.
//! * [`ocp`] — nonlinear programs of seed 003's optimal control and the NLP solver
//!   (IPOPT through its C interface, cargo feature `ipopt`).
//! * [`support`] — base of support (convex hull of the foot contact points), combined
//!   centre of pressure and its signed distance to the hull's edge (seed 003 Fig. 4).
//! * `stance` — scenario keys of the standing passenger: `initial.stance`,
//!   `[[pd_set]]`, `[[bushing]]`.
//! * [`energy`] — kinetic, gravitational and elastic energy (the conservation tests).
//!
//! Frames: the model's world frame is the **base frame** (seat / vehicle floor), which
//! translates with the prescribed acceleration `a_base(t)` relative to the lab. Bodies
//! then feel the apparent gravity `g − a_base(t)` (exact for a translating frame), and
//! seat surfaces are fixed planes in it. SI units throughout. No file I/O here: the
//! CLI (`biodyn sim`) reads scenarios and writes tables.

pub mod actuators;
pub mod base;
pub mod bushing;
pub mod control;
pub mod energy;
pub mod equilibrium;
pub mod fit;
pub mod forces;
pub mod identify;
pub mod integrate;
pub mod lie;
pub mod ocp;
mod posture;
pub mod response;
pub mod scenario;
mod stance;
pub mod support;
mod system;
pub mod vibration;

pub use base::{BaseMotion, BaseProfile, Jolt};
pub use bushing::{Bushing, BushingForce};
pub use control::{Controller, Intention, JointPd};
pub use energy::{Energy, energy};
pub use forces::{Contact, ContactKind, JointCoord, JointElement, JointLaw};
pub use integrate::{Event, EventKind, Integrator, SimOptions, Stats, Trajectory, simulate};
pub use scenario::{BushingSpec, PdSetSpec};
pub use system::{SimData, SimModel};

/// Errors of model set-up and of a simulation run.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SimError {
    /// A parameter of a force element, contact, base motion or integrator is invalid.
    #[error("{what}: {message}")]
    BadParameter { what: String, message: String },
    /// A named body, joint or frame does not exist in the model.
    #[error("{what} '{name}' is not in model '{model}'")]
    UnknownName {
        what: &'static str,
        name: String,
        model: String,
    },
    /// The state became non-finite or a contact penetrated beyond its limit.
    #[error("simulation blew up at t = {time:.6} s on body '{body}': {reason}")]
    BlowUp {
        time: f64,
        body: String,
        reason: String,
    },
    /// A scenario file is malformed or has a bad value: `key` is its dotted path.
    #[error("{origin}: `{key}`: {message}")]
    Scenario {
        origin: String,
        key: String,
        message: String,
    },
    /// The adaptive integrator could not meet its tolerance with a usable step.
    #[error("step size underflow at t = {time:.6} s (h = {step:e} s)")]
    StepUnderflow { time: f64, step: f64 },
}
