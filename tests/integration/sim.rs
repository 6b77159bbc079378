//! Forward simulation (`biodyn::sim`): conservation laws, analytic motions, the
//! dynamics identities the simulator relies on, events and blow-ups.

use biodyn::dynamics::{
    aba, aba_with_gravity, center_of_mass, crba, gravity_torques, nonlinear_effects,
};
use biodyn::model::builtin::{self, Subject};
use biodyn::model::{Data, FrameKind, JointKind, Model, ModelBuilder};
use biodyn::sim::{
    BaseMotion, BaseProfile, ContactKind, Controller, EventKind, Integrator, JointCoord, JointLaw,
    JointPd, SimError, SimModel, SimOptions, energy, simulate,
};
use biodyn::spatial::{Inertia, Transform};
use nalgebra::{DVector, Matrix3, Unit, Vector3};

use biodyn::sim::scenario::Scenario;

use super::rng::StdRng;

fn random_state(m: &Model, rng: &mut StdRng, dq: f64, dv: f64) -> (DVector<f64>, DVector<f64>) {
    let nv = m.nv();
    let d = DVector::from_fn(nv, |_, _| rng.random_range(-dq..dq));
    let v = DVector::from_fn(nv, |_, _| rng.random_range(-dv..dv));
    (m.integrate(&m.neutral(), &d, 1.0), v)
}

const TIGHT: Integrator = Integrator::DormandPrince {
    rtol: 1e-11,
    atol: 1e-11,
    h_max: 0.01,
};

/// ABA agrees with CRBA's `M⁻¹(τ − b)` to 1e-10 (relative), also under an apparent
/// gravity `s·g` (then `b = h − (1 − s) g(q)`), on every seated model.
#[test]
fn aba_equals_crba_solve() {
    let s = Subject::default();
    let models = [
        builtin::trunk3(&s).unwrap(),
        builtin::huston17().unwrap(),
        builtin::human42().unwrap(),
    ];
    let mut rng = StdRng::seed_from_u64(15);
    for m in &models {
        let mut data = Data::new(m);
        for _ in 0..5 {
            let (q, v) = random_state(m, &mut rng, 0.8, 2.0);
            let tau = DVector::from_fn(m.nv(), |_, _| rng.random_range(-20.0..20.0));
            let mm = crba(m, &mut data, &q).clone();
            let h = nonlinear_effects(m, &mut data, &q, &v).clone();
            let g = gravity_torques(m, &mut data, &q);
            let chol = mm.cholesky().unwrap();
            for scale in [1.0, 0.3, -0.5] {
                let b = &h - &g * (1.0 - scale);
                let expect = chol.solve(&(&tau - &b));
                let got = if scale == 1.0 {
                    aba(m, &mut data, &q, &v, &tau, &[]).clone()
                } else {
                    aba_with_gravity(m, &mut data, &q, &v, &tau, &[], &(m.gravity() * scale))
                        .clone()
                };
                let err = (&got - &expect).amax() / expect.amax().max(1.0);
                assert!(
                    err < 1e-10,
                    "{}: ABA vs CRBA {err:e} (gravity × {scale})",
                    m.name()
                );
            }
        }
    }
}

/// Relative energy drift `max |E(t) − E(0)| / scale` over a run.
fn energy_drift(
    sim: &SimModel,
    q0: &DVector<f64>,
    v0: &DVector<f64>,
    t_end: f64,
    scale_by_kinetic: bool,
) -> (f64, usize) {
    let mut sd = sim.new_data();
    let opts = SimOptions {
        t_end,
        output_rate: 20.0,
        integrator: TIGHT,
    };
    let tr = simulate(sim, &mut sd, q0, v0, &opts, &mut |_| {}).unwrap();
    let es: Vec<_> = (0..tr.t.len())
        .map(|k| energy(sim, &mut sd, tr.t[k], &tr.q[k], &tr.v[k]))
        .collect();
    let e0 = es[0].total();
    let scale = if scale_by_kinetic {
        es.iter().map(|e| e.kinetic).fold(0.0, f64::max)
    } else {
        e0.abs()
    };
    let drift = es
        .iter()
        .map(|e| (e.total() - e0).abs())
        .fold(0.0, f64::max);
    (drift / scale, tr.stats.steps)
}

/// trunk3 seated on its two seat contacts (`N = k d^1.5`, tangential springs, no
/// damping) with lumbar and neck springs under gravity, rocking for 10 s: the total
/// energy `T + V_g + V_e` stays within 1e-6 of the kinetic energy it exchanges.
#[test]
fn trunk3_on_the_seat_conserves_energy() {
    let model = builtin::trunk3(&Subject::default()).unwrap();
    let mut sim = SimModel::new(model.clone());
    let seat_z = -0.09 + 0.004;
    for f in ["seat_front", "seat_rear"] {
        sim.add_contact(
            f,
            Vector3::new(0.0, 0.0, seat_z),
            Vector3::z(),
            ContactKind::Seat {
                stiffness: 1.0e6,
                exponent: 1.5,
                damping: 0.0,
                tangential_stiffness: 2.0e4,
                tangential_damping: 0.0,
            },
            0.05,
        )
        .unwrap();
    }
    for (j, k) in [("lumbar", 300.0), ("neck", 60.0)] {
        let law = JointLaw::SpringDamper {
            stiffness: k,
            damping: 0.0,
            neutral: 0.0,
        };
        sim.add_element(j, j, 0, law).unwrap();
    }
    let q0 = model.neutral();
    sim.anchor_contacts(&q0);
    let v0 = DVector::from_vec(vec![0.02, 0.01, 0.3, -0.5, 0.8]);
    let mut sd = sim.new_data();
    let tr = simulate(
        &sim,
        &mut sd,
        &q0,
        &v0,
        &SimOptions {
            t_end: 10.0,
            output_rate: 10.0,
            integrator: TIGHT,
        },
        &mut |_| {},
    )
    .unwrap();
    // The contacts hold (the tangential springs act only in contact: a lift-off would
    // make the test meaningless, not pass it).
    assert!(
        tr.events.iter().all(|e| e.kind != EventKind::ContactLost),
        "{:?}",
        tr.events
    );
    let (drift, steps) = energy_drift(&sim, &q0, &v0, 10.0, true);
    eprintln!("trunk3 seated: relative energy drift {drift:e}, {steps} steps");
    assert!(
        drift < 1e-6,
        "trunk3 energy drift {drift:e} in {steps} steps"
    );
}

/// huston17 tumbling weightless (the base falls freely: apparent gravity 0) with an
/// isotropic spring on every spherical joint: `T + V_e` conserved to 1e-6 over 10 s.
#[test]
fn huston17_tumbling_conserves_energy() {
    let model = builtin::huston17().unwrap();
    let mut sim = SimModel::new(model.clone());
    sim.set_base(BaseMotion::along(
        Vector3::z(),
        BaseProfile::Constant { accel: -9.81 },
    ))
    .unwrap();
    for b in model.bodies().iter().skip(1) {
        for axis in 0..3 {
            let law = JointLaw::SpringDamper {
                stiffness: 40.0,
                damping: 0.0,
                neutral: 0.0,
            };
            sim.add_element(
                &format!("{}_{axis}", b.joint.name),
                &b.joint.name,
                axis,
                law,
            )
            .unwrap();
        }
    }
    let mut rng = StdRng::seed_from_u64(4);
    let (q0, v0) = random_state(&model, &mut rng, 0.3, 1.5);
    let mut sd = sim.new_data();
    let e = energy(&sim, &mut sd, 0.0, &q0, &v0);
    assert!(
        e.gravity.abs() < 1e-12 && e.kinetic > 1.0 && e.elastic > 0.1,
        "{e:?}"
    );
    let (drift, steps) = energy_drift(&sim, &q0, &v0, 10.0, false);
    eprintln!("huston17 tumbling: relative energy drift {drift:e}, {steps} steps");
    assert!(
        drift < 1e-6,
        "huston17 energy drift {drift:e} in {steps} steps"
    );
}

/// Free fall: whatever the joints do, the centre of mass follows `c₀ + ċ₀t + ½gt²`; on
/// a base accelerating sideways at `a` it follows `½(g − a)t²` in the base frame.
#[test]
fn free_fall_follows_the_parabola() {
    let model = builtin::trunk3(&Subject::default()).unwrap();
    let mut rng = StdRng::seed_from_u64(3);
    let (q0, v0) = random_state(&model, &mut rng, 0.4, 1.0);
    for (base_ax, integrator) in [
        (0.0, TIGHT),
        (1.2, TIGHT),
        (0.0, Integrator::Rk4 { dt: 1e-3 }),
    ] {
        let mut sim = SimModel::new(model.clone());
        sim.set_base(BaseMotion::along(
            Vector3::x(),
            BaseProfile::Constant { accel: base_ax },
        ))
        .unwrap();
        sim.add_element(
            "lumbar",
            "lumbar",
            0,
            JointLaw::SpringDamper {
                stiffness: 50.0,
                damping: 3.0,
                neutral: 0.2,
            },
        )
        .unwrap();
        let mut sd = sim.new_data();
        let tr = simulate(
            &sim,
            &mut sd,
            &q0,
            &v0,
            &SimOptions {
                t_end: 1.0,
                output_rate: 4.0,
                integrator,
            },
            &mut |_| {},
        )
        .unwrap();
        let mut data = Data::new(&model);
        let zero = DVector::zeros(model.nv());
        center_of_mass(&model, &mut data, &q0, &v0, &zero);
        let (c0, cd0) = (data.com_world, data.com_velocity_world);
        let g = model.gravity() - Vector3::new(base_ax, 0.0, 0.0);
        for k in 0..tr.t.len() {
            let t = tr.t[k];
            center_of_mass(&model, &mut data, &tr.q[k], &tr.v[k], &zero);
            let expect = c0 + cd0 * t + g * (0.5 * t * t);
            let err = (data.com_world - expect).norm();
            assert!(
                err < 1e-8,
                "COM off the parabola by {err:e} m at t = {t} ({integrator:?})"
            );
        }
    }
}

/// A point-mass pendulum released from 2 rad returns after the exact period
/// `T = 2π/(ω₀ AGM(1, cos(θ₀/2)))`, `ω₀ = √(g/l)`.
#[test]
fn pendulum_has_the_exact_large_amplitude_period() {
    let (mass, l) = (2.0, 0.8);
    let mut b = ModelBuilder::new("pendulum");
    b.body(
        "bob",
        None,
        "pivot",
        JointKind::Revolute {
            axis: Unit::new_normalize(Vector3::y()),
        },
        Transform::IDENTITY,
        Inertia::new(mass, Vector3::new(0.0, 0.0, -l), Matrix3::zeros()),
    );
    let model = b.build().unwrap();
    let theta0 = 2.0;
    let (mut a, mut g) = (1.0f64, (theta0 / 2.0f64).cos());
    for _ in 0..30 {
        (a, g) = (0.5 * (a + g), (a * g).sqrt());
    }
    let w0 = (9.81 / l).sqrt();
    let period = std::f64::consts::TAU / (w0 * a);
    let sim = SimModel::new(model);
    for (integrator, tol) in [(TIGHT, 1e-8), (Integrator::Rk4 { dt: 1e-3 }, 1e-6)] {
        let mut sd = sim.new_data();
        let tr = simulate(
            &sim,
            &mut sd,
            &DVector::from_element(1, theta0),
            &DVector::zeros(1),
            &SimOptions {
                t_end: period,
                output_rate: 2.0 / period,
                integrator,
            },
            &mut |_| {},
        )
        .unwrap();
        assert_eq!(tr.t.len(), 3);
        assert!(
            (tr.q[1][0] + theta0).abs() < tol,
            "half period: {}",
            tr.q[1][0]
        );
        assert!(
            (tr.q[2][0] - theta0).abs() < tol,
            "full period: {}",
            tr.q[2][0]
        );
        assert!(
            tr.v[2][0].abs() < 10.0 * tol,
            "velocity at T: {}",
            tr.v[2][0]
        );
    }
}

/// A block dropped on the seat: contact is made at the free-fall time `√(2h/g)` and lost
/// on the rebound; a joint stop reports engagement; a too-soft seat blows up with the
/// time and the body; nothing is returned but the error.
#[test]
fn contact_events_and_blow_up() {
    let mut b = ModelBuilder::new("block");
    b.body(
        "block",
        None,
        "root",
        JointKind::Free,
        Transform::IDENTITY,
        Inertia::new(10.0, Vector3::zeros(), Matrix3::identity() * 0.1),
    );
    b.body(
        "flap",
        Some("block"),
        "hinge",
        JointKind::Revolute {
            axis: Unit::new_normalize(Vector3::y()),
        },
        Transform::from_translation(Vector3::new(0.1, 0.0, 0.0)),
        Inertia::new(0.5, Vector3::new(0.1, 0.0, 0.0), Matrix3::identity() * 1e-3),
    );
    b.frame(
        "bottom",
        "block",
        Transform::from_translation(Vector3::new(0.0, 0.0, -0.1)),
        FrameKind::Contact,
    );
    let model = b.build().unwrap();
    let drop = 0.05;
    let mut q0 = model.neutral();
    q0[2] = 0.1 + drop; // bottom at z = drop above the seat at z = 0
    let v0 = DVector::zeros(model.nv());
    let make = |k: f64| {
        let mut sim = SimModel::new(model.clone());
        sim.add_contact(
            "bottom",
            Vector3::zeros(),
            Vector3::z(),
            ContactKind::Seat {
                stiffness: k,
                exponent: 1.0,
                damping: 20.0,
                tangential_stiffness: 0.0,
                tangential_damping: 0.0,
            },
            0.02,
        )
        .unwrap();
        sim.add_element(
            "flap_stop",
            "hinge",
            0,
            JointLaw::Stop {
                min: -0.05,
                max: 0.05,
                stiffness: 50.0,
                damping: 0.1,
            },
        )
        .unwrap();
        sim
    };
    let opts = SimOptions {
        t_end: 0.6,
        output_rate: 100.0,
        integrator: Integrator::DormandPrince {
            rtol: 1e-8,
            atol: 1e-9,
            h_max: 0.005,
        },
    };
    let sim = make(2.0e5);
    let mut sd = sim.new_data();
    let tr = simulate(&sim, &mut sd, &q0, &v0, &opts, &mut |_| {}).unwrap();
    let made: Vec<_> = tr
        .events
        .iter()
        .filter(|e| e.kind == EventKind::ContactMade)
        .collect();
    let t_fall = (2.0 * drop / 9.81f64).sqrt();
    assert!(
        !made.is_empty() && (made[0].time - t_fall).abs() < 1e-4,
        "{:?}",
        tr.events
    );
    assert!(
        tr.events.iter().any(|e| e.kind == EventKind::ContactLost),
        "{:?}",
        tr.events
    );
    assert!(
        tr.events
            .iter()
            .any(|e| e.kind == EventKind::StopEngaged && e.name == "flap_stop"),
        "{:?}",
        tr.events
    );
    // Normal force never pulls.
    assert!(tr.contact.iter().all(|c| c[0].normal >= 0.0));
    // A seat too soft for the block: penetration beyond 2 cm stops the run.
    let soft = make(500.0);
    let mut sd = soft.new_data();
    match simulate(&soft, &mut sd, &q0, &v0, &opts, &mut |_| {}) {
        Err(SimError::BlowUp { time, body, reason }) => {
            assert_eq!(body, "block");
            assert!(time > t_fall && time < 0.6, "{time}");
            assert!(reason.contains("bottom"), "{reason}");
        }
        other => panic!("expected a blow-up, got {:?}", other.map(|t| t.t.len())),
    }
}

/// Unknown names and bad parameters are errors naming the culprit.
#[test]
fn bad_set_up_is_an_error_naming_it() {
    let mut sim = SimModel::new(builtin::trunk3(&Subject::default()).unwrap());
    let law = JointLaw::SpringDamper {
        stiffness: 1.0,
        damping: 0.0,
        neutral: 0.0,
    };
    let e = sim.add_element("x", "knee", 0, law).unwrap_err();
    assert!(e.to_string().contains("'knee'"), "{e}");
    let e = sim.add_element("x", "lumbar", 1, law).unwrap_err();
    assert!(e.to_string().contains("axis 1"), "{e}");
    let e = sim
        .add_contact(
            "heel",
            Vector3::zeros(),
            Vector3::z(),
            ContactKind::Seat {
                stiffness: 1.0,
                exponent: 1.0,
                damping: 0.0,
                tangential_stiffness: 0.0,
                tangential_damping: 0.0,
            },
            0.01,
        )
        .unwrap_err();
    assert!(e.to_string().contains("'heel'"), "{e}");
}

/// A 1-DOF seated mass–spring–damper (a planar body on one seat contact with `e = 1`
/// at its centre of mass) under a vertical 0.1 g sine: the transmissibility of the
/// absolute acceleration from the simulation (steady-state harmonic fit) and from the
/// linearised model both equal `(k + icω)/(k − mω² + icω)` — the simulation to 1e-3,
/// the linearisation to 1e-6.
#[test]
fn one_dof_seat_transmissibility_is_analytic() {
    use biodyn::sim::response::{frame_absolute_acceleration, harmonic_fit, linearise};
    let (mass, k, zeta): (f64, f64, f64) = (60.0, 6.0e4, 0.3);
    let c = 2.0 * zeta * (k * mass).sqrt();
    let plane = Transform::new(
        *nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2)
            .matrix(),
        Vector3::zeros(),
    );
    let mut b = ModelBuilder::new("seated_mass");
    b.body(
        "mass",
        None,
        "seat_plane",
        JointKind::Planar,
        plane,
        Inertia::new(mass, Vector3::zeros(), Matrix3::identity() * 0.5),
    );
    b.frame("bottom", "mass", Transform::IDENTITY, FrameKind::Contact);
    let model = b.build().unwrap();
    let seat = ContactKind::Seat {
        stiffness: k,
        exponent: 1.0,
        damping: c,
        tangential_stiffness: 0.0,
        tangential_damping: 0.0,
    };
    let d0 = mass * 9.81 / k;
    let q_eq = DVector::from_vec(vec![0.0, -d0, 0.0]);
    let v0 = DVector::zeros(3);
    let analytic = |w: f64| {
        let num = nalgebra::Complex::new(k, c * w);
        let den = nalgebra::Complex::new(k - mass * w * w, c * w);
        num / den
    };
    let mut sim = SimModel::new(model.clone());
    sim.add_contact("bottom", Vector3::zeros(), Vector3::z(), seat, 0.05)
        .unwrap();
    let mut sd = sim.new_data();
    let lin = linearise(&sim, &mut sd, &q_eq, &Vector3::z()).unwrap();
    let cj = lin.position_jacobian(&sim, &mut sd, 0);
    for f in [2.0, 4.0, 5.0, 6.5, 9.0, 15.0] {
        let w = std::f64::consts::TAU * f;
        let h = analytic(w);
        let (re, im) = lin.transmissibility(&cj, &Vector3::z(), w).unwrap();
        let lin_err = (nalgebra::Complex::new(re, im) - h).norm() / h.norm();
        assert!(lin_err < 1e-6, "{f} Hz: linearised {re}+{im}i vs {h}");
        let mut s = sim.clone();
        s.set_base(BaseMotion::along(
            Vector3::z(),
            BaseProfile::Sine {
                amplitude: 0.981,
                freq_hz: f,
                phase: 0.0,
            },
        ))
        .unwrap();
        let mut sd = s.new_data();
        let tr = simulate(
            &s,
            &mut sd,
            &q_eq,
            &v0,
            &SimOptions {
                t_end: 4.0,
                output_rate: 1000.0,
                integrator: Integrator::DormandPrince {
                    rtol: 1e-9,
                    atol: 1e-10,
                    h_max: 1e-3,
                },
            },
            &mut |_| {},
        )
        .unwrap();
        let acc = frame_absolute_acceleration(&s, &mut sd, &tr, 0);
        let from = tr.t.iter().position(|&t| t >= 2.0).unwrap();
        let z: Vec<f64> = acc[from..].iter().map(|a| a.z).collect();
        let (amp, phase) = harmonic_fit(&tr.t[from..], &z, w).unwrap();
        let mag = amp / 0.981;
        eprintln!(
            "{f} Hz: |T| analytic {:.6}, simulated {mag:.6}, linearised error {lin_err:.1e}; phase {:.5} vs {phase:.5}",
            h.norm(),
            h.arg()
        );
        assert!(
            (mag / h.norm() - 1.0).abs() < 1e-3,
            "{f} Hz: |T| {mag} vs {}",
            h.norm()
        );
        assert!(
            (phase - h.arg()).abs() < 1e-3,
            "{f} Hz: phase {phase} vs {}",
            h.arg()
        );
    }
}

/// A non-finite acceleration (here an overflowing passive-resistance exponential)
/// stops the run with the time and the body instead of returning NaNs.
#[test]
fn non_finite_acceleration_is_a_blow_up_naming_the_body() {
    let mut b = ModelBuilder::new("pendulum");
    b.body(
        "bob",
        None,
        "pivot",
        JointKind::Revolute {
            axis: Unit::new_normalize(Vector3::y()),
        },
        Transform::IDENTITY,
        Inertia::new(
            1.0,
            Vector3::new(0.0, 0.0, -0.5),
            Matrix3::identity() * 1e-3,
        ),
    );
    let mut sim = SimModel::new(b.build().unwrap());
    let law = JointLaw::Passive {
        k1: 1.0,
        k2: 2000.0,
        theta1: -0.5,
        k3: 0.0,
        k4: 1.0,
        theta2: 0.5,
        damping: 0.0,
    };
    sim.add_element("resistance", "pivot", 0, law).unwrap();
    let mut sd = sim.new_data();
    let opts = SimOptions {
        t_end: 1.0,
        output_rate: 10.0,
        integrator: Integrator::Rk4 { dt: 1e-3 },
    };
    let q0 = DVector::from_element(1, -1.0);
    match simulate(&sim, &mut sd, &q0, &DVector::zeros(1), &opts, &mut |_| {}) {
        Err(SimError::BlowUp { time, body, .. }) => {
            assert_eq!((time, body.as_str()), (0.0, "bob"));
        }
        other => panic!("expected a blow-up, got {:?}", other.map(|t| t.t.len())),
    }
}

/// RK4 on the Lie-group chart is 4th-order accurate on the tumbling huston17: halving
/// the step divides the error by ≈ 16 (a method without the `dexp⁻¹` correction of
/// `sim::lie` would be first order on the free and spherical joints).
#[test]
fn rk4_on_the_lie_group_is_fourth_order() {
    let model = builtin::huston17().unwrap();
    let mut sim = SimModel::new(model.clone());
    sim.set_base(BaseMotion::along(
        Vector3::z(),
        BaseProfile::Constant { accel: -9.81 },
    ))
    .unwrap();
    let mut rng = StdRng::seed_from_u64(21);
    let (q0, v0) = random_state(&model, &mut rng, 0.3, 3.0);
    let run = |integrator| {
        let mut sd = sim.new_data();
        let opts = SimOptions {
            t_end: 0.5,
            output_rate: 2.0,
            integrator,
        };
        let tr = simulate(&sim, &mut sd, &q0, &v0, &opts, &mut |_| {}).unwrap();
        (tr.q[1].clone(), tr.v[1].clone())
    };
    let (q_ref, v_ref) = run(Integrator::DormandPrince {
        rtol: 1e-13,
        atol: 1e-13,
        h_max: 1e-3,
    });
    let err = |dt| {
        let (q, v) = run(Integrator::Rk4 { dt });
        model
            .difference(&q_ref, &q)
            .amax()
            .max((&v - &v_ref).amax())
    };
    let (e1, e2) = (err(1e-2), err(5e-3));
    let ratio = e1 / e2;
    eprintln!("RK4 error {e1:e} at 10 ms, {e2:e} at 5 ms: ratio {ratio:.2}");
    assert!(
        (12.0..20.0).contains(&ratio),
        "RK4 order: error ratio {ratio}"
    );
}

/// The same 1-DOF seat under a slow 0.1 g sweep 2 → 15 Hz: the transmissibility read
/// off the sweep (`sweep_transmissibility`) agrees with the analytic one within 2 %
/// in magnitude and 0.02 rad in phase at every frequency.
#[test]
fn one_dof_seat_sweep_transmissibility_is_analytic() {
    use biodyn::sim::response::{frame_absolute_acceleration, sweep_transmissibility};
    let (mass, k, zeta): (f64, f64, f64) = (60.0, 6.0e4, 0.3);
    let c = 2.0 * zeta * (k * mass).sqrt();
    let plane = Transform::new(
        *nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2)
            .matrix(),
        Vector3::zeros(),
    );
    let mut b = ModelBuilder::new("seated_mass");
    b.body(
        "mass",
        None,
        "seat_plane",
        JointKind::Planar,
        plane,
        Inertia::new(mass, Vector3::zeros(), Matrix3::identity() * 0.5),
    );
    b.frame("bottom", "mass", Transform::IDENTITY, FrameKind::Contact);
    let mut sim = SimModel::new(b.build().unwrap());
    let seat = ContactKind::Seat {
        stiffness: k,
        exponent: 1.0,
        damping: c,
        tangential_stiffness: 0.0,
        tangential_damping: 0.0,
    };
    sim.add_contact("bottom", Vector3::zeros(), Vector3::z(), seat, 0.05)
        .unwrap();
    let (t0, f0, f1, dur, amp) = (1.0, 2.0, 15.0, 60.0, 0.981);
    sim.set_base(BaseMotion::along(
        Vector3::z(),
        BaseProfile::SweptSine {
            t0,
            amplitude: amp,
            f0_hz: f0,
            f1_hz: f1,
            duration: dur,
        },
    ))
    .unwrap();
    let q_eq = DVector::from_vec(vec![0.0, -mass * 9.81 / k, 0.0]);
    let mut sd = sim.new_data();
    let tr = simulate(
        &sim,
        &mut sd,
        &q_eq,
        &DVector::zeros(3),
        &SimOptions {
            t_end: t0 + dur,
            output_rate: 1000.0,
            integrator: Integrator::DormandPrince {
                rtol: 1e-9,
                atol: 1e-10,
                h_max: 1e-3,
            },
        },
        &mut |_| {},
    )
    .unwrap();
    let z: Vec<f64> = frame_absolute_acceleration(&sim, &mut sd, &tr, 0)
        .iter()
        .map(|a| a.z)
        .collect();
    let freqs: Vec<f64> = (0..=24).map(|i| 2.5 + 0.5 * i as f64).collect();
    let table = sweep_transmissibility(&tr.t, &z, t0, amp, f0, f1, dur, &freqs, 6.0);
    let mut worst: (f64, f64) = (0.0, 0.0);
    for row in &table {
        let (f, mag, phase) = row.expect("every frequency lies inside the sweep");
        let w = std::f64::consts::TAU * f;
        let h = nalgebra::Complex::new(k, c * w) / nalgebra::Complex::new(k - mass * w * w, c * w);
        let (em, ep) = ((mag / h.norm() - 1.0).abs(), (phase - h.arg()).abs());
        worst = (worst.0.max(em), worst.1.max(ep));
        assert!(em < 0.02, "{f} Hz: sweep |T| {mag} vs {}", h.norm());
        assert!(ep < 0.02, "{f} Hz: sweep phase {phase} vs {}", h.arg());
    }
    eprintln!(
        "sweep vs analytic: worst magnitude {:.2e}, phase {:.2e} rad",
        worst.0, worst.1
    );
    // Outside the sweep there is no estimate.
    assert!(
        sweep_transmissibility(&tr.t, &z, t0, amp, f0, f1, dur, &[1.0, 20.0], 6.0)
            .iter()
            .all(|r| r.is_none())
    );
}

/// A joint PD holds a point pendulum (`l = 0.8 m`, 2 kg, hanging at θ = 0, gravity
/// moment `−mgl sin θ`) at its target: with the feed-forward `mgl sin θ*` it settles at
/// θ* exactly; without, at the equilibrium `k_p(θ* − θ) = mgl sin θ` (solved by Newton).
#[test]
fn joint_pd_holds_a_pendulum_at_its_target() {
    let (mass, l) = (2.0, 0.8);
    let mut b = ModelBuilder::new("pendulum");
    b.body(
        "bob",
        None,
        "pivot",
        JointKind::Revolute {
            axis: Unit::new_normalize(Vector3::y()),
        },
        Transform::IDENTITY,
        Inertia::new(mass, Vector3::new(0.0, 0.0, -l), Matrix3::zeros()),
    );
    let model = b.build().unwrap();
    let mgl = mass * 9.81 * l;
    let (target, kp) = (0.6f64, 20.0);
    // ζ = 0.5 on the linearised plant k = k_p + mgl cos θ*, I = m l².
    let kd = 2.0 * 0.5 * ((kp + mgl * target.cos()) * mass * l * l).sqrt();
    for ff in [true, false] {
        let mut sim = SimModel::new(model.clone());
        let pd = JointPd {
            name: "pivot".into(),
            coord: JointCoord { body: 0, axis: 0 },
            kp,
            kd,
            target,
            feedforward: if ff { mgl * target.sin() } else { 0.0 },
        };
        sim.set_controller(Some(Controller::Pd(vec![pd]))).unwrap();
        let mut sd = sim.new_data();
        let opts = SimOptions {
            t_end: 10.0,
            output_rate: 10.0,
            integrator: TIGHT,
        };
        let tr = simulate(
            &sim,
            &mut sd,
            &DVector::zeros(1),
            &DVector::zeros(1),
            &opts,
            &mut |_| {},
        )
        .unwrap();
        let expect = if ff {
            target
        } else {
            let mut th = target;
            for _ in 0..50 {
                th -= (kp * (target - th) - mgl * th.sin()) / (-kp - mgl * th.cos());
            }
            th
        };
        let last = tr.q.len() - 1;
        assert!(
            (tr.q[last][0] - expect).abs() < 1e-7 && tr.v[last][0].abs() < 1e-6,
            "feed-forward {ff}: {} vs {expect}",
            tr.q[last][0]
        );
        // The applied torque is the PD law, recorded as the actuator's share.
        let m = tr.tau_act[last][0];
        assert!(
            (m - (kp * (target - tr.q[last][0]) - kd * tr.v[last][0]
                + if ff { mgl * target.sin() } else { 0.0 }))
            .abs()
                < 1e-9
        );
        if !ff {
            assert!(expect < target - 0.1, "gravity pulls it short: {expect}");
        }
    }
}

/// Pelvis tilt (rad, + = backward) of a scenario's run and the base acceleration.
fn seed000_run(text: &str, origin: &str) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let sc = Scenario::parse(text, origin).unwrap();
    let b = sc.build(origin).unwrap();
    let mut sd = b.sim.new_data();
    let tr = simulate(&b.sim, &mut sd, &b.q0, &b.v0, &b.options, &mut |_| {}).unwrap();
    let tilt = tr.q.iter().map(|q| q[2]).collect();
    let ax = tr.base_accel.iter().map(|a| a.x).collect();
    (tr.t, tilt, ax)
}

/// Seed 000's four conditions (subjects A and B at 1.2 and 0.8 m/s², Tables 3–4 trial 1 gains),
/// the response shape (pelvis tilt, positive = backward): settled on the seat before the onset;
/// during the acceleration the pelvis tilts in the direction of the inertial load (backward),
/// peaking 0.3–0.7 s after the onset, less than the apparent vertical leans (`atan(a/g)`: a
/// body leaning further would topple), never forward by more than half that peak; when the
/// acceleration ends the pelvis inclines forward (a rebound, its extreme within 0.5 s of the
/// end) and then returns toward the target (mean of the last second within 30 % of the peak).
/// The seed's "the pelvis inclines forward due to the acceleration and then returns to the
/// target posture" matches the rebound; its Fig. 6 axes are not in the text (docs/methods/sim.md,
/// "The response vs the seed"). Measured peaks 0.027 / 0.018 / 0.041 / 0.020 rad at 0.43 /
/// 0.38 / 0.55 / 0.43 s after the onset, rebounds −0.007 / −0.003 / −0.028 / −0.007 rad.
/// With the same gains the response scales with the input (small-deflection linearity):
/// peak(1.2)/peak(0.8) = 1.5 within 15 %.
#[test]
fn seed000_occupant_leans_with_the_load_rebounds_forward_and_returns_to_the_target() {
    let mut peaks = Vec::new();
    for name in ["A_1.2", "A_0.8", "B_1.2", "B_0.8"] {
        let path = format!("scenarios/seed000_{name}.toml");
        let text = std::fs::read_to_string(&path).unwrap();
        let (t, tilt, ax) = seed000_run(&text, &path);
        let a_max = ax.iter().copied().fold(0.0, f64::max);
        let on: Vec<usize> = (0..t.len()).filter(|&k| ax[k] > 1e-9).collect();
        let (k_on, k_off) = (on[0], *on.last().unwrap());
        assert!(
            tilt[k_on - 1].abs() < 1e-4,
            "{name}: not settled before the onset: {}",
            tilt[k_on - 1]
        );
        let argext = |r: std::ops::RangeInclusive<usize>, sign: f64| {
            r.max_by(|&i, &j| (sign * tilt[i]).total_cmp(&(sign * tilt[j])))
                .unwrap()
        };
        let k_peak = argext(k_on..=k_off, 1.0);
        let (peak, t_peak) = (tilt[k_peak], t[k_peak] - t[k_on - 1]);
        let trough = tilt[argext(k_on..=k_off, -1.0)];
        let lean = (a_max / 9.81).atan();
        assert!(
            peak > 0.0 && peak < lean,
            "{name}: peak tilt {peak} (apparent vertical {lean})"
        );
        assert!(
            (0.3..0.7).contains(&t_peak),
            "{name}: peak {t_peak} s after the onset"
        );
        assert!(
            trough > -0.5 * peak,
            "{name}: tilts forward against the load: {trough}"
        );
        // The forward rebound once the acceleration has ended.
        let k_reb = argext(k_off..=(k_off + 100).min(t.len() - 1), -1.0);
        let (rebound, t_reb) = (tilt[k_reb], t[k_reb] - t[k_off]);
        assert!(
            rebound < -0.1 * peak && t_reb < 0.5,
            "{name}: no forward rebound after the release: {rebound} at {t_reb} s"
        );
        // After the release the lagged controller may still swing about the target:
        // the mean over the last second is what has returned.
        let tail = &tilt[tilt.len() - 100..];
        let mean = tail.iter().sum::<f64>() / tail.len() as f64;
        assert!(
            mean.abs() < 0.3 * peak,
            "{name}: no return toward the target: mean {mean} vs peak {peak}"
        );
        eprintln!(
            "{name}: peak {peak:.4} rad {t_peak:.2} s after the onset, rebound {rebound:.4} rad {t_reb:.2} s after the end, last 1 s mean {mean:.4}"
        );
        peaks.push(peak);
    }
    let path = "scenarios/seed000_A_1.2.toml";
    let text = std::fs::read_to_string(path).unwrap();
    let slow = text
        .replace("accel = 1.2", "accel = 0.8")
        .replace("speed = 3.0", "speed = 2.0");
    let (_, tilt, _) = seed000_run(&slow, path);
    let peak_slow = tilt.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let ratio = peaks[0] / peak_slow;
    eprintln!("A, same gains: peak ratio 1.2/0.8 = {ratio:.3}");
    assert!((ratio / 1.5 - 1.0).abs() < 0.15, "ratio {ratio}");
}

/// Bad scenario files are errors naming the key: unknown keys (top level, in a table, in
/// a tagged profile), wrong types, bad values, unknown names, the wrong version.
#[test]
fn bad_scenario_files_name_the_key() {
    let path = "scenarios/seed000_A_1.2.toml";
    let good = std::fs::read_to_string(path).unwrap();
    assert!(Scenario::parse(&good, path).unwrap().build(path).is_ok());
    let cases: [(&str, &str, &str); 9] = [
        (
            "name = \"seed000_A_1.2\"",
            "name = \"x\"\nspeling = 1",
            "speling",
        ),
        ("rtol = 1e-7", "rtol = 1e-7\nrtoll = 1", "rtoll"),
        ("jerk = 6.0", "jerk = 6.0\nphase = 1.0", "phase"),
        ("stiffness = 6.0e5", "stiffness = \"stiff\"", "stiffness"),
        ("stiffness = 6.0e5", "stiffness = -6.0e5", "contact[0]"),
        (
            "frame = \"seat_front\"",
            "frame = \"seat_middle\"",
            "contact[0].frame",
        ),
        ("joint = \"lumbar\"", "joint = \"lumbarr\"", "element[0]"),
        (
            "integrator = \"dopri5\"",
            "integrator = \"euler\"",
            "sim.integrator",
        ),
        ("version = 1", "version = 2", "version"),
    ];
    for (from, to, key) in cases {
        assert!(good.contains(from), "{from}");
        let bad = good.replacen(from, to, 1);
        let e = Scenario::parse(&bad, path)
            .and_then(|s| s.build(path))
            .unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains(key) && msg.contains(path), "{to}: {msg}");
    }
    let bad = good.replacen("k1 = 545.2", "k1 = -545.2", 1);
    let msg = Scenario::parse(&bad, path)
        .unwrap()
        .build(path)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("controller") && msg.contains("gains"), "{msg}");
}

/// Rows of a Parquet table as `(frame, joint, dof-or-axes, value)` for the named columns.
fn parquet_rows(
    path: &std::path::Path,
    key: &str,
    sub: &str,
    value: &str,
) -> Vec<(i64, String, String, f64)> {
    use biodyn::table::{Column, Table};
    let t = Table::read_parquet(path).unwrap();
    let col = |n: &str| {
        &t.columns[t
            .names
            .iter()
            .position(|x| x == n)
            .unwrap_or_else(|| panic!("{n}"))]
    };
    let (Column::I64(fr), Column::Str(k), Column::Str(s), Column::F64(v)) =
        (col("frame"), col(key), col(sub), col(value))
    else {
        panic!("column types of {}", path.display())
    };
    (0..fr.len())
        .map(|i| (fr[i], k[i].clone(), s[i].clone(), v[i]))
        .collect()
}

/// `biodyn sim` on a 2 s seed-000 run: every table is written (CSV + Parquet), the TRC
/// reads back with the model's markers, and the joint loads that inverse dynamics
/// re-derives from the simulated q, q̇, q̈ (with the contact forces and the apparent
/// gravity) equal the torques the simulator applied (passive + actuator) at the lumbar
/// and neck hinges: RNEA ∘ ABA = identity. A blown-up run writes nothing.
#[test]
fn biodyn_sim_writes_tables_whose_inverse_dynamics_is_the_applied_torque() {
    let dir = std::env::temp_dir().join(format!("biodyn-sim-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string("scenarios/seed000_A_1.2.toml")
        .unwrap()
        .replace("t_end_s = 5.0", "t_end_s = 2.0");
    let scen = dir.join("short.toml");
    std::fs::write(&scen, &text).unwrap();
    let out = dir.join("out");
    let args = [
        "biodyn",
        "sim",
        scen.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    biodyn::cli::main_with_args(args).unwrap();
    for t in [
        "kinematics",
        "joint_loads",
        "com",
        "cop",
        "contacts",
        "actuators",
    ] {
        for ext in ["csv", "parquet"] {
            assert!(out.join(format!("{t}.{ext}")).is_file(), "{t}.{ext}");
        }
    }
    assert!(out.join("provenance.json").is_file());
    let trc = biodyn::io::trc::read_trc(out.join("markers.trc"), None).unwrap();
    assert_eq!(trc.markers.labels, ["C7", "SACR", "HEAD"]);
    assert_eq!(trc.markers.n_frames, 201);
    let loads = parquet_rows(
        &out.join("joint_loads.parquet"),
        "joint",
        "expressed_in",
        "mz",
    );
    let acts = parquet_rows(&out.join("actuators.parquet"), "joint", "dof", "tau_joint");
    let applied = |j: &str, k: i64| acts.iter().find(|r| r.0 == k && r.1 == j).unwrap().3;
    let (mut worst, mut peak) = (0.0f64, 0.0f64);
    for r in loads
        .iter()
        .filter(|r| r.2 == "child" && (r.1 == "lumbar" || r.1 == "neck"))
    {
        let tau = applied(&r.1, r.0);
        worst = worst.max((r.3 - tau).abs());
        peak = peak.max(tau.abs());
    }
    eprintln!("RNEA vs applied hinge torque: worst {worst:e} N·m of peak {peak} N·m");
    assert!(
        peak > 1.0 && worst < 1e-8 * peak.max(1.0),
        "worst {worst}, peak {peak}"
    );
    // One kinematics row per sample and DOF.
    let kin = parquet_rows(&out.join("kinematics.parquet"), "joint", "dof", "q");
    assert_eq!(kin.len(), 201 * 5);
    // A seat far too soft: blow-up naming time and body, no output folder.
    let soft = text.replace("stiffness = 6.0e5", "stiffness = 6.0e2");
    std::fs::write(&scen, soft).unwrap();
    let out2 = dir.join("out2");
    let args = [
        "biodyn",
        "sim",
        scen.to_str().unwrap(),
        "--out",
        out2.to_str().unwrap(),
        "--quiet",
    ];
    let e = biodyn::cli::main_with_args(args).unwrap_err();
    let msg = format!("{e:#}");
    assert!(
        msg.contains("blew up") && msg.contains("pelvis") && msg.contains("nothing was written"),
        "{msg}"
    );
    assert!(!out2.exists() && !out2.with_extension("partial").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `energy` body by body equals the joint-space forms: `T = ½ vᵀ M(q) v` (CRBA) and
/// `V_g = −m_total g·c_COM` (whole-body COM), on huston17 at random states.
#[test]
fn energy_matches_mass_matrix_and_whole_body_com() {
    let model = builtin::huston17().unwrap();
    let sim = SimModel::new(model.clone());
    let mut sd = sim.new_data();
    let mut data = Data::new(&model);
    let mut rng = StdRng::seed_from_u64(17);
    for _ in 0..5 {
        let (q, v) = random_state(&model, &mut rng, 0.5, 2.0);
        let e = energy(&sim, &mut sd, 0.0, &q, &v);
        let m = biodyn::dynamics::crba(&model, &mut data, &q).clone();
        let t = 0.5 * v.dot(&(&m * &v));
        assert!(
            (e.kinetic - t).abs() <= 1e-10 * (1.0 + t.abs()),
            "{} vs {t}",
            e.kinetic
        );
        let c = biodyn::dynamics::center_of_mass_position(&model, &mut data, &q);
        let vg = -model.total_mass() * sim.apparent_gravity(0.0).dot(&c);
        assert!(
            (e.gravity - vg).abs() <= 1e-10 * (1.0 + vg.abs()),
            "{} vs {vg}",
            e.gravity
        );
    }
}
