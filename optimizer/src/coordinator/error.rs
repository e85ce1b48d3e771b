//! Errors of the coordinator.

/// Why a study could not run to the end.
#[derive(Debug, thiserror::Error)]
pub enum CoordinatorError {
    /// The config is invalid.
    #[error(transparent)]
    Config(#[from] super::config::RunConfigError),
    /// A worker did not come up.
    #[error("worker {worker} did not start: {message}")]
    Startup {
        /// Worker id.
        worker: u32,
        /// What went wrong and what to do.
        message: String,
    },
    /// A worker failed during the run.
    #[error("worker {worker} failed: {message}")]
    Worker {
        /// Worker id.
        worker: u32,
        /// What went wrong and what to do.
        message: String,
    },
    /// A remote host refused or kept failing the run's episodes.
    #[error("host {host}: {message}")]
    Host {
        /// The host's name (its `cosim host --name`).
        host: String,
        /// What went wrong and what to do.
        message: String,
    },
    /// Ctrl-C.
    #[error("interrupted")]
    Interrupted,
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// Something else, described.
    #[error("{0}")]
    Other(String),
}
