//! G4, the IMU gap of the arm study (`gap::imu`): synthetic studies from the
//! `biodyn arm synth` generator (ideal sensors, then white noise of the generator's
//! levels added here), each IMU effect injected at a known magnitude by code written
//! here (not the library's `apply`): the top-1 effect is the injected one, its
//! magnitude within 20 % or the resolution floor, the CI covers the truth; a clean
//! study is `null`; an effect outside the library (soft-tissue wobble of a sensor, a
//! scale-factor error) is `unexplained, structured`.

use std::path::PathBuf;
use std::sync::OnceLock;

use biodyn::cli::gap_arm::StudyFitter;
use biodyn::gap::diagnose::Verdict;
use biodyn::gap::imu::{ArmDiagnosis, ArmGapTrial, ImuDiagnosisOptions, diagnose_arm};
use biodyn::io::imu::{G, ImuSensor};
use biodyn::report::arm::config::ArmStudy;
use biodyn::report::arm::synth::{SynthConfig, SynthStudy, generate, write_study};
use nalgebra::{UnitQuaternion, Vector3};

struct Shared {
    synth: SynthStudy,
    study: ArmStudy,
}

/// Subject 4, three trials, ideal sensors (no noise, bias, defects), mountings
/// misaligned 3–6° (the calibration's job).
fn shared() -> &'static Shared {
    static S: OnceLock<Shared> = OnceLock::new();
    S.get_or_init(|| {
        let cfg = SynthConfig {
            subjects: vec![4],
            trials: 3,
            noise: false,
            defects: false,
            ..SynthConfig::default()
        };
        let synth = generate(&cfg);
        let dir: PathBuf =
            std::env::temp_dir().join(format!("biodyn-gap-imu-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        write_study(&synth, &dir, None).unwrap();
        let study = ArmStudy::load(&dir).unwrap();
        Shared { synth, study }
    })
}

/// SplitMix64 normals, independent of the library's.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.next().max(1e-300), self.next());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// The generator's white noise: gyroscope 0.2 °/s, accelerometer 3 mg, orientation 0.1°.
fn add_noise(s: &mut ImuSensor, rng: &mut Rng) {
    let mut v = |sd: f64| Vector3::new(rng.normal(), rng.normal(), rng.normal()) * sd;
    for x in &mut s.gyro.as_mut().unwrap().values {
        *x += v(0.2f64.to_radians());
    }
    for x in &mut s.acc.as_mut().unwrap().values {
        *x += v(3e-3 * G);
    }
    for q in &mut s.quaternion.as_mut().unwrap().1 {
        *q *= UnitQuaternion::from_scaled_axis(v(0.1f64.to_radians()));
    }
}

/// The study's trials with noise and `inject` applied to each trial's sensors.
fn trials(seed: u64, inject: impl Fn(&mut [ImuSensor; 3], f64)) -> Vec<ArmGapTrial> {
    let sh = shared();
    let mut rng = Rng(seed);
    sh.synth
        .trials
        .iter()
        .map(|t| {
            let mut s = t.sensors.clone();
            for x in s.iter_mut() {
                add_noise(x, &mut rng);
            }
            inject(&mut s, t.plan.t0_device_s);
            ArmGapTrial {
                name: format!("{}/{}", t.subject, t.trial),
                sensors: s,
            }
        })
        .collect()
}

fn run(trials: &[ArmGapTrial]) -> ArmDiagnosis {
    let sh = shared();
    diagnose_arm(
        trials,
        &StudyFitter { study: &sh.study },
        &ImuDiagnosisOptions::default(),
    )
    .unwrap()
}

fn show(d: &ArmDiagnosis) {
    eprintln!(
        "{}: {} | z_gap {:.1} → {:.1} (cost_z {:.1}), max cell z {:.1} → {:.1} (cell_z {:.1}), {:.1} s",
        d.verdict.name(),
        d.text,
        d.z_gap,
        d.z_after,
        d.thresholds.cost_z,
        d.max_cell_z,
        d.max_cell_z_after,
        d.thresholds.cell_z,
        d.seconds
    );
    for e in d.effects.iter().take(4) {
        eprintln!(
            "  {} z_H {:.1} accepted {} selected {}: {}",
            e.name,
            e.z_heldout,
            e.accepted,
            e.selected,
            e.estimates
                .iter()
                .map(|p| format!(
                    "{} {:.3} ± {:.3} {}",
                    p.param.name, p.value, p.sd, p.param.unit
                ))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
}

/// Top-1 is `name`, selected, verdict `explained`; each parameter within 20 % of the
/// truth or within `floor` (display units), and its 90 % CI covers the truth.
fn check(d: &ArmDiagnosis, name: &str, truth: &[f64], floor: f64) {
    show(d);
    assert_eq!(d.verdict, Verdict::Explained, "{}", d.text);
    assert_eq!(
        d.selected.first().map(String::as_str),
        Some(name),
        "{}",
        d.text
    );
    let e = d.effects.iter().find(|e| e.name == name).unwrap();
    for (p, t) in e.estimates.iter().zip(truth) {
        let err = (p.value - t).abs();
        assert!(
            err <= (0.2 * t.abs()).max(floor),
            "{} {}: {:.4} vs truth {t} (floor {floor})",
            name,
            p.param.name,
            p.value
        );
        assert!(
            p.ci90.0 <= *t && *t <= p.ci90.1,
            "{} {}: CI {:?} misses {t}",
            name,
            p.param.name,
            p.ci90
        );
    }
}

#[test]
fn gap_imu_clean_study_is_null() {
    let d = run(&trials(1, |_, _| {}));
    show(&d);
    assert_eq!(d.verdict, Verdict::Null, "{}", d.text);
    assert!(d.selected.is_empty());
    // The measured white noise is the added one (0.2 °/s, 3 mg): pooled over the
    // 27 estimates (3 trials × 3 sensors × 3 axes, ≈ 140 still samples each, ≈ 7 % SD
    // each) within 6 %.
    let (mut g, mut a) = (0.0, 0.0);
    for n in &d.noise {
        for s in n {
            for c in 0..3 {
                g += s.gyro[c].to_degrees() / 0.2 / 27.0;
                a += s.acc[c] / (3e-3 * G) / 27.0;
            }
        }
    }
    assert!((g - 1.0).abs() < 0.06 && (a - 1.0).abs() < 0.06, "{g} {a}");
}

#[test]
fn gap_imu_gyro_bias_is_found() {
    let b = [0.8, -0.5, 0.3]; // deg/s on the hand
    let d = run(&trials(2, |s, _| {
        let v = Vector3::new(b[0], b[1], b[2]) * 1f64.to_radians();
        for x in &mut s[2].gyro.as_mut().unwrap().values {
            *x += v;
        }
    }));
    check(&d, "gyro_bias:hand", &b, 0.05);
}

#[test]
fn gap_imu_accel_bias_is_found() {
    let b = [25.0, 0.0, -15.0]; // mg on the lower arm
    let d = run(&trials(3, |s, _| {
        let v = Vector3::new(b[0], b[1], b[2]) * 1e-3 * G;
        for x in &mut s[1].acc.as_mut().unwrap().values {
            *x += v;
        }
    }));
    check(&d, "accel_bias:lower_arm", &b, 2.0);
}

#[test]
fn gap_imu_misalignment_is_found() {
    // The inertial axes of the upper-arm sensor turned 3° about (1, 1, 0)/√2 from the
    // frame its orientation refers to.
    let axis = Vector3::new(1.0, 1.0, 0.0).normalize();
    let delta = axis * 3.0;
    let d = run(&trials(4, |s, _| {
        let r = UnitQuaternion::from_scaled_axis(axis * 3f64.to_radians());
        let st = &mut s[0];
        for x in &mut st.gyro.as_mut().unwrap().values {
            *x = r.inverse_transform_vector(x);
        }
        for x in &mut st.acc.as_mut().unwrap().values {
            *x = r.inverse_transform_vector(x);
        }
    }));
    check(
        &d,
        "misalignment:upper_arm",
        &[delta.x, delta.y, delta.z],
        0.3,
    );
}

#[test]
fn gap_imu_time_offset_is_found() {
    // The hand's samples are stamped 15 ms late (its time stamps shifted; the library
    // models the offset by interpolation instead).
    let d = run(&trials(5, |s, _| {
        let st = &mut s[2];
        for x in &mut st.gyro.as_mut().unwrap().time_s {
            *x += 0.015;
        }
        for x in &mut st.acc.as_mut().unwrap().time_s {
            *x += 0.015;
        }
        for x in &mut st.quaternion.as_mut().unwrap().0 {
            *x += 0.015;
        }
        if let Some(m) = st.mag.as_mut() {
            for x in &mut m.time_s {
                *x += 0.015;
            }
        }
    }));
    check(&d, "time_offset:hand", &[15.0], 1.0);
}

#[test]
fn gap_imu_out_of_library_is_unexplained() {
    // Soft-tissue wobble of the lower-arm sensor: a 9 Hz oscillation of the specific
    // force (0.4 m/s²) and rate (3 °/s) with the movement's envelope.
    let sh = shared();
    let plans: Vec<_> = sh.synth.trials.iter().map(|t| t.plan.clone()).collect();
    let ts = std::cell::Cell::new(0usize);
    let d = run(&trials(6, |s, _| {
        let plan = &plans[ts.get()];
        ts.set(ts.get() + 1);
        let st = &mut s[1];
        let env = |t: f64| {
            let (_, qd, _) = plan.eval(t);
            (qd[0].abs() + qd[1].abs()).min(2.0) / 2.0
        };
        let g = st.gyro.as_mut().unwrap();
        for (t, x) in g.time_s.iter().zip(g.values.iter_mut()) {
            let w = (2.0 * std::f64::consts::PI * 9.0 * t).sin() * env(*t);
            *x += Vector3::new(0.0, 0.0, 3f64.to_radians() * w);
        }
        let a = st.acc.as_mut().unwrap();
        for (t, x) in a.time_s.iter().zip(a.values.iter_mut()) {
            let w = (2.0 * std::f64::consts::PI * 9.0 * t).cos() * env(*t);
            *x += Vector3::new(0.4 * w, 0.0, 0.0);
        }
    }));
    show(&d);
    assert_eq!(d.verdict, Verdict::UnexplainedStructured, "{}", d.text);
    assert!(d.z_gap > d.thresholds.cost_z);
}
