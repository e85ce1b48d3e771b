//! Tests of URDF import and export: round trips, a ROS-style file, typed errors.

use super::*;
use crate::dynamics::{InverseDynamics, RneaOptions};
use crate::kinematics::{Chain, Frame};
use crate::model::ArmModel;
use rand::{Rng, SeedableRng};

fn same_kinematics_and_inertia(a: &ArmModel, b: &ArmModel) {
    let (ca, cb) = (Chain::new(a).unwrap(), Chain::new(b).unwrap());
    let (ia, ib) = (
        InverseDynamics::new(a, RneaOptions::default()).unwrap(),
        InverseDynamics::new(b, RneaOptions::default()).unwrap(),
    );
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    for _ in 0..20 {
        let q: Vec<f64> = (0..a.dof()).map(|_| rng.random_range(-3.0..3.0)).collect();
        let (fa, fb) = (ca.fk_frame(&q), cb.fk_frame(&q));
        assert!(
            (fa.pos - fb.pos).amax() < 1e-9 && (fa.rot - fb.rot).amax() < 1e-9,
            "fk differs at {q:?}"
        );
        let (ma, mb) = (ia.mass_matrix(&q).unwrap(), ib.mass_matrix(&q).unwrap());
        assert!(
            ma.iter().zip(&mb).all(|(x, y)| (x - y).abs() < 1e-9),
            "mass matrix differs at {q:?}"
        );
        let qd: Vec<f64> = (0..a.dof()).map(|_| rng.random_range(-2.0..2.0)).collect();
        let (mut ta, mut tb) = (vec![0.0; a.dof()], vec![0.0; a.dof()]);
        ia.torques(&q, &qd, &q, &mut ta).unwrap();
        ib.torques(&q, &qd, &q, &mut tb).unwrap();
        assert!(
            ta.iter().zip(&tb).all(|(x, y)| (x - y).abs() < 1e-9),
            "torques differ"
        );
    }
    for (ja, jb) in a.joints.iter().zip(&b.joints) {
        assert!((ja.link.mass - jb.link.mass).abs() < 1e-9);
        assert!(
            (ja.range[0] - jb.range[0]).abs() < 1e-12 && (ja.range[1] - jb.range[1]).abs() < 1e-12
        );
        assert_eq!(
            (ja.damping, ja.armature, ja.torque_limit, ja.speed_limit),
            (jb.damping, jb.armature, jb.torque_limit, jb.speed_limit)
        );
    }
}

#[test]
fn built_in_model_round_trips_through_urdf() {
    for m in [ArmModel::paper_6dof(), ArmModel::single_joint()] {
        let text = to_urdf_string(&m);
        let back = from_urdf_str(&text, &UrdfImport::default()).unwrap();
        same_kinematics_and_inertia(&m, &back);
        // The D-H rows come back as they were.
        for (ja, jb) in m.joints.iter().zip(&back.joints) {
            let (x, y) = (ja.placement.dh().unwrap(), jb.placement.dh().unwrap());
            assert!(
                (x.alpha - y.alpha).abs() < 1e-9
                    && (x.a - y.a).abs() < 1e-9
                    && (x.d - y.d).abs() < 1e-9,
                "{x:?} vs {y:?}"
            );
        }
    }
}

#[test]
fn a_ros_style_urdf_with_offsets_and_fixed_links_imports() {
    // z-up base, joint 1 at 0.1 m height, a shoulder offset along y, a fixed flange.
    let urdf = r#"<robot name="two">
      <link name="base"/>
      <link name="l1"><inertial><origin xyz="0 0 0.05"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
      <link name="l2"><inertial><origin xyz="0.2 0 0"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
      <link name="flange"><inertial><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
      <joint name="j1" type="revolute"><origin xyz="0 0 0.1"/><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="2"/><dynamics damping="0.3"/></joint>
      <joint name="j2" type="revolute"><origin xyz="0 0.05 0.2" rpy="1.5707963267948966 0 0"/><parent link="l1"/><child link="l2"/><axis xyz="0 0 -1"/><limit lower="-2" upper="2" effort="5" velocity="2"/></joint>
      <joint name="fl" type="fixed"><origin xyz="0.4 0 0" rpy="0 0.3 0"/><parent link="l2"/><child link="flange"/></joint>
    </robot>"#;
    let m = from_urdf_str(
        urdf,
        &UrdfImport {
            default_armature: 0.01,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(m.dof(), 2);
    assert_eq!(m.joints[0].damping, 0.3);
    assert_eq!(m.joints[1].armature, 0.01);
    assert!(
        (m.joints[1].link.mass - 2.5).abs() < 1e-12,
        "flange merged into link 2"
    );
    // FK agrees with composing the URDF transforms directly.
    let c = Chain::new(&m).unwrap();
    for q in [[0.0, 0.0], [0.7, -1.1], [-2.0, 1.5]] {
        let f = Frame::from_xyz_rpy([0.0, 0.0, 0.1], [0.0; 3])
            .compose(&Frame::from_xyz_rpy([0.0; 3], [0.0, 0.0, q[0]]))
            .compose(&Frame::from_xyz_rpy(
                [0.0, 0.05, 0.2],
                [std::f64::consts::FRAC_PI_2, 0.0, 0.0],
            ))
            .compose(&Frame::from_xyz_rpy([0.0; 3], [0.0, 0.0, -q[1]]))
            .compose(&Frame::from_xyz_rpy([0.4, 0.0, 0.0], [0.0, 0.3, 0.0]));
        let g = c.fk_frame(&q);
        assert!(
            (f.pos - g.pos).amax() < 1e-12 && (f.rot - g.rot).amax() < 1e-12,
            "{q:?}: {} vs {}",
            f.pos,
            g.pos
        );
    }
    // Re-export and import: same again.
    let back = from_urdf_str(&to_urdf_string(&m), &UrdfImport::default()).unwrap();
    same_kinematics_and_inertia(&m, &back);
}

#[test]
fn bad_urdfs_are_typed_errors() {
    let prismatic = r#"<robot name="p"><link name="a"/><link name="b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
      <joint name="slide" type="prismatic"><parent link="a"/><child link="b"/><axis xyz="1 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    assert!(matches!(
        from_urdf_str(prismatic, &UrdfImport::default()),
        Err(UrdfError::UnsupportedJoint { .. })
    ));
    // Joint 1's axis along base x but offset in y: base x never meets it.
    let skew = prismatic.replace("prismatic", "revolute").replace(
        "<axis xyz=\"1 0 0\"/>",
        "<axis xyz=\"1 0 0\"/><origin xyz=\"0 0.2 0.3\"/>",
    );
    // No D-H row fits it; it loads placed by its URDF origin, with the same FK.
    let m = from_urdf_str(&skew, &UrdfImport::default()).unwrap();
    assert!(m.joints[0].placement.dh().is_none());
    let chain = crate::kinematics::Chain::new(&m).unwrap();
    for q in [0.0, 0.7, -2.0] {
        // Rotation about x through (0, 0.2, 0.3): the child origin stays at the pivot.
        let f = chain.fk_frame(&[q]);
        assert!((f.pos - nalgebra::Vector3::new(0.0, 0.2, 0.3)).norm() < 1e-12);
        let want = nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::x_axis(), q);
        assert!((f.rot - want.matrix()).amax() < 1e-12, "{q}");
    }
    let no_effort = prismatic
        .replace("prismatic", "revolute")
        .replace("effort=\"1\"", "effort=\"0\"")
        .replace("<axis xyz=\"1 0 0\"/>", "<axis xyz=\"0 0 1\"/>");
    // No effort: kinematics loads it, a simulation names what is missing.
    let model = from_urdf_str(&no_effort, &UrdfImport::default()).unwrap();
    assert_eq!(model.joints[0].torque_limit, 0.0);
    let err = model.validate().unwrap_err().to_string();
    assert!(err.contains("slide") && err.contains("effort"), "{err}");
    assert!(matches!(
        from_urdf_str("<robot", &UrdfImport::default()),
        Err(UrdfError::Parse(_))
    ));
}
