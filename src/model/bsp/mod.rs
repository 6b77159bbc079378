//! Body-segment parameters (BSP): published tables and rigid-body merging.
//!
//! Tour:
//! * [`dempster`] — Dempster (1955) via Winter (2009) Table 4.1, as Plug-in Gait uses.
//! * [`deleva`] — de Leva (1996) adjusted Zatsiorsky–Seluyanov parameters for adult
//!   males and females (mass fractions, segment lengths, centre-of-mass positions,
//!   radii of gyration) and their scaling to a subject's mass and stature.
//! * [`SegmentRow`] / [`SubjectTable`] — explicit per-subject tables such as seed 002
//!   Table II (mass, length, inertia, centre of gravity per segment).
//! * [`merge`] — merging rigid bodies into one (seed 003 eqs. 1–5), e.g. forearm + hand.
//! * [`huston`] — Huston's 17-body seated model data (seed 004 Tables 8.2 / 8.3).

pub mod deleva;
pub mod dempster;
pub mod huston;

mod merge;
mod table;

pub use merge::merge;
pub use table::{SegmentRow, SubjectTable};

/// Biological sex, selecting the de Leva table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Sex {
    /// Adult male table (reference stature 1.741 m).
    Male,
    /// Adult female table (reference stature 1.735 m).
    Female,
}
