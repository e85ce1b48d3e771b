//! The scalar fitness that Eq. 15-18 and Eq. 25-26 need, as a function of the archive.
//!
//! * One objective: the objective itself (the archive holds just the global best).
//! * Two objectives (docs/paper.md, reading 9), both in objectives normalised by the archive's
//!   extents (`z^min`, `z^max` the per-objective minimum and maximum over the archive
//!   members; a span below 1e-12 counts as 1), lower is better as for one objective:
//!   * [`Scalarization::FrontDistance`] (default): the additive epsilon indicator of the
//!     point against the archive, `s(f) = min_a max_m (f_m - a_m) / (z_m^max - z_m^min)`.
//!     Every archive member scores 0, a point behind the front scores how far (in the
//!     worst objective) it must move to reach the nearest member, a point that dominates
//!     members scores below 0. Reading: "the best particle" of Eq. 15 and 25-26 is one on
//!     the front *anywhere*, which is what a two-objective search wants. The sum below
//!     ranks the knee of a convex front above its ends (on ZDT1 the end (0, 1) scores 1,
//!     the knee about 0.5, and some points behind the knee beat the front's ends), so
//!     Eq. 25 gave the particles at the front's ends the largest inertia and the dead zone
//!     re-initialised them in favour of knee particles; it also ranks the middle pieces of
//!     ZDT3's disconnected front above the rest.
//!   * [`Scalarization::NormalisedSum`]: the sum of the normalised objectives,
//!     `s(f) = sum_m (f_m - z_m^min) / (z_m^max - z_m^min)`. Archive members score about
//!     1 on a linear front, less on a convex one. The reading before the front distance;
//!     it still picks the reported best of a two-objective run (a knee point, see
//!     [`Scalarizer::from_archive`]).

use serde::{Deserialize, Serialize};

use super::archive::Archive;
use super::dominance::{self, Point};
use super::state::Solution;
use std::cmp::Ordering;

/// Which two-objective scalarisation (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Scalarization {
    /// Additive epsilon indicator against the archive (0 on the front).
    FrontDistance,
    /// Sum of the archive-normalised objectives (a knee preference).
    #[default]
    NormalisedSum,
}

/// Maps an objective vector to one number, lower is better; built fresh from the archive
/// at each use so it never goes stale.
#[derive(Clone, Debug, PartialEq)]
pub struct Scalarizer {
    ideal: Vec<f64>,
    scale: Vec<f64>,
    identity: bool,
    /// Front distance: the archive members, normalised; empty for the sum.
    front: Vec<Vec<f64>>,
    /// The fitness of an infeasible point is this plus its violation: at least the
    /// fitness of every feasible point it was set above ([`Self::above`]), so that the
    /// fitness orders feasible before infeasible, and infeasible ones by violation (Deb's
    /// scalar form: the worst feasible fitness plus the violation).
    ceiling: f64,
}

impl Scalarizer {
    /// The normalised-sum scalarisation for `n_objectives` given the current archive.
    pub fn from_archive(archive: &Archive, n_objectives: usize) -> Self {
        Self::with(archive, n_objectives, Scalarization::NormalisedSum)
    }

    /// The scalarisation `mode` for `n_objectives` given the current archive.
    pub fn with(archive: &Archive, n_objectives: usize, mode: Scalarization) -> Self {
        if n_objectives == 1 {
            return Self {
                ideal: vec![0.0],
                scale: vec![1.0],
                identity: true,
                front: Vec::new(),
                ceiling: 0.0,
            }
            .above(archive.members().iter().map(Solution::point));
        }
        let (ideal, scale) = match archive.extents() {
            Some((lo, hi)) => {
                let scale = lo
                    .iter()
                    .zip(&hi)
                    .map(|(l, h)| if h - l > 1e-12 { 1.0 / (h - l) } else { 1.0 })
                    .collect();
                (lo, scale)
            }
            None => (vec![0.0; n_objectives], vec![1.0; n_objectives]),
        };
        let mut s = Self {
            ideal,
            scale,
            identity: false,
            front: Vec::new(),
            ceiling: 0.0,
        };
        if mode == Scalarization::FrontDistance {
            s.front = archive
                .members()
                .iter()
                .map(|m| s.normalise(&m.objectives))
                .collect();
        }
        s.above(archive.members().iter().map(Solution::point))
    }

    /// The same scalarisation with its ceiling for infeasible points raised to the
    /// fitness of every feasible one of `points` (see the `ceiling` field): a solver
    /// passes its whole population, so that no feasible point it scores falls behind an
    /// infeasible one.
    pub fn above<'a>(mut self, points: impl IntoIterator<Item = Point<'a>>) -> Self {
        for p in points {
            if p.is_feasible() {
                let f = self.objective_fitness(p.objectives);
                if f.is_finite() && f > self.ceiling {
                    self.ceiling = f;
                }
            }
        }
        self
    }

    fn normalise(&self, objectives: &[f64]) -> Vec<f64> {
        objectives
            .iter()
            .zip(self.ideal.iter().zip(&self.scale))
            .map(|(f, (z, s))| (f - z) * s)
            .collect()
    }

    /// The scalar fitness of a point: for a feasible one that of its objectives, for an
    /// infeasible one the ceiling plus its violation.
    pub fn fitness<'a>(&self, point: impl Into<Point<'a>>) -> f64 {
        let p = point.into();
        if p.is_feasible() {
            self.objective_fitness(p.objectives)
        } else {
            self.ceiling + p.violation
        }
    }

    /// The scalar fitness of an objective vector, feasible or not.
    fn objective_fitness(&self, objectives: &[f64]) -> f64 {
        if self.identity {
            return objectives[0];
        }
        let n = self.normalise(objectives);
        if self.front.is_empty() {
            return n.iter().sum();
        }
        self.front
            .iter()
            .map(|a| {
                n.iter()
                    .zip(a)
                    .map(|(f, z)| f - z)
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The scalariser's ordering of two points: the one that dominates the other first
    /// ([`dominance::order`]), otherwise the lower fitness.
    pub fn order<'a, 'b>(&self, a: impl Into<Point<'a>>, b: impl Into<Point<'b>>) -> Ordering {
        let (a, b) = (a.into(), b.into());
        dominance::order(a, self.fitness(a), b, self.fitness(b))
    }

    /// The knee of `members`: the first least of them in [`Self::order`] (for an
    /// archive, whose members dominate none of each other, the least fitness).
    pub fn knee<'a>(&self, members: &'a [Solution]) -> Option<&'a Solution> {
        members.iter().min_by(|a, b| self.order(*a, *b))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::state::Solution;

    fn archive() -> Archive {
        let mut a = Archive::new(10);
        for f in [[0.0, 4.0], [2.0, 0.0], [1.0, 1.0]] {
            a.insert(Solution::new(vec![], f.to_vec()));
        }
        a
    }

    #[test]
    fn normalised_sum_over_archive_extents() {
        let a = archive();
        let s = Scalarizer::from_archive(&a, 2);
        assert_eq!(s.fitness(&[0.0, 4.0]), 1.0);
        assert_eq!(s.fitness(&[1.0, 1.0]), 0.75);
        assert_eq!(Scalarizer::from_archive(&a, 1).fitness(&[3.5]), 3.5);
    }

    #[test]
    fn front_distance_is_zero_on_the_front_and_grows_behind_it() {
        let a = archive();
        let s = Scalarizer::with(&a, 2, Scalarization::FrontDistance);
        for m in a.members() {
            assert_eq!(s.fitness(&m.objectives), 0.0);
        }
        // (2, 2): behind (1, 1) by 1/2 in f1 (span 2) and 1/4 in f2 (span 4).
        assert_eq!(s.fitness(&[2.0, 2.0]), 0.5);
        // (0.5, 0.5) dominates (1, 1): negative.
        assert!(s.fitness(&[0.5, 0.5]) < 0.0);
        let one = Scalarizer::with(&a, 1, Scalarization::FrontDistance);
        assert_eq!(one.fitness(&[3.5]), 3.5);
    }
}
