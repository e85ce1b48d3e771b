//! cosim-optimizer: swarms, problems, metrics and the coordinator.
pub mod cli;
pub mod problem;
