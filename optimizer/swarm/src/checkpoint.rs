//! Checkpoints: the configuration, the seed and the whole [`SwarmState`] (its random
//! generator included) as one JSON document. Resuming from one continues the run exactly
//! as if it had never stopped. The problem must not change in between (the executor
//! checks its shape and bounds).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::config::SwarmConfig;
use super::error::SwarmError;
use super::state::SwarmState;

/// Format version written into each checkpoint.
pub const CHECKPOINT_FORMAT: u32 = 1;

/// A resumable snapshot of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// [`CHECKPOINT_FORMAT`].
    pub format: u32,
    /// The run's configuration.
    pub config: SwarmConfig,
    /// The seed the run started from (for the record; the generator's state is in `state`).
    pub seed: u64,
    /// The state after the last completed iteration.
    pub state: SwarmState,
}

impl Checkpoint {
    /// Writes the checkpoint as JSON, atomically (a temporary file renamed over `path`).
    pub fn save(&self, path: &Path) -> Result<(), SwarmError> {
        let io = |source| SwarmError::CheckpointIo {
            path: path.to_path_buf(),
            source,
        };
        let json = serde_json::to_vec(self).map_err(|source| SwarmError::CheckpointFormat {
            path: path.to_path_buf(),
            source,
        })?;
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".tmp");
        std::fs::write(&tmp, json).map_err(io)?;
        std::fs::rename(&tmp, path).map_err(io)
    }

    /// Reads a checkpoint written by [`Checkpoint::save`].
    pub fn load(path: &Path) -> Result<Self, SwarmError> {
        let bytes = std::fs::read(path).map_err(|source| SwarmError::CheckpointIo {
            path: path.to_path_buf(),
            source,
        })?;
        serde_json::from_slice(&bytes).map_err(|source| SwarmError::CheckpointFormat {
            path: path.to_path_buf(),
            source,
        })
    }
}
