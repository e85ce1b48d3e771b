//! `cosim fuzzy export` on a real run's `result.json`: the run's best (or a front point)
//! decoded with the run's fuzzy layout, and clear refusals of what it cannot export.
#![allow(clippy::unwrap_used)] // a test that cannot unwrap has failed, with its message

use cosim_tests::*;
use std::time::Duration;

#[test]
fn fuzzy_export_reads_a_runs_result_json() {
    let dir = tempfile::tempdir().unwrap();
    let run = [
        "run",
        "--transport",
        "inproc",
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
        "0.2",
        "--population",
        "8",
        "--iterations",
        "2",
        "--quiet",
    ];
    let done = run_with_deadline(cosim(dir.path(), &run), Duration::from_secs(120));
    assert!(done.output.status.success(), "{}", done.stderr());
    let result = dir.path().join("out/result.json");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&result).unwrap()).unwrap();
    let best: Vec<f64> = serde_json::from_value(v["best"]["params"].clone()).unwrap();
    let front = v["front"].as_array().unwrap();
    assert!(front.len() >= 2, "front of {} point(s)", front.len());

    // The best: the shared scale factors lead the vector (config.study.fuzzy.groups has
    // scales), so the printed ke..kud are its first five values.
    let path = result.to_str().unwrap();
    let done = run_with_deadline(
        cosim(dir.path(), &["fuzzy", "export", "--params", path]),
        Duration::from_secs(30),
    );
    assert!(done.output.status.success(), "{}", done.stderr());
    let text = done.stdout();
    let scales: Vec<String> = best[..5].iter().map(|x| format!("{x:.4}")).collect();
    assert!(
        text.contains(&format!("  0: {}\n", scales.join(" "))),
        "the printed scale factors are not the best's:\n{text}"
    );
    assert!(text.contains("Rules dKp/dKi/dKd"), "{text}");
    let fis = dir.path().join("out/result.fis.toml");
    assert!(fis.exists(), "no {}", fis.display());

    // A front point, by index: its own scale factors, its own file.
    let last = front.len() - 1;
    let n = last.to_string();
    let done = run_with_deadline(
        cosim(
            dir.path(),
            &["fuzzy", "export", "--params", path, "--front", &n],
        ),
        Duration::from_secs(30),
    );
    assert!(done.output.status.success(), "{}", done.stderr());
    let point: Vec<f64> = serde_json::from_value(front[last]["params"].clone()).unwrap();
    let scales: Vec<String> = point[..5].iter().map(|x| format!("{x:.4}")).collect();
    assert!(
        done.stdout()
            .contains(&format!("  0: {}\n", scales.join(" "))),
        "{}",
        done.stdout()
    );
    assert!(dir
        .path()
        .join(format!("out/result.front{last}.fis.toml"))
        .exists());

    // A front point that does not exist is refused in words.
    let done = run_with_deadline(
        cosim(
            dir.path(),
            &["fuzzy", "export", "--params", path, "--front", "9999"],
        ),
        Duration::from_secs(30),
    );
    assert!(!done.output.status.success());
    assert!(
        done.stderr()
            .contains(&format!("front has {} point(s)", front.len())),
        "{}",
        done.stderr()
    );
}

#[test]
fn fuzzy_export_refuses_a_plain_pid_run_in_words() {
    let dir = tempfile::tempdir().unwrap();
    let run = [
        "run",
        "--transport",
        "inproc",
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
        "--duration",
        "0.2",
        "--population",
        "4",
        "--iterations",
        "1",
        "--quiet",
    ];
    let done = run_with_deadline(cosim(dir.path(), &run), Duration::from_secs(120));
    assert!(done.output.status.success(), "{}", done.stderr());
    let result = dir.path().join("out/result.json");
    let done = run_with_deadline(
        cosim(
            dir.path(),
            &["fuzzy", "export", "--params", result.to_str().unwrap()],
        ),
        Duration::from_secs(30),
    );
    assert!(!done.output.status.success());
    let err = done.stderr();
    assert!(
        err.contains("`pid` controller") && err.contains("--controller fuzzy-pid"),
        "{err}"
    );
    assert!(!err.contains("Error {"), "Debug text in: {err}");
}
