//! The one dominance relation of the swarm (minimisation), and what is derived from it.
//!
//! [`relation`] compares two objective vectors; everything that asks whether one solution
//! is better than another asks it: the [`Archive`](crate::Archive) (which solutions are
//! non-dominated), the personal-best update of [`Swarm`](crate::Swarm), the
//! [`Scalarizer`](crate::Scalarizer)'s ordering and with it the knee a run reports
//! (`Outcome::best`), and the non-dominated sets of [`metrics`](crate::metrics). A later
//! notion of "better" (constraints, Deb's feasibility rules) is a change of
//! [`relation`] alone.

use std::cmp::Ordering;

/// How two objective vectors compare under Pareto dominance (minimisation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Relation {
    /// The first is no worse in every objective and better in one.
    Dominates,
    /// The second dominates the first.
    DominatedBy,
    /// The two are the same vector.
    Equal,
    /// Neither dominates the other, and they differ (or a value is NaN).
    Incomparable,
}

/// How `a` compares with `b`: the one dominance relation (see the module docs).
pub fn relation(a: &[f64], b: &[f64]) -> Relation {
    let (mut better, mut worse) = (false, false);
    for (x, y) in a.iter().zip(b) {
        if x < y {
            better = true;
        } else if x > y {
            worse = true;
        }
    }
    match (better, worse) {
        (true, false) => Relation::Dominates,
        (false, true) => Relation::DominatedBy,
        _ if a == b => Relation::Equal,
        _ => Relation::Incomparable,
    }
}

/// `a` Pareto-dominates `b` (minimisation): no worse in all, better in one.
pub fn dominates(a: &[f64], b: &[f64]) -> bool {
    relation(a, b) == Relation::Dominates
}

/// `a` dominates `b` or equals it: `b` adds nothing to a set that holds `a`.
pub fn weakly_dominates(a: &[f64], b: &[f64]) -> bool {
    matches!(relation(a, b), Relation::Dominates | Relation::Equal)
}

/// The order of two solutions given their scalar fitness (lower is better): the one that
/// dominates the other first, otherwise by fitness (`total_cmp`).
pub fn order(a: &[f64], fitness_a: f64, b: &[f64], fitness_b: f64) -> Ordering {
    match relation(a, b) {
        Relation::Dominates => Ordering::Less,
        Relation::DominatedBy => Ordering::Greater,
        Relation::Equal | Relation::Incomparable => fitness_a.total_cmp(&fitness_b),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
