//! placeholder
pub use rapier3d_f64;
