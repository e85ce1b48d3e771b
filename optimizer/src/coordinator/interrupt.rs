//! Ctrl-C: one documented atomic, set by the handler `cosim` installs at start-up and read
//! by every wait of the coordinator.

use std::sync::atomic::{AtomicBool, Ordering};

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// The process embeds the coordinator and keeps its own signal handling
/// ([`set_embedded`]).
static EMBEDDED: AtomicBool = AtomicBool::new(false);

/// Installs the SIGINT/SIGTERM handler (once per process; later calls do nothing), unless
/// the process is [embedded](set_embedded).
pub fn install_handler() {
    if EMBEDDED.load(Ordering::SeqCst) {
        return;
    }
    let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
}

/// Says that the process embeds the coordinator (an interpreter such as Python) and keeps
/// its own SIGINT and SIGTERM handlers: [`install_handler`] leaves them alone from now on,
/// and the host stops a run with [`request`] when its own handler fires.
pub fn set_embedded() {
    EMBEDDED.store(true, Ordering::SeqCst);
}

/// Asks the running study to stop as Ctrl-C does: every wait of the coordinator returns
/// [`CoordinatorError::Interrupted`](super::CoordinatorError::Interrupted) soon, with the
/// checkpoint of the last complete iteration kept.
pub fn request() {
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Forgets a past interrupt, so that an embedding host can start another run after one
/// was stopped (a process that installed the handler exits instead).
pub fn clear() {
    INTERRUPTED.store(false, Ordering::SeqCst);
}

/// Whether Ctrl-C (or SIGTERM) arrived.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}
