//! The command line of a plant process (`cosim-plant`, and `cosim plant`).

use anyhow::Context;
use clap::Args;
use cosim_model::model::BuiltinArm;
use cosim_plant::{serve, EngineOptions, PlantEngine, PlantSpec};

/// Arguments of a plant process. The run and worker come from the environment that
/// `cosim run` sets (`COSIM_RUN`, `COSIM_WORKER`) unless given here.
#[derive(Debug, Clone, Args)]
pub struct PlantArgs {
    /// Built-in arm to simulate (see [`BuiltinArm`]).
    #[arg(
        long,
        default_value_t = BuiltinArm::SingleJoint,
        hide_possible_values = true,
        help = format!("Built-in arm to simulate: {}", BuiltinArm::joined(" or "))
    )]
    pub arm: BuiltinArm,
    /// The arm as JSON (an `ArmModel`), instead of --arm: how `cosim run --model FILE`
    /// hands every plant the same arm by content.
    #[arg(long, value_name = "JSON", conflicts_with = "arm")]
    pub model_json: Option<String>,
    /// Physics engine: rigid (the default; reduced coordinates, RK4) or rapier
    /// (rapier3d's multibody, the reference).
    #[arg(long, value_enum, default_value_t = PlantEngine::default())]
    pub plant_engine: PlantEngine,
    /// Physics steps (rapier) or RK4 steps (rigid) per control period.
    #[arg(long, default_value_t = 1, value_parser = clap::builder::RangedU64ValueParser::<u32>::new().range(1..=cosim_bus::MAX_SUBSTEPS as u64))]
    pub substeps: u32,
    /// Do not enforce joint ranges.
    #[arg(long)]
    pub no_joint_limits: bool,
    /// Run id (default: $COSIM_RUN).
    #[arg(long)]
    pub run: Option<String>,
    /// Worker id (default: $COSIM_WORKER).
    #[arg(long)]
    pub worker: Option<u32>,
}

impl PlantArgs {
    /// The engine and options these flags give (the inverse of
    /// [`cosim_plant::PlantSpec::args`]).
    pub fn spec(&self) -> PlantSpec {
        PlantSpec {
            engine: self.plant_engine,
            options: EngineOptions {
                substeps: self.substeps,
                joint_limits: !self.no_joint_limits,
            },
        }
    }
}

/// Serves the arm the arguments name until shut down.
pub fn run(args: &PlantArgs) -> anyhow::Result<()> {
    let opts = cosim_bus::shm::ServeOptions::from_env_or(args.run.as_deref(), args.worker)?;
    anyhow::ensure!(args.substeps >= 1, "--substeps must be at least 1");
    let model = match &args.model_json {
        None => args.arm.model(),
        Some(text) => serde_json::from_str::<cosim_model::model::ArmModel>(text)
            .context("--model-json is not an arm model (the JSON `cosim run` sends)")?,
    };
    let plant = args
        .spec()
        .build(model)
        .with_context(|| format!("building the {} plant", args.plant_engine))?;
    serve(plant, &opts).context("serving the plant")?;
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        args: PlantArgs,
    }

    #[test]
    fn plant_process_takes_the_rigid_engine_by_default() {
        let parse = |line: &[&str]| {
            Cli::try_parse_from(std::iter::once("cosim-plant").chain(line.iter().copied()))
        };
        assert_eq!(parse(&[]).unwrap().args.plant_engine, PlantEngine::Rigid);
        let rapier = parse(&["--plant-engine", "rapier", "--substeps", "2"])
            .unwrap()
            .args;
        assert_eq!(rapier.plant_engine, PlantEngine::Rapier);
        assert_eq!(rapier.substeps, 2);
        assert!(parse(&["--plant-engine", "mujoco"]).is_err());
    }
}
