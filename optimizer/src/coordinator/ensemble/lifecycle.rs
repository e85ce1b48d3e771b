//! An [`Ensemble`] brought up and shut down: the run's shared memory claimed, a thread
//! per worker started, each waited for until it is ready; closing stops every worker,
//! host and process and removes the run's files. [`EnsembleWatch`] views its processes
//! from another thread.

use super::super::config::{EnsembleConfig, Transport};
use super::super::error::CoordinatorError;
use super::super::interrupt::interrupted;
use super::super::process::Proc;
use super::super::remote::{HostPool, HostsView};
use super::bringup::WorkerProcs;
use super::queue::{JobQueue, Queued};
use super::worker::{self, Channels, Readiness, Shared};
use cosim_bus::shm;
use cosim_bus::{Reference, RunNamespace};
use cosim_fmu::plant::PlantSource;
use cosim_model::model::ArmModel;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

/// What the ensemble needs to start its workers.
#[derive(Clone, Debug)]
pub struct EnsembleSetup {
    /// Workers and transport.
    pub config: EnsembleConfig,
    /// The arm every plant must simulate.
    pub arm: ArmModel,
    /// How `cosim plant` is told the arm: `--arm NAME` (built-in) or `--model-json JSON`.
    pub(crate) plant_arm: Vec<String>,
    /// The plant's engine and options, or its FMU (a `--plant-cmd` plant is told the
    /// substeps in its environment): `StudyConfig::plant_source`.
    pub plant: PlantSource,
    /// The reference trajectory.
    pub reference: Reference,
    /// Largest `lanes * n_params` of one episode.
    pub max_param_values: usize,
}

/// Decrements a count of serving workers when a worker thread ends.
struct ServingGuard(Arc<AtomicUsize>);

impl Drop for ServingGuard {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Running workers; see the module docs. Dropping it stops every process it started and
/// removes the run's shared memory.
pub struct Ensemble {
    pub(super) jobs: Option<Sender<Queued>>,
    #[cfg_attr(not(feature = "hosts"), allow(dead_code))]
    queue: JobQueue,
    /// Local worker threads still serving.
    serving: Arc<AtomicUsize>,
    pub(super) hosts: Option<HostPool>,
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

/// `(plant, controller)` process ids per worker.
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
        let (ready_tx, ready_rx) = channel::<Readiness>();
        let namespace = claim_namespace(&setup.config)?;
        // Set by a worker that finds its services taken: then the run's files are another
        // run's, and closing must not remove them.
        let not_ours = Arc::new(AtomicBool::new(false));
        let mut ensemble = Self::without_threads(setup.config.workers, job_tx, &job_rx, namespace);
        for w in 0..setup.config.workers as u32 {
            ensemble.spawn_worker(w, setup, &job_rx, &ready_tx, &not_ours)?;
        }
        drop(ready_tx);
        if let Some(e) = first_startup_error(&ready_rx, setup.config.workers) {
            if not_ours.load(Ordering::SeqCst) {
                ensemble.namespace = None;
            }
            ensemble.close();
            return Err(e);
        }
        Ok(ensemble)
    }

    /// An ensemble of `workers` workers fed by `jobs` (the sending end of `queue`), none
    /// of whose threads has started yet.
    fn without_threads(
        workers: usize,
        jobs: Sender<Queued>,
        queue: &JobQueue,
        namespace: Option<RunNamespace>,
    ) -> Self {
        Self {
            jobs: Some(jobs),
            queue: Arc::clone(queue),
            serving: Arc::new(AtomicUsize::new(0)),
            hosts: None,
            threads: Vec::new(),
            namespace,
            workers,
            procs: (0..workers).map(|_| WorkerProcs::default()).collect(),
            restarts: Arc::new(AtomicU64::new(0)),
            starts: (0..workers).map(|_| Arc::new(AtomicU32::new(0))).collect(),
        }
    }

    /// Starts worker `w`'s thread, taking jobs from `jobs` and telling `ready` when it is
    /// ready or why it could not start; it counts as serving until it ends.
    fn spawn_worker(
        &mut self,
        w: u32,
        setup: &EnsembleSetup,
        jobs: &JobQueue,
        ready: &Sender<Readiness>,
        not_ours: &Arc<AtomicBool>,
    ) -> Result<(), CoordinatorError> {
        let shared = Shared {
            procs: Arc::clone(&self.procs[w as usize]),
            not_ours: Arc::clone(not_ours),
            restarts: Arc::clone(&self.restarts),
            starts: Arc::clone(&self.starts[w as usize]),
        };
        self.serving.fetch_add(1, Ordering::SeqCst);
        let serving = ServingGuard(Arc::clone(&self.serving));
        let channels = Channels {
            ready: ready.clone(),
            jobs: Arc::clone(jobs),
        };
        let (setup, ns) = (setup.clone(), self.namespace.clone());
        let handle = std::thread::Builder::new()
            .name(format!("worker-{w}"))
            .spawn(move || {
                let _serving = serving;
                worker::serve(w, &setup, ns.as_ref(), channels, shared)
            })
            .map_err(|e| CoordinatorError::Other(format!("cannot start a worker thread: {e}")))?;
        self.threads.push(handle);
        Ok(())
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
    /// [`super::super::remote::HostPool::start`]).
    #[cfg_attr(not(feature = "hosts"), allow(dead_code))]
    pub(crate) fn attach_hosts(
        &mut self,
        start: impl FnOnce(JobQueue) -> Result<HostPool, CoordinatorError>,
    ) -> Result<(), CoordinatorError> {
        self.hosts = Some(start(Arc::clone(&self.queue))?);
        Ok(())
    }

    /// Waits until `n` remote hosts have said hello, or `timeout` passes.
    #[cfg(feature = "hosts")]
    pub(crate) fn await_hosts(&self, n: usize, timeout: std::time::Duration) {
        if let Some(pool) = &self.hosts {
            pool.await_hosts(n, timeout);
        }
    }

    /// What the remote hosts did so far (`None` without hosts).
    pub(crate) fn hosts_view(&self) -> Option<HostsView> {
        self.hosts.as_ref().map(HostPool::view)
    }

    /// Workers that take jobs now: local workers still running, plus one per episode
    /// slot of every remote host alive (at least 1). Batches are split by it; results do
    /// not depend on it.
    pub fn capacity(&self) -> usize {
        self.serving_now().max(1)
    }

    /// Local workers still running plus the remote hosts' episode slots alive.
    pub(super) fn serving_now(&self) -> usize {
        self.serving.load(Ordering::SeqCst) + self.hosts.as_ref().map_or(0, HostPool::serving)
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
        // The workers have stopped: an FMU plant killed last left its extraction, which
        // only its replacement would have removed.
        cosim_fmu::import::remove_dead_extractions();
    }
}

impl Drop for Ensemble {
    fn drop(&mut self) {
        self.close();
    }
}

/// The run's shared-memory namespace (`None` in-process): the configured run id or a
/// fresh one, claimed for this run once what crashed runs left is removed.
fn claim_namespace(config: &EnsembleConfig) -> Result<Option<RunNamespace>, CoordinatorError> {
    let ns = match config.transport {
        Transport::Shm => match &config.run_id {
            Some(id) => {
                RunNamespace::new(id).map_err(|e| CoordinatorError::Other(e.to_string()))?
            }
            None => RunNamespace::generate(),
        },
        Transport::Inproc => return Ok(None),
    };
    // What crashed runs left (decided by iceoryx2's dead-node detection; a run with a
    // live node is never touched), then this run's id, refused if a live run holds it.
    let stale = shm::cleanup_stale_runs_except(Some(&ns))
        + shm::claim_run(&ns).map_err(|e| CoordinatorError::Other(e.to_string()))?;
    if stale > 0 {
        tracing::info!(removed = stale, "removed the shared memory of crashed runs");
    }
    Ok(Some(ns))
}

/// Waits for each of `workers` workers to say whether it started; the first failure, if
/// any (as [`CoordinatorError::Interrupted`] once interrupted).
fn first_startup_error(ready: &Receiver<Readiness>, workers: usize) -> Option<CoordinatorError> {
    let mut first_error = None;
    for _ in 0..workers {
        match ready.recv() {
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
    first_error
}
