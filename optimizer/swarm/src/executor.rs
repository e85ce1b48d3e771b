//! The executor owns the loop (argmin's `Executor`): it creates or resumes the state,
//! calls `init` only for a new run, asks the solver whether to stop, turns an
//! interruption into a [`TerminationReason`], feeds the observers and writes checkpoints.
//!
//! The loop:
//!
//! ```text
//! validate config and problem
//! if new run: state = init(state); observe; checkpoint
//! while terminate(state) is None:
//!     state = next_iter(state)      // on Interrupted: keep the last complete state, stop
//!     observe; checkpoint
//! outcome = best / archive / history from the state; observe_final
//! ```

use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::checkpoint::{Checkpoint, CHECKPOINT_FORMAT};
use super::config::{Algorithm, SwarmConfig};
use super::error::SwarmError;
use super::evaluator::Evaluator;
use super::observer::{IterationReport, Observer};
use super::scalar::Scalarizer;
use super::solver::{Solver, Swarm};
use super::state::{IterationRecord, Solution, SwarmState};
use crate::problem::Problem;

/// Why a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TerminationReason {
    /// `iterations` reached.
    MaxIterations,
    /// `max_evals` used up (exactly).
    MaxEvaluations,
    /// The problem reported [`ProblemError::Interrupted`](crate::problem::ProblemError);
    /// the outcome and the last checkpoint are those of the last complete iteration.
    Interrupted,
}

/// What a run produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// The algorithm that ran.
    pub algorithm: Algorithm,
    /// One objective: the global best. Two: the archive member with the lowest scalar
    /// fitness (see [`Scalarizer`]: the sum of archive-normalised objectives, a knee
    /// point). `None` only if the run was interrupted before its first batch completed.
    pub best: Option<Solution>,
    /// The final archive (two objectives: the non-dominated front; one: the best).
    pub front: Vec<Solution>,
    /// One record per iteration.
    pub history: Vec<IterationRecord>,
    /// Evaluations used (exact).
    pub evaluations: usize,
    /// Iterations completed after the initial population.
    pub iterations: usize,
    /// Why the run ended.
    pub termination: TerminationReason,
    /// The final state (what a checkpoint of the end of the run holds).
    pub state: Option<SwarmState>,
}

type CheckpointFn<'o> = Box<dyn FnMut(&Checkpoint) -> Result<(), SwarmError> + 'o>;

/// Runs a swarm on a problem. Build with [`Executor::new`] or [`Executor::resume`], add
/// observers and a checkpoint sink, then [`Executor::run`].
#[must_use]
pub struct Executor<'o> {
    config: SwarmConfig,
    seed: u64,
    state: Option<SwarmState>,
    observers: Vec<Box<dyn Observer + 'o>>,
    checkpoint: Option<CheckpointFn<'o>>,
    checkpoint_every: usize,
}

impl<'o> Executor<'o> {
    /// A new run of `config` from `seed` (the config is validated in [`Executor::run`]).
    pub fn new(config: SwarmConfig, seed: u64) -> Self {
        Self {
            config,
            seed,
            state: None,
            observers: Vec::new(),
            checkpoint: None,
            checkpoint_every: 1,
        }
    }

    /// Continues the run saved in `checkpoint`.
    pub fn resume(checkpoint: Checkpoint) -> Self {
        let mut e = Self::new(checkpoint.config, checkpoint.seed);
        e.state = Some(checkpoint.state);
        e
    }

    /// Continues the run saved in the checkpoint file at `path`.
    pub fn resume_from(path: &Path) -> Result<Self, SwarmError> {
        Ok(Self::resume(Checkpoint::load(path)?))
    }

    /// Adds an observer.
    pub fn observer(mut self, observer: impl Observer + 'o) -> Self {
        self.observers.push(Box::new(observer));
        self
    }

    /// Writes a checkpoint file at `path` (atomically replaced) after every
    /// `checkpoint_every`-th iteration and at the end.
    pub fn checkpoint(self, path: impl Into<PathBuf>) -> Self {
        let path = path.into();
        self.checkpoint_with(move |c: &Checkpoint| c.save(&path))
    }

    /// Hands a checkpoint to `sink` after every `checkpoint_every`-th iteration and at the
    /// end.
    pub fn checkpoint_with(
        mut self,
        sink: impl FnMut(&Checkpoint) -> Result<(), SwarmError> + 'o,
    ) -> Self {
        self.checkpoint = Some(Box::new(sink));
        self
    }

    /// Checkpoint every `n`-th iteration (default 1: every iteration). `n >= 1`.
    pub fn checkpoint_every(mut self, n: usize) -> Self {
        self.checkpoint_every = n.max(1);
        self
    }

    fn save(&mut self, state: &SwarmState, force: bool) -> Result<(), SwarmError> {
        let it = state.iteration.unwrap_or(0);
        if let Some(sink) = &mut self.checkpoint {
            if force || it.is_multiple_of(self.checkpoint_every) {
                sink(&Checkpoint {
                    format: CHECKPOINT_FORMAT,
                    config: self.config.clone(),
                    seed: self.seed,
                    state: state.clone(),
                })?;
            }
        }
        Ok(())
    }

    fn observe<P: Problem + ?Sized>(&mut self, eval: &Evaluator<'_, P>, state: &SwarmState) {
        let Some(record) = state.history.last() else {
            return;
        };
        let report = IterationReport {
            iteration: record.iteration,
            batch: eval.last_batch(),
            record,
            state,
        };
        for o in &mut self.observers {
            o.observe_iter(&report);
        }
    }

    /// Takes the result of one solver step (`init` or `next_iter`): a new state replaces
    /// `state` and is observed and checkpointed; an interruption keeps the last complete
    /// `state` and ends the run (`Some(Interrupted)`); any other error is passed on.
    fn accept<P: Problem + ?Sized>(
        &mut self,
        eval: &Evaluator<'_, P>,
        state: &mut SwarmState,
        step: Result<SwarmState, SwarmError>,
    ) -> Result<Option<TerminationReason>, SwarmError> {
        match step {
            Ok(s) => {
                *state = s;
                self.observe(eval, state);
                self.save(state, false)?;
                Ok(None)
            }
            Err(SwarmError::Interrupted) => Ok(Some(TerminationReason::Interrupted)),
            Err(e) => Err(e),
        }
    }

    /// Runs to termination on `problem` (for a resumed run: the same problem).
    pub fn run<P: Problem + ?Sized>(mut self, problem: &mut P) -> Result<Outcome, SwarmError> {
        self.config.validate()?;
        let bounds = problem.bounds().to_vec();
        let n_obj = problem.n_objectives();
        if bounds.is_empty() {
            return Err(SwarmError::BadProblem(
                "it has no decision variables".into(),
            ));
        }
        if let Some((i, b)) = bounds
            .iter()
            .enumerate()
            .find(|(_, b)| !(b.lo.is_finite() && b.hi.is_finite() && b.hi > b.lo))
        {
            return Err(SwarmError::BadProblem(format!(
                "variable {i} has bounds [{}, {}]; need finite lo < hi",
                b.lo, b.hi
            )));
        }
        if !(1..=crate::problem::MAX_OBJECTIVES).contains(&n_obj) {
            return Err(SwarmError::BadProblem(format!(
                "it has {n_obj} objectives; need 1 to {}",
                crate::problem::MAX_OBJECTIVES
            )));
        }
        if let Some(s) = &self.state {
            if s.bounds != bounds || s.n_objectives != n_obj {
                return Err(SwarmError::ProblemMismatch {
                    expected_dim: s.bounds.len(),
                    expected_objectives: s.n_objectives,
                    dim: bounds.len(),
                    objectives: n_obj,
                });
            }
        }
        let mut solver = Swarm::new(self.config.clone(), n_obj);
        let mut eval = Evaluator::new(problem, self.config.max_evals);

        let fresh = self.state.is_none();
        let mut state = match self.state.take() {
            Some(s) => s,
            None => SwarmState::new(
                bounds,
                n_obj,
                self.config.archive_size,
                ChaCha8Rng::seed_from_u64(self.seed),
            ),
        };
        let mut termination = None;
        if fresh {
            let step = solver.init(&mut eval, state.clone());
            termination = self.accept(&eval, &mut state, step)?;
        }
        let termination = loop {
            if let Some(t) = termination {
                break t;
            }
            if let Some(t) = solver.terminate(&state) {
                self.save(&state, true)?;
                break t;
            }
            let step = solver.next_iter(&mut eval, state.clone());
            termination = self.accept(&eval, &mut state, step)?;
        };
        let started = state.iteration.is_some();
        let sc = Scalarizer::from_archive(&state.archive, n_obj);
        let best = sc.knee(state.archive.members()).cloned();
        let outcome = Outcome {
            algorithm: self.config.algorithm,
            best,
            front: state.archive.members().to_vec(),
            history: state.history.clone(),
            evaluations: state.evaluations,
            iterations: state.iteration.unwrap_or(0),
            termination,
            state: started.then_some(state),
        };
        for o in &mut self.observers {
            o.observe_final(&outcome);
        }
        Ok(outcome)
    }
}
