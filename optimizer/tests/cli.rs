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
    assert!(String::from_utf8_lossy(&out.stderr).contains("ensemble.lanes"));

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
