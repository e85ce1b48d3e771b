//! The run configuration: every default in one TOML-(de)serialisable tree, validated at
//! the edge (`cosim run --config FILE`; `cosim config` prints the defaults).

use super::bounds::BoundsConfig;
use cosim_controller::objectives::Objective;
use cosim_model::model::BuiltinArm;
use cosim_swarm::SwarmConfig;
use serde::{Deserialize, Serialize};

/// Everything a study needs. Same config and seed: the same result file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    /// Seed of the swarm's generator. Default 1.
    pub seed: u64,
    /// What is simulated and optimised.
    pub study: StudyConfig,
    /// The swarm.
    pub swarm: SwarmConfig,
    /// How evaluations are farmed out.
    pub ensemble: EnsembleConfig,
}

impl Default for RunConfig {
    fn default() -> Self {
        let swarm = SwarmConfig {
            algorithm: cosim_swarm::Algorithm::Pso,
            population: 24,
            iterations: Some(12),
            ..SwarmConfig::default()
        };
        Self {
            seed: 1,
            study: StudyConfig::default(),
            swarm,
            ensemble: EnsembleConfig::default(),
        }
    }
}

/// Which controller the swarm tunes (also `--controller`: each variant's first line is
/// its help).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum ControllerChoice {
    /// PID per joint.
    ///
    /// The decision vector is `[kp, ki, kd]` per joint.
    Pid,
    /// Fuzzy PID per joint.
    ///
    /// The fuzzy PID of §2.3.2; the decision vector is the fuzzy-PID layout of the groups
    /// in `study.fuzzy` (see `cosim_controller::params`).
    FuzzyPid,
}

/// What of the fuzzy PID the swarm moves (the rest keeps the paper's values: Table 2,
/// unit scale factors, base gains 100 / 10 / 10).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FuzzyStudyConfig {
    /// Free groups. Default: scale factors, rule weights and base gains.
    pub groups: cosim_controller::ParamGroups,
    /// One set of scale factors for all joints. Default true.
    pub shared_scales: bool,
    /// How the membership-function vertices are encoded when `placement` is free:
    /// `sorted` (a partition in term order, the default) or `free` (unsorted, up to
    /// 1.25 D, as the paper's Table 6; see `cosim_controller::params`).
    pub vertices: cosim_controller::Vertices,
}

impl Default for FuzzyStudyConfig {
    fn default() -> Self {
        let groups = cosim_controller::ParamGroups {
            placement: false,
            consequents: false,
            ..cosim_controller::ParamGroups::ALL
        };
        Self {
            groups,
            shared_scales: true,
            vertices: cosim_controller::Vertices::Sorted,
        }
    }
}

/// Shape of the reference trajectory (also `--reference`: each variant's first line is
/// its help).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum ReferenceKind {
    /// Minimum-jerk move per joint.
    ///
    /// Per joint, a minimum-jerk move from rest at 0 by `amplitude` over `move_time`,
    /// then hold.
    Quintic,
    /// The tool on the built-in Cartesian circle (6-joint arms).
    ///
    /// The circle is run at `speed_mm_s`, through IK (see `cosim_model::trajectory`).
    Cartesian,
    /// The joint-space ramp to cruise speed (§3.1).
    ///
    /// The joint-space ramp-to-cruise of §3.1, at `speed_mm_s`.
    Ramp,
}

/// What the swarm minimises: which of the objectives every evaluation reports
/// (`cosim_controller::objectives::Objective`) it sees, in order (also `--objectives`:
/// each variant's first line is its help).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum ObjectiveChoice {
    /// ITAE only.
    ///
    /// The ITAE of the joint error, summed over joints (one objective).
    Itae,
    /// ITAE and effort (Pareto front).
    ///
    /// The ITAE and the integral of |torque| (two objectives, a Pareto front).
    ItaeEffort,
}

impl ObjectiveChoice {
    /// The objectives the swarm minimises, in the order it sees them.
    pub fn minimised(self) -> &'static [Objective] {
        match self {
            Self::Itae => &[Objective::Itae],
            Self::ItaeEffort => &[Objective::Itae, Objective::Effort],
        }
    }

    /// Number of objectives the swarm sees.
    pub fn count(self) -> usize {
        self.minimised().len()
    }
}

/// The reference the joints track.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReferenceConfig {
    /// Shape. Default quintic.
    pub kind: ReferenceKind,
    /// Tool speed of the Cartesian and ramp references (mm/s). Default 180 (§3.1).
    pub speed_mm_s: f64,
    /// Move per joint (rad); one value applies to every joint. Default [1.0].
    pub amplitude: Vec<f64>,
    /// Duration of the move (s). Default 1.0.
    pub move_time: f64,
    /// The Cartesian circle's home pose (deg, one per joint): its tool point is the
    /// circle's centre. Default: the paper's on the paper arm, else derived from the model
    /// (`cosim_model::trajectory::CircleSpec::for_chain`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub home_deg: Option<Vec<f64>>,
    /// The Cartesian circle's radius (mm). Default 100 (a fifth of the reach on a small arm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_mm: Option<f64>,
}

impl Default for ReferenceConfig {
    fn default() -> Self {
        Self {
            kind: ReferenceKind::Quintic,
            speed_mm_s: 180.0,
            amplitude: vec![1.0],
            move_time: 1.0,
            home_deg: None,
            radius_mm: None,
        }
    }
}

/// The simulated closed loop.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StudyConfig {
    /// Built-in arm. Default "single-joint". Unused when `model` is given.
    pub arm: BuiltinArm,
    /// The user's own arm: a model file (TOML, or URDF if it ends in `.urdf`), read once by
    /// the coordinator and sent to every plant process by content. Replaces `arm`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<std::path::PathBuf>,
    /// A URDF model's tip link (its tool frame); needed when it has several leaf links.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip: Option<String>,
    /// A URDF model's base link; default: its root.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<String>,
    /// Controller tuned. Default pid.
    pub controller: ControllerChoice,
    /// Objectives minimised. Default itae.
    pub objectives: ObjectiveChoice,
    /// Control period (s). Default 0.001.
    pub dt: f64,
    /// Episode length (s). Default 2.0.
    pub duration: f64,
    /// Physics steps per control period (rapier), or RK4 steps (rigid). Default 1.
    pub substeps: u32,
    /// The plant's physics engine: `rigid` (reduced-coordinate rigid-body dynamics, RK4;
    /// the default) or `rapier` (rapier3d's multibody, semi-implicit Euler; the reference
    /// the rigid plant is checked against). Default rigid.
    pub plant_engine: cosim_plant::PlantEngine,
    /// The reference trajectory.
    pub reference: ReferenceConfig,
    /// Search bounds (`[study.bounds]`): PID gains, fuzzy base gains, scale factors and
    /// domains. Default: derived from the arm (see `bounds`' module docs); `cosim config`
    /// prints the effective values.
    pub bounds: BoundsConfig,
    /// The fuzzy PID's free groups (controller = fuzzy-pid).
    pub fuzzy: FuzzyStudyConfig,
}

impl Default for StudyConfig {
    fn default() -> Self {
        Self {
            arm: BuiltinArm::SingleJoint,
            model: None,
            tip: None,
            base: None,
            controller: ControllerChoice::Pid,
            objectives: ObjectiveChoice::Itae,
            dt: 0.001,
            duration: 2.0,
            substeps: 1,
            plant_engine: cosim_plant::PlantEngine::Rigid,
            reference: ReferenceConfig::default(),
            bounds: BoundsConfig::default(),
            fuzzy: FuzzyStudyConfig::default(),
        }
    }
}

impl StudyConfig {
    /// Checks every study field against `arm`, the study's arm as it was read (on a
    /// `cosim host` agent, the arm the coordinator sent: the model file is not read).
    pub fn validate_for(&self, arm: &cosim_model::model::ArmModel) -> Result<(), RunConfigError> {
        let s = self;
        if !(s.dt > 0.0 && s.dt <= 0.1) {
            return Err(bad(
                "study.dt",
                format!("must be in (0, 0.1] s, got {}", s.dt),
            ));
        }
        if s.duration.is_nan() || s.duration <= 0.0 || s.steps() == 0 || s.steps() > 10_000_000 {
            return Err(bad(
                "study.duration",
                format!("must give 1 to 10^7 steps of dt, got {}", s.duration),
            ));
        }
        if s.substeps == 0 || s.substeps > 100 {
            return Err(bad("study.substeps", "must be 1 to 100"));
        }
        if s.reference.amplitude.is_empty() || !s.reference.amplitude.iter().all(|a| a.is_finite())
        {
            return Err(bad(
                "study.reference.amplitude",
                "needs one or more finite values (rad)",
            ));
        }
        if !(s.reference.speed_mm_s > 0.0 && s.reference.speed_mm_s < 10_000.0) {
            return Err(bad(
                "study.reference.speed_mm_s",
                "must be in (0, 10000) mm/s",
            ));
        }
        if !(s.reference.move_time.is_finite() && s.reference.move_time > 0.0) {
            return Err(bad(
                "study.reference.move_time",
                format!(
                    "must be a finite number of seconds > 0, got {}",
                    s.reference.move_time
                ),
            ));
        }
        if let Some(r) = s.reference.radius_mm {
            if !(r.is_finite() && r > 0.0 && r <= 10_000.0) {
                return Err(bad(
                    "study.reference.radius_mm",
                    format!(
                        "must be a positive number of mm, at most 10000, got {}",
                        cosim_model::show(r)
                    ),
                ));
            }
        }
        if let Some(h) = &s.reference.home_deg {
            if h.is_empty() || !h.iter().all(|v| v.is_finite()) {
                return Err(bad(
                    "study.reference.home_deg",
                    "needs one finite angle (deg) per joint",
                ));
            }
        }
        check_reference_against_arm(s, arm)?;
        let bounds = s
            .bounds
            .effective(arm, s.dt)
            .map_err(|(field, reason): (String, String)| bad(&field, reason))?;
        let ranges = bounds
            .gains
            .iter()
            .enumerate()
            .flat_map(|(j, g)| {
                ["kp", "ki", "kd"]
                    .into_iter()
                    .zip(g)
                    .map(move |(n, r)| (format!("study.bounds.{n}[{j}]"), *r))
            })
            .chain(
                ["ke", "kec", "kup", "kui", "kud"]
                    .into_iter()
                    .zip(bounds.scales)
                    .map(|(n, r)| (format!("study.bounds.scales ({n})"), r)),
            )
            .chain(std::iter::once((
                "study.bounds.domain".to_string(),
                bounds.domain,
            )));
        for (field, b) in ranges {
            let field: String = field;
            if !(b[0] >= 0.0 && b[1] > b[0] && b[1].is_finite()) {
                return Err(bad(
                    &field,
                    format!(
                        "must be [lo, hi] with 0 <= lo < hi, both finite, got [{}, {}]{}",
                        b[0],
                        b[1],
                        if b[0] > b[1] { ": swap the two" } else { "" }
                    ),
                ));
            }
            let most = if field == "study.bounds.domain" {
                MAX_DOMAIN
            } else {
                MAX_GAIN
            };
            if b[1] > most {
                return Err(bad(
                    &field,
                    format!(
                        "the upper bound {} is past any arm's need: at most {}",
                        cosim_model::show(b[1]),
                        cosim_model::show(most)
                    ),
                ));
            }
        }
        if bounds.domain[0] <= 0.0 {
            return Err(bad("study.bounds.domain", "the lower bound must be > 0"));
        }
        Ok(())
    }

    /// The arm the study simulates: the model file's (checked for everything a simulation
    /// needs), or the built-in arm's. The error says what is wrong, in words.
    pub fn arm_model(&self) -> Result<cosim_model::model::ArmModel, String> {
        let Some(path) = &self.model else {
            return Ok(self.arm.model());
        };
        let urdf = cosim_model::urdf::UrdfImport {
            tip_link: self.tip.clone(),
            base_link: self.base.clone(),
            ..cosim_model::urdf::UrdfImport::default()
        };
        let model = cosim_model::model_file::load_model_with(path, &urdf)
            .map_err(|e| cosim_bus::logging::error_line(&e))?;
        model.validate().map_err(|e| {
            format!(
                "{}: {e}; a study simulates the arm, so it needs every joint's limits and every link's inertial",
                path.display()
            )
        })?;
        Ok(model)
    }

    /// The arm's name for reports: the built-in name, or the model's with its file.
    pub fn arm_label(&self) -> String {
        match &self.model {
            None => self.arm.name().to_string(),
            Some(p) => match self.arm_model() {
                Ok(m) => format!("{} (from {})", m.name, p.display()),
                Err(_) => p.display().to_string(),
            },
        }
    }

    /// Number of control steps of one episode.
    pub fn steps(&self) -> usize {
        (self.duration / self.dt).round() as usize
    }
}

/// How episodes reach plants (also `--transport`: each variant's first line is its help).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Transport {
    /// Worker processes over iceoryx2 shared memory.
    ///
    /// A plant and a controller process per worker, exchanging states and torques over
    /// iceoryx2 shared memory.
    Shm,
    /// Plant and controller on one thread per worker.
    ///
    /// The plant and the controller are called in turn on the worker's thread.
    Inproc,
}

/// The workers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnsembleConfig {
    /// Transport. Default shm.
    pub transport: Transport,
    /// Number of workers. Default: the cores this process may run on (its CPU affinity
    /// mask), at most 64.
    pub workers: usize,
    /// Most lanes per worker episode (particles simulated together). A batch is split
    /// into episodes of at most this many lanes, and into no fewer episodes than there
    /// are workers (so every worker gets work). Default 64 (the best or near-best
    /// throughput in `cosim bench` on both built-in arms).
    pub lanes: usize,
    /// Command started as each worker's plant instead of the built-in one (shm only).
    pub plant_cmd: Option<String>,
    /// Longest silence of a peer within an episode (ms). Default 5000.
    pub step_timeout_ms: u64,
    /// Longest wait for worker processes to announce themselves (ms). Default 10000.
    pub startup_timeout_ms: u64,
    /// Pin worker w's plant and controller together to core `w mod n` of the n cores of
    /// this process's affinity mask. Default true.
    pub pin_cores: bool,
    /// Run id naming the run's services and shared-memory files; default: generated,
    /// unique on this host.
    pub run_id: Option<String>,
    /// Re-runs of one episode whose worker died, fell silent or sent malformed samples
    /// (on freshly started processes each time): a budget per episode, not per run. An
    /// episode that fails every time is run again one particle at a time, and a particle
    /// that still fails is recorded as failed, with the reason; the run goes on (unless
    /// the failure came before the plant's first state, or every particle of a batch
    /// failed: then the worker, not the particles, is broken and the run fails).
    /// Default 2.
    pub restarts: u32,
    /// Zenoh endpoints of `cosim host` agents that serve the run beside (or instead of)
    /// the local workers, e.g. `tcp/10.0.0.2:7447`. Default none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub connect: Vec<String>,
    /// A Zenoh config file for the connection to the hosts (endpoints, TLS certificates,
    /// user and password); `connect` adds to its endpoints. Default none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hosts_file: Option<std::path::PathBuf>,
    /// Longest wait for a host while nothing serves the run (no local worker and no host
    /// alive), and for a host's study to load (ms). Default 30000.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub host_timeout_ms: Option<u64>,
}

impl EnsembleConfig {
    /// Whether the run is served by remote hosts too.
    pub fn has_hosts(&self) -> bool {
        !self.connect.is_empty() || self.hosts_file.is_some()
    }

    /// [`Self::host_timeout_ms`] or its default.
    pub fn host_timeout(&self) -> std::time::Duration {
        std::time::Duration::from_millis(self.host_timeout_ms.unwrap_or(30_000))
    }
}

impl Default for EnsembleConfig {
    fn default() -> Self {
        Self {
            transport: Transport::Shm,
            workers: super::process::affinity_cores().len().clamp(1, 64),
            lanes: 64,
            plant_cmd: None,
            step_timeout_ms: 5000,
            startup_timeout_ms: 10000,
            pin_cores: true,
            run_id: None,
            restarts: 2,
            connect: Vec::new(),
            hosts_file: None,
            host_timeout_ms: None,
        }
    }
}

/// The largest swarm population (and dynamic range) a study accepts.
pub const MAX_POPULATION: usize = 100_000;

/// The most swarm iterations a study accepts.
pub const MAX_ITERATIONS: usize = 1_000_000;

/// The most evaluations a study may plan (every one is kept in memory and in
/// `result.json`).
pub const MAX_EVALUATIONS: u64 = 100_000_000;

/// The largest upper bound of a gain or scale factor a config may give.
pub const MAX_GAIN: f64 = 1e9;

/// The largest upper bound of a membership domain a config may give.
pub const MAX_DOMAIN: f64 = 1e3;

/// The longest timeout a config may give (ms): a day.
pub const MAX_TIMEOUT_MS: u64 = 86_400_000;

/// The most restarts of a worker a config may allow.
pub const MAX_RESTARTS: u32 = 100;

/// A config value out of range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("config: {field}: {reason}")]
pub struct RunConfigError {
    /// Dotted field name (`ensemble.lanes`).
    pub field: String,
    /// What is wrong and what is allowed.
    pub reason: String,
}

fn bad(field: &str, reason: impl Into<String>) -> RunConfigError {
    RunConfigError {
        field: field.into(),
        reason: reason.into(),
    }
}

/// The reference's per-joint lists against the arm: `amplitude` holds one value (every
/// joint) or one per joint, and a quintic move by it stays within each joint's range (it
/// starts at 0); `home_deg` holds one angle per joint.
fn check_reference_against_arm(
    s: &StudyConfig,
    arm: &cosim_model::model::ArmModel,
) -> Result<(), RunConfigError> {
    let dof = arm.dof();
    let r = &s.reference;
    if r.amplitude.len() != 1 && r.amplitude.len() != dof {
        return Err(bad(
            "study.reference.amplitude",
            format!(
                "has {} values and the arm {dof} joint{}: give one value (for every joint) or {dof}",
                r.amplitude.len(),
                if dof == 1 { "" } else { "s" }
            ),
        ));
    }
    if let Some(h) = &r.home_deg {
        if h.len() != dof {
            return Err(bad(
                "study.reference.home_deg",
                format!(
                    "has {} angles and the arm {dof} joints: give one per joint (deg)",
                    h.len()
                ),
            ));
        }
    }
    if let (Some(h), ReferenceKind::Cartesian) = (&r.home_deg, r.kind) {
        for ((j, joint), deg) in arm.joints.iter().enumerate().zip(h) {
            let [lo, hi] = joint.range;
            if !(lo..=hi).contains(&deg.to_radians()) {
                return Err(bad(
                    &format!("study.reference.home_deg[{j}]"),
                    format!(
                        "{} deg is outside joint `{}`'s range [{:.1}, {:.1}] deg: give a home pose within the joint ranges",
                        cosim_model::show(*deg),
                        joint.name,
                        lo.to_degrees(),
                        hi.to_degrees()
                    ),
                ));
            }
        }
    }
    if r.kind != ReferenceKind::Quintic {
        return Ok(());
    }
    for (j, joint) in arm.joints.iter().enumerate() {
        let a = r
            .amplitude
            .get(j)
            .or(r.amplitude.last())
            .copied()
            .unwrap_or(0.0);
        let [lo, hi] = joint.range;
        if a < lo || a > hi {
            return Err(bad(
                &format!("study.reference.amplitude[{j}]"),
                format!(
                    "a move by {} rad from 0 leaves joint `{}`'s range [{lo:.4}, {hi:.4}] rad ([{:.1}, {:.1}] deg): give a move within it (one value per joint if the joints differ)",
                    cosim_model::show(a),
                    joint.name,
                    lo.to_degrees(),
                    hi.to_degrees()
                ),
            ));
        }
    }
    Ok(())
}

impl RunConfig {
    /// Parses a TOML config; unknown keys are errors.
    pub fn from_toml(text: &str) -> Result<Self, RunConfigError> {
        let config: Self = toml::from_str(text).map_err(|e| bad("(file)", e.to_string()))?;
        config.validate()?;
        Ok(config)
    }

    /// The config as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), RunConfigError> {
        self.swarm
            .validate()
            .map_err(|e| bad(&format!("swarm.{}", e.field), e.reason))?;
        let sw = &self.swarm;
        for (field, n) in [
            ("swarm.population", sw.population),
            ("swarm.dynamic.max_population", sw.dynamic.max_population),
        ] {
            if n > MAX_POPULATION {
                return Err(bad(
                    field,
                    format!("{n} is more particles than a study runs: at most {MAX_POPULATION}"),
                ));
            }
        }
        if sw.archive_size > MAX_POPULATION {
            return Err(bad(
                "swarm.archive_size",
                format!("must be 1 to {MAX_POPULATION}, got {}", sw.archive_size),
            ));
        }
        if sw.iterations.is_some_and(|i| i > MAX_ITERATIONS) {
            return Err(bad(
                "swarm.iterations",
                format!(
                    "must be 0 to {MAX_ITERATIONS}, got {:?}",
                    sw.iterations.unwrap_or(0)
                ),
            ));
        }
        if let Some(m) = sw.max_evals.filter(|&m| m as u64 > MAX_EVALUATIONS) {
            return Err(bad(
                "swarm.max_evals",
                format!("{m} is more evaluations than a study keeps (each is kept in result.json): at most {MAX_EVALUATIONS}"),
            ));
        }
        let planned = match sw.iterations {
            Some(i) => {
                let per = if sw.algorithm.is_dynamic() {
                    sw.dynamic.max_population.max(sw.population)
                } else {
                    sw.population
                };
                (sw.population as u64).saturating_add((i as u64).saturating_mul(per as u64))
            }
            None => sw.max_evals.unwrap_or(0) as u64,
        };
        if planned > MAX_EVALUATIONS && sw.max_evals.is_none_or(|m| m as u64 > MAX_EVALUATIONS) {
            return Err(bad(
                "swarm.iterations",
                format!("population and iterations plan up to {planned} evaluations, more than a study keeps (each is kept in result.json): at most {MAX_EVALUATIONS}; lower them, or set swarm.max_evals"),
            ));
        }
        let s = &self.study;
        if s.model.is_none() && (s.tip.is_some() || s.base.is_some()) {
            return Err(bad(
                "study.tip",
                "study.tip and study.base name links of a URDF model; give study.model (--model FILE) too",
            ));
        }
        let arm = s.arm_model().map_err(|e| bad("study.model", e))?;
        s.validate_for(&arm)?;
        let e = &self.ensemble;
        if (e.workers == 0 && !e.has_hosts()) || e.workers > 64 {
            return Err(bad(
                "ensemble.workers",
                format!(
                    "must be 1 to 64, got {} (0 only with hosts to serve the run: --connect or --hosts)",
                    e.workers
                ),
            ));
        }
        for endpoint in &e.connect {
            if !endpoint.contains('/') || endpoint.trim() != endpoint || endpoint.len() > 300 {
                return Err(bad(
                    "ensemble.connect",
                    format!("`{endpoint}` is not a Zenoh endpoint such as tcp/10.0.0.2:7447 or tls/host.lab:7447"),
                ));
            }
        }
        if let Some(ms) = e.host_timeout_ms {
            if ms == 0 || ms > MAX_TIMEOUT_MS {
                return Err(bad(
                    "ensemble.host_timeout_ms",
                    format!("must be 1 to {MAX_TIMEOUT_MS} ms (a day), got {ms}"),
                ));
            }
        }
        if cosim_bus::check_lane_count(e.lanes).is_err() {
            return Err(bad(
                "ensemble.lanes",
                format!("must be 1 to {}, got {}", cosim_bus::MAX_LANES, e.lanes),
            ));
        }
        for (field, ms) in [
            ("ensemble.step_timeout_ms", e.step_timeout_ms),
            ("ensemble.startup_timeout_ms", e.startup_timeout_ms),
        ] {
            if ms == 0 || ms > MAX_TIMEOUT_MS {
                return Err(bad(
                    field,
                    format!("must be 1 to {MAX_TIMEOUT_MS} ms (a day), got {ms}"),
                ));
            }
        }
        if e.restarts > MAX_RESTARTS {
            return Err(bad(
                "ensemble.restarts",
                format!("must be 0 to {MAX_RESTARTS}, got {}", e.restarts),
            ));
        }
        if let Some(id) = &e.run_id {
            cosim_bus::RunNamespace::new(id)
                .map_err(|err| bad("ensemble.run_id", err.to_string()))?;
        }
        if matches!(&e.plant_cmd, Some(c) if c.trim().is_empty()) {
            return Err(bad("ensemble.plant_cmd", "is empty"));
        }
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn defaults_round_trip_through_toml() {
        let c = RunConfig::default();
        c.validate().unwrap();
        assert_eq!(RunConfig::from_toml(&c.to_toml()).unwrap(), c);
    }

    #[test]
    fn bad_values_name_their_field() {
        let err = RunConfig::from_toml("[ensemble]\nlanes = 0\n").unwrap_err();
        assert_eq!(err.field, "ensemble.lanes");
        let err = RunConfig::from_toml("[study]\nbogus = 1\n").unwrap_err();
        assert!(err.reason.contains("bogus"), "{err}");
    }
}
