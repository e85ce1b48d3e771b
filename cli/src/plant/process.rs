//! The command line of a plant process (`cosim-plant`, and `cosim plant`).

use anyhow::Context;
use clap::Args;
use cosim_fmu::plant::{FmuSource, PlantSource};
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
    /// An FMU (FMI 3.0, co-simulation) as the plant instead of an engine: one instance per
    /// lane; the arm (--arm, --model-json) gives its DOF.
    #[arg(long, value_name = "FILE", conflicts_with = "plant_engine")]
    pub plant_fmu: Option<std::path::PathBuf>,
    /// The FMU's mapping table as JSON (what `cosim run` sends; `[study.fmu.map]`).
    #[arg(long, value_name = "JSON", requires = "plant_fmu")]
    pub fmu_map: Option<String>,
    /// Physics steps (rapier), RK4 steps (rigid) or FMU steps per control period.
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

    /// The plant these flags give: the FMU's, or the engine's (the inverse of
    /// [`PlantSource::args`]).
    pub fn source(&self) -> anyhow::Result<PlantSource> {
        Ok(match &self.plant_fmu {
            None => PlantSource::Engine(self.spec()),
            Some(file) => PlantSource::Fmu {
                source: FmuSource {
                    file: file.clone(),
                    map: match &self.fmu_map {
                        None => Default::default(),
                        Some(json) => serde_json::from_str(json).context(
                            "--fmu-map is not a mapping table (the JSON `cosim run` sends)",
                        )?,
                    },
                },
                substeps: self.substeps,
            },
        })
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
    let source = args.source()?;
    let what = match &args.plant_fmu {
        Some(file) => format!("the FMU {}", file.display()),
        None => format!("the {} plant", args.plant_engine),
    };
    let plant = source
        .build(model)
        .map_err(anyhow::Error::msg)
        .with_context(|| format!("building {what}"))?;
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
