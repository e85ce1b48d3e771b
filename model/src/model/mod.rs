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

mod arm;
mod builtin;
mod geometry;

pub use arm::{ArmModel, DhRow, Joint, JointPlacement, ModelError};
pub use builtin::{
    BuiltinArm, UnknownArm, PAPER_6DOF_ARMATURE, PAPER_6DOF_DAMPING, PAPER_6DOF_SPEED_LIMIT,
    PAPER_6DOF_TORQUE_LIMIT, TITANIUM_DENSITY,
};
pub use geometry::{LinkGeometry, LinkInertia, Shape};
