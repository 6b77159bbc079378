//! Sit-to-stand phases (seed 001 §2.2) from the pipeline's tables: the seat plate's
//! vertical load, the feet load and the whole-body COM velocity, with the thresholds
//! of the pipeline's `[phases]` section. Rules (`docs/methods/report.md`):
//!
//! * **rise anchor** — the frame of the largest upward COM velocity `v_z` (a trial may
//!   also hold a sit-down; the rise is the movement that lifts the COM);
//! * **standing reached** — the first run of at least `min_phase_s` after the anchor
//!   with COM speed below `quiet_com_speed_m_s`; the boundary is refined by
//!   back-extrapolating `√speed` (linear in time for a movement that comes to rest with
//!   continuous acceleration) to zero; the standing phase ends where the speed leaves
//!   the quiet band for good (a sit-down after the rise) or at the end of the record;
//! * **seat-off** — the sustained downward crossing of `seat_off_fz_n` by the seat load
//!   nearest the anchor (loaded for `min_phase_s` before, unloaded for `min_phase_s`
//!   after), interpolated between frames. The seat load is the seat plate's `F_z`; with
//!   no seat plate but loaded floor plates it is estimated from the vertical momentum
//!   balance `S = W (1 + a_z/g) − F_feet` (W the mean feet load while standing, else
//!   m g);
//! * **rise onset** — the last quiet run (≥ `min_phase_s`, speed below the threshold)
//!   before seat-off (or the anchor), refined like standing: `√speed` is linear in time
//!   for a movement that starts from rest with continuous acceleration, and its zero is
//!   the onset.
//!
//! Phases: initial seated equilibrium `[first quiet frame, onset)`, transient 1
//! `[onset, seat-off)`, transient 2 `[seat-off, standing)`, final standing
//! `[standing, end of quiet run]`. A boundary outside the recording leaves the phases
//! next to it undetected, with the reason.

use crate::pipeline::config::PhaseStage;

use super::data::TrialData;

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

/// Least-squares line `y = a + b t`; `None` with fewer than 3 points.
fn line_fit(pts: &[(f64, f64)]) -> Option<(f64, f64)> {
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let (mt, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxx: f64 = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum();
    if !(sxx > 0.0) {
        return None;
    }
    let b = sxy / sxx;
    Some((my - b * mt, b))
}

/// Zero of `√(speed − floor)` extrapolated from the frames around the threshold
/// crossing at `k` (speed between `floor + (v − floor)/4` and `2v`, contiguous with
/// `k`); `floor` is the quiet run's median speed (noise and sway). `rising`: the speed
/// grows through `k` (onset) or falls (standing).
fn extrapolate_zero(
    time: &[f64],
    speed: &[f64],
    k: usize,
    v: f64,
    floor: f64,
    rising: bool,
) -> Option<f64> {
    let n = speed.len();
    let floor = if floor.is_finite() && floor < v {
        floor.max(0.0)
    } else {
        0.0
    };
    let lo_band = floor + (v - floor) / 4.0;
    let inband = |j: usize| speed[j].is_finite() && speed[j] >= lo_band && speed[j] <= 2.0 * v;
    // Extend both ways while the speed stays in the band.
    let (mut lo, mut hi) = (k, k);
    while lo > 0 && inband(lo - 1) {
        lo -= 1;
    }
    while hi + 1 < n && inband(hi + 1) {
        hi += 1;
    }
    let pts: Vec<(f64, f64)> = (lo..=hi)
        .filter(|&j| inband(j))
        .map(|j| (time[j], (speed[j] - floor).sqrt()))
        .collect();
    let (a, b) = line_fit(&pts)?;
    if (rising && !(b > 0.0)) || (!rising && !(b < 0.0)) {
        return None;
    }
    let t0 = -a / b;
    t0.is_finite().then_some(t0)
}

/// Median of the finite values.
fn median(v: impl Iterator<Item = f64>) -> f64 {
    let mut x: Vec<f64> = v.filter(|x| x.is_finite()).collect();
    if x.is_empty() {
        return f64::NAN;
    }
    x.sort_by(f64::total_cmp);
    x[x.len() / 2]
}

/// Detect the phases of trial `t` with the thresholds `p`; `mass_kg` and `g` (m/s²)
/// for the seat-load estimate.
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
    let speed = t.com.speed();
    let mut notes = Vec::new();
    let quiet = |k: usize| speed[k].is_finite() && speed[k] < vq;
    let quiet_runs: Vec<(usize, usize)> = runs(n, quiet)
        .into_iter()
        .filter(|(a, b)| b + 1 - a >= min_n)
        .collect();
    // Rise anchor: largest upward COM velocity.
    let anchor = (0..n)
        .filter(|&k| t.com.v[2][k].is_finite())
        .max_by(|&a, &b| t.com.v[2][a].total_cmp(&t.com.v[2][b]));
    let (seat, floor) = seat_and_floor(t);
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
    if !(t.com.v[2][anchor] > vq) {
        notes.push(format!(
            "the COM never rises faster than {vq} m/s: no sit-to-stand in this recording"
        ));
        return undetected(n, speed, feet_load, notes);
    }
    // Standing reached.
    let stand_run = quiet_runs.iter().copied().find(|(a, _)| *a > anchor);
    // The refined boundary stays between the threshold crossing and the slowest
    // frame of the quiet run (a movement cannot end after it is slowest).
    let slowest = |a: usize, b: usize| {
        (a..=b)
            .filter(|&k| speed[k].is_finite())
            .min_by(|&x, &y| speed[x].total_cmp(&speed[y]))
            .unwrap_or(a)
    };
    let standing = stand_run.map(|(a, b)| {
        let thr_t = interp(a, &speed, vq);
        let latest = time[slowest(a, b)].min(time[a] + 0.5);
        let floor = median((a..=b).map(|k| speed[k]));
        match extrapolate_zero(time, &speed, a, vq, floor, false) {
            Some(t0) if t0 >= time[a - 1] - 1e-9 && t0 <= latest + 1e-9 => Boundary {
                time_s: t0,
                rule: format!(
                    "COM speed < {vq} m/s for ≥ {} s; zero of √(speed − quiet median) extrapolated from the approach",
                    p.min_phase_s
                ),
            },
            Some(t0) if t0 > latest => Boundary {
                time_s: latest,
                rule: format!(
                    "COM speed < {vq} m/s for ≥ {} s; √speed extrapolation limited to the slowest frame of the quiet run",
                    p.min_phase_s
                ),
            },
            _ => Boundary {
                time_s: thr_t,
                rule: format!(
                    "COM speed crosses {vq} m/s (quiet for ≥ {} s after)",
                    p.min_phase_s
                ),
            },
        }
    });
    let standing_end_s = match stand_run {
        Some((_, b)) if b + 1 < n => {
            notes.push(format!(
                "the subject moves again from {:.2} s (COM speed ≥ {vq} m/s): the rest of the recording is not analysed",
                time[b + 1]
            ));
            time[b]
        }
        Some(_) => time[n - 1],
        None => f64::NAN,
    };
    if standing.is_none() {
        notes.push(format!(
            "final standing not reached in the recording (COM speed never stays below {vq} m/s for {} s after the rise)",
            p.min_phase_s
        ));
    }
    // Seat load.
    let (seat_source, seat_load) = match seat {
        Some(i) => (
            SeatSource::Plate(t.plates[i].number, t.plates[i].name.clone()),
            t.plates[i].fz.clone(),
        ),
        None if !floor.is_empty() => {
            let w_stand = stand_run.and_then(|(a, b)| {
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
                seat_off = Some(Boundary {
                    time_s: interp(k, &seat_load, thr),
                    rule: format!(
                        "{} vertical load falls below {thr} N (loaded ≥ {s} s before, unloaded ≥ {s} s after)",
                        match &seat_source {
                            SeatSource::Plate(num, name) => format!("seat plate {num} ({name})"),
                            _ => "estimated seat".to_string(),
                        },
                        s = p.min_phase_s
                    ),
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
    // Rise onset.
    let onset_anchor = seat_off
        .as_ref()
        .map(|b| time.partition_point(|&x| x < b.time_s).min(n - 1))
        .unwrap_or(anchor);
    let onset_run = quiet_runs
        .iter()
        .copied()
        .rev()
        .find(|(_, b)| *b < onset_anchor);
    let onset = onset_run.map(|(a, b)| {
        let k = b + 1; // first moving frame
        let thr_t = interp(k, &speed, vq);
        let earliest = time[slowest(a, b)].max(time[b] - 0.5);
        let floor = median((a..=b).map(|k| speed[k]));
        match extrapolate_zero(time, &speed, k, vq, floor, true) {
            Some(t0) if t0 >= earliest - 1e-9 && t0 <= time[k] + 1e-9 => Boundary {
                time_s: t0,
                rule: format!(
                    "COM speed < {vq} m/s for ≥ {} s before; zero of √(speed − quiet median) extrapolated from the start of the rise",
                    p.min_phase_s
                ),
            },
            Some(t0) if t0 < earliest => Boundary {
                time_s: earliest,
                rule: format!(
                    "COM speed < {vq} m/s for ≥ {} s before; √speed extrapolation limited to the slowest frame of the quiet run",
                    p.min_phase_s
                ),
            },
            _ => Boundary {
                time_s: thr_t,
                rule: format!(
                    "COM speed crosses {vq} m/s (quiet for ≥ {} s before)",
                    p.min_phase_s
                ),
            },
        }
    });
    if onset.is_none() {
        notes.push(format!(
            "no initial seated equilibrium in the recording (COM speed not below {vq} m/s for {} s before the rise): the recording starts during the movement",
            p.min_phase_s
        ));
    }
    let seated_start_s = onset_run.map(|(a, _)| time[a]).unwrap_or(f64::NAN);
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
            onset_run.map(|_| (seated_start_s, true)),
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
        notes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sqrt_extrapolation_recovers_a_quadratic_start() {
        // speed = c (t − t0)² from t0 = 1.003 s, sampled at 100 Hz.
        let time: Vec<f64> = (0..300).map(|k| k as f64 / 100.0).collect();
        let speed: Vec<f64> = time
            .iter()
            .map(|&t| {
                if t > 1.003 {
                    0.8 * (t - 1.003).powi(2)
                } else {
                    0.0
                }
            })
            .collect();
        let k = speed.iter().position(|&v| v >= 0.05).unwrap();
        let t0 = extrapolate_zero(&time, &speed, k, 0.05, 0.0, true).unwrap();
        assert!((t0 - 1.003).abs() < 1e-9, "{t0}");
    }

    #[test]
    fn runs_are_inclusive() {
        let v = [1, 1, 0, 1, 1, 1, 0];
        assert_eq!(runs(7, |k| v[k] == 1), vec![(0, 1), (3, 5)]);
    }
}
