//! `run_study`: start the ensemble, run the swarm on the study, write `result.json`.

use super::config::RunConfig;
use super::ensemble::Ensemble;
use super::error::CoordinatorError;
use super::study::{ensemble_setup, study_arm, ArmStudy, EvaluationRecord, Objectives};
use cosim_swarm::problem::EvalStatus;
use cosim_swarm::{Executor, IterationReport, Mechanisms, TerminationReason};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The best controller found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Best {
    /// Its parameters.
    pub params: Vec<f64>,
    /// What its episode measured.
    pub objectives: Objectives,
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
}

/// `result.json`. `best`, `front` and `evaluations` depend only on `config.study`,
/// `config.swarm` and `config.seed`: not on transport, workers or lanes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// The full effective config.
    pub config: RunConfig,
    /// The best controller (one objective), or the archive's knee point (two).
    pub best: Best,
    /// The final Pareto front (two objectives; one point for one objective).
    pub front: Vec<Best>,
    /// Every evaluation, in order.
    pub evaluations: Vec<EvaluationRecord>,
    /// How often each mechanism of the swarm acted (dead zone, population, Eq. 25-26
    /// factors, archive mutation).
    #[serde(default)]
    pub mechanisms: Mechanisms,
    /// Timing and termination.
    pub run: RunInfo,
}

/// Runs the study `config`; `progress` sees every iteration.
pub fn run_study(
    config: &RunConfig,
    mut progress: impl FnMut(&IterationReport<'_>),
) -> Result<RunResult, CoordinatorError> {
    config.validate()?;
    let arm = study_arm(config)?;
    let (setup, reference) = ensemble_setup(config, &arm)?;
    let mut ensemble = Ensemble::start(&setup)?;
    let started = std::time::Instant::now();
    let mut study = ArmStudy::new(config, arm, reference, &mut ensemble);
    let outcome = Executor::new(config.swarm.clone(), config.seed)
        .observer(|r: &IterationReport<'_>| progress(r))
        .run(&mut study)
        .map_err(|e| CoordinatorError::Other(e.to_string()))?;
    let records = std::mem::take(&mut study.records);
    drop(study);
    ensemble.close();
    if outcome.termination == TerminationReason::Interrupted {
        return Err(CoordinatorError::Interrupted);
    }
    let seconds = started.elapsed().as_secs_f64();
    let find = |params: &[f64]| -> Option<Best> {
        records
            .iter()
            .find(|r| r.params == params && r.status == EvalStatus::Ok)
            .or_else(|| records.iter().find(|r| r.params == params))
            .map(|r| Best {
                params: r.params.clone(),
                objectives: r.objectives,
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
        config: config.clone(),
        best,
        front,
        evaluations: records,
        mechanisms: Mechanisms::of(&outcome.history),
        run: RunInfo {
            seconds,
            evals_per_second: n as f64 / seconds.max(1e-9),
            termination: outcome.termination,
            version: env!("CARGO_PKG_VERSION").into(),
        },
    })
}

/// Writes `result` as `dir/result.json` (creating `dir`).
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
    let json =
        serde_json::to_string_pretty(result).map_err(|e| CoordinatorError::Other(e.to_string()))?;
    std::fs::write(&path, json + "\n").map_err(|e| io(&path, e))?;
    Ok(path)
}
