//! The simulation model and its right-hand side `v̇ = ABA(q, v, τ_passive, contacts)`.

use nalgebra::{DVector, Matrix3, Unit, Vector3};

use super::bushing::{Bushing, BushingForce};
use super::control::Controller;
use super::forces::{ContactForce, spherical_force_direction};
use super::lie::right_jacobian_inverse;
use super::{BaseMotion, Contact, ContactKind, JointCoord, JointElement, JointLaw, SimError};
use crate::dynamics::{ExternalWrench, aba_with_gravity};
use crate::kinematics::{forward_kinematics_va, frame_position_world, frame_velocity_world};
use crate::model::{Data, JointKind, Model, quat_from_slice};
use crate::spatial::{Force, so3};

/// A model with force elements, contacts and a moving base. Immutable once set up.
#[derive(Debug, Clone)]
pub struct SimModel {
    model: Model,
    base: BaseMotion,
    elements: Vec<JointElement>,
    contacts: Vec<Contact>,
    controller: Option<Controller>,
    bushings: Vec<Bushing>,
}

/// Work space of one simulation (one per thread): the model's [`Data`] and the
/// forces of the last evaluation.
#[derive(Debug, Clone)]
pub struct SimData {
    /// Multibody work space; after an evaluation `data.ddq` holds `v̇`.
    pub data: Data,
    /// Generalised forces of the joint elements (and actuators) of the last evaluation.
    pub tau: DVector<f64>,
    /// Contact forces of the last evaluation, one per contact.
    pub contact: Vec<ContactForce>,
    /// Contact-point positions of the last evaluation, base frame (m).
    pub contact_point: Vec<Vector3<f64>>,
    /// Bushing wrenches of the last evaluation, one per bushing.
    pub bushing: Vec<BushingForce>,
    /// `(θ, θ̇)` of each joint element at the last evaluation.
    pub coord: Vec<(f64, f64)>,
    /// Actuator (controller) generalised forces of the last evaluation (nv).
    pub tau_act: DVector<f64>,
    /// Controller state at which the next evaluation is made (set by the integrator).
    pub ctrl_state: Vec<f64>,
    /// Controller state rates of the last evaluation.
    pub ctrl_rate: Vec<f64>,
    ctrl_scratch: Vec<f64>,
    ext: Vec<ExternalWrench>,
    pub(crate) zero: DVector<f64>,
}

impl SimModel {
    /// A simulation of `model` with no elements, no contacts and a base at rest.
    pub fn new(model: Model) -> Self {
        SimModel {
            model,
            base: BaseMotion::at_rest(),
            elements: Vec::new(),
            contacts: Vec::new(),
            controller: None,
            bushings: Vec::new(),
        }
    }

    /// The multibody model.
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// The base motion.
    pub fn base(&self) -> &BaseMotion {
        &self.base
    }
    /// Joint elements.
    pub fn elements(&self) -> &[JointElement] {
        &self.elements
    }
    /// Contacts.
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// Bushings.
    pub fn bushings(&self) -> &[Bushing] {
        &self.bushings
    }

    /// Weld model frame `frame` to its pose at configuration `q` by a bushing with
    /// stiffness `k` (N/m), damping `c` (N·s/m), rotational `k_r` (N·m/rad), `c_r`
    /// (N·m·s/rad); see [`super::bushing`].
    #[allow(clippy::too_many_arguments)]
    pub fn add_bushing(
        &mut self,
        name: &str,
        frame: &str,
        q: &DVector<f64>,
        k: f64,
        c: f64,
        k_r: f64,
        c_r: f64,
    ) -> Result<(), SimError> {
        let f = self
            .model
            .frame_index(frame)
            .ok_or_else(|| SimError::UnknownName {
                what: "frame",
                name: frame.into(),
                model: self.model.name().into(),
            })?;
        let mut data = Data::new(&self.model);
        crate::kinematics::forward_kinematics(&self.model, &mut data, q);
        let fr = &self.model.frames()[f];
        let x = &data.world_m_body[fr.body];
        let b = Bushing {
            name: name.into(),
            frame: f,
            anchor_position: x.act_point(&fr.placement.trans),
            anchor_rotation: x.rot * fr.placement.rot,
            stiffness: k,
            damping: c,
            rot_stiffness: k_r,
            rot_damping: c_r,
        };
        b.validate()?;
        self.bushings.push(b);
        Ok(())
    }

    /// The controller, if any.
    pub fn controller(&self) -> Option<&Controller> {
        self.controller.as_ref()
    }

    /// Set (or remove) the controller (validated).
    pub fn set_controller(&mut self, c: Option<Controller>) -> Result<(), SimError> {
        if let Some(c) = &c {
            c.validate(&self.model)?;
        }
        self.controller = c;
        Ok(())
    }

    /// Number of controller states.
    pub fn n_ctrl_state(&self) -> usize {
        self.controller.as_ref().map_or(0, |c| c.n_state())
    }

    /// The controller's initial state at `(q, v)`.
    pub fn initial_ctrl_state(&self, sd: &mut SimData, q: &DVector<f64>, v: &DVector<f64>) {
        sd.ctrl_state.fill(0.0);
        if let Some(c) = &self.controller {
            forward_kinematics_va(&self.model, &mut sd.data, q, v, &sd.zero);
            c.initial_state(&self.model, &sd.data, &mut sd.ctrl_state);
        }
    }

    /// Set the base motion (validated).
    pub fn set_base(&mut self, base: BaseMotion) -> Result<(), SimError> {
        base.validate()?;
        self.base = base;
        Ok(())
    }

    /// Add a joint element on coordinate `axis` of the joint called `joint`.
    pub fn add_element(
        &mut self,
        name: &str,
        joint: &str,
        axis: usize,
        law: JointLaw,
    ) -> Result<(), SimError> {
        law.validate(name)?;
        let body = self
            .model
            .joint_index(joint)
            .ok_or_else(|| SimError::UnknownName {
                what: "joint",
                name: joint.into(),
                model: self.model.name().into(),
            })?;
        let kind = self.model.bodies()[body].joint.kind;
        let ok = match kind {
            JointKind::Revolute { .. } => axis == 0,
            JointKind::Universal { .. } => axis < 2,
            JointKind::Planar | JointKind::Spherical => axis < 3,
            JointKind::Free | JointKind::Fixed => false,
        };
        if !ok {
            return Err(SimError::BadParameter {
                what: format!("joint element '{name}'"),
                message: format!(
                    "axis {axis} does not exist on the {} joint '{joint}' (elements act on revolute, universal, planar and spherical coordinates)",
                    kind.name()
                ),
            });
        }
        self.elements.push(JointElement {
            name: name.into(),
            coord: JointCoord { body, axis },
            law,
        });
        Ok(())
    }

    /// Add a contact at the model frame `frame` against the plane through
    /// `surface_point` with upward `normal` (base frame). The tangential anchor starts
    /// at the surface point; [`SimModel::anchor_contacts`] moves it under the body.
    pub fn add_contact(
        &mut self,
        frame: &str,
        surface_point: Vector3<f64>,
        normal: Vector3<f64>,
        kind: ContactKind,
        max_penetration: f64,
    ) -> Result<(), SimError> {
        kind.validate(frame)?;
        let f = self
            .model
            .frame_index(frame)
            .ok_or_else(|| SimError::UnknownName {
                what: "frame",
                name: frame.into(),
                model: self.model.name().into(),
            })?;
        let normal_ok = normal.norm() > 0.0 && normal.iter().all(|x| x.is_finite());
        let point_ok = surface_point.iter().all(|x| x.is_finite());
        if !(normal_ok && point_ok && max_penetration > 0.0) {
            return Err(SimError::BadParameter {
                what: format!("contact '{frame}'"),
                message: "needs a finite surface point, a non-zero normal and max_penetration > 0"
                    .into(),
            });
        }
        self.contacts.push(Contact {
            name: frame.into(),
            frame: f,
            surface_point,
            normal: Unit::new_normalize(normal),
            anchor: surface_point,
            kind,
            max_penetration,
        });
        Ok(())
    }

    /// Put each tangential anchor on the surface under its contact point at `q`.
    pub fn anchor_contacts(&mut self, q: &DVector<f64>) {
        let mut data = Data::new(&self.model);
        crate::kinematics::forward_kinematics(&self.model, &mut data, q);
        for c in &mut self.contacts {
            let p = frame_position_world(&self.model, &data, c.frame);
            let n = c.normal.as_ref();
            c.anchor = p - n * n.dot(&(p - c.surface_point));
        }
    }

    /// A work space sized for this simulation.
    pub fn new_data(&self) -> SimData {
        SimData {
            data: Data::new(&self.model),
            tau: DVector::zeros(self.model.nv()),
            contact: vec![
                ContactForce {
                    force: Vector3::zeros(),
                    normal: 0.0,
                    penetration: f64::NEG_INFINITY,
                };
                self.contacts.len()
            ],
            contact_point: vec![Vector3::zeros(); self.contacts.len()],
            bushing: vec![BushingForce::ZERO; self.bushings.len()],
            coord: vec![(0.0, 0.0); self.elements.len()],
            tau_act: DVector::zeros(self.model.nv()),
            ctrl_state: vec![0.0; self.n_ctrl_state()],
            ctrl_rate: vec![0.0; self.n_ctrl_state()],
            ctrl_scratch: vec![0.0; self.controller.as_ref().map_or(0, |c| c.n_actuated())],
            ext: Vec::with_capacity(self.contacts.len() + self.bushings.len()),
            zero: DVector::zeros(self.model.nv()),
        }
    }

    /// Apparent gravity in the base frame at `t`: `g − a_base(t)` (m/s²).
    pub fn apparent_gravity(&self, t: f64) -> Vector3<f64> {
        self.model.gravity() - self.base.accel(t)
    }

    /// `(θ, θ̇)` of element coordinate `c`, and for spherical joints `J_r⁻¹(φ)`.
    pub(crate) fn coordinate(
        &self,
        c: &JointCoord,
        q: &[f64],
        v: &[f64],
    ) -> (f64, f64, Option<Matrix3<f64>>) {
        let j = &self.model.bodies()[c.body].joint;
        match j.kind {
            JointKind::Spherical => {
                let (phi, phidot, jr) = spherical_coords(j.idx_q, j.idx_v, q, v);
                (phi[c.axis], phidot[c.axis], Some(jr))
            }
            _ => (q[j.idx_q + c.axis], v[j.idx_v + c.axis], None),
        }
    }

    /// Evaluate the right-hand side at `(t, q, v)` with extra generalised forces
    /// `tau_extra` (actuators; may be `None`): leaves `v̇` in `sd.data.ddq` and the
    /// element and contact forces in `sd`. Errors when a contact penetrates beyond its
    /// limit or the accelerations are not finite.
    pub fn eval(
        &self,
        sd: &mut SimData,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        tau_extra: Option<&DVector<f64>>,
    ) -> Result<(), SimError> {
        self.eval_with_base(sd, t, q, v, tau_extra, &self.base.accel(t))
    }

    /// [`SimModel::eval`] with the base acceleration `base_accel` (m/s², base frame)
    /// given instead of the prescribed one (linearisation about the input).
    pub fn eval_with_base(
        &self,
        sd: &mut SimData,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        tau_extra: Option<&DVector<f64>>,
        base_accel: &Vector3<f64>,
    ) -> Result<(), SimError> {
        let m = &self.model;
        match tau_extra {
            Some(x) => sd.tau.copy_from(x),
            None => sd.tau.fill(0.0),
        }
        let (qs, vs) = (q.as_slice(), v.as_slice());
        // Elements on the same spherical joint share one log(q) and J_r⁻¹.
        let mut cached: Option<(usize, SphericalCoords)> = None;
        for (k, e) in self.elements.iter().enumerate() {
            let j = &m.bodies()[e.coord.body].joint;
            let (th, rate, jr) = if matches!(j.kind, JointKind::Spherical) {
                let (phi, phidot, jr) = match cached {
                    Some((body, c)) if body == e.coord.body => c,
                    _ => {
                        let c = spherical_coords(j.idx_q, j.idx_v, qs, vs);
                        cached = Some((e.coord.body, c));
                        c
                    }
                };
                (phi[e.coord.axis], phidot[e.coord.axis], Some(jr))
            } else {
                (qs[j.idx_q + e.coord.axis], vs[j.idx_v + e.coord.axis], None)
            };
            sd.coord[k] = (th, rate);
            let mom = e.law.moment(th, rate);
            let j = &m.bodies()[e.coord.body].joint;
            match jr {
                Some(jr) => {
                    let dir = spherical_force_direction(&jr, e.coord.axis);
                    for i in 0..3 {
                        sd.tau[j.idx_v + i] += dir[i] * mom;
                    }
                }
                None => sd.tau[j.idx_v + e.coord.axis] += mom,
            }
        }
        sd.ext.clear();
        if !self.contacts.is_empty() || self.controller.is_some() || !self.bushings.is_empty() {
            forward_kinematics_va(m, &mut sd.data, q, v, &sd.zero);
        }
        sd.tau_act.fill(0.0);
        if let Some(c) = &self.controller {
            let SimData {
                data,
                tau_act,
                ctrl_state,
                ctrl_rate,
                ctrl_scratch,
                ..
            } = sd;
            c.evaluate(
                m,
                data,
                qs,
                vs,
                ctrl_state,
                tau_act,
                ctrl_rate,
                ctrl_scratch,
            );
            sd.tau += &sd.tau_act;
        }
        if !self.contacts.is_empty() {
            for (k, c) in self.contacts.iter().enumerate() {
                let p = frame_position_world(m, &sd.data, c.frame);
                let pd = frame_velocity_world(m, &sd.data, c.frame);
                let f = c.force(&p, &pd);
                if f.penetration > c.max_penetration || !f.force.iter().all(|x| x.is_finite()) {
                    let body = m.frames()[c.frame].body;
                    return Err(SimError::BlowUp {
                        time: t,
                        body: m.bodies()[body].name.clone(),
                        reason: format!(
                            "contact '{}' penetrates {:.4} m (limit {:.4} m)",
                            c.name, f.penetration, c.max_penetration
                        ),
                    });
                }
                sd.contact[k] = f;
                sd.contact_point[k] = p;
                if f.normal > 0.0 || f.force != Vector3::zeros() {
                    sd.ext.push(ExternalWrench {
                        body: m.frames()[c.frame].body,
                        wrench_world: Force::at_point(f.force, &p, Vector3::zeros()),
                    });
                }
            }
        }
        for (k, b) in self.bushings.iter().enumerate() {
            let fr = &m.frames()[b.frame];
            let x = &sd.data.world_m_body[fr.body];
            let p = x.act_point(&fr.placement.trans);
            let r = x.rot * fr.placement.rot;
            let pd = frame_velocity_world(m, &sd.data, b.frame);
            let w = x.rot * sd.data.v_local[fr.body].ang;
            let f = b.wrench(&p, &r, &pd, &w);
            sd.bushing[k] = f;
            sd.ext.push(ExternalWrench {
                body: fr.body,
                wrench_world: Force::at_point(f.force, &p, f.moment),
            });
        }
        let g = m.gravity() - base_accel;
        aba_with_gravity(m, &mut sd.data, q, v, &sd.tau, &sd.ext, &g);
        if let Some(k) = sd.data.ddq.iter().position(|x| !x.is_finite()) {
            return Err(SimError::BlowUp {
                time: t,
                body: m.bodies()[m.body_of_dof(k)].name.clone(),
                reason: format!("acceleration of DOF {k} is not finite"),
            });
        }
        Ok(())
    }
}

/// `(φ, φ̇, J_r⁻¹(φ))` of a spherical joint.
type SphericalCoords = (Vector3<f64>, Vector3<f64>, Matrix3<f64>);

/// `(φ, φ̇, J_r⁻¹(φ))` of the spherical joint whose coordinates start at `iq`, `iv`:
/// `φ = log(q)`, `φ̇ = J_r⁻¹(φ) ω`.
fn spherical_coords(iq: usize, iv: usize, q: &[f64], v: &[f64]) -> SphericalCoords {
    let phi = so3::log3_quat(&quat_from_slice(&q[iq..iq + 4]));
    let jr = right_jacobian_inverse(&phi);
    let w = Vector3::new(v[iv], v[iv + 1], v[iv + 2]);
    (phi, jr * w, jr)
}
