//! Issue 25: robust tuning. A study scored on plant variants (every perturbation on) gives
//! the same bits in-process and over shared memory on any number of workers and lanes;
//! its result names the variants; `cosim eval` reproduces a point's aggregate from its
//! per-variant scores and scores it on a held-out set; a plant that cannot apply variants
//! refuses the study in words.

use cosim_tests::*;
use std::time::Duration;

const ROBUST: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/robust.toml");

/// The six-joint PID study under gravity, short, on the variants of `data/robust.toml`.
const STUDY: &[&str] = &[
    "--config",
    ROBUST,
    "--preset",
    "single-joint",
    "--arm",
    "paper-6dof",
    "--reference",
    "ramp",
    "--gravity",
    "0,0,-9.81",
    "--duration",
    "0.3",
    "--population",
    "6",
    "--iterations",
    "1",
];

fn tempdir() -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix("cosim-robust-")
        .tempdir()
        .expect("tempdir")
}

fn json(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("read")).expect("json")
}

#[test]
fn a_robust_study_is_identical_over_transports_workers_and_lanes_and_eval_reproduces_it() {
    let base = tempdir();
    let inproc = base.path().join("inproc");
    let out = inproc.to_string_lossy().into_owned();
    let mut args = vec!["run", "--transport", "inproc", "--quiet", "--out", &out];
    args.extend_from_slice(STUDY);
    let done = run_with_deadline(cosim(base.path(), &args), Duration::from_secs(180));
    assert!(done.output.status.success(), "{}", done.stderr());
    let reference = deterministic_part(&inproc);
    let evaluations = reference.0.as_array().expect("evaluations").len();
    assert!(evaluations >= 12, "{evaluations} evaluations");
    // 3 variants per particle: 1 worker x 1 lane, 2 x 5 (a particle's variants split
    // over episodes and workers), 2 x 64.
    for (w, b) in [(1, 1), (2, 5), (2, 64)] {
        shm_run_matches(base.path(), "robust", w, b, STUDY, &reference);
    }
    // The result names its variants, drawn from the study's seed.
    let result = json(&inproc.join("result.json"));
    let variants = result["variants"].as_array().expect("variants");
    assert_eq!(variants.len(), 3);
    assert_eq!(result["config"]["study"]["robust"]["aggregate"], "cvar:0.5");
    for v in variants {
        let payload = v["payload_mass"].as_f64().unwrap();
        assert!((0.0..=2.0).contains(&payload), "{v}");
        assert!(v["delay"].as_u64().unwrap() <= 2, "{v}");
    }
    assert_ne!(variants[0], variants[1]);
    // `cosim eval` on the study's own variants: its aggregate is the best's objectives,
    // and each measure is the mean of the worst half (cvar:0.5 of 3: the worst 2) of
    // its per-variant values.
    let file = inproc.join("result.json");
    let file = file.to_string_lossy().into_owned();
    let eval = |extra: &[&str]| {
        let mut args = vec!["eval", "--params-file", &file, "--transport", "inproc"];
        args.extend_from_slice(extra);
        let done = run_with_deadline(cosim(base.path(), &args), Duration::from_secs(120));
        assert!(done.output.status.success(), "{}", done.stderr());
        serde_json::from_str::<serde_json::Value>(&done.stdout()).expect("eval json")
    };
    let own = eval(&[]);
    assert_eq!(own["objectives"], result["best"]["objectives"]);
    let per = own["per_variant"].as_array().expect("per_variant");
    assert_eq!(per.len(), 3);
    for name in ["itae", "effort", "max_tool_deviation_mm"] {
        let mut v: Vec<f64> = per
            .iter()
            .map(|p| p["objectives"][name].as_f64().unwrap())
            .collect();
        v.sort_by(|a, b| b.total_cmp(a));
        let cvar = (v[0] + v[1]) / 2.0;
        assert_eq!(own["objectives"][name].as_f64().unwrap(), cvar, "{name}");
        let range = &own["variants"]["measures"][name];
        assert_eq!(range["max"].as_f64().unwrap(), v[0], "{name}");
        assert_eq!(range["min"].as_f64().unwrap(), v[2], "{name}");
    }
    // The variants differ: the same controller scores otherwise on each.
    assert_ne!(per[0]["objectives"], per[1]["objectives"]);
    // A held-out set: another seed, another count, other scores.
    let held = eval(&["--variants-seed", "77", "--variants", "5"]);
    assert_eq!(held["per_variant"].as_array().map(Vec::len), Some(5));
    assert_eq!(held["variants"]["seed"], 77);
    assert_eq!(held["variants"]["count"], 5);
    assert_ne!(held["objectives"], own["objectives"]);
}

#[test]
fn a_plant_that_takes_no_variants_refuses_a_robust_study_in_words() {
    let dir = tempdir();
    let id = run_id("robust-refused");
    let plant = example("dc_motor_plant").to_string_lossy().into_owned();
    let args = [
        "run",
        "--run-id",
        &id,
        "--workers",
        "1",
        "--plant-cmd",
        &plant,
        "--config",
        ROBUST,
        "--preset",
        "single-joint",
        "--duration",
        "0.2",
        "--population",
        "4",
        "--iterations",
        "1",
    ];
    let done = run_with_deadline(cosim(dir.path(), &args), Duration::from_secs(60));
    assert!(!done.output.status.success(), "{}", done.stdout());
    let err = done.stderr();
    assert!(
        err.contains("the plant refused episode")
            && err.contains("it cannot apply the study's plant variants"),
        "{err}"
    );
    assert_no_processes(&id);
    assert_no_leftovers(&id);
}

#[test]
fn the_committed_comparison_of_nominal_and_robust_tuning_reproduces() {
    // docs/robust/: both runs' best controllers on the nominal plant and on the 100
    // held-out variants, as README.md tabulates them, recomputed bit for bit.
    let dir = tempdir();
    let docs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/robust");
    let perturbations = docs.join("robust.toml");
    let perturbations = perturbations.to_str().unwrap();
    for run in ["nominal", "robust"] {
        let best = docs.join(run).join("best.json");
        let best = best.to_str().unwrap();
        for (file, extra) in [
            ("eval-nominal.json", vec![]),
            (
                "eval-held-out.json",
                vec![
                    "--variants-of",
                    perturbations,
                    "--variants-seed",
                    "1001",
                    "--variants",
                    "100",
                ],
            ),
        ] {
            let mut args = vec!["eval", "--params-file", best];
            args.extend_from_slice(&extra);
            let done = run_with_deadline(cosim(dir.path(), &args), Duration::from_secs(600));
            assert!(done.output.status.success(), "{}", done.stderr());
            let again: serde_json::Value = serde_json::from_str(&done.stdout()).expect("json");
            let committed = json(&docs.join(run).join(file));
            assert_eq!(again, committed, "docs/robust/{run}/{file}");
        }
    }
    // What README.md says: the robust controller is feasible on 96 of the 100, the
    // nominal one on none.
    let share = |run: &str| {
        json(&docs.join(run).join("eval-held-out.json"))["variants"]["feasible_share"]
            .as_f64()
            .unwrap()
    };
    assert_eq!((share("nominal"), share("robust")), (0.0, 0.96));
}
