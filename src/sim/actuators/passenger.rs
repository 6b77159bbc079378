//! The seed 003 actuator layout on `passenger40` (§2.2), with chosen parameter values
//! (the seed takes RBDL's MTG set and a 29-muscle arm model and prints neither; the
//! values and their sources are in `docs/methods/sim.md`, "Seed 003 actuators").

use super::mtg::MtgParams;
use super::muscle::{LineMuscle, MuscleParams};
use super::{ActuatorSet, CoordActuator, CoordLaw};
use crate::kinematics::{forward_kinematics, frame_position_world};
use crate::model::builtin::{Subject, passenger40_stance};
use crate::model::{Data, Model};
use crate::sim::SimError;
use crate::sim::forces::JointCoord;

/// One actuated coordinate: joint, axis, MTG (true) or motor, `τ_max` in the positive
/// and negative direction (N·m), range of motion `[min, max]` (rad).
type Row = (&'static str, usize, bool, f64, f64, f64, f64);

/// Spherical axes: x = ab/adduction or lateral bending, y = flexion/extension (hips,
/// shoulders: +y = extension; knees: + = flexion; ankles: +y = plantarflexion; L5/S1,
/// T1/C7: +y = forward flexion), z = axial rotation.
const ROWS: [Row; 33] = [
    ("l5s1", 0, true, 150.0, 150.0, -0.5, 0.5),
    ("l5s1", 1, true, 160.0, 230.0, -0.5, 1.2),
    ("l5s1", 2, true, 70.0, 70.0, -0.6, 0.6),
    ("t1c7", 0, true, 40.0, 40.0, -0.7, 0.7),
    ("t1c7", 1, true, 40.0, 55.0, -1.0, 1.0),
    ("t1c7", 2, true, 20.0, 20.0, -1.2, 1.2),
    ("hip_r", 0, true, 130.0, 130.0, -0.6, 0.6),
    ("hip_r", 1, true, 250.0, 150.0, -2.0, 0.5),
    ("hip_r", 2, true, 60.0, 60.0, -0.7, 0.7),
    ("knee_r", 0, true, 120.0, 250.0, 0.0, 2.3),
    ("ankle_r", 0, true, 40.0, 40.0, -0.4, 0.4),
    ("ankle_r", 1, true, 180.0, 60.0, -0.4, 0.8),
    ("ankle_r", 2, true, 30.0, 30.0, -0.4, 0.4),
    ("hip_l", 0, true, 130.0, 130.0, -0.6, 0.6),
    ("hip_l", 1, true, 250.0, 150.0, -2.0, 0.5),
    ("hip_l", 2, true, 60.0, 60.0, -0.7, 0.7),
    ("knee_l", 0, true, 120.0, 250.0, 0.0, 2.3),
    ("ankle_l", 0, true, 40.0, 40.0, -0.4, 0.4),
    ("ankle_l", 1, true, 180.0, 60.0, -0.4, 0.8),
    ("ankle_l", 2, true, 30.0, 30.0, -0.4, 0.4),
    ("shoulder_r", 0, false, 80.0, 80.0, -1.5, 1.5),
    ("shoulder_r", 1, false, 90.0, 90.0, -2.5, 0.8),
    ("shoulder_r", 2, false, 50.0, 50.0, -1.2, 1.2),
    ("shoulder_l", 0, false, 80.0, 80.0, -1.5, 1.5),
    ("shoulder_l", 1, false, 90.0, 90.0, -2.5, 0.8),
    ("shoulder_l", 2, false, 50.0, 50.0, -1.2, 1.2),
    ("elbow_r", 1, false, 10.0, 10.0, -1.5, 1.5),
    ("elbow_l", 0, false, 80.0, 60.0, 0.0, 2.5),
    ("elbow_l", 1, false, 10.0, 10.0, -1.5, 1.5),
    ("wrist_r", 0, false, 20.0, 20.0, -1.2, 1.2),
    ("wrist_r", 1, false, 15.0, 15.0, -0.5, 0.5),
    ("wrist_l", 0, false, 20.0, 20.0, -1.2, 1.2),
    ("wrist_l", 1, false, 15.0, 15.0, -0.5, 0.5),
];

impl ActuatorSet {
    /// Seed 003's layout on `passenger40` built for `subject`: 40 MTGs (two per
    /// coordinate of L5/S1, T1/C7, hips, knees, ankles), 26 motors (shoulders, forearm
    /// rotation, wrists, the free elbow), and a flexor and an extensor line muscle on
    /// the holding (right) elbow whose optimal length is their length at the stance's
    /// 90° elbow: 68 actuators on 34 coordinates.
    pub fn passenger40(model: &Model, subject: &Subject) -> Result<ActuatorSet, SimError> {
        let unknown = |what: &'static str, name: &str| SimError::UnknownName {
            what,
            name: name.into(),
            model: model.name().into(),
        };
        let mut set = ActuatorSet::default();
        for &(joint, axis, mtg, tp, tn, lo, hi) in &ROWS {
            let body = model
                .joint_index(joint)
                .ok_or_else(|| unknown("joint", joint))?;
            let coord = JointCoord { body, axis };
            for (sign, tmax, tag) in [(1.0, tp, "+"), (-1.0, tn, "-")] {
                let law = if mtg {
                    CoordLaw::Mtg(MtgParams {
                        tau_max: tmax,
                        theta_opt: 0.5 * (lo + hi),
                        width: 0.5 * (hi - lo),
                        omega_max: 12.0,
                        curvature: 0.25,
                        eccentric: 1.5,
                        theta_passive: if sign > 0.0 { lo } else { hi },
                        p1: 0.05,
                        p2: 6.0,
                        beta: 0.5,
                    })
                } else {
                    CoordLaw::Motor { tau_max: tmax }
                };
                set.coord.push(CoordActuator {
                    name: format!("{joint}.{axis}{tag}"),
                    coord,
                    sign,
                    law,
                });
            }
        }
        let q = passenger40_stance(model, subject).map_err(|e| SimError::BadParameter {
            what: "passenger40 actuators".into(),
            message: e.to_string(),
        })?;
        let mut data = Data::new(model);
        forward_kinematics(model, &mut data, &q);
        for (name, o, i, f_max) in [
            ("elbow_r.flexor", "flexor_o_r", "flexor_i_r", 1800.0),
            ("elbow_r.extensor", "extensor_o_r", "extensor_i_r", 2000.0),
        ] {
            let fo = model.frame_index(o).ok_or_else(|| unknown("frame", o))?;
            let fi = model.frame_index(i).ok_or_else(|| unknown("frame", i))?;
            let l0 = (frame_position_world(model, &data, fi)
                - frame_position_world(model, &data, fo))
            .norm();
            set.muscles.push(LineMuscle {
                name: name.into(),
                origin: fo,
                insertion: fi,
                params: MuscleParams {
                    f_max,
                    l_opt: l0,
                    width: 0.45,
                    v_max: 10.0 * l0,
                    curvature: 0.25,
                    eccentric: 1.5,
                    k_pe: 0.5 * f_max / l0,
                },
            });
        }
        set.validate(model)?;
        Ok(set)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::ExternalWrench;
    use crate::kinematics::forward_kinematics_va;
    use crate::model::builtin::{THUMS_AM50, passenger40};
    use crate::sim::actuators::{ActuatorOutput, coordinate};
    use nalgebra::DVector;

    #[test]
    fn passenger_actuators_pair_up_on_34_coordinates_and_do_virtual_work() {
        let m = passenger40(&THUMS_AM50).unwrap();
        let set = ActuatorSet::passenger40(&m, &THUMS_AM50).unwrap();
        assert_eq!(set.len(), 68);
        let mtgs = set
            .coord
            .iter()
            .filter(|a| matches!(a.law, CoordLaw::Mtg(_)))
            .count();
        assert_eq!(
            (mtgs, set.coord.len() - mtgs, set.muscles.len()),
            (40, 26, 2)
        );
        // Every coordinate has one actuator per direction; with the muscles' elbow
        // the 34 non-root DOF are all actuated.
        let mut coords: Vec<(usize, usize)> = set
            .coord
            .iter()
            .map(|a| (a.coord.body, a.coord.axis))
            .collect();
        coords.sort();
        coords.dedup();
        assert_eq!(coords.len(), 33);
        for c in &coords {
            let s: Vec<f64> = set
                .coord
                .iter()
                .filter(|a| (a.coord.body, a.coord.axis) == *c)
                .map(|a| a.sign)
                .collect();
            assert_eq!(s.len(), 2);
            assert_eq!(s[0] + s[1], 0.0);
        }
        // Power: the generalised forces of the coordinate actuators do the work
        // Σ sign·τ·θ̇ at any velocity (checks the spherical J_r⁻ᵀ mapping).
        let mut q = crate::model::builtin::passenger40_stance(&m, &THUMS_AM50).unwrap();
        let dq = DVector::from_fn(m.nv(), |i, _| 0.1 * ((i as f64) * 0.7).sin());
        q = m.integrate(&q, &dq, 1.0);
        let v = DVector::from_fn(m.nv(), |i, _| ((i as f64) * 1.3).cos());
        let alpha: Vec<f64> = (0..set.len())
            .map(|i| 0.05 + 0.9 * ((i * 37 % 68) as f64) / 68.0)
            .collect();
        let mut d = Data::new(&m);
        let zero = DVector::zeros(m.nv());
        forward_kinematics_va(&m, &mut d, &q, &v, &zero);
        let mut tau = DVector::zeros(m.nv());
        let mut ext: Vec<ExternalWrench> = Vec::new();
        let mut out = vec![ActuatorOutput::default(); set.len()];
        set.evaluate(
            &m,
            &d,
            q.as_slice(),
            v.as_slice(),
            &alpha,
            &mut tau,
            &mut ext,
            &mut out,
        );
        let mut work = 0.0;
        for (k, a) in set.coord.iter().enumerate() {
            let (_, rate, _) = coordinate(&m, &a.coord, q.as_slice(), v.as_slice());
            work += a.sign * (out[k].active + out[k].passive) * rate;
        }
        let power = tau.dot(&v);
        assert!(
            (power - work).abs() < 1e-9 * work.abs().max(1.0),
            "{power} vs {work}"
        );
        // A motor pair gives τ_max(α₊ − α₋) on its coordinate.
        let k = set
            .coord
            .iter()
            .position(|a| a.name == "wrist_l.0+")
            .unwrap();
        let jl = &m.bodies()[set.coord[k].coord.body].joint;
        let e = 20.0 * (alpha[k] - alpha[k + 1]);
        assert!((tau[jl.idx_v] - e).abs() < 1e-12);
        // The muscles are at their optimal length in the stance and pull.
        assert_eq!(ext.len(), 4);
        let q0 = crate::model::builtin::passenger40_stance(&m, &THUMS_AM50).unwrap();
        forward_kinematics_va(&m, &mut d, &q0, &zero, &zero);
        for mus in &set.muscles {
            let s = mus.state(&m, &d);
            assert!((s.length - mus.params.l_opt).abs() < 1e-12);
        }
    }
}
