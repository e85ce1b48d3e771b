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
    /// Tuned readings: H1/H2 (Eq. 17-18) count an improvement only if the best (mean)
    /// personal-best fitness fell by more than this fraction of its magnitude. On float
    /// fitness the paper's strict test (0) is met by the smallest change, so the swarm
    /// almost always "evolves normally" and no dead zone ever acts. In [0, 1).
    /// Default 1e-3.
    pub improve_tol: f64,
    /// Tuned readings: `patience` scales with the run, `min(patience, max(2,
    /// ceil(fraction x planned iterations)))`, so a 10-iteration run can still catch a
    /// particle (with a fixed 10 it never can). 0 = `patience` as is. In [0, 1].
    /// Default 0.1.
    pub patience_fraction: f64,
    /// Tuned readings: the radius scales with the swarm, `max(radius, spread x mean
    /// distance between particles)` (unit-box RMS, Eq. 24's `d_i` averaged), so a zone
    /// is a fraction of where the swarm is, not of the whole box (in 239 dimensions two
    /// particles are almost never within 0.01 of each other). 0 = `radius` as is.
    /// In [0, 1]. Default 0.25 (0.1 caught nobody in a 20-iteration Rastrigin run).
    pub radius_spread: f64,
}

impl Default for DeadZoneConfig {
    fn default() -> Self {
        Self {
            radius: 0.01,
            patience: 10,
            max_zones: 5,
            improve_tol: 1e-3,
            patience_fraction: 0.1,
            radius_spread: 0.25,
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
    /// is "converged". The paper's strict test ("d_g smaller than all others") is 0,
    /// which the best particle of a large swarm almost never meets (the population then
    /// never changes). Default 0.25 (Zhan et al.'s APSO calls the swarm converging below
    /// about 0.3); 0 under the paper's readings.
    pub converged_below: f64,
    /// Evolutionary factor at or above which the swarm is "jumping out". The paper's
    /// strict test ("d_g larger than all others") is 1. Default 0.75 (APSO: above about
    /// 0.7); 1 under the paper's readings.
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
    /// `k_1 = k_2` of Eq. 26 with two objectives (a reading), in [0, 3.5]; 0 = `k1`, `k2`
    /// as set. Default 3.5, the top of the paper's range: with the floor `c_min_multi`
    /// the factors then range over [1.5, 3.5] (with `k = 2` they could not rise above a
    /// floor of 2 and were constant). On one objective a large `k` hurt (Sphere, Ackley),
    /// so `k1`, `k2` stay 2 there.
    pub k_multi: f64,
    /// Floor of the Eq. 26 learning factors with two objectives (a reading), used there
    /// instead of `c_min`. Default 1.5, the constant `c1 = c2` of PSO and DZIA-PSO: with
    /// the archive-normalised scalar fitness the relative differences of Eq. 26 are
    /// small, so the floor is what most factors are, and at 1.5 DP-DZIA-PSO's pull is
    /// the others' wherever Eq. 26 does not ask for more (the earlier 2.5, above Eq.
    /// 26's reach of 2, made the factors constant and gave DP-DZIA-PSO a stronger pull
    /// than the others, not an adaptive one).
    pub c_min_multi: f64,
}

impl Default for DynamicConfig {
    fn default() -> Self {
        Self {
            min_population: 50,
            max_population: 300,
            step: 10,
            converged_below: 0.25,
            jumping_out_above: 0.75,
            w_min: 0.4,
            w_max: 0.8,
            k1: 2.0,
            k2: 2.0,
            c_min: 1.0,
            k_multi: 3.5,
            c_min_multi: 1.5,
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
