//! cosim-controller: PID and fuzzy-PID controllers and their objectives.
//!
//! A brief overview:
//! - [`pid`]: the PID law of Eq. 13 with anti-windup and saturation.
//! - [`objectives`]: the one definition of the objectives ([`objectives::Objective`]: ITAE,
//!   effort and the two norms), accumulated per lane.
//! - [`TrackingController`]: the controller half of a worker (a law per joint per lane).
//! - [`law::LaneLaw`]: one lane's law decoded from a particle's parameters, as the
//!   controller FMU runs it.
//! - [`serve`]: runs it as a worker's controller process.
mod controller_node;
pub mod kind;
pub mod law;
pub mod objectives;
mod sensor;
mod serve;

pub use controller_node::TrackingController;
pub use kind::ControllerKind;
pub use serve::serve;
pub mod fuzzy;
pub mod fuzzy_pid;
pub mod params;
pub mod pid;
pub use fuzzy_pid::{FuzzyPid, ScaleFactors};
pub use params::{FuzzyPidLayout, ParamBounds, ParamGroups, Vertices};
