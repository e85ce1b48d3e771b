//! cosim-optimizer: the coordinator of a study and the `cosim` command line.
//!
//! A study tunes a robot arm's controller with a particle swarm, every evaluation a full
//! closed-loop episode run by an ensemble of plant and controller workers. The swarms are
//! the [`cosim_swarm`] crate (usable alone); the arm, its kinematics and the two plants
//! (rigid-body dynamics, rapier3d) are [`cosim_plant`]; the PID, the fuzzy PID and the objectives are [`cosim_controller`];
//! the wire types and the lock-step exchange are [`cosim_bus`]. This crate joins them.
//!
//! # Brief overview
//!
//! * [`coordinator::RunConfig`] (`coordinator/config.rs`): everything a run needs, with
//!   every default, read from TOML and validated at the edge. `cosim config` prints it.
//! * [`coordinator::Ensemble`] (`coordinator/ensemble.rs`, `coordinator/process.rs`): W
//!   workers, each a plant and a controller process over iceoryx2 (or one in-process thread),
//!   fed episodes of B lanes; it restarts a worker that dies, falls silent or sends
//!   malformed samples, and re-runs its episode.
//! * [`coordinator::ArmStudy`] (`coordinator/study.rs`): the closed loop as a
//!   [`cosim_swarm::problem::Problem`]. It packs particles into episodes
//!   ([`coordinator::episode_spec`]), checks every result that comes back and maps it to
//!   the objectives.
//! * [`coordinator::run_study`] (`coordinator/run.rs`): config in, swarm run over the
//!   ensemble, [`coordinator::RunResult`] (`result.json`) out. The reference trajectory is
//!   built in `coordinator/reference.rs`; Ctrl-C handling is [`coordinator::interrupt`].
//! * [`cli`]: the `cosim` binary's subcommands. Each domain's commands live in its own crate
//!   (`cosim_plant::cli`: fk, ik, trajectory, torques and the plant benchmarks;
//!   `cosim_controller::cli`: fuzzy eval/surface/export and the fuzzy benchmark); this
//!   crate holds `run`, `eval`, `config`, `optimize`, the ensemble and swarm benchmarks and
//!   the dispatch.
//! * [`report`]: what a run writes beside `result.json` (the CSV files, points A/B/C
//!   replayed with their traces, the paper's tables and figures, `report.md`); `cosim
//!   report DIR` rebuilds it from the files.
pub mod cli;
pub mod compare;
pub mod coordinator;
pub mod report;
