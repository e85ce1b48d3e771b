//! A run's directory and its checkpoint: what `cosim run --out DIR` owns while it runs,
//! and what `cosim run --resume DIR` continues from.
//!
//! ```text
//! DIR/
//!   .cosim-run.lock          held (flock) by the one run writing DIR
//!   result.json, report/     written at the end (result.json atomically)
//!   checkpoint/              while the run lasts; removed once result.json is written
//!     run.json               config, arm and version, written at the start
//!     evals-00000000.json    the records of one batch, named by the index of its first
//!     evals-00000050.json    ...
//!     state.json             the swarm's checkpoint after the last complete iteration
//! ```
//!
//! Every file is written atomically: to a temporary name, fsynced, renamed, and the
//! directory fsynced. A batch's records are written before the swarm's state that counts
//! them, so `state.json` never counts a record that is not on disk; records beyond its
//! count (a batch evaluated, the state not yet saved) are ignored and written again.
//! The swarm is deterministic given its state, so a resumed run ends exactly as an
//! uninterrupted one: the swarm's state carries its random generator, and every
//! evaluation the resumed run has not made yet is made by the same episode as it would
//! have been.

use super::config::RunConfig;
use super::error::CoordinatorError;
use super::study::EvaluationRecord;
// The kill points of the tests of resumption (`test_hooks::KILL_AT`): the checkpoint's own,
// and the study's (`checkpoint::fault_point("evaluated")`).
pub(crate) use super::test_hooks::fault_point;
use cosim_model::model::ArmModel;
use cosim_swarm::Checkpoint;
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Format of `checkpoint/run.json` and `checkpoint/state.json` this build writes; it
/// reads formats 1 to this one ([`super::format::CHECKPOINT`]): format 1, of the release
/// before, differs only in spelling the objectives `"itae-effort"`, which still reads.
pub(crate) const RUN_CHECKPOINT_FORMAT: u32 = super::format::CHECKPOINT.current;

const LOCK: &str = ".cosim-run.lock";
const CHECKPOINT: &str = "checkpoint";
const RUN: &str = "run.json";
const STATE: &str = "state.json";
const RESULT: &str = "result.json";

/// `checkpoint/run.json`: what the run is, fixed at its start.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunRecord {
    /// The checkpoint's format ([`super::format::CHECKPOINT`]).
    pub format: u32,
    /// The cosim version that started the run (a resume must be the same version).
    pub version: String,
    /// The effective config.
    pub config: RunConfig,
    /// The arm as the run read it at its start (a model file changed since is not read).
    pub arm: ArmModel,
}

/// `checkpoint/state.json`: the swarm after its last complete iteration.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct StateRecord {
    /// The checkpoint's format ([`super::format::CHECKPOINT`]).
    pub format: u32,
    /// Wall-clock seconds the run has spent so far, over all its sessions.
    pub seconds: f64,
    /// The swarm's checkpoint (config, seed, state, random generator).
    pub swarm: Checkpoint,
}

/// What a resumed run starts from.
#[derive(Clone, Debug)]
pub(crate) struct Resumed {
    /// The swarm after its last complete iteration (`None`: killed before the initial
    /// population was evaluated; the run starts again).
    pub state: Option<StateRecord>,
    /// The records the state counts, in order.
    pub records: Vec<EvaluationRecord>,
}

/// How [`RunDir::open`] treats what it finds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OpenMode {
    /// A new run: refuses a directory that holds another run's results or checkpoint.
    New,
    /// A new run that replaces whatever the directory holds (`--force`).
    Replace,
    /// Continue the checkpoint in the directory (`--resume`).
    Resume,
}

/// A run's output directory, locked for as long as the value lives.
#[derive(Debug)]
pub struct RunDir {
    path: PathBuf,
    _lock: File,
}

fn io(path: &Path, source: std::io::Error) -> CoordinatorError {
    CoordinatorError::Io {
        path: path.display().to_string(),
        source,
    }
}

fn other(message: String) -> CoordinatorError {
    CoordinatorError::Other(message)
}

/// Writes `bytes` to `path` atomically: a temporary file in the same directory, fsynced,
/// renamed over `path`, and the directory fsynced. A kill at any moment leaves either the
/// old file or the new one (and perhaps a stray temporary file, overwritten next time).
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CoordinatorError> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let mut file = File::create(&tmp).map_err(|e| io(&tmp, e))?;
    file.write_all(bytes).map_err(|e| io(&tmp, e))?;
    file.sync_all().map_err(|e| io(&tmp, e))?;
    drop(file);
    fault_point("before-rename");
    std::fs::rename(&tmp, path).map_err(|e| io(path, e))?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        // The rename is durable once the directory is: fsync it (best effort where the
        // file system refuses to open directories).
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

fn to_json<T: Serialize>(value: &T) -> Result<Vec<u8>, CoordinatorError> {
    serde_json::to_vec(value).map_err(|e| other(format!("cannot encode the checkpoint: {e}")))
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, CoordinatorError> {
    let text = cosim_model::files::read_text(
        path,
        cosim_model::files::MAX_RESULT_BYTES,
        "a checkpoint file",
        "give the directory of a run cosim checkpointed",
    )
    .map_err(|e| io(path, e))?;
    serde_json::from_str(&text).map_err(|e| {
        other(format!(
            "{} is not a cosim checkpoint file ({e}); it may have been edited or written by another program",
            path.display()
        ))
    })
}

/// Checks the format of the checkpoint file `path` before its fields are read: a newer
/// one is refused, saying which formats this build reads.
fn check_format(path: &Path) -> Result<(), CoordinatorError> {
    let value: serde_json::Value = read_json(path)?;
    super::format::CHECKPOINT
        .of_json(&value)
        .map_err(|e| other(format!("{}: {e}", path.display())))?;
    Ok(())
}

/// Takes the exclusive advisory lock of `dir` (`DIR/.cosim-run.lock`, flock), or says which
/// run holds it.
fn lock(dir: &Path) -> Result<File, CoordinatorError> {
    use std::os::fd::AsRawFd;
    let path = dir.join(LOCK);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .read(true)
        .write(true)
        .open(&path)
        .map_err(|e| io(&path, e))?;
    // SAFETY: flock on a file descriptor this function owns; no memory is involved.
    let rc = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
    if rc != 0 {
        let holder = std::fs::read_to_string(&path).unwrap_or_default();
        let holder = holder.trim();
        return Err(other(format!(
            "{} is in use by another cosim run{}; wait for it to end or choose another --out",
            dir.display(),
            if holder.is_empty() {
                String::new()
            } else {
                format!(" (pid {holder})")
            }
        )));
    }
    let mut f = &file;
    let _ = f.set_len(0);
    let _ = write!(f, "{}", std::process::id());
    Ok(file)
}

impl RunDir {
    /// Opens (creating) `path` for a run and locks it. [`OpenMode::New`] refuses a
    /// directory that holds a `result.json` or a checkpoint; [`OpenMode::Replace`] removes
    /// the checkpoint it finds (the old `result.json` is replaced at the end, atomically);
    /// [`OpenMode::Resume`] needs a checkpoint.
    pub fn open(path: &Path, mode: OpenMode) -> Result<Self, CoordinatorError> {
        if path.exists() && !path.is_dir() {
            return Err(other(format!(
                "--out {} is a file, not a directory; choose a directory for the results",
                path.display()
            )));
        }
        if mode == OpenMode::Resume && !path.is_dir() {
            return Err(other(format!(
                "--resume {}: no such directory; give the --out directory of the run to continue",
                path.display()
            )));
        }
        std::fs::create_dir_all(path).map_err(|e| {
            other(format!(
                "cannot create the output directory {} ({e}); choose a writable --out",
                path.display()
            ))
        })?;
        let lock = lock(path).map_err(|e| match e {
            CoordinatorError::Io { source, .. } => other(format!(
                "cannot write in the output directory {} ({source}); choose a writable --out",
                path.display()
            )),
            e => e,
        })?;
        let dir = Self {
            path: path.to_path_buf(),
            _lock: lock,
        };
        let checkpoint = dir.checkpoint_dir();
        let has_checkpoint = checkpoint.join(RUN).is_file();
        let has_result = path.join(RESULT).is_file();
        match mode {
            OpenMode::New if has_checkpoint => {
                return Err(other(format!(
                    "{} holds the checkpoint of an unfinished run; continue it with `cosim run --resume {}`, or add --force to start a new run there (the checkpoint is lost)",
                    path.display(),
                    path.display()
                )))
            }
            OpenMode::New if has_result => {
                return Err(other(format!(
                    "{} already holds the result of another run (result.json); choose another --out, or add --force to replace it",
                    path.display()
                )))
            }
            OpenMode::Resume if !has_checkpoint => {
                return Err(other(if has_result {
                    format!(
                        "{} holds a finished run (result.json) and no checkpoint: there is nothing to resume",
                        path.display()
                    )
                } else {
                    format!(
                        "{} holds no checkpoint of a cosim run; give the --out directory of the run to continue",
                        path.display()
                    )
                }))
            }
            OpenMode::Replace if checkpoint.exists() => {
                std::fs::remove_dir_all(&checkpoint).map_err(|e| io(&checkpoint, e))?;
            }
            _ => {}
        }
        Ok(dir)
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn checkpoint_dir(&self) -> PathBuf {
        self.path.join(CHECKPOINT)
    }

    /// The run's journal (in `checkpoint/`).
    pub fn journal(&self) -> Journal {
        Journal {
            dir: self.checkpoint_dir(),
        }
    }

    /// Writes `result.json` (atomically).
    pub fn write_result(&self, json: &[u8]) -> Result<PathBuf, CoordinatorError> {
        let path = self.path.join(RESULT);
        write_atomic(&path, json)?;
        Ok(path)
    }

    /// Removes the checkpoint (once the result is written). `run.json`, which marks a
    /// checkpoint, goes first: a process killed half-way through leaves a finished run
    /// (result.json, no checkpoint to resume), never a checkpoint short of its records.
    pub fn remove_checkpoint(&self) -> Result<(), CoordinatorError> {
        let dir = self.checkpoint_dir();
        let marker = dir.join(RUN);
        match std::fs::remove_file(&marker) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(io(&marker, e)),
            _ => {}
        }
        match std::fs::remove_dir_all(&dir) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(io(&dir, e)),
            _ => Ok(()),
        }
    }
}

/// The checkpoint directory of a run: where the study writes each batch's records and the
/// executor the swarm's state.
#[derive(Clone, Debug)]
pub struct Journal {
    dir: PathBuf,
}

fn segment_name(first: usize) -> String {
    format!("evals-{first:08}.json")
}

impl Journal {
    /// Writes `run.json` (the start of a new run).
    pub fn start(&self, config: &RunConfig, arm: &ArmModel) -> Result<(), CoordinatorError> {
        std::fs::create_dir_all(&self.dir).map_err(|e| io(&self.dir, e))?;
        let record = RunRecord {
            format: RUN_CHECKPOINT_FORMAT,
            version: env!("CARGO_PKG_VERSION").into(),
            config: config.clone(),
            arm: arm.clone(),
        };
        write_atomic(&self.dir.join(RUN), &to_json(&record)?)
    }

    /// Reads `run.json` and checks it was written by this version of cosim, in a format
    /// this build reads.
    pub fn run_record(&self) -> Result<RunRecord, CoordinatorError> {
        let path = self.dir.join(RUN);
        check_format(&path)?;
        let record: RunRecord = read_json(&path)?;
        let version = env!("CARGO_PKG_VERSION");
        if record.version != version {
            return Err(other(format!(
                "the checkpoint in {} was written by cosim {} (format {}), this is cosim {version} (format {RUN_CHECKPOINT_FORMAT}); resume it with the version that started it",
                self.dir.display(),
                record.version,
                record.format
            )));
        }
        Ok(record)
    }

    /// Writes the records of one batch, the first of which is the run's `first`-th.
    pub(crate) fn write_batch(
        &self,
        first: usize,
        records: &[EvaluationRecord],
    ) -> Result<(), CoordinatorError> {
        write_atomic(&self.dir.join(segment_name(first)), &to_json(&records)?)?;
        fault_point("batch-written");
        Ok(())
    }

    /// Writes the swarm's state (after the batches it counts).
    pub fn write_state(&self, seconds: f64, swarm: &Checkpoint) -> Result<(), CoordinatorError> {
        let record = StateRecord {
            format: RUN_CHECKPOINT_FORMAT,
            seconds,
            swarm: swarm.clone(),
        };
        write_atomic(&self.dir.join(STATE), &to_json(&record)?)?;
        fault_point("state-written");
        Ok(())
    }

    /// Reads the state and the records it counts.
    pub(crate) fn load(&self) -> Result<Resumed, CoordinatorError> {
        let path = self.dir.join(STATE);
        if !path.is_file() {
            return Ok(Resumed {
                state: None,
                records: Vec::new(),
            });
        }
        check_format(&path)?;
        let state: StateRecord = read_json(&path)?;
        let wanted = state.swarm.state.evaluations;
        let mut records: Vec<EvaluationRecord> = Vec::with_capacity(wanted);
        while records.len() < wanted {
            let segment = self.dir.join(segment_name(records.len()));
            if !segment.is_file() {
                return Err(other(format!(
                    "the checkpoint in {} counts {wanted} evaluations but holds only {} ({} is missing); it is damaged: start the run again with --force",
                    self.dir.display(),
                    records.len(),
                    segment.display()
                )));
            }
            let batch: Vec<EvaluationRecord> = read_json(&segment)?;
            if batch.is_empty() {
                return Err(other(format!(
                    "{} holds no records; the checkpoint is damaged: start the run again with --force",
                    segment.display()
                )));
            }
            records.extend(batch);
        }
        if records.len() != wanted {
            return Err(other(format!(
                "the checkpoint in {} counts {wanted} evaluations, its batches hold {}; it is damaged: start the run again with --force",
                self.dir.display(),
                records.len()
            )));
        }
        Ok(Resumed {
            state: Some(state),
            records,
        })
    }
}
