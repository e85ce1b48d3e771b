//! cosim-optimizer: the coordinator of a study.
//!
//! A study tunes a robot arm's controller with a particle swarm, every evaluation a full
//! closed-loop episode run by an ensemble of plant and controller workers. The swarms are
//! the [`cosim_swarm`] crate (usable alone); the arm, its kinematics and dynamics are
//! [`cosim_model`]; the two plants (rigid-body dynamics, rapier3d) are [`cosim_plant`]; the
//! PID, the fuzzy PID and the objectives are [`cosim_controller`]; the wire types and the
//! lock-step exchange are [`cosim_bus`]. This crate joins them. The `cosim` command line
//! (crate `cosim-cli`) and the report (crate `cosim-report`) are built on it.
//!
//! # A study in ten lines
//!
//! ```
//! use cosim_optimizer::{run_study, RunConfig, Transport};
//!
//! // The small single-joint study (a PID tuned by PSO for ITAE), two iterations,
//! // its episodes stepped in this process.
//! let mut config = RunConfig::preset("single-joint")?;
//! config.swarm.iterations = Some(2);
//! config.ensemble.transport = Transport::Inproc;
//! let result = run_study(&config, |it| eprintln!("iteration {}", it.iteration))?;
//! println!("best ITAE {:?}", result.best.objectives);
//! assert_eq!(result.front.len(), 1); // one objective: one best point
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! With `Transport::Shm` (the default) each worker is a plant and a controller process
//! started from this executable as `plant` and `controller` subcommands, which is what the
//! `cosim` binary is: a program of your own uses the in-process transport, or names the
//! worker processes with `config.ensemble.plant_cmd`. [`run_study_in`] runs in a
//! directory with a checkpoint after every iteration, resumable.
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
//!
//! # Features
//!
//! * `hosts`: other machines over Zenoh (`coordinator::remote`: `cosim host` agents and
//!   `run --connect`). Off by default: zenoh is most of a fresh build's time.
//! * `clap`: `clap::ValueEnum` on the config's enums, for command lines.
pub mod coordinator;

pub use coordinator::{
    run_study, run_study_in, CoordinatorError, RunConfig, RunConfigError, RunDir, RunResult, Start,
    StudyConfig, Transport,
};
