//! Checkpoint and resume: a `cosim run` killed with SIGKILL at three different moments
//! (between iterations, mid-iteration, mid-checkpoint-write), or stopped by SIGTERM, and
//! then continued with `cosim run --resume`, ends with exactly the `best`, `front` and
//! `evaluations` of an uninterrupted run; and `--out` never overwrites another run's
//! results unless told to.
//!
//! The exact moments come from the coordinator's fault hook `COSIM_KILL_AT=POINT:N` (it
//! sends itself SIGKILL the N-th time it reaches POINT): a real SIGKILL, no cleanup runs.

use cosim_tests::*;
use std::path::Path;
use std::time::{Duration, Instant};

/// The shrunk quick study (6-DOF arm, fuzzy PID, two objectives, DP-DZIA-PSO): 12
/// particles, 0.3 s episodes; `--iterations` is each test's.
const STUDY: &[&str] = &[
    "--preset",
    "quick",
    "--duration",
    "0.3",
    "--population",
    "12",
];

fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("tempdir")
}

fn run(dir: &Path, args: &[&str], kill_at: Option<&str>) -> Finished {
    let mut cmd = cosim(dir, args);
    cmd.env("IOX2_LOG_LEVEL", "Error");
    if let Some(point) = kill_at {
        cmd.env("COSIM_KILL_AT", point);
    }
    run_with_deadline(cmd, Duration::from_secs(300))
}

fn study_run<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["run", "--quiet", "--out", out];
    args.extend_from_slice(STUDY);
    args.extend_from_slice(extra);
    if !extra.contains(&"--iterations") {
        args.extend_from_slice(&["--iterations", "4"]);
    }
    args
}

fn killed_by_sigkill(done: &Finished) -> bool {
    use std::os::unix::process::ExitStatusExt;
    done.output.status.signal() == Some(libc::SIGKILL)
}

#[test]
fn a_run_killed_at_three_moments_resumes_to_the_uninterrupted_result() {
    let base = tempdir();
    let whole = base.path().join("whole");
    let whole_s = whole.to_string_lossy().into_owned();
    let done = run(
        base.path(),
        &study_run(&whole_s, &["--transport", "inproc"]),
        None,
    );
    assert!(done.output.status.success(), "{}", done.stderr());
    let expected = deterministic_part(&whole);

    // (moment, where the run is when it dies)
    let moments = [
        // The third iteration's state is saved: killed between iterations.
        ("state-written:3", "between iterations"),
        // The fourth batch's episodes are done, nothing of it written: mid-iteration.
        ("evaluated:4", "mid-iteration"),
        // The fifth atomic write (the third batch's records, or a state) has its temporary
        // file fsynced, not renamed: mid-checkpoint-write.
        ("before-rename:5", "mid-checkpoint-write"),
    ];
    for (i, (point, moment)) in moments.iter().enumerate() {
        let id = run_id(&format!("resume-{i}"));
        let out = base.path().join(format!("cut-{i}"));
        let out_s = out.to_string_lossy().into_owned();
        let args = study_run(&out_s, &["--workers", "2", "--lanes", "5", "--run-id", &id]);
        let cut = run(base.path(), &args, Some(point));
        assert!(
            killed_by_sigkill(&cut),
            "{moment}: the run was not killed at {point}: {:?}\n{}",
            cut.output.status,
            cut.stderr()
        );
        assert!(!out.join("result.json").exists(), "{moment}");
        assert!(out.join("checkpoint").is_dir(), "{moment}: no checkpoint");
        // The killed run's workers notice and exit; what they leave, the next run's
        // start-up removes once it is 2 s old (it may belong to a run being born).
        assert_no_processes(&id);
        std::thread::sleep(Duration::from_millis(2500));

        // Continued on another ensemble (1 worker x 3 lanes): the result does not depend
        // on it.
        let resumed = run(
            base.path(),
            &[
                "run",
                "--resume",
                &out_s,
                "--workers",
                "1",
                "--lanes",
                "3",
                "--quiet",
            ],
            None,
        );
        assert!(
            resumed.output.status.success(),
            "{moment}: {}",
            resumed.stderr()
        );
        let got = deterministic_part(&out);
        assert!(got.0 == expected.0, "{moment}: evaluations differ");
        assert!(got.1 == expected.1, "{moment}: best differs");
        assert!(got.2 == expected.2, "{moment}: front differs");
        assert!(
            !out.join("checkpoint").exists(),
            "{moment}: the checkpoint outlived the result"
        );
        // Nothing of the killed run is left (the resumed run ran under a fresh id).
        assert_no_leftovers(&id);
    }
}

#[test]
fn sigterm_checkpoints_and_says_how_to_resume() {
    let base = tempdir();
    let id = run_id("sigterm");
    let whole = base.path().join("whole");
    let whole_s = whole.to_string_lossy().into_owned();
    // Many iterations: SIGTERM lands mid-run.
    let longer = ["--iterations", "40"];
    let args = study_run(&whole_s, &["--transport", "inproc", "--iterations", "40"]);
    let done = run(base.path(), &args, None);
    assert!(done.output.status.success(), "{}", done.stderr());

    let out = base.path().join("term");
    let out_s = out.to_string_lossy().into_owned();
    let mut args = vec![
        "run",
        "--out",
        &out_s,
        "--workers",
        "2",
        "--lanes",
        "5",
        "--run-id",
        &id,
    ];
    args.extend_from_slice(STUDY);
    args.extend_from_slice(&longer);
    let mut cmd = cosim(base.path(), &args);
    cmd.env("IOX2_LOG_LEVEL", "Error")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped());
    let child = cmd.spawn().expect("spawn cosim");
    // Wait (with a deadline) until the first iteration is checkpointed.
    let state = out.join("checkpoint").join("state.json");
    let deadline = Instant::now() + Duration::from_secs(120);
    while !state.exists() {
        assert!(Instant::now() < deadline, "no checkpoint was ever written");
        std::thread::sleep(Duration::from_millis(10));
    }
    // SAFETY: kill(2) on the child this test started.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGTERM);
    }
    let output = child.wait_with_output().expect("wait");
    let stderr = String::from_utf8_lossy(&output.stderr);
    if output.status.success() {
        // The run ended before the signal arrived (a very fast machine): nothing to
        // resume, and the result must still be the uninterrupted one.
        assert!(deterministic_part(&out) == deterministic_part(&whole));
        return;
    }
    assert!(
        stderr.contains(&format!("cosim run --resume {out_s}")),
        "no resume command in:\n{stderr}"
    );
    assert_no_processes(&id);
    assert_no_leftovers(&id);
    let resumed = run(base.path(), &["run", "--resume", &out_s, "--quiet"], None);
    assert!(resumed.output.status.success(), "{}", resumed.stderr());
    assert!(
        deterministic_part(&out) == deterministic_part(&whole),
        "the resumed run differs from the uninterrupted one"
    );
    assert_no_leftovers(&id);
}

#[test]
fn out_holding_another_run_is_refused_unless_forced() {
    let base = tempdir();
    let out = base.path().join("out");
    let out_s = out.to_string_lossy().into_owned();
    let args = study_run(&out_s, &["--transport", "inproc", "--iterations", "1"]);
    let first = run(base.path(), &args, None);
    assert!(first.output.status.success(), "{}", first.stderr());
    let before = std::fs::read(out.join("result.json")).expect("result.json");

    // Another run into the same directory: refused before anything runs, the result kept.
    let mut other = args.clone();
    other.extend_from_slice(&["--seed", "7"]);
    let refused = run(base.path(), &other, None);
    assert!(!refused.output.status.success());
    assert!(
        refused
            .stderr()
            .contains("already holds the result of another run"),
        "{}",
        refused.stderr()
    );
    assert_eq!(
        std::fs::read(out.join("result.json")).expect("kept"),
        before
    );

    // Nothing to resume in a finished run.
    let nothing = run(base.path(), &["run", "--resume", &out_s], None);
    assert!(!nothing.output.status.success());
    assert!(
        nothing.stderr().contains("nothing to resume"),
        "{}",
        nothing.stderr()
    );

    // A resumed run keeps its study: a study flag is refused.
    let killed = base.path().join("killed");
    let killed_s = killed.to_string_lossy().into_owned();
    let cut = run(
        base.path(),
        &study_run(&killed_s, &["--transport", "inproc"]),
        Some("state-written:2"),
    );
    assert!(killed_by_sigkill(&cut));
    let changed = run(
        base.path(),
        &["run", "--resume", &killed_s, "--seed", "3"],
        None,
    );
    assert!(!changed.output.status.success());
    assert!(
        changed.stderr().contains("leave out --seed"),
        "{}",
        changed.stderr()
    );
    // A new run over an unfinished one: refused, with the way to continue it.
    let over = run(
        base.path(),
        &study_run(&killed_s, &["--transport", "inproc"]),
        None,
    );
    assert!(!over.output.status.success());
    assert!(over.stderr().contains("--resume"), "{}", over.stderr());

    // --force replaces the result.
    let mut forced = other.clone();
    forced.push("--force");
    let replaced = run(base.path(), &forced, None);
    assert!(replaced.output.status.success(), "{}", replaced.stderr());
    assert_ne!(std::fs::read(out.join("result.json")).expect("new"), before);

    // A file where the directory should be: refused up front.
    let file = base.path().join("a-file");
    std::fs::write(&file, "keep me").expect("write");
    let file_s = file.to_string_lossy().into_owned();
    let bad = run(
        base.path(),
        &study_run(&file_s, &["--transport", "inproc"]),
        None,
    );
    assert!(!bad.output.status.success());
    assert!(bad.stderr().contains("is a file"), "{}", bad.stderr());
    assert_eq!(std::fs::read_to_string(&file).expect("kept"), "keep me");
}

#[test]
fn a_second_run_into_a_directory_in_use_is_refused() {
    let base = tempdir();
    let out = base.path().join("busy");
    let out_s = out.to_string_lossy().into_owned();
    // A long run holds the directory...
    let mut cmd = cosim(
        base.path(),
        &study_run(&out_s, &["--transport", "inproc", "--iterations", "100000"]),
    );
    cmd.env("IOX2_LOG_LEVEL", "Error")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null());
    let mut first = cmd.spawn().expect("spawn cosim");
    let state = out.join("checkpoint").join("state.json");
    let deadline = Instant::now() + Duration::from_secs(120);
    while !state.exists() {
        assert!(
            Instant::now() < deadline,
            "the first run never checkpointed"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    // ...so a second one, even with --force, is refused and harms nothing.
    let second = run(
        base.path(),
        &study_run(&out_s, &["--transport", "inproc", "--force"]),
        None,
    );
    // SAFETY: kill(2) on the child this test started.
    unsafe {
        libc::kill(first.id() as libc::pid_t, libc::SIGKILL);
    }
    let _ = first.wait();
    assert!(!second.output.status.success());
    assert!(
        second.stderr().contains("is in use by another cosim run"),
        "{}",
        second.stderr()
    );
    assert!(state.exists(), "the first run's checkpoint was harmed");
}
