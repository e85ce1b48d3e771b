//! Logging set-up shared by every cosim binary (`cosim`, `cosim-plant`,
//! `cosim-controller`, and the example plants).
//!
//! Libraries only emit `tracing` events; a binary calls [`init`] once, first thing in
//! `main`. Events go to stderr, filtered by `RUST_LOG` (default: warnings and errors), so
//! that a worker process's warnings reach the terminal of the `cosim` that started it.

/// Installs the stderr subscriber, filtered by `RUST_LOG` (default `warn`). Calling it
/// again, or after another subscriber was installed, does nothing.
pub fn init() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    // `try_init` fails only if a subscriber is already set, which is fine.
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
}
