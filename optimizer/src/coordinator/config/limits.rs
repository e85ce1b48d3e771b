//! The largest values a config may give (beside the wire's `cosim_bus::MAX_LANES`,
//! `MAX_WORKERS` and `MAX_SUBSTEPS`).

/// The largest swarm population (and dynamic range) a study accepts.
pub const MAX_POPULATION: usize = 100_000;

/// The most swarm iterations a study accepts.
pub const MAX_ITERATIONS: usize = 1_000_000;

/// The most evaluations a study may plan (every one is kept in memory and in
/// `result.json`).
pub(crate) const MAX_EVALUATIONS: u64 = 100_000_000;

/// The largest upper bound of a gain or scale factor a config may give.
pub(crate) const MAX_GAIN: f64 = 1e9;

/// The largest upper bound of a membership domain a config may give.
pub(crate) const MAX_DOMAIN: f64 = 1e3;

/// The longest timeout a config may give (ms): a day.
pub const MAX_TIMEOUT_MS: u64 = 86_400_000;

/// The most restarts of a worker a config may allow.
pub(crate) const MAX_RESTARTS: u32 = 100;
