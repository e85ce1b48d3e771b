//! The arguments of a controller process (`cosim-controller`, and `cosim controller`).

use anyhow::Context;
use clap::Args;

/// Arguments of a controller process. The run and worker come from the environment that
/// `cosim run` sets (`COSIM_RUN`, `COSIM_WORKER`) unless given here.
#[derive(Debug, Clone, Args)]
pub struct ControllerArgs {
    /// Run id (default: $COSIM_RUN).
    #[arg(long)]
    pub run: Option<String>,
    /// Worker id (default: $COSIM_WORKER).
    #[arg(long)]
    pub worker: Option<u32>,
}

/// Serves the controller until shut down.
pub fn run(args: &ControllerArgs) -> anyhow::Result<()> {
    let opts = cosim_bus::shm::ServeOptions::from_env_or(args.run.as_deref(), args.worker)?;
    cosim_controller::serve(&opts).context("serving the controller")?;
    Ok(())
}
