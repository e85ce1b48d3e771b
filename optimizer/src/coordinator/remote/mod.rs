//! Episodes on other machines, over Zenoh.
//!
//! Lock-step traffic stays inside a host (iceoryx2); only episode requests and results
//! cross hosts:
//! - [`agent::serve`]: `cosim host`, a long-running agent on each machine that runs
//!   batches on its own local ensemble;
//! - `HostPool`: the coordinator's side, one slot thread per episode a host runs at
//!   once, taking jobs from the same queue as the local workers;
//! - `wire`: the messages, their limits and the checks of every reply;
//! - [`HostsReport`]: who served a run, for the progress line and `result.json`;
//! - [`sim`]: a hundred simulated agents in one Zenoh session, and the coordinator's
//!   side of `cosim bench hosts --simulate`.
//!
//! Without the crate's `hosts` feature only the messages (`wire`) and the report
//! types are built; asking for hosts is then an error that says how to rebuild
//! ([`HOSTS_FEATURE_MISSING`]).
//!
//! Results come back keyed by job index, so the result file is the same whichever host
//! ran what.

#[cfg(feature = "hosts")]
pub mod agent;
#[cfg(not(feature = "hosts"))]
mod disabled;
#[cfg(feature = "hosts")]
mod pool;
mod report;
#[cfg(feature = "hosts")]
pub mod session;
#[cfg(feature = "hosts")]
pub mod sim;
// Built without the `hosts` feature too, for its tests; nothing uses it then.
#[cfg_attr(not(feature = "hosts"), allow(dead_code))]
pub(crate) mod wire;

#[cfg(not(feature = "hosts"))]
pub(crate) use disabled::HostPool;
#[cfg(feature = "hosts")]
pub(crate) use pool::{HostPool, RemoteStudy};
pub use report::{HostEvent, HostEventKind, HostRecord, HostsReport, HostsView};

/// What a build without the `hosts` feature says when asked for other machines.
pub const HOSTS_FEATURE_MISSING: &str = "this cosim was built without the `hosts` feature (other machines over Zenoh): rebuild with it, for example `cargo run --release --features hosts --bin cosim -- ...`, or `cargo build --release --features hosts`";
