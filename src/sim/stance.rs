//! Scenario parts of the standing passenger (seed 003): the built-in's start posture
//! (`initial.stance`), PD posture control as spring–dampers about it (`[[pd_set]]`),
//! and bushings welding a frame to the base (`[[bushing]]`, the hand on the rail).
//! Keys are documented in `docs/formats.md` ("Scenario files").

use nalgebra::DVector;
use serde::Deserialize;

use super::actuators::coordinate;
use super::forces::{JointCoord, JointLaw};
use super::scenario::Scenario;
use super::{SimError, SimModel};
use crate::model::builtin;
use crate::model::{JointKind, Model};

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

fn err(origin: &str, key: impl Into<String>, message: impl Into<String>) -> SimError {
    SimError::Scenario {
        origin: origin.into(),
        key: key.into(),
        message: message.into(),
    }
}

impl Scenario {
    /// The built-in's start posture when `initial.stance = true` (passenger40 only).
    pub(crate) fn stance_q(
        &self,
        origin: &str,
        model: &Model,
    ) -> Result<Option<DVector<f64>>, SimError> {
        if !self.initial.stance {
            return Ok(None);
        }
        if self.initial.q.is_some() {
            return Err(err(
                origin,
                "initial.stance",
                "give either initial.q or initial.stance, not both",
            ));
        }
        match self.model.builtin.as_str() {
            "passenger40" => builtin::passenger40_stance(model, &self.subject(origin)?)
                .map(Some)
                .map_err(|e| err(origin, "initial.stance", e.to_string())),
            other => Err(err(
                origin,
                "initial.stance",
                format!("built-in '{other}' has no stance (passenger40 has)"),
            )),
        }
    }

    /// Add the `[[bushing]]`s, anchored at `q0`.
    pub(crate) fn add_bushings(
        &self,
        origin: &str,
        q0: &DVector<f64>,
        sim: &mut SimModel,
    ) -> Result<(), SimError> {
        for (i, b) in self.bushing.iter().enumerate() {
            sim.add_bushing(
                &b.name,
                &b.frame,
                q0,
                b.stiffness,
                b.damping,
                b.rot_stiffness,
                b.rot_damping,
            )
            .map_err(|e| err(origin, format!("bushing[{i}]"), e.to_string()))?;
        }
        Ok(())
    }

    /// Add the `[[pd_set]]` spring–dampers about the angles of `q0`.
    pub(crate) fn add_pd_sets(
        &self,
        origin: &str,
        model: &Model,
        q0: &DVector<f64>,
        sim: &mut SimModel,
    ) -> Result<(), SimError> {
        let zero = vec![0.0; model.nv()];
        for (i, s) in self.pd_set.iter().enumerate() {
            for (n, joint) in s.joints.iter().enumerate() {
                let key = format!("pd_set[{i}].joints[{n}]");
                let body = model.joint_index(joint).ok_or_else(|| {
                    err(
                        origin,
                        &key,
                        format!("no joint '{joint}' in model '{}'", model.name()),
                    )
                })?;
                let kind = model.bodies()[body].joint.kind;
                if matches!(kind, JointKind::Free | JointKind::Fixed | JointKind::Planar) {
                    return Err(err(
                        origin,
                        &key,
                        format!(
                            "'{joint}' is a {} joint; PD sets act on revolute, universal and spherical joints",
                            kind.name()
                        ),
                    ));
                }
                for axis in 0..kind.nv() {
                    let c = JointCoord { body, axis };
                    let (neutral, _, _) = coordinate(model, &c, q0.as_slice(), &zero);
                    sim.add_element(
                        &format!("pd.{joint}.{axis}"),
                        joint,
                        axis,
                        JointLaw::SpringDamper {
                            stiffness: s.kp,
                            damping: s.kd,
                            neutral,
                        },
                    )
                    .map_err(|e| err(origin, format!("pd_set[{i}]"), e.to_string()))?;
                }
            }
        }
        Ok(())
    }
}
