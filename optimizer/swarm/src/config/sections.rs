//! The nested sections of a [`SwarmConfig`](crate::SwarmConfig), each with its
//! defaults: [`DeadZoneConfig`] (`[dead_zone]`, DZIA-PSO and DP-DZIA-PSO),
//! [`DynamicConfig`] (`[dynamic]`, DP-DZIA-PSO) and [`ArchiveMutationConfig`]
//! (`[archive_mutation]`, two objectives).

use serde::{Deserialize, Serialize};

use crate::strategies::archive_mutation::ArchiveOperator;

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
    /// [`LearningFactors::Adaptive`](crate::strategies::learning::LearningFactors)).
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
/// [`ArchiveMutation`](crate::strategies::archive_mutation::ArchiveMutation)):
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
