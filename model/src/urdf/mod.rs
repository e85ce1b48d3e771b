//! URDF import and export of serial revolute chains (read with the `urdf-rs` crate).
//!
//! [`import`] turns a URDF into an [`ArmModel`](crate::model::ArmModel), [`export`] writes
//! one; the `armature` module reads the one attribute `urdf-rs` does not know.
//!
//! # Import
//!
//! The chain runs from the base link ([`UrdfImport::base_link`], or the root: the one no
//! joint has as child) to the tip link ([`UrdfImport::tip_link`], or the only leaf). Revolute and continuous joints become the
//! model's joints; fixed joints are folded in (their child links' inertials merge into the
//! moving body; those after the last revolute joint form the tool frame); any other joint
//! type is an error.
//!
//! Joint placement: with every joint at 0, each joint axis is a line in the base frame.
//! First cosim tries modified D-H rows: frame `i` gets `z_i` along axis `i` (the URDF axis
//! direction, so `q` keeps its sign), `x_i` along the common normal from axis `i` to axis
//! `i+1` (for parallel axes, the one through the previous normal's foot, so `d_i = 0`; for
//! the last joint, `x_n` is the tool's x projected, so the tool has the least rotation), and
//! its origin at the normal's foot; each `T_{i-1,i}` must then be of the form
//! `Rot_x(α) Trans_x(a) Rot_z(θ) Trans_z(d)` to 1e-9, the zero position setting
//! `theta_offset`. If any joint does not fit (a base frame off joint 1's axis, a printed
//! 1.5708 that leaves nearly meeting axes a nanometre apart, noisy common normals), every
//! joint is placed instead by the rigid transform between consecutive URDF joint frames
//! (each turned so its axis is z): [`JointPlacement::Origin`](crate::model::JointPlacement),
//! exact for any serial revolute chain. Inertials are re-expressed in the joint frames
//! exactly.
//!
//! Limits: `<limit lower upper effort velocity>` give range, torque and speed limits
//! (continuous joints get ±π; an effort or velocity of 0, and a link without `<inertial>`,
//! are unknown: kinematics works, a simulation refuses the model, naming what is missing); `<dynamics damping>` the damping. URDF has no armature:
//! cosim reads and writes an extra `armature` attribute on `<dynamics>` (ignored by other
//! tools; read with the `quick-xml` parser), else [`UrdfImport::default_armature`].

mod armature;
pub mod export;
pub mod import;

pub use export::to_urdf_string;
pub use import::{from_urdf_str, UrdfError, UrdfImport};

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests;
