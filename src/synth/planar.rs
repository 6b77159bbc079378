//! The horizontal (lab x) centre of mass of `sts13` in a sagittal posture, as an
//! explicit function of the segment angles, and the trunk angle that puts it at a
//! prescribed position, with exact first and second time derivatives.
//!
//! With every segment turning about lab y, the x coordinate of a point fixed at `(l_x,
//! ·, l_z)` in a segment at absolute angle `θ` is `l_x cos θ + l_z sin θ`. Walking each
//! body's chain from the planted ankle, the whole-body centre of mass is
//!
//! `G(φ, t) = x₀ + Σ_k w_k (l_xk cos θ_k + l_zk sin θ_k)`, `θ_k = n_k φ + ψ_k(t)`,
//!
//! where `φ` is the trunk angle, `n_k = 1` for terms carried by the trunk (trunk, head,
//! arms, whose angles are the trunk angle plus relative joint angles) and `0`
//! otherwise, and `ψ_k(t)` sums the prescribed angle profiles. Solving `G(φ, t) = X(t)`
//! for a prescribed COM path `X` and differentiating the identity twice gives
//!
//! `φ̇ = (Ẋ − G_t) / G_φ`, `φ̈ = (Ẍ − G_φφ φ̇² − 2 G_φt φ̇ − G_tt) / G_φ`,
//!
//! all partial derivatives analytic (each term is a sinusoid of `θ_k`).

use super::SynthError;
use crate::model::Model;

/// The prescribed angle profiles a term's angle can depend on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Angle {
    /// Shank absolute angle.
    Shank = 0,
    /// Thigh absolute angle.
    Thigh = 1,
    /// Pelvis absolute angle.
    Pelvis = 2,
    /// Head relative to trunk (c7 joint).
    HeadRel = 3,
    /// Shoulder joint (upper arm relative to trunk).
    Shoulder = 4,
    /// Elbow joint (forearm relative to upper arm).
    Elbow = 5,
}

/// Values, rates and accelerations of the six prescribed angles (rad, rad/s, rad/s²).
pub type AngleStates = [[f64; 3]; 6];

#[derive(Debug, Clone, PartialEq)]
struct Term {
    w: f64,
    lx: f64,
    lz: f64,
    trunk: bool,
    angles: Vec<Angle>,
}

/// `G(φ, t)` for one model.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarCom {
    x0: f64,
    terms: Vec<Term>,
}

/// `G` and its partial derivatives at one `(φ, t)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComPartials {
    /// `G` (m).
    pub g: f64,
    /// `∂G/∂φ`.
    pub g_phi: f64,
    /// `∂²G/∂φ²`.
    pub g_phiphi: f64,
    /// `∂G/∂t` (through the prescribed angles).
    pub g_t: f64,
    /// `∂²G/∂φ∂t`.
    pub g_phit: f64,
    /// `∂²G/∂t²`.
    pub g_tt: f64,
}

/// Body angle: carried by the trunk, plus the sum of these prescribed angles.
fn body_angle(name: &str) -> Option<(bool, Vec<Angle>)> {
    use Angle::*;
    Some(match name {
        "pelvis" => (false, vec![Pelvis]),
        "trunk" => (true, vec![]),
        "head" => (true, vec![HeadRel]),
        "upperarm_l" | "upperarm_r" => (true, vec![Shoulder]),
        "forearm_l" | "forearm_r" => (true, vec![Shoulder, Elbow]),
        "thigh_l" | "thigh_r" => (false, vec![Thigh]),
        "shank_l" | "shank_r" => (false, vec![Shank]),
        "foot_l" | "foot_r" => (false, vec![]),
        _ => return None,
    })
}

impl PlanarCom {
    /// Build `G` for `model` (an `sts13`) with the ankles at `ankle_x`, thigh and shank
    /// lengths `thigh`, `shank` (m).
    pub fn new(model: &Model, ankle_x: f64, thigh: f64, shank: f64) -> Result<Self, SynthError> {
        let total = model.total_mass();
        let mut terms = Vec::new();
        let pelvis = model
            .body_index("pelvis")
            .ok_or_else(|| SynthError::Model {
                what: "model has no pelvis".into(),
            })?;
        for (i, b) in model.bodies().iter().enumerate() {
            let (trunk, angles) = body_angle(&b.name).ok_or_else(|| SynthError::Model {
                what: format!("body '{}' is not part of sts13", b.name),
            })?;
            let w = b.inertia.mass / total;
            let c = b.inertia.com;
            terms.push(Term {
                w,
                lx: c.x,
                lz: c.z,
                trunk,
                angles: angles.clone(),
            });
            // Joint offsets up the chain, each turned by its parent's angle.
            let mut j = i;
            while j != pelvis {
                let p = model.bodies()[j].parent.ok_or_else(|| SynthError::Model {
                    what: format!("body '{}' does not hang from the pelvis", b.name),
                })?;
                let off = model.bodies()[j].joint.placement.trans;
                let (pt, pa) =
                    body_angle(&model.bodies()[p].name).ok_or_else(|| SynthError::Model {
                        what: format!("body '{}' is not part of sts13", model.bodies()[p].name),
                    })?;
                terms.push(Term {
                    w,
                    lx: off.x,
                    lz: off.z,
                    trunk: pt,
                    angles: pa,
                });
                j = p;
            }
            // The pelvis origin from the planted ankle: l_s sin φ_s + l_t sin φ_t.
            for (len, a) in [(shank, Angle::Shank), (thigh, Angle::Thigh)] {
                terms.push(Term {
                    w,
                    lx: 0.0,
                    lz: len,
                    trunk: false,
                    angles: vec![a],
                });
            }
        }
        Ok(PlanarCom { x0: ankle_x, terms })
    }

    /// `G` and its partial derivatives at trunk angle `phi` (rad) and prescribed
    /// angle states `s`.
    pub fn partials(&self, phi: f64, s: &AngleStates) -> ComPartials {
        let mut out = ComPartials {
            g: self.x0,
            g_phi: 0.0,
            g_phiphi: 0.0,
            g_t: 0.0,
            g_phit: 0.0,
            g_tt: 0.0,
        };
        for t in &self.terms {
            let n = if t.trunk { 1.0 } else { 0.0 };
            let (mut th, mut thd, mut thdd) = (n * phi, 0.0, 0.0);
            for &a in &t.angles {
                let v = s[a as usize];
                th += v[0];
                thd += v[1];
                thdd += v[2];
            }
            let (sn, c) = th.sin_cos();
            let f = t.lx * c + t.lz * sn; // T(θ)
            let fd = -t.lx * sn + t.lz * c; // T'(θ); T'' = −T
            out.g += t.w * f;
            out.g_phi += t.w * n * fd;
            out.g_phiphi -= t.w * n * n * f;
            out.g_t += t.w * thd * fd;
            out.g_phit -= t.w * n * thd * f;
            out.g_tt += t.w * (thdd * fd - thd * thd * f);
        }
        out
    }
}
