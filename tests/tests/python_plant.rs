//! End-to-end tests of `examples/python_plant`: the Python plant (ten lines of numpy served
//! by the `cosim` package's `cosim.plant.serve`) serves a real study under `cosim run
//! --plant-cmd`, matches the built-in rapier plant's single-joint arm, and stops cleanly on
//! SIGTERM.
//!
//! They need a Python with the `cosim` package (`pip install ./python`) and numpy, named
//! by `COSIM_PYTHON` (`.ci/run` creates that virtual environment and sets it). Without it
//! they fail and say how to make one; `COSIM_SKIP_PYTHON_PLANT=1` skips them on purpose
//! (printing that they were skipped).
#![allow(clippy::unwrap_used)] // a test that cannot unwrap has failed, with its message

use cosim_tests::*;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// The Python to run the plant with, or `None` when skipped on purpose.
fn python() -> Option<String> {
    if std::env::var_os("COSIM_SKIP_PYTHON_PLANT").is_some_and(|v| v == "1") {
        eprintln!("COSIM_SKIP_PYTHON_PLANT=1: the Python plant's tests are skipped");
        return None;
    }
    match std::env::var("COSIM_PYTHON") {
        Ok(p) if !p.trim().is_empty() => Some(p),
        _ => panic!(
            "COSIM_PYTHON is not set: the Python plant's tests need a Python with the cosim package and numpy. \
             Create one with\n  python3 -m venv target/python-venv && target/python-venv/bin/pip install ./python\n\
             and run the tests with COSIM_PYTHON=$PWD/target/python-venv/bin/python (as .ci/run does), \
             or set COSIM_SKIP_PYTHON_PLANT=1 to skip them"
        ),
    }
}

/// `examples/python_plant` of this repository.
fn plant_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .join("examples/python_plant")
}

/// The size of the study, after [`SINGLE_JOINT_PID`].
const STUDY: &[&str] = &[
    "--duration",
    "0.5",
    "--population",
    "8",
    "--iterations",
    "2",
    "--quiet",
];

#[test]
fn the_python_plant_runs_a_study_and_matches_the_built_in_arm() {
    let Some(python) = python() else { return };
    python_matches_rapier(&python, "python-plant", &[]);
}

#[test]
fn the_python_plant_takes_the_episodes_gravity_as_the_built_in_arm_does() {
    let Some(python) = python() else { return };
    // Gravity across the rod's axis: it swings as a pendulum, in both plants alike.
    let with = python_matches_rapier(&python, "python-gravity", &["--gravity", "0,-9.81,0"]);
    let without = inproc_rapier(&[], "rust-no-gravity");
    let itae = |e: &serde_json::Value| e["objectives"]["itae"].as_f64().unwrap();
    let differ = with
        .iter()
        .zip(&without)
        .filter(|(a, b)| (itae(a) - itae(b)).abs() > 1e-3 * itae(b))
        .count();
    assert!(
        differ > with.len() / 2,
        "gravity changed only {differ} of {} evaluations",
        with.len()
    );
}

/// The built-in rapier plant's study (in-process) with `extra` flags; its evaluations.
fn inproc_rapier(extra: &[&str], name: &str) -> Vec<serde_json::Value> {
    let base = tempfile::tempdir().unwrap();
    let out = base.path().join(name);
    let mut args = vec![
        "run",
        "--transport",
        "inproc",
        "--plant-engine",
        "rapier",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(SINGLE_JOINT_PID);
    args.extend_from_slice(STUDY);
    args.extend_from_slice(extra);
    let done = run_with_deadline(cosim(base.path(), &args), Duration::from_secs(120));
    assert!(done.output.status.success(), "{}", done.stderr());
    let (evals, _, _) = deterministic_part(&out);
    evals.as_array().unwrap().clone()
}

/// The study with `extra` flags on the Python plant (2 workers over shm) and on the
/// built-in rapier plant: every evaluation's ITAE agrees to rounding; the Python plant's
/// evaluations.
fn python_matches_rapier(python: &str, name: &str, extra: &[&str]) -> Vec<serde_json::Value> {
    let base = tempfile::tempdir().unwrap();
    let id = run_id(name);
    // Shell syntax in --plant-cmd: a `cd` first, as the example's README shows.
    let line = format!("cd '{}' && exec '{python}' plant.py", plant_dir().display());
    let out = base.path().join("python");
    let mut args = vec![
        "run",
        "--plant-cmd",
        &line,
        "--workers",
        "2",
        "--lanes",
        "4",
        "--run-id",
        &id,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(SINGLE_JOINT_PID);
    args.extend_from_slice(STUDY);
    args.extend_from_slice(extra);
    let done = run_with_deadline(cosim(base.path(), &args), Duration::from_secs(300));
    assert!(
        done.output.status.success(),
        "the Python plant's study failed:\n{}",
        done.stderr()
    );
    assert_no_leftovers(&id);
    assert_no_processes(&id);

    // Same integrator (semi-implicit Euler, implicit damping, gravity at the step's
    // start) and the same arm: every evaluation's ITAE agrees with rapier's to rounding.
    let (py, _, _) = deterministic_part(&out);
    let rs = inproc_rapier(extra, "rust");
    let py = py.as_array().unwrap();
    assert_eq!(py.len(), 24);
    assert_eq!(py.len(), rs.len());
    let mut worst = 0.0f64;
    for (i, (p, r)) in py.iter().zip(&rs).enumerate() {
        let (a, b) = (
            p["objectives"]["itae"].as_f64().unwrap(),
            r["objectives"]["itae"].as_f64().unwrap(),
        );
        assert!(a.is_finite() && a > 0.0, "evaluation {i}: ITAE {a}");
        assert!(
            (a - b).abs() <= 1e-6 * b.abs(),
            "evaluation {i}: the Python plant gave ITAE {a}, the built-in arm {b}"
        );
        worst = worst.max((a - b).abs() / b.abs());
    }
    eprintln!("{name}: the Python plant's ITAE against rapier's: {worst:e} relative at most");
    py.clone()
}

#[test]
fn the_python_plant_stops_on_sigterm_and_leaves_no_node_behind() {
    let Some(python) = python() else { return };
    let id = run_id("python-sigterm");
    let mut child = std::process::Command::new(&python)
        .arg(plant_dir().join("plant.py"))
        .env("COSIM_RUN", &id)
        .env("COSIM_WORKER", "0")
        .env("IOX2_LOG_LEVEL", "Error")
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("start the Python plant");
    // Its node and services exist once it serves.
    let ns = cosim_bus::RunNamespace::new(&id).unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while cosim_bus::shm::leftover_files(&ns).len() < 8 {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
            panic!("the Python plant exited ({status}) before serving:\n{err}");
        }
        assert!(Instant::now() < deadline, "the Python plant never served");
        std::thread::sleep(Duration::from_millis(20));
    }
    // SAFETY: kill(2) on the child we started.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGTERM);
    }
    let deadline = Instant::now() + Duration::from_secs(20);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(
            Instant::now() < deadline,
            "the Python plant ignored SIGTERM"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success(), "exit after SIGTERM: {status}");
    // No node of the plant is left, dead or alive (a dead one is what SIGTERM's default
    // action leaves behind).
    assert_eq!(
        cosim_bus::shm::peer_state(&ns, "cosim-plant-w0"),
        cosim_bus::shm::PeerState::Absent
    );
    // What remains is iceoryx2's per-run management segment, which any process leaves and
    // the coordinator removes at the end of a run (as here).
    cosim_bus::shm::cleanup_run(&ns);
    assert_no_leftovers(&id);
}
