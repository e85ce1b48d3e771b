//! Points A, B and C of a run: the controllers the report replays and tabulates. With the
//! study's objectives (`StudyConfig::objectives`, in the swarm's order; for the paper's
//! study ITAE and effort):
//!
//! - **A**: the front point least in the first objective (ties: least in the last), for
//!   ITAE "best tracking";
//! - **B**, the paper's "middle" ([`PointB::Middle`], the default): the front point nearest
//!   to the midpoint of A and C, in objectives normalised by the front's range; or, as an
//!   option ([`PointB::Knee`]), the knee: the run's reported `best` (`result.json`'s
//!   `best`), which for two objectives is the archive member with the least sum of
//!   objectives normalised by the archive's range (`cosim_swarm::Scalarizer::knee`);
//! - **C**: the front point least in the last objective (ties: least in the first), for
//!   effort "least effort".
//!
//! The front holds feasible points only (those that meet the study's constraints) when
//! there is any, so A, B and C are feasible whenever a feasible controller was found; a run
//! without one gives the least-violating points their roles.
//!
//! What A and C are called comes from the objective table (`Objective::least`). With one
//! objective the front is the best alone, so A = B = C. A front of one or two points gives
//! the same point more than one role; an empty front (an interrupted run) gives every role
//! to `best`.

use cosim_controller::objectives::Objective;
use cosim_optimizer::coordinator::{Best, RunResult};

/// Which point is B (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PointB {
    /// The front point nearest to the midpoint of A and C (normalised by the front's
    /// range): the paper's "middle".
    #[default]
    Middle,
    /// The swarm's knee, the run's reported `best`.
    Knee,
}

/// The three roles, in report order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Least in the first objective on the front (best tracking, for ITAE).
    A,
    /// The middle of the front, or the knee (see [`PointB`]).
    B,
    /// Least in the last objective on the front (least effort, for effort).
    C,
}

impl Role {
    /// A, B, C.
    pub const ALL: [Role; 3] = [Role::A, Role::B, Role::C];

    /// Its letter (`A`), as in file names (`traces_A.csv`).
    pub fn letter(self) -> &'static str {
        match self {
            Role::A => "A",
            Role::B => "B",
            Role::C => "C",
        }
    }

    /// What it stands for in a study minimising `objectives` (in the swarm's order): A
    /// and C by the objective table (`best tracking`, `least effort`), B the middle of the
    /// front (or the knee).
    pub fn meaning(self, objectives: &[Objective], b: PointB) -> &'static str {
        let (first, last) = ends(objectives);
        match (self, b) {
            (Role::A, _) => first.least(),
            (Role::B, PointB::Middle) => "middle",
            (Role::B, PointB::Knee) => "knee",
            (Role::C, _) => last.least(),
        }
    }
}

/// The first and the last of `objectives` (ITAE for both if there are none).
pub fn ends(objectives: &[Objective]) -> (Objective, Objective) {
    let first = objectives.first().copied().unwrap_or(Objective::Itae);
    (first, objectives.last().copied().unwrap_or(first))
}

/// One chosen point.
#[derive(Clone, Debug, PartialEq)]
pub struct Chosen {
    /// Which role.
    pub role: Role,
    /// What the role stands for in this study ([`Role::meaning`]).
    pub meaning: &'static str,
    /// Its parameters and objectives, as `result.json` records them.
    pub point: Best,
    /// Its index in the front, if it is a front point.
    pub front_index: Option<usize>,
}

fn least(front: &[Best], first: Objective, second: Objective) -> Option<usize> {
    (0..front.len()).min_by(|&i, &j| {
        let (a, b) = (&front[i].objectives, &front[j].objectives);
        a[first]
            .total_cmp(&b[first])
            .then(a[second].total_cmp(&b[second]))
    })
}

/// The front point nearest to the midpoint of points `a` and `c`, in `first` and `last`
/// normalised by the front's range (a zero range counts as 1); the first of equals.
fn middle(front: &[Best], a: usize, c: usize, first: Objective, last: Objective) -> usize {
    let range = |o: Objective| {
        let (lo, hi) = front
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                (l.min(p.objectives[o]), h.max(p.objectives[o]))
            });
        if hi - lo > 0.0 {
            hi - lo
        } else {
            1.0
        }
    };
    let (r1, r2) = (range(first), range(last));
    let mid1 = 0.5 * (front[a].objectives[first] + front[c].objectives[first]);
    let mid2 = 0.5 * (front[a].objectives[last] + front[c].objectives[last]);
    let distance = |p: &Best| {
        ((p.objectives[first] - mid1) / r1).powi(2) + ((p.objectives[last] - mid2) / r2).powi(2)
    };
    (0..front.len())
        .min_by(|&i, &j| distance(&front[i]).total_cmp(&distance(&front[j])))
        .unwrap_or(a)
}

/// Points A, B, C of `front` with the reported `best`, for a study minimising
/// `objectives`, B chosen by `b` (see the module docs).
pub fn select_from(
    front: &[Best],
    best: &Best,
    objectives: &[Objective],
    b: PointB,
) -> [Chosen; 3] {
    let chosen = |role: Role, index: Option<usize>| Chosen {
        role,
        meaning: role.meaning(objectives, b),
        point: index.map_or_else(|| best.clone(), |i| front[i].clone()),
        front_index: index,
    };
    let (first, last) = ends(objectives);
    let (a, c) = (least(front, first, last), least(front, last, first));
    let point_b = match (b, a, c) {
        (PointB::Middle, Some(a), Some(c)) => {
            chosen(Role::B, Some(middle(front, a, c, first, last)))
        }
        _ => Chosen {
            point: best.clone(),
            ..chosen(Role::B, front.iter().position(|p| p.params == best.params))
        },
    };
    [chosen(Role::A, a), point_b, chosen(Role::C, c)]
}

/// Points A, B, C of a run, B the middle of the front.
pub fn select(result: &RunResult) -> [Chosen; 3] {
    select_with(result, PointB::Middle)
}

/// Points A, B, C of a run, B chosen by `b`.
pub fn select_with(result: &RunResult, b: PointB) -> [Chosen; 3] {
    select_from(
        &result.front,
        &result.best,
        result.config.study.objectives(),
        b,
    )
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use cosim_controller::objectives::ObjectiveValues;

    const ITAE_EFFORT: &[Objective] = &[Objective::Itae, Objective::Effort];

    fn values(o: [f64; 4]) -> ObjectiveValues {
        let mut v = ObjectiveValues([0.0; cosim_controller::objectives::COUNT]);
        v.0[..4].copy_from_slice(&o);
        v
    }

    fn point(id: f64, itae: f64, effort: f64) -> Best {
        Best {
            params: vec![id],
            objectives: values([itae, effort, 0.0, 0.0]),
            violation: 0.0,
        }
    }

    #[test]
    fn a_b_c_of_a_hand_made_front() {
        let front = vec![
            point(0.0, 0.30, 1.0),
            point(1.0, 0.10, 3.0),
            point(2.0, 0.15, 2.0),
            point(3.0, 0.60, 0.5),
            point(4.0, 0.10, 4.0),
        ];
        let best = front[2].clone();
        let [a, b, c] = select_from(&front, &best, ITAE_EFFORT, PointB::Knee);
        assert_eq!(
            (a.role, a.front_index),
            (Role::A, Some(1)),
            "least ITAE, tie -> least effort"
        );
        assert_eq!(a.point, front[1]);
        assert_eq!((b.role, b.front_index), (Role::B, Some(2)));
        assert_eq!(b.point, best);
        assert_eq!((c.role, c.front_index), (Role::C, Some(3)));
        assert_eq!(c.point, front[3]);
    }

    #[test]
    fn one_or_two_points_share_roles_and_an_empty_front_falls_back_to_best() {
        let only = point(7.0, 0.2, 1.0);
        let [a, b, c] = select_from(
            std::slice::from_ref(&only),
            &only,
            ITAE_EFFORT,
            PointB::Knee,
        );
        assert!(a.point == only && b.point == only && c.point == only);
        assert_eq!(c.front_index, Some(0));

        let two = vec![point(0.0, 0.1, 2.0), point(1.0, 0.2, 1.0)];
        let [a, b, c] = select_from(&two, &two[1], ITAE_EFFORT, PointB::Knee);
        assert_eq!(
            (a.front_index, b.front_index, c.front_index),
            (Some(0), Some(1), Some(1))
        );

        let best = point(9.0, 1.0, 1.0);
        let [a, b, c] = select_from(&[], &best, ITAE_EFFORT, PointB::Middle);
        assert!(a.point == best && b.point == best && c.point == best);
        assert_eq!(a.front_index, None);
    }

    #[test]
    fn a_and_c_are_the_ends_of_the_study_s_own_objectives() {
        let p = |id: f64, o: [f64; 4]| Best {
            params: vec![id],
            objectives: values(o),
            violation: 0.0,
        };
        // Least effort is point 0, least torque norm point 2: C follows the study.
        let front = vec![
            p(0.0, [0.3, 0.5, 0.0, 9.0]),
            p(1.0, [0.1, 3.0, 0.0, 5.0]),
            p(2.0, [0.2, 4.0, 0.0, 1.0]),
        ];
        let torque = [Objective::Itae, Objective::TorqueNorm];
        let [a, b, c] = select_from(&front, &front[1], &torque, PointB::Knee);
        assert_eq!(
            (a.front_index, b.front_index, c.front_index),
            (Some(1), Some(1), Some(2))
        );
        assert_eq!(
            (a.meaning, b.meaning, c.meaning),
            ("best tracking", "knee", "least torque norm")
        );
        let [_, _, c] = select_from(&front, &front[1], ITAE_EFFORT, PointB::Knee);
        assert_eq!((c.front_index, c.meaning), (Some(0), "least effort"));
    }

    #[test]
    fn b_is_the_middle_of_the_front_by_default() {
        // A = (0.1, 4), C = (0.9, 0.2): the midpoint is (0.5, 2.1); point 2 is nearest.
        let front = vec![
            point(0.0, 0.1, 4.0),
            point(1.0, 0.2, 3.0),
            point(2.0, 0.45, 2.0),
            point(3.0, 0.8, 0.5),
            point(4.0, 0.9, 0.2),
        ];
        let [a, b, c] = select_from(&front, &front[1], ITAE_EFFORT, PointB::Middle);
        assert_eq!(
            (a.front_index, b.front_index, c.front_index),
            (Some(0), Some(2), Some(4))
        );
        assert_eq!(b.meaning, "middle");
        let [_, knee, _] = select_from(&front, &front[1], ITAE_EFFORT, PointB::Knee);
        assert_eq!((knee.front_index, knee.meaning), (Some(1), "knee"));
    }
}
