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
    reserved: u32,
    q: [f64; cosim_bus::MAX_LANE_DOF],
    qd: [f64; cosim_bus::MAX_LANE_DOF],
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

/// The single-joint rapier plant that aborts in its first episode if `marker` is absent.
struct CrashOnce {
    inner: cosim_plant::RapierArm,
    marker: std::path::PathBuf,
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
    fn reset_lane(&mut self, lane: usize, q0: &[f64], qd0: &[f64]) {
        self.inner.reset_lane(lane, q0, qd0)
    }
    fn step(&mut self, tau: &[f64], dt: f64) {
        self.steps += 1;
        if self.steps == 100
            && std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&self.marker)
                .is_ok()
        {
            std::process::abort();
        }
        self.inner.step(tau, dt)
    }
    fn read_state(&self, q: &mut [f64], qd: &mut [f64]) {
        self.inner.read_state(q, qd)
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
        "crash-once" => {
            let Some(marker) = std::env::args().skip_while(|a| a != "--marker").nth(1) else {
                eprintln!("fault_plant: crash-once needs --marker FILE");
                return ExitCode::from(2);
            };
            let inner = match cosim_plant::RapierArm::new(
                cosim_plant::model::ArmModel::single_joint(),
                cosim_plant::RapierOptions::default(),
            ) {
                Ok(p) => p,
                Err(e) => {
                    eprintln!("fault_plant: {e}");
                    return ExitCode::from(2);
                }
            };
            let plant = CrashOnce {
                inner,
                marker: marker.into(),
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
        other => {
            eprintln!("fault_plant: unknown --mode {other:?}; use old-protocol, mute, stall or crash-once");
            ExitCode::from(2)
        }
    }
}
