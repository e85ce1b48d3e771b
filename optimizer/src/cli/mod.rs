//! The `cosim` command line: clap arguments, validated into configs, then run.
//!
//! Each subcommand lives in its own module with its clap `Args` (or `Subcommand`) type and
//! a `run` function returning `anyhow::Result<()>`.

use clap::{Parser, Subcommand};

// -- subcommand modules (one line each; keep this list sorted) --

/// cosim: tune fuzzy-PID controllers of robot arms with particle swarms, every fitness
/// evaluation a closed-loop physics simulation over shared memory.
#[derive(Debug, Parser)]
#[command(name = "cosim", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    // -- subcommand variants (one each; keep this list sorted) --
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        // -- subcommand dispatch (one arm each; keep this list sorted) --
    }
}
