//! The multibody model: an immutable tree of rigid bodies and joints.
//!
//! Tour:
//! * [`Model`] — bodies in topological order (parent index below child, Huston's
//!   lower-body array), one joint per body, spatial inertias, and frames (markers,
//!   IMUs, contact points) attached to bodies. Built and validated once by
//!   [`ModelBuilder`], then immutable and `Send + Sync`.
//! * [`Data`] — per-thread scratch space and results for the algorithms in
//!   [`crate::kinematics`] and [`crate::dynamics`]; allocated once per model.
//! * [`JointKind`] — free, spherical, revolute, universal, planar and fixed joints,
//!   with their Lie-group `integrate` / `difference`.
//! * [`bsp`] — body-segment-parameter tables (de Leva 1996, Huston Tables 8.2/8.3,
//!   per-subject tables) and rigid-body merging.
//! * [`builtin`] — the models of the source papers (`sts13`, `arm3`, `trunk3`,
//!   `huston17`).
//! * [`cgm`] — the Conventional Gait Model (Plug-in Gait lower body) and its static
//!   anatomical calibration.
//! * [`file`] — the TOML model-file format; [`mjcf`] — export to MuJoCo XML.
//!
//! Conventions: SI units; each body frame sits at its joint centre; gravity defaults
//! to `(0, 0, −9.81)` m/s² (lab +Z up).

mod builder;
mod data;

mod joint;
mod ltdl;
pub mod virtual_marker;

pub mod bsp;
pub mod builtin;
pub mod cgm;
pub mod file;
pub mod mjcf;

pub use builder::{BodySpec, ModelBuilder, ModelError};
pub use data::Data;
pub use joint::{JointKind, axis_rotation, quat_from_slice, quat_rotation, write_quat};
pub use ltdl::TreeSymmetric;
pub use virtual_marker::{VirtualMarker, VirtualRule};

use nalgebra::{DVector, Vector3};

use crate::spatial::{EulerSequence, Inertia, Transform};

/// What a frame attached to a body stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FrameKind {
    /// A skin or cluster marker.
    Marker,
    /// An inertial measurement unit.
    Imu,
    /// A contact point (foot sole, seat contact, hand on a rail).
    Contact,
    /// Any other named point (joint centre, landmark).
    Point,
}

/// A named frame rigidly attached to a body.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Unique name (e.g. marker label `RASI`).
    pub name: String,
    /// Index of the body carrying the frame.
    pub body: usize,
    /// Placement of the frame in the body frame.
    pub placement: Transform,
    /// What the frame stands for.
    pub kind: FrameKind,
}

/// A joint connecting a body to its parent.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Unique joint name (e.g. `hip_r`).
    pub name: String,
    /// Joint kind and its parameters.
    pub kind: JointKind,
    /// Placement of the joint frame in the parent body frame (or world for roots).
    pub placement: Transform,
    /// First index of this joint's configuration in `q`.
    pub idx_q: usize,
    /// First index of this joint's velocity in `v`.
    pub idx_v: usize,
    /// Cardan sequence used to report this joint's rotation (output view only).
    pub euler: EulerSequence,
}

impl Joint {
    /// Number of configuration variables.
    pub fn nq(&self) -> usize {
        self.kind.nq()
    }
    /// Number of velocity variables.
    pub fn nv(&self) -> usize {
        self.kind.nv()
    }
}

/// A rigid body of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Unique body name (e.g. `thigh_r`).
    pub name: String,
    /// Parent body index, `None` for a body attached to the world.
    pub parent: Option<usize>,
    /// The joint between the parent and this body.
    pub joint: Joint,
    /// Spatial inertia in the body frame.
    pub inertia: Inertia,
}

/// An immutable, validated multibody tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub(crate) name: String,
    pub(crate) bodies: Vec<Body>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) nq: usize,
    pub(crate) nv: usize,
    pub(crate) gravity: Vector3<f64>,
    /// For each velocity index, the body owning it.
    pub(crate) v_body: Vec<usize>,
    /// For each body, its children (indices above it).
    pub(crate) children: Vec<Vec<usize>>,
    /// Expanded parent array over velocity indices (Featherstone's λ for DOFs):
    /// the previous DOF of the same joint, else the last DOF of the nearest ancestor
    /// joint with DOFs; `usize::MAX` for none.
    pub(crate) dof_parent: Vec<usize>,
    /// Virtual markers (joint centres from measured markers), fitted like markers.
    pub(crate) virtual_markers: Vec<VirtualMarker>,
}

impl Model {
    /// Model name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Bodies in topological order.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }
    /// Number of bodies.
    pub fn nbodies(&self) -> usize {
        self.bodies.len()
    }
    /// Frames (markers, IMUs, contacts).
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }
    /// Dimension of the configuration vector `q`.
    pub fn nq(&self) -> usize {
        self.nq
    }
    /// Dimension of the velocity vector `v` (degrees of freedom).
    pub fn nv(&self) -> usize {
        self.nv
    }
    /// Gravity acceleration in the world frame (m/s²).
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }
    /// Children of body `i`.
    pub fn children(&self, i: usize) -> &[usize] {
        &self.children[i]
    }
    /// Virtual markers of the model.
    pub fn virtual_markers(&self) -> &[VirtualMarker] {
        &self.virtual_markers
    }

    /// Parent of velocity index `k` in the tree-sparse ordering (`None` at a root).
    pub fn dof_parent(&self, k: usize) -> Option<usize> {
        let p = self.dof_parent[k];
        (p != usize::MAX).then_some(p)
    }

    /// Body owning velocity index `k`.
    pub fn body_of_dof(&self, k: usize) -> usize {
        self.v_body[k]
    }
    /// Total mass (kg).
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.inertia.mass).sum()
    }
    /// Index of the body called `name`.
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }
    /// Index of the body whose joint is called `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.joint.name == name)
    }
    /// Index of the frame called `name`.
    pub fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }
    /// Indices of frames of a given kind, in model order.
    pub fn frames_of_kind(&self, kind: FrameKind) -> Vec<usize> {
        (0..self.frames.len())
            .filter(|&i| self.frames[i].kind == kind)
            .collect()
    }
    /// Whether body `a` is `b` or an ancestor of `b`.
    pub fn is_ancestor(&self, a: usize, mut b: usize) -> bool {
        loop {
            if a == b {
                return true;
            }
            match self.bodies[b].parent {
                Some(p) => b = p,
                None => return false,
            }
        }
    }

    /// The neutral configuration (all joints at their identity pose).
    pub fn neutral(&self) -> DVector<f64> {
        let mut q = DVector::zeros(self.nq);
        for b in &self.bodies {
            let j = &b.joint;
            j.kind
                .neutral(&mut q.as_mut_slice()[j.idx_q..j.idx_q + j.nq()]);
        }
        q
    }

    /// `q ⊕ v·dt` on the configuration Lie group.
    pub fn integrate(&self, q: &DVector<f64>, v: &DVector<f64>, dt: f64) -> DVector<f64> {
        let mut out = q.clone();
        self.integrate_into(q, v, dt, &mut out);
        out
    }

    /// `out = q ⊕ v·dt` without allocating (`out` has length nq).
    pub fn integrate_into(
        &self,
        q: &DVector<f64>,
        v: &DVector<f64>,
        dt: f64,
        out: &mut DVector<f64>,
    ) {
        for b in &self.bodies {
            let j = &b.joint;
            let (iq, iv) = (j.idx_q, j.idx_v);
            j.kind.integrate(
                &q.as_slice()[iq..iq + j.nq()],
                &v.as_slice()[iv..iv + j.nv()],
                dt,
                &mut out.as_mut_slice()[iq..iq + j.nq()],
            );
        }
    }

    /// Tangent vector `v` with `q0 ⊕ v = q1`.
    pub fn difference(&self, q0: &DVector<f64>, q1: &DVector<f64>) -> DVector<f64> {
        let mut v = DVector::zeros(self.nv);
        self.difference_into(q0, q1, &mut v);
        v
    }

    /// `v = q1 ⊖ q0` without allocating (`v` has length nv).
    pub fn difference_into(&self, q0: &DVector<f64>, q1: &DVector<f64>, v: &mut DVector<f64>) {
        for b in &self.bodies {
            let j = &b.joint;
            let (iq, iv) = (j.idx_q, j.idx_v);
            j.kind.difference(
                &q0.as_slice()[iq..iq + j.nq()],
                &q1.as_slice()[iq..iq + j.nq()],
                &mut v.as_mut_slice()[iv..iv + j.nv()],
            );
        }
    }

    /// Renormalise all quaternions in `q`.
    pub fn normalize(&self, q: &mut DVector<f64>) {
        for b in &self.bodies {
            let j = &b.joint;
            j.kind
                .normalize(&mut q.as_mut_slice()[j.idx_q..j.idx_q + j.nq()]);
        }
    }

    /// A copy of the model with some frames moved (calibration): `updates` pairs a
    /// frame index with its new position in its body (m). The original is untouched,
    /// so a `Model` stays immutable once built.
    pub fn with_frame_positions(&self, updates: &[(usize, Vector3<f64>)]) -> Model {
        let mut m = self.clone();
        for &(f, p) in updates {
            m.frames[f].placement.trans = p;
        }
        m
    }

    /// A copy in which segment `body` is stretched by `factor` along the unit direction
    /// `axis` (body frame) about its origin — the segment-length calibration of a chain
    /// segment. The affine map `S = 1 + (factor − 1) axis axisᵀ` moves its centre of
    /// mass, its frames (markers, contacts, points) and its children's joint
    /// placements; the mass stays, and the inertia follows the stretched mass
    /// distribution exactly: with the second moment `Σ = ½ tr(I) 1 − I` about the
    /// centre of mass, `Σ' = S Σ S` and `I' = tr(Σ') 1 − Σ'`.
    pub fn with_stretched_segment(&self, body: usize, axis: &Vector3<f64>, factor: f64) -> Model {
        let u = axis.normalize();
        let st = nalgebra::Matrix3::identity() + (factor - 1.0) * u * u.transpose();
        let mut m = self.clone();
        let inertia = &mut m.bodies[body].inertia;
        inertia.com = st * inertia.com;
        let i = inertia.inertia_com;
        let sigma = nalgebra::Matrix3::identity() * (0.5 * i.trace()) - i;
        let sigma2 = st * sigma * st;
        inertia.inertia_com = nalgebra::Matrix3::identity() * sigma2.trace() - sigma2;
        for f in m.frames.iter_mut().filter(|f| f.body == body) {
            f.placement.trans = st * f.placement.trans;
        }
        for c in self.children(body) {
            m.bodies[*c].joint.placement.trans = st * m.bodies[*c].joint.placement.trans;
        }
        m
    }

    /// A copy with some joint placements translated (segment-length calibration):
    /// `updates` pairs a body index with its joint's new offset in the parent (m).
    pub fn with_joint_offsets(&self, updates: &[(usize, Vector3<f64>)]) -> Model {
        let mut m = self.clone();
        for &(b, t) in updates {
            m.bodies[b].joint.placement.trans = t;
        }
        m
    }
}
