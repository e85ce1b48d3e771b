//! `cosim-controller`: a worker's controller process, served over iceoryx2.

use clap::Parser;
use std::process::ExitCode;

/// A cosim controller process: tracks the reference for one worker of a run.
#[derive(Debug, Parser)]
#[command(name = "cosim-controller", version, about)]
struct Cli {
    #[command(flatten)]
    args: cosim_controller::cli::ControllerArgs,
}

fn main() -> ExitCode {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
    let cli = Cli::parse();
    match cosim_controller::cli::run(&cli.args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("cosim-controller: error: {e:#}");
            ExitCode::from(2)
        }
    }
}
