//! One worker thread's life: over shared memory its services are created, its processes
//! brought up, then it runs jobs from the queue (restarting its processes as the restart
//! policy says) until the queue closes or a job fails it for good; in-process it builds a
//! plant and a controller and runs jobs on them.

use super::super::interrupt::interrupted;
use super::bringup::{any_killed, stop_all, watch_processes, Bringup, WorkerProcs};
use super::lifecycle::EnsembleSetup;
use super::queue::{next_job, JobOutcome, JobQueue, Served};
use super::retry::{Runner, RESTART_TRIES};
use super::timeouts::result_timeout;
use cosim_bus::inproc::InprocWorker;
use cosim_bus::shm::ShmWorker;
use cosim_bus::{Exchange, ExchangeError, RunNamespace, WorkerId};
use cosim_controller::TrackingController;
use cosim_plant::PlantAdapter;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};
use std::sync::mpsc::Sender;
use std::sync::Arc;
use std::time::Duration;

/// A worker's word on its start: its index, and why it could not start if it could not.
pub(super) type Readiness = (u32, Result<(), String>);

/// What a worker thread shares with the ensemble.
pub(super) struct Shared {
    pub(super) procs: WorkerProcs,
    /// Set when the worker finds its services taken by another run.
    pub(super) not_ours: Arc<AtomicBool>,
    /// Counts successful restarts.
    pub(super) restarts: Arc<AtomicU64>,
    /// Counts this worker's starts (first and restarts) once ready.
    pub(super) starts: Arc<AtomicU32>,
}

/// A worker thread's channels to the ensemble.
pub(super) struct Channels {
    pub(super) ready: Sender<Readiness>,
    pub(super) jobs: JobQueue,
}

/// Worker `w`'s thread: over shared memory in run `ns`, or in-process without one.
pub(super) fn serve(
    w: u32,
    setup: &EnsembleSetup,
    ns: Option<&RunNamespace>,
    channels: Channels,
    shared: Shared,
) {
    match ns {
        Some(ns) => shm_worker(w, setup, ns, channels, shared),
        None => inproc_worker(w, setup, channels.ready, channels.jobs),
    }
}

/// A worker of plant and controller processes over iceoryx2.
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
    let Some(mut worker) = create_services(w, setup, ns, &ready, &not_ours) else {
        return;
    };
    let bringup = Bringup::new(w, setup, ns);
    watch_processes(&mut worker, &procs);
    // A first start whose process was killed from outside (as a restart's may be) is
    // tried again; one that failed on its own (a wrong plant command, say) fails now.
    let mut started = bringup.start(&mut worker, &procs);
    for _ in 1..RESTART_TRIES {
        if started.is_ok() || interrupted() || !any_killed(&procs) {
            break;
        }
        stop_all(&procs, Duration::ZERO);
        started = bringup.start(&mut worker, &procs);
    }
    if let Err(msg) = started {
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
        budget: setup.config.restarts,
        fresh_ids: 0,
        restarts,
        starts,
    };
    run_jobs(&mut runner, &jobs);
    runner.shut_down();
}

/// Worker `w`'s shared-memory services, waiting up to [`result_timeout`] for a result;
/// `None` (said on `ready`) if they cannot be created, with `not_ours` set when another
/// run holds them.
fn create_services(
    w: u32,
    setup: &EnsembleSetup,
    ns: &RunNamespace,
    ready: &Sender<Readiness>,
    not_ours: &AtomicBool,
) -> Option<ShmWorker> {
    let mut worker = match ShmWorker::create(ns, WorkerId(w), setup.max_param_values) {
        Ok(x) => x,
        Err(e @ ExchangeError::RunInUse { .. }) => {
            not_ours.store(true, Ordering::SeqCst);
            let _ = ready.send((w, Err(e.to_string())));
            return None;
        }
        Err(e) => {
            let _ = ready.send((
                w,
                Err(format!("cannot create its shared-memory services: {e}")),
            ));
            return None;
        }
    };
    worker.set_result_timeout(result_timeout(setup));
    Some(worker)
}

/// Runs jobs from the queue until it closes or a job fails the worker for good (its
/// outcome, sent back, says why).
fn run_jobs(runner: &mut Runner, jobs: &JobQueue) {
    while let Some(q) = next_job(jobs) {
        let outcome = if interrupted() {
            Err(ExchangeError::Interrupted)
        } else {
            runner.run_job(q.job)
        };
        let failed = outcome.is_err();
        let _ = q.reply.send(Served::Local {
            index: q.index,
            worker: runner.w,
            result: outcome,
        });
        if failed {
            break;
        }
    }
}

/// A worker of an in-process plant and controller.
fn inproc_worker(w: u32, setup: &EnsembleSetup, ready: Sender<Readiness>, jobs: JobQueue) {
    let plant = match setup.plant.build(setup.arm.clone()) {
        Ok(p) => p,
        Err(e) => {
            let _ = ready.send((w, Err(e)));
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
