//! Opening nodes, services and ports with the settings every process of a run shares.
//!
//! The coordinator creates every service of its run, exclusively, before it starts any
//! worker process: a service that already exists belongs to another live run (or a run
//! being born) with the same id, and the coordinator refuses to join it. Workers open the
//! services with the same settings (`open_or_create`). The creator's settings win.

use crate::error::ExchangeError;
use crate::names::{Channel, RunNamespace, WorkerId};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use std::fmt::Debug;

pub(crate) type Pub<T> = Publisher<ipc::Service, T, ()>;
pub(crate) type Sub<T> = Subscriber<ipc::Service, T, ()>;
pub(crate) type SlicePub<H> = Publisher<ipc::Service, [f64], H>;

/// How a process gets at a service.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Access {
    /// Create it; it must not exist (the coordinator).
    Create,
    /// Open it, or create it if it does not exist yet (worker processes).
    Join,
}

/// Finishes a service builder as `access` says; a service that exists when it must be
/// created means another run holds the run id.
macro_rules! finish {
    ($builder:expr, $access:expr, $ns:expr, $name:expr) => {
        match $access {
            Access::Join => $builder
                .open_or_create()
                .map_err(|e| ExchangeError::iox($name.to_owned(), e)),
            Access::Create => $builder.create().map_err(|e| {
                if format!("{e:?}").contains("AlreadyExists") {
                    ExchangeError::RunInUse {
                        run: $ns.run_id().to_owned(),
                        holder: format!(" (its service {} exists)", $name),
                    }
                } else {
                    ExchangeError::iox($name.to_owned(), e)
                }
            }),
        }
    };
}

/// Creates this process's node for `role` of `worker`.
pub(crate) fn node(
    ns: &RunNamespace,
    role: &str,
    worker: WorkerId,
    handle_signals: bool,
) -> Result<Node<ipc::Service>, ExchangeError> {
    let name = ns.node_name(role, worker);
    let node_name =
        NodeName::new(&name).map_err(|e| ExchangeError::iox(format!("node name {name}"), e))?;
    let mode = if handle_signals {
        SignalHandlingMode::HandleTerminationRequests
    } else {
        SignalHandlingMode::Disabled
    };
    let node = NodeBuilder::new()
        .name(&node_name)
        .config(&ns.iox_config())
        .signal_handling_mode(mode)
        .create::<ipc::Service>()
        .map_err(|e| ExchangeError::iox(format!("create node {name}"), e))?;
    if handle_signals {
        // iceoryx2 installs its SIGINT/SIGTERM handler at the first check for a
        // termination request, not when the node is created: check once now, so that a
        // signal before the first wait stops the process cleanly (its services removed)
        // instead of killing it by the signal's default action. (A Python plant takes
        // longer from here to its first wait than the Rust ones.)
        let _ = node.wait(std::time::Duration::ZERO);
    }
    Ok(node)
}

fn service_name(name: &str) -> Result<ServiceName, ExchangeError> {
    ServiceName::new(name).map_err(|e| ExchangeError::iox(format!("service name {name}"), e))
}

/// A fixed-size publish-subscribe service of one worker.
pub(crate) fn pubsub<T: Debug + ZeroCopySend + 'static>(
    node: &Node<ipc::Service>,
    ns: &RunNamespace,
    worker: WorkerId,
    channel: Channel,
    access: Access,
) -> Result<PortFactory<ipc::Service, T, ()>, ExchangeError> {
    let name = ns.service(worker, channel);
    let builder = node
        .service_builder(&service_name(&name)?)
        .publish_subscribe::<T>()
        .max_publishers(2)
        .max_subscribers(4)
        .max_nodes(8)
        .history_size(0)
        .subscriber_max_buffer_size(4)
        .subscriber_max_borrowed_samples(2);
    finish!(builder, access, ns, name)
}

/// A `[f64]`-slice service with user header `H` (parameters, reference).
pub(crate) fn slice_service<H: Debug + ZeroCopySend + 'static>(
    node: &Node<ipc::Service>,
    ns: &RunNamespace,
    name: &str,
    history: usize,
    access: Access,
) -> Result<PortFactory<ipc::Service, [f64], H>, ExchangeError> {
    let builder = node
        .service_builder(&service_name(name)?)
        .publish_subscribe::<[f64]>()
        .user_header::<H>()
        .max_publishers(2)
        .max_subscribers(64)
        .max_nodes(160)
        .history_size(history)
        .subscriber_max_buffer_size(history.max(2))
        .subscriber_max_borrowed_samples(2);
    finish!(builder, access, ns, name)
}

/// The wake-up event service of one worker's channel.
pub(crate) fn event(
    node: &Node<ipc::Service>,
    ns: &RunNamespace,
    worker: WorkerId,
    channel: Channel,
    access: Access,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, ExchangeError> {
    let name = ns.service(worker, channel);
    let builder = node
        .service_builder(&service_name(&name)?)
        .event()
        .max_notifiers(8)
        .max_listeners(2)
        .max_nodes(8);
    finish!(builder, access, ns, name)
}

pub(crate) fn listener(
    node: &Node<ipc::Service>,
    ns: &RunNamespace,
    worker: WorkerId,
    channel: Channel,
) -> Result<Listener<ipc::Service>, ExchangeError> {
    event(node, ns, worker, channel, Access::Join)?
        .listener_builder()
        .create()
        .map_err(|e| ExchangeError::iox(format!("listener {}", ns.service(worker, channel)), e))
}

pub(crate) fn notifier(
    node: &Node<ipc::Service>,
    ns: &RunNamespace,
    worker: WorkerId,
    channel: Channel,
) -> Result<Notifier<ipc::Service>, ExchangeError> {
    event(node, ns, worker, channel, Access::Join)?
        .notifier_builder()
        .create()
        .map_err(|e| ExchangeError::iox(format!("notifier {}", ns.service(worker, channel)), e))
}

pub(crate) fn publisher<T: Debug + ZeroCopySend + 'static>(
    node: &Node<ipc::Service>,
    ns: &RunNamespace,
    worker: WorkerId,
    channel: Channel,
) -> Result<Pub<T>, ExchangeError> {
    pubsub::<T>(node, ns, worker, channel, Access::Join)?
        .publisher_builder()
        .create()
        .map_err(|e| ExchangeError::iox(format!("publisher {}", ns.service(worker, channel)), e))
}

pub(crate) fn subscriber<T: Debug + ZeroCopySend + 'static>(
    node: &Node<ipc::Service>,
    ns: &RunNamespace,
    worker: WorkerId,
    channel: Channel,
) -> Result<Sub<T>, ExchangeError> {
    pubsub::<T>(node, ns, worker, channel, Access::Join)?
        .subscriber_builder()
        .create()
        .map_err(|e| ExchangeError::iox(format!("subscriber {}", ns.service(worker, channel)), e))
}

/// Loans a sample of a plain-data type, lets `fill` write it in place, and sends it.
///
/// `fill` may leave parts of large arrays untouched: the shared-memory chunk's bytes are
/// always initialised (zero-filled by the OS when the segment was created, or holding an
/// earlier value of `T`), and every bit pattern of a [`bytemuck::Pod`] type is valid.
pub(crate) fn send_in_place<T: Debug + ZeroCopySend + bytemuck::Pod>(
    publisher: &Pub<T>,
    what: &str,
    fill: impl FnOnce(&mut T),
) -> Result<(), ExchangeError> {
    let mut sample = publisher
        .loan_uninit()
        .map_err(|e| ExchangeError::iox(format!("loan {what}"), e))?;
    // SAFETY: see above: the chunk's bytes are initialised and any bit pattern is a valid T.
    let payload = unsafe { sample.payload_mut().assume_init_mut() };
    fill(payload);
    // SAFETY: as above.
    let sample = unsafe { sample.assume_init() };
    sample
        .send()
        .map_err(|e| ExchangeError::iox(format!("send {what}"), e))?;
    Ok(())
}

pub(crate) fn notify(notifier: &Notifier<ipc::Service>, what: &str) -> Result<(), ExchangeError> {
    notifier
        .notify()
        .map(|_| ())
        .map_err(|e| ExchangeError::iox(format!("notify {what}"), e))
}
