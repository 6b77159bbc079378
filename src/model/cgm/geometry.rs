//! CGM1 / Plug-in Gait geometry: the pelvis frame, the Davis and Harrington hip
//! centres, the chord rule for knee and ankle centres and the segment axes.
//!
//! Every function takes lab positions (m) and returns lab positions or rotation
//! matrices whose columns are the segment's x (anterior), y (left) and z (proximal /
//! up) axes in the lab. The same axis convention holds for every segment and both
//! sides (as in Plug-in Gait before its output sign changes, and as in `sts13`).

use nalgebra::{Matrix3, Vector3};

/// Davis et al. (1991) hip-centre regression angles (rad): θ = 28.4°, β = 18°, as
/// Plug-in Gait uses them (0.5 and 0.314 rad).
pub const DAVIS_THETA: f64 = 0.5;
/// See [`DAVIS_THETA`].
pub const DAVIS_BETA: f64 = 0.314;

fn unit(v: Vector3<f64>) -> Option<Vector3<f64>> {
    let n = v.norm();
    (n.is_finite() && n > 1e-9).then(|| v / n)
}

/// Pelvis axes and origin from the two ASIS and the sacrum (or mid-PSIS) point:
/// origin mid-ASIS, y from RASI to LASI, x the part of mid-ASIS − sacrum
/// perpendicular to y (anterior), z = x × y (up). `None` when degenerate.
pub fn pelvis_frame(
    lasi: &Vector3<f64>,
    rasi: &Vector3<f64>,
    sacrum: &Vector3<f64>,
) -> Option<(Matrix3<f64>, Vector3<f64>)> {
    let origin = (lasi + rasi) * 0.5;
    let y = unit(lasi - rasi)?;
    let fwd = origin - sacrum;
    let x = unit(fwd - y * fwd.dot(&y))?;
    let z = x.cross(&y);
    Some((Matrix3::from_columns(&[x, y, z]), origin))
}

/// Inputs of the Davis hip-centre regression (all in m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DavisInput {
    /// Mean of the two leg lengths (ASIS to medial malleolus).
    pub mean_leg_length: f64,
    /// Inter-ASIS distance.
    pub inter_asis: f64,
    /// ASIS-to-greater-trochanter distance of this side (`None`: the regression
    /// `0.1288 · leg length − 48.56 mm` on this side's leg length).
    pub asis_trochanter: Option<f64>,
    /// This side's leg length (for the ASIS–trochanter regression).
    pub leg_length: f64,
    /// Marker diameter.
    pub marker_diameter: f64,
}

/// Davis et al. (1991) hip joint centre of one side in the pelvis frame of
/// [`pelvis_frame`] (m; `left` selects the sign of y). In mm, with
/// `C = 0.115 L̄ − 15.3`, `a` = ASIS–trochanter distance, `r` = marker radius:
/// `x = C cos θ sin β − (a + r) cos β`, `y = ±(IAD/2 − C sin θ)`,
/// `z = −C cos θ cos β − (a + r) sin β`.
pub fn davis_hjc(d: &DavisInput, left: bool) -> Vector3<f64> {
    let mm = 1000.0;
    let c = 0.115 * d.mean_leg_length * mm - 15.3;
    let a = d
        .asis_trochanter
        .map(|a| a * mm)
        .unwrap_or(0.1288 * d.leg_length * mm - 48.56);
    let r = 0.5 * d.marker_diameter * mm;
    let (st, ct) = DAVIS_THETA.sin_cos();
    let (sb, cb) = DAVIS_BETA.sin_cos();
    let side = if left { 1.0 } else { -1.0 };
    Vector3::new(
        c * ct * sb - (a + r) * cb,
        side * (0.5 * d.inter_asis * mm - c * st),
        -c * ct * cb - (a + r) * sb,
    ) / mm
}

/// Harrington et al. (2007) hip joint centre of one side in the pelvis frame of
/// [`pelvis_frame`] (m), from the inter-ASIS width `pw` and the mid-ASIS to
/// mid-PSIS depth `pd` (m): in mm, `x = −0.24 PD − 9.9`, `y = ±(0.33 PW + 7.3)`,
/// `z = −0.30 PW − 10.9` (the ISB-frame regression rotated to x fwd, y left, z up).
pub fn harrington_hjc(pw: f64, pd: f64, left: bool) -> Vector3<f64> {
    let (pw, pd) = (pw * 1000.0, pd * 1000.0);
    let side = if left { 1.0 } else { -1.0 };
    Vector3::new(
        -0.24 * pd - 9.9,
        side * (0.33 * pw + 7.3),
        -0.30 * pw - 10.9,
    ) / 1000.0
}

/// The chord rule (Plug-in Gait's knee and ankle centres): the point `J` at distance
/// `offset` from the lateral marker `lateral`, in the plane of `proximal` (the
/// proximal joint centre), `wand` and `lateral`, such that `proximal − J` is
/// perpendicular to `lateral − J`, on the side of the line `lateral → proximal` away
/// from the wand. Closed form: with `d = |proximal − lateral|`, `u` the unit vector
/// from `lateral` to `proximal` and `v` the in-plane unit normal to `u` pointing
/// away from the wand, `J = lateral + offset (cos α u + sin α v)`, `cos α = offset / d`
/// (Thales: `J` lies on the sphere of diameter `lateral–proximal`). `None` when the
/// three points are collinear or `offset ≥ d`.
pub fn chord(
    offset: f64,
    proximal: &Vector3<f64>,
    wand: &Vector3<f64>,
    lateral: &Vector3<f64>,
) -> Option<Vector3<f64>> {
    let d = (proximal - lateral).norm();
    if !(offset > 0.0 && d > offset) {
        return None;
    }
    let u = (proximal - lateral) / d;
    let w = wand - lateral;
    let v = unit(-(w - u * w.dot(&u)))?;
    let ca = offset / d;
    let sa = (1.0 - ca * ca).sqrt();
    Some(lateral + (u * ca + v * sa) * offset)
}

/// Axes of a long segment (thigh, shank): z from `distal` to `proximal`, the
/// medio-lateral direction from `lateral` (a marker on the lateral side of the
/// distal joint: KNE for the thigh, ANK for the shank) so that y points to the
/// subject's left on both sides, x = y × z (anterior), y = z × x.
pub fn long_segment_axes(
    proximal: &Vector3<f64>,
    distal: &Vector3<f64>,
    lateral: &Vector3<f64>,
    left: bool,
) -> Option<Matrix3<f64>> {
    let z = unit(proximal - distal)?;
    let y0 = if left {
        lateral - distal
    } else {
        distal - lateral
    };
    let x = unit(y0.cross(&z))?;
    let y = z.cross(&x);
    Some(Matrix3::from_columns(&[x, y, z]))
}

/// Foot axes with the long axis `from → to` and the medio-lateral axis taken from the
/// shank's ankle flexion axis `ankle_axis` (lab, unit): x = long axis,
/// z = x × ankle_axis (dorsal), y = z × x. The uncorrected Plug-in Gait foot uses
/// AJC → TOE; the anatomical (static) foot uses HEE → TOE, with the heel at the toe's
/// height for a flat foot.
pub fn foot_axes(
    from: &Vector3<f64>,
    to: &Vector3<f64>,
    ankle_axis: &Vector3<f64>,
) -> Option<Matrix3<f64>> {
    let x = unit(to - from)?;
    let z = unit(x.cross(ankle_axis))?;
    let y = z.cross(&x);
    Some(Matrix3::from_columns(&[x, y, z]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    #[test]
    fn davis_matches_hand_computation() {
        // Leg 920 mm, IAD 245.244 mm, ASIS–trochanter 69.936 mm, marker 14 mm (the btk
        // lower-body subject). By hand: C = 0.115·920 − 15.3 = 90.5; a + r = 76.936;
        // x = 90.5·cos0.5·sin0.314 − 76.936·cos0.314 = 24.5305 − 73.1743 = −48.6438;
        // y = 122.622 − 90.5·sin0.5 = 122.622 − 43.3881 = 79.2340;
        // z = −90.5·cos0.5·cos0.314 − 76.936·sin0.314 = −75.5380 − 23.7629 = −99.3009.
        let d = DavisInput {
            mean_leg_length: 0.920,
            inter_asis: 0.245244,
            asis_trochanter: Some(0.069936),
            leg_length: 0.920,
            marker_diameter: 0.014,
        };
        let l = davis_hjc(&d, true) * 1000.0;
        let r = davis_hjc(&d, false) * 1000.0;
        for (got, want) in [(l.x, -48.6438), (l.y, 79.2340), (l.z, -99.3009)] {
            assert!((got - want).abs() < 2e-3, "{got} vs {want}");
        }
        assert_eq!((r.x, r.z), (l.x, l.z));
        assert!((r.y + l.y).abs() < 1e-12);
        // Without an ASIS–trochanter distance, a = 0.1288·920 − 48.56 = 69.936 mm: the
        // same value by construction of the numbers above.
        let d2 = DavisInput {
            asis_trochanter: None,
            ..d
        };
        assert!((davis_hjc(&d2, true) - davis_hjc(&d, true)).norm() < 1e-6);
    }

    #[test]
    fn harrington_matches_regression() {
        let h = harrington_hjc(0.245, 0.160, false) * 1000.0;
        assert!((h.x - (-0.24 * 160.0 - 9.9)).abs() < 1e-9);
        assert!((h.y + (0.33 * 245.0 + 7.3)).abs() < 1e-9);
        assert!((h.z - (-0.30 * 245.0 - 10.9)).abs() < 1e-9);
    }

    #[test]
    fn chord_satisfies_its_geometric_construction() {
        // A thigh: hip centre above, lateral knee marker, wand on the lateral thigh
        // and somewhat anterior.
        let hjc = v(0.02, 0.08, 0.90);
        let kne = v(0.0, 0.16, 0.48);
        let thi = v(0.06, 0.19, 0.70);
        let off = 0.5 * (0.102 + 0.014);
        let j = chord(off, &hjc, &thi, &kne).unwrap();
        // Distance to the lateral marker.
        assert!(((j - kne).norm() - off).abs() < 1e-12);
        // Right angle at the joint centre.
        assert!((hjc - j).dot(&(kne - j)).abs() < 1e-12);
        // In the plane of the three markers.
        let n = (thi - kne).cross(&(hjc - kne)).normalize();
        assert!((j - kne).dot(&n).abs() < 1e-12);
        // Medial of the lateral marker (smaller y on this left leg), on the side away
        // from the wand.
        assert!(j.y < kne.y);
        let u = (hjc - kne).normalize();
        let side = |p: Vector3<f64>| {
            let w = p - kne;
            (w - u * w.dot(&u)).dot(&(j - kne - u * (j - kne).dot(&u)))
        };
        assert!(side(thi) < 0.0);
        // Independent construction: intersect the circle of radius `off` about KNE in
        // the plane with the Thales sphere over KNE–HJC by bisection on the angle.
        let e1 = u;
        let e2 = n.cross(&e1);
        let f = |a: f64| {
            let p = kne + (e1 * a.cos() + e2 * a.sin()) * off;
            (hjc - p).dot(&(kne - p))
        };
        let want = {
            // Both roots lie at ±α from e1; take the one nearer j.
            let (mut lo, mut hi) = (0.0_f64, std::f64::consts::PI);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if f(lo) * f(mid) <= 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            let a = 0.5 * (lo + hi);
            let p1 = kne + (e1 * a.cos() + e2 * a.sin()) * off;
            let p2 = kne + (e1 * a.cos() - e2 * a.sin()) * off;
            if (p1 - j).norm() < (p2 - j).norm() {
                p1
            } else {
                p2
            }
        };
        assert!((want - j).norm() < 1e-9, "{} mm", 1e3 * (want - j).norm());
        // Degenerate inputs.
        assert!(chord(off, &hjc, &(kne + (hjc - kne) * 0.5), &kne).is_none());
        assert!(chord(1.0, &hjc, &thi, &kne).is_none());
    }

    #[test]
    fn frames_are_right_handed_and_point_left() {
        let (r, o) = pelvis_frame(
            &v(0.1, 0.12, 1.0),
            &v(0.1, -0.12, 1.0),
            &v(-0.08, 0.0, 1.02),
        )
        .unwrap();
        assert!((r.determinant() - 1.0).abs() < 1e-12);
        assert!((o - v(0.1, 0.0, 1.0)).norm() < 1e-12);
        assert!(r.column(1).y > 0.99 && r.column(0).x > 0.99);
        for left in [true, false] {
            let s = if left { 1.0 } else { -1.0 };
            let r = long_segment_axes(
                &v(0.0, s * 0.1, 0.9),
                &v(0.0, s * 0.1, 0.5),
                &v(0.0, s * 0.15, 0.5),
                left,
            )
            .unwrap();
            assert!((r.determinant() - 1.0).abs() < 1e-12);
            assert!(r.column(1).y > 0.99, "y points left on both sides");
            assert!(r.column(0).x > 0.99, "x anterior");
        }
        let f = foot_axes(&v(-0.05, 0.1, 0.03), &v(0.15, 0.1, 0.03), &Vector3::y()).unwrap();
        assert!((f.determinant() - 1.0).abs() < 1e-12 && f.column(2).z > 0.99);
    }
}
