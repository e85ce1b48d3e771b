//! Evolutionary-state estimation and the dynamic population of DP-DZIA-PSO (Eq. 24).
//!
//! Readings:
//! * Eq. 24's mean distance `d_i` is computed in the unit box (each coordinate divided
//!   by its range; with equal ranges this only rescales all `d_i` alike, which leaves the
//!   classification unchanged).
//! * "The globally optimal particle" `g` is the particle holding the best personal best
//!   (scalar fitness; lowest index on ties); `d_g` is its `d_i`.
//! * The paper's test is strict: converged if `d_g` is below every other `d_i`, jumping
//!   out if above every other. We write it with the evolutionary factor
//!   `f = (d_g - d_min) / (d_max - d_min)` (Zhan et al.'s APSO): converged iff
//!   `f <= converged_below`, jumping out iff `f >= jumping_out_above`; the defaults 0 and
//!   1 are exactly the paper's test. If all `d_i` are equal nothing is done.
//! * Converged: `step` particles are removed, chosen uniformly at random among those that
//!   hold neither the best personal best nor the best current position ("the current
//!   position and the historical optimal position of the deleted particles cannot be
//!   optimal"), never below `min`. Jumping out: `step` new particles are added at
//!   uniformly random positions (evaluated with the next batch), never above `max`.

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::unit_distance;
use crate::problem::Bound;

/// ESE classification of the swarm.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EvolutionaryState {
    /// `d_g` is (near) the smallest mean distance: the swarm has gathered around the best.
    Converged,
    /// `d_g` is (near) the largest: the best has jumped away from the swarm.
    JumpingOut,
    /// In between: the population is left alone.
    Neutral,
}

/// Dynamic-population parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct DynamicPopulation {
    /// Smallest population.
    pub min: usize,
    /// Largest population.
    pub max: usize,
    /// Particles removed or added per event.
    pub step: usize,
    /// Converged threshold on the evolutionary factor.
    pub converged_below: f64,
    /// Jumping-out threshold on the evolutionary factor.
    pub jumping_out_above: f64,
}

/// Eq. 24: the mean unit-box distance of each position to all the others.
pub fn mean_distances(positions: &[&[f64]], bounds: &[Bound]) -> Vec<f64> {
    let n = positions.len();
    let mut d = vec![0.0; n];
    if n < 2 {
        return d;
    }
    for i in 0..n {
        for j in i + 1..n {
            let x = unit_distance(positions[i], positions[j], bounds);
            d[i] += x;
            d[j] += x;
        }
    }
    for v in &mut d {
        *v /= (n - 1) as f64;
    }
    d
}

impl DynamicPopulation {
    /// Classifies the swarm from its mean distances `d` and the index `g` of the globally
    /// best particle.
    pub fn classify(&self, d: &[f64], g: usize) -> EvolutionaryState {
        let lo = d.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = d.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        // No spread (or a NaN distance): nothing to classify.
        if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
            return EvolutionaryState::Neutral;
        }
        let f = (d[g] - lo) / (hi - lo);
        if f <= self.converged_below {
            EvolutionaryState::Converged
        } else if f >= self.jumping_out_above {
            EvolutionaryState::JumpingOut
        } else {
            EvolutionaryState::Neutral
        }
    }

    /// Indices to remove from a population of `n` (sorted ascending), never one in
    /// `protected`, never going below `min`.
    pub fn removals<R: Rng>(&self, rng: &mut R, n: usize, protected: &[usize]) -> Vec<usize> {
        let mut pool: Vec<usize> = (0..n).filter(|i| !protected.contains(i)).collect();
        let k = self.step.min(n.saturating_sub(self.min)).min(pool.len());
        // Partial Fisher-Yates: the first k of the pool become a uniform random subset.
        for t in 0..k {
            let s = rng.random_range(t..pool.len());
            pool.swap(t, s);
        }
        let mut out = pool[..k].to_vec();
        out.sort_unstable();
        out
    }

    /// How many particles to add to a population of `n`.
    pub fn additions(&self, n: usize) -> usize {
        self.step.min(self.max.saturating_sub(n))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn dp() -> DynamicPopulation {
        DynamicPopulation {
            min: 3,
            max: 8,
            step: 2,
            converged_below: 0.0,
            jumping_out_above: 1.0,
        }
    }

    fn pts(v: &[[f64; 2]]) -> Vec<&[f64]> {
        v.iter().map(|p| p.as_slice()).collect()
    }

    #[test]
    fn eq_24_mean_distance() {
        let b = vec![Bound::new(0.0, 1.0); 2];
        let p = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        let d = mean_distances(&pts(&p), &b);
        // Unit-box RMS distance: |(1,0)| = sqrt(1/2); |(1,-1)| = 1.
        let s = 0.5f64.sqrt();
        assert!((d[0] - s).abs() < 1e-15);
        assert!((d[1] - (s + 1.0) / 2.0).abs() < 1e-15);
    }

    #[test]
    fn ese_classifies_converged_and_jumping_out_swarms() {
        let b = vec![Bound::new(0.0, 1.0); 2];
        // The best (index 0) sits in the middle of a cluster: converged.
        let converged = [[0.5, 0.5], [0.4, 0.5], [0.6, 0.5], [0.5, 0.4], [0.5, 0.62]];
        let d = mean_distances(&pts(&converged), &b);
        assert_eq!(dp().classify(&d, 0), EvolutionaryState::Converged);
        // The best (index 0) is far from a cluster: jumping out.
        let jumping = [
            [0.95, 0.95],
            [0.1, 0.1],
            [0.12, 0.1],
            [0.1, 0.13],
            [0.11, 0.12],
        ];
        let d = mean_distances(&pts(&jumping), &b);
        assert_eq!(dp().classify(&d, 0), EvolutionaryState::JumpingOut);
        // A cluster member that is neither: neutral.
        assert_eq!(dp().classify(&d, 1), EvolutionaryState::Neutral);
        // All equal: neutral.
        assert_eq!(
            dp().classify(&[1.0, 1.0, 1.0], 0),
            EvolutionaryState::Neutral
        );
    }

    #[test]
    fn removal_never_takes_the_protected_and_respects_min() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..50 {
            let r = dp().removals(&mut rng, 6, &[0, 4]);
            assert_eq!(r.len(), 2);
            assert!(!r.contains(&0) && !r.contains(&4));
        }
        assert_eq!(
            dp().removals(&mut rng, 4, &[0]).len(),
            1,
            "min population 3"
        );
        assert_eq!(dp().removals(&mut rng, 3, &[0]).len(), 0);
        assert_eq!(dp().additions(7), 1);
        assert_eq!(dp().additions(8), 0);
    }
}
