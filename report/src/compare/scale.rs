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
//! - **nadir**: the objectives of the study's baseline controller, evaluated once
//!   in-process ([`crate::replay::replay`]): the controller at the centre of the study's
//!   decision space (for the fuzzy PID, every scale, weight, vertex and base gain at the
//!   middle of its bounds; for the plain PID, the middle of its gain bounds). It is a
//!   deliberately ordinary controller, what one gets without tuning; a tuned front should
//!   lie inside the box it spans. Fallback, per objective, when the baseline fails, is
//!   not finite or is not above the ideal there: twice the ideal (`2 E_id` for effort), or 1
//!   for an ideal of 0. A short episode's baseline can spend less than `E_id` (it lags
//!   behind a reference that has barely started), which is when this applies. An infeasible baseline is still used (it is
//!   a scale, not a bar) and is flagged.

use crate::replay::replay;
use cosim_controller::objectives::Objective;
use cosim_model::dynamics::{InverseDynamics, RneaOptions};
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

/// The study's baseline controller (the centre of its decision space), evaluated once.
pub fn baseline(config: &RunConfig, objectives: [Objective; 2]) -> Baseline {
    let params: Vec<f64> = study_arm(config)
        .map(|arm| {
            study_bounds(config, &arm)
                .iter()
                .map(|b| 0.5 * (b.lo + b.hi))
                .collect()
        })
        .unwrap_or_default();
    let description = format!(
        "the {} controller at the centre of the study's bounds ({} parameters, each the middle of its range)",
        config.study.controller.name(),
        params.len()
    );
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
    let mut nadir = [0.0; 2];
    let mut nadir_source = [String::new(), String::new()];
    for k in 0..2 {
        let b = base.objectives[k];
        (nadir[k], nadir_source[k]) = if b.is_finite() && b > ideal[k] {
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
        // Deterministic: the study alone fixes it.
        let again = normalisation(&c, pair);
        assert_eq!(again.ideal, n.ideal);
        assert_eq!(again.nadir, n.nadir);
        // The reference's inverse-dynamics effort scales with the episode.
        c.study.duration = 0.4;
        assert!(inverse_dynamics_effort(&c).unwrap() > e_id);
    }
}
