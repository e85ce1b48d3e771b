//! Run namespaces: every service name and every iceoryx2 file of a run carries the run id.
//!
//! A run id is used twice: as the prefix of every service name (`cosim/<run>/w0/state`),
//! so two ensembles on one host never see each other's samples, and as iceoryx2's global
//! file prefix (`cosim_<run>_`), so every shared-memory segment and node/service record
//! of the run is recognisable on disk and can be checked for and removed.

use iceoryx2::config::Config;
use iceoryx2::prelude::*;

/// Environment variable naming the run id for worker processes.
pub const ENV_RUN: &str = "COSIM_RUN";
/// Environment variable naming the worker id for worker processes.
pub const ENV_WORKER: &str = "COSIM_WORKER";

/// Index of a worker (one plant process and one controller process).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct WorkerId(pub u32);

impl std::fmt::Display for WorkerId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "worker {}", self.0)
    }
}

/// The per-worker and per-run channels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    /// Plant and controller -> coordinator: [`crate::Hello`].
    Hello,
    /// Coordinator -> plant and controller: [`crate::EpisodeSpec`].
    Episode,
    /// Coordinator -> controller: [`crate::ParamsHeader`] + `[f64]`.
    Params,
    /// Coordinator -> controller: [`crate::ReferenceHeader`] + `[f64]`.
    Reference,
    /// Plant -> controller: [`crate::StateBatch`].
    State,
    /// Controller -> plant: [`crate::TorqueBatch`].
    Torque,
    /// Controller -> coordinator: [`crate::EpisodeResult`].
    Result,
    /// Event: something arrived for the plant.
    WakePlant,
    /// Event: something arrived for the controller.
    WakeController,
    /// Event: something arrived for the coordinator.
    WakeCoordinator,
}

impl Channel {
    fn as_str(self) -> &'static str {
        match self {
            Self::Hello => "hello",
            Self::Episode => "episode",
            Self::Params => "params",
            Self::Reference => "reference",
            Self::State => "state",
            Self::Torque => "torque",
            Self::Result => "result",
            Self::WakePlant => "wake-plant",
            Self::WakeController => "wake-controller",
            Self::WakeCoordinator => "wake-coordinator",
        }
    }
}

/// A bad run id.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("run id {id:?} is not valid: use 1 to 48 characters from A-Z a-z 0-9 - _")]
pub struct RunIdError {
    /// The rejected id.
    pub id: String,
}

/// The namespace of one run: service names, node names and the iceoryx2 config.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunNamespace {
    run: String,
}

impl RunNamespace {
    /// A namespace for `run`, which must be 1-48 characters of `[A-Za-z0-9_-]`.
    pub fn new(run: &str) -> Result<Self, RunIdError> {
        let ok = !run.is_empty()
            && run.len() <= 48
            && run
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_');
        if ok {
            Ok(Self {
                run: run.to_owned(),
            })
        } else {
            Err(RunIdError { id: run.to_owned() })
        }
    }

    /// A fresh namespace unique on this host: process id plus a clock-derived nonce.
    pub fn generate() -> Self {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        Self {
            run: format!("r{}x{:x}", std::process::id(), nanos & 0xffff_ffff_ffff),
        }
    }

    /// The namespace named by [`ENV_RUN`].
    pub fn from_env() -> Result<Self, RunIdError> {
        Self::new(&std::env::var(ENV_RUN).unwrap_or_default())
    }

    /// The run id.
    pub fn run_id(&self) -> &str {
        &self.run
    }

    /// Name of a per-worker service: `cosim/<run>/w<worker>/<channel>`.
    pub fn service(&self, worker: WorkerId, channel: Channel) -> String {
        format!("cosim/{}/w{}/{}", self.run, worker.0, channel.as_str())
    }

    /// iceoryx2's global file prefix for this run.
    pub fn file_prefix(&self) -> String {
        format!("cosim_{}_", self.run)
    }

    /// iceoryx2's root directory for this run's node and service records (the files of
    /// the run in it carry [`RunNamespace::file_prefix`]).
    pub fn root_dir(&self) -> std::path::PathBuf {
        std::path::PathBuf::from(self.iox_config().global.root_path().to_string())
    }

    /// Node name of a role of a worker: `cosim-plant-w0`.
    pub fn node_name(&self, role: &str, worker: WorkerId) -> String {
        format!("cosim-{role}-w{}", worker.0)
    }

    /// The iceoryx2 config every process of this run uses: the default config with the
    /// run's file prefix.
    pub fn iox_config(&self) -> Config {
        let mut config = Config::default();
        // The run id was validated to be a plain file-name fragment.
        if let Ok(prefix) = FileName::new(self.file_prefix().as_bytes()) {
            config.global.prefix = prefix;
        }
        config
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_carry_the_run_and_worker() {
        let ns = RunNamespace::new("t1").unwrap();
        assert_eq!(ns.service(WorkerId(3), Channel::State), "cosim/t1/w3/state");
        assert_eq!(ns.file_prefix(), "cosim_t1_");
        assert_eq!(ns.iox_config().global.prefix.as_bytes(), b"cosim_t1_");
    }

    #[test]
    fn bad_run_ids_are_refused() {
        for bad in ["", "a/b", "a b", &"x".repeat(49)] {
            assert!(RunNamespace::new(bad).is_err(), "{bad:?}");
        }
        let ns = RunNamespace::generate();
        assert!(RunNamespace::new(ns.run_id()).is_ok());
    }
}
