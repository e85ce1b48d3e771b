//! cosim-plant: robot models, kinematics, dynamics and the plants (rapier3d, rigid-body).
//!
//! A brief overview:
//! - [`model::ArmModel`]: a serial arm (modified D-H rows, limits, inertias, armature);
//!   [`model::BuiltinArm`] names the built-in arms (`single-joint`, `paper-6dof`), the one
//!   list every flag and config reads. Arms load and save as TOML ([`model_file`]) and URDF
//!   ([`urdf`]).
//! - [`kinematics::Chain`]: forward kinematics and the Jacobian; [`kinematics::ik`] the
//!   inverse kinematics. [`dynamics`]: RNEA inverse dynamics and the mass matrix.
//!   [`trajectory`]: the reference trajectories; [`torque_sizing`]: motor sizing.
//! - [`Plant`]: what a lane-batched physics model must do; [`RapierArm`] is the rapier3d
//!   implementation for any [`model::ArmModel`], [`RigidArm`] the reduced-coordinate
//!   rigid-body one (RK4); [`PlantEngine`] names one and [`EnginePlant`] builds either.
//! - [`serve`]: runs any [`Plant`] as a worker's plant process.
//! - [`cli`]: the plant's commands (the plant process, `cosim fk|ik|trajectory|torques`,
//!   `cosim bench plant|ik`).
pub mod cli;
pub mod dynamics;
mod engine;
pub mod kinematics;
pub mod model;
pub mod model_file;
mod plant;
mod rapier_arm;
mod rigid;
mod serve;
pub mod torque_sizing;
pub mod trajectory;
pub mod urdf;

pub use engine::{EngineOptions, EnginePlant, PlantEngine, UnknownEngine};
pub use plant::{Plant, PlantAdapter};
pub use rapier_arm::{RapierArm, RapierOptions};
pub use rigid::{RigidArm, RigidOptions};
pub use serve::serve;
