//! The model-description reader against what a file from elsewhere may hold: valid FMI 3.0
//! and 2.0 descriptions mutated at random (bytes flipped, cut, repeated, spliced with
//! markup), and random bytes. Whatever the input, `parse_description` and `map` return an
//! answer (a description, or an error in words) without a panic, quickly. Seeded, so a
//! failure reproduces; the case that failed is printed.
#![allow(clippy::unwrap_used)] // a test that cannot unwrap has failed, with its message

use cosim_fmu::import::{map, parse_description, FmuMap, Names};
use cosim_fmu::layout::{
    instantiation_token, model_description, model_description_2, DescriptionOptions, Resource,
};
use cosim_model::model::ArmModel;
#[path = "fuzz/mod.rs"]
mod fuzz;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::{Duration, Instant};

/// Cases per seed corpus (each description, and random bytes) in the short pass
/// (`COSIM_FUZZ_CASES` sets a long run's).
const CASES: usize = 5000;
/// The longest one input may take (a debug build on a loaded 2-core machine).
const BOUND: Duration = Duration::from_millis(500);

fn corpus() -> Vec<String> {
    let mut out = Vec::new();
    for arm in [ArmModel::paper_6dof(), ArmModel::single_joint()] {
        let resource = Resource {
            arm,
            gravity: [0.0, 0.0, -9.81],
        };
        let token = instantiation_token(&resource.to_json());
        let options = DescriptionOptions::default();
        out.push(model_description(&resource, &token, &options));
        out.push(model_description_2(&resource, &token, &options));
    }
    out
}

/// Fragments that make a mutation reach the reader's paths rather than only break XML.
const SPLICES: [&str; 12] = [
    "<ScalarVariable name=\"tau[1]\" valueReference=\"1\">",
    "<Real/>",
    "</ScalarVariable>",
    "<Float64 name=\"q[1]\" valueReference=\"99999999999\"/>",
    "<Float64 valueReference=\"7\"/>",
    "<ModelVariables>",
    "</ModelVariables>",
    "&amp;&lt;&#0;&#xFFFFFF;",
    " causality=\"output\" ",
    "<![CDATA[ x ]]>",
    "<CoSimulation modelIdentifier=\"../../etc/x\"/>",
    "\u{0}\u{FEFF}\u{1F600}",
];

/// Reads `bytes` as a description and maps it for a random DOF and table: an answer, in
/// time, without a panic.
fn read(rng: &mut ChaCha8Rng, case: &str, bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    let dof = rng.random_range(1..=8);
    let table = if rng.random_bool(0.5) {
        FmuMap::default()
    } else {
        FmuMap {
            q: Names::List((1..=dof).map(|i| format!("q[{i}]")).collect()),
            gravity: Some(Names::Pattern("gravity[{i}]".into())),
            ..FmuMap::default()
        }
    };
    let start = Instant::now();
    let outcome = std::panic::catch_unwind(|| {
        if let Ok(d) = parse_description(&text) {
            let _ = map(&d, dof, &table);
        }
    });
    assert!(outcome.is_ok(), "{case}: the reader panicked on:\n{text}");
    assert!(
        start.elapsed() < BOUND,
        "{case}: {:?} for {} bytes",
        start.elapsed(),
        bytes.len()
    );
}

#[test]
fn mutated_descriptions_get_an_answer_never_a_panic() {
    let corpus = corpus();
    // The unmutated descriptions map as they should.
    for (i, xml) in corpus.iter().enumerate() {
        let d = parse_description(xml).unwrap();
        let dof = if i < 2 { 6 } else { 1 };
        assert!(map(&d, dof, &FmuMap::default()).is_ok(), "corpus {i}");
    }
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    for (i, xml) in corpus.iter().enumerate() {
        for case in 0..fuzz::cases(CASES) {
            let bytes = fuzz::mutate(&mut rng, xml, &SPLICES);
            read(&mut rng, &format!("corpus {i}, case {case}"), &bytes);
        }
    }
}

#[test]
fn random_bytes_get_an_answer_never_a_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    for case in 0..fuzz::cases(CASES) {
        let bytes = fuzz::random_bytes(&mut rng, 4096);
        read(&mut rng, &format!("random case {case}"), &bytes);
    }
    // Deep nesting and a long flat list are linear, not quadratic.
    let deep = "<a>".repeat(100_000);
    read(&mut rng, "deep nesting", deep.as_bytes());
    let mut many = String::from("<fmiModelDescription fmiVersion=\"3.0\"><ModelVariables>");
    for i in 0..100_000 {
        many.push_str(&format!("<Float64 name=\"v{i}\" valueReference=\"{i}\"/>"));
    }
    many.push_str("</ModelVariables></fmiModelDescription>");
    read(&mut rng, "100 000 variables", many.as_bytes());
}
