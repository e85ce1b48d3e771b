//! How often each mechanism of the three algorithms acted in a run, from its
//! [`IterationRecord`]s: the evidence that DZIA-PSO is not PSO and that DP-DZIA-PSO's
//! population and factors move.

use serde::{Deserialize, Serialize};

use crate::state::IterationRecord;
use crate::strategies::population::EvolutionaryState;

/// A run's mechanism counts and ranges (iteration 0, the initial population, included).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Mechanisms {
    /// Particles re-initialised by the dead zone, over the run.
    pub dead_zone_resets: usize,
    /// Iterations in which the dead zone caught at least one particle.
    pub dead_zone_iterations: usize,
    /// The first such iteration.
    pub first_dead_zone_iteration: Option<usize>,
    /// Iterations in which the swarm did not evolve normally (H1 and H2 not both met),
    /// so that the dead zone could act.
    pub abnormal_iterations: usize,
    /// Least and greatest dead-zone radius in use (unit-box RMS distance).
    pub dead_zone_radius: Option<[f64; 2]>,
    /// ESE classifications "converged" (the population shrinks, Eq. 24).
    pub ese_converged: usize,
    /// ESE classifications "jumping out" (the population grows).
    pub ese_jumping_out: usize,
    /// Iterations whose population differs from the iteration before.
    pub population_changes: usize,
    /// Least and greatest population.
    pub population: [usize; 2],
    /// Least and greatest inertia `w` of any velocity step (Eq. 25 for DP-DZIA-PSO).
    pub inertia: Option<[f64; 2]>,
    /// Least and greatest cognitive factor `c1` (Eq. 26 for DP-DZIA-PSO).
    pub c1: Option<[f64; 2]>,
    /// Least and greatest social factor `c2`.
    pub c2: Option<[f64; 2]>,
    /// Particles moved by the archive-guided mutation (two objectives; not in the paper).
    pub archive_mutations: usize,
}

fn widen(r: &mut Option<[f64; 2]>, v: Option<[f64; 2]>) {
    if let Some([lo, hi]) = v {
        *r = Some(match *r {
            None => [lo, hi],
            Some([a, b]) => [a.min(lo), b.max(hi)],
        });
    }
}

impl Mechanisms {
    /// The counts of a run's history.
    pub fn of(history: &[IterationRecord]) -> Mechanisms {
        let mut m = Mechanisms {
            population: [usize::MAX, 0],
            ..Mechanisms::default()
        };
        let mut last_population = None;
        for r in history {
            m.dead_zone_resets += r.dead_zone_resets;
            if r.dead_zone_resets > 0 {
                m.dead_zone_iterations += 1;
                m.first_dead_zone_iteration.get_or_insert(r.iteration);
            }
            if r.evolution.is_some_and(|e| !e.is_normal()) {
                m.abnormal_iterations += 1;
            }
            widen(&mut m.dead_zone_radius, r.dead_zone_radius.map(|d| [d, d]));
            match r.ese {
                Some(EvolutionaryState::Converged) => m.ese_converged += 1,
                Some(EvolutionaryState::JumpingOut) => m.ese_jumping_out += 1,
                _ => {}
            }
            if last_population.is_some_and(|p| p != r.population) {
                m.population_changes += 1;
            }
            last_population = Some(r.population);
            m.population = [
                m.population[0].min(r.population),
                m.population[1].max(r.population),
            ];
            widen(&mut m.inertia, r.inertia);
            widen(&mut m.c1, r.c1);
            widen(&mut m.c2, r.c2);
            m.archive_mutations += r.archive_mutations;
        }
        if history.is_empty() {
            m.population = [0, 0];
        }
        m
    }
}
