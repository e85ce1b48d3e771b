//! Single-objective benchmarks (definitions and bounds as in Surjanovic & Bingham's
//! Virtual Library of Simulation Experiments); all have minimum 0.

use std::f64::consts::PI;

use super::{score_each, TestProblem};
use crate::problem::{Batch, Bound, Evaluation, Problem, ProblemError};

macro_rules! single_problem {
    ($ty:ident, $name:literal, $lo:expr, $hi:expr, $f:expr, $doc:literal) => {
        #[doc = $doc]
        #[derive(Clone, Debug, PartialEq)]
        pub struct $ty {
            bounds: Vec<Bound>,
        }

        impl $ty {
            /// The problem in `dim` variables.
            pub fn new(dim: usize) -> Self {
                Self {
                    bounds: vec![Bound::new($lo, $hi); dim],
                }
            }

            /// The objective at `x`.
            pub fn value(x: &[f64]) -> f64 {
                let f: fn(&[f64]) -> f64 = $f;
                f(x)
            }
        }

        impl Problem for $ty {
            fn bounds(&self) -> &[Bound] {
                &self.bounds
            }
            fn n_objectives(&self) -> usize {
                1
            }
            fn evaluate(&mut self, batch: &Batch<'_>) -> Result<Vec<Evaluation>, ProblemError> {
                Ok(score_each(batch, |x| vec![Self::value(x)]))
            }
        }

        impl TestProblem for $ty {
            fn name(&self) -> &'static str {
                $name
            }
            fn optimum(&self) -> Option<f64> {
                Some(0.0)
            }
        }
    };
}

single_problem!(
    Sphere,
    "sphere",
    -5.12,
    5.12,
    |x| x.iter().map(|v| v * v).sum(),
    "Sphere `sum x_i^2` on [-5.12, 5.12]^D; minimum 0 at the origin."
);

single_problem!(
    Rastrigin,
    "rastrigin",
    -5.12,
    5.12,
    |x| 10.0 * x.len() as f64 + x.iter().map(|v| v * v - 10.0 * (2.0 * PI * v).cos()).sum::<f64>(),
    "Rastrigin `10 D + sum (x_i^2 - 10 cos(2 pi x_i))` on [-5.12, 5.12]^D; minimum 0 at the origin."
);

single_problem!(
    Rosenbrock,
    "rosenbrock",
    -5.0,
    10.0,
    |x| x.windows(2).map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2)).sum(),
    "Rosenbrock `sum 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2` on [-5, 10]^D; minimum 0 at (1, ..., 1)."
);

single_problem!(
    Ackley,
    "ackley",
    -32.768,
    32.768,
    |x| {
        let n = x.len() as f64;
        let s1 = x.iter().map(|v| v * v).sum::<f64>() / n;
        let s2 = x.iter().map(|v| (2.0 * PI * v).cos()).sum::<f64>() / n;
        // Rounding can leave a tiny negative value at the optimum; the minimum is 0.
        (-20.0 * (-0.2 * s1.sqrt()).exp() - s2.exp() + 20.0 + std::f64::consts::E).max(0.0)
    },
    "Ackley (a = 20, b = 0.2, c = 2 pi) on [-32.768, 32.768]^D; minimum 0 at the origin."
);

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        assert_eq!(Sphere::value(&[1.0, 2.0]), 5.0);
        assert!(Rastrigin::value(&[0.0; 5]).abs() < 1e-12);
        assert!((Rastrigin::value(&[1.0, 0.0]) - 1.0).abs() < 1e-12);
        assert_eq!(Rosenbrock::value(&[1.0; 4]), 0.0);
        assert_eq!(Rosenbrock::value(&[0.0, 0.0]), 1.0);
        assert!(Ackley::value(&[0.0; 3]) < 1e-12);
        assert!((Ackley::value(&[1.0, 1.0]) - 3.6253849384403627).abs() < 1e-12);
        let mut p = Sphere::new(2);
        let pts = vec![vec![1.0, 1.0], vec![0.0, 3.0]];
        let e = p
            .evaluate(&Batch {
                iteration: 0,
                points: &pts,
            })
            .unwrap();
        assert_eq!(e[1].objectives, vec![9.0]);
    }
}
