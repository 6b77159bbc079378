use super::*;
use crate::model::write_quat;
use nalgebra::{DVector, UnitQuaternion};

/// World placement of every body at `q` (the model room's own forward kinematics:
/// parent ∘ joint placement ∘ joint transform).
fn world(model: &Model, q: &DVector<f64>) -> Vec<Transform> {
    let mut w: Vec<Transform> = Vec::with_capacity(model.nbodies());
    for b in model.bodies() {
        let j = &b.joint;
        let local = j.placement * j.kind.transform(&q.as_slice()[j.idx_q..j.idx_q + j.nq()]);
        w.push(match b.parent {
            Some(p) => w[p] * local,
            None => local,
        });
    }
    w
}

fn subject() -> CgmSubject {
    CgmSubject {
        mass: 74.0,
        height: 1.76,
        sex: crate::model::bsp::Sex::Male,
    }
}

/// The configuration that puts every body in its static frame: the pelvis pose for
/// the root, the relative rotations for hips and knees, zero ankle angles.
fn static_q(model: &Model, cal: &CgmCalibration) -> DVector<f64> {
    let mut q = model.neutral();
    for b in model.bodies() {
        let j = &b.joint;
        let (r, o) = cal.segment_frames[&b.name];
        match j.kind {
            JointKind::Free => {
                q.rows_mut(j.idx_q, 3).copy_from(&o);
                let u = UnitQuaternion::from_matrix(&r);
                write_quat(&u, &mut q.as_mut_slice()[j.idx_q + 3..j.idx_q + 7]);
            }
            JointKind::Spherical => {
                let parent = &model.bodies()[b.parent.unwrap()].name;
                let (rp, _) = cal.segment_frames[parent];
                let u = UnitQuaternion::from_matrix(&(rp.transpose() * r));
                write_quat(&u, &mut q.as_mut_slice()[j.idx_q..j.idx_q + 4]);
            }
            _ => {}
        }
    }
    q
}

#[test]
fn static_pose_reproduces_markers_and_joint_centres() {
    let (markers, meas) = typical_static(1.76);
    let cal = calibrate(&markers, &meas, &subject(), &CgmOptions::default(), "test").unwrap();
    let model = &cal.model;
    assert_eq!(model.nbodies(), 7);
    // 6 (root) + 2 × (3 + 3 + 2).
    assert_eq!(model.nv(), 22);
    let q = static_q(model, &cal);
    let w = world(model, &q);
    for (name, p) in &markers {
        let f = &model.frames()[model.frame_index(name).unwrap()];
        let got = (w[f.body] * f.placement).trans;
        assert!(
            (got - p).norm() < 1e-9,
            "{name}: {} mm",
            1e3 * (got - p).norm()
        );
    }
    // Joint centres are the body origins; the bodies sit in their anatomical frames.
    for (s, lo) in [("L", "l"), ("R", "r")] {
        for (jc, body) in [("HJC", "thigh"), ("KJC", "shank"), ("AJC", "foot")] {
            let b = model.body_index(&format!("{body}_{lo}")).unwrap();
            let o = w[b];
            assert!((o.trans - cal.joint_centres[&format!("{s}{jc}")]).norm() < 1e-9);
            let (r, _) = cal.segment_frames[&format!("{body}_{lo}")];
            assert!((o.rot - r).norm() < 1e-9, "{body}_{lo} axes");
        }
    }
    // Mass is conserved: pelvis + HAT + legs = body mass.
    assert!(
        (model.total_mass() - 74.0).abs() < 1e-9,
        "{}",
        model.total_mass()
    );
}

#[test]
fn knee_and_ankle_centres_follow_the_chord_rule() {
    let (markers, meas) = typical_static(1.76);
    let cal = calibrate(&markers, &meas, &subject(), &CgmOptions::default(), "test").unwrap();
    for (i, s) in ["L", "R"].iter().enumerate() {
        let jc = |n: &str| cal.joint_centres[&format!("{s}{n}")];
        let mk = |n: &str| markers[&format!("{s}{n}")];
        let r = 0.5 * meas.marker_diameter;
        assert!(((jc("KJC") - mk("KNE")).norm() - (0.5 * meas.knee_width[i] + r)).abs() < 1e-12);
        assert!((jc("HJC") - jc("KJC")).dot(&(mk("KNE") - jc("KJC"))).abs() < 1e-12);
        assert!(((jc("AJC") - mk("ANK")).norm() - (0.5 * meas.ankle_width[i] + r)).abs() < 1e-12);
        assert!((jc("KJC") - jc("AJC")).dot(&(mk("ANK") - jc("AJC"))).abs() < 1e-12);
        // Medial of the lateral markers.
        let sign = if i == 0 { 1.0 } else { -1.0 };
        assert!(sign * (mk("KNE").y - jc("KJC").y) > 0.04);
    }
}

#[test]
fn universal_ankle_keeps_the_foot_dorsal_axis_off_the_ankle_axis() {
    // Whatever the two ankle angles, the uncorrected foot's dorsal axis stays
    // perpendicular to the shank's ankle axis: the foot has no roll of its own.
    let (markers, meas) = typical_static(1.76);
    let cal = calibrate(&markers, &meas, &subject(), &CgmOptions::default(), "test").unwrap();
    let model = &cal.model;
    let mut q = static_q(model, &cal);
    for b in model.bodies() {
        if let JointKind::Universal { axis1, axis2 } = b.joint.kind {
            assert!(axis1.dot(&axis2).abs() < 1e-12, "{}", b.name);
            for (a1, a2) in [(0.4, -0.3), (-0.7, 0.5), (1.2, 0.9)] {
                q[b.joint.idx_q] = a1;
                q[b.joint.idx_q + 1] = a2;
                let w = world(model, &q);
                let shank = w[b.parent.unwrap()];
                let foot = w[model.body_index(&b.name).unwrap()];
                let ankle_axis_world = shank.rot * b.joint.placement.rot * axis1.into_inner();
                let dorsal_world = foot.rot * axis2.into_inner();
                assert!(ankle_axis_world.dot(&dorsal_world).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn missing_measurements_and_markers_are_named() {
    let mut notes = vec![];
    let v = MeasurementValues {
        leg_length: [Some(0.9), Some(0.9)],
        knee_width: [Some(0.1), None],
        ankle_width: [Some(0.07), Some(0.07)],
        ..Default::default()
    };
    let e = Measurements::resolve(&v, "static.c3d", &mut notes).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("right knee width") && msg.contains("RKNEEWIDTH"),
        "{msg}"
    );
    assert!(
        msg.contains("knee_width_m") && msg.contains("static.c3d"),
        "{msg}"
    );
    let (mut markers, meas) = typical_static(1.7);
    markers.remove("RTIB");
    let e = calibrate(&markers, &meas, &subject(), &CgmOptions::default(), "s.c3d").unwrap_err();
    assert!(
        e.to_string().contains("RTIB") && e.to_string().contains("shank"),
        "{e}"
    );
    // PROCESSING values are mm, zeros are "not entered".
    let p = MeasurementValues::from_processing(|n| match n {
        "LLEGLENGTH" => Some(920.0),
        "RLEGLENGTH" => Some(0.0),
        _ => None,
    });
    assert_eq!(p.leg_length, [Some(0.92), None]);
}

#[test]
fn dempster_and_deleva_both_conserve_mass() {
    let (markers, meas) = typical_static(1.6);
    for bsp in [BspTable::Dempster, BspTable::Deleva] {
        let opts = CgmOptions {
            bsp,
            ..Default::default()
        };
        let cal = calibrate(&markers, &meas, &subject(), &opts, "t").unwrap();
        assert!((cal.model.total_mass() - 74.0).abs() < 1e-6, "{bsp:?}");
        let th = cal.model.body_index("thigh_l").unwrap();
        let m = cal.model.bodies()[th].inertia.mass;
        let want = if bsp == BspTable::Dempster {
            7.4
        } else {
            0.1416 * 74.0
        };
        assert!((m - want).abs() < 1e-9, "{bsp:?} thigh {m}");
    }
}

#[test]
fn nearly_collinear_segment_markers_are_reported() {
    let (mut markers, meas) = typical_static(1.76);
    let cal = calibrate(&markers, &meas, &subject(), &CgmOptions::default(), "t").unwrap();
    assert!(
        !cal.notes.iter().any(|n| n.contains("collinear")),
        "{:?}",
        cal.notes
    );
    // Put the left heel marker on the line from the ankle centre to the toe.
    let (ajc, toe) = (cal.joint_centres["LAJC"], markers["LTOE"]);
    markers.insert("LHEE".into(), ajc + (ajc - toe) * 0.3);
    let cal = calibrate(&markers, &meas, &subject(), &CgmOptions::default(), "t").unwrap();
    assert!(
        cal.notes
            .iter()
            .any(|n| n.starts_with("foot_l:") && n.contains("collinear")),
        "{:?}",
        cal.notes
    );
}

/// Direct kinematics inverts the model's own forward kinematics: markers placed by
/// the model at a moved configuration (hips, knees and ankles away from the static
/// pose, with tibial torsion) give back that configuration, to round-off.
#[test]
fn direct_kinematics_recovers_the_configuration_of_rigid_markers() {
    let (markers, mut meas) = typical_static(1.76);
    meas.tibial_torsion = [0.2, -0.1];
    let cal = calibrate(&markers, &meas, &subject(), &CgmOptions::default(), "test").unwrap();
    let model = &cal.model;
    let mut q = static_q(model, &cal);
    let rot = |axis: Vector3<f64>, a: f64| {
        UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), a)
    };
    for (joint, u) in [
        ("root", rot(Vector3::new(0.1, 0.2, 1.0), 0.7)),
        ("hip_l", rot(Vector3::new(0.2, 1.0, 0.1), -0.6)),
        ("hip_r", rot(Vector3::new(0.3, 1.0, -0.2), 0.4)),
        ("knee_l", rot(Vector3::new(0.1, 1.0, 0.2), 0.9)),
        ("knee_r", rot(Vector3::new(-0.1, 1.0, 0.1), 0.3)),
    ] {
        let j = &model.bodies()[model.joint_index(joint).unwrap()].joint;
        let at = j.idx_q + if joint == "root" { 3 } else { 0 };
        let cur = crate::model::joint::quat_from_slice(&q.as_slice()[at..at + 4]);
        write_quat(&(u * cur), &mut q.as_mut_slice()[at..at + 4]);
    }
    let root = model.bodies()[0].joint.idx_q;
    q[root] += 0.3;
    q[root + 1] -= 0.1;
    for (joint, a) in [("ankle_l", (0.25, -0.1)), ("ankle_r", (-0.3, 0.15))] {
        let j = &model.bodies()[model.joint_index(joint).unwrap()].joint;
        q[j.idx_q] = a.0;
        q[j.idx_q + 1] = a.1;
    }
    let w = world(model, &q);
    let names: Vec<String> = model
        .frames()
        .iter()
        .filter(|f| f.kind == FrameKind::Marker)
        .map(|f| f.name.clone())
        .collect();
    let frame: Vec<Vector3<f64>> = names
        .iter()
        .map(|n| {
            let f = &model.frames()[model.frame_index(n).unwrap()];
            (w[f.body] * f.placement).trans
        })
        .collect();
    let d = direct::DirectCgm::from_model(model, &names).unwrap();
    let mut got = model.neutral();
    assert!(d.pose(&frame, &mut got));
    // Compare body placements (quaternion signs may differ).
    let wg = world(model, &got);
    for (b, (x, y)) in model.bodies().iter().zip(w.iter().zip(&wg)) {
        let dr = (x.rot - y.rot).norm();
        let dt = (x.trans - y.trans).norm();
        assert!(
            dr < 1e-9 && dt < 1e-9,
            "{}: rotation {dr:e}, origin {dt:e}",
            b.name
        );
    }
    // A missing marker leaves q untouched.
    let mut gap = frame.clone();
    gap[names.iter().position(|n| n == "LKNE").unwrap()] = Vector3::repeat(f64::NAN);
    let before = got.clone();
    assert!(!d.pose(&gap, &mut got));
    assert_eq!(got, before);
}
