//! A reduced-coordinate rigid-body plant for any serial arm ([`RigidArm`]): the joint
//! angles and rates are the state, forward dynamics is solved exactly at every stage of a
//! fourth-order Runge-Kutta step, and nothing else (no constraint solver, no maximal
//! coordinates) sits between the torques and the motion.
//!
//! **Model**, the same as [`crate::RapierArm`]'s: revolute joints placed by the
//! [`ArmModel`] (D-H rows or any rigid transform), each link's mass, centre of mass and
//! inertia, viscous joint damping `−d q̇` and armature (reflected rotor inertia, added to
//! the mass matrix's diagonal), joint torques clamped to each joint's `torque_limit`, no
//! gravity by default ([`RigidOptions::gravity`] or
//! [`Plant::set_gravity`](crate::Plant::set_gravity) sets one), no collisions.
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
//! `l·dof..(l+1)·dof`, what [`Plant::read_state`](crate::plant::Plant::read_state)
//! writes). They are stepped in groups: lanes `first..first + G` are packed into the
//! parts of each number and go through the same generic kernel and RK4 code as a single
//! lane, so that every multiply and add serves all of them. On a CPU with AVX the groups are of four, one AVX register per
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
//! **Plant variants** ([`Plant::set_variants`](crate::Plant::set_variants)): each lane
//! may simulate its own arm, the model with the lane's variant applied
//! ([`Variant::apply`](cosim_model::variant::Variant::apply): link masses, centres and
//! inertias, damping, armature and torque limits; the kinematics are the model's). Each
//! lane then has its own one-lane kernel (the lone last lane, a group redone lane by lane,
//! the joint-limit pass, [`RigidArm::lane_accelerations`]) and its own torque limits, and
//! each group a kernel whose part `p` holds exactly the numbers of lane `first + p`'s (a
//! short last group padded with its first lane's): the same operations on the same
//! numbers, so a lane given a variant gets the bits of a plant built from that variant's
//! arm, alone or grouped with any other lanes and variants, in either instruction set (a
//! test holds this). A group's step costs what it costs nominal, only the numbers it reads
//! differ: measured on the paper's arm under gravity at 64 lanes, each its own variant,
//! in one process (`rigid_bench_variants_against_nominal`, joint limits off so that every
//! lane-step does the same work), 0.407 against 0.405 us per lane-step in fours with AVX,
//! 1.424 against 1.417 one lane at a time (on another machine than the numbers above).
//! Variants are kept until the next call or a change of the lane count (then every lane
//! is nominal again); without them the lanes share the model's kernels, as they did
//! before variants existed.
//!
//! **Bad input**: a lane given a non-finite torque is flagged, as with rapier: it stops
//! moving and reads NaN until it is reset. A lane whose state becomes non-finite (or whose
//! mass matrix cannot be factored) is flagged the same way.
//!
//! **Here**: the options and the arm ([`RigidArm`]). The forward dynamics is in `kernel`,
//! the RK4 step in `runge_kutta` (its stages' sines in `sine`), the joint limits in
//! `limits`, how lanes are grouped and which compiled step runs in `dispatch`, and the
//! [`Plant`](crate::plant::Plant) impl that steps the lanes in `plant_impl`.

mod dispatch;
mod kernel;
mod limits;
mod plant_impl;
mod runge_kutta;
mod sine;
#[cfg(test)]
mod tests;

use cosim_bus::LaneVariant;
use cosim_model::model::{ArmModel, ModelError};
use dispatch::{cpu_has_avx, rk4_for, Grouped, Grouping, Rk4Fn};
use kernel::{Kernel, Work};
use runge_kutta::Stages;

/// Options of a [`RigidArm`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[must_use]
pub struct RigidOptions {
    /// RK4 steps per control period. Default 1.
    pub substeps: u32,
    /// Enforce the model's joint ranges as limits. Default true.
    pub joint_limits: bool,
    /// Gravitational acceleration in the base frame (m/s²) until
    /// [`Plant::set_gravity`](crate::Plant::set_gravity) changes it (a served plant takes
    /// each episode's). Default none (`[0, 0, -9.81]` is Earth's with z up).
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

/// Each lane's own arm while plant variants are set (see the module docs).
#[derive(Clone, Debug)]
struct LaneArms {
    /// The variants set, as the wire gave them (the same again rebuilds nothing).
    wire: Vec<LaneVariant>,
    /// Lane `l`'s one-lane kernel.
    kernels: Vec<Kernel>,
    /// Lane `l`'s torque limits at `l·dof..(l+1)·dof` (N m).
    torque_limits: Vec<f64>,
}

/// A reduced-coordinate rigid-body plant of an [`ArmModel`]; see the module docs.
#[derive(Clone)]
pub struct RigidArm {
    model: ArmModel,
    options: RigidOptions,
    /// The model's one-lane kernel, every lane's while the lanes are nominal.
    kernel: Kernel,
    /// Each lane's arm while plant variants are set; `None`: every lane is the model.
    lane_arms: Option<LaneArms>,
    /// Joint positions and rates, lane-major.
    q: Vec<f64>,
    qd: Vec<f64>,
    /// Lanes flagged by a non-finite torque or state: they read NaN until reset.
    poisoned: Vec<bool>,
    /// The model's torque limits, every lane's while the lanes are nominal (N m).
    torque_limits: Vec<f64>,
    /// Each joint's range (rad), every lane's.
    ranges: Vec<[f64; 2]>,
    /// Each joint's angle offset (see the kernel).
    offsets: Vec<f64>,
    /// `[sin, cos]` of each lane's `q + offset`, lane-major, kept for every lane not
    /// poisoned: computed once where a lane's state is set (reset, the end of its step),
    /// then the start of its next RK4 step and
    /// [`Plant::joint_sin_cos`](crate::Plant::joint_sin_cos) read them.
    sin_cos: Vec<[f64; 2]>,
    /// `[sin, cos]` of `0 + offset` per joint: what a poisoned lane, run from rest in a
    /// group, starts from.
    rest_sin_cos: Vec<[f64; 2]>,
    work: Box<Work>,
    stages: Box<Stages<f64>>,
    /// [`runge_kutta::rk4`] compiled for the model's number of joints (unrolled), or for
    /// any.
    rk4: Rk4Fn<f64>,
    /// How lanes are stepped (every way gives the same bits).
    grouping: Grouping,
}

impl std::fmt::Debug for RigidArm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RigidArm")
            .field("model", &self.model.name)
            .field("lanes", &self.poisoned.len())
            .field("variants", &self.lane_arms.is_some())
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
        let offsets: Vec<f64> = kernel.offsets().collect();
        let rest_sin_cos: Vec<[f64; 2]> = offsets
            .iter()
            .map(|&o| {
                let (s, c) = (0.0 + o).sin_cos();
                [s, c]
            })
            .collect();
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
            lane_arms: None,
            q: vec![0.0; dof],
            qd: vec![0.0; dof],
            poisoned: vec![false],
            offsets,
            sin_cos: rest_sin_cos.clone(),
            rest_sin_cos,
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
    /// is wrong or the mass matrix cannot be factored (a non-finite state). The model's,
    /// whatever the lanes' variants ([`RigidArm::lane_accelerations`] gives a lane's).
    pub fn accelerations(&mut self, q: &[f64], qd: &[f64], tau: &[f64]) -> Option<Vec<f64>> {
        let kernel = &self.kernel;
        Self::accelerations_of(kernel, &self.offsets, &mut self.work, q, qd, tau)
    }

    /// [`RigidArm::accelerations`] of lane `lane`'s arm: its variant's while plant variants
    /// are set, else the model's. `None` also if there is no such lane.
    pub fn lane_accelerations(
        &mut self,
        lane: usize,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Option<Vec<f64>> {
        if lane >= self.poisoned.len() {
            return None;
        }
        let kernel = match &self.lane_arms {
            Some(arms) => &arms.kernels[lane],
            None => &self.kernel,
        };
        Self::accelerations_of(kernel, &self.offsets, &mut self.work, q, qd, tau)
    }

    /// The accelerations of `kernel`'s arm (see [`RigidArm::accelerations`]).
    fn accelerations_of(
        kernel: &Kernel,
        offsets: &[f64],
        work: &mut Work,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Option<Vec<f64>> {
        let n = kernel.dof();
        if q.len() != n || qd.len() != n || tau.len() != n {
            return None;
        }
        let sc: Vec<[f64; 2]> = q
            .iter()
            .zip(offsets)
            .map(|(q, o)| {
                let (s, c) = (q + o).sin_cos();
                [s, c]
            })
            .collect();
        let mut qdd = vec![0.0; n];
        kernel
            .accelerations::<0>(&sc, qd, tau, &mut qdd, work)
            .then_some(qdd)
    }
}
