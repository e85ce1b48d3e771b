//! Robot model files against what a file from elsewhere may hold: the built-in arms written
//! as TOML and URDF, and a committed industrial URDF, mutated at random (seeded), and
//! random bytes. Whatever the input, the readers (`from_toml_str`, `from_urdf_str`) and
//! `validate` give an answer (a model, or an error in words) without a panic, quickly.
#![allow(clippy::unwrap_used)] // a test that cannot unwrap has failed, with its message

#[path = "../../fmu/tests/fuzz/mod.rs"]
mod fuzz;

use cosim_model::model::ArmModel;
use cosim_model::model_file::{from_toml_str, to_toml_string};
use cosim_model::urdf::{from_urdf_str, to_urdf_string, UrdfImport};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use std::time::{Duration, Instant};

/// Inputs per target in the short pass (`COSIM_FUZZ_CASES` sets a long run's).
const CASES: usize = 3000;
const BOUND: Duration = Duration::from_millis(500);

const TOML_SPLICES: [&str; 10] = [
    "[[joints]]\n",
    "[[links]]\n",
    "mass = -1.0\n",
    "torque_limit = 1e309\n",
    "axis = [0.0, 0.0, 0.0]\n",
    "inertia = [[1e300, 0, 0], [0, 0, 0], [0, 0, 0]]\n",
    "name = \"\"\n",
    "= = =",
    "\"\\u0000\"",
    "[units]\nlength = \"furlong\"\n",
];

const URDF_SPLICES: [&str; 10] = [
    "<joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"a\"/></joint>",
    "<link name=\"a\"/>",
    "<limit lower=\"1\" upper=\"-1\" effort=\"-5\" velocity=\"nan\"/>",
    "<axis xyz=\"0 0 0\"/>",
    "<origin xyz=\"1e309 0 0\" rpy=\"nan 0 0\"/>",
    "<inertial><mass value=\"-1\"/><inertia ixx=\"0\"/></inertial>",
    "<joint name=\"j2\" type=\"continuous\"><parent link=\"x\"/><child link=\"y\"/></joint>",
    "</robot>",
    "<robot name=\"r\">",
    "&#0;&amp;",
];

fn timed(case: &str, text: &str, read: impl FnOnce() + std::panic::UnwindSafe) {
    let start = Instant::now();
    assert!(
        std::panic::catch_unwind(read).is_ok(),
        "{case}: the reader panicked on:\n{text}"
    );
    assert!(start.elapsed() < BOUND, "{case}: {:?}", start.elapsed());
}

fn read_toml(case: &str, text: &str) {
    timed(case, text, || {
        if let Ok(m) = from_toml_str(text, Path::new("fuzz.toml")) {
            let _ = m.validate();
        }
    });
}

fn read_urdf(case: &str, text: &str) {
    timed(case, text, || {
        for tip in [None, Some("tool0".to_string())] {
            let options = UrdfImport {
                tip_link: tip,
                ..UrdfImport::default()
            };
            if let Ok(m) = from_urdf_str(text, &options) {
                let _ = m.validate();
            }
        }
    });
}

#[test]
fn mutated_model_files_get_an_answer_never_a_panic() {
    let arms = [ArmModel::paper_6dof(), ArmModel::single_joint()];
    let industrial = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../plant/tests/data/industrial_6r.urdf"
    ))
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for arm in &arms {
        let toml = to_toml_string(arm);
        assert!(from_toml_str(&toml, Path::new("arm.toml")).is_ok());
        for case in 0..fuzz::cases(CASES) {
            let text =
                String::from_utf8_lossy(&fuzz::mutate(&mut rng, &toml, &TOML_SPLICES)).into_owned();
            read_toml(&format!("{} toml, case {case}", arm.name), &text);
        }
    }
    let urdfs: Vec<String> = arms
        .iter()
        .map(to_urdf_string)
        .chain([industrial])
        .collect();
    for (i, urdf) in urdfs.iter().enumerate() {
        for case in 0..fuzz::cases(CASES) {
            let text =
                String::from_utf8_lossy(&fuzz::mutate(&mut rng, urdf, &URDF_SPLICES)).into_owned();
            read_urdf(&format!("urdf {i}, case {case}"), &text);
        }
    }
}

#[test]
fn random_bytes_as_model_files_get_an_answer_never_a_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for case in 0..fuzz::cases(CASES) {
        let bytes = fuzz::random_bytes(&mut rng, 2048);
        let text = String::from_utf8_lossy(&bytes).into_owned();
        read_toml(&format!("random toml {case}"), &text);
        read_urdf(&format!("random urdf {case}"), &text);
    }
}
