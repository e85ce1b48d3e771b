//! FIS files against what a file from elsewhere may hold: the default fuzzy PID's FIS
//! written as TOML, mutated at random (seeded), and random bytes. Whatever the input,
//! `parse_fis` gives an answer (a FIS, or an error in words) without a panic, quickly, and
//! a FIS it accepts compiles and infers a finite output for a finite input.
#![allow(clippy::unwrap_used)] // a test that cannot unwrap has failed, with its message

#[path = "../../fmu/tests/fuzz/mod.rs"]
mod fuzz;

use cosim_controller::fuzzy::{default_fis, parse_fis, to_toml};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::time::{Duration, Instant};

/// Inputs per target in the short pass (`COSIM_FUZZ_CASES` sets a long run's).
const CASES: usize = 3000;
/// The longest one input may take (a debug build on a loaded machine).
const BOUND: Duration = Duration::from_millis(500);

const SPLICES: &[&str] = &[
    "[",
    "]",
    "[[",
    "]]",
    "=",
    "\"",
    "\n",
    "[[inputs]]",
    "[[outputs]]",
    "[[rules]]",
    "name = ",
    "range = [",
    "terms = ",
    "kind = \"trapezoid\"",
    "params = [",
    "-1e308",
    "1e999",
    "nan",
    "inf",
    "18446744073709551616",
    "weight = ",
    "if = ",
    "then = ",
];

fn answer(case: &str, bytes: &[u8]) {
    let started = Instant::now();
    if let Ok(text) = std::str::from_utf8(bytes) {
        match parse_fis(text) {
            Ok(fis) => {
                // An accepted FIS is usable: it compiles and infers finite outputs.
                let compiled = fis.compile();
                let mut out = vec![0.0; fis.outputs().len()];
                compiled.infer(&vec![0.0; fis.inputs().len()], &mut out);
                assert!(out.iter().all(|v| v.is_finite()), "{case}: {out:?}");
            }
            Err(e) => assert!(
                !e.to_string().trim().is_empty(),
                "{case}: an error without words"
            ),
        }
    }
    assert!(
        started.elapsed() < BOUND,
        "{case} took {:?}",
        started.elapsed()
    );
}

#[test]
fn mutated_fis_files_get_an_answer_never_a_panic() {
    let text = to_toml(&default_fis());
    assert!(parse_fis(&text).is_ok(), "the default FIS reads back");
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for case in 0..fuzz::cases(CASES) {
        answer(
            &format!("case {case}"),
            &fuzz::mutate(&mut rng, &text, SPLICES),
        );
    }
}

#[test]
fn random_bytes_get_an_answer_never_a_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    for case in 0..fuzz::cases(CASES) {
        let bytes = fuzz::random_bytes(&mut rng, 512);
        answer(&format!("case {case}"), &bytes);
    }
}
