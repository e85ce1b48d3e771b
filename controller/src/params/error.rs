//! Why a parameter vector or layout was refused.

use crate::fuzzy::FisError;
use crate::fuzzy_pid::FuzzyPidError;

/// Why a parameter vector or layout was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ParamsError {
    /// The vector has the wrong length for the layout.
    #[error("`FuzzyPidLayout`: expected {expected} parameters, got {got}")]
    BadLen {
        /// The layout's length.
        expected: usize,
        /// The vector's length.
        got: usize,
    },
    /// An entry is NaN.
    #[error("`FuzzyPidLayout`: parameter {index} ({name}) is NaN")]
    NaN {
        /// Its index.
        index: usize,
        /// Its name.
        name: String,
    },
    /// The layout is inconsistent (fixed design for another number of joints, bad
    /// bounds, no free group).
    #[error("`FuzzyPidLayout`: {0}")]
    BadLayout(String),
    /// The decoded FIS is invalid (a bug: decoding should prevent it).
    #[error("decoded FIS is invalid: {0}")]
    Fis(#[from] FisError),
    /// The decoded controller is invalid.
    #[error("{0}")]
    Controller(#[from] FuzzyPidError),
}
