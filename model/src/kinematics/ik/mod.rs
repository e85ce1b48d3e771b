//! Inverse kinematics in the manner of TRAC-IK (§2.2.2): two searches on one target, a
//! Newton-Raphson iteration on the SVD pseudo-inverse with joint-limit clamping and random
//! restarts (`newton.rs`), and a bound-constrained Levenberg-Marquardt optimisation
//! (`lm.rs`), run together within a budget of steps until either meets the tolerances.
//!
//! [`IkMode::Interleaved`] (default) alternates one step of each in the calling thread;
//! [`IkMode::Concurrent`] runs them on two threads and takes the first success (as TRAC-IK
//! does); [`IkMode::Newton`] and [`IkMode::Optimizer`] run one alone. Restarts draw from a
//! ChaCha8 stream seeded by [`IkOptions::seed`]. The budget is a count of steps
//! ([`IkOptions::max_steps`]), so a solve's answer does not depend on how busy the machine
//! is: it is deterministic, except in `Concurrent` mode (where the winner depends on
//! timing) and with a wall-clock cap ([`IkOptions::timeout`], off by default).
//!
//! ```
//! use cosim_model::kinematics::{Chain, IkOptions, IkSolver};
//! use cosim_model::model::ArmModel;
//! let chain = Chain::new(&ArmModel::paper_6dof()).unwrap();
//! let target = chain.fk(&[0.3, -0.8, 0.4, 0.2, -0.7, 1.0]);
//! let ik = IkSolver::new(chain.clone(), IkOptions::default());
//! let sol = ik.solve(&target, &chain.mid_range()).unwrap();
//! assert!(sol.pos_err <= 1e-6 && sol.rot_err <= 1e-6);
//! assert!(chain.within_limits(&sol.q));
//! ```

mod closed_form;
mod lm;
mod newton;
mod search;
mod subproblems;

pub use closed_form::{why_not as why_no_closed_form, ClosedForm};

use super::chain::{Chain, MAX_JOINTS};
use super::frame::Frame;
use nalgebra::Isometry3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use search::{Best, Joints, Problem, Step};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How the two searches share the time budget.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IkMode {
    /// One step of each in turn, in the calling thread (default; best on a small machine).
    #[default]
    Interleaved,
    /// Each on its own thread; the first success wins.
    Concurrent,
    /// Newton-Raphson with restarts only (KDL-like plus restarts).
    Newton,
    /// Bounded Levenberg-Marquardt with restarts only.
    Optimizer,
}

/// Which search found the solution.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum IkSearch {
    /// The closed form of a spherical-wrist chain ([`ClosedForm`]).
    ClosedForm,
    /// A closed-form branch that missed the tolerances, polished by the numeric searches.
    ClosedFormPolished,
    /// The Newton-Raphson search.
    Newton,
    /// The bounded Levenberg-Marquardt search.
    Optimizer,
}

/// The default step budget of a solve (both searches together; see `cosim bench ik`
/// for the step counts solves take).
pub const DEFAULT_MAX_STEPS: usize = 20_000;

/// Tolerances and budget of an IK solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkOptions {
    /// Largest accepted tool position error (m). Default `1e-6`.
    pub pos_tol: f64,
    /// Largest accepted tool rotation error (rad). Default `1e-6`.
    pub rot_tol: f64,
    /// An optional wall-clock cap (TRAC-IK's budget is 5 ms). Default none: with one,
    /// a pose near the limits can fail on a busy machine and succeed on an idle one.
    pub timeout: Option<Duration>,
    /// Budget of search steps (all searches together): what ends a failed solve.
    /// Default [`DEFAULT_MAX_STEPS`].
    pub max_steps: usize,
    /// Seed of the restart RNG. Default 0.
    pub seed: u64,
    /// How the searches run. Default [`IkMode::Interleaved`].
    pub mode: IkMode,
    /// Use the closed form when the chain has one ([`ClosedForm`]: six joints, a
    /// spherical wrist, axes 2 and 3 parallel), the numeric searches otherwise. Default
    /// true.
    pub closed_form: bool,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            pos_tol: 1e-6,
            rot_tol: 1e-6,
            timeout: None,
            max_steps: DEFAULT_MAX_STEPS,
            seed: 0,
            mode: IkMode::Interleaved,
            closed_form: true,
        }
    }
}

/// A solution.
#[derive(Clone, Debug, PartialEq)]
pub struct IkSolution {
    /// Joint angles (rad), within the ranges.
    pub q: Vec<f64>,
    /// Tool position error (m).
    pub pos_err: f64,
    /// Tool rotation error (rad).
    pub rot_err: f64,
    /// Search steps taken (both searches).
    pub iterations: usize,
    /// Random restarts taken (both searches).
    pub restarts: u32,
    /// The search that found it.
    pub found_by: IkSearch,
}

/// Why a solve failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IkError {
    /// The seed has the wrong length or a non-finite entry, or the target is not finite.
    #[error("`IkSolver`: {what}")]
    BadInput {
        /// What is wrong.
        what: String,
    },
    /// The target position lies beyond any reach of the chain.
    #[error("target unreachable: it is {distance:.6} m from the shoulder, the arm reaches at most {reach:.6} m")]
    Unreachable {
        /// Distance of the target from frame 1's origin (m).
        distance: f64,
        /// Upper bound of the reach (m).
        reach: f64,
    },
    /// The closed form finds no joint angles within the limits for this pose: it is out of
    /// the arm's reach (beyond the stretched arm, or inside its dead zone) or of its limits.
    #[error("no joint angles within the limits reach this pose (the closed form has no branch): it is out of reach or of the joint limits")]
    NoSolution,
    /// Every branch was asked for (`solve_all`) but the chain has no closed form.
    #[error("no closed-form IK for this chain: {why}; only the numeric solver answers it, one solution per seed")]
    NoClosedForm {
        /// Why not, in words.
        why: String,
    },
    /// The budget ran out; the closest point found is returned.
    #[error("no IK solution within the budget ({iterations} steps, {micros} us): best position error {pos_err:.3e} m, rotation error {rot_err:.3e} rad")]
    Timeout {
        /// Closest joint vector found (within the ranges).
        best_q: Vec<f64>,
        /// Its position error (m).
        pos_err: f64,
        /// Its rotation error (rad).
        rot_err: f64,
        /// Steps taken.
        iterations: usize,
        /// Time spent (µs).
        micros: u64,
    },
}

/// A TRAC-IK-style solver for one chain: immutable, shareable, `solve` by `&self`.
#[derive(Clone, Debug)]
pub struct IkSolver {
    chain: Chain,
    options: IkOptions,
    closed: Option<ClosedForm>,
}

/// How often (in rounds) the clock is read.
const CLOCK_EVERY: usize = 2;
/// Optimiser steps per Newton step in [`IkMode::Interleaved`].
const LM_STEPS_PER_ROUND: usize = 3;

impl IkSolver {
    /// A solver for `chain` with `options`.
    pub fn new(chain: Chain, options: IkOptions) -> Self {
        let closed = ClosedForm::new(&chain);
        Self {
            chain,
            options,
            closed,
        }
    }

    /// Which solver answers: the closed form if the chain has one and the options allow.
    pub fn uses_closed_form(&self) -> bool {
        self.options.closed_form && self.closed.is_some()
    }

    /// The chain.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The options.
    pub fn options(&self) -> &IkOptions {
        &self.options
    }

    /// Joint angles that put the tool at `target` (base frame), starting from `seed`.
    pub fn solve(&self, target: &Isometry3<f64>, seed: &[f64]) -> Result<IkSolution, IkError> {
        self.solve_frame(&Frame::from_isometry(target), seed)
    }

    /// As [`IkSolver::solve`], the target given as a [`Frame`].
    pub fn solve_frame(&self, target: &Frame, seed: &[f64]) -> Result<IkSolution, IkError> {
        if self.uses_closed_form() {
            let (p, q0) = self.problem(target, seed)?;
            if let Some(best) = self.closed_form_solutions(&p, seed).into_iter().next() {
                return Ok(best);
            }
            if self.closed.as_ref().is_some_and(ClosedForm::is_exact) {
                return Err(IkError::NoSolution);
            }
            // Geometry close to but not exactly a spherical wrist: the numeric searches
            // decide (they report the closest point if there is none).
            return self.numeric(&p, &q0);
        }
        let (p, q0) = self.problem(target, seed)?;
        self.numeric(&p, &q0)
    }

    /// Every closed-form solution within the joint limits (each joint wrapped by whole
    /// turns to lie nearest the seed), nearest the seed first; empty if the pose is out
    /// of reach or of the limits. An error if the chain has no closed form.
    pub fn solve_all(&self, target: &Frame, seed: &[f64]) -> Result<Vec<IkSolution>, IkError> {
        if self.closed.is_none() {
            return Err(IkError::NoClosedForm {
                why: closed_form::why_not(&self.chain).unwrap_or_default(),
            });
        }
        let (p, _) = self.problem(target, seed)?;
        Ok(self.closed_form_solutions(&p, seed))
    }

    /// The closed form's branches fitted into the limits, checked by FK (a branch that
    /// misses the tolerances is polished by the numeric searches), deduplicated, nearest
    /// the seed first.
    fn closed_form_solutions(&self, p: &Problem<'_>, seed: &[f64]) -> Vec<IkSolution> {
        let Some(cf) = &self.closed else {
            return Vec::new();
        };
        let n = self.chain.dof();
        let mut out: Vec<IkSolution> = Vec::new();
        for raw in cf.branches(&p.target, seed) {
            let Some(q) = self.fit_to_limits(&raw, seed) else {
                continue;
            };
            // FK alone (no Jacobian) checks a branch.
            let err = super::frame::pose_error(&self.chain.fk_frame(&q[..n]), &p.target);
            let sol = if p.converged(&err) {
                let (pos_err, rot_err) = Problem::norms(&err);
                IkSolution {
                    q: q[..n].to_vec(),
                    pos_err,
                    rot_err,
                    iterations: 0,
                    restarts: 0,
                    found_by: IkSearch::ClosedForm,
                }
            } else {
                match self.numeric(p, &q) {
                    Ok(s) => IkSolution {
                        found_by: IkSearch::ClosedFormPolished,
                        ..s
                    },
                    Err(_) => continue,
                }
            };
            let same = |o: &IkSolution| o.q.iter().zip(&sol.q).all(|(a, b)| (a - b).abs() < 1e-9);
            if !out.iter().any(same) {
                out.push(sol);
            }
        }
        let dist =
            |s: &IkSolution| -> f64 { s.q.iter().zip(seed).map(|(a, b)| (a - b) * (a - b)).sum() };
        out.sort_by(|a, b| dist(a).total_cmp(&dist(b)));
        out
    }

    /// `raw` with each joint moved by whole turns to the value within its range nearest
    /// the seed; `None` if some joint has no such value.
    fn fit_to_limits(&self, raw: &[f64], seed: &[f64]) -> Option<Joints> {
        let (lo, hi) = (self.chain.lower(), self.chain.upper());
        let mut q: Joints = [0.0; MAX_JOINTS];
        for i in 0..self.chain.dof() {
            let s = seed.get(i).copied().unwrap_or(0.0);
            q[i] = (-3..=3)
                .map(|m| raw[i] + f64::from(m) * std::f64::consts::TAU)
                .filter(|v| *v >= lo[i] && *v <= hi[i])
                .min_by(|a, b| (a - s).abs().total_cmp(&(b - s).abs()))?;
        }
        Some(q)
    }

    /// The checked problem and the clamped seed.
    fn problem(&self, target: &Frame, seed: &[f64]) -> Result<(Problem<'_>, Joints), IkError> {
        let n = self.chain.dof();
        if seed.len() != n {
            return Err(IkError::BadInput {
                what: format!("expected a seed of {n} joint angles, got {}", seed.len()),
            });
        }
        if !seed.iter().all(|v| v.is_finite())
            || !target
                .rot
                .iter()
                .chain(target.pos.iter())
                .all(|v| v.is_finite())
        {
            return Err(IkError::BadInput {
                what: "seed or target has a non-finite number".into(),
            });
        }
        let distance = (target.pos - self.chain.shoulder()).norm();
        let reach = self.chain.reach();
        if distance > reach + self.options.pos_tol {
            return Err(IkError::Unreachable { distance, reach });
        }
        let p = Problem {
            chain: &self.chain,
            target: *target,
            pos_tol: self.options.pos_tol,
            rot_tol: self.options.rot_tol,
        };
        let mut q0: Joints = [0.0; MAX_JOINTS];
        q0[..n].copy_from_slice(seed);
        p.clamp(&mut q0);
        Ok((p, q0))
    }

    /// The numeric searches from `q0` (within the limits).
    fn numeric(&self, p: &Problem<'_>, q0: &Joints) -> Result<IkSolution, IkError> {
        let start = Instant::now();
        let n = self.chain.dof();
        let outcome = match self.options.mode {
            IkMode::Concurrent => self.run_concurrent(p, q0, start),
            mode => self.run_interleaved(p, q0, start, mode),
        };
        let micros = start.elapsed().as_micros() as u64;
        match outcome {
            Outcome::Found {
                q,
                iterations,
                restarts,
                by,
            } => {
                let err = p.eval(&q).err;
                let (pos_err, rot_err) = Problem::norms(&err);
                Ok(IkSolution {
                    q: q[..n].to_vec(),
                    pos_err,
                    rot_err,
                    iterations,
                    restarts,
                    found_by: by,
                })
            }
            Outcome::Failed { best, iterations } => {
                let (pos_err, rot_err) = Problem::norms(&best.err);
                let best_q = if best.cost.is_finite() {
                    best.q[..n].to_vec()
                } else {
                    q0[..n].to_vec()
                };
                Err(IkError::Timeout {
                    best_q,
                    pos_err,
                    rot_err,
                    iterations,
                    micros,
                })
            }
        }
    }

    /// Whether the step budget is spent, or (with a cap, read every [`CLOCK_EVERY`] rounds)
    /// the time.
    fn out_of_budget(&self, steps: usize, round: usize, start: Instant) -> bool {
        steps >= self.options.max_steps
            || self
                .options
                .timeout
                .is_some_and(|cap| round.is_multiple_of(CLOCK_EVERY) && start.elapsed() >= cap)
    }

    fn run_interleaved(
        &self,
        p: &Problem<'_>,
        q0: &Joints,
        start: Instant,
        mode: IkMode,
    ) -> Outcome {
        let mut rng_n = ChaCha8Rng::seed_from_u64(self.options.seed);
        let mut rng_o = ChaCha8Rng::seed_from_u64(self.options.seed ^ 0x9E37_79B9_7F4A_7C15);
        let mut newton = newton::Newton::new(q0);
        let mut lm = lm::BoundedLm::new(q0);
        let mut best = Best::new();
        let use_newton = mode != IkMode::Optimizer;
        let use_lm = mode != IkMode::Newton;
        let mut steps = 0usize;
        let mut round = 0usize;
        loop {
            round += 1;
            // The optimiser's step costs about a third of a Newton step (a Cholesky against
            // an SVD), so each round gives it three: equal time, as on two threads.
            if use_lm {
                for _ in 0..LM_STEPS_PER_ROUND {
                    steps += 1;
                    if lm.step(p, &mut rng_o, &mut best) == Step::Converged {
                        let restarts = newton.restarts + lm.restarts;
                        return Outcome::Found {
                            q: *lm.q(),
                            iterations: steps,
                            restarts,
                            by: IkSearch::Optimizer,
                        };
                    }
                }
            }
            if use_newton {
                steps += 1;
                if newton.step(p, &mut rng_n, &mut best) == Step::Converged {
                    let restarts = newton.restarts + lm.restarts;
                    return Outcome::Found {
                        q: *newton.q(),
                        iterations: steps,
                        restarts,
                        by: IkSearch::Newton,
                    };
                }
            }
            if self.out_of_budget(steps, round, start) {
                return Outcome::Failed {
                    best,
                    iterations: steps,
                };
            }
        }
    }

    fn run_concurrent(&self, p: &Problem<'_>, q0: &Joints, start: Instant) -> Outcome {
        let done = AtomicBool::new(false);
        let result: Mutex<Option<Outcome>> = Mutex::new(None);
        let bests: Mutex<Vec<(Best, usize)>> = Mutex::new(Vec::new());
        let finish = |o: Outcome| {
            if !done.swap(true, Ordering::AcqRel) {
                if let Ok(mut r) = result.lock() {
                    *r = Some(o);
                }
            }
        };
        std::thread::scope(|s| {
            s.spawn(|| {
                let mut rng = ChaCha8Rng::seed_from_u64(self.options.seed ^ 0x9E37_79B9_7F4A_7C15);
                let mut lm = lm::BoundedLm::new(q0);
                let mut best = Best::new();
                let mut steps = 0;
                while !done.load(Ordering::Acquire) && !self.out_of_budget(steps, steps, start) {
                    steps += 1;
                    if lm.step(p, &mut rng, &mut best) == Step::Converged {
                        finish(Outcome::Found {
                            q: *lm.q(),
                            iterations: steps,
                            restarts: lm.restarts,
                            by: IkSearch::Optimizer,
                        });
                    }
                }
                if let Ok(mut b) = bests.lock() {
                    b.push((best, steps));
                }
            });
            let mut rng = ChaCha8Rng::seed_from_u64(self.options.seed);
            let mut newton = newton::Newton::new(q0);
            let mut best = Best::new();
            let mut steps = 0;
            while !done.load(Ordering::Acquire) && !self.out_of_budget(steps, steps, start) {
                steps += 1;
                if newton.step(p, &mut rng, &mut best) == Step::Converged {
                    finish(Outcome::Found {
                        q: *newton.q(),
                        iterations: steps,
                        restarts: newton.restarts,
                        by: IkSearch::Newton,
                    });
                }
            }
            if let Ok(mut b) = bests.lock() {
                b.push((best, steps));
            }
        });
        if let Some(o) = result.into_inner().ok().flatten() {
            return o;
        }
        let all = bests.into_inner().unwrap_or_default();
        let iterations = all.iter().map(|(_, s)| s).sum();
        let best = all
            .into_iter()
            .map(|(b, _)| b)
            .min_by(|a, b| a.cost.total_cmp(&b.cost))
            .unwrap_or_else(Best::new);
        Outcome::Failed { best, iterations }
    }
}

enum Outcome {
    Found {
        q: Joints,
        iterations: usize,
        restarts: u32,
        by: IkSearch,
    },
    Failed {
        best: Best,
        iterations: usize,
    },
}
