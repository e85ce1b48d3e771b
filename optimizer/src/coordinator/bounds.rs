//! The search bounds of a study (`[study.bounds]`), and the rule that derives their
//! defaults from the plant.
//!
//! # The rule
//! Per joint `j`, with `tau_j` its torque limit, `I_j` its inertia about its own axis
//! (the diagonal of the mass matrix at the zero pose, armature included, from
//! `cosim_model::dynamics`) and `dt` the control period:
//! - `kp` in `[0, tau_j / E_REF]`: the largest proportional gain is the one at which an
//!   error of [`E_REF`] (0.02 rad, about 1 degree) already asks for the full drive torque;
//!   above it the drive is saturated for every error worth correcting;
//! - `kd` in `[0, min(2 I_j w_j, I_j / dt)]`, `w_j = sqrt(kp_hi / I_j)`: twice critical
//!   damping at the largest `kp` (damping ratio 1 is `2 I w`, so room for an
//!   over-damped loop), but at most half the stability limit of a derivative acting once
//!   per control period on an inertia, `dt kd / I < 2`;
//! - `ki` in `[0, kp_hi / T_I]`, `T_I` = [`T_I_MIN`] (0.1 s): no integral time shorter
//!   than 0.1 s, a hundred control periods at 1 kHz and slower than the position loop;
//! - the fuzzy PID's base gains `Kp0, Ki0, Kd0` of joint `j` take the same ranges;
//! - its scale factors (shared by every joint unless `study.fuzzy.shared_scales` is
//!   false, so the ranges cover the widest joint): `ke` in `[0, D / E_MIN]` (an error of
//!   [`E_MIN`], 1 mrad, may already fill the input universe `[-D, D]`, `D` = 3, Table 2),
//!   `kec` in `[0, D / (EC_MIN_FRACTION * the slowest speed limit)]` (1 % of a joint's top
//!   speed may fill it), `kup, kui, kud` in `[0, max_j gain_hi / D]` (the fuzzy increment
//!   `k_u dK` at the universe's edge may span the whole gain range);
//! - the membership domains `D` in `[0.5, 10]` (dimensionless; Table 6 has 2.86..10).
//!
//! Any of these may be set in the config instead: a `[lo, hi]` list per joint, or one
//! `[lo, hi]` for every joint. `cosim config` prints the effective values.
//!
//! # Travel
//! The bounds are the search space: they are the coordinator's business alone. The
//! values on the wire are the values the controller uses (the swarm proposes points
//! inside the bounds); the controller decodes them without clamping to any search bounds
//! of its own (see `cosim_controller::kind::layout_from_flags`), so coordinator and
//! controller cannot disagree, and `result.json` records the bounds in its config.

use cosim_model::dynamics::{InverseDynamics, RneaOptions};
use cosim_model::model::ArmModel;
use serde::{Deserialize, Serialize};

/// Error that asks for the full drive torque at the largest `kp` (rad).
pub const E_REF: f64 = 0.02;
/// Shortest integral time `kp / ki` (s).
pub const T_I_MIN: f64 = 0.1;
/// Error that may fill the fuzzy input universe at the largest `ke` (rad).
pub const E_MIN: f64 = 0.001;
/// Fraction of the slowest joint's speed limit that may fill the error-rate universe.
pub const EC_MIN_FRACTION: f64 = 0.01;
/// The default FIS's universe half-width `D` (Table 2).
pub const UNIVERSE: f64 = 3.0;

/// `[study.bounds]`: every field optional; absent fields are derived from the arm (see
/// the module docs). Per-joint fields take one `[lo, hi]` per joint or one for all.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BoundsConfig {
    /// PID `kp` and fuzzy `Kp0` per joint (N·m/rad). Default `[0, tau / 0.02]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kp: Option<Vec<[f64; 2]>>,
    /// PID `ki` and fuzzy `Ki0` per joint (N·m/(rad·s)). Default `[0, kp_hi / 0.1 s]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ki: Option<Vec<[f64; 2]>>,
    /// PID `kd` and fuzzy `Kd0` per joint (N·m·s/rad). Default
    /// `[0, min(2 I w, I / dt)]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kd: Option<Vec<[f64; 2]>>,
    /// Fuzzy scale factors `ke, kec, kup, kui, kud`. Default: see the module docs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scales: Option<[[f64; 2]; 5]>,
    /// Fuzzy membership domains `D`. Default `[0.5, 10]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub domain: Option<[f64; 2]>,
}

/// Bounds with every field present, gains one per joint.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyBounds {
    /// `[kp, ki, kd]` ranges per joint.
    pub gains: Vec<[[f64; 2]; 3]>,
    /// Scale-factor ranges.
    pub scales: [[f64; 2]; 5],
    /// Domain range.
    pub domain: [f64; 2],
}

/// The inertia of each joint about its own axis at the zero pose, armature included.
fn joint_inertias(arm: &ArmModel) -> Vec<f64> {
    let n = arm.dof();
    let diag = InverseDynamics::new(arm, RneaOptions::default())
        .ok()
        .and_then(|id| id.mass_matrix(&vec![0.0; n]).ok());
    (0..n)
        .map(|j| {
            let i = diag.as_ref().map_or(0.0, |m| m[j * n + j]);
            // An arm whose dynamics cannot be computed still gets finite bounds.
            if i.is_finite() && i > 0.0 {
                i
            } else {
                arm.joints[j].armature.max(1e-6)
            }
        })
        .collect()
}

/// `x` rounded to three significant digits (bounds people read and type).
fn three_digits(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return x;
    }
    let scale = 10f64.powi(2 - x.log10().floor() as i32);
    (x * scale).round() / scale
}

/// The derived bounds of `arm` at control period `dt` (the module docs' rule), each
/// upper bound rounded to three significant digits.
pub(crate) fn derived_bounds(arm: &ArmModel, dt: f64) -> StudyBounds {
    let inertia = joint_inertias(arm);
    let gains: Vec<[[f64; 2]; 3]> = arm
        .joints
        .iter()
        .zip(&inertia)
        .map(|(joint, &i)| {
            let kp = joint.torque_limit / E_REF;
            let w = (kp / i).sqrt();
            let kd = (2.0 * i * w).min(i / dt);
            let ki = kp / T_I_MIN;
            [[0.0, kp], [0.0, ki], [0.0, kd]].map(|[lo, hi]| [lo, three_digits(hi)])
        })
        .collect();
    let slowest = arm
        .joints
        .iter()
        .map(|j| j.speed_limit)
        .fold(f64::INFINITY, f64::min);
    let widest = |k: usize| gains.iter().map(|g| g[k][1]).fold(0.0, f64::max);
    let scales = [
        UNIVERSE / E_MIN,
        UNIVERSE / (EC_MIN_FRACTION * slowest),
        widest(0) / UNIVERSE,
        widest(1) / UNIVERSE,
        widest(2) / UNIVERSE,
    ]
    .map(|hi| [0.0, three_digits(hi)]);
    StudyBounds {
        gains,
        scales,
        domain: [0.5, 10.0],
    }
}

fn per_joint(v: &[[f64; 2]], dof: usize) -> Option<Vec<[f64; 2]>> {
    match v.len() {
        1 => Some(vec![v[0]; dof]),
        n if n == dof => Some(v.to_vec()),
        _ => None,
    }
}

impl BoundsConfig {
    /// The effective bounds for `arm` at `dt`: given fields as given, the rest derived.
    /// A per-joint list of the wrong length is an error naming the field.
    pub fn effective(&self, arm: &ArmModel, dt: f64) -> Result<StudyBounds, (String, String)> {
        let mut b = derived_bounds(arm, dt);
        let dof = arm.dof();
        for (k, (name, given)) in [("kp", &self.kp), ("ki", &self.ki), ("kd", &self.kd)]
            .into_iter()
            .enumerate()
        {
            if let Some(v) = given {
                let v = per_joint(v, dof).ok_or_else(|| {
                    (
                        format!("study.bounds.{name}"),
                        format!(
                            "needs one [lo, hi] for every joint or one per joint ({dof} for arm `{}`), got {}",
                            arm.name,
                            v.len()
                        ),
                    )
                })?;
                for (g, r) in b.gains.iter_mut().zip(v) {
                    g[k] = r;
                }
            }
        }
        if let Some(s) = self.scales {
            b.scales = s;
        }
        if let Some(d) = self.domain {
            b.domain = d;
        }
        Ok(b)
    }

    /// Every field filled with the effective value (what `cosim config` prints).
    pub fn resolved(&self, arm: &ArmModel, dt: f64) -> Result<Self, (String, String)> {
        let b = self.effective(arm, dt)?;
        let column = |k: usize| Some(b.gains.iter().map(|g| g[k]).collect());
        Ok(Self {
            kp: column(0),
            ki: column(1),
            kd: column(2),
            scales: Some(b.scales),
            domain: Some(b.domain),
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn derived_bounds_follow_the_rule() {
        let arm = ArmModel::paper_6dof();
        let b = derived_bounds(&arm, 0.001);
        assert_eq!(b.gains.len(), 6);
        for (g, j) in b.gains.iter().zip(&arm.joints) {
            assert_eq!(g[0], [0.0, j.torque_limit / E_REF]);
            assert_eq!(g[1], [0.0, three_digits(g[0][1] / T_I_MIN)]);
            assert!(g[2][1] > 0.0 && g[2][1].is_finite());
        }
        // The wrist (2 N·m) gets a tenth of the shoulder's (20 N·m) kp range.
        assert!((b.gains[0][0][1] / b.gains[5][0][1] - 10.0).abs() < 1e-12);
        // The derivative bound respects dt kd / I < 2 with a factor 2 of margin.
        let inertia = joint_inertias(&arm);
        for (g, i) in b.gains.iter().zip(&inertia) {
            assert!(0.001 * g[2][1] / i <= 1.005);
        }
    }

    #[test]
    fn given_fields_override_and_bad_lengths_are_named() {
        let arm = ArmModel::paper_6dof();
        let c = BoundsConfig {
            kp: Some(vec![[1.0, 2.0]]),
            ..Default::default()
        };
        let b = c.effective(&arm, 0.001).unwrap();
        assert!(b.gains.iter().all(|g| g[0] == [1.0, 2.0]));
        let bad = BoundsConfig {
            kd: Some(vec![[0.0, 1.0]; 2]),
            ..Default::default()
        };
        assert_eq!(bad.effective(&arm, 0.001).unwrap_err().0, "study.bounds.kd");
        let r = c.resolved(&arm, 0.001).unwrap();
        assert_eq!(r.resolved(&arm, 0.001).unwrap(), r);
    }
}
