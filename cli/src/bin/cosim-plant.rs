//! `cosim-plant`: a worker's plant process, the rapier3d arm served over iceoryx2.

use clap::Parser;
use std::process::ExitCode;

/// A cosim plant process: serves a rapier3d arm to one worker of a run.
#[derive(Debug, Parser)]
#[command(name = "cosim-plant", version, about)]
struct Cli {
    #[command(flatten)]
    args: cosim_cli::plant::PlantArgs,
}

fn main() -> ExitCode {
    cosim_bus::logging::main("cosim-plant", || cosim_cli::plant::run(&Cli::parse().args))
}
