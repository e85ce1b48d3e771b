//! What the `cosim` CLI tests share: running the binary and insisting it succeeded.

use std::process::{Command, Output};

/// Runs `cosim` with `args` (iceoryx2's config warning silenced) and returns its output,
/// failing the test with cosim's stderr if it did not succeed.
pub fn cosim_ok<S: AsRef<std::ffi::OsStr> + std::fmt::Debug>(args: &[S]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(args)
        .env("IOX2_LOG_LEVEL", "Error")
        .output()
        .expect("run cosim");
    assert!(
        out.status.success(),
        "cosim {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}
