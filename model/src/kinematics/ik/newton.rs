//! Newton-Raphson IK on the SVD pseudo-inverse (the paper's Eq. 7-11), joint-limited by
//! clamping (KDL's `ChainIkSolverPos_NR_JL`), with TRAC-IK's random restarts when stuck.
//!
//! Each step solves `dq = J⁺ D` (Eq. 7-9). `J⁺` comes from the SVD of the 6 × 6 matrix
//! `J Jᵀ = U Σ² Uᵀ`, whose `U` and singular values are those of `J = U Σ Vᵀ` (Eq. 8), and
//! `J⁺ = Jᵀ U Σ⁻² Uᵀ`: one fixed-size SVD serves any number of joints and allocates nothing.
//! Near a singularity the small singular values are damped (damped least squares):
//! `σ⁻² → 1 / (σ² + λ²)` with `λ` growing from 0 as `σ_min` falls below [`SINGULAR`].

use super::search::{Best, Joints, Problem, Step};
use crate::kinematics::chain::MAX_JOINTS;
use nalgebra::Vector6;
use rand_chacha::ChaCha8Rng;

/// Below this smallest singular value of `J` the step is damped.
const SINGULAR: f64 = 0.02;
/// Largest damping `λ` (reached at `σ_min = 0`).
const LAMBDA_MAX: f64 = 0.02;
/// Largest change of one joint in one step (rad): a trust region for the linearisation.
const MAX_STEP: f64 = 0.6;
/// Restart when the error has not dropped below `PROGRESS ×` its best for `PATIENCE` steps.
const PROGRESS: f64 = 0.9;
const PATIENCE: u32 = 8;

/// The state of a Newton search.
pub(crate) struct Newton {
    q: Joints,
    best_here: f64,
    stale: u32,
    /// Restarts so far.
    pub restarts: u32,
}

impl Newton {
    pub fn new(seed: &Joints) -> Self {
        Self {
            q: *seed,
            best_here: f64::INFINITY,
            stale: 0,
            restarts: 0,
        }
    }

    /// Current joints.
    pub fn q(&self) -> &Joints {
        &self.q
    }

    /// One Newton step from the current `q`.
    pub fn step(&mut self, p: &Problem<'_>, rng: &mut ChaCha8Rng, best: &mut Best) -> Step {
        let n = p.n();
        let ev = p.eval(&self.q);
        best.offer(&self.q, &ev.err);
        if p.converged(&ev.err) {
            return Step::Converged;
        }
        let cost = ev.err.norm_squared();
        if cost < PROGRESS * self.best_here {
            self.best_here = cost;
            self.stale = 0;
        } else {
            self.stale += 1;
            if self.stale > PATIENCE {
                self.restart(p, rng);
                return Step::Continue;
            }
        }
        let a = p.normal(&ev.cols, &[true; MAX_JOINTS]);
        let svd = a.svd(true, false);
        let Some(u) = svd.u else {
            self.restart(p, rng);
            return Step::Continue;
        };
        let s_min = svd.singular_values.min().max(0.0);
        let sigma_min = s_min.sqrt();
        let lambda2 = if sigma_min < SINGULAR {
            let r = sigma_min / SINGULAR;
            (1.0 - r * r) * LAMBDA_MAX * LAMBDA_MAX
        } else {
            0.0
        };
        // y = U diag(1 / (σ² + λ²)) Uᵀ D, then dq = Jᵀ y.
        let mut uty = u.transpose() * ev.err;
        for (k, s) in svd.singular_values.iter().enumerate() {
            let denom = s + lambda2;
            uty[k] = if denom > 1e-14 { uty[k] / denom } else { 0.0 };
        }
        let y: Vector6<f64> = u * uty;
        let mut dq = [0.0; MAX_JOINTS];
        let mut largest = 0.0f64;
        for (d, col) in dq.iter_mut().zip(&ev.cols).take(n) {
            *d = col.dot(&y);
            largest = largest.max(d.abs());
        }
        let scale = if largest > MAX_STEP {
            MAX_STEP / largest
        } else {
            1.0
        };
        let before = self.q;
        for (q, d) in self.q.iter_mut().zip(&dq).take(n) {
            *q += scale * d;
        }
        p.clamp(&mut self.q);
        // Pinned against limits with nowhere to go: a limit-induced local minimum.
        if (0..n).all(|i| (self.q[i] - before[i]).abs() < 1e-12) {
            self.restart(p, rng);
        }
        Step::Continue
    }

    fn restart(&mut self, p: &Problem<'_>, rng: &mut ChaCha8Rng) {
        self.q = p.random(rng);
        self.best_here = f64::INFINITY;
        self.stale = 0;
        self.restarts += 1;
    }
}
