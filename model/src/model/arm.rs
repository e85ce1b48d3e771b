//! The model types: a serial arm ([`ArmModel`]) of revolute joints ([`Joint`]), each placed
//! by a modified D-H row ([`DhRow`]) or any rigid transform ([`JointPlacement`]), and the
//! check that makes a model usable
//! ([`ArmModel::validate`], [`ModelError`]).

use super::{LinkGeometry, LinkInertia};
use serde::{Deserialize, Serialize};

/// The largest number a joint placement may hold (m for lengths, rad for angles): a
/// kilometre, or some 160 turns.
pub const MAX_PLACEMENT: f64 = 1e3;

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

/// Where a joint sits: the fixed transform from the previous joint's frame (the base frame
/// for the first joint) to this joint's frame at `q = 0`; the joint turns about the new
/// frame's z axis, and its link's inertial is given in that frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointPlacement {
    /// A modified D-H row (the paper's arms): `Rot_x(alpha) Trans_x(a) Rot_z(theta_offset)
    /// Trans_z(d)`.
    Dh(DhRow),
    /// Any rigid transform: the translation `xyz` (m), then the URDF roll-pitch-yaw `rpy`
    /// (rad), as a URDF joint origin whose axis is z. What a URDF whose frames no D-H row
    /// can write (a base frame off joint 1's axis, nearly meeting axes) becomes.
    Origin {
        /// Translation (m).
        xyz: [f64; 3],
        /// Roll, pitch, yaw (rad): `Rz(yaw) Ry(pitch) Rx(roll)`.
        rpy: [f64; 3],
    },
}

impl JointPlacement {
    /// The D-H row, if the placement is one.
    pub fn dh(&self) -> Option<&DhRow> {
        match self {
            JointPlacement::Dh(r) => Some(r),
            JointPlacement::Origin { .. } => None,
        }
    }

    /// The transform from the previous frame to this joint's frame at `q = 0`.
    pub fn frame(&self) -> crate::kinematics::Frame {
        use crate::kinematics::Frame;
        match *self {
            JointPlacement::Dh(r) => {
                let (sa, ca) = r.alpha.sin_cos();
                let rot = Frame::from_xyz_rpy([0.0; 3], [r.alpha, 0.0, 0.0])
                    .compose(&Frame::from_xyz_rpy([0.0; 3], [0.0, 0.0, r.theta_offset]))
                    .rot;
                Frame {
                    rot,
                    pos: nalgebra::Vector3::new(r.a, -sa * r.d, ca * r.d),
                }
            }
            JointPlacement::Origin { xyz, rpy } => crate::kinematics::Frame::from_xyz_rpy(xyz, rpy),
        }
    }

    /// Every number of the placement (for finiteness checks).
    pub fn numbers(&self) -> [f64; 6] {
        match *self {
            JointPlacement::Dh(r) => [r.alpha, r.a, r.d, r.theta_offset, 0.0, 0.0],
            JointPlacement::Origin { xyz, rpy } => [xyz[0], xyz[1], xyz[2], rpy[0], rpy[1], rpy[2]],
        }
    }
}

/// One revolute joint and the link it moves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Joint {
    /// Name, for reports and files.
    pub name: String,
    /// Where the joint sits relative to the previous frame.
    pub placement: JointPlacement,
    /// Allowed range of `q_i` (rad), `range[0] < range[1]`.
    pub range: [f64; 2],
    /// Viscous joint damping (N·m·s/rad), >= 0.
    pub damping: f64,
    /// Armature: reflected motor inertia added on the joint axis (kg·m²), >= 0.
    pub armature: f64,
    /// Largest torque the drive delivers (N·m), > 0 for a simulation (0: unknown, which
    /// kinematics allows; see [`ArmModel::validate_kinematics`]).
    pub torque_limit: f64,
    /// Largest joint speed (rad/s), > 0 for a simulation (0: unknown).
    pub speed_limit: f64,
    /// The link this joint moves.
    pub link: LinkInertia,
    /// Simple solid shapes the link is made of, in the link frame, if known. When present,
    /// [`LinkGeometry::inertia`] gives `link` exactly (the built-in models are made this way);
    /// plants may use the shapes as colliders or visuals. Default: `None`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub geometry: Option<LinkGeometry>,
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
    /// Tool frame orientation in the last link's frame, as URDF roll-pitch-yaw (rad):
    /// `R = Rz(yaw) · Ry(pitch) · Rx(roll)`, applied after the translation `tool`.
    /// Default `[0, 0, 0]` (tool axes parallel to the last link frame's).
    #[serde(default)]
    pub tool_rpy: [f64; 3],
}

/// Why a model is not usable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A field is out of its allowed range.
    #[error("arm `{model}`: joint {joint} ({name}): {what}")]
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
    #[error("arm `{model}`: {what}")]
    BadShape {
        /// Model name.
        model: String,
        /// What is wrong.
        what: String,
    },
}

impl ArmModel {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Checks what kinematics needs (FK, Jacobian, IK, trajectories): the number of
    /// joints, finite D-H rows and tool, ordered ranges. Limits and inertials may be
    /// missing (zero).
    pub fn validate_kinematics(&self) -> Result<(), ModelError> {
        if self.joints.is_empty() || self.joints.len() > crate::MAX_JOINTS {
            return Err(ModelError::BadShape {
                model: self.name.clone(),
                what: format!(
                    "has {} joints; 1 to {} are supported",
                    self.joints.len(),
                    crate::MAX_JOINTS
                ),
            });
        }
        for (i, j) in self.joints.iter().enumerate() {
            let finite = j
                .placement
                .numbers()
                .iter()
                .chain(j.range.iter())
                .all(|v| v.is_finite());
            if !finite {
                return Err(self.bad(
                    i,
                    "has a non-finite number in its placement or range".into(),
                ));
            }
            if let Some(v) = j
                .placement
                .numbers()
                .iter()
                .find(|v| v.abs() > MAX_PLACEMENT)
            {
                return Err(self.bad(
                    i,
                    format!(
                        "its placement holds {} (m or rad), beyond any arm: at most {MAX_PLACEMENT}",
                        crate::show(*v)
                    ),
                ));
            }
            // 0 is "unknown" (kinematics needs no limits); a negative limit is a mistake.
            let limit_ok = |v: f64| v.is_finite() && v >= 0.0;
            if !(limit_ok(j.torque_limit) && limit_ok(j.speed_limit)) {
                return Err(self.bad(
                    i,
                    format!(
                        "torque_limit ({}) and speed_limit ({}) must be finite and >= 0 (0: unknown)",
                        j.torque_limit, j.speed_limit
                    ),
                ));
            }
            // Both ends are finite (checked above): `>=` is exactly "not min < max".
            if j.range[0] >= j.range[1] {
                return Err(self.bad(
                    i,
                    format!(
                        "range [{}, {}] (rad; a URDF's <limit lower upper>) must have min < max{}",
                        j.range[0],
                        j.range[1],
                        if j.range[0] > j.range[1] {
                            ": swap the two"
                        } else {
                            ""
                        }
                    ),
                ));
            }
        }
        if !self
            .tool
            .iter()
            .chain(self.tool_rpy.iter())
            .all(|v| v.is_finite())
        {
            return Err(ModelError::BadShape {
                model: self.name.clone(),
                what: "tool has a non-finite number".into(),
            });
        }
        if let Some(v) = self.tool.iter().find(|v| v.abs() > MAX_PLACEMENT) {
            return Err(ModelError::BadShape {
                model: self.name.clone(),
                what: format!(
                    "the tool point is {} m from the last joint's frame, beyond any arm: at most {MAX_PLACEMENT}",
                    crate::show(*v)
                ),
            });
        }
        Ok(())
    }

    /// Checks what inverse dynamics needs besides the kinematics: every link's mass and
    /// inertia, damping and armature.
    pub fn validate_inertials(&self) -> Result<(), ModelError> {
        self.validate_kinematics()?;
        for (i, j) in self.joints.iter().enumerate() {
            let finite = j
                .link
                .com
                .iter()
                .chain(j.link.inertia.iter())
                .chain([j.link.mass, j.damping, j.armature].iter())
                .all(|v| v.is_finite());
            if !finite {
                return Err(self.bad(
                    i,
                    "has a non-finite number in its link's inertial, damping or armature".into(),
                ));
            }
            if let Some(v) = j.link.com.iter().find(|v| v.abs() > MAX_PLACEMENT) {
                return Err(self.bad(
                    i,
                    format!(
                        "its link's centre of mass is {} m from its frame, beyond any arm: at most {MAX_PLACEMENT}",
                        crate::show(*v)
                    ),
                ));
            }
            if !(j.damping >= 0.0 && j.armature >= 0.0) {
                return Err(self.bad(i, "damping and armature must be >= 0".into()));
            }
            if let Some(g) = &j.geometry {
                g.check().map_err(|what| self.bad(i, what))?;
            }
            let [ixx, iyy, izz, ..] = j.link.inertia;
            if !(j.link.mass > 0.0 && ixx > 0.0 && iyy > 0.0 && izz > 0.0) {
                return Err(self.bad(
                    i,
                    "its link has no mass or inertia, which dynamics needs (in a URDF: an <inertial> with mass and inertia > 0 on the joint's child link); kinematics (fk, ik, trajectory) works without".into(),
                ));
            }
        }
        Ok(())
    }

    /// Checks every field, as a simulation needs them: the kinematics, the inertials, and
    /// every joint's torque and speed limits.
    pub fn validate(&self) -> Result<(), ModelError> {
        self.validate_inertials()?;
        for (i, j) in self.joints.iter().enumerate() {
            if !(j.torque_limit > 0.0 && j.speed_limit > 0.0) {
                return Err(self.bad(
                    i,
                    format!(
                        "torque_limit ({}) and speed_limit ({}) must be > 0 for a simulation (in a URDF: <limit effort> and <limit velocity>; industrial files often ship effort=\"0\"); kinematics (fk, ik, trajectory) works without",
                        j.torque_limit, j.speed_limit
                    ),
                ));
            }
        }
        Ok(())
    }

    fn bad(&self, joint: usize, what: String) -> ModelError {
        ModelError::BadJoint {
            model: self.name.clone(),
            joint,
            name: self.joints[joint].name.clone(),
            what,
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn validate_names_the_bad_field() {
        let mut m = ArmModel::single_joint();
        m.joints[0].range = [1.0, -1.0];
        let err = m.validate().unwrap_err().to_string();
        assert!(err.contains("joint 0") && err.contains("range"), "{err}");
    }
}
