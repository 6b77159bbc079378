//! Consistency identities on random states of random trees with every joint kind,
//! and of every built-in model:
//! RNEA = M·q̈ + h, ABA∘RNEA = identity, Jacobians and FK accelerations vs central
//! finite differences, COM from FK = COM from subtree sums, integrate/difference.

use crate::rng::StdRng;
use biodyn::dynamics::{ExternalWrench, aba, center_of_mass, crba, nonlinear_effects, rnea};
use biodyn::kinematics::{
    compute_joint_jacobians, forward_kinematics, forward_kinematics_va, frame_jacobian_world,
    frame_placement_world,
};
use biodyn::model::{Data, FrameKind, JointKind, Model, ModelBuilder};
use biodyn::spatial::{Force, Inertia, Transform};
use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Unit, Vector3};

pub fn rand_vec3(rng: &mut StdRng, s: f64) -> Vector3<f64> {
    Vector3::new(
        rng.random_range(-s..s),
        rng.random_range(-s..s),
        rng.random_range(-s..s),
    )
}

fn rand_rot(rng: &mut StdRng) -> Matrix3<f64> {
    *Rotation3::from_scaled_axis(rand_vec3(rng, 2.0)).matrix()
}

fn rand_inertia(rng: &mut StdRng) -> Inertia {
    let r = rand_rot(rng);
    let d: Vector3<f64> = Vector3::new(
        rng.random_range(0.01..0.2),
        rng.random_range(0.01..0.2),
        0.0,
    );
    let d = Vector3::new(
        d.x,
        d.y,
        rng.random_range((d.x - d.y).abs() + 0.005..d.x + d.y),
    );
    Inertia::new(
        rng.random_range(0.5..10.0),
        rand_vec3(rng, 0.3),
        r * Matrix3::from_diagonal(&d) * r.transpose(),
    )
}

/// A random tree using every joint kind, with markers on every body.
pub fn random_model(seed: u64) -> Model {
    let mut rng = StdRng::seed_from_u64(seed);
    let kinds = [
        JointKind::Spherical,
        JointKind::Revolute {
            axis: Unit::new_normalize(rand_vec3(&mut rng, 1.0)),
        },
        JointKind::Universal {
            axis1: Unit::new_normalize(rand_vec3(&mut rng, 1.0)),
            axis2: Unit::new_normalize(rand_vec3(&mut rng, 1.0)),
        },
        JointKind::Planar,
        JointKind::Fixed,
        JointKind::Spherical,
        JointKind::Revolute {
            axis: Unit::new_normalize(rand_vec3(&mut rng, 1.0)),
        },
    ];
    let mut b = ModelBuilder::new("random");
    b.body(
        "b0",
        None,
        "j0",
        JointKind::Free,
        Transform::new(rand_rot(&mut rng), rand_vec3(&mut rng, 0.5)),
        rand_inertia(&mut rng),
    );
    for (i, k) in kinds.iter().enumerate() {
        let parent = format!("b{}", rng.random_range(0..=i));
        let name = format!("b{}", i + 1);
        b.body(
            &name,
            Some(&parent),
            &format!("j{}", i + 1),
            *k,
            Transform::new(rand_rot(&mut rng), rand_vec3(&mut rng, 0.5)),
            rand_inertia(&mut rng),
        );
    }
    for i in 0..=kinds.len() {
        b.frame(
            &format!("m{i}"),
            &format!("b{i}"),
            Transform::new(rand_rot(&mut rng), rand_vec3(&mut rng, 0.3)),
            FrameKind::Marker,
        );
    }
    b.build().unwrap()
}

/// A random configuration: random quaternions, angles and positions.
pub fn random_q(model: &Model, rng: &mut StdRng) -> DVector<f64> {
    let mut q = DVector::from_fn(model.nq(), |_, _| rng.random_range(-1.5..1.5));
    model.normalize(&mut q);
    q
}

fn random_v(model: &Model, rng: &mut StdRng) -> DVector<f64> {
    DVector::from_fn(model.nv(), |_, _| rng.random_range(-2.0..2.0))
}

/// All identities for one model.
pub fn check_model(model: &Model, seed: u64) {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut data = Data::new(model);
    let nv = model.nv();
    for _ in 0..5 {
        let q = random_q(model, &mut rng);
        let v = random_v(model, &mut rng);
        let a = random_v(model, &mut rng);
        let ext = vec![ExternalWrench {
            body: model.nbodies() - 1,
            wrench_world: Force::new(rand_vec3(&mut rng, 100.0), rand_vec3(&mut rng, 10.0)),
        }];
        // RNEA = M a + h (with and without external wrenches: the latter enter via Jᵀ f).
        let tau = rnea(model, &mut data, &q, &v, &a, &ext).clone();
        let m = crba(model, &mut data, &q).clone();
        assert!(
            (&m - m.transpose()).amax() < 1e-12,
            "{}: M not symmetric",
            model.name()
        );
        assert!(
            m.clone().cholesky().is_some(),
            "{}: M not positive definite",
            model.name()
        );
        let h = nonlinear_effects(model, &mut data, &q, &v).clone();
        let tau0 = rnea(model, &mut data, &q, &v, &a, &[]).clone();
        let scale = tau0.amax().max(1.0);
        assert!(
            (&m * &a + &h - &tau0).amax() / scale < 1e-10,
            "{}: RNEA != M a + h",
            model.name()
        );
        // ABA(RNEA(a)) = a, with the same external wrench on both sides.
        let ddq = aba(model, &mut data, &q, &v, &tau, &ext).clone();
        assert!(
            (&ddq - &a).amax() < 1e-9,
            "{}: ABA∘RNEA != id: {:e}",
            model.name(),
            (&ddq - &a).amax()
        );
        // External wrench enters as −Jᵀ f (J the body Jacobian at the world origin).
        compute_joint_jacobians(model, &mut data, &q);
        let body = ext[0].body;
        let mut jt_f = DVector::zeros(nv);
        for k in 0..nv {
            if model.is_ancestor(model.body_of_dof(k), body) {
                let c = data.jacobian_world.column(k);
                let w = ext[0].wrench_world;
                jt_f[k] = c[0] * w.f.x
                    + c[1] * w.f.y
                    + c[2] * w.f.z
                    + c[3] * w.n.x
                    + c[4] * w.n.y
                    + c[5] * w.n.z;
            }
        }
        assert!(
            (&tau0 - &jt_f - &tau).amax() / scale < 1e-10,
            "{}: external wrench != Jᵀf",
            model.name()
        );
        // Frame Jacobians vs central finite differences of frame placements.
        let mut jac = DMatrix::zeros(6, nv);
        let eps = 1e-6;
        for f in 0..model.frames().len() {
            compute_joint_jacobians(model, &mut data, &q);
            frame_jacobian_world(model, &data, f, &mut jac);
            for k in 0..nv {
                let mut dv = DVector::zeros(nv);
                dv[k] = eps;
                let qp = model.integrate(&q, &dv, 1.0);
                let qm = model.integrate(&q, &dv, -1.0);
                forward_kinematics(model, &mut data, &qp);
                let tp = frame_placement_world(model, &data, f);
                forward_kinematics(model, &mut data, &qm);
                let tm = frame_placement_world(model, &data, f);
                let dlin = (tp.trans - tm.trans) / (2.0 * eps);
                let drot = tp.rot * tm.rot.transpose();
                // vee of the skew part: accurate for tiny angles (acos-based logs are not).
                let w = (drot - drot.transpose()) * 0.5;
                let dang = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]) / (2.0 * eps);
                for r in 0..3 {
                    assert!(
                        (jac[(r, k)] - dlin[r]).abs() < 1e-6,
                        "{}: frame {f} linear Jacobian col {k}",
                        model.name()
                    );
                    assert!(
                        (jac[(r + 3, k)] - dang[r]).abs() < 1e-6,
                        "{}: frame {f} angular Jacobian col {k}: {} vs {}",
                        model.name(),
                        jac.column(k).transpose(),
                        dang.transpose()
                    );
                }
            }
        }
        // Tree-sparse LᵀDL of M solves like a dense Cholesky.
        let mut ts = biodyn::model::TreeSymmetric::from_dense(model, &m);
        assert!(
            (ts.to_dense() - &m).amax() < 1e-14,
            "{}: M has entries outside the tree pattern",
            model.name()
        );
        assert!(
            ts.factor(),
            "{}: LᵀDL failed on a positive-definite M",
            model.name()
        );
        let mut x = tau0.clone();
        ts.solve(&mut x);
        let dense = m.clone().cholesky().unwrap().solve(&tau0);
        assert!(
            (&x - &dense).amax() < 1e-9 * dense.amax().max(1.0),
            "{}: LᵀDL solve",
            model.name()
        );
        // COM: whole-body sum of body COMs vs subtree recursion.
        center_of_mass(model, &mut data, &q, &v, &a);
        let mut direct = Vector3::zeros();
        for (i, b) in model.bodies().iter().enumerate() {
            direct += data.world_m_body[i].act_point(&b.inertia.com) * b.inertia.mass;
        }
        direct /= model.total_mass();
        assert!(
            (direct - data.com_world).amax() < 1e-12,
            "{}: COM mismatch",
            model.name()
        );
        // integrate / difference round trip.
        let q1 = model.integrate(&q, &v, 0.3);
        let d = model.difference(&q, &q1);
        assert!(
            (d - &v * 0.3).amax() < 1e-10,
            "{}: difference∘integrate != id",
            model.name()
        );
    }
}

/// FK accelerations vs central differences of FK twists along an exact trajectory.
///
/// Vector-space joints follow `q0 + v0 t + a t²/2`; Lie-group joints follow
/// `q0 ⊕ v0 t` (constant body twist, zero acceleration). This checks the joint bias
/// terms `Ṡq̇` of universal and planar joints, which the algebraic identities miss.
pub fn check_fk_acceleration(model: &Model, seed: u64) {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut data = Data::new(model);
    let q0 = random_q(model, &mut rng);
    let v0 = random_v(model, &mut rng);
    let mut a = random_v(model, &mut rng);
    for b in model.bodies() {
        if matches!(b.joint.kind, JointKind::Free | JointKind::Spherical) {
            for k in 0..b.joint.nv() {
                a[b.joint.idx_v + k] = 0.0;
            }
        }
    }
    let state = |t: f64| {
        let mut q = model.integrate(&q0, &v0, t);
        for b in model.bodies() {
            let j = &b.joint;
            if !matches!(j.kind, JointKind::Free | JointKind::Spherical) {
                for k in 0..j.nv() {
                    q[j.idx_q + k] += 0.5 * a[j.idx_v + k] * t * t;
                }
            }
        }
        (q, &v0 + &a * t)
    };
    let h = 1e-5;
    let (qp, vp) = state(h);
    let (qm, vm) = state(-h);
    forward_kinematics_va(model, &mut data, &qp, &vp, &a);
    let v_plus = data.v_local.clone();
    forward_kinematics_va(model, &mut data, &qm, &vm, &a);
    let v_minus = data.v_local.clone();
    forward_kinematics_va(model, &mut data, &q0, &v0, &a);
    for i in 0..model.nbodies() {
        let fd = (v_plus[i].to_vector() - v_minus[i].to_vector()) / (2.0 * h);
        let err = (fd - data.a_local[i].to_vector()).amax();
        assert!(
            err < 1e-5,
            "{}: body {i} acceleration vs finite difference: {err:e}",
            model.name()
        );
    }
}

#[test]
fn random_trees_satisfy_identities() {
    for seed in 0..6 {
        let model = random_model(seed);
        check_model(&model, seed + 100);
        check_fk_acceleration(&model, seed + 200);
    }
}

/// Frame velocities equal `J v`, frame accelerations equal the central difference of
/// frame velocities along an exact trajectory, and the joint wrench in parent axes is
/// the world-axes wrench rotated by the parent's world orientation.
#[test]
fn frame_velocities_accelerations_and_parent_wrenches_are_consistent() {
    use biodyn::dynamics::{joint_wrench_parent, joint_wrench_world};
    use biodyn::kinematics::{frame_acceleration_world, frame_velocity_world};
    for seed in 0..4 {
        let model = random_model(seed);
        let mut rng = StdRng::seed_from_u64(300 + seed);
        let mut data = Data::new(&model);
        let q0 = random_q(&model, &mut rng);
        let v0 = random_v(&model, &mut rng);
        // Lie-group joints move with constant body velocity, vector-space joints also
        // accelerate: then v(t) and q(t) are known exactly.
        let mut a = random_v(&model, &mut rng);
        for b in model.bodies() {
            if matches!(b.joint.kind, JointKind::Free | JointKind::Spherical) {
                for k in 0..b.joint.nv() {
                    a[b.joint.idx_v + k] = 0.0;
                }
            }
        }
        let state = |t: f64| {
            let mut q = model.integrate(&q0, &v0, t);
            for b in model.bodies() {
                let j = &b.joint;
                if !matches!(j.kind, JointKind::Free | JointKind::Spherical) {
                    for k in 0..j.nv() {
                        q[j.idx_q + k] += 0.5 * a[j.idx_v + k] * t * t;
                    }
                }
            }
            (q, &v0 + &a * t)
        };
        let h = 1e-5;
        let nf = model.frames().len();
        let mut vel = |q: &DVector<f64>, v: &DVector<f64>| {
            forward_kinematics_va(&model, &mut data, q, v, &a);
            (0..nf)
                .map(|f| frame_velocity_world(&model, &data, f))
                .collect::<Vec<_>>()
        };
        let (qp, vp) = state(h);
        let (qm, vm) = state(-h);
        let vel_p = vel(&qp, &vp);
        let vel_m = vel(&qm, &vm);
        forward_kinematics_va(&model, &mut data, &q0, &v0, &a);
        let vel0: Vec<Vector3<f64>> = (0..nf)
            .map(|f| frame_velocity_world(&model, &data, f))
            .collect();
        let acc0: Vec<Vector3<f64>> = (0..nf)
            .map(|f| frame_acceleration_world(&model, &data, f))
            .collect();
        compute_joint_jacobians(&model, &mut data, &q0);
        let mut jac = DMatrix::zeros(6, model.nv());
        for f in 0..nf {
            frame_jacobian_world(&model, &data, f, &mut jac);
            let jv = (&jac * &v0).fixed_rows::<3>(0).into_owned();
            assert!(
                (jv - vel0[f]).amax() < 1e-12,
                "seed {seed} frame {f}: velocity != J v"
            );
            let fd = (vel_p[f] - vel_m[f]) / (2.0 * h);
            assert!(
                (fd - acc0[f]).amax() < 1e-5,
                "seed {seed} frame {f}: acceleration vs finite difference {:e}",
                (fd - acc0[f]).amax()
            );
        }
        // Joint wrenches: parent axes = (world rotation of the parent)ᵀ · world axes.
        rnea(&model, &mut data, &q0, &v0, &a, &[]);
        let parent_rot: Vec<Option<Matrix3<f64>>> = {
            let mut d2 = Data::new(&model);
            forward_kinematics(&model, &mut d2, &q0);
            model
                .bodies()
                .iter()
                .map(|b| b.parent.map(|p| d2.world_m_body[p].rot))
                .collect()
        };
        for (i, pr) in parent_rot.iter().enumerate() {
            let (fw, nw) = joint_wrench_world(&model, &data, i);
            let (fp, np) = joint_wrench_parent(&data, i);
            // Roots: the parent is the world itself.
            let r = pr.unwrap_or(Matrix3::identity());
            assert!(
                (r * fp - fw).amax() < 1e-9 * (1.0 + fw.amax()),
                "seed {seed} body {i}: force"
            );
            assert!(
                (r * np - nw).amax() < 1e-9 * (1.0 + nw.amax()),
                "seed {seed} body {i}: moment"
            );
        }
    }
}

/// `Transform::act_inertia_matrix` (block form used by ABA) equals the dense
/// `bXaᵀ I bXa` on arbitrary symmetric 6 × 6 matrices (articulated inertias are not
/// rigid), and `Inertia::transformed` on rigid ones.
#[test]
fn block_inertia_transform_matches_dense_and_rigid_forms() {
    let mut rng = StdRng::seed_from_u64(41);
    for _ in 0..20 {
        let a_m_b = Transform::new(rand_rot(&mut rng), rand_vec3(&mut rng, 0.8));
        let mut i6 = nalgebra::Matrix6::<f64>::zeros();
        for r in 0..6 {
            for c in 0..=r {
                let x = rng.random_range(-2.0..2.0);
                i6[(r, c)] = x;
                i6[(c, r)] = x;
            }
        }
        let x = a_m_b.to_inverse_motion_matrix();
        let dense = x.transpose() * i6 * x;
        let block = a_m_b.act_inertia_matrix(&i6);
        assert!((dense - block).abs().max() < 1e-12 * (1.0 + dense.abs().max()));
        let rigid = rand_inertia(&mut rng);
        let via_block = a_m_b.act_inertia_matrix(&rigid.to_matrix());
        let via_rigid = rigid.transformed(&a_m_b).to_matrix();
        assert!((via_block - via_rigid).abs().max() < 1e-12 * (1.0 + via_rigid.abs().max()));
    }
}
