//! `passenger40`: the standing bus passenger of seed 003 — 15 rigid bodies, 40 DOF,
//! the THUMS 50th-percentile male's 1.78 m / 77.1 kg by default.
//!
//! Tour:
//! * Bodies (frames at the proximal joint centre, axes parallel to the lab in the
//!   reference pose: x forward, y left, z up): pelvis (free root at the mid-hip point),
//!   torso (L5/S1, the exact merge of de Leva's middle and upper trunk by seed 003
//!   eqs. 1–5), head (T1/C7), upper arms (shoulders), forearms (elbows), hands
//!   (wrists), thighs (hips), shanks (knees), feet (ankles).
//! * Joints: free root (6), spherical L5/S1, T1/C7, shoulders, hips and ankles (3 each:
//!   rotation-vector components about x = ab/adduction or lateral bending, y =
//!   flexion, z = axial rotation), universal elbows (flexion about −y, positive =
//!   flexion; then pronation about the forearm's long axis z) and wrists (flexion about
//!   y, deviation about x), revolute knees (about +y, positive = flexion):
//!   6 + 3 + 3 + 2·(3 + 2 + 2 + 3 + 1 + 3) = 40 DOF, 34 actuated (seed 003 §2.1).
//! * Segment parameters: de Leva (1996) for the subject's sex, masses renormalised so
//!   the model weighs exactly the subject (the seed transfers THUMS's FE parts, which
//!   biodyn does not have; `docs/methods/sim.md` says how far de Leva is from it).
//! * Frames: per foot the heel, inner (medial) and outer (lateral) ball of the foot on
//!   the sole (seed 003 eqs. 10–12, [`FOOT_CONTACTS`]), the right hand's grip point
//!   `grip_r` (eq. 9), the head's vertex.
//! * [`passenger40_stance`]: the seed's start posture (§2.5): upright, knees straight,
//!   soles on the floor `z = 0`, feet turned out 5°, right hand at shoulder height in
//!   front of the shoulder with the elbow flexed 90°, left elbow slightly flexed.

use nalgebra::{DVector, Matrix3, Unit, UnitQuaternion, Vector3};

use crate::model::bsp::deleva::{self, Segment};
use crate::model::{FrameKind, JointKind, Model, ModelBuilder, ModelError, write_quat};
use crate::spatial::{Inertia, Transform};

use super::Subject;

/// The THUMS 50th-percentile male of seed 003 (1.78 m, 77.1 kg).
pub const THUMS_AM50: Subject = Subject {
    mass: 77.1,
    height: 1.78,
    sex: crate::model::bsp::Sex::Male,
};

/// The six foot contact frames: heel, inner ball, outer ball, right then left.
pub const FOOT_CONTACTS: [&str; 6] = [
    "heel_r",
    "ball_in_r",
    "ball_out_r",
    "heel_l",
    "ball_in_l",
    "ball_out_l",
];

/// Outward rotation of each foot in the start posture (rad), seed 003 §2.3: 5°.
pub const FOOT_TURN_OUT: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// Elbow flexion of the holding (right) arm in the start posture (rad): 90°.
pub const HOLD_ELBOW: f64 = std::f64::consts::FRAC_PI_2;

/// Elbow flexion of the free (left) arm in the start posture (rad): 15° ("slightly
/// flexed", seed 003 §2.5; the seed takes THUMS's pedestrian arm, not published).
pub const FREE_ELBOW: f64 = 15.0 * std::f64::consts::PI / 180.0;

/// Geometry the stance needs, scaled to the subject.
struct Geometry {
    /// Sole height below the ankle joint centre (m).
    ankle_height: f64,
    shank: f64,
    thigh: f64,
    upper_arm: f64,
    /// Elbow joint centre to the grip point (m).
    elbow_to_grip: f64,
}

fn geometry(subject: &Subject) -> Geometry {
    let sc = |s| deleva::scaled(subject.sex, s, subject.mass, subject.height);
    let (fa, hand) = (sc(Segment::Forearm), sc(Segment::Hand));
    Geometry {
        ankle_height: 0.07 * subject.height / 1.75,
        shank: sc(Segment::Shank).length,
        thigh: sc(Segment::Thigh).length,
        upper_arm: sc(Segment::UpperArm).length,
        elbow_to_grip: fa.length + hand.com_distance,
    }
}

fn check(subject: &Subject) -> Result<(), ModelError> {
    let Subject { mass, height, .. } = *subject;
    if !(mass.is_finite() && mass > 1.0 && height.is_finite() && height > 0.3 && height < 3.0) {
        return Err(ModelError::BadParameter {
            model: "passenger40".into(),
            what: format!(
                "subject mass {mass} kg and height {height} m must be a plausible human (mass > 1 kg, 0.3 m < height < 3 m)"
            ),
        });
    }
    Ok(())
}

/// Build `passenger40` for `subject` (use [`THUMS_AM50`] for the seed's passenger).
pub fn passenger40(subject: &Subject) -> Result<Model, ModelError> {
    check(subject)?;
    let Subject { mass, height, sex } = *subject;
    use Segment::*;
    let frac = |s| deleva::row_for(sex, s).mass_fraction;
    let total = frac(Head)
        + frac(UpperTrunk)
        + frac(MiddleTrunk)
        + frac(LowerTrunk)
        + 2.0
            * (frac(UpperArm)
                + frac(Forearm)
                + frac(Hand)
                + frac(Thigh)
                + frac(Shank)
                + frac(Foot));
    let sc = |s: Segment| deleva::scaled(sex, s, mass / total, height);
    let k = height / 1.75;
    let g = geometry(subject);
    let (pel, up, mid, head) = (sc(LowerTrunk), sc(UpperTrunk), sc(MiddleTrunk), sc(Head));
    let (ua, fa, hand) = (sc(UpperArm), sc(Forearm), sc(Hand));
    let (th, sk, ft) = (sc(Thigh), sc(Shank), sc(Foot));
    let trunk_len = mid.length + up.length;
    // de Leva's [sagittal, transverse, longitudinal] principal moments → body
    // [x (antero-posterior axis), y (medio-lateral), z (long axis)].
    let diag = |s: &deleva::Scaled, com: Vector3<f64>, d: [f64; 3]| {
        Inertia::new(
            s.mass,
            com,
            Matrix3::from_diagonal(&Vector3::new(d[0], d[1], d[2])),
        )
    };
    let along = |s: &deleva::Scaled, z: f64| diag(s, Vector3::new(0.0, 0.0, z), s.inertia);
    let pelvis = along(&pel, pel.length - pel.com_distance);
    let torso = deleva::merged_trunk(&mid, &up, Vector3::z(), |s| {
        Matrix3::from_diagonal(&Vector3::new(s.inertia[0], s.inertia[1], s.inertia[2]))
    });
    let head_i = along(&head, head.length - head.com_distance);
    let upper_arm = along(&ua, -ua.com_distance);
    let forearm = along(&fa, -fa.com_distance);
    let hand_i = along(&hand, -hand.com_distance);
    let thigh = along(&th, -th.com_distance);
    let shank = along(&sk, -sk.com_distance);
    // Foot: long axis along x from the heel, 0.06 k behind and at sole level 0.07 k
    // below the ankle; the COM sits 40 % of the way from the sole up to the ankle.
    let heel_x = -0.06 * k;
    let foot = diag(
        &ft,
        Vector3::new(heel_x + ft.com_distance, 0.0, -0.6 * g.ankle_height),
        [ft.inertia[2], ft.inertia[1], ft.inertia[0]],
    );
    let (hip_w, sh_w) = (0.085 * k, 0.180 * k);
    let t = Transform::from_translation;
    let u = |a: Vector3<f64>, b: Vector3<f64>| JointKind::Universal {
        axis1: Unit::new_normalize(a),
        axis2: Unit::new_normalize(b),
    };
    let mut b = ModelBuilder::new("passenger40");
    b.body(
        "pelvis",
        None,
        "root",
        JointKind::Free,
        t(Vector3::zeros()),
        pelvis,
    )
    .body(
        "torso",
        Some("pelvis"),
        "l5s1",
        JointKind::Spherical,
        t(Vector3::new(0.0, 0.0, pel.length)),
        torso,
    )
    .body(
        "head",
        Some("torso"),
        "t1c7",
        JointKind::Spherical,
        t(Vector3::new(0.0, 0.0, trunk_len)),
        head_i,
    );
    for (s, sgn) in [("r", -1.0), ("l", 1.0)] {
        let n = |x: &str| format!("{x}_{s}");
        b.body(
            &n("upperarm"),
            Some("torso"),
            &n("shoulder"),
            JointKind::Spherical,
            t(Vector3::new(0.0, sgn * sh_w, trunk_len - 0.04 * k)),
            upper_arm,
        )
        .body(
            &n("forearm"),
            Some(&n("upperarm")),
            &n("elbow"),
            u(-Vector3::y(), Vector3::z()),
            t(Vector3::new(0.0, 0.0, -ua.length)),
            forearm,
        )
        .body(
            &n("hand"),
            Some(&n("forearm")),
            &n("wrist"),
            u(Vector3::y(), Vector3::x()),
            t(Vector3::new(0.0, 0.0, -fa.length)),
            hand_i,
        )
        .body(
            &n("thigh"),
            Some("pelvis"),
            &n("hip"),
            JointKind::Spherical,
            t(Vector3::new(0.0, sgn * hip_w, 0.0)),
            thigh,
        )
        .body(
            &n("shank"),
            Some(&n("thigh")),
            &n("knee"),
            JointKind::Revolute {
                axis: Vector3::y_axis(),
            },
            t(Vector3::new(0.0, 0.0, -th.length)),
            shank,
        )
        .body(
            &n("foot"),
            Some(&n("shank")),
            &n("ankle"),
            JointKind::Spherical,
            t(Vector3::new(0.0, 0.0, -sk.length)),
            foot,
        );
        let sole = -g.ankle_height;
        // Inner (medial) is toward the midline: +y for the right foot, −y for the left.
        for (name, p) in [
            ("heel", Vector3::new(heel_x, 0.0, sole)),
            ("ball_in", Vector3::new(0.15 * k, -sgn * 0.035 * k, sole)),
            ("ball_out", Vector3::new(0.13 * k, sgn * 0.045 * k, sole)),
        ] {
            b.frame(&n(name), &n("foot"), t(p), FrameKind::Contact);
        }
        b.frame(
            &n("grip"),
            &n("hand"),
            t(Vector3::new(0.0, 0.0, -hand.com_distance)),
            FrameKind::Contact,
        );
    }
    // Line-muscle attachments on the holding arm (sim::actuators::ELBOW_MUSCLE_FRAMES).
    for (name, body, p) in [
        ("flexor_o_r", "upperarm_r", [0.03, 0.0, -0.06]),
        ("flexor_i_r", "forearm_r", [0.02, 0.0, -0.05]),
        ("extensor_o_r", "upperarm_r", [-0.03, 0.0, -0.08]),
        ("extensor_i_r", "forearm_r", [-0.025, 0.0, 0.0]),
    ] {
        b.frame(name, body, t(Vector3::from(p) * k), FrameKind::Point);
    }
    b.frame(
        "vertex",
        "head",
        t(Vector3::new(0.0, 0.0, head.length)),
        FrameKind::Point,
    );
    b.build()
}

/// Shoulder flexion (rad) that puts the grip at shoulder height with the elbow flexed
/// `elbow` (rad): the upper arm points forward-down at `φ`, the forearm forward-up, and
/// `−L₁ cos φ + L₂ sin(φ + elbow − π/2) = 0`; for a 90° elbow `tan φ = L₁/L₂`.
fn hold_shoulder_flexion(g: &Geometry, elbow: f64) -> f64 {
    // Solve f(φ) = −L₁ cos φ − L₂ cos(φ + elbow) = 0 by bisection on (0, π/2).
    let f = |p: f64| -g.upper_arm * p.cos() - g.elbow_to_grip * (p + elbow).cos();
    let (mut lo, mut hi) = (0.0, std::f64::consts::FRAC_PI_2);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if f(lo) * f(mid) <= 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The start posture of seed 003 §2.5 for a `passenger40` built for `subject`:
/// pelvis, torso and head upright, knees straight, soles on `z = 0`, feet turned out
/// [`FOOT_TURN_OUT`], right grip at shoulder height with the elbow at [`HOLD_ELBOW`],
/// left elbow at [`FREE_ELBOW`]. Errors when `model` is not `passenger40`.
pub fn passenger40_stance(model: &Model, subject: &Subject) -> Result<DVector<f64>, ModelError> {
    check(subject)?;
    let missing = |j: &str| ModelError::BadParameter {
        model: model.name().into(),
        what: format!("the passenger stance needs joint '{j}' (use passenger40)"),
    };
    let g = geometry(subject);
    let mut q = model.neutral();
    let set_rot = |q: &mut DVector<f64>, joint: &str, rv: Vector3<f64>| {
        let b = model.joint_index(joint).ok_or_else(|| missing(joint))?;
        let j = &model.bodies()[b].joint;
        let off = if matches!(j.kind, JointKind::Free) {
            3
        } else {
            0
        };
        write_quat(
            &UnitQuaternion::from_scaled_axis(rv),
            &mut q.as_mut_slice()[j.idx_q + off..j.idx_q + off + 4],
        );
        Ok::<usize, ModelError>(j.idx_q)
    };
    let root = set_rot(&mut q, "root", Vector3::zeros())?;
    q[root + 2] = g.ankle_height + g.shank + g.thigh;
    // Turned out: the right toes toward −y (about −z), the left toward +y.
    set_rot(&mut q, "hip_r", Vector3::new(0.0, 0.0, -FOOT_TURN_OUT))?;
    set_rot(&mut q, "hip_l", Vector3::new(0.0, 0.0, FOOT_TURN_OUT))?;
    let phi = hold_shoulder_flexion(&g, HOLD_ELBOW);
    set_rot(&mut q, "shoulder_r", Vector3::new(0.0, -phi, 0.0))?;
    for (joint, angle) in [("elbow_r", HOLD_ELBOW), ("elbow_l", FREE_ELBOW)] {
        let b = model.joint_index(joint).ok_or_else(|| missing(joint))?;
        q[model.bodies()[b].joint.idx_q] = angle;
    }
    Ok(q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{forward_kinematics, frame_position_world};
    use crate::model::Data;

    #[test]
    fn passenger_has_40_dof_the_subjects_mass_and_the_seeds_stance() {
        let m = passenger40(&THUMS_AM50).unwrap();
        assert_eq!(m.nv(), 40);
        assert_eq!(m.nbodies(), 15);
        assert!((m.total_mass() - 77.1).abs() < 1e-9);
        let q = passenger40_stance(&m, &THUMS_AM50).unwrap();
        let mut d = Data::new(&m);
        forward_kinematics(&m, &mut d, &q);
        let p = |f: &str| frame_position_world(&m, &d, m.frame_index(f).unwrap());
        for c in FOOT_CONTACTS {
            assert!(p(c).z.abs() < 1e-12, "{c} at z = {}", p(c).z);
        }
        // Feet turned out 5°: heel → mid-ball points forward and outward.
        for (s, out) in [("r", -1.0), ("l", 1.0)] {
            let mid = 0.5 * (p(&format!("ball_in_{s}")) + p(&format!("ball_out_{s}")));
            let dir = mid - p(&format!("heel_{s}"));
            // The mid-ball point is 0.005 k lateral of the foot axis at x = 0.14 k + 0.06 k.
            let k: f64 = 1.78 / 1.75;
            let axis_angle = (out * dir.y).atan2(dir.x) - (0.005 * k).atan2(0.20 * k);
            assert!(
                (axis_angle - FOOT_TURN_OUT).abs() < 1e-9,
                "{s}: {axis_angle}"
            );
        }
        // Right grip at shoulder height, elbow at 90°.
        let sh = m.joint_index("shoulder_r").unwrap();
        let el = m.joint_index("elbow_r").unwrap();
        let sh_w = d.world_m_body[sh].trans;
        let el_w = d.world_m_body[el].trans;
        let grip = p("grip_r");
        assert!(
            (grip.z - sh_w.z).abs() < 1e-9,
            "grip {grip:?} shoulder {sh_w:?}"
        );
        let (a, b) = (sh_w - el_w, grip - el_w);
        assert!((a.dot(&b) / (a.norm() * b.norm())).abs() < 1e-12);
        assert!(grip.x > sh_w.x + 0.2);
        // Stature: the vertex within 3 % of the subject's height.
        let v = p("vertex").z;
        assert!((v / 1.78 - 1.0).abs() < 0.03, "vertex at {v} m");
    }
}
