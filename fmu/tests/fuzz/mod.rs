//! Seeded mutation of valid inputs, shared by the fuzz tests of outside input (the FMU's
//! model description, robot model files, configs): a few random edits of a valid text,
//! each a byte flipped, a range cut, the text truncated, a range repeated elsewhere, a
//! fragment spliced in, or random bytes inserted. Seeded, so every failure reproduces.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// `text` with 1 to 8 random edits; `splices` are fragments worth splicing in (markup of
/// the format, so that edits reach the parser's paths rather than only break the syntax).
pub fn mutate(rng: &mut ChaCha8Rng, text: &str, splices: &[&str]) -> Vec<u8> {
    let mut b = text.as_bytes().to_vec();
    for _ in 0..rng.random_range(1..=8) {
        if b.is_empty() {
            break;
        }
        let at = rng.random_range(0..b.len());
        match rng.random_range(0..6) {
            0 => b[at] = rng.random(),
            1 => {
                let end = (at + rng.random_range(1..200)).min(b.len());
                b.drain(at..end);
            }
            2 => b.truncate(at),
            3 => {
                let end = (at + rng.random_range(1..400)).min(b.len());
                let copy = b[at..end].to_vec();
                let to = rng.random_range(0..=b.len());
                b.splice(to..to, copy);
            }
            4 => {
                let s = splices[rng.random_range(0..splices.len())].as_bytes();
                b.splice(at..at, s.iter().copied());
            }
            _ => {
                let n = rng.random_range(1..64);
                let junk: Vec<u8> = (0..n).map(|_| rng.random()).collect();
                b.splice(at..at, junk);
            }
        }
    }
    b
}

/// The inputs per fuzz target: `COSIM_FUZZ_CASES` when set (a long run: `COSIM_FUZZ_CASES=1000000
/// cargo test --release fuzz`), else `default` (the short pass CI runs).
pub fn cases(default: usize) -> usize {
    std::env::var("COSIM_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .filter(|&n| n > 0)
        .unwrap_or(default)
}

/// Up to `max - 1` random bytes (the random-input half of every fuzz target).
pub fn random_bytes(rng: &mut ChaCha8Rng, max: usize) -> Vec<u8> {
    let n = rng.random_range(0..max);
    (0..n).map(|_| rng.random()).collect()
}
