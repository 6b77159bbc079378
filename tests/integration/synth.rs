//! Synthetic sit-to-stand (`biodyn::synth::sts`): the kinematics close with the feet
//! planted, v and a are the derivatives of q, the plate wrenches make the root residual
//! vanish, the loads are physical (COPs inside the contact polygons, seat unloading at
//! seat-off), and the C3D file reads back to the truth. `biodyn synth sts` writes a
//! complete session.

use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

use biodyn::dynamics::{ExternalWrench, center_of_mass, gravity_torques, rnea};
use biodyn::forceplate::PlateOptions;
use biodyn::io::read_trial;
use biodyn::kinematics::{forward_kinematics, frame_placement_world, frame_position_world};
use biodyn::model::builtin::Subject;
use biodyn::model::{Data, FrameKind, Model, quat_from_slice};
use biodyn::synth::c3d::Storage;
use biodyn::synth::profile::{Knot, Profile};
use biodyn::synth::{
    Condition, QUIET_COM_SPEED_M_S, RISE_QUIET_S, RISE_SPEED_FRACTION, StsSpec, SynthTrial,
    generate, generate_static,
};
use nalgebra::{DVector, Vector2, Vector3};

fn spec(condition: Condition) -> StsSpec {
    StsSpec::new(Subject::default(), condition)
}

/// The default slow and fast trials (seed 1), generated once.
fn trials() -> &'static [SynthTrial; 2] {
    static T: OnceLock<[SynthTrial; 2]> = OnceLock::new();
    T.get_or_init(|| {
        [
            generate(&spec(Condition::Slow)).unwrap(),
            generate(&spec(Condition::Fast)).unwrap(),
        ]
    })
}

fn weight(m: &Model) -> f64 {
    m.total_mass() * m.gravity().norm()
}

/// Convex hull (counter-clockwise), written here independently of the library.
fn hull(mut p: Vec<Vector2<f64>>) -> Vec<Vector2<f64>> {
    p.sort_by(|a, b| {
        a.x.partial_cmp(&b.x)
            .unwrap()
            .then(a.y.partial_cmp(&b.y).unwrap())
    });
    let cross = |o: Vector2<f64>, a: Vector2<f64>, b: Vector2<f64>| {
        (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
    };
    let mut lower: Vec<Vector2<f64>> = Vec::new();
    for &q in &p {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], q) <= 0.0 {
            lower.pop();
        }
        lower.push(q);
    }
    let mut upper: Vec<Vector2<f64>> = Vec::new();
    for &q in p.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], q) <= 0.0 {
            upper.pop();
        }
        upper.push(q);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// Smallest signed distance from `p` to the edges of a CCW convex polygon (> 0 inside).
fn inside(poly: &[Vector2<f64>], p: Vector2<f64>) -> f64 {
    (0..poly.len())
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            let e = (b - a).normalize();
            e.x * (p.y - a.y) - e.y * (p.x - a.x)
        })
        .fold(f64::INFINITY, f64::min)
}

fn contact_points(m: &Model, d: &Data, names: &[&str]) -> Vec<Vector2<f64>> {
    names
        .iter()
        .map(|n| frame_position_world(m, d, m.frame_index(n).unwrap()).xy())
        .collect()
}

/// Velocity index of the y rotation (flexion/extension) of joint `name`.
fn ry(m: &Model, name: &str) -> usize {
    let j = &m.bodies()[m.joint_index(name).unwrap()].joint;
    j.idx_v + if j.nv() == 6 { 4 } else { 1 }
}

#[test]
fn synth_profiles_are_c2_through_their_knots() {
    let p = Profile::new(
        "t",
        vec![
            Knot::rest(0.0, 1.0),
            Knot {
                t: 0.7,
                p: 2.0,
                v: -0.5,
                a: 3.0,
            },
            Knot::rest(2.0, -1.0),
        ],
    )
    .unwrap();
    for k in p.knots() {
        for t in [k.t - 1e-9, k.t + 1e-9] {
            let [x, v, a] = p.eval(t);
            assert!((x - k.p).abs() < 1e-7 && (v - k.v).abs() < 1e-6 && (a - k.a).abs() < 1e-5);
        }
    }
    let h = 1e-5;
    for t in [0.1, 0.5, 0.9, 1.5] {
        let [_, v, a] = p.eval(t);
        assert!(((p.eval(t + h)[0] - p.eval(t - h)[0]) / (2.0 * h) - v).abs() < 1e-6);
        assert!(((p.eval(t + h)[1] - p.eval(t - h)[1]) / (2.0 * h) - a).abs() < 1e-5);
    }
    // Profiles must start and end at rest (held phases stay C²).
    let moving = vec![
        Knot::rest(0.0, 0.0),
        Knot {
            t: 1.0,
            p: 1.0,
            v: 1.0,
            a: 0.0,
        },
    ];
    assert!(Profile::new("x", moving).is_err());
}

#[test]
fn synth_seated_pose_has_the_thigh_forward_and_the_hip_flexed() {
    let t = &trials()[0];
    let m = &t.model;
    let mut d = Data::new(m);
    forward_kinematics(m, &mut d, &t.q[0]);
    let body = |n: &str| d.world_m_body[m.body_index(n).unwrap()];
    for side in ["l", "r"] {
        let hip = body(&format!("thigh_{side}")).trans;
        let knee = body(&format!("shank_{side}")).trans;
        let ankle = body(&format!("foot_{side}")).trans;
        // Thigh nearly horizontal and pointing forward, shank inclined with the knee
        // ahead of the ankle, hip at about seat height above the floor.
        assert!(
            knee.x - hip.x > 0.95 * (knee - hip).norm(),
            "thigh not forward"
        );
        assert!((knee.z - hip.z).abs() < 0.1 * (knee - hip).norm());
        assert!(knee.x > ankle.x && knee.z > ankle.z + 0.35);
        assert!(hip.z > 0.4 && hip.z < 0.55, "hip height {}", hip.z);
    }
    // The model's hip flexion is a negative rotation about y, knee flexion positive.
    let q = &t.q[0];
    let angle_y = |n: &str| {
        let j = &m.bodies()[m.joint_index(n).unwrap()].joint;
        quat_from_slice(&q.as_slice()[j.idx_q..j.idx_q + 4])
            .scaled_axis()
            .y
    };
    assert!(angle_y("hip_r") < -70f64.to_radians());
    assert!(angle_y("knee_r") > 90f64.to_radians());
    // Standing at the end: every leg joint within 10° of neutral.
    let q = t.q.last().unwrap();
    for n in ["hip_l", "hip_r", "knee_l", "knee_r", "ankle_l", "ankle_r"] {
        let j = &m.bodies()[m.joint_index(n).unwrap()].joint;
        let a = quat_from_slice(&q.as_slice()[j.idx_q..j.idx_q + 4]).angle();
        assert!(a < 10f64.to_radians(), "{n} at {:.1}°", a.to_degrees());
    }
}

#[test]
fn synth_feet_stay_planted() {
    for t in trials() {
        let m = &t.model;
        let mut d = Data::new(m);
        forward_kinematics(m, &mut d, &t.q[0]);
        let feet: Vec<usize> = ["foot_l", "foot_r"]
            .iter()
            .map(|n| m.body_index(n).unwrap())
            .collect();
        let first: Vec<_> = feet.iter().map(|&b| d.world_m_body[b]).collect();
        let soles: Vec<usize> = m
            .frames_of_kind(FrameKind::Contact)
            .into_iter()
            .filter(|&f| feet.contains(&m.frames()[f].body))
            .collect();
        assert_eq!(soles.len(), 8);
        for q in &t.q {
            forward_kinematics(m, &mut d, q);
            for (k, &b) in feet.iter().enumerate() {
                let p = d.world_m_body[b];
                assert!((p.trans - first[k].trans).norm() < 1e-9);
                assert!((p.rot - first[k].rot).norm() < 1e-9);
                assert!(
                    (p.rot - nalgebra::Matrix3::identity()).norm() < 1e-9,
                    "foot not flat"
                );
            }
            for &f in &soles {
                assert!(frame_placement_world(m, &d, f).trans.z.abs() < 1e-9);
            }
        }
    }
}

#[test]
fn synth_velocity_and_acceleration_are_the_derivatives_of_q() {
    for t in trials() {
        let m = &t.model;
        let (nq, nv) = (m.nq(), m.nv());
        let mut d = Data::new(m);
        let ev = t.events.unwrap();
        let (mut q0, mut q1) = (DVector::zeros(nq), DVector::zeros(nq));
        let (mut v0, mut v1, mut v) = (DVector::zeros(nv), DVector::zeros(nv), DVector::zeros(nv));
        let (mut a, mut scratch) = (DVector::zeros(nv), DVector::zeros(nv));
        let mut q = DVector::zeros(nq);
        let h = 1e-5;
        let mut worst: f64 = 0.0;
        // Through every phase, including just after seat-off and the last approach.
        let span = ev.movement_end_s - ev.movement_start_s;
        for k in 0..=60 {
            let time = ev.movement_start_s - 0.05 + (span + 0.1) * k as f64 / 60.0;
            t.motion.state(time, &mut q, &mut v, &mut a).unwrap();
            t.motion
                .state(time - h, &mut q0, &mut v0, &mut scratch)
                .unwrap();
            t.motion
                .state(time + h, &mut q1, &mut v1, &mut scratch)
                .unwrap();
            let fd_v = m.difference(&q0, &q1) / (2.0 * h);
            let fd_a = (&v1 - &v0) / (2.0 * h);
            let ev_ = (&fd_v - &v).amax() / (1.0 + v.amax());
            let ea = (&fd_a - &a).amax() / (1.0 + a.amax());
            worst = worst.max(ev_.max(ea));
            // The centre of mass follows its prescribed path, to its second derivative.
            let com = center_of_mass(m, &mut d, &q, &v, &a);
            let [x, xd, xdd] = t.motion.profiles.com_x.eval(time);
            assert!((com.x - x).abs() < 1e-12, "COM x {} vs path {x}", com.x);
            assert!((d.com_velocity_world.x - xd).abs() < 1e-10);
            assert!((d.com_acceleration_world.x - xdd).abs() < 1e-9);
        }
        assert!(
            worst < 1e-7,
            "finite differences disagree by {worst:e} (relative)"
        );
        // The stored frames are the same states.
        for k in (0..t.n_frames()).step_by(17) {
            t.motion.state(t.time_s[k], &mut q, &mut v, &mut a).unwrap();
            assert_eq!(q, t.q[k]);
            assert_eq!(v, t.v[k]);
            assert_eq!(a, t.a[k]);
        }
        // Frame-rate 5-point differences in the tangent space at each frame (odd-order
        // group terms cancel). The profiles are C² with jumps in jerk at their knots, so
        // at 100 Hz this is a consistency check (a few % of the peak acceleration); the
        // 1e-5 s differences above are the precise one.
        let dt = t.time_s[1];
        let (mut ev_max, mut ea_max): (f64, f64) = (0.0, 0.0);
        let (vmax, amax) =
            t.v.iter()
                .zip(&t.a)
                .fold((0.0f64, 0.0f64), |(x, y), (v, a)| {
                    (x.max(v.amax()), y.max(a.amax()))
                });
        for k in 2..t.n_frames() - 2 {
            let dq = |j: usize| m.difference(&t.q[k], &t.q[j]);
            let fd_v = (8.0 * (dq(k + 1) - dq(k - 1)) - (dq(k + 2) - dq(k - 2))) / (12.0 * dt);
            let fd_a =
                (8.0 * (&t.v[k + 1] - &t.v[k - 1]) - (&t.v[k + 2] - &t.v[k - 2])) / (12.0 * dt);
            ev_max = ev_max.max((fd_v - &t.v[k]).amax());
            ea_max = ea_max.max((fd_a - &t.a[k]).amax());
        }
        println!(
            "frame-rate 5-point errors: v {ev_max:.2e} (peak {vmax:.2}), a {ea_max:.2e} (peak {amax:.2})"
        );
        assert!(ev_max < 1e-3 * vmax && ea_max < 0.05 * amax);
    }
}

#[test]
fn synth_plate_wrenches_cancel_the_root_residual() {
    for t in trials() {
        let m = &t.model;
        let mut d = Data::new(m);
        let bw = weight(m);
        for k in 0..t.n_frames() {
            let ext = t.external_wrenches(k);
            let tau = rnea(m, &mut d, &t.q[k], &t.v[k], &t.a[k], &ext).clone();
            assert!(
                tau.rows(0, 6).amax() < 1e-9 * bw,
                "root residual {:e} at frame {k}",
                tau.rows(0, 6).amax()
            );
            assert!((&tau - &t.tau[k]).amax() < 1e-9 * bw);
            // Without the plates the root would need the whole load.
            let free = rnea(m, &mut d, &t.q[k], &t.v[k], &t.a[k], &[]);
            assert!(free.rows(0, 6).amax() > 0.5 * bw);
        }
    }
}

#[test]
fn synth_seat_unloads_exactly_at_seat_off() {
    for t in trials() {
        let ev = t.events.unwrap();
        let seat = &t.plates[2];
        assert_eq!(seat.body, "pelvis");
        let first_zero = (0..t.n_frames())
            .find(|&k| seat.wrench_world[k].f.z == 0.0)
            .unwrap();
        assert!((t.time_s[first_zero] - ev.seat_off_s).abs() < 1e-12);
        for k in 0..t.n_frames() {
            let w = &seat.wrench_world[k];
            if k < first_zero {
                assert!(w.f.z > 0.0);
            } else {
                assert_eq!(w.f, Vector3::zeros());
                assert_eq!(w.n, Vector3::zeros());
            }
        }
        // While seated the seat carries most of the body weight.
        let bw = weight(&t.model);
        assert!(seat.wrench_world[0].f.z > 0.6 * bw && seat.wrench_world[0].f.z < 0.95 * bw);
        let times = ev.labelled().map(|(_, t)| t);
        assert!(times.windows(2).all(|w| w[0] < w[1]), "{ev:?}");
        // The rise's ends are where the true COM speed is 5 % of its peak.
        let speed: Vec<f64> = t.com_velocity.iter().map(|v| v.norm()).collect();
        let peak = speed.iter().copied().fold(0.0, f64::max);
        let at = |time: f64| {
            let k = (time * 100.0).floor() as usize;
            let u = time * 100.0 - k as f64;
            speed[k] + u * (speed[k + 1] - speed[k])
        };
        for e in [ev.rise_onset_s, ev.standing_s] {
            assert!((at(e) / peak - RISE_SPEED_FRACTION).abs() < 1e-9, "{e}");
        }
        // The movement's own first and last 0.1 s move the COM by < 3 mm (why the rise
        // is timed by the speed convention).
        let com_at = |time: f64| t.com[(time * 100.0).round() as usize];
        assert!((com_at(ev.movement_start_s + 0.1) - com_at(ev.movement_start_s)).norm() < 3e-3);
        assert!((com_at(ev.movement_end_s) - com_at(ev.movement_end_s - 0.1)).norm() < 3e-3);
    }
}

#[test]
fn synth_loads_are_physical() {
    for (i, t) in trials().iter().enumerate() {
        let m = &t.model;
        let mut d = Data::new(m);
        let bw = weight(m);
        let feet = ["heel", "met1", "met5", "toe"];
        let mut margin = [f64::INFINITY; 3];
        let mut peak_feet: f64 = 0.0;
        for k in 0..t.n_frames() {
            forward_kinematics(m, &mut d, &t.q[k]);
            let polys = [
                hull(contact_points(
                    m,
                    &d,
                    &feet
                        .map(|f| format!("{f}_l"))
                        .iter()
                        .map(|s| s.as_str())
                        .collect::<Vec<_>>(),
                )),
                hull(contact_points(
                    m,
                    &d,
                    &feet
                        .map(|f| format!("{f}_r"))
                        .iter()
                        .map(|s| s.as_str())
                        .collect::<Vec<_>>(),
                )),
                hull(contact_points(
                    m,
                    &d,
                    &["ischium_l", "ischium_r", "midthigh_l", "midthigh_r"],
                )),
            ];
            let surface_z = [0.0, 0.0, t.seat_height_m];
            for (p, plate) in t.plates.iter().enumerate() {
                let w = &plate.wrench_world[k];
                assert!(w.f.z >= 0.0, "plate {} pulls at frame {k}", p + 1);
                if w.f.z > 1e-6 * bw {
                    let cop = plate.cop_world[k];
                    // The wrench is the force at the COP plus a vertical free moment.
                    let free = w.n - cop.cross(&w.f);
                    assert!(free.xy().norm() < 1e-9 * bw);
                    assert!((free.z - plate.free_moment[k]).abs() < 1e-9 * bw);
                    assert!(free.z.abs() < 3.0, "free moment {} N·m", free.z);
                    assert!((cop.z - surface_z[p]).abs() < 1e-12);
                    margin[p] = margin[p].min(inside(&polys[p], cop.xy()));
                    assert!(w.f.xy().norm() < 0.5 * w.f.z, "shear at frame {k}");
                } else {
                    assert!(plate.cop_world[k].x.is_nan());
                }
            }
            let (l, r) = (
                t.plates[0].wrench_world[k].f.z,
                t.plates[1].wrench_world[k].f.z,
            );
            assert!(
                l > 0.0 && r > 0.0 && (l / (l + r) - 0.5).abs() < 0.05,
                "feet share"
            );
            peak_feet = peak_feet.max(l + r);
        }
        println!(
            "trial {i}: COP margins (mm) {:?}",
            margin.map(|x| x * 1000.0)
        );
        assert!(
            margin.iter().all(|&x| x >= 0.0),
            "a COP left its contact polygon: {margin:?}"
        );
        assert!(
            peak_feet > 1.02 * bw && peak_feet < 1.8 * bw,
            "peak feet load {:.2} BW",
            peak_feet / bw
        );
    }
}

#[test]
fn synth_static_phases_hold_static_torques() {
    let stat = generate_static(&spec(Condition::Slow), 2.0).unwrap();
    assert!(stat.events.is_none());
    assert_eq!(stat.n_frames(), 201);
    for t in trials().iter().chain([&stat]) {
        let m = &t.model;
        let mut d = Data::new(m);
        let (lo, hi) = match t.events {
            Some(e) => (e.movement_start_s, e.movement_end_s),
            None => (f64::INFINITY, f64::NEG_INFINITY),
        };
        let upper: Vec<usize> = [
            "sacrum",
            "c7",
            "shoulder_l",
            "shoulder_r",
            "elbow_l",
            "elbow_r",
        ]
        .iter()
        .map(|n| m.joint_index(n).unwrap())
        .collect();
        let mut n_static = 0;
        for k in 0..t.n_frames() {
            let time = t.time_s[k];
            if time > lo && time < hi {
                continue;
            }
            n_static += 1;
            assert_eq!(t.v[k].amax(), 0.0);
            assert_eq!(t.a[k].amax(), 0.0);
            let zero = DVector::zeros(m.nv());
            let ext: Vec<ExternalWrench> = t.external_wrenches(k);
            let st = rnea(m, &mut d, &t.q[k], &zero, &zero, &ext).clone();
            assert!((&st - &t.tau[k]).amax() < 1e-9);
            // No contact above the pelvis: the upper body holds only its weight.
            let g = gravity_torques(m, &mut d, &t.q[k]);
            for &b in &upper {
                let j = &m.bodies()[b].joint;
                for i in j.idx_v..j.idx_v + j.nv() {
                    assert!((g[i] - t.tau[k][i]).abs() < 1e-9, "{} at frame {k}", j.name);
                }
            }
        }
        assert!(n_static >= 190);
    }
}

#[test]
fn synth_fast_rise_needs_larger_hip_and_knee_torques() {
    let [slow, fast] = trials();
    let peak = |t: &SynthTrial, j: &str| {
        let i = ry(&t.model, j);
        t.tau.iter().map(|x| x[i].abs()).fold(0.0, f64::max)
    };
    for j in ["hip_l", "hip_r", "knee_l", "knee_r"] {
        let (s, f) = (peak(slow, j), peak(fast, j));
        println!("{j}: slow {s:.1} N·m, fast {f:.1} N·m");
        assert!(f > 1.05 * s, "{j}: fast {f} vs slow {s}");
    }
    let (ds, df) = (
        slow.events.unwrap().movement_end_s - slow.events.unwrap().movement_start_s,
        fast.events.unwrap().movement_end_s - fast.events.unwrap().movement_start_s,
    );
    assert!((2.5..=3.0).contains(&ds) && (1.2..=1.5).contains(&df));
}

fn temp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("biodyn-synth-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Write `t`'s C3D, read it back and compare with the truth within `tol_*`.
fn round_trip(t: &SynthTrial, tag: &str, tol_m: f64, tol_n: f64, tol_nm: f64) {
    let dir = temp(tag);
    let path = dir.join("trial.c3d");
    std::fs::write(&path, t.c3d_bytes()).unwrap();
    let r = read_trial(&path).unwrap();
    assert_eq!(r.n_frames(), t.n_frames());
    assert_eq!(r.point_rate_hz, 100.0);
    assert_eq!(r.analog.rate_hz, 1000.0);
    let m = &t.model;
    let mut d = Data::new(m);
    let markers = m.frames_of_kind(FrameKind::Marker);
    assert_eq!(r.markers.len(), 28);
    for k in 0..t.n_frames() {
        forward_kinematics(m, &mut d, &t.q[k]);
        for (i, &f) in markers.iter().enumerate() {
            assert_eq!(r.markers.labels[i], m.frames()[f].name);
            let e = (r.markers.get(k, i).unwrap() - frame_position_world(m, &d, f)).norm();
            assert!(e < tol_m, "marker {} frame {k}: {e}", m.frames()[f].name);
        }
    }
    assert_eq!(r.plates.len(), 3);
    let opts = PlateOptions::default();
    for (p, truth) in t.plates.iter().enumerate() {
        let w = r.plate_wrenches_at_frames(p, &opts).unwrap();
        assert_eq!(w.len(), t.n_frames());
        for k in 0..t.n_frames() {
            let tw = &truth.wrench_world[k];
            let n_origin = w.moment[k] + w.centre.cross(&w.force[k]);
            assert!(
                (w.force[k] - tw.f).amax() < tol_n,
                "plate {} frame {k} force",
                p + 1
            );
            assert!(
                (n_origin - tw.n).amax() < tol_nm,
                "plate {} frame {k} moment",
                p + 1
            );
            if tw.f.z > 50.0 {
                assert!((w.cop[k] - truth.cop_world[k]).norm() < 1e-4);
            }
        }
    }
    let labels: Vec<&str> = r.events.iter().map(|e| e.label.as_str()).collect();
    assert_eq!(
        labels,
        [
            "Movement start",
            "Rise onset",
            "Seat-off",
            "Standing",
            "Movement end"
        ]
    );
    let ev = t.events.unwrap();
    for (e, (_, want)) in r.events.iter().zip(ev.labelled()) {
        assert_eq!(e.context, "General");
        assert!((e.time_s - want).abs() < 1e-6);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn synth_c3d_round_trip_reproduces_the_truth() {
    let mut s = spec(Condition::Fast);
    s.marker_noise_m = 0.0;
    s.plate_force_noise_n = 0.0;
    s.plate_moment_noise_nm = 0.0;
    let t = generate(&s).unwrap();
    // Float32 storage: ~1e-4 mm markers, ~1e-4 N forces, ~1e-2 N·mm moments.
    round_trip(&t, "float", 1e-6, 1e-3, 1e-3);
    s.storage = Storage::INTEGER;
    let t = generate(&s).unwrap();
    // 0.1 mm, 0.1 N and 10 N·mm per bit: half a step per coordinate (√3 for the
    // marker distance), moments also through F × ORIGIN.
    round_trip(&t, "int", 0.09e-3, 0.06, 0.02);
}

#[test]
fn synth_noise_has_the_requested_size() {
    let clean = {
        let mut s = spec(Condition::Slow);
        s.marker_noise_m = 0.0;
        s.plate_force_noise_n = 0.0;
        s.plate_moment_noise_nm = 0.0;
        generate(&s).unwrap()
    };
    let noisy = &trials()[0];
    let (a, b) = (&clean.c3d.points, &noisy.c3d.points);
    let n = a.len() as f64;
    let sd_mm = (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / n).sqrt();
    assert!((sd_mm - 1.5).abs() < 0.05, "marker noise {sd_mm} mm");
    let (a, b) = (&clean.c3d.analog_raw, &noisy.c3d.analog_raw);
    let nsamp = a.len() / 18;
    for ch in [2usize, 8, 14] {
        let r = ch * nsamp..(ch + 1) * nsamp;
        let sd = (a[r.clone()]
            .iter()
            .zip(&b[r])
            .map(|(x, y)| (x - y).powi(2))
            .sum::<f64>()
            / nsamp as f64)
            .sqrt();
        assert!((sd - 0.5).abs() < 0.05, "Fz noise {sd} N");
    }
}

#[test]
fn synth_generation_is_deterministic_and_robust_to_the_seed() {
    let a = generate(&spec(Condition::Slow)).unwrap();
    let b = generate(&spec(Condition::Slow)).unwrap();
    assert_eq!(a.c3d_bytes(), b.c3d_bytes());
    let mut s2 = spec(Condition::Slow);
    s2.seed = 2;
    let c = generate(&s2).unwrap();
    assert_ne!(a.c3d.points, c.c3d.points);
    assert_ne!(a.design, c.design);
    for cond in [Condition::Slow, Condition::Fast] {
        for seed in 1..=12 {
            let mut s = spec(cond);
            s.seed = seed;
            let t = generate(&s).unwrap_or_else(|e| panic!("{cond:?} seed {seed}: {e}"));
            assert!(
                t.variation_used > 0.0,
                "{cond:?} seed {seed} fell back to the nominal design"
            );
        }
    }
    // Other subjects.
    for (mass, height, sex) in [
        (55.0, 1.60, biodyn::model::bsp::Sex::Female),
        (95.0, 1.90, biodyn::model::bsp::Sex::Male),
    ] {
        for cond in [Condition::Slow, Condition::Fast] {
            let mut s = spec(cond);
            s.subject = Subject { mass, height, sex };
            generate(&s).unwrap_or_else(|e| panic!("{mass} kg {height} m {cond:?}: {e}"));
        }
    }
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_biodyn"))
}

#[test]
fn synth_cli_writes_a_complete_session_and_never_overwrites() {
    let dir = temp("cli");
    let out = dir.join("session");
    let run = |extra: &[&str]| {
        bin()
            .args(["synth", "sts", "--out"])
            .arg(&out)
            .args(extra)
            .output()
            .unwrap()
    };
    let o = run(&[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let trials = ["static", "slow_1", "slow_2", "fast_1", "fast_2"];
    for t in trials {
        let r = read_trial(out.join(format!("{t}.c3d"))).unwrap();
        assert_eq!(r.plates.len(), 3);
        assert_eq!(r.markers.len(), 28);
        let csv = std::fs::read_to_string(out.join(format!("truth/{t}_truth.csv"))).unwrap();
        let mut lines = csv.lines();
        assert_eq!(
            lines.next().unwrap(),
            "subject,trial,condition,frame,time_s,joint,dof,q,qd,qdd,tau"
        );
        assert_eq!(lines.count(), r.n_frames() * 42, "{t}");
        assert_eq!(r.events.len(), if t == "static" { 0 } else { 5 });
    }
    let toml = std::fs::read_to_string(out.join("session.toml")).unwrap();
    assert!(toml.starts_with("# biodyn session — written by `biodyn synth sts` (see README.md)\npipeline = \"sts\"\nstatic = \"static.c3d\"\n"));
    let v: toml::Table = toml.parse().unwrap();
    assert_eq!(v["subject"]["mass_kg"].as_float(), Some(75.0));
    assert_eq!(v["subject"]["sex"].as_str(), Some("male"));
    assert_eq!(v["lab"]["up_axis"].as_str(), Some("+z"));
    assert_eq!(v["model"]["name"].as_str(), Some("sts13"));
    let tr = v["trial"].as_array().unwrap();
    assert_eq!(tr.len(), 4);
    assert_eq!(tr[2]["file"].as_str(), Some("fast_1.c3d"));
    assert_eq!(tr[2]["condition"].as_str(), Some("fast"));
    let plates: Vec<(i64, &str)> = v["plate"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            (
                p["number"].as_integer().unwrap(),
                p["body"].as_str().unwrap(),
            )
        })
        .collect();
    assert_eq!(plates, [(1, "foot_l"), (2, "foot_r"), (3, "pelvis")]);
    assert!(out.join("README.md").is_file());
    // A second run refuses to overwrite and leaves the files alone.
    let before = std::fs::read(out.join("slow_1.c3d")).unwrap();
    let o = run(&["--seed", "7"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
    assert_eq!(std::fs::read(out.join("slow_1.c3d")).unwrap(), before);
    let o = run(&["--seed", "7", "--force"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_ne!(std::fs::read(out.join("slow_1.c3d")).unwrap(), before);
    assert!(std::fs::read_dir(&out).unwrap().all(|e| {
        !e.unwrap()
            .file_name()
            .to_string_lossy()
            .ends_with(".partial")
    }));
    // `--no-truth` into a folder that does not exist yet: created, no truth/.
    let bare = dir.join("new").join("bare");
    let o = bin()
        .args(["synth", "sts", "--no-truth", "--out"])
        .arg(&bare)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(bare.join("fast_2.c3d").is_file() && bare.join("session.toml").is_file());
    assert!(!bare.join("truth").exists());
    assert!(
        std::fs::read_to_string(bare.join("README.md"))
            .unwrap()
            .contains("--no-truth")
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn synth_events_follow_the_report_phase_convention() {
    // The generator times `Rise onset` and `Standing` with the report's default rule;
    // if either default moves, the synthetic check of the report would compare two
    // different definitions.
    let p = biodyn::pipeline::config::PhaseStage::default();
    assert_eq!(p.rise_com_speed_fraction, RISE_SPEED_FRACTION);
    assert_eq!(p.min_phase_s, RISE_QUIET_S);
    assert_eq!(p.quiet_com_speed_m_s, QUIET_COM_SPEED_M_S);
}
