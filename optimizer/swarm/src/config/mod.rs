//! The swarm description: which algorithm, and every number it uses.
//!
//! A [`SwarmConfig`] is immutable for the whole run (it is saved in each checkpoint). Its
//! [`Default`] is Table 5 of the paper as read in docs/paper.md, reading 10: population 200,
//! 100 iterations, inertia 0.6, maximum speed 0.08 of each variable's range, mutation
//! (turbulence) probability 0.07, for all three algorithms.
//!
//! Six multi-objective readings are defaults too (each documented where it is
//! implemented, each switchable back; none changes a one-objective run):
//! `velocity_leader_spread = 0.5` (the speed limit grows with the leaders' extent above
//! the floor; `0` restores the fixed limit), `pbest_swap = 1` (SMPSO's personal-best
//! rule; `0.5` was the earlier coin), `archive_size = 200` (Table 5's population; `100`
//! before), `velocity_clamp_multi = 0.5` (speed-limit floor with two objectives, SMPSO's
//! half range; Table 5's 0.08 stays for one objective), `dynamic.c_min_multi = 2.5` (Eq. 26
//! floor with two objectives; 1 for one objective) and `archive_mutation` (40 % of the
//! moves are DE/rand/1/bin perturbations of archive leaders; off with one objective).
//! Table 5 strictly, for two objectives: `velocity_leader_spread = 0`, `pbest_swap = 0.5`,
//! `archive_size = 100`, `velocity_clamp_multi = 0.08`, `dynamic.c_min_multi = 1`,
//! `archive_mutation.probability = 0`.
//!
//! One concern per file: [`Algorithm`] in `algorithm.rs`, [`SwarmConfig`] and its
//! defaults in `swarm_config.rs`, the nested sections ([`DeadZoneConfig`],
//! [`DynamicConfig`], [`ArchiveMutationConfig`]) in `sections.rs`, and
//! [`SwarmConfig::validate`] with [`ConfigError`] in `validate.rs`.

mod algorithm;
mod sections;
mod swarm_config;
mod validate;

pub use algorithm::Algorithm;
pub use sections::{ArchiveMutationConfig, DeadZoneConfig, DynamicConfig};
pub use swarm_config::{Readings, SwarmConfig};
pub use validate::ConfigError;
