//! Dynamics results as tidy tables: `joint_loads`, `joint_moments` (clinical frames
//! and signs), `joint_angles` (clinical Cardan angles), `com`, `cop`, `residuals` (DESIGN.md §6), and OpenSim `.sto` columns of the joint moments.

use super::TrialId;
use super::dynamics::TrialDynamics;
use super::ik::id_columns;
use crate::model::Model;
use crate::table::{Column, Dict, Table};

/// `joint_loads`: one row per frame × joint × axes (`lab`, `parent`, `child`), the
/// parent-on-child wrench about the joint centre (N, N·m). The root joint's rows are
/// the world on the root, i.e. the residual.
pub fn joint_loads_table(model: &Model, id: &TrialId, d: &TrialDynamics, time: &[f64]) -> Table {
    let nb = model.nbodies();
    let rows = d.n_frames * nb * 3;
    let (mut frames, mut times) = (Vec::with_capacity(rows), Vec::with_capacity(rows));
    let (mut joints, mut bodies, mut axes) = (
        Dict::with_capacity(rows),
        Dict::with_capacity(rows),
        Dict::with_capacity(rows),
    );
    let mut c: [Vec<f64>; 6] = std::array::from_fn(|_| Vec::with_capacity(rows));
    for k in 0..d.n_frames {
        for (i, b) in model.bodies().iter().enumerate() {
            for (name, w) in [
                ("lab", &d.joint_lab),
                ("parent", &d.joint_parent),
                ("child", &d.joint_child),
            ] {
                let (f, n) = w[k * nb + i];
                frames.push(k as i64);
                times.push(time[k]);
                joints.push(&b.joint.name);
                bodies.push(&b.name);
                axes.push(name);
                for a in 0..3 {
                    c[a].push(f[a]);
                    c[3 + a].push(n[a]);
                }
            }
        }
    }
    let mut t = Table::new("joint_loads");
    id_columns(&mut t, id, &frames, &times);
    t.push("joint", Column::Dict(joints))
        .push("child", Column::Dict(bodies))
        .push("expressed_in", Column::Dict(axes));
    for (name, col) in ["fx", "fy", "fz", "mx", "my", "mz"].iter().zip(c) {
        t.push(name, Column::F64(col));
    }
    t
}

/// `com`: whole-body (`body = whole`) and segment centres of mass with velocity and
/// acceleration (lab, m, m/s, m/s²).
pub fn com_table(model: &Model, id: &TrialId, d: &TrialDynamics, time: &[f64]) -> Table {
    let nb = model.nbodies();
    let rows = d.n_frames * (nb + 1);
    let (mut frames, mut times, mut names) = (
        Vec::with_capacity(rows),
        Vec::with_capacity(rows),
        Dict::with_capacity(rows),
    );
    let mut c: [Vec<f64>; 9] = std::array::from_fn(|_| Vec::with_capacity(rows));
    let mut push = |k: usize, name: &str, x: &[nalgebra::Vector3<f64>; 3]| {
        frames.push(k as i64);
        times.push(time[k]);
        names.push(name);
        for (j, v) in x.iter().enumerate() {
            for a in 0..3 {
                c[3 * j + a].push(v[a]);
            }
        }
    };
    for k in 0..d.n_frames {
        push(k, "whole", &d.com[k]);
        for (i, b) in model.bodies().iter().enumerate() {
            push(k, &b.name, &d.body_com[k * nb + i]);
        }
    }
    let mut t = Table::new("com");
    id_columns(&mut t, id, &frames, &times);
    t.push("body", Column::Dict(names));
    for (name, col) in ["x", "y", "z", "vx", "vy", "vz", "ax", "ay", "az"]
        .iter()
        .zip(c)
    {
        t.push(name, Column::F64(col));
    }
    t
}

/// `cop`: per plate, `global` (all loaded plates, seed 001 eq. 3) and `feet` (floor
/// plates only, with `bos_distance` = signed distance to the base-of-support edge,
/// positive inside). m, N, N·m; NaN when unloaded. `fz` is the filtered vertical force the
/// dynamics used; `fz_raw` (plates only, from `raw_fz[plate][frame]`) the force before
/// the unloaded-frame zeroing and the low-pass, for event timing.
pub fn cop_table(
    id: &TrialId,
    plate_names: &[String],
    raw_fz: &[Vec<f64>],
    d: &TrialDynamics,
    time: &[f64],
) -> Table {
    let n = d.n_frames;
    let (mut frames, mut times, mut names) = (vec![], vec![], Dict::default());
    let mut c: [Vec<f64>; 7] = Default::default();
    let nan = f64::NAN;
    for k in 0..n {
        let mut push =
            |name: &str, p: nalgebra::Vector3<f64>, fz: f64, raw: f64, free: f64, bos: f64| {
                frames.push(k as i64);
                times.push(time[k]);
                names.push(name);
                for (j, v) in [p.x, p.y, p.z, fz, raw, free, bos].into_iter().enumerate() {
                    c[j].push(v);
                }
            };
        for (p, name) in plate_names.iter().enumerate() {
            let (x, fz, free) = d.cop[p * n + k];
            let raw = raw_fz.get(p).and_then(|v| v.get(k)).copied().unwrap_or(nan);
            push(name, x, fz, raw, free, nan);
        }
        let (g, fz) = d.global_cop[k];
        push("global", g, fz, nan, nan, nan);
        let (f, bos) = d.feet_cop[k];
        push("feet", f, nan, nan, nan, bos);
    }
    let mut t = Table::new("cop");
    id_columns(&mut t, id, &frames, &times);
    t.push("plate", Column::Dict(names));
    for (name, col) in ["x", "y", "z", "fz", "fz_raw", "free_moment", "bos_distance"]
        .iter()
        .zip(c)
    {
        t.push(name, Column::F64(col));
    }
    t
}

/// `residuals`: the root residual wrench (lab axes, about the root joint centre) in
/// N and N·m, its magnitudes, and normalised as %BW and %BW·height.
pub fn residuals_table(id: &TrialId, d: &TrialDynamics, time: &[f64]) -> Table {
    let n = d.n_frames;
    let frames: Vec<i64> = (0..n as i64).collect();
    let bw = d.body_weight_n;
    let bwh = bw * d.height_m;
    let mut c: [Vec<f64>; 14] = Default::default();
    for (f, m) in &d.residual {
        for a in 0..3 {
            c[a].push(f[a]);
            c[3 + a].push(m[a]);
            c[8 + a].push(100.0 * f[a] / bw);
            c[11 + a].push(100.0 * m[a] / bwh);
        }
        c[6].push(f.norm());
        c[7].push(m.norm());
    }
    let mut t = Table::new("residuals");
    id_columns(&mut t, id, &frames, &time[..n]);
    let names = [
        "fx",
        "fy",
        "fz",
        "mx",
        "my",
        "mz",
        "f_norm",
        "m_norm",
        "fx_pct_bw",
        "fy_pct_bw",
        "fz_pct_bw",
        "mx_pct_bwh",
        "my_pct_bwh",
        "mz_pct_bwh",
    ];
    for (name, col) in names.iter().zip(c) {
        t.push(name, Column::F64(col));
    }
    t
}

/// OpenSim `.sto` columns of the joint loads in parent axes: `<joint>_force_[xyz]`
/// (N) and `<joint>_moment_[xyz]` (N·m), one row per frame.
pub fn loads_sto_columns(model: &Model, d: &TrialDynamics) -> (Vec<String>, Vec<Vec<f64>>) {
    let nb = model.nbodies();
    let mut labels = Vec::new();
    for b in model.bodies() {
        for kind in ["force", "moment"] {
            for ax in ["x", "y", "z"] {
                labels.push(format!("{}_{kind}_{ax}", b.joint.name));
            }
        }
    }
    let rows = (0..d.n_frames)
        .map(|k| {
            let mut row = Vec::with_capacity(labels.len());
            for i in 0..nb {
                let (f, m) = d.joint_parent[k * nb + i];
                row.extend(f.iter());
                row.extend(m.iter());
            }
            row
        })
        .collect();
    (labels, rows)
}

/// Clinical sign of a leg joint from its name: `(side, knee)` for `hip_*`, `knee_*`,
/// `ankle_*` with a `_l` / `_r` suffix; `None` for other joints.
fn leg_joint(name: &str) -> Option<(&'static str, bool)> {
    let side = if name.ends_with("_l") {
        "left"
    } else if name.ends_with("_r") {
        "right"
    } else {
        return None;
    };
    let kind = name.rsplit_once('_')?.0;
    match kind {
        "hip" | "ankle" => Some((side, false)),
        "knee" => Some((side, true)),
        _ => None,
    }
}

/// `joint_moments`: the hip, knee and ankle moments (parent on child, N·m) in the
/// frames gait labs compare — `distal` (child axes, Plug-in Gait's), `proximal`
/// (parent axes), `jcs` (Grood & Suntay joint coordinate system: the parent's
/// medio-lateral axis e1, the child's long axis e3 and the floating axis
/// e2 = e3 × e1 / |e3 × e1|; components are the projections M·eᵢ) and `lab` — with
/// the raw components `mx, my, mz` on that basis (for `jcs`: on e2, e1, e3, so that
/// `my` is about the flexion axis as in the other frames) and the clinical columns: `sagittal_nm` extensor (hip, knee) / plantarflexor (ankle)
/// positive, `frontal_nm` abductor (ankle: evertor) positive, `transverse_nm` internal
/// rotator positive. The signs assume biodyn's segment axes (x anterior, y left,
/// z proximal in the reference pose, both sides), as `sts13`, `sts13pig` and `cgm` have;
/// `lab` rows are clinical only for a subject facing the lab's +x. `q` is the IK
/// trajectory the dynamics used.
pub fn joint_moments_table(
    model: &Model,
    id: &TrialId,
    d: &TrialDynamics,
    q: &[nalgebra::DVector<f64>],
    time: &[f64],
) -> Table {
    use nalgebra::Vector3;
    let nb = model.nbodies();
    let legs: Vec<(usize, &'static str, bool)> = model
        .bodies()
        .iter()
        .enumerate()
        .filter(|(_, b)| b.parent.is_some())
        .filter_map(|(i, b)| leg_joint(&b.joint.name).map(|(s, k)| (i, s, k)))
        .collect();
    let rows = d.n_frames * legs.len() * 4;
    let (mut frames, mut times) = (Vec::with_capacity(rows), Vec::with_capacity(rows));
    let (mut joints, mut sides, mut axes) = (
        Dict::with_capacity(rows),
        Dict::with_capacity(rows),
        Dict::with_capacity(rows),
    );
    let mut c: [Vec<f64>; 6] = std::array::from_fn(|_| Vec::with_capacity(rows));
    let mut data = crate::model::Data::new(model);
    for k in 0..d.n_frames.min(q.len()) {
        crate::kinematics::forward_kinematics(model, &mut data, &q[k]);
        for &(i, side, knee) in &legs {
            let b = &model.bodies()[i];
            let parent = b.parent.expect("filtered");
            let (rp, rc) = (data.world_m_body[parent].rot, data.world_m_body[i].rot);
            let m_lab = d.joint_lab[k * nb + i].1;
            let e1 = rp.column(1).into_owned();
            let e3 = rc.column(2).into_owned();
            let e2 = e3.cross(&e1);
            let e2 = if e2.norm() > 1e-9 {
                e2.normalize()
            } else {
                Vector3::repeat(f64::NAN)
            };
            let jcs = Vector3::new(m_lab.dot(&e2), m_lab.dot(&e1), m_lab.dot(&e3));
            let s = if side == "left" { 1.0 } else { -1.0 };
            for (name, m) in [
                ("distal", d.joint_child[k * nb + i].1),
                ("proximal", d.joint_parent[k * nb + i].1),
                ("jcs", jcs),
                ("lab", m_lab),
            ] {
                frames.push(k as i64);
                times.push(time[k]);
                joints.push(&b.joint.name);
                sides.push(side);
                axes.push(name);
                for a in 0..3 {
                    c[a].push(m[a]);
                }
                c[3].push(if knee { -m.y } else { m.y });
                c[4].push(s * m.x);
                c[5].push(-s * m.z);
            }
        }
    }
    let mut t = Table::new("joint_moments");
    id_columns(&mut t, id, &frames, &times);
    t.push("joint", Column::Dict(joints))
        .push("side", Column::Dict(sides))
        .push("expressed_in", Column::Dict(axes));
    for (name, col) in [
        "mx",
        "my",
        "mz",
        "sagittal_nm",
        "frontal_nm",
        "transverse_nm",
    ]
    .iter()
    .zip(c)
    {
        t.push(name, Column::F64(col));
    }
    t
}

/// `joint_angles`: clinical hip, knee and ankle angles (deg) — the YXZ Cardan
/// decomposition `Ry(a) Rx(b) Rz(c)` of the child's axes relative to the parent's, with
/// Plug-in Gait's signs: `flexion_deg` hip and knee flexion, ankle dorsiflexion
/// positive; `adduction_deg` adduction positive; `internal_rotation_deg` internal
/// rotation positive. Same axis assumption as [`joint_moments_table`].
pub fn joint_angles_table(
    model: &Model,
    id: &TrialId,
    q: &[nalgebra::DVector<f64>],
    time: &[f64],
) -> Table {
    let legs: Vec<(usize, &'static str, bool)> = model
        .bodies()
        .iter()
        .enumerate()
        .filter(|(_, b)| b.parent.is_some())
        .filter_map(|(i, b)| leg_joint(&b.joint.name).map(|(s, k)| (i, s, k)))
        .collect();
    let n = q.len().min(time.len());
    let rows = n * legs.len();
    let (mut frames, mut times) = (Vec::with_capacity(rows), Vec::with_capacity(rows));
    let (mut joints, mut sides) = (Dict::with_capacity(rows), Dict::with_capacity(rows));
    let mut c: [Vec<f64>; 3] = std::array::from_fn(|_| Vec::with_capacity(rows));
    let mut data = crate::model::Data::new(model);
    for k in 0..n {
        crate::kinematics::forward_kinematics(model, &mut data, &q[k]);
        for &(i, side, knee) in &legs {
            let b = &model.bodies()[i];
            let parent = b.parent.expect("filtered");
            let r = data.world_m_body[parent].rot.transpose() * data.world_m_body[i].rot;
            // Cardan YXZ (flexion, adduction, rotation), as Plug-in Gait.
            let [a, bb, cc] = crate::spatial::EulerSequence::YXZ.decompose(&r);
            let s = if side == "left" { 1.0 } else { -1.0 };
            frames.push(k as i64);
            times.push(time[k]);
            joints.push(&b.joint.name);
            sides.push(side);
            c[0].push((if knee { a } else { -a }).to_degrees());
            c[1].push((-s * bb).to_degrees());
            c[2].push((-s * cc).to_degrees());
        }
    }
    let mut t = Table::new("joint_angles");
    id_columns(&mut t, id, &frames, &times);
    t.push("joint", Column::Dict(joints))
        .push("side", Column::Dict(sides));
    for (name, col) in ["flexion_deg", "adduction_deg", "internal_rotation_deg"]
        .iter()
        .zip(c)
    {
        t.push(name, Column::F64(col));
    }
    t
}
