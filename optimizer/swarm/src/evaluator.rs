//! The solver's only way to the problem: hands over a whole population, counts the
//! evaluation budget exactly (truncating the last batch), checks the answers, and keeps
//! the batch for the observers.

use serde::{Deserialize, Serialize};

use super::error::SwarmError;
use super::state::ParticleId;
use crate::problem::{Batch, Evaluation, Problem};

/// One evaluated batch: who, where, and what came back (same order, same length).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct EvaluatedBatch {
    /// Iteration of the batch (0 = initial population).
    pub iteration: usize,
    /// The particle each point belongs to.
    pub particles: Vec<ParticleId>,
    /// The points.
    pub points: Vec<Vec<f64>>,
    /// Their evaluations.
    pub evaluations: Vec<Evaluation>,
}

/// Budgeted, checked batch evaluation.
pub struct Evaluator<'p, P: Problem + ?Sized> {
    problem: &'p mut P,
    max_evals: Option<usize>,
    n_objectives: usize,
    last: EvaluatedBatch,
}

impl<'p, P: Problem + ?Sized> Evaluator<'p, P> {
    /// Wraps `problem` with an optional budget.
    pub fn new(problem: &'p mut P, max_evals: Option<usize>) -> Self {
        let n_objectives = problem.n_objectives();
        Self {
            problem,
            max_evals,
            n_objectives,
            last: EvaluatedBatch::default(),
        }
    }

    /// Evaluations still allowed after `used` (`None`: unlimited).
    pub fn remaining(&self, used: usize) -> Option<usize> {
        self.max_evals.map(|m| m.saturating_sub(used))
    }

    /// Evaluates the first `min(points.len(), remaining)` points as one batch and adds
    /// their number to `used`. Returns one evaluation per evaluated point.
    pub fn evaluate(
        &mut self,
        used: &mut usize,
        iteration: usize,
        ids: &[ParticleId],
        points: &[Vec<f64>],
    ) -> Result<Vec<Evaluation>, SwarmError> {
        let n = self
            .remaining(*used)
            .map_or(points.len(), |r| r.min(points.len()));
        let points = &points[..n];
        let evals = if n == 0 {
            Vec::new()
        } else {
            self.problem.evaluate(&Batch { iteration, points })?
        };
        if evals.len() != n {
            return Err(SwarmError::BadEvaluation(format!(
                "a batch of {n} points came back with {} evaluations",
                evals.len()
            )));
        }
        for (i, e) in evals.iter().enumerate() {
            if e.objectives.len() != self.n_objectives {
                return Err(SwarmError::BadEvaluation(format!(
                    "point {i} of iteration {iteration}: {} objectives, expected {}",
                    e.objectives.len(),
                    self.n_objectives
                )));
            }
            if e.objectives.iter().any(|v| !v.is_finite()) {
                return Err(SwarmError::BadEvaluation(format!(
                    "point {i} of iteration {iteration}: non-finite objectives {:?} \
                     (a diverged simulation must report a finite penalty)",
                    e.objectives
                )));
            }
            if !(e.violation.is_finite() && e.violation >= 0.0) {
                return Err(SwarmError::BadEvaluation(format!(
                    "point {i} of iteration {iteration}: constraint violation {} (it must be \
                     finite and not negative; 0 means feasible)",
                    e.violation
                )));
            }
        }
        *used += n;
        self.last = EvaluatedBatch {
            iteration,
            particles: ids[..n].to_vec(),
            points: points.to_vec(),
            evaluations: evals.clone(),
        };
        Ok(evals)
    }

    /// The last batch evaluated.
    pub fn last_batch(&self) -> &EvaluatedBatch {
        &self.last
    }
}
