//! The optimisation-based IK search, TRAC-IK's second solver (there SQP): minimise
//! `f(q) = ½ |D(q)|²` subject to the joint ranges, by bound-constrained
//! Levenberg-Marquardt (a trust-region Gauss-Newton method) with an active set.
//!
//! A joint resting on a limit whose descent direction `(Jᵀ D)_i` points outward is frozen
//! for the step; the others take `δ = J_Fᵀ (J_F J_Fᵀ + μ 1)⁻¹ D` (the push-through form of
//! `(J_Fᵀ J_F + μ 1)⁻¹ J_Fᵀ D`: a 6 × 6 Cholesky for any number of joints). The trial point is
//! projected onto the box; it is accepted if it lowers `f` (then `μ` shrinks), otherwise `μ`
//! grows. Unlike clamped Newton, it slides along a limit instead of sticking to it, so the
//! two searches fail in different places. A restart at a random `q` follows a stall.

use super::search::{Best, Eval, Joints, Problem, Step};
use crate::kinematics::chain::MAX_JOINTS;
use rand_chacha::ChaCha8Rng;

const MU_MIN: f64 = 1e-12;
const MU_MAX: f64 = 1e3;
/// Restart after this many steps without lowering the best cost by 10 %.
const PATIENCE: u32 = 12;

/// The state of a bounded Levenberg-Marquardt search.
pub(crate) struct BoundedLm {
    q: Joints,
    cur: Option<Eval>,
    mu: f64,
    best_here: f64,
    stale: u32,
    /// Restarts so far.
    pub restarts: u32,
}

impl BoundedLm {
    pub fn new(seed: &Joints) -> Self {
        Self {
            q: *seed,
            cur: None,
            mu: 1e-4,
            best_here: f64::INFINITY,
            stale: 0,
            restarts: 0,
        }
    }

    /// One trial step (one evaluation).
    pub fn step(&mut self, p: &Problem<'_>, rng: &mut ChaCha8Rng, best: &mut Best) -> Step {
        let n = p.n();
        let cur = match self.cur.take() {
            Some(ev) => ev,
            None => {
                let ev = p.eval(&self.q);
                best.offer(&self.q, &ev.err);
                if p.converged(&ev.err) {
                    self.cur = Some(ev);
                    return Step::Converged;
                }
                ev
            }
        };
        let cost = cur.err.norm_squared();
        if cost < 0.9 * self.best_here {
            self.best_here = cost;
            self.stale = 0;
        } else {
            self.stale += 1;
        }
        if self.stale > PATIENCE || self.mu >= MU_MAX {
            self.restart(p, rng);
            return Step::Continue;
        }
        let (lo, hi) = (p.chain.lower(), p.chain.upper());
        let mut free = [false; MAX_JOINTS];
        for i in 0..n {
            let g = cur.cols[i].dot(&cur.err); // descent direction of f along q_i
            free[i] =
                p.wraps(i) || !((self.q[i] <= lo[i] && g < 0.0) || (self.q[i] >= hi[i] && g > 0.0));
        }
        let mut a = p.normal(&cur.cols, &free);
        let scale = a.trace() / 6.0 + 1e-12;
        for k in 0..6 {
            a[(k, k)] += self.mu * scale;
        }
        let Some(chol) = a.cholesky() else {
            self.mu = (self.mu * 10.0).min(MU_MAX);
            self.cur = Some(cur);
            return Step::Continue;
        };
        let y = chol.solve(&cur.err);
        let mut trial = self.q;
        for i in 0..n {
            if free[i] {
                trial[i] += cur.cols[i].dot(&y);
            }
        }
        p.clamp(&mut trial);
        let ev = p.eval(&trial);
        best.offer(&trial, &ev.err);
        if ev.err.norm_squared() < cost {
            self.q = trial;
            self.mu = (self.mu / 5.0).max(MU_MIN);
            let done = p.converged(&ev.err);
            self.cur = Some(ev);
            if done {
                return Step::Converged;
            }
        } else {
            self.mu = (self.mu * 4.0).min(MU_MAX);
            self.cur = Some(cur);
        }
        Step::Continue
    }

    /// Current joints.
    pub fn q(&self) -> &Joints {
        &self.q
    }

    fn restart(&mut self, p: &Problem<'_>, rng: &mut ChaCha8Rng) {
        self.q = p.random(rng);
        self.cur = None;
        self.mu = 1e-4;
        self.best_here = f64::INFINITY;
        self.stale = 0;
        self.restarts += 1;
    }
}
