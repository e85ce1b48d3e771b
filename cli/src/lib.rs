//! cosim-cli: the `cosim` command line, the only crate with clap. It parses flags,
//! validates them into the libraries' configs, builds ready objects and dispatches
//! (ripgrep's `crates/core`); the work is done by the libraries: [`cosim_optimizer`]
//! (studies, the ensemble, hosts), [`cosim_plant`], [`cosim_controller`],
//! [`cosim_model`] and [`cosim_swarm`].
//!
//! Each subcommand lives in its own module with its clap `Args` (or `Subcommand`) type and
//! a `run` function returning `anyhow::Result<()>`. [`plant`] and [`controller`] hold the
//! commands of those domains (the worker processes among them); the package's three
//! binaries are `cosim`, and `cosim-plant` and `cosim-controller`, which are the same code
//! as `cosim plant` and `cosim controller`, for workers started by hand or by
//! `--plant-cmd`.

use crate::plant::{bench_ik, bench_plant, kinematics, torques};
use clap::{Parser, Subcommand};

pub mod args;
pub mod controller;
pub mod plant;

// -- subcommand modules (one line each; keep this list sorted) --
pub mod bench_convergence;
pub mod bench_ensemble;
pub mod bench_hosts;
pub mod bench_hosts_sim;
pub mod bench_study;
pub mod bench_swarm;
pub mod compare;
pub mod config;
pub mod eval;
pub mod export;
pub mod host;
pub mod optimize;
pub mod report;
pub mod run;
pub mod soak;
pub mod stress;
pub mod study_args;
pub mod worker;

/// cosim: tune fuzzy-PID controllers of robot arms with particle swarms, every fitness
/// evaluation a closed-loop physics simulation over shared memory.
#[derive(Debug, Parser)]
#[command(
    name = "cosim",
    version,
    about = "cosim: tune the (fuzzy) PID controllers of robot arms with particle swarms; every evaluation is a closed-loop physics simulation, plant and controller exchanging states over iceoryx2 shared memory"
)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    // -- subcommand variants (one each; keep this list sorted) --
    /// Benchmarks: the ensemble against in-process (default), or `bench study|convergence|swarm|hosts|fuzzy|ik|plant`.
    Bench(BenchArgs),
    /// Compare PSO, DZIA-PSO and DP-DZIA-PSO on one study: same seeds, same budget,
    /// hypervolume, rank tests, a verdict on the paper's claim.
    Compare(compare::CompareArgs),
    /// Print the effective config (defaults, a --config file and flags) as TOML.
    Config(config::ConfigArgs),
    /// A worker's controller process (started by `cosim run`).
    Controller(controller::ControllerArgs),
    /// Evaluate given controller parameters once and print the objectives.
    Eval(eval::EvalArgs),
    /// Export to other tools: `export fmu` writes the arm's plant as an FMI 3.0
    /// co-simulation FMU.
    #[command(subcommand)]
    Export(export::ExportCommand),
    /// Serve episodes to coordinators on other machines (`cosim run --connect`) over
    /// Zenoh, on this machine's own workers.
    Host(host::HostArgs),
    /// A worker's plant process (started by `cosim run`).
    Plant(crate::plant::PlantArgs),
    /// Rebuild a run's figures and report.md from the files in its output directory.
    Report(report::ReportArgs),
    /// Run a study: tune the controller with the swarm, every evaluation a closed loop.
    Run(run::RunArgs),
    /// Kill plant and controller processes (SIGKILL) while episodes run; check that no
    /// episode is lost, duplicated or changed and that nothing is left behind.
    Stress(stress::StressArgs),
    /// Run a small study again and again for a time (default 30 min) through a local
    /// worker and a `cosim host` agent while killing plants, controllers, the agent and
    /// the coordinator (resumed); check every result and that memory, descriptors and
    /// shared memory stay flat (needs the `hosts` feature).
    Soak(soak::SoakArgs),
    /// Forward kinematics: JSON lines {"q": [...]} in, {"q", "T" (mm)} out.
    Fk(kinematics::FkArgs),
    /// Inverse kinematics: JSON lines {"T" (mm), "seed"} in, {"q", "ok", ...} out.
    Ik(kinematics::IkArgs),
    /// Writes a reference trajectory as CSV.
    Trajectory(kinematics::TrajectoryArgs),
    /// Drives the arm along a reference: joint torques (RNEA and rapier), speeds, motor sizing.
    Torques(torques::TorquesArgs),
    /// Fuzzy inference: evaluate a FIS, draw its control surfaces, export an optimised one.
    #[command(subcommand)]
    Fuzzy(controller::fuzzy::FuzzyCommand),
    /// Run one swarm on one test problem; write its front and history.
    Optimize(optimize::OptimizeArgs),
}

/// `cosim bench`: which benchmark.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct BenchArgs {
    /// Which benchmark (default: the ensemble).
    #[command(subcommand)]
    pub what: Option<BenchWhat>,
    /// Options of the ensemble benchmark.
    #[command(flatten)]
    pub ensemble: bench_ensemble::BenchEnsembleArgs,
}

/// The benchmarks.
#[derive(Debug, Subcommand)]
pub enum BenchWhat {
    /// The ensemble (processes over iceoryx2) against in-process threads.
    Ensemble(bench_ensemble::BenchEnsembleArgs),
    /// A plant engine (rapier or rigid) against a bare rapier step of the same world (us
    /// per lane-step).
    Plant(bench_plant::BenchPlantArgs),
    /// Fuzzy inference: ns per inference (default FIS) and per 6-DOF fuzzy-PID step.
    Fuzzy(controller::bench_fuzzy::BenchFuzzyArgs),
    /// IK: random reachable poses solved from the mid-range pose (success rate, mean and
    /// median time).
    Ik(bench_ik::BenchIkArgs),
    /// Discretisation error: the default study's controllers under both plant engines at
    /// 1, 2, 4, ... substeps, against the rigid-body plant at dt/64.
    Convergence(bench_convergence::BenchConvergenceArgs),
    /// The study's episode (preset paper: 6-DOF fuzzy PID, 10 s at 1 kHz) in-process and
    /// over the ensemble; the projected wall time of `cosim run --preset paper`.
    Study(bench_study::BenchStudyArgs),
    /// Swarms: PSO, DZIA-PSO, DP-DZIA-PSO on ZDT1-3 and four single-objective problems,
    /// medians over seeds.
    Swarm(bench_swarm::BenchSwarmArgs),
    /// The same particles through one local worker, two, and two `cosim host` agents on
    /// loopback (one worker each, own core): evals/s, ratio, per-batch overhead.
    Hosts(bench_hosts::BenchHostsArgs),
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        // -- subcommand dispatch (one arm each; keep this list sorted) --
        Command::Bench(args) => match args.what {
            None => bench_ensemble::run(args.ensemble),
            Some(BenchWhat::Convergence(a)) => bench_convergence::run(a),
            Some(BenchWhat::Ensemble(a)) => bench_ensemble::run(a),
            Some(BenchWhat::Plant(a)) => bench_plant::run(a),
            Some(BenchWhat::Ik(a)) => bench_ik::run(a),
            Some(BenchWhat::Fuzzy(a)) => controller::bench_fuzzy::run(a),
            Some(BenchWhat::Study(a)) => bench_study::run(a),
            Some(BenchWhat::Swarm(a)) => bench_swarm::run(a),
            Some(BenchWhat::Hosts(a)) => bench_hosts::run(a),
        },
        Command::Compare(args) => compare::run(args),
        Command::Config(args) => config::run(args),
        Command::Controller(args) => worker::run_controller(args),
        Command::Eval(args) => eval::run(args),
        Command::Export(cmd) => export::run(cmd),
        Command::Host(args) => host::run(args),
        Command::Plant(args) => worker::run_plant(args),
        Command::Report(args) => report::run(args),
        Command::Run(args) => run::run(args),
        Command::Stress(args) => stress::run(args),
        Command::Soak(args) => soak::run(args),
        Command::Fk(args) => kinematics::run_fk(args),
        Command::Ik(args) => kinematics::run_ik(args),
        Command::Trajectory(args) => kinematics::run_trajectory(args),
        Command::Torques(args) => torques::run(args),
        Command::Fuzzy(cmd) => controller::fuzzy::run(cmd),
        Command::Optimize(args) => optimize::run(args),
    }
}
