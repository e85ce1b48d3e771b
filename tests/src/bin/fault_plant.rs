//! A deliberately faulty plant for the end-to-end tests.
//!
//! - `--mode old-protocol`: built against another wire-protocol version: it opens the
//!   state service with a type named `cosim.v0.StateBatch`; iceoryx2 refuses, and the
//!   process reports that and exits 2, as a real mismatched build would.
//! - `--mode mute`: never announces itself (stuck before its first sample).
//! - `--mode stall`: announces itself as a 1-DOF plant, then never answers an episode.
//! - `--mode crash-once --marker FILE`: the built-in single-joint plant, except that the
//!   first process to start an episode (the one that finds no FILE) creates FILE and
//!   aborts mid-episode, as a crashing plant would; its successors run normally.
//! - `--mode killed-at-start-once --marker FILE`: the built-in single-joint plant, except
//!   that the first process to start (the one that finds no FILE) creates FILE and kills
//!   itself with SIGKILL before it announces itself, as a plant killed from outside
//!   while it comes up would be; its successors run normally.
//! - `--mode renamed`: announces itself as a 1-DOF plant from an iceoryx2 node named
//!   `not-a-cosim-plant` (not `cosim-plant-w<worker>`), then never answers an episode.
//! - `--mode crash-on-torque`: the built-in single-joint plant, except that it aborts at
//!   step 100 of an episode in which a lane's torque, as a bit pattern, is a multiple of
//!   5: as a plant that crashes on some particles' parameters would, every time they run.
//! - `--mode bad-state-once --field F --marker FILE`: the built-in single-joint plant,
//!   except that the first process to reach step 100 of an episode (the one that finds no
//!   FILE) creates FILE and also publishes, from a second publisher, a state for the next
//!   step with one field out of range: `lanes` (999 lanes), `dof` (99 joints), `step`
//!   (the largest step), `episode` (a later episode) or `t` (NaN time).

use cosim_bus::shm::ServeOptions;
use cosim_bus::{Channel, EpisodeSpec, PlantStatus};
use cosim_plant::Plant;
use iceoryx2::prelude::*;
use std::process::ExitCode;
use std::time::Duration;

/// Same layout as the current `StateBatch`, other protocol version.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
#[type_name("cosim.v0.StateBatch")]
struct OldStateBatch {
    episode: u64,
    step: u64,
    t: f64,
    lanes: u32,
    dof: u32,
    status: u32,
    joint_sin_cos: u32,
    q: [f64; cosim_bus::MAX_LANE_DOF],
    qd: [f64; cosim_bus::MAX_LANE_DOF],
    sin_cos: [f64; 2 * cosim_bus::MAX_LANE_DOF],
}

struct Stall;

impl Plant for Stall {
    fn dof(&self) -> usize {
        1
    }
    fn name(&self) -> String {
        "stall".into()
    }
    fn set_lanes(&mut self, _lanes: usize) -> Result<(), PlantStatus> {
        // Never returns: a plant hung in its reset.
        loop {
            std::thread::sleep(Duration::from_secs(3600));
        }
    }
    fn reset_lane(&mut self, _lane: usize, _q0: &[f64], _qd0: &[f64]) {}
    fn step(&mut self, _tau: &[f64], _dt: f64) {}
    fn read_state(&self, _q: &mut [f64], _qd: &mut [f64]) {}
}

/// The plant `cosim plant --arm single-joint` runs: the default engine, one step per
/// control period.
fn builtin_single_joint() -> Result<cosim_plant::EnginePlant, String> {
    cosim_plant::EnginePlant::new(
        cosim_plant::PlantEngine::default(),
        cosim_model::model::ArmModel::single_joint(),
        cosim_plant::EngineOptions::default(),
    )
    .map_err(|e| e.to_string())
}

/// The built-in single-joint plant (the default engine) that aborts in its first episode if `marker` is absent
/// (or, with no marker, on every episode where a torque's bits are a multiple of 5).
struct CrashOnce {
    inner: cosim_plant::EnginePlant,
    marker: Option<std::path::PathBuf>,
    steps: usize,
}

impl Plant for CrashOnce {
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    fn name(&self) -> String {
        self.inner.name()
    }
    fn set_lanes(&mut self, lanes: usize) -> Result<(), PlantStatus> {
        self.steps = 0;
        self.inner.set_lanes(lanes)
    }
    fn set_gravity(&mut self, gravity: [f64; 3]) -> Result<(), PlantStatus> {
        self.inner.set_gravity(gravity)
    }
    fn reset_lane(&mut self, lane: usize, q0: &[f64], qd0: &[f64]) {
        self.inner.reset_lane(lane, q0, qd0)
    }
    fn step(&mut self, tau: &[f64], dt: f64) {
        self.steps += 1;
        let crash = self.steps == 100
            && match &self.marker {
                Some(marker) => std::fs::OpenOptions::new()
                    .write(true)
                    .create_new(true)
                    .open(marker)
                    .is_ok(),
                None => tau.iter().any(|t| t.to_bits() % 5 == 0),
            };
        if crash {
            std::process::abort();
        }
        self.inner.step(tau, dt)
    }
    fn read_state(&self, q: &mut [f64], qd: &mut [f64]) {
        self.inner.read_state(q, qd)
    }
}

/// The single-joint plant that, once, also sends a state with a bad field.
struct BadStateOnce {
    inner: cosim_plant::PlantAdapter<cosim_plant::EnginePlant>,
    field: String,
    marker: std::path::PathBuf,
    spec: Option<(u64, u32, f64)>,
    steps: u64,
    publisher: iceoryx2::port::publisher::Publisher<ipc::Service, cosim_bus::StateBatch, ()>,
    _node: Node<ipc::Service>,
}

impl cosim_bus::PlantNode for BadStateOnce {
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    fn name(&self) -> String {
        self.inner.name()
    }
    fn begin(&mut self, spec: &EpisodeSpec) -> Result<(), PlantStatus> {
        self.spec = Some((spec.episode, spec.lanes, spec.dt));
        self.steps = 0;
        self.inner.begin(spec)
    }
    fn write_state(&self, q: &mut [f64], qd: &mut [f64]) {
        self.inner.write_state(q, qd)
    }
    fn advance(&mut self, tau: &[f64]) -> Result<(), PlantStatus> {
        self.steps += 1;
        let result = self.inner.advance(tau);
        if self.steps == 100
            && std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&self.marker)
                .is_ok()
        {
            let (episode, lanes, dt) = self.spec.unwrap_or_default();
            let step = self.steps;
            let field = self.field.clone();
            let sent = self.publisher.loan_uninit().map(|sample| {
                let mut s = cosim_bus::zeroed_box::<cosim_bus::StateBatch>();
                s.episode = episode;
                s.step = step;
                s.t = step as f64 * dt;
                s.lanes = lanes;
                s.dof = 1;
                match field.as_str() {
                    "lanes" => s.lanes = 999,
                    "dof" => s.dof = 99,
                    "step" => s.step = u64::MAX,
                    "episode" => s.episode = episode + 1,
                    _ => s.t = f64::NAN,
                }
                let _ = sample.write_payload(*s).send();
            });
            if let Err(e) = sent {
                eprintln!("fault_plant: could not send the bad state: {e:?}");
            }
        }
        result
    }
}

/// Opens worker `opts.worker`'s state service as a second publisher, with the settings
/// the coordinator created it with.
fn bad_state_once(opts: &ServeOptions, field: String, marker: String) -> Result<(), String> {
    let ns = &opts.namespace;
    let node = NodeBuilder::new()
        .name(&NodeName::new("cosim-fault-injector").map_err(|e| format!("{e:?}"))?)
        .config(&ns.iox_config())
        .create::<ipc::Service>()
        .map_err(|e| format!("node: {e:?}"))?;
    let publisher =
        open_publisher::<cosim_bus::StateBatch>(&node, &ns.service(opts.worker, Channel::State))?;
    let arm = builtin_single_joint()?;
    let mut plant = BadStateOnce {
        inner: cosim_plant::PlantAdapter::new(arm),
        field,
        marker: marker.into(),
        spec: None,
        steps: 0,
        publisher,
        _node: node,
    };
    cosim_bus::shm::serve_plant(&mut plant, opts).map_err(|e| e.to_string())
}

/// A publisher on the existing per-worker service `name`, opened by hand with the
/// settings the coordinator created it with (a mismatch fails to open, loudly).
fn open_publisher<T: std::fmt::Debug + ZeroCopySend + 'static>(
    node: &Node<ipc::Service>,
    name: &str,
) -> Result<iceoryx2::port::publisher::Publisher<ipc::Service, T, ()>, String> {
    node.service_builder(&ServiceName::new(name).map_err(|e| format!("{e:?}"))?)
        .publish_subscribe::<T>()
        .max_publishers(2)
        .max_subscribers(4)
        .max_nodes(8)
        .history_size(0)
        .subscriber_max_buffer_size(4)
        .subscriber_max_borrowed_samples(2)
        .open()
        .map_err(|e| format!("cannot open service {name}: {e:?}"))?
        .publisher_builder()
        .create()
        .map_err(|e| format!("cannot publish on {name}: {e:?}"))
}

/// Says hello as a plant from a node of the wrong name, then stays silent.
fn renamed(opts: &ServeOptions) -> Result<(), String> {
    let ns = &opts.namespace;
    let w = opts.worker;
    let node = NodeBuilder::new()
        .name(&NodeName::new("not-a-cosim-plant").map_err(|e| format!("{e:?}"))?)
        .config(&ns.iox_config())
        .create::<ipc::Service>()
        .map_err(|e| format!("node: {e:?}"))?;
    let hello = open_publisher::<cosim_bus::Hello>(&node, &ns.service(w, Channel::Hello))?;
    let wake = ns.service(w, Channel::WakeCoordinator);
    let notifier = node
        .service_builder(&ServiceName::new(&wake).map_err(|e| format!("{e:?}"))?)
        .event()
        .max_notifiers(8)
        .max_listeners(2)
        .max_nodes(8)
        .open()
        .map_err(|e| format!("cannot open service {wake}: {e:?}"))?
        .notifier_builder()
        .create()
        .map_err(|e| format!("cannot notify on {wake}: {e:?}"))?;
    let h = cosim_bus::Hello::new(cosim_bus::Role::Plant, w.0, 1, "renamed");
    hello
        .send_copy(h)
        .map_err(|e| format!("cannot send the hello: {e:?}"))?;
    notifier
        .notify()
        .map_err(|e| format!("cannot notify: {e:?}"))?;
    loop {
        if node.wait(Duration::from_millis(100)).is_err() {
            return Ok(());
        }
    }
}

fn old_protocol(opts: &ServeOptions) -> Result<(), String> {
    let ns = &opts.namespace;
    let node = NodeBuilder::new()
        .config(&ns.iox_config())
        .create::<ipc::Service>()
        .map_err(|e| format!("node: {e:?}"))?;
    let name = ns.service(opts.worker, Channel::State);
    let service_name = ServiceName::new(&name).map_err(|e| format!("{e:?}"))?;
    node.service_builder(&service_name)
        .publish_subscribe::<OldStateBatch>()
        .open_or_create()
        .map_err(|e| {
            format!("cannot open service {name}: {e:?} (this plant speaks protocol v0)")
        })?;
    Ok(())
}

fn main() -> ExitCode {
    let mode = std::env::args()
        .skip_while(|a| a != "--mode")
        .nth(1)
        .unwrap_or_default();
    let opts = match ServeOptions::from_env() {
        Ok(o) => o,
        Err(e) => {
            eprintln!("fault_plant: {e}");
            return ExitCode::from(2);
        }
    };
    let _ = std::mem::size_of::<EpisodeSpec>();
    match mode.as_str() {
        "old-protocol" => match old_protocol(&opts) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("fault_plant: error: {e}");
                ExitCode::from(2)
            }
        },
        "mute" => loop {
            std::thread::sleep(Duration::from_secs(3600));
        },
        "stall" => match cosim_plant::serve(Stall, &opts) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("fault_plant: error: {e}");
                ExitCode::from(2)
            }
        },
        "crash-once" | "crash-on-torque" | "killed-at-start-once" => {
            let marker = std::env::args().skip_while(|a| a != "--marker").nth(1);
            if mode != "crash-on-torque" && marker.is_none() {
                eprintln!("fault_plant: {mode} needs --marker FILE");
                return ExitCode::from(2);
            }
            if let Some(m) = marker.as_ref().filter(|_| mode == "killed-at-start-once") {
                if std::fs::OpenOptions::new()
                    .write(true)
                    .create_new(true)
                    .open(m)
                    .is_ok()
                {
                    // SAFETY: kill(2) on this process; no memory is involved.
                    unsafe {
                        libc::kill(libc::getpid(), libc::SIGKILL);
                    }
                }
            }
            let inner = match builtin_single_joint() {
                Ok(p) => p,
                Err(e) => {
                    eprintln!("fault_plant: {e}");
                    return ExitCode::from(2);
                }
            };
            if mode == "killed-at-start-once" {
                return match cosim_plant::serve(inner, &opts) {
                    Ok(()) => ExitCode::SUCCESS,
                    Err(e) => {
                        eprintln!("fault_plant: error: {e}");
                        ExitCode::from(2)
                    }
                };
            }
            let plant = CrashOnce {
                inner,
                marker: marker.filter(|_| mode == "crash-once").map(Into::into),
                steps: 0,
            };
            match cosim_plant::serve(plant, &opts) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("fault_plant: error: {e}");
                    ExitCode::from(2)
                }
            }
        }
        "renamed" => match renamed(&opts) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("fault_plant: error: {e}");
                ExitCode::from(2)
            }
        },
        "bad-state-once" => {
            let field = std::env::args()
                .skip_while(|a| a != "--field")
                .nth(1)
                .unwrap_or_default();
            let Some(marker) = std::env::args().skip_while(|a| a != "--marker").nth(1) else {
                eprintln!("fault_plant: bad-state-once needs --marker FILE");
                return ExitCode::from(2);
            };
            match bad_state_once(&opts, field, marker) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("fault_plant: error: {e}");
                    ExitCode::from(2)
                }
            }
        }
        other => {
            eprintln!("fault_plant: unknown --mode {other:?}; use old-protocol, mute, stall, renamed, crash-once, killed-at-start-once, crash-on-torque or bad-state-once");
            ExitCode::from(2)
        }
    }
}
