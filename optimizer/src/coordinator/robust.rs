//! Robust tuning's figures: how a controller fares over a set of plant variants
//! ([`VariantSummary`]: every measure's min, median and max, and the share of variants on
//! which it meets the study's constraints), and the study that scores a controller on a
//! held-out set ([`held_out`]).

use super::config::RunConfig;
use super::study::PointOutcome;
use cosim_controller::objectives::{Objective, ObjectiveValues, COUNT};
use cosim_swarm::problem::EvalStatus;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The least, the median and the largest of a measure over variants.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Range3 {
    /// The least.
    pub min: f64,
    /// The median (the mean of the middle two for an even count).
    pub median: f64,
    /// The largest.
    pub max: f64,
}

impl Range3 {
    /// The range of `values` (NaN everywhere if there are none).
    pub fn of(values: &[f64]) -> Self {
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        if n == 0 {
            return Self {
                min: f64::NAN,
                median: f64::NAN,
                max: f64::NAN,
            };
        }
        let median = if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        };
        Self {
            min: v[0],
            median,
            max: v[n - 1],
        }
    }
}

/// How one controller fared on a set of plant variants.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VariantSummary {
    /// The seed the variants were drawn from.
    pub seed: u64,
    /// Number of variants.
    pub count: usize,
    /// Every measure over the variants, by its name in result files.
    pub measures: BTreeMap<String, Range3>,
    /// The constraint violation over the variants (0: met).
    pub violation: Range3,
    /// The share of variants on which the controller meets every constraint and ran to
    /// the end (1 without constraints, if none diverged).
    pub feasible_share: f64,
    /// Variants on which the episode diverged or failed.
    pub diverged: usize,
}

impl VariantSummary {
    /// The summary of one controller's `outcomes`, one per variant drawn from `seed`.
    pub fn of(seed: u64, outcomes: &[PointOutcome]) -> Self {
        let measures = Objective::ALL
            .iter()
            .map(|&o| {
                let values: Vec<f64> = outcomes.iter().map(|p| p.objectives[o]).collect();
                (
                    Objective::NAMES[o as usize].to_string(),
                    Range3::of(&values),
                )
            })
            .collect();
        let ok = |p: &&PointOutcome| p.status == EvalStatus::Ok;
        let feasible = outcomes
            .iter()
            .filter(ok)
            .filter(|p| p.violation <= 0.0)
            .count();
        let violations: Vec<f64> = outcomes.iter().map(|p| p.violation).collect();
        Self {
            seed,
            count: outcomes.len(),
            measures,
            violation: Range3::of(&violations),
            feasible_share: feasible as f64 / outcomes.len().max(1) as f64,
            diverged: outcomes.iter().filter(|p| !ok(p)).count(),
        }
    }

    /// The range of the measure `o`.
    pub fn measure(&self, o: Objective) -> Option<Range3> {
        self.measures.get(Objective::NAMES[o as usize]).copied()
    }
}

/// The study of `config` with its variants replaced by `count` drawn from `seed` (the
/// same perturbations; `count` 0 keeps the study's count, or 100 if it has none): the
/// study that scores a controller on variants it was not tuned on.
pub fn held_out(config: &RunConfig, seed: u64, count: usize) -> RunConfig {
    let mut c = config.clone();
    let r = &mut c.study.robust;
    r.seed = seed;
    r.variants = match (count, r.variants) {
        (0, 0) => DEFAULT_HELD_OUT,
        (0, k) => k,
        (n, _) => n,
    };
    c
}

/// One point's outcome from its outcomes on the study's variants (`lanes`, one each):
/// each measure aggregated (`study.robust.aggregate`), the violation the worst variant's
/// (so that a point is feasible only if it meets the constraints on every variant), the
/// status the worst (a failed variant fails the point, a diverged one has it diverge).
pub fn aggregate(config: &RunConfig, lanes: &[PointOutcome]) -> PointOutcome {
    let how = config.study.robust.aggregate;
    let mut objectives = ObjectiveValues([0.0; COUNT]);
    for (i, slot) in objectives.0.iter_mut().enumerate() {
        let values: Vec<f64> = lanes.iter().map(|p| p.objectives.0[i]).collect();
        *slot = how.of(&values);
    }
    let violation = lanes.iter().map(|p| p.violation).fold(0.0, f64::max);
    let worst = |s: EvalStatus| lanes.iter().find(|p| p.status == s);
    let (status, reason) = match worst(EvalStatus::Failed).or_else(|| worst(EvalStatus::Diverged)) {
        Some(p) => (p.status, p.reason.clone()),
        None => (EvalStatus::Ok, None),
    };
    PointOutcome {
        objectives,
        status,
        reason,
        violation,
    }
}

/// How many held-out variants [`held_out`] draws when neither the caller nor the study
/// says.
pub const DEFAULT_HELD_OUT: usize = 100;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_have_the_middle_value_or_the_mean_of_the_middle_two() {
        let r = Range3::of(&[3.0, 1.0, 2.0]);
        assert_eq!((r.min, r.median, r.max), (1.0, 2.0, 3.0));
        assert_eq!(Range3::of(&[4.0, 1.0, 2.0, 3.0]).median, 2.5);
        assert!(Range3::of(&[]).median.is_nan());
    }
}
