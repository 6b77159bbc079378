//! The single integration-test binary (ripgrep style): one module per area.

mod analytic;
mod consistency;
mod golden_mujoco;
mod golden_pinocchio;
mod ik;
mod ik_cli;
mod ingest_broken;
mod ingest_c3d_all;
mod ingest_c3d_golden;
mod ingest_c3dio_defects;
mod ingest_text;
mod models;
mod signal;
mod synth;
mod tables;
mod util;
