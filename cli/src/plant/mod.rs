//! The plant's command lines: the plant process (`cosim-plant`, `cosim plant`), kinematics
//! (`cosim fk`, `ik`, `trajectory`), drive sizing (`cosim torques`) and the plant
//! benchmarks (`cosim bench plant`, `cosim bench ik`).
//!
//! Each command lives in its own module with its clap `Args` type and a `run` function
//! returning `anyhow::Result<()>`; the `cosim` binary only dispatches to them.

pub mod bench_ik;
pub mod bench_plant;
pub mod kinematics;
pub mod process;
pub mod torques;

pub use process::{run, PlantArgs};
