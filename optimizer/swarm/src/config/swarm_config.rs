//! [`SwarmConfig`]: everything a swarm run needs besides the problem and the seed, and
//! its [`Default`] (Table 5 plus the documented multi-objective readings; see the
//! [module overview](super)).

use serde::{Deserialize, Serialize};

use super::{Algorithm, ArchiveMutationConfig, DeadZoneConfig, DynamicConfig};
use crate::scalar::Scalarization;

/// Everything a swarm run needs besides the problem and the seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SwarmConfig {
    /// Which algorithm. Default [`Algorithm::DpDziaPso`].
    pub algorithm: Algorithm,
    /// Initial population size. Default 200 (Table 5).
    pub population: usize,
    /// Maximum number of iterations after the initial population (iteration 0); `None`
    /// for no limit. Default `Some(100)` (Table 5).
    pub iterations: Option<usize>,
    /// Maximum number of evaluations, counted exactly (the last batch is truncated);
    /// `None` for no limit. Default `None`.
    pub max_evals: Option<usize>,
    /// Constant inertia `w` (PSO, DZIA-PSO). Default 0.6 (Table 5).
    pub inertia: f64,
    /// Cognitive learning factor `c1` (PSO, DZIA-PSO). Default 1.5.
    pub c1: f64,
    /// Social learning factor `c2` (PSO, DZIA-PSO). Default 1.5.
    pub c2: f64,
    /// Velocity clamp as a fraction of each variable's range at the end of the run.
    /// Default 0.08 (Table 5).
    pub velocity_clamp: f64,
    /// Leader-spread speed limit (a reading, see
    /// [`VelocityRule`](crate::strategies::velocity::VelocityRule)): with two
    /// objectives each variable's speed limit is the larger of `velocity_clamp` times its
    /// range and this factor times the extent of the archive (the leaders) in that
    /// variable. 0 = Table 5's fixed limit. With one objective the archive is one point,
    /// so the limit is Table 5's. Default 0.5.
    pub velocity_leader_spread: f64,
    /// Two objectives: the speed-limit floor as a fraction of each variable's range,
    /// used there instead of `velocity_clamp` (a reading; SMPSO limits speeds to half the
    /// range). Default 0.5. With one objective `velocity_clamp` (Table 5's 0.08) applies
    /// unchanged. `0.08` restores Table 5 for two objectives.
    pub velocity_clamp_multi: f64,
    /// Probability that a particle is hit by turbulence (polynomial mutation) in an
    /// iteration. Default 0.07 (Table 5).
    pub mutation_probability: f64,
    /// Distribution index of the polynomial mutation (not in the paper). Default 5
    /// (wider jumps than the usual 20; better on ZDT1-3 and Rastrigin at Table 5's small
    /// speed limit).
    pub mutation_eta: f64,
    /// Capacity of the external archive of non-dominated solutions (two objectives).
    /// Default 200, Table 5's population (read: the archive holds as many leaders as
    /// there are particles; 100 before, worth about 0.002 of hypervolume on ZDT1-2).
    pub archive_size: usize,
    /// Two objectives: probability that a new position that neither dominates nor is
    /// dominated by the personal best replaces it (not counted as an improvement).
    /// Default 1 (SMPSO: the memory follows the particle unless the new position is
    /// dominated; the coin of 0.5 used before kept stale bests and cost 0.01-0.02 of
    /// hypervolume on ZDT1-3). Not used with one objective.
    pub pbest_swap: f64,
    /// Two-objective scalar fitness of Eq. 15-18 and 25-26 (docs/paper.md, reading 9; see
    /// [`Scalarizer`](crate::Scalarizer)). Default `normalised-sum`.
    pub scalarization: Scalarization,
    /// Dead-zone parameters (DZIA-PSO, DP-DZIA-PSO).
    pub dead_zone: DeadZoneConfig,
    /// Dynamic-population and adaptive parameters (DP-DZIA-PSO).
    pub dynamic: DynamicConfig,
    /// Archive-guided mutation (two objectives, all three algorithms).
    pub archive_mutation: ArchiveMutationConfig,
    /// Which readings of the paper: `tuned` (default, every field as set) or `paper`
    /// (Table 5 and the literal equations: the fields named in [`Readings::Paper`] are
    /// replaced by the paper's values; see [`SwarmConfig::effective`]).
    pub readings: Readings,
}

/// Which readings of the paper a run takes.
///
/// With the `clap` feature this is a `clap::ValueEnum`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Readings {
    /// The defaults we defend: each mechanism scaled to act within the run
    /// (dead-zone tests, patience and radius; the ESE thresholds), and the documented
    /// two-objective strategies (archive mutation, speed floor, Eq. 26 floor).
    #[default]
    Tuned,
    /// Table 5 and the equations as printed, nothing else: strict H1/H2 tests, fixed
    /// patience and radius, the strict ESE test (0 and 1), Eq. 26 without a floor,
    /// Table 5's speed limit for every objective count, no archive mutation, no
    /// leader-spread speed limit, a personal best replaced only when dominated.
    Paper,
}

impl Readings {
    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Readings::Tuned => "tuned",
            Readings::Paper => "paper",
        }
    }
}

impl Default for SwarmConfig {
    fn default() -> Self {
        Self {
            algorithm: Algorithm::default(),
            population: 200,
            iterations: Some(100),
            max_evals: None,
            inertia: 0.6,
            c1: 1.5,
            c2: 1.5,
            velocity_clamp: 0.08,
            velocity_leader_spread: 0.5,
            velocity_clamp_multi: 0.5,
            mutation_probability: 0.07,
            mutation_eta: 5.0,
            archive_size: 200,
            pbest_swap: 1.0,
            scalarization: Scalarization::NormalisedSum,
            dead_zone: DeadZoneConfig::default(),
            dynamic: DynamicConfig::default(),
            archive_mutation: ArchiveMutationConfig::default(),
            readings: Readings::Tuned,
        }
    }
}

impl SwarmConfig {
    /// The config the swarm runs: itself under the tuned readings; under the paper's,
    /// with every non-paper field set to the paper's value (the strict tests
    /// `dead_zone.improve_tol = 0`, `dynamic.converged_below = 0`,
    /// `dynamic.jumping_out_above = 1`; no scaling, `dead_zone.patience_fraction = 0`,
    /// `dead_zone.radius_spread = 0`; Eq. 26 as printed, `dynamic.c_min = c_min_multi =
    /// 0`, `dynamic.k_multi = 0` (`k1`, `k2` for every objective count); Table 5's speed limit, `velocity_clamp_multi = velocity_clamp`,
    /// `velocity_leader_spread = 0`; `archive_mutation.probability = 0`; `pbest_swap =
    /// 0`).
    pub fn effective(&self) -> SwarmConfig {
        let mut c = self.clone();
        if c.readings == Readings::Paper {
            c.dead_zone.improve_tol = 0.0;
            c.dead_zone.patience_fraction = 0.0;
            c.dead_zone.radius_spread = 0.0;
            c.dynamic.converged_below = 0.0;
            c.dynamic.jumping_out_above = 1.0;
            c.dynamic.c_min = 0.0;
            c.dynamic.c_min_multi = 0.0;
            c.dynamic.k_multi = 0.0;
            c.velocity_clamp_multi = c.velocity_clamp;
            c.velocity_leader_spread = 0.0;
            c.archive_mutation.probability = 0.0;
            c.pbest_swap = 0.0;
        }
        c
    }

    /// Iterations the run plans after the initial population: `iterations`, or the
    /// evaluation budget over the population when only that is set (`None` if neither).
    pub fn planned_iterations(&self) -> Option<usize> {
        match (self.iterations, self.max_evals) {
            (Some(i), _) => Some(i),
            (None, Some(e)) => Some(e.saturating_sub(self.population) / self.population.max(1)),
            (None, None) => None,
        }
    }

    /// Itself, except that plain PSO runs canonically: under the paper's readings, so Table
    /// 5 alone (inertia, c1, c2, its speed limit, turbulence) and none of the extra
    /// strategies the tuned readings give every swarm (archive-guided mutation, speed floor,
    /// leader-spread limit, personal-best swap). Comparisons of the three swarms
    /// (`cosim compare`, `cosim bench swarm`) run PSO this way: the paper's baseline is the
    /// canonical algorithm, not a tuned multi-objective PSO.
    pub fn canonical(mut self) -> SwarmConfig {
        if self.algorithm == Algorithm::Pso {
            self.readings = Readings::Paper;
        }
        self
    }

    /// The default configuration with another algorithm.
    pub fn for_algorithm(algorithm: Algorithm) -> Self {
        Self {
            algorithm,
            ..Self::default()
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn default_is_table_5_and_valid() {
        let c = SwarmConfig::default();
        assert_eq!(c.population, 200);
        assert_eq!(c.iterations, Some(100));
        assert_eq!(c.inertia, 0.6);
        assert_eq!(c.velocity_clamp, 0.08);
        assert_eq!(c.mutation_probability, 0.07);
        c.validate().unwrap();
    }
}
