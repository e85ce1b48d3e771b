//! cosim-plant: the plants of cosim (rapier3d, reduced-coordinate rigid body) for any
//! [`cosim_model::model::ArmModel`], and the plant process that serves one to a worker.
//!
//! A brief overview:
//! - [`Plant`]: what a lane-batched physics model must do; [`RapierArm`] is the rapier3d
//!   implementation for any arm, [`RigidArm`] the reduced-coordinate rigid-body one (RK4);
//!   [`PlantEngine`] names one and [`EnginePlant`] builds either.
//! - [`drive`]: a plant lane driven along a reference by feed-forward torques (the plant
//!   half of `cosim torques`).
//! - [`serve`]: runs any [`Plant`] as a worker's plant process.
//! - [`variant`]: a lane's plant variant (robust tuning) between the model's form and the
//!   wire's.
//!
//! Arm models, kinematics, dynamics and trajectories are [`cosim_model`]'s.
pub mod drive;
mod engine;
mod plant;
mod rapier_arm;
mod rigid;
mod serve;
pub mod variant;

pub use engine::{EngineOptions, EnginePlant, PlantEngine, PlantSpec, UnknownEngine};
pub use plant::{Plant, PlantAdapter};
pub use rapier_arm::{RapierArm, RapierOptions};
pub use rigid::{RigidArm, RigidOptions};
pub use serve::serve;

// The wire carries exactly as many joints per lane as an arm model may have.
const _: () = assert!(cosim_model::MAX_JOINTS == cosim_bus::MAX_DOF);
