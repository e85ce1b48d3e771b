//! Wire types: the `#[repr(C)]` plain-data payloads that travel through shared memory.
//!
//! Every type carries an explicit iceoryx2 type name with the protocol version in it
//! (`cosim.v4.StateBatch`), so a process built against another protocol version cannot
//! open the service: iceoryx2 refuses with `IncompatibleTypes`, which cosim turns into a
//! clear error.
//!
//! Layout rules (so that C, C++ and Python `ctypes` can mirror them): fixed-size arrays
//! only, no pointers, 8-byte fields first, 4-byte fields in pairs, no implicit padding.
//! Every bit pattern of every field is a valid value (integers and `f64` only), which is
//! what lets a writer fill only the used part of an array in place: every type derives
//! bytemuck's [`Pod`] and [`Zeroable`], whose derive refuses, at compile time, a field that
//! is not plain data and any implicit padding.
//!
//! Lane-major packing: lane `l`, joint `j` of a `lanes x dof` batch sits at `l * dof + j`.

use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;

/// Version of the wire protocol; part of every type name.
pub const PROTOCOL_VERSION: u32 = 4;
/// Largest number of lanes one worker's sample carries.
pub const MAX_LANES: usize = 256;
/// Most workers (plant and controller pairs) one coordinator or `cosim host` starts: what
/// configs, flags and a host's hello are checked against.
pub const MAX_WORKERS: usize = 64;
/// Most physics steps (rapier) or RK4 steps (rigid) a plant takes per control period:
/// what configs and the plant's command line are checked against.
pub const MAX_SUBSTEPS: u32 = 100;
/// A lane count that one sample cannot carry.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0} lanes asked for; one worker's sample carries 1 to {MAX_LANES} lanes")]
pub struct LaneCountError(pub usize);

/// Checks a lane count against what one sample carries (1 to [`MAX_LANES`]): the one
/// place that rule lives, for the wire's receivers, plants, configs and the CLI alike.
pub const fn check_lane_count(lanes: usize) -> Result<usize, LaneCountError> {
    if lanes >= 1 && lanes <= MAX_LANES {
        Ok(lanes)
    } else {
        Err(LaneCountError(lanes))
    }
}
/// Largest number of joints a plant may have.
pub const MAX_DOF: usize = 16;
/// Capacity of a lanes x dof array.
pub const MAX_LANE_DOF: usize = MAX_LANES * MAX_DOF;
/// Largest number of values an episode result carries per lane: the controller's
/// measures (objectives and constrained quantities) and its per-joint ones.
pub const MAX_OBJECTIVES: usize = 32;
/// Largest number of kinematics values a [`ReferenceHeader`]'s sample carries: a serial
/// chain of [`MAX_DOF`] joints as the controller reads it (a count, 13 values per joint, a
/// 12-value tool frame).
pub const MAX_KINEMATICS: usize = 1 + 13 * MAX_DOF + 12;
/// Bytes of a process name in [`Hello`].
pub const NAME_LEN: usize = 64;

/// Who sent a [`Hello`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum Role {
    /// A plant process.
    Plant = 1,
    /// A controller process.
    Controller = 2,
}

impl Role {
    /// Decodes a wire value.
    pub fn from_wire(v: u32) -> Option<Self> {
        match v {
            1 => Some(Self::Plant),
            2 => Some(Self::Controller),
            _ => None,
        }
    }
}

/// Announcement a worker process sends to the coordinator once all its ports exist.
#[derive(Clone, Copy, Debug, ZeroCopySend, Pod, Zeroable)]
#[repr(C)]
#[type_name("cosim.v4.Hello")]
pub struct Hello {
    /// [`PROTOCOL_VERSION`] of the sender.
    pub protocol: u32,
    /// [`Role`] as `u32`.
    pub role: u32,
    /// Worker id the process serves.
    pub worker: u32,
    /// Number of joints (plants); 0 for controllers.
    pub dof: u32,
    /// Operating-system process id.
    pub pid: u32,
    /// Reserved, 0.
    pub reserved: u32,
    /// Human-readable name (model or plant kind), UTF-8, NUL-padded.
    pub name: [u8; NAME_LEN],
}

impl Hello {
    /// A hello for `role` with a name cut to [`NAME_LEN`] bytes.
    pub fn new(role: Role, worker: u32, dof: u32, name: &str) -> Self {
        let mut buf = [0u8; NAME_LEN];
        let bytes = name.as_bytes();
        let n = bytes.len().min(NAME_LEN);
        buf[..n].copy_from_slice(&bytes[..n]);
        Self {
            protocol: PROTOCOL_VERSION,
            role: role as u32,
            worker,
            dof,
            pid: std::process::id(),
            reserved: 0,
            name: buf,
        }
    }

    /// The name up to the first NUL, lossily decoded.
    pub fn name(&self) -> String {
        let end = self.name.iter().position(|&b| b == 0).unwrap_or(NAME_LEN);
        String::from_utf8_lossy(&self.name[..end]).into_owned()
    }
}

/// What an [`EpisodeSpec`] asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum Command {
    /// Run the episode described.
    Run = 1,
    /// Stop serving and exit cleanly.
    Shutdown = 2,
}

/// Coordinator -> plant and controller: one episode of `lanes` lanes.
#[derive(Clone, Copy, Debug, ZeroCopySend, Pod, Zeroable)]
#[repr(C)]
#[type_name("cosim.v4.EpisodeSpec")]
pub struct EpisodeSpec {
    /// Episode id, unique within a run, > 0.
    pub episode: u64,
    /// Tag of the reference trajectory the controller must track (see [`ReferenceHeader`]).
    pub reference: u64,
    /// Control period (s).
    pub dt: f64,
    /// Gravitational acceleration in the arm's base frame (m/s²), finite; `[0, 0, 0]` for
    /// none, `[0, 0, -9.81]` for Earth's with the base's z up. A plant applies it to every
    /// lane of the episode, or, if it cannot, refuses the episode with
    /// [`PlantStatus::GravityUnsupported`] (never simulates without it).
    pub gravity: [f64; 3],
    /// [`Command`] as `u32`.
    pub command: u32,
    /// Number of lanes, 1..=[`MAX_LANES`].
    pub lanes: u32,
    /// Number of joints the episode expects the plant to have.
    pub dof: u32,
    /// Number of control steps; the plant publishes `steps + 1` states.
    pub steps: u32,
    /// Torque limit per joint (N·m); the first `dof` are used.
    pub torque_limit: [f64; MAX_DOF],
    /// Initial joint positions, lane-major (rad).
    pub q0: [f64; MAX_LANE_DOF],
    /// Initial joint velocities, lane-major (rad/s).
    pub qd0: [f64; MAX_LANE_DOF],
    /// 1: every lane runs its own plant variant, [`EpisodeSpec::variant`]; 0: every lane
    /// the nominal plant (`variant` unused). A plant or controller that cannot apply
    /// variants refuses an episode with 1 ([`PlantStatus::VariantsUnsupported`],
    /// [`WorkerStatus::VariantsUnsupported`]): it never runs the nominal plant instead.
    pub variants: u32,
    /// Reserved, 0.
    pub reserved: u32,
    /// Each lane's variant (the first `lanes`), when [`EpisodeSpec::variants`] is 1.
    pub variant: [LaneVariant; MAX_LANES],
}

/// One lane's plant variant ([`EpisodeSpec::variant`]): the plant applies the arm's part
/// (payload, scales of link masses, damping, armature and torque limits), the controller
/// the sensors' (noise, delay). All zero is not the nominal plant (the scales would be 0):
/// a nominal lane has every scale 1.
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[repr(C)]
#[type_name("cosim.v4.LaneVariant")]
pub struct LaneVariant {
    /// Payload at the tool (kg), >= 0.
    pub payload_mass: f64,
    /// The payload's centre relative to the tool point, in the last link's axes (m).
    pub payload_com: [f64; 3],
    /// Standard deviation of the noise on measured joint angles (rad), >= 0.
    pub noise_q: f64,
    /// Standard deviation of the noise on measured joint rates (rad/s), >= 0.
    pub noise_qd: f64,
    /// Seed of the lane's noise.
    pub noise_seed: u64,
    /// Control periods between a measurement and the torque computed from it, up to
    /// [`MAX_DELAY`].
    pub delay: u32,
    /// The variant's index in the study's table (for logs and the hosts' wire).
    pub index: u32,
    /// Scale of each link's mass and inertia (the first `dof`), > 0.
    pub mass_scale: [f64; MAX_DOF],
    /// Scale of each joint's viscous damping, > 0.
    pub damping_scale: [f64; MAX_DOF],
    /// Scale of each joint's armature, > 0.
    pub armature_scale: [f64; MAX_DOF],
    /// Scale of each joint's torque limit (the plant's drive), > 0.
    pub torque_scale: [f64; MAX_DOF],
}

/// Most control periods of loop delay a [`LaneVariant`] may ask for.
pub const MAX_DELAY: u32 = 16;

impl LaneVariant {
    /// The nominal plant: every scale 1, no payload, no noise, no delay.
    pub fn nominal() -> Self {
        Self {
            mass_scale: [1.0; MAX_DOF],
            damping_scale: [1.0; MAX_DOF],
            armature_scale: [1.0; MAX_DOF],
            torque_scale: [1.0; MAX_DOF],
            ..Zeroable::zeroed()
        }
    }

    /// Checks the fields the first `dof` joints use: finite, scales in (0, 100], a payload
    /// in [0, 10^4] kg within 10 m of the tool, noise in [0, 10], a delay up to
    /// [`MAX_DELAY`].
    pub fn check(&self, dof: usize) -> Result<(), String> {
        let dof = dof.min(MAX_DOF);
        let scales = [
            ("mass", &self.mass_scale),
            ("damping", &self.damping_scale),
            ("armature", &self.armature_scale),
            ("torque-limit", &self.torque_scale),
        ];
        for (what, s) in scales {
            if let Some(v) = s[..dof].iter().find(|v| !(**v > 0.0 && **v <= 100.0)) {
                return Err(format!(
                    "variant {}: {what} scale {v} is not in (0, 100]",
                    self.index
                ));
            }
        }
        let payload = (0.0..=1e4).contains(&self.payload_mass)
            && self.payload_com.iter().all(|c| c.abs() <= 10.0);
        if !payload {
            return Err(format!(
                "variant {}: payload {} kg at {:?} m is out of range",
                self.index, self.payload_mass, self.payload_com
            ));
        }
        let noise = (0.0..=10.0).contains(&self.noise_q) && (0.0..=10.0).contains(&self.noise_qd);
        if !noise {
            return Err(format!(
                "variant {}: noise {} rad, {} rad/s is out of range",
                self.index, self.noise_q, self.noise_qd
            ));
        }
        if self.delay > MAX_DELAY {
            return Err(format!(
                "variant {}: a delay of {} periods is more than {MAX_DELAY}",
                self.index, self.delay
            ));
        }
        Ok(())
    }

    /// Whether the sensors are ideal (no noise, no delay).
    pub fn ideal_sensing(&self) -> bool {
        self.noise_q == 0.0 && self.noise_qd == 0.0 && self.delay == 0
    }
}

/// Plant -> controller: the state of every lane after `step` control steps.
#[derive(Clone, Copy, Debug, ZeroCopySend, Pod, Zeroable)]
#[repr(C)]
#[type_name("cosim.v4.StateBatch")]
pub struct StateBatch {
    /// Episode this state belongs to.
    pub episode: u64,
    /// Number of control steps applied so far (0 = the initial state).
    pub step: u64,
    /// Simulated time `step * dt` (s).
    pub t: f64,
    /// Number of lanes.
    pub lanes: u32,
    /// Number of joints.
    pub dof: u32,
    /// [`PlantStatus`] as `u32`; not `Ok` ends the episode.
    pub status: u32,
    /// 1 if [`StateBatch::sin_cos`] holds the sines and cosines of every lane's joint
    /// angles, 0 if not (a plant that does not have them at hand leaves it 0).
    pub joint_sin_cos: u32,
    /// Joint positions, lane-major (rad).
    pub q: [f64; MAX_LANE_DOF],
    /// Joint velocities, lane-major (rad/s).
    pub qd: [f64; MAX_LANE_DOF],
    /// While [`StateBatch::joint_sin_cos`] is 1: `sin` then `cos` of each joint's
    /// `q + theta_offset` (its D-H row's offset, 0 for an origin placement), as
    /// `f64::sin_cos` gives them, lane-major pairs (lane `l`, joint `j` at
    /// `2 (l * dof + j)`). The rigid-body plant computes them for its next step anyway; the
    /// controller's tool-path check then needs no trigonometry of its own.
    pub sin_cos: [f64; 2 * MAX_LANE_DOF],
}

/// Controller -> plant: the torques to hold over `[t_step, t_step+1)`.
#[derive(Clone, Copy, Debug, ZeroCopySend, Pod, Zeroable)]
#[repr(C)]
#[type_name("cosim.v4.TorqueBatch")]
pub struct TorqueBatch {
    /// Episode this command belongs to.
    pub episode: u64,
    /// Control step `k` this torque is applied over.
    pub step: u64,
    /// Number of lanes.
    pub lanes: u32,
    /// Number of joints.
    pub dof: u32,
    /// Joint torques, lane-major (N·m).
    pub tau: [f64; MAX_LANE_DOF],
}

/// Header of the coordinator -> controller parameter sample; the payload is a `[f64]` of
/// `lanes * n_params` values, lane-major.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[repr(C)]
#[type_name("cosim.v4.ParamsHeader")]
pub struct ParamsHeader {
    /// Episode the parameters are for.
    pub episode: u64,
    /// Number of lanes.
    pub lanes: u32,
    /// Parameters per lane.
    pub n_params: u32,
    /// Controller kind the controller process must build (a controller-defined code).
    pub controller: u32,
    /// Controller-defined layout flags (e.g. which parameter groups are present).
    pub layout: u32,
}

/// Header of the reference trajectory sample; the payload is a `[f64]` of
/// `(steps + 1) * dof * 2` values: for each sample k, `q_ref[k][0..dof]` then
/// `qd_ref[k][0..dof]`; then `kinematics` values: the arm's kinematic chain, with which
/// the controller measures how far the tool strays from the reference path (0 values: no
/// tool measures).
#[derive(Clone, Copy, Debug, Default, ZeroCopySend, Pod, Zeroable)]
#[repr(C)]
#[type_name("cosim.v4.ReferenceHeader")]
pub struct ReferenceHeader {
    /// Tag that episodes name in [`EpisodeSpec::reference`].
    pub tag: u64,
    /// Sample period (s), equal to the control period.
    pub dt: f64,
    /// Number of steps; there are `steps + 1` samples.
    pub steps: u32,
    /// Number of joints.
    pub dof: u32,
    /// Number of kinematics values after the samples (0 to [`MAX_KINEMATICS`]).
    pub kinematics: u32,
    /// Reserved, 0.
    pub reserved: u32,
}

/// Controller -> coordinator: the outcome of one episode.
#[derive(Clone, Copy, Debug, ZeroCopySend, Pod, Zeroable)]
#[repr(C)]
#[type_name("cosim.v4.EpisodeResult")]
pub struct EpisodeResult {
    /// Episode this result belongs to.
    pub episode: u64,
    /// Number of lanes.
    pub lanes: u32,
    /// Objectives per lane.
    pub n_objectives: u32,
    /// [`WorkerStatus`] as `u32`: `Ok`, or why the whole episode failed.
    pub status: u32,
    /// For a failed episode: the control step at which it failed.
    pub fail_step: u32,
    /// For a failed episode: a status-specific detail (see [`WorkerStatus`]).
    pub detail: u32,
    /// Reserved, 0.
    pub reserved: u32,
    /// [`LaneStatus`] of each lane as `u32`.
    pub lane_status: [u32; MAX_LANES],
    /// Objectives, lane-major (`lane * n_objectives + i`).
    pub objectives: [f64; MAX_LANES * MAX_OBJECTIVES],
}

/// How one lane ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum LaneStatus {
    /// Ran to the end.
    Ok = 0,
    /// The plant state turned non-finite; objectives hold the penalty.
    Diverged = 1,
}

impl LaneStatus {
    /// Decodes a wire value.
    pub fn from_wire(v: u32) -> Option<Self> {
        match v {
            0 => Some(Self::Ok),
            1 => Some(Self::Diverged),
            _ => None,
        }
    }
}

/// Status a plant puts in its [`StateBatch`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum PlantStatus {
    /// Normal state.
    Ok = 0,
    /// The episode asks for a different number of joints than the plant has.
    DofMismatch = 1,
    /// The episode asks for more lanes than the plant can hold, or zero.
    BadLanes = 2,
    /// A torque sample had the wrong episode, step, lanes or dof.
    BadTorque = 3,
    /// The plant failed internally.
    Internal = 4,
    /// The episode spec was malformed (a field out of range: lanes, joints, steps, dt,
    /// gravity).
    BadSpec = 5,
    /// The episode asks for a gravity ([`EpisodeSpec::gravity`], not zero) that the plant
    /// cannot apply.
    GravityUnsupported = 6,
    /// The episode gives its lanes plant variants ([`EpisodeSpec::variants`]) that the
    /// plant cannot apply.
    VariantsUnsupported = 7,
}

impl PlantStatus {
    /// Decodes a wire value.
    pub fn from_wire(v: u32) -> Option<Self> {
        match v {
            0 => Some(Self::Ok),
            1 => Some(Self::DofMismatch),
            2 => Some(Self::BadLanes),
            3 => Some(Self::BadTorque),
            4 => Some(Self::Internal),
            5 => Some(Self::BadSpec),
            6 => Some(Self::GravityUnsupported),
            7 => Some(Self::VariantsUnsupported),
            _ => None,
        }
    }
}

/// Status of a whole episode in an [`EpisodeResult`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum WorkerStatus {
    /// Every lane ran (some may have diverged).
    Ok = 0,
    /// The plant sent no state in time but is alive.
    PlantTimeout = 1,
    /// The plant process is gone.
    PlantDead = 2,
    /// The plant sent a malformed state (episode, step, lanes or dof wrong).
    BadState = 3,
    /// The plant reported a [`PlantStatus`] other than `Ok`; [`EpisodeResult::detail`]
    /// holds it.
    PlantRefused = 4,
    /// The parameters were malformed or did not decode into a controller.
    BadParams = 5,
    /// The controller has no reference trajectory with the episode's tag.
    NoReference = 6,
    /// The plant's number of joints differs from the episode's; [`EpisodeResult::detail`]
    /// holds the plant's.
    DofMismatch = 7,
    /// The episode spec was malformed (a field out of range: lanes, joints, steps, dt).
    BadSpec = 8,
    /// The plant sent no state in time and no iceoryx2 node of the plant's name exists:
    /// its process died and was cleaned up, or it runs under another node name.
    PlantAbsent = 9,
    /// The episode gives its lanes variants ([`EpisodeSpec::variants`]) whose sensor part
    /// (noise, delay) the controller cannot apply.
    VariantsUnsupported = 10,
}

impl WorkerStatus {
    /// Decodes a wire value.
    pub fn from_wire(v: u32) -> Option<Self> {
        match v {
            0 => Some(Self::Ok),
            1 => Some(Self::PlantTimeout),
            2 => Some(Self::PlantDead),
            3 => Some(Self::BadState),
            4 => Some(Self::PlantRefused),
            5 => Some(Self::BadParams),
            6 => Some(Self::NoReference),
            7 => Some(Self::DofMismatch),
            8 => Some(Self::BadSpec),
            9 => Some(Self::PlantAbsent),
            10 => Some(Self::VariantsUnsupported),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_have_no_implicit_padding() {
        assert_eq!(std::mem::size_of::<Hello>(), 24 + NAME_LEN);
        assert_eq!(
            std::mem::size_of::<EpisodeSpec>(),
            8 * 3
                + 8 * 3
                + 4 * 4
                + 8 * MAX_DOF
                + 2 * 8 * MAX_LANE_DOF
                + 4 * 2
                + MAX_LANES * std::mem::size_of::<LaneVariant>()
        );
        assert_eq!(
            std::mem::size_of::<LaneVariant>(),
            8 * 7 + 4 * 2 + 4 * 8 * MAX_DOF
        );
        // The gravity sits right after dt, where a C or ctypes mirror puts it.
        assert_eq!(std::mem::offset_of!(EpisodeSpec, gravity), 24);
        assert_eq!(std::mem::offset_of!(EpisodeSpec, command), 48);
        assert_eq!(
            std::mem::size_of::<StateBatch>(),
            8 * 3 + 4 * 4 + 4 * 8 * MAX_LANE_DOF
        );
        assert_eq!(
            std::mem::size_of::<TorqueBatch>(),
            8 * 2 + 4 * 2 + 8 * MAX_LANE_DOF
        );
        assert_eq!(
            std::mem::size_of::<EpisodeResult>(),
            8 + 4 * 6 + 4 * MAX_LANES + 8 * MAX_LANES * MAX_OBJECTIVES
        );
    }

    /// The iceoryx2 type name of `T`, and the name it must have: `cosim.v<PROTOCOL_VERSION>.`
    /// followed by the Rust type's own name.
    fn names<T: ZeroCopySend>() -> (&'static str, String) {
        // SAFETY: `type_name` only returns the string given to the derive.
        let wire = unsafe { <T as ZeroCopySend>::type_name() };
        let rust = std::any::type_name::<T>()
            .rsplit("::")
            .next()
            .unwrap_or_default();
        (wire, format!("cosim.v{PROTOCOL_VERSION}.{rust}"))
    }

    /// The version lives in [`PROTOCOL_VERSION`] and, because the derive takes only a
    /// literal, in each `#[type_name]`: this keeps every one of them in step with it. The
    /// processes of a run come from one build, so one version for all types is enough;
    /// version 2 added `EpisodeSpec::gravity`, `ReferenceHeader::kinematics` and the
    /// per-joint values of `EpisodeResult`; version 3 the lanes' plant variants
    /// (`EpisodeSpec::variants`, `LaneVariant`); version 4 the joints' sines and cosines
    /// in `StateBatch` (`joint_sin_cos`, `sin_cos`).
    #[test]
    fn every_type_name_carries_the_protocol_version() {
        let all = [
            names::<Hello>(),
            names::<EpisodeSpec>(),
            names::<StateBatch>(),
            names::<TorqueBatch>(),
            names::<ParamsHeader>(),
            names::<ReferenceHeader>(),
            names::<EpisodeResult>(),
            names::<LaneVariant>(),
        ];
        for (wire, expected) in all {
            assert_eq!(wire, expected);
        }
    }

    #[test]
    fn zeroed_values_are_all_zero() {
        let r = crate::zeroed_box::<EpisodeResult>();
        assert!(bytemuck::bytes_of(&*r).iter().all(|&b| b == 0));
    }

    #[test]
    fn hello_name_round_trips_and_truncates() {
        assert_eq!(Hello::new(Role::Plant, 0, 1, "arm").name(), "arm");
        let long = "x".repeat(100);
        assert_eq!(Hello::new(Role::Plant, 0, 1, &long).name().len(), NAME_LEN);
    }
}
