//! The Cartesian reference: the tool round a circle at fixed orientation, each sample
//! solved by IK seeded with the previous one, the joint rates `J⁺ v`; and the built-in
//! circle of an arm.

use super::{ramp_profile, step_count, Trajectory, TrajectoryError};
use crate::kinematics::{Chain, Frame, IkOptions, IkSolver};
use crate::show;
use nalgebra::{DVector, Matrix6xX, Vector3, Vector6};
use std::f64::consts::PI;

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

/// The tool path of `spec` converted to joint space at period `dt` (see the module doc).
pub fn cartesian_circle(
    chain: &Chain,
    spec: &CircleSpec,
    dt: f64,
) -> Result<Trajectory, TrajectoryError> {
    let n = chain.dof();
    check_circle(spec, n, dt)?;
    let (u, w) = plane_axes(spec.normal)?;
    let home = chain.fk_frame(&spec.home);
    let steps = step_count(spec.duration, dt)?;
    let ik = reference_ik(chain);
    let mut q = Vec::with_capacity((steps + 1) * n);
    let mut qd = Vec::with_capacity((steps + 1) * n);
    let mut prev = spec.home.clone();
    for k in 0..=steps {
        let t = k as f64 * dt;
        let (target, vel) = tool_at(spec, &home, &u, &w, t);
        let sol = ik
            .solve_frame(&target, &prev)
            .map_err(|source| TrajectoryError::Ik { step: k, t, source })?;
        if k > 0 {
            check_no_jump(k, &sol.q, &prev)?;
        }
        let rates = joint_rates(chain, &sol.q, &vel)?;
        q.extend_from_slice(&sol.q);
        qd.extend(rates.iter());
        prev = sol.q;
    }
    Ok(Trajectory { dt, dof: n, q, qd })
}

/// Refuses a circle that cannot be drawn: a home pose of the wrong length, or (all of
/// them named at once) a period, duration, radius, speed or acceleration time out of range.
fn check_circle(spec: &CircleSpec, n: usize, dt: f64) -> Result<(), TrajectoryError> {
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
    Ok(())
}

/// Two unit axes `(u, w)` of the circle's plane, `w = n × u`: `u` is the base x axis (or
/// y, if x is along the normal `n`) projected into the plane, where the path starts.
fn plane_axes(normal: [f64; 3]) -> Result<(Vector3<f64>, Vector3<f64>), TrajectoryError> {
    let normal = Vector3::from(normal);
    let Some(normal) = normal.try_normalize(1e-12) else {
        return Err(TrajectoryError::BadSpec("normal is zero".into()));
    };
    let u = [Vector3::x(), Vector3::y()]
        .iter()
        .map(|a| a - normal * a.dot(&normal))
        .find(|a| a.norm() > 1e-6)
        .map_or_else(Vector3::x, |a| a.normalize());
    let w = normal.cross(&u);
    Ok((u, w))
}

/// The IK solver of the reference: a step budget, not a clock, so that the reference does
/// not depend on the machine's load; the numeric solver, as the studies so far were
/// computed with (the closed form would move every reference in its last digits).
fn reference_ik(chain: &Chain) -> IkSolver {
    IkSolver::new(
        chain.clone(),
        IkOptions {
            closed_form: false,
            ..IkOptions::default()
        },
    )
}

/// The tool's target frame (`home`'s orientation, on the circle round `home`'s tool
/// point in the plane of `u` and `w`) and its linear velocity at time `t`.
fn tool_at(
    spec: &CircleSpec,
    home: &Frame,
    u: &Vector3<f64>,
    w: &Vector3<f64>,
    t: f64,
) -> (Frame, Vector3<f64>) {
    let (u, w) = (*u, *w);
    let centre = home.pos;
    let (s, v) = ramp_profile(t, spec.speed, spec.accel_time);
    let phi = s / spec.radius;
    let target = Frame {
        rot: home.rot,
        pos: centre + spec.radius * (u * phi.cos() + w * phi.sin()),
    };
    let vel = v * (-u * phi.sin() + w * phi.cos());
    (target, vel)
}

/// Refuses a joint that moved more than 0.2 rad from sample `k - 1` to sample `k` (IK
/// switched branch).
fn check_no_jump(k: usize, q: &[f64], prev: &[f64]) -> Result<(), TrajectoryError> {
    if let Some((joint, jump)) = q
        .iter()
        .zip(prev)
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
    Ok(())
}

/// The joint rates `J⁺ v` at `q` that move the tool point at `vel` without turning it.
fn joint_rates(
    chain: &Chain,
    q: &[f64],
    vel: &Vector3<f64>,
) -> Result<DVector<f64>, TrajectoryError> {
    let jac: Matrix6xX<f64> = chain.jacobian(q);
    let twist = Vector6::new(vel.x, vel.y, vel.z, 0.0, 0.0, 0.0);
    jac.pseudo_inverse(1e-9)
        .map(|p| p * twist)
        .map_err(|e| TrajectoryError::BadSpec(format!("Jacobian pseudo-inverse failed: {e}")))
}
