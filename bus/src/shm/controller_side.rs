//! A worker's controller process: serve a [`ControllerNode`] over iceoryx2.

use super::plant_side::{await_episode, recv};
use super::ports::{self, send_in_place, Pub};
use super::wait::{check_termination, wait_for};
use super::{peer_state, PeerState, ServeOptions};
use crate::error::ExchangeError;
use crate::exchange::{ControllerNode, Reference};
use crate::names::{Channel, WorkerId};
use crate::wire::{
    check_lane_count, EpisodeResult, EpisodeSpec, Hello, ParamsHeader, PlantStatus,
    ReferenceHeader, Role, StateBatch, TorqueBatch, WorkerStatus,
};
use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::ipc::Service as Ipc;
use std::time::Instant;

/// Serves `controller` as the controller of `opts.worker` until a shutdown command, a
/// termination signal, or (with `exit_with_parent`) the parent's death.
///
/// Protocol per episode: receive the [`ParamsHeader`] + values and the [`EpisodeSpec`];
/// then for k = 0..=steps receive state k, and for k < steps publish torque k; finally
/// publish the [`EpisodeResult`]. Every failure (silent or dead plant, malformed state,
/// bad parameters) becomes a result with a [`WorkerStatus`], so the coordinator always
/// learns what happened.
pub fn serve_controller<C: ControllerNode>(
    controller: &mut C,
    opts: &ServeOptions,
) -> Result<(), ExchangeError> {
    let w = opts.worker;
    let p = ControllerPorts::open(opts)?;
    send_in_place(&p.hello, "hello", |h| {
        *h = Hello::new(Role::Controller, w.0, 0, "controller")
    })?;
    ports::notify(&p.wake_coordinator, "hello")?;

    let parent = std::os::unix::process::parent_id();
    let interrupt_check = || check_termination(&p.node);
    let mut reference: Option<Reference> = None;
    let mut values: Vec<f64> = Vec::new();
    let mut header = ParamsHeader::default();
    loop {
        let Some(spec) = await_episode(&p.node, &p.wake_me, &p.episodes, opts, parent)? else {
            return Ok(());
        };
        let spec: &EpisodeSpec = spec.payload();
        // The coordinator sends the reference (once) and the parameters before the spec.
        take_reference(&p.references, w, &mut reference)?;
        let have_params = take_params(&p.params, spec, &mut header, &mut values)?;
        let outcome = match admit_episode(spec, w, have_params, reference.as_ref()) {
            Err(status) => Outcome::Failed(status, 0, 0),
            Ok(r) => run_episode(
                controller,
                spec,
                &header,
                &values,
                r,
                opts,
                &p.states,
                &p.torques,
                &p.wake_me,
                &p.wake_plant,
                &interrupt_check,
            ),
        };
        if outcome == Outcome::Interrupted {
            return Ok(());
        }
        publish_result(&p.results, controller, spec, outcome)?;
        ports::notify(&p.wake_coordinator, "result")?;
    }
}

/// A `[f64]`-slice subscriber with user header `H` (parameters, reference).
type SliceSub<H> = iceoryx2::port::subscriber::Subscriber<Ipc, [f64], H>;

/// The controller process's node and ports. The fields are in the reverse order of
/// opening, so that they drop in the order the locals of one function would: every port
/// before the node.
struct ControllerPorts {
    wake_coordinator: Notifier<Ipc>,
    wake_plant: Notifier<Ipc>,
    wake_me: Listener<Ipc>,
    hello: Pub<Hello>,
    results: Pub<EpisodeResult>,
    torques: Pub<TorqueBatch>,
    states: ports::Sub<StateBatch>,
    references: SliceSub<ReferenceHeader>,
    params: SliceSub<ParamsHeader>,
    episodes: ports::Sub<EpisodeSpec>,
    node: Node<Ipc>,
}

impl ControllerPorts {
    /// Opens the node of `opts.worker`'s controller and every port it uses.
    fn open(opts: &ServeOptions) -> Result<Self, ExchangeError> {
        let (ns, w) = (&opts.namespace, opts.worker);
        let node = ports::node(ns, "controller", w, true)?;
        let episodes = ports::subscriber::<EpisodeSpec>(&node, ns, w, Channel::Episode)?;
        let params_name = ns.service(w, Channel::Params);
        let params =
            ports::slice_service::<ParamsHeader>(&node, ns, &params_name, 0, ports::Access::Join)?
                .subscriber_builder()
                .create()
                .map_err(|e| ExchangeError::iox(format!("subscriber {params_name}"), e))?;
        let reference_name = ns.service(w, Channel::Reference);
        let references = ports::slice_service::<ReferenceHeader>(
            &node,
            ns,
            &reference_name,
            0,
            ports::Access::Join,
        )?
        .subscriber_builder()
        .create()
        .map_err(|e| ExchangeError::iox(format!("subscriber {reference_name}"), e))?;
        let states = ports::subscriber::<StateBatch>(&node, ns, w, Channel::State)?;
        let torques = ports::publisher::<TorqueBatch>(&node, ns, w, Channel::Torque)?;
        let results = ports::publisher::<EpisodeResult>(&node, ns, w, Channel::Result)?;
        let hello = ports::publisher::<Hello>(&node, ns, w, Channel::Hello)?;
        let wake_me = ports::listener(&node, ns, w, Channel::WakeController)?;
        let wake_plant = ports::notifier(&node, ns, w, Channel::WakePlant)?;
        let wake_coordinator = ports::notifier(&node, ns, w, Channel::WakeCoordinator)?;
        Ok(Self {
            wake_coordinator,
            wake_plant,
            wake_me,
            hello,
            results,
            torques,
            states,
            references,
            params,
            episodes,
            node,
        })
    }
}

/// Takes every reference waiting, keeping the last in `reference`: `None` if its header
/// disagrees with its payload (logged), so that the episodes that name it fail with
/// `NoReference`.
fn take_reference(
    references: &SliceSub<ReferenceHeader>,
    w: WorkerId,
    reference: &mut Option<Reference>,
) -> Result<(), ExchangeError> {
    while let Some(sample) = references
        .receive()
        .map_err(|e| ExchangeError::iox("receive reference", e))?
    {
        let h = *sample.user_header();
        let payload = sample.payload();
        let Some(split) = payload.len().checked_sub(h.kinematics as usize) else {
            tracing::warn!(
                worker = w.0,
                "reference refused: {} kinematics values in a payload of {}",
                h.kinematics,
                payload.len()
            );
            *reference = None;
            continue;
        };
        let (data, kinematics) = payload.split_at(split);
        let candidate = Reference {
            tag: h.tag,
            dt: h.dt,
            steps: h.steps as usize,
            dof: h.dof as usize,
            data: data.to_vec(),
            kinematics: kinematics.to_vec(),
        };
        // A reference whose header disagrees with its payload is never used: the
        // episodes that name it fail with `NoReference`.
        *reference = match candidate.validate() {
            Ok(()) => Some(candidate),
            Err(e) => {
                tracing::warn!(worker = w.0, "reference refused: {e}");
                None
            }
        };
    }
    Ok(())
}

/// Takes every parameter sample waiting, keeping the last in `header` and `values`;
/// whether the last one taken is for `spec`'s episode (false if none was waiting).
fn take_params(
    params: &SliceSub<ParamsHeader>,
    spec: &EpisodeSpec,
    header: &mut ParamsHeader,
    values: &mut Vec<f64>,
) -> Result<bool, ExchangeError> {
    let mut have_params = false;
    while let Some(sample) = params
        .receive()
        .map_err(|e| ExchangeError::iox("receive params", e))?
    {
        *header = *sample.user_header();
        values.clear();
        values.extend_from_slice(sample.payload());
        have_params = header.episode == spec.episode;
    }
    Ok(have_params)
}

/// The reference episode `spec` runs on, or why it cannot run: a bad spec (logged), no
/// parameters for it, or no reference with the tag it names.
fn admit_episode<'r>(
    spec: &EpisodeSpec,
    w: WorkerId,
    have_params: bool,
    reference: Option<&'r Reference>,
) -> Result<&'r Reference, WorkerStatus> {
    if let Err(why) = crate::check_spec(spec) {
        tracing::warn!(
            worker = w.0,
            episode = spec.episode,
            "episode refused: {why}"
        );
        return Err(WorkerStatus::BadSpec);
    }
    if !have_params {
        return Err(WorkerStatus::BadParams);
    }
    reference
        .filter(|r| r.tag == spec.reference)
        .ok_or(WorkerStatus::NoReference)
}

/// Publishes the result of episode `spec`: the controller's objectives if it ran to the
/// end, else the failure's status, step and detail.
fn publish_result<C: ControllerNode>(
    results: &Pub<EpisodeResult>,
    controller: &C,
    spec: &EpisodeSpec,
    outcome: Outcome,
) -> Result<(), ExchangeError> {
    send_in_place(results, "result", |r| match outcome {
        Outcome::Done | Outcome::Interrupted => {
            r.episode = spec.episode;
            r.lanes = spec.lanes;
            r.status = WorkerStatus::Ok as u32;
            r.fail_step = 0;
            r.detail = 0;
            r.reserved = 0;
            controller.write_result(r);
        }
        Outcome::Failed(status, step, detail) => {
            r.episode = spec.episode;
            r.lanes = spec.lanes;
            r.n_objectives = 0;
            r.status = status as u32;
            r.fail_step = step;
            r.detail = detail;
            r.reserved = 0;
        }
    })
}

/// How one episode's lock-step ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Outcome {
    /// Every step ran.
    Done,
    /// The episode failed: status, step, detail (see [`EpisodeResult`]).
    Failed(WorkerStatus, u32, u32),
    /// A termination signal arrived mid-episode.
    Interrupted,
}

/// Runs the lock-step of one episode.
#[allow(clippy::too_many_arguments)]
fn run_episode<C: ControllerNode>(
    controller: &mut C,
    spec: &EpisodeSpec,
    header: &ParamsHeader,
    values: &[f64],
    reference: &Reference,
    opts: &ServeOptions,
    states: &ports::Sub<StateBatch>,
    torques: &Pub<TorqueBatch>,
    wake_me: &iceoryx2::port::listener::Listener<iceoryx2::prelude::ipc::Service>,
    wake_plant: &iceoryx2::port::notifier::Notifier<iceoryx2::prelude::ipc::Service>,
    interrupt_check: &dyn Fn() -> Result<(), ExchangeError>,
) -> Outcome {
    let lanes = spec.lanes as usize;
    let dof = spec.dof as usize;
    // `check_spec` passed: lanes and dof are in range, so `lanes * dof` fits every array.
    if check_lane_count(lanes).is_err()
        || dof > crate::MAX_DOF
        || header.lanes != spec.lanes
        || values.len() != lanes * header.n_params as usize
    {
        return Outcome::Failed(WorkerStatus::BadParams, 0, 0);
    }
    if let Err(status) = crate::controller_takes(spec, controller)
        .and_then(|()| controller.begin(spec, header, values, reference))
    {
        return Outcome::Failed(status, 0, 0);
    }
    let n = lanes * dof;
    let (ns, w) = (&opts.namespace, opts.worker);
    for k in 0..=spec.steps as u64 {
        let deadline = Instant::now() + opts.step_timeout;
        let poll = || loop {
            match recv(states, "state")? {
                // A state of an earlier, abandoned episode: drop it.
                Some(s) if s.payload().episode < spec.episode => continue,
                other => return Ok(other),
            }
        };
        let got = wait_for(wake_me, opts.wait, deadline, poll, interrupt_check);
        let state = match got {
            Ok(Some(s)) => s,
            Ok(None) => {
                let plant = ns.node_name("plant", w);
                let status = match peer_state(ns, &plant) {
                    PeerState::Alive => WorkerStatus::PlantTimeout,
                    PeerState::Dead => WorkerStatus::PlantDead,
                    PeerState::Absent => WorkerStatus::PlantAbsent,
                };
                return Outcome::Failed(status, k as u32, opts.step_timeout.as_millis() as u32);
            }
            Err(ExchangeError::Interrupted) => return Outcome::Interrupted,
            Err(_) => return Outcome::Failed(WorkerStatus::BadState, k as u32, 0),
        };
        let s: &StateBatch = state.payload();
        if s.status != PlantStatus::Ok as u32 {
            if s.status == PlantStatus::DofMismatch as u32 {
                return Outcome::Failed(WorkerStatus::DofMismatch, k as u32, s.dof);
            }
            return Outcome::Failed(WorkerStatus::PlantRefused, k as u32, s.status);
        }
        if s.episode != spec.episode
            || s.step != k
            || s.lanes != spec.lanes
            || s.dof != spec.dof
            || !s.t.is_finite()
        {
            return Outcome::Failed(WorkerStatus::BadState, k as u32, 0);
        }
        if k < spec.steps as u64 {
            let sent = send_in_place(torques, "torque", |t| {
                t.episode = spec.episode;
                t.step = k;
                t.lanes = spec.lanes;
                t.dof = spec.dof;
                // Anything but 1 is no sines: the controller computes its own.
                let sin_cos = (s.joint_sin_cos == 1).then(|| &s.sin_cos[..2 * n]);
                controller.step_with_sin_cos(
                    k as usize,
                    &s.q[..n],
                    &s.qd[..n],
                    sin_cos,
                    &mut t.tau[..n],
                );
            });
            drop(state);
            if sent.is_err() || ports::notify(wake_plant, "torque").is_err() {
                return Outcome::Failed(WorkerStatus::BadState, k as u32, 0);
            }
        } else {
            controller.finish(&s.q[..n], &s.qd[..n]);
        }
    }
    Outcome::Done
}
