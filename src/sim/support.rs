//! Base of support and centre of pressure (seed 003 §3, Fig. 4 right): the combined
//! centre of pressure of the foot contact points and its signed distance to the
//! boundary of their convex hull.
//!
//! * [`convex_hull_into`] — Andrew's monotone chain on the floor-plane points `(x, y)`,
//!   counter-clockwise, collinear points dropped.
//! * [`signed_distance`] — distance from a point to the hull's boundary, positive
//!   inside (the nearest edge), negative outside (minus the distance to the hull);
//!   the seed's "distance to the nearest edge of the BoS", which reaches 0 when the
//!   CoP sits on the edge.
//! * [`center_of_pressure`] — `Σ Nᵢ pᵢ / Σ Nᵢ` of point contacts on a horizontal
//!   floor (tangential forces at the floor do not move it), `None` when unloaded.
//!
//! The floor is the base frame's `x–y` plane (normal +z), as in the scenarios.

use nalgebra::{Vector2, Vector3};

fn cross(o: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
}

/// The convex hull of `points` (counter-clockwise, no repeated or collinear vertices)
/// into `hull` (cleared first; `scratch` is a reusable sort buffer).
pub fn convex_hull_into(
    points: &[Vector2<f64>],
    scratch: &mut Vec<Vector2<f64>>,
    hull: &mut Vec<Vector2<f64>>,
) {
    scratch.clear();
    scratch.extend_from_slice(points);
    scratch.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    scratch.dedup();
    hull.clear();
    if scratch.len() < 3 {
        hull.extend_from_slice(scratch);
        return;
    }
    // Lower hull, then upper hull; pop while the turn is not strictly left.
    for p in scratch.iter() {
        while hull.len() >= 2 && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 0.0 {
            hull.pop();
        }
        hull.push(*p);
    }
    let lower = hull.len() + 1;
    for p in scratch.iter().rev().skip(1) {
        while hull.len() >= lower && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 0.0 {
            hull.pop();
        }
        hull.push(*p);
    }
    hull.pop();
}

/// Distance from `p` to segment `a–b`.
fn segment_distance(p: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    (p - (a + ab * t)).norm()
}

/// Signed distance (m) from `p` to the boundary of the counter-clockwise convex
/// polygon `hull`: positive inside, negative outside. `NaN` for fewer than 3 vertices.
pub fn signed_distance(hull: &[Vector2<f64>], p: &Vector2<f64>) -> f64 {
    let n = hull.len();
    if n < 3 {
        return f64::NAN;
    }
    let mut d = f64::INFINITY;
    let mut inside = true;
    for i in 0..n {
        let (a, b) = (&hull[i], &hull[(i + 1) % n]);
        d = d.min(segment_distance(p, a, b));
        if cross(a, b, p) < 0.0 {
            inside = false;
        }
    }
    if inside { d } else { -d }
}

/// Combined centre of pressure `(x, y)` of point contacts at `points` with normal
/// forces `normal` (N), or `None` when `Σ N` is not positive.
pub fn center_of_pressure(points: &[Vector3<f64>], normal: &[f64]) -> Option<Vector2<f64>> {
    let total: f64 = normal.iter().sum();
    if !(total > 0.0) {
        return None;
    }
    let s = points
        .iter()
        .zip(normal)
        .fold(Vector2::zeros(), |acc, (p, n)| {
            acc + Vector2::new(p.x, p.y) * *n
        });
    Some(s / total)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> Vector2<f64> {
        Vector2::new(x, y)
    }

    #[test]
    fn hull_and_signed_distance_of_a_square_and_a_triangle() {
        let pts = [
            v(0.0, 0.0),
            v(1.0, 0.0),
            v(0.5, 0.5),
            v(1.0, 1.0),
            v(0.0, 1.0),
            v(0.5, 0.0), // collinear on an edge
            v(0.2, 0.7),
            v(1.0, 1.0), // repeated
        ];
        let (mut s, mut h) = (Vec::new(), Vec::new());
        convex_hull_into(&pts, &mut s, &mut h);
        assert_eq!(h, vec![v(0.0, 0.0), v(1.0, 0.0), v(1.0, 1.0), v(0.0, 1.0)]);
        assert!((signed_distance(&h, &v(0.5, 0.5)) - 0.5).abs() < 1e-15);
        assert!((signed_distance(&h, &v(0.9, 0.3)) - 0.1).abs() < 1e-15);
        assert!((signed_distance(&h, &v(2.0, 0.5)) + 1.0).abs() < 1e-15);
        assert!((signed_distance(&h, &v(2.0, 2.0)) + 2f64.sqrt()).abs() < 1e-15);
        assert_eq!(signed_distance(&h, &v(1.0, 0.4)), 0.0);
        // A 3-4-5 right triangle: the incentre lies at the inradius (a + b − c)/2 = 1.
        convex_hull_into(&[v(0.0, 0.0), v(4.0, 0.0), v(0.0, 3.0)], &mut s, &mut h);
        assert_eq!(h.len(), 3);
        assert!((signed_distance(&h, &v(1.0, 1.0)) - 1.0).abs() < 1e-15);
        // The distance from a point just outside the hypotenuse.
        let n = v(3.0, 4.0) / 5.0;
        let foot = v(2.0, 1.5);
        assert!((signed_distance(&h, &(foot + n * 0.01)) + 0.01).abs() < 1e-12);
        assert!(signed_distance(&h[..2], &v(0.0, 0.0)).is_nan());
    }

    #[test]
    fn cop_is_the_normal_force_weighted_mean() {
        let p = [
            Vector3::new(0.0, 0.0, -0.001),
            Vector3::new(0.2, 0.0, 0.0),
            Vector3::new(0.0, 0.1, 0.0),
        ];
        let c = center_of_pressure(&p, &[100.0, 300.0, 100.0]).unwrap();
        assert!((c - v(0.12, 0.02)).norm() < 1e-15);
        assert!(center_of_pressure(&p, &[0.0, 0.0, 0.0]).is_none());
    }
}
