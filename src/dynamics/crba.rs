//! Composite-rigid-body algorithm: the joint-space mass matrix.
//!
//! Tour: one forward sweep computes the parent placements (no world placements, no
//! constant motion subspaces); one backward sweep, per body `i`, forms
//! `F = I^c_i S_i` for its joint, writes the diagonal block `S_iᵀ F`, carries `F` up
//! the chain with the force transforms `ᵖX_j*` writing `S_pᵀ F` for each ancestor
//! `p` (and its transpose), and adds `ᵖX_i I^c_i` to the parent's composite inertia.
//! Composite inertias are kept about each body's origin ([`InertiaAtOrigin`]: sums
//! are additions, a change of frame needs no division); the joint kinds with a
//! constant subspace (free, spherical, revolute) take `F` and `S_pᵀ F` straight from
//! those fields — a spherical joint's `F` is `[−[h]×; I_o]`, its diagonal block `I_o`.
//! The loops run over a compile-time column count (1, 2, 3 or 6).

use nalgebra::{DMatrix, DVector};

use crate::kinematics::placements_only_step;
use crate::model::{Data, JointKind, Model};
use nalgebra::Matrix3;

use crate::spatial::{Force, InertiaAtOrigin, Motion, mat3_mul_cols};

/// Joint-space mass matrix `M(q)` (full symmetric, nv × nv), stored in
/// `data.mass_matrix`. Also leaves subtree inertias in `data.composite` (body frames, about
/// the body origins)
/// and the parent placements in `data.parent_m_body`; world placements
/// (`data.world_m_body`) are not updated — run forward kinematics if you need them.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &DVector<f64>) -> &'d DMatrix<f64> {
    assert_eq!(q.len(), model.nq(), "q has the wrong length");
    let qs = q.as_slice();
    let nb = model.nbodies();
    for i in 0..nb {
        placements_only_step(model, data, i, qs, false);
        data.composite[i] = InertiaAtOrigin::from_inertia(&model.bodies[i].inertia);
    }
    // Only the entries of a joint and its ancestors are written; the rest are
    // structural zeros from `Data::new` (the field is private to keep them so).
    for i in (0..nb).rev() {
        match model.bodies[i].joint.nv() {
            1 => joint_columns::<1>(model, data, i),
            2 => joint_columns::<2>(model, data, i),
            3 if model.bodies[i].joint.kind == JointKind::Spherical => {
                // Also adds the composite inertia to the parent's.
                spherical_columns(model, data, i);
                continue;
            }
            3 => joint_columns::<3>(model, data, i),
            6 => joint_columns::<6>(model, data, i),
            _ => {}
        }
        if let Some(p) = model.bodies[i].parent {
            let c = data.composite[i].transformed(&data.parent_m_body[i]);
            data.composite[p] += c;
        }
    }
    &data.mass_matrix
}

/// The `N` columns of `M` belonging to body `i`'s joint (its diagonal block and the
/// blocks of all its ancestors, mirrored into the rows).
#[inline(always)]
fn joint_columns<const N: usize>(model: &Model, data: &mut Data, i: usize) {
    let n = model.nv();
    let ji = &model.bodies[i].joint;
    let c0 = ji.idx_v;
    let mut f = [Force::ZERO; 6];
    subspace_forces::<N>(&ji.kind, &data.subspace[i], &data.composite[i], &mut f);
    // `left` holds the columns of the ancestors' joints (indices below c0), `own` the
    // N columns of this joint.
    let (left, right) = data.mass_matrix.as_mut_slice().split_at_mut(c0 * n);
    let mut rest = right;
    let mut own: [&mut [f64]; N] = std::array::from_fn(|_| {
        let (col, tail) = std::mem::take(&mut rest).split_at_mut(n);
        rest = tail;
        col
    });
    // blk[k][l] = s_lᵀ f_k: column k of the block, row l.
    let mut blk = [[0.0; 6]; 6];
    project_block::<N>(&ji.kind, &data.subspace[i], &f, &mut blk);
    for (col, bk) in own.iter_mut().zip(&blk) {
        col[c0..c0 + N].copy_from_slice(&bk[..N]);
    }
    // Walk up the tree carrying the columns of this joint.
    let mut j = i;
    while let Some(p) = model.bodies[j].parent {
        let x = &data.parent_m_body[j];
        for fk in f.iter_mut().take(N) {
            *fk = x.act_force(fk);
        }
        let jp = &model.bodies[p].joint;
        let r = jp.idx_v;
        match &jp.kind {
            // S_pᵀ f = n: written straight from the moments.
            JointKind::Spherical => {
                for (col, fk) in own.iter_mut().zip(&f) {
                    col[r..r + 3].copy_from_slice(fk.n.as_slice());
                }
                for l in 0..3 {
                    let dst = &mut left[(r + l) * n + c0..][..N];
                    for (d, fk) in dst.iter_mut().zip(&f) {
                        *d = fk.n[l];
                    }
                }
            }
            JointKind::Free => {
                for (col, fk) in own.iter_mut().zip(&f) {
                    col[r..r + 3].copy_from_slice(fk.f.as_slice());
                    col[r + 3..r + 6].copy_from_slice(fk.n.as_slice());
                }
                for l in 0..3 {
                    let dst = &mut left[(r + l) * n + c0..][..N];
                    for (d, fk) in dst.iter_mut().zip(&f) {
                        *d = fk.f[l];
                    }
                    let dst = &mut left[(r + 3 + l) * n + c0..][..N];
                    for (d, fk) in dst.iter_mut().zip(&f) {
                        *d = fk.n[l];
                    }
                }
            }
            kind => {
                project_block::<N>(kind, &data.subspace[p], &f, &mut blk);
                match jp.nv() {
                    1 => write_block::<N, 1>(&mut own, left, n, r, c0, &blk),
                    2 => write_block::<N, 2>(&mut own, left, n, r, c0, &blk),
                    3 => write_block::<N, 3>(&mut own, left, n, r, c0, &blk),
                    6 => write_block::<N, 6>(&mut own, left, n, r, c0, &blk),
                    _ => {}
                }
            }
        }
        j = p;
    }
}

/// [`joint_columns`] for a spherical joint, with `F = [F_f; F_n] = [−[h]×; I_o]` kept
/// as two 3 × 3 matrices: `F_f ← R F_f`, `F_n ← R F_n + [t]× F_f` per level. At the
/// first level `R I_o` also starts the composite inertia's change of frame, and the
/// result is added to the parent's composite inertia here.
#[inline(always)]
fn spherical_columns(model: &Model, data: &mut Data, i: usize) {
    let n = model.nv();
    let c0 = model.bodies[i].joint.idx_v;
    let c = &data.composite[i];
    let mut ff = Matrix3::zeros();
    let mut fm = c.rot_origin;
    let (left, right) = data.mass_matrix.as_mut_slice().split_at_mut(c0 * n);
    let (c0_col, rest) = right.split_at_mut(n);
    let (c1_col, rest) = rest.split_at_mut(n);
    let c2_col = &mut rest[..n];
    let mut own = [c0_col, c1_col, c2_col];
    for (k, col) in own.iter_mut().enumerate() {
        col[c0..c0 + 3].copy_from_slice(fm.column(k).as_slice());
    }
    let mut j = i;
    while let Some(p) = model.bodies[j].parent {
        let x = &data.parent_m_body[j];
        let rm = mat3_mul_cols(&x.rot, &fm);
        if j == i {
            // First level: R F_f = R(−[h]×) has columns (R e_k) × (R h), and
            // R F_n = R I_o also starts the composite inertia's change of frame.
            let hr = x.rot * data.composite[i].first_moment;
            ff = Matrix3::from_columns(&[
                x.rot.column(0).cross(&hr),
                x.rot.column(1).cross(&hr),
                x.rot.column(2).cross(&hr),
            ]);
            let c = data.composite[i].transformed_with(x, &rm);
            data.composite[p] += c;
        } else {
            ff = mat3_mul_cols(&x.rot, &ff);
        }
        let t = &x.trans;
        fm = Matrix3::from_columns(&[
            rm.column(0) + t.cross(&ff.column(0)),
            rm.column(1) + t.cross(&ff.column(1)),
            rm.column(2) + t.cross(&ff.column(2)),
        ]);
        let jp = &model.bodies[p].joint;
        let r = jp.idx_v;
        match &jp.kind {
            JointKind::Spherical => {
                for (k, col) in own.iter_mut().enumerate() {
                    col[r..r + 3].copy_from_slice(fm.column(k).as_slice());
                }
                for l in 0..3 {
                    let dst = &mut left[(r + l) * n + c0..][..3];
                    dst.copy_from_slice(&[fm[(l, 0)], fm[(l, 1)], fm[(l, 2)]]);
                }
            }
            JointKind::Free => {
                for (k, col) in own.iter_mut().enumerate() {
                    col[r..r + 3].copy_from_slice(ff.column(k).as_slice());
                    col[r + 3..r + 6].copy_from_slice(fm.column(k).as_slice());
                }
                for l in 0..3 {
                    let dst = &mut left[(r + l) * n + c0..][..3];
                    dst.copy_from_slice(&[ff[(l, 0)], ff[(l, 1)], ff[(l, 2)]]);
                    let dst = &mut left[(r + 3 + l) * n + c0..][..3];
                    dst.copy_from_slice(&[fm[(l, 0)], fm[(l, 1)], fm[(l, 2)]]);
                }
            }
            kind => {
                let f: [Force; 6] = std::array::from_fn(|k| {
                    if k < 3 {
                        Force::new(ff.column(k).into_owned(), fm.column(k).into_owned())
                    } else {
                        Force::ZERO
                    }
                });
                let mut blk = [[0.0; 6]; 6];
                project_block::<3>(kind, &data.subspace[p], &f, &mut blk);
                match jp.nv() {
                    1 => write_block::<3, 1>(&mut own, left, n, r, c0, &blk),
                    2 => write_block::<3, 2>(&mut own, left, n, r, c0, &blk),
                    3 => write_block::<3, 3>(&mut own, left, n, r, c0, &blk),
                    6 => write_block::<3, 6>(&mut own, left, n, r, c0, &blk),
                    _ => {}
                }
            }
        }
        j = p;
    }
}

/// The `NP × N` block `blk` at rows `r..` of this joint's columns `own` and its
/// mirror at rows `c..` of the ancestor columns `r..` in `left` (column-major,
/// leading dimension `n`), both written as contiguous column pieces.
#[inline(always)]
fn write_block<const N: usize, const NP: usize>(
    own: &mut [&mut [f64]; N],
    left: &mut [f64],
    n: usize,
    r: usize,
    c: usize,
    blk: &[[f64; 6]; 6],
) {
    for (col, bk) in own.iter_mut().zip(blk) {
        col[r..r + NP].copy_from_slice(&bk[..NP]);
    }
    for l in 0..NP {
        let dst = &mut left[(r + l) * n + c..][..N];
        for (d, bk) in dst.iter_mut().zip(blk) {
            *d = bk[l];
        }
    }
}

/// `blk[k][l] = s_lᵀ f_k` for the columns `s_l` of a joint's subspace and the `N`
/// forces `f_k`; the constant subspaces read the force fields directly.
#[inline(always)]
fn project_block<const N: usize>(
    kind: &JointKind,
    s: &[Motion; 6],
    f: &[Force; 6],
    blk: &mut [[f64; 6]; 6],
) {
    match kind {
        JointKind::Spherical => {
            for (b, fk) in blk.iter_mut().zip(f).take(N) {
                b[..3].copy_from_slice(fk.n.as_slice());
            }
        }
        JointKind::Free => {
            for (b, fk) in blk.iter_mut().zip(f).take(N) {
                b[..3].copy_from_slice(fk.f.as_slice());
                b[3..].copy_from_slice(fk.n.as_slice());
            }
        }
        JointKind::Revolute { axis } => {
            for (b, fk) in blk.iter_mut().zip(f).take(N) {
                b[0] = axis.dot(&fk.n);
            }
        }
        _ => {
            for (b, fk) in blk.iter_mut().zip(f).take(N) {
                for (bl, sl) in b.iter_mut().zip(s).take(kind.nv()) {
                    *bl = sl.dot(fk);
                }
            }
        }
    }
}

/// `F = I S` for the first `N` subspace columns of a joint, `I` about the body origin.
#[inline(always)]
fn subspace_forces<const N: usize>(
    kind: &JointKind,
    s: &[Motion; 6],
    c: &InertiaAtOrigin,
    out: &mut [Force; 6],
) {
    let h = &c.first_moment;
    let io = &c.rot_origin;
    // A rotation about e_k: f = e_k × h, n = I_o e_k.
    let ang = |k: usize| {
        let f = match k {
            0 => nalgebra::Vector3::new(0.0, -h.z, h.y),
            1 => nalgebra::Vector3::new(h.z, 0.0, -h.x),
            _ => nalgebra::Vector3::new(-h.y, h.x, 0.0),
        };
        Force::new(f, io.column(k).into_owned())
    };
    match kind {
        JointKind::Spherical => {
            for (k, o) in out.iter_mut().enumerate().take(3) {
                *o = ang(k);
            }
        }
        JointKind::Free => {
            // A translation along e_k: f = m e_k, n = h × e_k.
            for k in 0..3 {
                let a = ang(k);
                let mut f = nalgebra::Vector3::zeros();
                f[k] = c.mass;
                out[k] = Force::new(f, -a.f);
                out[3 + k] = a;
            }
        }
        JointKind::Revolute { axis } => {
            let a = axis.into_inner();
            out[0] = Force::new(a.cross(h), io * a);
        }
        _ => {
            for (o, sk) in out.iter_mut().zip(s).take(N) {
                *o = c.mul_motion(sk);
            }
        }
    }
}
