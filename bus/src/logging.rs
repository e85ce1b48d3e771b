//! Logging set-up shared by every cosim binary (`cosim`, `cosim-plant`,
//! `cosim-controller`, and the example plants).
//!
//! Libraries only emit `tracing` events; a binary calls [`init`] once, first thing in
//! `main`. Events go to stderr, filtered by `RUST_LOG` (default: warnings and errors), so
//! that a worker process's warnings reach the terminal of the `cosim` that started it.

/// Installs the stderr subscriber, filtered by `RUST_LOG` (default `warn`), with colour
/// only when stderr is a terminal (a pipe or a log file gets plain text). Calling it
/// again, or after another subscriber was installed, does nothing.
pub fn init() {
    use std::io::IsTerminal;
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    // `try_init` fails only if a subscriber is already set, which is fine.
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .try_init();
}

/// An error and its causes as one line, `outer: cause: cause`, leaving out a cause whose
/// text the line already holds (an error that prints its source would otherwise say it
/// twice). What every cosim binary prints when it fails.
pub fn error_line(err: &(dyn std::error::Error + 'static)) -> String {
    let mut line = err.to_string();
    let mut cause = err.source();
    while let Some(c) = cause {
        let text = c.to_string();
        if !line.contains(&text) {
            line.push_str(": ");
            line.push_str(&text);
        }
        cause = c.source();
    }
    line
}

/// Whether `err` or one of its causes is a broken pipe: the reader of our output went
/// away (`cosim eval ... | head`).
pub fn is_broken_pipe(err: &(dyn std::error::Error + 'static)) -> bool {
    let mut cause = Some(err);
    while let Some(c) = cause {
        if c.downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
        {
            return true;
        }
        cause = c.source();
    }
    false
}

/// The panic of `println!` (and `print!`) when stdout is a closed pipe.
fn is_stdout_pipe_panic(message: &str) -> bool {
    message.starts_with("failed printing to stdout") && message.contains("Broken pipe")
}

/// Runs a binary's `body` and turns its outcome into the exit status every cosim binary
/// gives: 0 on success; 2 with `<name>: error: <error line>` on stderr on failure
/// (`name` is the binary's, or empty); and, as ripgrep does, a quiet 0 when stdout was
/// closed by its reader (`cosim eval ... | head`), whether the closed pipe came back as
/// an error or as the panic of a `println!`.
///
/// Calls [`init`] first. The body runs under `catch_unwind`, so that the destructors of
/// what it holds (child processes, shared memory) run on the way out; any other panic
/// keeps its usual message and exit status 101.
pub fn main<E>(name: &str, body: impl FnOnce() -> Result<(), E>) -> std::process::ExitCode
where
    E: AsRef<dyn std::error::Error + Send + Sync + 'static>,
{
    init();
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if !info.payload_as_str().is_some_and(is_stdout_pipe_panic) {
            default_hook(info);
        }
    }));
    let prefix = if name.is_empty() {
        String::new()
    } else {
        format!("{name}: ")
    };
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(body)) {
        Ok(Ok(())) => std::process::ExitCode::SUCCESS,
        Ok(Err(err)) => {
            let err: &(dyn std::error::Error + 'static) = err.as_ref();
            if is_broken_pipe(err) {
                return std::process::ExitCode::SUCCESS;
            }
            eprintln!("{prefix}error: {}", error_line(err));
            std::process::ExitCode::from(2)
        }
        Err(panic) => {
            let message = panic
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| panic.downcast_ref::<&str>().copied());
            if message.is_some_and(is_stdout_pipe_panic) {
                std::process::ExitCode::SUCCESS
            } else {
                std::process::ExitCode::from(101)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #[derive(Debug, thiserror::Error)]
    #[error("model.urdf: {source}")]
    struct Outer {
        source: std::io::Error,
    }

    #[test]
    fn a_cause_already_in_the_message_is_said_once() {
        let e = Outer {
            source: std::io::Error::other("no such file"),
        };
        assert_eq!(super::error_line(&e), "model.urdf: no such file");
        let chained = anyhow::Error::new(e).context("reading the model");
        assert_eq!(
            super::error_line(chained.as_ref()),
            "reading the model: model.urdf: no such file"
        );
    }

    #[test]
    fn a_broken_pipe_is_found_among_the_causes() {
        let pipe = std::io::Error::from(std::io::ErrorKind::BrokenPipe);
        let chained = anyhow::Error::new(pipe).context("writing stdout");
        assert!(super::is_broken_pipe(chained.as_ref()));
        let other = anyhow::Error::new(std::io::Error::other("disk full"));
        assert!(!super::is_broken_pipe(other.as_ref()));
        assert!(super::is_stdout_pipe_panic(
            "failed printing to stdout: Broken pipe (os error 32)"
        ));
    }
}
