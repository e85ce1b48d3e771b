//! The default quintic reference fits every built-in arm: `cosim run --preset
//! single-joint --arm ARM` and `cosim bench ensemble --arm ARM` run on each (the move of
//! each joint derived from its range), while an amplitude given in a config file that
//! leaves a joint's range is refused, naming the joint, its range and the move.

mod common;

use cosim_model::model::BuiltinArm;
use cosim_optimizer::coordinator::RunResult;

#[test]
fn the_single_joint_preset_runs_on_every_built_in_arm() {
    let dir = tempfile::tempdir().expect("tempdir");
    for &arm in BuiltinArm::all() {
        let out = dir.path().join(arm.name());
        let out_s = out.to_string_lossy().into_owned();
        common::cosim_ok(&[
            "run",
            "--preset",
            "single-joint",
            "--arm",
            arm.name(),
            "--population",
            "4",
            "--iterations",
            "1",
            "--duration",
            "0.2",
            "--transport",
            "inproc",
            "--out",
            &out_s,
            "-q",
        ]);
        let text = std::fs::read_to_string(out.join("result.json")).expect("result.json");
        let result = RunResult::from_json(&text).expect("a result");
        assert_eq!(result.evaluations.len(), 8, "{arm:?}");
        assert!(
            result.config.study.reference.amplitude.is_empty(),
            "{arm:?}: the preset gives no amplitude"
        );
        let report = std::fs::read_to_string(out.join("report.md")).expect("report.md");
        assert!(
            report.contains("rad (derived from the joint ranges)"),
            "{arm:?}: report.md does not say the move was derived:\n{report}"
        );
    }
}

#[test]
fn bench_ensemble_runs_on_every_built_in_arm_with_its_default_reference() {
    for &arm in BuiltinArm::all() {
        let out = common::cosim_ok(&[
            "bench",
            "ensemble",
            "--arm",
            arm.name(),
            "--duration",
            "0.05",
            "--particles",
            "2",
            "--workers",
            "1",
            "--lanes",
            "1",
            "--rounds",
            "1",
            "--json",
        ]);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
        assert!(v.is_object(), "{arm:?}: {v}");
    }
}

#[test]
fn an_amplitude_given_that_leaves_a_joint_range_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("c.toml");
    std::fs::write(
        &file,
        "[study.reference]\nkind = \"quintic\"\namplitude = [1.0]\n",
    )
    .expect("write");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(["config", "--preset", "single-joint", "--arm", "paper-6dof"])
        .arg("--config")
        .arg(&file)
        .output()
        .expect("run cosim");
    assert!(!out.status.success(), "an explicit 1 rad on joint 2 runs");
    let err = String::from_utf8_lossy(&out.stderr);
    for part in [
        "study.reference.amplitude[1]",
        "a move by 1 rad from 0",
        "[-160.0, 45.0] deg",
    ] {
        assert!(err.contains(part), "the error lacks `{part}`: {err}");
    }
}
