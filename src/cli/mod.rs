//! Command-line interface: clap definitions and one module per subcommand.
//!
//! The CLI is thin: it parses arguments, calls the library and formats results.
//! It is the only place that uses `anyhow`.

use std::ffi::OsString;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod ik;
pub mod inspect;
mod model;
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
    /// Synthetic, dynamically consistent sessions made from biodyn's own models.
    Synth(synth::SynthArgs),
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
        Command::Synth(args) => synth::run(args).map(|()| ExitCode::SUCCESS),
    }
}
