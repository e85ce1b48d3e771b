//! # cosim-swarm
//!
//! Particle swarms for box-bounded minimisation with one or two objectives: plain PSO,
//! DZIA-PSO (dead-zone re-initialisation) and DP-DZIA-PSO (plus a dynamic population and
//! adaptive inertia and learning factors), all three as configurations of one core. Bring
//! your own problem by implementing [`Problem`](problem::Problem); nothing here knows about
//! physics, controllers or processes.
//!
//! ## Tour of the main types
//!
//! The split follows argmin's: problem, solver, state and executor are separate.
//!
//! | Type | What it is | Where |
//! |---|---|---|
//! | [`SwarmConfig`] | The immutable description of a run: the [`Algorithm`] plus every number (defaults: Table 5 as read in docs/paper.md, reading 10), with the nested [`DeadZoneConfig`], [`DynamicConfig`] and [`ArchiveMutationConfig`]; checked by [`SwarmConfig::validate`] ([`ConfigError`] names the bad field). Serde, so it reads from TOML or JSON. | `config/` |
//! | [`Algorithm`] | Which swarm: `pso`, `dzia-pso`, `dp-dzia-pso` (kebab-case in files and on command lines; with the `clap` feature it is a `clap::ValueEnum`). | `config/algorithm.rs` |
//! | [`Swarm`], [`Solver`] | The one solver: `init`, `next_iter`, `terminate`. The algorithm only selects [`strategies`] (velocity rule, inertia and learning-factor schedules, dead zone, population control, leader selection, turbulence, archive-guided mutation), one rule per file with its equation numbers. | `solver.rs` (the steps' results and helpers: `solver/steps.rs`), `strategies/` |
//! | [`Executor`] | Owns the loop: new run or resume, termination, [`Observer`]s, checkpoints; returns an [`Outcome`] with a [`TerminationReason`]. Start here. | `executor.rs`, `observer.rs` |
//! | [`SwarmState`] | Plain serde data passed by value through the solver: [`Particle`]s, the archive, counters, the per-iteration [`IterationRecord`]s and the run's one random generator (`ChaCha8Rng`). A [`Checkpoint`] is config + seed + state; resuming gives a bit-identical run. | `state.rs`, `checkpoint.rs` |
//! | [`Archive`] | Bounded archive of non-dominated [`Solution`]s with crowding-distance truncation; [`Scalarizer`] turns objectives into the scalar fitness that Eq. 15-18 and 25-26 need. | `archive.rs`, `scalar.rs` |
//! | [`Problem`](problem::Problem), [`Evaluation`](problem::Evaluation) | What you implement: [`Bound`](problem::Bound)s, the number of objectives, and one call that scores a whole [`Batch`](problem::Batch) (an iteration's population), so the evaluations can be farmed out together. [`Evaluator`] counts the budget exactly. | `problem.rs`, `evaluator.rs` |
//! | [`metrics`] | Exact 2-D hypervolume, normalisation and IGD of two-objective fronts. | `metrics.rs` |
//! | [`problems`] | Test problems with known optima or fronts: Sphere, Rastrigin, Rosenbrock, Ackley, ZDT1-3 ([`TestProblem`](problems::TestProblem), [`by_name`](problems::by_name)). | `problems/` |
//!
//! Errors are typed: [`SwarmError`] (config, problem, checkpoint),
//! [`ProblemError`](problem::ProblemError) (from your evaluator). The benchmark of the
//! three swarms and every reading they rest on are in `optimizer/swarm/SWARM.md`.
//!
//! ## Example: your own problem
//!
//! A shifted quadratic in three variables, minimised with DP-DZIA-PSO; the optimum is at
//! the shift.
//!
//! ```
//! use cosim_swarm::problem::{Batch, Bound, Evaluation, Problem, ProblemError};
//! use cosim_swarm::{Algorithm, Executor, SwarmConfig, TerminationReason};
//!
//! /// `sum (x_i - c_i)^2` on `[-5, 5]^3`.
//! struct ShiftedQuadratic {
//!     centre: [f64; 3],
//!     bounds: Vec<Bound>,
//! }
//!
//! impl Problem for ShiftedQuadratic {
//!     fn bounds(&self) -> &[Bound] {
//!         &self.bounds
//!     }
//!
//!     fn n_objectives(&self) -> usize {
//!         1
//!     }
//!
//!     fn evaluate(&mut self, batch: &Batch<'_>) -> Result<Vec<Evaluation>, ProblemError> {
//!         Ok(batch
//!             .points
//!             .iter()
//!             .map(|x| {
//!                 let f = x.iter().zip(&self.centre).map(|(x, c)| (x - c).powi(2)).sum();
//!                 Evaluation::ok(vec![f])
//!             })
//!             .collect())
//!     }
//! }
//!
//! let mut problem = ShiftedQuadratic {
//!     centre: [1.5, -2.0, 0.25],
//!     bounds: vec![Bound::new(-5.0, 5.0); 3],
//! };
//! let config = SwarmConfig {
//!     algorithm: Algorithm::DpDziaPso,
//!     population: 50,
//!     iterations: None,
//!     max_evals: Some(5_000),
//!     ..SwarmConfig::default()
//! };
//! let outcome = Executor::new(config, 7).run(&mut problem)?;
//!
//! assert_eq!(outcome.termination, TerminationReason::MaxEvaluations);
//! assert_eq!(outcome.evaluations, 5_000); // the budget is counted exactly
//! let best = outcome.best.expect("a finished run has a best solution");
//! assert!(best.objectives[0] < 1e-4, "best value {}", best.objectives[0]);
//! for (x, c) in best.params.iter().zip(&problem.centre) {
//!     assert!((x - c).abs() < 1e-2, "x = {x}, optimum {c}");
//! }
//! # Ok::<(), cosim_swarm::SwarmError>(())
//! ```
//!
//! The built-in test problems work the same way:
//!
//! ```
//! use cosim_swarm::problems::Sphere;
//! use cosim_swarm::{Algorithm, Executor, SwarmConfig, TerminationReason};
//!
//! let config = SwarmConfig {
//!     algorithm: Algorithm::Pso,
//!     population: 20,
//!     iterations: None,
//!     max_evals: Some(1000),
//!     ..SwarmConfig::default()
//! };
//! let mut problem = Sphere::new(5);
//! let outcome = Executor::new(config, 42).run(&mut problem)?;
//! assert_eq!(outcome.evaluations, 1000);
//! assert_eq!(outcome.termination, TerminationReason::MaxEvaluations);
//! assert!(outcome.best.expect("a best solution").objectives[0] < 1.0);
//! # Ok::<(), cosim_swarm::SwarmError>(())
//! ```
//!
//! ## Features
//!
//! * `clap`: derives `clap::ValueEnum` on [`Algorithm`], so a command line can take
//!   `--algorithm pso|dzia-pso|dp-dzia-pso` with the variants' help texts.

mod archive;
mod checkpoint;
mod config;
pub mod dominance;
mod error;
mod evaluator;
mod executor;
pub mod mechanisms;
pub mod metrics;
mod observer;
pub mod problem;
pub mod problems;
mod scalar;
mod solver;
mod state;
pub mod strategies;

pub use archive::{crowding_distances, Archive};
pub use checkpoint::{Checkpoint, CHECKPOINT_FORMAT};
pub use config::{
    Algorithm, ArchiveMutationConfig, ConfigError, DeadZoneConfig, DynamicConfig, Readings,
    SwarmConfig,
};
pub use dominance::{dominates, weakly_dominates, Point};
pub use error::SwarmError;
pub use evaluator::{EvaluatedBatch, Evaluator};
pub use executor::{Executor, Outcome, TerminationReason};
pub use mechanisms::Mechanisms;
pub use observer::{IterationReport, Observer};
pub use scalar::{Scalarization, Scalarizer};
pub use solver::{Solver, Swarm};
pub use state::{Evolution, IterationRecord, Particle, ParticleId, Solution, SwarmState};
pub use strategies::archive_mutation::ArchiveOperator;
pub use strategies::population::EvolutionaryState;

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests;
