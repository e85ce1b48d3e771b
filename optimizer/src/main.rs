//! The `cosim` binary: see `cosim --help`.

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    cosim_bus::logging::main("", || {
        cosim_optimizer::cli::run(cosim_optimizer::cli::Cli::parse())
    })
}
