//! cosim-optimizer: the coordinator (a study of a robot arm's controller as a
//! [`cosim_swarm::problem::Problem`], evaluated by an ensemble of plant and controller
//! workers) and the `cosim` command line. The swarms themselves are the `cosim-swarm`
//! crate.
pub mod cli;
pub mod coordinator;
