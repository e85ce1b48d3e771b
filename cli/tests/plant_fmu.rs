//! `--plant-fmu`: cosim's arm exported as an FMU (FMI 3.0 and 2.0) and loaded back as the
//! study's plant gives the built-in rigid plant's evaluations bit for bit, over shared
//! memory with two workers and in-process, with and without gravity; a wrong FMU is refused before anything
//! starts, naming what is wrong; an instance that fails mid-episode is a diverged lane,
//! the same on every transport; and no extracted FMU is left behind.
#![allow(clippy::unwrap_used)] // a test that cannot unwrap has failed, with its message

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `cosim` with `args`, its temporary files under `tmp`.
fn cosim(args: &[&str], tmp: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(args)
        .env("IOX2_LOG_LEVEL", "Error")
        .env("TMPDIR", tmp)
        .output()
        .unwrap()
}

fn ok(out: Output, what: &str) -> Output {
    assert!(
        out.status.success(),
        "{what} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The arm `arm` exported to `dir/NAME.fmu` (FMI 3.0).
fn export(dir: &Path, name: &str, arm: &str) -> PathBuf {
    export_version(dir, name, arm, "3")
}

/// The arm `arm` exported to `dir/NAME.fmu` as FMI `version` (2 or 3).
fn export_version(dir: &Path, name: &str, arm: &str, version: &str) -> PathBuf {
    let fmu = dir.join(format!("{name}.fmu"));
    let out = fmu.to_str().unwrap();
    let args = [
        "export",
        "fmu",
        "--arm",
        arm,
        "--fmi-version",
        version,
        "--out",
        out,
    ];
    ok(cosim(&args, dir), "cosim export fmu");
    fmu
}

/// A tiny study of the paper's arm (PID, 0.2 s, 4 particles, one iteration) with
/// `extra` flags, into `out`; its result.json and what it logged.
fn study(out: &Path, tmp: &Path, extra: &[&str]) -> (serde_json::Value, String) {
    let mut args = vec![
        "run",
        "--arm",
        "paper-6dof",
        "--controller",
        "pid",
        "--duration",
        "0.2",
        "--population",
        "4",
        "--iterations",
        "1",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let done = ok(cosim(&args, tmp), &format!("cosim {args:?}"));
    let result =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    (result, String::from_utf8_lossy(&done.stderr).into_owned())
}

/// A change to one (name, bytes) entry of an FMU's zip; `None` drops the entry.
type Edit<'a> = &'a dyn Fn(&str, Vec<u8>) -> Option<(String, Vec<u8>)>;

/// A copy of the FMU `fmu` at `to` with `edit` applied to each entry.
fn rezip(fmu: &Path, to: &Path, edit: Edit) {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut out = zip::ZipWriter::new(std::fs::File::create(to).unwrap());
    for i in 0..zip.len() {
        let mut file = zip.by_index(i).unwrap();
        let name = file.name().unwrap().to_string();
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes).unwrap();
        if let Some((name, bytes)) = edit(&name, bytes) {
            if name.ends_with('/') {
                out.add_directory(name, zip::write::SimpleFileOptions::default())
                    .unwrap();
            } else {
                out.start_file(name, zip::write::SimpleFileOptions::default())
                    .unwrap();
                out.write_all(&bytes).unwrap();
            }
        }
    }
    out.finish().unwrap();
}

/// What the temporary directory holds (the run's extracted FMUs would show here).
fn leftovers(tmp: &Path) -> Vec<String> {
    std::fs::read_dir(tmp)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("cosim-fmu"))
        .collect()
}

#[test]
fn the_exported_arm_as_the_plant_gives_the_rigid_plants_evaluations_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let fmu = export(dir.path(), "paper", "paper-6dof");
    let fmu = fmu.to_str().unwrap();
    let fmu2 = export_version(dir.path(), "paper-fmi2", "paper-6dof", "2");
    let fmu2 = fmu2.to_str().unwrap();
    for gravity in ["0,0,0", "0,0,-9.81"] {
        let run = |name: &str, extra: &[&str]| {
            let mut flags = vec!["--gravity", gravity];
            flags.extend_from_slice(extra);
            study(
                &dir.path().join(format!("{name}-{gravity}")),
                tmp.path(),
                &flags,
            )
            .0
        };
        let rigid = run("rigid", &["--transport", "shm", "--workers", "1"]);
        let shm = run(
            "fmu-shm",
            &["--plant-fmu", fmu, "--transport", "shm", "--workers", "2"],
        );
        let inproc = run("fmu-inproc", &["--plant-fmu", fmu, "--transport", "inproc"]);
        // The same arm as an FMI 2.0 FMU: the same binary behind FMI 2.0's functions.
        let fmi2 = run(
            "fmu2-shm",
            &["--plant-fmu", fmu2, "--transport", "shm", "--workers", "2"],
        );
        assert_eq!(
            fmi2["evaluations"], rigid["evaluations"],
            "gravity {gravity}: FMI 2.0"
        );
        let evaluations = |v: &serde_json::Value| v["evaluations"].clone();
        assert!(evaluations(&rigid).as_array().is_some_and(|e| e.len() >= 4));
        assert_eq!(
            evaluations(&shm),
            evaluations(&rigid),
            "gravity {gravity}: shm"
        );
        assert_eq!(
            evaluations(&inproc),
            evaluations(&rigid),
            "gravity {gravity}: inproc"
        );
        assert_eq!(shm["front"], rigid["front"]);
        // The result names the FMU, absolute, and the default mapping it used.
        let recorded = &shm["config"]["study"]["fmu"];
        assert!(
            recorded["file"].as_str().unwrap().ends_with("/paper.fmu"),
            "{recorded}"
        );
        assert_eq!(recorded["map"]["tau"], "tau[{i}]");
    }
    assert_eq!(
        leftovers(tmp.path()),
        Vec::<String>::new(),
        "extracted FMUs left behind"
    );
}

#[test]
fn a_wrong_fmu_is_refused_before_anything_starts() {
    let dir = tempfile::tempdir().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let paper = export(dir.path(), "paper", "paper-6dof");
    let single = export(dir.path(), "single", "single-joint");
    let edited = |name: &str, edit: Edit| {
        let to = dir.path().join(format!("{name}.fmu"));
        rezip(&paper, &to, edit);
        to
    };
    let description = |from: &'static str, to: &'static str| {
        move |name: &str, bytes: Vec<u8>| {
            if name == "modelDescription.xml" {
                let xml = String::from_utf8(bytes).unwrap();
                assert!(xml.contains(from), "{from}");
                Some((name.to_string(), xml.replacen(from, to, 1).into_bytes()))
            } else {
                Some((name.to_string(), bytes))
            }
        }
    };
    let output = edited(
        "output",
        &description(
            r#"valueReference="1000" causality="input""#,
            r#"valueReference="1000" causality="output""#,
        ),
    );
    let no_binary = edited("no-binary", &|name, bytes| {
        (!name.ends_with(".so")).then(|| (name.to_string(), bytes))
    });
    let other_platform = edited("arm64", &|name, bytes| {
        Some((name.replace("x86_64-linux", "aarch64-linux"), bytes))
    });
    let bad_xml = edited(
        "bad-xml",
        &description("</ModelStructure>", "</Modelstructure>"),
    );
    let fmi1 = edited(
        "fmi1",
        &description(r#"fmiVersion="3.0""#, r#"fmiVersion="1.0""#),
    );
    let not_zip = dir.path().join("not-a-zip.fmu");
    std::fs::write(&not_zip, "this is not an FMU").unwrap();
    let map = dir.path().join("map.toml");
    std::fs::write(
        &map,
        format!(
            "[study.fmu]\nfile = {:?}\n[study.fmu.map]\ntau = \"torque[{{i}}]\"\n",
            paper.display()
        ),
    )
    .unwrap();
    let p = |f: &Path| f.to_str().unwrap().to_string();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["--plant-fmu".into(), p(&single)],
            "study.fmu: the FMU `single-joint` has no variable `tau[2]` (a joint torque, study.fmu.map.tau); the arm has 6 joints",
        ),
        (
            vec!["--plant-fmu".into(), p(&output)],
            "`tau[1]` of the FMU `paper-6dof` has causality `output`: it must be input",
        ),
        (
            vec!["--plant-fmu".into(), p(&no_binary)],
            "has no binary for this platform",
        ),
        (
            vec!["--plant-fmu".into(), p(&other_platform)],
            "binaries/x86_64-linux/cosim_arm.so is missing (an FMU for x86_64 Linux is needed)",
        ),
        (vec!["--plant-fmu".into(), p(&bad_xml)], "not well-formed XML"),
        (
            vec!["--plant-fmu".into(), p(&fmi1)],
            "is FMI 1.0: only FMI 2.0 and 3.0 co-simulation FMUs can be plants",
        ),
        (
            vec!["--plant-fmu".into(), p(&not_zip)],
            "is not an FMU: an FMU is a zip file",
        ),
        (
            vec!["--plant-fmu".into(), p(&dir.path().join("missing.fmu"))],
            "cannot open the FMU",
        ),
        (
            vec!["--config".into(), p(&map)],
            "has no variable `torque[1]` (a joint torque, study.fmu.map.tau)",
        ),
        (
            vec![
                "--plant-fmu".into(),
                p(&paper),
                "--plant-cmd".into(),
                "true".into(),
            ],
            "ensemble.plant_cmd: and study.fmu both give the plant",
        ),
        (
            vec![
                "--plant-fmu".into(),
                p(&paper),
                "--plant-engine".into(),
                "rapier".into(),
            ],
            "cannot be used with",
        ),
    ];
    for (flags, want) in &cases {
        let out_dir = dir.path().join("never");
        let mut args = vec!["run", "--arm", "paper-6dof", "--quiet", "--out"];
        args.push(out_dir.to_str().unwrap());
        args.extend(flags.iter().map(String::as_str));
        let out = cosim(&args, tmp.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{flags:?} ran");
        assert!(
            err.contains(want),
            "{flags:?}: expected {want:?} in:\n{err}"
        );
        assert!(!out_dir.exists(), "{flags:?} wrote {}", out_dir.display());
    }
    assert_eq!(
        leftovers(tmp.path()),
        Vec::<String>::new(),
        "extracted FMUs left behind"
    );
}

#[test]
fn an_instance_that_fails_mid_episode_is_a_diverged_lane_on_every_transport() {
    // Under the largest gravity there is, the arm's state overflows in the first step:
    // the FMU returns fmi3Error, the lane reads NaN and counts as diverged, as the
    // built-in plant's lane does whose state turns non-finite.
    let dir = tempfile::tempdir().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let fmu = export(dir.path(), "paper", "paper-6dof");
    let gravity = format!("0,{:e},0", -f64::MAX);
    let run = |name: &str, extra: &[&str]| {
        let mut flags = vec!["--gravity", gravity.as_str()];
        flags.extend_from_slice(extra);
        study(&dir.path().join(name), tmp.path(), &flags)
    };
    let fmu = fmu.to_str().unwrap();
    let (rigid, _) = run("rigid", &["--transport", "inproc"]);
    let (shm, _) = run(
        "shm",
        &["--plant-fmu", fmu, "--transport", "shm", "--workers", "2"],
    );
    let (inproc, said) = run("inproc", &["--plant-fmu", fmu, "--transport", "inproc"]);
    // The plant says why, in the FMU's words.
    assert!(
        said.contains("lane 0: fmi3DoStep failed at t = 0 s")
            && said.contains("the FMU said: Error [logStatusError]")
            && said.contains("became non-finite"),
        "{said}"
    );
    let evaluations = rigid["evaluations"].as_array().unwrap();
    assert!(
        evaluations.iter().all(|e| e["status"] == "diverged"),
        "{}",
        rigid["evaluations"]
    );
    assert_eq!(shm["evaluations"], rigid["evaluations"]);
    assert_eq!(inproc["evaluations"], rigid["evaluations"]);
    // An FMI 2.0 FMU's printf-like logger reaches the plant's log the same way.
    let fmu2 = export_version(dir.path(), "paper-fmi2", "paper-6dof", "2");
    let (fmi2, said) = run(
        "fmi2",
        &[
            "--plant-fmu",
            fmu2.to_str().unwrap(),
            "--transport",
            "inproc",
        ],
    );
    assert!(
        said.contains("lane 0: fmi2DoStep failed at t = 0 s")
            && said.contains("the FMU said: Error [logStatusError] lane0: fmi2DoStep")
            && said.contains("became non-finite"),
        "{said}"
    );
    assert_eq!(fmi2["evaluations"], rigid["evaluations"]);
    assert_eq!(
        leftovers(tmp.path()),
        Vec::<String>::new(),
        "extracted FMUs left behind"
    );
}

#[test]
fn killed_fmu_plants_are_restarted_and_leave_no_extracted_fmu_behind() {
    // `cosim stress` with the FMU as the plant: plant and controller processes killed with
    // SIGKILL mid-run are restarted, every episode comes back with the fault-free
    // in-process numbers, and a killed plant's extracted FMU (which it cannot remove
    // itself) is removed by the plant that replaces it.
    let dir = tempfile::tempdir().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let fmu = export(dir.path(), "paper", "paper-6dof");
    let out = ok(
        cosim(
            &[
                "stress",
                "--plant-fmu",
                fmu.to_str().unwrap(),
                "--workers",
                "2",
                "--lanes",
                "4",
                "--episodes",
                "30",
                "--kills",
                "4",
                "--json",
            ],
            tmp.path(),
        ),
        "cosim stress --plant-fmu",
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for (key, want) in [
        ("completed", 30),
        ("lost", 0),
        ("duplicated", 0),
        ("differing", 0),
        ("kills", 4),
        ("leftover_shm", 0),
        ("leftover_processes", 0),
    ] {
        assert_eq!(report[key], want, "{key}: {report}");
    }
    assert_eq!(
        leftovers(tmp.path()),
        Vec::<String>::new(),
        "extracted FMUs left behind"
    );
}
