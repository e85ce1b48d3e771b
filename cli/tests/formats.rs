//! Files of the release before format versions still load, and files of a newer format
//! are refused in words: `cosim report`, `cosim eval --params-file`, `cosim run --resume`
//! and `cosim fuzzy export` on the fixtures in `tests/data/` (written by that release; see
//! `tests/data/v1-study.toml` for how).
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn cosim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(args)
        .env("IOX2_LOG_LEVEL", "Error")
        .output()
        .unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The previous release's result.json in a fresh directory, as `DIR/result.json`.
fn old_result_in(dir: &Path) -> PathBuf {
    let path = dir.join("result.json");
    std::fs::copy(data("result-v1.json"), &path).unwrap();
    path
}

/// The same file with `"format": 99` (a newer release's).
fn newer_result_in(dir: &Path) -> PathBuf {
    let mut v = json(&data("result-v1.json"));
    v["format"] = 99.into();
    let path = dir.join("result.json");
    std::fs::write(&path, serde_json::to_string(&v).unwrap()).unwrap();
    path
}

/// `got`'s measures that `want` (a file of the previous release) has are equal.
fn assert_same_measures(got: &serde_json::Value, want: &serde_json::Value) {
    let want = want.as_object().unwrap();
    assert_eq!(want.len(), 4, "the previous release measured four");
    for (name, value) in want {
        assert_eq!(&got[name], value, "{name}");
    }
}

/// A point or evaluation record of this build against the previous release's: the same
/// fields, the same measures where the old one has them, and feasible (it had no
/// constraints).
fn assert_same_point(got: &serde_json::Value, want: &serde_json::Value) {
    for (key, value) in want.as_object().unwrap() {
        if key == "objectives" {
            assert_same_measures(&got[key], value);
        } else {
            assert_eq!(&got[key], value, "{key}");
        }
    }
    assert_eq!(got["violation"], 0.0);
}

fn refused_as_newer(out: &Output, what: &str) {
    assert!(!out.status.success(), "{what}: a newer format was accepted");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("has format 99") && err.contains("reads formats 1 to 3"),
        "{what}: {err}"
    );
}

#[test]
fn the_fixture_is_a_file_of_the_previous_release() {
    let v = json(&data("result-v1.json"));
    assert!(v.get("format").is_none());
    assert_eq!(v["config"]["study"]["objectives"], "itae-effort");
    let run = json(&data("checkpoint-v1/run.json"));
    assert_eq!(run["format"], 1);
    assert_eq!(run["config"]["study"]["objectives"], "itae-effort");
}

#[test]
fn report_rebuilds_the_previous_release_s_result() {
    let dir = tempfile::tempdir().unwrap();
    old_result_in(dir.path());
    // No trace files: every point is replayed, and must reproduce the file's objectives
    // bit for bit (the report checks).
    common::cosim_ok(&["report", s(dir.path())]);
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(
        md.contains("| objectives minimised | itae, effort |"),
        "{md}"
    );
    assert!(md.contains("**C** (least effort)"), "{md}");
    let newer = tempfile::tempdir().unwrap();
    newer_result_in(newer.path());
    refused_as_newer(&cosim(&["report", s(newer.path())]), "report");
}

#[test]
fn eval_takes_the_previous_release_s_result_as_params_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = old_result_in(dir.path());
    let out = common::cosim_ok(&["eval", "--params-file", s(&path)]);
    let got: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let v = json(&path);
    // The previous release measured four of the measures: the same four, bit for bit.
    assert_same_measures(&got["objectives"], &v["best"]["objectives"]);
    assert_eq!(got["params"], v["best"]["params"]);
    assert_eq!(got["minimised"], serde_json::json!(["itae", "effort"]));
    let newer = tempfile::tempdir().unwrap();
    let path = newer_result_in(newer.path());
    refused_as_newer(&cosim(&["eval", "--params-file", s(&path)]), "eval");
}

#[test]
fn fuzzy_export_reads_the_previous_release_s_result() {
    let dir = tempfile::tempdir().unwrap();
    let path = old_result_in(dir.path());
    let fis = dir.path().join("best.fis.toml");
    common::cosim_ok(&["fuzzy", "export", "--params", s(&path), "--out", s(&fis)]);
    assert!(fis.is_file());
    common::cosim_ok(&["fuzzy", "export", "--params", s(&path), "--front", "1"]);
    let newer = tempfile::tempdir().unwrap();
    let path = newer_result_in(newer.path());
    refused_as_newer(
        &cosim(&["fuzzy", "export", "--params", s(&path)]),
        "fuzzy export",
    );
}

#[test]
fn resume_continues_the_previous_release_s_checkpoint_to_its_result() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    std::fs::create_dir_all(run.join("checkpoint")).unwrap();
    for f in std::fs::read_dir(data("checkpoint-v1")).unwrap() {
        let f = f.unwrap().path();
        std::fs::copy(&f, run.join("checkpoint").join(f.file_name().unwrap())).unwrap();
    }
    common::cosim_ok(&["run", "--resume", s(&run), "-q"]);
    // The uninterrupted run of the previous release, bit for bit.
    let (got, want) = (
        json(&run.join("result.json")),
        json(&data("result-v1.json")),
    );
    // Every record of the old file, with what it measured, bit for bit; this build adds
    // the later measures (null in the records the checkpoint held) and the violations.
    assert_same_point(&got["best"], &want["best"]);
    for key in ["front", "evaluations"] {
        let (g, w) = (got[key].as_array().unwrap(), want[key].as_array().unwrap());
        assert_eq!(g.len(), w.len(), "{key}");
        for (g, w) in g.iter().zip(w) {
            assert_same_point(g, w);
        }
    }
    assert_eq!(got["mechanisms"], want["mechanisms"]);
    assert_eq!(got["format"], 3);
    assert_eq!(
        got["config"]["study"]["objectives"],
        serde_json::json!(["itae", "effort"])
    );
    assert!(!run.join("checkpoint").exists());

    // A checkpoint of a newer format is refused, saying what this build reads.
    let newer = dir.path().join("newer");
    std::fs::create_dir_all(newer.join("checkpoint")).unwrap();
    let mut record = json(&data("checkpoint-v1/run.json"));
    record["format"] = 99.into();
    std::fs::write(
        newer.join("checkpoint/run.json"),
        serde_json::to_string(&record).unwrap(),
    )
    .unwrap();
    refused_as_newer(&cosim(&["run", "--resume", s(&newer), "-q"]), "resume");
}

#[test]
fn what_this_build_writes_says_its_format() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    common::cosim_ok(&[
        "run",
        "--config",
        s(&data("v1-study.toml")),
        "--iterations",
        "0",
        "--out",
        s(&out),
        "-q",
    ]);
    let v = json(&out.join("result.json"));
    assert_eq!(v["format"], 3);
    assert_eq!(
        v["config"]["study"]["objectives"],
        serde_json::json!(["itae", "effort"])
    );
}
