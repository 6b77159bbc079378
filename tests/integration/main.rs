//! The single integration-test binary (ripgrep style): one module per area.

// Numeric checks index several parallel arrays by the same frame index.
#![allow(clippy::needless_range_loop)]

mod analytic;
mod architecture;
mod cgm;
mod consistency;
mod dynamics_fast;
mod gap;
mod gap_bench;
mod gap_imu;
mod gap_report;
mod golden_mujoco;
mod golden_pinocchio;
mod identify;
mod ik;
mod ik_cli;
mod imu_arm;
mod ingest_broken;
mod ingest_c3d_all;
mod ingest_c3d_golden;
mod ingest_c3dio_defects;
mod ingest_text;
mod models;
mod passenger;
mod pipeline;
mod report_sts;
mod rng;
mod signal;
mod sim;
mod sim_vibration;
mod sts_fast_recovery;
mod sts_recovery;
mod synth;
mod tables;
mod util;
mod validation_id;
