//! Articulated-body algorithm: forward dynamics.
//!
//! Tour: pass 1 (forward) computes placements, twists, velocity-product
//! accelerations and rigid bias forces; pass 2 (backward) forms articulated inertias
//! and biases — a closed-form step for spherical joints ([`spherical_step`]: the
//! parent receives only a linear 3 × 3 block), a Cholesky solve for a free root
//! ([`free_root_step`]) and the general `U, D, W` step for the other joints; pass 3
//! (forward) gives `q̈` and the body accelerations. `docs/methods/dynamics.md` has
//! the formulas.

use nalgebra::{DVector, Matrix2, Matrix3, Matrix6, Vector3, Vector6};

use crate::kinematics::{joint_velocity, placements_only_step};
use crate::model::{Data, JointKind, Model};
use crate::spatial::{Force, Inertia, InertiaAtOrigin, Motion, mat3_mul, rotate_symmetric, skew};

use super::ExternalWrench;

/// Forward dynamics: accelerations `q̈` (tangent space) produced by generalised forces
/// `tau` at state `q, v` under gravity and the external wrenches `ext`.
///
/// Returns `data.ddq`; body accelerations (without gravity) are left in `data.a_local`.
pub fn aba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    tau: &DVector<f64>,
    ext: &[ExternalWrench],
) -> &'d DVector<f64> {
    aba_with_gravity(model, data, q, v, tau, ext, &model.gravity)
}

/// [`aba`] under the gravity `gravity_world` (m/s², world frame) instead of the model's.
///
/// A simulation whose world frame is a translating, accelerating vehicle floor passes
/// the apparent gravity `g − a_floor` here: in a frame translating with acceleration
/// `a_floor` every body feels the extra uniform field `−a_floor`.
pub fn aba_with_gravity<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    tau: &DVector<f64>,
    ext: &[ExternalWrench],
    gravity_world: &Vector3<f64>,
) -> &'d DVector<f64> {
    assert_eq!(q.len(), model.nq(), "q has the wrong length");
    assert_eq!(v.len(), model.nv(), "v has the wrong length");
    assert_eq!(tau.len(), model.nv(), "tau has the wrong length");
    let (qs, vs, ts) = (q.as_slice(), v.as_slice(), tau.as_slice());
    let nb = model.nbodies();
    // Pass 1: kinematics, velocity-product accelerations and bias forces.
    for i in 0..nb {
        placements_only_step(model, data, i, qs, true);
        let b = &model.bodies[i];
        let j = &b.joint;
        let vj = joint_velocity(model, data, i, vs);
        let cj = j.kind.bias(
            &qs[j.idx_q..j.idx_q + j.nq()],
            &vs[j.idx_v..j.idx_v + j.nv()],
        );
        let vi = match b.parent {
            Some(p) => data.parent_m_body[i].inv_act_motion(&data.v_local[p]) + vj,
            None => vj,
        };
        data.v_local[i] = vi;
        // c_i stored temporarily in a_local.
        data.a_local[i] = cj + vi.cross(&vj);
        // A spherical leaf's articulated inertia is its rigid one: its step reads the
        // body inertia directly (`spherical_step`), the 6 × 6 form is not built.
        if !(model.children[i].is_empty() && j.kind == JointKind::Spherical && b.parent.is_some()) {
            data.art_inertia[i] = InertiaAtOrigin::from_inertia(&b.inertia).to_matrix();
        }
        data.art_bias[i] = vi.cross_force(&b.inertia.mul_motion(&vi));
        data.f_ext_local[i] = Force::ZERO;
    }
    for e in ext {
        let fl = data.world_m_body[e.body].inv_act_force(&e.wrench_world);
        data.f_ext_local[e.body] += fl;
        data.art_bias[e.body] -= fl;
    }
    // Pass 2: articulated inertias, backward.
    for i in (0..nb).rev() {
        let b = &model.bodies[i];
        let j = &b.joint;
        let nv = j.nv();
        match (&j.kind, b.parent) {
            (JointKind::Spherical, Some(p)) => {
                let t = Vector3::new(ts[j.idx_v], ts[j.idx_v + 1], ts[j.idx_v + 2]);
                let leaf = model.children[i].is_empty().then_some(&b.inertia);
                spherical_step(data, i, p, t, leaf);
                continue;
            }
            (JointKind::Free, None) => {
                free_root_step(data, i, &ts[j.idx_v..j.idx_v + 6]);
                continue;
            }
            _ => {}
        }
        let ia = data.art_inertia[i];
        let pa = data.art_bias[i].to_vector();
        // U = I^A S (columns), D = Sᵀ U, u = τ − Sᵀ p^A.
        let mut u = [Vector6::zeros(); 6];
        subspace_columns(&j.kind, &data.subspace[i], &ia, &mut u);
        let mut d = Matrix6::zeros();
        let mut uvec = [0.0; 6];
        for k in 0..nv {
            for l in k..nv {
                let dkl = project(&j.kind, &data.subspace[i], k, &u[l]);
                d[(k, l)] = dkl;
                d[(l, k)] = dkl;
            }
            uvec[k] = ts[j.idx_v + k] - project(&j.kind, &data.subspace[i], k, &pa);
        }
        let dinv = invert_block(&d, nv);
        // W = U D⁻¹ and D⁻¹ u, kept for the forward pass.
        let mut w = [Vector6::zeros(); 6];
        let mut dinv_u = [0.0; 6];
        for k in 0..nv {
            for l in 0..nv {
                w[k] += u[l] * dinv[(l, k)];
                dinv_u[k] += dinv[(k, l)] * uvec[l];
            }
        }
        data.aba_w[i] = w;
        data.aba_dinv_u[i] = dinv_u;
        if let Some(p) = b.parent {
            // Ia = IA − W Uᵀ (symmetric) ; pa = pA + Ia c + W u.
            let mut ia_red = ia;
            for c in 0..6 {
                for r in c..6 {
                    let mut x = 0.0;
                    for k in 0..nv {
                        x += w[k][r] * u[k][c];
                    }
                    ia_red[(r, c)] -= x;
                    if r != c {
                        ia_red[(c, r)] = ia_red[(r, c)];
                    }
                }
            }
            let mut pa_red = pa + ia_red * data.a_local[i].to_vector();
            for k in 0..nv {
                pa_red += w[k] * uvec[k];
            }
            data.art_inertia[p] += data.parent_m_body[i].act_inertia_matrix(&ia_red);
            let pa_parent = data.parent_m_body[i].act_force(&Force::from_vector(&pa_red));
            data.art_bias[p] += pa_parent;
        }
    }
    // Pass 3: accelerations, forward: q̈ = D⁻¹ u − Wᵀ a′ with a′ the parent's
    // acceleration carried over plus c. The accelerations with the gravity offset go
    // to `a_grav_local` (the children read them), the true ones to `a_local`.
    let a_world = Motion::new(-gravity_world, Vector3::zeros());
    for i in 0..nb {
        let b = &model.bodies[i];
        let j = &b.joint;
        let a_parent = match b.parent {
            Some(p) => data.a_grav_local[p],
            None => a_world,
        };
        let ap = data.parent_m_body[i].inv_act_motion(&a_parent) + data.a_local[i];
        let d = &data.aba_dinv_u[i];
        let ai = match (&j.kind, b.parent) {
            (JointKind::Spherical, Some(_)) => {
                // W = [K; 1]: q̈ = D⁻¹u − Kᵀ a′_lin − a′_ang, so ω̇ = a′_ang + q̈ = D⁻¹u − Kᵀ a′_lin.
                let w = &data.aba_w[i];
                let l = &ap.lin;
                let mut ang = Vector3::zeros();
                for (k, wk) in w.iter().enumerate().take(3) {
                    ang[k] = d[k] - (wk[0] * l.x + wk[1] * l.y + wk[2] * l.z);
                    data.ddq[j.idx_v + k] = ang[k] - ap.ang[k];
                }
                Motion::new(ap.lin, ang)
            }
            (JointKind::Free, None) => {
                // W = 1: the body acceleration is D⁻¹u itself and q̈ = D⁻¹u − a′.
                let x = Motion::new(
                    Vector3::new(d[0], d[1], d[2]),
                    Vector3::new(d[3], d[4], d[5]),
                );
                let qdd = x - ap;
                data.ddq.as_mut_slice()[j.idx_v..j.idx_v + 6]
                    .copy_from_slice(qdd.to_vector().as_slice());
                x
            }
            _ => {
                let apv = ap.to_vector();
                let mut qdd = [0.0; 6];
                for (k, q) in qdd.iter_mut().enumerate().take(j.nv()) {
                    *q = d[k] - data.aba_w[i][k].dot(&apv);
                    data.ddq[j.idx_v + k] = *q;
                }
                ap + match j.kind.constant_subspace_motion(&qdd) {
                    Some(m) => m,
                    None => {
                        let mut m = Motion::ZERO;
                        for (k, &q) in qdd.iter().enumerate().take(j.nv()) {
                            m += data.subspace[i][k] * q;
                        }
                        m
                    }
                }
            }
        };
        data.a_grav_local[i] = ai;
        // Remove the gravity offset: the world's −g seen in the body frame.
        let g_lin = data.world_m_body[i].rot.tr_mul(&a_world.lin);
        data.a_local[i] = Motion::new(ai.lin - g_lin, ai.ang);
    }
    &data.ddq
}

/// Pass 2 for a spherical joint (a rotation about the body origin, `S = [0; 1]`).
///
/// With `I^A = [[M, Hᵀ], [H, J]]` the general step collapses: `U = [Hᵀ; J]`, `D = J`,
/// `W = U D⁻¹ = [K; 1]` with `K = Hᵀ J⁻¹`, and the inertia passed to the parent has
/// only a linear block, `I^a = [[M − K H, 0], [0, 0]]` (a ball joint transmits no
/// rotational inertia); the bias passed on is `p^a = [p_f + (M − K H) c_lin + K u; τ]`
/// (all the moment crosses the joint as the joint torque). In the parent, the block
/// `Mr` rotates to `M_a = R Mr Rᵀ` and shifts to `H_a = [t]× M_a`, `J_a = [t]× H_aᵀ`
/// (column by column as cross products; `M_a` and `J_a` on their upper triangles).
/// Only `K` is kept (in the first three rows of `aba_w`) for the forward pass. A leaf
/// (`leaf` = its rigid inertia) takes `M = m 1`, `H = [h]×`, `J = I_o` directly.
#[inline(always)]
fn spherical_step(data: &mut Data, i: usize, p: usize, tau: Vector3<f64>, leaf: Option<&Inertia>) {
    let (m, h, jm) = match leaf {
        // I^A = I: M = m 1, H = [h]×, J = I_o.
        Some(rigid) => {
            let c = InertiaAtOrigin::from_inertia(rigid);
            (
                Matrix3::from_diagonal_element(c.mass),
                skew(&c.first_moment),
                c.rot_origin,
            )
        }
        None => {
            let ia = &data.art_inertia[i].data.0;
            (
                Matrix3::from_fn(|r, c| ia[c][r]),
                Matrix3::from_fn(|r, c| ia[c][3 + r]),
                Matrix3::from_fn(|r, c| ia[3 + c][3 + r]),
            )
        }
    };
    let jinv = jm.try_inverse().unwrap_or_else(Matrix3::zeros);
    let pf = data.art_bias[i].f;
    let pn = data.art_bias[i].n;
    let u = tau - pn;
    let k = mat3_mul(&h.transpose(), &jinv);
    let mr = m - mat3_mul(&k, &h);
    let dinv_u = jinv * u;
    let w = &mut data.aba_w[i];
    for (wc, kc) in w.iter_mut().zip(&k.data.0) {
        wc.fixed_rows_mut::<3>(0).copy_from_slice(kc);
    }
    data.aba_dinv_u[i][..3].copy_from_slice(dinv_u.as_slice());
    let c_lin = data.a_local[i].lin;
    let pa_red = Force {
        f: pf + mr * c_lin + k * u,
        n: tau,
    };
    let x = &data.parent_m_body[i];
    let m_a = rotate_symmetric(&x.rot, &mr);
    let t = &x.trans;
    // H_a = [t]× M_a, column by column; J_a = [t]× H_aᵀ (column c: t × row c of H_a).
    let h_a = Matrix3::from_columns(&[
        t.cross(&m_a.column(0)),
        t.cross(&m_a.column(1)),
        t.cross(&m_a.column(2)),
    ]);
    let pa_parent = x.act_force(&pa_red);
    let ip = &mut data.art_inertia[p].data.0;
    let (ma, ha) = (&m_a.data.0, &h_a.data.0);
    for c in 0..3 {
        let jc = t.cross(&h_a.row(c).transpose());
        for r in 0..3 {
            ip[c][r] += ma[c][r];
            ip[c][3 + r] += ha[c][r];
            ip[3 + r][c] += ha[c][r];
            ip[3 + c][3 + r] += jc[r];
        }
    }
    data.art_bias[p] += pa_parent;
}

/// Pass 2 for a free root (`S = 1`): `D = I^A`, `u = τ − p^A`. Only `D⁻¹ u` is kept
/// (solved by Cholesky; `W = 1` needs no storage): it is the root's acceleration, and
/// `q̈ = D⁻¹ u − a′` in the forward pass. A singular `I^A` gives zero.
#[inline(always)]
fn free_root_step(data: &mut Data, i: usize, tau: &[f64]) {
    let ia = data.art_inertia[i];
    let pa = data.art_bias[i].to_vector();
    let u = Vector6::from_column_slice(tau) - pa;
    let x = match ia.cholesky() {
        Some(ch) => ch.solve(&u),
        None => ia.lu().solve(&u).unwrap_or_else(Vector6::zeros),
    };
    data.aba_dinv_u[i].copy_from_slice(x.as_slice());
}

/// The columns `I^A s_k` of `U = I^A S`, through the constant subspaces of the common
/// joints (a spherical joint's `U` is the angular half of `I^A`).
#[inline(always)]
fn subspace_columns(
    kind: &JointKind,
    s: &[Motion; 6],
    ia: &Matrix6<f64>,
    out: &mut [Vector6<f64>; 6],
) {
    match kind {
        JointKind::Free => {
            for (k, o) in out.iter_mut().enumerate() {
                *o = ia.column(k).into_owned();
            }
        }
        JointKind::Spherical => {
            for (k, o) in out.iter_mut().enumerate().take(3) {
                *o = ia.column(3 + k).into_owned();
            }
        }
        JointKind::Revolute { axis } => {
            out[0] = ia.fixed_view::<6, 3>(0, 3) * axis.into_inner();
        }
        _ => {
            for k in 0..kind.nv() {
                out[k] = ia * s[k].to_vector();
            }
        }
    }
}

/// `s_kᵀ f` for a force 6-vector `f` (`[force; moment]`).
#[inline(always)]
fn project(kind: &JointKind, s: &[Motion; 6], k: usize, f: &Vector6<f64>) -> f64 {
    match kind {
        JointKind::Free => f[k],
        JointKind::Spherical => f[3 + k],
        JointKind::Revolute { axis } => axis.x * f[3] + axis.y * f[4] + axis.z * f[5],
        _ => s[k].to_vector().dot(f),
    }
}

/// Inverse of the top-left `n × n` block of `d` (n ∈ {0, 1, 2, 3, 6}), returned in the
/// top-left block of a 6 × 6 matrix.
fn invert_block(d: &Matrix6<f64>, n: usize) -> Matrix6<f64> {
    let mut out = Matrix6::zeros();
    match n {
        0 => {}
        1 => out[(0, 0)] = 1.0 / d[(0, 0)],
        2 => {
            let m: Matrix2<f64> = d.fixed_view::<2, 2>(0, 0).into_owned();
            let inv = m.try_inverse().unwrap_or_else(Matrix2::zeros);
            out.fixed_view_mut::<2, 2>(0, 0).copy_from(&inv);
        }
        3 => {
            let m: Matrix3<f64> = d.fixed_view::<3, 3>(0, 0).into_owned();
            let inv = m.try_inverse().unwrap_or_else(Matrix3::zeros);
            out.fixed_view_mut::<3, 3>(0, 0).copy_from(&inv);
        }
        6 => out = d.try_inverse().unwrap_or_else(Matrix6::zeros),
        _ => unreachable!("joints have 0, 1, 2, 3 or 6 degrees of freedom"),
    }
    out
}
