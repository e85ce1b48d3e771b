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

use serde::{Deserialize, Serialize};

use super::scalar::Scalarization;
use super::strategies::archive_mutation::ArchiveOperator;

/// Which of the three swarms to run; all are configurations of one core
/// ([`crate::swarm::Swarm`]), not separate loops.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Algorithm {
    /// Plain PSO: constant inertia and learning factors, velocity clamp, turbulence.
    Pso,
    /// PSO plus the dead-zone strategy (Eq. 15-23).
    DziaPso,
    /// DZIA-PSO plus evolutionary-state estimation with a dynamic population (Eq. 24),
    /// adaptive inertia (Eq. 25) and adaptive learning factors (Eq. 26).
    #[default]
    DpDziaPso,
}

impl Algorithm {
    /// The kebab-case name used in TOML and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Pso => "pso",
            Algorithm::DziaPso => "dzia-pso",
            Algorithm::DpDziaPso => "dp-dzia-pso",
        }
    }

    /// Whether the dead-zone strategy (Eq. 15-23) is on.
    pub fn has_dead_zone(self) -> bool {
        matches!(self, Algorithm::DziaPso | Algorithm::DpDziaPso)
    }

    /// Whether ESE, dynamic population and adaptive inertia / learning factors
    /// (Eq. 24-26) are on.
    pub fn is_dynamic(self) -> bool {
        matches!(self, Algorithm::DpDziaPso)
    }

    /// All three, in the paper's order.
    pub const ALL: [Algorithm; 3] = [Algorithm::Pso, Algorithm::DziaPso, Algorithm::DpDziaPso];
}

impl std::fmt::Display for Algorithm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Algorithm {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "pso" => Ok(Algorithm::Pso),
            "dzia-pso" => Ok(Algorithm::DziaPso),
            "dp-dzia-pso" => Ok(Algorithm::DpDziaPso),
            other => Err(format!(
                "unknown algorithm `{other}`; expected pso, dzia-pso or dp-dzia-pso"
            )),
        }
    }
}

/// Parameters of the dead-zone strategy (Eq. 15-23), used by DZIA-PSO and DP-DZIA-PSO.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeadZoneConfig {
    /// Dead-zone radius `d_r` of Eq. 22, as an RMS distance in the unit box (each variable
    /// divided by its range), so it is a fraction of the range per coordinate.
    /// Default 0.01 (tuned on ZDT1-2 and Rastrigin; 0.05 hurt both).
    pub radius: f64,
    /// Iterations a personal best must have gone without improving before its particle
    /// can be caught in a dead zone ("stops improving", docs/paper.md, reading 6). Default 10.
    pub patience: usize,
    /// `K^max` of Eq. 20: the dead-zone count at which the re-initialisation range stops
    /// shrinking; must be > 1. Default 5.
    pub max_zones: usize,
}

impl Default for DeadZoneConfig {
    fn default() -> Self {
        Self {
            radius: 0.01,
            patience: 10,
            max_zones: 5,
        }
    }
}

/// Parameters of DP-DZIA-PSO: ESE and dynamic population (Eq. 24), adaptive inertia
/// (Eq. 25) and adaptive learning factors (Eq. 26).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DynamicConfig {
    /// Smallest population the swarm may shrink to. Default 50.
    pub min_population: usize,
    /// Largest population the swarm may grow to. Default 300.
    pub max_population: usize,
    /// Particles removed ("converged") or added ("jumping out") per ESE event. Default 10.
    pub step: usize,
    /// Evolutionary factor `(d_g - d_min) / (d_max - d_min)` at or below which the swarm
    /// is "converged". The paper's strict test ("d_g smaller than all others") is 0.
    /// Default 0.0.
    pub converged_below: f64,
    /// Evolutionary factor at or above which the swarm is "jumping out". The paper's
    /// strict test ("d_g larger than all others") is 1. Default 1.0.
    pub jumping_out_above: f64,
    /// `w_min` of Eq. 25. Default 0.4.
    pub w_min: f64,
    /// `w_max` of Eq. 25. Default 0.8.
    pub w_max: f64,
    /// `k_1` of Eq. 26, in [0, 3.5]. Default 2.0.
    pub k1: f64,
    /// `k_2` of Eq. 26, in [0, 3.5]. Default 2.0.
    pub k2: f64,
    /// Floor of the Eq. 26 learning factors (0 = as printed; see
    /// [`LearningFactors::Adaptive`](crate::swarm::strategies::learning::LearningFactors)).
    /// Default 1.0.
    pub c_min: f64,
    /// Floor of the Eq. 26 learning factors with two objectives (a reading), used there
    /// instead of `c_min`. Default 2.5. With the archive-normalised scalar fitness the
    /// relative differences of Eq. 26 are small, so with `k1 = k2 = 2` this floor is what
    /// the factors are: `c1 = c2 = 2.5` (a strong pull that, without Table 5's small
    /// speed limit, lets particles overshoot their leaders; 1.0 and 2.0 were worse on
    /// ZDT3). `1.0` restores the single-objective floor.
    pub c_min_multi: f64,
}

impl Default for DynamicConfig {
    fn default() -> Self {
        Self {
            min_population: 50,
            max_population: 300,
            step: 10,
            converged_below: 0.0,
            jumping_out_above: 1.0,
            w_min: 0.4,
            w_max: 0.8,
            k1: 2.0,
            k2: 2.0,
            c_min: 1.0,
            c_min_multi: 2.5,
        }
    }
}

/// Archive-guided mutation (two objectives only; see
/// [`ArchiveMutation`](crate::swarm::strategies::archive_mutation::ArchiveMutation)):
/// from the fraction `start` of the budget, a particle is, with probability
/// `probability`, sent to a perturbed copy of an archive leader instead of taking a
/// velocity step. Not in the paper; never used with one objective.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArchiveMutationConfig {
    /// Per-particle probability once active; 0 turns it off. Default 0.4.
    pub probability: f64,
    /// Fraction of the budget (evaluations or iterations, whichever is further) from
    /// which it is active, in [0, 1]. Default 0 (the whole run; 0.5 was worse on ZDT3).
    pub start: f64,
    /// The perturbation: `differential` (DE/rand/1/bin around the leader, default) or
    /// `polynomial`.
    pub operator: ArchiveOperator,
    /// DE crossover rate `CR`, in [0, 1]. Default 0.3.
    pub crossover: f64,
    /// DE scale factor `F`, in [0, 2]. Default 0.3.
    pub scale: f64,
    /// Distribution index of the polynomial operator. Default 20.
    pub eta: f64,
}

impl Default for ArchiveMutationConfig {
    fn default() -> Self {
        Self {
            probability: 0.4,
            start: 0.0,
            operator: ArchiveOperator::Differential,
            crossover: 0.3,
            scale: 0.3,
            eta: 20.0,
        }
    }
}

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
    /// [`VelocityRule`](crate::swarm::strategies::velocity::VelocityRule)): with two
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
    /// [`Scalarizer`](crate::swarm::Scalarizer)). Default `normalised-sum`.
    pub scalarization: Scalarization,
    /// Dead-zone parameters (DZIA-PSO, DP-DZIA-PSO).
    pub dead_zone: DeadZoneConfig,
    /// Dynamic-population and adaptive parameters (DP-DZIA-PSO).
    pub dynamic: DynamicConfig,
    /// Archive-guided mutation (two objectives, all three algorithms).
    pub archive_mutation: ArchiveMutationConfig,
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
        }
    }
}

/// A [`SwarmConfig`] field out of range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("`SwarmConfig`: {field} {reason}")]
pub struct ConfigError {
    /// The offending field, dotted for nested ones (`dead_zone.radius`).
    pub field: &'static str,
    /// What is wrong, with the value given.
    pub reason: String,
}

fn err(field: &'static str, reason: String) -> Result<(), ConfigError> {
    Err(ConfigError { field, reason })
}

fn check_range(field: &'static str, v: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
    if !(v.is_finite() && v >= lo && v <= hi) {
        return err(field, format!("must be in [{lo}, {hi}], got {v}"));
    }
    Ok(())
}

impl SwarmConfig {
    /// The default configuration with another algorithm.
    pub fn for_algorithm(algorithm: Algorithm) -> Self {
        Self {
            algorithm,
            ..Self::default()
        }
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.population < 2 {
            return err(
                "population",
                format!("must be >= 2, got {}", self.population),
            );
        }
        if self.iterations.is_none() && self.max_evals.is_none() {
            return err(
                "iterations",
                "and max_evals cannot both be unlimited".into(),
            );
        }
        if self.max_evals == Some(0) {
            return err("max_evals", "must be >= 1, got 0".into());
        }
        check_range("inertia", self.inertia, 0.0, 2.0)?;
        check_range("c1", self.c1, 0.0, 10.0)?;
        check_range("c2", self.c2, 0.0, 10.0)?;
        if !(self.velocity_clamp.is_finite()
            && self.velocity_clamp > 0.0
            && self.velocity_clamp <= 1.0)
        {
            return err(
                "velocity_clamp",
                format!("must be in (0, 1], got {}", self.velocity_clamp),
            );
        }
        if !(self.velocity_clamp_multi.is_finite()
            && self.velocity_clamp_multi > 0.0
            && self.velocity_clamp_multi <= 1.0)
        {
            return err(
                "velocity_clamp_multi",
                format!("must be in (0, 1], got {}", self.velocity_clamp_multi),
            );
        }
        check_range(
            "velocity_leader_spread",
            self.velocity_leader_spread,
            0.0,
            2.0,
        )?;
        check_range("mutation_probability", self.mutation_probability, 0.0, 1.0)?;
        if !(self.mutation_eta.is_finite() && self.mutation_eta >= 0.0) {
            return err(
                "mutation_eta",
                format!("must be >= 0, got {}", self.mutation_eta),
            );
        }
        check_range("pbest_swap", self.pbest_swap, 0.0, 1.0)?;
        if self.archive_size < 1 {
            return err(
                "archive_size",
                format!("must be >= 1, got {}", self.archive_size),
            );
        }
        let dz = &self.dead_zone;
        if !(dz.radius.is_finite() && dz.radius > 0.0 && dz.radius <= 1.0) {
            return err(
                "dead_zone.radius",
                format!("must be in (0, 1], got {}", dz.radius),
            );
        }
        if dz.max_zones < 2 {
            return err(
                "dead_zone.max_zones",
                format!("must be > 1 (Eq. 20 needs K^max > 1), got {}", dz.max_zones),
            );
        }
        let dy = &self.dynamic;
        if dy.min_population < 2 {
            return err(
                "dynamic.min_population",
                format!("must be >= 2, got {}", dy.min_population),
            );
        }
        if dy.max_population < dy.min_population {
            return err(
                "dynamic.max_population",
                format!(
                    "must be >= dynamic.min_population ({}), got {}",
                    dy.min_population, dy.max_population
                ),
            );
        }
        if self.algorithm.is_dynamic()
            && !(dy.min_population..=dy.max_population).contains(&self.population)
        {
            return err(
                "population",
                format!(
                    "must lie in dynamic.min_population..=dynamic.max_population ({}..={}), got {}",
                    dy.min_population, dy.max_population, self.population
                ),
            );
        }
        check_range("dynamic.converged_below", dy.converged_below, 0.0, 1.0)?;
        check_range("dynamic.jumping_out_above", dy.jumping_out_above, 0.0, 1.0)?;
        if dy.jumping_out_above <= dy.converged_below {
            return err(
                "dynamic.jumping_out_above",
                format!(
                    "must be > dynamic.converged_below ({}), got {}",
                    dy.converged_below, dy.jumping_out_above
                ),
            );
        }
        check_range("dynamic.w_min", dy.w_min, 0.0, 2.0)?;
        check_range("dynamic.w_max", dy.w_max, dy.w_min, 2.0)?;
        check_range("dynamic.k1", dy.k1, 0.0, 3.5)?;
        check_range("dynamic.k2", dy.k2, 0.0, 3.5)?;
        check_range("dynamic.c_min", dy.c_min, 0.0, 3.5)?;
        check_range("dynamic.c_min_multi", dy.c_min_multi, 0.0, 3.5)?;
        let am = &self.archive_mutation;
        check_range("archive_mutation.probability", am.probability, 0.0, 1.0)?;
        check_range("archive_mutation.start", am.start, 0.0, 1.0)?;
        check_range("archive_mutation.crossover", am.crossover, 0.0, 1.0)?;
        check_range("archive_mutation.scale", am.scale, 0.0, 2.0)?;
        if !(am.eta.is_finite() && am.eta >= 0.0) {
            return err(
                "archive_mutation.eta",
                format!("must be >= 0, got {}", am.eta),
            );
        }
        Ok(())
    }
}

#[cfg(test)]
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

    #[test]
    fn rejects_small_population_naming_the_field() {
        let c = SwarmConfig {
            population: 1,
            ..SwarmConfig::default()
        };
        let e = c.validate().unwrap_err();
        assert_eq!(
            e.to_string(),
            "`SwarmConfig`: population must be >= 2, got 1"
        );
    }

    #[test]
    fn rejects_bad_nested_fields() {
        let mut c = SwarmConfig::default();
        c.dead_zone.max_zones = 1;
        assert_eq!(c.validate().unwrap_err().field, "dead_zone.max_zones");
        let mut c = SwarmConfig::default();
        c.dynamic.k1 = 4.0;
        assert_eq!(c.validate().unwrap_err().field, "dynamic.k1");
        let c = SwarmConfig {
            velocity_clamp: 0.0,
            ..SwarmConfig::default()
        };
        assert_eq!(c.validate().unwrap_err().field, "velocity_clamp");
    }

    #[test]
    fn toml_names_the_algorithm_in_kebab_case() {
        let c: SwarmConfig = toml::from_str("algorithm = \"dzia-pso\"\npopulation = 30\n").unwrap();
        assert_eq!(c.algorithm, Algorithm::DziaPso);
        assert_eq!(c.population, 30);
        assert_eq!(c.inertia, 0.6);
        let back = toml::to_string(&c).unwrap();
        assert!(back.contains("algorithm = \"dzia-pso\""));
    }
}
