//! Per-lane objectives, accumulated every control step (docs/paper.md, reading 11).
//!
//! With `e_kj = q_ref,j(t_k) - q_j(t_k)` and `u_kj` the torque held over `[t_k, t_k+1)`,
//! for k = 0..N-1 (left Riemann sums, the torque's own interval):
//!
//! - objective 0, ITAE: `sum_k t_k * sum_j |e_kj| * dt`   (rad·s²)
//! - objective 1, effort: `sum_k sum_j |u_kj| * dt`       (N·m·s)
//! - reported 2, joint-angle deviation norm: `sqrt(sum_k sum_j e_kj^2)` (rad)
//! - reported 3, controller output norm: `sqrt(sum_k sum_j u_kj^2)`     (N·m)
//!
//! A lane whose state turns non-finite is *diverged*: from then on it gets zero torque,
//! and every objective becomes [`PENALTY`].

use serde::{Deserialize, Serialize};

/// Number of values in an [`Objectives`] record.
pub const N_OBJECTIVES: usize = 4;

/// Objective value of a diverged lane: large, finite, and the same for every objective.
pub const PENALTY: f64 = 1.0e12;

/// Running sums of one lane. Plain data; reset overwrites it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Accumulator {
    itae: f64,
    effort: f64,
    e2: f64,
    u2: f64,
    /// The lane's state turned non-finite.
    pub diverged: bool,
}

impl Accumulator {
    /// Adds one step's joint error `e` and torque `u` (for one joint) at time `t`.
    #[inline]
    pub fn add(&mut self, t: f64, dt: f64, e: f64, u: f64) {
        self.itae += t * e.abs() * dt;
        self.effort += u.abs() * dt;
        self.e2 += e * e;
        self.u2 += u * u;
    }

    /// The lane's four values: ITAE, effort, error norm, output norm (or the penalty).
    pub fn values(&self) -> [f64; N_OBJECTIVES] {
        if self.diverged {
            return [PENALTY; N_OBJECTIVES];
        }
        [self.itae, self.effort, self.e2.sqrt(), self.u2.sqrt()]
    }
}
