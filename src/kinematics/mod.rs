//! Forward kinematics and Jacobians.
//!
//! Tour:
//! * [`forward_kinematics`] — placements of all bodies from `q`;
//!   [`forward_kinematics_va`] adds body twists and spatial accelerations.
//! * [`frame_placement_world`], [`frame_position_world`],
//!   [`frame_velocity_world`], [`frame_acceleration_world`] — markers, IMUs and
//!   contact points after forward kinematics.
//! * [`compute_joint_jacobians`] and [`frame_jacobian_world`] — world-aligned
//!   Jacobians (`∂ẋ/∂v`) of frames, checked against finite differences in the tests.
//!
//! * [`IkSolver`] — per-frame marker least squares (Levenberg–Marquardt on the Lie
//!   group) warm-started from the previous frame; [`fit_pose`] — SVD segment pose;
//!   [`track`] — a whole trial with fit-quality measures ([`FitQuality`]).
//!
//! All functions are `algo(&model, &mut data, …)` and allocate nothing.

pub mod calibrate;
pub mod derivatives;
mod fk;
pub mod ik;
mod jacobian;
mod pose_fit;
pub mod track;

pub use crate::spatial::EulerSequence;
pub use calibrate::{
    MarkerCalibration, SegmentChange, calibrate_markers, calibrate_segment_lengths, mean_frame,
};
pub use derivatives::tangent_derivatives;
pub use fk::{
    forward_kinematics, forward_kinematics_va, frame_acceleration_world, frame_placement_world,
    frame_position_world, frame_velocity_world,
};
pub(crate) use fk::{joint_velocity, placements_only_step};
pub use ik::{IkError, IkReport, IkSettings, IkSolver, IkStatus};
pub use jacobian::{compute_joint_jacobians, frame_jacobian_world, point_jacobian_world};
pub use pose_fit::fit_pose;
pub use track::{FitQuality, IkTrajectory, MIN_PARALLEL_FRAMES, TrackSettings, track};
