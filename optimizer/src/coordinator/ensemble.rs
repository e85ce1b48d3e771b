//! The ensemble: W workers, each on its own coordinator thread, each either a pair of
//! processes over iceoryx2 or an in-process plant + controller. Episodes go to whichever
//! worker is free; results come back tagged with their job index, so the mapping from
//! particles to results never depends on scheduling.
//!
//! Remote `cosim host` agents ([`super::remote`]) take jobs from the same queue as the
//! local workers; a job whose host left or timed out comes back and is queued again.

use super::config::{EnsembleConfig, Transport};
use super::error::CoordinatorError;
use super::interrupt::interrupted;
use super::process::{affinity_cores, Launch, Proc, ENV_SUBSTEPS};
use super::remote::{HostPool, HostsView};
use cosim_bus::inproc::InprocWorker;
use cosim_bus::shm::{self, ShmWorker};
use cosim_bus::{
    failed_result, EpisodeResult, EpisodeSpec, Exchange, ExchangeError, Params, Reference,
    RunNamespace, WorkerId, WorkerStatus,
};
use cosim_controller::TrackingController;
use cosim_model::model::ArmModel;
use cosim_plant::{PlantAdapter, PlantSpec};
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

/// One episode to run.
#[derive(Debug)]
pub struct Job {
    /// The episode.
    pub spec: Box<EpisodeSpec>,
    /// Its lanes' parameters.
    pub params: Params,
}

/// What the ensemble needs to start its workers.
#[derive(Clone, Debug)]
pub struct EnsembleSetup {
    /// Workers and transport.
    pub config: EnsembleConfig,
    /// The arm every plant must simulate.
    pub arm: ArmModel,
    /// How `cosim plant` is told the arm: `--arm NAME` (built-in) or `--model-json JSON`.
    pub plant_arm: Vec<String>,
    /// The plant's engine and options (built-in plants; a `--plant-cmd` plant is told
    /// the substeps in its environment): `StudyConfig::plant_spec`.
    pub plant: PlantSpec,
    /// The reference trajectory.
    pub reference: Reference,
    /// Largest `lanes * n_params` of one episode.
    pub max_param_values: usize,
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
    fn clean(result: Box<EpisodeResult>) -> Self {
        let lanes = result.lanes as usize;
        Self {
            result,
            failures: vec![None; lanes],
        }
    }
}

/// A job in the queue: its index in its [`Ensemble::run`] call, and where its outcome goes.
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
fn enqueue(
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

/// How often a job may come back from remote hosts before the run fails.
const MAX_REQUEUES: u32 = 8;

/// How often [`Ensemble::run`] checks that something still serves it.
const SERVING_POLL: Duration = Duration::from_millis(200);

/// Decrements a count of serving workers when a worker thread ends.
struct ServingGuard(Arc<AtomicUsize>);

impl Drop for ServingGuard {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Per worker: the plant and controller processes it runs now.
type WorkerProcs = Arc<Mutex<Vec<Proc>>>;

/// Running workers; see the module docs. Dropping it stops every process it started and
/// removes the run's shared memory.
pub struct Ensemble {
    jobs: Option<Sender<Queued>>,
    #[cfg_attr(not(feature = "hosts"), allow(dead_code))]
    queue: JobQueue,
    /// Local worker threads still serving.
    serving: Arc<AtomicUsize>,
    hosts: Option<HostPool>,
    threads: Vec<JoinHandle<()>>,
    namespace: Option<RunNamespace>,
    workers: usize,
    procs: Vec<WorkerProcs>,
    restarts: Arc<AtomicU64>,
    starts: Vec<Arc<AtomicU32>>,
}

/// A live view of an ensemble's processes, usable from another thread while
/// [`Ensemble::run`] runs (`cosim stress` kills from it).
#[derive(Clone)]
pub struct EnsembleWatch {
    procs: Vec<WorkerProcs>,
    starts: Vec<Arc<AtomicU32>>,
    restarts: Arc<AtomicU64>,
}

impl EnsembleWatch {
    /// `(plant, controller)` process ids per worker, as [`Ensemble::worker_pids`].
    pub fn worker_pids(&self) -> Vec<(Option<u32>, Option<u32>)> {
        pids_of(&self.procs)
    }

    /// How often worker `w`'s processes were brought up and made ready (1 + its restarts;
    /// 0 before the first start).
    pub fn starts(&self, w: usize) -> u32 {
        self.starts.get(w).map_or(0, |s| s.load(Ordering::SeqCst))
    }

    /// Restarts of every worker so far.
    pub fn restarts(&self) -> u64 {
        self.restarts.load(Ordering::Relaxed)
    }
}

fn pids_of(procs: &[WorkerProcs]) -> Vec<(Option<u32>, Option<u32>)> {
    procs
        .iter()
        .map(|procs| {
            let Ok(v) = procs.lock() else {
                return (None, None);
            };
            let pid = |role: &str| v.iter().find(|p| p.role == role).map(Proc::pid);
            (pid("plant"), pid("controller"))
        })
        .collect()
}

impl Ensemble {
    /// Starts the workers and waits until each is ready (processes announced, reference
    /// delivered). On any failure everything started so far is stopped and removed.
    pub fn start(setup: &EnsembleSetup) -> Result<Self, CoordinatorError> {
        let (job_tx, job_rx) = channel::<Queued>();
        let job_rx: JobQueue = Arc::new(Mutex::new(job_rx));
        let (ready_tx, ready_rx) = channel::<(u32, Result<(), String>)>();
        let namespace = match setup.config.transport {
            Transport::Shm => Some(match &setup.config.run_id {
                Some(id) => {
                    RunNamespace::new(id).map_err(|e| CoordinatorError::Other(e.to_string()))?
                }
                None => RunNamespace::generate(),
            }),
            Transport::Inproc => None,
        };
        if let Some(ns) = &namespace {
            // What crashed runs left (decided by iceoryx2's dead-node detection; a run
            // with a live node is never touched), then this run's id, refused if a live
            // run holds it.
            let stale = shm::cleanup_stale_runs_except(Some(ns))
                + shm::claim_run(ns).map_err(|e| CoordinatorError::Other(e.to_string()))?;
            if stale > 0 {
                tracing::info!(removed = stale, "removed the shared memory of crashed runs");
            }
        }
        // Set by a worker that finds its services taken: then the run's files are another
        // run's, and closing must not remove them.
        let not_ours = Arc::new(AtomicBool::new(false));
        let mut ensemble = Self {
            jobs: Some(job_tx),
            queue: Arc::clone(&job_rx),
            serving: Arc::new(AtomicUsize::new(0)),
            hosts: None,
            threads: Vec::new(),
            namespace: namespace.clone(),
            workers: setup.config.workers,
            procs: (0..setup.config.workers)
                .map(|_| WorkerProcs::default())
                .collect(),
            restarts: Arc::new(AtomicU64::new(0)),
            starts: (0..setup.config.workers)
                .map(|_| Arc::new(AtomicU32::new(0)))
                .collect(),
        };
        for w in 0..setup.config.workers as u32 {
            let restarts = Arc::clone(&ensemble.restarts);
            let starts = Arc::clone(&ensemble.starts[w as usize]);
            ensemble.serving.fetch_add(1, Ordering::SeqCst);
            let serving = ServingGuard(Arc::clone(&ensemble.serving));
            let (setup, job_rx, ready_tx, ns, procs, not_ours) = (
                setup.clone(),
                Arc::clone(&job_rx),
                ready_tx.clone(),
                namespace.clone(),
                Arc::clone(&ensemble.procs[w as usize]),
                Arc::clone(&not_ours),
            );
            let handle = std::thread::Builder::new()
                .name(format!("worker-{w}"))
                .spawn(move || {
                    let _serving = serving;
                    match ns {
                        Some(ns) => {
                            let channels = Channels {
                                ready: ready_tx,
                                jobs: job_rx,
                            };
                            let shared = Shared {
                                procs,
                                not_ours,
                                restarts,
                                starts,
                            };
                            shm_worker(w, &setup, &ns, channels, shared)
                        }
                        None => inproc_worker(w, &setup, ready_tx, job_rx),
                    }
                })
                .map_err(|e| {
                    CoordinatorError::Other(format!("cannot start a worker thread: {e}"))
                })?;
            ensemble.threads.push(handle);
        }
        drop(ready_tx);
        let mut first_error = None;
        for _ in 0..setup.config.workers {
            match ready_rx.recv() {
                Ok((_, Ok(()))) => {}
                Ok((w, Err(message))) => {
                    if first_error.is_none() {
                        first_error = Some(if interrupted() {
                            CoordinatorError::Interrupted
                        } else {
                            CoordinatorError::Startup { worker: w, message }
                        });
                    }
                }
                Err(_) => break,
            }
        }
        if let Some(e) = first_error {
            if not_ours.load(Ordering::SeqCst) {
                ensemble.namespace = None;
            }
            ensemble.close();
            return Err(e);
        }
        Ok(ensemble)
    }

    /// Number of workers.
    pub fn workers(&self) -> usize {
        self.workers
    }

    /// The process ids of each worker's processes now, `(plant, controller)` per worker in
    /// worker order; `None` for a process not running (in-process workers, a worker
    /// between a failure and its restart). For a `--plant-cmd` plant the id is that of the
    /// shell that runs the command, which leads the process group the command runs in.
    /// A process killed from outside (SIGKILL) is noticed and replaced like one that
    /// crashed; the ids change when a worker is restarted.
    pub fn worker_pids(&self) -> Vec<(Option<u32>, Option<u32>)> {
        pids_of(&self.procs)
    }

    /// A live view of the workers' processes for another thread.
    pub fn watch(&self) -> EnsembleWatch {
        EnsembleWatch {
            procs: self.procs.clone(),
            starts: self.starts.clone(),
            restarts: Arc::clone(&self.restarts),
        }
    }

    /// How many times a worker's processes were started afresh after a failure so far
    /// (every worker, the whole run).
    pub fn restarts(&self) -> u64 {
        self.restarts.load(Ordering::Relaxed)
    }

    /// Adds remote hosts to the workers: `start` is given the job queue (see
    /// [`super::remote::HostPool::start`]).
    #[cfg_attr(not(feature = "hosts"), allow(dead_code))]
    pub(crate) fn attach_hosts(
        &mut self,
        start: impl FnOnce(JobQueue) -> Result<HostPool, CoordinatorError>,
    ) -> Result<(), CoordinatorError> {
        self.hosts = Some(start(Arc::clone(&self.queue))?);
        Ok(())
    }

    /// Waits until `n` remote hosts have said hello, or `timeout` passes.
    pub fn await_hosts(&self, n: usize, timeout: Duration) {
        if let Some(pool) = &self.hosts {
            pool.await_hosts(n, timeout);
        }
    }

    /// What the remote hosts did so far (`None` without hosts).
    pub fn hosts_view(&self) -> Option<HostsView> {
        self.hosts.as_ref().map(HostPool::view)
    }

    /// Workers that take jobs now: local workers still running, plus one per episode
    /// slot of every remote host alive (at least 1). Batches are split by it; results do
    /// not depend on it.
    pub fn capacity(&self) -> usize {
        self.serving_now().max(1)
    }

    fn serving_now(&self) -> usize {
        self.serving.load(Ordering::SeqCst) + self.hosts.as_ref().map_or(0, HostPool::serving)
    }

    /// Runs every job; returns their outcomes in job order. Several calls may run at once
    /// (from different threads): each gets its own jobs' outcomes.
    pub fn run(&self, jobs: Vec<Job>) -> Result<Vec<JobOutcome>, CoordinatorError> {
        let n = jobs.len();
        let Some(tx) = &self.jobs else {
            return Err(CoordinatorError::Other("the ensemble is closed".into()));
        };
        let (reply, results) = channel::<Served>();
        for (index, job) in jobs.into_iter().enumerate() {
            enqueue(tx, index, job, &reply)?;
        }
        let mut out: Vec<Option<JobOutcome>> = (0..n).map(|_| None).collect();
        let mut requeued = vec![0u32; n];
        let mut left = n;
        let mut idle_since: Option<std::time::Instant> = None;
        let view = self.hosts_view();
        while left > 0 {
            let served = match results.recv_timeout(SERVING_POLL) {
                Ok(s) => s,
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(CoordinatorError::Other("every worker has stopped".into()))
                }
                Err(RecvTimeoutError::Timeout) => {
                    if interrupted() && self.hosts.is_some() {
                        return Err(CoordinatorError::Interrupted);
                    }
                    if self.serving_now() > 0 {
                        idle_since = None;
                        continue;
                    }
                    let Some(pool) = &self.hosts else {
                        return Err(CoordinatorError::Other("every worker has stopped".into()));
                    };
                    let since = *idle_since.get_or_insert_with(std::time::Instant::now);
                    if since.elapsed() > pool.timeout() {
                        return Err(CoordinatorError::Other(format!(
                            "no local worker and no host has served the run for {} s ({}); start `cosim host` on the machines, or check --connect and the hosts' --listen",
                            pool.timeout().as_secs(),
                            pool.describe_hosts()
                        )));
                    }
                    continue;
                }
            };
            match served {
                Served::Local {
                    index,
                    worker,
                    result,
                } => match result {
                    Ok(r) => {
                        if let Some(slot) = out.get_mut(index).filter(|s| s.is_none()) {
                            if let Some(view) = &view {
                                view.local_done(r.result.lanes as u64);
                            }
                            *slot = Some(r);
                            left -= 1;
                        }
                    }
                    Err(ExchangeError::Interrupted) => return Err(CoordinatorError::Interrupted),
                    Err(_) if interrupted() => return Err(CoordinatorError::Interrupted),
                    Err(e) => {
                        return Err(CoordinatorError::Worker {
                            worker,
                            message: exchange_advice(&e),
                        })
                    }
                },
                Served::Remote {
                    index,
                    host,
                    outcome,
                    round_trip,
                    host_seconds,
                } => {
                    // A duplicate (a job re-queued whose first host answered after all)
                    // is dropped: the first outcome stands, and both are the same.
                    if let Some(slot) = out.get_mut(index).filter(|s| s.is_none()) {
                        if let Some(view) = &view {
                            view.remote_done(
                                &host,
                                outcome.result.lanes as u64,
                                round_trip,
                                host_seconds,
                            );
                        }
                        *slot = Some(outcome);
                        left -= 1;
                    }
                }
                Served::Requeue {
                    index,
                    job,
                    host,
                    why,
                } => {
                    if out.get(index).is_none_or(Option::is_some) {
                        continue;
                    }
                    requeued[index] += 1;
                    if let Some(view) = &view {
                        view.requeued(&host);
                    }
                    if requeued[index] > MAX_REQUEUES {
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
                    enqueue(tx, index, job, &reply)?;
                }
                Served::Refused { host, message } => {
                    if interrupted() {
                        return Err(CoordinatorError::Interrupted);
                    }
                    return Err(CoordinatorError::Host { host, message });
                }
            }
        }
        Ok(out.into_iter().flatten().collect())
    }

    /// Stops every worker and process and removes the run's iceoryx2 files.
    pub fn close(&mut self) {
        self.jobs = None;
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
        if let Some(mut hosts) = self.hosts.take() {
            hosts.close();
        }
        if let Some(ns) = self.namespace.take() {
            shm::cleanup_run(&ns);
        }
    }
}

impl Drop for Ensemble {
    fn drop(&mut self) {
        self.close();
    }
}

/// An exchange error as a message that says what to do.
fn exchange_advice(e: &ExchangeError) -> String {
    match e {
        ExchangeError::PeerDead { .. } => e.to_string(),
        ExchangeError::Timeout { .. } => {
            format!("{e}; is the process stuck? raise --step-timeout if episodes are long")
        }
        other => other.to_string(),
    }
}

/// The next job of the queue; `None` once the ensemble closes.
pub(crate) fn next_job(jobs: &Mutex<Receiver<Queued>>) -> Option<Queued> {
    jobs.lock().ok()?.recv().ok()
}

fn inproc_worker(
    w: u32,
    setup: &EnsembleSetup,
    ready: Sender<(u32, Result<(), String>)>,
    jobs: JobQueue,
) {
    let plant = match setup.plant.build(setup.arm.clone()) {
        Ok(p) => p,
        Err(e) => {
            let _ = ready.send((w, Err(e.to_string())));
            return;
        }
    };
    let mut worker = InprocWorker::new(PlantAdapter::new(plant), TrackingController::new());
    if let Err(e) = worker.set_reference(&setup.reference) {
        let _ = ready.send((w, Err(e.to_string())));
        return;
    }
    let _ = ready.send((w, Ok(())));
    while let Some(q) = next_job(&jobs) {
        let result = if interrupted() {
            Err(ExchangeError::Interrupted)
        } else {
            worker
                .run_episode(&q.job.spec, &q.job.params)
                .map(JobOutcome::clean)
        };
        // A caller that gave up (its run failed) no longer listens: the worker goes on
        // serving the others.
        let _ = q.reply.send(Served::Local {
            index: q.index,
            worker: w,
            result,
        });
    }
}

/// Episodes of a retried job get ids in their own range, so a late result of the failed
/// attempt can never be taken for the retry's.
const RETRY_EPISODE_STRIDE: u64 = 1 << 40;

/// How worker `w`'s processes are started and checked.
struct Bringup<'a> {
    w: u32,
    setup: &'a EnsembleSetup,
    ns: &'a RunNamespace,
    plant: Launch,
    controller: Launch,
    core: Option<usize>,
}

impl Bringup<'_> {
    /// Starts the plant and controller into `procs`, waits for their hellos, checks the
    /// plant's DOF and hands over the reference.
    fn start(&self, worker: &mut ShmWorker, procs: &Mutex<Vec<Proc>>) -> Result<(), String> {
        let cfg = &self.setup.config;
        let id = WorkerId(self.w);
        let step_timeout = Duration::from_millis(cfg.step_timeout_ms);
        for (launch, role) in [(&self.plant, "plant"), (&self.controller, "controller")] {
            let substeps = [(ENV_SUBSTEPS, self.setup.plant.options.substeps.to_string())];
            let p = Proc::start(
                launch,
                role,
                self.ns,
                id,
                step_timeout,
                self.core,
                &substeps,
            )?;
            if let Ok(mut v) = procs.lock() {
                v.push(p);
            }
        }
        let checked = (|| -> Result<(), String> {
            let timeout = Duration::from_millis(cfg.startup_timeout_ms);
            let info = worker.await_hellos(timeout).map_err(|e| match e {
                ExchangeError::NoHello { ref missing, .. } if missing.contains("plant") => format!(
                    "{e}; is the plant command right (`{}`)? raise --startup-timeout if it needs longer to start",
                    self.plant.describe()
                ),
                ExchangeError::NoHello { .. } => format!(
                    "{e}; raise --startup-timeout if the machine is this slow to start a process"
                ),
                other => other.to_string(),
            })?;
            let dof = self.setup.arm.dof() as u32;
            if info.plant.dof != dof {
                return Err(format!(
                    "its plant `{}` ({}) has {} joints but the study's arm `{}` has {dof}; start a plant for this arm, or choose the arm the plant simulates",
                    self.plant.describe(),
                    info.plant.name(),
                    info.plant.dof,
                    self.setup.arm.name
                ));
            }
            worker
                .set_reference(&self.setup.reference)
                .map_err(|e| e.to_string())
        })();
        // A process that already exited explains itself best.
        checked.map_err(|msg| {
            procs
                .lock()
                .ok()
                .and_then(|mut v| v.iter_mut().find_map(|p| p.exited()))
                .unwrap_or(msg)
        })
    }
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
        Ok(r) => super::study::status_words(r),
    }
}

/// How often a worker's processes are started afresh before its restart counts as failed.
const RESTART_TRIES: u32 = 3;

/// A worker's processes and the episodes it runs on them, with a retry budget per
/// episode.
struct Runner<'a> {
    w: u32,
    worker: ShmWorker,
    bringup: Bringup<'a>,
    procs: WorkerProcs,
    /// Re-runs each episode gets after its first attempt.
    budget: u32,
    /// Episode ids handed out for re-runs and one-lane splits so far.
    fresh_ids: u64,
    /// The ensemble's count of restarts.
    restarts: Arc<AtomicU64>,
    /// This worker's count of starts.
    starts: Arc<AtomicU32>,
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
    fn run_job(&mut self, mut job: Job) -> Result<JobOutcome, ExchangeError> {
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
        let n_params = job.params.header.n_params as usize;
        let dof = job.spec.dof as usize;
        for (lane, failure) in failures.iter_mut().enumerate() {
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

/// The shell command (`sh -c`) that starts every worker's controller instead of `cosim
/// controller`, for tests that need a faulty controller: a hidden hook, not a setting.
pub const ENV_CONTROLLER_CMD: &str = "COSIM_TEST_CONTROLLER_CMD";

/// What a worker thread shares with the ensemble.
struct Shared {
    procs: WorkerProcs,
    /// Set when the worker finds its services taken by another run.
    not_ours: Arc<AtomicBool>,
    /// Counts successful restarts.
    restarts: Arc<AtomicU64>,
    /// Counts this worker's starts (first and restarts) once ready.
    starts: Arc<AtomicU32>,
}

/// A worker thread's channels to the ensemble.
struct Channels {
    ready: Sender<(u32, Result<(), String>)>,
    jobs: JobQueue,
}

fn shm_worker(
    w: u32,
    setup: &EnsembleSetup,
    ns: &RunNamespace,
    channels: Channels,
    shared: Shared,
) {
    let Channels { ready, jobs } = channels;
    let Shared {
        procs,
        not_ours,
        restarts,
        starts,
    } = shared;
    let cfg = &setup.config;
    let mut worker = match ShmWorker::create(ns, WorkerId(w), setup.max_param_values) {
        Ok(x) => x,
        Err(e @ ExchangeError::RunInUse { .. }) => {
            not_ours.store(true, Ordering::SeqCst);
            let _ = ready.send((w, Err(e.to_string())));
            return;
        }
        Err(e) => {
            let _ = ready.send((
                w,
                Err(format!("cannot create its shared-memory services: {e}")),
            ));
            return;
        }
    };
    worker.set_result_timeout(result_timeout(setup));
    let bringup = Bringup {
        w,
        setup,
        ns,
        plant: match &cfg.plant_cmd {
            Some(line) => Launch::Shell(line.clone()),
            None => Launch::SelfExe(
                ["plant".to_string()]
                    .into_iter()
                    .chain(setup.plant_arm.iter().cloned())
                    .chain(setup.plant.args())
                    .collect(),
            ),
        },
        controller: match std::env::var(ENV_CONTROLLER_CMD) {
            Ok(line) if !line.trim().is_empty() => Launch::Shell(line),
            _ => Launch::SelfExe(vec!["controller".into()]),
        },
        core: cfg
            .pin_cores
            .then(|| worker_core(w as usize, &affinity_cores()))
            .flatten(),
    };
    let watched = Arc::clone(&procs);
    worker.set_watchdog(Box::new(move || {
        if interrupted() {
            return Err(ExchangeError::Interrupted);
        }
        if let Ok(mut v) = watched.lock() {
            for p in v.iter_mut() {
                if let Some(msg) = p.exited() {
                    return Err(ExchangeError::ProcessExited(msg));
                }
            }
        }
        Ok(())
    }));
    if let Err(msg) = bringup.start(&mut worker, &procs) {
        let _ = ready.send((w, Err(msg)));
        let _ = worker.shutdown();
        stop_all(&procs, Duration::from_millis(500));
        return;
    }
    starts.fetch_add(1, Ordering::SeqCst);
    let _ = ready.send((w, Ok(())));
    let mut runner = Runner {
        w,
        worker,
        bringup,
        procs,
        budget: cfg.restarts,
        fresh_ids: 0,
        restarts,
        starts,
    };
    while let Some(q) = next_job(&jobs) {
        let outcome = if interrupted() {
            Err(ExchangeError::Interrupted)
        } else {
            runner.run_job(q.job)
        };
        let failed = outcome.is_err();
        let _ = q.reply.send(Served::Local {
            index: q.index,
            worker: w,
            result: outcome,
        });
        if failed {
            break;
        }
    }
    let _ = runner.worker.shutdown();
    stop_all(&runner.procs, Duration::from_secs(2));
}

/// The longest wait for one episode's result: every state of the episode may take up to
/// the step timeout (the controller reports a plant silent for longer itself), plus the
/// startup timeout as a margin.
pub fn result_timeout(setup: &EnsembleSetup) -> Duration {
    let cfg = &setup.config;
    let steps = setup.reference.steps as u64 + 1;
    Duration::from_millis(
        cfg.step_timeout_ms
            .saturating_mul(steps)
            .saturating_add(cfg.startup_timeout_ms),
    )
}

/// The core for worker `w`'s plant and controller: both on one core, the `w mod n`-th of
/// the `n` cores this process may use (its affinity mask, so a run under `taskset` or a
/// cgroup cpuset pins inside it, not to cores it may not use). A
/// poller that yields then hands the core straight to its peer, and no pair waits for a
/// core another pair holds. (Giving the two sides a core each measured 3x slower here:
/// a poller on a core shared with any other work waits out that work's time slice.)
fn worker_core(w: usize, cores: &[usize]) -> Option<usize> {
    (!cores.is_empty()).then(|| cores[w % cores.len()])
}

fn stop_all(procs: &Mutex<Vec<Proc>>, grace: Duration) {
    if let Ok(mut v) = procs.lock() {
        for p in v.iter_mut() {
            p.stop(grace);
        }
        v.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup(steps: usize, step_timeout_ms: u64) -> EnsembleSetup {
        EnsembleSetup {
            config: EnsembleConfig {
                step_timeout_ms,
                startup_timeout_ms: 10_000,
                ..EnsembleConfig::default()
            },
            arm: ArmModel::single_joint(),
            plant_arm: Vec::new(),
            plant: PlantSpec {
                engine: cosim_plant::PlantEngine::Rapier,
                ..PlantSpec::default()
            },
            reference: Reference {
                tag: 1,
                dt: 1e-3,
                steps,
                dof: 1,
                data: Vec::new(),
            },
            max_param_values: 3,
        }
    }

    #[test]
    fn the_wait_for_a_result_grows_with_the_episode_not_a_fixed_cap() {
        assert_eq!(
            result_timeout(&setup(999, 5000)),
            Duration::from_millis(1000 * 5000 + 10_000)
        );
        // 10^7 steps: far beyond the 600 s the wait was once capped at.
        assert!(result_timeout(&setup(10_000_000, 5000)) > Duration::from_secs(600));
        // No overflow, whatever the numbers.
        assert!(result_timeout(&setup(usize::MAX - 1, u64::MAX)) >= Duration::from_secs(600));
    }

    #[test]
    fn workers_are_pinned_to_the_cores_they_were_given() {
        assert_eq!(worker_core(0, &[3, 5]), Some(3));
        assert_eq!(worker_core(1, &[3, 5]), Some(5));
        assert_eq!(worker_core(2, &[3, 5]), Some(3));
        assert_eq!(worker_core(0, &[]), None);
    }
}
