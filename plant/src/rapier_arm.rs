//! A rapier3d plant for any serial arm: every lane is one multibody (reduced-coordinate)
//! chain of revolute joints in a shared world, f64, no gravity, pure joint torques,
//! joint damping and armature from the model, joint limits, no colliders (so links never
//! collide).
//!
//! Lanes share one `PhysicsPipeline` world because that measured faster than a world per
//! lane (7.7 vs 10 us per 6-DOF step) and stayed bit-identical per lane: multibodies
//! without contacts are solved independently. A test holds this.
//!
//! Joint torques: rapier has no generalized-force call, so a joint torque `tau` about the
//! joint axis `z_i` is applied as `+tau z_i` on link `i` and `-tau z_i` on its parent,
//! cleared every step. Reset restores a snapshot of the world at rest (taken at build)
//! and sets each lane's joint coordinates and velocities: exact and cheap.

use crate::model::ArmModel;
use crate::plant::Plant;
use cosim_bus::{PlantStatus, MAX_LANES};
use rapier3d_f64::prelude::*;

/// Options of a [`RapierArm`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[must_use]
pub struct RapierOptions {
    /// Physics steps per control period. Default 1.
    pub substeps: u32,
    /// Enforce the model's joint ranges as limits. Default true.
    pub joint_limits: bool,
}

impl Default for RapierOptions {
    fn default() -> Self {
        Self { substeps: 1, joint_limits: true }
    }
}

/// Everything a step mutates, so that a snapshot restores it all.
#[derive(Clone)]
struct World {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
}

impl World {
    fn new() -> Self {
        Self {
            bodies: RigidBodySet::new(),
            colliders: ColliderSet::new(),
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints: MultibodyJointSet::new(),
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
        }
    }
}

#[derive(Clone, Debug)]
struct LaneHandles {
    /// Body of each link, base first (index 0 = fixed base, i+1 = link of joint i).
    bodies: Vec<RigidBodyHandle>,
    /// Joint handles (one per joint).
    joints: Vec<MultibodyJointHandle>,
}

/// A rapier3d plant of an [`ArmModel`]; see the module docs.
pub struct RapierArm {
    model: ArmModel,
    options: RapierOptions,
    pristine: World,
    world: World,
    lanes: Vec<LaneHandles>,
    pipeline: PhysicsPipeline,
    soft_bodies: SoftBodySet,
    ccd: CCDSolver,
    params: IntegrationParameters,
    /// Lanes that received a non-finite torque: their state reads NaN until reset.
    poisoned: Vec<bool>,
}

impl std::fmt::Debug for RapierArm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RapierArm").field("model", &self.model.name).field("lanes", &self.lanes.len()).finish()
    }
}

/// Pose of frame `i` in frame `i-1` at `q_i = 0` (modified D-H).
fn dh_pose(dh: &crate::model::DhRow) -> Pose {
    let rx = Pose::from_rotation(Rotation::from_axis_angle(Vector::X, dh.alpha));
    let tx = Pose::from_translation(Vector::new(dh.a, 0.0, 0.0));
    let rz = Pose::from_rotation(Rotation::from_axis_angle(Vector::Z, dh.theta_offset));
    let tz = Pose::from_translation(Vector::new(0.0, 0.0, dh.d));
    rx * tx * rz * tz
}

impl RapierArm {
    /// A plant of `model` with one lane; fails if the model is invalid.
    pub fn new(model: ArmModel, options: RapierOptions) -> Result<Self, crate::model::ModelError> {
        model.validate()?;
        let empty = World::new();
        let mut params = IntegrationParameters::default();
        params.num_solver_iterations = 1;
        params.num_internal_stabilization_iterations = 0;
        let mut arm = Self {
            model,
            options,
            pristine: empty.clone(),
            world: empty,
            lanes: Vec::new(),
            pipeline: PhysicsPipeline::new(),
            soft_bodies: SoftBodySet::default(),
            ccd: CCDSolver::new(),
            params,
            poisoned: Vec::new(),
        };
        arm.build(1);
        Ok(arm)
    }

    /// The model simulated.
    pub fn model(&self) -> &ArmModel {
        &self.model
    }

    /// Builds a fresh world of `lanes` arms at rest and snapshots it.
    fn build(&mut self, lanes: usize) {
        let mut w = World::new();
        let mut handles = Vec::with_capacity(lanes);
        for _ in 0..lanes {
            let base = w.bodies.insert(RigidBodyBuilder::fixed().build());
            let mut bodies = vec![base];
            let mut joints = Vec::new();
            let mut pose = Pose::IDENTITY;
            for joint in &self.model.joints {
                let to_child = dh_pose(&joint.dh);
                pose = pose * to_child;
                let li = &joint.link;
                let [ixx, iyy, izz, ixy, ixz, iyz] = li.inertia;
                let inertia = Matrix::from_cols(
                    Vector::new(ixx, ixy, ixz),
                    Vector::new(ixy, iyy, iyz),
                    Vector::new(ixz, iyz, izz),
                );
                let mprops = MassProperties::with_inertia_matrix(Vector::from_array(li.com), li.mass, inertia);
                let body = RigidBodyBuilder::dynamic()
                    .pose(pose)
                    .additional_mass_properties(mprops)
                    .can_sleep(false)
                    .linear_damping(0.0)
                    .angular_damping(0.0)
                    .build();
                let child = w.bodies.insert(body);
                // Joint axis: z of the child (link) frame. The joint frame's x axis is the
                // revolute axis; in the parent it sits at the D-H pose of the child frame.
                let mut revolute = RevoluteJointBuilder::new(Vector::Z);
                if self.options.joint_limits {
                    revolute = revolute.limits(joint.range);
                }
                let mut data = revolute.build().data;
                data.local_frame1 = to_child * data.local_frame1;
                let parent = *bodies.last().unwrap_or(&base);
                let handle = w
                    .multibody_joints
                    .insert(parent, child, data, true)
                    .expect("a serial chain from a fixed base forms a valid multibody");
                bodies.push(child);
                joints.push(handle);
            }
            handles.push(LaneHandles { bodies, joints });
        }
        // Damping and armature are per generalized coordinate, indexed by assembly id.
        for h in &handles {
            for (i, joint) in self.model.joints.iter().enumerate() {
                if let Some((mb, link_id)) = w.multibody_joints.get_mut(h.joints[i]) {
                    let dof_id = mb.link(link_id).map(|l| l.assembly_id()).unwrap_or(0);
                    mb.damping_mut()[dof_id] = joint.damping;
                    mb.armature_mut()[dof_id] = joint.armature;
                }
            }
        }
        // Apply the additional mass properties now (rapier applies them lazily).
        for (_, body) in w.bodies.iter_mut() {
            body.recompute_mass_properties_from_colliders(&w.colliders);
        }
        self.pristine = w.clone();
        self.world = w;
        self.lanes = handles;
        self.poisoned = vec![false; lanes];
    }
}

impl Plant for RapierArm {
    fn dof(&self) -> usize {
        self.model.dof()
    }

    fn name(&self) -> String {
        self.model.name.clone()
    }

    fn set_lanes(&mut self, lanes: usize) -> Result<(), PlantStatus> {
        if lanes == 0 || lanes > MAX_LANES {
            return Err(PlantStatus::BadLanes);
        }
        if lanes != self.lanes.len() {
            self.build(lanes);
        } else {
            self.world = self.pristine.clone();
            self.poisoned.iter_mut().for_each(|p| *p = false);
        }
        Ok(())
    }

    fn reset_lane(&mut self, lane: usize, q0: &[f64], qd0: &[f64]) {
        let Some(h) = self.lanes.get(lane) else { return };
        self.poisoned[lane] = false;
        // Generalized coordinates are indexed by each link's assembly id.
        let mut slots = Vec::with_capacity(h.joints.len());
        for &joint in &h.joints {
            if let Some((mb, link_id)) = self.world.multibody_joints.get(joint) {
                if let Some(link) = mb.link(link_id) {
                    slots.push((link.assembly_id(), link.joint().coords()[3]));
                }
            }
        }
        let Some((mb, _)) = self.world.multibody_joints.get_mut(h.joints[0]) else { return };
        let n = mb.ndofs();
        let mut disp = vec![0.0; n];
        let mut vel = vec![0.0; n];
        for (i, &(id, current)) in slots.iter().enumerate() {
            disp[id] = q0[i] - current;
            vel[id] = qd0[i];
        }
        mb.apply_displacements(&disp);
        mb.generalized_velocity_mut().copy_from_slice(&vel);
        mb.forward_kinematics(&self.world.bodies, false);
        mb.update_rigid_bodies(&mut self.world.bodies, false);
    }

    fn step(&mut self, tau: &[f64], dt: f64) {
        let dof = self.model.dof();
        let substeps = self.options.substeps.max(1);
        self.params.dt = dt / substeps as f64;
        for _ in 0..substeps {
            for (l, h) in self.lanes.iter().enumerate() {
                for i in 0..dof {
                    let raw = tau[l * dof + i];
                    if !raw.is_finite() {
                        self.poisoned[l] = true;
                    }
                }
                for i in 0..dof {
                    let limit = self.model.joints[i].torque_limit;
                    let t = if self.poisoned[l] { 0.0 } else { tau[l * dof + i].clamp(-limit, limit) };
                    let axis = self.world.bodies.get(h.bodies[i + 1]).map(|b| b.position().rotation * Vector::Z).unwrap_or(Vector::Z);
                    if let Some(child) = self.world.bodies.get_mut(h.bodies[i + 1]) {
                        child.add_torque(axis * t, false);
                    }
                    if i > 0 {
                        if let Some(parent) = self.world.bodies.get_mut(h.bodies[i]) {
                            parent.add_torque(-(axis * t), false);
                        }
                    }
                }
            }
            let w = &mut self.world;
            self.pipeline.step(
                Vector::ZERO,
                &self.params,
                &mut w.islands,
                &mut w.broad_phase,
                &mut w.narrow_phase,
                &mut w.bodies,
                &mut w.colliders,
                &mut w.impulse_joints,
                &mut w.multibody_joints,
                &mut self.soft_bodies,
                &mut self.ccd,
                &(),
                &(),
            );
            for h in &self.lanes {
                for &b in &h.bodies[1..] {
                    if let Some(body) = w.bodies.get_mut(b) {
                        body.reset_torques(false);
                    }
                }
            }
        }
    }

    fn read_state(&self, q: &mut [f64], qd: &mut [f64]) {
        let dof = self.model.dof();
        for (l, h) in self.lanes.iter().enumerate() {
            for (i, &joint) in h.joints.iter().enumerate() {
                let (pos, vel) = match self.world.multibody_joints.get(joint) {
                    Some((mb, link_id)) if !self.poisoned[l] => match mb.link(link_id) {
                        Some(link) => (link.joint().coords()[3], mb.joint_velocity(link)[0]),
                        None => (f64::NAN, f64::NAN),
                    },
                    _ => (f64::NAN, f64::NAN),
                };
                q[l * dof + i] = pos;
                qd[l * dof + i] = vel;
            }
        }
    }
}
