//! `FmuPlant` (feature `import`): cosim's own FMU as a plant follows the built-in rigid
//! plant bit for bit, lane by lane over two episodes; malformed FMUs are refused before
//! anything is loaded, naming what is wrong; a lane whose FMU refuses a step reads NaN
//! until it is reset.
#![allow(clippy::unwrap_used)] // a test that cannot unwrap has failed, with its message

use cosim_fmu::import::{FmuMap, FmuPlant, Names, ResetMethod};
use cosim_fmu::layout::{
    instantiation_token, model_description, DescriptionOptions, Resource, ARM_RESOURCE,
    MODEL_IDENTIFIER, PLATFORM,
};
use cosim_model::model::ArmModel;
use cosim_plant::{Plant, RigidArm, RigidOptions};
use std::path::Path;

/// An extracted FMU of `arm` in `dir`, as `cosim export fmu` lays it out; the binary is the
/// cdylib cargo built beside this test.
fn fmu_dir(dir: &Path, arm: ArmModel, gravity: [f64; 3]) {
    let resource = Resource { arm, gravity };
    let json = resource.to_json();
    let xml = model_description(
        &resource,
        &instantiation_token(&json),
        &DescriptionOptions::default(),
    );
    std::fs::create_dir_all(dir.join("resources")).unwrap();
    std::fs::create_dir_all(dir.join("binaries").join(PLATFORM)).unwrap();
    std::fs::write(dir.join("modelDescription.xml"), xml).unwrap();
    std::fs::write(dir.join("resources").join(ARM_RESOURCE), json).unwrap();
    let exe = std::env::current_exe().unwrap();
    let so = exe.parent().unwrap().join("libcosim_fmu.so");
    assert!(
        so.is_file(),
        "{} is missing: cargo builds it with the crate's tests",
        so.display()
    );
    let target = dir
        .join("binaries")
        .join(PLATFORM)
        .join(format!("{MODEL_IDENTIFIER}.so"));
    std::fs::copy(so, target).unwrap();
}

fn torques(model: &ArmModel, lanes: usize, n: usize) -> Vec<f64> {
    let dof = model.dof();
    (0..lanes * dof)
        .map(|k| {
            let (l, j) = (k / dof, k % dof);
            let phase = 0.011 * n as f64 * (j + 1) as f64 + 0.7 * l as f64;
            0.15 * model.joints[j].torque_limit * phase.sin()
        })
        .collect()
}

#[test]
fn the_arms_fmu_as_a_plant_follows_the_rigid_plant_bit_for_bit() {
    // Each way of resetting a lane, and two FMU steps per control period against two RK4
    // steps; the third episode starts where the first did, so a saved state is restored.
    for (can_save, substeps) in [(true, 1), (false, 1), (true, 2)] {
        let dir = tempfile::tempdir().unwrap();
        let model = ArmModel::paper_6dof();
        fmu_dir(dir.path(), model.clone(), [0.0; 3]);
        if !can_save {
            let path = dir.path().join("modelDescription.xml");
            let xml = std::fs::read_to_string(&path).unwrap();
            let off = xml.replacen(
                r#"canGetAndSetFMUState="true""#,
                r#"canGetAndSetFMUState="false""#,
                1,
            );
            assert_ne!(xml, off);
            std::fs::write(path, off).unwrap();
        }
        let case = format!("state saved: {can_save}, substeps {substeps}");
        let mut fmu = FmuPlant::open_dir(dir.path(), 6, &FmuMap::default(), substeps).unwrap();
        let (method, said) = if can_save {
            (ResetMethod::RestoreState, "restoring its saved state")
        } else {
            (ResetMethod::Reinitialise, "re-initialisation")
        };
        assert_eq!(fmu.reset_method(), method, "{case}");
        assert!(
            fmu.name().starts_with("paper-6dof (FMU, reset by "),
            "{}",
            fmu.name()
        );
        assert!(fmu.name().contains(said), "{}", fmu.name());
        let options = RigidOptions {
            substeps,
            ..RigidOptions::default()
        };
        let mut rigid = RigidArm::new(model.clone(), options).unwrap();
        let (lanes, dof, dt) = (5, 6, 1e-3);
        let episodes = [
            (0, [0.0, 0.0, -9.81]),
            (1, [0.0, -9.81, 0.0]),
            (0, [0.0, 0.0, -9.81]),
        ];
        for (episode, (start, gravity)) in episodes.into_iter().enumerate() {
            for p in [&mut fmu as &mut dyn Plant, &mut rigid] {
                p.set_gravity(gravity).unwrap();
                p.set_lanes(lanes).unwrap();
                for l in 0..lanes {
                    let q0: Vec<f64> = (0..dof).map(|j| 0.05 * (l + j + start) as f64).collect();
                    p.reset_lane(l, &q0, &[0.0; 6]);
                }
            }
            let n = lanes * dof;
            let (mut a, mut ad, mut b, mut bd) =
                (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            for step in 0..300 {
                let tau = torques(&model, lanes, step);
                fmu.step(&tau, dt);
                rigid.step(&tau, dt);
                fmu.read_state(&mut a, &mut ad);
                rigid.read_state(&mut b, &mut bd);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(
                    bits(&a),
                    bits(&b),
                    "{case}, episode {episode}, step {step}: q"
                );
                assert_eq!(
                    bits(&ad),
                    bits(&bd),
                    "{case}, episode {episode}, step {step}: qd"
                );
            }
            assert!(a.iter().all(|v| v.is_finite()));
        }
    }
}

#[test]
fn the_mapping_table_names_the_variables_and_its_errors_name_them() {
    let dir = tempfile::tempdir().unwrap();
    fmu_dir(dir.path(), ArmModel::single_joint(), [0.0; 3]);
    // The default names, spelt as a list, map the same variables.
    let listed = FmuMap {
        tau: Names::List(vec!["tau[1]".into()]),
        gravity: Some(Names::Pattern("gravity[{i}]".into())),
        ..FmuMap::default()
    };
    let mut fmu = FmuPlant::open_dir(dir.path(), 1, &listed, 1).unwrap();
    fmu.set_lanes(1).unwrap();
    fmu.reset_lane(0, &[0.3], &[0.0]);
    let (mut q, mut qd) = ([0.0], [0.0]);
    fmu.read_state(&mut q, &mut qd);
    assert_eq!(q, [0.3]);
    let refused = |table: FmuMap| FmuPlant::open_dir(dir.path(), 1, &table, 1).unwrap_err().0;
    let cases = [
        (
            FmuMap {
                tau: Names::Pattern("torque[{i}]".into()),
                ..FmuMap::default()
            },
            "has no variable `torque[1]` (a joint torque, study.fmu.map.tau)",
        ),
        (
            FmuMap {
                q: Names::Pattern("qd[{i}]".into()),
                ..FmuMap::default()
            },
            "`qd[1]` is mapped twice, as q and as qd",
        ),
        (
            FmuMap {
                q: Names::Pattern("tau[{i}]".into()),
                ..FmuMap::default()
            },
            "`tau[1]` is mapped twice",
        ),
        (
            FmuMap {
                q: Names::Pattern("q0[{i}]".into()),
                ..FmuMap::default()
            },
            "`q0[1]` of the FMU `single-joint` has causality `parameter`: it must be output",
        ),
        (
            FmuMap {
                q: Names::List(vec!["q[1]".into(), "q[2]".into()]),
                ..FmuMap::default()
            },
            "study.fmu.map.q lists 2 names: it needs 1",
        ),
        (
            FmuMap {
                gravity: Some(Names::Pattern("g[{i}]".into())),
                ..FmuMap::default()
            },
            "has no variable `g[1]` (gravity, study.fmu.map.gravity)",
        ),
    ];
    for (table, want) in cases {
        let e = refused(table);
        assert!(e.contains(want), "expected {want:?} in {e:?}");
    }
    let e = FmuPlant::open_dir(dir.path(), 1, &FmuMap::default(), 0)
        .unwrap_err()
        .0;
    assert!(e.contains("0 FMU steps per control period"), "{e}");
}

#[test]
fn a_lane_whose_fmu_refuses_a_step_reads_nan_until_reset() {
    let dir = tempfile::tempdir().unwrap();
    let model = ArmModel::single_joint();
    fmu_dir(dir.path(), model, [0.0; 3]);
    let mut fmu = FmuPlant::open_dir(dir.path(), 1, &FmuMap::default(), 1).unwrap();
    fmu.set_lanes(2).unwrap();
    let (mut q, mut qd) = ([0.0; 2], [0.0; 2]);
    fmu.read_state(&mut q, &mut qd);
    assert!(
        q.iter().all(|v| v.is_nan()),
        "lanes not reset read NaN: {q:?}"
    );
    fmu.reset_lane(0, &[0.1], &[0.0]);
    fmu.reset_lane(1, &[0.2], &[0.0]);
    fmu.step(&[1.0, f64::NAN], 1e-3);
    fmu.read_state(&mut q, &mut qd);
    assert!(q[0].is_finite() && q[1].is_nan(), "{q:?}");
    fmu.step(&[1.0, 1.0], 1e-3);
    fmu.read_state(&mut q, &mut qd);
    assert!(
        q[0].is_finite() && q[1].is_nan(),
        "a failed lane stays failed: {q:?}"
    );
    fmu.reset_lane(1, &[0.2], &[0.0]);
    fmu.read_state(&mut q, &mut qd);
    assert_eq!(q[1], 0.2);
    // An instance that returns fmi3Error mid-episode: under the largest gravity there is,
    // the arm's state overflows. The lane fails, and the plant says why, in the FMU's
    // words.
    fmu.set_gravity([0.0, -f64::MAX, 0.0]).unwrap();
    fmu.reset_lane(1, &[0.2], &[0.0]);
    fmu.step(&[1.0, 1.0], 1e-3);
    fmu.read_state(&mut q, &mut qd);
    assert!(q[0].is_finite() && q[1].is_nan(), "{q:?}");
    let (why, failures) = fmu.last_failure().unwrap();
    assert_eq!(failures, 2);
    assert!(
        why.contains("lane 1: fmi3DoStep failed at t = 0 s")
            && why.contains("the FMU said: Error")
            && why.contains("became non-finite"),
        "{why}"
    );
    // A plant without gravity parameters would refuse gravity; this one has them.
    assert!(fmu.set_gravity([0.0, 0.0, -9.81]).is_ok());
}

/// A change to an extracted FMU.
type Edit<'a> = Box<dyn Fn(&Path) + 'a>;

#[test]
fn malformed_fmus_are_refused_naming_what_is_wrong() {
    let refused = |edit: &dyn Fn(&Path), dof: usize| -> String {
        let dir = tempfile::tempdir().unwrap();
        fmu_dir(dir.path(), ArmModel::paper_6dof(), [0.0; 3]);
        edit(dir.path());
        FmuPlant::open_dir(dir.path(), dof, &FmuMap::default(), 1)
            .unwrap_err()
            .0
    };
    let md = |dir: &Path, from: &str, to: &str| {
        let path = dir.join("modelDescription.xml");
        let xml = std::fs::read_to_string(&path).unwrap();
        assert!(xml.contains(from), "{from}");
        std::fs::write(path, xml.replacen(from, to, 1)).unwrap();
    };
    let cases: Vec<(Edit, usize, &str)> = vec![
        (
            Box::new(|_| {}),
            5,
            "has an input `tau[6]`: it has more joints than the arm's 5",
        ),
        (Box::new(|_| {}), 7, "has no variable `tau[7]`"),
        (
            Box::new(|d| {
                md(
                    d,
                    r#"valueReference="1000" causality="input""#,
                    r#"valueReference="1000" causality="output""#,
                )
            }),
            6,
            "`tau[1]` of the FMU `paper-6dof` has causality `output`: it must be input",
        ),
        (
            Box::new(|d| {
                md(
                    d,
                    r#"name="q[2]" valueReference="2001""#,
                    r#"name="angle2" valueReference="2001""#,
                )
            }),
            6,
            "has no variable `q[2]` (a joint angle",
        ),
        (
            Box::new(|d| md(d, r#"fmiVersion="3.0""#, r#"fmiVersion="1.0""#)),
            6,
            "is FMI 1.0: only FMI 2.0 and 3.0 co-simulation FMUs can be plants",
        ),
        (
            Box::new(|d| md(d, "<CoSimulation ", "<ModelExchange ")),
            6,
            "offers no co-simulation",
        ),
        (
            Box::new(|d| md(d, "</ModelStructure>", "</Modelstructure>")),
            6,
            "not well-formed XML",
        ),
        (
            Box::new(|d| {
                std::fs::remove_file(d.join("binaries/x86_64-linux/cosim_arm.so")).unwrap()
            }),
            6,
            "has no binary for this platform",
        ),
        (
            Box::new(|d| std::fs::remove_file(d.join("modelDescription.xml")).unwrap()),
            6,
            "modelDescription.xml",
        ),
    ];
    for (edit, dof, want) in &cases {
        let e = refused(edit.as_ref(), *dof);
        assert!(e.contains(want), "expected {want:?} in {e:?}");
    }
    // A description whose token is not the resources' loads, but no lane instantiates.
    let dir = tempfile::tempdir().unwrap();
    fmu_dir(dir.path(), ArmModel::paper_6dof(), [0.0; 3]);
    md(
        dir.path(),
        r#"instantiationToken="cosim-fmu-"#,
        r#"instantiationToken="other-"#,
    );
    let mut fmu = FmuPlant::open_dir(dir.path(), 6, &FmuMap::default(), 1).unwrap();
    assert!(fmu.set_lanes(1).is_err());
}

#[test]
fn oversized_fmus_are_refused_before_they_are_extracted_or_read() {
    use std::io::Write;
    // More files than an FMU needs: refused from the zip's directory, nothing extracted.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("many.fmu");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    for i in 0..=cosim_fmu::import::MAX_FMU_ENTRIES {
        zip.start_file(format!("f{i}"), zip::write::SimpleFileOptions::default())
            .unwrap();
    }
    zip.finish().unwrap();
    let e = FmuPlant::open(&path, 6, &FmuMap::default(), 1)
        .unwrap_err()
        .0;
    assert!(e.contains("more than an FMU needs"), "{e}");
    // A model description larger than any FMU's: refused before it is read.
    let big = tempfile::tempdir().unwrap();
    let mut md = std::fs::File::create(big.path().join("modelDescription.xml")).unwrap();
    let block = vec![b' '; 1 << 20];
    for _ in 0..=(cosim_fmu::import::MAX_DESCRIPTION_BYTES >> 20) {
        md.write_all(&block).unwrap();
    }
    drop(md);
    let e = FmuPlant::open_dir(big.path(), 6, &FmuMap::default(), 1)
        .unwrap_err()
        .0;
    assert!(e.contains("more than a model description may be"), "{e}");
}
