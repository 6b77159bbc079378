//! Seed 003's standing passenger in forward simulation: the drive-away scenario with
//! the PD posture baseline keeps every foot contact force inside the friction cone
//! (eqs. 13–14), starts from a static equilibrium whose forces balance the weight,
//! and reports the hand force and the CoP-to-base-of-support distance.

use std::path::Path;

use biodyn::sim::scenario::Scenario;
use biodyn::sim::support::{center_of_pressure, convex_hull_into, signed_distance};
use biodyn::sim::{ContactKind, simulate};
use nalgebra::{Vector2, Vector3};

fn column(path: &Path, name: &str) -> Result<Vec<f64>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let k = header
        .iter()
        .position(|h| *h == name)
        .ok_or_else(|| format!("no column {name}"))?;
    lines
        .map(|l| {
            l.split(',')
                .nth(k)
                .unwrap()
                .parse::<f64>()
                .map_err(|e| e.to_string())
        })
        .collect()
}

#[test]
fn passenger_driveaway_contacts_stay_in_the_friction_cone() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let file = root.join("seed003_I_pd.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    let mut sc = Scenario::parse(&text, "seed003_I_pd.toml").unwrap();
    // The first 0.6 s of the ramp (to 1.8 m/s²): long enough for the toes to lift.
    sc.sim.t_end_s = 1.1;
    let built = sc
        .build_with("seed003_I_pd.toml", &mut |f: &str, c: &str| {
            column(&root.join(f), c)
        })
        .unwrap();
    let sim = &built.sim;
    assert_eq!(sim.contacts().len(), 6);
    assert_eq!(sim.bushings().len(), 1);
    let mut sd = sim.new_data();
    let tr = simulate(
        sim,
        &mut sd,
        &built.q0,
        &built.v0,
        &built.options,
        &mut |_| {},
    )
    .unwrap();
    let m = sim.model();
    let weight = m.total_mass() * 9.81;
    // At the equilibrium start the floor and the rail carry the weight exactly.
    let total: Vector3<f64> =
        tr.contact[0].iter().map(|c| c.force).sum::<Vector3<f64>>() + tr.bushing[0][0].force;
    let mg = -m.gravity() * m.total_mass();
    assert!((total - mg).norm() < 1e-6 * weight, "{total:?} vs {mg:?}");
    let (mut max_use, mut max_hand): (f64, f64) = (0.0, 0.0);
    let (mut scratch, mut hull) = (Vec::new(), Vec::new());
    let mut dist0 = f64::NAN;
    for k in 0..tr.t.len() {
        for (i, c) in sim.contacts().iter().enumerate() {
            let f = &tr.contact[k][i];
            let ContactKind::Floor { friction, .. } = c.kind else {
                panic!("floor contacts")
            };
            assert_eq!(friction, 0.8);
            let n = c.normal.as_ref();
            let fn_ = n.dot(&f.force);
            let ft = (f.force - n * fn_).norm();
            // Eq. 13: unilateral; eq. 14: inside the cone.
            assert!(fn_ >= 0.0 && (fn_ - f.normal).abs() < 1e-9 * weight);
            assert!(
                ft <= friction * fn_ * (1.0 + 1e-12),
                "t {} {}: {ft} > 0.8·{fn_}",
                tr.t[k],
                c.name
            );
            if fn_ > 1.0 {
                max_use = max_use.max(ft / (friction * fn_));
            }
        }
        max_hand = max_hand.max(tr.bushing[k][0].force.norm());
        if k == 0 {
            let pts: Vec<Vector2<f64>> = tr.contact_point[0]
                .iter()
                .map(|p| Vector2::new(p.x, p.y))
                .collect();
            convex_hull_into(&pts, &mut scratch, &mut hull);
            let normals: Vec<f64> = tr.contact[0].iter().map(|c| c.normal).collect();
            let cop = center_of_pressure(&tr.contact_point[0], &normals).unwrap();
            dist0 = signed_distance(&hull, &cop);
        }
    }
    println!(
        "passenger40 I + PD, 1.1 s: max friction use {max_use:.3}, max hand force {max_hand:.1} N, CoP–BoS distance at rest {:.1} mm, {} steps",
        dist0 * 1e3,
        tr.stats.steps
    );
    // The feet do carry the drive-away in friction, and the hand pulls.
    assert!(max_use > 0.3, "friction use {max_use}");
    assert!(max_hand > 30.0);
    // Standing still, the CoP lies inside the base of support.
    assert!(dist0 > 0.02, "{dist0}");
}
