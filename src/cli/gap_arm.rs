//! `biodyn gap STUDY_DIR` on an IMU arm study (a folder with `study.toml`): the G4
//! diagnosis of `gap::imu`, with the arm study's own trial processing
//! (`report::arm::process::process_trial`) as its [`ArmFitter`], and the tables
//! `gap_map`, `gap_effects`, `gap_shrinkage`, `gap_confounds` (CSV + Parquet) and
//! `gap_summary.json`.

use std::path::Path;

use anyhow::{Context, Result};

use super::gap_tables::{result_tables, strs};
use crate::gap::imu::{
    ArmDiagnosis, ArmFit, ArmFitter, ArmGapTrial, ImuDiagnosisOptions, SensorSeries, diagnose_arm,
};
use crate::imu::sync::synchronise;
use crate::io::imu::ImuSensor;
use crate::report::arm::config::ArmStudy;
use crate::report::arm::process::{SEGMENTS, process_trial};
use crate::report::arm::runner::{read_sensor, settings_for};
use crate::table::{Column, Table};

/// The arm study's processing as the G4 fitter.
pub struct StudyFitter<'a> {
    /// The loaded study.
    pub study: &'a ArmStudy,
}

impl ArmFitter for StudyFitter<'_> {
    fn fit(&self, k: usize, sensors: &[ImuSensor; 3]) -> Result<ArmFit, String> {
        let t = &self.study.trials[k];
        let table = self.study.config.subjects[t.subject].table();
        let settings = settings_for(self.study, k);
        if sensors.iter().any(|s| s.gyro.is_none() || s.acc.is_none()) {
            return Err("G4 needs a gyroscope and an accelerometer on every sensor".into());
        }
        let out = process_trial(sensors, &table, &settings)?;
        let synced = synchronise(sensors, settings.rate_hz, false).map_err(|e| e.to_string())?;
        if synced.time_s.len() != out.time_s.len() {
            return Err(format!(
                "the synchronised sensors have {} samples, the processed trial {}",
                synced.time_s.len(),
                out.time_s.len()
            ));
        }
        let n = out.time_s.len();
        let fs = settings.rate_hz;
        let i0 = (settings.reference_s.0 * fs).ceil().max(0.0) as usize;
        let i1 = ((settings.reference_s.1 * fs).floor() as usize + 1).min(n);
        let seg = &table.segments;
        let measured: [SensorSeries; 3] = std::array::from_fn(|i| {
            let s = &synced.sensors[i];
            SensorSeries {
                gyro: s.gyro.clone(),
                acc: s.acc.clone(),
                quat: s.quat.clone(),
            }
        });
        Ok(ArmFit {
            time_s: out.time_s.clone(),
            start_device_s: out.start_device_s,
            rate_hz: fs,
            q: out.q.clone(),
            qd: out.qd.clone(),
            qdd: out.qdd.clone(),
            lab_in_earth: out.calibration.r_el(),
            sensor_to_segment: std::array::from_fn(|i| out.calibration.r_sb(i)),
            lengths_m: [seg[0].length, seg[1].length, seg[2].length],
            reference: i0..i1,
            measured,
        })
    }
}

/// Read every trial's sensors of a loaded study.
pub fn read_trials(study: &ArmStudy) -> Result<Vec<ArmGapTrial>> {
    let mut out = Vec::new();
    for t in &study.trials {
        let mut sensors = Vec::new();
        for (i, (path, _, _)) in t.sensors.iter().enumerate() {
            sensors.push(
                read_sensor(path, SEGMENTS[i])
                    .map_err(anyhow::Error::msg)
                    .with_context(|| format!("reading {}", path.display()))?,
            );
        }
        out.push(ArmGapTrial {
            name: format!("{}/{}", t.subject_id, t.trial_id),
            sensors: sensors.try_into().expect("3 sensors"),
        });
    }
    Ok(out)
}

/// Diagnose the study in `dir` and write the tables into `out`.
pub fn run_study(
    dir: &Path,
    out: Option<&Path>,
    opts: &ImuDiagnosisOptions,
) -> Result<ArmDiagnosis> {
    let study = ArmStudy::load(dir)?;
    let trials = read_trials(&study)?;
    let d = diagnose_arm(&trials, &StudyFitter { study: &study }, opts)?;
    let out = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| dir.join("biodyn-out").join("gap"));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    for t in tables(&d) {
        t.write_csv(&out.join(format!("{}.csv", t.name)))?;
        t.write_parquet(&out.join(format!("{}.parquet", t.name)))?;
    }
    let summary = serde_json::json!({
        "schema": "biodyn.gap.imu/1",
        "study": study.file.display().to_string(),
        "verdict": d.verdict,
        "text": d.text,
        "selected": d.selected,
        "closed_fraction": d.closed_fraction,
        "z_gap": d.z_gap,
        "z_after": d.z_after,
        "max_cell_z": d.max_cell_z,
        "max_cell_z_after": d.max_cell_z_after,
        "thresholds": d.thresholds,
        "cost": d.cost,
        "twin_cost_mean": d.twin_cost_mean,
        "twin_cost_sd": d.twin_cost_sd,
        "noise": d.noise,
        "sensor_positions_m": d.sensor_positions_m,
        "replicas": d.replicas,
        "fits": d.fits,
        "twin_seconds": d.twin_seconds,
        "seconds": d.seconds,
    });
    let path = out.join("gap_summary.json");
    crate::table::atomic_write(&path, |f| {
        use std::io::Write;
        f.write_all(
            serde_json::to_string_pretty(&summary)
                .expect("json")
                .as_bytes(),
        )
        .map_err(|source| crate::table::TableError::Io {
            path: path.display().to_string(),
            source,
        })
    })?;
    println!("{}: {}", d.verdict.name(), d.text);
    println!(
        "{:.1} s ({} twin replicas, {:.1} s; {} trial processings) → {}",
        d.seconds,
        d.replicas,
        d.twin_seconds,
        d.fits,
        out.display()
    );
    Ok(d)
}

/// The four G4 tables.
pub fn tables(d: &ArmDiagnosis) -> Vec<Table> {
    let mut map = Table::new("gap_map");
    let m = &d.map;
    map.push("trial", strs(m.iter().map(|r| r.trial.as_str())))
        .push("channel", strs(m.iter().map(|r| r.channel)))
        .push("component", strs(m.iter().map(|r| r.component.as_str())))
        .push("phase", strs(m.iter().map(|r| r.phase.as_str())))
        .push("band", strs(m.iter().map(|r| r.band)))
        .push("unit", strs(m.iter().map(|r| r.unit)))
        .push("value", Column::F64(m.iter().map(|r| r.value).collect()))
        .push(
            "twin_mean",
            Column::F64(m.iter().map(|r| r.twin_mean).collect()),
        )
        .push(
            "twin_sd",
            Column::F64(m.iter().map(|r| r.twin_sd).collect()),
        )
        .push("z", Column::F64(m.iter().map(|r| r.z).collect()))
        .push(
            "value_after",
            Column::F64(d.map_after.iter().map(|r| r.value).collect()),
        )
        .push(
            "z_after",
            Column::F64(d.map_after.iter().map(|r| r.z).collect()),
        );
    let [eff, sh, cf] = result_tables(&d.effects, d.verdict.name(), &d.shrinkage, &d.confounds);
    vec![map, eff, sh, cf]
}
