//! cosim-bus: the wire types, service names and lock-step exchange of cosim.
//!
//! A brief overview of the main types:
//!
//! - [`StateBatch`], [`TorqueBatch`], [`EpisodeSpec`], [`EpisodeResult`], [`Hello`]:
//!   `#[repr(C)]` plain-data payloads, versioned by type name ([`PROTOCOL_VERSION`]).
//!   One state and one torque sample per control step carry all lanes of a worker.
//! - [`RunNamespace`]: the run id that prefixes every service name and iceoryx2 file.
//! - [`PlantNode`] and [`ControllerNode`]: the two halves of a worker;
//!   [`Exchange`]: the coordinator's view of a worker, run an episode.
//! - [`inproc::InprocWorker`]: both halves called in turn on one thread (the baseline);
//!   [`shm`]: the same halves as separate processes over iceoryx2
//!   ([`shm::serve_plant`], [`shm::serve_controller`], [`shm::ShmWorker`]).

mod error;
mod exchange;
pub mod inproc;
pub mod logging;
mod names;
pub mod shm;
mod wire;

pub use error::ExchangeError;
pub use exchange::{
    check_spec, controller_takes, failed_result, plant_takes, validate_request, validate_result,
    zeroed_box, ControllerNode, Exchange, Params, PlantNode, Reference,
};
pub use names::{Channel, RunIdError, RunNamespace, WorkerId, ENV_RUN, ENV_WORKER};
pub use wire::*;
