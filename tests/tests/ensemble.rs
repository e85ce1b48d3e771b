//! End-to-end tests of the ensemble: real `cosim` processes, real plant and controller
//! processes, real iceoryx2 shared memory. Each test has its own run id and directory and
//! checks that nothing of its run (processes, iceoryx2 files) is left afterwards.
#![allow(clippy::unwrap_used)] // a test that cannot unwrap has failed, with its message

use cosim_tests::*;
use std::time::Duration;

/// The single-joint PID study, small: 12 particles x (1 + 3) iterations = 48 evaluations.
const SMALL: &[&str] = &[
    "--preset",
    "single-joint",
    "--population",
    "12",
    "--iterations",
    "3",
    "--quiet",
];

fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("tempdir")
}

#[test]
fn run_with_no_arguments_runs_the_quick_preset() {
    // Running the quick preset takes minutes (release build); here its config is checked,
    // and the next test runs a shrunk quick study end to end.
    let dir = tempdir();
    let default = run_with_deadline(cosim(dir.path(), &["config"]), Duration::from_secs(30));
    let quick = run_with_deadline(
        cosim(dir.path(), &["config", "--preset", "quick"]),
        Duration::from_secs(30),
    );
    assert!(default.output.status.success(), "{}", default.stderr());
    assert_eq!(default.stdout(), quick.stdout());
    let text = default.stdout();
    for line in [
        "arm = \"paper-6dof\"",
        "controller = \"fuzzy-pid\"",
        "objectives = [\"itae\", \"effort\"]",
        "algorithm = \"dp-dzia-pso\"",
        "kind = \"cartesian\"",
        "speed_mm_s = 180.0",
        "transport = \"shm\"",
    ] {
        assert!(
            text.contains(line),
            "the default config lacks `{line}`:\n{text}"
        );
    }
}

#[test]
fn a_shrunk_quick_study_runs_end_to_end_and_matches_in_process() {
    // The quick preset (6-DOF arm, fuzzy PID, ITAE + effort, DP-DZIA-PSO), shrunk: a
    // 0.3 s episode, 12 particles, 2 iterations; over shm on 2 workers x 5 lanes and
    // in-process. Evaluations, best and front agree exactly.
    let base = tempdir();
    let common = [
        "--preset",
        "quick",
        "--duration",
        "0.3",
        "--population",
        "12",
        "--iterations",
        "2",
    ];
    let inproc = base.path().join("inproc");
    let mut args = vec!["run", "--transport", "inproc", "--quiet", "--out"];
    let inproc_s = inproc.to_string_lossy().into_owned();
    args.push(&inproc_s);
    args.extend_from_slice(&common);
    let done = run_with_deadline(cosim(base.path(), &args), Duration::from_secs(300));
    assert!(done.output.status.success(), "{}", done.stderr());

    let id = run_id("quick-shm");
    let out = base.path().join("shm");
    let out_s = out.to_string_lossy().into_owned();
    let mut args = vec![
        "run",
        "--workers",
        "2",
        "--lanes",
        "5",
        "--run-id",
        &id,
        "--out",
        &out_s,
    ];
    args.extend_from_slice(&common);
    let done = run_with_deadline(cosim(base.path(), &args), Duration::from_secs(300));
    assert!(done.output.status.success(), "{}", done.stderr());
    // Not quiet: it said what it ran and where the result is.
    let said = done.stderr();
    for part in [
        "preset quick",
        "paper-6dof",
        "fuzzy-pid",
        "dp-dzia-pso",
        "2 workers x 5 lanes",
        "at most",
        "result.json",
    ] {
        assert!(said.contains(part), "stderr lacks `{part}`:\n{said}");
    }
    let read = |dir: &std::path::Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join("result.json")).unwrap()).unwrap()
    };
    let (a, b) = (read(&inproc), read(&out));
    for key in ["evaluations", "best", "front"] {
        assert_eq!(a[key], b[key], "{key} differs between transports");
    }
    assert_eq!(b["config"]["study"]["arm"], "paper-6dof");
    assert_eq!(
        b["config"]["study"]["objectives"],
        serde_json::json!(["itae", "effort"])
    );
    let front = b["front"].as_array().unwrap();
    assert!(!front.is_empty(), "a two-objective run has a front");
    let evals = b["evaluations"].as_array().unwrap();
    assert!(
        evals.len() >= 12 && evals.len() <= 12 + 2 * 48,
        "{}",
        evals.len()
    );
    // 6 joints: the all-groups fuzzy layout is 221 + 3 x 6 values.
    assert_eq!(b["best"]["params"].as_array().map(|p| p.len()), Some(239));
    assert_no_leftovers(&id);
    assert_no_processes(&id);
}

#[test]
fn same_seed_gives_identical_evaluations_over_every_transport_and_batching() {
    let base = tempdir();
    let inproc = base.path().join("inproc");
    let mut args: Vec<&str> = vec!["run", "--transport", "inproc", "--out"];
    let inproc_s = inproc.to_string_lossy().into_owned();
    args.push(&inproc_s);
    args.extend_from_slice(SMALL);
    let done = run_with_deadline(cosim(base.path(), &args), Duration::from_secs(120));
    assert!(done.output.status.success(), "{}", done.stderr());
    let reference = deterministic_part(&inproc);
    assert_eq!(reference.0.as_array().map(|a| a.len()), Some(48));

    for (w, b) in [(1, 1), (2, 8), (3, 5)] {
        shm_run_matches(base.path(), "det", w, b, SMALL, &reference);
    }
}

#[test]
fn a_substitute_plant_runs_a_study() {
    let dir = tempdir();
    let id = run_id("plant-cmd");
    let plant = example("dc_motor_plant").to_string_lossy().into_owned();
    let mut args = vec![
        "run",
        "--plant-cmd",
        &plant,
        "--workers",
        "2",
        "--lanes",
        "4",
        "--run-id",
        &id,
    ];
    args.extend_from_slice(SMALL);
    let done = run_with_deadline(cosim(dir.path(), &args), Duration::from_secs(120));
    assert!(done.output.status.success(), "{}", done.stderr());
    let (evals, best, _) = deterministic_part(&dir.path().join("out"));
    assert_eq!(evals.as_array().map(|a| a.len()), Some(48));
    assert!(best["objectives"]["itae"]
        .as_f64()
        .is_some_and(|v| v.is_finite() && v > 0.0));
    // Same gains on the two plants give different objectives: the substitute really ran.
    let rapier = run_with_deadline(
        cosim(
            dir.path(),
            &[
                "eval",
                "--preset",
                "single-joint",
                "--params",
                "50,5,2",
                "--transport",
                "inproc",
            ],
        ),
        Duration::from_secs(60),
    );
    let dc = run_with_deadline(
        cosim(
            dir.path(),
            &[
                "eval",
                "--preset",
                "single-joint",
                "--params",
                "50,5,2",
                "--plant-cmd",
                &plant,
                "--run-id",
                &run_id("plant-cmd-eval"),
            ],
        ),
        Duration::from_secs(60),
    );
    assert!(
        rapier.output.status.success() && dc.output.status.success(),
        "{}{}",
        rapier.stderr(),
        dc.stderr()
    );
    assert_ne!(rapier.stdout(), dc.stdout());
    assert_no_leftovers(&id);
    assert_no_processes(&id);
}

#[test]
fn a_plant_command_is_shell_syntax_and_its_exit_status_is_reported() {
    // `--plant-cmd` runs `sh -c "CMD"`: a `cd` first and a variable assignment work.
    let dir = tempdir();
    let id = run_id("plant-cmd-shell");
    let plant = example("dc_motor_plant");
    let line = format!(
        "cd {} && COSIM_UNUSED=1 ./{}",
        plant.parent().unwrap().display(),
        plant.file_name().unwrap().to_string_lossy()
    );
    let mut args = vec!["run", "--plant-cmd", &line, "--run-id", &id];
    args.extend_from_slice(SINGLE_JOINT_PID);
    args.extend_from_slice(SMALL);
    let done = run_with_deadline(cosim(dir.path(), &args), Duration::from_secs(120));
    assert!(done.output.status.success(), "{line}: {}", done.stderr());
    let (evals, _, _) = deterministic_part(&dir.path().join("out"));
    assert_eq!(evals.as_array().map(|a| a.len()), Some(48));
    assert_no_leftovers(&id);
    assert_no_processes(&id);

    // A command that fails is reported with its own exit status and words.
    let err = failing_run(
        "plant-cmd-exit",
        &[
            "--plant-cmd",
            "echo no plant here >&2; exit 3",
            "--arm",
            "single-joint",
        ],
        Duration::from_secs(15),
    );
    assert!(
        err.contains("exit status: 3") && err.contains("no plant here"),
        "{err}"
    );
}

/// Runs a study that must fail within `within` (a generous upper bound, not a measurement);
/// returns its stderr after checking the exit and that nothing is left behind.
fn failing_run(name: &str, extra: &[&str], within: Duration) -> String {
    let dir = tempdir();
    let id = run_id(name);
    // One worker: the messages name worker 0 (the default is one worker per core, and
    // which worker fails first would be a race).
    let mut args = vec!["run", "--run-id", &id, "--workers", "1"];
    args.extend_from_slice(extra);
    args.extend_from_slice(SMALL);
    let done = run_with_deadline(
        cosim(dir.path(), &args),
        within.max(Duration::from_secs(60)),
    );
    let stderr = done.stderr();
    assert!(
        !done.output.status.success(),
        "{name}: the run should have failed:\n{}",
        done.stdout()
    );
    assert!(
        !dir.path().join("out/result.json").exists(),
        "{name}: a failed run wrote a result"
    );
    assert_no_processes(&id);
    assert_no_leftovers(&id);
    stderr
}

#[test]
fn a_plant_of_another_protocol_version_is_refused_clearly() {
    let plant = format!("{} --mode old-protocol", bin("fault_plant").display());
    let err = failing_run(
        "old-protocol",
        &["--plant-cmd", &plant],
        Duration::from_secs(15),
    );
    assert!(
        err.contains("protocol v0") || err.contains("other wire types"),
        "{err}"
    );
    assert!(err.contains("worker 0 did not start"), "{err}");
}

#[test]
fn a_plant_with_the_wrong_dof_is_refused_clearly() {
    let plant = format!("{} --axes 2", example("dc_motor_plant").display());
    let err = failing_run(
        "wrong-dof",
        &["--plant-cmd", &plant],
        Duration::from_secs(15),
    );
    assert!(
        err.contains("has 2 joints") && err.contains("has 1"),
        "{err}"
    );
}

#[test]
fn a_plant_that_never_starts_is_reported_within_the_startup_timeout() {
    let plant = format!("{} --mode mute", bin("fault_plant").display());
    let err = failing_run(
        "mute",
        &["--plant-cmd", &plant, "--startup-timeout", "5000"],
        Duration::from_secs(15),
    );
    // It says who did not announce itself, and that no node of the plant's name exists
    // (not that the plant "announced itself").
    assert!(
        err.contains("of worker 0 did not announce itself")
            && err.contains("no iceoryx2 node `cosim-plant-w0` exists")
            && err.contains("plant command"),
        "{err}"
    );
    assert!(!err.contains("the plant announced itself"), "{err}");
}

#[test]
fn a_plant_that_stops_answering_is_reported_within_the_step_timeout() {
    let plant = format!("{} --mode stall", bin("fault_plant").display());
    let err = failing_run(
        "stall",
        &["--plant-cmd", &plant, "--step-timeout", "1000"],
        Duration::from_secs(20),
    );
    assert!(err.contains("alive but silent"), "{err}");
    // Words, not Rust debug text; the episode as the study numbers it.
    assert!(!err.contains("Some("), "{err}");
    assert!(err.contains("of episode 1"), "{err}");
    assert!(!err.contains("2199023255"), "{err}");
}

#[test]
fn a_plant_under_another_node_name_is_not_reported_dead() {
    // It announced itself, then sent no state, and no node `cosim-plant-w0` exists: that
    // is what the message says, not that "the plant process died".
    let plant = format!("{} --mode renamed", bin("fault_plant").display());
    let err = failing_run(
        "renamed",
        &["--plant-cmd", &plant, "--step-timeout", "1000"],
        Duration::from_secs(60),
    );
    assert!(
        err.contains("no iceoryx2 node of the plant's name exists")
            && err.contains("another node name")
            && err.contains("cosim-plant-w<worker>"),
        "{err}"
    );
    assert!(!err.contains("the plant process died"), "{err}");
}

#[test]
fn ctrl_c_stops_every_process_and_removes_shared_memory() {
    let dir = tempdir();
    let id = run_id("ctrl-c");
    let mut cmd = cosim(
        dir.path(),
        &[
            "run",
            "--preset",
            "single-joint",
            "--run-id",
            &id,
            "--iterations",
            "100000",
            "--workers",
            "2",
            "--quiet",
        ],
    );
    cmd.env("IOX2_LOG_LEVEL", "Error")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped());
    let child = cmd.spawn().expect("spawn cosim");
    let pid = child.id();
    // Wait (with a deadline) until both workers' processes are up.
    let needle = format!("COSIM_RUN={id}");
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    while processes_mentioning(&needle).len() < 4 {
        assert!(
            std::time::Instant::now() < deadline,
            "worker processes never appeared"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // SAFETY: kill(2) on the child we started.
    unsafe {
        libc::kill(pid as libc::pid_t, libc::SIGINT);
    }
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    let out = rx
        .recv_timeout(Duration::from_secs(20))
        .expect("cosim did not stop after Ctrl-C")
        .expect("wait");
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("interrupted"), "{stderr}");
    assert_no_processes(&id);
    assert_no_leftovers(&id);
}

#[test]
fn eval_prints_objectives_and_rejects_bad_parameters() {
    let dir = tempdir();
    let id = run_id("eval");
    let done = run_with_deadline(
        cosim(
            dir.path(),
            &[
                "eval",
                "--preset",
                "single-joint",
                "--params",
                "50,5,2",
                "--run-id",
                &id,
            ],
        ),
        Duration::from_secs(60),
    );
    assert!(done.output.status.success(), "{}", done.stderr());
    let v: serde_json::Value = serde_json::from_str(&done.stdout()).expect("eval prints JSON");
    assert!(v["objectives"]["itae"].as_f64().is_some_and(|x| x > 0.0));
    assert_eq!(v["status"], "ok");
    assert_no_leftovers(&id);

    let bad = run_with_deadline(
        cosim(
            dir.path(),
            &["eval", "--preset", "single-joint", "--params", "1,2"],
        ),
        Duration::from_secs(30),
    );
    assert!(!bad.output.status.success());
    assert!(
        bad.stderr().contains("expected 3 parameters"),
        "{}",
        bad.stderr()
    );
    let nan = run_with_deadline(
        cosim(
            dir.path(),
            &["eval", "--preset", "single-joint", "--params", "1,NaN,2"],
        ),
        Duration::from_secs(30),
    );
    assert!(!nan.output.status.success());
}

/// Runs the study `common` in-process and over shm (with `shm` flags added); asserts the
/// two results agree exactly and nothing of the shm run is left; returns them.
fn identical_across_transports(
    name: &str,
    common: &[&str],
    shm: &[&str],
) -> (serde_json::Value, serde_json::Value) {
    let base = tempdir();
    let inproc = base.path().join("inproc");
    let mut args = vec![
        "run",
        "--transport",
        "inproc",
        "--quiet",
        "--out",
        inproc.to_str().unwrap(),
    ];
    args.extend_from_slice(common);
    let done = run_with_deadline(cosim(base.path(), &args), Duration::from_secs(120));
    assert!(
        done.output.status.success(),
        "{name} in-process: {}",
        done.stderr()
    );
    let id = run_id(name);
    let out = base.path().join("shm");
    let mut args = vec![
        "run",
        "--quiet",
        "--run-id",
        &id,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(common);
    args.extend_from_slice(shm);
    let done = run_with_deadline(cosim(base.path(), &args), Duration::from_secs(120));
    assert!(
        done.output.status.success(),
        "{name} over shm: {}",
        done.stderr()
    );
    let (a, b) = (deterministic_part(&inproc), deterministic_part(&out));
    assert_eq!(a.0, b.0, "{name}: evaluations differ between transports");
    assert_eq!(a.1, b.1, "{name}: best differs between transports");
    assert_eq!(a.2, b.2, "{name}: front differs between transports");
    assert_no_leftovers(&id);
    assert_no_processes(&id);
    (a.0, a.1)
}

const FUZZY: &[&str] = &[
    "--preset",
    "single-joint",
    "--controller",
    "fuzzy-pid",
    "--duration",
    "0.5",
    "--population",
    "8",
    "--iterations",
    "1",
];

/// A fuzzy-PID study of `arm` tracking `reference`: identical over both transports, and
/// no lane diverged.
fn fuzzy_identical(name: &str, arm: &str, reference: &str) {
    let mut common = vec!["--arm", arm, "--reference", reference];
    common.extend_from_slice(FUZZY);
    let (evals, _) =
        identical_across_transports(name, &common, &["--workers", "2", "--lanes", "3"]);
    let evals = evals.as_array().expect("evaluations");
    assert_eq!(evals.len(), 16);
    assert!(
        evals.iter().all(|e| e["status"] == "ok"),
        "a fuzzy-PID lane of {arm} diverged"
    );
}

#[test]
fn fuzzy_pid_single_joint_is_identical_in_process_and_over_shm() {
    fuzzy_identical("fuzzy-1", "single-joint", "quintic");
}

#[test]
fn fuzzy_pid_six_dof_arm_is_identical_in_process_and_over_shm() {
    fuzzy_identical("fuzzy-6", "paper-6dof", "cartesian");
}

#[test]
fn the_rigid_body_plant_is_identical_in_process_and_over_shm_and_differs_from_rapier() {
    // The 6-DOF fuzzy-PID study on the rigid-body plant: the built-in plant process runs
    // the engine the study names, bit for bit as the in-process plant does, whatever the
    // batching; and it is another engine than rapier (the objectives differ).
    let mut common = vec![
        "--plant-engine",
        "rigid",
        "--arm",
        "paper-6dof",
        "--reference",
        "cartesian",
    ];
    common.extend_from_slice(FUZZY);
    let (rigid, _) =
        identical_across_transports("rigid-6", &common, &["--workers", "2", "--lanes", "5"]);
    let mut common = vec![
        "--plant-engine",
        "rapier",
        "--arm",
        "paper-6dof",
        "--reference",
        "cartesian",
    ];
    common.extend_from_slice(FUZZY);
    let (rapier, _) =
        identical_across_transports("rapier-6", &common, &["--workers", "1", "--lanes", "16"]);
    let (rigid, rapier) = (
        rigid.as_array().expect("evaluations"),
        rapier.as_array().expect("evaluations"),
    );
    assert_eq!(rigid.len(), rapier.len());
    assert!(
        rigid.iter().all(|e| e["status"] == "ok"),
        "a rigid-plant lane diverged"
    );
    // The initial population is the same (same seed, same bounds); its objectives are not.
    assert_eq!(rigid[0]["params"], rapier[0]["params"]);
    assert_ne!(rigid[0]["objectives"], rapier[0]["objectives"]);
}

#[test]
fn pid_six_dof_arm_is_identical_in_process_and_over_shm() {
    let (_, best) = identical_across_transports("pid-6", PID_SIX_DOF, &["--lanes", "4"]);
    assert_eq!(best["params"].as_array().map(|p| p.len()), Some(18));
}

#[test]
fn a_plant_that_crashes_is_restarted_and_its_particles_rerun_with_identical_results() {
    plant_fault_once_gives_identical_results("crash-once", "restarting it");
}

#[test]
fn a_plant_killed_while_it_starts_is_started_again_with_identical_results() {
    // SIGKILL from outside before its first hello: the first start is tried again (a
    // plant that exits with a status of its own still fails the run at once).
    plant_fault_once_gives_identical_results("killed-at-start-once", "");
}

/// A run whose plant (`fault_plant --mode MODE`) fails once gives the in-process run's
/// results; its stderr says `says`.
fn plant_fault_once_gives_identical_results(mode: &str, says: &str) {
    let dir = tempdir();
    let marker = dir.path().join("crashed");
    let plant = format!(
        "{} --mode {mode} --marker {}",
        bin("fault_plant").display(),
        marker.display()
    );
    let common = [
        "--preset",
        "single-joint",
        "--population",
        "12",
        "--iterations",
        "3",
    ];
    let base = tempdir();
    let inproc = base.path().join("inproc");
    let mut args = vec![
        "run",
        "--transport",
        "inproc",
        "--quiet",
        "--out",
        inproc.to_str().unwrap(),
    ];
    args.extend_from_slice(&common);
    let done = run_with_deadline(cosim(base.path(), &args), Duration::from_secs(120));
    assert!(done.output.status.success(), "{}", done.stderr());

    let id = run_id(mode);
    let out = base.path().join("shm");
    let mut args = vec![
        "run",
        "--quiet",
        "--workers",
        "2",
        "--lanes",
        "4",
        "--plant-cmd",
        &plant,
        "--run-id",
        &id,
    ];
    args.extend_from_slice(&["--out", out.to_str().unwrap()]);
    args.extend_from_slice(&common);
    let done = run_with_deadline(cosim(base.path(), &args), Duration::from_secs(120));
    assert!(done.output.status.success(), "{}", done.stderr());
    assert!(
        marker.exists(),
        "the plant never crashed: the test tested nothing"
    );
    assert!(done.stderr().contains(says), "{}", done.stderr());
    assert_eq!(
        deterministic_part(&inproc),
        deterministic_part(&out),
        "a re-run episode gave other numbers"
    );
    assert_no_leftovers(&id);
    assert_no_processes(&id);
}

#[test]
fn two_objective_runs_give_identical_best_front_and_evaluations_over_every_transport_and_batching()
{
    let common = [
        "--arm",
        "single-joint",
        "--controller",
        "fuzzy-pid",
        "--reference",
        "quintic",
        "--objectives",
        "itae-effort",
        "--algorithm",
        "dzia-pso",
        "--duration",
        "0.5",
        "--population",
        "16",
        "--iterations",
        "4",
        "--quiet",
    ];
    let base = tempdir();
    let inproc = base.path().join("inproc");
    let mut args = vec![
        "run",
        "--transport",
        "inproc",
        "--out",
        inproc.to_str().unwrap(),
    ];
    args.extend_from_slice(&common);
    let done = run_with_deadline(cosim(base.path(), &args), Duration::from_secs(120));
    assert!(done.output.status.success(), "{}", done.stderr());
    let reference = deterministic_part(&inproc);
    assert_eq!(reference.0.as_array().map(|a| a.len()), Some(80));
    let front = reference.2.as_array().expect("front");
    assert!(
        front.len() >= 2,
        "a front of {} point(s) tests too little",
        front.len()
    );
    for p in front {
        assert!(
            p["objectives"]["effort"].is_f64(),
            "front point without effort: {p}"
        );
    }

    for (w, b) in [(1, 1), (2, 8), (3, 5)] {
        shm_run_matches(base.path(), "det2", w, b, &common, &reference);
    }
}

#[test]
fn a_plant_behind_a_shell_exits_when_the_coordinator_is_killed() {
    // `cd DIR && ./plant` keeps the shell as the plant's parent, so the plant's parent
    // check cannot see the coordinator go; COSIM_COORDINATOR_PID does.
    let dir = tempdir();
    let id = run_id("shell-orphan");
    let plant = example("dc_motor_plant");
    let line = format!(
        "cd {} && ./{}",
        plant.parent().unwrap().display(),
        plant.file_name().unwrap().to_string_lossy()
    );
    let mut args = vec![
        "run",
        "--plant-cmd",
        &line,
        "--run-id",
        &id,
        "--iterations",
        "100000",
        "--quiet",
    ];
    args.extend_from_slice(SINGLE_JOINT_PID);
    let mut cmd = cosim(dir.path(), &args);
    cmd.env("IOX2_LOG_LEVEL", "Error")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null());
    let mut child = cmd.spawn().expect("spawn cosim");
    // The shell, the plant and the controller.
    let needle = format!("COSIM_RUN={id}");
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    while processes_mentioning(&needle).len() < 3 {
        assert!(
            std::time::Instant::now() < deadline,
            "worker processes never appeared"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert_no_processes(&id);
    // What the killed coordinator left, the next run removes (see the SIGKILL test below).
    let next = run_id("shell-orphan-next");
    let mut args = vec!["run", "--run-id", &next, "--workers", "1", "--out", "next"];
    args.extend_from_slice(SMALL);
    std::thread::sleep(Duration::from_millis(2500));
    let done = run_with_deadline(cosim(dir.path(), &args), Duration::from_secs(120));
    assert!(done.output.status.success(), "{}", done.stderr());
    assert_no_leftovers(&id);
    assert_no_leftovers(&next);
}

/// The small single-joint study in-process: the numbers every faulty shm run below must
/// reproduce exactly.
fn small_inproc_reference(
    dir: &std::path::Path,
) -> (serde_json::Value, serde_json::Value, serde_json::Value) {
    let out = dir.join("inproc");
    let mut args = vec![
        "run",
        "--transport",
        "inproc",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(SMALL);
    let done = run_with_deadline(cosim(dir, &args), Duration::from_secs(120));
    assert!(done.output.status.success(), "{}", done.stderr());
    deterministic_part(&out)
}

/// Runs the small study over shm on 2 workers x 4 lanes with `extra` flags and `env`;
/// checks it succeeded and left nothing behind; returns its stderr and results.
fn small_shm_run(
    dir: &std::path::Path,
    name: &str,
    extra: &[&str],
    env: &[(&str, String)],
) -> (
    String,
    (serde_json::Value, serde_json::Value, serde_json::Value),
) {
    let id = run_id(name);
    let out = dir.join(name);
    let mut args = vec![
        "run",
        "--workers",
        "2",
        "--lanes",
        "4",
        "--run-id",
        &id,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    args.extend_from_slice(SMALL);
    let mut cmd = cosim(dir, &args);
    cmd.envs(env.iter().map(|(k, v)| (*k, v.as_str())));
    let done = run_with_deadline(cmd, Duration::from_secs(180));
    assert!(done.output.status.success(), "{name}: {}", done.stderr());
    assert_no_leftovers(&id);
    assert_no_processes(&id);
    (done.stderr(), deterministic_part(&out))
}

#[test]
fn a_controller_that_sends_a_wrong_lane_count_is_restarted_and_results_are_unchanged() {
    // One lane too many (which once shifted every later particle's objectives), far too
    // many (past every array), and a NaN objective: each once, from the first controller
    // to finish an episode; the worker is restarted and the episode re-run.
    let base = tempdir();
    let reference = small_inproc_reference(base.path());
    for (name, mode, lanes, says) in [
        ("lanes-plus-1", "extra-lanes", "1", "lanes where"),
        ("lanes-plus-300", "extra-lanes", "300", "lanes where"),
        (
            "nan-objective",
            "nan-objective",
            "0",
            "non-finite objective",
        ),
    ] {
        let marker = base.path().join(format!("{name}.marker"));
        let cmd = format!(
            "{} --mode {mode} --lanes {lanes} --marker {}",
            bin("fault_controller").display(),
            marker.display()
        );
        let (stderr, got) = small_shm_run(
            base.path(),
            name,
            &[],
            &[("COSIM_TEST_CONTROLLER_CMD", cmd)],
        );
        assert!(
            marker.exists(),
            "{name}: the fault never happened: the test tested nothing"
        );
        assert!(
            stderr.contains("sent a malformed result") && stderr.contains(says),
            "{name}: {stderr}"
        );
        assert!(stderr.contains("restarting it"), "{name}: {stderr}");
        assert_eq!(
            got, reference,
            "{name}: a malformed result changed the results"
        );
    }
}

#[test]
fn a_plant_that_sends_out_of_range_or_non_finite_fields_is_restarted_and_results_are_unchanged() {
    let base = tempdir();
    let reference = small_inproc_reference(base.path());
    for field in ["lanes", "dof", "step", "episode", "t"] {
        let marker = base.path().join(format!("{field}.marker"));
        let plant = format!(
            "{} --mode bad-state-once --field {field} --marker {}",
            bin("fault_plant").display(),
            marker.display()
        );
        let name = format!("bad-state-{field}");
        let (stderr, got) = small_shm_run(base.path(), &name, &["--plant-cmd", &plant], &[]);
        assert!(
            marker.exists(),
            "{field}: the fault never happened: the test tested nothing"
        );
        assert!(
            stderr.contains("malformed state") && stderr.contains("restarting it"),
            "{field}: {stderr}"
        );
        assert_eq!(
            got, reference,
            "{field}: a malformed state changed the results"
        );
    }
}

#[test]
fn particles_that_crash_the_plant_are_retried_then_recorded_as_failed_and_the_run_goes_on() {
    // The plant aborts in every episode where some lane's torque has bits divisible by 5:
    // those particles fail every time, alone too. Each is retried, then recorded as failed
    // with its reason; the others keep their numbers; and the result does not depend on
    // how the particles were batched.
    let base = tempdir();
    let plant = format!("{} --mode crash-on-torque", bin("fault_plant").display());
    let (stderr, a) = small_shm_run(
        base.path(),
        "crash-on-torque",
        &["--plant-cmd", &plant],
        &[],
    );
    assert!(stderr.contains("one at a time"), "{stderr}");
    // What each attempt saw is in the warnings; the record says only that it failed.
    assert!(
        stderr.contains("failed 3 times alone") && stderr.contains("recorded as failed"),
        "{stderr}"
    );
    let evals = a.0.as_array().unwrap();
    assert_eq!(evals.len(), 48);
    let failed: Vec<_> = evals.iter().filter(|e| e["status"] == "failed").collect();
    assert!(
        !failed.is_empty() && failed.len() < evals.len(),
        "{} of {} failed: the test tests too little",
        failed.len(),
        evals.len()
    );
    for e in &failed {
        assert!(
            e["reason"]
                .as_str()
                .is_some_and(|r| r.contains("failed its worker 3 times")),
            "{e}"
        );
        assert_eq!(e["objectives"]["itae"].as_f64(), Some(1e12), "{e}");
    }
    assert!(evals
        .iter()
        .filter(|e| e["status"] == "ok")
        .all(|e| e.get("reason").is_none()));

    // Other batching, same numbers.
    let id = run_id("crash-on-torque-1x5");
    let out = base.path().join("one-worker");
    let mut args = vec![
        "run",
        "--workers",
        "1",
        "--lanes",
        "5",
        "--plant-cmd",
        &plant,
        "--run-id",
        &id,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(SMALL);
    let done = run_with_deadline(cosim(base.path(), &args), Duration::from_secs(300));
    assert!(done.output.status.success(), "{}", done.stderr());
    assert_eq!(
        deterministic_part(&out),
        a,
        "failed particles depend on batching"
    );
    assert_no_leftovers(&id);
    assert_no_processes(&id);
}

/// Starts `cosim run` with `args` in `dir` (stdout and stderr discarded) and waits until
/// `n` of its worker processes exist.
fn start_run(dir: &std::path::Path, id: &str, args: &[&str], n: usize) -> std::process::Child {
    let mut cmd = cosim(dir, args);
    cmd.env("IOX2_LOG_LEVEL", "Error")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null());
    let child = cmd.spawn().expect("spawn cosim");
    let needle = format!("COSIM_RUN={id}");
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    while processes_mentioning(&needle).len() < n {
        assert!(
            std::time::Instant::now() < deadline,
            "worker processes of {id} never appeared"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child
}

#[test]
fn a_coordinator_killed_by_sigkill_leaves_nothing_after_the_next_runs_cleanup() {
    // Everything of the run is killed at once (coordinator, plants, controllers), so no
    // process of it can clean up: the next run, whatever its id, must find its nodes dead
    // (iceoryx2's own detection) and remove what they left.
    let dir = tempdir();
    let id = run_id("sigkill");
    let mut child = start_run(
        dir.path(),
        &id,
        &[
            "run",
            "--preset",
            "single-joint",
            "--run-id",
            &id,
            "--iterations",
            "100000",
            "--workers",
            "2",
            "--quiet",
        ],
        4,
    );
    let workers = processes_mentioning(&format!("COSIM_RUN={id}"));
    // Checked while the run lives (its processes may not have made their files yet):
    // once it is killed, the stale-run cleanup of any other run (a test running beside
    // this one) may remove its files before this test looks.
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    while files_of_run(&id).is_empty() {
        assert!(
            std::time::Instant::now() < deadline,
            "a running run made no files to leave behind: the test tests nothing"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // SAFETY: kill(2) on the child we started and on its worker processes.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGKILL);
        for pid in &workers {
            libc::kill(*pid as libc::pid_t, libc::SIGKILL);
        }
    }
    child.wait().unwrap();
    assert_no_processes(&id);
    // A file younger than 2 s may belong to a run being born: cleanup leaves it alone.
    std::thread::sleep(Duration::from_millis(2500));
    let next = run_id("sigkill-next");
    let mut args = vec!["run", "--run-id", &next, "--workers", "1", "--out", "next"];
    args.extend_from_slice(SMALL);
    let done = run_with_deadline(cosim(dir.path(), &args), Duration::from_secs(120));
    assert!(done.output.status.success(), "{}", done.stderr());
    assert_no_leftovers(&id);
    assert_no_leftovers(&next);
    assert_no_processes(&next);
}

#[test]
fn two_runs_at_once_give_their_own_results_and_a_live_runs_id_is_refused() {
    let base = tempdir();
    let seeds = ["11", "12"];
    // Each study alone, in-process.
    let alone: Vec<_> = seeds
        .iter()
        .map(|seed| {
            let out = base.path().join(format!("alone-{seed}"));
            let mut args = vec![
                "run",
                "--transport",
                "inproc",
                "--seed",
                seed,
                "--out",
                out.to_str().unwrap(),
            ];
            args.extend_from_slice(SMALL);
            let done = run_with_deadline(cosim(base.path(), &args), Duration::from_secs(120));
            assert!(done.output.status.success(), "{}", done.stderr());
            deterministic_part(&out)
        })
        .collect();
    assert_ne!(
        alone[0], alone[1],
        "two seeds gave one result: the test tests nothing"
    );
    // Both at once over shm, with different ids.
    let runs: Vec<_> = seeds
        .iter()
        .map(|seed| {
            let id = run_id(&format!("twins-{seed}"));
            let out = base.path().join(format!("shm-{seed}"));
            let mut cmd = cosim(
                base.path(),
                &[
                    "run",
                    "--workers",
                    "2",
                    "--lanes",
                    "3",
                    "--seed",
                    seed,
                    "--run-id",
                    &id,
                    "--out",
                    out.to_str().unwrap(),
                ],
            );
            cmd.args(SMALL)
                .env("IOX2_LOG_LEVEL", "Error")
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped());
            (id, out, cmd.spawn().expect("spawn cosim"))
        })
        .collect();
    for ((id, out, child), reference) in runs.into_iter().zip(&alone) {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = tx.send(child.wait_with_output());
        });
        let done = rx
            .recv_timeout(Duration::from_secs(300))
            .expect("a run did not finish")
            .expect("wait");
        assert!(
            done.status.success(),
            "{id}: {}",
            String::from_utf8_lossy(&done.stderr)
        );
        assert_eq!(
            &deterministic_part(&out),
            reference,
            "{id}: a run beside another gave other results than alone"
        );
        assert_no_leftovers(&id);
        assert_no_processes(&id);
    }

    // A second run with a live run's id is refused, and the live run is unharmed.
    let id = run_id("held");
    let mut live = start_run(
        base.path(),
        &id,
        &[
            "run",
            "--preset",
            "single-joint",
            "--run-id",
            &id,
            "--iterations",
            "100000",
            "--workers",
            "1",
            "--quiet",
        ],
        2,
    );
    let before = files_of_run(&id);
    // Every file of a run is its owner's alone (iceoryx2's node counter included).
    for f in &before {
        use std::os::unix::fs::PermissionsExt;
        if let Ok(meta) = std::fs::metadata(f) {
            assert_eq!(
                meta.permissions().mode() & 0o077,
                0,
                "{} is open to others",
                f.display()
            );
        }
    }
    // (Its own --out: the live run holds the default one.)
    let mut args = vec!["run", "--run-id", &id, "--workers", "1", "--out", "second"];
    args.extend_from_slice(SMALL);
    let second = run_with_deadline(cosim(base.path(), &args), Duration::from_secs(60));
    assert!(
        !second.output.status.success(),
        "a second run joined a live run's id"
    );
    let err = second.stderr();
    assert!(
        err.contains(&format!("run id `{id}` is in use by a live run"))
            && err.contains("choose another --run-id"),
        "{err}"
    );
    assert!(
        matches!(live.try_wait(), Ok(None)),
        "the refused run killed the live one"
    );
    let gone: Vec<_> = before.iter().filter(|f| !f.exists()).collect();
    assert!(
        gone.is_empty(),
        "the refused run removed the live run's files: {gone:?}"
    );
    assert_eq!(processes_mentioning(&format!("COSIM_RUN={id}")).len(), 2);
    // SAFETY: kill(2) on the child we started.
    unsafe {
        libc::kill(live.id() as libc::pid_t, libc::SIGINT);
    }
    live.wait().unwrap();
    assert_no_processes(&id);
    assert_no_leftovers(&id);
}

/// The CPUs this process may run on (its affinity mask).
fn my_cores() -> Vec<usize> {
    // SAFETY: a zeroed cpu_set_t is a valid empty set; sched_getaffinity writes within it.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        assert_eq!(
            libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set),
            0
        );
        (0..libc::CPU_SETSIZE as usize)
            .filter(|&c| libc::CPU_ISSET(c, &set))
            .collect()
    }
}

#[test]
fn workers_default_to_and_pin_within_the_coordinators_affinity_mask() {
    // cosim started on one core of this test's mask (the last, not CPU 0) runs one
    // worker, and pins both its processes to that core.
    use std::os::unix::process::CommandExt;
    let core = *my_cores().last().unwrap();
    let dir = tempdir();
    let id = run_id("affinity");
    let mut cmd = cosim(
        dir.path(),
        &[
            "run",
            "--preset",
            "single-joint",
            "--run-id",
            &id,
            "--iterations",
            "100000",
            "--quiet",
        ],
    );
    // SAFETY: only sched_setaffinity (async-signal-safe) between fork and exec.
    unsafe {
        cmd.pre_exec(move || {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(core, &mut set);
            if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    cmd.env("IOX2_LOG_LEVEL", "Error")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped());
    let mut child = cmd.spawn().expect("spawn cosim");
    let needle = format!("COSIM_RUN={id}");
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    while processes_mentioning(&needle).len() < 2 {
        assert!(
            std::time::Instant::now() < deadline,
            "worker processes never appeared"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // Give a second worker, if one were (wrongly) started, time to show up.
    std::thread::sleep(Duration::from_millis(500));
    let workers = processes_mentioning(&needle);
    assert_eq!(workers.len(), 2, "one core, one worker: {workers:?}");
    for pid in workers {
        let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
        let allowed = status
            .lines()
            .find_map(|l| l.strip_prefix("Cpus_allowed_list:"))
            .map(str::trim)
            .unwrap_or_default()
            .to_owned();
        assert_eq!(
            allowed,
            core.to_string(),
            "process {pid} may run on {allowed}"
        );
    }
    // SAFETY: kill(2) on the child we started.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGINT);
    }
    child.wait().unwrap();
    let mut stderr = String::new();
    if let Some(mut e) = child.stderr.take() {
        use std::io::Read;
        let _ = e.read_to_string(&mut stderr);
    }
    assert!(!stderr.contains("could not pin"), "{stderr}");
    assert_no_processes(&id);
    assert_no_leftovers(&id);
}

/// The 6-DOF PID study of `pid_six_dof_arm_is_identical_in_process_and_over_shm`.
const PID_SIX_DOF: &[&str] = &[
    "--preset",
    "single-joint",
    "--arm",
    "paper-6dof",
    "--reference",
    "ramp",
    "--duration",
    "0.5",
    "--population",
    "6",
    "--iterations",
    "1",
];

#[test]
fn a_six_dof_study_with_gravity_is_identical_over_shm_and_in_process_and_differs_from_one_without()
{
    // The gravity travels in every episode's spec to the plant processes: over shm the
    // study gives the in-process bits, whatever the batching.
    let mut common = PID_SIX_DOF.to_vec();
    common.extend_from_slice(&["--gravity", "0,0,-9.81"]);
    let (with, _) =
        identical_across_transports("gravity-6", &common, &["--workers", "2", "--lanes", "4"]);
    // Without it (the built-in arm's default), the same particles move otherwise.
    let dir = tempdir();
    let out = dir.path().join("none");
    let mut args = vec![
        "run",
        "--transport",
        "inproc",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(PID_SIX_DOF);
    let done = run_with_deadline(cosim(dir.path(), &args), Duration::from_secs(120));
    assert!(done.output.status.success(), "{}", done.stderr());
    let (without, _, _) = deterministic_part(&out);
    let (with, without) = (with.as_array().unwrap(), without.as_array().unwrap());
    assert_eq!(with.len(), without.len());
    // The initial population is the same (same seed, same bounds); every particle of it
    // has other objectives under gravity.
    for (a, b) in with
        .iter()
        .zip(without)
        .filter(|(a, _)| a["iteration"] == 0)
    {
        assert_eq!(a["params"], b["params"]);
        assert_ne!(
            a["objectives"], b["objectives"],
            "particle {}",
            a["particle"]
        );
    }
}

#[test]
fn a_model_file_study_takes_earths_gravity_by_default_and_says_so() {
    let dir = tempdir();
    let model = dir.path().join("paper.toml");
    cosim_model::model_file::save_toml(&cosim_model::model::ArmModel::paper_6dof(), &model)
        .unwrap();
    let model = model.to_str().unwrap();
    let params = "100,10,5,100,10,5,50,5,2,10,1,0.5,10,1,0.5,10,1,0.5";
    let eval = |extra: &[&str]| {
        let mut args = vec![
            "eval",
            "--preset",
            "single-joint",
            "--model",
            model,
            "--reference",
            "ramp",
            "--duration",
            "0.3",
            "--params",
            params,
            "--transport",
            "inproc",
        ];
        args.extend_from_slice(extra);
        let done = run_with_deadline(cosim(dir.path(), &args), Duration::from_secs(60));
        assert!(done.output.status.success(), "{}", done.stderr());
        (done.stdout(), done.stderr())
    };
    let (default, said) = eval(&[]);
    assert!(
        said.contains("note: gravity -9.81 m/s² along the base's z (the default for a model file; set study.gravity to change it)"),
        "{said}"
    );
    let (earth, said) = eval(&["--gravity", "0,0,-9.81"]);
    assert!(!said.contains("gravity"), "{said}");
    let (none, _) = eval(&["--gravity", "0,0,0"]);
    assert_eq!(default, earth);
    assert_ne!(default, none);
}

#[test]
fn a_plant_that_models_no_gravity_refuses_a_study_with_gravity_clearly() {
    // The substitute plant keeps the Plant trait's default: it refuses any gravity but
    // none, and the run stops with what to do instead of simulating it without.
    let plant = example("dc_motor_plant").to_string_lossy().into_owned();
    let err = failing_run(
        "gravity-refused",
        &["--plant-cmd", &plant, "--gravity", "0,-9.81,0"],
        Duration::from_secs(30),
    );
    assert!(
        err.contains("the plant refused episode")
            && err.contains("it cannot apply the study's gravity"),
        "{err}"
    );
}
