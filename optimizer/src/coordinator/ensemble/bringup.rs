//! A worker's plant and controller processes: how they are launched (`cosim plant` for
//! the study's arm or the configured plant command, `cosim controller`), checked once up
//! (their hellos, the plant's DOF, the reference handed over), watched while episodes
//! run, and stopped; and the core they are pinned to.

use super::super::interrupt::interrupted;
use super::super::process::{affinity_cores, Launch, Proc, ENV_SUBSTEPS};
use super::super::test_hooks;
use super::lifecycle::EnsembleSetup;
use cosim_bus::shm::ShmWorker;
use cosim_bus::{Exchange, ExchangeError, RunNamespace, WorkerId};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Per worker: the plant and controller processes it runs now.
pub(super) type WorkerProcs = Arc<Mutex<Vec<Proc>>>;

/// How worker `w`'s processes are started and checked.
pub(super) struct Bringup<'a> {
    w: u32,
    setup: &'a EnsembleSetup,
    ns: &'a RunNamespace,
    plant: Launch,
    controller: Launch,
    core: Option<usize>,
}

impl<'a> Bringup<'a> {
    /// How worker `w` of run `ns` starts its processes: the configured plant command or
    /// `cosim plant` for the study's arm, `cosim controller` (unless a test names
    /// another: [`test_hooks::CONTROLLER_CMD`]), on the worker's core if the config pins them.
    pub(super) fn new(w: u32, setup: &'a EnsembleSetup, ns: &'a RunNamespace) -> Self {
        let cfg = &setup.config;
        Self {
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
            controller: match test_hooks::controller_cmd() {
                Some(line) => Launch::Shell(line.to_owned()),
                None => Launch::SelfExe(vec!["controller".into()]),
            },
            core: cfg
                .pin_cores
                .then(|| worker_core(w as usize, &affinity_cores()))
                .flatten(),
        }
    }
}

impl Bringup<'_> {
    /// Starts the plant and controller into `procs`, waits for their hellos, checks the
    /// plant's DOF and hands over the reference.
    pub(super) fn start(
        &self,
        worker: &mut ShmWorker,
        procs: &Mutex<Vec<Proc>>,
    ) -> Result<(), String> {
        self.launch(procs)?;
        // A process that already exited explains itself best.
        self.check(worker).map_err(|msg| {
            procs
                .lock()
                .ok()
                .and_then(|mut v| v.iter_mut().find_map(|p| p.exited()))
                .unwrap_or(msg)
        })
    }

    /// Starts the plant, then the controller, into `procs`.
    fn launch(&self, procs: &Mutex<Vec<Proc>>) -> Result<(), String> {
        let cfg = &self.setup.config;
        let id = WorkerId(self.w);
        let step_timeout = Duration::from_millis(cfg.step_timeout_ms);
        for (launch, role) in [(&self.plant, "plant"), (&self.controller, "controller")] {
            let substeps = [(ENV_SUBSTEPS, self.setup.plant.substeps().to_string())];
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
        Ok(())
    }

    /// Waits for the started processes' hellos, checks the plant's DOF against the arm's
    /// and hands over the reference.
    fn check(&self, worker: &mut ShmWorker) -> Result<(), String> {
        let cfg = &self.setup.config;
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
    }
}

/// Has `worker` check, while it waits, that it is not interrupted and that none of the
/// processes in `procs` has exited.
pub(super) fn watch_processes(worker: &mut ShmWorker, procs: &WorkerProcs) {
    let watched = Arc::clone(procs);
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

/// Whether a process in `procs` was killed by a signal (a start that failed so is worth
/// another try; one that exited with a status of its own would fail again).
pub(super) fn any_killed(procs: &Mutex<Vec<Proc>>) -> bool {
    procs
        .lock()
        .is_ok_and(|mut v| v.iter_mut().any(Proc::killed_by_signal))
}

/// Stops every process in `procs` (each given `grace` to exit) and forgets them.
pub(super) fn stop_all(procs: &Mutex<Vec<Proc>>, grace: Duration) {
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

    #[test]
    fn workers_are_pinned_to_the_cores_they_were_given() {
        assert_eq!(worker_core(0, &[3, 5]), Some(3));
        assert_eq!(worker_core(1, &[3, 5]), Some(5));
        assert_eq!(worker_core(2, &[3, 5]), Some(3));
        assert_eq!(worker_core(0, &[]), None);
    }
}
