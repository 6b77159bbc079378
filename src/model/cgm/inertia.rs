//! Segment inertias of the CGM from the static trial's joint centres and markers:
//! Dempster (Plug-in Gait's table) or de Leva mass fractions, centres of mass and
//! radii of gyration applied to the subject's own segment lengths, and the unmeasured
//! head, arms and trunk lumped into the pelvis.
//!
//! The lumped head–arms–trunk (HAT): thorax–abdomen, head–neck and both arms, with
//! their own inertias about their centres of mass (radii of gyration times Drillis &
//! Contini's stature-fraction lengths, Winter 2009 Fig. 4.1: C7–T1 at 0.818 H, ear canal
//! 0.936 H, wrist 0.485 H), all placed at the pelvis markers' centroid (the L4–L5
//! proxy). Not at their standing heights: in walking the trunk stays upright while the
//! pelvis tilts and turns, and a tall HAT rigidly fixed to the pelvis turns every pelvic
//! rotation into a centre-of-mass acceleration the plates never see (on the btk-data
//! walks the root residual force went from 101 / 108 N RMS with the standing-height HAT
//! to 51 / 68 N with this one, the moment from 51 / 32 to 22 / 14 N·m RMS). The pelvis
//! itself sits between the centroid and the mid-hip point at the table's fraction. The
//! same geometry serves both tables; only masses, centre-of-mass fractions and radii
//! differ.

use std::collections::BTreeMap;

use nalgebra::{Matrix3, Vector3};

use super::CgmSubject;
use super::Measurements;
use crate::model::bsp::{Sex, deleva, dempster, merge};
use crate::spatial::{Inertia, Transform};

/// Which body-segment-parameter table the CGM uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BspTable {
    /// Dempster (1955) via Winter (2009), as Plug-in Gait.
    #[default]
    Dempster,
    /// de Leva (1996) of the subject's sex.
    Deleva,
}

/// Mass fraction, centre-of-mass fraction from the proximal end, transverse and
/// longitudinal radii of gyration (fractions of the length).
#[derive(Debug, Clone, Copy)]
struct Params {
    mass: f64,
    com: f64,
    r: f64,
    r_long: f64,
}

fn params(table: BspTable, sex: Sex, seg: &str) -> Params {
    match table {
        BspTable::Dempster => {
            use dempster::Segment::*;
            let s = match seg {
                "thigh" => Thigh,
                "shank" => Shank,
                "foot" => Foot,
                "pelvis" => Pelvis,
                "thorax" => ThoraxAbdomen,
                "head" => HeadNeck,
                _ => Arm,
            };
            let r = dempster::row_for(s);
            Params {
                mass: r.mass_fraction,
                com: r.com_fraction,
                r: r.gyration,
                r_long: r.gyration_long,
            }
        }
        BspTable::Deleva => {
            use deleva::Segment::*;
            let one = |s: deleva::Segment| {
                let r = deleva::row_for(sex, s);
                Params {
                    mass: r.mass_fraction,
                    com: r.com_fraction,
                    r: 0.5 * (r.gyration[0] + r.gyration[1]),
                    r_long: r.gyration[2],
                }
            };
            match seg {
                "thigh" => one(Thigh),
                "shank" => one(Shank),
                "foot" => one(Foot),
                // The lower trunk (omphalion to mid-hip) is the pelvis; the centre of
                // mass fraction is measured from the omphalion (the upper end).
                "pelvis" => one(LowerTrunk),
                "thorax" => {
                    let (u, m) = (one(UpperTrunk), one(MiddleTrunk));
                    Params {
                        mass: u.mass + m.mass,
                        com: dempster::row_for(dempster::Segment::ThoraxAbdomen).com_fraction,
                        r: 0.5 * (u.r + m.r),
                        r_long: 0.5 * (u.r_long + m.r_long),
                    }
                }
                "head" => Params {
                    com: 1.0,
                    ..one(Head)
                },
                _ => {
                    let (a, f, h) = (one(UpperArm), one(Forearm), one(Hand));
                    let d = dempster::row_for(dempster::Segment::Arm);
                    Params {
                        mass: a.mass + f.mass + h.mass,
                        com: d.com_fraction,
                        r: d.gyration,
                        r_long: d.gyration_long,
                    }
                }
            }
        }
    }
}

/// A body with mass `m` at `com` (lab) whose long axis is `axis` (lab, unit), length
/// `len`, radii `r`, `r_long` (fractions), expressed in the body frame `(rot, origin)`.
fn segment(
    p: Params,
    body_mass: f64,
    com: Vector3<f64>,
    axis: Vector3<f64>,
    len: f64,
    frame: &(Matrix3<f64>, Vector3<f64>),
) -> Inertia {
    let m = p.mass * body_mass;
    let (it, il) = (m * (p.r * len).powi(2), m * (p.r_long * len).powi(2));
    // I = it (E − a aᵀ) + il a aᵀ in the lab, rotated into the body.
    let a = axis.normalize();
    let i_lab = (Matrix3::identity() - a * a.transpose()) * it + a * a.transpose() * il;
    let (r, o) = frame;
    Inertia::new(m, r.transpose() * (com - o), r.transpose() * i_lab * r)
}

/// Inertias of `pelvis` (with the HAT), `thigh_*`, `shank_*`, `foot_*` in their body
/// frames `frames` (rotation, origin; lab) from joint centres `jc` and markers.
pub(super) fn segment_inertias(
    markers: &BTreeMap<String, Vector3<f64>>,
    frames: &BTreeMap<String, (Matrix3<f64>, Vector3<f64>)>,
    jc: &BTreeMap<String, Vector3<f64>>,
    subject: &CgmSubject,
    table: BspTable,
    meas: &Measurements,
) -> Result<BTreeMap<String, Inertia>, String> {
    let mass = subject.mass;
    if !(mass.is_finite() && mass > 0.0) {
        return Err(format!("body mass {mass} kg"));
    }
    let p = |seg: &str| params(table, subject.sex, seg);
    let mut out = BTreeMap::new();
    let mut floor = f64::INFINITY;
    for (s, lo) in [("L", "l"), ("R", "r")] {
        let (hjc, kjc, ajc) = (
            jc[&format!("{s}HJC")],
            jc[&format!("{s}KJC")],
            jc[&format!("{s}AJC")],
        );
        let (hee, toe) = (markers[&format!("{s}HEE")], markers[&format!("{s}TOE")]);
        floor = floor.min(hee.z.min(toe.z) - 0.5 * meas.marker_diameter);
        let th = p("thigh");
        out.insert(
            format!("thigh_{lo}"),
            segment(
                th,
                mass,
                hjc + (kjc - hjc) * th.com,
                hjc - kjc,
                (hjc - kjc).norm(),
                &frames[&format!("thigh_{lo}")],
            ),
        );
        let sh = p("shank");
        out.insert(
            format!("shank_{lo}"),
            segment(
                sh,
                mass,
                kjc + (ajc - kjc) * sh.com,
                kjc - ajc,
                (kjc - ajc).norm(),
                &frames[&format!("shank_{lo}")],
            ),
        );
        let ft = p("foot");
        // Dempster's foot runs from the ankle to the 2nd metatarsal head (the toe
        // marker); de Leva's from the heel to the toe tip (heel and toe markers).
        let (a, b) = match table {
            BspTable::Dempster => (ajc, toe),
            BspTable::Deleva => (hee, toe),
        };
        out.insert(
            format!("foot_{lo}"),
            segment(
                ft,
                mass,
                a + (b - a) * ft.com,
                b - a,
                (b - a).norm(),
                &frames[&format!("foot_{lo}")],
            ),
        );
    }
    // Pelvis and HAT.
    let h = subject.height;
    let names = ["LASI", "RASI", "LPSI", "RPSI"];
    let base = names.iter().map(|n| markers[*n]).sum::<Vector3<f64>>() / 4.0;
    let mid_hjc = (jc["LHJC"] + jc["RHJC"]) * 0.5;
    let up = Vector3::z();
    let pelvis_frame = &frames["pelvis"];
    let pv = p("pelvis");
    let pelvis_len = (base - mid_hjc).norm();
    let mut parts = vec![(
        segment(
            pv,
            mass,
            base + (mid_hjc - base) * pv.com,
            base - mid_hjc,
            pelvis_len,
            pelvis_frame,
        ),
        Transform::IDENTITY,
    )];
    let base_h = base.z - floor;
    let shoulder_h = 0.818 * h;
    if !(base_h > 0.2 * h && base_h < shoulder_h) {
        return Err(format!(
            "the pelvis markers are {:.0} mm above the floor for a stature of {:.0} mm",
            1e3 * base_h,
            1e3 * h
        ));
    }
    let ta_len = shoulder_h - base_h;
    let head_len = (0.936 - 0.818) * h;
    let arm_len = (0.818 - 0.485) * h;
    for (seg, len, n) in [
        ("thorax", ta_len, 1),
        ("head", head_len, 1),
        ("arm", arm_len, 2),
    ] {
        for _ in 0..n {
            parts.push((
                segment(p(seg), mass, base, up, len, pelvis_frame),
                Transform::IDENTITY,
            ));
        }
    }
    out.insert("pelvis".into(), merge(&parts));
    Ok(out)
}
