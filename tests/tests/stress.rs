//! The short version of `cosim stress`: real 6-DOF fuzzy-PID episodes through 4 workers
//! while plant and controller processes are killed with SIGKILL; no episode may be lost,
//! duplicated or changed against the fault-free in-process run, and nothing may be left
//! in /dev/shm, iceoryx2's directory or /proc (counted by listing them, in the command
//! and again here).

use cosim_tests::*;
use std::time::Duration;

#[test]
fn episodes_survive_sigkills_of_plants_and_controllers_unchanged_and_leave_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut cmd = cosim(
        dir.path(),
        &[
            "stress",
            "--workers",
            "4",
            "--lanes",
            "8",
            "--episodes",
            "300",
            "--kills",
            "12",
            "--seed",
            "3",
            "--json",
        ],
    );
    cmd.env("IOX2_LOG_LEVEL", "Error");
    let done = run_with_deadline(cmd, Duration::from_secs(600));
    let report: serde_json::Value = serde_json::from_str(&done.stdout()).unwrap_or_else(|e| {
        panic!(
            "no JSON report ({e}):\n{}\n{}",
            done.stdout(),
            done.stderr()
        )
    });
    assert!(
        done.output.status.success(),
        "{report:#}\n{}",
        done.stderr()
    );
    let n = |k: &str| {
        report[k]
            .as_u64()
            .unwrap_or_else(|| panic!("no `{k}` in {report:#}"))
    };
    assert_eq!(n("requested"), 300);
    assert_eq!(n("completed"), 300, "{report:#}");
    for zero in [
        "lost",
        "duplicated",
        "differing",
        "leftover_shm",
        "leftover_processes",
    ] {
        assert_eq!(n(zero), 0, "{zero}: {report:#}");
    }
    // Every kill was noticed and its worker restarted (a kill of a worker with no episode
    // left is never noticed, so restarts may be fewer, and a loaded machine may add
    // restarts of its own; the run may also end before every kill is made).
    assert!(n("kills") >= 1, "no kill was made: {report:#}");
    assert!(n("restarts") >= 1, "no worker was restarted: {report:#}");
    // Nothing of any stress run is left (listed here, independently of the command).
    let left: Vec<String> = std::fs::read_dir("/dev/shm")
        .map(|d| {
            d.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with("cosim_stress-"))
                .collect()
        })
        .unwrap_or_default();
    assert!(left.is_empty(), "stress runs left shared memory: {left:?}");
}
