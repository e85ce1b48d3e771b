//! cosim-plant: robot models, kinematics, dynamics and rapier3d plants.
pub mod model;
