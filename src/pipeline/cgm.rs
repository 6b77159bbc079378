//! The `cgm` model's direct kinematics in the pipeline (`[ik] method = "direct"`):
//! after the least-squares IK, every frame whose markers are all present is replaced
//! by Plug-in Gait's per-frame segment construction ([`crate::model::cgm::direct`]),
//! and the marker residuals and per-frame errors are recomputed for that pose.

use super::error::{PipelineError, Stage};
use super::kinematics::Solved;
use super::markers::MarkerTargets;
use crate::kinematics::{forward_kinematics, frame_position_world};
use crate::model::cgm::direct::DirectCgm;
use crate::model::{Data, Model};

/// Replace `solved`'s poses by the direct construction where the markers allow;
/// `weights` (per target column) mark the markers counted in the errors. Returns the
/// number of frames built directly.
pub fn apply_direct(
    model: &Model,
    targets: &MarkerTargets,
    weights: &[f64],
    solved: &mut Solved,
    file: &str,
) -> Result<usize, PipelineError> {
    if model.name() != "cgm" {
        return Err(PipelineError::trial(
            file,
            Stage::Ik,
            format!(
                "[ik] method = \"direct\" is Plug-in Gait's construction of model \"cgm\"; model is \"{}\" (use method = \"fit\")",
                model.name()
            ),
        ));
    }
    let direct = DirectCgm::from_model(model, &targets.names)
        .map_err(|e| PipelineError::trial(file, Stage::Ik, e.to_string()))?;
    let m = targets.n_markers();
    let frames: Vec<Option<usize>> = targets.names.iter().map(|n| model.frame_index(n)).collect();
    let mut data = Data::new(model);
    let traj = &mut solved.trajectory;
    let mut built = 0;
    for k in 0..targets.n_frames {
        let row = &targets.positions[k * m..(k + 1) * m];
        if !direct.pose(row, &mut traj.q[k]) {
            continue;
        }
        built += 1;
        solved.valid[k] = true;
        forward_kinematics(model, &mut data, &traj.q[k]);
        let (mut sum2, mut max, mut used) = (0.0_f64, 0.0_f64, 0usize);
        for i in 0..m {
            let p = row[i];
            let e = match frames[i] {
                Some(f) if weights[i] > 0.0 && p.iter().all(|v| v.is_finite()) => {
                    frame_position_world(model, &data, f) - p
                }
                _ => nalgebra::Vector3::repeat(f64::NAN),
            };
            if e.x.is_finite() {
                sum2 += e.norm_squared();
                max = max.max(e.norm());
                used += 1;
            }
            traj.residuals[k * m + i] = e;
        }
        let r = &mut traj.reports[k];
        r.rms_error = (sum2 / used.max(1) as f64).sqrt();
        r.max_error = max;
        r.markers_used = used;
    }
    Ok(built)
}
