//! The built-in arms: the single-joint rod and the paper's 6-DOF arm as [`ArmModel`]s, and
//! [`BuiltinArm`], the one list of their names that command lines, config files and the
//! coordinator read.

use super::{ArmModel, DhRow, Joint, JointPlacement, LinkGeometry, LinkInertia, Shape};
#[cfg(doc)]
use std::{fmt, str::FromStr};

crate::named_enum! {
    /// A built-in arm, by name: what `--arm` flags and the config's `study.arm` name.
    ///
    /// The names are kebab-case (`single-joint`, `paper-6dof`) in every spelling, all
    /// derived from the one list below ([`crate::named_enum!`]): [`name`],
    /// [`Display`](fmt::Display), [`FromStr`], serde and clap's `ValueEnum`.
    ///
    /// [`name`]: BuiltinArm::name
    pub enum BuiltinArm: "arm" {
        /// [`ArmModel::single_joint`]: one titanium rod on a vertical revolute joint.
        SingleJoint = "single-joint",
        /// [`ArmModel::paper_6dof`]: the paper's 6-DOF arm.
        Paper6Dof = "paper-6dof",
    }
}

impl BuiltinArm {
    /// Every built-in arm, in the order messages list them.
    pub fn all() -> &'static [BuiltinArm] {
        &Self::ALL
    }

    /// The model of this arm.
    pub fn model(self) -> ArmModel {
        match self {
            BuiltinArm::SingleJoint => ArmModel::single_joint(),
            BuiltinArm::Paper6Dof => ArmModel::paper_6dof(),
        }
    }
}

/// A name that is not one of the [`BuiltinArm`]s.
pub type UnknownArm = crate::names::UnknownName;

/// Density of titanium used by the built-in models (kg/m³), §3.1.
pub const TITANIUM_DENSITY: f64 = 4500.0;

impl ArmModel {
    /// The single-joint arm of the paper's title: one titanium rod (radius 20 mm, length
    /// 300 mm, 4500 kg/m³, 1.70 kg) on a revolute joint about the vertical axis, no gravity,
    /// damping 0.05 N·m·s/rad, armature 0.01 kg·m², torque limit 20 N·m, range ±π.
    pub fn single_joint() -> Self {
        Self {
            name: BuiltinArm::SingleJoint.name().into(),
            joints: vec![Joint {
                name: "joint1".into(),
                placement: JointPlacement::Dh(DhRow {
                    alpha: 0.0,
                    a: 0.0,
                    d: 0.0,
                    theta_offset: 0.0,
                }),
                range: [-std::f64::consts::PI, std::f64::consts::PI],
                damping: 0.05,
                armature: 0.01,
                torque_limit: 20.0,
                speed_limit: 6.0,
                link: LinkInertia::rod_along_x(0.02, 0.3, TITANIUM_DENSITY),
                geometry: None,
            }],
            tool: [0.3, 0.0, 0.0],
            tool_rpy: [0.0; 3],
        }
    }
}

/// The armature (reflected motor inertia, kg·m²) of [`ArmModel::paper_6dof`], joints 1-6.
pub const PAPER_6DOF_ARMATURE: [f64; 6] = [0.3, 0.3, 0.2, 0.05, 0.05, 0.05];
/// The viscous joint damping (N·m·s/rad) of [`ArmModel::paper_6dof`], joints 1-6.
pub const PAPER_6DOF_DAMPING: [f64; 6] = [2.0, 2.0, 1.0, 0.2, 0.2, 0.2];
/// The torque limits (N·m) of [`ArmModel::paper_6dof`], joints 1-6.
pub const PAPER_6DOF_TORQUE_LIMIT: [f64; 6] = [20.0, 20.0, 10.0, 2.0, 2.0, 2.0];
/// The speed limits (rad/s) of [`ArmModel::paper_6dof`], joints 1-6.
pub const PAPER_6DOF_SPEED_LIMIT: [f64; 6] = [3.0, 3.0, 3.0, 6.0, 6.0, 6.0];

impl ArmModel {
    /// The paper's 6-DOF arm (§2.1, Table 1), as read in docs/paper.md, readings 1-2: modified D-H
    /// `alpha_{i-1} = 0, -90, 0, -90, +90, -90` deg, `a_{i-1} = 0, 60, 300, 100, 0, 0` mm,
    /// `d_i = 0, 0, 0, 350, 0, 0` mm, no theta offsets, tool 85 mm along z6, joint ranges
    /// from Table 1 (±180, -160..45, ±80, ±180, ±90, ±270 deg).
    ///
    /// Links are titanium (4500 kg/m³, §3.1) made of simple shapes (link frames, mm):
    /// 1 a shoulder block 120 × 80 × 60 centred at (30, 0, -30); 2 a rod r 30 from the
    /// shoulder to the elbow (0 → 300 along x2); 3 a rod r 25 along the elbow offset
    /// (0 → 100 along x3) and the first half of the forearm, a rod r 25 from (100, 25, 0) to
    /// (100, 175, 0); 4 the second half of the forearm, a rod r 20 from z4 = -175 to -30;
    /// 5 the wrist, a sphere r 30 at the wrist centre; 6 the flange and tool, a rod r 15 from
    /// z6 = 30 to 85. Masses, centres and inertias are computed from the shapes exactly.
    ///
    /// Drives: armature [`PAPER_6DOF_ARMATURE`], damping [`PAPER_6DOF_DAMPING`], torque
    /// limits [`PAPER_6DOF_TORQUE_LIMIT`], speed limits [`PAPER_6DOF_SPEED_LIMIT`]; see
    /// ROBOTICS.md for why.
    pub fn paper_6dof() -> Self {
        use std::f64::consts::FRAC_PI_2;
        let deg = std::f64::consts::PI / 180.0;
        let rod = |from: [f64; 3], to: [f64; 3], radius: f64| Shape::Rod { from, to, radius };
        let rows = [
            (0.0, 0.0, 0.0, [-180.0, 180.0]),
            (-FRAC_PI_2, 0.060, 0.0, [-160.0, 45.0]),
            (0.0, 0.300, 0.0, [-80.0, 80.0]),
            (-FRAC_PI_2, 0.100, 0.350, [-180.0, 180.0]),
            (FRAC_PI_2, 0.0, 0.0, [-90.0, 90.0]),
            (-FRAC_PI_2, 0.0, 0.0, [-270.0, 270.0]),
        ];
        let shapes: [Vec<Shape>; 6] = [
            vec![Shape::Cuboid {
                center: [0.03, 0.0, -0.03],
                half_extents: [0.06, 0.04, 0.03],
            }],
            vec![rod([0.0; 3], [0.3, 0.0, 0.0], 0.03)],
            vec![
                rod([0.0; 3], [0.1, 0.0, 0.0], 0.025),
                rod([0.1, 0.025, 0.0], [0.1, 0.175, 0.0], 0.025),
            ],
            vec![rod([0.0, 0.0, -0.175], [0.0, 0.0, -0.03], 0.02)],
            vec![Shape::Sphere {
                center: [0.0; 3],
                radius: 0.03,
            }],
            vec![rod([0.0, 0.0, 0.03], [0.0, 0.0, 0.085], 0.015)],
        ];
        let joints = rows
            .iter()
            .zip(shapes)
            .enumerate()
            .map(|(i, (&(alpha, a, d, range), shapes))| {
                let geometry = LinkGeometry {
                    density: TITANIUM_DENSITY,
                    shapes,
                };
                Joint {
                    name: format!("joint{}", i + 1),
                    placement: JointPlacement::Dh(DhRow {
                        alpha,
                        a,
                        d,
                        theta_offset: 0.0,
                    }),
                    range: [range[0] * deg, range[1] * deg],
                    damping: PAPER_6DOF_DAMPING[i],
                    armature: PAPER_6DOF_ARMATURE[i],
                    torque_limit: PAPER_6DOF_TORQUE_LIMIT[i],
                    speed_limit: PAPER_6DOF_SPEED_LIMIT[i],
                    link: geometry.inertia().expect("built-in geometry has shapes"),
                    geometry: Some(geometry),
                }
            })
            .collect();
        Self {
            name: BuiltinArm::Paper6Dof.name().into(),
            joints,
            tool: [0.0, 0.0, 0.085],
            tool_rpy: [0.0; 3],
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    // clap's spelling is there only with the `clap` feature (`cargo test -p cosim-model
    // --features clap`, and every `--all-features` run).
    #[cfg(feature = "clap")]
    #[test]
    fn every_spelling_of_an_arm_name_agrees() {
        use clap::ValueEnum;
        for arm in BuiltinArm::all() {
            assert_eq!(arm.to_string(), arm.name());
            assert_eq!(arm.model().name, arm.name());
            assert_eq!(arm.name().parse::<BuiltinArm>().unwrap(), *arm);
            let value = arm.to_possible_value().unwrap();
            assert_eq!(value.get_name(), arm.name());
            let json = serde_json::to_string(arm).unwrap();
            assert_eq!(json, format!("\"{}\"", arm.name()));
            assert_eq!(serde_json::from_str::<BuiltinArm>(&json).unwrap(), *arm);
        }
    }

    #[test]
    fn an_unknown_arm_is_named_with_the_list() {
        let err = "six-dof".parse::<BuiltinArm>().unwrap_err().to_string();
        assert_eq!(
            err,
            "unknown arm `six-dof`, expected `single-joint` or `paper-6dof`"
        );
    }

    #[test]
    fn single_joint_is_valid_and_weighs_what_titanium_weighs() {
        let m = ArmModel::single_joint();
        m.validate().unwrap();
        let link = m.joints[0].link;
        assert!((link.mass - 4500.0 * std::f64::consts::PI * 0.02 * 0.02 * 0.3).abs() < 1e-12);
        // Rod about its end: m (L²/3 + r²/4).
        let expect = link.mass * (0.09 / 3.0 + 0.0004 / 4.0);
        assert!((link.izz_about_origin() - expect).abs() < 1e-12);
    }
}
