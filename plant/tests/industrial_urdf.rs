//! A URDF in the forms industrial support packages ship (tests/data/industrial_6r.urdf):
//! `base` and `tool0` leaves, effort="0", no inertials, a printed 1.5708 for pi/2. It loads
//! for kinematics with `--tip tool0`; its FK equals one composed here from the file's joint
//! origins alone; it has a closed-form IK; a simulation refuses it, saying what is missing.

#![allow(clippy::unwrap_used)]

use cosim_model::dynamics::{InverseDynamics, RneaOptions};
use cosim_model::kinematics::{Chain, Frame, IkOptions, IkSolver};
use cosim_model::model::ArmModel;
use cosim_model::model_file::load_model_with;
use cosim_model::urdf::UrdfImport;
use cosim_plant::{RapierArm, RapierOptions};
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

fn file() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/industrial_6r.urdf")
}

fn load(tip: Option<&str>) -> Result<ArmModel, String> {
    let opts = UrdfImport {
        tip_link: tip.map(String::from),
        ..UrdfImport::default()
    };
    load_model_with(&file(), &opts).map_err(|e| e.to_string())
}

/// FK from the file's joint origins: `Π origin_i · Rot(axis_i, q_i)`, then the fixed
/// joints to `tool0`, read with urdf-rs and composed with nalgebra (none of the import's
/// D-H rows).
fn independent_fk(q: &[f64]) -> Isometry3<f64> {
    independent_fk_of(&std::fs::read_to_string(file()).unwrap(), q)
}

fn independent_fk_of(text: &str, q: &[f64]) -> Isometry3<f64> {
    let robot = urdf_rs::read_from_string(text).unwrap();
    let by_child = |child: &str| robot.joints.iter().find(|j| j.child.link == child).unwrap();
    let mut chain = Vec::new();
    let mut at = "tool0".to_string();
    while at != "base_link" {
        let j = by_child(&at);
        chain.push(j.clone());
        at = j.parent.link.clone();
    }
    chain.reverse();
    let mut t = Isometry3::identity();
    let mut k = 0;
    for j in &chain {
        let [x, y, z] = j.origin.xyz.0;
        let [r, p, w] = j.origin.rpy.0;
        t *= Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_euler_angles(r, p, w),
        );
        if j.joint_type == urdf_rs::JointType::Revolute {
            let axis = Unit::new_normalize(Vector3::from(j.axis.xyz.0));
            t *= UnitQuaternion::from_axis_angle(&axis, q[k]);
            k += 1;
        }
    }
    t
}

#[test]
fn it_needs_a_tip_and_says_how_to_give_one() {
    let err = load(None).unwrap_err();
    assert!(
        err.contains("--tip") && err.contains("tool0") && err.contains("base"),
        "{err}"
    );
}

#[test]
fn it_loads_for_kinematics_and_its_fk_matches_the_file() {
    let model = load(Some("tool0")).unwrap();
    assert_eq!(model.dof(), 6);
    let chain = Chain::new(&model).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..200 {
        let q: Vec<f64> = (0..6)
            .map(|i| rng.random_range(chain.lower()[i]..chain.upper()[i]))
            .collect();
        let ours = chain.fk(&q);
        let theirs = independent_fk(&q);
        let dp = (ours.translation.vector - theirs.translation.vector).norm();
        let dr = ours.rotation.angle_to(&theirs.rotation);
        assert!(dp < 1e-12 && dr < 1e-12, "{q:?}: {dp:e} m, {dr:e} rad");
    }
}

#[test]
fn its_ik_is_closed_form_and_every_branch_reaches_the_pose() {
    let model = load(Some("tool0")).unwrap();
    let chain = Chain::new(&model).unwrap();
    let ik = IkSolver::new(chain.clone(), IkOptions::default());
    assert!(ik.uses_closed_form());
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for _ in 0..200 {
        let q: Vec<f64> = (0..6)
            .map(|i| rng.random_range(chain.lower()[i]..chain.upper()[i]))
            .collect();
        let target = Frame::from_isometry(&independent_fk(&q));
        let all = ik.solve_all(&target, &chain.mid_range()).unwrap();
        assert!(!all.is_empty(), "{q:?}");
        for s in &all {
            let got = independent_fk(&s.q);
            let want = target.to_isometry();
            assert!((got.translation.vector - want.translation.vector).norm() < 1e-9);
            assert!(got.rotation.angle_to(&want.rotation) < 1e-9);
        }
    }
}

#[test]
fn a_simulation_refuses_it_naming_the_joint_and_the_missing_data() {
    let model = load(Some("tool0")).unwrap();
    let err = InverseDynamics::new(&model, RneaOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("joint 0") && err.contains("<inertial>"),
        "{err}"
    );
    // With inertials, the torque limits are still missing.
    let mut m = model.clone();
    for j in &mut m.joints {
        j.link = cosim_model::model::LinkInertia::rod_along_x(0.03, 0.2, 2700.0);
    }
    assert!(InverseDynamics::new(&m, RneaOptions::default()).is_ok());
    let err = RapierArm::new(m, RapierOptions::default())
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("joint 0") && err.contains("effort"), "{err}");
}

#[test]
fn a_base_link_starts_the_chain_there() {
    let with = |base: &str| {
        load_model_with(
            &file(),
            &UrdfImport {
                tip_link: Some("tool0".into()),
                base_link: Some(base.into()),
                ..UrdfImport::default()
            },
        )
        .map_err(|e| e.to_string())
    };
    assert_eq!(with("base_link").unwrap(), load(Some("tool0")).unwrap());
    assert_eq!(with("link_1").unwrap().dof(), 5);
    let err = with("base").unwrap_err();
    assert!(err.contains("not on the way"), "{err}");
    let err = with("nowhere").unwrap_err();
    assert!(err.contains("does not exist"), "{err}");
}

#[test]
fn a_base_frame_off_joint_1s_axis_loads_placed_by_its_origins() {
    // Joint 1's axis 9.8 mm off the base frame's x axis (as in a KUKA KR210's file): no
    // modified D-H row fits, so every joint is placed by its URDF origin.
    let text = std::fs::read_to_string(file()).unwrap().replace(
        r#"<origin xyz="0 0 0.352" rpy="0 0 0"/>"#,
        r#"<origin xyz="0 0.0098 0.352" rpy="0 0 0"/>"#,
    );
    let model = cosim_model::urdf::from_urdf_str(
        &text,
        &UrdfImport {
            tip_link: Some("tool0".into()),
            ..UrdfImport::default()
        },
    )
    .unwrap();
    assert!(model.joints.iter().all(|j| j.placement.dh().is_none()));
    let chain = Chain::new(&model).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for _ in 0..100 {
        let q: Vec<f64> = (0..6)
            .map(|i| rng.random_range(chain.lower()[i]..chain.upper()[i]))
            .collect();
        let (ours, theirs) = (chain.fk(&q), independent_fk_of(&text, &q));
        assert!((ours.translation.vector - theirs.translation.vector).norm() < 1e-12);
        assert!(ours.rotation.angle_to(&theirs.rotation) < 1e-12);
    }
    // Still a spherical wrist with parallel axes 2 and 3: the closed form answers.
    assert!(IkSolver::new(chain, IkOptions::default()).uses_closed_form());
}
