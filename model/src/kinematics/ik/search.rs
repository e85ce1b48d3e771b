//! What the two IK searches share: the problem (chain, target, tolerances), one evaluation
//! of error and Jacobian at `q`, the 6 × 6 normal matrix `J Jᵀ`, and random restarts.

use crate::kinematics::chain::{Chain, MAX_JOINTS};
use crate::kinematics::frame::{pose_error, Frame};
use nalgebra::{Matrix6, Vector6};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::TAU;

/// A fixed-capacity joint vector (no heap).
pub(crate) type Joints = [f64; MAX_JOINTS];

/// The problem both searches solve: reach `target` with the tool to the tolerances.
pub(crate) struct Problem<'a> {
    pub chain: &'a Chain,
    pub target: Frame,
    pub pos_tol: f64,
    pub rot_tol: f64,
}

/// Error and Jacobian at one `q`.
pub(crate) struct Eval {
    /// `[p_t - p; log(R_t Rᵀ)]`.
    pub err: Vector6<f64>,
    /// Jacobian columns (first `n` used).
    pub cols: [Vector6<f64>; MAX_JOINTS],
}

impl Problem<'_> {
    pub fn n(&self) -> usize {
        self.chain.dof()
    }

    /// Error and Jacobian at `q`.
    #[inline]
    pub fn eval(&self, q: &Joints) -> Eval {
        let mut cols = [Vector6::zeros(); MAX_JOINTS];
        let n = self.n();
        let tool = self.chain.jacobian_into(&q[..n], &mut cols[..n]);
        Eval {
            err: pose_error(&tool, &self.target),
            cols,
        }
    }

    /// Position and rotation error norms of `err`.
    #[inline]
    pub fn norms(err: &Vector6<f64>) -> (f64, f64) {
        (err.fixed_rows::<3>(0).norm(), err.fixed_rows::<3>(3).norm())
    }

    /// Whether `err` is within both tolerances.
    #[inline]
    pub fn converged(&self, err: &Vector6<f64>) -> bool {
        let (p, r) = Self::norms(err);
        p <= self.pos_tol && r <= self.rot_tol
    }

    /// `Σ_{i free} c_i c_iᵀ`: `J_F J_Fᵀ` over the columns with `free[i]`.
    #[inline]
    pub fn normal(
        &self,
        cols: &[Vector6<f64>; MAX_JOINTS],
        free: &[bool; MAX_JOINTS],
    ) -> Matrix6<f64> {
        let mut a = Matrix6::zeros();
        for i in 0..self.n() {
            if free[i] {
                a.ger(1.0, &cols[i], &cols[i], 1.0);
            }
        }
        a
    }

    /// Brings `q` into the joint ranges: a joint whose range spans a full turn or more is
    /// first wrapped by whole turns (the same pose), then every joint is clamped.
    #[inline]
    pub fn clamp(&self, q: &mut Joints) {
        let (lo, hi) = (self.chain.lower(), self.chain.upper());
        for i in 0..self.n() {
            if q[i] < lo[i] || q[i] > hi[i] {
                if self.wraps(i) {
                    let turns = ((lo[i] - q[i]) / TAU).ceil();
                    q[i] += turns * TAU;
                }
                q[i] = q[i].clamp(lo[i], hi[i]);
            }
        }
    }

    /// Whether joint `i`'s range spans at least a full turn, so it never rests on a limit.
    #[inline]
    pub fn wraps(&self, i: usize) -> bool {
        self.chain.upper()[i] - self.chain.lower()[i] >= TAU
    }

    /// A uniformly random joint vector within the ranges (a restart).
    pub fn random(&self, rng: &mut ChaCha8Rng) -> Joints {
        let mut q = [0.0; MAX_JOINTS];
        let (lo, hi) = (self.chain.lower(), self.chain.upper());
        for i in 0..self.n() {
            q[i] = rng.random_range(lo[i]..=hi[i]);
        }
        q
    }
}

/// One step's outcome.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Step {
    /// `q` meets the tolerances.
    Converged,
    /// Keep going.
    Continue,
}

/// The best point a search has seen, for the timeout error.
#[derive(Clone, Copy)]
pub(crate) struct Best {
    pub q: Joints,
    pub cost: f64,
    pub err: Vector6<f64>,
}

impl Best {
    pub fn new() -> Self {
        Self {
            q: [0.0; MAX_JOINTS],
            cost: f64::INFINITY,
            err: Vector6::repeat(f64::INFINITY),
        }
    }

    #[inline]
    pub fn offer(&mut self, q: &Joints, err: &Vector6<f64>) {
        let cost = err.norm_squared();
        if cost < self.cost {
            *self = Self {
                q: *q,
                cost,
                err: *err,
            };
        }
    }
}
