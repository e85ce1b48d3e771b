//! `cosim-controller`: a worker's controller process, served over iceoryx2.

use clap::Parser;
use std::process::ExitCode;

/// A cosim controller process: tracks the reference for one worker of a run.
#[derive(Debug, Parser)]
#[command(name = "cosim-controller", version, about)]
struct Cli {
    #[command(flatten)]
    args: cosim_cli::controller::ControllerArgs,
}

fn main() -> ExitCode {
    cosim_bus::logging::main("cosim-controller", || {
        cosim_cli::controller::run(&Cli::parse().args)
    })
}
