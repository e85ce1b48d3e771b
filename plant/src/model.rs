//! Serial-arm robot models: modified (Craig) D-H rows, joint ranges and limits, and per-link
//! inertial data. A model is an immutable description; plants, kinematics and dynamics
//! read it by `&self`.
//!
//! Units are SI throughout (m, rad, kg, kg·m², N·m, N·m·s/rad); files and CLIs that speak
//! millimetres convert at the edge.
//!
//! Frames (Craig, "Introduction to Robotics", modified D-H): frame `i` is attached to link
//! `i`, its z axis is the axis of joint `i`, and
//! `T_{i-1,i} = Rot_x(alpha_{i-1}) · Trans_x(a_{i-1}) · Rot_z(theta_i + offset_i) · Trans_z(d_i)`.
//! Frame 0 is the fixed base. The tool frame is `T_{n,tool} = tool` (a fixed transform).

use serde::{Deserialize, Serialize};

/// One modified (Craig) D-H row: the transform from frame `i-1` to frame `i`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DhRow {
    /// `alpha_{i-1}`: twist about x_{i-1} (rad).
    pub alpha: f64,
    /// `a_{i-1}`: distance along x_{i-1} (m).
    pub a: f64,
    /// `d_i`: offset along z_i (m).
    pub d: f64,
    /// Constant added to the joint angle: `theta_i = q_i + theta_offset` (rad).
    pub theta_offset: f64,
}

/// Inertial data of one link, in the link's own frame (frame `i`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinkInertia {
    /// Mass (kg), > 0.
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    pub com: [f64; 3],
    /// Inertia tensor about the centre of mass, link-frame axes (kg·m²):
    /// `[ixx, iyy, izz, ixy, ixz, iyz]`.
    pub inertia: [f64; 6],
}

impl LinkInertia {
    /// A solid cylinder (rod) of `radius` and `length` whose axis runs along the link
    /// frame's +x from the origin, of uniform `density` (kg/m³).
    pub fn rod_along_x(radius: f64, length: f64, density: f64) -> Self {
        let mass = density * std::f64::consts::PI * radius * radius * length;
        let axial = 0.5 * mass * radius * radius;
        let transverse = mass * (3.0 * radius * radius + length * length) / 12.0;
        Self {
            mass,
            com: [0.5 * length, 0.0, 0.0],
            inertia: [axial, transverse, transverse, 0.0, 0.0, 0.0],
        }
    }

    /// Moment of inertia about the link frame's z axis (the joint axis) through its origin.
    pub fn izz_about_origin(&self) -> f64 {
        let [x, y, _] = self.com;
        self.inertia[2] + self.mass * (x * x + y * y)
    }
}

/// One revolute joint and the link it moves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Joint {
    /// Name, for reports and files.
    pub name: String,
    /// Where the joint sits relative to the previous frame.
    pub dh: DhRow,
    /// Allowed range of `q_i` (rad), `range[0] < range[1]`.
    pub range: [f64; 2],
    /// Viscous joint damping (N·m·s/rad), >= 0.
    pub damping: f64,
    /// Armature: reflected motor inertia added on the joint axis (kg·m²), >= 0.
    pub armature: f64,
    /// Largest torque the drive delivers (N·m), > 0.
    pub torque_limit: f64,
    /// Largest joint speed (rad/s), > 0.
    pub speed_limit: f64,
    /// The link this joint moves.
    pub link: LinkInertia,
}

/// A serial chain of revolute joints from a fixed base to a tool.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmModel {
    /// Name, for reports and files.
    pub name: String,
    /// Joints from the base outwards.
    pub joints: Vec<Joint>,
    /// Tool frame in the last link's frame: translation (m) along the last frame's axes.
    pub tool: [f64; 3],
}

/// Why a model is not usable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A field is out of its allowed range.
    #[error("`ArmModel` {model}: joint {joint} ({name}): {what}")]
    BadJoint {
        /// Model name.
        model: String,
        /// Joint index (0-based).
        joint: usize,
        /// Joint name.
        name: String,
        /// What is wrong and what is allowed.
        what: String,
    },
    /// The model has no joints, or more than the wire protocol carries.
    #[error("`ArmModel` {model}: {what}")]
    BadShape {
        /// Model name.
        model: String,
        /// What is wrong.
        what: String,
    },
}

/// Density of titanium used by the built-in models (kg/m³), §3.1.
pub const TITANIUM_DENSITY: f64 = 4500.0;

impl ArmModel {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Checks every field; returns the first problem found.
    pub fn validate(&self) -> Result<(), ModelError> {
        if self.joints.is_empty() || self.joints.len() > cosim_bus::MAX_DOF {
            return Err(ModelError::BadShape {
                model: self.name.clone(),
                what: format!("has {} joints; 1 to {} are supported", self.joints.len(), cosim_bus::MAX_DOF),
            });
        }
        for (i, j) in self.joints.iter().enumerate() {
            let bad = |what: String| ModelError::BadJoint {
                model: self.name.clone(),
                joint: i,
                name: j.name.clone(),
                what,
            };
            let finite = [j.dh.alpha, j.dh.a, j.dh.d, j.dh.theta_offset, j.range[0], j.range[1]]
                .iter()
                .chain(j.link.com.iter())
                .chain(j.link.inertia.iter())
                .all(|v| v.is_finite());
            if !finite {
                return Err(bad("has a non-finite number".into()));
            }
            if !(j.range[0] < j.range[1]) {
                return Err(bad(format!("range [{}, {}] must have min < max", j.range[0], j.range[1])));
            }
            if !(j.damping >= 0.0) || !(j.armature >= 0.0) {
                return Err(bad("damping and armature must be >= 0".into()));
            }
            if !(j.torque_limit > 0.0) || !(j.speed_limit > 0.0) {
                return Err(bad("torque_limit and speed_limit must be > 0".into()));
            }
            let [ixx, iyy, izz, ..] = j.link.inertia;
            if !(j.link.mass > 0.0) || !(ixx > 0.0 && iyy > 0.0 && izz > 0.0) {
                return Err(bad("link mass and principal inertias must be > 0".into()));
            }
        }
        Ok(())
    }

    /// The single-joint arm of the paper's title: one titanium rod (radius 20 mm, length
    /// 300 mm, 4500 kg/m³, 1.70 kg) on a revolute joint about the vertical axis, no gravity,
    /// damping 0.05 N·m·s/rad, armature 0.01 kg·m², torque limit 20 N·m, range ±π.
    pub fn single_joint() -> Self {
        Self {
            name: "single-joint".into(),
            joints: vec![Joint {
                name: "joint1".into(),
                dh: DhRow { alpha: 0.0, a: 0.0, d: 0.0, theta_offset: 0.0 },
                range: [-std::f64::consts::PI, std::f64::consts::PI],
                damping: 0.05,
                armature: 0.01,
                torque_limit: 20.0,
                speed_limit: 6.0,
                link: LinkInertia::rod_along_x(0.02, 0.3, TITANIUM_DENSITY),
            }],
            tool: [0.3, 0.0, 0.0],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn validate_names_the_bad_field() {
        let mut m = ArmModel::single_joint();
        m.joints[0].range = [1.0, -1.0];
        let err = m.validate().unwrap_err().to_string();
        assert!(err.contains("joint 0") && err.contains("range"), "{err}");
    }
}
