//! Reference trajectories (§3.1): joint paths sampled at the control period.
//!
//! - [`cartesian_circle`]: the tool moves at a cruise speed (180 mm/s by default) round a
//!   circle at fixed orientation; each sample is solved by IK seeded with the previous
//!   one (continuity), and joint velocities are `J⁺ v` (v the tool's linear velocity).
//! - [`ramp`]: the joint-space profile of §3.1: each joint accelerates from rest to its
//!   cruise speed, then holds it.
//!
//! Both start from rest with a half-cosine speed ramp (`v(t) = v_c (1 - cos(π t / t_acc)) / 2`)
//! so accelerations stay finite.

mod circle;
#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod figures;
mod joint_ramp;
#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests;

pub use circle::{cartesian_circle, CircleSpec};
pub use joint_ramp::{ramp, RampSpec};

use crate::kinematics::{Chain, IkError};
use crate::show;
use std::f64::consts::PI;

/// A joint trajectory sampled every `dt` seconds.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// Sample period (s).
    pub dt: f64,
    /// Joints per sample.
    pub dof: usize,
    /// Joint angles (rad), row-major `(steps + 1) × dof`.
    pub q: Vec<f64>,
    /// Joint velocities (rad/s), same layout.
    pub qd: Vec<f64>,
}

/// Why a trajectory could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    /// A parameter is out of range.
    #[error("trajectory: {0}")]
    BadSpec(String),
    /// IK failed at a sample (the path leaves the workspace or the joint ranges).
    #[error("trajectory: IK failed at sample {step} (t = {t:.3} s): {source}")]
    Ik {
        /// Sample index.
        step: usize,
        /// Its time (s).
        t: f64,
        /// The IK error.
        source: IkError,
    },
    /// Consecutive samples jumped (IK switched branch).
    #[error("trajectory: joint {joint} jumps {jump:.3} rad between samples {step} and {next}", next = step + 1)]
    Jump {
        /// Sample index.
        step: usize,
        /// Joint (0-based).
        joint: usize,
        /// Jump (rad).
        jump: f64,
    },
}

impl Trajectory {
    /// Number of steps (samples - 1).
    pub fn steps(&self) -> usize {
        (self.q.len() / self.dof.max(1)).saturating_sub(1)
    }

    /// Joint angles of sample `k`.
    pub fn q_at(&self, k: usize) -> &[f64] {
        &self.q[k * self.dof..(k + 1) * self.dof]
    }

    /// Joint velocities of sample `k`.
    pub fn qd_at(&self, k: usize) -> &[f64] {
        &self.qd[k * self.dof..(k + 1) * self.dof]
    }

    /// Writes CSV with columns `t, q1..qn, qd1..qdn` (s, rad, rad/s).
    pub fn write_csv<W: std::io::Write>(&self, w: W) -> Result<(), csv::Error> {
        let mut out = csv::Writer::from_writer(w);
        let mut header = vec!["t".to_string()];
        header.extend((1..=self.dof).map(|i| format!("q{i}")));
        header.extend((1..=self.dof).map(|i| format!("qd{i}")));
        out.write_record(&header)?;
        for k in 0..=self.steps() {
            let mut row = vec![format!("{}", k as f64 * self.dt)];
            row.extend(self.q_at(k).iter().map(|v| v.to_string()));
            row.extend(self.qd_at(k).iter().map(|v| v.to_string()));
            out.write_record(&row)?;
        }
        out.flush()?;
        Ok(())
    }
}

/// Distance travelled and speed at `t` under a half-cosine ramp to `v` over `t_acc`.
fn ramp_profile(t: f64, v: f64, t_acc: f64) -> (f64, f64) {
    if t_acc <= 0.0 || t >= t_acc {
        (v * (t - 0.5 * t_acc.max(0.0)), v)
    } else {
        (
            v * (0.5 * t - t_acc / (2.0 * PI) * (PI * t / t_acc).sin()),
            0.5 * v * (1.0 - (PI * t / t_acc).cos()),
        )
    }
}

/// The most steps (samples - 1) a trajectory may have: 10^7, as many as a study's episode.
pub const MAX_STEPS: usize = 10_000_000;

/// The number of steps of `duration` sampled every `dt`, at most [`MAX_STEPS`] (checked
/// before anything is allocated).
fn step_count(duration: f64, dt: f64) -> Result<usize, TrajectoryError> {
    let steps = (duration / dt).round();
    if !(steps.is_finite() && steps >= 1.0 && steps <= MAX_STEPS as f64) {
        return Err(TrajectoryError::BadSpec(format!(
            "a duration of {} s sampled every {} s is {} steps; it must be 1 to {MAX_STEPS}: shorten the duration or lengthen the period",
            show(duration),
            show(dt),
            show(steps)
        )));
    }
    Ok(steps as usize)
}

/// The built-in reference paths (§3.1); also the `--kind` of `cosim trajectory` and
/// `cosim torques` (the `help` is what their `--help` says of each).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum BuiltinPath {
    /// The tool on [`CircleSpec::paper_default`] (6-joint arms).
    #[cfg_attr(
        feature = "clap",
        value(help = "The tool round a circle at 180 mm/s, fixed orientation, by IK")
    )]
    Cartesian,
    /// The joint-space ramp of [`RampSpec::paper_default`].
    #[cfg_attr(
        feature = "clap",
        value(help = "Every joint ramps to a cruise speed and holds it (§3.1)")
    )]
    Ramp,
}

/// A built-in path for `chain`, the tool moving at `tool_speed` (m/s) for `duration` (s),
/// sampled every `dt` (s).
pub fn builtin(
    chain: &Chain,
    path: BuiltinPath,
    tool_speed: f64,
    duration: f64,
    dt: f64,
) -> Result<Trajectory, TrajectoryError> {
    match path {
        BuiltinPath::Cartesian => {
            let Some(spec) = CircleSpec::for_chain(chain) else {
                return Err(TrajectoryError::BadSpec(
                    "no home pose of this arm has a reachable 100 mm circle round its tool point: give the circle's home pose in the study config (study.reference.home_deg), or use the ramp".into(),
                ));
            };
            let spec = CircleSpec {
                speed: tool_speed,
                duration,
                ..spec
            };
            cartesian_circle(chain, &spec, dt)
        }
        BuiltinPath::Ramp => ramp(&RampSpec::paper_default(chain, tool_speed, duration), dt),
    }
}
