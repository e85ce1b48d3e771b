//! [`Constraints`]: what a controller must meet to count (`[study.constraints]`), each
//! optional, each checked over the whole episode from the measures every lane reports
//! (`cosim_controller::objectives::Objective`).
//!
//! An evaluation's *violation* is the sum over the constraints set of the normalised
//! excess `max(0, (measured - limit) / limit)` (per joint for a per-joint limit): 0 means
//! it meets them all. The swarm compares evaluations by Deb's rules on it
//! (`cosim_swarm::dominance`): a feasible controller beats an infeasible one, two
//! infeasible ones compare by violation, two feasible ones by their objectives.
//!
//! Chosen, and why:
//! - `max_tool_deviation_mm`: the tool point's largest distance from the reference path,
//!   the quantity a user of the arm specifies;
//! - `max_joint_error_rad`: one value or one per joint, for a joint-space task;
//! - `max_torque_fraction`: the largest torque as a fraction of each joint's limit. The
//!   controller clips at the limit, so 1.0 is saturation; a limit below 1 keeps headroom
//!   (a controller that rides its limits is not one to ship);
//! - `max_torque_chatter`: the torque's total variation per second in torque limits
//!   (1/s), which a controller that bangs between its limits drives to hundreds; it
//!   is what wears gearboxes and excites the structure.
//!
//! Overshoot at the end of the move is not a separate constraint: the references are
//! paths followed to their end and then held, and the tool deviation and joint error are
//! checked at every sample up to the episode's end, the hold included, so an overshoot
//! past the final pose is a deviation like any other.

use cosim_controller::objectives::{Objective, ObjectiveValues};
use serde::{Deserialize, Serialize};

/// One limit for every joint, or one per joint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum JointLimits {
    /// The same limit for every joint.
    All(f64),
    /// One limit per joint, in joint order.
    PerJoint(Vec<f64>),
}

impl JointLimits {
    /// The limit of joint `j` (from 0); a per-joint list must have been checked to have
    /// one per joint.
    pub fn of(&self, j: usize) -> f64 {
        match self {
            Self::All(v) => *v,
            Self::PerJoint(v) => v.get(j).copied().unwrap_or(f64::INFINITY),
        }
    }

    fn values(&self) -> &[f64] {
        match self {
            Self::All(v) => std::slice::from_ref(v),
            Self::PerJoint(v) => v,
        }
    }
}

/// The constraints of a study (see the module docs). All `None`: none.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Constraints {
    /// Largest distance of the tool point from the reference path (mm).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_tool_deviation_mm: Option<f64>,
    /// Largest joint error (rad): one value, or one per joint.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_joint_error_rad: Option<JointLimits>,
    /// Largest torque as a fraction of its joint's limit (0 to 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_torque_fraction: Option<f64>,
    /// Largest torque chatter (1/s; see the `torque_chatter` measure).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_torque_chatter: Option<f64>,
}

/// One constraint's reading on one evaluation.
#[derive(Clone, Debug, PartialEq)]
pub struct Reading {
    /// The constraint's key in `[study.constraints]`.
    pub key: &'static str,
    /// The measure it limits.
    pub measure: Objective,
    /// The measured value (for a per-joint limit, that of the joint nearest to or furthest
    /// past its own limit, which [`Reading::limit`] gives).
    pub measured: f64,
    /// The limit (for a per-joint limit, the one of the joint that exceeds it most).
    pub limit: f64,
    /// The normalised excess, `max(0, (measured - limit) / limit)` (summed over joints for
    /// a per-joint limit).
    pub excess: f64,
}

impl Constraints {
    /// Whether no constraint is set.
    pub fn is_empty(&self) -> bool {
        self.max_tool_deviation_mm.is_none()
            && self.max_joint_error_rad.is_none()
            && self.max_torque_fraction.is_none()
            && self.max_torque_chatter.is_none()
    }

    /// Checks every limit against an arm of `dof` joints: positive and finite, a torque
    /// fraction at most 1 (the controller clips there), a per-joint list one per joint.
    /// The error is `(key, reason)`.
    pub fn check(&self, dof: usize) -> Result<(), (String, String)> {
        let key = |k: &str| format!("study.constraints.{k}");
        let positive = |k: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((key(k), format!("must be a positive number, got {v}")))
            }
        };
        if let Some(v) = self.max_tool_deviation_mm {
            positive("max_tool_deviation_mm", v)?;
        }
        if let Some(l) = &self.max_joint_error_rad {
            for &v in l.values() {
                positive("max_joint_error_rad", v)?;
            }
            if let JointLimits::PerJoint(v) = l {
                if v.len() != dof {
                    return Err((
                        key("max_joint_error_rad"),
                        format!(
                            "gives {} limits for an arm of {dof} joints: give one value for all \
                             joints or one per joint",
                            v.len()
                        ),
                    ));
                }
            }
        }
        if let Some(v) = self.max_torque_fraction {
            positive("max_torque_fraction", v)?;
            if v > 1.0 {
                return Err((
                    key("max_torque_fraction"),
                    format!(
                        "is {v}, but the controller clips every torque at its joint's limit \
                         (fraction 1): give a value in (0, 1]"
                    ),
                ));
            }
        }
        if let Some(v) = self.max_torque_chatter {
            positive("max_torque_chatter", v)?;
        }
        Ok(())
    }

    /// Every constraint set, read on one evaluation's `values` and per-joint largest
    /// errors `joint_maxima` (one per joint), in the order of the fields.
    pub fn readings(&self, values: &ObjectiveValues, joint_maxima: &[f64]) -> Vec<Reading> {
        let excess = |m: f64, l: f64| ((m - l) / l).max(0.0);
        let mut out = Vec::new();
        let mut scalar = |key, measure: Objective, limit: Option<f64>| {
            if let Some(limit) = limit {
                let measured = values[measure];
                out.push(Reading {
                    key,
                    measure,
                    measured,
                    limit,
                    excess: excess(measured, limit),
                });
            }
        };
        scalar(
            "max_tool_deviation_mm",
            Objective::MaxToolDeviation,
            self.max_tool_deviation_mm,
        );
        scalar(
            "max_torque_fraction",
            Objective::PeakTorqueFraction,
            self.max_torque_fraction,
        );
        scalar(
            "max_torque_chatter",
            Objective::TorqueChatter,
            self.max_torque_chatter,
        );
        if let Some(limits) = &self.max_joint_error_rad {
            let mut total = 0.0;
            // The joint closest to (or furthest past) its limit speaks for the constraint.
            let (mut worst, mut worst_ratio) = (0, f64::NEG_INFINITY);
            for (j, &m) in joint_maxima.iter().enumerate() {
                let l = limits.of(j);
                total += excess(m, l);
                if m / l > worst_ratio {
                    (worst, worst_ratio) = (j, m / l);
                }
            }
            out.insert(
                1.min(out.len()),
                Reading {
                    key: "max_joint_error_rad",
                    measure: Objective::MaxJointError,
                    measured: joint_maxima
                        .get(worst)
                        .copied()
                        .unwrap_or(values[Objective::MaxJointError]),
                    limit: limits.of(worst),
                    excess: total,
                },
            );
        }
        out
    }

    /// The violation of one evaluation: the sum of its readings' excesses (0: feasible).
    pub fn violation(&self, values: &ObjectiveValues, joint_maxima: &[f64]) -> f64 {
        if self.is_empty() {
            return 0.0;
        }
        self.readings(values, joint_maxima)
            .iter()
            .map(|r| r.excess)
            .sum()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use cosim_controller::objectives::COUNT;

    fn values(tool: f64, joint: f64, torque: f64, chatter: f64) -> ObjectiveValues {
        let mut v = ObjectiveValues([0.0; COUNT]);
        v.0[Objective::MaxToolDeviation.index()] = tool;
        v.0[Objective::MaxJointError.index()] = joint;
        v.0[Objective::PeakTorqueFraction.index()] = torque;
        v.0[Objective::TorqueChatter.index()] = chatter;
        v
    }

    #[test]
    fn the_violation_is_the_sum_of_normalised_excesses() {
        let c = Constraints {
            max_tool_deviation_mm: Some(5.0),
            max_joint_error_rad: Some(JointLimits::PerJoint(vec![0.1, 0.2])),
            max_torque_fraction: Some(0.9),
            max_torque_chatter: None,
        };
        c.check(2).unwrap();
        assert_eq!(c.violation(&values(4.0, 0.1, 0.5, 99.0), &[0.1, 0.1]), 0.0);
        // Tool 7.5 mm over 5: 0.5; joint 2 at 0.3 over 0.2: 0.5; torque 0.99 over 0.9: 0.1.
        let v = c.violation(&values(7.5, 0.3, 0.99, 0.0), &[0.05, 0.3]);
        assert!((v - 1.1).abs() < 1e-12, "{v}");
        let r = c.readings(&values(7.5, 0.3, 0.99, 0.0), &[0.05, 0.3]);
        let keys: Vec<&str> = r.iter().map(|r| r.key).collect();
        assert_eq!(
            keys,
            [
                "max_tool_deviation_mm",
                "max_joint_error_rad",
                "max_torque_fraction"
            ]
        );
        assert_eq!((r[1].measured, r[1].limit), (0.3, 0.2));
        assert_eq!(
            Constraints::default().violation(&values(1e9, 1e9, 1.0, 1e9), &[1e9]),
            0.0
        );
    }

    #[test]
    fn bad_limits_are_named() {
        let c = Constraints {
            max_joint_error_rad: Some(JointLimits::PerJoint(vec![0.1, 0.2])),
            ..Default::default()
        };
        let (key, why) = c.check(6).unwrap_err();
        assert_eq!(key, "study.constraints.max_joint_error_rad");
        assert!(why.contains("2 limits for an arm of 6 joints"), "{why}");
        let c = Constraints {
            max_torque_fraction: Some(1.5),
            ..Default::default()
        };
        assert!(c.check(1).unwrap_err().1.contains("(0, 1]"));
        let c = Constraints {
            max_tool_deviation_mm: Some(-1.0),
            ..Default::default()
        };
        assert!(c.check(1).unwrap_err().1.contains("positive"));
        let t: Constraints =
            toml::from_str("max_joint_error_rad = [0.1, 0.2]\nmax_tool_deviation_mm = 5").unwrap();
        assert_eq!(t.max_tool_deviation_mm, Some(5.0));
        let t: Constraints = toml::from_str("max_joint_error_rad = 0.1").unwrap();
        assert_eq!(t.max_joint_error_rad, Some(JointLimits::All(0.1)));
        assert!(toml::from_str::<Constraints>("max_tool_deviation = 5").is_err());
    }
}
