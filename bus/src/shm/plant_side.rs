//! A worker's plant process: serve a [`PlantNode`] over iceoryx2.

use super::ports::{self, send_in_place, Pub};
use super::wait::{check_termination, wait_for};
use super::ServeOptions;
use crate::error::ExchangeError;
use crate::exchange::PlantNode;
use crate::names::{Channel, WorkerId};
use crate::wire::{
    check_lane_count, Command, EpisodeSpec, Hello, PlantStatus, Role, StateBatch, TorqueBatch,
};
use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::ipc::Service as Ipc;
use std::time::{Duration, Instant};

/// Serves `plant` as the plant of `opts.worker` until a shutdown command, a termination
/// signal, or (with `exit_with_parent`) the parent's death.
///
/// Protocol per episode: receive [`EpisodeSpec`], reset, publish state 0; then for each
/// step receive the [`TorqueBatch`] of that step and publish the next [`StateBatch`]. A
/// refused episode (wrong DOF, bad lane count, malformed torque) is reported in the
/// state's `status` field and abandoned; the process goes on serving.
pub fn serve_plant<P: PlantNode>(plant: &mut P, opts: &ServeOptions) -> Result<(), ExchangeError> {
    let w = opts.worker;
    let p = PlantPorts::open(opts)?;
    let dof = plant.dof();
    if dof == 0 || dof > crate::MAX_DOF {
        return Err(ExchangeError::Invalid(format!(
            "the plant has {dof} joints; a cosim plant has 1 to {}",
            crate::MAX_DOF
        )));
    }
    send_in_place(&p.hello, "hello", |h| {
        *h = Hello::new(Role::Plant, w.0, dof as u32, &plant.name())
    })?;
    ports::notify(&p.wake_coordinator, "hello")?;
    tracing::debug!(worker = w.0, dof, "plant serving");

    let parent = std::os::unix::process::parent_id();
    loop {
        let Some(spec) = await_episode(&p.node, &p.wake_me, &p.episodes, opts, parent)? else {
            return Ok(());
        };
        let spec: &EpisodeSpec = spec.payload();
        if let Err(status) = admit_episode(plant, spec, dof, w) {
            publish_state(&p.states, spec, 0, dof, status, |_, _, _| false)?;
            ports::notify(&p.wake_controller, "state")?;
            continue;
        }
        if run_episode(plant, spec, dof, &p, opts)? == EpisodeEnd::Interrupted {
            return Ok(());
        }
    }
}

/// The plant process's node and ports. The fields are in the reverse order of opening,
/// so that they drop in the order the locals of one function would: every port before
/// the node.
struct PlantPorts {
    wake_coordinator: Notifier<Ipc>,
    wake_controller: Notifier<Ipc>,
    wake_me: Listener<Ipc>,
    hello: Pub<Hello>,
    states: Pub<StateBatch>,
    torques: ports::Sub<TorqueBatch>,
    episodes: ports::Sub<EpisodeSpec>,
    node: Node<Ipc>,
}

impl PlantPorts {
    /// Opens the node of `opts.worker`'s plant and every port it uses.
    fn open(opts: &ServeOptions) -> Result<Self, ExchangeError> {
        let (ns, w) = (&opts.namespace, opts.worker);
        let node = ports::node(ns, "plant", w, true)?;
        let episodes = ports::subscriber::<EpisodeSpec>(&node, ns, w, Channel::Episode)?;
        let torques = ports::subscriber::<TorqueBatch>(&node, ns, w, Channel::Torque)?;
        let states = ports::publisher::<StateBatch>(&node, ns, w, Channel::State)?;
        let hello = ports::publisher::<Hello>(&node, ns, w, Channel::Hello)?;
        let wake_me = ports::listener(&node, ns, w, Channel::WakePlant)?;
        let wake_controller = ports::notifier(&node, ns, w, Channel::WakeController)?;
        let wake_coordinator = ports::notifier(&node, ns, w, Channel::WakeCoordinator)?;
        Ok(Self {
            wake_coordinator,
            wake_controller,
            wake_me,
            hello,
            states,
            torques,
            episodes,
            node,
        })
    }
}

/// Begins episode `spec` on `plant`, or says why the plant refuses it: a different joint
/// count, a bad lane count, a bad spec (logged), or whatever [`PlantNode::begin`] refuses.
fn admit_episode<P: PlantNode>(
    plant: &mut P,
    spec: &EpisodeSpec,
    dof: usize,
    w: WorkerId,
) -> Result<(), PlantStatus> {
    if spec.dof as usize != dof {
        return Err(PlantStatus::DofMismatch);
    }
    if check_lane_count(spec.lanes as usize).is_err() {
        return Err(PlantStatus::BadLanes);
    }
    if let Err(why) = crate::check_spec(spec) {
        tracing::warn!(
            worker = w.0,
            episode = spec.episode,
            "episode refused: {why}"
        );
        return Err(PlantStatus::BadSpec);
    }
    crate::plant_takes(spec, plant)?;
    plant.begin(spec)
}

/// How [`run_episode`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum EpisodeEnd {
    /// Every step ran, or the episode was abandoned (no torque in time, a malformed
    /// torque, a refused step): serve the next.
    Finished,
    /// A termination signal arrived mid-episode: stop serving.
    Interrupted,
}

/// Runs the lock-step of episode `spec` (begun): publishes state 0, then for each step
/// waits for its torque, advances and publishes the next state; a step that cannot run
/// abandons the episode (its state says why, where there is one to send).
fn run_episode<P: PlantNode>(
    plant: &mut P,
    spec: &EpisodeSpec,
    dof: usize,
    p: &PlantPorts,
    opts: &ServeOptions,
) -> Result<EpisodeEnd, ExchangeError> {
    let (ns, w) = (&opts.namespace, opts.worker);
    let lanes = spec.lanes as usize;
    let n = lanes * dof;
    publish_state(&p.states, spec, 0, dof, PlantStatus::Ok, |q, qd, sc| {
        plant.write_state(q, qd);
        plant.write_joint_sin_cos(sc)
    })?;
    ports::notify(&p.wake_controller, "state")?;
    for k in 0..spec.steps as u64 {
        let deadline = Instant::now() + opts.step_timeout;
        let got = wait_for(
            &p.wake_me,
            opts.wait,
            deadline,
            || recv(&p.torques, "torque"),
            || check_termination(&p.node),
        );
        let torque = match got {
            Ok(Some(t)) => t,
            Ok(None) => {
                let peer = ns.node_name("controller", w);
                tracing::warn!(worker = w.0, step = k, state = ?super::peer_state(ns, &peer), "no torque in time; episode abandoned");
                break;
            }
            Err(ExchangeError::Interrupted) => return Ok(EpisodeEnd::Interrupted),
            Err(e) => return Err(e),
        };
        let t: &TorqueBatch = torque.payload();
        if t.episode != spec.episode
            || t.step != k
            || t.lanes as usize != lanes
            || t.dof as usize != dof
        {
            tracing::warn!(
                worker = w.0,
                step = k,
                "malformed torque sample; episode abandoned"
            );
            publish_state(
                &p.states,
                spec,
                k + 1,
                dof,
                PlantStatus::BadTorque,
                |_, _, _| false,
            )?;
            ports::notify(&p.wake_controller, "state")?;
            break;
        }
        let advanced = plant.advance(&t.tau[..n]);
        drop(torque);
        if let Err(status) = advanced {
            publish_state(&p.states, spec, k + 1, dof, status, |_, _, _| false)?;
            ports::notify(&p.wake_controller, "state")?;
            break;
        }
        publish_state(&p.states, spec, k + 1, dof, PlantStatus::Ok, |q, qd, sc| {
            plant.write_state(q, qd);
            plant.write_joint_sin_cos(sc)
        })?;
        ports::notify(&p.wake_controller, "state")?;
    }
    Ok(EpisodeEnd::Finished)
}

type Sample<T> = iceoryx2::sample::Sample<iceoryx2::prelude::ipc::Service, T, ()>;

/// Environment variable with the coordinator's process id, which `cosim run` sets for its
/// worker processes: a process started through a shell may have the shell as its parent,
/// so the parent check alone would miss the coordinator's death.
pub const ENV_COORDINATOR_PID: &str = "COSIM_COORDINATOR_PID";

/// Whether process `pid` exists (Linux: its `/proc` entry).
fn process_exists(pid: u32) -> bool {
    std::path::Path::new(&format!("/proc/{pid}")).exists()
}

/// Waits, idle, for the next episode to run. `Ok(None)`: stop serving (a shutdown command,
/// a termination signal, or, with `exit_with_parent`, the parent `parent` or the
/// coordinator named by [`ENV_COORDINATOR_PID`] is gone).
pub(crate) fn await_episode(
    node: &iceoryx2::node::Node<iceoryx2::prelude::ipc::Service>,
    wake_me: &iceoryx2::port::listener::Listener<iceoryx2::prelude::ipc::Service>,
    episodes: &ports::Sub<EpisodeSpec>,
    opts: &ServeOptions,
    parent: u32,
) -> Result<Option<Sample<EpisodeSpec>>, ExchangeError> {
    let coordinator = std::env::var(ENV_COORDINATOR_PID)
        .ok()
        .and_then(|v| v.parse::<u32>().ok());
    let idle_check = || {
        check_termination(node)?;
        if opts.exit_with_parent
            && (std::os::unix::process::parent_id() != parent
                || coordinator.is_some_and(|pid| !process_exists(pid)))
        {
            return Err(ExchangeError::Interrupted);
        }
        Ok(())
    };
    loop {
        let far = Instant::now() + Duration::from_secs(3600);
        match wait_for(
            wake_me,
            opts.wait,
            far,
            || recv(episodes, "episode spec"),
            idle_check,
        ) {
            Ok(Some(spec)) if spec.payload().command == Command::Shutdown as u32 => {
                return Ok(None)
            }
            Ok(Some(spec)) => return Ok(Some(spec)),
            Ok(None) => continue,
            Err(ExchangeError::Interrupted) => return Ok(None),
            Err(e) => return Err(e),
        }
    }
}

pub(crate) fn recv<T: std::fmt::Debug + iceoryx2::prelude::ZeroCopySend>(
    sub: &ports::Sub<T>,
    what: &str,
) -> Result<Option<Sample<T>>, ExchangeError> {
    sub.receive()
        .map_err(|e| ExchangeError::iox(format!("receive {what}"), e))
}

/// Publishes a state, letting `write` fill the lanes' `q` and `qd` in place.
fn publish_state(
    states: &Pub<StateBatch>,
    spec: &EpisodeSpec,
    step: u64,
    dof: usize,
    status: PlantStatus,
    write: impl FnOnce(&mut [f64], &mut [f64], &mut [f64]) -> bool,
) -> Result<(), ExchangeError> {
    let n = if status == PlantStatus::Ok {
        spec.lanes as usize * dof
    } else {
        0
    };
    send_in_place(states, "state", |s| {
        s.episode = spec.episode;
        s.step = step;
        s.t = step as f64 * spec.dt;
        s.lanes = spec.lanes;
        s.dof = dof as u32;
        s.status = status as u32;
        let with_sin_cos = write(&mut s.q[..n], &mut s.qd[..n], &mut s.sin_cos[..2 * n]);
        s.joint_sin_cos = u32::from(with_sin_cos && n > 0);
    })
}
