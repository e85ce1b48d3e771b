//! ZDT1-3 (Zitzler, Deb & Thiele 2000): two objectives, `n` variables in [0, 1]
//! (30 by default), `f1 = x1`, `g = 1 + 9 sum_{i>=2} x_i / (n - 1)`, `f2 = g h(f1, g)`:
//!
//! * ZDT1: `h = 1 - sqrt(f1/g)` (convex front `f2 = 1 - sqrt(f1)`);
//! * ZDT2: `h = 1 - (f1/g)^2` (concave front `f2 = 1 - f1^2`);
//! * ZDT3: `h = 1 - sqrt(f1/g) - (f1/g) sin(10 pi f1)` (five disconnected pieces).
//!
//! The Pareto set is `x_i = 0` for `i >= 2` (`g = 1`).

use std::f64::consts::PI;

use super::{score_each, TestProblem};
use crate::problem::{Batch, Bound, Evaluation, Problem, ProblemError};

/// Which ZDT problem.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ZdtKind {
    /// Convex front.
    Zdt1,
    /// Concave front.
    Zdt2,
    /// Disconnected front.
    Zdt3,
}

/// A ZDT problem.
#[derive(Clone, Debug, PartialEq)]
pub struct Zdt {
    kind: ZdtKind,
    bounds: Vec<Bound>,
}

impl Zdt {
    /// `kind` in `n >= 2` variables (the standard is 30).
    pub fn new(kind: ZdtKind, n: usize) -> Self {
        Self {
            kind,
            bounds: vec![Bound::new(0.0, 1.0); n.max(2)],
        }
    }

    /// Objectives at `x`.
    pub fn value(kind: ZdtKind, x: &[f64]) -> [f64; 2] {
        let f1 = x[0];
        let n = x.len();
        let g = 1.0 + 9.0 * x[1..].iter().sum::<f64>() / (n - 1) as f64;
        [f1, g * Self::h(kind, f1, f1 / g)]
    }

    /// The front's second objective at `f1` on `g = 1`.
    fn front_f2(&self, f1: f64) -> f64 {
        Self::h(self.kind, f1, f1)
    }

    /// The shape function `h` of `kind` at `f1`, with `r = f1 / g`.
    fn h(kind: ZdtKind, f1: f64, r: f64) -> f64 {
        match kind {
            ZdtKind::Zdt1 => 1.0 - r.sqrt(),
            ZdtKind::Zdt2 => 1.0 - r * r,
            ZdtKind::Zdt3 => 1.0 - r.sqrt() - r * (10.0 * PI * f1).sin(),
        }
    }
}

impl Problem for Zdt {
    fn bounds(&self) -> &[Bound] {
        &self.bounds
    }
    fn n_objectives(&self) -> usize {
        2
    }
    fn evaluate(&mut self, batch: &Batch<'_>) -> Result<Vec<Evaluation>, ProblemError> {
        Ok(score_each(batch, |x| Self::value(self.kind, x).to_vec()))
    }
}

impl TestProblem for Zdt {
    fn name(&self) -> &'static str {
        match self.kind {
            ZdtKind::Zdt1 => "zdt1",
            ZdtKind::Zdt2 => "zdt2",
            ZdtKind::Zdt3 => "zdt3",
        }
    }

    /// ZDT1/2: `n` points evenly spaced in `f1` over [0, 1]. ZDT3: the non-dominated
    /// part of the `g = 1` curve sampled at `n` even `f1` steps (its five pieces); the
    /// returned set is smaller than `n`.
    fn pareto_front(&self, n: usize) -> Option<Vec<[f64; 2]>> {
        let n = n.max(2);
        let curve: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                let f1 = i as f64 / (n - 1) as f64;
                [f1, self.front_f2(f1)]
            })
            .collect();
        if self.kind != ZdtKind::Zdt3 {
            return Some(curve);
        }
        // Sorted by f1: a point is non-dominated iff its f2 is below every earlier f2.
        let mut out = Vec::new();
        let mut min_f2 = f64::INFINITY;
        for p in curve {
            if p[1] < min_f2 {
                min_f2 = p[1];
                out.push(p);
            }
        }
        Some(out)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn pareto_set_lies_on_the_front() {
        let mut x = vec![0.0; 30];
        x[0] = 0.25;
        assert_eq!(Zdt::value(ZdtKind::Zdt1, &x), [0.25, 0.5]);
        assert_eq!(Zdt::value(ZdtKind::Zdt2, &x), [0.25, 0.9375]);
        x[5] = 1.0;
        let f = Zdt::value(ZdtKind::Zdt1, &x);
        assert!(f[1] > 0.5);
    }

    #[test]
    fn zdt3_front_is_disconnected_and_non_dominated() {
        let z = Zdt::new(ZdtKind::Zdt3, 30);
        let front = z.pareto_front(10_000).unwrap();
        let f2_min = front.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
        let f1_max = front.iter().map(|p| p[0]).fold(0.0, f64::max);
        assert!((f2_min + 0.7733).abs() < 1e-3, "{f2_min}");
        assert!((f1_max - 0.8518).abs() < 1e-3, "{f1_max}");
        // A gap: no front point with f1 in (0.1, 0.18).
        assert!(!front.iter().any(|p| p[0] > 0.1 && p[0] < 0.18));
    }
}
