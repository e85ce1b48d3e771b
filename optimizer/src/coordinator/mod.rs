//! The coordinator: runs a study's evaluations on an ensemble of workers.
//!
//! - [`RunConfig`]: every default, TOML, validated; [`preset`]: the presets and how a
//!   run's config is layered; [`BoundsConfig`]: the search bounds, derived from the arm.
//! - [`Ensemble`]: W workers (process pairs over iceoryx2, or in-process), fed episodes.
//! - [`ArmStudy`]: the closed loop as a [`cosim_swarm::problem::Problem`].
//! - [`run_study`]: config in, [`RunResult`] (`result.json`) out; [`run_study_in`]: the
//!   same in a [`RunDir`], checkpointed after every iteration and resumable
//!   ([`checkpoint`]).
//! - [`remote`]: `cosim host` agents on other machines serving the same queue over Zenoh.
//! - [`robust`]: a controller's figures over plant variants, and held-out variant sets.
//! - `test_hooks` (crate-private): the environment variables the end-to-end tests set to
//!   make shipped code fail on purpose (every one, read in one place; for tests only).

pub mod bounds;
pub mod checkpoint;
mod config;
mod ensemble;
mod error;
pub mod format;
pub mod interrupt;
pub mod preset;
pub mod process;
mod reference;
pub mod remote;
pub mod robust;
mod run;
mod study;
pub(crate) mod test_hooks;

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod decode_fuzz;

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a test that cannot unwrap has failed, with its message
mod gravity_tests;

pub use bounds::{BoundsConfig, StudyBounds};
pub use checkpoint::{OpenMode, RunDir};
pub use config::{
    Constraints, ControllerChoice, EnsembleConfig, FuzzyStudyConfig, JointLimits, ObjectiveList,
    Reading, ReferenceConfig, ReferenceKind, RunConfig, RunConfigError, StudyConfig, Transport,
    MAX_ITERATIONS, MAX_POPULATION, MAX_TIMEOUT_MS,
};
pub use ensemble::{result_timeout, Ensemble, EnsembleSetup, EnsembleWatch, Job, JobOutcome};
pub use error::CoordinatorError;
pub use reference::{build_reference, quintic_amplitudes};
pub use run::{
    connect_hosts, result_json, run_study, run_study_in, run_study_in_with, write_result, Best,
    RunInfo, RunResult, Start,
};
pub use study::{
    controller_code, ensemble_setup, episode_spec, fuzzy_layout, set_lane_variants, study_arm,
    study_bounds, ArmStudy, EvaluationRecord, Objectives, PointOutcome,
};
