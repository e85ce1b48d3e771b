//! Particle swarms: PSO, DZIA-PSO and DP-DZIA-PSO as configurations of one core.
//!
//! Brief overview (argmin's split of problem, solver, state and executor):
//!
//! * [`SwarmConfig`] — the immutable description: [`Algorithm`] plus every number
//!   (defaults: Table 5 as read in docs/paper.md, reading 10), checked by [`SwarmConfig::validate`].
//! * [`SwarmState`] — plain serde data: particles, archive, counters, history and the
//!   run's one random generator (`ChaCha8Rng`).
//! * [`Swarm`] — the one [`Solver`]: `init`, `next_iter`, `terminate`; the algorithm
//!   only selects [`strategies`] (velocity rule, inertia and learning-factor schedules,
//!   dead zone, population control, leader selection, turbulence), each in its own file
//!   with its equation numbers and readings.
//! * [`Executor`] — owns the loop: resume, termination, observers, checkpoints; returns
//!   an [`Outcome`].
//! * [`Archive`] — bounded non-dominated archive with crowding truncation; the
//!   [`Scalarizer`] turns objectives into the scalar fitness Eq. 15-18 and 25-26 need.
//!
//! ```
//! use cosim_optimizer::problems::Sphere;
//! use cosim_optimizer::swarm::{Algorithm, Executor, SwarmConfig, TerminationReason};
//!
//! let config = SwarmConfig {
//!     algorithm: Algorithm::Pso,
//!     population: 20,
//!     iterations: None,
//!     max_evals: Some(1000),
//!     ..SwarmConfig::default()
//! };
//! let mut problem = Sphere::new(5);
//! let outcome = Executor::new(config, 42).run(&mut problem).unwrap();
//! assert_eq!(outcome.evaluations, 1000);
//! assert_eq!(outcome.termination, TerminationReason::MaxEvaluations);
//! assert!(outcome.best.unwrap().objectives[0] < 1.0);
//! ```

mod archive;
mod checkpoint;
mod config;
mod error;
mod evaluator;
mod executor;
mod observer;
mod scalar;
mod solver;
mod state;
pub mod strategies;

pub use archive::{crowding_distances, dominates, Archive};
pub use checkpoint::{Checkpoint, CHECKPOINT_FORMAT};
pub use config::{
    Algorithm, ArchiveMutationConfig, ConfigError, DeadZoneConfig, DynamicConfig, SwarmConfig,
};
pub use error::SwarmError;
pub use evaluator::{EvaluatedBatch, Evaluator};
pub use executor::{Executor, Outcome, TerminationReason};
pub use observer::{IterationReport, Observer};
pub use scalar::{Scalarization, Scalarizer};
pub use solver::{Solver, Swarm};
pub use state::{Evolution, IterationRecord, Particle, ParticleId, Solution, SwarmState};
pub use strategies::archive_mutation::ArchiveOperator;
pub use strategies::population::EvolutionaryState;

#[cfg(test)]
mod tests;
