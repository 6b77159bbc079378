//! Scenario parts of the standing passenger (seed 003): the built-in's start posture
//! (`initial.stance`), PD posture control as spring–dampers about it (`[[pd_set]]`),
//! and bushings welding a frame to the base (`[[bushing]]`, the hand on the rail).
//! Keys are documented in `docs/formats.md` ("Scenario files").

use nalgebra::DVector;

use super::actuators::coordinate;
use super::forces::{JointCoord, JointLaw};
use super::scenario::Scenario;
use super::{SimError, SimModel};
use crate::model::builtin;
use crate::model::{JointKind, Model};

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
