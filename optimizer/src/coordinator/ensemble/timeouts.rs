//! How long the coordinator waits for one episode's result, and what it says when a wait
//! ran out (or the peer died).

use super::lifecycle::EnsembleSetup;
use cosim_bus::ExchangeError;
use std::time::Duration;

/// The longest wait for one episode's result: every state of the episode may take up to
/// the step timeout (the controller reports a plant silent for longer itself), plus the
/// startup timeout as a margin.
pub fn result_timeout(setup: &EnsembleSetup) -> Duration {
    let cfg = &setup.config;
    let steps = setup.reference.steps as u64 + 1;
    Duration::from_millis(
        cfg.step_timeout_ms
            .saturating_mul(steps)
            .saturating_add(cfg.startup_timeout_ms),
    )
}

/// An exchange error as a message that says what to do.
pub(super) fn exchange_advice(e: &ExchangeError) -> String {
    match e {
        ExchangeError::PeerDead { .. } => e.to_string(),
        ExchangeError::Timeout { .. } => {
            format!("{e}; is the process stuck? raise --step-timeout if episodes are long")
        }
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::super::super::config::EnsembleConfig;
    use super::*;
    use cosim_bus::Reference;
    use cosim_fmu::plant::PlantSource;
    use cosim_model::model::ArmModel;
    use cosim_plant::PlantSpec;

    fn setup(steps: usize, step_timeout_ms: u64) -> EnsembleSetup {
        EnsembleSetup {
            config: EnsembleConfig {
                step_timeout_ms,
                startup_timeout_ms: 10_000,
                ..EnsembleConfig::default()
            },
            arm: ArmModel::single_joint(),
            plant_arm: Vec::new(),
            plant: PlantSource::Engine(PlantSpec {
                engine: cosim_plant::PlantEngine::Rapier,
                ..PlantSpec::default()
            }),
            reference: Reference {
                tag: 1,
                dt: 1e-3,
                steps,
                dof: 1,
                data: Vec::new(),
                kinematics: Vec::new(),
            },
            max_param_values: 3,
        }
    }

    #[test]
    fn the_wait_for_a_result_grows_with_the_episode_not_a_fixed_cap() {
        assert_eq!(
            result_timeout(&setup(999, 5000)),
            Duration::from_millis(1000 * 5000 + 10_000)
        );
        // 10^7 steps: far beyond the 600 s the wait was once capped at.
        assert!(result_timeout(&setup(10_000_000, 5000)) > Duration::from_secs(600));
        // No overflow, whatever the numbers.
        assert!(result_timeout(&setup(usize::MAX - 1, u64::MAX)) >= Duration::from_secs(600));
    }
}
