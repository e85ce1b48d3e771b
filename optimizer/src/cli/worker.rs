//! `cosim plant` and `cosim controller`: the worker processes `cosim run` starts (the same
//! code as the `cosim-plant` and `cosim-controller` binaries).

/// Runs a plant process.
pub fn run_plant(args: cosim_plant::cli::PlantArgs) -> anyhow::Result<()> {
    cosim_plant::cli::run(&args)
}

/// Runs a controller process.
pub fn run_controller(args: cosim_controller::cli::ControllerArgs) -> anyhow::Result<()> {
    cosim_controller::cli::run(&args)
}
