//! Seed 004: the seated huston17 vibration study (scenarios/seed004_*.toml).

use biodyn::sim::scenario::Scenario;
use biodyn::sim::vibration::{TransPoint, frequency_grid, linearised_transmissibility, resonance};
use nalgebra::Vector3;

fn scenario(name: &str) -> (Scenario, String) {
    let path = format!("{}/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    (Scenario::parse(&text, &path).unwrap(), path)
}

fn points(sc: &Scenario, model: &biodyn::model::Model) -> Vec<TransPoint> {
    sc.transmissibility
        .as_ref()
        .unwrap()
        .points
        .iter()
        .map(|p| TransPoint {
            name: p.name.clone(),
            frame: model.frame_index(&p.frame).unwrap(),
        })
        .collect()
}

#[test]
fn explore_erect() {
    let (sc, path) = scenario(&std::env::var("SC").unwrap_or("seed004_erect".into()));
    let built = sc.build(&path).unwrap();
    let mut sd = built.sim.new_data();
    let pts = points(&sc, built.sim.model());
    let freqs = frequency_grid(1.0, 20.0, 0.1);
    let (_lin, curves) =
        linearised_transmissibility(&built.sim, &mut sd, &built.q0, &Vector3::z(), &pts, &freqs)
            .unwrap();
    built
        .sim
        .eval(&mut sd, 0.0, &built.q0, &built.v0, None)
        .unwrap();
    for c in &sd.contact {
        eprintln!("contact N {:.1} d {:.4}", c.normal, c.penetration);
    }
    for (p, c) in pts.iter().zip(&curves) {
        eprintln!("{}: {:?}", p.name, resonance(c));
        for s in c.iter().step_by(10) {
            eprintln!("  {:.1} {:.3} {:.2}", s.freq_hz, s.magnitude, s.phase_rad);
        }
    }
}

fn mid_res(sc: &Scenario, path: &str) -> (f64, f64) {
    let built = sc.build(path).unwrap();
    let mut sd = built.sim.new_data();
    let pts = points(sc, built.sim.model());
    let freqs = frequency_grid(1.0, 20.0, 0.05);
    let (lin, curves) =
        linearised_transmissibility(&built.sim, &mut sd, &built.q0, &Vector3::z(), &pts, &freqs)
            .unwrap();
    let ev = lin.a.complex_eigenvalues();
    let mut modes: Vec<(f64, f64)> = ev
        .iter()
        .filter(|z| z.im > 0.0)
        .map(|z| (z.norm() / std::f64::consts::TAU, -z.re / z.norm()))
        .filter(|m| m.0 < 12.0)
        .collect();
    modes.sort_by(|a, b| a.0.total_cmp(&b.0));
    eprintln!("  modes < 12 Hz (f, zeta): {modes:.2?}");
    resonance(&curves[1]).unwrap()
}

#[test]
fn explore_sensitivity() {
    let (sc, path) = scenario("seed004_erect");
    eprintln!("base {:?}", mid_res(&sc, &path));
    for i in 0..sc.joint_set.len() {
        let mut s2 = sc.clone();
        s2.joint_set[i].stiffness = s2.joint_set[i].stiffness.map(|k| k * 10.0);
        eprintln!(
            "{:?} x10: {:?}",
            sc.joint_set[i].joints,
            mid_res(&s2, &path)
        );
    }
    let mut s2 = sc.clone();
    for c in s2.contact.iter_mut() {
        c.tangential_stiffness *= 10.0;
    }
    eprintln!("tangential x10: {:?}", mid_res(&s2, &path));
}

#[test]
fn explore_sweep() {
    use biodyn::sim::vibration::{Chirp, swept_transmissibility};
    use biodyn::sim::{BaseMotion, BaseProfile, simulate};
    let (sc, path) = scenario(&std::env::var("SC").unwrap_or("seed004_erect".into()));
    let mut built = sc.build(&path).unwrap();
    let dur: f64 = std::env::var("DUR")
        .map(|s| s.parse().unwrap())
        .unwrap_or(60.0);
    let (f0, f1): (f64, f64) = (2.0, 15.0);
    let chirp = Chirp {
        t0: 0.5,
        amplitude: 0.980665,
        f0_hz: f0,
        f1_hz: f1,
        duration: dur,
    };
    built
        .sim
        .set_base(BaseMotion::along(
            Vector3::z(),
            BaseProfile::SweptSine {
                t0: chirp.t0,
                amplitude: chirp.amplitude,
                f0_hz: f0,
                f1_hz: f1,
                duration: dur,
            },
        ))
        .unwrap();
    built.options.t_end = chirp.t0 + dur;
    let mut sd = built.sim.new_data();
    let t = std::time::Instant::now();
    let tr = simulate(
        &built.sim,
        &mut sd,
        &built.q0,
        &built.v0,
        &built.options,
        &mut |_| {},
    )
    .unwrap();
    eprintln!(
        "sim {:.2} s, {} steps, {} events",
        t.elapsed().as_secs_f64(),
        tr.stats.steps,
        tr.events.len()
    );
    let pts = points(&sc, built.sim.model());
    let freqs = frequency_grid(2.5, 14.5, 0.25);
    let sw = swept_transmissibility(
        &built.sim,
        &mut sd,
        &tr,
        &chirp,
        &Vector3::z(),
        &pts,
        &freqs,
        6.0,
    );
    let (_, li) =
        linearised_transmissibility(&built.sim, &mut sd, &built.q0, &Vector3::z(), &pts, &freqs)
            .unwrap();
    for (k, p) in pts.iter().enumerate() {
        eprintln!(
            "{} lin {:?} sweep {:?}",
            p.name,
            resonance(&li[k]),
            resonance(&sw[k])
        );
        for (a, b) in sw[k].iter().zip(&li[k]) {
            eprintln!(
                "  {:.2} sweep {:.4} lin {:.4} err {:+.4} dphase {:+.4}",
                a.freq_hz,
                a.magnitude,
                b.magnitude,
                a.magnitude / b.magnitude - 1.0,
                a.phase_rad - b.phase_rad
            );
        }
    }
}
