//! The run configuration: every default in one TOML-(de)serialisable tree, validated at
//! the edge (`cosim run --config FILE`; `cosim config` prints the defaults).
//!
//! - [`RunConfig`] (here): the seed and the three tables;
//! - [`StudyConfig`] and what it holds (`study.rs`): the simulated closed loop;
//! - [`ObjectiveList`] (`objectives.rs`): what a study minimises, by name;
//! - [`Constraints`] (`constraints.rs`): what a controller must meet to count;
//! - [`EnsembleConfig`] (`ensemble.rs`): how evaluations are farmed out;
//! - `limits.rs`: the largest values a config may give ([`MAX_POPULATION`], ...);
//! - `validate.rs`: every check, one named step per table and concern, and
//!   [`RunConfigError`], which names the field.

mod constraints;
mod ensemble;
mod limits;
mod objectives;
mod study;
mod validate;

pub use constraints::{Constraints, JointLimits, Reading};
pub use ensemble::{EnsembleConfig, Transport};
pub use limits::*;
pub use objectives::ObjectiveList;
pub use study::{ControllerChoice, FuzzyStudyConfig, ReferenceConfig, ReferenceKind, StudyConfig};
pub use validate::RunConfigError;

use cosim_swarm::SwarmConfig;
use serde::{Deserialize, Serialize};
use validate::bad;

/// Everything a study needs. Same config and seed: the same result file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    /// Seed of the swarm's generator. Default 1.
    pub seed: u64,
    /// What is simulated and optimised.
    pub study: StudyConfig,
    /// The swarm.
    pub swarm: SwarmConfig,
    /// How evaluations are farmed out.
    pub ensemble: EnsembleConfig,
}

impl Default for RunConfig {
    fn default() -> Self {
        let swarm = SwarmConfig {
            algorithm: cosim_swarm::Algorithm::Pso,
            population: 24,
            iterations: Some(12),
            ..SwarmConfig::default()
        };
        Self {
            seed: 1,
            study: StudyConfig::default(),
            swarm,
            ensemble: EnsembleConfig::default(),
        }
    }
}

impl RunConfig {
    /// Parses a TOML config; unknown keys are errors.
    pub fn from_toml(text: &str) -> Result<Self, RunConfigError> {
        let config: Self = toml::from_str(text).map_err(|e| bad("(file)", e.to_string()))?;
        config.validate()?;
        Ok(config)
    }

    /// The config as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn defaults_round_trip_through_toml() {
        let c = RunConfig::default();
        c.validate().unwrap();
        assert_eq!(RunConfig::from_toml(&c.to_toml()).unwrap(), c);
    }

    #[test]
    fn robust_tuning_is_checked_and_refused_on_an_fmu_plant() {
        let text = "[study.robust]\nvariants = 4\npayload_mass = [0, 2]\n";
        let mut c = RunConfig::from_toml(text).unwrap();
        assert!(c.study.robust.is_on());
        assert_eq!(RunConfig::from_toml(&c.to_toml()).unwrap(), c);
        c.study.fmu = Some(cosim_fmu::plant::FmuSource {
            file: "arm.fmu".into(),
            map: Default::default(),
        });
        let err = c.validate().unwrap_err();
        assert_eq!(err.field, "study.robust");
        assert!(err.reason.contains("cannot apply plant variants"), "{err}");
        let err = RunConfig::from_toml("[study.robust]\ndamping_scale = [1.2, 0.8]\n").unwrap_err();
        assert_eq!(err.field, "study.robust.damping_scale");
        assert!(err.reason.contains("upside down"), "{err}");
        let err = RunConfig::from_toml("[study.robust]\naggregate = \"median\"\n").unwrap_err();
        assert!(err.reason.contains("cvar:ALPHA"), "{err}");
        // Off, it is not written: nominal studies' files are as before.
        assert!(!RunConfig::default().to_toml().contains("robust"));
    }

    #[test]
    fn bad_values_name_their_field() {
        let err = RunConfig::from_toml("[ensemble]\nlanes = 0\n").unwrap_err();
        assert_eq!(err.field, "ensemble.lanes");
        let err = RunConfig::from_toml("[study]\nbogus = 1\n").unwrap_err();
        assert!(err.reason.contains("bogus"), "{err}");
    }
}
