//! The iceoryx2 transport: a worker is a plant process and a controller process joined by
//! shared-memory publish-subscribe services, woken by event services.
//!
//! - [`serve_plant`] and [`serve_controller`] run a [`PlantNode`](crate::PlantNode) /
//!   [`ControllerNode`](crate::ControllerNode) as a worker's process.
//! - [`ShmWorker`] is the coordinator's handle on one worker; it implements
//!   [`Exchange`](crate::Exchange).
//! - [`cleanup_run`] removes whatever files a run left behind.
//!
//! Waiting ([`WaitPolicy`]): a short poll with `yield_now` (cheap when plant and controller
//! share a core), then a blocking event wait in slices with a deadline. On a deadline the
//! peer's liveness is checked with `Node::list` and a typed error returned.

mod controller_side;
mod coordinator_side;
mod liveness;
mod plant_side;
mod ports;
mod wait;

pub use controller_side::serve_controller;
pub use coordinator_side::ShmWorker;
pub use liveness::{
    claim_run, cleanup_run, cleanup_stale_runs, cleanup_stale_runs_except, leftover_files,
    peer_state, PeerState,
};
pub use plant_side::{serve_plant, ENV_COORDINATOR_PID};
pub use wait::WaitPolicy;

use std::time::Duration;

/// Options of a serving worker process.
#[derive(Clone, Debug)]
pub struct ServeOptions {
    /// The run's namespace.
    pub namespace: crate::RunNamespace,
    /// Which worker this process serves.
    pub worker: crate::WorkerId,
    /// Longest wait for a sample of the running episode before the peer is checked and the
    /// episode abandoned.
    pub step_timeout: Duration,
    /// How long to poll before blocking.
    pub wait: WaitPolicy,
    /// Exit when the parent process, or the coordinator named by [`ENV_COORDINATOR_PID`],
    /// goes away (set for processes the coordinator starts).
    pub exit_with_parent: bool,
}

impl ServeOptions {
    /// Options from the environment the coordinator sets ([`crate::ENV_RUN`],
    /// [`crate::ENV_WORKER`], `COSIM_STEP_TIMEOUT_MS`, and `COSIM_SPIN_US` for the poll before blocking), with
    /// `exit_with_parent` on.
    pub fn from_env() -> Result<Self, crate::ExchangeError> {
        let namespace = crate::RunNamespace::from_env().map_err(|e| {
            crate::ExchangeError::Invalid(format!(
                "{e}; a worker process needs {} (and {}) set, as `cosim run` does",
                crate::ENV_RUN,
                crate::ENV_WORKER
            ))
        })?;
        let worker = std::env::var(crate::ENV_WORKER)
            .ok()
            .and_then(|v| v.parse::<u32>().ok())
            .ok_or_else(|| {
                crate::ExchangeError::Invalid(format!(
                    "{} must be a worker number",
                    crate::ENV_WORKER
                ))
            })?;
        let step_timeout = std::env::var("COSIM_STEP_TIMEOUT_MS")
            .ok()
            .and_then(|v| v.parse::<u64>().ok())
            .map(Duration::from_millis)
            .unwrap_or(Duration::from_secs(5));
        let mut wait = WaitPolicy::default();
        if let Some(us) = std::env::var("COSIM_SPIN_US")
            .ok()
            .and_then(|v| v.parse::<u64>().ok())
        {
            wait.spin = Duration::from_micros(us);
        }
        Ok(Self {
            namespace,
            worker: crate::WorkerId(worker),
            step_timeout,
            wait,
            exit_with_parent: true,
        })
    }

    /// Options from explicit flags where given, else from the environment. With both
    /// `run` and `worker` given the process is taken to be started by hand: it does not
    /// exit with its parent.
    pub fn from_env_or(
        run: Option<&str>,
        worker: Option<u32>,
    ) -> Result<Self, crate::ExchangeError> {
        let invalid = |e: crate::RunIdError| crate::ExchangeError::Invalid(e.to_string());
        if let (Some(run), Some(worker)) = (run, worker) {
            return Ok(Self {
                namespace: crate::RunNamespace::new(run).map_err(invalid)?,
                worker: crate::WorkerId(worker),
                step_timeout: Duration::from_secs(5),
                wait: WaitPolicy::default(),
                exit_with_parent: false,
            });
        }
        let mut opts = Self::from_env()?;
        if let Some(run) = run {
            opts.namespace = crate::RunNamespace::new(run).map_err(invalid)?;
        }
        if let Some(worker) = worker {
            opts.worker = crate::WorkerId(worker);
        }
        Ok(opts)
    }
}
