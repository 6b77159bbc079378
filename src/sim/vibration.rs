//! Seat-to-body transmissibility of a seated model (seed 004): the same points read two
//! independent ways, and their resonances.
//!
//! * **linearised**: [`super::response::linearise`] about the static equilibrium, then
//!   `T(ω) = e·d − ω² e·C(iωI − A)⁻¹B` per point ([`Linearised::transmissibility`]).
//! * **sweep**: a simulated response to a linear chirp, the point's absolute
//!   acceleration along `e` read by [`super::response::sweep_transmissibility`].
//!
//! Both give `(f Hz, |T|, phase rad)` rows per point; [`resonance`] finds the peak of a
//! point's magnitude curve (the grid maximum refined by a parabola through it and its
//! two neighbours). Magnitudes are acceleration ratios (dimensionless), the phase is of
//! the response relative to the input `sin ψ(t)`.

use nalgebra::Vector3;

use super::response::{Linearised, frame_absolute_acceleration, linearise, sweep_transmissibility};
use super::{SimData, SimError, SimModel, Trajectory};

/// One transmissibility sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransSample {
    /// Frequency (Hz).
    pub freq_hz: f64,
    /// `|T|`: response over input acceleration amplitude.
    pub magnitude: f64,
    /// Phase of the response relative to the input (rad).
    pub phase_rad: f64,
}

/// A response point: its label, model frame index and the direction its acceleration
/// is read along (base frame; `None`: the input direction).
#[derive(Debug, Clone, PartialEq)]
pub struct TransPoint {
    pub name: String,
    pub frame: usize,
    pub response: Option<Vector3<f64>>,
}

/// A linear chirp input `amplitude · sin ψ(t)` (m/s², Hz, s), as in
/// [`super::BaseProfile::SweptSine`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chirp {
    pub t0: f64,
    pub amplitude: f64,
    pub f0_hz: f64,
    pub f1_hz: f64,
    pub duration: f64,
}

/// The frequency grid `from, from + step, …, ≤ to` (Hz).
pub fn frequency_grid(from_hz: f64, to_hz: f64, step_hz: f64) -> Vec<f64> {
    let n = ((to_hz - from_hz) / step_hz + 1e-9).floor() as usize;
    (0..=n).map(|i| from_hz + step_hz * i as f64).collect()
}

/// Linearised transmissibility of each point along `direction` at `freqs_hz`, about
/// the equilibrium `q_eq`. Returns the linearisation too.
pub fn linearised_transmissibility(
    sim: &SimModel,
    sd: &mut SimData,
    q_eq: &nalgebra::DVector<f64>,
    direction: &Vector3<f64>,
    points: &[TransPoint],
    freqs_hz: &[f64],
) -> Result<(Linearised, Vec<Vec<TransSample>>), SimError> {
    let lin = linearise(sim, sd, q_eq, direction)?;
    let mut out = Vec::with_capacity(points.len());
    for p in points {
        let e = p.response.map_or(lin.direction, |r| r.normalize());
        let c = lin.position_jacobian(sim, sd, p.frame);
        let mut rows = Vec::with_capacity(freqs_hz.len());
        for &f in freqs_hz {
            let (re, im) = lin
                .transmissibility(&c, &e, std::f64::consts::TAU * f)
                .ok_or_else(|| SimError::BadParameter {
                    what: format!("transmissibility of '{}'", p.name),
                    message: format!("iωI − A is singular at {f} Hz"),
                })?;
            rows.push(TransSample {
                freq_hz: f,
                magnitude: re.hypot(im),
                phase_rad: im.atan2(re),
            });
        }
        out.push(rows);
    }
    Ok((lin, out))
}

/// Sweep transmissibility of each point from a trajectory under `chirp` along
/// `direction`: frequencies whose reading window leaves the sweep are dropped.
#[allow(clippy::too_many_arguments)]
pub fn swept_transmissibility(
    sim: &SimModel,
    sd: &mut SimData,
    tr: &Trajectory,
    chirp: &Chirp,
    direction: &Vector3<f64>,
    points: &[TransPoint],
    freqs_hz: &[f64],
    cycles: f64,
) -> Vec<Vec<TransSample>> {
    points
        .iter()
        .map(|p| {
            let e = p.response.unwrap_or(*direction).normalize();
            let y: Vec<f64> = frame_absolute_acceleration(sim, sd, tr, p.frame)
                .iter()
                .map(|a| a.dot(&e))
                .collect();
            sweep_transmissibility(
                &tr.t,
                &y,
                chirp.t0,
                chirp.amplitude,
                chirp.f0_hz,
                chirp.f1_hz,
                chirp.duration,
                freqs_hz,
                cycles,
            )
            .into_iter()
            .flatten()
            .map(|(f, m, ph)| TransSample {
                freq_hz: f,
                magnitude: m,
                phase_rad: ph,
            })
            .collect()
        })
        .collect()
}

/// The resonance `(f Hz, |T|)` of a magnitude curve: its grid maximum, refined by the
/// parabola through the maximum and its neighbours (the grid maximum itself at an end
/// of the grid). `None` for an empty curve.
pub fn resonance(curve: &[TransSample]) -> Option<(f64, f64)> {
    let k = (0..curve.len()).max_by(|&a, &b| curve[a].magnitude.total_cmp(&curve[b].magnitude))?;
    if k == 0 || k + 1 == curve.len() {
        return Some((curve[k].freq_hz, curve[k].magnitude));
    }
    let (x0, x1, x2) = (curve[k - 1].freq_hz, curve[k].freq_hz, curve[k + 1].freq_hz);
    let (y0, y1, y2) = (
        curve[k - 1].magnitude,
        curve[k].magnitude,
        curve[k + 1].magnitude,
    );
    // Vertex of the parabola through the three points (non-uniform spacing allowed).
    let d0 = (y1 - y0) / (x1 - x0);
    let d1 = (y2 - y1) / (x2 - x1);
    let a = (d1 - d0) / (x2 - x0);
    if !(a < 0.0) {
        return Some((x1, y1));
    }
    let b = d0 - a * (x0 + x1);
    let xv = (-b / (2.0 * a)).clamp(x0, x2);
    let yv = y0 + d0 * (xv - x0) + a * (xv - x0) * (xv - x1);
    Some((xv, yv))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(f: f64, m: f64) -> TransSample {
        TransSample {
            freq_hz: f,
            magnitude: m,
            phase_rad: 0.0,
        }
    }

    /// On samples of a parabola the refined peak is its vertex exactly (uneven grid
    /// too); at a grid end the end sample is returned.
    #[test]
    fn resonance_is_the_vertex_of_a_sampled_parabola() {
        let y = |f: f64| 2.0 - 0.3 * (f - 4.37) * (f - 4.37);
        let curve: Vec<_> = [3.0, 3.5, 4.1, 4.6, 5.3, 6.0]
            .iter()
            .map(|&f| sample(f, y(f)))
            .collect();
        let (f, m) = resonance(&curve).unwrap();
        assert!(
            (f - 4.37).abs() < 1e-12 && (m - 2.0).abs() < 1e-12,
            "{f} {m}"
        );
        let rising: Vec<_> = (0..5).map(|i| sample(i as f64, i as f64)).collect();
        assert_eq!(resonance(&rising), Some((4.0, 4.0)));
        assert_eq!(resonance(&[]), None);
        assert_eq!(frequency_grid(2.5, 3.0, 0.25), vec![2.5, 2.75, 3.0]);
    }
}
