//! The coordinator's decoders of outside input against what a peer or a file may hold: the
//! hosts protocol's requests (an agent reads them from the network) and replies (the
//! coordinator reads them from agents), `result.json`, and the checkpoint's records, each
//! a valid encoding mutated at random (seeded) or random bytes. Whatever the input, the
//! decoder answers (a value, or an error in words) without a panic, within a time bound
//! per input; a reply that decodes is checked against its job before anything indexes it.

#[path = "../../../fmu/tests/fuzz/mod.rs"]
mod fuzz;

use super::checkpoint::{RunRecord, StateRecord};
use super::remote::wire::tests::{done, job};
use super::remote::wire::{
    check_done, decode_reply, decode_request, encode, program_version, BatchRequest, Reply,
    Request, StudySetup, HOST_PROTOCOL,
};
use super::{RunConfig, RunResult};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::time::{Duration, Instant};

/// Inputs per target in the short pass (`COSIM_FUZZ_CASES` sets a long run's; the
/// long runs' figures are in docs/benchmarks.md).
const CASES: usize = 3_000;
/// The longest any one input may take to decode (generous: a debug build on a loaded
/// machine; a decode takes microseconds).
const BOUND: Duration = Duration::from_millis(500);

/// Runs `decode` on `CASES` mutations of each of `valid` and on random bytes; every
/// error must have words.
fn fuzz_target(
    seed: u64,
    valid: &[Vec<u8>],
    splices: &[&str],
    mut decode: impl FnMut(&[u8]) -> Result<(), String>,
) -> (usize, usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut ok, mut refused) = (0, 0);
    for case in 0..fuzz::cases(CASES) {
        let input = if case % 10 == 9 {
            fuzz::random_bytes(&mut rng, 512)
        } else {
            let base = &valid[case % valid.len()];
            let text = String::from_utf8_lossy(base);
            fuzz::mutate(&mut rng, &text, splices)
        };
        let started = Instant::now();
        match decode(&input) {
            Ok(()) => ok += 1,
            Err(e) => {
                assert!(!e.trim().is_empty(), "case {case}: an error without words");
                refused += 1;
            }
        }
        assert!(
            started.elapsed() < BOUND,
            "case {case} (seed {seed}) took {:?} to decode",
            started.elapsed()
        );
    }
    (ok, refused)
}

const JSON_SPLICES: &[&str] = &[
    "{",
    "}",
    "[",
    "]",
    ",",
    ":",
    "\"",
    "null",
    "true",
    "-1",
    "1e999",
    "4294967296",
    "18446744073709551616",
    "\"kind\":",
    "\"batch\"",
    "\"done\"",
    "\"lanes\":",
    "\"values\":",
    "\"objectives\":",
    "[1e308,1e308]",
    "\"\\u0000\"",
    "\"\\ud800\"",
    "0.0",
    "NaN",
];

#[test]
fn hosts_requests_decode_or_are_refused_in_words() {
    let config = RunConfig::preset("quick").unwrap();
    let arm = super::study_arm(&config).unwrap();
    let setup = StudySetup {
        study: config.study.clone(),
        arm,
    };
    let digest = setup.digest();
    let valid = vec![
        encode(&Request::Hello {
            protocol: HOST_PROTOCOL,
            version: program_version(),
        }),
        encode(&Request::Study {
            protocol: HOST_PROTOCOL,
            version: program_version(),
            digest: digest.clone(),
            setup: Box::new(setup),
        }),
        encode(&Request::Batch(BatchRequest {
            protocol: HOST_PROTOCOL,
            version: program_version(),
            digest,
            run: "r1".into(),
            episode: 9,
            lanes: 4,
            n_params: 3,
            controller: 1,
            layout: 0,
            values: vec![0.5; 12],
            variants: vec![0, 1, 2, 0],
        })),
    ];
    let (ok, refused) = fuzz_target(1, &valid, JSON_SPLICES, |b| {
        match decode_request(b) {
            // A study that decodes is then checked by the agent: its arm and study.
            Ok(Request::Study { setup, .. }) => {
                setup.arm.validate().map_err(|e| e.to_string())?;
                setup
                    .study
                    .validate_for(&setup.arm)
                    .map_err(|e| e.to_string())
            }
            Ok(_) => Ok(()),
            Err(e) => Err(e.to_string()),
        }
    });
    eprintln!("requests: {ok} decoded, {refused} refused");
    assert!(ok > 0 && refused > 0);
}

#[test]
fn hosts_replies_decode_and_are_checked_against_their_job_or_are_refused() {
    let valid = vec![
        encode(&Reply::Done(done(2))),
        encode(&Reply::Busy),
        encode(&Reply::Hello {
            protocol: HOST_PROTOCOL,
            version: program_version(),
            name: "lab-pc".into(),
            workers: 2,
            lanes: 64,
        }),
        encode(&super::remote::wire::refused("no")),
    ];
    let job = job(2);
    let (ok, refused) = fuzz_target(2, &valid, JSON_SPLICES, |b| match decode_reply(b) {
        Ok(Reply::Done(d)) => check_done(&d, &job, "r1", "lab-pc")
            .map(|_| ())
            .map_err(|e| e.to_string()),
        Ok(_) => Ok(()),
        Err(e) => Err(e.to_string()),
    });
    eprintln!("replies: {ok} accepted, {refused} refused");
    assert!(ok > 0 && refused > 0);
}

#[test]
fn result_files_load_or_are_refused_in_words() {
    let text = include_str!("../../../python/tests/data/quick-pid/result.json");
    RunResult::from_json(text).expect("the committed result loads");
    let (ok, refused) = fuzz_target(3, &[text.as_bytes().to_vec()], JSON_SPLICES, |b| {
        let text = std::str::from_utf8(b).map_err(|e| format!("not UTF-8: {e}"))?;
        RunResult::from_json(text)
            .map(|_| ())
            .map_err(|e| e.to_string())
    });
    eprintln!("result.json: {ok} loaded, {refused} refused");
    assert!(refused > 0);
}

#[test]
fn checkpoint_records_decode_or_are_refused_in_words() {
    let dir = tempfile::tempdir().unwrap();
    let config = RunConfig::preset("single-joint").unwrap();
    let mut config = config;
    config.swarm.population = 4;
    config.swarm.iterations = Some(1);
    config.study.duration = 0.05;
    config.ensemble.transport = super::Transport::Inproc;
    let run = dir.path().join("run");
    let rd = super::RunDir::open(&run, super::OpenMode::New).unwrap();
    super::run_study_in(&rd, super::Start::New(config), |_| {}).unwrap();
    let mut valid = Vec::new();
    for entry in walk(&run) {
        if entry.extension().is_some_and(|e| e == "json") {
            valid.push(std::fs::read(&entry).unwrap());
        }
    }
    assert!(!valid.is_empty(), "the run wrote no JSON");
    let (ok, refused) = fuzz_target(4, &valid, JSON_SPLICES, |b| {
        let text = std::str::from_utf8(b).map_err(|e| format!("not UTF-8: {e}"))?;
        let run = serde_json::from_str::<RunRecord>(text).map(|_| ());
        let state = serde_json::from_str::<StateRecord>(text).map(|_| ());
        let batch = serde_json::from_str::<Vec<super::EvaluationRecord>>(text).map(|_| ());
        run.or(state).or(batch).map_err(|e| e.to_string())
    });
    eprintln!("checkpoint records: {ok} decoded, {refused} refused");
    assert!(refused > 0);
}

fn walk(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                out.extend(walk(&p));
            } else {
                out.push(p);
            }
        }
    }
    out
}
