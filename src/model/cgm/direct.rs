//! Plug-in Gait's *direct* kinematics: every segment frame rebuilt each frame from
//! its markers and the joint centres, exactly as the static calibration built it,
//! then the model's joint coordinates from the relative frames.
//!
//! Tour: [`DirectCgm::from_model`] reads, from a calibrated `cgm` model alone, what
//! the construction needs — the hip centres in the pelvis, the chord offsets of the
//! knee and ankle (lateral marker to joint centre), and for each body the constant
//! rotation between the marker construction and the body's axes (the tibial torsion,
//! the static plantarflexion and rotation offsets of the foot). [`DirectCgm::pose`]
//! then turns one frame of markers into `q`: pelvis from the ASIS and sacrum (or
//! mid-PSIS), hip centres from the pelvis, knee centres by the chord rule from HJC,
//! THI and KNE, ankle centres by the chord rule from KJC, TIB and ANK, the thigh and
//! tibia from (proximal centre, distal centre, lateral marker), the foot from AJC,
//! TOE and the tibia's ankle axis. Hip and knee rotations are the relative rotations
//! of those frames (ball joints), the ankle's two angles the universal joint's exact
//! inverse (the PiG foot has no roll of its own, so it is always representable).
//!
//! Unlike a least-squares fit of rigid segments with ball hips and knees, the lateral
//! knee and ankle markers then carry the long axes exactly and the wands only set the
//! plane, as in Plug-in Gait; segment lengths stay the static ones (the chain is
//! rigid), so only the orientations come from the per-frame construction. SI units.

use nalgebra::{DVector, Matrix3, Rotation3, Unit, UnitQuaternion, Vector3};

use super::CgmError;
use super::geometry::{chord, foot_axes, long_segment_axes, pelvis_frame};
use crate::model::{JointKind, Model, joint::write_quat};

/// Target-column indices of the markers one side needs.
#[derive(Debug, Clone, Copy)]
struct SideMarkers {
    thi: usize,
    kne: usize,
    tib: usize,
    ank: usize,
    toe: usize,
}

/// One side's construction constants (body-local, m).
#[derive(Debug, Clone, Copy)]
struct Side {
    left: bool,
    m: SideMarkers,
    /// Hip centre in the pelvis body frame.
    hjc_pelvis: Vector3<f64>,
    /// Chord offsets: KNE → KJC and ANK → AJC distances.
    knee_offset: f64,
    ankle_offset: f64,
    /// Body axes = construction axes × these (thigh, shank, foot).
    k_thigh: Matrix3<f64>,
    k_shank: Matrix3<f64>,
    k_foot: Matrix3<f64>,
    /// The universal ankle: placement rotation (joint frame in the shank) and axes.
    ankle_placement: Matrix3<f64>,
    axis1: Unit<Vector3<f64>>,
    axis2: Unit<Vector3<f64>>,
    /// `q` offsets of hip, knee, ankle.
    iq: [usize; 3],
}

/// The per-frame construction of a calibrated `cgm` model.
#[derive(Debug, Clone)]
pub struct DirectCgm {
    lasi: usize,
    rasi: usize,
    /// SACR, or the two PSIS.
    sacrum: Sacrum,
    k_pelvis: Matrix3<f64>,
    /// Origin of the pelvis construction (mid-ASIS) in the pelvis body frame.
    o_pelvis: Vector3<f64>,
    iq_pelvis: usize,
    sides: [Side; 2],
}

#[derive(Debug, Clone, Copy)]
enum Sacrum {
    One(usize),
    Two(usize, usize),
}

fn err(why: String) -> CgmError {
    CgmError::Degenerate {
        source_name: "model cgm".into(),
        what: "the direct (Plug-in Gait) kinematics".into(),
        why,
    }
}

impl DirectCgm {
    /// The construction of `model` (a calibrated `cgm`) for marker targets whose
    /// columns are named `columns`.
    pub fn from_model(model: &Model, columns: &[String]) -> Result<Self, CgmError> {
        let col = |n: &str| {
            columns
                .iter()
                .position(|c| c == n)
                .ok_or_else(|| err(format!("marker {n} is not among the trial's targets")))
        };
        let marker_local = |n: &str| -> Result<(usize, Vector3<f64>), CgmError> {
            let f = model
                .frame_index(n)
                .ok_or_else(|| err(format!("the model has no marker {n}")))?;
            let fr = &model.frames()[f];
            Ok((fr.body, fr.placement.trans))
        };
        let joint = |n: &str| {
            model
                .joint_index(n)
                .map(|b| &model.bodies()[b].joint)
                .ok_or_else(|| err(format!("the model has no joint {n}")))
        };
        // Pelvis.
        let (_, lasi_l) = marker_local("LASI")?;
        let (_, rasi_l) = marker_local("RASI")?;
        let (sacrum, sacr_l) = match (model.frame_index("SACR"), col("SACR")) {
            (Some(_), Ok(c)) => (Sacrum::One(c), marker_local("SACR")?.1),
            _ => (
                Sacrum::Two(col("LPSI")?, col("RPSI")?),
                (marker_local("LPSI")?.1 + marker_local("RPSI")?.1) * 0.5,
            ),
        };
        let (f_pel, o_pel) = pelvis_frame(&lasi_l, &rasi_l, &sacr_l)
            .ok_or_else(|| err("pelvis markers collinear".into()))?;
        let root = joint("root")?;
        let mut sides = Vec::with_capacity(2);
        for (s, lo) in [("L", "l"), ("R", "r")] {
            let left = s == "L";
            let hip = joint(&format!("hip_{lo}"))?;
            let knee = joint(&format!("knee_{lo}"))?;
            let ankle = joint(&format!("ankle_{lo}"))?;
            let (axis1, axis2) = match ankle.kind {
                JointKind::Universal { axis1, axis2 } => (axis1, axis2),
                k => return Err(err(format!("ankle_{lo} is {}, not universal", k.name()))),
            };
            let ml = |n: &str| marker_local(&format!("{s}{n}")).map(|m| m.1);
            let (kne, ank, toe) = (ml("KNE")?, ml("ANK")?, ml("TOE")?);
            // Thigh (origin HJC): KJC = knee placement.
            let kjc_t = knee.placement.trans;
            let f_thigh = long_segment_axes(&Vector3::zeros(), &kjc_t, &kne, left)
                .ok_or_else(|| err(format!("thigh_{lo} construction degenerate")))?;
            // Shank (origin KJC): AJC = ankle placement.
            let ajc_s = ankle.placement.trans;
            let f_tibia = long_segment_axes(&Vector3::zeros(), &ajc_s, &ank, left)
                .ok_or_else(|| err(format!("shank_{lo} construction degenerate")))?;
            // Foot (origin AJC): the ankle axis is the tibia's y, in the foot's axes.
            let p = ankle.placement.rot;
            let axis_f = p.transpose() * f_tibia.column(1);
            let f_foot = foot_axes(&Vector3::zeros(), &toe, &axis_f)
                .ok_or_else(|| err(format!("foot_{lo} construction degenerate")))?;
            sides.push(Side {
                left,
                m: SideMarkers {
                    thi: col(&format!("{s}THI"))?,
                    kne: col(&format!("{s}KNE"))?,
                    tib: col(&format!("{s}TIB"))?,
                    ank: col(&format!("{s}ANK"))?,
                    toe: col(&format!("{s}TOE"))?,
                },
                hjc_pelvis: hip.placement.trans,
                knee_offset: (kne - kjc_t).norm(),
                ankle_offset: (ank - ajc_s).norm(),
                k_thigh: f_thigh.transpose(),
                k_shank: f_tibia.transpose(),
                k_foot: f_foot.transpose(),
                ankle_placement: p,
                axis1,
                axis2,
                iq: [hip.idx_q, knee.idx_q, ankle.idx_q],
            });
        }
        let sides: [Side; 2] = [sides[0], sides[1]];
        Ok(DirectCgm {
            lasi: col("LASI")?,
            rasi: col("RASI")?,
            sacrum,
            k_pelvis: f_pel.transpose(),
            o_pelvis: o_pel,
            iq_pelvis: root.idx_q,
            sides,
        })
    }

    /// Write the configuration of one frame of marker targets `frame` (lab, m; one
    /// entry per target column) into `q`. Quaternions take the sign nearest `q`'s
    /// current ones (continuity with the previous estimate). Returns `false` and
    /// leaves `q` unchanged when a needed marker is missing or a construction is
    /// degenerate in this frame.
    pub fn pose(&self, frame: &[Vector3<f64>], q: &mut DVector<f64>) -> bool {
        let get = |i: usize| {
            let p = frame[i];
            p.iter().all(|v| v.is_finite()).then_some(p)
        };
        let Some(out) = (|| {
            let (lasi, rasi) = (get(self.lasi)?, get(self.rasi)?);
            let sacr = match self.sacrum {
                Sacrum::One(i) => get(i)?,
                Sacrum::Two(a, b) => (get(a)? + get(b)?) * 0.5,
            };
            let (f_pel, o_pel) = pelvis_frame(&lasi, &rasi, &sacr)?;
            let r_pel = f_pel * self.k_pelvis;
            let o_pel = o_pel - r_pel * self.o_pelvis;
            let mut rots = [[Matrix3::zeros(); 3]; 2];
            let mut ankles = [(0.0, 0.0); 2];
            for (i, s) in self.sides.iter().enumerate() {
                let hjc = o_pel + r_pel * s.hjc_pelvis;
                let (thi, kne) = (get(s.m.thi)?, get(s.m.kne)?);
                let kjc = chord(s.knee_offset, &hjc, &thi, &kne)?;
                let (tib, ank) = (get(s.m.tib)?, get(s.m.ank)?);
                let ajc = chord(s.ankle_offset, &kjc, &tib, &ank)?;
                let f_thigh = long_segment_axes(&hjc, &kjc, &kne, s.left)?;
                let f_tibia = long_segment_axes(&kjc, &ajc, &ank, s.left)?;
                let toe = get(s.m.toe)?;
                let f_foot = foot_axes(&ajc, &toe, &f_tibia.column(1).into_owned())?;
                let (r_th, r_sh, r_ft) =
                    (f_thigh * s.k_thigh, f_tibia * s.k_shank, f_foot * s.k_foot);
                rots[i] = [r_th, r_sh, r_ft];
                // Universal ankle: M = Rot(a1, q1) Rot(a2, q2).
                let m = (r_sh * s.ankle_placement).transpose() * r_ft;
                let (a1, a2) = (s.axis1.into_inner(), s.axis2.into_inner());
                let v = m * a2;
                let q1 = a2.cross(&v).dot(&a1).atan2(a2.dot(&v));
                let w = Rotation3::from_axis_angle(&s.axis1, -q1) * (m * a1);
                let q2 = a1.cross(&w).dot(&a2).atan2(a1.dot(&w));
                ankles[i] = (q1, q2);
            }
            Some((o_pel, r_pel, rots, ankles))
        })() else {
            return false;
        };
        let (o_pel, r_pel, rots, ankles) = out;
        let put_quat = |q: &mut DVector<f64>, at: usize, r: &Matrix3<f64>| {
            let mut u = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
            let cur = [q[at], q[at + 1], q[at + 2], q[at + 3]];
            let c = u.coords;
            if c.x * cur[0] + c.y * cur[1] + c.z * cur[2] + c.w * cur[3] < 0.0 {
                u = UnitQuaternion::new_unchecked(-u.into_inner());
            }
            write_quat(&u, &mut q.as_mut_slice()[at..at + 4]);
        };
        let ip = self.iq_pelvis;
        q[ip] = o_pel.x;
        q[ip + 1] = o_pel.y;
        q[ip + 2] = o_pel.z;
        put_quat(q, ip + 3, &r_pel);
        for (i, s) in self.sides.iter().enumerate() {
            let [r_th, r_sh, _] = rots[i];
            put_quat(q, s.iq[0], &(r_pel.transpose() * r_th));
            put_quat(q, s.iq[1], &(r_th.transpose() * r_sh));
            q[s.iq[2]] = ankles[i].0;
            q[s.iq[2] + 1] = ankles[i].1;
        }
        true
    }
}
