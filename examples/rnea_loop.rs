//! Profiling helper: run RNEA (or ABA, CRBA) on `human42` in a tight loop (`perf record` /
//! `valgrind --tool=callgrind` target).
//!
//! `cargo run --release --example rnea_loop -- 2000000 [rnea|aba|crba]`

use biodyn::dynamics::{aba, crba, rnea};
use biodyn::model::{Data, builtin};
use nalgebra::DVector;

fn main() {
    let mut args = std::env::args().skip(1);
    let n: usize = args
        .next()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let algo = args.next().unwrap_or_else(|| "rnea".to_string());
    let model = builtin::human42().expect("human42 builds");
    let mut data = Data::new(&model);
    let mut q = DVector::from_fn(model.nq(), |i, _| ((i as f64) * 0.37).sin() * 0.4);
    model.normalize(&mut q);
    let v = DVector::from_fn(model.nv(), |i, _| ((i as f64) * 0.71).cos());
    let a = DVector::from_fn(model.nv(), |i, _| ((i as f64) * 1.3).sin());
    let t = std::time::Instant::now();
    let mut acc = 0.0;
    for _ in 0..n {
        acc += match algo.as_str() {
            "rnea" => rnea(&model, &mut data, &q, &v, &a, &[])[7],
            "aba" => aba(&model, &mut data, &q, &v, &a, &[])[7],
            "crba" => crba(&model, &mut data, &q)[(7, 7)],
            other => panic!("unknown algorithm {other:?}: rnea, aba or crba"),
        };
    }
    let dt = t.elapsed().as_secs_f64() / n as f64;
    println!("{algo}: {:.1} ns per call ({acc:.3})", dt * 1e9);
}
