//! Inverse dynamics of a solved trial: joint loads, root residual, centres of mass,
//! centres of pressure and the COP-to-base-of-support distance, per frame.
//!
//! Joint load = the wrench the parent body exerts on the child across their joint,
//! about the joint centre (DESIGN.md §5), here in three axes: lab, parent body and
//! child body. The root residual is the same quantity for a free root: what the world
//! would have to add at the pelvis so that motion and measured loads agree.

use nalgebra::{DVector, Vector3};

use super::contacts::{Assignment, PlateSeries};
use crate::dynamics::{ExternalWrench, center_of_mass, joint_wrench_parent, rnea};
use crate::kinematics::frame_position_world;
use crate::model::{Data, FrameKind, JointKind, Model};
use crate::spatial::Force;

/// Settings of the dynamics stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicsOptions {
    /// Vertical force below which a plate is unloaded (N).
    pub cop_threshold_n: f64,
    /// Subject height for `%BW·height` (m).
    pub height_m: f64,
}

/// A wrench `(force N, moment N·m)`.
pub type Wrench3 = (Vector3<f64>, Vector3<f64>);

/// Per-frame dynamics results (NaN where the frame or its derivatives are invalid).
#[derive(Debug, Clone)]
pub struct TrialDynamics {
    /// Frames.
    pub n_frames: usize,
    /// Generalised forces per frame (nv).
    pub tau: Vec<DVector<f64>>,
    /// Joint loads, `frame * n_bodies + body`: lab axes, parent axes, child axes.
    pub joint_lab: Vec<Wrench3>,
    /// See [`TrialDynamics::joint_lab`].
    pub joint_parent: Vec<Wrench3>,
    /// See [`TrialDynamics::joint_lab`].
    pub joint_child: Vec<Wrench3>,
    /// Root residual (lab axes, about the root joint centre) when the root joint is
    /// free; NaN otherwise.
    pub residual: Vec<Wrench3>,
    /// Whole-body COM position, velocity, acceleration (m, m/s, m/s², lab).
    pub com: Vec<[Vector3<f64>; 3]>,
    /// Segment COM position, velocity, acceleration, `frame * n_bodies + body`.
    pub body_com: Vec<[Vector3<f64>; 3]>,
    /// Per plate and frame (`plate * n_frames + frame`): COP (m), F_z (N), vertical
    /// free moment (N·m); NaN COP when unloaded.
    pub cop: Vec<(Vector3<f64>, f64, f64)>,
    /// Global COP (seed 001 eq. 3: the F_z-weighted mean of the loaded plates' COPs)
    /// and the summed F_z.
    pub global_cop: Vec<(Vector3<f64>, f64)>,
    /// Combined COP of the floor plates (the feet) and its signed distance to the edge
    /// of the base of support (m, > 0 inside the convex hull of the loaded feet's
    /// contact points, seed 003).
    pub feet_cop: Vec<(Vector3<f64>, f64)>,
    /// Body weight (N) and height (m) used for normalisation.
    pub body_weight_n: f64,
    /// Height (m).
    pub height_m: f64,
}

/// Run RNEA and COM on every frame with the assigned plate wrenches.
pub fn inverse_dynamics(
    model: &Model,
    q: &[DVector<f64>],
    v: &[DVector<f64>],
    a: &[DVector<f64>],
    plates: &[PlateSeries],
    assignments: &[Assignment],
    opts: &DynamicsOptions,
) -> TrialDynamics {
    let n = q.len();
    let nb = model.nbodies();
    let nan3 = Vector3::repeat(f64::NAN);
    let nanw = (nan3, nan3);
    let mut out = TrialDynamics {
        n_frames: n,
        tau: vec![DVector::from_element(model.nv(), f64::NAN); n],
        joint_lab: vec![nanw; n * nb],
        joint_parent: vec![nanw; n * nb],
        joint_child: vec![nanw; n * nb],
        residual: vec![nanw; n],
        com: vec![[nan3; 3]; n],
        body_com: vec![[nan3; 3]; n * nb],
        cop: vec![(nan3, f64::NAN, f64::NAN); plates.len() * n],
        global_cop: vec![(nan3, f64::NAN); n],
        feet_cop: vec![(nan3, f64::NAN); n],
        body_weight_n: model.total_mass() * model.gravity().norm(),
        height_m: opts.height_m,
    };
    let thr = opts.cop_threshold_n;
    // COPs need no kinematics.
    for (p, s) in plates.iter().enumerate() {
        for k in 0..n.min(s.len()) {
            let (c, tau) = s.cop(k, thr);
            out.cop[p * n + k] = (c, s.force[k].z, tau);
        }
    }
    for k in 0..n {
        let (mut sum, mut fz) = (Vector3::zeros(), 0.0);
        for (p, s) in plates.iter().enumerate() {
            let (c, f, _) = out.cop[p * n + k];
            if c.iter().all(|x| x.is_finite()) && k < s.len() {
                sum += c * f;
                fz += f;
            }
        }
        if fz > 0.0 {
            out.global_cop[k] = (sum / fz, fz);
        }
    }
    // Floor plates: the lowest assigned surfaces (within 0.1 m); the rest (a seat)
    // does not belong to the base of support.
    let floor_z = assignments
        .iter()
        .filter(|a| a.body.is_some())
        .map(|a| plates[a.plate].surface_z)
        .fold(f64::INFINITY, f64::min);
    let floor: Vec<&Assignment> = assignments
        .iter()
        .filter(|a| a.body.is_some() && plates[a.plate].surface_z <= floor_z + 0.1)
        .collect();
    let contacts = model.frames_of_kind(FrameKind::Contact);
    let free_root = matches!(model.bodies()[0].joint.kind, JointKind::Free);
    let mut data = Data::new(model);
    let mut ext: Vec<ExternalWrench> = Vec::with_capacity(assignments.len());
    let mut hull_pts: Vec<(f64, f64)> = Vec::new();
    for k in 0..n {
        let ok = [&v[k], &a[k]]
            .iter()
            .all(|x| x.iter().all(|y| y.is_finite()));
        if !ok {
            continue;
        }
        ext.clear();
        let mut loads_ok = true;
        for asg in assignments {
            let (Some(body), s) = (asg.body, &plates[asg.plate]) else {
                continue;
            };
            if k >= s.len() || !s.force[k].iter().all(|x| x.is_finite()) {
                loads_ok = false;
                continue;
            }
            // Applied at every frame (zero where the raw load was below the threshold,
            // see `contacts::zero_unloaded`), so the load fades out with the motion.
            ext.push(ExternalWrench {
                body,
                wrench_world: Force::new(s.force[k], s.moment_origin[k]),
            });
        }
        if !loads_ok {
            continue;
        }
        rnea(model, &mut data, &q[k], &v[k], &a[k], &ext);
        out.tau[k].copy_from(&data.tau);
        // COM also runs full forward kinematics, which the world-frame views need.
        let c = center_of_mass(model, &mut data, &q[k], &v[k], &a[k]);
        out.com[k] = [c, data.com_velocity_world, data.com_acceleration_world];
        for i in 0..nb {
            let fl = &data.f_joint_local[i];
            let r = data.world_m_body[i].rot;
            out.joint_lab[k * nb + i] = (r * fl.f, r * fl.n);
            out.joint_parent[k * nb + i] = joint_wrench_parent(&data, i);
            out.joint_child[k * nb + i] = (fl.f, fl.n);
            let b = &model.bodies()[i];
            let (vi, ai) = (&data.v_local[i], &data.a_local[i]);
            let vc = vi.point_velocity(&b.inertia.com);
            let ac = ai.point_velocity(&b.inertia.com) + vi.ang.cross(&vc);
            let x = data.world_m_body[i].act_point(&b.inertia.com);
            out.body_com[k * nb + i] = [x, r * vc, r * ac];
        }
        if free_root {
            out.residual[k] = out.joint_lab[k * nb];
        }
        // Feet COP and base of support.
        let (mut sum, mut fz) = (Vector3::zeros(), 0.0);
        hull_pts.clear();
        for asg in &floor {
            let (c, f, _) = out.cop[asg.plate * n + k];
            if !c.iter().all(|x| x.is_finite()) {
                continue;
            }
            sum += c * f;
            fz += f;
            let body = asg.body.expect("floor plates are assigned");
            for &cf in &contacts {
                if model.frames()[cf].body == body {
                    let x = frame_position_world(model, &data, cf);
                    hull_pts.push((x.x, x.y));
                }
            }
        }
        if fz > 0.0 {
            let c = sum / fz;
            out.feet_cop[k] = (c, signed_distance_to_hull(&mut hull_pts, (c.x, c.y)));
        }
    }
    out
}

/// Signed distance (m) from `p` to the boundary of the convex hull of `pts` (> 0
/// inside); NaN with fewer than 3 non-collinear points. Reorders `pts`.
pub fn signed_distance_to_hull(pts: &mut Vec<(f64, f64)>, p: (f64, f64)) -> f64 {
    // Andrew's monotone chain, counter-clockwise.
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup();
    if pts.len() < 3 {
        return f64::NAN;
    }
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64)> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64)>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    if hull.len() < 3 {
        return f64::NAN;
    }
    let mut inside = true;
    let mut dmin = f64::INFINITY;
    for i in 0..hull.len() {
        let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
        if cross(a, b, p) < 0.0 {
            inside = false;
        }
        let (ex, ey) = (b.0 - a.0, b.1 - a.1);
        let len2 = ex * ex + ey * ey;
        let t = (((p.0 - a.0) * ex + (p.1 - a.1) * ey) / len2).clamp(0.0, 1.0);
        let (dx, dy) = (a.0 + t * ex - p.0, a.1 + t * ey - p.1);
        dmin = dmin.min((dx * dx + dy * dy).sqrt());
    }
    if inside { dmin } else { -dmin }
}
