//! [`Ensemble::run`]: a batch of jobs put on the queue and their outcomes gathered in job
//! order, whoever served them; a job a host gave back is queued again (up to
//! [`MAX_REQUEUES`] times), and a run nothing serves any more fails.

use super::super::error::CoordinatorError;
use super::super::interrupt::interrupted;
use super::super::remote::HostsView;
use super::lifecycle::Ensemble;
use super::queue::{enqueue, Job, JobOutcome, Served};
use super::timeouts::exchange_advice;
use cosim_bus::ExchangeError;
use std::sync::mpsc::{channel, RecvTimeoutError};
use std::time::{Duration, Instant};

/// How often a job may come back from remote hosts before the run fails.
const MAX_REQUEUES: u32 = 8;

/// How often [`Ensemble::run`] checks that something still serves it.
const SERVING_POLL: Duration = Duration::from_millis(200);

impl Ensemble {
    /// Runs every job; returns their outcomes in job order. Several calls may run at once
    /// (from different threads): each gets its own jobs' outcomes.
    pub fn run(&self, jobs: Vec<Job>) -> Result<Vec<JobOutcome>, CoordinatorError> {
        let Some(tx) = &self.jobs else {
            return Err(CoordinatorError::Other("the ensemble is closed".into()));
        };
        let (reply, results) = channel::<Served>();
        let mut batch = Batch::new(jobs.len(), self.hosts_view());
        for (index, job) in jobs.into_iter().enumerate() {
            enqueue(tx, index, job, &reply)?;
        }
        let mut idle_since: Option<Instant> = None;
        while batch.left > 0 {
            match results.recv_timeout(SERVING_POLL) {
                Ok(served) => {
                    if let Some((index, job)) = batch.take(served)? {
                        enqueue(tx, index, job, &reply)?;
                    }
                }
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(CoordinatorError::Other("every worker has stopped".into()))
                }
                Err(RecvTimeoutError::Timeout) => self.check_served(&mut idle_since)?,
            }
        }
        Ok(batch.outcomes())
    }

    /// Between outcomes: fails the run once interrupted (with hosts), once no worker
    /// serves it and there are no hosts, or once neither a worker nor a host has served it
    /// for the hosts' timeout (`idle_since` says since when).
    fn check_served(&self, idle_since: &mut Option<Instant>) -> Result<(), CoordinatorError> {
        if interrupted() && self.hosts.is_some() {
            return Err(CoordinatorError::Interrupted);
        }
        if self.serving_now() > 0 {
            *idle_since = None;
            return Ok(());
        }
        let Some(pool) = &self.hosts else {
            return Err(CoordinatorError::Other("every worker has stopped".into()));
        };
        let since = *idle_since.get_or_insert_with(Instant::now);
        if since.elapsed() > pool.timeout() {
            return Err(CoordinatorError::Other(format!(
                "no local worker and no host has served the run for {} s ({}); start `cosim host` on the machines, or check --connect and the hosts' --listen",
                pool.timeout().as_secs(),
                pool.describe_hosts()
            )));
        }
        Ok(())
    }
}

/// The outcomes of one [`Ensemble::run`] call as they come in.
struct Batch {
    /// Per job, its outcome once it came.
    out: Vec<Option<JobOutcome>>,
    /// Per job, how often a host gave it back.
    requeued: Vec<u32>,
    /// Jobs with no outcome yet.
    left: usize,
    /// The remote hosts' record, told of every outcome (with hosts).
    view: Option<HostsView>,
}

impl Batch {
    /// A batch of `n` jobs, none served yet.
    fn new(n: usize, view: Option<HostsView>) -> Self {
        Self {
            out: (0..n).map(|_| None).collect(),
            requeued: vec![0u32; n],
            left: n,
            view,
        }
    }

    /// Takes what came of a job; `Some` for a job to queue again.
    fn take(&mut self, served: Served) -> Result<Option<(usize, Job)>, CoordinatorError> {
        match served {
            Served::Local {
                index,
                worker,
                result,
            } => self.local(index, worker, result)?,
            Served::Remote {
                index,
                host,
                outcome,
                round_trip,
                host_seconds,
            } => {
                // A duplicate (a job re-queued whose first host answered after all)
                // is dropped: the first outcome stands, and both are the same.
                if let Some(slot) = self.out.get_mut(index).filter(|s| s.is_none()) {
                    if let Some(view) = &self.view {
                        view.remote_done(
                            &host,
                            outcome.result.lanes as u64,
                            round_trip,
                            host_seconds,
                        );
                    }
                    *slot = Some(outcome);
                    self.left -= 1;
                }
            }
            Served::Requeue {
                index,
                job,
                host,
                why,
            } => return self.requeue(index, job, host, &why),
            Served::Refused { host, message } => {
                if interrupted() {
                    return Err(CoordinatorError::Interrupted);
                }
                return Err(CoordinatorError::Host { host, message });
            }
        }
        Ok(None)
    }

    /// Takes what local worker `worker` made of job `index`: an outcome, or an error that
    /// fails the run.
    fn local(
        &mut self,
        index: usize,
        worker: u32,
        result: Result<JobOutcome, ExchangeError>,
    ) -> Result<(), CoordinatorError> {
        match result {
            Ok(r) => {
                if let Some(slot) = self.out.get_mut(index).filter(|s| s.is_none()) {
                    if let Some(view) = &self.view {
                        view.local_done(r.result.lanes as u64);
                    }
                    *slot = Some(r);
                    self.left -= 1;
                }
                Ok(())
            }
            Err(ExchangeError::Interrupted) => Err(CoordinatorError::Interrupted),
            Err(_) if interrupted() => Err(CoordinatorError::Interrupted),
            Err(e) => Err(CoordinatorError::Worker {
                worker,
                message: exchange_advice(&e),
            }),
        }
    }

    /// Job `index`, given back by `host` (`why`), to queue again; `None` if it has its
    /// outcome already, an error once it came back more than [`MAX_REQUEUES`] times.
    fn requeue(
        &mut self,
        index: usize,
        job: Job,
        host: String,
        why: &str,
    ) -> Result<Option<(usize, Job)>, CoordinatorError> {
        if self.out.get(index).is_none_or(Option::is_some) {
            return Ok(None);
        }
        self.requeued[index] += 1;
        if let Some(view) = &self.view {
            view.requeued(&host);
        }
        if self.requeued[index] > MAX_REQUEUES {
            return Err(CoordinatorError::Host {
                host,
                message: format!(
                    "episode {} came back {MAX_REQUEUES} times without a result; the last time: {why}",
                    job.spec.episode
                ),
            });
        }
        eprintln!(
            "warning: host {host}: {why}; episode {} goes back into the queue",
            job.spec.episode
        );
        Ok(Some((index, job)))
    }

    /// The outcomes in job order.
    fn outcomes(self) -> Vec<JobOutcome> {
        self.out.into_iter().flatten().collect()
    }
}
