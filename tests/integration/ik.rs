//! Inverse kinematics: recovery of known motions from forward-kinematics markers.

use crate::rng::StdRng;
use biodyn::kinematics::{
    IkSettings, IkSolver, IkStatus, fit_pose, forward_kinematics, frame_position_world,
};
use biodyn::model::builtin::{self, Subject};
use biodyn::model::{Data, FrameKind, Model, write_quat};
use biodyn::spatial::Transform;
use nalgebra::{DVector, Rotation3, UnitQuaternion, Vector3};
use rand_distr_free::gauss;

mod rand_distr_free {
    use crate::rng::StdRng;
    /// Standard normal sample (Box–Muller), to avoid another dependency.
    pub fn gauss(rng: &mut StdRng) -> f64 {
        let u1: f64 = rng.random_range(1e-12..1.0);
        let u2: f64 = rng.random_range(0.0..1.0);
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// A sit-to-stand-like motion of `sts13` at phase `s ∈ [0, 1]`: hips flex to 110°
/// (beyond 90°), knees to 95°, the trunk leans forward, shoulders elevate to 125°
/// (beyond 90°) with some abduction, elbows flex; the pelvis translates and rotates.
pub fn sts_pose(model: &Model, s: f64) -> DVector<f64> {
    let mut q = model.neutral();
    let set = |q: &mut DVector<f64>, joint: &str, rv: Vector3<f64>| {
        let j = &model.bodies()[model.joint_index(joint).unwrap()].joint;
        let quat = UnitQuaternion::from_scaled_axis(rv);
        let off = if j.nq() == 7 { 3 } else { 0 };
        write_quat(
            &quat,
            &mut q.as_mut_slice()[j.idx_q + off..j.idx_q + off + 4],
        );
    };
    let bump = (std::f64::consts::PI * s).sin();
    let hip = 1.92 * (1.0 - s) + 0.1;
    let knee = 1.66 * (1.0 - s);
    set(
        &mut q,
        "root",
        Vector3::new(0.05 * bump, -0.4 * bump, 0.1 * s),
    );
    let root = &model.bodies()[0].joint;
    q[root.idx_q] = 0.3 * s;
    q[root.idx_q + 1] = 0.02 * bump;
    q[root.idx_q + 2] = 0.5 + 0.45 * s;
    set(
        &mut q,
        "sacrum",
        Vector3::new(0.05, -0.5 * bump, 0.1 * bump),
    );
    set(&mut q, "c7", Vector3::new(0.0, 0.2 * bump, 0.1));
    for (side, sg) in [("r", -1.0), ("l", 1.0)] {
        set(
            &mut q,
            &format!("hip_{side}"),
            Vector3::new(sg * 0.1, -hip, sg * 0.05),
        );
        set(
            &mut q,
            &format!("knee_{side}"),
            Vector3::new(0.0, knee, 0.0),
        );
        set(
            &mut q,
            &format!("ankle_{side}"),
            Vector3::new(0.0, -0.3 * bump, 0.0),
        );
        set(
            &mut q,
            &format!("shoulder_{side}"),
            Vector3::new(sg * 0.4 * bump, -2.18 * bump, 0.0),
        );
        set(
            &mut q,
            &format!("elbow_{side}"),
            Vector3::new(0.0, -1.2 * bump, 0.0),
        );
    }
    q
}

fn markers(model: &Model) -> Vec<String> {
    model
        .frames_of_kind(FrameKind::Marker)
        .iter()
        .map(|&i| model.frames()[i].name.clone())
        .collect()
}

fn targets_at(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    names: &[String],
) -> Vec<Vector3<f64>> {
    forward_kinematics(model, data, q);
    names
        .iter()
        .map(|n| frame_position_world(model, data, model.frame_index(n).unwrap()))
        .collect()
}

#[test]
fn recovers_noise_free_motion_through_90_degrees_without_jumps() {
    let model = builtin::sts13(&Subject::default()).unwrap();
    let names = markers(&model);
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut solver = IkSolver::new(&model, &refs, None, IkSettings::default()).unwrap();
    let mut data = Data::new(&model);
    let mut q = model.neutral();
    let n = 120;
    let mut worst = 0.0f64;
    let mut prev: Option<DVector<f64>> = None;
    for k in 0..=n {
        let s = k as f64 / n as f64;
        let q_true = sts_pose(&model, s);
        let t = targets_at(&model, &mut data, &q_true, &names);
        if k == 0 {
            let fitted = solver.initialize(&mut data, &t, &mut q);
            assert_eq!(fitted, 13, "every segment has ≥ 3 points for the SVD fit");
        }
        let r = solver.solve(&mut data, &t, &mut q);
        assert_eq!(r.status, IkStatus::Converged, "frame {k}: {r:?}");
        let err = model.difference(&q_true, &q).amax();
        worst = worst.max(err);
        if let Some(p) = &prev {
            // Smooth input ⇒ smooth output: no branch switch between frames.
            assert!(model.difference(p, &q).amax() < 0.1, "frame {k}: jump");
        }
        prev = Some(q.clone());
    }
    eprintln!("noise-free IK: worst joint error {worst:.2e} rad over {n} frames");
    assert!(worst <= 1e-8, "joint error {worst:e} rad");
}

#[test]
fn one_mm_noise_gives_small_joint_errors() {
    let model = builtin::sts13(&Subject::default()).unwrap();
    let names = markers(&model);
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut solver = IkSolver::new(&model, &refs, None, IkSettings::default()).unwrap();
    let mut data = Data::new(&model);
    let mut rng = StdRng::seed_from_u64(7);
    let mut q = model.neutral();
    let (mut sum2, mut count, mut rms_fit) = (0.0, 0usize, 0.0);
    let n = 60;
    for k in 0..=n {
        let q_true = sts_pose(&model, k as f64 / n as f64);
        let mut t = targets_at(&model, &mut data, &q_true, &names);
        for p in t.iter_mut() {
            *p += Vector3::new(gauss(&mut rng), gauss(&mut rng), gauss(&mut rng)) * 0.001;
        }
        if k == 0 {
            solver.initialize(&mut data, &t, &mut q);
        }
        let r = solver.solve(&mut data, &t, &mut q);
        assert!(
            matches!(r.status, IkStatus::Converged | IkStatus::IterationLimit),
            "frame {k}: {r:?}"
        );
        rms_fit += r.rms_error;
        let d = model.difference(&q_true, &q);
        // Joint (rotational) coordinates only: skip the root translation.
        for i in 3..d.len() {
            sum2 += d[i] * d[i];
            count += 1;
        }
    }
    let rms = (sum2 / count as f64).sqrt();
    eprintln!(
        "1 mm noise: joint RMS error {rms:.4} rad, mean marker RMS fit {:.2} mm",
        1e3 * rms_fit / (n + 1) as f64
    );
    // OpenSim and biorbd reach ≈ 0.015 rad on the same model and noise.
    assert!(rms < 0.015, "joint RMS error {rms} rad");
}

#[test]
fn missing_markers_drop_out_and_too_few_are_reported() {
    let model = builtin::sts13(&Subject::default()).unwrap();
    let names = markers(&model);
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut solver = IkSolver::new(&model, &refs, None, IkSettings::default()).unwrap();
    let mut data = Data::new(&model);
    let q_true = sts_pose(&model, 0.3);
    let mut t = targets_at(&model, &mut data, &q_true, &names);
    // Warm start near the truth, three markers missing whose segments stay determined
    // (the thigh keeps RKNE, the shank RANK plus the foot below, the trunk C7 and CLAV).
    let mut q = sts_pose(&model, 0.31);
    for name in ["RTHI", "RTIB", "STRN"] {
        t[names.iter().position(|n| n == name).unwrap()] = Vector3::repeat(f64::NAN);
    }
    let r = solver.solve(&mut data, &t, &mut q);
    assert_eq!(r.markers_used, 25);
    assert_eq!(r.status, IkStatus::Converged);
    assert!(
        model.difference(&q_true, &q).amax() < 1e-6,
        "{:e}",
        model.difference(&q_true, &q).amax()
    );
    // Without LWRA the left forearm's spin about the elbow–LFRA line is unobservable:
    // the markers are still fitted exactly and damping keeps that spin near the warm start.
    let mut t2 = targets_at(&model, &mut data, &q_true, &names);
    t2[names.iter().position(|n| n == "LWRA").unwrap()] = Vector3::repeat(f64::NAN);
    let mut q2 = sts_pose(&model, 0.31);
    let r2 = solver.solve(&mut data, &t2, &mut q2);
    assert!(r2.rms_error < 1e-9, "{r2:?}");
    let none = vec![Vector3::repeat(f64::NAN); names.len()];
    assert_eq!(
        solver.solve(&mut data, &none, &mut q).status,
        IkStatus::TooFewMarkers
    );
    // Unknown markers and bad weights are set-up errors.
    assert!(IkSolver::new(&model, &["NOPE"], None, IkSettings::default()).is_err());
    assert!(
        IkSolver::new(
            &model,
            &refs[..2],
            Some(&[1.0, -1.0]),
            IkSettings::default()
        )
        .is_err()
    );
}

#[test]
fn svd_pose_fit_is_exact_and_rejects_collinear_points() {
    let mut rng = StdRng::seed_from_u64(3);
    for _ in 0..20 {
        let r = Rotation3::from_scaled_axis(Vector3::new(
            rng.random_range(-3.0..3.0),
            rng.random_range(-3.0..3.0),
            rng.random_range(-3.0..3.0),
        ));
        let t = Transform::new(
            *r.matrix(),
            Vector3::new(rng.random_range(-1.0..1.0), 0.3, 2.0),
        );
        let p: Vec<Vector3<f64>> = (0..4)
            .map(|_| {
                Vector3::new(
                    rng.random_range(-0.2..0.2),
                    rng.random_range(-0.2..0.2),
                    rng.random_range(-0.2..0.2),
                )
            })
            .collect();
        let x: Vec<Vector3<f64>> = p.iter().map(|v| t.act_point(v)).collect();
        let f = fit_pose(&p, &x, &[1.0; 4]).unwrap();
        assert!((f.rot - t.rot).amax() < 1e-12 && (f.trans - t.trans).amax() < 1e-12);
    }
    let line: Vec<Vector3<f64>> = (0..4).map(|k| Vector3::new(k as f64, 0.0, 0.0)).collect();
    assert!(fit_pose(&line, &line, &[1.0; 4]).is_none());
    assert!(fit_pose(&line[..2], &line[..2], &[1.0; 2]).is_none());
}

#[test]
fn tracking_a_trial_reports_quality_and_survives_gaps() {
    use biodyn::kinematics::{TrackSettings, track};
    let model = builtin::sts13(&Subject::default()).unwrap();
    let names = markers(&model);
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut solver = IkSolver::new(&model, &refs, None, IkSettings::default()).unwrap();
    let mut data = Data::new(&model);
    let n = 80;
    let truth: Vec<DVector<f64>> = (0..n)
        .map(|k| sts_pose(&model, k as f64 / (n - 1) as f64))
        .collect();
    let mut targets = Vec::new();
    for q in &truth {
        targets.extend(targets_at(&model, &mut data, q, &names));
    }
    // Frames 30..33: every marker lost (a tracking dropout); frame 50: half of them.
    let m = names.len();
    for k in 30..33 {
        for i in 0..m {
            targets[k * m + i] = Vector3::repeat(f64::NAN);
        }
    }
    for i in (0..m).step_by(2) {
        targets[50 * m + i] = Vector3::repeat(f64::NAN);
    }
    let traj = track(
        &model,
        &mut solver,
        &mut data,
        &targets,
        &model.neutral(),
        &TrackSettings::default(),
    );
    let qual = traj.quality();
    assert_eq!(
        qual.failed_frames,
        vec![30, 31, 32],
        "dropout frames are reported, not kept"
    );
    for k in (0..n).filter(|k| !(30..33).contains(k)) {
        // Frame 50 lost half its markers: some segment spins are unobservable there,
        // so only the fit is checked; every other frame recovers the motion.
        if k != 50 {
            let e = model.difference(&truth[k], &traj.q[k]).amax();
            assert!(e < 1e-7, "frame {k}: joint error {e:e}");
        }
        assert!(
            qual.rms_per_frame[k] < 1e-8 && qual.global_relative_error_pct[k] < 1e-6,
            "frame {k}"
        );
    }
    assert!(qual.mean_abs_per_direction.iter().all(|x| *x < 1e-8));
    // Extrapolated warm starts need fewer iterations than plain ones on smooth motion.
    let plain = track(
        &model,
        &mut solver,
        &mut data,
        &targets,
        &model.neutral(),
        &TrackSettings {
            extrapolate: false,
            ..TrackSettings::default()
        },
    );
    let iters = |t: &biodyn::kinematics::IkTrajectory| {
        t.reports.iter().map(|r| r.iterations).sum::<usize>()
    };
    eprintln!(
        "IK iterations over the trial: extrapolated {}, plain {}",
        iters(&traj),
        iters(&plain)
    );
    assert!(iters(&traj) <= iters(&plain));
}

#[test]
fn two_thread_tracking_equals_the_serial_solve() {
    use biodyn::kinematics::{MIN_PARALLEL_FRAMES, TrackSettings, track};
    let model = builtin::sts13(&Subject::default()).unwrap();
    let names = markers(&model);
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut solver = IkSolver::new(&model, &refs, None, IkSettings::default()).unwrap();
    let mut data = Data::new(&model);
    let n = 2 * MIN_PARALLEL_FRAMES;
    let mut rng = StdRng::seed_from_u64(3);
    let mut targets = Vec::new();
    for k in 0..n {
        let q = sts_pose(&model, 0.5 - 0.5 * (6.0 * k as f64 / n as f64).cos());
        for p in targets_at(&model, &mut data, &q, &names) {
            // ±2.6 mm uniform (1.5 mm RMS) marker noise: converged solves are not exact.
            targets.push(p + Vector3::from_fn(|_, _| rng.random_range(-2.6e-3..2.6e-3)));
        }
    }
    let m = names.len();
    let solve = |targets: &[Vector3<f64>], threads: usize, solver: &mut IkSolver| {
        let mut data = Data::new(&model);
        let s = TrackSettings {
            threads,
            ..TrackSettings::default()
        };
        track(&model, solver, &mut data, targets, &model.neutral(), &s)
    };
    let check = |targets: &[Vector3<f64>], solver: &mut IkSolver, joined: bool| {
        let serial = solve(targets, 1, solver);
        let split = solve(targets, 2, solver);
        assert_eq!(serial.joined_at, None);
        assert_eq!(split.joined_at, joined.then_some(n / 2));
        let (mut worst, mut worst_res) = (0.0f64, 0.0f64);
        for k in 0..n {
            assert_eq!(
                serial.reports[k].status, split.reports[k].status,
                "frame {k}"
            );
            if serial.reports[k].status_ok() {
                worst = worst.max(model.difference(&serial.q[k], &split.q[k]).amax());
            }
        }
        for (a, b) in serial.residuals.iter().zip(&split.residuals) {
            assert_eq!(a.x.is_nan(), b.x.is_nan());
            if a.x.is_finite() {
                worst_res = worst_res.max((a - b).amax());
            }
        }
        eprintln!(
            "two-thread vs serial IK (joined: {joined}): largest difference {worst:e}, residuals {worst_res:e} m"
        );
        if joined {
            // Both converge to the same minimum: they differ by the solve tolerance.
            assert!(worst < 1e-5 && worst_res < 1e-6, "{worst:e} {worst_res:e}");
        } else {
            assert_eq!(serial.q, split.q);
            assert_eq!(worst_res, 0.0);
        }
    };
    check(&targets, &mut solver, true);
    // Every marker lost in the first frames of the overlap: the second thread's halves
    // cannot be checked there, so the first thread carries on alone (identical), with
    // its warm-start history intact at the split.
    for k in n / 2 - 12..n / 2 - 9 {
        for i in 0..m {
            targets[k * m + i] = Vector3::repeat(f64::NAN);
        }
    }
    check(&targets, &mut solver, false);
}

#[test]
fn euler_views_round_trip_for_every_sequence() {
    use biodyn::kinematics::EulerSequence::*;
    let mut rng = StdRng::seed_from_u64(11);
    for seq in [XYZ, XZY, YXZ, YZX, ZXY, ZYX] {
        for _ in 0..200 {
            let a = [
                rng.random_range(-3.1..3.1),
                rng.random_range(-1.5..1.5),
                rng.random_range(-3.1..3.1),
            ];
            let r = seq.compose(a);
            let b = seq.decompose(&r);
            for k in 0..3 {
                assert!((a[k] - b[k]).abs() < 1e-9, "{seq:?}: {a:?} vs {b:?}");
            }
        }
        // Gimbal lock still reproduces the rotation.
        let r = seq.compose([0.3, std::f64::consts::FRAC_PI_2, -0.2]);
        assert!(
            (seq.compose(seq.decompose(&r)) - r).amax() < 1e-9,
            "{seq:?} at gimbal lock"
        );
    }
    // Hip flexion of 110° about −y reads as −110° flexion in YXZ, not as a wrapped angle.
    let r = *Rotation3::from_axis_angle(&Vector3::y_axis(), -110f64.to_radians()).matrix();
    let a = YXZ.decompose(&r);
    assert!(
        (a[0].to_degrees() + 110.0).abs() < 1e-9 && a[1].abs() < 1e-12 && a[2].abs() < 1e-12,
        "{a:?}"
    );
}

#[test]
fn tangent_derivatives_match_the_generating_motion() {
    use biodyn::kinematics::tangent_derivatives;
    // Constant body angular velocity on every spherical joint and a quadratic planar
    // motion: velocities exact, accelerations exact (zero / constant).
    let model = crate::consistency::random_model(4);
    let mut rng = StdRng::seed_from_u64(5);
    let q0 = crate::consistency::random_q(&model, &mut rng);
    let v0 = DVector::from_fn(model.nv(), |_, _| rng.random_range(-1.0..1.0));
    let dt = 0.01;
    let traj: Vec<DVector<f64>> = (0..20)
        .map(|k| model.integrate(&q0, &v0, k as f64 * dt))
        .collect();
    let valid = vec![true; 20];
    let (v, a) = tangent_derivatives(&model, &traj, &valid, dt);
    // Free joint: exp6 of a constant twist ⇒ constant body velocity; other joints linear.
    for k in 0..20 {
        assert!(
            (&v[k] - &v0).amax() < 1e-9,
            "frame {k}: {:e}",
            (&v[k] - &v0).amax()
        );
        assert!(a[k].amax() < 1e-6, "frame {k}: {:e}", a[k].amax());
    }
    // A failed frame blanks itself and its neighbours.
    let mut valid = valid;
    valid[10] = false;
    let (v, _) = tangent_derivatives(&model, &traj, &valid, dt);
    assert!(v[9][0].is_nan() && v[11][0].is_nan() && v[10][0].is_nan() && v[8][0].is_finite());
}

#[test]
fn harrington_hip_centre_matches_the_published_regression() {
    use biodyn::model::{VirtualMarker, VirtualRule};
    // Pelvis aligned with the lab (x forward, y left, z up): PW = 250 mm, PD = 150 mm.
    let rasi = Vector3::new(0.0, -0.125, 0.9);
    let lasi = Vector3::new(0.0, 0.125, 0.9);
    let rpsi = Vector3::new(-0.15, -0.045, 0.9);
    let lpsi = Vector3::new(-0.15, 0.045, 0.9);
    let hjc = |right: bool| {
        VirtualMarker {
            name: "HJC".into(),
            rule: VirtualRule::HarringtonHip {
                right,
                rasi: "RASI".into(),
                lasi: "LASI".into(),
                rpsi: "RPSI".into(),
                lpsi: "LPSI".into(),
            },
        }
        .compute(&[rasi, lasi, rpsi, lpsi])
    };
    // ISB pelvis frame: x = lab x, y = lab z, z = −lab y (right). x = −0.24·150 − 9.9 =
    // −45.9 mm, y = −0.30·250 − 10.9 = −85.9 mm, z = ±(0.33·250 + 7.3) = ±89.8 mm.
    let r = hjc(true);
    assert!(
        (r - Vector3::new(-0.0459, -0.0898, 0.9 - 0.0859)).norm() < 1e-12,
        "{r}"
    );
    let l = hjc(false);
    assert!(
        (l - Vector3::new(-0.0459, 0.0898, 0.9 - 0.0859)).norm() < 1e-12,
        "{l}"
    );
    // Rigid motion of the pelvis moves the centre with it.
    let t = biodyn::spatial::Transform::new(
        *Rotation3::from_euler_angles(0.3, -0.2, 1.1).matrix(),
        Vector3::new(0.4, -1.0, 0.1),
    );
    let moved = VirtualMarker {
        name: "HJC".into(),
        rule: VirtualRule::HarringtonHip {
            right: true,
            rasi: "a".into(),
            lasi: "b".into(),
            rpsi: "c".into(),
            lpsi: "d".into(),
        },
    }
    .compute(&[
        t.act_point(&rasi),
        t.act_point(&lasi),
        t.act_point(&rpsi),
        t.act_point(&lpsi),
    ]);
    assert!((moved - t.act_point(&r)).norm() < 1e-12);
    // A missing input gives NaN, not a guess.
    let mid = VirtualMarker {
        name: "m".into(),
        rule: VirtualRule::Midpoint(["a".into(), "b".into()]),
    };
    assert!(mid.compute(&[rasi, Vector3::repeat(f64::NAN)]).x.is_nan());
}

#[test]
fn segment_lengths_are_recovered_from_joint_centres() {
    use biodyn::kinematics::calibrate_segment_lengths;
    let model = builtin::sts13pig(&Subject::default()).unwrap();
    // The "subject": thighs 3 cm longer, shanks 2 cm shorter, hips 1 cm wider.
    let mut truth_updates = Vec::new();
    for side in ["r", "l"] {
        let sh = model.body_index(&format!("shank_{side}")).unwrap();
        let o = model.bodies()[sh].joint.placement.trans;
        truth_updates.push((sh, o.normalize() * (o.norm() + 0.03)));
        let ft = model.body_index(&format!("foot_{side}")).unwrap();
        let o = model.bodies()[ft].joint.placement.trans;
        truth_updates.push((ft, o.normalize() * (o.norm() - 0.02)));
        let th = model.body_index(&format!("thigh_{side}")).unwrap();
        let o = model.bodies()[th].joint.placement.trans;
        truth_updates.push((th, Vector3::new(o.x, o.y + o.y.signum() * 0.01, o.z)));
    }
    let subject = model.with_joint_offsets(&truth_updates);
    let names: Vec<String> = ["RHJC", "LHJC", "RKJC", "LKJC", "RAJC", "LAJC"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut data = Data::new(&subject);
    let mut targets = Vec::new();
    for k in 0..30 {
        let q = sts_pose(&subject, k as f64 / 29.0);
        targets.extend(targets_at(&subject, &mut data, &q, &names));
    }
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let (cal, changes) = calibrate_segment_lengths(&model, &refs, &targets);
    assert_eq!(changes.len(), 6, "{changes:?}");
    for (b, o) in &truth_updates {
        let got = cal.bodies()[*b].joint.placement.trans;
        assert!(
            (got - o).norm() < 1e-9,
            "{}: {got} vs {o}",
            cal.bodies()[*b].name
        );
    }
    // The stretched chain segments keep their proportions: the centre of mass at the
    // same fraction of the length, transverse inertia × s², axial inertia and mass kept.
    for side in ["r", "l"] {
        for (seg, child, dl) in [("thigh", "shank", 0.03), ("shank", "foot", -0.02)] {
            let b = model.body_index(&format!("{seg}_{side}")).unwrap();
            let c = model.body_index(&format!("{child}_{side}")).unwrap();
            let len = model.bodies()[c].joint.placement.trans.norm();
            let s = (len + dl) / len;
            let (i0, i1) = (&model.bodies()[b].inertia, &cal.bodies()[b].inertia);
            assert!((i1.mass - i0.mass).abs() < 1e-12);
            assert!(
                (i1.com - i0.com * s).norm() < 1e-9,
                "{seg}: com {} vs {}",
                i1.com,
                i0.com * s
            );
            // sts13pig segments lie along z with diagonal inertia.
            assert!((i1.inertia_com[(2, 2)] - i0.inertia_com[(2, 2)]).abs() < 1e-9);
            let d = |a: usize| i0.inertia_com[(a, a)];
            let sigma_zz = 0.5 * (d(0) + d(1) - d(2)); // Σ m z² about the COM
            for a in 0..2 {
                let want = d(a) + (s * s - 1.0) * sigma_zz;
                assert!(
                    (i1.inertia_com[(a, a)] - want).abs() < 1e-9,
                    "{seg} I{a}{a}"
                );
            }
        }
    }
}

#[test]
fn sts13pig_reads_standard_vicon_names_and_round_trips_as_a_file() {
    use biodyn::model::file::ModelFile;
    let m = builtin::sts13pig(&Subject {
        mass: 60.0,
        height: 1.6,
        sex: biodyn::model::bsp::Sex::Female,
    })
    .unwrap();
    for name in [
        "LASI", "RASI", "LPSI", "RPSI", "LTHI", "LKNE", "LTIB", "LANK", "LHEE", "LTOE", "C7",
        "CLAV", "STRN", "LSHO", "LELB", "LWRA", "RHJC", "RKJC", "RAJC",
    ] {
        assert!(m.frame_index(name).is_some(), "{name}");
    }
    assert_eq!(m.virtual_markers().len(), 2);
    let text = ModelFile::from_model(&m).to_toml();
    assert!(text.contains("harrington_hip"));
    let back = ModelFile::parse(&text, "pig.toml")
        .unwrap()
        .build("pig.toml")
        .unwrap();
    assert_eq!(back.virtual_markers(), m.virtual_markers());
    let bad = text.replace("harrington_hip", "hip_magic");
    let err = ModelFile::parse(&bad, "pig.toml")
        .unwrap()
        .build("pig.toml")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("hip_magic") && err.contains("pig.toml"),
        "{err}"
    );
}

#[test]
fn calibration_anchoring_trades_marker_fit_for_segment_frames() {
    use biodyn::kinematics::{TrackSettings, calibrate_markers, track};
    let model = builtin::sts13(&Subject::default()).unwrap();
    let names = markers(&model);
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let ids: Vec<usize> = names
        .iter()
        .map(|n| model.frame_index(n).unwrap())
        .collect();
    // The subject's markers sit up to 2 cm from the model's default places.
    let offset = |k: usize| {
        Vector3::new(
            ((k * 7) % 5) as f64 - 2.0,
            ((k * 3) % 5) as f64 - 2.0,
            ((k * 11) % 5) as f64 - 2.0,
        ) * 0.01
    };
    let subject = model.with_frame_positions(
        &ids.iter()
            .enumerate()
            .map(|(k, &f)| (f, model.frames()[f].placement.trans + offset(k)))
            .collect::<Vec<_>>(),
    );
    let mut data = Data::new(&subject);
    let n = 60;
    let truth: Vec<DVector<f64>> = (0..n)
        .map(|k| sts_pose(&subject, k as f64 / (n - 1) as f64))
        .collect();
    let mut targets = Vec::new();
    for q in &truth {
        targets.extend(targets_at(&subject, &mut data, q, &names));
    }
    let angle_error = |m: &Model| {
        let mut solver = IkSolver::new(m, &refs, None, IkSettings::default()).unwrap();
        let mut d = Data::new(m);
        let t = track(
            m,
            &mut solver,
            &mut d,
            &targets,
            &m.neutral(),
            &TrackSettings::default(),
        );
        let mut e2 = 0.0;
        let mut c = 0;
        for (k, q) in t.q.iter().enumerate() {
            let dq = m.difference(&truth[k], q);
            for i in 6..dq.len() {
                e2 += dq[i] * dq[i];
                c += 1;
            }
        }
        (
            (e2 / c as f64).sqrt(),
            t.quality().rms_per_frame.iter().sum::<f64>() / n as f64,
        )
    };
    let (e_none, rms_none) = angle_error(&model);
    let free = calibrate_markers(&model, &refs, &targets, 30, false);
    let (e_free, rms_free) = angle_error(&free.model);
    let anch = calibrate_markers(&model, &refs, &targets, 30, true);
    let (e_anch, rms_anch) = angle_error(&anch.model);
    eprintln!(
        "joint RMS error / marker RMS: uncalibrated {:.3} rad / {:.1} mm, free calibration {:.3} rad / {:.1} mm, anchored {:.3} rad / {:.1} mm",
        e_none,
        rms_none * 1e3,
        e_free,
        rms_free * 1e3,
        e_anch,
        rms_anch * 1e3
    );
    assert!(rms_free < rms_none && rms_anch < rms_none);
}
