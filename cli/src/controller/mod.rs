//! The controller crate's command lines: the controller process and the `cosim fuzzy` and
//! `cosim bench fuzzy` subcommands (the `cosim` binary only dispatches to them).
//!
//! Each module has its clap `Args` (or `Subcommand`) type and a `run` function returning
//! `anyhow::Result<()>`.

pub mod bench_fuzzy;
pub mod fuzzy;
pub mod process;

pub use process::{run, ControllerArgs};
