//! Archive-guided mutation (a multi-objective reading, not in the paper): some particles,
//! instead of taking a velocity step, are sent to a perturbed copy of an archive member.
//!
//! With two objectives the velocity rule spreads the swarm along the front well (the
//! archive covers every piece of a disconnected front) but refines it slowly in the
//! variables on which the whole front agrees: the archive sits a little above the front.
//! A PSO step never refines a leader in place, because a particle only passes near its
//! leader on its way between its personal best and the leader. A small perturbation of a
//! leader is a local search around the archive: a copy that improves a variable the
//! front agrees on dominates its parent and replaces it; a copy that moves along the
//! front fills a gap. The archive itself does the selection.
//!
//! Operators ([`ArchiveOperator`]):
//!
//! * `differential` (default): DE/rand/1/bin around the leader,
//!   `x_d = clamp(l_d + F (b_d - c_d))` for each variable with probability `CR` (at least
//!   one), `b` and `c` two archive members drawn uniformly; the step shrinks by itself in
//!   the variables where the archive has converged and stays wide along the front.
//! * `polynomial`: Deb's bounded polynomial mutation (index `eta`) of each variable with
//!   probability `1/D` (at least one), as NSGA-II and SMPSO mutate.
//!
//! Schedule: from the fraction `start` of the budget (evaluations or iterations,
//! whichever is further), each particle that would take a velocity step is instead sent
//! to a perturbed leader with probability `probability`; its velocity is zeroed. The
//! leader is drawn by the same crowding tournament as the social leaders, so the sparse
//! parts and the ends of every front piece are refined first. The budget and the number
//! of particles are unchanged (the copy is the particle's next position).
//!
//! With one objective this strategy is never built (the archive is one point, and the
//! single-objective runs stay exactly as before); `probability = 0` turns it off for two
//! objectives too.

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::turbulence::polynomial;
use crate::config::ArchiveMutationConfig;
use crate::problem::Bound;
use crate::state::Solution;

/// How the copy of a leader is perturbed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ArchiveOperator {
    /// DE/rand/1/bin around the leader with two archive members' difference.
    #[default]
    Differential,
    /// Polynomial mutation of the leader.
    Polynomial,
}

/// Archive-guided mutation: the hook of an [`ArchiveMutationConfig`], whose fields
/// (probability, start, operator, `CR`, `F`, `eta`) it acts on as they are configured.
#[derive(Clone, Debug, PartialEq)]
pub struct ArchiveMutation {
    /// The schedule and the perturbation.
    pub config: ArchiveMutationConfig,
}

impl ArchiveMutation {
    /// The hook of `config`.
    pub fn new(config: ArchiveMutationConfig) -> Self {
        Self { config }
    }

    /// Whether it acts at `progress` (fraction of the budget used, in [0, 1]).
    pub fn active(&self, progress: f64) -> bool {
        self.config.probability > 0.0 && progress >= self.config.start
    }

    /// One draw: whether this particle is sent to a perturbed leader.
    pub fn fires<R: Rng>(&self, rng: &mut R) -> bool {
        rng.random::<f64>() < self.config.probability
    }

    /// A perturbed copy of `leader`; `archive` supplies the DE difference (with fewer
    /// than three members the polynomial mutation is used).
    pub fn perturb<R: Rng>(
        &self,
        rng: &mut R,
        leader: &[f64],
        archive: &[Solution],
        bounds: &[Bound],
    ) -> Vec<f64> {
        let mut x = leader.to_vec();
        let n = x.len();
        if n == 0 {
            return x;
        }
        let differential =
            self.config.operator == ArchiveOperator::Differential && archive.len() >= 3;
        let (b, c) = if differential {
            let b = &archive[rng.random_range(0..archive.len())].params;
            let c = &archive[rng.random_range(0..archive.len())].params;
            (Some(b), Some(c))
        } else {
            (None, None)
        };
        let rate = if differential {
            self.config.crossover
        } else {
            1.0 / n as f64
        };
        let forced = rng.random_range(0..n);
        for d in 0..n {
            let hit = rng.random::<f64>() < rate;
            if !(hit || d == forced) {
                continue;
            }
            x[d] = match (b, c) {
                (Some(b), Some(c)) => {
                    bounds[d].clamp(leader[d] + self.config.scale * (b[d] - c[d]))
                }
                _ => polynomial(rng, x[d], bounds[d], self.config.eta),
            };
        }
        x
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn sol(x: f64) -> Solution {
        Solution::new(vec![x; 10], vec![x, 1.0 - x])
    }

    #[test]
    fn perturbs_near_the_leader_inside_the_bounds() {
        let b = vec![Bound::new(0.0, 1.0); 10];
        let leader = vec![0.5; 10];
        let archive = vec![sol(0.4), sol(0.5), sol(0.6)];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for operator in [ArchiveOperator::Differential, ArchiveOperator::Polynomial] {
            let m = ArchiveMutation::new(ArchiveMutationConfig {
                probability: 1.0,
                start: 0.5,
                operator,
                crossover: 0.3,
                scale: 0.3,
                eta: 20.0,
            });
            assert!(!m.active(0.49) && m.active(0.5));
            for _ in 0..100 {
                let x = m.perturb(&mut rng, &leader, &archive, &b);
                assert!(x.iter().all(|v| (0.0..=1.0).contains(v)));
                assert!(x.iter().all(|v| (v - 0.5).abs() < 0.5));
                if operator == ArchiveOperator::Differential {
                    // |F (b - c)| <= 0.3 * 0.2.
                    assert!(x.iter().all(|v| (v - 0.5).abs() <= 0.06 + 1e-12));
                }
            }
            let off = ArchiveMutation::new(ArchiveMutationConfig {
                probability: 0.0,
                ..m.config
            });
            assert!(!off.active(1.0));
        }
    }
}
