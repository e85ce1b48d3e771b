//! The `cosim` binary: see `cosim --help`.

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    cosim_bus::logging::main("", || cosim_cli::run(cosim_cli::Cli::parse()))
}
