//! Criterion benchmarks of the forward simulator (`biodyn::sim`) on `huston17`, and the
//! comparison of biodyn's adaptive Dormand–Prince 5(4) with the `ode_solvers` crate's
//! `Dopri5` on the same problem (docs/methods/sim.md).
//!
//! Run: `cargo bench -p biodyn-benches --bench sim`. Before timing, the accuracy table
//! of the comparison (error against a tight reference, energy drift, evaluations) is
//! printed to stderr.
//!
//! * `huston17/rk4_1ms_1000_steps` — 1 s of fixed-step RK4 (dt = 1 ms) under gravity
//!   with a spring–damper on every spherical-joint axis: steps/s = 1000 / time.
//! * `huston17/eval`, `huston17/aba` — one right-hand side, and ABA alone, at that state.
//! * `adaptive/{biodyn,ode_solvers}_dopri5` — 1 s of the weightless tumbling huston17
//!   with joint springs (the energy test's problem) at rtol = atol = 1e-9.
//!   `ode_solvers` integrates only vectors, so it runs on the chart `(δ, v)` of
//!   `biodyn::sim::lie`, re-anchored `q ← q ⊕ δ` every 10 ms (a fresh solver per
//!   interval); biodyn's own integrator re-anchors every step.
//! * `seed000/identify_3x5s` — the identification benchmark: k₁, c₁, k₂, c₂, τ of
//!   seed 000 fitted (`biodyn::sim::identify`, the shipped `[identify]` search without the
//!   profile intervals) to three synthetic 5 s trials of subject A (1.15, 1.2, 1.25 m/s²,
//!   1 mm marker noise). One run with the profile intervals is timed and printed first.
//!   Filter: `cargo bench -p biodyn-benches --bench sim -- seed000`.

use std::cell::RefCell;
use std::hint::black_box;

use biodyn::model::{Model, builtin};
use biodyn::sim::identify::{Trial, identify, simulate_markers};
use biodyn::sim::lie::chart_rate;
use biodyn::sim::scenario::Scenario;
use biodyn::sim::{
    BaseMotion, BaseProfile, Integrator, JointLaw, SimData, SimModel, SimOptions, energy, simulate,
};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DVector, Vector3};

/// huston17 with a spring (and optionally a damper) on every spherical-joint axis;
/// weightless when `weightless` (the base falls freely).
fn huston_sim(weightless: bool, damping: f64) -> SimModel {
    let model = builtin::huston17().unwrap();
    let mut sim = SimModel::new(model.clone());
    if weightless {
        sim.set_base(BaseMotion::along(
            Vector3::z(),
            BaseProfile::Constant { accel: -9.81 },
        ))
        .unwrap();
    }
    for b in model.bodies().iter().skip(1) {
        for axis in 0..3 {
            let law = JointLaw::SpringDamper {
                stiffness: 40.0,
                damping,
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
    sim
}

/// A deterministic initial state: joints bent by up to 0.3 rad, velocities up to 1.5.
fn initial_state(m: &Model) -> (DVector<f64>, DVector<f64>) {
    let nv = m.nv();
    let d = DVector::from_fn(nv, |i, _| 0.3 * ((i as f64) * 0.37).sin());
    let v = DVector::from_fn(nv, |i, _| 1.5 * ((i as f64) * 0.71).cos());
    (m.integrate(&m.neutral(), &d, 1.0), v)
}

fn biodyn_run(
    sim: &SimModel,
    sd: &mut SimData,
    q0: &DVector<f64>,
    v0: &DVector<f64>,
    tol: f64,
) -> (DVector<f64>, DVector<f64>, usize) {
    let opts = SimOptions {
        t_end: 1.0,
        output_rate: 1.0,
        integrator: Integrator::DormandPrince {
            rtol: tol,
            atol: tol,
            h_max: 0.01,
        },
    };
    let tr = simulate(sim, sd, q0, v0, &opts, &mut |_| {}).unwrap();
    (tr.q[1].clone(), tr.v[1].clone(), tr.stats.evaluations)
}

/// The chart ODE `(δ, v)' = (dexp⁻¹_δ v, ABA(q_a ⊕ δ, v))` for `ode_solvers`.
struct Chart<'a> {
    sim: &'a SimModel,
    sd: &'a RefCell<SimData>,
    anchor: DVector<f64>,
    q: RefCell<DVector<f64>>,
}

impl ode_solvers::System<f64, DVector<f64>> for Chart<'_> {
    fn system(&self, t: f64, y: &DVector<f64>, dy: &mut DVector<f64>) {
        let m = self.sim.model();
        let nv = m.nv();
        let delta = y.rows(0, nv).into_owned();
        let v = y.rows(nv, nv).into_owned();
        let mut q = self.q.borrow_mut();
        m.integrate_into(&self.anchor, &delta, 1.0, &mut q);
        let mut sd = self.sd.borrow_mut();
        self.sim.eval(&mut sd, t, &q, &v, None).unwrap();
        chart_rate(
            m,
            delta.as_slice(),
            v.as_slice(),
            &mut dy.as_mut_slice()[..nv],
        );
        dy.rows_mut(nv, nv).copy_from(&sd.data.ddq);
    }
}

fn ode_solvers_run(
    sim: &SimModel,
    sd: &RefCell<SimData>,
    q0: &DVector<f64>,
    v0: &DVector<f64>,
    tol: f64,
) -> Result<(DVector<f64>, DVector<f64>, usize), String> {
    let m = sim.model();
    let nv = m.nv();
    let (mut q, mut v) = (q0.clone(), v0.clone());
    let mut evals = 0;
    let n_intervals: usize = std::env::var("SIM_CHART_INTERVALS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100);
    let interval = 1.0 / n_intervals as f64;
    for k in 0..n_intervals {
        let t0 = k as f64 * interval;
        let mut y = DVector::zeros(2 * nv);
        y.rows_mut(nv, nv).copy_from(&v);
        let chart = Chart {
            sim,
            sd,
            anchor: q.clone(),
            q: RefCell::new(q.clone()),
        };
        let mut solver = ode_solvers::Dopri5::new(chart, t0, t0 + interval, interval, y, tol, tol);
        // Sparse output: every accepted step, the last one at the interval's end.
        solver.set_output(ode_solvers::dop_shared::OutputType::Sparse);
        let stats = solver
            .integrate()
            .map_err(|e| format!("interval {k} (t = {t0:.2} s): {e:?}"))?;
        evals += stats.num_eval as usize;
        let y1 = solver.y_out().last().unwrap().clone();
        let delta = y1.rows(0, nv).into_owned();
        q = m.integrate(&q, &delta, 1.0);
        m.normalize(&mut q);
        v = y1.rows(nv, nv).into_owned();
    }
    Ok((q, v, evals))
}

fn bench(c: &mut Criterion) {
    // Accuracy of both adaptive integrators against a tight biodyn reference.
    let sim = huston_sim(true, 0.0);
    let mut sd = sim.new_data();
    let cell = RefCell::new(sim.new_data());
    let (q0, v0) = initial_state(sim.model());
    let (q_ref, v_ref, _) = biodyn_run(&sim, &mut sd, &q0, &v0, 1e-13);
    let e0 = energy(&sim, &mut sd, 0.0, &q0, &v0).total();
    eprintln!("tol     integrator    |q − q_ref|∞   |v − v_ref|∞   energy drift   evaluations");
    for tol in [1e-6, 1e-9] {
        for name in ["biodyn", "ode_solvers"] {
            let run = if name == "biodyn" {
                Ok(biodyn_run(&sim, &mut sd, &q0, &v0, tol))
            } else {
                ode_solvers_run(&sim, &cell, &q0, &v0, tol)
            };
            let (q, v, evals) = match run {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("{tol:e}  {name:<12}  failed: {e}");
                    continue;
                }
            };
            let e1 = energy(&sim, &mut sd, 1.0, &q, &v).total();
            let dq = sim.model().difference(&q_ref, &q).amax();
            let dv = (&v - &v_ref).amax();
            eprintln!(
                "{tol:e}  {name:<12}  {dq:.3e}      {dv:.3e}      {:.3e}      {evals}",
                ((e1 - e0) / e0).abs()
            );
        }
    }

    let mut g = c.benchmark_group("adaptive");
    g.sample_size(10);
    g.bench_function("biodyn_dopri5", |b| {
        b.iter(|| black_box(biodyn_run(&sim, &mut sd, &q0, &v0, 1e-9)))
    });
    if ode_solvers_run(&sim, &cell, &q0, &v0, 1e-9).is_ok() {
        g.bench_function("ode_solvers_dopri5", |b| {
            b.iter(|| black_box(ode_solvers_run(&sim, &cell, &q0, &v0, 1e-9)))
        });
    }
    g.finish();

    let sim = huston_sim(false, 0.5);
    let mut sd = sim.new_data();
    let mut g = c.benchmark_group("huston17");
    g.sample_size(20);
    let opts = SimOptions {
        t_end: 1.0,
        output_rate: 10.0,
        integrator: Integrator::Rk4 { dt: 1e-3 },
    };
    // One right-hand side (48 elements + ABA) and ABA alone, at the same state.
    g.bench_function("eval", |b| {
        b.iter(|| {
            sim.eval(&mut sd, 0.0, &q0, &v0, None).unwrap();
            black_box(sd.data.ddq[0])
        })
    });
    let tau = DVector::zeros(sim.model().nv());
    let mut data = biodyn::model::Data::new(sim.model());
    g.bench_function("aba", |b| {
        b.iter(|| black_box(biodyn::dynamics::aba(sim.model(), &mut data, &q0, &v0, &tau, &[])[0]))
    });
    g.bench_function("rk4_1ms_1000_steps", |b| {
        b.iter(|| {
            black_box(
                simulate(&sim, &mut sd, &q0, &v0, &opts, &mut |_| {})
                    .unwrap()
                    .stats
                    .steps,
            )
        })
    });
    // Pure rigid-body dynamics under gravity (no force elements, no contacts): the model
    // MuJoCo steps in `scripts/peers/mujoco_step.py` (biodyn's own MJCF export of huston17,
    // RK4, 1 ms, the same kind of initial state), for the side-by-side in docs/benchmarks.md.
    let rigid = SimModel::new(builtin::huston17().unwrap());
    let mut rd = rigid.new_data();
    g.bench_function("rk4_1ms_rigid_1000_steps", |b| {
        b.iter(|| {
            black_box(
                simulate(&rigid, &mut rd, &q0, &v0, &opts, &mut |_| {})
                    .unwrap()
                    .stats
                    .steps,
            )
        })
    });
    g.finish();
}

/// Three synthetic 5 s trials of seed 000 subject A (the integration test's set-up) and
/// the scenario they are fitted with.
fn seed000_trials(profile: bool) -> (Scenario, Vec<Trial>) {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenarios/seed000_A_1.2.toml"
    );
    let base = std::fs::read_to_string(path).unwrap();
    let base = if profile {
        base
    } else {
        base.replace("profile = true", "profile = false")
    };
    let truth = [566.3, 1295.1, 44.29, 992.8, 1.34];
    // xorshift64* + Box–Muller: 1 mm Gaussian noise, deterministic.
    let mut state = 0x9E37_79B9_7F4A_7C15_u64;
    let mut uniform = || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        ((state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let mut trials = Vec::new();
    let mut sc0 = None;
    for a in ["1.15", "1.2", "1.25"] {
        let text = base.replace("accel = 1.2", &format!("accel = {a}"));
        let sc = Scenario::parse(&text, path).unwrap();
        let built = sc.build(path).unwrap();
        let mut m = Vec::new();
        simulate_markers(&sc, &built, truth, &mut m).unwrap();
        for x in &mut m {
            for c in x.iter_mut() {
                let (u, v) = (uniform(), uniform());
                *c += 1e-3 * (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos();
            }
        }
        trials.push(Trial {
            name: format!("a{a}"),
            built,
            markers: m,
        });
        sc0.get_or_insert(sc);
    }
    (sc0.unwrap(), trials)
}

fn bench_seed000(c: &mut Criterion) {
    let (sc, trials) = seed000_trials(true);
    let t0 = std::time::Instant::now();
    let fit = identify(&sc, &trials).unwrap();
    eprintln!(
        "seed000 identification with profile intervals: {:.1} s, {} evaluations, fit {:?}",
        t0.elapsed().as_secs_f64(),
        fit.evaluations,
        fit.params
    );
    let (sc, trials) = seed000_trials(false);
    let mut g = c.benchmark_group("seed000");
    g.sample_size(10);
    g.bench_function("identify_3x5s", |b| {
        b.iter(|| black_box(identify(&sc, &trials).unwrap().cost))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_group!(seed000, bench_seed000);
criterion_main!(benches, seed000);
