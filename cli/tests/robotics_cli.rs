//! The robotics subcommands run as a user would: `cosim fk`, `cosim ik`, `cosim trajectory`
//! and `cosim torques` (issue 3), each in a fresh temporary directory.

#![allow(clippy::unwrap_used)]

use std::io::Write;
use std::path::Path;
use std::process::{Command, Output, Stdio};

fn cosim(args: &[&str], stdin: &str, dir: &Path) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cosim starts");
    child
        .stdin
        .take()
        .expect("stdin piped")
        .write_all(stdin.as_bytes())
        .expect("stdin written");
    child.wait_with_output().expect("cosim ends")
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "cosim failed: {}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone()).expect("utf-8 stdout")
}

fn json_lines(text: &str) -> Vec<serde_json::Value> {
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect()
}

#[test]
fn fk_of_the_zero_pose_is_the_documented_tool_point() {
    let dir = tempfile::tempdir().unwrap();
    let out = ok(&cosim(
        &["fk"],
        "{\"q\": [0, 0, 0, 0, 0, 0]}\n\n{\"q\": [0.1, -0.2, 0.3, 0, 0.5, 0]}\n",
        dir.path(),
    ));
    let lines = json_lines(&out);
    assert_eq!(lines.len(), 2);
    let t = &lines[0]["T"];
    // ROBOTICS.md: at q = 0 the tool point is at (460, 0, -435) mm, tool z along -z0.
    for (row, want) in [(0, 460.0), (1, 0.0), (2, -435.0)] {
        let got = t[row][3].as_f64().unwrap();
        assert!(
            (got - want).abs() < 1e-9,
            "T[{row}][3] = {got}, want {want}"
        );
    }
    assert!((t[2][2].as_f64().unwrap() + 1.0).abs() < 1e-12);
    assert_eq!(t[3], serde_json::json!([0.0, 0.0, 0.0, 1.0]));
}

#[test]
fn fk_rejects_a_malformed_line_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = cosim(
        &["fk"],
        "{\"q\": [0, 0, 0, 0, 0, 0]}\n{\"q\": [1, 2]}\n",
        dir.path(),
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 2"), "{err}");
}

#[test]
fn ik_inverts_fk() {
    let dir = tempfile::tempdir().unwrap();
    let q = [0.3, -0.6, 0.4, 0.2, -0.9, 0.5];
    let fk = json_lines(&ok(&cosim(
        &["fk"],
        &format!("{{\"q\": {:?}}}\n", q),
        dir.path(),
    )));
    let t = fk[0]["T"].clone();
    let line = format!("{}\n", serde_json::json!({ "T": t }));
    // The paper's arm has a closed form; --numeric asks for the numeric solver.
    for (args, solver) in [(&["ik"][..], "closed_form"), (&["ik", "--numeric"][..], "")] {
        let ik = json_lines(&ok(&cosim(args, &line, dir.path())));
        assert_eq!(ik.len(), 1);
        assert_eq!(ik[0]["ok"], serde_json::json!(true), "{}", ik[0]);
        assert!(ik[0]["pos_err_mm"].as_f64().unwrap() <= 1e-3);
        let got = ik[0]["solver"].as_str().unwrap();
        assert!(
            if solver.is_empty() {
                got != "closed_form"
            } else {
                got == solver
            },
            "{args:?}: solver {got}"
        );
        fk_matches(&ik[0]["q"], &t, dir.path());
    }
    // --all: every branch, each with the same FK; the pose it came from among them.
    let all = json_lines(&ok(&cosim(&["ik", "--all"], &line, dir.path())));
    let solutions = all[0]["solutions"].as_array().unwrap();
    assert!((1..=8).contains(&solutions.len()), "{}", all[0]);
    for s in solutions {
        fk_matches(&s["q"], &t, dir.path());
    }
    assert!(solutions.iter().any(|s| {
        let b: Vec<f64> = serde_json::from_value(s["q"].clone()).unwrap();
        b.iter().zip(q).all(|(a, b)| (a - b).abs() < 1e-9)
    }));
}

/// The FK of `q` (by `cosim fk`) equals the rows `t` (translation in mm).
fn fk_matches(q: &serde_json::Value, t: &serde_json::Value, dir: &std::path::Path) {
    let back = json_lines(&ok(&cosim(
        &["fk"],
        &format!("{}\n", serde_json::json!({ "q": q })),
        dir,
    )));
    for r in 0..3 {
        for c in 0..4 {
            let (a, b) = (
                back[0]["T"][r][c].as_f64().unwrap(),
                t[r][c].as_f64().unwrap(),
            );
            let tol = if c == 3 { 1e-3 } else { 1e-5 };
            assert!((a - b).abs() < tol, "T[{r}][{c}]: {a} vs {b}");
        }
    }
}

#[test]
fn ik_reports_an_unreachable_pose() {
    let dir = tempfile::tempdir().unwrap();
    let far =
        serde_json::json!({ "T": [[1, 0, 0, 5000], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]] });
    let ik = json_lines(&ok(&cosim(&["ik"], &format!("{far}\n"), dir.path())));
    assert_eq!(ik[0]["ok"], serde_json::json!(false));
    assert_eq!(ik[0]["error"], serde_json::json!("unreachable"));
}

#[test]
fn trajectory_writes_the_documented_csv() {
    let dir = tempfile::tempdir().unwrap();
    for kind in ["cartesian", "ramp"] {
        let file = dir.path().join(format!("{kind}.csv"));
        ok(&cosim(
            &[
                "trajectory",
                "--kind",
                kind,
                "--duration",
                "1",
                "--out",
                file.to_str().unwrap(),
            ],
            "",
            dir.path(),
        ));
        let mut rdr = csv::Reader::from_path(&file).unwrap();
        let header: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
        assert_eq!(header.len(), 13);
        assert_eq!(header[0], "t");
        assert_eq!(header[1], "q1");
        assert_eq!(header[12], "qd6");
        let rows: Vec<Vec<f64>> = rdr
            .records()
            .map(|r| r.unwrap().iter().map(|v| v.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), 1001, "{kind}");
        assert_eq!(rows[0][0], 0.0);
        assert!((rows[1000][0] - 1.0).abs() < 1e-12);
        // Starts from rest.
        assert!(
            rows[0][7..].iter().all(|v| v.abs() < 1e-9),
            "{kind}: {:?}",
            &rows[0][7..]
        );
        assert!(rows.iter().flatten().all(|v| v.is_finite()));
    }
}

#[test]
fn torques_reports_stats_writes_curves_and_plot_and_sizes_motors() {
    let dir = tempfile::tempdir().unwrap();
    let motors = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/motors.csv");
    let out_dir = dir.path().join("out");
    let stdout = ok(&cosim(
        &[
            "torques",
            "--motors",
            motors,
            "--out",
            out_dir.to_str().unwrap(),
            "--json",
        ],
        "",
        dir.path(),
    ));
    let summary: serde_json::Value = serde_json::from_str(stdout.trim()).expect("one JSON object");
    let joints = summary["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 6);
    // ROBOTICS.md: RNEA along the circle peaks at 1.62 / 0.72 / 0.78 / 0.12 / 0.08 / 0.05 N m.
    let documented = [1.62, 0.72, 0.78, 0.12, 0.08, 0.05];
    for (j, want) in joints.iter().zip(documented) {
        let rnea = j["rnea"]["peak_torque"].as_f64().unwrap();
        let plant = j["plant"]["peak_torque"].as_f64().unwrap();
        assert!(
            (rnea - want).abs() < 0.01,
            "joint {}: RNEA peak {rnea} vs {want}",
            j["joint"]
        );
        assert!(
            (plant - rnea).abs() < 0.02 * rnea,
            "joint {}: plant needed {plant} vs RNEA {rnea}",
            j["joint"]
        );
        assert!(j["rnea"]["rms_torque"].as_f64().unwrap() <= rnea);
        assert!(j["plant"]["peak_speed"].as_f64().unwrap() < 0.7);
        assert!(j["max_deviation_rad"].as_f64().unwrap() < 1e-3);
        assert!(
            j["motor"]["name"].is_string(),
            "joint {}: no motor picked",
            j["joint"]
        );
    }
    // The base needs a bigger drive than the wrist.
    assert!(
        joints[0]["motor"]["rated_torque_nm"].as_f64().unwrap()
            > joints[5]["motor"]["rated_torque_nm"].as_f64().unwrap()
    );
    assert!(
        summary["max_deviation_rad"].as_f64().unwrap()
            <= summary["open_loop_deviation_rad"].as_f64().unwrap()
    );

    let mut rdr = csv::Reader::from_path(out_dir.join("torques.csv")).unwrap();
    let header: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header.len(), 1 + 5 * 6);
    assert_eq!(header[19], "tau_rnea1");
    assert_eq!(header[25], "tau_plant1");
    assert_eq!(rdr.records().count(), 10_001);
    let png = std::fs::read(out_dir.join("torques.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(out_dir.join("summary.json").exists());
}

#[test]
fn torques_table_and_bad_motor_list() {
    let dir = tempfile::tempdir().unwrap();
    let out = ok(&cosim(
        &["torques", "--kind", "ramp", "--duration", "2", "--out", "o"],
        "",
        dir.path(),
    ));
    assert!(out.contains("RNEA pk"), "{out}");
    assert_eq!(
        out.lines()
            .filter(|l| l.trim_start().starts_with(|c: char| c.is_ascii_digit()))
            .count(),
        6,
        "{out}"
    );
    assert!(dir.path().join("o/torques.png").exists());

    std::fs::write(dir.path().join("bad.csv"), "name,torque\nx,1\n").unwrap();
    let out = cosim(
        &["torques", "--motors", "bad.csv", "--out", "o2"],
        "",
        dir.path(),
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.csv") && err.contains("rated_torque_nm"),
        "{err}"
    );
}

/// `torques.csv`'s columns `name1..=dof` of every row.
fn columns(path: &Path, name: &str, dof: usize) -> Vec<Vec<f64>> {
    let mut rdr = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    let at: Vec<usize> = (1..=dof)
        .map(|j| {
            header
                .iter()
                .position(|h| *h == format!("{name}{j}"))
                .unwrap()
        })
        .collect();
    rdr.records()
        .map(|r| {
            let r = r.unwrap();
            at.iter().map(|&i| r[i].parse::<f64>().unwrap()).collect()
        })
        .collect()
}

#[test]
fn torques_with_gravity_add_the_rnea_gravity_term() {
    use cosim_model::dynamics::{InverseDynamics, RneaOptions};
    use cosim_model::model::ArmModel;
    let dir = tempfile::tempdir().unwrap();
    let torques = |extra: &[&str], out: &str| {
        let mut args = vec!["torques", "--kind", "ramp", "--duration", "2", "--json"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", out]);
        let done = cosim(&args, "", dir.path());
        let summary: serde_json::Value = serde_json::from_str(ok(&done).trim()).unwrap();
        let stderr = String::from_utf8_lossy(&done.stderr).into_owned();
        (summary, dir.path().join(out).join("torques.csv"), stderr)
    };

    // The paper arm (built in: no gravity unless asked) under Earth's: along the whole
    // reference, the RNEA torques are those without gravity plus its gravity term at the
    // reference's pose, and the plant, under the same gravity, still follows.
    let (none, none_csv, stderr) = torques(&[], "none");
    assert_eq!(none["gravity"], serde_json::json!([0.0, 0.0, 0.0]));
    assert!(!stderr.contains("gravity"), "{stderr}");
    let (earth, earth_csv, _) = torques(&["--gravity", "0,0,-9.81"], "earth");
    assert_eq!(earth["gravity"], serde_json::json!([0.0, 0.0, -9.81]));
    let id = InverseDynamics::new(
        &ArmModel::paper_6dof(),
        RneaOptions {
            gravity: [0.0, 0.0, -9.81],
            ..RneaOptions::default()
        },
    )
    .unwrap();
    let q_ref = columns(&earth_csv, "q_ref", 6);
    let (with, without) = (
        columns(&earth_csv, "tau_rnea", 6),
        columns(&none_csv, "tau_rnea", 6),
    );
    let mut largest = 0.0f64;
    for ((q, a), b) in q_ref.iter().zip(&with).zip(&without) {
        let mut g = [0.0; 6];
        id.gravity_torques(q, &mut g).unwrap();
        for j in 0..6 {
            assert!(
                (a[j] - b[j] - g[j]).abs() < 1e-9,
                "joint {}: {} - {} is not the gravity term {}",
                j + 1,
                a[j],
                b[j],
                g[j]
            );
            largest = largest.max(g[j].abs());
        }
    }
    assert!(largest > 1.0, "the gravity term is only {largest} N m");
    assert!(
        earth["max_deviation_rad"].as_f64().unwrap() < 1e-3,
        "{earth}"
    );

    // The single rod from a model file, horizontal under gravity along -y: it starts at
    // rest at q = 0 with the RNEA torque m g r plus the ramp's start, so the difference
    // with no gravity is m g r. Without --gravity a model file gets Earth's (along the
    // rod's axis: nothing), and the command says so.
    let single = ArmModel::single_joint();
    let file = dir.path().join("rod.toml");
    cosim_model::model_file::save_toml(&single, &file).unwrap();
    let file = file.to_str().unwrap();
    let (_, lever_csv, _) = torques(&["--model", file, "--gravity", "0,-9.81,0"], "lever");
    let (_, flat_csv, _) = torques(&["--model", file, "--gravity", "0,0,0"], "flat");
    let (default, default_csv, stderr) = torques(&["--model", file], "default");
    let link = single.joints[0].link;
    let mgr = link.mass * 9.81 * link.com[0];
    let (lever, flat) = (
        columns(&lever_csv, "tau_rnea", 1),
        columns(&flat_csv, "tau_rnea", 1),
    );
    assert!(
        (lever[0][0] - flat[0][0] - mgr).abs() < 1e-12,
        "{} - {} vs m g r = {mgr}",
        lever[0][0],
        flat[0][0]
    );
    assert_eq!(default["gravity"], serde_json::json!([0.0, 0.0, -9.81]));
    assert!(
        stderr.contains("gravity -9.81 m/s² along the base's z (the default for a model file; set --gravity to change it)"),
        "{stderr}"
    );
    let along_axis = columns(&default_csv, "tau_rnea", 1);
    for (a, b) in along_axis.iter().zip(&flat) {
        assert!((a[0] - b[0]).abs() < 1e-12);
    }
}
