//! The problem a swarm minimises, separate from the solver (argmin's `CostFunction` /
//! `bulk_cost` split): bounds, the number of objectives, and a batch evaluation that
//! scores a whole population in one call, so the coordinator can farm one iteration out
//! to all workers at once.

use serde::{Deserialize, Serialize};

/// Closed interval of one decision variable.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bound {
    /// Lower end (inclusive).
    pub lo: f64,
    /// Upper end (inclusive); `hi > lo`.
    pub hi: f64,
}

impl Bound {
    /// `lo..=hi`.
    pub fn new(lo: f64, hi: f64) -> Self {
        Self { lo, hi }
    }

    /// `hi - lo`.
    pub fn width(&self) -> f64 {
        self.hi - self.lo
    }

    /// `x` clamped into the interval.
    pub fn clamp(&self, x: f64) -> f64 {
        x.clamp(self.lo, self.hi)
    }
}

/// One batch handed to [`Problem::evaluate`]: every point of one iteration.
#[derive(Clone, Copy, Debug)]
pub struct Batch<'a> {
    /// Iteration the points belong to (0 = the initial population).
    pub iteration: usize,
    /// The points, one decision vector each, every one inside [`Problem::bounds`].
    pub points: &'a [Vec<f64>],
}

/// How an evaluation ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum EvalStatus {
    /// A normal evaluation.
    #[default]
    Ok,
    /// The simulation diverged (non-finite state); objectives hold a documented penalty.
    Diverged,
    /// The evaluator could not evaluate the point (its simulation kept failing, e.g. a
    /// plant that crashes on these parameters); objectives hold the same penalty.
    Failed,
}

/// Result of evaluating one point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// One value per objective, all minimised, all finite.
    pub objectives: Vec<f64>,
    /// How the evaluation ended.
    pub status: EvalStatus,
    /// How far the point is from meeting the problem's constraints: 0 when it meets them
    /// all (or the problem has none), else positive and finite (a sum of normalised
    /// excesses, say). The swarm compares points by Deb's rules
    /// ([`crate::dominance`]).
    #[serde(default, skip_serializing_if = "crate::state::is_zero")]
    pub violation: f64,
}

impl Evaluation {
    /// A normal, feasible evaluation with these objectives.
    pub fn ok(objectives: Vec<f64>) -> Self {
        Self {
            objectives,
            status: EvalStatus::Ok,
            violation: 0.0,
        }
    }

    /// A normal evaluation with these objectives and this constraint violation.
    pub fn constrained(objectives: Vec<f64>, violation: f64) -> Self {
        Self {
            violation,
            ..Self::ok(objectives)
        }
    }
}

/// Why a batch could not be evaluated (not a bad point: a broken evaluator).
#[derive(Debug, thiserror::Error)]
pub enum ProblemError {
    /// The evaluator failed; the run must stop (its checkpoint stays valid).
    #[error("evaluation failed: {0}")]
    Failed(#[source] Box<dyn std::error::Error + Send + Sync>),
    /// The run was interrupted (Ctrl-C) while the batch was being evaluated.
    #[error("interrupted")]
    Interrupted,
}

/// The most objectives a swarm minimises together (its archive, scalarisation and
/// metrics are those of one or two objectives).
pub const MAX_OBJECTIVES: usize = 2;

/// A minimisation problem with box bounds, evaluated a population at a time.
///
/// Implementations must be deterministic: the same point gives the same objectives
/// whatever else is in the batch and in whatever order.
pub trait Problem {
    /// The box the decision vector lives in; its length is the dimension.
    fn bounds(&self) -> &[Bound];

    /// Number of objectives (1 to [`MAX_OBJECTIVES`]).
    fn n_objectives(&self) -> usize;

    /// Scores every point of the batch; returns one [`Evaluation`] per point, in order.
    fn evaluate(&mut self, batch: &Batch<'_>) -> Result<Vec<Evaluation>, ProblemError>;
}
