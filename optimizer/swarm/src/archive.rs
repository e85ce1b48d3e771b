//! External archive of non-dominated solutions, bounded, truncated by crowding distance
//! (NSGA-II's crowding measure, as in MOPSO/SMPSO). With one objective it holds the single
//! best solution, so both modes share one code path.
//!
//! Invariants, held after every call: no member is dominated by another, no two members
//! have equal objective vectors, and `len() <= capacity()`.

use serde::{Deserialize, Serialize};

use super::dominance::{dominates, weakly_dominates};
use super::state::Solution;

/// Crowding distance of each point (NSGA-II): boundary points of each objective get
/// infinity, interior ones the sum over objectives of the normalised gap between their
/// neighbours.
pub fn crowding_distances(points: &[&[f64]]) -> Vec<f64> {
    let n = points.len();
    let mut d = vec![0.0; n];
    if n <= 2 {
        return vec![f64::INFINITY; n];
    }
    let m = points[0].len();
    let mut order: Vec<usize> = (0..n).collect();
    // One objective at a time: `f[i]` is that objective of point `i`.
    for f in (0..m).map(|k| points.iter().map(|p| p[k]).collect::<Vec<f64>>()) {
        order.sort_by(|&a, &b| f[a].total_cmp(&f[b]).then(a.cmp(&b)));
        let lo = f[order[0]];
        let hi = f[order[n - 1]];
        d[order[0]] = f64::INFINITY;
        d[order[n - 1]] = f64::INFINITY;
        let span = hi - lo;
        if span <= 0.0 {
            continue;
        }
        // Each interior point in sorted order, with its two neighbours.
        for w in order.windows(3) {
            d[w[1]] += (f[w[2]] - f[w[0]]) / span;
        }
    }
    d
}

/// Bounded archive of non-dominated solutions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Archive {
    capacity: usize,
    members: Vec<Solution>,
}

impl Archive {
    /// An empty archive holding at most `capacity` (>= 1) members.
    pub fn new(capacity: usize) -> Self {
        Self {
            capacity: capacity.max(1),
            members: Vec::new(),
        }
    }

    /// The members, in insertion order (minus removals).
    pub fn members(&self) -> &[Solution] {
        &self.members
    }

    /// Number of members.
    pub fn len(&self) -> usize {
        self.members.len()
    }

    /// No members yet.
    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }

    /// Maximum size.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Offers a solution. It is rejected when a member dominates it or has the same
    /// objectives; otherwise the members it dominates leave, it enters, and if the archive
    /// is over capacity the member with the smallest crowding distance (lowest index on a
    /// tie) is removed — possibly the newcomer. Returns whether it is still a member.
    pub fn insert(&mut self, s: Solution) -> bool {
        if self.members.iter().any(|m| weakly_dominates(m, &s)) {
            return false;
        }
        self.members.retain(|m| !dominates(&s, m));
        self.members.push(s);
        let mut newcomer_left = false;
        while self.members.len() > self.capacity {
            let d = self.crowding();
            let mut worst = 0;
            for i in 1..d.len() {
                if d[i] < d[worst] {
                    worst = i;
                }
            }
            if worst == self.members.len() - 1 {
                newcomer_left = true;
            }
            self.members.remove(worst);
        }
        !newcomer_left
    }

    /// Crowding distance of each member (see [`crowding_distances`]).
    pub fn crowding(&self) -> Vec<f64> {
        let pts: Vec<&[f64]> = self
            .members
            .iter()
            .map(|m| m.objectives.as_slice())
            .collect();
        crowding_distances(&pts)
    }

    /// Per-objective minimum and maximum over the members (`None` if empty).
    pub fn extents(&self) -> Option<(Vec<f64>, Vec<f64>)> {
        let first = self.members.first()?;
        let mut lo = first.objectives.clone();
        let mut hi = first.objectives.clone();
        for m in &self.members[1..] {
            for (k, v) in m.objectives.iter().enumerate() {
                lo[k] = lo[k].min(*v);
                hi[k] = hi[k].max(*v);
            }
        }
        Some((lo, hi))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn sol(f: &[f64]) -> Solution {
        Solution::new(vec![f[0]], f.to_vec())
    }

    #[test]
    fn rejects_dominated_and_duplicates_and_evicts_dominated() {
        let mut a = Archive::new(10);
        assert!(a.insert(sol(&[1.0, 1.0])));
        assert!(!a.insert(sol(&[1.0, 1.0])));
        assert!(!a.insert(sol(&[2.0, 2.0])));
        assert!(a.insert(sol(&[0.5, 2.0])));
        assert!(a.insert(sol(&[0.4, 0.4])));
        assert_eq!(a.len(), 1);
        assert_eq!(a.members()[0].objectives, vec![0.4, 0.4]);
    }

    #[test]
    fn invariants_hold_under_random_inserts() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut a = Archive::new(20);
        for _ in 0..2000 {
            let x: f64 = rng.random();
            let f = [x, 1.0 - x.sqrt() + 0.3 * rng.random::<f64>()];
            a.insert(sol(&f));
            assert!(a.len() <= 20);
            for p in a.members() {
                for q in a.members() {
                    assert!(!dominates(p, q));
                }
            }
        }
        assert_eq!(a.len(), 20);
    }

    #[test]
    fn truncation_drops_the_most_crowded_and_keeps_extremes() {
        let mut a = Archive::new(3);
        a.insert(sol(&[0.0, 1.0]));
        a.insert(sol(&[1.0, 0.0]));
        a.insert(sol(&[0.5, 0.5]));
        // 0.45/0.55 sits next to 0.5/0.5: one of the two middle points must go.
        a.insert(sol(&[0.45, 0.56]));
        assert_eq!(a.len(), 3);
        let f1: Vec<f64> = a.members().iter().map(|m| m.objectives[0]).collect();
        assert!(f1.contains(&0.0) && f1.contains(&1.0));
    }

    #[test]
    fn single_objective_keeps_one_best() {
        let mut a = Archive::new(100);
        a.insert(sol(&[3.0]));
        a.insert(sol(&[2.0]));
        a.insert(sol(&[2.5]));
        assert_eq!(a.len(), 1);
        assert_eq!(a.members()[0].objectives, vec![2.0]);
    }
}
