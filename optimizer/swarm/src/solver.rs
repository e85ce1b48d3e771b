//! The one swarm core: an argmin-shaped [`Solver`] trait and [`Swarm`], its only
//! implementation, whose behaviour is set by [`Strategies`] hooks.
//!
//! One iteration of [`Swarm::next_iter`], in order:
//!
//! 1. **Population control** (DP-DZIA-PSO, Eq. 24): evolutionary-state estimation on the
//!    current positions; converged: remove particles at random (never the best);
//!    jumping out: add fresh particles at random positions.
//! 2. **Fitness**: the scalar fitness of each current position and personal best
//!    ([`Scalarizer`], a function of the archive).
//! 3. **Dead zone** (DZIA-PSO, DP-DZIA-PSO, Eq. 15-23): if the last iteration's H1/H2
//!    test failed, find the particles caught in a dead zone; `K` grows.
//! 4. **Move**: fresh particles stay where they were put; caught particles are
//!    re-initialised (Eq. 19-21) and excluded from the zone (Eq. 22-23); every other
//!    particle picks a leader, gets its inertia (constant or Eq. 25) and learning factors
//!    (constant or Eq. 26), takes a clamped velocity step, then maybe turbulence. With two
//!    objectives a particle may instead be sent to a perturbed copy of an archive leader
//!    (archive-guided mutation, `strategies/archive_mutation.rs`).
//! 5. **Evaluate** all positions as one batch (truncated to the remaining budget; the
//!    particles left out keep their previous position, fresh ones left out are dropped).
//! 6. **Update** personal bests, the archive, and the H1/H2 test (Eq. 17-18) of this
//!    iteration.
//!
//! Every random draw comes from `state.rng`, in a fixed order, so the same seed gives
//! bit-identical runs.

use rand::Rng;

use super::config::SwarmConfig;
use super::dominance::dominates;
use super::error::SwarmError;
use super::evaluator::Evaluator;
use super::executor::TerminationReason;
use super::scalar::Scalarizer;
use super::state::{Evolution, IterationRecord, Particle, Solution, SwarmState};
use super::strategies::population::{mean_distances, EvolutionaryState};
use super::strategies::Strategies;
use crate::problem::Problem;

mod steps;

use steps::{
    argmin, best_fitness, current_fitness, drop_unevaluated_fresh, personal_bests, Acts, Fitness,
    Moves, Zones,
};

/// argmin's solver shape: `init` once, `next_iter` until `terminate` says stop. State goes
/// in by value and comes back out; the solver keeps nothing between calls but its
/// configuration.
pub trait Solver {
    /// Name for reports.
    fn name(&self) -> &'static str;

    /// Creates and evaluates the initial population (iteration 0).
    fn init<P: Problem + ?Sized>(
        &mut self,
        eval: &mut Evaluator<'_, P>,
        state: SwarmState,
    ) -> Result<SwarmState, SwarmError>;

    /// One iteration.
    fn next_iter<P: Problem + ?Sized>(
        &mut self,
        eval: &mut Evaluator<'_, P>,
        state: SwarmState,
    ) -> Result<SwarmState, SwarmError>;

    /// Whether to stop, and why.
    fn terminate(&self, state: &SwarmState) -> Option<TerminationReason>;
}

/// PSO, DZIA-PSO or DP-DZIA-PSO: one core, the algorithm picks the hooks.
#[derive(Clone, Debug)]
pub struct Swarm {
    config: SwarmConfig,
    strategies: Strategies,
}

impl Swarm {
    /// The swarm of `config` (validated by the caller) for `n_objectives`.
    ///
    /// The swarm runs [`SwarmConfig::effective`]: under the paper's readings every field
    /// outside the paper (here and in the hooks) takes the paper's value.
    pub fn new(config: SwarmConfig, n_objectives: usize) -> Self {
        let config = config.effective();
        let strategies = Strategies::from_config(&config, n_objectives);
        Self { config, strategies }
    }

    /// The hooks in use.
    pub fn strategies(&self) -> &Strategies {
        &self.strategies
    }

    fn random_position<R: Rng>(rng: &mut R, state_bounds: &[crate::problem::Bound]) -> Vec<f64> {
        state_bounds
            .iter()
            .map(|b| b.lo + rng.random::<f64>() * b.width())
            .collect()
    }

    fn record(
        state: &SwarmState,
        batch: usize,
        resets: usize,
        ese: Option<EvolutionaryState>,
    ) -> IterationRecord {
        let best = if state.n_objectives == 1 {
            state
                .archive
                .members()
                .first()
                .map(|m| m.objectives.clone())
                .unwrap_or_default()
        } else {
            state
                .archive
                .extents()
                .map(|(lo, _)| lo)
                .unwrap_or_default()
        };
        IterationRecord {
            iteration: state.iteration.unwrap_or(0),
            evaluations: state.evaluations,
            batch_size: batch,
            population: state.particles.len(),
            best,
            archive_size: state.archive.len(),
            archive_mutations: 0,
            inertia: None,
            c1: None,
            c2: None,
            dead_zone_radius: None,
            dead_zone_resets: resets,
            dead_zones: state.dead_zones,
            ese,
            evolution: state.evolution,
        }
    }

    /// Fraction of the budget reached at the start of iteration `k`: the larger of
    /// evaluations used / `max_evals` and `k / iterations` (only the limits that are set).
    fn progress(&self, state: &SwarmState, k: usize) -> f64 {
        let by_evals = self
            .config
            .max_evals
            .map_or(0.0, |m| state.evaluations as f64 / m as f64);
        let by_iters = self
            .config
            .iterations
            .map_or(0.0, |it| k as f64 / it.max(1) as f64);
        by_evals.max(by_iters).min(1.0)
    }

    /// The configured scalarisation against the archive as it is now, its ceiling for
    /// infeasible points above every feasible current position and personal best.
    fn scalarizer(&self, state: &SwarmState) -> Scalarizer {
        let population = state.particles.iter().flat_map(|p| {
            let current = (!p.is_fresh()).then(|| p.point());
            current
                .into_iter()
                .chain(p.best.as_ref().map(Solution::point))
        });
        Scalarizer::with(
            &state.archive,
            state.n_objectives,
            self.config.scalarization,
        )
        .above(population)
    }

    /// Step 1: ESE and population control.
    fn control_population(&self, state: &mut SwarmState) -> Option<EvolutionaryState> {
        let dp = self.strategies.population.as_ref()?;
        if state.particles.len() < 2 {
            return None;
        }
        let sc = self.scalarizer(state);
        let pf = best_fitness(&sc, &state.particles);
        let cf = current_fitness(&sc, &state.particles, f64::INFINITY);
        let g = argmin(&pf);
        let c = argmin(&cf);
        let pos: Vec<&[f64]> = state
            .particles
            .iter()
            .map(|p| p.position.as_slice())
            .collect();
        let d = mean_distances(&pos, &state.bounds);
        let ese = dp.classify(&d, g);
        match ese {
            EvolutionaryState::Converged => {
                let n = state.particles.len();
                let gone = dp.removals(&mut state.rng, n, &[g, c]);
                for &i in gone.iter().rev() {
                    state.particles.remove(i);
                }
            }
            EvolutionaryState::JumpingOut => {
                for _ in 0..dp.additions(state.particles.len()) {
                    let id = state.take_id();
                    let position = Self::random_position(&mut state.rng, &state.bounds);
                    let dim = position.len();
                    state.particles.push(Particle {
                        id,
                        position,
                        velocity: vec![0.0; dim],
                        objectives: Vec::new(),
                        violation: 0.0,
                        best: None,
                        stall: 0,
                    });
                }
            }
            EvolutionaryState::Neutral => {}
        }
        Some(ese)
    }
    /// Step 2: the scalar fitness of every current position and personal best, against
    /// the archive as it is now.
    fn fitness(&self, state: &SwarmState) -> Fitness {
        let sc = self.scalarizer(state);
        let current = current_fitness(&sc, &state.particles, f64::NAN);
        let best = best_fitness(&sc, &state.particles);
        let live: Vec<f64> = current.iter().copied().filter(|f| !f.is_nan()).collect();
        let min = live.iter().copied().fold(f64::INFINITY, f64::min);
        let average = live.iter().sum::<f64>() / live.len().max(1) as f64;
        let crowding = state.archive.crowding();
        Fitness {
            sc,
            current,
            best,
            min,
            average,
            crowding,
        }
    }

    /// Step 3: the dead zone's radius this iteration and the particles caught in one (if
    /// the last iteration's H1/H2 test failed); `K` grows when any is caught.
    fn find_dead_zones(&self, state: &mut SwarmState, fitness: &Fitness) -> Zones {
        let st = &self.strategies;
        let n = state.particles.len();
        let dead_zone = st
            .dead_zone
            .as_ref()
            .map(|dz| dz.for_swarm(&state.particles, &state.bounds));
        let caught = match &dead_zone {
            Some(dz) => dz.caught(
                &state.particles,
                &fitness.best,
                state.evolution,
                &state.bounds,
            ),
            None => vec![None; n],
        };
        let resets = caught.iter().filter(|c| c.is_some()).count();
        if let Some(dz) = &st.dead_zone {
            if resets > 0 {
                state.dead_zones = (state.dead_zones + 1).min(dz.max_zones);
            }
        }
        Zones {
            dead_zone,
            caught,
            resets,
        }
    }

    /// Step 4: every particle's next position and velocity (fresh ones stay, caught ones
    /// are re-initialised and excluded from their zone, the rest mutate from an archive
    /// leader or take a velocity step), and what the mechanisms did.
    fn move_particles(
        &self,
        state: &mut SwarmState,
        k: usize,
        fitness: &Fitness,
        zones: &Zones,
    ) -> (Moves, Acts) {
        let st = &self.strategies;
        let progress = self.progress(state, k);
        let vmax = st.velocity.limits(&state.archive, &state.bounds);
        let n = state.particles.len();
        let mut moves = Moves {
            x: Vec::with_capacity(n),
            v: Vec::with_capacity(n),
        };
        let mut acts = Acts::default();
        let SwarmState {
            particles,
            archive,
            rng,
            bounds,
            dead_zones,
            ..
        } = state;
        let range = st
            .dead_zone
            .as_ref()
            .map(|dz| dz.range(*dead_zones, bounds));
        for (i, p) in particles.iter().enumerate() {
            let Some(pb) = &p.best else {
                moves.push(p.position.clone(), p.velocity.clone());
                continue;
            };
            if let (Some(j), Some(dz), Some(range)) = (zones.caught[i], &zones.dead_zone, &range) {
                let mut x = dz.reset(rng, &pb.params, range, bounds);
                if let Some(centre) = &particles[j].best {
                    dz.exclude(rng, &mut x, &centre.params, bounds);
                }
                moves.push(x, vec![0.0; p.velocity.len()]);
                continue;
            }
            if let Some(am) = st.archive_mutation.as_ref().filter(|a| a.active(progress)) {
                if am.fires(rng) {
                    acts.archive_mutations += 1;
                    let base = st.leader.select(archive, &fitness.crowding, rng);
                    let x = am.perturb(rng, &base.params, archive.members(), bounds);
                    moves.push(x, vec![0.0; p.velocity.len()]);
                    continue;
                }
            }
            let leader = st.leader.select(archive, &fitness.crowding, rng);
            let w = st
                .inertia
                .weight(fitness.current[i], fitness.min, fitness.average);
            let cs = st.learning.factors(
                fitness.current[i],
                fitness.best[i],
                fitness.sc.fitness(leader),
            );
            acts.note(w, cs);
            let mut x = p.position.clone();
            let mut v = p.velocity.clone();
            st.velocity.step(
                rng,
                &mut x,
                &mut v,
                &pb.params,
                &leader.params,
                w,
                cs,
                &vmax,
                bounds,
            );
            st.turbulence.apply(rng, &mut x, bounds);
            moves.push(x, v);
        }
        (moves, acts)
    }

    /// Step 6: each evaluated particle takes its new position, its personal best is
    /// updated (a dominating newcomer replaces it; with two objectives a non-dominated one
    /// may, by `pbest_swap`), and the archive is offered the newcomer.
    fn update_bests(
        &self,
        state: &mut SwarmState,
        moves: Moves,
        evals: Vec<crate::problem::Evaluation>,
        caught: &[Option<usize>],
    ) {
        let multi = state.n_objectives > 1;
        let pbest_swap = self.config.pbest_swap;
        let SwarmState {
            particles,
            archive,
            rng,
            ..
        } = state;
        for (i, ((x, v), e)) in moves.x.into_iter().zip(moves.v).zip(evals).enumerate() {
            let p = &mut particles[i];
            let cur = Solution {
                params: x.clone(),
                objectives: e.objectives.clone(),
                violation: e.violation,
            };
            p.position = x;
            p.velocity = v;
            p.objectives = e.objectives;
            p.violation = e.violation;
            match &p.best {
                None => {
                    p.best = Some(cur.clone());
                    p.stall = 0;
                }
                Some(b) => {
                    if dominates(&cur, b) {
                        p.best = Some(cur.clone());
                        p.stall = 0;
                    } else {
                        // Not strictly better. With two objectives a non-dominated
                        // newcomer replaces the personal best with probability
                        // `pbest_swap` (default 1/2, MOPSO's coin), which does not
                        // count as an improvement.
                        if multi && !dominates(b, &cur) && rng.random_bool(pbest_swap) {
                            p.best = Some(cur.clone());
                        }
                        p.stall += 1;
                    }
                }
            }
            if caught[i].is_some() {
                p.stall = 0;
            }
            archive.insert(cur);
        }
    }

    /// H1/H2 of Eq. 17-18 for this iteration, old and new personal bests scored alike
    /// (against the archive after the update); `None` if no particle had both.
    fn evolution_test(
        &self,
        state: &SwarmState,
        old_best: &[Option<Solution>],
    ) -> Option<Evolution> {
        let sc = self.scalarizer(state);
        let (mut ob, mut nb, mut om, mut nm, mut cnt) =
            (f64::INFINITY, f64::INFINITY, 0.0, 0.0, 0usize);
        for (p, old) in state.particles.iter().zip(old_best) {
            let (Some(old), Some(new)) = (old, &p.best) else {
                continue;
            };
            let (fo, fnew) = (sc.fitness(old), sc.fitness(new));
            ob = ob.min(fo);
            nb = nb.min(fnew);
            om += fo;
            nm += fnew;
            cnt += 1;
        }
        let improved = |new: f64, old: f64| match &self.strategies.dead_zone {
            Some(dz) => dz.improved(new, old),
            None => new < old,
        };
        (cnt > 0).then_some(Evolution {
            h1: improved(nb, ob),
            h2: improved(nm, om),
        })
    }
}

impl Solver for Swarm {
    fn name(&self) -> &'static str {
        self.config.algorithm.name()
    }

    fn init<P: Problem + ?Sized>(
        &mut self,
        eval: &mut Evaluator<'_, P>,
        mut state: SwarmState,
    ) -> Result<SwarmState, SwarmError> {
        let n = self.config.population;
        let mut ids = Vec::with_capacity(n);
        let mut points = Vec::with_capacity(n);
        for _ in 0..n {
            ids.push(state.take_id());
            points.push(Self::random_position(&mut state.rng, &state.bounds));
        }
        let evals = eval.evaluate(&mut state.evaluations, 0, &ids, &points)?;
        let dim = state.dim();
        for ((id, x), e) in ids.into_iter().zip(points).zip(evals) {
            let s = Solution {
                params: x.clone(),
                objectives: e.objectives.clone(),
                violation: e.violation,
            };
            state.archive.insert(s.clone());
            state.particles.push(Particle {
                id,
                position: x,
                velocity: vec![0.0; dim],
                objectives: e.objectives,
                violation: e.violation,
                best: Some(s),
                stall: 0,
            });
        }
        state.iteration = Some(0);
        let batch = state.particles.len();
        let rec = Self::record(&state, batch, 0, None);
        state.history.push(rec);
        Ok(state)
    }

    fn next_iter<P: Problem + ?Sized>(
        &mut self,
        eval: &mut Evaluator<'_, P>,
        mut state: SwarmState,
    ) -> Result<SwarmState, SwarmError> {
        let k = state.iteration.map_or(0, |i| i + 1);
        // 1. Population control.
        let ese = self.control_population(&mut state);
        // 2. Fitness.
        let fitness = self.fitness(&state);
        // 3. Dead zone.
        let zone = self.find_dead_zones(&mut state, &fitness);
        // 4. Move.
        let (moves, acts) = self.move_particles(&mut state, k, &fitness, &zone);
        // 5. Evaluate.
        let ids: Vec<_> = state.particles.iter().map(|p| p.id).collect();
        let evals = eval.evaluate(&mut state.evaluations, k, &ids, &moves.x)?;
        let m = evals.len();
        // 6. Update.
        let old_best = personal_bests(&state);
        self.update_bests(&mut state, moves, evals, &zone.caught);
        state.evolution = self.evolution_test(&state, &old_best);
        drop_unevaluated_fresh(&mut state, m);

        state.iteration = Some(k);
        let mut rec = Self::record(&state, m, zone.resets, ese);
        rec.archive_mutations = acts.archive_mutations;
        rec.inertia = acts.w;
        rec.c1 = acts.c1;
        rec.c2 = acts.c2;
        rec.dead_zone_radius = zone.dead_zone.as_ref().map(|dz| dz.radius);
        state.history.push(rec);
        Ok(state)
    }

    fn terminate(&self, state: &SwarmState) -> Option<TerminationReason> {
        if let Some(max) = self.config.max_evals {
            if state.evaluations >= max {
                return Some(TerminationReason::MaxEvaluations);
            }
        }
        if let (Some(max), Some(it)) = (self.config.iterations, state.iteration) {
            if it >= max {
                return Some(TerminationReason::MaxIterations);
            }
        }
        if state.particles.is_empty() {
            return Some(TerminationReason::MaxEvaluations);
        }
        None
    }
}
