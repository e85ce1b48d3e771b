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
///
/// Every pair's [`unit_distance`], summed into both ends in the order of the plain double
/// loop (`i` ascending, then `j > i` ascending), so the result is that loop's bit for bit.
/// The distances themselves are taken eight pairs at a time (row `i` against eight
/// consecutive `j`, each lane summing its own squares in coordinate order): the same
/// operations per pair, on vectors. It runs between iterations, while the workers wait
/// (twice per iteration of DP-DZIA-PSO); at the paper preset's 200 particles of 221
/// parameters it takes about 4 ms instead of 7-9.
pub fn mean_distances(positions: &[&[f64]], bounds: &[Bound]) -> Vec<f64> {
    let n = positions.len();
    let mut d = vec![0.0; n];
    if n < 2 {
        return d;
    }
    let mut row = vec![0.0; n];
    let eight = EightAtOnce::new(positions, bounds);
    for i in 0..n {
        // Whole groups of eight where the layout allows, `unit_distance` itself for the rest.
        let rest = eight.as_ref().map_or(i + 1, |f| f.row(i, &mut row));
        for j in rest..n {
            row[j] = unit_distance(positions[i], positions[j], bounds);
        }
        for j in i + 1..n {
            let x = row[j];
            d[i] += x;
            d[j] += x;
        }
    }
    for v in &mut d {
        *v /= (n - 1) as f64;
    }
    d
}

/// The positions coordinate-major (`cols[k * n + j]` is coordinate `k` of position `j`)
/// with each coordinate's width, for [`unit_distance`] eight pairs at a time. Only when
/// every position has one length `dim` and there are at least `dim` bounds (then
/// [`unit_distance`] zips exactly `dim` coordinates).
struct EightAtOnce {
    n: usize,
    dim: usize,
    cols: Vec<f64>,
    widths: Vec<f64>,
}

impl EightAtOnce {
    fn new(positions: &[&[f64]], bounds: &[Bound]) -> Option<Self> {
        let (n, dim) = (positions.len(), positions.first()?.len());
        if dim == 0 || bounds.len() < dim || positions.iter().any(|p| p.len() != dim) {
            return None;
        }
        let mut cols = vec![0.0; n * dim];
        for (j, p) in positions.iter().enumerate() {
            for (k, &x) in p.iter().enumerate() {
                cols[k * n + j] = x;
            }
        }
        let widths = bounds[..dim].iter().map(Bound::width).collect();
        Some(Self {
            n,
            dim,
            cols,
            widths,
        })
    }

    /// `row[j] = unit_distance(p_i, p_j)` for `j > i` in whole groups of eight; returns
    /// the first `j` left for the caller (fewer than eight remain from it).
    fn row(&self, i: usize, row: &mut [f64]) -> usize {
        let (n, dim) = (self.n, self.dim);
        let mut j = i + 1;
        while j + 8 <= n {
            let mut s = [0.0f64; 8];
            for k in 0..dim {
                let col = &self.cols[k * n..(k + 1) * n];
                let (x, w) = (col[i], self.widths[k]);
                for (s, &y) in s.iter_mut().zip(&col[j..j + 8]) {
                    let t = (x - y) / w;
                    *s += t * t;
                }
            }
            for (r, s) in row[j..j + 8].iter_mut().zip(s) {
                *r = (s / dim as f64).sqrt();
            }
            j += 8;
        }
        j
    }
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

    /// The plain double loop over `unit_distance`, which `mean_distances` must equal bit
    /// for bit.
    fn mean_distances_plain(positions: &[&[f64]], bounds: &[Bound]) -> Vec<f64> {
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

    #[test]
    fn mean_distances_eight_at_once_are_the_plain_loop_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for (n, dim) in [
            (2, 1),
            (3, 5),
            (4, 2),
            (5, 7),
            (9, 3),
            (17, 221),
            (64, 54),
            (203, 221),
        ] {
            let bounds: Vec<Bound> = (0..dim)
                .map(|k| Bound::new(-1.0 - k as f64 * 0.37, 0.5 + k as f64 * 1.3))
                .collect();
            let mut pos: Vec<Vec<f64>> = (0..n)
                .map(|_| {
                    bounds
                        .iter()
                        .map(|b| rng.random_range(b.lo..=b.hi))
                        .collect()
                })
                .collect();
            // Two coincident positions (a zero distance).
            pos[1] = pos[0].clone();
            let refs: Vec<&[f64]> = pos.iter().map(Vec::as_slice).collect();
            let (got, want) = (
                mean_distances(&refs, &bounds),
                mean_distances_plain(&refs, &bounds),
            );
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(&want), "n={n} dim={dim}");
        }
        // Positions of different lengths take the plain loop.
        let bounds = vec![Bound::new(0.0, 2.0); 3];
        let (a, b, c) = ([0.1, 0.2, 0.3], [1.0, 1.5], [0.4, 1.9, 0.0]);
        let refs: Vec<&[f64]> = vec![&a, &b, &c, &a, &c];
        assert_eq!(
            mean_distances(&refs, &bounds),
            mean_distances_plain(&refs, &bounds)
        );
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
