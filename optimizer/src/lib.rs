//! cosim-optimizer: swarms, problems, metrics and the coordinator.
pub mod cli;
pub mod coordinator;
pub mod metrics;
pub mod problem;
pub mod problems;
pub mod swarm;
