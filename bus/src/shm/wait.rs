//! Poll, then block on an event with a deadline.

use crate::error::ExchangeError;
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::ipc;
use std::time::{Duration, Instant};

/// How a receiver waits for its next sample.
///
/// A worker's plant and controller are pinned to one core, so a poller that yields hands
/// the core straight to its peer: polling costs the peer little, and a lock-step whose
/// waits end while polling needs no wake-up syscall. Blocking costs ~8 us per hand-off on
/// one core and ~60 us across cores (measured on a 2-core VM with iceoryx2 0.10).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WaitPolicy {
    /// Poll (with `yield_now`) this long before blocking. Default 1 ms: longer than a
    /// 64-lane 6-DOF physics step, so a running episode rarely blocks.
    pub spin: Duration,
    /// Block in slices of this length, checking the interrupt and peer between slices.
    /// Default 50 ms.
    pub slice: Duration,
}

impl Default for WaitPolicy {
    fn default() -> Self {
        Self {
            spin: Duration::from_millis(1),
            slice: Duration::from_millis(50),
        }
    }
}

/// Waits until `poll` yields a value or `deadline` passes (`Ok(None)`).
///
/// `between` runs between blocking slices (not while spinning); it checks interrupts and
/// peers and may end the wait with an error.
pub(crate) fn wait_for<T>(
    listener: &Listener<ipc::Service>,
    policy: WaitPolicy,
    deadline: Instant,
    mut poll: impl FnMut() -> Result<Option<T>, ExchangeError>,
    mut between: impl FnMut() -> Result<(), ExchangeError>,
) -> Result<Option<T>, ExchangeError> {
    // Data found while polling leaves the peer's notification pending on purpose: while
    // it is pending, iceoryx2's notifier skips its syscall (it only flips shared state), so
    // a lock-step whose two sides keep finding data by polling makes no syscalls at all.
    // The pending notification costs one spurious wake-up the next time we block.
    if let Some(v) = poll()? {
        return Ok(Some(v));
    }
    let start = Instant::now();
    while start.elapsed() < policy.spin {
        std::thread::yield_now();
        if let Some(v) = poll()? {
            return Ok(Some(v));
        }
    }
    loop {
        let now = Instant::now();
        if now >= deadline {
            return Ok(None);
        }
        let slice = policy.slice.min(deadline - now);
        // A failed wait (e.g. interrupted by a signal) is treated like a timeout slice.
        let _ = listener.timed_wait(|_| {}, slice);
        if let Some(v) = poll()? {
            return Ok(Some(v));
        }
        between()?;
    }
}

/// The check a worker's waits make between blocking slices: [`ExchangeError::Interrupted`]
/// once this process was asked to terminate (SIGINT/SIGTERM via iceoryx2's handler).
pub(crate) fn check_termination<S: iceoryx2::service::Service>(
    node: &iceoryx2::node::Node<S>,
) -> Result<(), ExchangeError> {
    if node.wait(Duration::ZERO).is_err() {
        return Err(ExchangeError::Interrupted);
    }
    Ok(())
}
