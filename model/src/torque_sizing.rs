//! Drive sizing (the library half of `cosim torques`): drive an arm along a reference
//! trajectory, take per-joint torque and speed statistics (the analogue of the paper's
//! Table 4) and pick the smallest adequate motor per joint from a list.
//!
//! - [`feedforward`]: RNEA torques along the reference ([`InverseDynamics`], accelerations by
//!   forward differences of the sampled velocities, the discretisation the plant integrates).
//! - [`PdGains`]: a light joint PD on the tracking error ([`PdGains::light`]) that stops
//!   the open-loop drift when those torques drive a plant (`cosim_plant::drive`).
//! - [`JointStats`]: peak and RMS torque, peak speed of each joint.
//! - [`Motor`], [`load_motors`], [`pick_motor`]: a motor list (CSV) and the choice.

use crate::dynamics::{DynamicsError, InverseDynamics};
use crate::model::ArmModel;
use crate::trajectory::Trajectory;
use std::path::Path;

/// Why driving the arm failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DriveError {
    /// Inverse dynamics rejected an input (wrong lengths).
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// The trajectory, torques, gains or plant disagree in size.
    #[error("drive: {what}: expected {expected}, got {got}")]
    BadLen {
        /// What is wrong.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// The plant's state became non-finite (the drive diverged).
    #[error("drive: the plant's state became non-finite at step {step}")]
    Diverged {
        /// Control step (0-based).
        step: usize,
    },
}

/// RNEA joint torques along `traj`, row-major `(steps + 1) × dof`, N·m.
///
/// Sample `k` uses `(q_k, qd_k, qdd_k)` with `qdd_k = (qd_{k+1} - qd_k) / dt` (the last sample
/// repeats the previous acceleration): a plant integrating velocities semi-implicitly from
/// these torques reproduces the sampled velocities to first order.
pub fn feedforward(id: &InverseDynamics, traj: &Trajectory) -> Result<Vec<f64>, DriveError> {
    let n = traj.dof;
    if id.dof() != n {
        return Err(DriveError::BadLen {
            what: "trajectory joints",
            expected: id.dof(),
            got: n,
        });
    }
    let samples = traj.steps() + 1;
    if traj.q.len() != samples * n || traj.qd.len() != samples * n {
        return Err(DriveError::BadLen {
            what: "trajectory velocity samples",
            expected: traj.q.len(),
            got: traj.qd.len(),
        });
    }
    let mut out = vec![0.0; samples * n];
    let mut qdd = vec![0.0; n];
    for k in 0..samples {
        if samples > 1 {
            let (a, b) = if k + 1 < samples {
                (k, k + 1)
            } else {
                (k - 1, k)
            };
            for ((v, hi), lo) in qdd.iter_mut().zip(traj.qd_at(b)).zip(traj.qd_at(a)) {
                *v = (hi - lo) / traj.dt;
            }
        }
        id.torques(
            traj.q_at(k),
            traj.qd_at(k),
            &qdd,
            &mut out[k * n..(k + 1) * n],
        )?;
    }
    Ok(out)
}

/// Joint-space PD gains on the tracking error, added to the feed-forward torques.
#[derive(Clone, Debug, PartialEq)]
pub struct PdGains {
    /// Stiffness per joint (N·m/rad).
    pub kp: Vec<f64>,
    /// Damping per joint (N·m·s/rad).
    pub kd: Vec<f64>,
}

impl PdGains {
    /// Light gains: per joint a critically damped loop of `omega` rad/s on the joint's own
    /// inertia `I_j`, the diagonal of the mass matrix (armature included) at `q`:
    /// `kp = I_j omega^2`, `kd = 2 I_j omega`. At `omega = 10` (the `cosim torques` default)
    /// this is far below the drive torques and stable at 1 ms (`dt kd / I = 0.02`).
    pub fn light(id: &InverseDynamics, q: &[f64], omega: f64) -> Result<Self, DriveError> {
        let n = id.dof();
        let m = id.mass_matrix(q)?;
        let diag: Vec<f64> = (0..n).map(|j| m[j * n + j]).collect();
        Ok(Self {
            kp: diag.iter().map(|i| i * omega * omega).collect(),
            kd: diag.iter().map(|i| 2.0 * i * omega).collect(),
        })
    }
}

/// Torque and speed figures of one joint over a run.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct JointStats {
    /// Largest |tau| (N·m).
    pub peak_torque: f64,
    /// Root mean square torque (N·m): what heats the motor.
    pub rms_torque: f64,
    /// Largest |qd| (rad/s).
    pub peak_speed: f64,
}

impl JointStats {
    /// Statistics of each joint from row-major torques and velocities (`dof` per row).
    /// The torque's last sample (not held over any step) is left out.
    pub fn of_run(tau: &[f64], qd: &[f64], dof: usize) -> Vec<JointStats> {
        let rows = tau.len() / dof.max(1);
        let held = rows.saturating_sub(1).max(1).min(rows);
        (0..dof)
            .map(|j| {
                let ts = (0..held).map(|k| tau[k * dof + j]);
                let peak_torque = ts.clone().fold(0.0f64, |m, t| m.max(t.abs()));
                let rms_torque = (ts.map(|t| t * t).sum::<f64>() / held.max(1) as f64).sqrt();
                let peak_speed =
                    (0..qd.len() / dof.max(1)).fold(0.0f64, |m, k| m.max(qd[k * dof + j].abs()));
                JointStats {
                    peak_torque,
                    rms_torque,
                    peak_speed,
                }
            })
            .collect()
    }

    /// The larger of each figure of `self` and `other`.
    pub fn max(&self, other: &JointStats) -> JointStats {
        JointStats {
            peak_torque: self.peak_torque.max(other.peak_torque),
            rms_torque: self.rms_torque.max(other.rms_torque),
            peak_speed: self.peak_speed.max(other.peak_speed),
        }
    }
}

/// A drive (motor with its gear head), as seen at the joint.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Motor {
    /// Name (catalogue designation).
    pub name: String,
    /// Continuous (rated) output torque (N·m).
    pub rated_torque_nm: f64,
    /// Peak (short-time) output torque (N·m).
    pub peak_torque_nm: f64,
    /// Maximum output speed (rpm).
    pub speed_rpm: f64,
}

impl Motor {
    /// Maximum output speed in rad/s.
    pub fn speed_rad_s(&self) -> f64 {
        self.speed_rpm * std::f64::consts::TAU / 60.0
    }

    /// Whether the motor covers `need` with the sizing factor `safety` (>= 1) on the
    /// torques and speed: rated >= safety RMS, peak >= safety peak, speed >= safety peak speed.
    pub fn covers(&self, need: &JointStats, safety: f64) -> bool {
        self.rated_torque_nm >= safety * need.rms_torque
            && self.peak_torque_nm >= safety * need.peak_torque
            && self.speed_rad_s() >= safety * need.peak_speed
    }
}

/// Why a motor list could not be read.
#[derive(Debug, thiserror::Error)]
pub enum MotorFileError {
    /// The file could not be opened or read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A record is malformed (wrong columns or a non-number).
    #[error(
        "{path}: {source} (expected the header name,rated_torque_nm,peak_torque_nm,speed_rpm)"
    )]
    Csv {
        /// The file.
        path: String,
        /// The CSV error (it names the line).
        source: csv::Error,
    },
    /// A value is out of range.
    #[error("{path}: motor `{name}`: {what}")]
    BadValue {
        /// The file.
        path: String,
        /// The motor.
        name: String,
        /// What is wrong.
        what: &'static str,
    },
    /// The file lists no motor.
    #[error("{path}: no motor listed")]
    Empty {
        /// The file.
        path: String,
    },
}

/// Reads a motor list: CSV with the header `name,rated_torque_nm,peak_torque_nm,speed_rpm`;
/// lines starting with `#` are comments. Torques must be positive with peak >= rated, speed
/// positive.
pub fn load_motors(path: &Path) -> Result<Vec<Motor>, MotorFileError> {
    let shown = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|source| MotorFileError::Io {
        path: shown.clone(),
        source,
    })?;
    parse_motors(file, &shown)
}

/// [`load_motors`] from any reader; `path` names the source in errors.
pub fn parse_motors<R: std::io::Read>(reader: R, path: &str) -> Result<Vec<Motor>, MotorFileError> {
    let mut rdr = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(reader);
    let mut motors = Vec::new();
    for rec in rdr.deserialize::<Motor>() {
        let m = rec.map_err(|source| MotorFileError::Csv {
            path: path.to_string(),
            source,
        })?;
        let bad = |what| MotorFileError::BadValue {
            path: path.to_string(),
            name: m.name.clone(),
            what,
        };
        if !(m.rated_torque_nm > 0.0 && m.rated_torque_nm.is_finite()) {
            return Err(bad("rated_torque_nm must be a positive number"));
        }
        if !(m.peak_torque_nm >= m.rated_torque_nm && m.peak_torque_nm.is_finite()) {
            return Err(bad("peak_torque_nm must be at least rated_torque_nm"));
        }
        if !(m.speed_rpm > 0.0 && m.speed_rpm.is_finite()) {
            return Err(bad("speed_rpm must be a positive number"));
        }
        motors.push(m);
    }
    if motors.is_empty() {
        return Err(MotorFileError::Empty {
            path: path.to_string(),
        });
    }
    Ok(motors)
}

/// The smallest motor of `motors` that covers `need` (see [`Motor::covers`]): least rated
/// torque, then least peak torque, then least speed; `None` if none is adequate.
pub fn pick_motor<'a>(motors: &'a [Motor], need: &JointStats, safety: f64) -> Option<&'a Motor> {
    motors
        .iter()
        .filter(|m| m.covers(need, safety))
        .min_by(|a, b| {
            a.rated_torque_nm
                .total_cmp(&b.rated_torque_nm)
                .then(a.peak_torque_nm.total_cmp(&b.peak_torque_nm))
                .then(a.speed_rpm.total_cmp(&b.speed_rpm))
        })
}

/// Torque and speed limits a model states, as [`JointStats`] per joint (the model's own
/// drive ratings: torque limit as both peak and RMS, speed limit as speed).
pub fn model_ratings(model: &ArmModel) -> Vec<JointStats> {
    model
        .joints
        .iter()
        .map(|j| JointStats {
            peak_torque: j.torque_limit,
            rms_torque: j.torque_limit,
            peak_speed: j.speed_limit,
        })
        .collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn motors() -> Vec<Motor> {
        let text = "# comment\nname,rated_torque_nm,peak_torque_nm,speed_rpm\nbig,10,30,30\nsmall,0.5,1.5,60\nmid,2,6,40\n";
        parse_motors(text.as_bytes(), "test.csv").unwrap()
    }

    #[test]
    fn picks_the_smallest_adequate_motor() {
        let m = motors();
        let need = JointStats {
            peak_torque: 1.0,
            rms_torque: 0.4,
            peak_speed: 1.0,
        };
        assert_eq!(pick_motor(&m, &need, 1.0).unwrap().name, "small");
        assert_eq!(pick_motor(&m, &need, 1.6).unwrap().name, "mid");
        let fast = JointStats {
            peak_speed: 5.0,
            ..need
        };
        assert_eq!(pick_motor(&m, &fast, 1.0).unwrap().name, "small");
        let strong = JointStats {
            peak_torque: 40.0,
            ..need
        };
        assert!(pick_motor(&m, &strong, 1.0).is_none());
    }

    #[test]
    fn rejects_bad_motor_lists() {
        assert!(matches!(
            parse_motors(
                "name,rated_torque_nm,peak_torque_nm,speed_rpm\n".as_bytes(),
                "x"
            ),
            Err(MotorFileError::Empty { .. })
        ));
        assert!(matches!(
            parse_motors(
                "name,rated_torque_nm,peak_torque_nm,speed_rpm\na,2,1,10\n".as_bytes(),
                "x"
            ),
            Err(MotorFileError::BadValue { .. })
        ));
        assert!(matches!(
            parse_motors(
                "name,rated_torque_nm,peak_torque_nm,speed_rpm\na,two,1,10\n".as_bytes(),
                "x"
            ),
            Err(MotorFileError::Csv { .. })
        ));
        assert!(matches!(
            parse_motors("name,torque\na,2\n".as_bytes(), "x"),
            Err(MotorFileError::Csv { .. })
        ));
    }

    #[test]
    fn stats_of_a_known_run() {
        // Two joints, three samples; the last torque row is not held.
        let tau = [1.0, -2.0, -3.0, 0.0, 100.0, 100.0];
        let qd = [0.5, 0.0, -1.5, 0.1, 0.0, 0.2];
        let s = JointStats::of_run(&tau, &qd, 2);
        assert_eq!(s[0].peak_torque, 3.0);
        assert!((s[0].rms_torque - 5.0f64.sqrt()).abs() < 1e-15);
        assert_eq!(s[1].peak_torque, 2.0);
        assert_eq!(s[0].peak_speed, 1.5);
        assert_eq!(s[1].peak_speed, 0.2);
    }
}
