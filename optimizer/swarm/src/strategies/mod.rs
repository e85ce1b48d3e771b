//! Strategy hooks of the one swarm core, one rule per file. The three algorithms differ
//! only in which of these [`Strategies`] holds (built by [`Strategies::from_config`]).

pub mod archive_mutation;
pub mod dead_zone;
pub mod inertia;
pub mod leader;
pub mod learning;
pub mod population;
pub mod turbulence;
pub mod velocity;

use self::archive_mutation::ArchiveMutation;
use self::dead_zone::DeadZone;
use self::inertia::InertiaSchedule;
use self::leader::LeaderSelection;
use self::learning::LearningFactors;
use self::population::DynamicPopulation;
use self::turbulence::Turbulence;
use self::velocity::VelocityRule;
use super::config::SwarmConfig;

/// The hooks of one algorithm.
#[derive(Clone, Debug, PartialEq)]
pub struct Strategies {
    /// Velocity update, clamp and bound handling.
    pub velocity: VelocityRule,
    /// Inertia schedule (constant, or Eq. 25).
    pub inertia: InertiaSchedule,
    /// Learning factors (constant, or Eq. 26).
    pub learning: LearningFactors,
    /// Leader selection (global best, or a crowding tournament in the archive).
    pub leader: LeaderSelection,
    /// Turbulence (mutation).
    pub turbulence: Turbulence,
    /// Dead-zone re-initialisation (Eq. 15-23), if on.
    pub dead_zone: Option<DeadZone>,
    /// ESE and population control (Eq. 24), if on.
    pub population: Option<DynamicPopulation>,
    /// Archive-guided mutation (two objectives only), if on.
    pub archive_mutation: Option<ArchiveMutation>,
}

impl Strategies {
    /// PSO, DZIA-PSO or DP-DZIA-PSO as `config.algorithm` says.
    ///
    /// The hooks are built from [`SwarmConfig::effective`]: under the paper's readings the
    /// non-paper fields are the paper's values whatever the config says.
    pub fn from_config(config: &SwarmConfig, n_objectives: usize) -> Self {
        let config = &config.effective();
        let alg = config.algorithm;
        let dy = &config.dynamic;
        // Two-objective readings (`velocity_clamp_multi`, `c_min_multi`, the archive
        // mutation); a one-objective run is built exactly as before.
        let multi = n_objectives > 1;
        Self {
            velocity: VelocityRule {
                clamp: if multi {
                    config.velocity_clamp_multi
                } else {
                    config.velocity_clamp
                },
                leader_spread: config.velocity_leader_spread,
            },
            inertia: if alg.is_dynamic() {
                InertiaSchedule::Adaptive {
                    w_min: dy.w_min,
                    w_max: dy.w_max,
                }
            } else {
                InertiaSchedule::Constant(config.inertia)
            },
            learning: if alg.is_dynamic() {
                let (k1, k2) = if multi && dy.k_multi > 0.0 {
                    (dy.k_multi, dy.k_multi)
                } else {
                    (dy.k1, dy.k2)
                };
                LearningFactors::Adaptive {
                    k1,
                    k2,
                    c_min: if multi { dy.c_min_multi } else { dy.c_min },
                }
            } else {
                LearningFactors::Constant {
                    c1: config.c1,
                    c2: config.c2,
                }
            },
            leader: if n_objectives == 1 {
                LeaderSelection::GlobalBest
            } else {
                LeaderSelection::CrowdingTournament
            },
            turbulence: Turbulence {
                probability: config.mutation_probability,
                eta: config.mutation_eta,
            },
            dead_zone: alg.has_dead_zone().then(|| {
                let dz = &config.dead_zone;
                let patience = match config.planned_iterations() {
                    Some(it) if dz.patience_fraction > 0.0 => {
                        let scaled = (dz.patience_fraction * it as f64).ceil() as usize;
                        dz.patience.min(scaled.max(2))
                    }
                    _ => dz.patience,
                };
                DeadZone {
                    radius: dz.radius,
                    patience,
                    max_zones: dz.max_zones,
                    improve_tol: dz.improve_tol,
                    radius_spread: dz.radius_spread,
                }
            }),
            population: alg.is_dynamic().then_some(DynamicPopulation {
                min: dy.min_population,
                max: dy.max_population,
                step: dy.step,
                converged_below: dy.converged_below,
                jumping_out_above: dy.jumping_out_above,
            }),
            archive_mutation: (multi && config.archive_mutation.probability > 0.0)
                .then(|| ArchiveMutation::new(config.archive_mutation.clone())),
        }
    }
}

/// RMS distance between two points in the unit box (each coordinate divided by its
/// variable's range): `sqrt(mean_d ((a_d - b_d) / w_d)^2)`, in [0, 1].
pub fn unit_distance(a: &[f64], b: &[f64], bounds: &[crate::problem::Bound]) -> f64 {
    let s: f64 = a
        .iter()
        .zip(b)
        .zip(bounds)
        .map(|((x, y), bd)| {
            let t = (x - y) / bd.width();
            t * t
        })
        .sum();
    (s / a.len().max(1) as f64).sqrt()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::config::Algorithm;

    #[test]
    fn two_objective_readings_leave_one_objective_hooks_alone() {
        for alg in Algorithm::ALL {
            let base = SwarmConfig::for_algorithm(alg);
            let mut other = base.clone();
            other.velocity_clamp_multi = 0.9;
            other.dynamic.c_min_multi = 0.0;
            other.archive_mutation.probability = 0.0;
            let one = Strategies::from_config(&base, 1);
            assert_eq!(one, Strategies::from_config(&other, 1), "{alg}");
            assert_eq!(one.velocity.clamp, 0.08);
            assert!(one.archive_mutation.is_none());
            let two = Strategies::from_config(&base, 2);
            assert_eq!(two.velocity.clamp, 0.5);
            assert!(two.archive_mutation.is_some());
            assert!(Strategies::from_config(&other, 2)
                .archive_mutation
                .is_none());
        }
    }
}
