//! Episodes on other machines, over Zenoh.
//!
//! Lock-step traffic stays inside a host (iceoryx2); only episode requests and results
//! cross hosts:
//! - [`agent::serve`]: `cosim host`, a long-running agent on each machine that runs
//!   batches on its own local ensemble;
//! - [`HostPool`]: the coordinator's side, one slot thread per episode a host runs at
//!   once, taking jobs from the same queue as the local workers;
//! - [`wire`]: the messages, their limits and the checks of every reply;
//! - [`HostsReport`]: who served a run, for the progress line and `result.json`.
//!
//! Results come back keyed by job index, so the result file is the same whichever host
//! ran what.

pub mod agent;
mod pool;
mod report;
pub mod session;
pub mod wire;

pub use pool::{HostPool, RemoteStudy};
pub use report::{HostRecord, HostsReport, HostsView};
