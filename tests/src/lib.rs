//! Support for cosim's end-to-end tests: find the built binaries, give each test its own
//! run id and directory, run a command with a deadline, and check that a run left no
//! process and no iceoryx2 file behind.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The target directory the tests were built into (`target/<profile>`).
pub fn target_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    // target/<profile>/deps/<test-binary>
    exe.parent()
        .and_then(Path::parent)
        .expect("target/<profile>")
        .to_path_buf()
}

/// A binary of the workspace, built by `cargo test --workspace` (or `cargo build`).
pub fn bin(name: &str) -> PathBuf {
    let path = target_dir().join(name);
    assert!(
        path.exists(),
        "{} is missing: run the tests with `cargo test --workspace` (which builds every binary and example), or build it first",
        path.display()
    );
    path
}

/// An example of the workspace (`target/<profile>/examples/<name>`).
pub fn example(name: &str) -> PathBuf {
    let path = target_dir().join("examples").join(name);
    assert!(
        path.exists(),
        "{} is missing: run the tests with `cargo test --workspace`, which builds the examples",
        path.display()
    );
    path
}

/// A unique run id for one test.
pub fn run_id(test: &str) -> String {
    let clean: String = test
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
        .take(24)
        .collect();
    format!("t{}-{}", std::process::id(), clean)
}

/// A finished command.
#[derive(Debug)]
pub struct Finished {
    /// Exit status and output.
    pub output: Output,
    /// How long it took.
    pub elapsed: Duration,
}

impl Finished {
    /// Standard error as text.
    pub fn stderr(&self) -> String {
        String::from_utf8_lossy(&self.output.stderr).into_owned()
    }

    /// Standard output as text.
    pub fn stdout(&self) -> String {
        String::from_utf8_lossy(&self.output.stdout).into_owned()
    }
}

/// Runs `cmd` to completion, killing it if it outlives `deadline`.
pub fn run_with_deadline(mut cmd: Command, deadline: Duration) -> Finished {
    let start = Instant::now();
    let child = cmd
        .env("IOX2_LOG_LEVEL", "Error")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let pid = child.id();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    match rx.recv_timeout(deadline) {
        Ok(output) => Finished {
            output: output.expect("wait"),
            elapsed: start.elapsed(),
        },
        Err(_) => {
            // SAFETY: kill(2) on the child we started.
            unsafe {
                libc::kill(pid as libc::pid_t, libc::SIGKILL);
            }
            panic!("command did not finish within {deadline:?}: {cmd:?}");
        }
    }
}

/// `cosim` with arguments, in `dir`.
pub fn cosim(dir: &Path, args: &[&str]) -> Command {
    let mut cmd = Command::new(bin("cosim"));
    cmd.current_dir(dir).args(args);
    cmd
}

/// The directories iceoryx2 0.10 keeps its files in on Linux with the default config:
/// shared-memory segments, and node and service records under its root.
pub const IOX2_DIRS: &[&str] = &[
    "/dev/shm",
    "/tmp/iceoryx2",
    "/tmp/iceoryx2/nodes",
    "/tmp/iceoryx2/services",
];

/// The files of run `id` (names starting `cosim_<id>_`), found by listing
/// [`IOX2_DIRS`] here, not by the cleanup code under test, and the node directories
/// (named by bare node ids) that still hold such a file.
pub fn files_of_run(id: &str) -> Vec<PathBuf> {
    let prefix = format!("cosim_{id}_");
    let mut out = Vec::new();
    let scan = |dir: &Path, out: &mut Vec<PathBuf>| {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().starts_with(&prefix) {
                out.push(e.path());
            }
        }
    };
    for dir in IOX2_DIRS {
        scan(Path::new(dir), &mut out);
    }
    if let Ok(nodes) = std::fs::read_dir("/tmp/iceoryx2/nodes") {
        for node in nodes.flatten() {
            if node.file_type().is_ok_and(|t| t.is_dir()) {
                scan(&node.path(), &mut out);
            }
        }
    }
    out.sort();
    out
}

/// Asserts that run `id` left no iceoryx2 file behind (listing the directories itself).
pub fn assert_no_leftovers(id: &str) {
    let left = files_of_run(id);
    assert!(left.is_empty(), "run {id} left files behind: {left:?}");
}

/// Processes whose command line mentions `needle` (other than this test process).
pub fn processes_mentioning(needle: &str) -> Vec<u32> {
    let me = std::process::id();
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return out;
    };
    for e in entries.flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        if pid == me {
            continue;
        }
        if let Ok(env) = std::fs::read(format!("/proc/{pid}/environ")) {
            if String::from_utf8_lossy(&env).contains(needle) {
                out.push(pid);
            }
        }
    }
    out
}

/// Asserts that no process of run `id` is alive (worker processes carry `COSIM_RUN=<id>`).
pub fn assert_no_processes(id: &str) {
    let needle = format!("COSIM_RUN={id}");
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        let left = processes_mentioning(&needle);
        if left.is_empty() {
            return;
        }
        assert!(
            Instant::now() < deadline,
            "run {id} left processes behind: {left:?}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The `evaluations`, `best` and `front` of a result.json: what the same config and seed
/// must reproduce exactly whatever the transport, workers or lanes.
pub fn deterministic_part(dir: &Path) -> (serde_json::Value, serde_json::Value, serde_json::Value) {
    let text = std::fs::read_to_string(dir.join("result.json")).expect("result.json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("json");
    assert!(
        v["front"].is_array(),
        "{}: result.json has no front",
        dir.display()
    );
    (
        v["evaluations"].clone(),
        v["best"].clone(),
        v["front"].clone(),
    )
}

/// The single-joint PID study, named flag by flag (not left to the defaults).
pub const SINGLE_JOINT_PID: &[&str] = &[
    "--arm",
    "single-joint",
    "--controller",
    "pid",
    "--reference",
    "quintic",
    "--objectives",
    "itae",
    "--algorithm",
    "pso",
];

/// Runs `args` over shared memory on `w` workers x `b` lanes (run id `NAME-W-B`, output in
/// `dir/shm-W-B`) and checks that its evaluations, best and front equal `reference`, and
/// that it leaves no shared memory and no process behind.
pub fn shm_run_matches(
    dir: &std::path::Path,
    name: &str,
    w: usize,
    b: usize,
    args: &[&str],
    reference: &(serde_json::Value, serde_json::Value, serde_json::Value),
) {
    let id = run_id(&format!("{name}-{w}-{b}"));
    let out = dir.join(format!("shm-{w}-{b}"));
    let (ws, bs, outs) = (
        w.to_string(),
        b.to_string(),
        out.to_string_lossy().into_owned(),
    );
    let mut all = vec![
        "run",
        "--transport",
        "shm",
        "--workers",
        &ws,
        "--lanes",
        &bs,
        "--run-id",
        &id,
        "--out",
        &outs,
    ];
    all.extend_from_slice(args);
    let done = run_with_deadline(cosim(dir, &all), Duration::from_secs(180));
    assert!(
        done.output.status.success(),
        "W={w} B={b}:\n{}",
        done.stderr()
    );
    let got = deterministic_part(&out);
    assert_eq!(got.0, reference.0, "evaluations differ at W={w} B={b}");
    assert_eq!(got.1, reference.1, "best differs at W={w} B={b}");
    assert_eq!(got.2, reference.2, "front differs at W={w} B={b}");
    assert_no_leftovers(&id);
    assert_no_processes(&id);
}
