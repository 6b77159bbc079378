//! Composite-rigid-body algorithm: the joint-space mass matrix.

use nalgebra::{DMatrix, DVector};

use crate::kinematics::placements_step;
use crate::model::{Data, Model};
use crate::spatial::Force;

/// Joint-space mass matrix `M(q)` (full symmetric, nv × nv), stored in
/// `data.mass_matrix`. Also leaves subtree inertias in `data.composite`.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &DVector<f64>) -> &'d DMatrix<f64> {
    assert_eq!(q.len(), model.nq(), "q has the wrong length");
    let qs = q.as_slice();
    let nb = model.nbodies();
    for i in 0..nb {
        placements_step(model, data, i, qs);
        data.composite[i] = model.bodies[i].inertia;
    }
    // Only the entries of a joint and its ancestors are written; the rest are
    // structural zeros from `Data::new` (the field is private to keep them so). Zeroing
    // the whole 42 × 42 matrix and its bounds-checked (r, c) index were 60 % of the
    // instructions (callgrind); the writes below index the column-major slice.
    let n = model.nv();
    let mut col = [0.0; 6];
    for i in (0..nb).rev() {
        let ji = &model.bodies[i].joint;
        let mut f = [Force::ZERO; 6];
        for k in 0..ji.nv() {
            f[k] = data.composite[i].mul_motion(&data.subspace[i][k]);
            project(model, data, i, &f[k], &mut col);
            let m = data.mass_matrix.as_mut_slice();
            let c0 = (ji.idx_v + k) * n + ji.idx_v;
            m[c0..c0 + ji.nv()].copy_from_slice(&col[..ji.nv()]);
        }
        // Walk up the tree carrying the columns of this joint.
        let mut j = i;
        while let Some(p) = model.bodies[j].parent {
            let jp = &model.bodies[p].joint;
            for fk in f.iter_mut().take(ji.nv()) {
                *fk = data.parent_m_body[j].act_force(fk);
            }
            for k in 0..ji.nv() {
                project(model, data, p, &f[k], &mut col);
                let m = data.mass_matrix.as_mut_slice();
                let (r, c) = (jp.idx_v, ji.idx_v + k);
                m[c * n + r..c * n + r + jp.nv()].copy_from_slice(&col[..jp.nv()]);
                for (l, &x) in col.iter().enumerate().take(jp.nv()) {
                    m[(r + l) * n + c] = x;
                }
            }
            j = p;
        }
        if let Some(p) = model.bodies[i].parent {
            let c = data.composite[i].transformed(&data.parent_m_body[i]);
            data.composite[p] = data.composite[p].add(&c);
        }
    }
    &data.mass_matrix
}

/// `S_iᵀ f` into `out`, through the constant-subspace fast path when possible.
#[inline(always)]
fn project(model: &Model, data: &Data, i: usize, f: &Force, out: &mut [f64; 6]) {
    let j = &model.bodies[i].joint;
    if !j.kind.constant_subspace_project(f, out) {
        for (l, o) in out.iter_mut().enumerate().take(j.nv()) {
            *o = data.subspace[i][l].dot(f);
        }
    }
}
