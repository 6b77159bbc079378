//! Cost driver for the GCV smoothing spline (issue 14): smooths a 10 s, 150 Hz trial of
//! 28 markers × 3 coordinates (smooth movement plus 1 mm noise, a few gaps), every run
//! between gaps with its own GCV choice, as `[markers] cutoff_hz = "gcv"` does.
//!
//! `cargo run --release --example gcv_cost -- [REPEATS]`; for instruction counts
//! `valgrind --tool=callgrind target/release/examples/gcv_cost 1`.

use biodyn::signal::{SmoothingSpline, SplineSmoothing};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let repeats: usize = std::env::args()
        .nth(1)
        .map(|a| a.parse())
        .transpose()?
        .unwrap_or(1);
    let fs = 150.0;
    let n = 1500;
    let channels = 28 * 3;
    // Deterministic pseudo-random noise (xorshift, uniform scaled to 1 mm rms).
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut noise = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 12f64.sqrt() * 1e-3
    };
    let mut trial = vec![vec![0.0; n]; channels];
    for (c, x) in trial.iter_mut().enumerate() {
        let f = 0.2 + 0.03 * c as f64;
        for (k, v) in x.iter_mut().enumerate() {
            let t = k as f64 / fs;
            *v = 0.3 * (2.0 * std::f64::consts::PI * f * t).sin() + 0.05 * t + noise();
        }
        // A gap in every fourth channel.
        if c % 4 == 0 {
            let g0 = 300 + 10 * c;
            x[g0..g0 + 20].fill(f64::NAN);
        }
    }
    let mut spline = SmoothingSpline::new(fs)?;
    let (mut s, mut d1, mut d2) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut check = 0.0;
    let start = std::time::Instant::now();
    for _ in 0..repeats {
        for x in &trial {
            spline.smooth_gaps_into(x, SplineSmoothing::Gcv, &mut s, &mut d1, &mut d2)?;
            check += s.iter().filter(|v| v.is_finite()).sum::<f64>();
        }
    }
    let dt = start.elapsed().as_secs_f64() / repeats as f64;
    println!(
        "{channels} channels x {n} samples: {:.2} ms per trial (single thread), checksum {check:.12e}",
        dt * 1e3
    );
    Ok(())
}
