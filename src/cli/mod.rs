//! Command-line interface: clap definitions and one module per subcommand.
//!
//! The CLI is thin: it parses arguments, calls the library and formats results.
//! It is the only place that uses `anyhow`.

use std::ffi::OsString;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod arm;
mod gap;
pub mod gap_arm;
mod gap_bench;
mod gap_tables;
mod id;
mod identify;
mod ik;
pub mod inspect;
mod model;
mod report;
mod run;
pub mod sim;
mod synth;

/// biodyn — turn a biomechanics lab session (motion-capture markers, force plates,
/// IMUs) into joint angles, joint forces and torques, centres of mass and pressure,
/// and diagnose where a multibody model disagrees with the measurements.
///
/// All quantities are SI (m, kg, s, N, N·m, rad); the lab frame is right-handed with
/// +Z up unless a session says otherwise.
#[derive(Debug, Parser)]
#[command(name = "biodyn", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Multibody models: list the built-in ones, show one, export to TOML or MJCF.
    Model(model::ModelArgs),
    /// Show what a recording holds: rates, frames, markers and gaps, analog channels,
    /// force plates (type, corners, peak Fz, loaded intervals), events, IMU sensors.
    Inspect(inspect::InspectArgs),
    /// Inverse kinematics: fit a model to every frame of a marker recording.
    Ik(ik::IkArgs),
    /// Inverse dynamics from a coordinates `.mot` and external loads (like OpenSim's ID tool).
    Id(id::IdArgs),
    /// Process a session folder into joint angles, joint loads, COM/COP, residuals.
    Run(run::RunArgs),
    /// Print the resolved plan of a session (no computation).
    Plan(run::PlanArgs),
    /// Synthetic, dynamically consistent sessions made from biodyn's own models.
    Synth(synth::SynthArgs),
    /// Reports from a session's tables: `report sts SESSION_DIR` (sit-to-stand).
    Report(report::ReportArgs),
    /// IMU arm study (Vadiraj et al. 2016): `arm report STUDY_DIR`, `arm synth --out DIR`.
    Arm(arm::ArmArgs),
    /// Sim-to-real gap diagnosis of a session: where model and measurements disagree,
    /// which unmodelled effect causes it, how far the held-out gap shrinks.
    Gap(gap::GapArgs),
    /// Forward simulation of a scenario file: the inverse pipeline's tables for the
    /// simulated motion, virtual markers as TRC, provenance.
    Sim(sim::SimArgs),
    /// Fit seed 000's intention gains (k1, c1, k2, c2, tau) to measured trials of one
    /// condition: eq. 16, Nelder–Mead, multi-start, 95 % intervals.
    Identify(identify::IdentifyArgs),
}

/// Parse `args` and run the chosen subcommand.
pub fn main_with_args<I, T>(args: I) -> anyhow::Result<ExitCode>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = Cli::parse_from(args);
    match cli.command {
        Command::Model(a) => model::run(a).map(|()| ExitCode::SUCCESS),
        Command::Inspect(args) => inspect::run(&args).map(|()| ExitCode::SUCCESS),
        Command::Ik(args) => ik::run(args).map(|()| ExitCode::SUCCESS),
        Command::Id(args) => id::run(args).map(|()| ExitCode::SUCCESS),
        Command::Run(args) => run::run(&args),
        Command::Plan(args) => run::plan_cmd(&args).map(|()| ExitCode::SUCCESS),
        Command::Synth(args) => synth::run(args).map(|()| ExitCode::SUCCESS),
        Command::Report(args) => report::run(&args),
        Command::Arm(args) => arm::run(args),
        Command::Gap(args) => gap::run(&args),
        Command::Sim(args) => sim::run(&args).map(|()| ExitCode::SUCCESS),
        Command::Identify(args) => identify::run(&args).map(|()| ExitCode::SUCCESS),
    }
}
