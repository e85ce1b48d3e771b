//! The ensemble: W workers, each on its own coordinator thread, each either a pair of
//! processes over iceoryx2 or an in-process plant + controller. Episodes go to whichever
//! worker is free; results come back tagged with their job index, so the mapping from
//! particles to results never depends on scheduling.
//!
//! Remote `cosim host` agents ([`super::remote`]) take jobs from the same queue as the
//! local workers; a job whose host left or timed out comes back and is queued again.
//!
//! Its rooms:
//! - `queue`: a [`Job`], its [`JobOutcome`], and the queue every worker, local or
//!   remote, takes jobs from (a job travels with its index and the channel its outcome
//!   goes back on);
//! - `lifecycle`: [`Ensemble::start`] (the run's shared memory, a thread per worker,
//!   waiting until each is ready) and `close`; [`EnsembleWatch`];
//! - `dispatch`: [`Ensemble::run`], a batch queued and its outcomes gathered in job order
//!   (jobs a host gave back queued again);
//! - `worker`: one worker thread's life, over shared memory or in-process;
//! - `bringup`: how a worker's plant and controller processes are started, checked and
//!   stopped, and the core they are pinned to;
//! - `retry`: the restart policy, an episode re-run on fresh processes and then lane by
//!   lane;
//! - `timeouts`: how long to wait for one episode's result, and what to say when a wait
//!   ran out.

mod bringup;
mod dispatch;
mod lifecycle;
mod queue;
mod retry;
mod timeouts;
mod worker;

pub use lifecycle::{Ensemble, EnsembleSetup, EnsembleWatch};
#[cfg(feature = "hosts")]
pub(crate) use queue::{next_job, JobQueue, Queued, Served};
pub use queue::{Job, JobOutcome};
pub use timeouts::result_timeout;
