//! `cosim export fmu`: the FMU it writes is a zip with the right files, its binary (loaded
//! from the zip with libloading, as an importer loads it) follows cosim's rigid plant bit
//! for bit, and FMPy validates it and simulates it to the same trajectory.
//!
//! The FMPy test needs a Python with `fmpy` and numpy, named by `COSIM_PYTHON` (`.ci/run`
//! makes that virtual environment); without it it fails and says how to make one, unless
//! `COSIM_SKIP_FMPY=1` skips it on purpose (printing that it was skipped).
#![allow(clippy::unwrap_used)] // a test that cannot unwrap has failed, with its message

#[path = "../../fmu/tests/loader/mod.rs"]
mod loader;

use cosim_fmu::fmi3::Fmi3Status;
use cosim_fmu::layout::{instantiation_token, Resource, VR_Q, VR_QD, VR_TAU};
use cosim_model::model::ArmModel;
use cosim_plant::{Plant, RigidArm, RigidOptions};
use loader::{Fmu, Instance};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;

fn cosim(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(args)
        .env("IOX2_LOG_LEVEL", "Error")
        .output()
        .unwrap()
}

/// Exports `arm_flags` to `dir/NAME.fmu`; the FMU's path.
fn export(dir: &Path, name: &str, arm_flags: &[&str]) -> PathBuf {
    let out = dir.join(format!("{name}.fmu"));
    let mut args = vec!["export", "fmu", "--out", out.to_str().unwrap()];
    args.extend_from_slice(arm_flags);
    let done = cosim(&args);
    assert!(
        done.status.success(),
        "cosim export fmu failed: {}",
        String::from_utf8_lossy(&done.stderr)
    );
    out
}

/// The FMU's files: (name, bytes), in the zip's order.
fn unzip(fmu: &Path) -> Vec<(String, Vec<u8>)> {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    (0..zip.len())
        .map(|i| {
            let mut file = zip.by_index(i).unwrap();
            let mut bytes = Vec::new();
            file.read_to_end(&mut bytes).unwrap();
            (file.name().unwrap().to_string(), bytes)
        })
        .collect()
}

/// Extracts the FMU into `dir`.
fn extract(fmu: &Path, dir: &Path) {
    for (name, bytes) in unzip(fmu) {
        let path = dir.join(&name);
        if name.ends_with('/') {
            std::fs::create_dir_all(&path).unwrap();
        } else {
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(path, bytes).unwrap();
        }
    }
}

fn vrs(base: u32, dof: usize) -> Vec<u32> {
    (0..dof as u32).map(|i| base + i).collect()
}

#[test]
fn the_exported_fmu_is_a_zip_of_its_description_resources_and_binary() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = export(
        dir.path(),
        "paper",
        &["--arm", "paper-6dof", "--step-size", "0.002"],
    );
    let files = unzip(&fmu);
    let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
    for want in [
        "modelDescription.xml",
        "resources/arm.json",
        "binaries/x86_64-linux/cosim_arm.so",
    ] {
        assert!(names.contains(&want), "{want} missing from {names:?}");
    }
    let text = |name: &str| {
        let (_, bytes) = files.iter().find(|(n, _)| n == name).unwrap();
        String::from_utf8(bytes.clone()).unwrap()
    };
    let (xml, json) = (text("modelDescription.xml"), text("resources/arm.json"));
    let resource: Resource = serde_json::from_str(&json).unwrap();
    assert_eq!(resource.arm, ArmModel::paper_6dof(), "the arm exactly");
    assert_eq!(resource.gravity, [0.0; 3], "a built-in arm's default: none");
    let token = instantiation_token(&json);
    assert!(xml.contains(&format!(r#"instantiationToken="{token}""#)));
    assert!(xml.contains(r#"stepSize="0.002""#));
    assert_eq!(xml.matches(r#"causality="input""#).count(), 6);
    assert_eq!(xml.matches(r#"causality="output""#).count(), 12);
    // A model file's arm takes Earth's gravity unless told.
    let model = dir.path().join("one.toml");
    cosim_model::model_file::save_toml(&ArmModel::single_joint(), &model).unwrap();
    let fmu = export(dir.path(), "one", &["--model", model.to_str().unwrap()]);
    let one = unzip(&fmu);
    let (_, json) = one.iter().find(|(n, _)| n == "resources/arm.json").unwrap();
    let resource: Resource = serde_json::from_slice(json).unwrap();
    assert_eq!(resource.gravity, [0.0, 0.0, -9.81]);
    assert_eq!(resource.arm.dof(), 1);
}

#[test]
fn the_exported_binary_follows_the_rigid_plant_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = export(
        dir.path(),
        "paper",
        &["--arm", "paper-6dof", "--gravity", "0,0,-9.81"],
    );
    let root = dir.path().join("paper");
    extract(&fmu, &root);
    let json = std::fs::read_to_string(root.join("resources/arm.json")).unwrap();
    let lib = Fmu::load(&root.join("binaries/x86_64-linux/cosim_arm.so"));
    let instance =
        Instance::new(&lib, &instantiation_token(&json), &root.join("resources")).unwrap();
    assert_eq!(instance.initialise(0.0), Fmi3Status::Ok);

    let model = ArmModel::paper_6dof();
    let options = RigidOptions {
        gravity: [0.0, 0.0, -9.81],
        ..RigidOptions::default()
    };
    let mut plant = RigidArm::new(model.clone(), options).unwrap();
    let (dt, dof) = (1e-3, 6);
    // Fixed torques: a tenth of each limit, alternating in sign.
    let tau: Vec<f64> = model
        .joints
        .iter()
        .enumerate()
        .map(|(j, joint)| if j % 2 == 0 { 0.1 } else { -0.1 } * joint.torque_limit)
        .collect();
    assert_eq!(instance.set(&vrs(VR_TAU, dof), &tau), Fmi3Status::Ok);
    let out: Vec<u32> = vrs(VR_Q, dof).into_iter().chain(vrs(VR_QD, dof)).collect();
    let (mut q, mut qd) = (vec![0.0; dof], vec![0.0; dof]);
    for n in 0..1000 {
        assert_eq!(instance.step(n as f64 * dt, dt), Fmi3Status::Ok);
        plant.step(&tau, dt);
        plant.read_state(&mut q, &mut qd);
        let want: Vec<u64> = q.iter().chain(&qd).map(|v| v.to_bits()).collect();
        let got: Vec<u64> = instance
            .get(&out)
            .unwrap()
            .iter()
            .map(|v| v.to_bits())
            .collect();
        assert_eq!(got, want, "step {n}");
    }
    assert!(q.iter().all(|v| v.abs() > 1e-3), "every joint moved: {q:?}");
}

#[test]
fn export_errors_say_what_to_do() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.fmu");
    let out = out.to_str().unwrap();
    let err = |args: &[&str]| {
        let done = cosim(args);
        assert!(!done.status.success(), "{args:?} succeeded");
        String::from_utf8_lossy(&done.stderr).into_owned()
    };
    let e = err(&[
        "export",
        "fmu",
        "--out",
        out,
        "--binary",
        "/nonexistent/lib.so",
    ]);
    assert!(
        e.contains("--binary /nonexistent/lib.so: no such file"),
        "{e}"
    );
    let e = err(&[
        "export",
        "fmu",
        "--out",
        out,
        "--model",
        "/nonexistent/arm.toml",
    ]);
    assert!(e.contains("/nonexistent/arm.toml"), "{e}");
    let e = err(&["export", "fmu", "--out", "/nonexistent/dir/x.fmu"]);
    assert!(
        e.contains("/nonexistent/dir") && e.contains("does not exist"),
        "{e}"
    );
    let e = err(&["export", "fmu", "--out", out, "--arm", "scara"]);
    assert!(e.contains("scara"), "{e}");
    // Nothing was left behind.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn bench_plant_runs_the_exported_fmu_as_a_plant_to_the_rigid_plants_bits() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = export(dir.path(), "paper", &["--arm", "paper-6dof"]);
    let fmu = fmu.to_str().unwrap();
    let done = cosim(&[
        "bench",
        "plant",
        "--plant-fmu",
        fmu,
        "--json",
        "--lanes",
        "3,1",
        "--rounds",
        "1",
        "--lane-steps",
        "90",
    ]);
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let out: serde_json::Value = serde_json::from_slice(&done.stdout).unwrap();
    let runs = out["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    for run in runs {
        assert_eq!(run["max_q_difference"].as_f64(), Some(0.0), "{run}");
        assert!(run["fmu_us_per_step"].as_f64().unwrap() > 0.0);
    }
    // The single-joint arm's FMU is not a plant of the paper's arm.
    let one = export(dir.path(), "one", &["--arm", "single-joint"]);
    let done = cosim(&["bench", "plant", "--plant-fmu", one.to_str().unwrap()]);
    assert!(!done.status.success());
    let e = String::from_utf8_lossy(&done.stderr);
    assert!(e.contains("has no variable `tau[2]`"), "{e}");
}

/// The Python with FMPy, or `None` when skipped on purpose.
fn python() -> Option<String> {
    if std::env::var_os("COSIM_SKIP_FMPY").is_some_and(|v| v == "1") {
        eprintln!("COSIM_SKIP_FMPY=1: the FMPy test is skipped");
        return None;
    }
    match std::env::var("COSIM_PYTHON") {
        Ok(p) if !p.trim().is_empty() => Some(p),
        _ => panic!(
            "COSIM_PYTHON is not set: the FMPy test needs a Python with fmpy and numpy. \
             Create one with\n  python3 -m venv target/python-venv && target/python-venv/bin/pip install fmpy numpy\n\
             and run the tests with COSIM_PYTHON=$PWD/target/python-venv/bin/python (as .ci/run does), \
             or set COSIM_SKIP_FMPY=1 to skip it"
        ),
    }
}

/// Runs the FMPy script `script` with `args` and returns the JSON object of each line it
/// prints, failing with FMPy's stderr (naming `what`) if it did not succeed.
fn fmpy_rows(python: &str, script: &Path, args: &[String], what: &str) -> Vec<serde_json::Value> {
    let done = Command::new(python)
        .arg(script)
        .args(args)
        .output()
        .unwrap();
    assert!(
        done.status.success(),
        "FMPy on {what} failed: {}",
        String::from_utf8_lossy(&done.stderr)
    );
    String::from_utf8(done.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn fmpy_validates_the_fmu_and_simulates_the_rigid_plants_trajectory() {
    let Some(python) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fmpy/simulate.py");
    // Both FMI versions of each arm: the same binary behind FMI 3.0's and FMI 2.0's
    // functions gives the same trajectory.
    for (arm, gravity, version) in [
        ("paper-6dof", [0.0, 0.0, -9.81], "3"),
        ("single-joint", [0.0; 3], "3"),
        ("paper-6dof", [0.0, 0.0, -9.81], "2"),
        ("single-joint", [0.0; 3], "2"),
    ] {
        let g = gravity.map(|v| v.to_string()).join(",");
        let fmu = export(
            dir.path(),
            &format!("{arm}-fmi{version}"),
            &["--arm", arm, "--gravity", &g, "--fmi-version", version],
        );
        let model = arm
            .parse::<cosim_model::model::BuiltinArm>()
            .unwrap()
            .model();
        let dof = model.dof();
        let tau: Vec<f64> = model.joints.iter().map(|j| 0.05 * j.torque_limit).collect();
        let q0: Vec<f64> = (0..dof).map(|j| 0.05 * (j as f64 + 1.0)).collect();
        let (stop, dt): (f64, f64) = (0.5, 1e-3);
        let rows = fmpy_rows(
            &python,
            &script,
            &[
                fmu.display().to_string(),
                stop.to_string(),
                dt.to_string(),
                serde_json::to_string(&tau).unwrap(),
                serde_json::to_string(&q0).unwrap(),
            ],
            &format!("the {arm} FMU (FMI {version})"),
        );
        let steps = (stop / dt).round() as usize;
        assert_eq!(rows.len(), steps + 1, "FMPy's output points");

        let options = RigidOptions {
            gravity,
            ..RigidOptions::default()
        };
        let mut plant = RigidArm::new(model.clone(), options).unwrap();
        plant.reset_lane(0, &q0, &vec![0.0; dof]);
        let (mut q, mut qd) = (vec![0.0; dof], vec![0.0; dof]);
        let floats = |v: &serde_json::Value| -> Vec<u64> {
            v.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap().to_bits())
                .collect()
        };
        // FMPy's communication points are `start + n * step` and its steps the differences
        // of consecutive points, which differ from `step` by an ulp now and then: the
        // plant takes the same steps.
        let point = |n: usize| 0.0 + n as f64 * dt;
        for (n, row) in rows.iter().enumerate() {
            if n > 0 {
                plant.step(&tau, point(n) - point(n - 1));
            }
            plant.read_state(&mut q, &mut qd);
            let want = (
                q.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                qd.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            );
            assert_eq!(
                (floats(&row["q"]), floats(&row["qd"])),
                want,
                "{arm}, output point {n} (t = {}): FMPy {row}, rigid plant q {q:?} qd {qd:?}",
                row["time"]
            );
        }
        assert!(
            q.iter().zip(&q0).all(|(a, b)| (a - b).abs() > 1e-4),
            "{arm}: every joint moved: {q:?} from {q0:?}"
        );
    }
}

/// A tiny study of the paper's arm under `controller` (0.2 s, 4 particles, one iteration,
/// in-process) in `dir/run`, whose report writes the traces of points A, B and C.
fn tuned(dir: &Path, controller: &str) -> PathBuf {
    let run = dir.join("run");
    let done = cosim(&[
        "run",
        "--arm",
        "paper-6dof",
        "--controller",
        controller,
        "--duration",
        "0.2",
        "--population",
        "4",
        "--iterations",
        "1",
        "--transport",
        "inproc",
        "--quiet",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(
        done.status.success(),
        "cosim run failed: {}",
        String::from_utf8_lossy(&done.stderr)
    );
    run
}

#[test]
fn the_tuned_controller_as_an_fmu_gives_cosims_torques_bit_for_bit() {
    use cosim_fmu::controller::{VR_QD_IN, VR_QD_REF, VR_Q_IN, VR_Q_REF, VR_TAU_OUT};
    for controller in ["fuzzy-pid", "pid"] {
        let dir = tempfile::tempdir().unwrap();
        let run = tuned(dir.path(), controller);
        let result = cosim_optimizer::coordinator::RunResult::from_json(
            &std::fs::read_to_string(run.join("result.json")).unwrap(),
        )
        .unwrap();
        let config = &result.config;
        let arm = cosim_optimizer::coordinator::study_arm(config).unwrap();
        let dof = arm.dof();
        let reference =
            cosim_optimizer::coordinator::build_reference(&config.study, &arm, 1).unwrap();
        let dt = config.study.dt;
        for point in ["A", "B", "C"] {
            let case = format!("{controller}, point {point}");
            let fmu = dir.path().join(format!("{point}.fmu"));
            let done = cosim(&[
                "export",
                "fmu",
                "--controller",
                run.to_str().unwrap(),
                "--point",
                point,
                "--out",
                fmu.to_str().unwrap(),
            ]);
            assert!(
                done.status.success(),
                "{case}: {}",
                String::from_utf8_lossy(&done.stderr)
            );
            let root = dir.path().join(format!("{point}-extracted"));
            extract(&fmu, &root);
            let json = std::fs::read_to_string(root.join("resources/controller.json")).unwrap();
            let lib = Fmu::load(&root.join("binaries/x86_64-linux/cosim_controller.so"));
            let inst =
                Instance::new(&lib, &instantiation_token(&json), &root.join("resources")).unwrap();
            assert_eq!(inst.initialise(0.0), Fmi3Status::Ok, "{case}");
            // The replayed episode of the point, as the report wrote it: the controller's
            // inputs and the torques it gave, every control step.
            let trace = cosim_report::traces::Trace::read_csv(
                &run.join(format!("traces_{point}.csv")),
                dof,
            )
            .unwrap();
            assert_eq!(trace.steps(), config.study.steps(), "{case}");
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            for k in 0..trace.steps() {
                let at = k * dof..(k + 1) * dof;
                assert_eq!(
                    bits(&trace.q_ref[at.clone()]),
                    bits(reference.q(k)),
                    "{case}"
                );
                for (base, values) in [
                    (VR_Q_REF, reference.q(k)),
                    (VR_QD_REF, reference.qd(k)),
                    (VR_Q_IN, &trace.q[at.clone()]),
                    (VR_QD_IN, &trace.qd[at.clone()]),
                ] {
                    assert_eq!(inst.set(&vrs(base, dof), values), Fmi3Status::Ok, "{case}");
                }
                let tau = inst.get(&vrs(VR_TAU_OUT, dof)).unwrap();
                assert_eq!(bits(&tau), bits(&trace.tau[at]), "{case}, step {k}");
                assert_eq!(inst.step(k as f64 * dt, dt), Fmi3Status::Ok, "{case}");
            }
            // A step other than the tuned period is refused, saying why.
            assert_ne!(
                inst.step(trace.steps() as f64 * dt, 2.0 * dt),
                Fmi3Status::Ok
            );
            assert!(
                inst.messages()
                    .iter()
                    .any(|m| m.contains("steps only at that period")),
                "{:?}",
                inst.messages()
            );
        }
    }
    // What is not a run is refused, naming it.
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nothing");
    let out = dir.path().join("c.fmu");
    let done = cosim(&[
        "export",
        "fmu",
        "--controller",
        missing.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!done.status.success());
    let e = String::from_utf8_lossy(&done.stderr);
    assert!(
        e.contains("cannot read it (give a run's result.json or its directory)"),
        "{e}"
    );
    assert!(!out.exists());
}

#[test]
fn fmpy_validates_the_controller_fmu_and_simulates_it() {
    use cosim_fmu::controller::{VR_QD_IN, VR_QD_REF, VR_Q_IN, VR_Q_REF, VR_TAU_OUT};
    let Some(python) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let run = tuned(dir.path(), "fuzzy-pid");
    let fmu = dir.path().join("controller.fmu");
    let done = cosim(&[
        "export",
        "fmu",
        "--controller",
        run.join("result.json").to_str().unwrap(),
        "--point",
        "best",
        "--out",
        fmu.to_str().unwrap(),
    ]);
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let q_ref = [0.05, -0.04, 0.03, -0.02, 0.01, 0.02];
    let stop = 0.05;
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fmpy/controller.py");
    let rows = fmpy_rows(
        &python,
        &script,
        &[
            fmu.display().to_string(),
            stop.to_string(),
            serde_json::to_string(&q_ref).unwrap(),
        ],
        "the controller FMU",
    );
    assert_eq!(rows.len(), 51, "FMPy's output points");
    // The same FMU driven here on the same constant inputs gives FMPy's torques.
    let root = dir.path().join("extracted");
    extract(&fmu, &root);
    let json = std::fs::read_to_string(root.join("resources/controller.json")).unwrap();
    let lib = Fmu::load(&root.join("binaries/x86_64-linux/cosim_controller.so"));
    let inst = Instance::new(&lib, &instantiation_token(&json), &root.join("resources")).unwrap();
    assert_eq!(inst.initialise(0.0), Fmi3Status::Ok);
    let dof = q_ref.len();
    assert_eq!(inst.set(&vrs(VR_Q_REF, dof), &q_ref), Fmi3Status::Ok);
    for base in [VR_QD_REF, VR_Q_IN, VR_QD_IN] {
        assert_eq!(inst.set(&vrs(base, dof), &[0.0; 6]), Fmi3Status::Ok);
    }
    for (k, row) in rows.iter().enumerate() {
        let tau = inst.get(&vrs(VR_TAU_OUT, dof)).unwrap();
        let fmpy: Vec<f64> = row["tau"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(
            tau.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            fmpy.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            "row {k}"
        );
        assert_eq!(inst.step(k as f64 * 1e-3, 1e-3), Fmi3Status::Ok);
    }
    assert!(
        rows[1]["tau"][0].as_f64().unwrap() > 0.0,
        "a positive error pushes: {}",
        rows[1]
    );
}
