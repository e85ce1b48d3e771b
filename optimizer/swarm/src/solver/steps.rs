//! The steps' results of one iteration of [`super::Swarm`] (fitness, dead zones, moves,
//! what the mechanisms did) and the free helpers of the steps.

use crate::scalar::Scalarizer;
use crate::state::{Particle, Solution, SwarmState};

/// Step 2's scalar fitness of one iteration.
pub(super) struct Fitness {
    /// The scalarisation against the archive at the iteration's start.
    pub(super) sc: Scalarizer,
    /// Of each particle's current position (NaN for a fresh particle).
    pub(super) current: Vec<f64>,
    /// Of each particle's personal best (infinite without one).
    pub(super) best: Vec<f64>,
    /// The least and the mean of the current fitness of the evaluated particles.
    pub(super) min: f64,
    /// See `min`.
    pub(super) average: f64,
    /// The archive members' crowding distances (for leader selection).
    pub(super) crowding: Vec<f64>,
}

/// Step 3's dead zones of one iteration.
pub(super) struct Zones {
    /// The dead zone with this iteration's radius (DZIA-PSO, DP-DZIA-PSO).
    pub(super) dead_zone: Option<crate::strategies::dead_zone::DeadZone>,
    /// Per particle, the particle whose zone caught it.
    pub(super) caught: Vec<Option<usize>>,
    /// How many were caught.
    pub(super) resets: usize,
}

/// Step 4's new positions and velocities, one per particle.
pub(super) struct Moves {
    pub(super) x: Vec<Vec<f64>>,
    pub(super) v: Vec<Vec<f64>>,
}

impl Moves {
    pub(super) fn push(&mut self, x: Vec<f64>, v: Vec<f64>) {
        self.x.push(x);
        self.v.push(v);
    }
}

/// Each particle's personal best before the update.
pub(super) fn personal_bests(state: &SwarmState) -> Vec<Option<Solution>> {
    state.particles.iter().map(|p| p.best.clone()).collect()
}

/// Removes the fresh particles past the first `evaluated` (the budget left them
/// unevaluated): they never joined.
pub(super) fn drop_unevaluated_fresh(state: &mut SwarmState, evaluated: usize) {
    let mut i = evaluated;
    while i < state.particles.len() {
        if state.particles[i].is_fresh() {
            state.particles.remove(i);
        } else {
            i += 1;
        }
    }
}

/// What the mechanisms did in one iteration's move step (for the record).
#[derive(Default)]
pub(super) struct Acts {
    pub(super) archive_mutations: usize,
    pub(super) w: Option<[f64; 2]>,
    pub(super) c1: Option<[f64; 2]>,
    pub(super) c2: Option<[f64; 2]>,
}

impl Acts {
    /// Notes one velocity step's inertia and learning factors.
    pub(super) fn note(&mut self, w: f64, (c1, c2): (f64, f64)) {
        let widen = |r: &mut Option<[f64; 2]>, v: f64| {
            *r = Some(match *r {
                None => [v, v],
                Some([lo, hi]) => [lo.min(v), hi.max(v)],
            });
        };
        widen(&mut self.w, w);
        widen(&mut self.c1, c1);
        widen(&mut self.c2, c2);
    }
}

/// The scalar fitness of each particle's current position; `fresh` stands for a particle
/// that has no evaluated position yet.
pub(super) fn current_fitness(sc: &Scalarizer, particles: &[Particle], fresh: f64) -> Vec<f64> {
    particles
        .iter()
        .map(|p| {
            if p.is_fresh() {
                fresh
            } else {
                sc.fitness(p.point())
            }
        })
        .collect()
}

/// The scalar fitness of each particle's personal best; infinite for a particle without
/// one.
pub(super) fn best_fitness(sc: &Scalarizer, particles: &[Particle]) -> Vec<f64> {
    particles
        .iter()
        .map(|p| p.best.as_ref().map_or(f64::INFINITY, |b| sc.fitness(b)))
        .collect()
}

/// Index of the smallest value (the first of equals; 0 for an empty slice).
pub(super) fn argmin(v: &[f64]) -> usize {
    let mut b = 0;
    for i in 1..v.len() {
        if v[i] < v[b] {
            b = i;
        }
    }
    b
}
