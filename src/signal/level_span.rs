//! The stretch of a signal above a level around a peak, with its ends interpolated
//! between samples: the threshold-crossing rule used to time the start and end of a
//! movement from a speed (e.g. "the rise lasts while the COM speed is at least 5 % of
//! its peak").
//!
//! Dips below the level shorter than `min_below` samples are bridged (noise, a brief
//! pause), so an end is accepted only where the signal then stays below the level
//! for at least `min_below` samples. The same function times the generator's events
//! from the noise-free speed and the report's phases from the measured one, so the
//! two follow one definition.

/// Where the stretch above a level starts and ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelSpan {
    /// First sample of the stretch (inclusive).
    pub first: usize,
    /// Last sample of the stretch (inclusive).
    pub last: usize,
    /// Upward crossing before `first`, interpolated linearly (time units of the
    /// input); `None` when no sustained stretch below the level precedes it (the record
    /// starts during the stretch, or a NaN sample comes first).
    pub start: Option<f64>,
    /// Downward crossing after `last`, likewise; `None` when the signal does not then
    /// stay below the level for `min_below` samples inside the record.
    pub end: Option<f64>,
}

/// The stretch around sample `peak` where `x ≥ level`. It ends where `x` crosses below
/// `level` and then stays below `hold` (≥ `level`; `hold = level` for the plain rule)
/// for at least `min_below` samples (at least 1); a dip below `level` that is not
/// held that long is bridged (noise, a brief pause). With `hold > level` the signal
/// may wander between the two after the crossing (sway after a movement) without
/// moving the end. `time` and `x` have the same length; `None` if `peak` is out of
/// range or `x[peak]` is not at least `level`.
///
/// A NaN sample ends the search in its direction: that end is then `None`.
pub fn level_span(
    time: &[f64],
    x: &[f64],
    peak: usize,
    level: f64,
    hold: f64,
    min_below: usize,
) -> Option<LevelSpan> {
    let n = x.len().min(time.len());
    if peak >= n || !(x[peak] >= level) {
        return None;
    }
    let hold = hold.max(level);
    let min_below = min_below.max(1);
    // Backwards from the peak.
    let mut first = peak;
    let start = loop {
        if first == 0 {
            break None;
        }
        let k = first - 1;
        if x[k].is_nan() {
            break None;
        }
        if x[k] >= level {
            first = k;
            continue;
        }
        // Crossed between k and `first`: held below `hold` for min_below samples up
        // to k? (NaN is not below.)
        let held = (0..min_below).all(|i| k >= i && x[k - i] < hold);
        if held {
            break Some(crossing(time, x, k, first, level));
        }
        // Not held: bridge to the nearest earlier sample that is not below the level.
        match (0..k).rev().find(|&i| !(x[i] < level)) {
            Some(i) if !x[i].is_nan() => first = i,
            _ => break None,
        }
    };
    let mut last = peak;
    let end = loop {
        if last + 1 >= n {
            break None;
        }
        let k = last + 1;
        if x[k].is_nan() {
            break None;
        }
        if x[k] >= level {
            last = k;
            continue;
        }
        let held = (0..min_below).all(|i| k + i < n && x[k + i] < hold);
        if held {
            break Some(crossing(time, x, last, k, level));
        }
        match (k + 1..n).find(|&i| !(x[i] < level)) {
            Some(i) if !x[i].is_nan() => last = i,
            _ => break None,
        }
    };
    Some(LevelSpan {
        first,
        last,
        start,
        end,
    })
}

/// The local maximum of `x` reached from sample `start` by stepping to the larger
/// neighbour while it is larger (NaN neighbours are not taken): the peak of the hump
/// that `start` is on, whatever larger humps lie elsewhere in the record.
pub fn climb_to_peak(x: &[f64], start: usize) -> usize {
    let n = x.len();
    let mut k = start.min(n.saturating_sub(1));
    loop {
        let here = x.get(k).copied().unwrap_or(f64::NAN);
        let left = if k > 0 { x[k - 1] } else { f64::NAN };
        let right = x.get(k + 1).copied().unwrap_or(f64::NAN);
        if right > here && !(left > right) {
            k += 1;
        } else if left > here {
            k -= 1;
        } else {
            return k;
        }
    }
}

/// Time at which the straight line through samples `a` and `b` (adjacent, one on each
/// side of `level`) crosses it.
fn crossing(time: &[f64], x: &[f64], a: usize, b: usize, level: f64) -> f64 {
    let (xa, xb) = (x[a], x[b]);
    if xa == xb {
        return time[b];
    }
    time[a] + (time[b] - time[a]) * (level - xa) / (xb - xa)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_of_a_bump_are_interpolated_and_short_dips_bridged() {
        // A triangle 0 → 1 → 0 over [1, 3] s sampled at 10 Hz: level 0.25 is crossed
        // at 1.25 s and 2.75 s exactly (linear between samples).
        let time: Vec<f64> = (0..41).map(|k| k as f64 * 0.1).collect();
        let mut x: Vec<f64> = time
            .iter()
            .map(|&t| (1.0 - (t - 2.0).abs()).max(0.0))
            .collect();
        let s = level_span(&time, &x, 20, 0.25, 0.25, 3).unwrap();
        assert!((s.start.unwrap() - 1.25).abs() < 1e-12 && (s.end.unwrap() - 2.75).abs() < 1e-12);
        assert_eq!((s.first, s.last), (13, 27));
        // A two-sample dip inside is bridged; a three-sample one is not.
        x[17] = 0.0;
        x[18] = 0.0;
        assert_eq!(level_span(&time, &x, 20, 0.25, 0.25, 3).unwrap().first, 13);
        x[19] = 0.0;
        let s = level_span(&time, &x, 20, 0.25, 0.25, 3).unwrap();
        assert_eq!(s.first, 20);
        assert!((s.start.unwrap() - (1.9 + 0.1 * 0.25)).abs() < 1e-12);
        // Too few samples below at the end of the record: no end.
        let cut = &x[..28];
        assert_eq!(
            level_span(&time[..28], cut, 20, 0.25, 0.25, 3).unwrap().end,
            None
        );
        // A NaN before the start: no start.
        x[12] = f64::NAN;
        x[17..20].fill(0.5);
        assert_eq!(
            level_span(&time, &x, 20, 0.25, 0.25, 3).unwrap().start,
            None
        );
        // The peak must be at the level.
        assert!(level_span(&time, &x, 5, 0.25, 0.25, 3).is_none());
    }

    #[test]
    fn after_the_peak_short_dips_are_bridged_and_a_nan_leaves_the_end_open() {
        let time: Vec<f64> = (0..41).map(|k| k as f64 * 0.1).collect();
        let tri: Vec<f64> = time
            .iter()
            .map(|&t| (1.0 - (t - 2.0).abs()).max(0.0))
            .collect();
        let mut x = tri.clone();
        x[22] = 0.0;
        x[23] = 0.0;
        assert_eq!(level_span(&time, &x, 20, 0.25, 0.25, 3).unwrap().last, 27);
        x[21] = 0.0;
        let s = level_span(&time, &x, 20, 0.25, 0.25, 3).unwrap();
        assert_eq!(s.last, 20);
        assert!((s.end.unwrap() - (2.0 + 0.1 * 0.75)).abs() < 1e-12);
        let mut x = tri;
        x[30] = f64::NAN;
        let s = level_span(&time, &x, 20, 0.25, 0.25, 3).unwrap();
        assert_eq!((s.last, s.end), (27, None));
    }

    #[test]
    fn a_hold_band_keeps_the_first_crossing_despite_wandering_above_the_level() {
        // After the peak the signal crosses 0.25 between samples 27 and 28, then wanders
        // at 0.3 (above the level, below a hold band of 0.4) before settling.
        let time: Vec<f64> = (0..41).map(|k| k as f64 * 0.1).collect();
        let mut x: Vec<f64> = time
            .iter()
            .map(|&t| (1.0 - (t - 2.0).abs()).max(0.0))
            .collect();
        x[30] = 0.3;
        x[31] = 0.3;
        let plain = level_span(&time, &x, 20, 0.25, 0.25, 3).unwrap();
        assert_eq!(
            plain.last, 31,
            "the plain rule waits for 3 samples below the level"
        );
        let held = level_span(&time, &x, 20, 0.25, 0.4, 3).unwrap();
        assert_eq!(held.last, 27);
        assert!((held.end.unwrap() - 2.75).abs() < 1e-12);
        // Above the hold band it is movement again: the span goes on.
        x[30] = 0.5;
        assert_eq!(level_span(&time, &x, 20, 0.25, 0.4, 3).unwrap().last, 31);
    }

    #[test]
    fn climbing_finds_the_top_of_the_hump_it_starts_on() {
        // Two humps: 0.5 at sample 3 and 1.0 at sample 9.
        let x = [0.0, 0.2, 0.4, 0.5, 0.3, 0.1, 0.4, 0.7, 0.9, 1.0, 0.6, 0.0];
        assert_eq!(climb_to_peak(&x, 1), 3);
        assert_eq!(climb_to_peak(&x, 4), 3);
        assert_eq!(climb_to_peak(&x, 6), 9);
        assert_eq!(climb_to_peak(&x, 11), 9);
        assert_eq!(climb_to_peak(&x, 5), 9); // from a valley, towards the larger neighbour
        assert_eq!(climb_to_peak(&[f64::NAN, 1.0, f64::NAN], 1), 1);
        assert_eq!(climb_to_peak(&[], 3), 0);
    }
}
