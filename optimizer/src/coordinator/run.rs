//! `run_study`: start the ensemble, run the swarm on the study, write `result.json`.

use super::checkpoint::{write_atomic, Journal, Resumed, RunDir};
use super::config::RunConfig;
#[cfg(feature = "hosts")]
use super::ensemble::result_timeout;
use super::ensemble::{Ensemble, EnsembleSetup};
use super::error::CoordinatorError;
use super::remote::HostsView;
#[cfg(feature = "hosts")]
use super::remote::{session::SessionSpec, wire::StudySetup, HostPool, RemoteStudy};
use super::study::{ensemble_setup, study_arm, ArmStudy, EvaluationRecord, Objectives};
use cosim_bus::Reference;
use cosim_swarm::problem::EvalStatus;
use cosim_swarm::{
    Checkpoint, Executor, IterationReport, Mechanisms, Outcome, SwarmError, TerminationReason,
};
use serde::{Deserialize, Serialize};
use std::path::Path;
#[cfg(feature = "hosts")]
use std::time::Duration;

/// The best controller found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Best {
    /// Its parameters.
    pub params: Vec<f64>,
    /// What its episode measured.
    pub objectives: Objectives,
    /// Its constraint violation (0: it meets every constraint of the study; files of
    /// earlier releases have none).
    #[serde(default)]
    pub violation: f64,
}

impl Best {
    /// Whether it meets every constraint of its study.
    pub fn is_feasible(&self) -> bool {
        self.violation <= 0.0
    }
}

/// Facts about a run that are not part of its deterministic result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// Wall-clock seconds of the optimisation.
    pub seconds: f64,
    /// Evaluations per second.
    pub evals_per_second: f64,
    /// Why the swarm stopped.
    pub termination: TerminationReason,
    /// cosim version.
    pub version: String,
    /// Who served the run, when remote hosts did (`--connect`): episodes per host and
    /// locally, and the episodes that went back into the queue.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hosts: Option<super::remote::HostsReport>,
}

/// `result.json`. `best`, `front` and `evaluations` depend only on `config.study`,
/// `config.swarm` and `config.seed`: not on transport, workers or lanes. Read one with
/// [`RunResult::from_json`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// Its format ([`super::format::RESULT`]): what this build writes, or 1 for a file of
    /// the release before formats (which has no `format` field). A newer format is
    /// refused.
    #[serde(
        default = "super::format::first",
        deserialize_with = "super::format::result_format"
    )]
    pub format: u32,
    /// The full effective config.
    pub config: RunConfig,
    /// The best controller (one objective), or the archive's knee point (two).
    pub best: Best,
    /// The final Pareto front (two objectives; one point for one objective): feasible
    /// points only when there is any, else the least-violating ones.
    pub front: Vec<Best>,
    /// Whether any evaluation met every constraint of the study (always without
    /// constraints). `false`: no feasible controller was found, and `best` and `front` are
    /// the least-violating points.
    #[serde(default = "feasible_by_default")]
    pub feasible: bool,
    /// Every evaluation, in order.
    pub evaluations: Vec<EvaluationRecord>,
    /// How often each mechanism of the swarm acted (dead zone, population, Eq. 25-26
    /// factors, archive mutation).
    #[serde(default)]
    pub mechanisms: Mechanisms,
    /// The plant variants every evaluation was scored on (`study.robust`; drawn from its
    /// seed, so the config alone reproduces them); empty for a nominal study.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub variants: Vec<cosim_model::variant::Variant>,
    /// Timing and termination.
    pub run: RunInfo,
}

impl RunResult {
    /// A `result.json`'s text as a result: its format first (a newer one is refused,
    /// saying which formats this build reads; a file of the release before formats loads),
    /// then every field.
    pub fn from_json(text: &str) -> Result<Self, CoordinatorError> {
        let value: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| CoordinatorError::Other(format!("not JSON: {e}")))?;
        super::format::RESULT
            .of_json(&value)
            .map_err(CoordinatorError::Other)?;
        serde_json::from_value(value)
            .map_err(|e| CoordinatorError::Other(format!("not a result.json of a cosim run: {e}")))
    }
}

/// Runs the study `config`; `progress` sees every iteration. Nothing is written: see
/// [`run_study_in`] for a run with a checkpoint.
pub fn run_study(
    config: &RunConfig,
    progress: impl FnMut(&IterationReport<'_>),
) -> Result<RunResult, CoordinatorError> {
    config.validate()?;
    let arm = study_arm(config)?;
    run_core(config, arm, None, None, None, progress)
}

/// How [`run_study_in`] starts.
#[derive(Clone, Debug)]
pub enum Start {
    /// A new run of this config.
    New(RunConfig),
    /// The checkpoint in the directory, continued with this config: the one the run
    /// started with ([`Journal::run_record`]), its `ensemble` table free to differ.
    Resume(RunConfig),
}

/// Runs a study in `dir`, checkpointing after every iteration (the records of each batch
/// and the swarm's state, see [`super::checkpoint`]), so that [`Start::Resume`] continues
/// a run killed at any moment and ends with the `best`, `front` and `evaluations` of an
/// uninterrupted run. The checkpoint stays in `dir` until [`RunDir::write_result`].
pub fn run_study_in(
    dir: &RunDir,
    start: Start,
    progress: impl FnMut(&IterationReport<'_>),
) -> Result<RunResult, CoordinatorError> {
    run_study_in_with(dir, start, None, progress)
}

/// [`run_study_in`], the remote hosts (if the config has any) counting what they do in
/// `hosts` as the run goes (for a progress line).
pub fn run_study_in_with(
    dir: &RunDir,
    start: Start,
    hosts: Option<HostsView>,
    progress: impl FnMut(&IterationReport<'_>),
) -> Result<RunResult, CoordinatorError> {
    let journal = dir.journal();
    match start {
        Start::New(config) => {
            config.validate()?;
            let arm = study_arm(&config)?;
            journal.start(&config, &arm)?;
            run_core(&config, arm, Some(journal), None, hosts, progress)
        }
        Start::Resume(config) => {
            config.validate()?;
            let record = journal.run_record()?;
            if record.config.study != config.study
                || record.config.swarm != config.swarm
                || record.config.seed != config.seed
            {
                return Err(CoordinatorError::Other(
                    "a resumed run keeps the study, swarm and seed it started with; only the ensemble (workers, lanes, transport, plant command, timeouts) may change".into(),
                ));
            }
            let resumed = journal.load()?;
            run_core(
                &config,
                record.arm,
                Some(journal),
                Some(resumed),
                hosts,
                progress,
            )
        }
    }
}

/// Adds the hosts of `config.ensemble` (`connect`, `hosts_file`) to `ensemble`, started
/// from `setup` for the study `config` on `arm`, `view` counting what they do; waits a
/// little for the hosts named, so that the first batch is split for all of them.
#[cfg(feature = "hosts")]
pub fn connect_hosts(
    ensemble: &mut Ensemble,
    config: &RunConfig,
    arm: &cosim_model::model::ArmModel,
    setup: &EnsembleSetup,
    view: HostsView,
) -> Result<(), CoordinatorError> {
    let e = &config.ensemble;
    let study = RemoteStudy {
        setup: StudySetup {
            study: config.study.clone(),
            arm: arm.clone(),
        },
        run: format!(
            "{:x}-{:x}",
            std::process::id(),
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos())
        ),
        // An episode's own limit, times the episodes a host may split it into, capped
        // at a week.
        batch_timeout: (result_timeout(setup) * 4).min(Duration::from_secs(7 * 86_400)),
        host_timeout: e.host_timeout(),
    };
    let spec = SessionSpec {
        file: e.hosts_file.as_deref(),
        listen: &[],
        connect: &e.connect,
    };
    ensemble.attach_hosts(|queue| HostPool::start(&spec, study, queue, view))?;
    // Not a must: hosts may join at any time.
    ensemble.await_hosts(
        e.connect.len().max(1),
        e.host_timeout().min(Duration::from_secs(10)),
    );
    Ok(())
}

/// [`connect_hosts`] in a build without the `hosts` feature: an error that says how to
/// rebuild.
#[cfg(not(feature = "hosts"))]
pub fn connect_hosts(
    _ensemble: &mut Ensemble,
    _config: &RunConfig,
    _arm: &cosim_model::model::ArmModel,
    _setup: &EnsembleSetup,
    _view: HostsView,
) -> Result<(), CoordinatorError> {
    Err(CoordinatorError::Other(
        super::remote::HOSTS_FEATURE_MISSING.into(),
    ))
}

/// The run behind [`run_study`] and [`run_study_in_with`]: the ensemble started (and the
/// hosts connected), the swarm run on the study (from the checkpoint `resumed`, each
/// iteration into `journal`), the ensemble closed, the result assembled.
fn run_core(
    config: &RunConfig,
    arm: cosim_model::model::ArmModel,
    journal: Option<Journal>,
    resumed: Option<Resumed>,
    hosts: Option<HostsView>,
    mut progress: impl FnMut(&IterationReport<'_>),
) -> Result<RunResult, CoordinatorError> {
    let (mut ensemble, reference) = start_ensemble(config, &arm, hosts)?;
    let started = std::time::Instant::now();
    let mut study = ArmStudy::new(config, arm, reference, &mut ensemble);
    let (state, before) = match resumed {
        Some(Resumed {
            state: Some(state),
            records,
        }) => {
            study.records = records;
            (Some(state.swarm), state.seconds)
        }
        _ => (None, 0.0),
    };
    if let Some(journal) = &journal {
        study = study.with_journal(journal.clone());
    }
    let outcome = executor(config, state, journal, before, started)
        .observer(|r: &IterationReport<'_>| progress(r))
        .run(&mut study)
        .map_err(|e| CoordinatorError::Other(e.to_string()));
    let records = std::mem::take(&mut study.records);
    drop(study);
    let hosts = ensemble.hosts_view().map(|v| v.snapshot());
    ensemble.close();
    let outcome = outcome?;
    if outcome.termination == TerminationReason::Interrupted {
        return Err(CoordinatorError::Interrupted);
    }
    let seconds = before + started.elapsed().as_secs_f64();
    run_result(config, &outcome, records, seconds, hosts)
}

/// The ensemble of `config` started, and its remote hosts connected (if it has any), with
/// the reference trajectory its workers were given.
fn start_ensemble(
    config: &RunConfig,
    arm: &cosim_model::model::ArmModel,
    hosts: Option<HostsView>,
) -> Result<(Ensemble, Reference), CoordinatorError> {
    if config.ensemble.has_hosts() && !cfg!(feature = "hosts") {
        // Before any worker starts.
        return Err(CoordinatorError::Other(
            super::remote::HOSTS_FEATURE_MISSING.into(),
        ));
    }
    let (setup, reference) = ensemble_setup(config, arm)?;
    let mut ensemble = Ensemble::start(&setup)?;
    if config.ensemble.has_hosts() {
        connect_hosts(
            &mut ensemble,
            config,
            arm,
            &setup,
            hosts.unwrap_or_default(),
        )?;
    }
    Ok((ensemble, reference))
}

/// The swarm's executor: new, or resumed from the checkpoint `state`; with a `journal`,
/// writing the swarm's state after every iteration, stamped with the run's seconds so far
/// (`before` this session, plus the time since `started`).
fn executor<'o>(
    config: &RunConfig,
    state: Option<Checkpoint>,
    journal: Option<Journal>,
    before: f64,
    started: std::time::Instant,
) -> Executor<'o> {
    let executor = match state {
        Some(swarm) => Executor::resume(swarm),
        None => Executor::new(config.swarm.clone(), config.seed),
    };
    match journal {
        Some(journal) => executor.checkpoint_with(move |c: &Checkpoint| {
            journal
                .write_state(before + started.elapsed().as_secs_f64(), c)
                .map_err(|e| SwarmError::CheckpointIo {
                    path: "checkpoint/state.json".into(),
                    source: std::io::Error::other(e.to_string()),
                })
        }),
        None => executor,
    }
}

/// The result of a run whose swarm ended with `outcome` after `seconds`: its best and
/// front as the records of their parameters (an `ok` record first), every record, what
/// the mechanisms did.
fn run_result(
    config: &RunConfig,
    outcome: &Outcome,
    records: Vec<EvaluationRecord>,
    seconds: f64,
    hosts: Option<super::remote::HostsReport>,
) -> Result<RunResult, CoordinatorError> {
    let find = |params: &[f64]| -> Option<Best> {
        records
            .iter()
            .find(|r| r.params == params && r.status == EvalStatus::Ok)
            .or_else(|| records.iter().find(|r| r.params == params))
            .map(|r| Best {
                params: r.params.clone(),
                objectives: r.objectives,
                violation: r.violation,
            })
    };
    let best = outcome
        .best
        .as_ref()
        .and_then(|b| find(&b.params))
        .ok_or_else(|| CoordinatorError::Other("the swarm found no solution".into()))?;
    let front = outcome
        .front
        .iter()
        .filter_map(|s| find(&s.params))
        .collect();
    let n = records.len();
    Ok(RunResult {
        format: super::format::RESULT.current,
        config: config.clone(),
        feasible: records.iter().any(|r| r.violation <= 0.0),
        best,
        front,
        evaluations: records,
        mechanisms: Mechanisms::of(&outcome.history),
        variants: study_arm(config)
            .map(|arm| config.study.variants(&arm))
            .unwrap_or_default(),
        run: RunInfo {
            seconds,
            evals_per_second: n as f64 / seconds.max(1e-9),
            termination: outcome.termination,
            version: env!("CARGO_PKG_VERSION").into(),
            hosts,
        },
    })
}

/// A `result.json` of an earlier release had no constraints: its points are feasible.
fn feasible_by_default() -> bool {
    true
}

/// Writes `result` as `dir/result.json` (creating `dir`), atomically.
pub fn write_result(
    result: &RunResult,
    dir: &Path,
) -> Result<std::path::PathBuf, CoordinatorError> {
    let io = |path: &Path, source| CoordinatorError::Io {
        path: path.display().to_string(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let path = dir.join("result.json");
    write_atomic(&path, &result_json(result)?)?;
    Ok(path)
}

/// `result.json`'s text.
pub fn result_json(result: &RunResult) -> Result<Vec<u8>, CoordinatorError> {
    let json =
        serde_json::to_string_pretty(result).map_err(|e| CoordinatorError::Other(e.to_string()))?;
    Ok((json + "\n").into_bytes())
}
