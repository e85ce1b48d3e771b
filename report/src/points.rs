//! Points A, B and C of a run: the controllers the report replays and tabulates.
//!
//! - **A**, best tracking: the front point with the least ITAE (ties: least effort);
//! - **B**, the knee: the run's reported `best` (`result.json`'s `best`), which for two
//!   objectives is the archive member with the least sum of objectives normalised by the
//!   archive's range (the swarm's knee, `cosim_swarm::Scalarizer::from_archive`), and for
//!   one objective the global best;
//! - **C**, least effort: the front point with the least effort (ties: least ITAE).
//!
//! With one objective the front is the best alone, so A = B = C. A front of one or two
//! points gives the same point more than one role; an empty front (an interrupted run)
//! gives every role to `best`.

use cosim_controller::objectives::Objective;
use cosim_optimizer::coordinator::{Best, RunResult};

/// The three roles, in report order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Best tracking (least ITAE on the front).
    A,
    /// The knee (the run's `best`).
    B,
    /// Least effort on the front.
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

    /// What it stands for.
    pub fn meaning(self) -> &'static str {
        match self {
            Role::A => "best tracking",
            Role::B => "knee",
            Role::C => "least effort",
        }
    }
}

/// One chosen point.
#[derive(Clone, Debug, PartialEq)]
pub struct Chosen {
    /// Which role.
    pub role: Role,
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

/// Points A, B, C of `front` with the reported `best` (see the module docs).
pub fn select_from(front: &[Best], best: &Best) -> [Chosen; 3] {
    let chosen = |role, index: Option<usize>| match index {
        Some(i) => Chosen {
            role,
            point: front[i].clone(),
            front_index: Some(i),
        },
        None => Chosen {
            role,
            point: best.clone(),
            front_index: None,
        },
    };
    let knee = front.iter().position(|p| p.params == best.params);
    [
        chosen(Role::A, least(front, Objective::Itae, Objective::Effort)),
        Chosen {
            role: Role::B,
            point: best.clone(),
            front_index: knee,
        },
        chosen(Role::C, least(front, Objective::Effort, Objective::Itae)),
    ]
}

/// Points A, B, C of a run.
pub fn select(result: &RunResult) -> [Chosen; 3] {
    select_from(&result.front, &result.best)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use cosim_controller::objectives::ObjectiveValues;

    fn point(id: f64, itae: f64, effort: f64) -> Best {
        Best {
            params: vec![id],
            objectives: ObjectiveValues([itae, effort, 0.0, 0.0]),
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
        let [a, b, c] = select_from(&front, &best);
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
        let [a, b, c] = select_from(std::slice::from_ref(&only), &only);
        assert!(a.point == only && b.point == only && c.point == only);
        assert_eq!(c.front_index, Some(0));

        let two = vec![point(0.0, 0.1, 2.0), point(1.0, 0.2, 1.0)];
        let [a, b, c] = select_from(&two, &two[1]);
        assert_eq!(
            (a.front_index, b.front_index, c.front_index),
            (Some(0), Some(1), Some(1))
        );

        let best = point(9.0, 1.0, 1.0);
        let [a, b, c] = select_from(&[], &best);
        assert!(a.point == best && b.point == best && c.point == best);
        assert_eq!(a.front_index, None);
    }
}
