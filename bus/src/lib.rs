//! cosim-bus: wire types, service names and the lock-step exchange of cosim.
#![allow(missing_docs)]
/// Largest number of lanes one worker's sample carries.
pub const MAX_LANES: usize = 256;
/// Largest number of joints a plant may have.
pub const MAX_DOF: usize = 16;
