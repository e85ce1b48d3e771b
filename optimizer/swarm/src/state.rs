//! The swarm state: plain data (serde, `Clone`, `PartialEq`), passed by value through the
//! solver and saved whole in checkpoints. Nothing about a run lives anywhere else: the one
//! random generator of the run is a field here.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::archive::Archive;
use super::strategies::population::EvolutionaryState;
use crate::problem::Bound;

/// A point, its objectives and its constraint violation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Solution {
    /// Decision vector.
    pub params: Vec<f64>,
    /// Objective values (all minimised).
    pub objectives: Vec<f64>,
    /// Constraint violation (0 = feasible; see [`crate::dominance`]). Files of earlier
    /// releases have none: they read as feasible.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub violation: f64,
}

impl Solution {
    /// A feasible solution.
    pub fn new(params: Vec<f64>, objectives: Vec<f64>) -> Self {
        Self {
            params,
            objectives,
            violation: 0.0,
        }
    }

    /// What the dominance relation compares.
    pub fn point(&self) -> crate::dominance::Point<'_> {
        crate::dominance::Point {
            objectives: &self.objectives,
            violation: self.violation,
        }
    }

    /// Whether it meets every constraint.
    pub fn is_feasible(&self) -> bool {
        self.violation <= 0.0
    }
}

/// Serde's `skip_serializing_if` for a violation of 0 (files without constraints stay as
/// they were).
pub(crate) fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// Stable identity of a particle: assigned at creation, never reused, survives removals
/// of other particles (the dynamic population changes indices, not ids).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(transparent)]
#[repr(transparent)]
pub struct ParticleId(pub u64);

/// One particle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Particle {
    /// Stable id.
    pub id: ParticleId,
    /// Current position (inside the bounds).
    pub position: Vec<f64>,
    /// Current velocity.
    pub velocity: Vec<f64>,
    /// Objectives of `position`; empty while the particle is fresh (added by the dynamic
    /// population and not yet evaluated).
    pub objectives: Vec<f64>,
    /// Constraint violation of `position` (0 = feasible).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub violation: f64,
    /// Personal best `p_i` (Eq. 15); `None` while fresh.
    pub best: Option<Solution>,
    /// Iterations since the personal best last strictly improved.
    pub stall: usize,
}

impl Particle {
    /// What the dominance relation compares for the current position.
    pub fn point(&self) -> crate::dominance::Point<'_> {
        crate::dominance::Point {
            objectives: &self.objectives,
            violation: self.violation,
        }
    }

    /// Whether the particle has not been evaluated yet.
    pub fn is_fresh(&self) -> bool {
        self.best.is_none()
    }
}

/// The outcome of the swarm test of Eq. 17-18 at the end of an iteration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Evolution {
    /// H1 (Eq. 17): the best personal-best fitness improved this iteration.
    pub h1: bool,
    /// H2 (Eq. 18): the mean personal-best fitness improved this iteration.
    pub h2: bool,
}

impl Evolution {
    /// Both H1 and H2: the swarm evolves normally and no dead zone is active.
    pub fn is_normal(&self) -> bool {
        self.h1 && self.h2
    }
}

/// One line of the per-iteration history.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    /// Iteration (0 = the initial population).
    pub iteration: usize,
    /// Evaluations used so far, this iteration included.
    pub evaluations: usize,
    /// Evaluations of this iteration's batch.
    pub batch_size: usize,
    /// Population size after the iteration.
    pub population: usize,
    /// Best objective values: for one objective the global best; for two, the archive's
    /// ideal point (per-objective minima).
    pub best: Vec<f64>,
    /// Archive size after the iteration.
    pub archive_size: usize,
    /// Particles moved by the archive-guided mutation this iteration.
    #[serde(default)]
    pub archive_mutations: usize,
    /// Least and greatest inertia of this iteration's velocity steps (none: no step).
    #[serde(default)]
    pub inertia: Option<[f64; 2]>,
    /// Least and greatest cognitive factor `c1` of this iteration's velocity steps.
    #[serde(default)]
    pub c1: Option<[f64; 2]>,
    /// Least and greatest social factor `c2` of this iteration's velocity steps.
    #[serde(default)]
    pub c2: Option<[f64; 2]>,
    /// The dead-zone radius in use this iteration (DZIA-PSO, DP-DZIA-PSO).
    #[serde(default)]
    pub dead_zone_radius: Option<f64>,
    /// Particles re-initialised by the dead zone this iteration.
    pub dead_zone_resets: usize,
    /// Dead-zone count `K` of Eq. 20 after the iteration.
    pub dead_zones: usize,
    /// ESE classification made at the start of this iteration (DP-DZIA-PSO only).
    pub ese: Option<EvolutionaryState>,
    /// H1/H2 of Eq. 17-18 computed at the end of this iteration.
    pub evolution: Option<Evolution>,
}

/// The whole mutable state of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SwarmState {
    /// The box (copied from the problem; a resumed run checks it is the same problem).
    pub bounds: Vec<Bound>,
    /// Number of objectives.
    pub n_objectives: usize,
    /// Completed iterations: 0 after the initial population, `None` before it.
    pub iteration: Option<usize>,
    /// Evaluations used so far (exact).
    pub evaluations: usize,
    /// The particles, in a deterministic order.
    pub particles: Vec<Particle>,
    /// Non-dominated solutions found so far (with one objective: the single best).
    pub archive: Archive,
    /// Id the next new particle gets.
    pub next_id: u64,
    /// Dead-zone count `K` of Eq. 20 (capped at `K^max`).
    pub dead_zones: usize,
    /// H1/H2 of the last completed iteration.
    pub evolution: Option<Evolution>,
    /// The run's only source of randomness.
    pub rng: ChaCha8Rng,
    /// One record per completed iteration.
    pub history: Vec<IterationRecord>,
}

impl SwarmState {
    /// An empty state before initialisation.
    pub fn new(
        bounds: Vec<Bound>,
        n_objectives: usize,
        archive_size: usize,
        rng: ChaCha8Rng,
    ) -> Self {
        Self {
            bounds,
            n_objectives,
            iteration: None,
            evaluations: 0,
            particles: Vec::new(),
            archive: Archive::new(archive_size),
            next_id: 0,
            dead_zones: 0,
            evolution: None,
            rng,
            history: Vec::new(),
        }
    }

    /// A new id.
    pub fn take_id(&mut self) -> ParticleId {
        let id = ParticleId(self.next_id);
        self.next_id += 1;
        id
    }

    /// Dimension of the decision vector.
    pub fn dim(&self) -> usize {
        self.bounds.len()
    }
}
