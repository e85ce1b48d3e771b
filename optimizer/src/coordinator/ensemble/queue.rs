//! Jobs and what came of them, and the queue every worker, local or remote, takes jobs
//! from: a job is queued with its index in its batch and the channel its outcome goes
//! back on, so outcomes find their job whoever served it.

use super::super::error::CoordinatorError;
use cosim_bus::{EpisodeResult, EpisodeSpec, ExchangeError, Params};
use std::sync::mpsc::{Receiver, Sender};
use std::sync::{Arc, Mutex};

/// One episode to run.
#[derive(Debug)]
pub struct Job {
    /// The episode.
    pub spec: Box<EpisodeSpec>,
    /// Its lanes' parameters.
    pub params: Params,
}

/// What one job came to.
#[derive(Debug)]
pub struct JobOutcome {
    /// The episode's result, checked against its spec (same episode id, lane count, a
    /// known status). For a lane that failed, its objectives and status are unset.
    pub result: Box<EpisodeResult>,
    /// One entry per lane: `Some(reason)` for a lane (particle) whose episode kept failing
    /// its worker and was given up on after its retries, `None` for a lane that ran.
    pub failures: Vec<Option<String>>,
}

impl JobOutcome {
    /// An outcome with no lane given up on.
    pub(super) fn clean(result: Box<EpisodeResult>) -> Self {
        let lanes = result.lanes as usize;
        Self {
            result,
            failures: vec![None; lanes],
        }
    }
}

/// A job in the queue: its index in its [`super::Ensemble::run`] call, and where its
/// outcome goes.
pub(crate) struct Queued {
    /// Index of the job in its batch.
    pub index: usize,
    /// The job.
    pub job: Job,
    /// The channel of the `run` call that queued it.
    pub reply: Sender<Served>,
}

/// Puts job `index` of a `run` call (answering on `reply`) on the workers' queue; fails
/// once every worker has stopped.
pub(super) fn enqueue(
    tx: &Sender<Queued>,
    index: usize,
    job: Job,
    reply: &Sender<Served>,
) -> Result<(), CoordinatorError> {
    let queued = Queued {
        index,
        job,
        reply: reply.clone(),
    };
    tx.send(queued)
        .map_err(|_| CoordinatorError::Other("every worker has stopped".into()))
}

/// The queue every worker, local or remote, takes jobs from.
pub(crate) type JobQueue = Arc<Mutex<Receiver<Queued>>>;

/// The next job of the queue; `None` once the ensemble closes.
pub(crate) fn next_job(jobs: &Mutex<Receiver<Queued>>) -> Option<Queued> {
    jobs.lock().ok()?.recv().ok()
}

/// What came of a queued job.
#[cfg_attr(not(feature = "hosts"), allow(dead_code))]
pub(crate) enum Served {
    /// A local worker ran it (or failed it).
    Local {
        /// Index of the job.
        index: usize,
        /// The worker.
        worker: u32,
        /// What came of it.
        result: Result<JobOutcome, ExchangeError>,
    },
    /// A remote host ran it; its reply was checked against the job.
    Remote {
        /// Index of the job.
        index: usize,
        /// The host's name.
        host: String,
        /// What came of it.
        outcome: JobOutcome,
        /// Seconds from sending the episode to its reply.
        round_trip: f64,
        /// Seconds the host says it spent on it.
        host_seconds: f64,
    },
    /// A remote host did not answer (it left, timed out, or sent a malformed reply): the
    /// job goes back into the queue.
    Requeue {
        /// Index of the job.
        index: usize,
        /// The job, unchanged.
        job: Job,
        /// The host's name.
        host: String,
        /// Why, in words.
        why: String,
    },
    /// A remote host refused the job in a way another try would not change (another
    /// cosim version, a study it cannot serve, its workers failing the episode).
    Refused {
        /// The host's name.
        host: String,
        /// Why, in words.
        message: String,
    },
}
