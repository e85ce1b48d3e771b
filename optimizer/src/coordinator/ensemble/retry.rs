//! The restart policy: an episode that fails its worker (a process died, fell silent or
//! sent malformed samples) is run again on fresh processes, up to the configured number
//! of restarts; one that keeps failing is run again one lane at a time, so that only the
//! particles that make it fail are recorded as failed.

use super::super::interrupt::interrupted;
use super::bringup::{stop_all, Bringup, WorkerProcs};
use super::queue::{Job, JobOutcome};
use super::timeouts::exchange_advice;
use cosim_bus::shm::ShmWorker;
use cosim_bus::{failed_result, EpisodeResult, Exchange, ExchangeError, Params, WorkerStatus};
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// How often a worker's processes are started afresh before its restart counts as failed.
pub(super) const RESTART_TRIES: u32 = 3;

/// Episodes of a retried job get ids in their own range, so a late result of the failed
/// attempt can never be taken for the retry's.
const RETRY_EPISODE_STRIDE: u64 = 1 << 40;

/// A worker's processes and the episodes it runs on them, with a retry budget per
/// episode.
pub(super) struct Runner<'a> {
    pub(super) w: u32,
    pub(super) worker: ShmWorker,
    pub(super) bringup: Bringup<'a>,
    pub(super) procs: WorkerProcs,
    /// Re-runs each episode gets after its first attempt.
    pub(super) budget: u32,
    /// Episode ids handed out for re-runs and one-lane splits so far.
    pub(super) fresh_ids: u64,
    /// The ensemble's count of restarts.
    pub(super) restarts: Arc<AtomicU64>,
    /// This worker's count of starts.
    pub(super) starts: Arc<AtomicU32>,
}

/// How one episode's attempts ended.
enum Attempts {
    /// It ran (its result may still report a failure that is not the worker's).
    Done(Box<EpisodeResult>),
    /// It failed its worker on every attempt; the reason, and whether the failure can be
    /// the particles' (see [`may_be_the_particles`]).
    GaveUp(String, bool),
}

impl Runner<'_> {
    /// A new episode id for a re-run or a split of episode `original`: in its own range,
    /// so a late result of an earlier attempt can never be taken for it.
    fn fresh_id(&mut self, original: u64) -> u64 {
        self.fresh_ids += 1;
        original + RETRY_EPISODE_STRIDE * self.fresh_ids
    }

    /// Replaces the worker's processes; a start that fails (a process killed while it
    /// comes up, say) is tried again, up to [`RESTART_TRIES`] times.
    fn restart(&mut self) -> Result<(), ExchangeError> {
        let mut last = String::new();
        for _ in 0..RESTART_TRIES {
            stop_all(&self.procs, Duration::ZERO);
            match self.bringup.start(&mut self.worker, &self.procs) {
                Ok(()) => {
                    self.restarts.fetch_add(1, Ordering::Relaxed);
                    self.starts.fetch_add(1, Ordering::SeqCst);
                    return Ok(());
                }
                Err(msg) => last = msg,
            }
            if interrupted() {
                return Err(ExchangeError::Interrupted);
            }
        }
        stop_all(&self.procs, Duration::ZERO);
        Err(ExchangeError::WorkerFailed(format!(
            "its processes could not be started again ({RESTART_TRIES} tries): {last}"
        )))
    }

    /// Runs `job` (whose spec carries id `job.spec.episode`, shown as episode `shown`), on
    /// fresh processes after each failure, up to `1 + budget` times.
    fn attempts(&mut self, job: &mut Job, shown: u64) -> Result<Attempts, ExchangeError> {
        let tries = self.budget + 1;
        for attempt in 1..=tries {
            if attempt > 1 {
                job.spec.episode = self.fresh_id(shown);
                job.params.header.episode = job.spec.episode;
            }
            // Results and their messages name the episode as the study numbers it.
            let result = self
                .worker
                .run_episode(&job.spec, &job.params)
                .map(|mut r| {
                    r.episode = shown;
                    r
                });
            if !needs_restart(&result) {
                return result.map(Attempts::Done);
            }
            if interrupted() {
                return Err(ExchangeError::Interrupted);
            }
            let why = failure_words(&result);
            tracing::debug!(worker = self.w, episode = shown, attempt, "{why}");
            // Its processes are in an unknown state: replace them, also after the last
            // attempt (the next episode needs them).
            self.restart()?;
            if attempt == tries {
                return Ok(Attempts::GaveUp(why, may_be_the_particles(&result)));
            }
            eprintln!(
                "warning: worker {} failed on episode {shown}: {why}; restarting it and re-running the episode (attempt {} of {tries})",
                self.w,
                attempt + 1
            );
        }
        Err(ExchangeError::Invalid("no attempt was made".into()))
    }

    /// Runs `job`; an episode that keeps failing its worker is run again one lane at a
    /// time, so that only the particles that make it fail are recorded as failed.
    pub(super) fn run_job(&mut self, mut job: Job) -> Result<JobOutcome, ExchangeError> {
        let shown = job.spec.episode;
        let lanes = job.spec.lanes as usize;
        let why = match self.attempts(&mut job, shown)? {
            Attempts::Done(r) => return Ok(JobOutcome::clean(r)),
            Attempts::GaveUp(why, false) => {
                return Err(ExchangeError::WorkerFailed(format!(
                    "episode {shown} failed {} times, before the plant's first state (so not because of its particles): {why}",
                    self.budget + 1
                )))
            }
            Attempts::GaveUp(why, true) => why,
        };
        let tries = self.budget + 1;
        let mut result = failed_result(&job.spec, WorkerStatus::Ok, 0, 0);
        result.episode = shown;
        result.n_objectives = 0;
        let mut failures = vec![None; lanes];
        if lanes == 1 {
            eprintln!(
                "warning: episode {shown} (one particle) failed {tries} times: {why}; the particle is recorded as failed"
            );
            failures[0] = Some(given_up(tries));
            return Ok(JobOutcome { result, failures });
        }
        eprintln!(
            "warning: episode {shown} failed {tries} times ({why}); running its {lanes} particles one at a time to find those that fail"
        );
        for (lane, failure) in failures.iter_mut().enumerate() {
            let mut one = self.one_lane(&job, lane, shown);
            match self.attempts(&mut one, shown)? {
                Attempts::Done(r) => {
                    if WorkerStatus::from_wire(r.status) != Some(WorkerStatus::Ok) {
                        // Not the worker's failure (bad parameters, wrong DOF): reported
                        // as the episode's.
                        return Ok(JobOutcome::clean(r));
                    }
                    let n = r.n_objectives as usize;
                    result.n_objectives = r.n_objectives;
                    result.lane_status[lane] = r.lane_status[0];
                    result.objectives[lane * n..(lane + 1) * n].copy_from_slice(&r.objectives[..n]);
                }
                Attempts::GaveUp(why, _) => {
                    eprintln!(
                        "warning: lane {lane} of episode {shown} failed {tries} times alone: {why}; the particle is recorded as failed"
                    );
                    *failure = Some(given_up(tries));
                }
            }
        }
        Ok(JobOutcome { result, failures })
    }

    /// Lane `lane` of `job` (episode `shown`) as a one-lane job with an episode id of its
    /// own.
    fn one_lane(&mut self, job: &Job, lane: usize, shown: u64) -> Job {
        let n_params = job.params.header.n_params as usize;
        let dof = job.spec.dof as usize;
        let mut one = Job {
            spec: job.spec.clone(),
            params: Params {
                header: job.params.header,
                values: job.params.values[lane * n_params..(lane + 1) * n_params].to_vec(),
            },
        };
        one.spec.episode = self.fresh_id(shown);
        one.spec.lanes = 1;
        one.spec.q0.copy_within(lane * dof..(lane + 1) * dof, 0);
        one.spec.qd0.copy_within(lane * dof..(lane + 1) * dof, 0);
        one.params.header.episode = one.spec.episode;
        one.params.header.lanes = 1;
        one
    }

    /// Shuts the worker's services down and stops its processes.
    pub(super) fn shut_down(mut self) {
        let _ = self.worker.shutdown();
        stop_all(&self.procs, Duration::from_secs(2));
    }
}

/// The reason recorded for a particle given up on after `tries` attempts alone. It names
/// no failure as such: which side notices a crash first (the process's exit, its node's
/// death, the controller's timeout) is a matter of timing, and a particle alone or split
/// from a batch depends on the batching, while the result file must not depend on either.
/// What each attempt saw is printed as a warning.
fn given_up(tries: u32) -> String {
    format!(
        "its episode failed its worker {tries} times, run alone on fresh processes; the run's warnings say how"
    )
}

/// Whether an episode's outcome means the worker's processes must be replaced: one died,
/// fell silent or sent malformed samples. (Wrong DOF, bad parameters and the like would
/// fail again and are reported instead.)
fn needs_restart(result: &Result<Box<EpisodeResult>, ExchangeError>) -> bool {
    match result {
        Err(ExchangeError::Interrupted) => false,
        Err(
            ExchangeError::PeerDead { .. }
            | ExchangeError::ProcessExited(_)
            | ExchangeError::Timeout { .. }
            | ExchangeError::OutOfStep { .. }
            | ExchangeError::Malformed { .. },
        ) => true,
        Err(_) => false,
        Ok(r) => matches!(
            WorkerStatus::from_wire(r.status),
            Some(
                WorkerStatus::PlantDead
                    | WorkerStatus::PlantAbsent
                    | WorkerStatus::PlantTimeout
                    | WorkerStatus::BadState
            )
        ),
    }
}

/// Whether a failed episode can have failed because of its particles: a failure before
/// the plant's first state (`fail_step` 0 of a result) happened before any torque was
/// applied, so it is the worker's, not the parameters'.
fn may_be_the_particles(result: &Result<Box<EpisodeResult>, ExchangeError>) -> bool {
    match result {
        Ok(r) => r.fail_step > 0,
        Err(_) => true,
    }
}

/// A failed attempt in words.
fn failure_words(result: &Result<Box<EpisodeResult>, ExchangeError>) -> String {
    match result {
        Err(e) => exchange_advice(e),
        Ok(r) => super::super::study::status_words(r),
    }
}
