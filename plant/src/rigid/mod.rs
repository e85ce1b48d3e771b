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
//! Why not the articulated-body algorithm: at six joints ABA's O(n) advantage is small (by
//! a rough count of multiplies and adds, both are of the order of 2 000-3 000 flops per
//! evaluation; ABA was not written here, so this is not measured), the project's RNEA is
//! already tested against closed forms and rapier, `M` is needed anyway for the
//! joint-limit impulses below, and the twists of most arms (0 or ±90°) make every frame
//! rotation of both passes nearly free (`R = Rx(α) Rz(q)`). The crates that exist were
//! judged not better: `featherstone` 0.1 is f32 throughout on nalgebra 0.33, `phyz-rigid`
//! brings its own model types on nalgebra 0.33 (the project is on f64 and nalgebra 0.35).
//!
//! **Time**: the torque of a control period is held over the whole period (zero-order
//! hold) and integrated by classical RK4 in [`RigidOptions::substeps`] equal substeps.
//!
//! **Joint limits**: a joint limit is a perfectly inelastic one-sided stop. After each
//! substep, every joint past its range is put back on the limit, and if it still moves
//! outwards an impulse through the mass matrix (`Δq̇ = M⁻¹ Σ eᵢ λᵢ`, so that the other
//! joints feel the stop as they would) brings its rate to zero; several joints at their
//! limits at once share a small projected Gauss-Seidel solve of the impulses (exact for
//! one). Joints never leave their ranges, and a joint pushed against its limit rests on it.
//!
//! rapier's multibody, the reference, solves a limit as a velocity constraint that becomes
//! active once the joint is past its range, with a bias velocity that returns it to the
//! limit within a step (joint softness 1 MHz, critically damped: an error reduction of
//! nearly 1 per step) and an impulse that only pushes inwards. rapier removes that bias
//! velocity in its stabilisation pass; the rapier plant turns the pass off
//! (`num_internal_stabilization_iterations = 0`), so the correction velocity stays and
//! the joint rebounds from the limit by an amount that depends on where in a step it
//! crossed: measured on the paper's arm driven into two limits, 0.016, 0.004 and 0.030 rad
//! of rebound at 1, 8 and 128 substeps, not converging. With one stabilisation iteration
//! (checked by hand, not in the code) rapier stops inelastically and agrees with this
//! plant to about 5e-6 rad at 128 substeps. This plant models the stop rapier is designed to
//! give, not the rebound of its settings; the engines agree elsewhere.

//! **Lanes** are stored lane-major and contiguous (`q` and `q̇` of lane `l` at
//! `l·dof..(l+1)·dof`, what [`Plant::read_state`] writes). They are stepped in groups:
//! lanes `first..first + G` are packed into the parts of each number and go through the
//! same generic kernel and RK4 code as a single lane, so that every multiply and add
//! serves all of them. On a CPU with AVX the groups are of four, one AVX register per
//! number, and the kernel is compiled for AVX (chosen at run time); elsewhere they are
//! pairs, one SSE2 register per number. The joint-limit pass runs per lane; a short last
//! group is padded, and a lone last lane steps alone. Each operation is the same IEEE
//! operation on each lane in the same order as the one-lane code (no fused multiply-add
//! is enabled), so a lane gets the same bits alone, in a group of either size with any
//! other lanes, or compiled for either instruction set (a test holds this): its motion
//! depends only on its own inputs, whatever the lane count or the CPU. Measured on the
//! paper's arm at 64 lanes in one process (`rigid_bench_groups_against_single_lanes`):
//! 2.41 us per lane-step one lane at a time, 1.66 in pairs, 1.69 in fours without AVX
//! (two registers per number), 0.80 in fours with AVX; eight lanes per group with AVX
//! measured slower (1.65: the registers run out). The kernel and RK4 are also compiled
//! for each joint count up to 8 (unrolled loops). The small-angle sines and cosines of
//! the stages are a branch-free series on every lane, so they too run on vectors.
//!
//! **Bad input**: a lane given a non-finite torque is flagged, as with rapier: it stops
//! moving and reads NaN until it is reset. A lane whose state becomes non-finite (or whose
//! mass matrix cannot be factored) is flagged the same way.

mod kernel;
#[cfg(test)]
mod tests;

use crate::plant::Plant;
use cosim_bus::{check_lane_count, PlantStatus};
use cosim_model::model::{ArmModel, ModelError};
use kernel::{Kernel, Lanes, Real, Work};

/// Lanes stepped together without AVX: two, one SSE2 register per number.
const PAIR: usize = 2;
/// Lanes stepped together with AVX: four, one AVX register per number.
const QUAD: usize = 4;

use cosim_model::kinematics::MAX_JOINTS;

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
    stages: Box<Stages<f64>>,
    /// [`rk4`] compiled for the model's number of joints (unrolled), or for any.
    rk4: Rk4Fn<f64>,
    /// How lanes are stepped (every way gives the same bits).
    grouping: Grouping,
}

/// How a [`RigidArm`] steps its lanes: one at a time, or in groups that share each number
/// (see the module docs on lanes). Every way gives a lane the same bits.
#[derive(Clone, Debug)]
enum Grouping {
    /// One lane at a time.
    Single,
    /// Two lanes at a time (SSE2), the default without AVX.
    Pairs(Box<Grouped<PAIR>>),
    /// Four lanes at a time, the default with AVX (then compiled for it).
    Quads(Box<Grouped<QUAD>>),
}

/// The kernel, buffers and RK4 step of groups of `G` lanes.
#[derive(Clone, Debug)]
struct Grouped<const G: usize> {
    kernel: Kernel<Lanes<G>>,
    work: Work<Lanes<G>>,
    stages: Stages<Lanes<G>>,
    rk4: Rk4Fn<Lanes<G>>,
}

impl<const G: usize> Grouped<G> {
    /// Groups of `model`'s lanes, stepped by [`rk4`] compiled for AVX if `avx` (and the
    /// CPU has it) and for the model's number of joints if `unrolled` (else for any).
    fn new(model: &ArmModel, gravity: [f64; 3], avx: bool, unrolled: bool) -> Box<Self> {
        let dof = if unrolled { model.dof() } else { 0 };
        Box::new(Self {
            kernel: Kernel::new(model, gravity),
            work: Work::default(),
            stages: Stages::default(),
            rk4: rk4_for(dof, avx),
        })
    }
}

/// Whether this CPU runs AVX code (checked at run time; never on other architectures).
fn cpu_has_avx() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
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
        let grouping = if cpu_has_avx() {
            Grouping::Quads(Grouped::new(&model, options.gravity, true, true))
        } else {
            Grouping::Pairs(Grouped::new(&model, options.gravity, false, true))
        };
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
            rk4: rk4_for(dof, false),
            grouping,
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

/// The largest `|δ|` whose `sin δ`, `cos δ` are taken from [`small_series`].
const SMALL_ANGLE: f64 = 0.25;

/// `(sin δ, cos δ)` for the small angle steps of an RK4 stage: the Taylor series to the
/// `δ¹¹` and `δ¹²` terms, below 1e-17 relative error for `|δ| <=` [`SMALL_ANGLE`].
#[inline(always)]
fn small_series(d: f64) -> (f64, f64) {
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

/// `[sin δ, cos δ]` of every lane of `d`: [`small_series`] on every lane (branch-free, so
/// that it vectorises), then the rare lanes beyond [`SMALL_ANGLE`] redone by `sin_cos`.
#[inline(always)]
fn lanes_small_sin_cos<T: Real>(d: T) -> [T; 2] {
    let (mut s, mut c) = (d, d);
    let mut wide = false;
    for l in 0..T::LANES {
        let x = d.lane(l);
        let (sl, cl) = small_series(x);
        s.set_lane(l, sl);
        c.set_lane(l, cl);
        wide |= x.abs() > SMALL_ANGLE;
    }
    if wide {
        for l in 0..T::LANES {
            let x = d.lane(l);
            if x.abs() > SMALL_ANGLE {
                let (sl, cl) = x.sin_cos();
                s.set_lane(l, sl);
                c.set_lane(l, cl);
            }
        }
    }
    [s, c]
}

/// `sin_cos` of every lane of `x`.
#[inline(always)]
fn lanes_sin_cos<T: Real>(x: T) -> [T; 2] {
    let (mut s, mut c) = (x, x);
    for l in 0..T::LANES {
        let (sl, cl) = x.lane(l).sin_cos();
        s.set_lane(l, sl);
        c.set_lane(l, cl);
    }
    [s, c]
}

/// `[sin, cos]` of the stage angle `a + δ` from the start's `[sin a, cos a]` by the angle
/// sums.
#[inline(always)]
fn shift<T: Real>(sc0: [T; 2], delta: T) -> [T; 2] {
    let [sd, cd] = lanes_small_sin_cos(delta);
    let [s0, c0] = sc0;
    [s0 * cd + c0 * sd, c0 * cd - s0 * sd]
}

/// The buffers of one RK4 step, kept between steps (no zeroing per step).
#[derive(Clone, Debug)]
struct Stages<T: Real> {
    /// `[sin, cos]` of `q_i + offset_i` at the step's start, and at the current stage.
    sc0: [[T; 2]; MAX_JOINTS],
    sc: [[T; 2]; MAX_JOINTS],
    acc: [[T; MAX_JOINTS]; 4],
    vel: [[T; MAX_JOINTS]; 3],
}

impl<T: Real> Default for Stages<T> {
    fn default() -> Self {
        let z = T::splat(0.0);
        Self {
            sc0: [[z; 2]; MAX_JOINTS],
            sc: [[z; 2]; MAX_JOINTS],
            acc: [[z; MAX_JOINTS]; 4],
            vel: [[z; MAX_JOINTS]; 3],
        }
    }
}

/// One RK4 step of `h` seconds of one lane (or a group of lanes) under the held torques
/// `tau`; false if the dynamics failed in a lane (the state is then unspecified). One
/// `sin_cos` per joint: the stages' angles differ from the start's by small steps, added
/// by the angle-sum formulas.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn rk4<T: Real, const N: usize>(
    kernel: &Kernel<T>,
    w: &mut Work<T>,
    st: &mut Stages<T>,
    offsets: &[f64],
    q: &mut [T],
    qd: &mut [T],
    tau: &[T],
    h: f64,
) -> bool {
    let n = if N == 0 { q.len() } else { N };
    let (q, qd, tau, offsets) = (&mut q[..n], &mut qd[..n], &tau[..n], &offsets[..n]);
    let (half, full, two) = (T::splat(0.5 * h), T::splat(h), T::splat(2.0));
    for i in 0..n {
        st.sc0[i] = lanes_sin_cos(q[i] + T::splat(offsets[i]));
    }
    let [a1, a2, a3, a4] = &mut st.acc;
    let [v2, v3, v4] = &mut st.vel;
    let mut ok = kernel.accelerations::<N>(&st.sc0[..n], qd, tau, &mut a1[..n], w);
    for i in 0..n {
        v2[i] = qd[i] + half * a1[i];
        st.sc[i] = shift(st.sc0[i], half * qd[i]);
    }
    ok &= kernel.accelerations::<N>(&st.sc[..n], &v2[..n], tau, &mut a2[..n], w);
    for i in 0..n {
        v3[i] = qd[i] + half * a2[i];
        st.sc[i] = shift(st.sc0[i], half * v2[i]);
    }
    ok &= kernel.accelerations::<N>(&st.sc[..n], &v3[..n], tau, &mut a3[..n], w);
    for i in 0..n {
        v4[i] = qd[i] + full * a3[i];
        st.sc[i] = shift(st.sc0[i], full * v3[i]);
    }
    ok &= kernel.accelerations::<N>(&st.sc[..n], &v4[..n], tau, &mut a4[..n], w);
    let sixth = T::splat(h / 6.0);
    for i in 0..n {
        q[i] += sixth * (qd[i] + two * (v2[i] + v3[i]) + v4[i]);
        qd[i] += sixth * (a1[i] + two * (a2[i] + a3[i]) + a4[i]);
    }
    ok
}

/// [`rk4`] compiled with AVX enabled (four `f64` per register): the same operations in
/// the same order (no fused multiply-add), so the same bits.
///
/// # Safety
/// The CPU must have AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[allow(clippy::too_many_arguments)]
unsafe fn rk4_avx_unchecked<T: Real, const N: usize>(
    kernel: &Kernel<T>,
    w: &mut Work<T>,
    st: &mut Stages<T>,
    offsets: &[f64],
    q: &mut [T],
    qd: &mut [T],
    tau: &[T],
    h: f64,
) -> bool {
    rk4::<T, N>(kernel, w, st, offsets, q, qd, tau, h)
}

/// [`rk4_avx_unchecked`] behind the signature of [`rk4`]. Only [`rk4_for`] hands it out,
/// and only when [`cpu_has_avx`].
#[cfg(target_arch = "x86_64")]
#[allow(clippy::too_many_arguments)]
fn rk4_avx<T: Real, const N: usize>(
    kernel: &Kernel<T>,
    w: &mut Work<T>,
    st: &mut Stages<T>,
    offsets: &[f64],
    q: &mut [T],
    qd: &mut [T],
    tau: &[T],
    h: f64,
) -> bool {
    // SAFETY: `rk4_for` returns this function only if `cpu_has_avx()`.
    unsafe { rk4_avx_unchecked::<T, N>(kernel, w, st, offsets, q, qd, tau, h) }
}

/// The signature of [`rk4`].
type Rk4Fn<T> =
    fn(&Kernel<T>, &mut Work<T>, &mut Stages<T>, &[f64], &mut [T], &mut [T], &[T], f64) -> bool;

/// [`rk4`] for `dof` joints: compiled for that number up to 8 (loops unrolled, no bounds
/// checks), for any number beyond and for `dof = 0`; with AVX if `avx` and the CPU has it.
fn rk4_for<T: Real>(dof: usize, avx: bool) -> Rk4Fn<T> {
    fn pick<T: Real, const N: usize>(avx: bool) -> Rk4Fn<T> {
        #[cfg(target_arch = "x86_64")]
        if avx && cpu_has_avx() {
            return rk4_avx::<T, N>;
        }
        let _ = avx;
        rk4::<T, N>
    }
    match dof {
        1 => pick::<T, 1>(avx),
        2 => pick::<T, 2>(avx),
        3 => pick::<T, 3>(avx),
        4 => pick::<T, 4>(avx),
        5 => pick::<T, 5>(avx),
        6 => pick::<T, 6>(avx),
        7 => pick::<T, 7>(avx),
        8 => pick::<T, 8>(avx),
        _ => pick::<T, 0>(avx),
    }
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

#[cfg(test)]
impl RigidArm {
    /// Steps lanes `group` (1, 2 or 4) at a time, compiled for AVX if `avx` (and the CPU
    /// has it), for the model's number of joints if `unrolled`.
    pub(crate) fn set_grouping(&mut self, group: usize, avx: bool, unrolled: bool) {
        let g = self.options.gravity;
        self.grouping = match group {
            1 => Grouping::Single,
            2 => Grouping::Pairs(Grouped::new(&self.model, g, avx, unrolled)),
            4 => Grouping::Quads(Grouped::new(&self.model, g, avx, unrolled)),
            _ => panic!("no groups of {group}"),
        };
    }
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
        let lanes = self.poisoned.len();
        // Flag the lanes given a missing or non-finite torque.
        for (l, poisoned) in self.poisoned.iter_mut().enumerate() {
            match tau.get(l * dof..(l + 1) * dof) {
                Some(t) if t.iter().all(|v| v.is_finite()) => {}
                _ => *poisoned = true,
            }
        }
        let mut grouping = std::mem::replace(&mut self.grouping, Grouping::Single);
        match &mut grouping {
            Grouping::Single => {
                for l in 0..lanes {
                    if !self.poisoned[l] {
                        self.step_lane(l, tau, dt);
                    }
                }
            }
            Grouping::Pairs(g) => self.step_groups(g, tau, dt),
            Grouping::Quads(g) => self.step_groups(g, tau, dt),
        }
        self.grouping = grouping;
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

impl RigidArm {
    /// The held torques of lane `l`, clamped to the joints' limits, into `out`.
    fn clamped_torques(&self, l: usize, tau: &[f64], out: &mut [f64]) {
        let dof = self.dof();
        for ((o, &v), &limit) in out
            .iter_mut()
            .zip(&tau[l * dof..(l + 1) * dof])
            .zip(&self.torque_limits)
        {
            *o = v.clamp(-limit, limit);
        }
    }

    /// Advances lane `l` (not flagged, torques finite) over `dt` on its own.
    fn step_lane(&mut self, l: usize, tau: &[f64], dt: f64) {
        let dof = self.dof();
        let substeps = self.options.substeps.max(1);
        let h = dt / f64::from(substeps);
        let mut clamped = [0.0; MAX_JOINTS];
        self.clamped_torques(l, tau, &mut clamped[..dof]);
        let r = l * dof..(l + 1) * dof;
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
            self.poisoned[l] = true;
        }
    }

    /// Advances every lane not flagged, `G` at a time: lanes `first..first + G` share the
    /// parts of each number, a short last group is padded with copies of its first lane
    /// (computed, never written), and a lone last lane steps alone. A group whose
    /// dynamics fail in any lane is redone lane by lane (the same bits for the lanes that
    /// did not fail).
    fn step_groups<const G: usize>(&mut self, grouped: &mut Grouped<G>, tau: &[f64], dt: f64) {
        let lanes = self.poisoned.len();
        for first in (0..lanes).step_by(G) {
            let end = (first + G).min(lanes);
            if (first..end).all(|l| self.poisoned[l]) {
                continue;
            }
            if end - first == 1 {
                self.step_lane(first, tau, dt);
                continue;
            }
            let mut group = [first; G];
            for (g, l) in group.iter_mut().zip(first..end) {
                *g = l;
            }
            if !self.step_group(grouped, group, end - first, tau, dt) {
                for l in first..end {
                    if !self.poisoned[l] {
                        self.step_lane(l, tau, dt);
                    }
                }
            }
        }
    }

    /// Advances the lanes of `group` together over `dt`; only the first `real` are
    /// written (the rest are padding), and a flagged lane is computed from rest on zero
    /// torques but not written. False, and nothing written, if the dynamics failed in any
    /// lane.
    fn step_group<const G: usize>(
        &mut self,
        grouped: &mut Grouped<G>,
        group: [usize; G],
        real: usize,
        tau: &[f64],
        dt: f64,
    ) -> bool {
        let dof = self.dof();
        let substeps = self.options.substeps.max(1);
        let h = dt / f64::from(substeps);
        let zero = Lanes::<G>::splat(0.0);
        let (mut q, mut qd, mut t) = ([zero; MAX_JOINTS], [zero; MAX_JOINTS], [zero; MAX_JOINTS]);
        let mut clamped = [0.0; MAX_JOINTS];
        for (side, &l) in group.iter().enumerate() {
            // A flagged lane's state may be non-finite: it runs from rest instead.
            if self.poisoned[l] {
                continue;
            }
            self.clamped_torques(l, tau, &mut clamped[..dof]);
            for i in 0..dof {
                q[i].0[side] = self.q[l * dof + i];
                qd[i].0[side] = self.qd[l * dof + i];
                t[i].0[side] = clamped[i];
            }
        }
        let mut ok = true;
        for _ in 0..substeps {
            ok &= (grouped.rk4)(
                &grouped.kernel,
                &mut grouped.work,
                &mut grouped.stages,
                &self.offsets,
                &mut q[..dof],
                &mut qd[..dof],
                &t[..dof],
                h,
            );
            if self.options.joint_limits && ok {
                for side in 0..real {
                    let (mut ql, mut vl) = ([0.0; MAX_JOINTS], [0.0; MAX_JOINTS]);
                    for i in 0..dof {
                        ql[i] = q[i].0[side];
                        vl[i] = qd[i].0[side];
                    }
                    let (before_q, before_v) = (ql, vl);
                    ok &= enforce_limits(
                        &self.kernel,
                        &mut self.work,
                        &self.ranges,
                        &mut ql[..dof],
                        &mut vl[..dof],
                    );
                    if ql != before_q || vl != before_v {
                        for i in 0..dof {
                            q[i].0[side] = ql[i];
                            qd[i].0[side] = vl[i];
                        }
                    }
                }
            }
            if !ok {
                return false;
            }
        }
        for (side, &l) in group[..real].iter().enumerate() {
            if self.poisoned[l] {
                continue;
            }
            let mut finite = true;
            for i in 0..dof {
                let (a, b) = (q[i].0[side], qd[i].0[side]);
                finite &= a.is_finite() && b.is_finite();
                self.q[l * dof + i] = a;
                self.qd[l * dof + i] = b;
            }
            if !finite {
                self.poisoned[l] = true;
            }
        }
        true
    }
}
