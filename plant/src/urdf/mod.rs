//! URDF import and export of serial revolute chains (read with the `urdf-rs` crate).
//!
//! [`import`] turns a URDF into an [`ArmModel`](crate::model::ArmModel), [`export`] writes
//! one; the `armature` module reads the one attribute `urdf-rs` does not know.
//!
//! # Import
//!
//! The chain runs from the root link (the one no joint has as child) to the tip link
//! ([`UrdfImport::tip_link`], or the only leaf). Revolute and continuous joints become the
//! model's joints; fixed joints are folded in (their child links' inertials merge into the
//! moving body; those after the last revolute joint form the tool frame); any other joint
//! type is an error.
//!
//! D-H extraction: with every joint at 0, each joint axis is a line in the root frame. The
//! modified D-H frame `i` gets `z_i` along axis `i` (the URDF axis direction, so `q` keeps its
//! sign), `x_i` along the common normal from axis `i` to axis `i+1` (for parallel axes, the
//! one through the previous normal's foot, so `d_i = 0`; for the last joint, `x_n` is the
//! tool's x projected, so the tool has the least rotation), and its origin at the normal's
//! foot. `T_{i-1,i}` is then checked to be of the form `Rot_x(α) Trans_x(a) Rot_z(θ) Trans_z(d)`
//! to 1e-9; the zero position sets `theta_offset`. A chain is not D-H expressible only when
//! the root frame does not fit joint 1 (x_0 must meet axis 1 at right angles): then
//! [`UrdfError::NotDhExpressible`] is returned (put a fixed joint's transform into the root
//! link, e.g. re-root at a link whose frame lies on axis 1). Inertials are re-expressed in
//! the D-H frames exactly.
//!
//! Limits: `<limit lower upper effort velocity>` give range, torque and speed limits
//! (continuous joints get ±π); `<dynamics damping>` the damping. URDF has no armature:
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
