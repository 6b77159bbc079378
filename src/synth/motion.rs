//! Sagittal sit-to-stand kinematics of `sts13` with the feet planted.
//!
//! Conventions (lab = world): +x forward, +y left, +z up. Every segment angle `φ` is
//! an absolute rotation about the lab +y axis of the segment frame; in the reference
//! (neutral) pose every segment frame is parallel to the lab, so `φ > 0` tilts a
//! segment's +z axis towards +x. Segments that hang below their joint (thigh, shank,
//! upper arm, forearm) point along their −z axis, so their distal end moves
//! *forward* for `φ < 0`: a seated thigh is at `φ ≈ −90°`, hip flexion is a negative
//! rotation about y, knee flexion a positive one (knee angle `κ = φ_s − φ_t`).
//!
//! The feet are flat and fixed (foot frames parallel to the lab, ankles at
//! `(x_a, ±w, h)`, soles at z = 0). The shank and thigh angles fix the hip centres:
//!
//! `K = A + l_s (sin φ_s, 0, cos φ_s)`, `H = K + l_t (sin φ_t, 0, cos φ_t)`,
//!
//! and the pelvis origin (mid-hip) is `P = H − (0, w, 0)`. Three angles are solved
//! rather than prescribed, from identities differentiated twice for exact rates and
//! accelerations:
//!
//! * the shank angle, so that the hip centre moves forward along a prescribed path
//!   `h(t) = H_x − x_a` while the knee follows its prescribed angle `κ(t)`:
//!   `F(φ_s, κ) = l_s sin φ_s + l_t sin(φ_s − κ) = h` (well conditioned in every
//!   posture, `∂F/∂φ_s = l_s cos φ_s + l_t cos φ_t > 0`); the thigh is `φ_s − κ`;
//! * the trunk angle, so that the whole-body centre of mass follows a prescribed
//!   horizontal path (see [`crate::synth::planar`]) — this is what keeps the centre of
//!   pressure inside the feet.
//!
//! Joint rotations are the differences of adjacent absolute angles, so every joint
//! turns about y and its tangent velocity and acceleration are `(0, Δφ̇, 0)`,
//! `(0, Δφ̈, 0)` exactly. The free root gets the body-frame velocity `[Rᵀ Ṗ; ω]` and
//! acceleration `[Rᵀ P̈ − ω × Rᵀ Ṗ; ω̇]` (the time derivative of the body-frame
//! velocity components, the convention of `Model::integrate`).

use std::f64::consts::{FRAC_PI_3, FRAC_PI_6, PI};

use nalgebra::{DVector, Vector3};

use super::SynthError;
use super::planar::{Angle, AngleStates, PlanarCom};
use super::profile::Profile;
use crate::model::{FrameKind, JointKind, Model};

/// Prescribed profiles of one sit-to-stand: absolute sagittal angles (rad, about lab
/// +y), relative joint angles (rad) and paths (m).
#[derive(Debug, Clone, PartialEq)]
pub struct SagittalProfiles {
    /// Pelvis.
    pub pelvis: Profile,
    /// Head relative to the trunk (c7 joint; < 0: head more upright than the trunk).
    pub head: Profile,
    /// Hip centre x ahead of the ankle centre (m), both sides.
    pub hip_x: Profile,
    /// Knee angle `κ = φ_shank − φ_thigh` (rad, > 0 flexed), both sides, from
    /// `knee_from_s` on.
    pub knee: Profile,
    /// Until this time (s) the hips stay at `seated_hip_z` and the knee angle follows
    /// from the hip's forward path (the thighs rest on the seat).
    pub knee_from_s: f64,
    /// Hip centre height above the ankle centre while seated (m).
    pub seated_hip_z: f64,
    /// Shoulder joint angle relative to the trunk (both sides; negative = arm forward).
    pub shoulder: Profile,
    /// Elbow joint angle relative to the upper arm (negative = forearm forward).
    pub elbow: Profile,
    /// Whole-body centre of mass, lab x (m); the trunk angle is solved to follow it.
    pub com_x: Profile,
}

/// Trunk angles the solver searches (rad): −30° to 85°.
pub const TRUNK_RANGE: (f64, f64) = (-FRAC_PI_6, 85.0 * PI / 180.0);
/// Shank angles the leg solver searches (rad): −30° to 60°.
pub const SHANK_RANGE: (f64, f64) = (-FRAC_PI_6, FRAC_PI_3);

/// Shank and thigh angle states (rad, rad/s, rad/s²) that put the hip centre at `h`
/// (forward, up from the ankle; with rates `hd` and accelerations `hdd`) with the knee
/// flexed forward — the closed-form two-link inverse kinematics with
/// `φ̇ = J⁻¹ ḣ`, `φ̈ = J⁻¹ (ḧ − J̇ φ̇)`. `None` when the hip is out of reach.
pub fn two_link(
    legs: &LegGeometry,
    h: [f64; 2],
    hd: [f64; 2],
    hdd: [f64; 2],
) -> Option<([f64; 3], [f64; 3])> {
    let (ls, lt) = (legs.shank, legs.thigh);
    let [hx, hz] = h;
    let d2 = hx * hx + hz * hz;
    let d = d2.sqrt();
    let cos_knee = (d2 - ls * ls - lt * lt) / (2.0 * ls * lt);
    if !(cos_knee < 1.0 && cos_knee > -1.0) {
        return None;
    }
    // Shank ahead of the ankle-to-hip line by the triangle's angle at the ankle.
    let beta = ((ls * ls + d2 - lt * lt) / (2.0 * ls * d))
        .clamp(-1.0, 1.0)
        .acos();
    let ps = hx.atan2(hz) + beta;
    let pt = (hx - ls * ps.sin()).atan2(hz - ls * ps.cos());
    let (ss, cs) = ps.sin_cos();
    let (st, ct) = pt.sin_cos();
    // J = [[ls cs, lt ct], [−ls ss, −lt st]], det = ls lt sin(φ_s − φ_t).
    let det = ls * lt * (ps - pt).sin();
    let solve = |bx: f64, bz: f64| {
        (
            (-lt * st * bx - lt * ct * bz) / det,
            (ls * ss * bx + ls * cs * bz) / det,
        )
    };
    let (psd, ptd) = solve(hd[0], hd[1]);
    let rx = hdd[0] + ls * ss * psd * psd + lt * st * ptd * ptd;
    let rz = hdd[1] + ls * cs * psd * psd + lt * ct * ptd * ptd;
    let (psdd, ptdd) = solve(rx, rz);
    Some(([ps, psd, psdd], [pt, ptd, ptdd]))
}

/// Leg geometry read from the model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegGeometry {
    /// Half the distance between the hip centres, = ankle y (m).
    pub hip_half_width: f64,
    /// Hip-to-knee length (m).
    pub thigh: f64,
    /// Knee-to-ankle length (m).
    pub shank: f64,
    /// Ankle height above the sole contact points (m).
    pub ankle_height: f64,
    /// Rearmost foot contact point (heel), x relative to the ankle (m).
    pub heel_x: f64,
    /// Heel-to-toe length of the foot contact points (m).
    pub foot_length: f64,
}

/// Velocity/configuration offsets of the joints the generator drives.
#[derive(Debug, Clone, Copy)]
struct Idx {
    root: (usize, usize),
    sacrum: (usize, usize),
    c7: (usize, usize),
    hip: [(usize, usize); 2],
    knee: [(usize, usize); 2],
    ankle: [(usize, usize); 2],
    shoulder: [(usize, usize); 2],
    elbow: [(usize, usize); 2],
}

/// The kinematics of one synthetic sit-to-stand: `state(t)` gives `q, v, a` exactly.
#[derive(Debug, Clone)]
pub struct StsMotion {
    /// Angle profiles.
    pub profiles: SagittalProfiles,
    /// Leg geometry of the model.
    pub legs: LegGeometry,
    /// Ankle x position in the lab (m).
    pub ankle_x: f64,
    /// Whole-body COM x as a function of the segment angles.
    pub planar: PlanarCom,
    idx: Idx,
    nq: usize,
    nv: usize,
}

fn model_err(what: impl Into<String>) -> SynthError {
    SynthError::Model { what: what.into() }
}

/// Read the leg geometry of an `sts13`-like model and check it is the symmetric,
/// sagittally aligned tree the generator assumes.
pub fn leg_geometry(model: &Model) -> Result<LegGeometry, SynthError> {
    let body = |n: &str| {
        model
            .body_index(n)
            .ok_or_else(|| model_err(format!("model '{}' has no body '{n}'", model.name())))
    };
    let off = |n: &str| -> Result<Vector3<f64>, SynthError> {
        let b = &model.bodies()[body(n)?];
        if b.joint.placement.rot != nalgebra::Matrix3::identity() {
            return Err(model_err(format!(
                "joint of '{n}' is rotated in its parent"
            )));
        }
        Ok(b.joint.placement.trans)
    };
    let tol = 1e-12;
    let (hl, hr) = (off("thigh_l")?, off("thigh_r")?);
    let (kl, kr) = (off("shank_l")?, off("shank_r")?);
    let (al, ar) = (off("foot_l")?, off("foot_r")?);
    let w = hl.y;
    let sym = (hl + hr).norm() < tol && hl.x.abs() < tol && hl.z.abs() < tol && w > 0.0;
    let lt = -kl.z;
    let ls = -al.z;
    let straight = [kl, kr, al, ar]
        .iter()
        .all(|p| p.x.abs() < tol && p.y.abs() < tol)
        && (kl - kr).norm() < tol
        && (al - ar).norm() < tol
        && lt > 0.0
        && ls > 0.0;
    if !(sym && straight) {
        return Err(model_err(format!(
            "model '{}': hips must sit at (0, ±w, 0) of the pelvis and knees/ankles straight below (0, 0, −l)",
            model.name()
        )));
    }
    // Sole depth: the foot contact points must lie in one plane below the ankle.
    let mut depth = None;
    let (mut xmin, mut xmax) = (f64::INFINITY, f64::NEG_INFINITY);
    for f in model.frames() {
        if f.kind == FrameKind::Contact && (f.body == body("foot_l")? || f.body == body("foot_r")?)
        {
            let z = -f.placement.trans.z;
            xmin = xmin.min(f.placement.trans.x);
            xmax = xmax.max(f.placement.trans.x);
            match depth {
                None => depth = Some(z),
                Some(d) if (d - z).abs() > tol => {
                    return Err(model_err("foot contact points are not in one plane"));
                }
                _ => {}
            }
        }
    }
    let ankle_height = depth
        .filter(|d| *d > 0.0)
        .ok_or_else(|| model_err("the feet need contact frames below the ankle"))?;
    let root = &model.bodies()[0].joint;
    if model.bodies()[0].name != "pelvis"
        || root.kind != JointKind::Free
        || root.placement != crate::spatial::Transform::IDENTITY
    {
        return Err(model_err(
            "the root must be the pelvis on a free joint placed at the lab origin",
        ));
    }
    Ok(LegGeometry {
        hip_half_width: w,
        thigh: lt,
        shank: ls,
        ankle_height,
        heel_x: xmin,
        foot_length: xmax - xmin,
    })
}

impl StsMotion {
    /// Kinematics of `model` (an `sts13`) following `profiles`, ankles at `ankle_x`.
    pub fn new(
        model: &Model,
        profiles: SagittalProfiles,
        ankle_x: f64,
    ) -> Result<Self, SynthError> {
        let legs = leg_geometry(model)?;
        let planar = PlanarCom::new(model, ankle_x, legs.thigh, legs.shank)?;
        let j = |name: &str| -> Result<(usize, usize), SynthError> {
            let i = model.joint_index(name).ok_or_else(|| {
                model_err(format!("model '{}' has no joint '{name}'", model.name()))
            })?;
            let jt = &model.bodies()[i].joint;
            let want = if i == 0 {
                JointKind::Free
            } else {
                JointKind::Spherical
            };
            if jt.kind != want {
                return Err(model_err(format!("joint '{name}' must be {}", want.name())));
            }
            Ok((jt.idx_q, jt.idx_v))
        };
        let pair =
            |a: &str, b: &str| -> Result<[(usize, usize); 2], SynthError> { Ok([j(a)?, j(b)?]) };
        let idx = Idx {
            root: j(&model.bodies()[0].joint.name)?,
            sacrum: j("sacrum")?,
            c7: j("c7")?,
            hip: pair("hip_l", "hip_r")?,
            knee: pair("knee_l", "knee_r")?,
            ankle: pair("ankle_l", "ankle_r")?,
            shoulder: pair("shoulder_l", "shoulder_r")?,
            elbow: pair("elbow_l", "elbow_r")?,
        };
        if model.nbodies() != 13 {
            return Err(model_err("the generator drives the 13 bodies of sts13"));
        }
        Ok(StsMotion {
            profiles,
            legs,
            ankle_x,
            planar,
            idx,
            nq: model.nq(),
            nv: model.nv(),
        })
    }

    /// Shank and thigh angle states `[φ, φ̇, φ̈]` at `t`: the hip on its forward path
    /// at seat height (before `knee_from_s`) or with the knee at its prescribed angle
    /// (after), or `None` when the legs cannot reach.
    pub fn legs(&self, t: f64) -> Option<([f64; 3], [f64; 3])> {
        let (ls, lt) = (self.legs.shank, self.legs.thigh);
        let [h, hd, hdd] = self.profiles.hip_x.eval(t);
        if t < self.profiles.knee_from_s {
            let z = self.profiles.seated_hip_z;
            return two_link(&self.legs, [h, z], [hd, 0.0], [hdd, 0.0]);
        }
        let [k, kd, kdd] = self.profiles.knee.eval(t);
        let phi = solve_increasing(
            |p| ls * p.sin() + lt * (p - k).sin() - h,
            |p| ls * p.cos() + lt * (p - k).cos(),
            SHANK_RANGE.0,
            SHANK_RANGE.1,
        )?;
        // F(φ, κ) = l_s sin φ + l_t sin(φ − κ) = h, differentiated twice.
        let (st, ct) = (phi - k).sin_cos();
        let (ss, cs) = phi.sin_cos();
        let f_p = ls * cs + lt * ct;
        let f_k = -lt * ct;
        let f_pp = -ls * ss - lt * st;
        let f_pk = lt * st;
        let f_kk = -lt * st;
        let pd = (hd - f_k * kd) / f_p;
        let pdd = (hdd - f_pp * pd * pd - 2.0 * f_pk * pd * kd - f_kk * kd * kd - f_k * kdd) / f_p;
        Some(([phi, pd, pdd], [phi - k, pd - kd, pdd - kdd]))
    }

    /// States of the angles the centre of mass depends on (legs solved), in
    /// [`Angle`] order.
    pub fn angle_states(&self, t: f64) -> Option<AngleStates> {
        let (shank, thigh) = self.legs(t)?;
        let p = &self.profiles;
        let mut s = [[0.0; 3]; 6];
        s[Angle::Shank as usize] = shank;
        s[Angle::Thigh as usize] = thigh;
        s[Angle::Pelvis as usize] = p.pelvis.eval(t);
        s[Angle::HeadRel as usize] = p.head.eval(t);
        s[Angle::Shoulder as usize] = p.shoulder.eval(t);
        s[Angle::Elbow as usize] = p.elbow.eval(t);
        Some(s)
    }

    /// Trunk angle, rate and acceleration (rad, rad/s, rad/s²) at `t` that put the
    /// centre of mass on its path, or `None` when no trunk angle in [`TRUNK_RANGE`]
    /// reaches it.
    pub fn trunk(&self, t: f64) -> Option<[f64; 3]> {
        let s = self.angle_states(t)?;
        self.trunk_for(t, &s)
    }

    fn trunk_for(&self, t: f64, s: &AngleStates) -> Option<[f64; 3]> {
        let [x, xd, xdd] = self.profiles.com_x.eval(t);
        let pl = &self.planar;
        let phi = solve_increasing(
            |p| pl.partials(p, s).g - x,
            |p| pl.partials(p, s).g_phi,
            TRUNK_RANGE.0,
            TRUNK_RANGE.1,
        )?;
        let g = pl.partials(phi, s);
        let phid = (xd - g.g_t) / g.g_phi;
        let phidd = (xdd - g.g_phiphi * phid * phid - 2.0 * g.g_phit * phid - g.g_tt) / g.g_phi;
        Some([phi, phid, phidd])
    }

    /// Configuration `q` (nq), velocity `v` and acceleration `a` (nv) at time `t` (s).
    pub fn state(
        &self,
        t: f64,
        q: &mut DVector<f64>,
        v: &mut DVector<f64>,
        a: &mut DVector<f64>,
    ) -> Result<(), SynthError> {
        assert_eq!((q.len(), v.len(), a.len()), (self.nq, self.nv, self.nv));
        let p = &self.profiles;
        let s = self.angle_states(t).ok_or_else(|| SynthError::Infeasible {
            time_s: t,
            what: format!(
                "no shank angle between {:.0}° and {:.0}° puts the hip {:.3} m ahead of the ankle with the knee at {:.1}°",
                SHANK_RANGE.0.to_degrees(),
                SHANK_RANGE.1.to_degrees(),
                p.hip_x.eval(t)[0],
                p.knee.eval(t)[0].to_degrees()
            ),
        })?;
        let tr = self.trunk_for(t, &s).ok_or_else(|| SynthError::Infeasible {
            time_s: t,
            what: format!(
                "no trunk angle between {:.0}° and {:.0}° puts the centre of mass at x = {:.3} m",
                TRUNK_RANGE.0.to_degrees(),
                TRUNK_RANGE.1.to_degrees(),
                p.com_x.eval(t)[0]
            ),
        })?;
        let [pe, pe_d, pe_dd] = s[Angle::Pelvis as usize];
        let hd = s[Angle::HeadRel as usize];
        let th = s[Angle::Thigh as usize];
        let sk = s[Angle::Shank as usize];
        let sh = s[Angle::Shoulder as usize];
        let el = s[Angle::Elbow as usize];
        q.fill(0.0);
        v.fill(0.0);
        a.fill(0.0);
        // Root: mid-hip position from the leg chain.
        let l = &self.legs;
        let x = self.ankle_x + l.shank * sk[0].sin() + l.thigh * th[0].sin();
        let z = l.ankle_height + l.shank * sk[0].cos() + l.thigh * th[0].cos();
        let seg_d = |len: f64, s: &[f64; 3]| {
            let (sn, c) = s[0].sin_cos();
            (
                Vector3::new(c * s[1], 0.0, -sn * s[1]) * len,
                Vector3::new(
                    c * s[2] - sn * s[1] * s[1],
                    0.0,
                    -sn * s[2] - c * s[1] * s[1],
                ) * len,
            )
        };
        let (dk, ddk) = seg_d(l.shank, &sk);
        let (dh, ddh) = seg_d(l.thigh, &th);
        let (pd, pdd) = (dk + dh, ddk + ddh);
        let (s, c) = pe.sin_cos();
        // Rᵀ for a rotation about y by `pe`.
        let rt = |w: &Vector3<f64>| Vector3::new(c * w.x - s * w.z, w.y, s * w.x + c * w.z);
        let v_lin = rt(&pd);
        let omega = Vector3::new(0.0, pe_d, 0.0);
        let a_lin = rt(&pdd) - omega.cross(&v_lin);
        let (iq, iv) = self.idx.root;
        q[iq] = x;
        q[iq + 2] = z;
        set_quat_y(q, iq + 3, pe);
        for k in 0..3 {
            v[iv + k] = v_lin[k];
            a[iv + k] = a_lin[k];
        }
        v[iv + 4] = pe_d;
        a[iv + 4] = pe_dd;
        let rel = |c: &[f64; 3], p: &[f64; 3]| [c[0] - p[0], c[1] - p[1], c[2] - p[2]];
        let pel = [pe, pe_d, pe_dd];
        let foot = [0.0; 3];
        let mut joint = |(iq, iv): (usize, usize), r: [f64; 3]| {
            set_quat_y(q, iq, r[0]);
            v[iv + 1] = r[1];
            a[iv + 1] = r[2];
        };
        joint(self.idx.sacrum, rel(&tr, &pel));
        joint(self.idx.c7, hd);
        for side in 0..2 {
            joint(self.idx.hip[side], rel(&th, &pel));
            joint(self.idx.knee[side], rel(&sk, &th));
            joint(self.idx.ankle[side], rel(&foot, &sk));
            joint(self.idx.shoulder[side], sh);
            joint(self.idx.elbow[side], el);
        }
        Ok(())
    }
}

/// Write the quaternion `[x, y, z, w]` of a rotation by `angle` (rad) about +y.
fn set_quat_y(q: &mut DVector<f64>, at: usize, angle: f64) {
    let (s, c) = (0.5 * angle).sin_cos();
    q[at] = 0.0;
    q[at + 1] = s;
    q[at + 2] = 0.0;
    q[at + 3] = c;
}

/// Root of an increasing function `f` (derivative `fp`) on `[lo, hi]` by Newton's
/// method safeguarded with bisection, to full double precision; `None` when `f`
/// does not change sign there.
fn solve_increasing(
    f: impl Fn(f64) -> f64,
    fp: impl Fn(f64) -> f64,
    lo: f64,
    hi: f64,
) -> Option<f64> {
    let (mut a, mut b) = (lo, hi);
    if !(f(a) <= 0.0 && f(b) >= 0.0) {
        return None;
    }
    let mut x = 0.5 * (a + b);
    for _ in 0..200 {
        let r = f(x);
        if r == 0.0 {
            return Some(x);
        }
        if r < 0.0 {
            a = x;
        } else {
            b = x;
        }
        let d = fp(x);
        let newton = x - r / d;
        let next = if d > 0.0 && newton > a && newton < b {
            newton
        } else {
            0.5 * (a + b)
        };
        if (next - x).abs() <= 4.0 * f64::EPSILON * (1.0 + x.abs()) {
            return Some(next);
        }
        x = next;
    }
    Some(x)
}
