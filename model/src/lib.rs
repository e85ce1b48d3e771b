//! cosim-model: robot arms as descriptions, with their kinematics, dynamics and
//! reference trajectories. No physics engine and no transport: the controller, the
//! coordinator and the report use it as freely as the plants do.
//!
//! A brief overview:
//! - [`model::ArmModel`]: a serial arm (modified D-H rows, limits, inertias, armature);
//!   [`model::BuiltinArm`] names the built-in arms (`single-joint`, `paper-6dof`), the one
//!   list every flag and config reads. Arms load and save as TOML ([`model_file`]) and URDF
//!   ([`urdf`]).
//! - [`kinematics::Chain`]: forward kinematics and the Jacobian; [`kinematics::ik`] the
//!   inverse kinematics. [`dynamics`]: RNEA inverse dynamics and the mass matrix.
//! - [`trajectory`]: the reference trajectories; [`torque_sizing`]: feed-forward torques
//!   along a reference and motor sizing.
//! - [`variant`]: plant variants (payload, mass, friction, drive, sensor noise, delay) for
//!   robust tuning.
pub mod dynamics;
pub mod files;

/// The linear algebra the model's types are made of ([`kinematics::Frame`]'s fields).
pub use nalgebra;
pub mod kinematics;
pub mod model;
pub mod model_file;
pub mod names;
pub mod torque_sizing;
pub mod trajectory;
pub mod urdf;
pub mod variant;

/// Largest number of joints an arm may have. The wire protocol (`cosim_bus::MAX_DOF`)
/// carries exactly this many per lane; the plant and controller crates check at compile
/// time that the two agree.
pub const MAX_JOINTS: usize = 16;

/// `v` as a person would write it: plain decimals from 10^-4 to 10^6, scientific
/// notation beyond (`1e300`, not 301 digits). Error texts of every crate use it.
pub fn show(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e6).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::show;

    #[test]
    fn numbers_show_plainly_or_in_scientific_notation() {
        assert_eq!(show(1e300), "1e300");
        assert_eq!(show(0.25), "0.25");
        assert_eq!(show(1e-300), "1e-300");
    }
}
