//! `cgm`: the Conventional Gait Model (CGM1, Vicon Plug-in Gait) lower body with its
//! anatomical calibration from a static trial.
//!
//! Tour:
//! * [`geometry`] — pelvis frame, Davis / Harrington hip centres, the chord rule for
//!   knee and ankle centres, segment and foot axes (pure functions of lab points).
//! * [`Measurements`] — the subject values Plug-in Gait needs (leg length, knee and
//!   ankle widths, marker diameter, optional inter-ASIS and ASIS–trochanter
//!   distances, tibial torsion), from a C3D `PROCESSING` group and/or the session's
//!   `[subject]` table; [`Measurements::resolve`] names what is missing.
//! * [`calibrate`] — the static trial's mean marker positions → a [`Model`]: joint
//!   centres, segment frames as CGM1 defines them, markers in those frames, the static
//!   plantarflexion and rotation offsets of the foot, segment inertias (Dempster as
//!   Plug-in Gait, or de Leva) and the unmeasured head–arms–trunk lumped into the
//!   pelvis.
//! * [`direct`] — Plug-in Gait's per-frame kinematics: the same constructions on each
//!   frame's markers, then the joint coordinates (pipeline `[ik] method = "direct"`).
//! * the built-in `cgm` ([`crate::model::builtin::by_name`]) — (`biodyn model show cgm`): the same construction on a
//!   typical standing pose ([`typical_static`]) scaled to the subject's stature, for
//!   planning; sessions replace it by the static calibration.
//!
//! The tree: `pelvis` (free), `thigh_{l,r}` (spherical `hip_*` at the hip centre),
//! `shank_{l,r}` (spherical `knee_*` at the knee centre), `foot_{l,r}` (`ankle_*`, a
//! universal joint at the ankle centre: flexion about the shank's ankle axis, then
//! rotation about the foot's dorsal axis). The universal ankle is Plug-in Gait's foot
//! exactly: PiG builds the foot from the ankle centre, the toe marker and the shank's
//! ankle axis, so the foot has no roll of its own and cannot flip, however nearly
//! collinear its markers are. Every body's axes are x anterior, y left, z proximal in
//! the static pose, both sides; hip and knee joint frames are parallel to the parent's
//! axes, so their rotation is the clinical one (YXZ Cardan: flexion, ab/adduction,
//! rotation). SI units throughout.

pub mod direct;
pub mod geometry;
mod inertia;
mod measurements;

use std::collections::BTreeMap;

use nalgebra::{Matrix3, Vector3};

use super::{FrameKind, JointKind, Model, ModelBuilder, ModelError};
use crate::spatial::Transform;
use geometry::{DavisInput, chord, davis_hjc, foot_axes, harrington_hjc, long_segment_axes};

pub use inertia::BspTable;
pub use measurements::{MeasurementValues, Measurements, Sided};

/// Errors of the CGM calibration; messages name the missing value or marker.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CgmError {
    #[error(
        "{source_name}: the CGM model needs the {what} (C3D PROCESSING:{processing} in mm, or `{key}` in session.toml [subject], m); it is missing or 0"
    )]
    MissingMeasurement {
        source_name: String,
        what: String,
        processing: String,
        key: String,
    },
    #[error("{source_name}: {what} = {value} m is not plausible ({hint})")]
    BadMeasurement {
        source_name: String,
        what: String,
        value: f64,
        hint: String,
    },
    #[error(
        "{source_name}: the static trial lacks marker {marker} (needed for the {segment}); markers present: {present}"
    )]
    MissingMarker {
        source_name: String,
        marker: String,
        segment: String,
        present: String,
    },
    #[error("{source_name}: {what} cannot be constructed from the static markers ({why})")]
    Degenerate {
        source_name: String,
        what: String,
        why: String,
    },
    #[error("{0}")]
    Model(#[from] ModelError),
}

/// How the hip joint centres are placed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HipRegression {
    /// Davis et al. 1991, as Plug-in Gait (leg length, inter-ASIS, marker diameter).
    #[default]
    Davis,
    /// Harrington et al. 2007 (pelvis width and depth from the markers).
    Harrington,
}

/// The subject's anthropometry the segment parameters need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CgmSubject {
    /// Body mass (kg).
    pub mass: f64,
    /// Stature (m).
    pub height: f64,
    /// Sex (the de Leva table, when chosen).
    pub sex: super::bsp::Sex,
}

/// Options of the calibration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CgmOptions {
    /// Hip-centre regression.
    pub hip: HipRegression,
    /// Segment-parameter table.
    pub bsp: BspTable,
    /// Flat-foot static: the heel marker is taken at the toe marker's height for the
    /// anatomical foot's long axis (Plug-in Gait's "flat foot" option).
    pub flat_foot: bool,
    /// Static foot offsets `[plantarflexion, rotation]` per side `[left, right]`
    /// (rad, the conventions of [`CgmCalibration::static_plantarflexion`] and
    /// [`CgmCalibration::static_rotation`], as Nexus's `PROCESSING:L/RStaticPlantFlex`
    /// and `L/RStaticRotOff`): the anatomical foot is the ankle→toe foot turned by
    /// them instead of the static's heel→toe line. `None`: from the heel and toe.
    pub foot_offsets: Option<[Sided; 2]>,
}

impl Default for CgmOptions {
    fn default() -> Self {
        CgmOptions {
            hip: HipRegression::Davis,
            bsp: BspTable::Dempster,
            flat_foot: true,
            foot_offsets: None,
        }
    }
}

/// Result of the static calibration.
#[derive(Debug, Clone)]
pub struct CgmCalibration {
    /// The calibrated model.
    pub model: Model,
    /// Joint centres in the static pose (lab, m): `LHJC RHJC LKJC RKJC LAJC RAJC`.
    pub joint_centres: BTreeMap<String, Vector3<f64>>,
    /// Each body's anatomical frame in the static pose: (axes as columns, origin; lab).
    pub segment_frames: BTreeMap<String, (Matrix3<f64>, Vector3<f64>)>,
    /// Static plantarflexion offset of each foot `[left, right]` (rad): the angle in
    /// the sagittal plane between the ankle→toe line and the anatomical (heel→toe)
    /// foot axis, positive when the ankle→toe line points further down.
    pub static_plantarflexion: Sided,
    /// Static rotation offset `[left, right]` (rad) about the foot's dorsal axis,
    /// positive when the anatomical axis points further medially than ankle→toe (both
    /// sides, as Plug-in Gait's `L/RStaticRotOff`).
    pub static_rotation: Sided,
    /// What was assumed or noticed, for the user.
    pub notes: Vec<String>,
}

/// The markers the lower-body CGM uses, by segment.
pub const PELVIS_MARKERS: [&str; 4] = ["LASI", "RASI", "LPSI", "RPSI"];
/// Leg markers per side (prefix `L`/`R`): thigh wand, knee, tibia wand, ankle, heel, toe.
pub const LEG_MARKERS: [&str; 6] = ["THI", "KNE", "TIB", "ANK", "HEE", "TOE"];
/// Upper-body Plug-in Gait markers; none of them is modelled by the lower-body CGM.
pub const UPPER_MARKERS: [&str; 8] = ["C7", "T10", "CLAV", "STRN", "LSHO", "RSHO", "LFHD", "RFHD"];

/// Calibrate the CGM from the static trial's mean marker positions `markers` (lab,
/// +z up, m) for `subject` (mass, stature) and measurements `meas`. `source_name`
/// names the static trial in errors.
pub fn calibrate(
    markers: &BTreeMap<String, Vector3<f64>>,
    meas: &Measurements,
    subject: &CgmSubject,
    opts: &CgmOptions,
    source_name: &str,
) -> Result<CgmCalibration, CgmError> {
    let present = || markers.keys().cloned().collect::<Vec<_>>().join(" ");
    let get = |name: &str, segment: &str| {
        markers
            .get(name)
            .filter(|p| p.iter().all(|v| v.is_finite()))
            .copied()
            .ok_or_else(|| CgmError::MissingMarker {
                source_name: source_name.into(),
                marker: name.into(),
                segment: segment.into(),
                present: present(),
            })
    };
    let degenerate = |what: &str, why: &str| CgmError::Degenerate {
        source_name: source_name.into(),
        what: what.into(),
        why: why.into(),
    };
    let mut notes = Vec::new();
    let (lasi, rasi) = (get("LASI", "pelvis")?, get("RASI", "pelvis")?);
    let sacrum = match markers
        .get("SACR")
        .filter(|p| p.iter().all(|v| v.is_finite()))
    {
        Some(s) => *s,
        None => (get("LPSI", "pelvis")? + get("RPSI", "pelvis")?) * 0.5,
    };
    let (r_pelvis, o_pelvis) = geometry::pelvis_frame(&lasi, &rasi, &sacrum)
        .ok_or_else(|| degenerate("the pelvis frame", "ASIS and sacrum collinear"))?;
    let iad_markers = (lasi - rasi).norm();
    let iad = meas.inter_asis.unwrap_or_else(|| {
        notes.push(format!(
            "inter-ASIS distance from the static markers: {:.1} mm",
            1e3 * iad_markers
        ));
        iad_markers
    });
    let mean_leg = 0.5 * (meas.leg_length[0] + meas.leg_length[1]);
    let mut jc = BTreeMap::new();
    let mut frames: BTreeMap<String, (Matrix3<f64>, Vector3<f64>)> = BTreeMap::new();
    frames.insert("pelvis".into(), (r_pelvis, o_pelvis));
    let mut axes_ankle = [Vector3::zeros(); 2];
    let mut offsets = ([0.0; 2], [0.0; 2]);
    let mut foot_rel = [(Matrix3::identity(), Vector3::zeros(), Vector3::zeros()); 2];
    for (i, (s, lo)) in [("L", "l"), ("R", "r")].into_iter().enumerate() {
        let left = i == 0;
        let m = |n: &str, seg: &str| get(&format!("{s}{n}"), seg);
        let hjc_local = match opts.hip {
            HipRegression::Davis => davis_hjc(
                &DavisInput {
                    mean_leg_length: mean_leg,
                    inter_asis: iad,
                    asis_trochanter: meas.asis_trochanter[i],
                    leg_length: meas.leg_length[i],
                    marker_diameter: meas.marker_diameter,
                },
                left,
            ),
            HipRegression::Harrington => {
                let pd = ((lasi + rasi) * 0.5 - sacrum).norm();
                harrington_hjc(iad, pd, left)
            }
        };
        let hjc = o_pelvis + r_pelvis * hjc_local;
        let r_m = 0.5 * meas.marker_diameter;
        let (thi, kne) = (m("THI", "thigh")?, m("KNE", "thigh")?);
        let kjc = chord(0.5 * meas.knee_width[i] + r_m, &hjc, &thi, &kne).ok_or_else(|| {
            degenerate(
                &format!("{s}KJC"),
                "HJC, THI and KNE collinear or too close",
            )
        })?;
        let (tib, ank) = (m("TIB", "shank")?, m("ANK", "shank")?);
        let ajc = chord(0.5 * meas.ankle_width[i] + r_m, &kjc, &tib, &ank).ok_or_else(|| {
            degenerate(
                &format!("{s}AJC"),
                "KJC, TIB and ANK collinear or too close",
            )
        })?;
        let r_thigh = long_segment_axes(&hjc, &kjc, &kne, left)
            .ok_or_else(|| degenerate(&format!("thigh_{lo}"), "HJC, KJC, KNE collinear"))?;
        let r_tibia = long_segment_axes(&kjc, &ajc, &ank, left)
            .ok_or_else(|| degenerate(&format!("shank_{lo}"), "KJC, AJC, ANK collinear"))?;
        // The ANK-based tibia axes carry the ankle axis; the knee's (shank body) axes are
        // rotated back by the tibial torsion (external positive: about −z on the left,
        // +z on the right).
        let ext = if left { -1.0 } else { 1.0 };
        let r_shank = r_tibia
            * *nalgebra::Rotation3::from_axis_angle(
                &Vector3::z_axis(),
                -ext * meas.tibial_torsion[i],
            )
            .matrix();
        let ankle_axis = r_tibia.column(1).into_owned();
        let (hee, toe) = (m("HEE", "foot")?, m("TOE", "foot")?);
        let heel = if opts.flat_foot {
            Vector3::new(hee.x, hee.y, toe.z)
        } else {
            hee
        };
        let r_unc = foot_axes(&ajc, &toe, &ankle_axis)
            .ok_or_else(|| degenerate(&format!("foot_{lo}"), "AJC and TOE coincide"))?;
        let r_foot = match opts.foot_offsets {
            // The long axis in the uncorrected foot's axes: plantarflexion pf about
            // its y (down positive), rotation ro about its z (medial positive).
            Some([pf, ro]) => {
                let side = if left { 1.0 } else { -1.0 };
                let x = r_unc * Vector3::new(1.0, side * ro[i].tan(), pf[i].tan());
                foot_axes(&Vector3::zeros(), &x, &ankle_axis)
            }
            None => foot_axes(&heel, &toe, &ankle_axis),
        }
        .ok_or_else(|| degenerate(&format!("foot_{lo}"), "HEE and TOE coincide"))?;
        let xf = r_unc.transpose() * r_foot.column(0);
        offsets.0[i] = xf.z.atan2(xf.x);
        offsets.1[i] = if left { -1.0 } else { 1.0 } * xf.y.atan2(xf.x);
        axes_ankle[i] = ankle_axis;
        // A segment whose markers and joint centre are nearly collinear leaves its roll
        // about that line to the joint model: say so (the universal ankle keeps the
        // foot's roll from the shank; a ball hip or knee would leave it to the markers'
        // small offsets).
        for (seg, pts, names) in [
            (
                format!("thigh_{lo}"),
                [hjc, thi, kne],
                ["HJC", "THI", "KNE"],
            ),
            (
                format!("shank_{lo}"),
                [kjc, tib, ank],
                ["KJC", "TIB", "ANK"],
            ),
            (format!("foot_{lo}"), [ajc, hee, toe], ["AJC", "HEE", "TOE"]),
        ] {
            let spread = cluster_spread(&pts);
            if spread < 0.01 {
                notes.push(format!(
                    "{seg}: {s}{}, {s}{} and {s}{} are nearly collinear in the static trial (spread {:.1} mm){}",
                    names[0],
                    names[1],
                    names[2],
                    1e3 * spread,
                    if seg.starts_with("foot") {
                        "; the foot's roll is taken from the shank (universal ankle)"
                    } else {
                        "; its rotation about that line is poorly determined"
                    }
                ));
            }
        }
        foot_rel[i] = (r_unc, hjc, kjc);
        for (n, p) in [("HJC", hjc), ("KJC", kjc), ("AJC", ajc)] {
            jc.insert(format!("{s}{n}"), p);
        }
        frames.insert(format!("thigh_{lo}"), (r_thigh, hjc));
        frames.insert(format!("shank_{lo}"), (r_shank, kjc));
        frames.insert(format!("foot_{lo}"), (r_foot, ajc));
    }
    let upper: Vec<&str> = UPPER_MARKERS
        .iter()
        .copied()
        .filter(|n| markers.contains_key(*n))
        .collect();
    notes.push(if upper.is_empty() {
        "lower-body CGM: no upper-body markers; head, arms and trunk are lumped into the pelvis".into()
    } else {
        format!(
            "lower-body CGM: the upper-body markers ({}) are not modelled; head, arms and trunk are lumped into the pelvis",
            upper.join(" ")
        )
    });
    // Build the tree.
    let inertias = inertia::segment_inertias(markers, &frames, &jc, subject, opts.bsp, meas)
        .map_err(|why| degenerate("the segment parameters", &why))?;
    let mut b = ModelBuilder::new("cgm");
    let local = |body: &str, p: &Vector3<f64>| {
        let (r, o) = frames[body];
        r.transpose() * (p - o)
    };
    b.body(
        "pelvis",
        None,
        "root",
        JointKind::Free,
        Transform::IDENTITY,
        inertias["pelvis"],
    );
    for (i, (s, lo)) in [("L", "l"), ("R", "r")].into_iter().enumerate() {
        let (th, sh, ft) = (
            format!("thigh_{lo}"),
            format!("shank_{lo}"),
            format!("foot_{lo}"),
        );
        b.body(
            &th,
            Some("pelvis"),
            &format!("hip_{lo}"),
            JointKind::Spherical,
            Transform::from_translation(local("pelvis", &jc[&format!("{s}HJC")])),
            inertias[&th],
        );
        b.body(
            &sh,
            Some(&th),
            &format!("knee_{lo}"),
            JointKind::Spherical,
            Transform::from_translation(local(&th, &jc[&format!("{s}KJC")])),
            inertias[&sh],
        );
        // Ankle: placement = the static foot relative to the shank (q = 0 is the static
        // pose), first axis the ankle axis, second the uncorrected foot's dorsal axis.
        let (r_s, _) = frames[&sh];
        let (r_f, _) = frames[&ft];
        let p = r_s.transpose() * r_f;
        let (r_unc, _, _) = foot_rel[i];
        let axis1 = r_f.transpose() * axes_ankle[i];
        let axis2 = r_f.transpose() * r_unc.column(2);
        b.body(
            &ft,
            Some(&sh),
            &format!("ankle_{lo}"),
            JointKind::Universal {
                axis1: nalgebra::Unit::new_normalize(axis1),
                axis2: nalgebra::Unit::new_normalize(axis2),
            },
            Transform::new(p, local(&sh, &jc[&format!("{s}AJC")])),
            inertias[&ft],
        );
        for n in LEG_MARKERS {
            let body = match n {
                "THI" | "KNE" => &th,
                "TIB" | "ANK" => &sh,
                _ => &ft,
            };
            let name = format!("{s}{n}");
            b.marker(&name, body, local(body, &markers[&name]));
        }
        // Sole contact points (for `auto` plate assignment): heel and toe on the floor,
        // and two points beside the toe marker.
        let floor = markers[&format!("{s}HEE")]
            .z
            .min(markers[&format!("{s}TOE")].z)
            - 0.5 * meas.marker_diameter;
        let (r_f, _) = frames[&ft];
        let lat = r_f.column(1) * if i == 0 { 1.0 } else { -1.0 };
        for (cn, p) in [
            ("heel", markers[&format!("{s}HEE")]),
            ("toe", markers[&format!("{s}TOE")]),
            ("met5", markers[&format!("{s}TOE")] + lat * 0.035),
            ("met1", markers[&format!("{s}TOE")] - lat * 0.02),
        ] {
            let p = Vector3::new(p.x, p.y, floor);
            b.frame(
                &format!("{cn}_{lo}"),
                &ft,
                Transform::from_translation(local(&ft, &p)),
                FrameKind::Contact,
            );
        }
    }
    for n in ["LASI", "RASI", "LPSI", "RPSI", "SACR"] {
        if let Some(p) = markers.get(n).filter(|p| p.iter().all(|v| v.is_finite())) {
            b.marker(n, "pelvis", local("pelvis", p));
        }
    }
    let model = b.build()?;
    Ok(CgmCalibration {
        model,
        joint_centres: jc,
        segment_frames: frames,
        static_plantarflexion: offsets.0,
        static_rotation: offsets.1,
        notes,
    })
}

/// Spread (m) of a point cluster about its best-fit line: the RMS distance of the
/// points from that line's direction, i.e. `√(λ₂ / n)` with λ₂ the second-largest
/// eigenvalue of the centred scatter matrix (0 for collinear points; three points are
/// always coplanar, so the smallest eigenvalue says nothing).
pub fn cluster_spread(p: &[Vector3<f64>]) -> f64 {
    let n = p.len() as f64;
    let c = p.iter().sum::<Vector3<f64>>() / n;
    let mut cov = Matrix3::zeros();
    for x in p {
        let d = x - c;
        cov += d * d.transpose();
    }
    let mut ev: Vec<f64> = cov.symmetric_eigenvalues().iter().copied().collect();
    ev.sort_by(f64::total_cmp);
    (ev[1].max(0.0) / n).sqrt()
}

/// A typical standing static (lab +z up, facing +x; m) scaled to `height` (m), and the
/// measurements that go with it: the pose `biodyn model show cgm` is built on.
pub fn typical_static(height: f64) -> (BTreeMap<String, Vector3<f64>>, Measurements) {
    let k = height / 1.75;
    let mut m = BTreeMap::new();
    let mut put = |n: &str, x: f64, y: f64, z: f64| {
        m.insert(n.to_string(), Vector3::new(x, y, z) * k);
    };
    for (s, sg) in [("L", 1.0), ("R", -1.0)] {
        put(&format!("{s}ASI"), 0.06, sg * 0.125, 0.98);
        put(&format!("{s}PSI"), -0.12, sg * 0.05, 1.01);
        put(&format!("{s}THI"), 0.03, sg * 0.155, 0.72);
        put(&format!("{s}KNE"), 0.0, sg * 0.14, 0.50);
        put(&format!("{s}TIB"), 0.03, sg * 0.135, 0.28);
        put(&format!("{s}ANK"), -0.01, sg * 0.13, 0.08);
        put(&format!("{s}HEE"), -0.07, sg * 0.09, 0.04);
        put(&format!("{s}TOE"), 0.13, sg * 0.10, 0.035);
    }
    let meas = Measurements {
        leg_length: [0.52 * height; 2],
        knee_width: [0.058 * height; 2],
        ankle_width: [0.040 * height; 2],
        marker_diameter: 0.014,
        inter_asis: None,
        asis_trochanter: [None; 2],
        tibial_torsion: [0.0; 2],
    };
    (m, meas)
}

#[cfg(test)]
mod tests;
