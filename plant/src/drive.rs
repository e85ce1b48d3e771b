//! Drives a plant lane along a reference trajectory with feed-forward torques
//! ([`cosim_model::torque_sizing::feedforward`]), optionally plus a light joint PD on the
//! tracking error ([`PdGains::light`]) that stops the open-loop drift; records what the
//! plant needed and how far it moved off the reference (the plant half of `cosim torques`).

use crate::Plant;
use cosim_model::torque_sizing::{DriveError, PdGains};
use cosim_model::trajectory::Trajectory;

/// What a drive along a reference recorded, row-major `(steps + 1) × dof` each.
#[derive(Clone, Debug, PartialEq)]
pub struct DriveRecord {
    /// Joint angles the plant reached (rad); sample 0 is the reference's start.
    pub q: Vec<f64>,
    /// Joint velocities of the plant (rad/s).
    pub qd: Vec<f64>,
    /// Torques applied to the plant (N·m): feed-forward plus feedback. Sample `k` is held
    /// from sample `k` to `k + 1`; the last is the torque that would come next.
    pub tau: Vec<f64>,
    /// Largest |q - q_ref| per joint over the run (rad).
    pub max_deviation: Vec<f64>,
}

/// Drives lane 0 of `arm` along `traj`: resets it to the reference's first sample, then at
/// every step applies `tau_ff[k]` plus, if `gains` is given, `kp (q_ref - q) + kd (qd_ref - qd)`.
///
/// The plant is set to one lane. Torques beyond the model's limits are clamped by the
/// plant, so the record holds what was asked.
pub fn drive(
    arm: &mut impl Plant,
    traj: &Trajectory,
    tau_ff: &[f64],
    gains: Option<&PdGains>,
) -> Result<DriveRecord, DriveError> {
    let n = traj.dof;
    if arm.dof() != n {
        return Err(DriveError::BadLen {
            what: "plant joints",
            expected: n,
            got: arm.dof(),
        });
    }
    let samples = traj.steps() + 1;
    if tau_ff.len() != samples * n {
        return Err(DriveError::BadLen {
            what: "feed-forward torques",
            expected: samples * n,
            got: tau_ff.len(),
        });
    }
    if let Some(g) = gains {
        if g.kp.len() != n || g.kd.len() != n {
            return Err(DriveError::BadLen {
                what: "PD gains",
                expected: n,
                got: g.kp.len().min(g.kd.len()),
            });
        }
    }
    // One lane is always accepted (1 <= MAX_LANES).
    let _ = arm.set_lanes(1);
    arm.reset_lane(0, traj.q_at(0), traj.qd_at(0));
    let mut rec = DriveRecord {
        q: vec![0.0; samples * n],
        qd: vec![0.0; samples * n],
        tau: vec![0.0; samples * n],
        max_deviation: vec![0.0; n],
    };
    let mut tau = vec![0.0; n];
    for k in 0..samples {
        let r = k * n..(k + 1) * n;
        arm.read_state(&mut rec.q[r.clone()], &mut rec.qd[r.clone()]);
        let (q, qd) = (&rec.q[r.clone()], &rec.qd[r.clone()]);
        if !q.iter().chain(qd).all(|v| v.is_finite()) {
            return Err(DriveError::Diverged { step: k });
        }
        let (q_ref, qd_ref) = (traj.q_at(k), traj.qd_at(k));
        for j in 0..n {
            rec.max_deviation[j] = rec.max_deviation[j].max((q[j] - q_ref[j]).abs());
            tau[j] = tau_ff[k * n + j];
            if let Some(g) = gains {
                tau[j] += g.kp[j] * (q_ref[j] - q[j]) + g.kd[j] * (qd_ref[j] - qd[j]);
            }
        }
        rec.tau[r].copy_from_slice(&tau);
        if k + 1 < samples {
            arm.step(&tau, traj.dt);
        }
    }
    Ok(rec)
}
