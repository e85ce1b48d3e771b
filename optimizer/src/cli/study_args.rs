//! Flags shared by `cosim run`, `cosim eval` and `cosim bench`: a config file, then
//! overrides of single fields, then validation.

use crate::coordinator::{ControllerChoice, ObjectiveChoice, ReferenceKind, RunConfig, Transport};
use anyhow::Context;
use clap::Args;
use cosim_plant::model::BuiltinArm;
use cosim_swarm::Algorithm;
use std::path::PathBuf;

/// How a study is configured from the command line.
#[derive(Debug, Clone, Args)]
pub struct StudyArgs {
    /// TOML config file (print the defaults with `cosim config`).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Number of workers (plant + controller pairs).
    #[arg(long, short = 'w', value_name = "W")]
    pub workers: Option<usize>,
    /// Lanes per worker episode (particles simulated together, 1-256).
    #[arg(long, short = 'b', value_name = "B")]
    pub lanes: Option<usize>,
    /// How episodes reach the plants.
    #[arg(long, value_enum)]
    pub transport: Option<Transport>,
    /// Seed of the swarm.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Start this command as each worker's plant instead of the built-in one (shm only).
    /// It runs under `sh -c`, with COSIM_RUN and COSIM_WORKER set.
    #[arg(long, value_name = "CMD")]
    pub plant_cmd: Option<String>,
    /// Longest silence of a plant or controller within an episode, in milliseconds.
    #[arg(long, value_name = "MS")]
    pub step_timeout: Option<u64>,
    /// Longest wait for worker processes to start, in milliseconds.
    #[arg(long, value_name = "MS")]
    pub startup_timeout: Option<u64>,
    /// Run id naming the run's shared-memory services and files (default: generated).
    #[arg(long, value_name = "ID")]
    pub run_id: Option<String>,
    /// Swarm algorithm.
    #[arg(long, value_enum)]
    pub algorithm: Option<Algorithm>,
    /// Initial swarm population.
    #[arg(long)]
    pub population: Option<usize>,
    /// Swarm iterations after the initial population.
    #[arg(long)]
    pub iterations: Option<usize>,
    /// Objectives to minimise.
    #[arg(long, value_enum)]
    pub objectives: Option<ObjectiveChoice>,
    /// Built-in arm (see [`BuiltinArm`]).
    #[arg(
        long,
        hide_possible_values = true,
        help = format!("Built-in arm: {}", BuiltinArm::joined(" or "))
    )]
    pub arm: Option<BuiltinArm>,
    /// Controller to tune.
    #[arg(long, value_enum)]
    pub controller: Option<ControllerChoice>,
    /// Reference trajectory.
    #[arg(long, value_enum)]
    pub reference: Option<ReferenceKind>,
    /// Episode length in seconds.
    #[arg(long)]
    pub duration: Option<f64>,
}

impl StudyArgs {
    /// The effective, validated config.
    pub fn to_config(&self) -> anyhow::Result<RunConfig> {
        let mut c = match &self.config {
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .with_context(|| format!("reading config {}", path.display()))?;
                RunConfig::from_toml(&text)
                    .with_context(|| format!("in config {}", path.display()))?
            }
            None => RunConfig::default(),
        };
        let e = &mut c.ensemble;
        if let Some(w) = self.workers {
            e.workers = w;
        }
        if let Some(b) = self.lanes {
            e.lanes = b;
        }
        if let Some(t) = self.transport {
            e.transport = t;
        }
        if let Some(cmd) = &self.plant_cmd {
            e.plant_cmd = Some(cmd.clone());
        }
        if let Some(ms) = self.step_timeout {
            e.step_timeout_ms = ms;
        }
        if let Some(ms) = self.startup_timeout {
            e.startup_timeout_ms = ms;
        }
        if let Some(id) = &self.run_id {
            e.run_id = Some(id.clone());
        }
        if e.plant_cmd.is_some() && e.transport == Transport::Inproc {
            anyhow::bail!(
                "--plant-cmd needs --transport shm: an in-process run has no plant processes"
            );
        }
        if let Some(s) = self.seed {
            c.seed = s;
        }
        if let Some(a) = self.algorithm {
            c.swarm.algorithm = a;
        }
        if let Some(p) = self.population {
            c.swarm.population = p;
        }
        if let Some(i) = self.iterations {
            c.swarm.iterations = Some(i);
        }
        if let Some(o) = self.objectives {
            c.study.objectives = o;
        }
        if let Some(arm) = self.arm {
            c.study.arm = arm;
        }
        if let Some(ctrl) = self.controller {
            c.study.controller = ctrl;
        }
        if let Some(r) = self.reference {
            c.study.reference.kind = r;
        }
        if let Some(d) = self.duration {
            c.study.duration = d;
        }
        c.validate()?;
        Ok(c)
    }
}
