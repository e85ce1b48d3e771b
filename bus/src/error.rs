//! Errors of the exchange, one enum for every operation of a worker's lock-step.

use std::time::Duration;

/// Why an exchange operation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExchangeError {
    /// A peer sent nothing before the deadline but is still alive.
    #[error("{peer} sent no {what} for {} s (it is alive but silent)", waited.as_secs_f64())]
    Timeout {
        /// Who was silent ("plant of worker 0").
        peer: String,
        /// What was awaited ("state 17").
        what: String,
        /// How long we waited.
        waited: Duration,
    },
    /// A worker process did not announce itself (send its hello) in time.
    #[error("{missing} did not announce itself within {} s{state}", waited.as_secs_f64())]
    NoHello {
        /// Who is missing ("the plant of worker 0").
        missing: String,
        /// What `Node::list` says about it ("; it is running (its iceoryx2 node is alive) but sent no hello").
        state: String,
        /// How long we waited.
        waited: Duration,
    },
    /// A peer's process is gone (its iceoryx2 node is dead or absent).
    #[error("{peer} is gone (its process died or never started)")]
    PeerDead {
        /// Who died.
        peer: String,
    },
    /// A peer process exited; the message says which and how (exit status, last words).
    #[error("{0}")]
    ProcessExited(String),
    /// A sample belongs to another episode or step than expected.
    #[error("{what}: expected episode {expected_episode} step {expected_step}, got episode {episode} step {step}")]
    OutOfStep {
        /// Which sample.
        what: String,
        /// Expected episode id.
        expected_episode: u64,
        /// Expected step.
        expected_step: u64,
        /// Received episode id.
        episode: u64,
        /// Received step.
        step: u64,
    },
    /// A sample's counts do not match the episode.
    #[error("{what}: expected {expected}, got {got}")]
    BadLen {
        /// Which count ("lanes of torque sample").
        what: String,
        /// Expected value.
        expected: usize,
        /// Received value.
        got: usize,
    },
    /// A peer sent a sample whose fields are out of range or disagree with what was asked
    /// of it (lane count, episode, sizes, non-finite values): the sample is not used.
    #[error("{peer} sent a malformed {what}; it is not a cosim process of this version, or it is faulty")]
    Malformed {
        /// Who sent it ("controller of worker 0").
        peer: String,
        /// What was wrong ("result of episode 3: 17 lanes, 16 were asked for").
        what: String,
    },
    /// Another live run already owns this run id's services.
    #[error("run id `{run}` is in use by a live run{holder}; choose another --run-id, or wait until that run ends")]
    RunInUse {
        /// The run id.
        run: String,
        /// Who holds it (" (process 123, cosim)"), or empty.
        holder: String,
    },
    /// A peer speaks another protocol version: iceoryx2 refused the types.
    #[error("service {service} exists with other wire types: the processes of this run were built from different cosim versions (protocol v{}); rebuild them together", crate::PROTOCOL_VERSION)]
    ProtocolMismatch {
        /// The service that could not be opened.
        service: String,
    },
    /// An iceoryx2 operation failed.
    #[error("iceoryx2: {what}: {detail}")]
    Iceoryx {
        /// What was being done.
        what: String,
        /// iceoryx2's error.
        detail: String,
    },
    /// A worker failed for good (its episode failed on every attempt, or it could not be
    /// restarted); the message says how.
    #[error("{0}")]
    WorkerFailed(String),
    /// A request was invalid before anything was sent.
    #[error("invalid request: {0}")]
    Invalid(String),
    /// A termination signal (SIGINT/SIGTERM) or an interrupt flag ended the wait.
    #[error("interrupted")]
    Interrupted,
}

impl ExchangeError {
    /// Wraps an iceoryx2 error, recognising a type mismatch as a protocol mismatch.
    pub(crate) fn iox(what: impl Into<String>, err: impl std::fmt::Debug) -> Self {
        let what = what.into();
        let detail = format!("{err:?}");
        if detail.contains("IncompatibleTypes") || detail.contains("IncompatibleMessagingPattern") {
            Self::ProtocolMismatch { service: what }
        } else {
            Self::Iceoryx { what, detail }
        }
    }
}
