//! Sit-to-stand phases (seed 001 §2.2) from the pipeline's tables: the seat plate's
//! vertical load, the feet load and the whole-body COM velocity, with the thresholds
//! of the pipeline's `[phases]` section. Rules (`docs/methods/report.md`):
//!
//! * **COM velocity** — the kinematic one below `fusion_crossover_hz` and the integral
//!   of the plate-force acceleration `a_COM − residual/m` above it
//!   ([`complementary_velocity`]), when a seat plate and floor plates measure every
//!   support and the correction stays at marker-noise size; else the kinematic one;
//! * **rise anchor** — the frame of the largest upward COM velocity `v_z` (a trial may
//!   also hold a sit-down or a walk; the rise is the movement that lifts the COM); the
//!   rise peak is the top of the COM-speed hump the anchor is on ([`climb_to_peak`]);
//! * **rise onset** and **standing reached** — where the COM speed reaches, and
//!   finally falls below, `rise_com_speed_fraction` (5 %) of the rise peak: the ends
//!   of the stretch at or above that level around the anchor, dips shorter than
//!   `min_phase_s` bridged, interpolated between frames ([`level_span`]); if the rise
//!   pauses longer before that stretch while seat-off comes earlier, the onset is that
//!   of the stretch at or before seat-off. A movement from and to rest with continuous
//!   acceleration has no visible first or last instant; the relative level is the
//!   convention the synthetic generator times its `Rise onset` and `Standing` events
//!   by. NaN gaps of up to 0.25 s in the speed (unsolved frames) are interpolated;
//! * **seat-off** — the sustained downward crossing of `seat_off_fz_n` by the seat load
//!   nearest the anchor (loaded for `min_phase_s` before, unloaded for `min_phase_s`
//!   after), refined to the unloading instant by a hinge fit `S = b + c (t₀ − t)₊`
//!   (the threshold alone leads it). The seat load is the seat plate's raw `F_z`
//!   through a 5-frame running median; with no seat plate but loaded floor plates it
//!   is estimated from the vertical momentum balance `S = W (1 + a_z/g) − F_feet`
//!   (W the mean feet load while standing, else m g).
//!
//! Phases: initial seated equilibrium `[start of the stillness before, onset)`,
//! transient 1 `[onset, seat-off)`, transient 2 `[seat-off, standing)`, final
//! standing `[standing, the subject moves again or the record ends]`; still means a
//! COM speed below the larger of the quiet band and the rise level. A boundary
//! outside the recording leaves the phases next to it undetected, with the reason.

use crate::pipeline::config::{ComVelocity, PhaseStage};
use crate::signal::{LevelSpan, climb_to_peak, complementary_velocity, level_span};

use super::data::{TrialData, norms};

/// The four phases of seed 001 §2.2 (and the two transients together).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Phase {
    /// Initial seated equilibrium.
    Seated,
    /// Transient 1: rising, thighs still on the seat.
    Transient1,
    /// Transient 2: rising without seat contact.
    Transient2,
    /// Final standing equilibrium.
    Standing,
    /// Transients 1 and 2 together (onset to standing).
    Rise,
}

impl Phase {
    /// The four phases in order.
    pub const ALL: [Phase; 4] = [
        Phase::Seated,
        Phase::Transient1,
        Phase::Transient2,
        Phase::Standing,
    ];

    /// Table name.
    pub fn key(self) -> &'static str {
        match self {
            Phase::Seated => "seated",
            Phase::Transient1 => "transient_1",
            Phase::Transient2 => "transient_2",
            Phase::Standing => "standing",
            Phase::Rise => "rise",
        }
    }

    /// Text for people.
    pub fn label(self) -> &'static str {
        match self {
            Phase::Seated => "initial seated equilibrium",
            Phase::Transient1 => "transient 1 (rising, thighs on the seat)",
            Phase::Transient2 => "transient 2 (rising, no seat contact)",
            Phase::Standing => "final standing equilibrium",
            Phase::Rise => "rise (transients 1 + 2)",
        }
    }

    /// Short label for figures.
    pub fn short(self) -> &'static str {
        match self {
            Phase::Seated => "seated",
            Phase::Transient1 => "transient 1",
            Phase::Transient2 => "transient 2",
            Phase::Standing => "standing",
            Phase::Rise => "rise",
        }
    }
}

/// A detected phase boundary.
#[derive(Debug, Clone, PartialEq)]
pub struct Boundary {
    /// Time (s, the tables' `time_s`), between frames when interpolated.
    pub time_s: f64,
    /// Rule that found it.
    pub rule: String,
}

/// One phase of a trial.
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseSpan {
    /// Which phase.
    pub phase: Phase,
    /// Start and end (s); NaN when not detected.
    pub start_s: f64,
    /// End (s).
    pub end_s: f64,
    /// Whether both boundaries were found.
    pub status: Status,
    /// How the boundaries were found, or why the phase was not.
    pub note: String,
}

impl PhaseSpan {
    /// Duration (s), NaN if undetected.
    pub fn duration_s(&self) -> f64 {
        self.end_s - self.start_s
    }

    /// Whether there is a time span (complete or partial).
    pub fn present(&self) -> bool {
        self.status != Status::Missing
    }
}

/// How much of a phase the recording shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Both boundaries detected.
    Complete,
    /// A boundary is the start or end of the recording (the phase is longer).
    Partial,
    /// Not in the recording, or not detectable.
    Missing,
}

impl Status {
    /// Table value.
    pub fn key(self) -> &'static str {
        match self {
            Status::Complete => "complete",
            Status::Partial => "partial",
            Status::Missing => "missing",
        }
    }
}

/// Where the seat load came from.
#[derive(Debug, Clone, PartialEq)]
pub enum SeatSource {
    /// The seat plate (1-based number, name).
    Plate(usize, String),
    /// Estimated from the feet plates and the COM acceleration.
    Estimated,
    /// Neither a seat plate nor a loaded floor plate.
    None,
}

/// Phases of one trial and the signals they were found on.
#[derive(Debug, Clone)]
pub struct TrialPhases {
    /// Rise onset.
    pub onset: Option<Boundary>,
    /// Seat-off.
    pub seat_off: Option<Boundary>,
    /// Standing reached.
    pub standing: Option<Boundary>,
    /// End of the standing equilibrium (end of record or start of a new movement).
    pub standing_end_s: f64,
    /// Start of the seated equilibrium (first quiet frame).
    pub seated_start_s: f64,
    /// The four phases plus `Rise`.
    pub spans: Vec<PhaseSpan>,
    /// Seat load source.
    pub seat_source: SeatSource,
    /// Seat vertical load per frame (N): plate or estimate; NaN without one.
    pub seat_load: Vec<f64>,
    /// Feet (floor plates) vertical load per frame (N); NaN without floor plates.
    pub feet_load: Vec<f64>,
    /// Whole-body COM speed per frame (m/s).
    pub com_speed: Vec<f64>,
    /// COM speed level that times the rise (m/s): `rise_com_speed_fraction` of its
    /// peak; NaN when no rise was found.
    pub rise_level_m_s: f64,
    /// Observations for the reader.
    pub notes: Vec<String>,
}

impl TrialPhases {
    /// The span of `phase`.
    pub fn span(&self, phase: Phase) -> &PhaseSpan {
        self.spans
            .iter()
            .find(|s| s.phase == phase)
            .expect("every phase has a span")
    }
}

/// Bodies that sit on a seat.
const SEAT_BODIES: [&str; 3] = ["pelvis", "thigh_r", "thigh_l"];

/// Split the trial's assigned plates into the seat (at most one) and the floor plates.
pub fn seat_and_floor(t: &TrialData) -> (Option<usize>, Vec<usize>) {
    let assigned: Vec<usize> = (0..t.plates.len())
        .filter(|&i| t.plates[i].body.is_some())
        .collect();
    let by_body = assigned
        .iter()
        .copied()
        .find(|&i| SEAT_BODIES.contains(&t.plates[i].body.as_deref().unwrap_or("")));
    let floor_z = assigned
        .iter()
        .map(|&i| t.plates[i].surface_z())
        .filter(|z| z.is_finite())
        .fold(f64::INFINITY, f64::min);
    let seat = by_body.or_else(|| {
        assigned
            .iter()
            .copied()
            .find(|&i| t.plates[i].surface_z() > floor_z + 0.1)
    });
    let floor = assigned.into_iter().filter(|&i| Some(i) != seat).collect();
    (seat, floor)
}

/// Runs of consecutive frames where `pred` holds: `(first, last)` inclusive.
fn runs(n: usize, pred: impl Fn(usize) -> bool) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = None;
    for k in 0..n {
        match (pred(k), start) {
            (true, None) => start = Some(k),
            (false, Some(s)) => {
                out.push((s, k - 1));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push((s, n - 1));
    }
    out
}

/// Least-squares hinge fit `y ≈ b + c (t₀ − t)₊` over the samples `pts` (a load
/// falling to its unloaded level `b` with a finite slope): `b, c` in closed form for
/// each `t₀` of a 0.1 ms grid on `[lo, hi]`, the `t₀` with the smallest residual and
/// `c > 0` returned.
fn unloading_fit(pts: &[(f64, f64)], lo: f64, hi: f64) -> Option<f64> {
    if pts.len() < 4 || !(hi > lo) {
        return None;
    }
    let steps = (((hi - lo) / 1e-4).ceil() as usize).clamp(1, 20_000);
    let mut best: Option<(f64, f64)> = None;
    for i in 0..=steps {
        let t0 = lo + (hi - lo) * i as f64 / steps as f64;
        let (mut n, mut sh, mut shh, mut sy, mut shy) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for &(t, y) in pts {
            let h = (t0 - t).max(0.0);
            n += 1.0;
            sh += h;
            shh += h * h;
            sy += y;
            shy += h * y;
        }
        let det = n * shh - sh * sh;
        if !(det > 1e-18) {
            continue;
        }
        let c = (n * shy - sh * sy) / det;
        let b = (sy - c * sh) / n;
        if !(c > 0.0) {
            continue;
        }
        let r: f64 = pts
            .iter()
            .map(|&(t, y)| (y - b - c * (t0 - t).max(0.0)).powi(2))
            .sum();
        if best.is_none_or(|(rb, _)| r < rb) {
            best = Some((r, t0));
        }
    }
    best.map(|(_, t0)| t0)
}

/// `x` with interior NaN runs of at most `max_len` samples filled by linear
/// interpolation between their finite neighbours, and the number of samples filled.
fn fill_short_gaps(x: &[f64], max_len: usize) -> (Vec<f64>, usize) {
    let mut y = x.to_vec();
    let mut filled = 0;
    let mut k = 0;
    while k < y.len() {
        if y[k].is_finite() {
            k += 1;
            continue;
        }
        let start = k;
        while k < y.len() && !y[k].is_finite() {
            k += 1;
        }
        if start > 0 && k < y.len() && k - start <= max_len {
            let (a, b) = (y[start - 1], y[k]);
            let len = (k - start + 1) as f64;
            for (i, v) in y[start..k].iter_mut().enumerate() {
                *v = a + (b - a) * (i + 1) as f64 / len;
            }
            filled += k - start;
        }
    }
    (y, filled)
}

/// Running median over 5 frames (3 at the ends, NaN ignored).
fn running_median5(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(2), (k + 3).min(n));
            let mut w: Vec<f64> = x[a..b].iter().copied().filter(|v| v.is_finite()).collect();
            if w.is_empty() {
                return f64::NAN;
            }
            w.sort_by(f64::total_cmp);
            w[w.len() / 2]
        })
        .collect()
}

/// Largest RMS difference (m/s) over any 1 s between the fused and the kinematic COM
/// velocity that is still marker noise; more means the plates miss a support (a hand
/// on an armrest, an unassigned plate) or the model's mass is far off.
const MAX_FUSION_CORRECTION_M_S: f64 = 0.02;

/// The COM velocity the rules use (m/s, lab, per axis) and a note saying which.
/// `fused` when the pipeline asks for it and the plates measure every support (a
/// seat plate and floor plates): the kinematic velocity below
/// `fusion_crossover_hz`, the integral of the plate-force acceleration
/// `a_COM − residual/m` above it ([`complementary_velocity`]); marker noise then
/// hardly moves the level crossings. Otherwise the kinematic velocity.
fn velocity_for_rules(
    t: &TrialData,
    p: &PhaseStage,
    supports_measured: bool,
    mass_kg: f64,
) -> ([Vec<f64>; 3], String) {
    let kinematic = || t.com.v.clone();
    if p.com_velocity == ComVelocity::Kinematic {
        return (
            kinematic(),
            "COM velocity for the phase rules: kinematic (pipeline setting)".into(),
        );
    }
    if !supports_measured {
        return (
            kinematic(),
            "COM velocity for the phase rules: kinematic (no seat plate or no floor plate: the plates do not measure every support)".into(),
        );
    }
    let fc = p.fusion_crossover_hz;
    let fused: Result<Vec<Vec<f64>>, _> = (0..3)
        .map(|a| {
            let accel: Vec<f64> = (0..t.n_frames())
                .map(|k| t.com.a[a][k] - t.residual_force[a][k] / mass_kg)
                .collect();
            complementary_velocity(&t.com.v[a], &accel, t.rate_hz, fc)
        })
        .collect();
    let fused = match fused {
        Ok(v) => v,
        Err(e) => {
            return (
                kinematic(),
                format!(
                    "COM velocity for the phase rules: kinematic (plate-force fusion not possible: {e})"
                ),
            );
        }
    };
    // The correction's RMS over the trial and its largest RMS over any 1 s window (a
    // missed support during the rise alone must not be diluted by quiet stretches).
    let n = t.n_frames();
    let sq: Vec<f64> = (0..n)
        .map(|k| (0..3).map(|a| (fused[a][k] - t.com.v[a][k]).powi(2)).sum())
        .collect();
    let rms = (sq.iter().sum::<f64>() / n.max(1) as f64).sqrt();
    let w = (t.rate_hz.round() as usize).clamp(1, n.max(1));
    let mut window: f64 = sq[..w.min(n)].iter().sum();
    let mut worst = window;
    for k in w..n {
        window += sq[k] - sq[k - w];
        worst = worst.max(window);
    }
    let worst_rms = (worst.max(0.0) / w as f64).sqrt();
    if !(worst_rms <= MAX_FUSION_CORRECTION_M_S) {
        return (
            kinematic(),
            format!(
                "COM velocity for the phase rules: kinematic (the plate forces change it by up to {worst_rms:.3} m/s RMS over 1 s above {fc} Hz, more than marker noise: a support the plates miss, or a wrong model mass?)"
            ),
        );
    }
    let [x, y, z]: [Vec<f64>; 3] = fused.try_into().expect("three axes");
    (
        [x, y, z],
        format!(
            "COM velocity for the phase rules: kinematic below {fc} Hz, integrated plate forces above (correction {:.1} mm/s RMS, at most {:.1} over 1 s)",
            1e3 * rms,
            1e3 * worst_rms
        ),
    )
}

/// Detect the phases of trial `t` with the thresholds `p`; `mass_kg` (the mass of
/// the model the pipeline solved with, which its root residual refers to) and `g`
/// (m/s²) for the fused COM velocity and the seat-load estimate.
pub fn detect(t: &TrialData, p: &PhaseStage, mass_kg: f64, g: f64) -> TrialPhases {
    let n = t.n_frames();
    let time = &t.time;
    let dt = if t.rate_hz > 0.0 {
        1.0 / t.rate_hz
    } else {
        f64::NAN
    };
    let min_n = ((p.min_phase_s / dt).round() as usize).max(1);
    let vq = p.quiet_com_speed_m_s;
    let mut notes = Vec::new();
    // Unsolved IK frames leave NaN velocities; a short gap must not end the rise, so
    // the rules see the speed interpolated across gaps of up to 0.25 s.
    let max_gap = ((0.25 / dt).round() as usize).max(1);
    let (seat, floor) = seat_and_floor(t);
    let (velocity, velocity_note) =
        velocity_for_rules(t, p, seat.is_some() && !floor.is_empty(), mass_kg);
    notes.push(velocity_note);
    let (speed, filled) = fill_short_gaps(&norms(&velocity), max_gap);
    if filled > 0 {
        notes.push(format!(
            "COM speed missing in {filled} frame(s) (unsolved frames): interpolated across gaps of up to 0.25 s for the phase rules"
        ));
    }
    // Rise anchor: largest upward COM velocity.
    let anchor = (0..n)
        .filter(|&k| velocity[2][k].is_finite())
        .max_by(|&a, &b| velocity[2][a].total_cmp(&velocity[2][b]));
    let feet_load: Vec<f64> = if floor.is_empty() {
        vec![f64::NAN; n]
    } else {
        (0..n)
            .map(|k| floor.iter().map(|&i| t.plates[i].fz[k]).sum())
            .collect()
    };
    let interp = |k: usize, s: &[f64], level: f64| -> f64 {
        // Crossing between k-1 and k.
        if k == 0 || !(s[k - 1] - s[k]).is_finite() || s[k - 1] == s[k] {
            return time[k];
        }
        time[k - 1] + (time[k] - time[k - 1]) * (s[k - 1] - level) / (s[k - 1] - s[k])
    };
    let Some(anchor) = anchor else {
        notes.push("no COM velocity in the tables: no phase can be detected".into());
        return undetected(n, speed, feet_load, notes);
    };
    if !(velocity[2][anchor] > vq) {
        notes.push(format!(
            "the COM never rises faster than {vq} m/s: no sit-to-stand in this recording"
        ));
        return undetected(n, speed, feet_load, notes);
    }
    // The rise: the stretch around the anchor where the COM speed is at least
    // `rise_com_speed_fraction` of the top of the speed hump the anchor is on. Its
    // ends are the onset and standing reached: the movement starts and ends with
    // continuous acceleration, so its first and last tenths of a second are below any
    // recording's noise, and a level relative to the peak times it the same way on
    // every recording (and on the generator's noise-free COM,
    // `synth::RISE_SPEED_FRACTION`).
    let peak = climb_to_peak(&speed, anchor);
    let frac = p.rise_com_speed_fraction;
    let level = frac * speed[peak];
    // After the crossing the speed must stay still (below the quiet band, or the level
    // if that is higher) for min_phase_s: sway between the two does not move the end.
    let hold = vq.max(level);
    let span = level_span(time, &speed, anchor, level, hold, min_n);
    let pct = 100.0 * frac;
    let rule_level = format!(
        "COM speed at {pct} % of its rise peak ({:.3} m/s), i.e. {level:.3} m/s",
        speed[peak]
    );
    let standing = span.and_then(|s| s.end).map(|time_s| Boundary {
        time_s,
        rule: format!(
            "{rule_level}: the speed falls below it and then stays below {hold:.3} m/s for ≥ {} s",
            p.min_phase_s
        ),
    });
    // The equilibria last while the speed stays below the larger of the quiet band
    // and the rise level (bridging excursions shorter than `min_phase_s`).
    let moving_runs: Vec<(usize, usize)> = runs(n, |k| !(speed[k] < hold))
        .into_iter()
        .filter(|(a, b)| b + 1 - a >= min_n)
        .collect();
    let standing_end_s = match (&standing, span) {
        (Some(_), Some(sp)) => match moving_runs.iter().find(|(a, _)| *a > sp.last + 1) {
            Some(&(a, _)) => {
                notes.push(format!(
                    "the subject moves again from {:.2} s (COM speed ≥ {hold:.3} m/s): the rest of the recording is not analysed",
                    time[a]
                ));
                time[a - 1]
            }
            None => time[n - 1],
        },
        _ => f64::NAN,
    };
    // The standing frames (for the seat-load estimate's body weight).
    let stand_frames = span.filter(|_| standing.is_some()).map(|sp| {
        let end = time.partition_point(|&x| x <= standing_end_s);
        (sp.last + 1, end.max(sp.last + 1) - 1)
    });
    if standing.is_none() {
        notes.push(format!(
            "final standing not reached in the recording (after the rise the COM speed never falls below {pct} % of its rise peak and then stays below {hold:.3} m/s for {} s)",
            p.min_phase_s
        ));
    }
    // Seat load.
    let (seat_source, seat_load) = match seat {
        Some(i) => (
            // Unfiltered (the low-pass would round the unloading over ± 1/cut-off), but
            // through a 5-frame running median: a single noisy frame (or a hand on
            // the seat) must not break the unloaded run, and a median keeps the
            // timing of a ramp.
            SeatSource::Plate(t.plates[i].number, t.plates[i].name.clone()),
            running_median5(&t.plates[i].fz_raw),
        ),
        None if !floor.is_empty() => {
            let w_stand = stand_frames.and_then(|(a, b)| {
                let v: Vec<f64> = (a..=b)
                    .map(|k| feet_load[k])
                    .filter(|x| x.is_finite())
                    .collect();
                (v.len() >= min_n).then(|| v.iter().sum::<f64>() / v.len() as f64)
            });
            let w = w_stand.unwrap_or(mass_kg * g);
            notes.push(format!(
                "no seat plate: the seat load is estimated as W (1 + a_z/g) − F_feet with W = {w:.1} N ({}; m g = {:.1} N)",
                if w_stand.is_some() {
                    "mean feet load while standing"
                } else {
                    "m g"
                },
                mass_kg * g
            ));
            (
                SeatSource::Estimated,
                (0..n)
                    .map(|k| w * (1.0 + t.com.a[2][k] / g) - feet_load[k])
                    .collect(),
            )
        }
        None => {
            notes.push(
                "no seat plate and no loaded floor plate: seat-off cannot be detected".into(),
            );
            (SeatSource::None, vec![f64::NAN; n])
        }
    };
    // Seat-off.
    let thr = p.seat_off_fz_n;
    let loaded = |k: usize| seat_load[k].is_finite() && seat_load[k] >= thr;
    let unloaded = |k: usize| seat_load[k].is_finite() && seat_load[k] < thr;
    let mut seat_off = None;
    if seat_source != SeatSource::None {
        let candidates: Vec<usize> = (min_n..=n.saturating_sub(min_n))
            .filter(|&k| (k - min_n..k).all(loaded) && (k..k + min_n).all(unloaded))
            .collect();
        let best = candidates
            .iter()
            .copied()
            .min_by_key(|&k| (k as i64 - anchor as i64).abs());
        match best {
            Some(k) => {
                // Hinge fit S = b + s (t₀ − t)₊ from where the load falls below 4 S₀
                // to as long after the crossing (≥ min_phase_s): the instant the seat
                // load reaches its unloaded level, free of the threshold's lead.
                let mut lo = k - 1;
                while lo > 0 && loaded(lo - 1) && seat_load[lo - 1] < 4.0 * thr && k - lo < 50 {
                    lo -= 1;
                }
                let hi = (k + (k - lo).max(min_n)).min(n - 1);
                let pts: Vec<(f64, f64)> = (lo..=hi)
                    .map(|j| (time[j], seat_load[j]))
                    .filter(|q| q.1.is_finite())
                    .collect();
                let cross = interp(k, &seat_load, thr);
                let fit = unloading_fit(&pts, cross, time[hi]);
                let what = match &seat_source {
                    SeatSource::Plate(num, name) => format!("seat plate {num} ({name})"),
                    _ => "estimated seat".to_string(),
                };
                seat_off = Some(match fit {
                    Some(t0) => Boundary {
                        time_s: t0,
                        rule: format!(
                            "{what} vertical load falls below {thr} N (loaded ≥ {s} s before, unloaded ≥ {s} s after); unloading instant from a hinge fit S = b + c (t₀ − t)₊ between 4×{thr} N and the unloaded level",
                            s = p.min_phase_s
                        ),
                    },
                    None => Boundary {
                        time_s: cross,
                        rule: format!(
                            "{what} vertical load falls below {thr} N (loaded ≥ {s} s before, unloaded ≥ {s} s after)",
                            s = p.min_phase_s
                        ),
                    },
                });
            }
            None => {
                let first_unloaded = (0..min_n.min(n)).all(unloaded);
                notes.push(if first_unloaded {
                    format!(
                        "the seat is unloaded (< {thr} N) from the first frame: seat-off happened before the recording started"
                    )
                } else {
                    format!("no sustained fall of the seat load below {thr} N was found")
                });
            }
        }
    }
    // Rise onset: the start of the rise's stretch, or, when the rise pauses (speed
    // below the level, then still, for ≥ min_phase_s) between seat-off and the
    // anchor's stretch, the start of the stretch at or before seat-off: transient 1
    // ends at seat-off, so the rise has begun by then.
    let mut onset_span = span;
    if let (Some(sp), Some(so)) = (span, &seat_off) {
        let k_so = time.partition_point(|&x| x <= so.time_s).saturating_sub(1);
        if k_so < sp.first
            && let Some(j) = (0..=k_so).rev().find(|&j| speed[j] >= level)
            && let Some(before) = level_span(time, &speed, j, level, hold, min_n)
        {
            notes.push(format!(
                "the rise pauses: COM speed below {level:.3} m/s from {:.2} to {:.2} s, after seat-off at {:.2} s; the onset is that of the movement before the pause",
                time[before.last],
                time[sp.first],
                so.time_s
            ));
            onset_span = Some(LevelSpan {
                first: before.first,
                start: before.start,
                ..sp
            });
        }
    }
    let onset = onset_span.and_then(|s| s.start).map(|time_s| Boundary {
        time_s,
        rule: format!(
            "{rule_level}: the speed reaches it after ≥ {} s below {hold:.3} m/s",
            p.min_phase_s
        ),
    });
    let seated_start_s = match (&onset, onset_span) {
        (Some(_), Some(sp)) => moving_runs
            .iter()
            .rev()
            .find(|(_, b)| *b + 1 < sp.first)
            .map_or(time[0], |&(_, b)| time[b + 1]),
        _ => f64::NAN,
    };
    if onset.is_none() {
        notes.push(format!(
            "no initial seated equilibrium in the recording (the COM speed is not below {hold:.3} m/s for {} s before it reaches {pct} % of its rise peak): the recording starts during the movement",
            p.min_phase_s
        ));
    }
    // Consistency: onset < seat-off < standing.
    if let (Some(o), Some(s)) = (&onset, &seat_off)
        && !(o.time_s < s.time_s)
    {
        notes.push(format!(
            "rise onset ({:.3} s) is not before seat-off ({:.3} s)",
            o.time_s, s.time_s
        ));
    }
    if let (Some(s), Some(st)) = (&seat_off, &standing)
        && !(s.time_s < st.time_s)
    {
        notes.push(format!(
            "seat-off ({:.3} s) is not before standing ({:.3} s)",
            s.time_s, st.time_s
        ));
    }
    let t_first = time.first().copied().unwrap_or(f64::NAN);
    let t_last = time.last().copied().unwrap_or(f64::NAN);
    let seat_unloaded_at_start =
        seat_source != SeatSource::None && seat_off.is_none() && (0..min_n.min(n)).all(unloaded);
    // The recording starts in motion when no quiet run precedes the rise.
    let starts_moving = onset.is_none();
    let ot = onset.as_ref().map(|b| b.time_s);
    let st = seat_off.as_ref().map(|b| b.time_s);
    let sd = standing.as_ref().map(|b| b.time_s);
    let rule = |b: &Option<Boundary>, what: &str| {
        b.as_ref()
            .map(|b| format!("{what}: {}", b.rule))
            .unwrap_or_else(|| format!("{what}: not detected"))
    };
    // (start, start is real, end, end is real)
    let span = |phase, start: Option<(f64, bool)>, end: Option<(f64, bool)>, note: String| match (
        start, end,
    ) {
        (Some((a, ra)), Some((b, rb))) if a.is_finite() && b.is_finite() && b > a => PhaseSpan {
            phase,
            start_s: a,
            end_s: b,
            status: if ra && rb {
                Status::Complete
            } else {
                Status::Partial
            },
            note,
        },
        _ => PhaseSpan {
            phase,
            start_s: f64::NAN,
            end_s: f64::NAN,
            status: Status::Missing,
            note,
        },
    };
    let first = Some((t_first, false));
    let last = Some((t_last, false));
    let real = |x: Option<f64>| x.map(|v| (v, true));
    let start_note = "start: first frame (the phase began before the recording)";
    let end_note = "end: last frame (the phase ends after the recording)";
    let t1_start = match (ot, seat_unloaded_at_start) {
        (Some(o), _) => Some((o, true)),
        (None, false) if starts_moving && seat_source != SeatSource::None => first,
        _ => None,
    };
    let t2_start = match st {
        Some(s) => Some((s, true)),
        None if seat_unloaded_at_start => first,
        None => None,
    };
    let t2_end = match sd {
        Some(s) => Some((s, true)),
        None if t2_start.is_some() => last,
        None => None,
    };
    let rise_start = real(ot).or(if starts_moving { first } else { None });
    let rise_end = real(sd).or(last);
    let spans = vec![
        span(
            Phase::Seated,
            real(Some(seated_start_s)).filter(|_| onset.is_some()),
            real(ot),
            rule(&onset, "end = rise onset"),
        ),
        span(
            Phase::Transient1,
            t1_start,
            real(st),
            format!(
                "{}; {}",
                if ot.is_none() && t1_start.is_some() {
                    start_note.to_string()
                } else {
                    rule(&onset, "start")
                },
                if seat_unloaded_at_start {
                    "the seat is unloaded from the first frame: transient 1 is not in the recording"
                        .to_string()
                } else {
                    rule(&seat_off, "end")
                }
            ),
        ),
        span(
            Phase::Transient2,
            t2_start,
            t2_end,
            format!(
                "{}; {}",
                if st.is_none() && t2_start.is_some() {
                    start_note.to_string()
                } else {
                    rule(&seat_off, "start")
                },
                if sd.is_none() && t2_end.is_some() {
                    end_note.to_string()
                } else {
                    rule(&standing, "end")
                }
            ),
        ),
        span(
            Phase::Standing,
            real(sd),
            Some((standing_end_s, true)),
            format!("{}; end: end of the quiet run", rule(&standing, "start")),
        ),
        span(
            Phase::Rise,
            rise_start,
            rise_end,
            format!(
                "{}; {}",
                if ot.is_none() {
                    start_note.to_string()
                } else {
                    rule(&onset, "start")
                },
                if sd.is_none() {
                    end_note.to_string()
                } else {
                    rule(&standing, "end")
                }
            ),
        ),
    ];
    TrialPhases {
        onset,
        seat_off,
        standing,
        standing_end_s,
        seated_start_s,
        spans,
        seat_source,
        seat_load,
        feet_load,
        com_speed: speed,
        rise_level_m_s: level,
        notes,
    }
}

fn undetected(n: usize, speed: Vec<f64>, feet_load: Vec<f64>, notes: Vec<String>) -> TrialPhases {
    let spans = [
        Phase::Seated,
        Phase::Transient1,
        Phase::Transient2,
        Phase::Standing,
        Phase::Rise,
    ]
    .into_iter()
    .map(|phase| PhaseSpan {
        phase,
        start_s: f64::NAN,
        end_s: f64::NAN,
        status: Status::Missing,
        note: "not detected".into(),
    })
    .collect();
    TrialPhases {
        onset: None,
        seat_off: None,
        standing: None,
        standing_end_s: f64::NAN,
        seated_start_s: f64::NAN,
        spans,
        seat_source: SeatSource::None,
        seat_load: vec![f64::NAN; n],
        feet_load,
        com_speed: speed,
        rise_level_m_s: f64::NAN,
        notes,
    }
}

#[cfg(test)]
mod tests {
    use super::super::data::{ComSeries, PlateData};
    use super::*;

    #[test]
    fn unloading_fit_recovers_a_linear_unloading() {
        let time: Vec<f64> = (0..300).map(|k| k as f64 / 100.0).collect();
        let unload: Vec<(f64, f64)> = time
            .iter()
            .map(|&t| (t, 3.0 + 900.0 * (1.4571 - t).max(0.0)))
            .collect();
        let t0 = unloading_fit(&unload[120..170], 1.2, 1.7).unwrap();
        assert!((t0 - 1.4571).abs() < 1.5e-4, "{t0}");
    }

    /// Deterministic pseudo-Gaussian noise, SD 1 (sum of 12 uniforms of an LCG).
    fn gaussian(seed: &mut u64) -> f64 {
        let mut s = 0.0;
        for _ in 0..12 {
            *seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            s += (*seed >> 11) as f64 / (1u64 << 53) as f64;
        }
        s - 6.0
    }

    /// The minimum-jerk polynomial 10u³ − 15u⁴ + 6u⁵, held at 0 and 1 outside [0, 1].
    fn mj(u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
    }

    /// A trial with a minimum-jerk rise: forward COM motion from the onset, upward from
    /// 20 % of the rise, seat load `F0 (1 − (u/u_so)²)` until seat-off; noisy COM
    /// positions and seat force filtered as the pipeline does (6 Hz zero-phase) and
    /// differentiated. Returns the trial and the true rise onset, seat-off and standing
    /// reached (onset and standing at 5 % of the noise-free peak COM speed).
    fn synthetic(rise_s: f64) -> (TrialData, [f64; 3]) {
        use crate::signal::{Butterworth, ButterworthSpec};
        let (fs, n, t0, m, g) = (100.0, 600, 1.003, 70.0, 9.81);
        let so = t0 + 0.35 * rise_s;
        let end = t0 + rise_s;
        let mut seed = 12345u64;
        let mut noise = || gaussian(&mut seed);
        let time: Vec<f64> = (0..n).map(|k| k as f64 / fs).collect();
        // Noise-free speed: d/du of the minimum-jerk polynomial is 30 u² (1 − u)².
        let dmj = |u: f64, dur: f64| {
            let u = u.clamp(0.0, 1.0);
            30.0 * u * u * (1.0 - u) * (1.0 - u) / dur
        };
        let true_speed: Vec<f64> = time
            .iter()
            .map(|&t| {
                let vx = 0.25 * dmj((t - t0) / (0.6 * rise_s), 0.6 * rise_s);
                let vz = 0.4 * dmj((t - t0 - 0.2 * rise_s) / (0.8 * rise_s), 0.8 * rise_s);
                vx.hypot(vz)
            })
            .collect();
        let pk = (0..n)
            .max_by(|&a, &b| true_speed[a].total_cmp(&true_speed[b]))
            .unwrap();
        let lv = 0.05 * true_speed[pk];
        let rise = level_span(&time, &true_speed, pk, lv, lv, 10).unwrap();
        let (onset, standing) = (rise.start.unwrap(), rise.end.unwrap());
        assert!(onset > t0 + 0.05 && standing < end - 0.05);
        let x: Vec<f64> = time
            .iter()
            .map(|&t| 0.25 * mj((t - t0) / (0.6 * rise_s)) + 3e-4 * noise())
            .collect();
        let z: Vec<f64> = time
            .iter()
            .map(|&t| 0.55 + 0.4 * mj((t - t0 - 0.2 * rise_s) / (0.8 * rise_s)) + 3e-4 * noise())
            .collect();
        let f = Butterworth::new(ButterworthSpec::lowpass(2, 6.0).zero_phase_3db(), fs).unwrap();
        let (x, z) = (f.filtfilt(&x).unwrap(), f.filtfilt(&z).unwrap());
        let d = |v: &[f64]| crate::signal::first_derivative(v, fs).unwrap();
        let (vx, vz) = (d(&x), d(&z));
        let (ax, az) = (d(&vx), d(&vz));
        let f0 = 0.6 * m * g;
        let seat: Vec<f64> = time
            .iter()
            .map(|&t| {
                let u = (t - t0) / (so - t0);
                (if t <= t0 {
                    f0
                } else if t < so {
                    f0 * (1.0 - u * u)
                } else {
                    0.0
                }) + 0.5 * noise()
            })
            .collect();
        let seat_raw = seat;
        let seat = f.filtfilt(&seat_raw).unwrap();
        let feet: Vec<f64> = (0..n).map(|k| m * (g + az[k]) - seat[k]).collect();
        let zeros = vec![0.0; n];
        let plate = |number: usize, body: &str, fz: Vec<f64>, raw: Vec<f64>, h: f64| PlateData {
            number,
            name: format!("FP{number}"),
            body: Some(body.into()),
            cop: [zeros.clone(), zeros.clone(), vec![h; n]],
            fz,
            fz_raw: raw,
        };
        let t = TrialData {
            name: "synthetic".into(),
            subject: "S".into(),
            condition: "c".into(),
            dir: std::path::PathBuf::new(),
            time,
            rate_hz: fs,
            com: ComSeries {
                p: [x, zeros.clone(), z],
                v: [vx, zeros.clone(), vz],
                a: [ax, zeros.clone(), az],
            },
            body_com: Default::default(),
            plates: vec![
                plate(1, "foot_l", feet.clone(), feet, 0.0),
                plate(2, "pelvis", seat, seat_raw, 0.45),
            ],
            global_cop: Default::default(),
            residual_force: [zeros.clone(), zeros.clone(), zeros.clone()],
            loads: Default::default(),
            kinematics: Default::default(),
            fit: Default::default(),
            summary: serde_json::Value::Null,
        };
        (t, [onset, so, standing])
    }

    #[test]
    fn phases_of_a_minimum_jerk_rise_are_within_two_frames() {
        for rise in [1.35, 2.7] {
            let (t, [onset, so, end]) = synthetic(rise);
            let p = detect(&t, &PhaseStage::default(), 70.0, 9.81);
            let d = |b: &Option<Boundary>, truth: f64| (b.as_ref().unwrap().time_s - truth) * 100.0;
            let (a, b, c) = (d(&p.onset, onset), d(&p.seat_off, so), d(&p.standing, end));
            eprintln!("rise {rise} s: onset {a:+.2}, seat-off {b:+.2}, standing {c:+.2} frames");
            assert!(
                a.abs() <= 2.0 && b.abs() <= 2.0 && c.abs() <= 2.0,
                "{:?}",
                p.notes
            );
            for ph in Phase::ALL {
                assert_eq!(p.span(ph).status, Status::Complete, "{ph:?}");
            }
            assert_eq!(p.seat_source, SeatSource::Plate(2, "FP2".into()));
        }
    }

    #[test]
    fn a_single_noisy_seat_frame_after_seat_off_does_not_hide_it() {
        // The raw seat force is used for seat-off; one frame of 60 N (a touch of
        // the hand) 3 frames after the seat unloads must not break the unloaded run.
        let (mut t, [_, so, _]) = synthetic(2.7);
        let k = ((so * 100.0).round() as usize) + 3;
        let seat = t
            .plates
            .iter()
            .position(|p| p.body.as_deref() == Some("pelvis"))
            .unwrap();
        t.plates[seat].fz_raw[k] = 60.0;
        let p = detect(&t, &PhaseStage::default(), 70.0, 9.81);
        let d = (p.seat_off.as_ref().expect("seat-off found").time_s - so) * 100.0;
        eprintln!("seat-off with a 60 N spike: {d:+.2} frames");
        assert!(d.abs() <= 2.0, "{d:+.2} frames; {:?}", p.notes);
    }

    /// The rules on the trial's kinematic COM velocity (tests that edit `com.v` alone,
    /// without a matching `com.a` and residual, test the rules, not the fusion).
    fn detect_kinematic(t: &TrialData) -> TrialPhases {
        let stage = PhaseStage {
            com_velocity: ComVelocity::Kinematic,
            ..PhaseStage::default()
        };
        let p = detect(t, &stage, 70.0, 9.81);
        assert!(
            p.notes
                .iter()
                .any(|n| n.contains("kinematic (pipeline setting)")),
            "{:?}",
            p.notes
        );
        p
    }

    #[test]
    fn a_missing_frame_a_pause_or_a_walk_off_keep_the_onset() {
        let d = |b: &Option<Boundary>, truth: f64| (b.as_ref().unwrap().time_s - truth) * 100.0;
        // One unsolved frame (NaN velocity) between onset and the peak.
        let (mut t, [onset, so, standing]) = synthetic(2.7);
        let k = ((onset + 0.3) * 100.0) as usize;
        for c in 0..3 {
            t.com.v[c][k] = f64::NAN;
        }
        let p = detect_kinematic(&t);
        assert!(d(&p.onset, onset).abs() <= 2.0, "{:?}", p.notes);
        assert!(d(&p.standing, standing).abs() <= 2.0);
        assert!(p.notes.iter().any(|n| n.contains("interpolated")));
        // A 0.3 s pause after seat-off (the subject stops half-way up): the onset
        // stays before seat-off, the pause is noted.
        let (mut t, _) = synthetic(2.7);
        let (a, b) = (
            ((so + 0.15) * 100.0) as usize,
            ((so + 0.45) * 100.0) as usize,
        );
        for c in 0..3 {
            t.com.v[c][a..b].fill(0.0);
        }
        let p = detect_kinematic(&t);
        assert!(d(&p.onset, onset).abs() <= 2.0, "{:?}", p.notes);
        assert!(d(&p.standing, standing).abs() <= 2.0);
        assert!(
            p.notes.iter().any(|n| n.contains("pauses")),
            "{:?}",
            p.notes
        );
        for ph in Phase::ALL {
            assert_eq!(p.span(ph).status, Status::Complete, "{ph:?}");
        }
        // Standing up and walking off without standing still (sway at 0.06 m/s, then
        // a 1.4 m/s walk): the onset is kept, standing is not reached.
        let (mut t, _) = synthetic(2.7);
        let k0 = ((standing - 0.3) * 100.0) as usize;
        for k in k0..t.n_frames() {
            let u = ((k - k0) as f64 / 100.0 - 0.8).clamp(0.0, 1.0);
            let hump = (std::f64::consts::PI * u).sin().powi(2);
            t.com.v[0][k] = t.com.v[0][k].max(0.06) + 1.34 * hump;
        }
        let p = detect_kinematic(&t);
        assert!(d(&p.onset, onset).abs() <= 2.0, "{:?}", p.notes);
        assert!(p.standing.is_none(), "{:?}", p.standing);
        assert_eq!(p.span(Phase::Transient1).status, Status::Complete);
        assert_eq!(p.span(Phase::Seated).status, Status::Complete);
    }

    /// The synthetic rise seen through noisy markers (COM noise 1 mm per coordinate, 6 Hz
    /// low-pass) with exact plates: `residual = m (a_kin − a_true)`.
    fn noisy_markers_exact_plates(rise_s: f64) -> (TrialData, [f64; 3]) {
        use crate::signal::{Butterworth, ButterworthSpec, first_derivative};
        let (mut t, truth) = synthetic(rise_s);
        let (fs, t0, m) = (100.0, 1.003, 70.0);
        // Exact COM acceleration of `synthetic`'s minimum-jerk paths.
        let d2 = |u: f64, dur: f64| {
            if !(0.0..=1.0).contains(&u) {
                return 0.0;
            }
            (60.0 * u - 180.0 * u * u + 120.0 * u * u * u) / (dur * dur)
        };
        let (dx, dz) = (0.6 * rise_s, 0.8 * rise_s);
        let ux = |t: f64| (t - t0) / dx;
        let uz = |t: f64| (t - t0 - 0.2 * rise_s) / dz;
        let mut seed = 987654321u64;
        let mut noise = || gaussian(&mut seed);
        let f = Butterworth::new(ButterworthSpec::lowpass(2, 6.0).zero_phase_3db(), fs).unwrap();
        let d = |v: &[f64]| first_derivative(v, fs).unwrap();
        let x: Vec<f64> = t
            .time
            .iter()
            .map(|&s| 0.25 * mj(ux(s)) + 1e-3 * noise())
            .collect();
        let z: Vec<f64> = t
            .time
            .iter()
            .map(|&s| 0.55 + 0.4 * mj(uz(s)) + 1e-3 * noise())
            .collect();
        let (x, z) = (f.filtfilt(&x).unwrap(), f.filtfilt(&z).unwrap());
        let (vx, vz) = (d(&x), d(&z));
        let (ax, az) = (d(&vx), d(&vz));
        let rx: Vec<f64> = (0..t.n_frames())
            .map(|k| m * (ax[k] - 0.25 * d2(ux(t.time[k]), dx)))
            .collect();
        let rz: Vec<f64> = (0..t.n_frames())
            .map(|k| m * (az[k] - 0.4 * d2(uz(t.time[k]), dz)))
            .collect();
        let zeros = vec![0.0; t.n_frames()];
        t.com.v = [vx, zeros.clone(), vz];
        t.com.a = [ax, zeros.clone(), az];
        t.residual_force = [rx, zeros.clone(), rz];
        (t, truth)
    }

    #[test]
    fn plate_forces_take_marker_noise_out_of_the_speed_rules() {
        for rise in [1.35, 2.7] {
            let (t, [onset, _, standing]) = noisy_markers_exact_plates(rise);
            let err = |p: &TrialPhases| {
                let e =
                    |b: &Option<Boundary>, truth: f64| (b.as_ref().unwrap().time_s - truth) * 100.0;
                (e(&p.onset, onset), e(&p.standing, standing))
            };
            let fused = detect(&t, &PhaseStage::default(), 70.0, 9.81);
            let kin_stage = PhaseStage {
                com_velocity: ComVelocity::Kinematic,
                ..PhaseStage::default()
            };
            let kin = detect(&t, &kin_stage, 70.0, 9.81);
            let (f, k) = (err(&fused), err(&kin));
            eprintln!(
                "rise {rise} s, onset / standing (frames): fused {f:+.2?}, kinematic {k:+.2?}"
            );
            assert!(
                fused
                    .notes
                    .iter()
                    .any(|n| n.contains("integrated plate forces above")),
                "{:?}",
                fused.notes
            );
            assert!(
                kin.notes
                    .iter()
                    .any(|n| n.contains("kinematic (pipeline setting)"))
            );
            assert!(f.0.abs() <= 0.5 && f.1.abs() <= 0.5, "fused {f:?}");
            assert!(
                f.0.abs().max(f.1.abs()) < k.0.abs().max(k.1.abs()),
                "fused {f:?} vs kinematic {k:?}"
            );
        }
    }

    #[test]
    fn plates_that_miss_a_support_fall_back_to_the_kinematic_velocity() {
        let (mut t, _) = noisy_markers_exact_plates(2.7);
        // A 40 N, 1.5 Hz push the plates do not see (a hand on an armrest).
        for (k, r) in t.residual_force[2].iter_mut().enumerate() {
            *r += 40.0 * (2.0 * std::f64::consts::PI * 1.5 * k as f64 / 100.0).sin();
        }
        let p = detect(&t, &PhaseStage::default(), 70.0, 9.81);
        assert!(
            p.notes
                .iter()
                .any(|n| n.contains("a support the plates miss")),
            "{:?}",
            p.notes
        );
        let kin_stage = PhaseStage {
            com_velocity: ComVelocity::Kinematic,
            ..PhaseStage::default()
        };
        let kin = detect(&t, &kin_stage, 70.0, 9.81);
        assert_eq!(p.com_speed, kin.com_speed);
        // No seat plate: kinematic too.
        let mut seatless = t.clone();
        seatless
            .plates
            .retain(|pl| pl.body.as_deref() != Some("pelvis"));
        let q = detect(&seatless, &PhaseStage::default(), 70.0, 9.81);
        assert!(
            q.notes
                .iter()
                .any(|n| n.contains("no seat plate or no floor plate")),
            "{:?}",
            q.notes
        );
    }

    #[test]
    fn a_small_adjustment_just_after_standing_does_not_move_it() {
        // 30 ms after standing reached, a 0.15 s postural adjustment peaking at 30 mm/s:
        // above the slow rise's 5 % level (18 mm/s), below the 50 mm/s quiet band, so
        // the subject is still standing still. (The level alone, held for
        // min_phase_s, would put standing after the adjustment, 14 frames late.)
        let (mut t, [_, _, standing]) = synthetic(2.7);
        let (ta, dur) = (standing + 0.03, 0.15);
        for k in 0..t.n_frames() {
            let u = (t.time[k] - ta) / dur;
            if (0.0..=1.0).contains(&u) {
                t.com.v[0][k] += 0.030 * (std::f64::consts::PI * u).sin().powi(2);
            }
        }
        let p = detect_kinematic(&t);
        let d = (p.standing.as_ref().unwrap().time_s - standing) * 100.0;
        eprintln!("standing with an adjustment after it: {d:+.2} frames");
        assert!(d.abs() <= 2.0, "{d:+.2} frames; {:?}", p.notes);
        // The same with the level as the only band: the adjustment moves standing.
        let lv = p.rise_level_m_s;
        let speed = t.com.speed();
        let anchor = (0..t.n_frames())
            .max_by(|&a, &b| t.com.v[2][a].total_cmp(&t.com.v[2][b]))
            .unwrap();
        let plain = level_span(&t.time, &speed, anchor, lv, lv, 10).unwrap();
        let dp = (plain.end.unwrap() - standing) * 100.0;
        eprintln!("  with the level alone: {dp:+.2} frames");
        assert!(dp > 5.0, "the case must discriminate: {dp:+.2}");
    }

    #[test]
    fn runs_are_inclusive() {
        let v = [1, 1, 0, 1, 1, 1, 0];
        assert_eq!(runs(7, |k| v[k] == 1), vec![(0, 1), (3, 5)]);
    }
}
