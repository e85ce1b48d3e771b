//! The `cosim` command line rejects bad input with messages that say what to do, and
//! prints its defaults. (Also: its presence makes `cargo test` build the `cosim` binary
//! that the end-to-end tests in `cosim-tests` start.)

use std::process::Command;

fn cosim(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(args)
        .output()
        .expect("run cosim")
}

#[test]
fn config_prints_every_default_as_toml_that_loads_back() {
    let out = cosim(&["config"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for key in [
        "seed",
        "[study]",
        "[swarm]",
        "[ensemble]",
        "transport",
        "lanes",
    ] {
        assert!(text.contains(key), "missing {key} in:\n{text}");
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.toml");
    std::fs::write(&path, text.as_bytes()).unwrap();
    let again = cosim(&["config", "--config", path.to_str().unwrap()]);
    assert_eq!(String::from_utf8_lossy(&again.stdout), text);
}

#[test]
fn bad_flags_and_files_are_refused_with_the_field_named() {
    let out = cosim(&["config", "--lanes", "0"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--lanes") && err.contains("1..=256"), "{err}");

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, "[swarm]\npopulation = 1\n").unwrap();
    let out = cosim(&["run", "--config", path.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("population") && err.contains("bad.toml"),
        "{err}"
    );

    let out = cosim(&["run", "--config", "/nonexistent/cosim.toml"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/cosim.toml"));

    let out = cosim(&["run", "--transport", "inproc", "--plant-cmd", "x"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("needs --transport shm"));
}

#[test]
fn presets_print_and_an_unknown_one_lists_them() {
    for (name, arm) in [
        ("quick", "paper-6dof"),
        ("paper", "paper-6dof"),
        ("single-joint", "single-joint"),
    ] {
        let out = cosim(&["config", "--preset", name]);
        assert!(out.status.success(), "{name}");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            text.contains(&format!("arm = \"{arm}\"")),
            "{name}:\n{text}"
        );
        assert!(
            text.contains("[study.bounds]"),
            "{name}: bounds not printed"
        );
    }
    let paper =
        String::from_utf8_lossy(&cosim(&["config", "--preset", "paper"]).stdout).into_owned();
    for line in [
        "population = 200",
        "iterations = 100",
        "duration = 10.0",
        "dt = 0.001",
    ] {
        assert!(paper.contains(line), "paper preset lacks {line}:\n{paper}");
    }
    let out = cosim(&["run", "--preset", "fast"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no preset `fast`") && err.contains("quick") && err.contains("single-joint"),
        "{err}"
    );
}

#[test]
fn a_config_file_layers_on_the_preset_and_flags_override_both() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.toml");
    std::fs::write(&path, "[swarm]\niterations = 7\npopulation = 60\n").unwrap();
    let out = cosim(&[
        "config",
        "--preset",
        "paper",
        "--config",
        path.to_str().unwrap(),
        "--population",
        "70",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    // iterations from the file, population from the flag, duration from the preset.
    for line in ["iterations = 7", "population = 70", "duration = 10.0"] {
        assert!(text.contains(line), "missing {line}:\n{text}");
    }
}

#[test]
fn eval_of_a_result_file_finds_the_objectives_of_its_best() {
    // A tiny fuzzy-PID study of the 6-DOF arm (in-process), then `eval --params-file
    // result.json`: the run's own study, so the same objectives as its `best`.
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    let run = cosim(&[
        "run",
        "--preset",
        "quick",
        "--transport",
        "inproc",
        "--duration",
        "0.2",
        "--population",
        "12",
        "--iterations",
        "1",
        "--quiet",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let result = out_dir.join("result.json");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&result).unwrap()).unwrap();
    let eval = cosim(&["eval", "--params-file", result.to_str().unwrap()]);
    assert!(
        eval.status.success(),
        "{}",
        String::from_utf8_lossy(&eval.stderr)
    );
    let got: serde_json::Value = serde_json::from_slice(&eval.stdout).unwrap();
    assert_eq!(got["objectives"], v["best"]["objectives"]);
    assert_eq!(got["params"], v["best"]["params"]);
    // A result file brings its own study: a preset on top is refused in words.
    let clash = cosim(&[
        "eval",
        "--params-file",
        result.to_str().unwrap(),
        "--preset",
        "paper",
    ]);
    assert!(!clash.status.success());
    assert!(String::from_utf8_lossy(&clash.stderr).contains("its own study"));
}

#[test]
fn bench_study_prints_one_json_object_with_the_figures() {
    let out = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args([
            "bench",
            "study",
            "--duration",
            "0.05",
            "--particles",
            "2",
            "--workers",
            "1",
            "--lanes",
            "2",
            "--rounds",
            "1",
            "--json",
        ])
        .env("IOX2_LOG_LEVEL", "Error")
        .output()
        .expect("run cosim");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "ratio",
        "shm_evals_per_s",
        "inproc_evals_per_s",
        "paper_preset_minutes",
    ] {
        let x = v[key].as_f64().unwrap_or_else(|| panic!("no {key} in {v}"));
        assert!(x.is_finite() && x > 0.0, "{key} = {x}");
    }
    assert_eq!(v["identical"], true);
    assert_eq!(v["steps"], 50);
    assert_eq!(v["controller"], "fuzzy-pid");
    // The paper preset: population 200 x (1 + 100 iterations).
    assert_eq!(v["paper_preset_evaluations"], 20200);
    let bad = cosim(&["bench", "study", "--preset", "fast"]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("paper"));
}

#[test]
fn a_users_own_arm_runs_in_a_study_and_every_plant_gets_it_by_content() {
    // The paper arm written out as a URDF file: a model the coordinator reads and sends to
    // each plant process. The same study in-process (the coordinator's own copy) gives the
    // same evaluations bit for bit, so the plants simulated exactly that arm.
    let dir = tempfile::tempdir().unwrap();
    let urdf = dir.path().join("my_arm.urdf");
    std::fs::write(
        &urdf,
        cosim_model::urdf::to_urdf_string(&cosim_model::model::ArmModel::paper_6dof()),
    )
    .unwrap();
    let run = |transport: &str| {
        let out_dir = dir.path().join(transport);
        let out = cosim(&[
            "run",
            "--model",
            urdf.to_str().unwrap(),
            "--tip",
            "tool0",
            "--controller",
            "pid",
            "--reference",
            "cartesian",
            "--duration",
            "0.2",
            "--population",
            "4",
            "--iterations",
            "1",
            "--transport",
            transport,
            "--quiet",
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{transport}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out_dir.join("result.json")).unwrap())
                .unwrap();
        assert!(v["config"]["study"]["model"]
            .as_str()
            .unwrap()
            .ends_with("my_arm.urdf"));
        v["evaluations"].clone()
    };
    assert_eq!(run("shm"), run("inproc"));
    // A model without what a simulation needs is refused before anything starts.
    let bare = dir.path().join("bare.urdf");
    std::fs::copy(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../plant/tests/data/industrial_6r.urdf"
        ),
        &bare,
    )
    .unwrap();
    let out = cosim(&["run", "--model", bare.to_str().unwrap(), "--tip", "tool0"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("study.model") && err.contains("<inertial>"),
        "{err}"
    );
}
