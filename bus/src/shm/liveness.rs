//! Is a peer alive? And: remove what a run left behind.

use crate::error::ExchangeError;
use crate::names::RunNamespace;
use iceoryx2::node::{DeadNodeView, NodeDetails, NodeView};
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
/// records under iceoryx2's root). Call it only for a run this process owns (see
/// [`claim_run`]) once no process of it is alive any more. Returns how many files it
/// removed.
pub fn cleanup_run(ns: &RunNamespace) -> usize {
    remove_dead_nodes(ns);
    remove_files(ns, leftover_files(ns))
}

/// Removes `files` of run `ns`, then the node-record directories they leave empty
/// (iceoryx2 names a node's directory by its bare id, without the run's prefix, so only
/// an empty one named by a node of this run is removed). Returns how many files it
/// removed.
fn remove_files(ns: &RunNamespace, files: Vec<PathBuf>) -> usize {
    let prefix = ns.file_prefix();
    let mut removed = 0;
    let mut dirs = Vec::new();
    for file in files {
        if std::fs::remove_file(&file).is_err() {
            continue;
        }
        removed += 1;
        let (Some(parent), Some(name)) = (file.parent(), file.file_name()) else {
            continue;
        };
        let name = name.to_string_lossy();
        // `<root>/nodes/<prefix><id>.node_monitor...` names the node directory `<id>`;
        // a file inside `<root>/nodes/<id>/` names it by its parent.
        if let Some(id) = name
            .strip_prefix(&prefix)
            .and_then(|rest| rest.split('.').next())
            .filter(|id| !id.is_empty() && id.bytes().all(|b| b.is_ascii_digit()))
        {
            dirs.push(parent.join(id));
        }
        if parent
            .file_name()
            .is_some_and(|d| d.to_string_lossy().bytes().all(|b| b.is_ascii_digit()))
        {
            dirs.push(parent.to_path_buf());
        }
    }
    dirs.sort();
    dirs.dedup();
    for dir in dirs {
        // Only an empty directory is removed.
        let _ = std::fs::remove_dir(dir);
    }
    removed
}

/// What `Node::list` finds in a run: its live nodes (described), and how many are dead.
struct Census {
    alive: Vec<String>,
    /// Whether every live node is a worker whose coordinator died (see
    /// [`coordinator_gone`]): such a worker ends its episode and then exits.
    orphans_only: bool,
    dead: usize,
}

/// Lists the nodes of run `ns`. A node whose state iceoryx2 cannot tell (no permission,
/// inconsistent records) counts as alive: it is never touched.
fn census(ns: &RunNamespace) -> Census {
    let config = ns.iox_config();
    let mut c = Census {
        alive: Vec::new(),
        orphans_only: true,
        dead: 0,
    };
    let listed = Node::<ipc::Service>::list(&config, |node| {
        match &node {
            NodeState::Alive(view) => c.alive.push(match view.details() {
                Some(d) => {
                    let pid = d.process_id().value() as u32;
                    c.orphans_only &= coordinator_gone(pid);
                    format!("process {pid} ({}, node {})", d.executable(), d.name())
                }
                None => {
                    c.orphans_only = false;
                    "a process".into()
                }
            }),
            NodeState::Dead(_) => c.dead += 1,
            NodeState::Inaccessible(_) => {
                c.orphans_only = false;
                c.alive.push("a process of another user".into())
            }
            NodeState::Undefined(_) => {
                c.orphans_only = false;
                c.alive.push("a node in an undefined state".into())
            }
        }
        CallbackProgression::Continue
    });
    if listed.is_err() {
        c.orphans_only = false;
        c.alive.push("nodes that cannot be listed".into());
    }
    c
}

/// Whether process `pid` is a worker whose coordinator has died: its environment names
/// the coordinator ([`ENV_COORDINATOR_PID`](super::ENV_COORDINATOR_PID)) and that
/// process is gone. Such a worker finishes the episode it is in (the lock-step needs no
/// coordinator) and exits at its next idle check.
fn coordinator_gone(pid: u32) -> bool {
    let Ok(environ) = std::fs::read(format!("/proc/{pid}/environ")) else {
        return false;
    };
    let key = format!("{}=", super::ENV_COORDINATOR_PID);
    environ
        .split(|&b| b == 0)
        .find_map(|var| var.strip_prefix(key.as_bytes()))
        .and_then(|v| std::str::from_utf8(v).ok()?.parse::<u32>().ok())
        .is_some_and(|coordinator| !Path::new(&format!("/proc/{coordinator}")).exists())
}

/// How long [`claim_run`] waits for the workers of a dead coordinator to end their
/// episode and exit (an episode of the paper's study on rapier takes seconds).
const ORPHAN_WAIT: std::time::Duration = std::time::Duration::from_secs(60);

/// Removes the resources of the run's dead nodes (iceoryx2's own dead-node cleanup: the
/// node's records, and its share of every service, removing a service whose last node it
/// was). Returns how many dead nodes it cleaned up.
fn remove_dead_nodes(ns: &RunNamespace) -> usize {
    let config = ns.iox_config();
    let mut dead = Vec::new();
    let _ = Node::<ipc::Service>::list(&config, |node| {
        if let NodeState::Dead(view) = node {
            dead.push(view);
        }
        CallbackProgression::Continue
    });
    dead.into_iter()
        .filter(|view| {
            match view.details() {
                Some(_) => view.clone().try_remove_stale_resources().is_ok(),
                // A node that died while it was being created or dropped may have lost
                // its details record, and with it the config (our file prefix) that
                // iceoryx2's cleanup would otherwise fall back to its global default
                // for: give it the run's.
                None => DeadNodeView::<ipc::Service>::__internal_try_remove_stale_resources(
                    *view.id(),
                    NodeDetails::__internal_new(&None, &config),
                )
                .is_ok(),
            }
        })
        .count()
}

/// A file younger than this is never taken for an orphan: a run that is being born has
/// files (iceoryx2's node counter) for a moment before its first node exists.
const ORPHAN_AGE: std::time::Duration = std::time::Duration::from_secs(2);

/// Frees what a run that no live node holds left behind: its dead nodes' resources (by
/// iceoryx2's dead-node cleanup), then the files still carrying its prefix (iceoryx2
/// keeps a per-prefix node counter, `..._node..._global_mgmt`, that no node owns and so
/// no cleanup removes; and a node that died half-way through its creation or removal
/// leaves records iceoryx2 cannot clean up). A run with a live node is not touched.
/// Returns how many dead nodes and files it removed.
fn reclaim(ns: &RunNamespace) -> Result<usize, Census> {
    let before = census(ns);
    if !before.alive.is_empty() {
        return Err(before);
    }
    let removed = remove_dead_nodes(ns);
    // A dead node iceoryx2 could not clean up (one that died half-way through its own
    // creation or removal, whose records are incomplete) is still dead: with no live
    // node in the run, its files are nobody's.
    let after = census(ns);
    if !after.alive.is_empty() {
        return Err(after);
    }
    let now = std::time::SystemTime::now();
    let old: Vec<PathBuf> = leftover_files(ns)
        .into_iter()
        .filter(|file| {
            std::fs::metadata(file)
                .and_then(|m| m.modified())
                .ok()
                .and_then(|t| now.duration_since(t).ok())
                .is_some_and(|age| age >= ORPHAN_AGE)
        })
        .collect();
    Ok(removed + remove_files(ns, old))
}

/// Makes run `ns` this process's to create: refused with [`ExchangeError::RunInUse`] if
/// a live node holds it; otherwise what a crashed run of the same id left is removed
/// first (see [`cleanup_stale_runs`] for how). Returns how many dead nodes and files it
/// removed. The services are then created exclusively, so a run that starts at the same
/// moment with the same id is refused there.
///
/// A run held only by workers of a dead coordinator (a `cosim host` agent or a
/// coordinator killed and started again with the same run id while its workers were in
/// an episode) is waited for, up to a minute: those workers end their episode and exit.
pub fn claim_run(ns: &RunNamespace) -> Result<usize, ExchangeError> {
    let start = std::time::Instant::now();
    let mut said = false;
    loop {
        match reclaim(ns) {
            Ok(removed) => return Ok(removed),
            Err(census) if census.orphans_only && start.elapsed() < ORPHAN_WAIT => {
                if !said {
                    tracing::info!(
                        run = ns.run_id(),
                        holder = census.alive.first().map(String::as_str).unwrap_or(""),
                        "the run id is held by workers of a coordinator that died: waiting for them to end their episode and exit"
                    );
                    said = true;
                }
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
            Err(census) => {
                return Err(ExchangeError::RunInUse {
                    run: ns.run_id().to_owned(),
                    holder: match census.alive.first() {
                        Some(who) => format!(" ({who})"),
                        None => " (its nodes are being cleaned up)".into(),
                    },
                })
            }
        }
    }
}

/// Makes the run's iceoryx2 node counter (`..._node..._global_mgmt`, which iceoryx2 0.10
/// creates readable and writable by everyone) owner-only like every other file of the
/// run. Call it once the run's first node exists.
pub(crate) fn restrict_global_mgmt(ns: &RunNamespace) {
    use std::os::unix::fs::PermissionsExt;
    for file in leftover_files(ns) {
        if file.to_string_lossy().ends_with(".global_mgmt") {
            let _ = std::fs::set_permissions(&file, std::fs::Permissions::from_mode(0o600));
        }
    }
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

/// The run a cosim file belongs to: `cosim_<run>_<rest>`, where `<rest>` starts with
/// iceoryx2's 40-hex-digit hash (segments, service records) or a decimal node id (node
/// records). `None` for a file of no run.
fn run_of(file_name: &str) -> Option<RunNamespace> {
    let body = file_name.strip_prefix("cosim_")?;
    let is_rest = |rest: &str| {
        let hex = rest.len() > 40
            && rest.as_bytes()[..40].iter().all(u8::is_ascii_hexdigit)
            && matches!(rest.as_bytes()[40], b'_' | b'.');
        let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
        let node = digits > 0 && rest[digits..].starts_with(".node_monitor");
        hex || node
    };
    body.match_indices('_')
        .map(|(i, _)| i)
        .find(|&i| is_rest(&body[i + 1..]))
        .and_then(|i| RunNamespace::new(&body[..i]).ok())
}

/// Frees what crashed or killed runs left behind: for every run that has files under
/// `/dev/shm` or iceoryx2's root and no live node (iceoryx2's `Node::list`, which tells a
/// dead node from a live one by the node's own lock, not by a process id, so it also holds
/// across PID namespaces), removes its dead nodes' resources and then its remaining files
/// (see [`claim_run`]). Runs with a live node, whoever's, are never touched; `except` is
/// skipped too. Returns how many dead nodes and files it removed.
pub fn cleanup_stale_runs_except(except: Option<&RunNamespace>) -> usize {
    let root = PathBuf::from(
        iceoryx2::config::Config::default()
            .global
            .root_path()
            .to_string(),
    );
    let mut files = Vec::new();
    for dir in [PathBuf::from("/dev/shm"), root] {
        collect(&dir, "cosim_", &mut files, 0);
    }
    let mut runs: Vec<RunNamespace> = files
        .iter()
        .filter_map(|f| f.file_name().and_then(|n| run_of(&n.to_string_lossy())))
        .filter(|ns| Some(ns) != except)
        .collect();
    runs.sort_by(|a, b| a.run_id().cmp(b.run_id()));
    runs.dedup();
    runs.iter().map(|ns| reclaim(ns).unwrap_or(0)).sum()
}

/// [`cleanup_stale_runs_except`] with no exception.
pub fn cleanup_stale_runs() -> usize {
    cleanup_stale_runs_except(None)
}

#[cfg(test)]
mod tests {
    use super::run_of;

    #[test]
    fn a_file_names_its_run_even_when_the_run_id_has_underscores() {
        let hash = "0354a209029e7d094a819e2d4030ea331e6caaf0";
        for run in ["r1x2", "a_b", "t9-x_y_z"] {
            for file in [
                format!("cosim_{run}_{hash}_14261075.data"),
                format!("cosim_{run}_{hash}.service"),
                format!(
                    "cosim_{run}_9204dd183d1c4d8e1ff592a30766ffa6765aa8b5_node.0_10_0.global_mgmt"
                ),
                format!("cosim_{run}_158456928200275268999114138250.node_monitor_owner_lock"),
            ] {
                assert_eq!(
                    run_of(&file).map(|ns| ns.run_id().to_owned()),
                    Some(run.to_owned()),
                    "{file}"
                );
            }
        }
        assert!(run_of("cosim_.data").is_none());
        assert!(run_of("other_x_0354a209029e7d094a819e2d4030ea331e6caaf0_1.data").is_none());
    }
}
