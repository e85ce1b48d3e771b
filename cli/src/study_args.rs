//! Flags shared by `cosim run`, `cosim eval` and `cosim config`: a preset, a config file
//! layered on it, then overrides of single fields, then validation (the order is
//! documented in `coordinator::preset`).

use anyhow::Context;
use clap::Args;
use cosim_model::model::BuiltinArm;
use cosim_optimizer::coordinator::{
    ControllerChoice, ObjectiveList, ReferenceKind, RunConfig, Transport,
};
use cosim_swarm::Algorithm;
use std::path::PathBuf;

/// How a study is configured from the command line.
#[derive(Debug, Clone, Default, Args)]
pub struct StudyArgs {
    /// Preset study the config starts from: quick (the default), paper or single-joint
    /// (print one with `cosim config --preset NAME`).
    #[arg(long, value_name = "NAME")]
    pub preset: Option<String>,
    /// TOML config file, layered on the preset: keys it sets override the preset's,
    /// flags override both (print the effective config with `cosim config`).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// A config given as text instead of a file, layered where `--config`'s file is: its
    /// name (for messages) and its TOML. Not a flag: how a program that embeds cosim (the
    /// Python package) hands over a config it holds.
    #[arg(skip)]
    pub config_text: Option<(String, String)>,
    /// Number of workers (plant + controller pairs); 0 with --connect or --hosts: only
    /// remote hosts run episodes.
    #[arg(long, short = 'w', value_name = "W", value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(0..=cosim_bus::MAX_WORKERS as u64))]
    pub workers: Option<usize>,
    /// Lanes per worker episode (particles simulated together, 1-256).
    #[arg(long, short = 'b', value_name = "B", value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=cosim_bus::MAX_LANES as u64))]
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
    #[arg(long, value_name = "MS", value_parser = clap::builder::RangedU64ValueParser::<u64>::new().range(1..=cosim_optimizer::coordinator::MAX_TIMEOUT_MS))]
    pub step_timeout: Option<u64>,
    /// Longest wait for worker processes to start, in milliseconds.
    #[arg(long, value_name = "MS", value_parser = clap::builder::RangedU64ValueParser::<u64>::new().range(1..=cosim_optimizer::coordinator::MAX_TIMEOUT_MS))]
    pub startup_timeout: Option<u64>,
    /// Run id naming the run's shared-memory services and files (default: generated).
    #[arg(long, value_name = "ID")]
    pub run_id: Option<String>,
    /// A `cosim host` agent to serve the run too, by its Zenoh endpoint
    /// (`tcp/10.0.0.2:7447`, `tls/lab-pc:7447`); repeat for several.
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// A Zenoh config file (JSON5) for the connection to the hosts: their endpoints, TLS
    /// certificates, user and password.
    #[arg(long = "hosts", value_name = "FILE")]
    pub hosts_file: Option<PathBuf>,
    /// Longest wait for a host while nothing serves the run, and for a host to load the
    /// study, in milliseconds (default 30000).
    #[arg(long, value_name = "MS", value_parser = clap::builder::RangedU64ValueParser::<u64>::new().range(1..=cosim_optimizer::coordinator::MAX_TIMEOUT_MS))]
    pub host_timeout: Option<u64>,
    /// Swarm algorithm.
    #[arg(long, value_enum)]
    pub algorithm: Option<Algorithm>,
    /// Readings of the paper the swarm takes: `tuned` (default; each mechanism scaled to
    /// act within the run) or `paper` (Table 5 and the equations as printed, nothing
    /// else).
    #[arg(long, value_enum)]
    pub readings: Option<cosim_swarm::Readings>,
    /// Initial swarm population. Outside the config's dynamic range
    /// (`[swarm.dynamic]` min_population..=max_population) the range moves to N/2..=2N,
    /// the quick preset's rule.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(2..=cosim_optimizer::coordinator::MAX_POPULATION as u64))]
    pub population: Option<usize>,
    /// Swarm iterations after the initial population.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(0..=cosim_optimizer::coordinator::MAX_ITERATIONS as u64))]
    pub iterations: Option<usize>,
    /// Objectives to minimise, in order (`itae,torque_norm`): a report's point A is the
    /// front's least in the first, C in the last. The help names them from the objective
    /// table.
    #[arg(
        long,
        value_name = "NAMES",
        value_parser = ObjectiveList::parse,
        help = objectives_help(),
        long_help = objectives_help()
    )]
    pub objectives: Option<ObjectiveList>,
    /// Built-in arm (see [`BuiltinArm`]).
    #[arg(
        long,
        hide_possible_values = true,
        help = format!("Built-in arm: {}", BuiltinArm::joined(" or "))
    )]
    pub arm: Option<BuiltinArm>,
    /// Your own arm instead of a built-in one: a model file (TOML, or URDF if it ends in
    /// .urdf) with every joint's limits and every link's inertial.
    #[arg(long, value_name = "FILE", conflicts_with = "arm")]
    pub model: Option<std::path::PathBuf>,
    /// The URDF link the chain ends at (needed when it has several leaves: `--tip tool0`).
    #[arg(long, value_name = "LINK", requires = "model")]
    pub tip: Option<String>,
    /// The URDF link the chain starts at; default: the root.
    #[arg(long, value_name = "LINK", requires = "model")]
    pub base: Option<String>,
    /// Controller to tune.
    #[arg(long, value_enum)]
    pub controller: Option<ControllerChoice>,
    /// Reference trajectory.
    #[arg(long, value_enum)]
    pub reference: Option<ReferenceKind>,
    /// The plant's physics engine: rigid (the default; reduced-coordinate rigid-body
    /// dynamics, RK4) or rapier (rapier3d's multibody, semi-implicit Euler; about 8x
    /// slower, and first order: its objectives carry integration error).
    #[arg(long, value_enum)]
    pub plant_engine: Option<cosim_plant::PlantEngine>,
    /// An FMU as the plant (`study.fmu.file`): FMI 3.0, co-simulation, one instance per
    /// lane, mapped by `[study.fmu.map]` (default: cosim's own FMU's names). The arm
    /// (--arm, --model) still gives the tool path and the report, and its DOF.
    #[arg(long, value_name = "FILE", conflicts_with = "plant_engine")]
    pub plant_fmu: Option<std::path::PathBuf>,
    /// Episode length in seconds.
    #[arg(long, value_parser = crate::args::positive, allow_negative_numbers = true, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Gravity in the arm's base frame, m/s² (`study.gravity`): `0,0,-9.81` is Earth's with
    /// the base's z up, `0,0,0` none. Default: none for a built-in arm, Earth's for --model.
    #[arg(long, value_name = "X,Y,Z", value_parser = crate::args::vector3, allow_hyphen_values = true)]
    pub gravity: Option<[f64; 3]>,
}

/// `--objectives`' help: the names of the objective table.
fn objectives_help() -> String {
    format!(
        "Objectives to minimise, in order, separated by commas: 1 to {} of {} (e.g. itae,effort; itae-effort as before)",
        cosim_swarm::problem::MAX_OBJECTIVES,
        cosim_controller::objectives::Objective::NAMES.join(", ")
    )
}

/// The text of the config file `path` (`--config`), refused unread if it is not a regular
/// file or is larger than a config may be, and refused if it sets nothing.
pub fn read_config_file(path: &std::path::Path) -> anyhow::Result<String> {
    let text = cosim_model::files::read_text(
        path,
        cosim_model::files::MAX_TEXT_BYTES,
        "a config",
        "give a TOML config file (`cosim config` prints one)",
    )
    .map_err(|e| match e.kind() {
        // Refused unread (a special file, or too large): the reason, after the file's name.
        std::io::ErrorKind::InvalidInput => {
            anyhow::anyhow!("config file {}: {e}", path.display())
        }
        _ => {
            anyhow::Error::new(e).context(format!("could not read config file {}", path.display()))
        }
    })?;
    if toml::from_str::<toml::Table>(&text).is_ok_and(|t| t.is_empty()) {
        anyhow::bail!(
            "config file {} sets nothing (it is empty or only comments): give the keys to change (`cosim config` prints them all), or leave out --config",
            path.display()
        );
    }
    Ok(text)
}

impl StudyArgs {
    /// The effective, validated config.
    pub fn to_config(&self) -> anyhow::Result<RunConfig> {
        let file = match (&self.config, &self.config_text) {
            (Some(_), Some(_)) => {
                anyhow::bail!("give a config file or a config text, not both")
            }
            (None, Some((name, text))) => Some((name.clone(), text.clone())),
            (Some(path), None) => Some((path.display().to_string(), read_config_file(path)?)),
            (None, None) => None,
        };
        let c = cosim_optimizer::coordinator::preset::layered_config(
            self.preset.as_deref(),
            file.as_ref().map(|(p, t)| (p.as_str(), t.as_str())),
        );
        let c = match (&file, c) {
            (Some((name, _)), Err(e)) if e.field.contains(name.as_str()) => {
                anyhow::bail!("config file {name}: {}", e.reason)
            }
            (_, c) => c?,
        };
        let preset = self
            .preset
            .as_deref()
            .unwrap_or(cosim_optimizer::coordinator::preset::DEFAULT_PRESET);
        match &file {
            Some((name, _)) => self.apply(c).with_context(|| {
                format!("in config {name} (layered on preset {preset}, flags on top)")
            }),
            None => self.apply(c),
        }
    }

    /// Whether any flag overrides a config value (beyond `--preset` and `--config`).
    pub fn has_overrides(&self) -> bool {
        let bare = StudyArgs {
            preset: self.preset.clone(),
            config: self.config.clone(),
            config_text: self.config_text.clone(),
            ..StudyArgs::default()
        };
        format!("{self:?}") != format!("{bare:?}")
    }

    /// The flags that change the study, the swarm or the seed (everything but the
    /// ensemble's), by their spelling: what a resumed run may not change.
    pub fn study_flags(&self) -> Vec<&'static str> {
        let given = [
            ("--preset", self.preset.is_some()),
            (
                "--config",
                self.config.is_some() || self.config_text.is_some(),
            ),
            ("--seed", self.seed.is_some()),
            ("--algorithm", self.algorithm.is_some()),
            ("--readings", self.readings.is_some()),
            ("--population", self.population.is_some()),
            ("--iterations", self.iterations.is_some()),
            ("--objectives", self.objectives.is_some()),
            ("--arm", self.arm.is_some()),
            ("--model", self.model.is_some()),
            ("--controller", self.controller.is_some()),
            ("--reference", self.reference.is_some()),
            ("--duration", self.duration.is_some()),
            ("--plant-engine", self.plant_engine.is_some()),
            ("--plant-fmu", self.plant_fmu.is_some()),
            ("--gravity", self.gravity.is_some()),
        ];
        given.iter().filter(|g| g.1).map(|g| g.0).collect()
    }

    /// Applies the ensemble's flags (workers, lanes, transport, plant command, timeouts,
    /// run id) to `c`.
    pub fn apply_ensemble(&self, c: &mut RunConfig) -> anyhow::Result<()> {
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
        if !self.connect.is_empty() {
            e.connect = self.connect.clone();
        }
        if let Some(path) = &self.hosts_file {
            if !path.is_file() {
                anyhow::bail!(
                    "--hosts {}: no such file (a Zenoh config file, JSON5)",
                    path.display()
                );
            }
            e.hosts_file = Some(std::fs::canonicalize(path).unwrap_or_else(|_| path.clone()));
        }
        if let Some(ms) = self.host_timeout {
            e.host_timeout_ms = Some(ms);
        }

        if e.plant_cmd.is_some() && e.transport == Transport::Inproc {
            anyhow::bail!(
                "--plant-cmd needs --transport shm: an in-process run has no plant processes"
            );
        }
        Ok(())
    }

    /// `base` with these flags applied (not the preset or config file), bounds resolved
    /// and validated.
    pub fn apply(&self, base: RunConfig) -> anyhow::Result<RunConfig> {
        let mut c = base;
        self.apply_ensemble(&mut c)?;
        if let Some(s) = self.seed {
            c.seed = s;
        }
        if let Some(a) = self.algorithm {
            c.swarm.algorithm = a;
        }
        if let Some(r) = self.readings {
            c.swarm.readings = r;
        }
        if let Some(p) = self.population {
            c.swarm.population = p;
            let d = &mut c.swarm.dynamic;
            if p < d.min_population || p > d.max_population {
                d.min_population = (p / 2).max(1);
                d.max_population = p.saturating_mul(2);
            }
        }
        if let Some(i) = self.iterations {
            c.swarm.iterations = Some(i);
        }
        if let Some(o) = &self.objectives {
            c.study.objectives = o.clone();
        }
        if let Some(arm) = self.arm {
            c.study.arm = arm;
            c.study.model = None;
        }
        if let Some(m) = &self.model {
            // Absolute, so that result.json names the file from any directory (`cosim
            // report`, `cosim eval --params-file`); a missing file is reported below.
            c.study.model = Some(std::fs::canonicalize(m).unwrap_or_else(|_| m.clone()));
            c.study.tip = self.tip.clone();
            c.study.base = self.base.clone();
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
        if let Some(e) = self.plant_engine {
            c.study.plant_engine = e;
            c.study.fmu = None;
        }
        if let Some(file) = &self.plant_fmu {
            // Absolute, as --model's: result.json names the file from any directory.
            let file = std::fs::canonicalize(file).unwrap_or_else(|_| file.clone());
            let map = c.study.fmu.take().map(|f| f.map).unwrap_or_default();
            c.study.fmu = Some(cosim_fmu::plant::FmuSource { file, map });
        }
        if let Some(g) = self.gravity {
            c.study.gravity = Some(g);
        }
        c.validate()?;
        let arm = c
            .study
            .arm_model()
            .map_err(|e| anyhow::anyhow!("config: study.model: {e}"))?;
        c.study.bounds = c
            .study
            .bounds
            .resolved(&arm, c.study.dt)
            .map_err(|(field, reason)| anyhow::anyhow!("config: {field}: {reason}"))?;
        Ok(c)
    }
}
