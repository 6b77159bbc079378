//! Piecewise quintic Hermite profiles: C² functions of time through knots that fix
//! value, rate and acceleration.
//!
//! Each segment `[t_k, t_{k+1}]` is the unique quintic matching `(p, ṗ, p̈)` at both
//! ends, so the profile and its first two derivatives are continuous everywhere.
//! Before the first knot and after the last one the profile holds the end value; the
//! end knots therefore carry zero rate and acceleration (checked by [`Profile::new`]),
//! which keeps the held phases C² as well. A knot with zero rate and acceleration at
//! both ends of a segment gives the minimum-jerk point-to-point move.

use super::SynthError;

/// One knot: time (s), value, first and second time derivative (value units per s,
/// per s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Knot {
    /// Time (s).
    pub t: f64,
    /// Value (e.g. rad).
    pub p: f64,
    /// Rate (value units/s).
    pub v: f64,
    /// Acceleration (value units/s²).
    pub a: f64,
}

impl Knot {
    /// A knot at rest (zero rate and acceleration).
    pub fn rest(t: f64, p: f64) -> Self {
        Knot {
            t,
            p,
            v: 0.0,
            a: 0.0,
        }
    }
}

/// A C² piecewise-quintic function of time.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    knots: Vec<Knot>,
    /// Polynomial coefficients `c0..c5` of each segment in `τ = t − t_k`.
    coef: Vec<[f64; 6]>,
}

impl Profile {
    /// Build a profile through `knots` (strictly increasing times, at rest at both ends).
    pub fn new(what: &str, knots: Vec<Knot>) -> Result<Self, SynthError> {
        Self::build(what, knots, true)
    }

    /// Like [`Profile::new`] but the first knot may be moving: the profile is then
    /// meant to be used from the first knot's time on (before it, it holds the first
    /// knot's value, rate and acceleration, continuing nothing).
    pub fn from_moving_start(what: &str, knots: Vec<Knot>) -> Result<Self, SynthError> {
        Self::build(what, knots, false)
    }

    fn build(what: &str, knots: Vec<Knot>, rest_start: bool) -> Result<Self, SynthError> {
        let bad = |why: String| SynthError::Design {
            what: format!("profile '{what}': {why}"),
        };
        if knots.is_empty() {
            return Err(bad("needs at least one knot".into()));
        }
        if knots
            .iter()
            .any(|k| !(k.t.is_finite() && k.p.is_finite() && k.v.is_finite() && k.a.is_finite()))
        {
            return Err(bad("knot values must be finite".into()));
        }
        for w in knots.windows(2) {
            if !(w[1].t > w[0].t) {
                return Err(bad(format!(
                    "knot times must increase ({} s then {} s)",
                    w[0].t, w[1].t
                )));
            }
        }
        let (first, last) = (knots[0], knots[knots.len() - 1]);
        if (rest_start && (first.v != 0.0 || first.a != 0.0)) || last.v != 0.0 || last.a != 0.0 {
            return Err(bad("the first and last knots must be at rest".into()));
        }
        let coef = knots.windows(2).map(|w| quintic(&w[0], &w[1])).collect();
        Ok(Profile { knots, coef })
    }

    /// A constant profile.
    pub fn constant(p: f64) -> Self {
        Profile {
            knots: vec![Knot::rest(0.0, p)],
            coef: Vec::new(),
        }
    }

    /// The knots.
    pub fn knots(&self) -> &[Knot] {
        &self.knots
    }

    /// Value, rate and acceleration at time `t` (s).
    pub fn eval(&self, t: f64) -> [f64; 3] {
        let k = &self.knots;
        if t <= k[0].t {
            return [k[0].p, k[0].v, k[0].a];
        }
        let last = k[k.len() - 1];
        if t >= last.t {
            return [last.p, 0.0, 0.0];
        }
        // Segment containing t (few knots: a linear scan is fastest).
        let i = k.windows(2).position(|w| t < w[1].t).unwrap_or(0);
        let c = &self.coef[i];
        let x = t - k[i].t;
        let p = c[0] + x * (c[1] + x * (c[2] + x * (c[3] + x * (c[4] + x * c[5]))));
        let v = c[1] + x * (2.0 * c[2] + x * (3.0 * c[3] + x * (4.0 * c[4] + x * 5.0 * c[5])));
        let a = 2.0 * c[2] + x * (6.0 * c[3] + x * (12.0 * c[4] + x * 20.0 * c[5]));
        [p, v, a]
    }
}

/// Coefficients of the quintic on `[k0.t, k1.t]` matching value, rate and acceleration
/// at both ends.
fn quintic(k0: &Knot, k1: &Knot) -> [f64; 6] {
    let h = k1.t - k0.t;
    let (h2, h3) = (h * h, h * h * h);
    let dp = k1.p - k0.p;
    let c3 = (20.0 * dp - (8.0 * k1.v + 12.0 * k0.v) * h - (3.0 * k0.a - k1.a) * h2) / (2.0 * h3);
    let c4 = (-30.0 * dp + (14.0 * k1.v + 16.0 * k0.v) * h + (3.0 * k0.a - 2.0 * k1.a) * h2)
        / (2.0 * h3 * h);
    let c5 = (12.0 * dp - 6.0 * (k1.v + k0.v) * h - (k0.a - k1.a) * h2) / (2.0 * h3 * h2);
    [k0.p, k0.v, 0.5 * k0.a, c3, c4, c5]
}
