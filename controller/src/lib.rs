//! cosim-controller: PID and fuzzy-PID controllers and their objectives.
pub mod pid;
