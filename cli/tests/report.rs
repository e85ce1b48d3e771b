//! The report a `cosim run` writes (real worker processes over iceoryx2): the Table-10
//! numbers recomputed from the saved traces equal the study's, and `cosim report DIR`
//! rebuilds the figures and `report.md` byte for byte.
#![allow(clippy::unwrap_used)]

use cosim_controller::objectives::{Objective, ObjectiveValues};
use cosim_optimizer::coordinator::RunResult;
use cosim_report::points::select;
use cosim_report::tables::num;
use std::path::Path;
use std::process::Command;

mod common;

fn cosim(args: &[&str]) {
    common::cosim_ok(args);
}

fn single_joint_run(dir: &Path) {
    let out = dir.to_str().unwrap();
    cosim(&[
        "run",
        "--preset",
        "single-joint",
        "--population",
        "8",
        "--iterations",
        "1",
        "--duration",
        "0.5",
        "--out",
        out,
        "-q",
    ]);
}

fn six_dof_fuzzy_run(dir: &Path) {
    let out = dir.to_str().unwrap();
    cosim(&[
        "run",
        "--arm",
        "paper-6dof",
        "--controller",
        "fuzzy-pid",
        "--objectives",
        "itae-effort",
        "--reference",
        "cartesian",
        "--algorithm",
        "dzia-pso",
        "--population",
        "10",
        "--iterations",
        "1",
        "--duration",
        "0.25",
        "--out",
        out,
        "-q",
    ]);
}

fn result(dir: &Path) -> RunResult {
    serde_json::from_str(&std::fs::read_to_string(dir.join("result.json")).unwrap()).unwrap()
}

/// The objectives from a trace file alone, by the definitions in
/// `cosim_controller::objectives` (left sums over the rows, t_k = k dt, joints in order),
/// reading the columns by name.
fn objectives_from_csv(path: &Path, dt: f64) -> (ObjectiveValues, usize) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let col = |name: &str| header.iter().position(|h| h == name);
    let dof = (1..)
        .take_while(|j| col(&format!("e_{j}")).is_some())
        .count();
    let (e, tau): (Vec<usize>, Vec<usize>) = (1..=dof)
        .map(|j| {
            (
                col(&format!("e_{j}")).unwrap(),
                col(&format!("tau_{j}")).unwrap(),
            )
        })
        .unzip();
    let t_col = col("t").unwrap();
    let dev_col = col("ee_dev").unwrap();
    let mut dev = 0.0f64;
    let (mut itae, mut effort, mut e2, mut u2) = (0.0, 0.0, 0.0, 0.0);
    let mut rows = 0;
    for (k, rec) in r.records().enumerate() {
        let rec = rec.unwrap();
        let v = |c: usize| rec[c].parse::<f64>().unwrap();
        let t = v(t_col);
        assert_eq!(t, k as f64 * dt, "row {k}: t is k dt");
        dev = dev.max(v(dev_col));
        for j in 0..dof {
            let (ej, uj) = (v(e[j]), v(tau[j]));
            itae += t * ej.abs() * dt;
            effort += uj.abs() * dt;
            e2 += ej * ej;
            u2 += uj * uj;
        }
        rows += 1;
    }
    let mut values = ObjectiveValues([f64::NAN; cosim_controller::objectives::COUNT]);
    for (o, v) in [
        (Objective::Itae, itae),
        (Objective::Effort, effort),
        (Objective::ErrorNorm, e2.sqrt()),
        (Objective::TorqueNorm, u2.sqrt()),
        (Objective::MaxToolDeviation, dev),
    ] {
        values.0[o.index()] = v;
    }
    (values, rows)
}

fn check_table10(dir: &Path) {
    let result = result(dir);
    let dt = result.config.study.dt;
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for c in select(&result) {
        let file = dir.join(format!("traces_{}.csv", c.role.letter()));
        let (again, rows) = objectives_from_csv(&file, dt);
        assert_eq!(
            rows,
            result.config.study.steps(),
            "one row per control step"
        );
        // The largest deviation of the rows (k < N) is at most the episode's, which also
        // counts the final state.
        let (rows_max, episode_max) = (
            again[Objective::MaxToolDeviation],
            c.point.objectives[Objective::MaxToolDeviation],
        );
        assert!(
            rows_max <= episode_max,
            "point {}: the trace's tool deviation reaches {rows_max} mm, more than the {episode_max} mm result.json records",
            c.role.letter()
        );
        for o in cosim_report::traces::Trace::RECOMPUTED {
            let (want, got) = (c.point.objectives[o], again[o]);
            assert!(
                got.to_bits() == want.to_bits(),
                "point {}: {} from {} is {got}, result.json says {want} (they must be equal bit for bit)",
                c.role.letter(),
                o.name(),
                file.display()
            );
        }
        // ... and Table 10 of report.md prints those numbers in the point's row.
        let row = report
            .lines()
            .find(|l| l.starts_with(&format!("| **{}**", c.role.letter())))
            .unwrap();
        let cells = Objective::ALL
            .map(|o| num(c.point.objectives[o]))
            .join(" | ");
        assert!(row.contains(&cells), "{row} lacks {cells}");
    }
}

const REBUILT: [&str; 6] = [
    "report.md",
    "fig09_front.png",
    "fig10_tracking_error.png",
    "fig11_torque.png",
    "fig12_cartesian_deviation.png",
    "convergence.png",
];

fn check_rebuild(dir: &Path) {
    let before: Vec<Vec<u8>> = REBUILT
        .iter()
        .map(|f| std::fs::read(dir.join(f)).unwrap())
        .collect();
    for f in REBUILT {
        std::fs::remove_file(dir.join(f)).unwrap();
    }
    cosim(&["report", dir.to_str().unwrap()]);
    for (f, bytes) in REBUILT.iter().zip(&before) {
        assert!(
            &std::fs::read(dir.join(f)).unwrap() == bytes,
            "{f} differs after cosim report"
        );
    }
    // Without the trace files the points are replayed: the same bytes again.
    for c in ["A", "B", "C"] {
        std::fs::remove_file(dir.join(format!("traces_{c}.csv"))).unwrap();
    }
    cosim(&["report", dir.to_str().unwrap()]);
    for (f, bytes) in REBUILT.iter().zip(&before) {
        assert!(
            &std::fs::read(dir.join(f)).unwrap() == bytes,
            "{f} differs after replaying"
        );
    }
}

#[test]
fn single_joint_report_recomputes_table_10_and_rebuilds_byte_identically() {
    let dir = tempfile::tempdir().unwrap();
    single_joint_run(dir.path());
    for f in [
        "front.csv",
        "evaluations.csv",
        "traces_A.csv",
        "traces_B.csv",
        "traces_C.csv",
    ] {
        assert!(dir.path().join(f).exists(), "{f} missing");
    }
    let r = result(dir.path());
    let [a, b, c] = select(&r);
    assert!(
        a.point == r.best && b.point == r.best && c.point == r.best,
        "one objective: A = B = C"
    );
    let report = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(
        report.contains("do not apply"),
        "a PID study has no rule tables"
    );
    check_table10(dir.path());
    check_rebuild(dir.path());
}

#[test]
fn six_dof_fuzzy_report_recomputes_table_10_and_rebuilds_byte_identically() {
    let dir = tempfile::tempdir().unwrap();
    six_dof_fuzzy_run(dir.path());
    let report = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    for part in [
        "## Table 10",
        "## Table 6",
        "Rules dKp/dKi/dKd",
        "![front](fig09_front.png)",
    ] {
        assert!(report.contains(part), "report.md lacks {part}");
    }
    let front = std::fs::read_to_string(dir.path().join("front.csv")).unwrap();
    let r = result(dir.path());
    assert_eq!(front.lines().count(), r.front.len() + 1);
    check_table10(dir.path());
    check_rebuild(dir.path());
}

#[test]
fn report_of_a_directory_without_a_run_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(["report", dir.path().to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("output directory of a `cosim run`"), "{err}");
}
