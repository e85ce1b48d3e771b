//! Is a peer alive? And: remove what a run left behind.

use crate::names::RunNamespace;
use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use std::path::{Path, PathBuf};

/// What `Node::list` says about a named peer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PeerState {
    /// A node of that name is alive.
    Alive,
    /// The only nodes of that name are dead (their process died without cleaning up).
    Dead,
    /// No node of that name exists.
    Absent,
}

/// Looks up the node called `node_name` in the run `ns` (costs ~0.3-0.8 ms: call it after
/// a deadline, not every step).
pub fn peer_state(ns: &RunNamespace, node_name: &str) -> PeerState {
    let config = ns.iox_config();
    let mut state = PeerState::Absent;
    let _ = Node::<ipc::Service>::list(&config, |node| {
        let (name, alive) = match &node {
            NodeState::Alive(view) => (view.details().as_ref().map(|d| d.name().to_string()), true),
            NodeState::Dead(view) => (view.details().as_ref().map(|d| d.name().to_string()), false),
            NodeState::Inaccessible(_) | NodeState::Undefined(_) => (None, false),
        };
        if name.as_deref() == Some(node_name) {
            if alive {
                state = PeerState::Alive;
                return CallbackProgression::Stop;
            }
            state = PeerState::Dead;
        }
        CallbackProgression::Continue
    });
    state
}

/// Removes the resources of every dead node of the run, then every file that still
/// carries the run's prefix (shared-memory segments under `/dev/shm`, node and service
/// records under iceoryx2's root). Call it when no process of the run is alive any more.
/// Returns how many files it removed.
pub fn cleanup_run(ns: &RunNamespace) -> usize {
    let config = ns.iox_config();
    let mut dead = Vec::new();
    let _ = Node::<ipc::Service>::list(&config, |node| {
        if let NodeState::Dead(view) = node {
            dead.push(view);
        }
        CallbackProgression::Continue
    });
    for view in dead {
        let _ = view.try_remove_stale_resources();
    }
    let mut removed = 0;
    for file in leftover_files(ns) {
        if std::fs::remove_file(&file).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// Every file of the run that still exists: under `/dev/shm` and iceoryx2's root
/// directory, names starting with the run's file prefix.
pub fn leftover_files(ns: &RunNamespace) -> Vec<PathBuf> {
    let config = ns.iox_config();
    let prefix = ns.file_prefix();
    let root = PathBuf::from(config.global.root_path().to_string());
    let mut out = Vec::new();
    for dir in [PathBuf::from("/dev/shm"), root] {
        collect(&dir, &prefix, &mut out, 0);
    }
    out.sort();
    out
}

fn collect(dir: &Path, prefix: &str, out: &mut Vec<PathBuf>, depth: usize) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name();
        let is_dir = entry.file_type().map(|t| t.is_dir()).unwrap_or(false);
        if is_dir {
            if depth < 4 {
                collect(&path, prefix, out, depth + 1);
            }
        } else if name.to_string_lossy().starts_with(prefix) {
            out.push(path);
        }
    }
}

/// Removes the files of generated runs (`r<pid>x<nonce>`, see
/// [`RunNamespace::generate`]) whose coordinator process no longer exists: what a
/// crashed or killed run left behind. Returns how many files it removed.
pub fn cleanup_stale_runs() -> usize {
    let root = PathBuf::from(
        iceoryx2::config::Config::default()
            .global
            .root_path()
            .to_string(),
    );
    let mut files = Vec::new();
    for dir in [PathBuf::from("/dev/shm"), root] {
        collect(&dir, "cosim_r", &mut files, 0);
    }
    let mut removed = 0;
    for file in files {
        let name = file
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let Some(pid) = name
            .strip_prefix("cosim_r")
            .and_then(|rest| rest.split('x').next())
            .and_then(|p| p.parse::<u32>().ok())
        else {
            continue;
        };
        if !Path::new(&format!("/proc/{pid}")).exists() && std::fs::remove_file(&file).is_ok() {
            removed += 1;
        }
    }
    removed
}
