//! Checks of the joint-type specialisations of CRBA and ABA (free, spherical,
//! revolute fast paths; universal, planar and fixed joints through the general path)
//! against independent computations, on every built-in model and on random trees
//! with every joint kind:
//! * each column of `M` is `RNEA(q, 0, e_k) − RNEA(q, 0, 0)` (RNEA is affine in `q̈`,
//!   so this difference is exact, not a finite-difference approximation);
//! * `½ vᵀ M v` equals the kinetic energy `Σ ½ v_iᵀ I_i v_i` of the FK twists;
//! * the root composite inertia is the whole body: total mass and the world COM;
//! * ABA with external wrenches equals `M⁻¹(τ − h_ext)` and the body accelerations it
//!   leaves equal those of FK driven by its own `q̈`.

use crate::consistency::{rand_vec3, random_model, random_q};
use crate::rng::StdRng;
use biodyn::dynamics::{ExternalWrench, aba, center_of_mass_position, crba, rnea};
use biodyn::kinematics::forward_kinematics_va;
use biodyn::model::builtin::{self, BUILTINS, Subject};
use biodyn::model::{Data, Model};
use biodyn::spatial::Force;
use nalgebra::DVector;

fn models() -> Vec<(String, Model)> {
    let s = Subject::default();
    let mut out: Vec<(String, Model)> = BUILTINS
        .iter()
        .map(|(n, _)| (n.to_string(), builtin::by_name(n, &s).unwrap()))
        .collect();
    for seed in 0..4 {
        out.push((format!("random tree {seed}"), random_model(seed)));
    }
    out
}

fn rel(a: f64, scale: f64) -> f64 {
    a.abs() / (1.0 + scale.abs())
}

#[test]
fn crba_columns_are_rnea_differences_and_give_the_kinetic_energy() {
    let mut rng = StdRng::seed_from_u64(1515);
    for (name, model) in models() {
        let mut data = Data::new(&model);
        let nv = model.nv();
        for _ in 0..3 {
            let q = random_q(&model, &mut rng);
            let m = crba(&model, &mut data, &q).clone();
            let scale = m.abs().max();
            let zero = DVector::zeros(nv);
            let bias = rnea(&model, &mut data, &q, &zero, &zero, &[]).clone();
            for k in 0..nv {
                let mut e = DVector::zeros(nv);
                e[k] = 1.0;
                let col = rnea(&model, &mut data, &q, &zero, &e, &[]) - &bias;
                let err = (&col - m.column(k)).abs().max();
                assert!(rel(err, scale) < 1e-12, "{name}: column {k} off by {err:e}");
            }
            // Kinetic energy from the FK twists and the body inertias.
            let v = DVector::from_fn(nv, |_, _| rng.random_range(-2.0..2.0));
            forward_kinematics_va(&model, &mut data, &q, &v, &zero);
            let t: f64 = model
                .bodies()
                .iter()
                .enumerate()
                .map(|(i, b)| {
                    let vi = data.v_local[i];
                    0.5 * vi.dot(&b.inertia.mul_motion(&vi))
                })
                .sum();
            let tm = 0.5 * v.dot(&(&m * &v));
            assert!(rel(tm - t, t) < 1e-12, "{name}: ½vᵀMv = {tm} vs T = {t}");
            // The root's composite inertia is the whole body (single-rooted trees).
            if model.bodies().iter().filter(|b| b.parent.is_none()).count() != 1 {
                continue;
            }
            crba(&model, &mut data, &q);
            let root = data.composite[0].to_inertia();
            let com = center_of_mass_position(&model, &mut data, &q);
            let com_root = data.world_m_body[0].act_point(&root.com);
            assert!(rel(root.mass - model.total_mass(), model.total_mass()) < 1e-12);
            assert!((com_root - com).abs().max() < 1e-12, "{name}: root COM");
        }
    }
}

#[test]
fn aba_matches_the_mass_matrix_and_leaves_fk_accelerations() {
    let mut rng = StdRng::seed_from_u64(1516);
    for (name, model) in models() {
        let mut data = Data::new(&model);
        let nv = model.nv();
        let leaf = model.nbodies() - 1;
        for _ in 0..3 {
            let q = random_q(&model, &mut rng);
            let v = DVector::from_fn(nv, |_, _| rng.random_range(-2.0..2.0));
            let tau = DVector::from_fn(nv, |_, _| rng.random_range(-20.0..20.0));
            let ext = [ExternalWrench {
                body: leaf,
                wrench_world: Force::new(rand_vec3(&mut rng, 50.0), rand_vec3(&mut rng, 5.0)),
            }];
            let ddq = aba(&model, &mut data, &q, &v, &tau, &ext).clone();
            let a_aba = data.a_local.clone();
            // M q̈ = τ − h(q, v, ext) with h from RNEA at q̈ = 0.
            let m = crba(&model, &mut data, &q).clone();
            let zero = DVector::zeros(nv);
            let h = rnea(&model, &mut data, &q, &v, &zero, &ext).clone();
            let rhs = &tau - &h;
            let want = m
                .clone()
                .cholesky()
                .expect("M is positive definite")
                .solve(&rhs);
            let err = (&ddq - &want).abs().max();
            assert!(
                rel(err, want.abs().max()) < 1e-10,
                "{name}: q̈ off by {err:e}"
            );
            // The body accelerations ABA leaves are FK's for the same q̈.
            forward_kinematics_va(&model, &mut data, &q, &v, &ddq);
            for (i, (a, b)) in a_aba.iter().zip(&data.a_local).enumerate() {
                let d = (a.to_vector() - b.to_vector()).abs().max();
                assert!(
                    rel(d, b.to_vector().abs().max()) < 1e-10,
                    "{name}: body {i} acceleration off by {d:e}"
                );
            }
        }
    }
}
