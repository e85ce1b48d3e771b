//! The normalisation of a comparison's hypervolume, fixed by the study alone.
//!
//! Each objective `o` of the study is mapped to `(o - ideal) / (nadir - ideal)` and the
//! hypervolume is taken against the reference point [`super::REFERENCE`] (1.1, 1.1).
//! `ideal` and `nadir` depend on the study config only, never on the runs, so adding a
//! run or a seed never changes another run's value, and two comparisons of the same
//! study (any seeds, any readings) are on one scale:
//!
//! - **ideal**: 0 for every objective except effort, whose ideal is `E_id`, the effort
//!   the reference itself needs: the inverse-dynamics (RNEA) torque along the study's
//!   reference, `sum_k sum_j |tau_kj| dt` over the episode's control steps, accelerations
//!   by central differences of the reference's velocities. A controller that tracks
//!   perfectly spends about `E_id`; ITAE and the other measures are 0 at best. Fallback
//!   (written into `compare.json` and `compare.md`): 0 when `E_id` cannot be computed (the
//!   arm has no inertials, say);
//! - **nadir**, ITAE: the ITAE of the reference followed late ([`lagging_reference`]): a
//!   controller that traces the reference path exactly but `m` control steps behind,
//!   `m` the most the study's `max_tool_deviation_mm` allows. Lagging is how a feasible
//!   controller saves torque, and a pure delay is the laziest way to meet the limit: on
//!   the quick and paper presets (2 mm, a tool speed of about 0.18 m/s) it is 11 ms and
//!   an ITAE of about 0.83, above every feasible front point measured (0.375 at most), so
//!   the whole feasible front counts. (The centre-of-bounds baseline's ITAE, the nadir
//!   until then, was 0.0655 on the quick study, and cut off every front point past it.)
//!   Without a tool-deviation limit, or when one step of delay already breaks it, the
//!   baseline's ITAE;
//! - **nadir**, the other objective (effort): the objectives of the study's baseline
//!   controller, evaluated once in-process ([`crate::replay::replay`]): the controller at
//!   the centre of the study's decision space (for the fuzzy PID, every scale, weight,
//!   vertex and base gain at the middle of its bounds; for the plain PID, the middle of
//!   its gain bounds), what one gets without tuning. An infeasible baseline is still used
//!   (it is a scale, not a bar) and is flagged;
//! - fallback, per objective, when that value fails, is not finite or is not above the
//!   ideal: twice the ideal (`2 E_id` for effort), or 1 for an ideal of 0. A short
//!   episode's baseline can spend less than `E_id` (it lags behind a reference that has
//!   barely started), which is when this applies.
//!
//! Only the reference point decides how runs rank: the ideal and the nadir map each
//! objective affinely, which scales every run's hypervolume by the same factor. A front
//! point below the ideal (less effort than `E_id`, possible by lagging within the limits)
//! adds more than the box, one beyond the reference point adds nothing.

use crate::replay::replay;
use cosim_controller::objectives::Objective;
use cosim_model::dynamics::{InverseDynamics, RneaOptions};
use cosim_model::kinematics::Chain;
use cosim_optimizer::coordinator::{build_reference, study_arm, study_bounds, RunConfig};
use serde::{Deserialize, Serialize};

/// The baseline controller of a study and what its episode measured.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Baseline {
    /// What it is, in words.
    pub description: String,
    /// Its parameters.
    pub params: Vec<f64>,
    /// Its values of the comparison's two objectives (NaN when the episode failed).
    pub objectives: [f64; 2],
    /// Its constraint violation (0: feasible).
    pub violation: f64,
    /// Its largest tool deviation (mm).
    pub max_tool_deviation_mm: f64,
    /// Why the episode failed, if it did.
    pub error: Option<String>,
}

/// The normalisation of a comparison.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Normalisation {
    /// Ideal point (in the comparison's objectives).
    pub ideal: [f64; 2],
    /// Nadir point.
    pub nadir: [f64; 2],
    /// How each coordinate of `ideal` was fixed, in words.
    pub ideal_source: [String; 2],
    /// How each coordinate of `nadir` was fixed.
    pub nadir_source: [String; 2],
    /// `E_id`, the effort of the reference's inverse-dynamics torque (N·m·s), if it could
    /// be computed.
    pub inverse_dynamics_effort: Option<f64>,
    /// The baseline controller.
    pub baseline: Baseline,
    /// The reference followed late, whose ITAE is the nadir's (with a tool-deviation limit).
    pub lag: Option<Lag>,
}

/// `E_id`: `sum_k sum_j |tau_kj| dt` over the study's control steps `k = 0..N-1`, `tau`
/// the RNEA torque (no gravity, with armature and damping, as the plants model the arm) of
/// the reference's angles, velocities and accelerations (central differences of the
/// velocities, one-sided at the ends).
pub fn inverse_dynamics_effort(config: &RunConfig) -> anyhow::Result<f64> {
    let arm = study_arm(config)?;
    let reference = build_reference(&config.study, &arm, 1).map_err(|e| anyhow::anyhow!("{e}"))?;
    let id = InverseDynamics::new(&arm, RneaOptions::default())?;
    let (dof, dt, n) = (reference.dof, reference.dt, reference.steps);
    anyhow::ensure!(n >= 1 && dt > 0.0, "the reference has no steps");
    let mut qdd = vec![0.0; dof];
    let mut tau = vec![0.0; dof];
    let mut effort = 0.0;
    for k in 0..n {
        let (lo, hi) = (k.saturating_sub(1), (k + 1).min(n));
        let span = (hi - lo) as f64 * dt;
        for ((a, h), l) in qdd.iter_mut().zip(reference.qd(hi)).zip(reference.qd(lo)) {
            *a = (h - l) / span;
        }
        id.torques(reference.q(k), reference.qd(k), &qdd, &mut tau)?;
        effort += tau.iter().map(|t| t.abs()).sum::<f64>() * dt;
    }
    anyhow::ensure!(
        effort.is_finite(),
        "the inverse-dynamics effort is not finite"
    );
    Ok(effort)
}

/// Controllers in the study's diagonal family (see the module docs).
pub const FAMILY: usize = 41;

/// The controller `lo + lambda (hi - lo)` of the study's bounds (empty when the study's
/// arm or bounds cannot be built; the replay then says why).
fn on_diagonal(config: &RunConfig, lambda: f64) -> Vec<f64> {
    study_arm(config)
        .map(|arm| {
            study_bounds(config, &arm)
                .iter()
                .map(|b| b.lo + lambda * (b.hi - b.lo))
                .collect()
        })
        .unwrap_or_default()
}

/// `params` evaluated once in-process, as a [`Baseline`] described by `description`.
fn evaluate(
    config: &RunConfig,
    params: Vec<f64>,
    objectives: [Objective; 2],
    description: String,
) -> Baseline {
    match replay(config, &params) {
        Ok((trace, values)) => {
            // Per-joint largest |error| over the episode, for the joint-error limits.
            let mut joints = vec![0.0f64; trace.dof];
            for row in trace.e.chunks_exact(trace.dof.max(1)) {
                for (m, e) in joints.iter_mut().zip(row) {
                    *m = m.max(e.abs());
                }
            }
            Baseline {
                description,
                params,
                objectives: [values[objectives[0]], values[objectives[1]]],
                violation: config.study.constraints.violation(&values, &joints),
                max_tool_deviation_mm: values[Objective::MaxToolDeviation],
                error: None,
            }
        }
        Err(e) => Baseline {
            description,
            params,
            objectives: [f64::NAN; 2],
            violation: f64::NAN,
            max_tool_deviation_mm: f64::NAN,
            error: Some(format!("{e:#}")),
        },
    }
}

/// The study's baseline controller (the centre of its decision space), evaluated once.
pub fn baseline(config: &RunConfig, objectives: [Objective; 2]) -> Baseline {
    let params = on_diagonal(config, 0.5);
    let description = format!(
        "the {} controller at the centre of the study's bounds ({} parameters, each the middle of its range)",
        config.study.controller.name(),
        params.len()
    );
    evaluate(config, params, objectives, description)
}

/// The reference followed late: the latest whole number of control steps `m` by which a
/// controller may trail the reference path exactly, `q(k) = q_ref(k - m)`, and keep the
/// tool within the study's `max_tool_deviation_mm`, with that trailing motion's ITAE.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Lag {
    /// Control steps of delay.
    pub steps: usize,
    /// The same in seconds.
    pub seconds: f64,
    /// The largest tool deviation of the delayed path (mm), within the limit.
    pub max_tool_deviation_mm: f64,
    /// ITAE of the delayed path against the reference (rad s^2).
    pub itae: f64,
}

/// The most control steps [`lagging_reference`] tries.
const MAX_LAG_STEPS: usize = 100_000;

/// The tool deviation (m) and ITAE of the reference delayed by `m` control steps.
fn delayed(chain: &Chain, reference: &cosim_bus::Reference, m: usize) -> (f64, f64) {
    let (mut dev, mut itae) = (0.0f64, 0.0);
    for k in 0..reference.steps {
        let (now, late) = (reference.q(k), reference.q(k.saturating_sub(m)));
        dev = dev.max((chain.fk_frame(late).pos - chain.fk_frame(now).pos).norm());
        let t = k as f64 * reference.dt;
        itae += t
            * reference.dt
            * late
                .iter()
                .zip(now)
                .map(|(a, b)| (a - b).abs())
                .sum::<f64>();
    }
    (dev, itae)
}

/// The study's [`Lag`]: `None` without a tool-deviation limit, or when even one step of
/// delay leaves it (or the arm or reference cannot be built). Bisection over `m`: the
/// delayed path's deviation grows with `m` on a smooth reference.
pub fn lagging_reference(config: &RunConfig) -> Option<Lag> {
    let limit_mm = config.study.constraints.max_tool_deviation_mm?;
    let arm = study_arm(config).ok()?;
    let chain = Chain::new(&arm).ok()?;
    let reference = build_reference(&config.study, &arm, 1).ok()?;
    let within = |m: usize| delayed(&chain, &reference, m).0 * 1e3 <= limit_mm;
    if !within(1) {
        return None;
    }
    let (mut lo, mut hi) = (1usize, 2usize);
    while hi < MAX_LAG_STEPS.min(reference.steps) && within(hi) {
        (lo, hi) = (hi, hi * 2);
    }
    let hi = hi.min(reference.steps);
    if within(hi) {
        lo = hi;
    } else {
        let mut top = hi;
        while top - lo > 1 {
            let mid = lo + (top - lo) / 2;
            if within(mid) {
                lo = mid;
            } else {
                top = mid;
            }
        }
    }
    let (dev, itae) = delayed(&chain, &reference, lo);
    Some(Lag {
        steps: lo,
        seconds: lo as f64 * reference.dt,
        max_tool_deviation_mm: dev * 1e3,
        itae,
    })
}

/// The normalisation of a comparison of runs of `config` in `objectives` (see the module
/// docs).
pub fn normalisation(config: &RunConfig, objectives: [Objective; 2]) -> Normalisation {
    let e_id = inverse_dynamics_effort(config);
    let base = baseline(config, objectives);
    let mut ideal = [0.0; 2];
    let mut ideal_source = [String::new(), String::new()];
    for k in 0..2 {
        (ideal[k], ideal_source[k]) = match (objectives[k], &e_id) {
            (Objective::Effort, Ok(e)) => (
                *e,
                "E_id, the effort of the inverse-dynamics torque along the reference".into(),
            ),
            (Objective::Effort, Err(err)) => (
                0.0,
                format!("0 (fallback: the inverse-dynamics effort could not be computed: {err:#})"),
            ),
            _ => (0.0, "0, the least the measure can be".into()),
        };
    }
    let lag = lagging_reference(config);
    let mut nadir = [0.0; 2];
    let mut nadir_source = [String::new(), String::new()];
    for k in 0..2 {
        let b = base.objectives[k];
        let late = lag
            .as_ref()
            .filter(|l| objectives[k] == Objective::Itae && l.itae > ideal[k]);
        (nadir[k], nadir_source[k]) = if let Some(l) = late {
            (
                l.itae,
                format!(
                    "the reference followed {} ms late, the most the tool-deviation limit allows ({} mm)",
                    crate::tables::num(l.seconds * 1e3),
                    crate::tables::num(l.max_tool_deviation_mm)
                ),
            )
        } else if b.is_finite() && b > ideal[k] {
            (b, "the baseline controller".into())
        } else {
            (
                if ideal[k] != 0.0 {
                    ideal[k] + ideal[k].abs()
                } else {
                    ideal[k] + 1.0
                },
                format!(
                    "twice the ideal, or 1 for an ideal of 0 (fallback: the baseline's value {} is {})",
                    crate::tables::num(b),
                    if b.is_finite() {
                        "not above the ideal"
                    } else {
                        "not finite"
                    }
                ),
            )
        };
    }
    Normalisation {
        ideal,
        nadir,
        ideal_source,
        nadir_source,
        inverse_dynamics_effort: e_id.ok(),
        baseline: base,
        lag,
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn the_quick_study_fixes_its_own_scale() {
        let mut c = RunConfig::preset("quick").unwrap();
        c.study.duration = 0.2;
        let pair = [Objective::Itae, Objective::Effort];
        let n = normalisation(&c, pair);
        let e_id = n.inverse_dynamics_effort.unwrap();
        assert!(e_id > 0.0 && e_id.is_finite(), "{e_id}");
        assert_eq!(n.ideal, [0.0, e_id]);
        assert!(n.baseline.error.is_none(), "{:?}", n.baseline.error);
        for k in 0..2 {
            assert!(n.nadir[k] > n.ideal[k], "{n:?}");
        }
        // The ITAE nadir is the reference followed as late as the 2 mm limit allows.
        let lag = n.lag.clone().unwrap();
        assert_eq!(n.nadir[0], lag.itae);
        assert!(
            lag.steps >= 1 && lag.max_tool_deviation_mm <= 2.0,
            "{lag:?}"
        );
        // Effort: the baseline's, or twice E_id where the short episode's baseline spends less.
        let b = n.baseline.objectives[1];
        assert_eq!(n.nadir[1], if b > e_id { b } else { 2.0 * e_id });
        // Deterministic: the study alone fixes it.
        let again = normalisation(&c, pair);
        assert_eq!(again.ideal, n.ideal);
        assert_eq!(again.nadir, n.nadir);
        // One step more breaks the limit.
        let arm = study_arm(&c).unwrap();
        let chain = Chain::new(&arm).unwrap();
        let r = build_reference(&c.study, &arm, 1).unwrap();
        assert!(delayed(&chain, &r, lag.steps + 1).0 * 1e3 > 2.0);
        // Without a tool-deviation limit, the baseline's ITAE.
        let mut free = c.clone();
        free.study.constraints.max_tool_deviation_mm = None;
        let n2 = normalisation(&free, pair);
        assert!(n2.lag.is_none());
        assert_eq!(n2.nadir[0], n2.baseline.objectives[0]);
        // The reference's inverse-dynamics effort scales with the episode.
        c.study.duration = 0.4;
        assert!(inverse_dynamics_effort(&c).unwrap() > e_id);
    }
}
