//! Joint torques of the planar 3-DOF arm: RNEA on `arm3` and an independently derived
//! closed form `B(q) q̈ + C(q, q̇) q̇ + g(q) = τ`, with an optional hand-held object.
//!
//! Closed form (derived here, not taken from seed 002, whose printed `B` and `C` carry
//! typos). Angles are measured counter-clockwise in the vertical plane, q = 0 is the
//! arm stretched horizontally forward, absolute angles `φ₁ = q₁, φ₂ = q₁ + q₂,
//! φ₃ = q₁ + q₂ + q₃`. Segment i has mass `m_i`, length `l_i`, COM at `r_i` from its
//! proximal joint and inertia `I_i` about the COM (normal to the plane). The kinetic
//! energy is `T = ½ φ̇ᵀ A φ̇` with
//!
//! ```text
//! A_11 = I₁ + m₁r₁² + (m₂+m₃) l₁² = α₁,  A_22 = I₂ + m₂r₂² + m₃l₂² = α₂,  A_33 = I₃ + m₃r₃² = α₃,
//! A_12 = β₁₂ cos q₂,  β₁₂ = l₁ (m₂r₂ + m₃l₂);   A_13 = β₁₃ cos(q₂+q₃),  β₁₃ = m₃ l₁ r₃;
//! A_23 = β₂₃ cos q₃,  β₂₃ = m₃ l₂ r₃,
//! ```
//!
//! and since `φ̇ = T q̇` (T lower-triangular ones), `B = Tᵀ A T`, i.e. `B_ij = Σ_{k≥i, l≥j} A_kl`:
//!
//! ```text
//! b11 = α₁+α₂+α₃ + 2β₁₂c₂ + 2β₁₃c₂₃ + 2β₂₃c₃     b12 = α₂+α₃ + β₁₂c₂ + β₁₃c₂₃ + 2β₂₃c₃
//! b13 = α₃ + β₁₃c₂₃ + β₂₃c₃    b22 = α₂+α₃ + 2β₂₃c₃    b23 = α₃ + β₂₃c₃    b33 = α₃
//! ```
//!
//! `C(q, q̇) q̇` by Christoffel symbols `Γ_ijk = ½(∂_k b_ij + ∂_j b_ik − ∂_i b_jk)` and
//! gravity from `V = g₀ Σ m_i z_i`:
//!
//! ```text
//! g₃ = g₀ m₃r₃ c₁₂₃,  g₂ = g₀ (m₂r₂ + m₃l₂) c₁₂ + g₃,  g₁ = g₀ (m₁r₁ + (m₂+m₃) l₁) c₁ + g₂.
//! ```
//!
//! The object held in the hand is a point mass `m_o` at `r_o` from the wrist along the
//! hand; it merges into the hand: `m₃' = m₃ + m_o`, `r₃' = (m₃r₃ + m_o r_o)/m₃'`,
//! `I₃' = I₃ + m₃(r₃ − r₃')² + m_o(r_o − r₃')²` (the same merged segment is given to
//! RNEA, so both paths see one body).

use nalgebra::{DVector, Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::dynamics::rnea;
use crate::model::bsp::SubjectTable;
use crate::model::builtin::arm3;
use crate::model::{Data, Model, ModelError};

/// A point mass held in the hand.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeldObject {
    /// Mass (kg).
    pub mass_kg: f64,
    /// Distance from the wrist along the hand (m); `None`: at the hand's COG.
    #[serde(default)]
    pub distance_m: Option<f64>,
}

/// Planar segment parameters (upper arm, lower arm, hand).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ArmSegments {
    /// Masses (kg).
    pub m: [f64; 3],
    /// Lengths (m).
    pub l: [f64; 3],
    /// COM distances from the proximal joint (m).
    pub r: [f64; 3],
    /// Inertias about the COM, normal to the plane (kg·m²).
    pub i: [f64; 3],
}

impl ArmSegments {
    /// From a three-segment subject table.
    pub fn from_table(t: &SubjectTable) -> Option<ArmSegments> {
        if t.segments.len() != 3 {
            return None;
        }
        let s = &t.segments;
        Some(ArmSegments {
            m: [s[0].mass, s[1].mass, s[2].mass],
            l: [s[0].length, s[1].length, s[2].length],
            r: [s[0].com, s[1].com, s[2].com],
            i: [s[0].inertia, s[1].inertia, s[2].inertia],
        })
    }

    /// The hand merged with a held object.
    pub fn with_object(mut self, obj: Option<&HeldObject>) -> ArmSegments {
        let Some(o) = obj.filter(|o| o.mass_kg > 0.0) else {
            return self;
        };
        let ro = o.distance_m.unwrap_or(self.r[2]);
        let (m3, r3, i3) = (self.m[2], self.r[2], self.i[2]);
        let m = m3 + o.mass_kg;
        let r = (m3 * r3 + o.mass_kg * ro) / m;
        self.m[2] = m;
        self.r[2] = r;
        self.i[2] = i3 + m3 * (r3 - r).powi(2) + o.mass_kg * (ro - r).powi(2);
        self
    }

    /// Write these parameters back into a subject table (for `arm3`).
    pub fn to_table(&self, like: &SubjectTable) -> SubjectTable {
        let mut t = like.clone();
        for k in 0..3 {
            t.segments[k].mass = self.m[k];
            t.segments[k].length = self.l[k];
            t.segments[k].com = self.r[k];
            t.segments[k].inertia = self.i[k];
        }
        t
    }
}

/// Closed-form `(B(q), C(q, q̇) q̇, g(q))` of the planar arm (module docs).
pub fn closed_form(
    p: &ArmSegments,
    g0: f64,
    q: &[f64; 3],
    qd: &[f64; 3],
) -> (Matrix3<f64>, Vector3<f64>, Vector3<f64>) {
    let [m1, m2, m3] = p.m;
    let [l1, l2, _] = p.l;
    let [r1, r2, r3] = p.r;
    let [i1, i2, i3] = p.i;
    let a1 = i1 + m1 * r1 * r1 + (m2 + m3) * l1 * l1;
    let a2 = i2 + m2 * r2 * r2 + m3 * l2 * l2;
    let a3 = i3 + m3 * r3 * r3;
    let b12 = l1 * (m2 * r2 + m3 * l2);
    let b13 = m3 * l1 * r3;
    let b23 = m3 * l2 * r3;
    let (s2, c2) = q[1].sin_cos();
    let (s3, c3) = q[2].sin_cos();
    let (s23, c23) = (q[1] + q[2]).sin_cos();
    let x11 = a1 + a2 + a3 + 2.0 * (b12 * c2 + b13 * c23 + b23 * c3);
    let x12 = a2 + a3 + b12 * c2 + b13 * c23 + 2.0 * b23 * c3;
    let x13 = a3 + b13 * c23 + b23 * c3;
    let x22 = a2 + a3 + 2.0 * b23 * c3;
    let x23 = a3 + b23 * c3;
    let b = Matrix3::new(x11, x12, x13, x12, x22, x23, x13, x23, a3);
    // ∂B/∂q₂ and ∂B/∂q₃ (B does not depend on q₁).
    let d2 = {
        let (y11, y12, y13) = (
            -2.0 * (b12 * s2 + b13 * s23),
            -b12 * s2 - b13 * s23,
            -b13 * s23,
        );
        Matrix3::new(y11, y12, y13, y12, 0.0, 0.0, y13, 0.0, 0.0)
    };
    let d3 = {
        let y11 = -2.0 * (b13 * s23 + b23 * s3);
        let y12 = -b13 * s23 - 2.0 * b23 * s3;
        let y13 = -b13 * s23 - b23 * s3;
        let y22 = -2.0 * b23 * s3;
        let y23 = -b23 * s3;
        Matrix3::new(y11, y12, y13, y12, y22, y23, y13, y23, 0.0)
    };
    let db = [Matrix3::zeros(), d2, d3];
    let mut c = Vector3::zeros();
    for i in 0..3 {
        for j in 0..3 {
            for k in 0..3 {
                c[i] += 0.5 * (db[k][(i, j)] + db[j][(i, k)] - db[i][(j, k)]) * qd[j] * qd[k];
            }
        }
    }
    let c1 = q[0].cos();
    let c12 = (q[0] + q[1]).cos();
    let c123 = (q[0] + q[1] + q[2]).cos();
    let g3 = g0 * m3 * r3 * c123;
    let g2 = g0 * (m2 * r2 + m3 * l2) * c12 + g3;
    let g1 = g0 * (m1 * r1 + (m2 + m3) * l1) * c1 + g2;
    (b, c, Vector3::new(g1, g2, g3))
}

/// Torque split per frame: total and its inertial, Coriolis/centrifugal and gravity parts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueParts {
    /// RNEA joint torques (N·m).
    pub rnea: Vector3<f64>,
    /// Closed-form total `B q̈ + C q̇ + g` (N·m).
    pub closed: Vector3<f64>,
    /// `B(q) q̈`.
    pub inertial: Vector3<f64>,
    /// `C(q, q̇) q̇`.
    pub coriolis: Vector3<f64>,
    /// `g(q)`.
    pub gravity: Vector3<f64>,
}

/// `arm3` for one subject (with its held object) plus the scratch to run RNEA.
#[derive(Debug)]
pub struct ArmDynamics {
    /// Merged segment parameters.
    pub segments: ArmSegments,
    /// The `arm3` model built from them.
    pub model: Model,
    data: Data,
    g0: f64,
    q: DVector<f64>,
    v: DVector<f64>,
    a: DVector<f64>,
}

impl ArmDynamics {
    /// Build `arm3` from a subject table and an optional held object.
    pub fn new(table: &SubjectTable, object: Option<&HeldObject>) -> Result<Self, ModelError> {
        let seg = ArmSegments::from_table(table)
            .ok_or_else(|| ModelError::BadParameter {
                model: format!("arm3-{}", table.subject),
                what: format!(
                    "arm3 needs 3 segments (upper arm, lower arm, hand), the table has {}",
                    table.segments.len()
                ),
            })?
            .with_object(object);
        let model = arm3(&seg.to_table(table))?;
        let data = Data::new(&model);
        let g0 = model.gravity.norm();
        Ok(ArmDynamics {
            segments: seg,
            data,
            g0,
            q: DVector::zeros(3),
            v: DVector::zeros(3),
            a: DVector::zeros(3),
            model,
        })
    }

    /// RNEA and closed-form torques at one frame.
    pub fn torques(&mut self, q: &[f64; 3], qd: &[f64; 3], qdd: &[f64; 3]) -> TorqueParts {
        self.q.copy_from_slice(q);
        self.v.copy_from_slice(qd);
        self.a.copy_from_slice(qdd);
        let tau = rnea(&self.model, &mut self.data, &self.q, &self.v, &self.a, &[]);
        let rnea = Vector3::new(tau[0], tau[1], tau[2]);
        let (b, c, g) = closed_form(&self.segments, self.g0, q, qd);
        let inertial = b * Vector3::from(*qdd);
        TorqueParts {
            rnea,
            closed: inertial + c + g,
            inertial,
            coriolis: c,
            gravity: g,
        }
    }
}
