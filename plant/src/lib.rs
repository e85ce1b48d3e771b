//! cosim-plant: robot models, kinematics, dynamics and rapier3d plants.
//!
//! A brief overview:
//! - [`model::ArmModel`]: a serial arm (modified D-H rows, limits, inertias).
//! - [`Plant`]: what a lane-batched physics model must do; [`RapierArm`] is the rapier3d
//!   implementation for any [`model::ArmModel`].
//! - [`serve`]: runs any [`Plant`] as a worker's plant process.
pub mod cli;
pub mod dynamics;
pub mod kinematics;
pub mod model;
pub mod model_file;
mod plant;
mod rapier_arm;
mod serve;
pub mod torque_sizing;
pub mod trajectory;
pub mod urdf;

pub use plant::{Plant, PlantAdapter};
pub use rapier_arm::{RapierArm, RapierOptions};
pub use serve::serve;
