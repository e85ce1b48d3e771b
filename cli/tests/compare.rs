//! `cosim compare` runs the three swarms on one study with the same seeds and budget,
//! keeps every run, and resumes: run again (all runs kept, or one of them lost, as after
//! a kill) it writes the same comparison byte for byte.

mod common;

/// The hypervolume of a run's `front.csv` as `docs/comparing.md` defines it: its feasible
/// points (violation 0) in ITAE and effort, mapped by compare.json's `ideal` (to 0) and
/// `nadir` (to 1), against the reference point (1.1, 1.1).
fn hypervolume_from_csv(csv: &str, compare: &serde_json::Value) -> f64 {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let (itae, effort, violation) = (col("itae"), col("effort"), col("violation"));
    let scale = |key: &str, k: usize| compare[key][k].as_f64().expect(key);
    let points: Vec<[f64; 2]> = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|f| f[violation].parse::<f64>() == Ok(0.0))
        .map(|f| {
            let at = |k: usize, c: usize| {
                let value: f64 = f[c].parse().expect("a number");
                (value - scale("ideal", k)) / (scale("nadir", k) - scale("ideal", k))
            };
            [at(0, itae), at(1, effort)]
        })
        .collect();
    cosim_swarm::metrics::hypervolume_2d(&points, [1.1, 1.1])
}

#[test]
fn compare_resumes_with_identical_results() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("cmp");
    let out_s = out.to_string_lossy().into_owned();
    let args = [
        "compare",
        "--preset",
        "quick",
        "--duration",
        "0.05",
        "--seeds",
        "1..2",
        "--evals",
        "60",
        "--transport",
        "inproc",
        "--quiet",
        "--out",
        &out_s,
    ];
    let first = common::cosim_ok(&args);
    let json = std::fs::read_to_string(out.join("compare.json")).expect("compare.json");
    let v: serde_json::Value = serde_json::from_str(&json).expect("parses");
    assert_eq!(v["runs"].as_array().map(Vec::len), Some(6));
    for r in v["runs"].as_array().expect("runs") {
        assert_eq!(
            r["evaluations"], 60,
            "every run spends the same budget: {r}"
        );
        let hv = r["hypervolume"].as_f64().expect("hypervolume");
        assert!(hv >= 0.0 && hv.is_finite(), "{hv}");
        if r["feasible"] == false {
            assert_eq!(hv, 0.0, "a run without a feasible point scores 0: {r}");
        }
    }
    assert_eq!(v["tests"].as_array().map(Vec::len), Some(3));
    for t in v["tests"].as_array().expect("tests") {
        let a12 = t["a12"].as_f64().expect("a12");
        assert!((0.0..=1.0).contains(&a12), "{t}");
    }
    // The normalisation is the study's: ITAE from 0, effort from the reference's
    // inverse-dynamics effort; the ITAE nadir the reference followed as late as the tool
    // limit allows, the effort nadir the baseline controller's.
    let n = &v["normalisation"];
    assert_eq!(v["ideal"][0], 0.0);
    assert_eq!(v["ideal"][1], n["inverse_dynamics_effort"]);
    assert!(n["baseline"]["error"].is_null(), "{n}");
    for k in 0..2 {
        let source = n["nadir_source"][k].as_str().expect("source");
        if source.starts_with("the reference followed") {
            assert_eq!(k, 0, "only ITAE: {n}");
            assert_eq!(v["nadir"][k], n["lag"]["itae"], "{n}");
        } else if source == "the baseline controller" {
            assert_eq!(v["nadir"][k], n["baseline"]["objectives"][k], "{n}");
        } else {
            // The documented fallback: twice the ideal, or 1 for an ideal of 0.
            assert!(source.contains("fallback"), "{n}");
            let ideal = v["ideal"][k].as_f64().expect("ideal");
            let want = if ideal != 0.0 { 2.0 * ideal } else { 1.0 };
            assert_eq!(v["nadir"][k].as_f64(), Some(want), "{n}");
        }
        assert!(v["nadir"][k].as_f64() > v["ideal"][k].as_f64(), "{n}");
    }
    assert!(v["pso"].as_str().expect("pso").starts_with("canonical"));
    for a in v["algorithms"].as_array().expect("algorithms") {
        assert_eq!(
            a["median_run"]["points"].as_array().map(Vec::len),
            Some(3),
            "{a}"
        );
    }
    let verdict = String::from_utf8_lossy(&first.stdout).into_owned();
    assert!(verdict.contains("The paper's claim"), "{verdict}");
    for f in [
        "compare.md",
        "compare_fronts.png",
        "compare_median_fronts.png",
        "compare_hypervolume.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    // Every run keeps its front as a table beside its result.json: one row per point.
    for r in v["runs"].as_array().expect("runs") {
        let dir = format!(
            "{}-seed{}",
            r["algorithm"].as_str().expect("algorithm"),
            r["seed"]
        );
        let csv = std::fs::read_to_string(out.join(&dir).join("front.csv")).expect("front.csv");
        assert_eq!(
            csv.lines().count(),
            1 + r["front_points"].as_u64().expect("front_points") as usize,
            "{dir}"
        );
        // ... from which, with compare.json's scale, anyone recomputes the run's value.
        assert_eq!(
            hypervolume_from_csv(&csv, &v),
            r["hypervolume"].as_f64().expect("hypervolume"),
            "{dir}"
        );
    }
    // Run again: nothing is re-run, and the numbers are the same.
    common::cosim_ok(&args);
    let again = std::fs::read_to_string(out.join("compare.json")).expect("compare.json");
    let strip = |s: &str| {
        let mut v: serde_json::Value = serde_json::from_str(s).expect("parses");
        for r in v["runs"].as_array_mut().expect("runs") {
            r["seconds"] = serde_json::Value::Null; // 0 when read back
        }
        v
    };
    assert_eq!(strip(&json), strip(&again));
    // Lose one run (a kill before it was written): it is run again, identically.
    std::fs::remove_dir_all(out.join("dzia-pso-seed2")).expect("remove");
    common::cosim_ok(&args);
    let resumed = std::fs::read_to_string(out.join("compare.json")).expect("compare.json");
    assert_eq!(strip(&json), strip(&resumed));
    // One more seed: every earlier run keeps its hypervolume (the scale is the study's).
    let mut more = args.to_vec();
    let at = more.iter().position(|a| *a == "1..2").expect("seeds");
    more[at] = "1..3";
    common::cosim_ok(&more);
    let bigger: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("compare.json")).expect("compare.json"),
    )
    .expect("parses");
    let before = strip(&json);
    for r in before["runs"].as_array().expect("runs") {
        let same = bigger["runs"]
            .as_array()
            .expect("runs")
            .iter()
            .find(|s| s["algorithm"] == r["algorithm"] && s["seed"] == r["seed"])
            .expect("the run is still there");
        assert_eq!(same["hypervolume"], r["hypervolume"], "{r}");
    }
    assert_eq!(bigger["ideal"], before["ideal"]);
    assert_eq!(bigger["nadir"], before["nadir"]);
}

#[test]
fn compare_refuses_bad_seeds_and_one_objective_in_words() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(["compare", "--seeds", "5..1"])
        .output()
        .expect("run cosim");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--seeds: expected A..B"), "{err}");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(["compare", "--objectives", "itae", "--evals", "4"])
        .output()
        .expect("run cosim");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("needs two objectives"));
}
