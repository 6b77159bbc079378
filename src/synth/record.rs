//! Recording a synthetic trial: evaluate the scene (motion, required wrench, load
//! split) at every frame and analog sample, run RNEA with the plate wrenches for the
//! generating torques, add noise and assemble the truth and the C3D description.

use nalgebra::{DVector, Vector3};

use super::SynthError;
use super::c3d::{self, C3dContent};
use super::design::{
    MovementTimes, QUIET_COM_SPEED_M_S, RISE_QUIET_S, RISE_SPEED_FRACTION, StsDesign, StsEvents,
};
use super::geometry;
use super::loads::{self, ContactLoad, SplitDesign};
use super::motion::StsMotion;
use super::rng::Rng;
use super::trial::{PlateTruth, StsSpec, SynthTrial};
use crate::dynamics::{ExternalWrench, center_of_mass, rnea, root_residual_world};
use crate::kinematics::{forward_kinematics, frame_position_world};
use crate::model::{Data, FrameKind, Model};
use crate::signal::{climb_to_peak, level_span};
use crate::spatial::Force;

/// Seat load over time: `s₀ m g` while seated, `s₀ m g (1 − uᵖ)` from rise onset
/// (`u = 0`) to seat-off (`u = 1`), zero after (`p` = [`StsDesign::seat_unload_power`]:
/// 2 slow; larger for a fast rise, whose seat unloads late and abruptly).
#[derive(Debug, Clone, Copy)]
pub(crate) struct SeatLoad {
    pub(crate) seated_n: f64,
    pub(crate) power: f64,
    pub(crate) onset_s: f64,
    pub(crate) seat_off_s: f64,
}

impl SeatLoad {
    fn at(&self, t: f64) -> f64 {
        if t >= self.seat_off_s {
            0.0
        } else if t <= self.onset_s {
            self.seated_n
        } else {
            let u = (t - self.onset_s) / (self.seat_off_s - self.onset_s);
            self.seated_n * (1.0 - u.powf(self.power))
        }
    }
}

/// Model, motion and contact layout: everything needed to evaluate the trial at any
/// time.
pub(crate) struct Scene {
    pub(crate) model: Model,
    pub(crate) motion: StsMotion,
    pub(crate) layout: geometry::Layout,
    pub(crate) seat: Option<SeatLoad>,
    pub(crate) design: StsDesign,
}

/// State and loads at one instant.
struct Instant {
    loads: [ContactLoad; 3],
}

impl Scene {
    /// Loads at time `t` (fills `q, v, a`).
    fn eval(
        &self,
        data: &mut Data,
        t: f64,
        q: &mut DVector<f64>,
        v: &mut DVector<f64>,
        a: &mut DVector<f64>,
    ) -> Result<Instant, SynthError> {
        self.motion.state(t, q, v, a)?;
        let total = required_wrench(&self.model, data, q, v, a);
        forward_kinematics(&self.model, data, q);
        let split = SplitDesign {
            seat_fz: self.seat.map(|s| s.at(t)).unwrap_or(0.0),
            left_share: self.design.left_share,
            medial_shear: self.design.medial_shear,
            nominal: self
                .layout
                .nominal_cops(&self.model, data, self.design.seat_cop_fraction),
        };
        let polys = self.layout.polygons(&self.model, data);
        let loads = loads::split(&total, &split, [&polys[0], &polys[1], &polys[2]], t)?;
        self.layout.check_cops(&self.model, data, &loads, t)?;
        Ok(Instant { loads })
    }
}

/// The external wrench (world axes, about the world origin) that makes the root
/// residual of `q, v, a` zero.
fn required_wrench(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: &DVector<f64>,
) -> Force {
    rnea(model, data, q, v, a, &[]);
    let (f, n_root) = root_residual_world(model, data, 0);
    let p = Vector3::new(q[0], q[1], q[2]);
    Force::new(f, n_root + p.cross(&f))
}

/// Evaluate the scene at every frame and analog sample, add noise and assemble the
/// truth and the C3D description.
pub(crate) fn build_trial(
    spec: &StsSpec,
    scene: Scene,
    times: Option<MovementTimes>,
    n_frames: usize,
    spf: usize,
    mut rng: Rng,
) -> Result<SynthTrial, SynthError> {
    let model = &scene.model;
    let mut data = Data::new(model);
    let dt = 1.0 / spec.marker_rate_hz;
    let (nq, nv) = (model.nq(), model.nv());
    let (mut q, mut v, mut a) = (DVector::zeros(nq), DVector::zeros(nv), DVector::zeros(nv));
    let bodies = ["foot_l", "foot_r", "pelvis"];
    let body_idx: Vec<usize> = bodies
        .iter()
        .map(|b| model.body_index(b).expect("sts13 body"))
        .collect();
    let mut plates: Vec<PlateTruth> = (0..3)
        .map(|i| PlateTruth {
            number: i + 1,
            body: bodies[i].to_string(),
            geometry: scene.layout.plates[i],
            wrench_world: Vec::with_capacity(n_frames),
            cop_world: Vec::with_capacity(n_frames),
            free_moment: Vec::with_capacity(n_frames),
        })
        .collect();
    let marker_ids = model.frames_of_kind(FrameKind::Marker);
    let mut out = Truth::with_capacity(n_frames);
    let mut markers = Vec::with_capacity(n_frames * marker_ids.len() * 3);
    let mut channels: Vec<Vec<[f64; 6]>> =
        (0..3).map(|_| Vec::with_capacity(n_frames * spf)).collect();
    let weight = model.total_mass() * model.gravity().norm();
    for k in 0..n_frames {
        let t = k as f64 / spec.marker_rate_hz;
        let inst = scene.eval(&mut data, t, &mut q, &mut v, &mut a)?;
        let ext: Vec<ExternalWrench> = (0..3)
            .map(|i| ExternalWrench {
                body: body_idx[i],
                wrench_world: inst.loads[i].wrench_world(),
            })
            .collect();
        let tau = rnea(model, &mut data, &q, &v, &a, &ext).clone();
        let root = tau.rows(0, 6).norm();
        if !(root <= 1e-9 * weight) {
            return Err(SynthError::Consistency {
                what: format!("root residual {root:.3e} N at t = {t:.3} s after the load split"),
            });
        }
        for (i, p) in plates.iter_mut().enumerate() {
            let l = &inst.loads[i];
            p.wrench_world.push(ext[i].wrench_world);
            p.cop_world.push(if l.force.z > 0.0 {
                l.cop
            } else {
                Vector3::repeat(f64::NAN)
            });
            p.free_moment.push(l.free_moment);
        }
        let com = center_of_mass(model, &mut data, &q, &v, &a);
        out.com.push(com);
        out.com_v.push(data.com_velocity_world);
        out.com_a.push(data.com_acceleration_world);
        // center_of_mass ran forward kinematics: markers from the same placements.
        for &m in &marker_ids {
            let p = frame_position_world(model, &data, m);
            for c in 0..3 {
                markers.push(p[c] + spec.marker_noise_m * rng.normal());
            }
        }
        out.time.push(t);
        out.q.push(q.clone());
        out.v.push(v.clone());
        out.a.push(a.clone());
        out.tau.push(tau);
        // Analog samples centred on the frame time, corrected so that their mean is
        // exactly the frame's wrench (what `plate_wrenches_at_frames` reads back).
        let frame_ch: Vec<[f64; 6]> = (0..3)
            .map(|i| scene.layout.plates[i].channels(&ext[i].wrench_world))
            .collect();
        let mut samples = vec![[[0.0; 6]; 3]; spf];
        for (j, s) in samples.iter_mut().enumerate() {
            let ts = t + (j as f64 - 0.5 * (spf as f64 - 1.0)) * dt / spf as f64;
            let inst = scene.eval(&mut data, ts, &mut q, &mut v, &mut a)?;
            for i in 0..3 {
                s[i] = scene.layout.plates[i].channels(&inst.loads[i].wrench_world());
            }
        }
        for i in 0..3 {
            for c in 0..6 {
                let mean = samples.iter().map(|s| s[i][c]).sum::<f64>() / spf as f64;
                let corr = frame_ch[i][c] - mean;
                let sd = if c < 3 {
                    spec.plate_force_noise_n
                } else {
                    spec.plate_moment_noise_nm * 1000.0
                };
                for s in samples.iter_mut() {
                    s[i][c] += corr + sd * rng.normal();
                }
            }
            channels[i].extend(samples.iter().map(|s| s[i]));
        }
    }
    let labels = marker_ids
        .iter()
        .map(|&m| model.frames()[m].name.clone())
        .collect();
    let events = match times {
        Some(m) => Some(phase_events(spec, &m, &out.time, &out.com_v)?),
        None => None,
    };
    let ev = events
        .map(|e| {
            e.labelled()
                .into_iter()
                .map(|(l, t)| (l.to_string(), t))
                .collect()
        })
        .unwrap_or_default();
    let c3d = c3d::c3d_spec(&C3dContent {
        rate_hz: spec.marker_rate_hz,
        samples_per_frame: spf,
        labels,
        markers_m: markers,
        plates: &scene.layout.plates,
        channels,
        events: ev,
        storage: spec.storage,
    })?;
    let seat_fraction = scene.seat.map(|s| s.seated_n / weight).unwrap_or(0.0);
    Ok(SynthTrial {
        spec: spec.clone(),
        design: scene.design.clone(),
        motion: scene.motion.clone(),
        time_s: out.time,
        q: out.q,
        v: out.v,
        a: out.a,
        tau: out.tau,
        plates,
        com: out.com,
        com_velocity: out.com_v,
        com_acceleration: out.com_a,
        events,
        seat_height_m: scene.layout.seat_height,
        seat_fraction,
        variation_used: spec.variation,
        c3d,
        model: scene.model,
    })
}

/// The trial's events: the movement's own times and the rise timed on the noise-free
/// COM speed by the [`RISE_SPEED_FRACTION`] convention (the report's rule).
fn phase_events(
    spec: &StsSpec,
    m: &MovementTimes,
    time: &[f64],
    com_v: &[Vector3<f64>],
) -> Result<StsEvents, SynthError> {
    // As `report::sts::phases`: anchored at the largest upward COM velocity, the level a
    // fraction of the top of the speed hump the anchor is on.
    let speed: Vec<f64> = com_v.iter().map(|v| v.norm()).collect();
    let anchor = (0..com_v.len())
        .max_by(|&a, &b| com_v[a].z.total_cmp(&com_v[b].z))
        .unwrap_or(0);
    let peak = climb_to_peak(&speed, anchor);
    let quiet = ((RISE_QUIET_S * spec.marker_rate_hz).round() as usize).max(1);
    let level = RISE_SPEED_FRACTION * speed[peak];
    let span = level_span(
        time,
        &speed,
        anchor,
        level,
        QUIET_COM_SPEED_M_S.max(level),
        quiet,
    );
    match span.and_then(|s| Some((s.start?, s.end?))) {
        Some((on, st)) => Ok(StsEvents {
            movement_start_s: m.start_s,
            rise_onset_s: on,
            seat_off_s: m.seat_off_s,
            standing_s: st,
            movement_end_s: m.end_s,
        }),
        None => Err(SynthError::Consistency {
            what: format!(
                "the COM speed does not stay below {} % of its peak ({:.3} m/s) for {RISE_QUIET_S} s before and after the rise: lengthen the holds",
                100.0 * RISE_SPEED_FRACTION,
                speed[peak]
            ),
        }),
    }
}

/// Per-frame truth being collected.
struct Truth {
    time: Vec<f64>,
    q: Vec<DVector<f64>>,
    v: Vec<DVector<f64>>,
    a: Vec<DVector<f64>>,
    tau: Vec<DVector<f64>>,
    com: Vec<Vector3<f64>>,
    com_v: Vec<Vector3<f64>>,
    com_a: Vec<Vector3<f64>>,
}

impl Truth {
    fn with_capacity(n: usize) -> Self {
        Truth {
            time: Vec::with_capacity(n),
            q: Vec::with_capacity(n),
            v: Vec::with_capacity(n),
            a: Vec::with_capacity(n),
            tau: Vec::with_capacity(n),
            com: Vec::with_capacity(n),
            com_v: Vec::with_capacity(n),
            com_a: Vec::with_capacity(n),
        }
    }
}
