//! Study configs against what a file from elsewhere may hold: the presets' effective
//! configs as TOML, mutated at random (seeded), layered on a preset as `--config` is, and
//! random bytes. Whatever the input, `RunConfig::from_toml` and `layered_config` give an
//! answer (a checked config, or an error naming the key) without a panic, quickly.
#![allow(clippy::unwrap_used)] // a test that cannot unwrap has failed, with its message

#[path = "../../fmu/tests/fuzz/mod.rs"]
mod fuzz;

use cosim_optimizer::coordinator::preset::layered_config;
use cosim_optimizer::coordinator::RunConfig;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::time::{Duration, Instant};

/// Inputs per target in the short pass (`COSIM_FUZZ_CASES` sets a long run's).
const CASES: usize = 2000;
const BOUND: Duration = Duration::from_millis(500);

const SPLICES: [&str; 12] = [
    "[study.constraints]\nmax_tool_deviation_mm = -1\n",
    "population = 4294967296\n",
    "iterations = 0\n",
    "dt = 1e-300\n",
    "duration = 1e300\n",
    "lanes = 0\n",
    "gravity = [1e309, 0, 0]\n",
    "[study.fmu]\nfile = \"/nonexistent.fmu\"\n",
    "objectives = [\"itae\", \"itae\", \"itae\", \"itae\", \"itae\"]\n",
    "model = \"/dev/zero\"\n",
    "[[x]]\n",
    "seed = -1\n",
];

fn read(case: &str, text: &str) {
    let start = Instant::now();
    let outcome = std::panic::catch_unwind(|| {
        let _ = RunConfig::from_toml(text);
        let _ = layered_config(Some("quick"), Some(("fuzz.toml", text)));
    });
    assert!(
        outcome.is_ok(),
        "{case}: the config reader panicked on:\n{text}"
    );
    assert!(start.elapsed() < BOUND, "{case}: {:?}", start.elapsed());
}

#[test]
fn mutated_configs_get_an_answer_never_a_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for preset in ["quick", "paper"] {
        let text = layered_config(Some(preset), None).unwrap().to_toml();
        assert!(RunConfig::from_toml(&text).is_ok(), "{preset}");
        for case in 0..fuzz::cases(CASES) {
            let bytes = fuzz::mutate(&mut rng, &text, &SPLICES);
            read(
                &format!("{preset}, case {case}"),
                &String::from_utf8_lossy(&bytes),
            );
        }
    }
}

#[test]
fn random_bytes_as_configs_get_an_answer_never_a_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for case in 0..fuzz::cases(CASES) {
        let bytes = fuzz::random_bytes(&mut rng, 2048);
        read(&format!("random {case}"), &String::from_utf8_lossy(&bytes));
    }
}
