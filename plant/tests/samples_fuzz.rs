//! The shared-memory samples a plant process reads from another process, and the
//! episode result the coordinator reads, against what a faulty or hostile peer may
//! write: every byte random, or a valid sample with its fields set to extremes. Whatever
//! the sample, the checks the readers make (`check_spec` and the plant's `begin` before
//! anything indexes with the spec's counts; `validate_result` before the coordinator
//! reads a result) answer without a panic, and a plant that accepts a spec steps it with
//! any torques (NaN, infinities, huge) without a panic.
#![allow(clippy::unwrap_used)] // a test that cannot unwrap has failed, with its message

// Only `cases` of the shared fuzz helpers: a sample is not text to mutate.
#[allow(dead_code)]
#[path = "../../fmu/tests/fuzz/mod.rs"]
mod fuzz;

use cosim_bus::{
    check_spec, validate_result, zeroed_box, Command, EpisodeResult, EpisodeSpec, LaneVariant,
    PlantNode, WorkerStatus, MAX_DOF, MAX_LANES, MAX_LANE_DOF,
};
use cosim_model::model::ArmModel;
use cosim_plant::{EngineOptions, EnginePlant, PlantAdapter, PlantEngine};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Samples per target in the short pass (`COSIM_FUZZ_CASES` sets a long run's).
const CASES: usize = 2000;

/// A value of the kind a peer's bug writes: extremes, NaN, infinities, or random bits.
fn extreme_f64(rng: &mut ChaCha8Rng) -> f64 {
    match rng.random_range(0..8) {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => -f64::INFINITY,
        3 => f64::MAX,
        4 => -0.0,
        5 => f64::MIN_POSITIVE / 2.0,
        6 => rng.random_range(-10.0..10.0),
        _ => f64::from_bits(rng.random()),
    }
}

fn extreme_u32(rng: &mut ChaCha8Rng) -> u32 {
    match rng.random_range(0..5) {
        0 => 0,
        1 => u32::MAX,
        2 => rng.random_range(0..300),
        3 => 1,
        _ => rng.random(),
    }
}

fn valid_spec() -> Box<EpisodeSpec> {
    let mut spec: Box<EpisodeSpec> = zeroed_box();
    spec.episode = 3;
    spec.command = Command::Run as u32;
    spec.lanes = 4;
    spec.dof = 1;
    spec.dt = 1e-3;
    spec.steps = 20;
    spec.torque_limit[0] = 20.0;
    spec
}

fn random_spec(rng: &mut ChaCha8Rng, case: usize) -> Box<EpisodeSpec> {
    let mut spec = valid_spec();
    if case.is_multiple_of(4) {
        rng.fill(bytemuck::bytes_of_mut(spec.as_mut()));
        return spec;
    }
    for _ in 0..rng.random_range(1..=4) {
        match rng.random_range(0..11) {
            8 => spec.variants = extreme_u32(rng).min(2),
            9 => {
                // A lane's plant variant: a scale, the payload, the noise or the delay.
                spec.variants = 1;
                let v = &mut spec.variant[rng.random_range(0..MAX_LANES)];
                match rng.random_range(0..5) {
                    0 => v.mass_scale[rng.random_range(0..MAX_DOF)] = extreme_f64(rng),
                    1 => v.torque_scale[rng.random_range(0..MAX_DOF)] = extreme_f64(rng),
                    2 => v.payload_mass = extreme_f64(rng),
                    3 => v.noise_qd = extreme_f64(rng),
                    _ => v.delay = extreme_u32(rng),
                }
            }
            10 => {
                // Every lane nominal but one with a valid, perturbed arm.
                spec.variants = 1;
                spec.variant = [LaneVariant::nominal(); MAX_LANES];
                let v = &mut spec.variant[rng.random_range(0..4)];
                v.payload_mass = rng.random_range(0.0..5.0);
                v.mass_scale[0] = rng.random_range(0.5..2.0);
                v.damping_scale[0] = rng.random_range(0.5..2.0);
            }
            0 => spec.lanes = extreme_u32(rng),
            1 => spec.dof = extreme_u32(rng),
            2 => spec.steps = extreme_u32(rng),
            3 => spec.dt = extreme_f64(rng),
            4 => spec.gravity[rng.random_range(0..3)] = extreme_f64(rng),
            5 => spec.command = extreme_u32(rng),
            6 => spec.q0[rng.random_range(0..MAX_LANE_DOF)] = extreme_f64(rng),
            _ => spec.qd0[rng.random_range(0..MAX_LANE_DOF)] = extreme_f64(rng),
        }
    }
    spec
}

#[test]
fn plants_check_any_episode_spec_and_step_any_torques() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut accepted = 0;
    for engine in [PlantEngine::Rigid, PlantEngine::Rapier] {
        let plant = EnginePlant::new(engine, ArmModel::single_joint(), EngineOptions::default());
        let mut node = PlantAdapter::new(plant.unwrap());
        let mut q = vec![0.0; MAX_LANE_DOF];
        let mut qd = vec![0.0; MAX_LANE_DOF];
        for case in 0..fuzz::cases(CASES) {
            let spec = random_spec(&mut rng, case);
            let checked = check_spec(&spec);
            let begun = node.begin(&spec);
            // The plant never accepts what the shared check refuses.
            assert!(
                checked.is_ok() || begun.is_err(),
                "case {case}: the plant began an episode check_spec refuses: {checked:?}"
            );
            if begun.is_ok() {
                accepted += 1;
                let n = spec.lanes as usize * spec.dof as usize;
                for _ in 0..3 {
                    let tau: Vec<f64> = (0..n).map(|_| extreme_f64(&mut rng)).collect();
                    node.advance(&tau).unwrap();
                    node.write_state(&mut q[..n], &mut qd[..n]);
                }
            }
        }
    }
    assert!(accepted > 0);
}

#[test]
fn the_coordinator_checks_any_episode_result() {
    let mut rng = ChaCha8Rng::seed_from_u64(22);
    let spec = valid_spec();
    let (mut ok, mut refused) = (0, 0);
    for case in 0..fuzz::cases(CASES) {
        let mut result: Box<EpisodeResult> = zeroed_box();
        if case.is_multiple_of(3) {
            rng.fill(bytemuck::bytes_of_mut(result.as_mut()));
        } else {
            result.episode = spec.episode;
            result.lanes = spec.lanes;
            result.status = WorkerStatus::Ok as u32;
            result.n_objectives = 2;
            for _ in 0..rng.random_range(0..=3) {
                match rng.random_range(0..5) {
                    0 => result.n_objectives = extreme_u32(&mut rng),
                    1 => result.lanes = extreme_u32(&mut rng),
                    2 => result.status = extreme_u32(&mut rng),
                    3 => result.lane_status[rng.random_range(0..4)] = extreme_u32(&mut rng),
                    _ => result.objectives[rng.random_range(0..8)] = extreme_f64(&mut rng),
                }
            }
        }
        match validate_result(&spec, &result, "worker 0") {
            Ok(()) => ok += 1,
            Err(e) => {
                assert!(!e.to_string().trim().is_empty());
                refused += 1;
            }
        }
    }
    assert!(ok > 0 && refused > 0, "{ok} accepted, {refused} refused");
}
