//! The scalar fitness that Eq. 15-18 and Eq. 25-26 need, as a function of the archive.
//!
//! * One objective: the objective itself (the archive holds just the global best).
//! * Two objectives (NOTES item 9): the sum of the objectives normalised by the archive's
//!   extents, `s(f) = sum_m (f_m - z_m^min) / (z_m^max - z_m^min)` with `z^min`, `z^max`
//!   the per-objective minimum and maximum over the archive members (a span below 1e-12
//!   counts as 1). Archive members score about 1 on a linear front, less on a convex
//!   one; points behind the front score more. Lower is better, as for one objective.

use super::archive::Archive;

/// Maps an objective vector to one number, lower is better; built fresh from the archive
/// at each use so it never goes stale.
#[derive(Clone, Debug, PartialEq)]
pub struct Scalarizer {
    ideal: Vec<f64>,
    scale: Vec<f64>,
    identity: bool,
}

impl Scalarizer {
    /// The scalarisation for `n_objectives` given the current archive.
    pub fn from_archive(archive: &Archive, n_objectives: usize) -> Self {
        if n_objectives == 1 {
            return Self {
                ideal: vec![0.0],
                scale: vec![1.0],
                identity: true,
            };
        }
        match archive.extents() {
            Some((lo, hi)) => {
                let scale = lo
                    .iter()
                    .zip(&hi)
                    .map(|(l, h)| if h - l > 1e-12 { 1.0 / (h - l) } else { 1.0 })
                    .collect();
                Self {
                    ideal: lo,
                    scale,
                    identity: false,
                }
            }
            None => Self {
                ideal: vec![0.0; n_objectives],
                scale: vec![1.0; n_objectives],
                identity: false,
            },
        }
    }

    /// The scalar fitness of an objective vector.
    pub fn fitness(&self, objectives: &[f64]) -> f64 {
        if self.identity {
            return objectives[0];
        }
        objectives
            .iter()
            .zip(self.ideal.iter().zip(&self.scale))
            .map(|(f, (z, s))| (f - z) * s)
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::swarm::state::Solution;

    #[test]
    fn normalised_sum_over_archive_extents() {
        let mut a = Archive::new(10);
        for f in [[0.0, 4.0], [2.0, 0.0], [1.0, 1.0]] {
            a.insert(Solution {
                params: vec![],
                objectives: f.to_vec(),
            });
        }
        let s = Scalarizer::from_archive(&a, 2);
        assert_eq!(s.fitness(&[0.0, 4.0]), 1.0);
        assert_eq!(s.fitness(&[1.0, 1.0]), 0.75);
        assert_eq!(Scalarizer::from_archive(&a, 1).fitness(&[3.5]), 3.5);
    }
}
