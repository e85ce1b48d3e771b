//! Observers: see every iteration (its batch, the state after it) and the final outcome.
//! All methods are no-ops by default. Solvers never print; observers may.

use super::evaluator::EvaluatedBatch;
use super::executor::Outcome;
use super::state::{IterationRecord, SwarmState};

/// What an observer sees after each iteration (iteration 0 is the initial population).
#[derive(Clone, Copy, Debug)]
pub struct IterationReport<'a> {
    /// The iteration just completed.
    pub iteration: usize,
    /// The batch it evaluated: particle ids, points and their evaluations, in order.
    pub batch: &'a EvaluatedBatch,
    /// Its history line.
    pub record: &'a IterationRecord,
    /// The whole state after it (archive, particles, evaluations used).
    pub state: &'a SwarmState,
}

/// Watches a run.
pub trait Observer {
    /// After each iteration, including iteration 0.
    fn observe_iter(&mut self, report: &IterationReport<'_>) {
        let _ = report;
    }

    /// Once, at the end of the run.
    fn observe_final(&mut self, outcome: &Outcome) {
        let _ = outcome;
    }
}

impl<F: FnMut(&IterationReport<'_>)> Observer for F {
    fn observe_iter(&mut self, report: &IterationReport<'_>) {
        self(report)
    }
}
