//! Inverse dynamics from a coordinates file (like OpenSim's ID tool): joint
//! coordinates in biodyn's `.mot` layout (what `biodyn ik` / `biodyn run` write) plus
//! optional external loads from an OpenSim GRF `.mot`, applied to named bodies.

use nalgebra::{DVector, Rotation3, UnitQuaternion};

use super::error::{PipelineError, Stage};
use crate::io::mot::MotTable;
use crate::model::{JointKind, Model};

/// Configurations from a coordinates table whose columns are named as
/// [`super::ik::mot_columns`] names them (`<joint>_tx|ty|tz` in m, `<joint>_r<axis>`
/// Cardan angles in the joint's sequence, `<joint>_angle…` for 1-2 DOF joints; degrees
/// when the header says `inDegrees=yes`). Every model coordinate must be present.
pub fn coordinates_from_mot(
    model: &Model,
    mot: &MotTable,
) -> Result<Vec<DVector<f64>>, PipelineError> {
    let file = mot.source.as_str();
    let deg = mot.in_degrees.unwrap_or(true);
    let to_rad = |x: f64| if deg { x.to_radians() } else { x };
    let col = |name: &str| -> Result<&[f64], PipelineError> {
        mot.column(name).ok_or_else(|| {
            PipelineError::trial(
                file,
                Stage::Ingest,
                format!(
                    "column '{name}' (needed by model '{}') is missing; the file has: {}",
                    model.name(),
                    mot.columns.join(" ")
                ),
            )
        })
    };
    let n = mot.time.len();
    let mut q = vec![model.neutral(); n];
    for b in model.bodies() {
        let j = &b.joint;
        let ax = j.euler.axes().map(|a| ["x", "y", "z"][a]);
        let rot_cols = |q: &mut Vec<DVector<f64>>, at: usize| -> Result<(), PipelineError> {
            let c: Vec<&[f64]> = ax
                .iter()
                .map(|a| col(&format!("{}_r{a}", j.name)))
                .collect::<Result<_, _>>()?;
            for (k, qk) in q.iter_mut().enumerate() {
                let r = j
                    .euler
                    .compose([to_rad(c[0][k]), to_rad(c[1][k]), to_rad(c[2][k])]);
                let u = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
                crate::model::write_quat(&u, &mut qk.as_mut_slice()[at..at + 4]);
            }
            Ok(())
        };
        match j.kind {
            JointKind::Free => {
                for (d, t) in ["tx", "ty", "tz"].iter().enumerate() {
                    let c = col(&format!("{}_{t}", j.name))?;
                    for k in 0..n {
                        q[k][j.idx_q + d] = c[k];
                    }
                }
                rot_cols(&mut q, j.idx_q + 3)?;
            }
            JointKind::Spherical => rot_cols(&mut q, j.idx_q)?,
            JointKind::Fixed => {}
            _ => {
                for (d, t) in super::ik::dof_names(&j.kind).iter().enumerate() {
                    let c = col(&format!("{}_{t}", j.name))?;
                    let angular = !matches!(j.kind, JointKind::Planar) || d == 2;
                    for k in 0..n {
                        q[k][j.idx_q + d] = if angular { to_rad(c[k]) } else { c[k] };
                    }
                }
            }
        }
    }
    for (k, qk) in q.iter().enumerate() {
        if let Some(c) = qk.iter().position(|x| !x.is_finite()) {
            return Err(PipelineError::at_frame(
                file,
                Stage::Ingest,
                k,
                format!("coordinate {c} is not finite (unsolved IK frame?)"),
            ));
        }
    }
    Ok(q)
}
