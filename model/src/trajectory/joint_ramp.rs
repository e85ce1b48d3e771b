//! The joint-space reference of §3.1: each joint ramps from rest to its cruise speed,
//! then holds it.

use super::{ramp_profile, step_count, Trajectory, TrajectoryError};
use crate::kinematics::{Chain, Frame};
use crate::show;

/// The joint-space profile of §3.1.
#[derive(Clone, Debug, PartialEq)]
pub struct RampSpec {
    /// Start pose (rad).
    pub start: Vec<f64>,
    /// Cruise speed of each joint (rad/s, signed).
    pub cruise: Vec<f64>,
    /// Ramp time from rest (s).
    pub accel_time: f64,
    /// Duration (s).
    pub duration: f64,
}

impl RampSpec {
    /// The built-in ramp for `chain`: from mid-range, each joint towards its upper limit at
    /// the speed that alone moves the tool point at `tool_speed` (m/s; the paper's 180 mm/s),
    /// capped so it covers at most 80 % of the way to the limit in `duration` (s).
    /// Ramp 1 s (or half the duration, if that is shorter).
    pub fn paper_default(chain: &Chain, tool_speed: f64, duration: f64) -> Self {
        let start = chain.mid_range();
        let mut frames = [Frame::identity(); crate::kinematics::MAX_JOINTS];
        let n = chain.dof();
        let tool = chain.fk_all(&start, &mut frames[..n]);
        // 1 s ramp, shortened for short runs so the cruise covers half of the run at least.
        let accel_time = 1.0f64.min(0.5 * duration);
        let cruise = (0..n)
            .map(|i| {
                let z = frames[i].rot.column(2).into_owned();
                let r = tool.pos - frames[i].pos;
                let lever = (r - z * r.dot(&z)).norm();
                let by_speed = if lever > 1e-9 {
                    tool_speed / lever
                } else {
                    f64::INFINITY
                };
                let room = 0.8 * (chain.upper()[i] - start[i]) / (duration - 0.5 * accel_time);
                by_speed.min(room)
            })
            .collect();
        Self {
            start,
            cruise,
            accel_time,
            duration,
        }
    }
}

/// Samples `spec` every `dt` seconds.
pub fn ramp(spec: &RampSpec, dt: f64) -> Result<Trajectory, TrajectoryError> {
    let n = spec.start.len();
    if spec.cruise.len() != n || n == 0 {
        return Err(TrajectoryError::BadSpec(format!(
            "start has {n} joints, cruise {}",
            spec.cruise.len()
        )));
    }
    if !(dt > 0.0 && spec.duration > dt && spec.accel_time >= 0.0) {
        return Err(TrajectoryError::BadSpec(format!(
            "the ramp cannot be sampled: dt = {} s and the duration {} s must be > 0, the duration longer than dt",
            show(dt),
            show(spec.duration)
        )));
    }
    let steps = step_count(spec.duration, dt)?;
    let mut q = Vec::with_capacity((steps + 1) * n);
    let mut qd = Vec::with_capacity((steps + 1) * n);
    for k in 0..=steps {
        let t = k as f64 * dt;
        for i in 0..n {
            let (s, v) = ramp_profile(t, spec.cruise[i], spec.accel_time);
            q.push(spec.start[i] + s);
            qd.push(v);
        }
    }
    Ok(Trajectory { dt, dof: n, q, qd })
}
