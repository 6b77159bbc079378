//! Physical injections into a recording (`io::Trial`), at the level of its content —
//! the analog channels of its type-2 plates and its marker trajectories — so that
//! the diagnosis sees measurements, never the library's own `apply`:
//!
//! * plate edits per analog sample on the lab wrench (force, moment about the lab
//!   origin): a fractional time lag (linear resampling), a COP offset (`M += c × F`),
//!   a gain, a small rotation about the plate centre, a non-linear (load-dependent)
//!   gain;
//! * an extra external wrench `ΔW(t)` the plates carry (a point mass riding on a
//!   segment, a wobbling mass) or that is taken off them (an unmeasured support),
//!   from the true segment kinematics of the generator;
//! * a soft-tissue artefact moving the thigh markers with the rise.
//!
//! Plate channels: type 2 (Fx Fy Fz Mx My Mz, plate axes, sensor origin at
//! `ORIGIN` below the surface centre); moments in N·mm when the channel unit says so.

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::BenchError;
use crate::forceplate::PlateKind;
use crate::io::Trial;

/// The lab pose of one type-2 plate's channels.
#[derive(Debug, Clone)]
pub struct PlateFrame {
    /// Plate axes in the lab (columns).
    pub rotation: Matrix3<f64>,
    /// Sensor origin in the lab (m).
    pub origin_m: Vector3<f64>,
    /// Centre of the working surface (m).
    pub centre_m: Vector3<f64>,
    /// Analog channel indices Fx Fy Fz Mx My Mz.
    pub channels: [usize; 6],
    /// Moment channel unit in N·m (0.001 for N·mm).
    pub moment_to_nm: f64,
}

/// The frames of every plate of `trial` (type 2 only: other layouts are refused with
/// the plate named).
pub fn plate_frames(trial: &Trial) -> Result<Vec<PlateFrame>, BenchError> {
    trial
        .plates
        .iter()
        .enumerate()
        .map(|(i, p)| {
            if p.kind != PlateKind::Type2 || p.channels.len() != 6 {
                return Err(BenchError::Inject(format!(
                    "{}: plate {} ({}) is {}: injections need type-2 plates",
                    trial.source,
                    i + 1,
                    p.name,
                    p.kind.name()
                )));
            }
            let rotation = p.rotation().ok_or_else(|| {
                BenchError::Inject(format!(
                    "{}: plate {} has degenerate corners",
                    trial.source,
                    i + 1
                ))
            })?;
            let centre_m = p.centre_m();
            let origin_m = centre_m - rotation * (p.origin * p.length_to_m);
            let unit = trial
                .analog
                .units
                .get(p.channels[3])
                .map(|u| u.to_ascii_lowercase())
                .unwrap_or_default();
            let moment_to_nm = if unit.contains("mm") { 1e-3 } else { 1.0 };
            let mut ch = [0; 6];
            ch.copy_from_slice(&p.channels);
            Ok(PlateFrame {
                rotation,
                origin_m,
                centre_m,
                channels: ch,
                moment_to_nm,
            })
        })
        .collect()
}

/// Time of analog sample `s` (s, frame 0 at 0; samples centred on their frame).
fn sample_time(trial: &Trial, s: usize) -> f64 {
    let centre = 0.5 * (trial.analog.samples_per_frame as f64 - 1.0);
    (s as f64 - centre) / trial.analog.rate_hz
}

/// Lab force and moment about the lab origin of plate `f` at sample `s`.
pub fn lab_wrench(trial: &Trial, f: &PlateFrame, s: usize) -> (Vector3<f64>, Vector3<f64>) {
    let n = trial.analog.n_samples;
    let get = |c: usize| trial.analog.data[f.channels[c] * n + s];
    let fp = Vector3::new(get(0), get(1), get(2));
    let mp = Vector3::new(get(3), get(4), get(5)) * f.moment_to_nm;
    let force = f.rotation * fp;
    (force, f.rotation * mp + f.origin_m.cross(&force))
}

fn set_lab_wrench(
    trial: &mut Trial,
    f: &PlateFrame,
    s: usize,
    force: Vector3<f64>,
    m: Vector3<f64>,
) {
    let n = trial.analog.n_samples;
    let fp = f.rotation.transpose() * force;
    let mp = f.rotation.transpose() * (m - f.origin_m.cross(&force)) / f.moment_to_nm;
    let v = [fp.x, fp.y, fp.z, mp.x, mp.y, mp.z];
    for c in 0..6 {
        trial.analog.data[f.channels[c] * n + s] = v[c];
    }
}

/// Apply `edit(plate, frame, time, force, moment) → (force, moment)` to every analog
/// sample of every plate (lab, moments about the lab origin).
pub fn edit_plates(
    trial: &mut Trial,
    mut edit: impl FnMut(
        usize,
        &PlateFrame,
        f64,
        Vector3<f64>,
        Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>),
) -> Result<(), BenchError> {
    let frames = plate_frames(trial)?;
    for (p, f) in frames.iter().enumerate() {
        for s in 0..trial.analog.n_samples {
            let (force, m) = lab_wrench(trial, f, s);
            let t = sample_time(trial, s);
            let (f2, m2) = edit(p, f, t, force, m);
            set_lab_wrench(trial, f, s, f2, m2);
        }
    }
    Ok(())
}

/// Plates `plate` (all when `None`) lag the markers by `dt_s` (≥ 0): every channel
/// resampled at `s − dt·rate` by linear interpolation, `measured(t) = true(t − Δt)`.
pub fn lag(trial: &mut Trial, plate: Option<usize>, dt_s: f64) -> Result<(), BenchError> {
    let frames = plate_frames(trial)?;
    let n = trial.analog.n_samples;
    let shift = dt_s * trial.analog.rate_hz;
    for (p, f) in frames.iter().enumerate() {
        if plate.is_some_and(|q| q != p) {
            continue;
        }
        for &c in &f.channels {
            let x = trial.analog.data[c * n..(c + 1) * n].to_vec();
            for s in 0..n {
                let u = (s as f64 - shift).clamp(0.0, (n - 1) as f64);
                let i = u.floor() as usize;
                let j = (i + 1).min(n - 1);
                let w = u - i as f64;
                trial.analog.data[c * n + s] = x[i] * (1.0 - w) + x[j] * w;
            }
        }
    }
    Ok(())
}

/// Plate `plate` measures its COP `offset_m` (lab x, y) away from the true one.
pub fn cop_offset(trial: &mut Trial, plate: usize, offset_m: [f64; 2]) -> Result<(), BenchError> {
    let c = Vector3::new(offset_m[0], offset_m[1], 0.0);
    edit_plates(trial, |p, _, _, f, m| {
        if p == plate {
            (f, m + c.cross(&f))
        } else {
            (f, m)
        }
    })
}

/// Plate `plate` reads `1 + gain` times the true load.
pub fn gain(trial: &mut Trial, plate: usize, gain: f64) -> Result<(), BenchError> {
    edit_plates(trial, |p, _, _, f, m| {
        if p == plate {
            (f * (1.0 + gain), m * (1.0 + gain))
        } else {
            (f, m)
        }
    })
}

/// Plate `plate` reads the true wrench rotated by the rotation vector `angle_rad`
/// (lab axes) about its surface centre.
pub fn rotation(trial: &mut Trial, plate: usize, angle_rad: [f64; 3]) -> Result<(), BenchError> {
    let r = Rotation3::new(Vector3::from(angle_rad));
    edit_plates(trial, |p, fr, _, f, m| {
        if p != plate {
            return (f, m);
        }
        let mc = m - fr.centre_m.cross(&f);
        let f2 = r * f;
        (f2, r * mc + fr.centre_m.cross(&f2))
    })
}

/// Plate `plate`'s gain grows with its load: `1 + k·|F| / F_ref` (COP unchanged).
pub fn nonlinear_gain(
    trial: &mut Trial,
    plate: usize,
    k: f64,
    f_ref_n: f64,
) -> Result<(), BenchError> {
    edit_plates(trial, |p, _, _, f, m| {
        if p != plate {
            return (f, m);
        }
        let s = 1.0 + k * f.norm() / f_ref_n;
        (f * s, m * s)
    })
}

/// An extra external wrench `extra(t) → (force, moment about the lab origin)` carried
/// by the plates, shared in proportion to their vertical loads at each sample (none
/// where no plate carries more than `min_fz_n`).
pub fn add_carried(
    trial: &mut Trial,
    min_fz_n: f64,
    extra: impl Fn(f64) -> (Vector3<f64>, Vector3<f64>),
) -> Result<(), BenchError> {
    let frames = plate_frames(trial)?;
    for s in 0..trial.analog.n_samples {
        let w: Vec<(Vector3<f64>, Vector3<f64>)> =
            frames.iter().map(|f| lab_wrench(trial, f, s)).collect();
        let fz: Vec<f64> = w.iter().map(|(f, _)| f.z.max(0.0)).collect();
        let total: f64 = fz.iter().sum();
        if total <= min_fz_n {
            continue;
        }
        let (df, dm) = extra(sample_time(trial, s));
        for (p, f) in frames.iter().enumerate() {
            let share = fz[p] / total;
            set_lab_wrench(trial, f, s, w[p].0 + df * share, w[p].1 + dm * share);
        }
    }
    Ok(())
}

/// Take `wrench(t)` off plate `plate` where it reads more than `min_fz_n` vertically
/// (an unmeasured support carries it instead). Returns the number of samples edited.
pub fn remove_from_plate(
    trial: &mut Trial,
    plate: usize,
    min_fz_n: f64,
    wrench: impl Fn(f64) -> (Vector3<f64>, Vector3<f64>),
) -> Result<usize, BenchError> {
    let mut edited = 0;
    edit_plates(trial, |p, _, t, f, m| {
        if p != plate || f.z <= min_fz_n {
            return (f, m);
        }
        edited += 1;
        let (df, dm) = wrench(t);
        (f - df, m - dm)
    })?;
    Ok(edited)
}

/// Move markers `labels` by `offset(t)` (m, lab) at every frame `t = k / rate`.
pub fn move_markers(
    trial: &mut Trial,
    labels: &[&str],
    offset: impl Fn(f64) -> Vector3<f64>,
) -> Result<(), BenchError> {
    let m = &mut trial.markers;
    let np = m.labels.len();
    let idx: Vec<usize> = labels
        .iter()
        .map(|l| {
            m.labels
                .iter()
                .position(|x| x == l)
                .ok_or_else(|| BenchError::Inject(format!("{}: no marker '{l}'", trial.source)))
        })
        .collect::<Result<_, _>>()?;
    for k in 0..m.n_frames {
        let d = offset(k as f64 / trial.point_rate_hz);
        for &p in &idx {
            for a in 0..3 {
                let v = &mut m.data[(k * np + p) * 3 + a];
                if v.is_finite() {
                    *v += d[a];
                }
            }
        }
    }
    Ok(())
}

/// Linear interpolation of a frame series sampled at `rate_hz` from time 0.
pub fn at_time(series: &[Vector3<f64>], rate_hz: f64, t: f64) -> Vector3<f64> {
    let n = series.len();
    if n == 0 {
        return Vector3::zeros();
    }
    let u = (t * rate_hz).clamp(0.0, (n - 1) as f64);
    let i = u.floor() as usize;
    let j = (i + 1).min(n - 1);
    let w = u - i as f64;
    series[i] * (1.0 - w) + series[j] * w
}

/// Second central difference of a frame series (ends copied from their neighbours).
pub fn second_derivative(x: &[Vector3<f64>], rate_hz: f64) -> Vec<Vector3<f64>> {
    let n = x.len();
    let mut a = vec![Vector3::zeros(); n];
    if n < 3 {
        return a;
    }
    for k in 1..n - 1 {
        a[k] = (x[k + 1] - 2.0 * x[k] + x[k - 1]) * (rate_hz * rate_hz);
    }
    a[0] = a[1];
    a[n - 1] = a[n - 2];
    a
}

/// Response `x'' ` of a wobbling mass on a spring-damper (natural frequency `f_hz`,
/// damping ratio `zeta`) to its segment's acceleration `a(t)`, per axis:
/// `x'' + 2ζω x' + ω² x = −a`, integrated at `rate_hz` (semi-implicit Euler, 10
/// sub-steps). Returns the relative acceleration `x''` at each sample.
pub fn wobble_response(
    a: &[Vector3<f64>],
    rate_hz: f64,
    f_hz: f64,
    zeta: f64,
) -> Vec<Vector3<f64>> {
    let w = 2.0 * std::f64::consts::PI * f_hz;
    let h = 1.0 / (rate_hz * 10.0);
    let (mut x, mut v) = (Vector3::zeros(), Vector3::<f64>::zeros());
    let mut out = Vec::with_capacity(a.len());
    for ak in a {
        let mut acc = Vector3::zeros();
        for _ in 0..10 {
            acc = -ak - 2.0 * zeta * w * v - w * w * x;
            v += acc * h;
            x += v * h;
        }
        out.push(acc);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wobble_response_of_a_step_rings_at_its_natural_frequency() {
        // A unit step of the segment acceleration: the relative acceleration starts at
        // −1 and decays, ringing at f·√(1−ζ²); its zero crossings are half a damped
        // period apart.
        let rate = 1000.0;
        let a = vec![Vector3::new(1.0, 0.0, 0.0); 2000];
        let r = wobble_response(&a, rate, 5.0, 0.1);
        assert!((r[0].x + 1.0).abs() < 0.05, "{}", r[0].x);
        let crossings: Vec<usize> = (1..r.len())
            .filter(|&k| r[k - 1].x.signum() != r[k].x.signum())
            .collect();
        let half_period = (crossings[2] - crossings[0]) as f64 / (2.0 * rate);
        let fd = 5.0 * (1.0f64 - 0.01).sqrt();
        assert!((half_period - 0.5 / fd).abs() < 0.003, "{half_period}");
        assert!(r[1999].x.abs() < 0.01);
    }

    #[test]
    fn second_derivative_of_a_parabola_is_exact() {
        let x: Vec<Vector3<f64>> = (0..10)
            .map(|k| Vector3::new(0.0, 0.0, 1.5 * (k as f64 / 100.0).powi(2)))
            .collect();
        let a = second_derivative(&x, 100.0);
        assert!(a.iter().all(|v| (v.z - 3.0).abs() < 1e-9));
        let mid = at_time(&x, 100.0, 0.025);
        assert!((mid.z - 0.5 * (x[2].z + x[3].z)).abs() < 1e-12);
    }
}
