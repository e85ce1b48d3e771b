//! [`EnsembleConfig`]: the workers that run a study's episodes, and [`Transport`].

use serde::{Deserialize, Serialize};

cosim_model::named_enum! {
    /// How episodes reach plants (also `--transport`: each variant's first line is its help).
    pub enum Transport: "transport" {
        /// Worker processes over iceoryx2 shared memory.
        ///
        /// A plant and a controller process per worker, exchanging states and torques over
        /// iceoryx2 shared memory.
        Shm = "shm",
        /// Plant and controller on one thread per worker.
        ///
        /// The plant and the controller are called in turn on the worker's thread.
        Inproc = "inproc",
    }
}

/// The workers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnsembleConfig {
    /// Transport. Default shm.
    pub transport: Transport,
    /// Number of workers. Default: the cores this process may run on (its CPU affinity
    /// mask), at most `cosim_bus::MAX_WORKERS` (64).
    pub workers: usize,
    /// Most lanes per worker episode (particles simulated together). A batch is split
    /// into episodes of at most this many lanes, and into no fewer episodes than there
    /// are workers (so every worker gets work). Default 64 (the best or near-best
    /// throughput in `cosim bench` on both built-in arms).
    pub lanes: usize,
    /// Command started as each worker's plant instead of the built-in one (shm only).
    pub plant_cmd: Option<String>,
    /// Longest silence of a peer within an episode (ms). Default 5000.
    pub step_timeout_ms: u64,
    /// Longest wait for worker processes to announce themselves (ms). Default 10000.
    pub startup_timeout_ms: u64,
    /// Pin worker w's plant and controller together to core `w mod n` of the n cores of
    /// this process's affinity mask. Default true.
    pub pin_cores: bool,
    /// Run id naming the run's services and shared-memory files; default: generated,
    /// unique on this host.
    pub run_id: Option<String>,
    /// Re-runs of one episode whose worker died, fell silent or sent malformed samples
    /// (on freshly started processes each time): a budget per episode, not per run. An
    /// episode that fails every time is run again one particle at a time, and a particle
    /// that still fails is recorded as failed, with the reason; the run goes on (unless
    /// the failure came before the plant's first state, or every particle of a batch
    /// failed: then the worker, not the particles, is broken and the run fails).
    /// Default 2.
    pub restarts: u32,
    /// Zenoh endpoints of `cosim host` agents that serve the run beside (or instead of)
    /// the local workers, e.g. `tcp/10.0.0.2:7447`. Default none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub connect: Vec<String>,
    /// A Zenoh config file for the connection to the hosts (endpoints, TLS certificates,
    /// user and password); `connect` adds to its endpoints. Default none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hosts_file: Option<std::path::PathBuf>,
    /// Longest wait for a host while nothing serves the run (no local worker and no host
    /// alive), and for a host's study to load (ms). Default 30000.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub host_timeout_ms: Option<u64>,
}

impl EnsembleConfig {
    /// Whether the run is served by remote hosts too.
    pub fn has_hosts(&self) -> bool {
        !self.connect.is_empty() || self.hosts_file.is_some()
    }

    /// [`Self::host_timeout_ms`] or its default.
    pub fn host_timeout(&self) -> std::time::Duration {
        std::time::Duration::from_millis(self.host_timeout_ms.unwrap_or(30_000))
    }
}

impl Default for EnsembleConfig {
    fn default() -> Self {
        Self {
            transport: Transport::Shm,
            workers: crate::coordinator::process::affinity_cores()
                .len()
                .clamp(1, cosim_bus::MAX_WORKERS),
            lanes: 64,
            plant_cmd: None,
            step_timeout_ms: 5000,
            startup_timeout_ms: 10000,
            pin_cores: true,
            run_id: None,
            restarts: 2,
            connect: Vec::new(),
            hosts_file: None,
            host_timeout_ms: None,
        }
    }
}
