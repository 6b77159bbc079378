//! Per-thread scratch space and results of the algorithms.

use nalgebra::{DMatrix, DVector, Matrix6, Vector3, Vector6};

use super::Model;
use crate::spatial::{Force, InertiaAtOrigin, Motion, Transform};

/// Work space and results for one [`Model`]; create one per thread.
///
/// All buffers are sized at creation, so algorithms never allocate per frame.
/// Field names say which frame a quantity is expressed in: `_local` is the body's
/// own frame, `_world` the lab frame.
#[derive(Debug, Clone)]
pub struct Data {
    /// Joint transform `X_J(q)` of each body (child in joint frame).
    pub joint_transform: Vec<Transform>,
    /// Placement of each body in its parent (`placement · X_J`).
    pub parent_m_body: Vec<Transform>,
    /// Placement of each body in the world.
    pub world_m_body: Vec<Transform>,
    /// Motion subspace columns of each body's joint, body frame.
    pub subspace: Vec<[Motion; 6]>,
    /// Body twists, body frame (m/s, rad/s).
    pub v_local: Vec<Motion>,
    /// Body spatial accelerations without gravity, body frame (m/s², rad/s²).
    pub a_local: Vec<Motion>,
    /// Body spatial accelerations including the gravity offset (RNEA internal).
    pub a_grav_local: Vec<Motion>,
    /// External wrenches on each body, body frame (filled by RNEA).
    pub f_ext_local: Vec<Force>,
    /// Joint wrench exerted by the parent on each body across its joint, body frame,
    /// moment about the joint centre (N, N·m). Filled by RNEA.
    pub f_joint_local: Vec<Force>,
    /// Generalised forces (RNEA output), size nv.
    pub tau: DVector<f64>,
    /// Nonlinear effects `h(q, v)` (Coriolis, centrifugal, gravity), size nv.
    pub nle: DVector<f64>,
    /// Joint-space mass matrix `M(q)` (CRBA output, full symmetric), nv × nv. Private so
    /// that its structural zeros (entries of two joints neither of which is the other's
    /// ancestor) stay zero: CRBA writes only the other entries. Read it through
    /// [`Data::mass_matrix`] or CRBA's return value.
    pub(crate) mass_matrix: DMatrix<f64>,
    /// Forward-dynamics accelerations (ABA output), size nv.
    pub ddq: DVector<f64>,
    /// Composite (subtree) inertias in body frames, about each body's origin (CRBA);
    /// [`InertiaAtOrigin::to_inertia`] gives the centre-of-mass form.
    pub composite: Vec<InertiaAtOrigin>,
    /// Articulated-body inertias (ABA).
    pub(crate) art_inertia: Vec<Matrix6<f64>>,
    /// Articulated bias forces (ABA).
    pub(crate) art_bias: Vec<Force>,
    /// Columns of `W = U D⁻¹` with `U = I^A S`, `D = Sᵀ U` (ABA), `[linear; angular]`.
    pub(crate) aba_w: Vec<[Vector6<f64>; 6]>,
    /// `D⁻¹ u` with `u = τ − Sᵀ p^A` (ABA).
    pub(crate) aba_dinv_u: Vec<[f64; 6]>,
    /// World-frame motion-subspace columns, `[linear; angular]` at the world origin,
    /// 6 × nv (filled by `compute_joint_jacobians`).
    pub jacobian_world: DMatrix<f64>,
    /// Scratch: an all-zero velocity-sized vector (never modified).
    pub(crate) zero_v: DVector<f64>,
    /// Scratch: bodies whose world placement RNEA must update.
    pub(crate) world_needed: Vec<bool>,
    /// Subtree mass of each body (kg).
    pub subtree_mass: Vec<f64>,
    /// Subtree centre of mass of each body, world frame (m).
    pub subtree_com_world: Vec<Vector3<f64>>,
    /// Whole-body centre of mass, world frame (m).
    pub com_world: Vector3<f64>,
    /// Whole-body centre-of-mass velocity, world frame (m/s).
    pub com_velocity_world: Vector3<f64>,
    /// Whole-body centre-of-mass acceleration, world frame (m/s²).
    pub com_acceleration_world: Vector3<f64>,
}

impl Data {
    /// The joint-space mass matrix of the last [`crba`](crate::dynamics::crba) call.
    pub fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.mass_matrix
    }

    /// Allocate all buffers for `model`.
    pub fn new(model: &Model) -> Self {
        let nb = model.nbodies();
        let nv = model.nv();
        // The subspaces of free, spherical, revolute and fixed joints do not depend on q:
        // written once here, so that algorithms which skip them (RNEA, CRBA, ABA) leave
        // valid columns for their readers.
        let mut subspace = vec![[Motion::ZERO; 6]; nb];
        let mut q0 = [0.0; 7];
        for (s, b) in subspace.iter_mut().zip(model.bodies()) {
            let nq = b.joint.kind.nq();
            b.joint.kind.neutral(&mut q0[..nq]);
            b.joint.kind.subspace(&q0[..nq], s);
        }
        Data {
            joint_transform: vec![Transform::IDENTITY; nb],
            parent_m_body: vec![Transform::IDENTITY; nb],
            world_m_body: vec![Transform::IDENTITY; nb],
            subspace,
            v_local: vec![Motion::ZERO; nb],
            a_local: vec![Motion::ZERO; nb],
            a_grav_local: vec![Motion::ZERO; nb],
            f_ext_local: vec![Force::ZERO; nb],
            f_joint_local: vec![Force::ZERO; nb],
            tau: DVector::zeros(nv),
            nle: DVector::zeros(nv),
            mass_matrix: DMatrix::zeros(nv, nv),
            ddq: DVector::zeros(nv),
            composite: vec![InertiaAtOrigin::ZERO; nb],
            art_inertia: vec![Matrix6::zeros(); nb],
            art_bias: vec![Force::ZERO; nb],
            aba_w: vec![[Vector6::zeros(); 6]; nb],
            aba_dinv_u: vec![[0.0; 6]; nb],
            jacobian_world: DMatrix::zeros(6, nv),
            zero_v: DVector::zeros(nv),
            world_needed: vec![false; nb],
            subtree_mass: vec![0.0; nb],
            subtree_com_world: vec![Vector3::zeros(); nb],
            com_world: Vector3::zeros(),
            com_velocity_world: Vector3::zeros(),
            com_acceleration_world: Vector3::zeros(),
        }
    }
}
