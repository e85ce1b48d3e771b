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

use crate::kinematics::{Chain, Frame, IkError, IkOptions, IkSolver};
use crate::show;
use nalgebra::{Matrix6xX, Vector3, Vector6};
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

/// A circle for the tool at fixed orientation.
#[derive(Clone, Debug, PartialEq)]
pub struct CircleSpec {
    /// The joint pose the circle is built round: its tool point is the centre, its tool
    /// orientation is held, and IK starts from it.
    pub home: Vec<f64>,
    /// Radius (m).
    pub radius: f64,
    /// Unit normal of the circle's plane (base frame); the path starts at
    /// `centre + radius · u` with `u` the base x (or y) axis projected into the plane.
    pub normal: [f64; 3],
    /// Cruise speed of the tool point (m/s).
    pub speed: f64,
    /// Ramp time from rest to the cruise speed (s).
    pub accel_time: f64,
    /// Duration (s).
    pub duration: f64,
}

impl CircleSpec {
    /// The built-in path for the paper arm (§3.1): home `q = (0, -45, 30, 0, -60, 0)` deg
    /// (elbow bent, wrist away from its `q5 = 0` singularity; tool point at
    /// (541.4, 0, -122.1) mm, tool z pointing out along +x0 and 15° down), a horizontal
    /// circle of radius 100 mm round that point, 180 mm/s after a 0.5 s ramp, 10 s
    /// (1.755 m of path, 2.8 turns).
    pub fn paper_default() -> Self {
        let d = PI / 180.0;
        Self {
            home: vec![0.0, -45.0 * d, 30.0 * d, 0.0, -60.0 * d, 0.0],
            radius: 0.1,
            normal: [0.0, 0.0, 1.0],
            speed: 0.18,
            accel_time: 0.5,
            duration: 10.0,
        }
    }
}

impl CircleSpec {
    /// The built-in circle for `chain`: the paper's ([`CircleSpec::paper_default`]) on
    /// the paper's arm; on any other arm, one derived from the model: a horizontal circle
    /// (radius 100 mm, or a fifth of the reach on a small arm) round the tool point of the
    /// home pose that keeps the joints furthest from their limits and the arm furthest
    /// from singular along the whole circle, among 512 seeded candidate poses (each
    /// checked by IK at 32 points of the circle, seeded point to point as the path is).
    /// `None` if no candidate's circle is reachable.
    pub fn for_chain(chain: &Chain) -> Option<Self> {
        let paper = Chain::new(&crate::model::ArmModel::paper_6dof()).ok();
        if paper.as_ref() == Some(chain) {
            return Some(Self::paper_default());
        }
        let n = chain.dof();
        let radius = 0.1f64.min(0.2 * chain.reach());
        let ik = IkSolver::new(chain.clone(), IkOptions::default());
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(0x00C1_2C1E);
        let (lo, hi) = (chain.lower(), chain.upper());
        let mut best: Option<(f64, Vec<f64>)> = None;
        for _ in 0..512 {
            let home: Vec<f64> = (0..n)
                .map(|i| {
                    let span = hi[i] - lo[i];
                    rand::Rng::random_range(&mut rng, lo[i] + 0.15 * span..=hi[i] - 0.15 * span)
                })
                .collect();
            let f = chain.fk_frame(&home);
            let mut prev = home.clone();
            let mut score = f64::INFINITY;
            for k in 0..=32 {
                let phi = std::f64::consts::TAU * k as f64 / 32.0;
                let target = Frame {
                    rot: f.rot,
                    pos: f.pos + radius * Vector3::new(phi.cos(), phi.sin(), 0.0),
                };
                let Ok(sol) = ik.solve_frame(&target, &prev) else {
                    score = -1.0;
                    break;
                };
                let jump = sol
                    .q
                    .iter()
                    .zip(&prev)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                if k > 0 && jump > 0.5 {
                    score = -1.0;
                    break;
                }
                let margin = (0..n)
                    .map(|i| (sol.q[i] - lo[i]).min(hi[i] - sol.q[i]) / (hi[i] - lo[i]))
                    .fold(f64::INFINITY, f64::min);
                let sigma = chain
                    .jacobian(&sol.q)
                    .singular_values()
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, f64::min);
                score = score.min(margin * sigma);
                prev = sol.q;
            }
            if score > 0.0 && best.as_ref().is_none_or(|(b, _)| score > *b) {
                best = Some((score, home));
            }
        }
        let (_, home) = best?;
        Some(Self {
            home,
            radius,
            ..Self::paper_default()
        })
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

/// The tool path of `spec` converted to joint space at period `dt` (see the module doc).
pub fn cartesian_circle(
    chain: &Chain,
    spec: &CircleSpec,
    dt: f64,
) -> Result<Trajectory, TrajectoryError> {
    let n = chain.dof();
    if spec.home.len() != n {
        return Err(TrajectoryError::BadSpec(format!(
            "home has {} joints, the chain {n}",
            spec.home.len()
        )));
    }
    let mut wrong = Vec::new();
    if !(dt > 0.0 && dt.is_finite()) {
        wrong.push(format!("the period dt = {} s must be > 0", show(dt)));
    }
    if spec.duration.is_nan() || spec.duration <= dt {
        wrong.push(format!(
            "the duration {} s must be longer than dt",
            show(spec.duration)
        ));
    }
    if !(spec.radius > 0.0 && spec.radius.is_finite()) {
        wrong.push(format!(
            "the radius {} m must be > 0 (the built-in circle's is a fifth of the arm's reach, at most 100 mm: an arm whose tool point does not move has none; use the ramp)",
            show(spec.radius)
        ));
    }
    if !(spec.speed > 0.0 && spec.speed.is_finite()) {
        wrong.push(format!(
            "the tool speed {} m/s must be > 0",
            show(spec.speed)
        ));
    }
    if spec.accel_time.is_nan() || spec.accel_time < 0.0 {
        wrong.push(format!(
            "the acceleration time {} s must be >= 0",
            show(spec.accel_time)
        ));
    }
    if !wrong.is_empty() {
        return Err(TrajectoryError::BadSpec(format!(
            "the circle cannot be drawn: {}",
            wrong.join("; ")
        )));
    }
    let normal = Vector3::from(spec.normal);
    let Some(normal) = normal.try_normalize(1e-12) else {
        return Err(TrajectoryError::BadSpec("normal is zero".into()));
    };
    let u = [Vector3::x(), Vector3::y()]
        .iter()
        .map(|a| a - normal * a.dot(&normal))
        .find(|a| a.norm() > 1e-6)
        .map_or_else(Vector3::x, |a| a.normalize());
    let w = normal.cross(&u);
    let home = chain.fk_frame(&spec.home);
    let centre = home.pos;
    let steps = step_count(spec.duration, dt)?;
    // A step budget, not a clock: the reference must not depend on the machine's load.
    // The numeric solver, as the studies so far were computed with (the closed form
    // would move every reference in its last digits).
    let ik = IkSolver::new(
        chain.clone(),
        IkOptions {
            closed_form: false,
            ..IkOptions::default()
        },
    );
    let mut q = Vec::with_capacity((steps + 1) * n);
    let mut qd = Vec::with_capacity((steps + 1) * n);
    let mut prev = spec.home.clone();
    for k in 0..=steps {
        let t = k as f64 * dt;
        let (s, v) = ramp_profile(t, spec.speed, spec.accel_time);
        let phi = s / spec.radius;
        let target = Frame {
            rot: home.rot,
            pos: centre + spec.radius * (u * phi.cos() + w * phi.sin()),
        };
        let vel = v * (-u * phi.sin() + w * phi.cos());
        let sol = ik
            .solve_frame(&target, &prev)
            .map_err(|source| TrajectoryError::Ik { step: k, t, source })?;
        if k > 0 {
            if let Some((joint, jump)) = sol
                .q
                .iter()
                .zip(&prev)
                .map(|(a, b)| (a - b).abs())
                .enumerate()
                .find(|(_, j)| *j > 0.2)
            {
                return Err(TrajectoryError::Jump {
                    step: k - 1,
                    joint,
                    jump,
                });
            }
        }
        let jac: Matrix6xX<f64> = chain.jacobian(&sol.q);
        let twist = Vector6::new(vel.x, vel.y, vel.z, 0.0, 0.0, 0.0);
        let rates = jac.pseudo_inverse(1e-9).map(|p| p * twist).map_err(|e| {
            TrajectoryError::BadSpec(format!("Jacobian pseudo-inverse failed: {e}"))
        })?;
        q.extend_from_slice(&sol.q);
        qd.extend(rates.iter());
        prev = sol.q;
    }
    Ok(Trajectory { dt, dof: n, q, qd })
}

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

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::dynamics::{InverseDynamics, RneaOptions};
    use crate::model::ArmModel;

    /// Peak |τ| per joint along `traj` (accelerations by central differences of qd).
    fn peak_torques(model: &ArmModel, traj: &Trajectory) -> Vec<f64> {
        let id = InverseDynamics::new(model, RneaOptions::default()).unwrap();
        let n = traj.dof;
        let mut peak = vec![0.0f64; n];
        let mut tau = vec![0.0; n];
        for k in 1..traj.steps() {
            let qdd: Vec<f64> = (0..n)
                .map(|i| (traj.qd_at(k + 1)[i] - traj.qd_at(k - 1)[i]) / (2.0 * traj.dt))
                .collect();
            id.torques(traj.q_at(k), traj.qd_at(k), &qdd, &mut tau)
                .unwrap();
            for i in 0..n {
                peak[i] = peak[i].max(tau[i].abs());
            }
        }
        peak
    }

    #[test]
    fn circle_tracks_180_mm_per_s_within_limits_and_torque_margins() {
        let model = ArmModel::paper_6dof();
        let chain = Chain::new(&model).unwrap();
        let traj = cartesian_circle(&chain, &CircleSpec::paper_default(), 0.01).unwrap();
        assert_eq!(traj.steps(), 1000);
        for k in 0..=traj.steps() {
            assert!(chain.within_limits(traj.q_at(k)));
        }
        // Tool speed from J qd at cruise.
        let k = 600;
        let v = chain.jacobian(traj.q_at(k)) * nalgebra::DVector::from_column_slice(traj.qd_at(k));
        assert!(
            (v.rows(0, 3).norm() - 0.18).abs() < 1e-6 && v.rows(3, 3).norm() < 1e-6,
            "{v}"
        );
        // qd agrees with finite differences of q.
        let fd: Vec<f64> = (0..6)
            .map(|i| (traj.q_at(k + 1)[i] - traj.q_at(k - 1)[i]) / 0.02)
            .collect();
        assert!(
            fd.iter()
                .zip(traj.qd_at(k))
                .all(|(a, b)| (a - b).abs() < 1e-3),
            "{fd:?} vs {:?}",
            traj.qd_at(k)
        );
        let peak = peak_torques(&model, &traj);
        for (i, j) in model.joints.iter().enumerate() {
            assert!(
                peak[i] * 2.0 <= j.torque_limit,
                "joint {i}: peak {} vs limit {}",
                peak[i],
                j.torque_limit
            );
            let top = (0..=traj.steps())
                .map(|k| traj.qd_at(k)[i].abs())
                .fold(0.0, f64::max);
            assert!(top < j.speed_limit, "joint {i} speed {top}");
        }
    }

    #[test]
    fn ramp_accelerates_then_holds_within_limits() {
        let model = ArmModel::paper_6dof();
        let chain = Chain::new(&model).unwrap();
        let spec = RampSpec::paper_default(&chain, 0.18, 10.0);
        let traj = ramp(&spec, 0.001).unwrap();
        assert_eq!(traj.steps(), 10_000);
        assert!(traj.qd_at(0).iter().all(|v| *v == 0.0));
        assert_eq!(traj.qd_at(5000), spec.cruise.as_slice());
        for k in [0, traj.steps()] {
            assert!(chain.within_limits(traj.q_at(k)));
        }
        let peak = peak_torques(&model, &traj);
        for (i, j) in model.joints.iter().enumerate() {
            assert!(
                peak[i] * 2.0 <= j.torque_limit,
                "joint {i}: peak {} vs limit {}",
                peak[i],
                j.torque_limit
            );
        }
        let mut buf = Vec::new();
        traj.write_csv(&mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        assert!(text.starts_with("t,q1,q2,q3,q4,q5,q6,qd1,"));
        assert_eq!(text.lines().count(), 10_002);
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod figures {
    use super::*;
    use crate::model::ArmModel;

    #[test]
    #[ignore = "prints the figures ROBOTICS.md quotes"]
    fn print_figures() {
        let model = ArmModel::paper_6dof();
        let chain = Chain::new(&model).unwrap();
        let spec = CircleSpec::paper_default();
        let home = chain.fk_frame(&spec.home);
        println!("home tool pos {:?}\nrot {}", home.pos, home.rot);
        for j in &model.joints {
            println!(
                "{}: m {:.4} com {:?} I {:?} Izz_o {:.6e} arm {}",
                j.name,
                j.link.mass,
                j.link.com,
                j.link.inertia,
                j.link.izz_about_origin(),
                j.armature
            );
        }
        let id =
            crate::dynamics::InverseDynamics::new(&model, crate::dynamics::RneaOptions::default())
                .unwrap();
        for (name, traj) in [
            ("circle", cartesian_circle(&chain, &spec, 0.001).unwrap()),
            (
                "ramp",
                ramp(&RampSpec::paper_default(&chain, 0.18, 10.0), 0.001).unwrap(),
            ),
        ] {
            let n = 6;
            let mut peak = vec![0.0f64; n];
            let mut vmax = vec![0.0f64; n];
            let mut mmin = vec![f64::INFINITY; n];
            let mut tau = vec![0.0; n];
            for k in 1..traj.steps() {
                let qdd: Vec<f64> = (0..n)
                    .map(|i| (traj.qd_at(k + 1)[i] - traj.qd_at(k - 1)[i]) / (2.0 * traj.dt))
                    .collect();
                id.torques(traj.q_at(k), traj.qd_at(k), &qdd, &mut tau)
                    .unwrap();
                let m = id.mass_matrix(traj.q_at(k)).unwrap();
                for i in 0..n {
                    peak[i] = peak[i].max(tau[i].abs());
                    vmax[i] = vmax[i].max(traj.qd_at(k)[i].abs());
                    mmin[i] = mmin[i].min(m[i * n + i]);
                }
            }
            println!("{name}: peak tau {peak:.3?}\n  peak qd {vmax:.3?}\n  min M_ii {mmin:.4?}");
            if name == "ramp" {
                println!(
                    "  cruise {:?}",
                    RampSpec::paper_default(&chain, 0.18, 10.0).cruise
                );
            }
        }
    }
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
