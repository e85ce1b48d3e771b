//! A reduced-coordinate rigid-body plant for any serial arm ([`RigidArm`]): the joint
//! angles and rates are the state, forward dynamics is solved exactly at every stage of a
//! fourth-order Runge-Kutta step, and nothing else (no constraint solver, no maximal
//! coordinates) sits between the torques and the motion.
//!
//! **Model**, the same as [`crate::RapierArm`]'s: revolute joints placed by the
//! [`ArmModel`] (D-H rows or any rigid transform), each link's mass, centre of mass and
//! inertia, viscous joint damping `−d q̇` and armature (reflected rotor inertia, added to
//! the mass matrix's diagonal), joint torques clamped to each joint's `torque_limit`, no
//! gravity by default ([`RigidOptions::gravity`] sets one), no collisions.
//!
//! **Forward dynamics**: `q̈ = M(q)⁻¹ (τ − h(q, q̇))`, with the bias `h` (Coriolis,
//! centrifugal, gravity, damping) from the project's recursive Newton-Euler pass at
//! `q̈ = 0`, the mass matrix from the composite-rigid-body algorithm in the same frames
//! (its recursion reuses the rotations of the Newton-Euler pass), and a Cholesky solve.
//! Why not the articulated-body algorithm: for the 6 joints of the paper's arm the
//! operation counts are alike (Featherstone's tables give ABA about 2 500 flops against
//! 2 000 for RNEA + CRBA + Cholesky at n = 6), the project's RNEA is already tested against
//! closed forms and rapier, and `M` is needed anyway for the joint-limit impulses below.
//!
//! **Time**: the torque of a control period is held over the whole period (zero-order
//! hold) and integrated by classical RK4 in [`RigidOptions::substeps`] equal substeps.
//!
//! **Joint limits** (the continuous-time model rapier's converges to): a joint limit is a
//! perfectly inelastic one-sided stop. rapier's multibody solves a limit as a velocity
//! constraint that becomes active once the joint is past its range and, with its default
//! joint softness (1 MHz, critically damped), returns the joint to the limit over the next
//! step with an impulse that only pushes inwards: the joint overshoots by at most one step
//! of motion and does not bounce. Here, after each substep, every joint past its range is
//! put back on the limit, and if it still moves outwards an impulse through the mass
//! matrix (`Δq̇ = M⁻¹ Σ eᵢ λᵢ`, so the other joints feel the stop as they would) brings
//! its rate to zero; several joints at their limits at once share a small projected
//! Gauss-Seidel solve of the impulses (exact for one). Joints never leave their ranges.
//! Both schemes tend to the same inelastic stop as the step shrinks; they differ by
//! O(dt) at a limit hit, which is where the engines disagree most.
//!
//! **Lanes** are stored lane-major and contiguous (`q` and `q̇` of lane `l` at
//! `l·dof..(l+1)·dof`, what [`Plant::read_state`] writes), each lane integrated on its own
//! with the same scalar code: a lane's motion depends only on its own inputs, bit for bit,
//! whatever the lane count.
//!
//! **Bad input**: a lane given a non-finite torque is flagged, as with rapier: it stops
//! moving and reads NaN until it is reset. A lane whose state becomes non-finite (or whose
//! mass matrix cannot be factored) is flagged the same way.

mod kernel;
#[cfg(test)]
mod tests;

use crate::model::{ArmModel, ModelError};
use crate::plant::Plant;
use cosim_bus::{check_lane_count, PlantStatus};
use kernel::{Kernel, Work};

use crate::kinematics::MAX_JOINTS;

/// Options of a [`RigidArm`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[must_use]
pub struct RigidOptions {
    /// RK4 steps per control period. Default 1.
    pub substeps: u32,
    /// Enforce the model's joint ranges as limits. Default true.
    pub joint_limits: bool,
    /// Gravitational acceleration in the base frame (m/s²). Default none, as the rapier
    /// plant (`[0, 0, -9.81]` is Earth's with z up).
    pub gravity: [f64; 3],
}

impl Default for RigidOptions {
    fn default() -> Self {
        Self {
            substeps: 1,
            joint_limits: true,
            gravity: [0.0; 3],
        }
    }
}

/// Projected Gauss-Seidel sweeps over the joints at their limits (exact for one joint).
const LIMIT_SWEEPS: usize = 16;

/// A reduced-coordinate rigid-body plant of an [`ArmModel`]; see the module docs.
#[derive(Clone)]
pub struct RigidArm {
    model: ArmModel,
    options: RigidOptions,
    kernel: Kernel,
    /// Joint positions and rates, lane-major.
    q: Vec<f64>,
    qd: Vec<f64>,
    /// Lanes flagged by a non-finite torque or state: they read NaN until reset.
    poisoned: Vec<bool>,
    torque_limits: Vec<f64>,
    ranges: Vec<[f64; 2]>,
    /// Each joint's angle offset (see the kernel).
    offsets: Vec<f64>,
    work: Box<Work>,
    stages: Box<Stages>,
    /// [`rk4`] compiled for the model's number of joints (unrolled), or for any.
    rk4: Rk4Fn,
}

/// The signature of [`rk4`].
type Rk4Fn =
    fn(&Kernel, &mut Work, &mut Stages, &[f64], &mut [f64], &mut [f64], &[f64], f64) -> bool;

/// [`rk4`] for `dof` joints: compiled for that number up to 8 (loops unrolled, no bounds
/// checks), for any number beyond.
fn rk4_for(dof: usize) -> Rk4Fn {
    match dof {
        1 => rk4::<1>,
        2 => rk4::<2>,
        3 => rk4::<3>,
        4 => rk4::<4>,
        5 => rk4::<5>,
        6 => rk4::<6>,
        7 => rk4::<7>,
        8 => rk4::<8>,
        _ => rk4::<0>,
    }
}

impl std::fmt::Debug for RigidArm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RigidArm")
            .field("model", &self.model.name)
            .field("lanes", &self.poisoned.len())
            .field("options", &self.options)
            .finish()
    }
}

impl RigidArm {
    /// A plant of `model` with one lane at rest at `q = 0`; fails if the model is invalid
    /// for a simulation, or the options are (zero substeps, a non-finite gravity).
    pub fn new(model: ArmModel, options: RigidOptions) -> Result<Self, ModelError> {
        model.validate()?;
        if options.substeps == 0 || !options.gravity.iter().all(|g| g.is_finite()) {
            return Err(ModelError::BadShape {
                model: model.name.clone(),
                what: format!(
                    "the rigid-body plant needs substeps >= 1 and a finite gravity (got {} and {:?})",
                    options.substeps, options.gravity
                ),
            });
        }
        let kernel = Kernel::new(&model, options.gravity);
        let dof = model.dof();
        let offsets = kernel.offsets().collect();
        Ok(Self {
            torque_limits: model.joints.iter().map(|j| j.torque_limit).collect(),
            ranges: model.joints.iter().map(|j| j.range).collect(),
            model,
            options,
            kernel,
            q: vec![0.0; dof],
            qd: vec![0.0; dof],
            poisoned: vec![false],
            offsets,
            work: Box::default(),
            stages: Box::default(),
            rk4: rk4_for(dof),
        })
    }

    /// The model simulated.
    pub fn model(&self) -> &ArmModel {
        &self.model
    }

    /// The options.
    pub fn options(&self) -> &RigidOptions {
        &self.options
    }

    /// Joint accelerations of the model at `(q, qd)` under the torques `tau` (not clamped),
    /// each `dof` long: the forward dynamics every RK4 stage evaluates. `None` if a length
    /// is wrong or the mass matrix cannot be factored (a non-finite state).
    pub fn accelerations(&mut self, q: &[f64], qd: &[f64], tau: &[f64]) -> Option<Vec<f64>> {
        let n = self.kernel.dof();
        if q.len() != n || qd.len() != n || tau.len() != n {
            return None;
        }
        let sc: Vec<[f64; 2]> = q
            .iter()
            .zip(&self.offsets)
            .map(|(q, o)| {
                let (s, c) = (q + o).sin_cos();
                [s, c]
            })
            .collect();
        let mut qdd = vec![0.0; n];
        self.kernel
            .accelerations::<0>(&sc, qd, tau, &mut qdd, &mut self.work)
            .then_some(qdd)
    }
}

/// `(sin δ, cos δ)` for the small angle steps of an RK4 stage: Taylor series to the
/// `δ¹¹` and `δ¹²` terms (below 1e-17 relative error for `|δ| <= 0.25`), `sin_cos` beyond.
#[inline]
fn small_sin_cos(d: f64) -> (f64, f64) {
    if d.abs() > 0.25 {
        return d.sin_cos();
    }
    let d2 = d * d;
    let s = d
        * (1.0
            - d2 / 6.0
                * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0 * (1.0 - d2 / 72.0 * (1.0 - d2 / 110.0)))));
    let c = 1.0
        - d2 / 2.0
            * (1.0
                - d2 / 12.0
                    * (1.0
                        - d2 / 30.0 * (1.0 - d2 / 56.0 * (1.0 - d2 / 90.0 * (1.0 - d2 / 132.0)))));
    (s, c)
}

/// The buffers of one RK4 step, kept between steps (no zeroing per step).
#[derive(Clone, Debug)]
struct Stages {
    /// `[sin, cos]` of `q_i + offset_i` at the step's start, and at the current stage.
    sc0: [[f64; 2]; MAX_JOINTS],
    sc: [[f64; 2]; MAX_JOINTS],
    acc: [[f64; MAX_JOINTS]; 4],
    vel: [[f64; MAX_JOINTS]; 3],
}

impl Default for Stages {
    fn default() -> Self {
        Self {
            sc0: [[0.0; 2]; MAX_JOINTS],
            sc: [[0.0; 2]; MAX_JOINTS],
            acc: [[0.0; MAX_JOINTS]; 4],
            vel: [[0.0; MAX_JOINTS]; 3],
        }
    }
}

/// One RK4 step of `h` seconds of one lane under the held torques `tau`; false if the
/// dynamics failed (the state is then unspecified). One `sin_cos` per joint: the stages'
/// angles differ from the start's by small steps, added by the angle-sum formulas.
#[inline]
#[allow(clippy::too_many_arguments)]
fn rk4<const N: usize>(
    kernel: &Kernel,
    w: &mut Work,
    st: &mut Stages,
    offsets: &[f64],
    q: &mut [f64],
    qd: &mut [f64],
    tau: &[f64],
    h: f64,
) -> bool {
    let n = if N == 0 { q.len() } else { N };
    let (q, qd, tau, offsets) = (&mut q[..n], &mut qd[..n], &tau[..n], &offsets[..n]);
    let half = 0.5 * h;
    for i in 0..n {
        let (s, c) = (q[i] + offsets[i]).sin_cos();
        st.sc0[i] = [s, c];
    }
    let [a1, a2, a3, a4] = &mut st.acc;
    let [v2, v3, v4] = &mut st.vel;
    let mut ok = kernel.accelerations::<N>(&st.sc0[..n], qd, tau, &mut a1[..n], w);
    for i in 0..n {
        v2[i] = qd[i] + half * a1[i];
        let (sd, cd) = small_sin_cos(half * qd[i]);
        let [s0, c0] = st.sc0[i];
        st.sc[i] = [s0 * cd + c0 * sd, c0 * cd - s0 * sd];
    }
    ok &= kernel.accelerations::<N>(&st.sc[..n], &v2[..n], tau, &mut a2[..n], w);
    for i in 0..n {
        v3[i] = qd[i] + half * a2[i];
        let (sd, cd) = small_sin_cos(half * v2[i]);
        let [s0, c0] = st.sc0[i];
        st.sc[i] = [s0 * cd + c0 * sd, c0 * cd - s0 * sd];
    }
    ok &= kernel.accelerations::<N>(&st.sc[..n], &v3[..n], tau, &mut a3[..n], w);
    for i in 0..n {
        v4[i] = qd[i] + h * a3[i];
        let (sd, cd) = small_sin_cos(h * v3[i]);
        let [s0, c0] = st.sc0[i];
        st.sc[i] = [s0 * cd + c0 * sd, c0 * cd - s0 * sd];
    }
    ok &= kernel.accelerations::<N>(&st.sc[..n], &v4[..n], tau, &mut a4[..n], w);
    let sixth = h / 6.0;
    for i in 0..n {
        q[i] += sixth * (qd[i] + 2.0 * (v2[i] + v3[i]) + v4[i]);
        qd[i] += sixth * (a1[i] + 2.0 * (a2[i] + a3[i]) + a4[i]);
    }
    ok
}

/// Puts every joint past its range back on its limit and stops its outward motion by
/// impulses through the mass matrix (see the module docs); false if the mass matrix could
/// not be factored.
fn enforce_limits(
    kernel: &Kernel,
    w: &mut Work,
    ranges: &[[f64; 2]],
    q: &mut [f64],
    qd: &mut [f64],
) -> bool {
    let n = q.len();
    // Joints at a limit and moving outwards: index and side (+1 at the top, -1 at the bottom).
    let mut active = [(0usize, 0.0f64); MAX_JOINTS];
    let mut count = 0;
    for i in 0..n {
        let [lo, hi] = ranges[i];
        let side = if q[i] > hi {
            q[i] = hi;
            1.0
        } else if q[i] < lo {
            q[i] = lo;
            -1.0
        } else {
            continue;
        };
        if side * qd[i] > 0.0 {
            active[count] = (i, side);
            count += 1;
        }
    }
    if count == 0 {
        return true;
    }
    if !kernel.factor_at(q, w) {
        return false;
    }
    // Columns of M⁻¹ for the active joints, and their coupling W_ab = (M⁻¹)_{ia, ib}.
    let mut cols = [[0.0; MAX_JOINTS]; MAX_JOINTS];
    for (a, &(i, _)) in active[..count].iter().enumerate() {
        cols[a][i] = 1.0;
        kernel.solve::<0>(w, &mut cols[a][..n]);
    }
    let mut lambda = [0.0; MAX_JOINTS];
    for _ in 0..LIMIT_SWEEPS {
        for a in 0..count {
            let (i, side) = active[a];
            let mut v = qd[i];
            for b in 0..count {
                v += cols[b][i] * lambda[b];
            }
            // Impulses only push inwards: side·λ <= 0, driving side·q̇ to 0 from above.
            let new = lambda[a] - v / cols[a][i];
            lambda[a] = if side > 0.0 {
                new.min(0.0)
            } else {
                new.max(0.0)
            };
        }
    }
    for a in 0..count {
        for (j, v) in qd.iter_mut().enumerate() {
            *v += cols[a][j] * lambda[a];
        }
    }
    true
}

impl Plant for RigidArm {
    fn dof(&self) -> usize {
        self.model.dof()
    }

    fn name(&self) -> String {
        self.model.name.clone()
    }

    fn set_lanes(&mut self, lanes: usize) -> Result<(), PlantStatus> {
        if check_lane_count(lanes).is_err() {
            return Err(PlantStatus::BadLanes);
        }
        let dof = self.dof();
        self.q.clear();
        self.q.resize(lanes * dof, 0.0);
        self.qd.clear();
        self.qd.resize(lanes * dof, 0.0);
        self.poisoned.clear();
        self.poisoned.resize(lanes, false);
        Ok(())
    }

    fn reset_lane(&mut self, lane: usize, q0: &[f64], qd0: &[f64]) {
        let dof = self.dof();
        if lane >= self.poisoned.len() || q0.len() < dof || qd0.len() < dof {
            return;
        }
        let r = lane * dof..(lane + 1) * dof;
        self.q[r.clone()].copy_from_slice(&q0[..dof]);
        self.qd[r].copy_from_slice(&qd0[..dof]);
        self.poisoned[lane] = false;
    }

    fn step(&mut self, tau: &[f64], dt: f64) {
        let dof = self.dof();
        let substeps = self.options.substeps.max(1);
        let h = dt / f64::from(substeps);
        let mut clamped = [0.0; MAX_JOINTS];
        for (l, poisoned) in self.poisoned.iter_mut().enumerate() {
            let r = l * dof..(l + 1) * dof;
            let Some(t) = tau.get(r.clone()) else {
                *poisoned = true;
                continue;
            };
            if t.iter().any(|v| !v.is_finite()) {
                *poisoned = true;
            }
            if *poisoned {
                continue;
            }
            for (c, (&v, &limit)) in clamped.iter_mut().zip(t.iter().zip(&self.torque_limits)) {
                *c = v.clamp(-limit, limit);
            }
            let (q, qd) = (&mut self.q[r.clone()], &mut self.qd[r]);
            let mut ok = true;
            for _ in 0..substeps {
                ok &= (self.rk4)(
                    &self.kernel,
                    &mut self.work,
                    &mut self.stages,
                    &self.offsets,
                    q,
                    qd,
                    &clamped[..dof],
                    h,
                );
                if self.options.joint_limits {
                    ok &= enforce_limits(&self.kernel, &mut self.work, &self.ranges, q, qd);
                }
            }
            if !(ok && q.iter().chain(qd.iter()).all(|v| v.is_finite())) {
                *poisoned = true;
            }
        }
    }

    fn read_state(&self, q: &mut [f64], qd: &mut [f64]) {
        let dof = self.dof();
        for (l, &poisoned) in self.poisoned.iter().enumerate() {
            let r = l * dof..(l + 1) * dof;
            let (q, qd) = (&mut q[r.clone()], &mut qd[r.clone()]);
            if poisoned {
                q.fill(f64::NAN);
                qd.fill(f64::NAN);
            } else {
                q.copy_from_slice(&self.q[r.clone()]);
                qd.copy_from_slice(&self.qd[r]);
            }
        }
    }
}
