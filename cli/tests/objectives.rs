//! A study that minimises `["itae", "torque_norm"]` (not effort) runs, and every consumer
//! uses its two objectives: the swarm's front, points A (least ITAE) and C (least torque
//! norm), Fig. 9's plane in report.md, and `cosim compare` (compare.json's objectives and
//! normalisation).
#![allow(clippy::unwrap_used)]

use cosim_controller::objectives::{Objective, ObjectiveValues};
use cosim_optimizer::coordinator::RunResult;
use std::path::Path;

mod common;

// Seed 3: a front of three points whose least torque norm is not its least effort.
const CONFIG: &str = r#"seed = 3

[study]
arm = "single-joint"
controller = "pid"
objectives = ["itae", "torque_norm"]
duration = 0.5

[swarm]
algorithm = "pso"
population = 12
iterations = 2

[ensemble]
transport = "inproc"
workers = 1
"#;

fn result(dir: &Path) -> RunResult {
    RunResult::from_json(&std::fs::read_to_string(dir.join("result.json")).unwrap()).unwrap()
}

/// The index of the front point least in `first`, ties broken by `second`.
fn least(front: &[ObjectiveValues], first: Objective, second: Objective) -> usize {
    (0..front.len())
        .min_by(|&i, &j| {
            front[i][first]
                .total_cmp(&front[j][first])
                .then(front[i][second].total_cmp(&front[j][second]))
        })
        .unwrap()
}

#[test]
fn a_study_of_itae_and_torque_norm_is_run_reported_and_compared_in_those_two() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("study.toml");
    std::fs::write(&config, CONFIG).unwrap();
    let out = dir.path().join("run");
    let run = common::cosim_ok(&[
        "run",
        "--preset",
        "single-joint",
        "--config",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]);
    let said = String::from_utf8_lossy(&run.stdout);
    assert!(
        said.contains("torque norm") && !said.contains("effort"),
        "{said}"
    );

    // result.json: the study's objectives, and a front non-dominated in them.
    let r = result(&out);
    let (itae, torque) = (Objective::Itae, Objective::TorqueNorm);
    assert_eq!(r.config.study.objectives(), [itae, torque]);
    let text = std::fs::read_to_string(out.join("result.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(
        v["config"]["study"]["objectives"],
        serde_json::json!(["itae", "torque_norm"])
    );
    let front: Vec<ObjectiveValues> = r.front.iter().map(|b| b.objectives).collect();
    assert!(front.len() >= 2, "a front of {} point(s)", front.len());
    for a in &front {
        for b in &front {
            assert!(
                !cosim_swarm::dominates(&[a[itae], a[torque]], &[b[itae], b[torque]]),
                "the front is dominated in ITAE and torque norm"
            );
        }
    }

    // Points A and C are the ends of the front in ITAE and torque norm, not effort.
    let (a, c) = (least(&front, itae, torque), least(&front, torque, itae));
    let by_effort = least(&front, Objective::Effort, itae);
    assert_ne!(
        c, by_effort,
        "this front's least-effort point differs from C"
    );
    let csv = std::fs::read_to_string(out.join("front.csv")).unwrap();
    let role_of = |i: usize| -> String {
        let line = csv.lines().nth(i + 1).unwrap();
        line.split(',').nth(1).unwrap().to_string()
    };
    assert!(role_of(a).contains('A'), "front.csv:\n{csv}");
    assert!(role_of(c).contains('C'), "front.csv:\n{csv}");

    // report.md: what A and C are, and the plane of Fig. 9.
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for part in [
        "| objectives minimised | itae, torque_norm |",
        "- **A**, best tracking: the front point with the least ITAE (ties: least torque norm);",
        "- **C**, least torque norm: the front point with the least torque norm (ties: least ITAE).",
        "| **C** (least torque norm) |",
        "A, B, C in the ITAE-torque norm plane",
    ] {
        assert!(md.contains(part), "report.md lacks `{part}`:\n{md}");
    }
    assert!(!md.contains("least effort"), "{md}");
    assert_eq!(
        cosim_report::figures::plane(r.config.study.objectives()),
        [itae, torque]
    );
    assert_eq!(cosim_report::figures::axis(torque), "torque norm (N m)");

    // cosim compare: the fronts and their hypervolume in ITAE and torque norm.
    let cmp = dir.path().join("compare");
    common::cosim_ok(&[
        "compare",
        "--preset",
        "single-joint",
        "--config",
        config.to_str().unwrap(),
        "--seeds",
        "1,2",
        "--evals",
        "24",
        "--algorithms",
        "pso,dzia-pso",
        "--out",
        cmp.to_str().unwrap(),
        "-q",
    ]);
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(cmp.join("compare.json")).unwrap()).unwrap();
    assert_eq!(c["objectives"], serde_json::json!(["itae", "torque_norm"]));
    // The normalisation is fixed by the study, in those two objectives: ideal 0 for both
    // (only effort has another, the effort the reference needs), nadir the baseline
    // controller's values there (or the documented fallback of 1 where it is not above 0).
    assert_eq!(c["ideal"], serde_json::json!([0.0, 0.0]));
    let baseline = &c["normalisation"]["baseline"]["objectives"];
    for k in 0..2 {
        let nadir = c["nadir"][k].as_f64().unwrap();
        assert!(
            nadir == 1.0 || Some(nadir) == baseline[k].as_f64(),
            "nadir {k}: {nadir}, baseline {baseline}"
        );
    }
    let md = std::fs::read_to_string(cmp.join("compare.md")).unwrap();
    assert!(md.contains("objectives ITAE and torque norm"), "{md}");
}
