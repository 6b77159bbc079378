//! IK results as tidy tables.
//!
//! `kinematics`: one row per frame × joint × tangent DOF. `q` is the coordinate (for
//! spherical and free-joint rotations: the component of the rotation vector
//! `log R_J`, singularity-free), `qd`/`qdd` the tangent-space velocity and
//! acceleration (child-frame angular velocity for rotations; rad/s, rad/s², or m/s,
//! m/s²), `euler_seq`/`euler_deg` the joint's Cardan view in degrees (the k-th angle
//! of the sequence on the k-th rotational row). `marker_fit`: one row per frame ×
//! marker with the measured position the fit used (m; NaN in a gap) and the
//! model-minus-measured offset (m) and its norm (NaN where the marker was missing or
//! had weight 0, or the frame failed).

use nalgebra::{DVector, Vector3};

use super::TrialId;
use crate::kinematics::{IkStatus, IkTrajectory};
use crate::model::{JointKind, Model, quat_from_slice, quat_rotation};
use crate::spatial::{EulerSequence, so3};
use crate::table::{Column, Dict, Table};

/// Names of the tangent coordinates of a joint.
pub fn dof_names(kind: &JointKind) -> &'static [&'static str] {
    match kind {
        JointKind::Free => &["tx", "ty", "tz", "rx", "ry", "rz"],
        JointKind::Spherical => &["rx", "ry", "rz"],
        JointKind::Revolute { .. } => &["angle"],
        JointKind::Universal { .. } => &["angle1", "angle2"],
        JointKind::Planar => &["x", "y", "theta"],
        JointKind::Fixed => &[],
    }
}

/// Joint coordinates in the table's `q` convention and the Cardan view (deg, NaN for
/// translations) of joint `i` at configuration `q`.
fn joint_view(
    model: &Model,
    i: usize,
    q: &DVector<f64>,
    coords: &mut Vec<f64>,
    euler: &mut Vec<f64>,
) {
    let j = &model.bodies()[i].joint;
    let qj = &q.as_slice()[j.idx_q..j.idx_q + j.nq()];
    coords.clear();
    euler.clear();
    // Rotations straight from the stored quaternion: rotation vector `log q` and the
    // Cardan view of its matrix.
    let rot_view =
        |quat: &[f64], seq: EulerSequence, coords: &mut Vec<f64>, euler: &mut Vec<f64>| {
            coords.extend(so3::log3_quat(&quat_from_slice(quat)).iter());
            euler.extend(
                seq.decompose(&quat_rotation(quat))
                    .iter()
                    .map(|a| a.to_degrees()),
            );
        };
    match j.kind {
        JointKind::Free => {
            coords.extend(qj[0..3].iter());
            euler.extend([f64::NAN; 3]);
            rot_view(&qj[3..7], j.euler, coords, euler);
        }
        JointKind::Spherical => rot_view(&qj[0..4], j.euler, coords, euler),
        JointKind::Revolute { .. } | JointKind::Universal { .. } => {
            coords.extend(qj.iter());
            euler.extend(qj.iter().map(|a| a.to_degrees()));
        }
        JointKind::Planar => {
            coords.extend(qj.iter());
            euler.extend([f64::NAN, f64::NAN, qj[2].to_degrees()]);
        }
        JointKind::Fixed => {}
    }
}

pub(crate) fn id_columns(t: &mut Table, id: &TrialId, frames: &[i64], times: &[f64]) {
    let n = frames.len();
    t.push("subject", Column::Dict(Dict::repeat(&id.subject, n)))
        .push("trial", Column::Dict(Dict::repeat(&id.trial, n)))
        .push("condition", Column::Dict(Dict::repeat(&id.condition, n)))
        .push("frame", Column::I64(frames.to_vec()))
        .push("time_s", Column::F64(times.to_vec()));
}

/// The `kinematics` table. `time[k]` is frame k's time (s); `v`, `a` come from
/// [`crate::kinematics::tangent_derivatives`].
pub fn kinematics_table(
    model: &Model,
    id: &TrialId,
    traj: &IkTrajectory,
    v: &[DVector<f64>],
    a: &[DVector<f64>],
    time: &[f64],
) -> Table {
    let (
        mut frames,
        mut times,
        mut joints,
        mut dofs,
        mut qs,
        mut qds,
        mut qdds,
        mut seqs,
        mut eul,
        mut status,
    ) = {
        // One row per frame and tangent DOF: sized once, no regrowth.
        let rows = traj.q.len() * model.nv();
        (
            Vec::with_capacity(rows),
            Vec::with_capacity(rows),
            Dict::with_capacity(rows),
            Dict::with_capacity(rows),
            Vec::with_capacity(rows),
            Vec::with_capacity(rows),
            Vec::with_capacity(rows),
            Dict::with_capacity(rows),
            Vec::with_capacity(rows),
            Dict::with_capacity(rows),
        )
    };
    let (mut coords, mut euler) = (Vec::new(), Vec::new());
    for (k, q) in traj.q.iter().enumerate() {
        let status_name = match traj.reports[k].status {
            IkStatus::Converged => "converged",
            IkStatus::IterationLimit => "iterationlimit",
            IkStatus::LargeError => "largeerror",
            IkStatus::TooFewMarkers => "toofewmarkers",
        };
        let ok = matches!(
            traj.reports[k].status,
            IkStatus::Converged | IkStatus::IterationLimit
        );
        for (i, b) in model.bodies().iter().enumerate() {
            let j = &b.joint;
            joint_view(model, i, q, &mut coords, &mut euler);
            for (d, name) in dof_names(&j.kind).iter().enumerate() {
                frames.push(k as i64);
                times.push(time[k]);
                joints.push(&j.name);
                dofs.push(name);
                let nanif = |x: f64| if ok { x } else { f64::NAN };
                qs.push(nanif(coords[d]));
                qds.push(v[k][j.idx_v + d]);
                qdds.push(a[k][j.idx_v + d]);
                let rotational = euler[d].is_finite();
                seqs.push(match j.kind {
                    JointKind::Free | JointKind::Spherical if rotational => j.euler.name(),
                    _ => "",
                });
                eul.push(nanif(euler[d]));
                status.push(status_name);
            }
        }
    }
    let mut t = Table::new("kinematics");
    id_columns(&mut t, id, &frames, &times);
    t.push("joint", Column::Dict(joints))
        .push("dof", Column::Dict(dofs))
        .push("q", Column::F64(qs))
        .push("qd", Column::F64(qds))
        .push("qdd", Column::F64(qdds))
        .push("euler_seq", Column::Dict(seqs))
        .push("euler_deg", Column::F64(eul))
        .push("ik_status", Column::Dict(status));
    t
}

/// The `marker_fit` table: the measured marker position `x, y, z` (m, lab, as fitted:
/// after filtering) and the model-minus-measured offset `dx, dy, dz`, `error` (m).
pub fn marker_fit_table(
    model: &Model,
    id: &TrialId,
    traj: &IkTrajectory,
    marker_names: &[String],
    time: &[f64],
) -> Table {
    let m = traj.n_markers;
    let n = traj.reports.len();
    let rows = n * m;
    let (mut frames, mut times) = (Vec::with_capacity(rows), Vec::with_capacity(rows));
    let (mut names, mut bodies) = (Dict::with_capacity(rows), Dict::with_capacity(rows));
    let col = || Vec::with_capacity(rows);
    let (mut x, mut y, mut z) = (col(), col(), col());
    let (mut dx, mut dy, mut dz, mut err) = (col(), col(), col(), col());
    let body_of: Vec<&str> = marker_names
        .iter()
        .map(|name| {
            let f = model
                .frame_index(name)
                .expect("IK markers are model frames");
            model.bodies()[model.frames()[f].body].name.as_str()
        })
        .collect();
    for k in 0..n {
        for (i, name) in marker_names.iter().enumerate() {
            let e: Vector3<f64> = traj.residuals[k * m + i];
            let p: Vector3<f64> = traj.measured[k * m + i];
            frames.push(k as i64);
            times.push(time[k]);
            names.push(name);
            bodies.push(body_of[i]);
            x.push(p.x);
            y.push(p.y);
            z.push(p.z);
            dx.push(e.x);
            dy.push(e.y);
            dz.push(e.z);
            err.push(e.norm());
        }
    }
    let mut t = Table::new("marker_fit");
    id_columns(&mut t, id, &frames, &times);
    t.push("marker", Column::Dict(names))
        .push("body", Column::Dict(bodies))
        .push("x", Column::F64(x))
        .push("y", Column::F64(y))
        .push("z", Column::F64(z))
        .push("dx", Column::F64(dx))
        .push("dy", Column::F64(dy))
        .push("dz", Column::F64(dz))
        .push("error", Column::F64(err));
    t
}

/// OpenSim coordinate columns: root translations (m) and every joint's Cardan angles
/// (deg), named `<joint>_<axis>`; one row per frame (NaN on failed frames).
pub fn mot_columns(model: &Model, traj: &IkTrajectory) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut labels = Vec::new();
    for b in model.bodies() {
        let j = &b.joint;
        let ax = j.euler.axes().map(|a| ["x", "y", "z"][a]);
        match j.kind {
            JointKind::Free => {
                labels.extend(["tx", "ty", "tz"].iter().map(|t| format!("{}_{t}", j.name)));
                labels.extend(ax.iter().map(|t| format!("{}_r{t}", j.name)));
            }
            JointKind::Spherical => labels.extend(ax.iter().map(|t| format!("{}_r{t}", j.name))),
            _ => labels.extend(dof_names(&j.kind).iter().map(|t| format!("{}_{t}", j.name))),
        }
    }
    let (mut coords, mut euler) = (Vec::new(), Vec::new());
    let rows = traj
        .q
        .iter()
        .enumerate()
        .map(|(k, q)| {
            let ok = matches!(
                traj.reports[k].status,
                IkStatus::Converged | IkStatus::IterationLimit
            );
            let mut row = Vec::with_capacity(labels.len());
            for i in 0..model.nbodies() {
                joint_view(model, i, q, &mut coords, &mut euler);
                for d in 0..coords.len() {
                    let x = if euler[d].is_finite() {
                        euler[d]
                    } else {
                        coords[d]
                    };
                    row.push(if ok { x } else { f64::NAN });
                }
            }
            row
        })
        .collect();
    (labels, rows)
}
