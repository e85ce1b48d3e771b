//! Each swarm is itself at the quick and paper presets (tuned readings, shrunk episodes):
//! DZIA-PSO's evaluations differ from PSO's for the same seed, its dead zone acts, and
//! DP-DZIA-PSO's population and Eq. 25-26 factors move; `result.json` and the report say
//! how often. Under the paper's readings the strategies that are not in the paper are off.

mod common;

/// Runs `cosim run` in-process with `args` and returns `result.json`.
fn run(dir: &std::path::Path, name: &str, args: &[&str]) -> serde_json::Value {
    let out_dir = dir.join(name);
    let out_arg = out_dir.to_string_lossy().into_owned();
    let mut all = vec!["run", "--transport", "inproc", "--quiet", "--out", &out_arg];
    all.extend_from_slice(args);
    common::cosim_ok(&all);
    let text = std::fs::read_to_string(out_dir.join("result.json")).expect("result.json");
    let report = std::fs::read_to_string(out_dir.join("report.md")).expect("report.md");
    assert!(
        report.contains("## What the swarm did"),
        "{name}: no mechanisms section"
    );
    serde_json::from_str(&text).expect("result.json parses")
}

fn objectives(v: &serde_json::Value) -> Vec<serde_json::Value> {
    v["evaluations"]
        .as_array()
        .expect("evaluations")
        .iter()
        .map(|e| e["objectives"].clone())
        .collect()
}

fn spread(m: &serde_json::Value, key: &str) -> f64 {
    match m[key].as_array() {
        Some(r) if r.len() == 2 => r[1].as_f64().unwrap_or(0.0) - r[0].as_f64().unwrap_or(0.0),
        _ => 0.0,
    }
}

fn each_acts(preset: &str, shrink: &[&str]) {
    let dir = tempfile::tempdir().expect("tempdir");
    let with = |alg: &str| {
        let mut args = vec!["--preset", preset, "--algorithm", alg];
        args.extend_from_slice(shrink);
        run(dir.path(), alg, &args)
    };
    let (pso, dz, dp) = (with("pso"), with("dzia-pso"), with("dp-dzia-pso"));
    let (mp, mz, md) = (&pso["mechanisms"], &dz["mechanisms"], &dp["mechanisms"]);
    assert_eq!(mp["dead_zone_resets"], 0, "{preset}: {mp}");
    assert!(
        mz["dead_zone_resets"].as_u64().unwrap_or(0) > 0,
        "{preset}: DZIA-PSO's dead zone never acted: {mz}"
    );
    assert_ne!(
        objectives(&pso),
        objectives(&dz),
        "{preset}: DZIA-PSO ran as PSO"
    );
    assert!(
        md["population_changes"].as_u64().unwrap_or(0) > 0,
        "{preset}: DP-DZIA-PSO's population never changed: {md}"
    );
    for key in ["inertia", "c1", "c2"] {
        assert!(
            spread(md, key) > 0.0,
            "{preset}: DP-DZIA-PSO's {key} is constant: {md}"
        );
        assert_eq!(spread(mp, key), 0.0, "{preset}: PSO's {key} varies: {mp}");
    }
}

#[test]
fn each_mechanism_acts_at_the_quick_preset() {
    each_acts("quick", &["--duration", "0.1"]);
}

#[test]
fn each_mechanism_acts_at_the_paper_preset() {
    // Table 5's population of 200; 30 iterations and 20-step episodes keep it short.
    each_acts("paper", &["--duration", "0.02", "--iterations", "30"]);
}

#[test]
fn paper_readings_turn_the_other_strategies_off() {
    let dir = tempfile::tempdir().expect("tempdir");
    let v = run(
        dir.path(),
        "paper",
        &[
            "--preset",
            "quick",
            "--duration",
            "0.1",
            "--readings",
            "paper",
            "--iterations",
            "8",
        ],
    );
    assert_eq!(v["config"]["swarm"]["readings"], "paper");
    let m = &v["mechanisms"];
    assert_eq!(m["archive_mutations"], 0, "{m}");
    // Eq. 26 as printed has no floor: some factor falls below the tuned floor of 1.5.
    let lo = m["c1"][0].as_f64().unwrap_or(f64::NAN);
    assert!(lo < 1.5, "{m}");
}
