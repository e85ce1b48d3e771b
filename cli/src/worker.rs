//! `cosim plant` and `cosim controller`: the worker processes `cosim run` starts (the same
//! code as the `cosim-plant` and `cosim-controller` binaries).

/// Runs a plant process.
pub fn run_plant(args: crate::plant::PlantArgs) -> anyhow::Result<()> {
    crate::plant::run(&args)
}

/// Runs a controller process.
pub fn run_controller(args: crate::controller::ControllerArgs) -> anyhow::Result<()> {
    crate::controller::run(&args)
}
