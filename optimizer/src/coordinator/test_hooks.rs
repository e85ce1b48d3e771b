//! Hooks for tests only: environment variables that make shipped code misbehave on
//! purpose, so that the end-to-end tests (`tests/tests/*.rs`) can reach failures no
//! setting would produce. None is a setting: no flag, config key or document names them,
//! and a run without them behaves as if this module did not exist.
//!
//! Every hook's variable is read here and only here, once per process, by `read`; the
//! code it acts on names it by the constant or function below.
//!
//! | Variable | Read by | What it does | Set by |
//! |---|---|---|---|
//! | [`KILL_AT`] `=POINT:N` | the coordinator (`fault_point`, at the points of [`super::checkpoint`] and of the study's evaluation) | sends the coordinator SIGKILL the `N`-th time it reaches `POINT`: `batch-written`, `before-rename`, `state-written` or `evaluated` (a kill at an exact moment of the checkpoint's life) | `tests/tests/resume.rs` |
//! | [`CONTROLLER_CMD`] `=CMD` | the coordinator's ensemble (`controller_cmd`), when it starts a worker's controller | starts every worker's controller with `sh -c CMD` instead of `cosim controller` (a faulty one: `tests/src/bin/fault_controller.rs`) | `tests/tests/ensemble.rs` |
//! | [`HOST_FAULT`] `=FAULT` | a `cosim host` agent (`host_fault`, feature `hosts`) | spoils the agent's first batch reply: `truncate` (half of it), `other-run` (names another run), `oversize` (longer than a reply may be) or `stall` (never replies; the test kills the agent) | `tests/tests/hosts.rs` |
//! | [`HOST_VERSION`] `=VERSION` | both sides of the host protocol (`host_version`, through [`super::remote::wire::program_version`]) | the process claims this program version instead of its own, so that a version mismatch can be made | `tests/tests/hosts.rs` |
//!
//! The crates below the coordinator (`cosim-bus`, `cosim-plant`, `cosim-controller`)
//! read no test hook. The other `COSIM_` variables are not hooks but how a worker process
//! is told its place in a run: `COSIM_RUN`, `COSIM_WORKER` (`cosim_bus::ENV_RUN`,
//! `cosim_bus::ENV_WORKER`), `COSIM_STEP_TIMEOUT_MS`, `COSIM_COORDINATOR_PID`
//! (`cosim_bus::shm::ENV_COORDINATOR_PID`) and `COSIM_SUBSTEPS`
//! ([`super::process::ENV_SUBSTEPS`]), all set by the coordinator for the processes it
//! starts, and `COSIM_SPIN_US`, the worker's poll before it blocks (read in
//! `cosim_bus::shm::ServeOptions::from_env`).

use std::sync::OnceLock;

/// `COSIM_KILL_AT=POINT:N`: SIGKILL the coordinator the `N`-th time it reaches `POINT`.
pub(crate) const KILL_AT: &str = "COSIM_KILL_AT";

/// `COSIM_TEST_CONTROLLER_CMD=CMD`: the shell command (`sh -c`) that starts every worker's
/// controller instead of `cosim controller`.
pub(crate) const CONTROLLER_CMD: &str = "COSIM_TEST_CONTROLLER_CMD";

/// `COSIM_TEST_HOST_FAULT=FAULT`: the fault a `cosim host` agent puts into its first batch
/// reply.
#[cfg(feature = "hosts")]
pub(crate) const HOST_FAULT: &str = "COSIM_TEST_HOST_FAULT";

/// `COSIM_TEST_HOST_REPLAY=1`: a coordinator sends every batch request it got a reply to
/// once more, byte for byte and at once, and fails the run unless the second reply is the
/// first's (an agent answers a replay from the replies it keeps).
#[cfg(feature = "hosts")]
pub(crate) const HOST_REPLAY: &str = "COSIM_TEST_HOST_REPLAY";

/// `COSIM_TEST_HOST_VERSION=VERSION`: the program version this process claims in the host
/// protocol.
pub(crate) const HOST_VERSION: &str = "COSIM_TEST_HOST_VERSION";

/// The one place a hook's variable is read: its value, `None` when it is unset, empty or
/// not Unicode.
fn read(name: &str) -> Option<String> {
    std::env::var(name).ok().filter(|v| !v.is_empty())
}

/// Hook `name`'s value, read on the first call and kept in `cell` for the process's life.
fn once(cell: &'static OnceLock<Option<String>>, name: &str) -> Option<&'static str> {
    cell.get_or_init(|| read(name)).as_deref()
}

/// A point where [`KILL_AT`] may kill the coordinator: SIGKILL the `N`-th time `point` is
/// reached when the hook names it, nothing otherwise (nor when its value does not parse).
pub(crate) fn fault_point(point: &str) {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static TARGET: OnceLock<Option<(String, usize)>> = OnceLock::new();
    static COUNT: AtomicUsize = AtomicUsize::new(0);
    let target = TARGET.get_or_init(|| {
        let v = read(KILL_AT)?;
        let (p, n) = v.split_once(':')?;
        Some((p.to_owned(), n.parse().ok()?))
    });
    if let Some((p, n)) = target {
        if p == point && COUNT.fetch_add(1, Ordering::SeqCst) + 1 == *n {
            // SAFETY: kill(2) on this process; no memory is involved.
            unsafe {
                libc::kill(libc::getpid(), libc::SIGKILL);
            }
        }
    }
}

/// The command [`CONTROLLER_CMD`] gives for the workers' controllers, if it gives one
/// that is not blank.
pub(crate) fn controller_cmd() -> Option<&'static str> {
    static CELL: OnceLock<Option<String>> = OnceLock::new();
    once(&CELL, CONTROLLER_CMD).filter(|line| !line.trim().is_empty())
}

/// The fault [`HOST_FAULT`] asks a `cosim host` agent to make, if any.
#[cfg(feature = "hosts")]
pub(crate) fn host_fault() -> Option<&'static str> {
    static CELL: OnceLock<Option<String>> = OnceLock::new();
    once(&CELL, HOST_FAULT)
}

/// Whether [`HOST_REPLAY`] asks this coordinator to replay its batch requests.
#[cfg(feature = "hosts")]
pub(crate) fn host_replay() -> bool {
    static CELL: OnceLock<Option<String>> = OnceLock::new();
    once(&CELL, HOST_REPLAY).is_some()
}

/// The program version [`HOST_VERSION`] has this process claim, if any.
pub(crate) fn host_version() -> Option<&'static str> {
    static CELL: OnceLock<Option<String>> = OnceLock::new();
    once(&CELL, HOST_VERSION)
}
