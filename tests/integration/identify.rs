//! `biodyn::sim::identify`: seed 000's intention gains recovered from synthetic trials.

use biodyn::sim::identify::{PARAMS, Trial, identify, simulate_markers, simulate_markers_with};
use biodyn::sim::scenario::Scenario;
use biodyn::sim::{Integrator, SimOptions};

use super::rng::StdRng;

/// The scenario the identification test fits: seed 000 subject A at 1.2 m/s², 5 s.
const PATH: &str = "scenarios/seed000_A_1.2.toml";
/// Table 3, subject A, condition 1, trial 3.
const TRUTH: [f64; 5] = [566.3, 1295.1, 44.29, 992.8, 1.34];

/// RK4 at the identification's step against DOPRI5 at 1e-10 on the truth: the largest
/// marker difference over 5 s must be far below the 1 mm noise (< 0.05 mm), and shrink
/// 16-fold at half the step (fourth order: the reference is converged). Measured:
/// 4.8e-9 m at 5 ms, 3.0e-10 m at 2.5 ms; at 10 ms RK4 blows up at 4.97 s (seat contact).
#[test]
fn identification_step_is_accurate_against_the_noise() {
    let text = std::fs::read_to_string(PATH).unwrap();
    let sc = Scenario::parse(&text, PATH).unwrap();
    let built = sc.build(PATH).unwrap();
    let dt = sc.identify.as_ref().unwrap().dt_s.unwrap();
    let fine = SimOptions {
        integrator: Integrator::DormandPrince {
            rtol: 1e-10,
            atol: 1e-12,
            h_max: 0.002,
        },
        ..built.options
    };
    let mut reference = Vec::new();
    simulate_markers_with(&sc, &built, &fine, TRUTH, &mut reference).unwrap();
    let nm = 3;
    let signal = reference
        .iter()
        .enumerate()
        .map(|(k, p)| (p - reference[k % nm]).norm())
        .fold(0.0, f64::max);
    let (mut err, mut half_err) = (0.0, 0.0);
    for step in [dt, 0.5 * dt] {
        let rk4 = SimOptions {
            integrator: Integrator::Rk4 { dt: step },
            ..built.options
        };
        let mut m = Vec::new();
        simulate_markers_with(&sc, &built, &rk4, TRUTH, &mut m).unwrap();
        let e = reference
            .iter()
            .zip(&m)
            .map(|(p, q)| (p - q).norm())
            .fold(0.0, f64::max);
        eprintln!(
            "RK4 dt {step} s vs DOPRI5 1e-10: max marker error {e:.3e} m (largest marker excursion {signal:.3e} m)"
        );
        if step == dt {
            err = e;
        } else {
            half_err = e;
        }
    }
    assert!(err < 5e-5, "{err}");
    assert!(signal > 0.01, "{signal}");
    // Fourth order: halving the step divides the error by ≈ 16.
    let ratio = err / half_err;
    assert!((10.0..25.0).contains(&ratio), "ratio {ratio}");
}

/// Three synthetic 5 s trials of seed 000 subject A (seat accelerations 1.15, 1.2 and
/// 1.25 m/s², the gains of Table 3 condition 1 trial 3) with 1 mm Gaussian marker noise:
/// the fit reaches the noise floor (RMS per coordinate 1 mm ± 10 %); the determined
/// gains come back within 10 %, the undetermined ones are reported as such; every 95 %
/// profile interval holds the truth.
#[test]
fn identification_recovers_seed000_gains_within_10_percent() {
    let base = std::fs::read_to_string(PATH).unwrap();
    let mut rng = StdRng::seed_from_u64(16);
    let mut gauss = || {
        let (u, v): (f64, f64) = (rng.random_range(1e-12..1.0), rng.random_range(0.0..1.0));
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    };
    let mut trials = Vec::new();
    let mut sc0 = None;
    for a in ["1.15", "1.2", "1.25"] {
        let text = base.replace("accel = 1.2", &format!("accel = {a}"));
        let sc = Scenario::parse(&text, PATH).unwrap();
        let built = sc.build(PATH).unwrap();
        let mut m = Vec::new();
        simulate_markers(&sc, &built, TRUTH, &mut m).unwrap();
        for x in &mut m {
            for c in x.iter_mut() {
                *c += 1e-3 * gauss();
            }
        }
        trials.push(Trial {
            name: format!("a{a}"),
            built,
            markers: m,
        });
        sc0.get_or_insert(sc);
    }
    let sc = sc0.unwrap();
    let t0 = std::time::Instant::now();
    let fit = identify(&sc, &trials).unwrap();
    let secs = t0.elapsed().as_secs_f64();
    for i in 0..5 {
        eprintln!(
            "{:>4}: true {:9.3}  fit {:9.3} ({:+6.1} %)  profile 95 % [{:9.3}, {:9.3}]  Wald [{:9.3}, {:9.3}]  {}",
            PARAMS[i],
            TRUTH[i],
            fit.params[i],
            100.0 * (fit.params[i] / TRUTH[i] - 1.0),
            fit.ci95[i][0],
            fit.ci95[i][1],
            fit.wald95[i][0],
            fit.wald95[i][1],
            if fit.poorly_determined[i] {
                "poorly determined"
            } else {
                ""
            }
        );
    }
    eprintln!(
        "cost {:.4e} (Nelder–Mead {:.4e}), rms {:.4} mm, starts {:?}, LM {} iterations, {} evaluations, {secs:.1} s",
        fit.cost,
        fit.nm_cost,
        fit.rms_m * 1e3,
        fit.start_costs,
        fit.lm_iterations,
        fit.evaluations
    );
    assert!((fit.rms_m / 1e-3 - 1.0).abs() < 0.1, "rms {}", fit.rms_m);
    for i in 0..5 {
        let [lo, hi] = fit.ci95[i];
        assert!(
            lo <= TRUTH[i] && TRUTH[i] <= hi,
            "{}: {} not in [{lo}, {hi}]",
            PARAMS[i],
            TRUTH[i]
        );
        if !fit.poorly_determined[i] {
            assert!(
                (fit.params[i] / TRUTH[i] - 1.0).abs() < 0.1,
                "{}: {} vs {}",
                PARAMS[i],
                fit.params[i],
                TRUTH[i]
            );
        }
    }
    // What these trials determine (docs/methods/sim.md): k1, c1, c2 and τ, each within
    // 10 % (above); k2 (the head-angle stiffness) not — a flag on everything would
    // otherwise pass the loop above.
    let determined: Vec<bool> = fit.poorly_determined.iter().map(|p| !p).collect();
    assert_eq!(
        determined,
        [true, true, false, true, true],
        "determined k1, c1, k2, c2, tau"
    );
}
