//! The coordinator's handle on one worker.

use super::plant_side::recv;
use super::ports::{self, send_in_place, Pub, SlicePub, Sub};
use super::wait::{wait_for, WaitPolicy};
use super::{peer_state, PeerState};
use crate::error::ExchangeError;
use crate::exchange::{validate_request, validate_result, zeroed_box, Exchange, Params, Reference};
use crate::names::{Channel, RunNamespace, WorkerId};
use crate::wire::{
    Command, EpisodeResult, EpisodeSpec, Hello, ParamsHeader, ReferenceHeader, Role,
    PROTOCOL_VERSION,
};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use std::time::{Duration, Instant};

/// How often the coordinator's wait for an episode's result looks up the controller's
/// node (see [`peer_state`]); a dead controller is found within this. (A controller
/// process the coordinator started is also watched by the [`Watchdog`] after every slice.)
const PEER_CHECK_EVERY: Duration = Duration::from_secs(1);

/// Something the coordinator checks while it waits (child processes, Ctrl-C).
pub type Watchdog = Box<dyn FnMut() -> Result<(), ExchangeError>>;

/// One worker seen from the coordinator, over iceoryx2.
///
/// [`ShmWorker::create`] creates every service of the worker (so the coordinator's
/// settings win) and keeps them alive; the worker processes are started afterwards and
/// announce themselves with a [`Hello`], awaited by [`ShmWorker::await_hellos`].
pub struct ShmWorker {
    ns: RunNamespace,
    worker: WorkerId,
    episodes: Pub<EpisodeSpec>,
    params: SlicePub<ParamsHeader>,
    reference: Option<SlicePub<ReferenceHeader>>,
    reference_service: iceoryx2::service::port_factory::publish_subscribe::PortFactory<
        ipc::Service,
        [f64],
        ReferenceHeader,
    >,
    results: Sub<EpisodeResult>,
    hellos: Sub<Hello>,
    wake_me: Listener<ipc::Service>,
    wake_plant: Notifier<ipc::Service>,
    wake_controller: Notifier<ipc::Service>,
    policy: WaitPolicy,
    result_timeout: Duration,
    watchdog: Option<Watchdog>,
    _keep: Vec<Box<dyn std::any::Any>>,
    node: Node<ipc::Service>,
}

/// What a worker's processes said when they came up.
#[derive(Clone, Debug)]
pub struct WorkerInfo {
    /// The plant's hello.
    pub plant: Hello,
    /// The controller's hello.
    pub controller: Hello,
}

/// Maps an iceoryx2 error of `what` (generic over the error type, unlike a closure).
fn iox<E: std::fmt::Debug>(what: String) -> impl FnOnce(E) -> ExchangeError {
    move |e| ExchangeError::iox(what, e)
}

/// A publish-subscribe service's factory (payload `T`, user header `H`).
type PubSubFactory<T, H = ()> =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, H>;
/// An event service's factory.
type EventFactory = iceoryx2::service::port_factory::event::PortFactory<ipc::Service>;
/// The reference service's factory.
type ReferenceFactory = PubSubFactory<[f64], ReferenceHeader>;
/// Service factories held only to keep their services alive.
type Kept = Vec<Box<dyn std::any::Any>>;

/// Every service of one worker, created by the coordinator.
struct WorkerServices {
    state: PubSubFactory<crate::wire::StateBatch>,
    torque: PubSubFactory<crate::wire::TorqueBatch>,
    wake_plant: EventFactory,
    wake_controller: EventFactory,
    wake_me: EventFactory,
    episodes: PubSubFactory<EpisodeSpec>,
    results: PubSubFactory<EpisodeResult>,
    hellos: PubSubFactory<Hello>,
    params: PubSubFactory<[f64], ParamsHeader>,
    reference: ReferenceFactory,
}

impl WorkerServices {
    /// Creates every service of worker `w`, exclusively, with our settings, before any
    /// worker process opens it.
    fn create(
        node: &Node<ipc::Service>,
        ns: &RunNamespace,
        w: WorkerId,
    ) -> Result<Self, ExchangeError> {
        let create = ports::Access::Create;
        let state = ports::pubsub::<crate::wire::StateBatch>(node, ns, w, Channel::State, create)?;
        let torque =
            ports::pubsub::<crate::wire::TorqueBatch>(node, ns, w, Channel::Torque, create)?;
        let wake_plant = ports::event(node, ns, w, Channel::WakePlant, create)?;
        let wake_controller = ports::event(node, ns, w, Channel::WakeController, create)?;
        let wake_me = ports::event(node, ns, w, Channel::WakeCoordinator, create)?;
        let episodes = ports::pubsub::<EpisodeSpec>(node, ns, w, Channel::Episode, create)?;
        let results = ports::pubsub::<EpisodeResult>(node, ns, w, Channel::Result, create)?;
        let hellos = ports::pubsub::<Hello>(node, ns, w, Channel::Hello, create)?;
        let params_name = ns.service(w, Channel::Params);
        let params = ports::slice_service::<ParamsHeader>(node, ns, &params_name, 0, create)?;
        let reference = ports::slice_service::<ReferenceHeader>(
            node,
            ns,
            &ns.service(w, Channel::Reference),
            0,
            create,
        )?;
        Ok(Self {
            state,
            torque,
            wake_plant,
            wake_controller,
            wake_me,
            episodes,
            results,
            hellos,
            params,
            reference,
        })
    }

    /// The factories the worker keeps alive, and the reference service's apart (its
    /// publisher is made when a reference is first sent).
    fn keep(self) -> (Kept, ReferenceFactory) {
        let keep: Kept = vec![
            Box::new(self.state),
            Box::new(self.torque),
            Box::new(self.wake_plant),
            Box::new(self.wake_controller),
            Box::new(self.wake_me),
            Box::new(self.episodes),
            Box::new(self.results),
            Box::new(self.hellos),
            Box::new(self.params),
        ];
        (keep, self.reference)
    }
}

/// The coordinator's ports on a worker's services.
struct CoordinatorPorts {
    episodes: Pub<EpisodeSpec>,
    params: SlicePub<ParamsHeader>,
    results: Sub<EpisodeResult>,
    hellos: Sub<Hello>,
    wake_me: Listener<ipc::Service>,
    wake_plant: Notifier<ipc::Service>,
    wake_controller: Notifier<ipc::Service>,
}

impl CoordinatorPorts {
    /// Opens the coordinator's ports on `services` of worker `w`; the parameters'
    /// publisher starts with room for `max_param_values`.
    fn open(
        services: &WorkerServices,
        ns: &RunNamespace,
        w: WorkerId,
        max_param_values: usize,
    ) -> Result<Self, ExchangeError> {
        let params_name = ns.service(w, Channel::Params);
        let episodes = services
            .episodes
            .publisher_builder()
            .create()
            .map_err(iox(format!(
                "publisher {}",
                ns.service(w, Channel::Episode)
            )))?;
        let params = services
            .params
            .publisher_builder()
            .initial_max_slice_len(max_param_values.max(1))
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(iox(format!("publisher {params_name}")))?;
        let results = services
            .results
            .subscriber_builder()
            .create()
            .map_err(iox(format!(
                "subscriber {}",
                ns.service(w, Channel::Result)
            )))?;
        let hellos = services
            .hellos
            .subscriber_builder()
            .create()
            .map_err(iox(format!("subscriber {}", ns.service(w, Channel::Hello))))?;
        let wake_me = services
            .wake_me
            .listener_builder()
            .create()
            .map_err(iox(format!(
                "listener {}",
                ns.service(w, Channel::WakeCoordinator)
            )))?;
        let wake_plant = services
            .wake_plant
            .notifier_builder()
            .create()
            .map_err(iox(format!(
                "notifier {}",
                ns.service(w, Channel::WakePlant)
            )))?;
        let wake_controller = services
            .wake_controller
            .notifier_builder()
            .create()
            .map_err(iox(format!(
                "notifier {}",
                ns.service(w, Channel::WakeController)
            )))?;
        Ok(Self {
            episodes,
            params,
            results,
            hellos,
            wake_me,
            wake_plant,
            wake_controller,
        })
    }
}

impl ShmWorker {
    /// Creates the services of `worker` in `ns`. `max_param_values` bounds one episode's
    /// `lanes * n_params`.
    pub fn create(
        ns: &RunNamespace,
        worker: WorkerId,
        max_param_values: usize,
    ) -> Result<Self, ExchangeError> {
        let node = ports::node(ns, "coordinator", worker, false)?;
        super::liveness::restrict_global_mgmt(ns);
        let services = WorkerServices::create(&node, ns, worker)?;
        let ends = CoordinatorPorts::open(&services, ns, worker, max_param_values)?;
        let (keep, reference_service) = services.keep();
        Ok(Self {
            ns: ns.clone(),
            worker,
            episodes: ends.episodes,
            params: ends.params,
            reference: None,
            reference_service,
            results: ends.results,
            hellos: ends.hellos,
            wake_me: ends.wake_me,
            wake_plant: ends.wake_plant,
            wake_controller: ends.wake_controller,
            policy: WaitPolicy {
                spin: Duration::from_micros(20),
                slice: Duration::from_millis(50),
            },
            result_timeout: Duration::from_secs(600),
            watchdog: None,
            _keep: keep,
            node,
        })
    }

    /// Checks `watchdog` between blocking slices of every wait (child processes, Ctrl-C).
    pub fn set_watchdog(&mut self, watchdog: Watchdog) {
        self.watchdog = Some(watchdog);
    }

    /// Longest wait for one episode's result (default 600 s).
    pub fn set_result_timeout(&mut self, timeout: Duration) {
        self.result_timeout = timeout;
    }

    /// Waits until the worker's plant and controller have both announced themselves.
    pub fn await_hellos(&mut self, timeout: Duration) -> Result<WorkerInfo, ExchangeError> {
        let deadline = Instant::now() + timeout;
        let mut plant = None;
        let mut controller = None;
        while plant.is_none() || controller.is_none() {
            let hellos = &self.hellos;
            let watchdog = &mut self.watchdog;
            let got = wait_for(
                &self.wake_me,
                self.policy,
                deadline,
                || recv(hellos, "hello"),
                || match watchdog {
                    Some(w) => w(),
                    None => Ok(()),
                },
            )?;
            let Some(sample) = got else {
                let roles: &[&str] = match (&plant, &controller) {
                    (None, None) => &["plant", "controller"],
                    (None, Some(_)) => &["plant"],
                    _ => &["controller"],
                };
                let mut missing = Vec::new();
                let mut states = Vec::new();
                for role in roles {
                    let node = self.ns.node_name(role, self.worker);
                    missing.push(format!("the {role}"));
                    states.push(match peer_state(&self.ns, &node) {
                        PeerState::Alive => format!(
                            "the {role}'s iceoryx2 node `{node}` is alive, but it sent no hello"
                        ),
                        PeerState::Dead => format!(
                            "the {role}'s iceoryx2 node `{node}` is dead: its process died"
                        ),
                        PeerState::Absent => format!(
                            "no iceoryx2 node `{node}` exists: the {role} never joined this run (is it a cosim worker, serving the run named by $COSIM_RUN as worker $COSIM_WORKER?)"
                        ),
                    });
                }
                return Err(ExchangeError::NoHello {
                    missing: format!("{} of {}", missing.join(" and "), self.worker),
                    state: format!("; {}", states.join("; ")),
                    waited: timeout,
                });
            };
            let h = *sample.payload();
            if h.protocol != PROTOCOL_VERSION {
                return Err(ExchangeError::ProtocolMismatch {
                    service: self.ns.service(self.worker, Channel::Hello),
                });
            }
            let role = Role::from_wire(h.role);
            let who = match role {
                Some(Role::Plant) => self.peer("plant"),
                _ => self.peer("controller"),
            };
            if h.worker != self.worker.0 {
                return Err(ExchangeError::Malformed {
                    peer: who,
                    what: format!(
                        "hello: it serves worker {}, not {}",
                        h.worker, self.worker.0
                    ),
                });
            }
            if role == Some(Role::Plant) && (h.dof == 0 || h.dof as usize > crate::MAX_DOF) {
                return Err(ExchangeError::Malformed {
                    peer: who,
                    what: format!(
                        "hello: it has {} joints; 1 to {} are allowed",
                        h.dof,
                        crate::MAX_DOF
                    ),
                });
            }
            match role {
                Some(Role::Plant) => plant = Some(h),
                Some(Role::Controller) => controller = Some(h),
                None => {
                    return Err(ExchangeError::Invalid(format!(
                        "{}: hello with unknown role {}",
                        self.worker, h.role
                    )))
                }
            }
        }
        match (plant, controller) {
            (Some(plant), Some(controller)) => Ok(WorkerInfo { plant, controller }),
            _ => Err(ExchangeError::Invalid("hello loop ended early".into())),
        }
    }

    /// Asks both processes to exit cleanly.
    pub fn shutdown(&mut self) -> Result<(), ExchangeError> {
        let mut spec = zeroed_box::<EpisodeSpec>();
        spec.command = Command::Shutdown as u32;
        send_in_place(&self.episodes, "shutdown", |s| *s = *spec)?;
        ports::notify(&self.wake_plant, "shutdown")?;
        ports::notify(&self.wake_controller, "shutdown")
    }

    fn peer(&self, role: &str) -> String {
        format!("{role} of {}", self.worker)
    }
}

impl Exchange for ShmWorker {
    fn set_reference(&mut self, reference: &Reference) -> Result<(), ExchangeError> {
        reference.validate()?;
        let name = self.ns.service(self.worker, Channel::Reference);
        if self.reference.is_none() {
            let publisher = self
                .reference_service
                .publisher_builder()
                .initial_max_slice_len(reference.data.len() + reference.kinematics.len())
                .allocation_strategy(AllocationStrategy::PowerOfTwo)
                .create()
                .map_err(|e| ExchangeError::iox(format!("publisher {name}"), e))?;
            self.reference = Some(publisher);
        }
        let Some(publisher) = self.reference.as_ref() else {
            return Err(ExchangeError::Invalid("reference publisher missing".into()));
        };
        let mut sample = publisher
            .loan_slice_uninit(reference.data.len() + reference.kinematics.len())
            .map_err(|e| ExchangeError::iox(format!("loan {name}"), e))?;
        *sample.user_header_mut() = ReferenceHeader {
            tag: reference.tag,
            dt: reference.dt,
            steps: reference.steps as u32,
            dof: reference.dof as u32,
            kinematics: reference.kinematics.len() as u32,
            reserved: 0,
        };
        let payload: Vec<f64> = reference
            .data
            .iter()
            .chain(&reference.kinematics)
            .copied()
            .collect();
        let sample = sample.write_from_slice(&payload);
        sample
            .send()
            .map_err(|e| ExchangeError::iox(format!("send {name}"), e))?;
        Ok(())
    }

    fn run_episode(
        &mut self,
        spec: &EpisodeSpec,
        params: &Params,
    ) -> Result<Box<EpisodeResult>, ExchangeError> {
        validate_request(spec, params)?;
        // Parameters first: the controller reads them when the spec arrives.
        let name = self.ns.service(self.worker, Channel::Params);
        let mut sample = self
            .params
            .loan_slice_uninit(params.values.len())
            .map_err(|e| ExchangeError::iox(format!("loan {name}"), e))?;
        *sample.user_header_mut() = params.header;
        let sample = sample.write_from_slice(&params.values);
        sample
            .send()
            .map_err(|e| ExchangeError::iox(format!("send {name}"), e))?;
        send_in_place(&self.episodes, "episode spec", |s| *s = *spec)?;
        ports::notify(&self.wake_controller, "episode")?;
        ports::notify(&self.wake_plant, "episode")?;

        let deadline = Instant::now() + self.result_timeout;
        // The controller's node is looked up (`peer_state`, a listing of the run's nodes)
        // once a second from the first second on, not after every blocking slice: a
        // listing costs about half a millisecond, and at every 50 ms slice the lookups of
        // two workers took about 3 % of a core beside the episodes.
        let mut next_peer_check = Instant::now() + PEER_CHECK_EVERY;
        let controller = self.ns.node_name("controller", self.worker);
        let ns = self.ns.clone();
        let peer = self.peer("controller");
        let results = &self.results;
        let watchdog = &mut self.watchdog;
        let got = wait_for(
            &self.wake_me,
            self.policy,
            deadline,
            || loop {
                match recv(results, "result")? {
                    Some(r) if r.payload().episode != spec.episode => continue,
                    other => return Ok(other),
                }
            },
            || {
                if let Some(w) = watchdog {
                    w()?;
                }
                let now = Instant::now();
                if now >= next_peer_check {
                    next_peer_check = now + PEER_CHECK_EVERY;
                    if peer_state(&ns, &controller) != PeerState::Alive {
                        return Err(ExchangeError::PeerDead { peer: peer.clone() });
                    }
                }
                Ok(())
            },
        )?;
        let Some(sample) = got else {
            return Err(ExchangeError::Timeout {
                peer: self.peer("controller"),
                what: format!("result of episode {}", spec.episode),
                waited: self.result_timeout,
            });
        };
        let mut out = zeroed_box::<EpisodeResult>();
        *out = *sample.payload();
        drop(sample);
        // Nothing of it is used before its counts are checked against what was sent.
        validate_result(spec, &out, &self.peer("controller"))?;
        Ok(out)
    }
}

impl Drop for ShmWorker {
    fn drop(&mut self) {
        tracing::trace!(worker = self.worker.0, node = %self.node.name(), "closing worker ports");
    }
}
