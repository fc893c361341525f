//! The `fpz` command line (binary only): the clap definitions of every subcommand, one file
//! each, mapping arguments to the library's typed options, printing what the library returns
//! and mapping its errors to exit codes (0 ok, 1 failed run, 2 bad input).

mod calibrate;
mod calibrate_bpm;
mod check;
mod compare;
mod dic;
mod measured_args;
mod mesh;
mod profile;
mod run_dir_args;
mod scene_arg;
mod solve;
mod study;
mod systems;

use clap::{Parser, Subcommand};
use fpz::error::Result;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "fpz",
    version,
    about = "Cohesive-zone finite elements for rock fracture in notched beams"
)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Solve a scene and write fields, curve and summary into OUT.
    Solve(solve::SolveArgs),
    /// Incremental displacement profiles u(B) − u(A) of a finished run along lines (CSV, SVG).
    Profile(profile::ProfileArgs),
    /// Compare a finished run with measured displacement fields (DIC, BPM): RMS, jumps, classes.
    Compare(compare::CompareArgs),
    /// FE, BPM and DIC of one specimen side by side: panels, jumps, classes, RMS, verdicts.
    Systems(systems::SystemsArgs),
    /// Digital image correlation: displacement fields from speckle images (`fpz dic REF CUR`),
    /// or synthetic speckle image pairs (`fpz dic synth`).
    Dic(Box<dic::DicArgs>),
    /// Validate a scene (and its mesh), a mesh file or a measured-data table without solving.
    Check(check::CheckArgs),
    /// Fit the cohesive law (f_t, G_F, shape; E if freed) to a peak load, a measured load–CMOD
    /// curve and/or measured displacement fields.
    Calibrate(calibrate::CalibrateArgs),
    /// Fit a particle scene's contact law to E, ν, σ_t, UCS by lab tests of one packed sample.
    CalibrateBpm(calibrate_bpm::CalibrateBpmArgs),
    /// Generate a mesh.
    Mesh(mesh::MeshArgs),
    /// The speed–accuracy trade: a ladder of runs, errors vs. time, a recommendation.
    Study(study::StudyArgs),
}

/// Runs the parsed command; `Ok` carries the exit code of a command that ran to its end.
pub fn execute(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Solve(args) => solve::execute(args),
        Command::Profile(args) => profile::execute(args).map(|()| ExitCode::SUCCESS),
        Command::Compare(args) => compare::execute(args).map(|()| ExitCode::SUCCESS),
        Command::Systems(args) => systems::execute(args).map(|()| ExitCode::SUCCESS),
        Command::Dic(args) => dic::execute(*args).map(|()| ExitCode::SUCCESS),
        Command::Check(args) => check::execute(args).map(|()| ExitCode::SUCCESS),
        Command::Calibrate(args) => calibrate::execute(args).map(|()| ExitCode::SUCCESS),
        Command::CalibrateBpm(args) => calibrate_bpm::execute(args),
        Command::Mesh(args) => mesh::execute(args).map(|()| ExitCode::SUCCESS),
        Command::Study(args) => study::execute(args),
    }
}

/// `--threads`/`--jobs`: the number given, or all cores when it is absent or 0.
fn threads_or_all_cores(arg: Option<usize>) -> usize {
    arg.filter(|&t| t > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}
