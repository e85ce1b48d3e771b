//! The ensemble: W workers, each on its own coordinator thread, each either a pair of
//! processes over iceoryx2 or an in-process plant + controller. Episodes go to whichever
//! worker is free; results come back tagged with their job index, so the mapping from
//! particles to results never depends on scheduling.

use super::config::{EnsembleConfig, Transport};
use super::error::CoordinatorError;
use super::interrupt::interrupted;
use super::process::{affinity_cores, Launch, Proc, ENV_SUBSTEPS};
use cosim_bus::inproc::InprocWorker;
use cosim_bus::shm::{self, ShmWorker};
use cosim_bus::{
    EpisodeResult, EpisodeSpec, Exchange, ExchangeError, Params, Reference, RunNamespace, WorkerId,
    WorkerStatus,
};
use cosim_controller::TrackingController;
use cosim_plant::model::ArmModel;
use cosim_plant::{EngineOptions, EnginePlant, PlantAdapter, PlantEngine};
use std::sync::mpsc::{channel, Receiver, Sender};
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
    /// Physics steps per control period.
    pub substeps: u32,
    /// The plant's physics engine (built-in plants).
    pub plant_engine: PlantEngine,
    /// The reference trajectory.
    pub reference: Reference,
    /// Largest `lanes * n_params` of one episode.
    pub max_param_values: usize,
}

type JobResult = (usize, u32, Result<Box<EpisodeResult>, ExchangeError>);

/// A worker's processes as they are now (shm transport).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct WorkerProcesses {
    /// The plant's process id (the shell's, for a `--plant-cmd`).
    pub plant: Option<u32>,
    /// The controller's process id.
    pub controller: Option<u32>,
    /// How often the pair was brought up (1 + restarts), counted once both are ready.
    pub starts: u32,
}

/// Every worker's [`WorkerProcesses`], updated by the worker as it (re)starts them and
/// readable from any thread while the ensemble runs (`cosim stress` kills from it).
pub type ProcessTable = Arc<Mutex<Vec<WorkerProcesses>>>;

/// Running workers; see the module docs. Dropping it stops every process it started and
/// removes the run's shared memory.
pub struct Ensemble {
    jobs: Option<Sender<(usize, Job)>>,
    results: Receiver<JobResult>,
    threads: Vec<JoinHandle<()>>,
    namespace: Option<RunNamespace>,
    workers: usize,
    processes: ProcessTable,
}

impl Ensemble {
    /// Starts the workers and waits until each is ready (processes announced, reference
    /// delivered). On any failure everything started so far is stopped and removed.
    pub fn start(setup: &EnsembleSetup) -> Result<Self, CoordinatorError> {
        let (job_tx, job_rx) = channel::<(usize, Job)>();
        let job_rx = Arc::new(Mutex::new(job_rx));
        let (res_tx, res_rx) = channel::<JobResult>();
        let (ready_tx, ready_rx) = channel::<(u32, Result<(), String>)>();
        if setup.config.transport == Transport::Shm {
            let stale = shm::cleanup_stale_runs();
            if stale > 0 {
                tracing::info!(files = stale, "removed shared memory left by crashed runs");
            }
        }
        let namespace = match setup.config.transport {
            Transport::Shm => Some(match &setup.config.run_id {
                Some(id) => {
                    RunNamespace::new(id).map_err(|e| CoordinatorError::Other(e.to_string()))?
                }
                None => RunNamespace::generate(),
            }),
            Transport::Inproc => None,
        };
        let processes: ProcessTable = Arc::new(Mutex::new(vec![
            WorkerProcesses::default();
            setup.config.workers
        ]));
        let mut ensemble = Self {
            jobs: Some(job_tx),
            results: res_rx,
            threads: Vec::new(),
            namespace: namespace.clone(),
            workers: setup.config.workers,
            processes: Arc::clone(&processes),
        };
        for w in 0..setup.config.workers as u32 {
            let (setup, job_rx, res_tx, ready_tx, ns, table) = (
                setup.clone(),
                Arc::clone(&job_rx),
                res_tx.clone(),
                ready_tx.clone(),
                namespace.clone(),
                Arc::clone(&processes),
            );
            let handle = std::thread::Builder::new()
                .name(format!("worker-{w}"))
                .spawn(move || match ns {
                    Some(ns) => shm_worker(w, &setup, &ns, ready_tx, job_rx, res_tx, &table),
                    None => inproc_worker(w, &setup, ready_tx, job_rx, res_tx),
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
            ensemble.close();
            return Err(e);
        }
        Ok(ensemble)
    }

    /// Number of workers.
    pub fn workers(&self) -> usize {
        self.workers
    }

    /// The workers' processes, live (empty entries for the in-process transport).
    pub fn processes(&self) -> ProcessTable {
        Arc::clone(&self.processes)
    }

    /// Runs every job; returns their results in job order.
    pub fn run(&mut self, jobs: Vec<Job>) -> Result<Vec<Box<EpisodeResult>>, CoordinatorError> {
        let n = jobs.len();
        let Some(tx) = &self.jobs else {
            return Err(CoordinatorError::Other("the ensemble is closed".into()));
        };
        for (i, job) in jobs.into_iter().enumerate() {
            if tx.send((i, job)).is_err() {
                return Err(CoordinatorError::Other("every worker has stopped".into()));
            }
        }
        let mut out: Vec<Option<Box<EpisodeResult>>> = (0..n).map(|_| None).collect();
        for _ in 0..n {
            let Ok((i, w, result)) = self.results.recv() else {
                return Err(CoordinatorError::Other("every worker has stopped".into()));
            };
            match result {
                Ok(r) => out[i] = Some(r),
                Err(ExchangeError::Interrupted) => return Err(CoordinatorError::Interrupted),
                Err(_) if interrupted() => return Err(CoordinatorError::Interrupted),
                Err(e) => {
                    return Err(CoordinatorError::Worker {
                        worker: w,
                        message: exchange_advice(&e),
                    })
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
        ExchangeError::PeerDead { peer } => peer.clone(),
        ExchangeError::Timeout { .. } => {
            format!("{e}; is the process stuck? raise --step-timeout if episodes are long")
        }
        other => other.to_string(),
    }
}

fn next_job(jobs: &Mutex<Receiver<(usize, Job)>>) -> Option<(usize, Job)> {
    jobs.lock().ok()?.recv().ok()
}

fn inproc_worker(
    w: u32,
    setup: &EnsembleSetup,
    ready: Sender<(u32, Result<(), String>)>,
    jobs: Arc<Mutex<Receiver<(usize, Job)>>>,
    results: Sender<JobResult>,
) {
    let options = EngineOptions {
        substeps: setup.substeps,
        ..Default::default()
    };
    let plant = match EnginePlant::new(setup.plant_engine, setup.arm.clone(), options) {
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
    while let Some((i, job)) = next_job(&jobs) {
        let result = if interrupted() {
            Err(ExchangeError::Interrupted)
        } else {
            worker.run_episode(&job.spec, &job.params)
        };
        if results.send((i, w, result)).is_err() {
            break;
        }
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
    /// [`Bringup::bring_up`], then the new processes entered in `table`.
    fn start(
        &self,
        worker: &mut ShmWorker,
        procs: &Mutex<Vec<Proc>>,
        table: &ProcessTable,
    ) -> Result<(), String> {
        self.bring_up(worker, procs)?;
        let pid = |role: &str| {
            procs
                .lock()
                .ok()
                .and_then(|v| v.iter().find(|p| p.role == role).map(Proc::pid))
        };
        let (plant, controller) = (pid("plant"), pid("controller"));
        if let Some(entry) = table
            .lock()
            .ok()
            .as_mut()
            .and_then(|t| t.get_mut(self.w as usize))
        {
            entry.plant = plant;
            entry.controller = controller;
            entry.starts += 1;
        }
        Ok(())
    }

    /// Starts the plant and controller into `procs`, waits for their hellos, checks the
    /// plant's DOF and hands over the reference.
    fn bring_up(&self, worker: &mut ShmWorker, procs: &Mutex<Vec<Proc>>) -> Result<(), String> {
        let cfg = &self.setup.config;
        let id = WorkerId(self.w);
        let step_timeout = Duration::from_millis(cfg.step_timeout_ms);
        for (launch, role) in [(&self.plant, "plant"), (&self.controller, "controller")] {
            let substeps = [(ENV_SUBSTEPS, self.setup.substeps.to_string())];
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
                ExchangeError::Timeout { .. } => format!(
                    "{e} within {timeout:?}; is the plant command right (`{}`)? it must serve the run named by $COSIM_RUN and worker $COSIM_WORKER",
                    self.plant.describe()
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
            | ExchangeError::OutOfStep { .. },
        ) => true,
        Err(_) => false,
        Ok(r) => matches!(
            WorkerStatus::from_wire(r.status),
            Some(WorkerStatus::PlantDead | WorkerStatus::PlantTimeout | WorkerStatus::BadState)
        ),
    }
}

fn shm_worker(
    w: u32,
    setup: &EnsembleSetup,
    ns: &RunNamespace,
    ready: Sender<(u32, Result<(), String>)>,
    jobs: Arc<Mutex<Receiver<(usize, Job)>>>,
    results: Sender<JobResult>,
    table: &ProcessTable,
) {
    let cfg = &setup.config;
    let mut worker = match ShmWorker::create(ns, WorkerId(w), setup.max_param_values) {
        Ok(x) => x,
        Err(e) => {
            let _ = ready.send((
                w,
                Err(format!("cannot create its shared-memory services: {e}")),
            ));
            return;
        }
    };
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
                    .chain(["--substeps".into(), setup.substeps.to_string()])
                    .chain([
                        "--plant-engine".into(),
                        setup.plant_engine.as_str().to_string(),
                    ])
                    .collect(),
            ),
        },
        controller: Launch::SelfExe(vec!["controller".into()]),
        core: cfg
            .pin_cores
            .then(|| worker_core(w as usize, &affinity_cores()))
            .flatten(),
    };
    let procs: Arc<Mutex<Vec<Proc>>> = Arc::new(Mutex::new(Vec::new()));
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
    if let Err(msg) = bringup.start(&mut worker, &procs, table) {
        let _ = ready.send((w, Err(msg)));
        let _ = worker.shutdown();
        stop_all(&procs, Duration::from_millis(500));
        return;
    }
    let _ = ready.send((w, Ok(())));
    let mut restarts = 0u32;
    'jobs: while let Some((i, mut job)) = next_job(&jobs) {
        let mut result = worker.run_episode(&job.spec, &job.params);
        // Determinism makes a re-run on fresh processes give the same numbers.
        while needs_restart(&result) && restarts < cfg.restarts && !interrupted() {
            restarts += 1;
            let why = match &result {
                Err(e) => e.to_string(),
                Ok(r) => format!(
                    "episode status {:?} at step {}",
                    WorkerStatus::from_wire(r.status),
                    r.fail_step
                ),
            };
            tracing::warn!(
                worker = w,
                restart = restarts,
                of = cfg.restarts,
                "worker failed ({why}); restarting its processes and re-running its episode"
            );
            eprintln!("warning: worker {w} failed ({why}); restarting it ({restarts} of {}) and re-running its episode", cfg.restarts);
            stop_all(&procs, Duration::ZERO);
            if let Err(msg) = bringup.start(&mut worker, &procs, table) {
                result = Err(ExchangeError::Invalid(format!("restart failed: {msg}")));
                break;
            }
            job.spec.episode += RETRY_EPISODE_STRIDE;
            job.params.header.episode = job.spec.episode;
            result = worker.run_episode(&job.spec, &job.params);
        }
        let failed = result.is_err();
        if results.send((i, w, result)).is_err() || failed {
            break 'jobs;
        }
    }
    let _ = worker.shutdown();
    stop_all(&procs, Duration::from_secs(2));
    drop(worker);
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
