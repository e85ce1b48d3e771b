//! Studies with constraints, end to end: real `cosim` processes over shared memory and in
//! process. The front holds feasible controllers only, the results are bit-identical over
//! transports and batching, A, B and C stay within the tool-deviation limit in their trace
//! files, and a study whose constraint no controller can meet finishes and says so.
#![allow(clippy::unwrap_used)] // a test that cannot unwrap has failed, with its message

use cosim_tests::*;
use std::path::Path;
use std::time::Duration;

/// A two-objective fuzzy-PID study of the single joint, small: 16 particles x 4 iterations
/// (on the single-joint preset, which sets no constraints: the config files add them).
const STUDY: &[&str] = &[
    "--preset",
    "single-joint",
    "--arm",
    "single-joint",
    "--controller",
    "fuzzy-pid",
    "--reference",
    "quintic",
    "--objectives",
    "itae,effort",
    "--algorithm",
    "dp-dzia-pso",
    "--duration",
    "0.5",
    "--population",
    "16",
    "--iterations",
    "4",
    "--quiet",
];

fn read(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("result.json")).unwrap()).unwrap()
}

/// Runs `cosim run` with `args`, the config file `config` (if any) and output in `out`.
fn run(base: &Path, out: &Path, config: Option<&Path>, args: &[&str]) -> Finished {
    let out_s = out.to_string_lossy().into_owned();
    let mut all = vec!["run", "--out", &out_s];
    let config_s = config.map(|c| c.to_string_lossy().into_owned());
    if let Some(c) = &config_s {
        all.extend(["--config", c.as_str()]);
    }
    all.extend_from_slice(args);
    let done = run_with_deadline(cosim(base, &all), Duration::from_secs(240));
    assert!(done.output.status.success(), "{}", done.stderr());
    done
}

fn tool_deviation(v: &serde_json::Value) -> f64 {
    v["objectives"]["max_tool_deviation_mm"].as_f64().unwrap()
}

/// The largest `ee_dev` (mm) of a trace file: the tool's distance from the reference
/// path's, by forward kinematics of the recorded joint angles.
fn trace_deviation(path: &Path) -> f64 {
    let mut r = csv::Reader::from_path(path).unwrap();
    let col = r
        .headers()
        .unwrap()
        .iter()
        .position(|h| h == "ee_dev")
        .unwrap();
    r.records()
        .map(|rec| rec.unwrap()[col].parse::<f64>().unwrap())
        .fold(0.0, f64::max)
}

#[test]
fn a_constrained_front_is_feasible_identical_over_transports_and_its_points_stay_within_the_limit()
{
    let base = tempfile::tempdir().unwrap();
    // Unconstrained first, to set a limit that about half the evaluations miss.
    let free = base.path().join("free");
    run(
        base.path(),
        &free,
        None,
        &[&["--transport", "inproc"], STUDY].concat(),
    );
    let mut devs: Vec<f64> = read(&free)["evaluations"]
        .as_array()
        .unwrap()
        .iter()
        .map(tool_deviation)
        .collect();
    devs.sort_by(f64::total_cmp);
    let limit = devs[devs.len() / 2];
    assert!(limit > 0.0, "the tool deviation is measured");
    let config = base.path().join("constrained.toml");
    std::fs::write(
        &config,
        format!("[study.constraints]\nmax_tool_deviation_mm = {limit}\n"),
    )
    .unwrap();

    let inproc = base.path().join("inproc");
    run(
        base.path(),
        &inproc,
        Some(&config),
        &[&["--transport", "inproc"], STUDY].concat(),
    );
    let reference = deterministic_part(&inproc);
    let result = read(&inproc);
    assert_eq!(result["feasible"], true);
    assert_eq!(result["format"], 3);
    let evals = reference.0.as_array().unwrap();
    let violations: Vec<f64> = evals
        .iter()
        .map(|e| e["violation"].as_f64().unwrap())
        .collect();
    assert!(
        violations.iter().any(|&v| v > 0.0) && violations.contains(&0.0),
        "the limit {limit} mm must split the evaluations to test anything"
    );
    for e in evals {
        // The violation is the normalised excess of the one constraint.
        let want = ((tool_deviation(e) - limit) / limit).max(0.0);
        assert_eq!(e["violation"].as_f64().unwrap(), want, "{e}");
    }
    let front = reference.2.as_array().unwrap();
    assert!(!front.is_empty());
    for p in front {
        assert_eq!(p["violation"], 0.0, "an infeasible point on the front: {p}");
        assert!(tool_deviation(p) <= limit, "{p}");
    }
    assert_eq!(reference.1["violation"], 0.0, "best is infeasible");
    // A, B and C, replayed into their trace files, stay within the limit.
    for letter in ["A", "B", "C"] {
        let d = trace_deviation(&inproc.join(format!("traces_{letter}.csv")));
        assert!(
            d <= limit,
            "point {letter}: its trace reaches {d} mm, over {limit} mm"
        );
    }
    let report = std::fs::read_to_string(inproc.join("report.md")).unwrap();
    assert!(report.contains("## Constraints"), "{report}");
    assert!(report.contains("meets every constraint"), "{report}");

    let config_s = config.to_string_lossy().into_owned();
    let args = [&["--config", config_s.as_str()], STUDY].concat();
    for (w, b) in [(1, 16), (2, 3)] {
        shm_run_matches(base.path(), "constrained", w, b, &args, &reference);
    }
}

#[test]
fn a_study_no_controller_can_meet_finishes_and_says_so() {
    let base = tempfile::tempdir().unwrap();
    let config = base.path().join("impossible.toml");
    std::fs::write(
        &config,
        "[study.constraints]\nmax_tool_deviation_mm = 1e-9\n",
    )
    .unwrap();
    let out = base.path().join("out");
    let id = run_id("impossible");
    let args = [
        "--preset",
        "single-joint",
        "--objectives",
        "itae,effort",
        "--population",
        "8",
        "--iterations",
        "2",
        "--run-id",
        &id,
    ];
    let done = run(base.path(), &out, Some(&config), &args);
    assert!(
        done.stdout().contains("no feasible controller"),
        "{}",
        done.stdout()
    );
    let result = read(&out);
    assert_eq!(result["feasible"], false);
    let front = result["front"].as_array().unwrap();
    assert!(!front.is_empty(), "the least-violating points are kept");
    let least = result["evaluations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["violation"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert!(least > 0.0);
    for p in front {
        assert_eq!(p["violation"].as_f64().unwrap(), least, "{p}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("**No feasible controller**"), "{report}");
    assert_no_leftovers(&id);
    assert_no_processes(&id);
}
