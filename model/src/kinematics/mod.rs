//! Kinematics of serial arms (§2.2): forward kinematics (Eq. 1-3) and the geometric
//! Jacobian on a precomputed [`Chain`], and TRAC-IK-style inverse kinematics ([`IkSolver`],
//! Eq. 7-11).
//!
//! - [`Chain`]: built once from an [`ArmModel`](crate::model::ArmModel); `fk`, `jacobian`.
//! - [`Frame`]: rotation matrix + translation, the allocation-free pose type.
//! - [`IkSolver`] with [`IkOptions`]: `solve(target, seed) -> Result<IkSolution, IkError>`.

mod chain;
mod frame;
pub mod ik;

pub use chain::{wire_len, Chain, MAX_JOINTS, MAX_WIRE_LEN, WIRE_LINK};
pub use frame::{pose_error, rotation_log, Frame, ROTATION_EXACT};
pub use ik::{
    why_no_closed_form, ClosedForm, IkError, IkMode, IkOptions, IkSearch, IkSolution, IkSolver,
    DEFAULT_MAX_STEPS,
};

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests;
