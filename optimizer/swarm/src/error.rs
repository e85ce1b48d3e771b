//! What can stop a swarm run with an error (an interruption is not one: it ends the run
//! with [`TerminationReason::Interrupted`](super::TerminationReason::Interrupted)).

use std::path::PathBuf;

use super::config::ConfigError;
use crate::problem::ProblemError;

/// Why a swarm run failed.
#[derive(Debug, thiserror::Error)]
pub enum SwarmError {
    /// The configuration is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The problem's shape is unusable (no variables, bad bounds, not 1 or 2 objectives).
    #[error("bad problem: {0}")]
    BadProblem(String),
    /// A resumed run was given a different problem from the one checkpointed.
    #[error(
        "the checkpoint was made for a problem with {expected_dim} variables and \
         {expected_objectives} objectives (and its bounds), but this problem has {dim} and \
         {objectives}; resume with the same problem"
    )]
    ProblemMismatch {
        /// Dimension in the checkpoint.
        expected_dim: usize,
        /// Objectives in the checkpoint.
        expected_objectives: usize,
        /// Dimension of the problem given.
        dim: usize,
        /// Objectives of the problem given.
        objectives: usize,
    },
    /// The problem answered a batch with the wrong count, wrong lengths or non-finite
    /// objectives.
    #[error("bad evaluation from the problem: {0}")]
    BadEvaluation(String),
    /// The problem failed.
    #[error(transparent)]
    Problem(ProblemError),
    /// The problem reported an interruption (used internally; the executor turns it into a
    /// termination reason).
    #[error("interrupted")]
    Interrupted,
    /// A checkpoint file could not be read or written.
    #[error("checkpoint {path}: {source}")]
    CheckpointIo {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A checkpoint file is not valid checkpoint JSON.
    #[error("checkpoint {path} is not a valid swarm checkpoint: {source}")]
    CheckpointFormat {
        /// The file.
        path: PathBuf,
        /// The parse error.
        #[source]
        source: serde_json::Error,
    },
}

impl From<ProblemError> for SwarmError {
    fn from(e: ProblemError) -> Self {
        match e {
            ProblemError::Interrupted => SwarmError::Interrupted,
            other => SwarmError::Problem(other),
        }
    }
}
