//! Archive-guided mutation (a multi-objective reading, not in the paper): late in the run
//! some particles, instead of taking a velocity step, are sent to a polynomially mutated
//! copy of an archive member.
//!
//! With two objectives the velocity rule spreads the swarm along the front well (the
//! archive covers every piece of a disconnected front) but converges slowly in the
//! variables on which the whole front agrees: the archive sits a little above the front.
//! A PSO step cannot refine a leader in place, because a particle only passes near its
//! leader on the way between its personal best and the leader. A small polynomial
//! mutation (distribution index `eta`, default 20, each variable with probability `1/D`,
//! at least one) of a leader is a local search around the archive: a copy that improves
//! any variable the front agrees on dominates its parent and replaces it; a copy that
//! moves along the front fills a gap. It is the mutation NSGA-II and SMPSO use, applied
//! to the leaders rather than to the particles.
//!
//! Schedule: from the fraction `start` of the budget (evaluations or iterations,
//! whichever is further), each particle that would take a velocity step is instead
//! mutated-from-a-leader with probability `probability`; its velocity is zeroed. The
//! base leader is drawn by the same crowding tournament as the social leaders, so the
//! sparse parts and the ends of every front piece are refined first. The budget and the
//! number of particles are unchanged (the copy is the particle's next position).
//!
//! With one objective this strategy is never built (the archive is one point, and the
//! single-objective runs stay exactly as before); `probability = 0` turns it off for two
//! objectives too.

use rand::Rng;

use super::turbulence::polynomial;
use crate::problem::Bound;

/// Archive-guided polynomial mutation.
#[derive(Clone, Debug, PartialEq)]
pub struct ArchiveMutation {
    /// Per-particle probability, once active, of a mutated leader instead of a velocity
    /// step.
    pub probability: f64,
    /// Distribution index of the polynomial mutation.
    pub eta: f64,
    /// Fraction of the budget from which it is active, in [0, 1].
    pub start: f64,
}

impl ArchiveMutation {
    /// Whether it acts at `progress` (fraction of the budget used, in [0, 1]).
    pub fn active(&self, progress: f64) -> bool {
        self.probability > 0.0 && progress >= self.start
    }

    /// One draw: whether this particle is mutated from a leader.
    pub fn fires<R: Rng>(&self, rng: &mut R) -> bool {
        rng.random::<f64>() < self.probability
    }

    /// A mutated copy of `leader`: each variable with probability `1/D`, at least one.
    pub fn mutate<R: Rng>(&self, rng: &mut R, leader: &[f64], bounds: &[Bound]) -> Vec<f64> {
        let mut x = leader.to_vec();
        let n = x.len();
        if n == 0 {
            return x;
        }
        let forced = rng.random_range(0..n);
        for d in 0..n {
            let hit = rng.random::<f64>() < 1.0 / n as f64;
            if hit || d == forced {
                x[d] = polynomial(rng, x[d], bounds[d], self.eta);
            }
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn mutates_near_the_leader_inside_the_bounds() {
        let m = ArchiveMutation {
            probability: 1.0,
            eta: 20.0,
            start: 0.5,
        };
        assert!(!m.active(0.49) && m.active(0.5));
        let b = vec![Bound::new(0.0, 1.0); 10];
        let leader = vec![0.5; 10];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..100 {
            let x = m.mutate(&mut rng, &leader, &b);
            let changed = x.iter().filter(|v| **v != 0.5).count();
            assert!(changed >= 1);
            assert!(x.iter().all(|v| (0.0..=1.0).contains(v)));
            assert!(x.iter().all(|v| (v - 0.5).abs() < 0.5));
        }
        let off = ArchiveMutation {
            probability: 0.0,
            ..m
        };
        assert!(!off.active(1.0));
    }
}

#[cfg(test)]
mod diag_tmp {
    use crate::problems::{Zdt, ZdtKind};
    use crate::swarm::*;
    #[test]
    #[ignore]
    fn diag() {
        let path = std::env::var("DIAG_CFG").ok();
        let mut c: SwarmConfig = match path {
            Some(p) => toml::from_str(&std::fs::read_to_string(p).unwrap()).unwrap(),
            None => SwarmConfig::default(),
        };
        c.iterations = None;
        c.max_evals = Some(25_000);
        for seed in 0..3 {
            let o = Executor::new(c.clone(), seed)
                .run(&mut Zdt::new(ZdtKind::Zdt3, 30))
                .unwrap();
            let mut gs: Vec<f64> = o
                .front
                .iter()
                .map(|s| 1.0 + 9.0 * s.params[1..].iter().sum::<f64>() / 29.0)
                .collect();
            gs.sort_by(f64::total_cmp);
            let n = gs.len();
            let mut x1: Vec<f64> = o.front.iter().map(|s| s.params[0]).collect();
            x1.sort_by(f64::total_cmp);
            let maxd = o
                .front
                .iter()
                .map(|s| s.params[1..].iter().cloned().fold(0.0, f64::max))
                .fold(0.0, f64::max);
            println!(
                "seed {seed} n {n} g min {:.4} q25 {:.4} med {:.4} q75 {:.4} max {:.4} maxvar {:.4} x1 {:.3}..{:.3}",
                gs[0], gs[n / 4], gs[n / 2], gs[3 * n / 4], gs[n - 1], maxd, x1[0], x1[n - 1]
            );
        }
    }
}
