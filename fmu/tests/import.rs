//! `FmuPlant` (feature `import`): cosim's own FMU as a plant follows the built-in rigid
//! plant bit for bit, lane by lane over two episodes; malformed FMUs are refused before
//! anything is loaded, naming what is wrong; a lane whose FMU refuses a step reads NaN
//! until it is reset.
#![allow(clippy::unwrap_used)] // a test that cannot unwrap has failed, with its message

use cosim_fmu::import::FmuPlant;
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
    let dir = tempfile::tempdir().unwrap();
    let model = ArmModel::paper_6dof();
    fmu_dir(dir.path(), model.clone(), [0.0; 3]);
    let mut fmu = FmuPlant::open_dir(dir.path(), 6).unwrap();
    assert_eq!(fmu.name(), "paper-6dof (FMU)");
    let mut rigid = RigidArm::new(model.clone(), RigidOptions::default()).unwrap();
    let (lanes, dof, dt) = (5, 6, 1e-3);
    for (episode, gravity) in [[0.0, 0.0, -9.81], [0.0, -9.81, 0.0]]
        .into_iter()
        .enumerate()
    {
        for p in [&mut fmu as &mut dyn Plant, &mut rigid] {
            p.set_gravity(gravity).unwrap();
            p.set_lanes(lanes).unwrap();
            for l in 0..lanes {
                let q0: Vec<f64> = (0..dof).map(|j| 0.05 * (l + j + episode) as f64).collect();
                p.reset_lane(l, &q0, &[0.0; 6]);
            }
        }
        let n = lanes * dof;
        let (mut a, mut ad, mut b, mut bd) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for step in 0..500 {
            let tau = torques(&model, lanes, step);
            fmu.step(&tau, dt);
            rigid.step(&tau, dt);
            fmu.read_state(&mut a, &mut ad);
            rigid.read_state(&mut b, &mut bd);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a), bits(&b), "episode {episode}, step {step}: q");
            assert_eq!(bits(&ad), bits(&bd), "episode {episode}, step {step}: qd");
        }
        assert!(a.iter().all(|v| v.is_finite()));
    }
}

#[test]
fn a_lane_whose_fmu_refuses_a_step_reads_nan_until_reset() {
    let dir = tempfile::tempdir().unwrap();
    let model = ArmModel::single_joint();
    fmu_dir(dir.path(), model, [0.0; 3]);
    let mut fmu = FmuPlant::open_dir(dir.path(), 1).unwrap();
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
        FmuPlant::open_dir(dir.path(), dof).unwrap_err().0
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
            "has no variable `q[2]` (a joint angle)",
        ),
        (
            Box::new(|d| md(d, r#"fmiVersion="3.0""#, r#"fmiVersion="2.0""#)),
            6,
            "is FMI 2.0",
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
    let mut fmu = FmuPlant::open_dir(dir.path(), 6).unwrap();
    assert!(fmu.set_lanes(1).is_err());
}
