//! Scenario keys of the seated vibration study (seed 004): the initial posture as joint
//! rotations (`[[posture]]`) and sets of joint elements about it (`[[joint_set]]`).
//!
//! A posture entry sets a joint's rotation to `exp(φ)` with `φ` a rotation vector
//! (deg in the file, joint frame), so the element coordinate of axis `k`
//! ([`super::forces`]: component `k` of `log q`) equals `φ[k]` there exactly. A joint
//! set puts a spring–damper on every axis of each of its spherical joints with the
//! neutral angle `φ[k]` of the posture (0 for joints without one), and optionally a
//! one-way stop (Huston eq. 8-13) per axis at absolute limits.

use std::collections::HashMap;

use nalgebra::{DVector, Vector3};

use super::forces::JointLaw;
use super::scenario::Scenario;
use super::{SimError, SimModel};
use crate::model::{JointKind, Model, write_quat};
use crate::spatial::so3;

fn err(origin: &str, key: String, message: impl Into<String>) -> SimError {
    SimError::Scenario {
        origin: origin.into(),
        key,
        message: message.into(),
    }
}

const AXES: [&str; 3] = ["x", "y", "z"];

impl Scenario {
    /// Write the `[[posture]]` rotations into `q`; returns each posed joint's body and
    /// rotation vector (rad).
    pub(crate) fn apply_posture(
        &self,
        origin: &str,
        model: &Model,
        q: &mut DVector<f64>,
    ) -> Result<HashMap<usize, Vector3<f64>>, SimError> {
        let mut out = HashMap::new();
        for (i, p) in self.posture.iter().enumerate() {
            let key = |k: &str| format!("posture[{i}].{k}");
            let b = model.joint_index(&p.joint).ok_or_else(|| {
                err(
                    origin,
                    key("joint"),
                    format!("no joint '{}' in model '{}'", p.joint, model.name()),
                )
            })?;
            let phi = Vector3::from(p.rotation_deg).map(f64::to_radians);
            if !phi.iter().all(|x| x.is_finite()) || phi.norm() >= std::f64::consts::PI {
                return Err(err(
                    origin,
                    key("rotation_deg"),
                    "must be finite with |φ| < 180°",
                ));
            }
            if out.insert(b, phi).is_some() {
                return Err(err(origin, key("joint"), "posed twice"));
            }
            let j = &model.bodies()[b].joint;
            let rot = so3::exp3_quat(&phi);
            let qs = q.as_mut_slice();
            match j.kind {
                JointKind::Spherical => {
                    if p.position_m.is_some() {
                        return Err(err(
                            origin,
                            key("position_m"),
                            "only the free root joint has a position",
                        ));
                    }
                    write_quat(&rot, &mut qs[j.idx_q..j.idx_q + 4]);
                }
                JointKind::Free => {
                    if let Some(x) = p.position_m {
                        if !x.iter().all(|c| c.is_finite()) {
                            return Err(err(origin, key("position_m"), "must be finite"));
                        }
                        qs[j.idx_q..j.idx_q + 3].copy_from_slice(&x);
                    }
                    write_quat(&rot, &mut qs[j.idx_q + 3..j.idx_q + 7]);
                }
                k => {
                    return Err(err(
                        origin,
                        key("joint"),
                        format!(
                            "'{}' is a {} joint; postures set spherical or free joints",
                            p.joint,
                            k.name()
                        ),
                    ));
                }
            }
        }
        Ok(out)
    }

    /// Add the elements of every `[[joint_set]]` to `sim`.
    pub(crate) fn add_joint_sets(
        &self,
        origin: &str,
        model: &Model,
        posture: &HashMap<usize, Vector3<f64>>,
        sim: &mut SimModel,
    ) -> Result<(), SimError> {
        for (i, s) in self.joint_set.iter().enumerate() {
            let key = |k: &str| format!("joint_set[{i}].{k}");
            let stops = match (s.stop_min_deg, s.stop_max_deg) {
                (Some(lo), Some(hi)) => Some((lo, hi)),
                (None, None) => None,
                _ => {
                    return Err(err(
                        origin,
                        key("stop_min_deg"),
                        "stop_min_deg and stop_max_deg go together",
                    ));
                }
            };
            for (n, joint) in s.joints.iter().enumerate() {
                let b = model.joint_index(joint).ok_or_else(|| {
                    err(
                        origin,
                        format!("joint_set[{i}].joints[{n}]"),
                        format!("no joint '{joint}' in model '{}'", model.name()),
                    )
                })?;
                if !matches!(model.bodies()[b].joint.kind, JointKind::Spherical) {
                    return Err(err(
                        origin,
                        format!("joint_set[{i}].joints[{n}]"),
                        format!("'{joint}' is not a spherical joint"),
                    ));
                }
                let phi = posture.get(&b).copied().unwrap_or_else(Vector3::zeros);
                for (a, ax) in AXES.iter().enumerate() {
                    let law = JointLaw::SpringDamper {
                        stiffness: s.stiffness[a],
                        damping: s.damping[a],
                        neutral: phi[a],
                    };
                    sim.add_element(&format!("{joint}_{ax}"), joint, a, law)
                        .map_err(|e| err(origin, key("stiffness"), e.to_string()))?;
                }
                if let Some((lo, hi)) = stops {
                    for (a, ax) in AXES.iter().enumerate() {
                        let (min, max) = (lo[a].to_radians(), hi[a].to_radians());
                        if !(min <= phi[a] && phi[a] <= max) {
                            return Err(err(
                                origin,
                                key("stop_min_deg"),
                                format!(
                                    "the posture of '{joint}' ({:.1}° about {ax}) is outside its stops",
                                    phi[a].to_degrees()
                                ),
                            ));
                        }
                        let law = JointLaw::Stop {
                            min,
                            max,
                            stiffness: s.stop_stiffness,
                            damping: s.stop_damping,
                        };
                        sim.add_element(&format!("{joint}_{ax}_stop"), joint, a, law)
                            .map_err(|e| err(origin, key("stop_stiffness"), e.to_string()))?;
                    }
                }
            }
        }
        Ok(())
    }
}
