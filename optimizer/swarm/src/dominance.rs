//! The one dominance relation of the swarm (minimisation, with constraints), and what is
//! derived from it.
//!
//! [`relation`] compares two [`Point`]s (objective vectors with a constraint violation);
//! everything that asks whether one solution is better than another asks it: the
//! [`Archive`](crate::Archive) (which solutions are non-dominated), the personal-best
//! update of [`Swarm`](crate::Swarm), the [`Scalarizer`](crate::Scalarizer)'s ordering and
//! with it the knee a run reports (`Outcome::best`), and the non-dominated sets of
//! [`metrics`](crate::metrics).
//!
//! It is Deb's constrained dominance (Deb 2000; NSGA-II's constrained-domination): a
//! feasible point (violation 0) beats an infeasible one, two infeasible points compare by
//! their violation alone (less is better), and two points of equal violation (two feasible
//! ones among them) by Pareto dominance of their objectives. A problem without constraints
//! reports violation 0 everywhere, and the relation is plain Pareto dominance.

use std::cmp::Ordering;

use crate::state::Solution;

/// What [`relation`] compares: an objective vector (all minimised) and how far the point
/// is from meeting its constraints (0: feasible; finite, never negative).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point<'a> {
    /// The objective values.
    pub objectives: &'a [f64],
    /// The constraint violation (0 = feasible).
    pub violation: f64,
}

impl<'a> Point<'a> {
    /// A feasible point with these objectives.
    pub fn feasible(objectives: &'a [f64]) -> Self {
        Self {
            objectives,
            violation: 0.0,
        }
    }

    /// Whether it meets every constraint.
    pub fn is_feasible(&self) -> bool {
        self.violation <= 0.0
    }
}

impl<'a> From<&'a [f64]> for Point<'a> {
    fn from(objectives: &'a [f64]) -> Self {
        Self::feasible(objectives)
    }
}

impl<'a> From<&'a Vec<f64>> for Point<'a> {
    fn from(objectives: &'a Vec<f64>) -> Self {
        Self::feasible(objectives)
    }
}

impl<'a, const N: usize> From<&'a [f64; N]> for Point<'a> {
    fn from(objectives: &'a [f64; N]) -> Self {
        Self::feasible(objectives)
    }
}

impl<'a> From<&'a Solution> for Point<'a> {
    fn from(s: &'a Solution) -> Self {
        s.point()
    }
}

/// How two points compare under constrained dominance (minimisation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Relation {
    /// The first is better: less violation, or the same violation and no worse in every
    /// objective and better in one.
    Dominates,
    /// The second dominates the first.
    DominatedBy,
    /// The same violation and the same objective vector.
    Equal,
    /// Neither dominates the other, and they differ (or a value is NaN).
    Incomparable,
}

/// How `a` compares with `b`: the one dominance relation (see the module docs).
pub fn relation<'a, 'b>(a: impl Into<Point<'a>>, b: impl Into<Point<'b>>) -> Relation {
    let (a, b) = (a.into(), b.into());
    if a.violation < b.violation {
        return Relation::Dominates;
    }
    if a.violation > b.violation {
        return Relation::DominatedBy;
    }
    let (mut better, mut worse) = (false, false);
    for (x, y) in a.objectives.iter().zip(b.objectives) {
        if x < y {
            better = true;
        } else if x > y {
            worse = true;
        }
    }
    match (better, worse) {
        (true, false) => Relation::Dominates,
        (false, true) => Relation::DominatedBy,
        _ if a.objectives == b.objectives && a.violation == b.violation => Relation::Equal,
        _ => Relation::Incomparable,
    }
}

/// `a` dominates `b`.
pub fn dominates<'a, 'b>(a: impl Into<Point<'a>>, b: impl Into<Point<'b>>) -> bool {
    relation(a, b) == Relation::Dominates
}

/// `a` dominates `b` or equals it: `b` adds nothing to a set that holds `a`.
pub fn weakly_dominates<'a, 'b>(a: impl Into<Point<'a>>, b: impl Into<Point<'b>>) -> bool {
    matches!(relation(a, b), Relation::Dominates | Relation::Equal)
}

/// The order of two points given their scalar fitness (lower is better): the one that
/// dominates the other first, otherwise by fitness (`total_cmp`).
pub fn order<'a, 'b>(
    a: impl Into<Point<'a>>,
    fitness_a: f64,
    b: impl Into<Point<'b>>,
    fitness_b: f64,
) -> Ordering {
    match relation(a, b) {
        Relation::Dominates => Ordering::Less,
        Relation::DominatedBy => Ordering::Greater,
        Relation::Equal | Relation::Incomparable => fitness_a.total_cmp(&fitness_b),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(objectives: &[f64], violation: f64) -> Point<'_> {
        Point {
            objectives,
            violation,
        }
    }

    #[test]
    fn the_relation_and_what_derives_from_it() {
        assert_eq!(relation(&[1.0, 1.0], &[1.0, 2.0]), Relation::Dominates);
        assert_eq!(relation(&[1.0, 2.0], &[1.0, 1.0]), Relation::DominatedBy);
        assert_eq!(relation(&[1.0, 2.0], &[1.0, 2.0]), Relation::Equal);
        assert_eq!(relation(&[0.0, 3.0], &[1.0, 2.0]), Relation::Incomparable);
        assert_eq!(relation(&[f64::NAN], &[f64::NAN]), Relation::Incomparable);
        assert!(dominates(&[1.0], &[2.0]));
        assert!(!dominates(&[1.0, 2.0], &[1.0, 2.0]));
        assert!(weakly_dominates(&[1.0, 2.0], &[1.0, 2.0]));
        assert!(weakly_dominates(&[1.0, 1.0], &[1.0, 2.0]));
        assert!(!weakly_dominates(&[0.0, 3.0], &[1.0, 2.0]));
        // Dominance decides before fitness; fitness between incomparable ones.
        assert_eq!(order(&[1.0, 1.0], 5.0, &[1.0, 2.0], 0.0), Ordering::Less);
        assert_eq!(order(&[0.0, 3.0], 5.0, &[1.0, 2.0], 0.0), Ordering::Greater);
    }

    #[test]
    fn debs_rules() {
        // A feasible point beats an infeasible one, however good its objectives.
        assert_eq!(
            relation(p(&[9.0, 9.0], 0.0), p(&[0.0, 0.0], 0.1)),
            Relation::Dominates
        );
        // Two infeasible ones: by violation alone.
        assert_eq!(
            relation(p(&[0.0, 0.0], 0.5), p(&[9.0, 9.0], 0.2)),
            Relation::DominatedBy
        );
        // The same violation: by the objectives.
        assert_eq!(
            relation(p(&[0.0, 1.0], 0.2), p(&[1.0, 1.0], 0.2)),
            Relation::Dominates
        );
        assert_eq!(
            relation(p(&[0.0, 1.0], 0.2), p(&[1.0, 0.0], 0.2)),
            Relation::Incomparable
        );
        assert_eq!(relation(p(&[1.0], 0.2), p(&[1.0], 0.2)), Relation::Equal);
        assert!(!weakly_dominates(p(&[1.0], 0.3), p(&[1.0], 0.2)));
        assert!(p(&[1.0], 0.0).is_feasible() && !p(&[1.0], 1e-9).is_feasible());
    }
}
