//! A rapier3d plant for any serial arm: every lane is one multibody (reduced-coordinate)
//! chain of revolute joints in a shared world, f64, pure joint torques, joint damping and
//! armature from the model, joint limits, no colliders (so links never collide), and the
//! world's gravity ([`RapierOptions::gravity`], none by default, or each episode's through
//! [`Plant::set_gravity`]): the base is the world frame, so the base-frame gravity is
//! rapier's gravity vector, handed to every pipeline step.
//!
//! Lanes share one `PhysicsPipeline` world because that measured faster than a world per
//! lane (7.7 vs 10 us per 6-DOF step) and stayed bit-identical per lane: multibodies
//! without contacts are solved independently. A test holds this.
//!
//! Joint torques: rapier has no generalized-force call, so a joint torque `tau` about the
//! joint axis `z_i` is applied as `+tau z_i` on link `i` and `-tau z_i` on its parent,
//! replaced every step.
//!
//! Cost: each lane's multibody index and link ids are looked up once at build; a step does
//! one body access per link and no allocation. Integration parameters: one solver
//! iteration, no stabilisation pass, CCD off, counters off; the one PGS iteration stays
//! because it solves the joint limits. `cosim bench plant` measures the plant against a
//! bare pipeline step ([`RapierArm::step_bare`]) of the same world. Reset restores a snapshot of the world at rest (taken at build)
//! and sets each lane's joint coordinates and velocities: exact and cheap.
//!
//! Plant variants ([`Plant::set_variants`]): lane `l`'s multibody is built from the model
//! with `l`'s variant applied ([`Variant::apply`](cosim_model::variant::Variant::apply):
//! its links' mass properties, its joints' damping and armature), and its torques are
//! clamped to that arm's limits. Setting other variants (or none again) rebuilds the
//! world with every lane at rest, as a new lane count does: each lane's multibody is then
//! built exactly as a plant of its arm alone builds its one, and lanes are solved
//! independently, so a lane gets that plant's bits (a test holds this).

use crate::plant::Plant;
use cosim_bus::{check_lane_count, LaneVariant, PlantStatus};
use cosim_model::model::ArmModel;
use rapier3d_f64::prelude::*;

/// Options of a [`RapierArm`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[must_use]
pub struct RapierOptions {
    /// Physics steps per control period. Default 1.
    pub substeps: u32,
    /// Enforce the model's joint ranges as limits. Default true.
    pub joint_limits: bool,
    /// Gravitational acceleration in the base frame (m/s²) until
    /// [`Plant::set_gravity`] changes it (a served plant takes each episode's). Default
    /// none (`[0, 0, -9.81]` is Earth's with z up).
    pub gravity: [f64; 3],
}

impl Default for RapierOptions {
    fn default() -> Self {
        Self {
            substeps: 1,
            joint_limits: true,
            gravity: [0.0; 3],
        }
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

/// Where one lane lives in the world, looked up once at build (the topology never changes
/// afterwards, and the snapshot is a clone, so handles and indices stay valid).
#[derive(Clone, Debug)]
struct LaneHandles {
    /// Body of each link, base first (index 0 = fixed base, i+1 = link of joint i).
    bodies: Vec<RigidBodyHandle>,
    /// The lane's multibody.
    multibody: MultibodyIndex,
    /// Per joint: its link id in the multibody. (Not the assembly id, the index of its
    /// coordinate: that shifts by 6 when the first step turns the root fixed.)
    links: Vec<usize>,
}

/// Each lane's own arm while plant variants are set.
#[derive(Clone, Debug)]
struct LaneArms {
    /// The variants set, as the wire gave them (the same again rebuilds nothing).
    wire: Vec<LaneVariant>,
    /// Lane `l`'s arm: the model with `wire[l]` applied.
    arms: Vec<ArmModel>,
}

/// A rapier3d plant of an [`ArmModel`]; see the module docs.
pub struct RapierArm {
    model: ArmModel,
    /// Each lane's arm while plant variants are set; `None`: every lane is the model.
    lane_arms: Option<LaneArms>,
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
    /// Torque limit of each lane's joints, lane-major (N m): its arm's.
    torque_limits: Vec<f64>,
    /// Scratch for `reset_lane`: displacements and velocities per generalized coordinate.
    scratch: (Vec<f64>, Vec<f64>),
}

impl std::fmt::Debug for RapierArm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RapierArm")
            .field("model", &self.model.name)
            .field("lanes", &self.lanes.len())
            .finish()
    }
}

/// Pose of frame `i` in frame `i-1` at `q_i = 0`: a modified D-H row composed as rapier
/// poses (as the paper's arms always were), or any rigid transform.
fn placement_pose(placement: &cosim_model::model::JointPlacement) -> Pose {
    match placement {
        cosim_model::model::JointPlacement::Dh(dh) => {
            let rx = Pose::from_rotation(Rotation::from_axis_angle(Vector::X, dh.alpha));
            let tx = Pose::from_translation(Vector::new(dh.a, 0.0, 0.0));
            let rz = Pose::from_rotation(Rotation::from_axis_angle(Vector::Z, dh.theta_offset));
            let tz = Pose::from_translation(Vector::new(0.0, 0.0, dh.d));
            rx * tx * rz * tz
        }
        cosim_model::model::JointPlacement::Origin { .. } => {
            let f = placement.frame();
            let rot = nalgebra::Rotation3::from_matrix_unchecked(f.rot);
            let q = nalgebra::UnitQuaternion::from_rotation_matrix(&rot);
            Pose::from_translation(Vector::new(f.pos.x, f.pos.y, f.pos.z))
                * Pose::from_rotation(Rotation::from_xyzw(q.i, q.j, q.k, q.w))
        }
    }
}

impl RapierArm {
    /// A plant of `model` with one lane; fails if the model is invalid or the gravity is
    /// not finite.
    pub fn new(
        model: ArmModel,
        options: RapierOptions,
    ) -> Result<Self, cosim_model::model::ModelError> {
        model.validate()?;
        if !options.gravity.iter().all(|g| g.is_finite()) {
            return Err(cosim_model::model::ModelError::BadShape {
                model: model.name.clone(),
                what: format!(
                    "the rapier plant needs a finite gravity (got {:?})",
                    options.gravity
                ),
            });
        }
        let empty = World::new();
        // One solver iteration (more only cost time), no stabilisation pass, CCD
        // off (there are no colliders), counters off below. The PGS iteration stays: it
        // solves the joint-limit constraints.
        let params = IntegrationParameters {
            num_solver_iterations: 1,
            num_internal_stabilization_iterations: 0,
            max_ccd_substeps: 0,
            ..IntegrationParameters::default()
        };
        let mut pipeline = PhysicsPipeline::new();
        pipeline.counters.disable();
        let mut arm = Self {
            model,
            lane_arms: None,
            options,
            pristine: empty.clone(),
            world: empty,
            lanes: Vec::new(),
            pipeline,
            soft_bodies: SoftBodySet::default(),
            ccd: CCDSolver::new(),
            params,
            poisoned: Vec::new(),
            torque_limits: Vec::new(),
            scratch: (Vec::new(), Vec::new()),
        };
        arm.build(1);
        Ok(arm)
    }

    /// The model simulated.
    pub fn model(&self) -> &ArmModel {
        &self.model
    }

    /// One bare `PhysicsPipeline::step` of the whole world over `dt` seconds under the
    /// plant's gravity: no torques set or cleared (those of the last [`Plant::step`], if
    /// any, stay applied), no poisoning checks, no substeps. The baseline of
    /// `cosim bench plant` (the plant's own cost is [`Plant::step`] minus this).
    pub fn step_bare(&mut self, dt: f64) {
        self.params.dt = dt;
        let [gx, gy, gz] = self.options.gravity;
        let w = &mut self.world;
        self.pipeline.step(
            Vector::new(gx, gy, gz),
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
    }

    /// Lane `l`'s arm: its variant's while variants are set, else the model.
    fn lane_arm(&self, l: usize) -> &ArmModel {
        match &self.lane_arms {
            Some(lane_arms) => &lane_arms.arms[l],
            None => &self.model,
        }
    }

    /// Builds a fresh world of `lanes` arms at rest (each lane's [`RapierArm::lane_arm`];
    /// while variants are set, `lanes` is their count) and snapshots it.
    fn build(&mut self, lanes: usize) {
        let mut w = World::new();
        let mut lane_joints = Vec::with_capacity(lanes);
        for l in 0..lanes {
            let arm = self.lane_arm(l);
            let base = w.bodies.insert(RigidBodyBuilder::fixed().build());
            let mut bodies = vec![base];
            let mut joints = Vec::new();
            let mut pose = Pose::IDENTITY;
            for joint in &arm.joints {
                let to_child = placement_pose(&joint.placement);
                pose *= to_child;
                let li = &joint.link;
                let [ixx, iyy, izz, ixy, ixz, iyz] = li.inertia;
                let inertia = Matrix::from_cols(
                    Vector::new(ixx, ixy, ixz),
                    Vector::new(ixy, iyy, iyz),
                    Vector::new(ixz, iyz, izz),
                );
                let mprops = MassProperties::with_inertia_matrix(
                    Vector::from_array(li.com),
                    li.mass,
                    inertia,
                );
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
            lane_joints.push((bodies, joints));
        }
        // Damping and armature are per generalized coordinate, indexed by assembly id.
        let mut handles = Vec::with_capacity(lanes);
        let mut torque_limits = Vec::with_capacity(lanes * self.model.dof());
        for (l, (bodies, joints)) in lane_joints.into_iter().enumerate() {
            let arm = self.lane_arm(l);
            torque_limits.extend(arm.joints.iter().map(|j| j.torque_limit));
            let mut links = Vec::with_capacity(joints.len());
            for (i, joint) in arm.joints.iter().enumerate() {
                if let Some((mb, link_id)) = w.multibody_joints.get_mut(joints[i]) {
                    let dof_id = mb.link(link_id).map(|l| l.assembly_id()).unwrap_or(0);
                    mb.damping_mut()[dof_id] = joint.damping;
                    mb.armature_mut()[dof_id] = joint.armature;
                    links.push(link_id);
                }
            }
            let multibody = w
                .multibody_joints
                .rigid_body_link(bodies[bodies.len() - 1])
                .map(|link| link.multibody)
                .expect("every link of the chain belongs to the lane's multibody");
            handles.push(LaneHandles {
                bodies,
                multibody,
                links,
            });
        }
        // Apply the additional mass properties now (rapier applies them lazily).
        for (_, body) in w.bodies.iter_mut() {
            body.recompute_mass_properties_from_colliders(&w.colliders);
        }
        self.pristine = w.clone();
        self.world = w;
        self.lanes = handles;
        self.torque_limits = torque_limits;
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

    /// A new lane count makes every lane nominal again (the variants no longer fit) and
    /// rebuilds the world; the same count keeps the lanes' variants.
    fn set_lanes(&mut self, lanes: usize) -> Result<(), PlantStatus> {
        if check_lane_count(lanes).is_err() {
            return Err(PlantStatus::BadLanes);
        }
        if lanes != self.lanes.len() {
            self.lane_arms = None;
            self.build(lanes);
        } else {
            self.world = self.pristine.clone();
            self.poisoned.iter_mut().for_each(|p| *p = false);
        }
        Ok(())
    }

    /// The next pipeline steps take the new gravity (the world needs no rebuilding: rapier
    /// adds `m g` to each body's force at every step); the lanes' states are kept.
    fn set_gravity(&mut self, gravity: [f64; 3]) -> Result<(), PlantStatus> {
        if !gravity.iter().all(|g| g.is_finite()) {
            return Err(PlantStatus::BadSpec);
        }
        self.options.gravity = gravity;
        Ok(())
    }

    fn takes_variants(&self) -> bool {
        true
    }

    /// Lane `l`'s multibody and torque limits become those of the model with
    /// `variants[l]` applied (see the module docs); `None`: every lane the model again.
    /// Other variants than the last call's (in their arm's part, bit for bit) rebuild the
    /// world, every lane at rest at `q = 0`; the same ones change nothing. Refused with
    /// [`PlantStatus::BadSpec`], nothing changed, if there is not one variant per lane, a
    /// variant is out of range ([`LaneVariant::check`]) or its arm is not a valid model.
    fn set_variants(&mut self, variants: Option<&[LaneVariant]>) -> Result<(), PlantStatus> {
        let Some(variants) = variants else {
            if self.lane_arms.take().is_some() {
                self.build(self.lanes.len());
            }
            return Ok(());
        };
        let dof = self.model.dof();
        if variants.len() != self.lanes.len() {
            return Err(PlantStatus::BadSpec);
        }
        if let Some(lane_arms) = &self.lane_arms {
            if crate::variant::same_arms(&lane_arms.wire, variants, dof) {
                return Ok(());
            }
        }
        let arms = crate::variant::lane_arms(&self.model, variants)?;
        self.lane_arms = Some(LaneArms {
            wire: variants.to_vec(),
            arms,
        });
        self.build(variants.len());
        Ok(())
    }

    fn reset_lane(&mut self, lane: usize, q0: &[f64], qd0: &[f64]) {
        let Some(h) = self.lanes.get(lane) else {
            return;
        };
        self.poisoned[lane] = false;
        let Some(mb) = self.world.multibody_joints.get_multibody_mut(h.multibody) else {
            return;
        };
        // Generalized coordinates are indexed by each link's assembly id.
        let n = mb.ndofs();
        let (disp, vel) = &mut self.scratch;
        disp.clear();
        disp.resize(n, 0.0);
        vel.clear();
        vel.resize(n, 0.0);
        for (i, &link_id) in h.links.iter().enumerate() {
            if let Some(link) = mb.link(link_id) {
                let id = link.assembly_id();
                disp[id] = q0[i] - link.joint().coords()[3];
                vel[id] = qd0[i];
            }
        }
        mb.apply_displacements(disp);
        mb.generalized_velocity_mut().copy_from_slice(vel);
        mb.forward_kinematics(&self.world.bodies, false);
        mb.update_rigid_bodies(&mut self.world.bodies, false);
    }

    fn step(&mut self, tau: &[f64], dt: f64) {
        let dof = self.model.dof();
        let substeps = self.options.substeps.max(1);
        let sub_dt = dt / substeps as f64;
        for l in 0..self.lanes.len() {
            if tau[l * dof..(l + 1) * dof].iter().any(|t| !t.is_finite()) {
                self.poisoned[l] = true;
            }
        }
        for _ in 0..substeps {
            // Link i gets +tau_i z_i from its own joint and -tau_{i+1} z_{i+1} from its
            // child's: one body access per link, from the tip down (z_{i+1} is carried).
            // The torque set replaces the previous step's (no separate clearing pass).
            for (l, h) in self.lanes.iter().enumerate() {
                let poisoned = self.poisoned[l];
                let mut from_child = Vector::ZERO;
                for i in (0..dof).rev() {
                    let Some(body) = self.world.bodies.get_mut(h.bodies[i + 1]) else {
                        continue;
                    };
                    let limit = self.torque_limits[l * dof + i];
                    let t = if poisoned {
                        0.0
                    } else {
                        tau[l * dof + i].clamp(-limit, limit)
                    };
                    let own = (body.position().rotation * Vector::Z) * t;
                    body.reset_torques(false);
                    body.add_torque(own - from_child, false);
                    from_child = own;
                }
            }
            self.step_bare(sub_dt);
        }
    }

    fn read_state(&self, q: &mut [f64], qd: &mut [f64]) {
        let dof = self.model.dof();
        for (l, h) in self.lanes.iter().enumerate() {
            let (q, qd) = (
                &mut q[l * dof..(l + 1) * dof],
                &mut qd[l * dof..(l + 1) * dof],
            );
            let mb = match self.world.multibody_joints.get_multibody(h.multibody) {
                Some(mb) if !self.poisoned[l] => mb,
                _ => {
                    q.fill(f64::NAN);
                    qd.fill(f64::NAN);
                    continue;
                }
            };
            let vel = mb.generalized_velocity();
            for (i, &link_id) in h.links.iter().enumerate() {
                match mb.link(link_id) {
                    Some(link) => {
                        q[i] = link.joint().coords()[3];
                        qd[i] = vel[link.assembly_id()];
                    }
                    None => {
                        q[i] = f64::NAN;
                        qd[i] = f64::NAN;
                    }
                }
            }
        }
    }
}
