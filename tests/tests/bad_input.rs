//! Bad input at the edges, as a table: config files, command-line misuse, model files and
//! FIS files. Every case must fail fast (validation before any process starts) with a
//! non-zero exit, a message that says what is wrong in words (never a panic or Rust
//! Debug text), within a generous deadline, and without touching an existing output
//! directory that its `--out` names.
#![allow(clippy::unwrap_used)] // a test that cannot unwrap has failed, with its message

use cosim_tests::*;
use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

/// One bad input.
struct Case {
    /// What is tried, for the failure report.
    name: &'static str,
    /// The binary: `cosim`, `cosim-plant` or `cosim-controller`.
    bin: &'static str,
    /// Its arguments (run in the case's directory).
    args: &'static [&'static str],
    /// Files written into that directory first: (name, text).
    files: &'static [(&'static str, &'static str)],
    /// What standard error must contain.
    message: &'static str,
}

const fn case(
    name: &'static str,
    args: &'static [&'static str],
    files: &'static [(&'static str, &'static str)],
    message: &'static str,
) -> Case {
    Case {
        name,
        bin: "cosim",
        args,
        files,
        message,
    }
}

/// `cosim config --config c.toml`, with `c.toml` holding `text`.
macro_rules! config_file {
    ($name:expr, $text:expr, $message:expr) => {
        case(
            $name,
            &["config", "--config", "c.toml"],
            &[("c.toml", $text)],
            $message,
        )
    };
}

/// `cosim config --model FILE` (a study on that arm: the model is checked for a
/// simulation), with FILE holding `text`.
macro_rules! model_file {
    ($name:expr, $file:expr, $text:expr, $message:expr) => {
        case(
            $name,
            &[
                "config",
                "--model",
                $file,
                "--controller",
                "pid",
                "--reference",
                "quintic",
            ],
            &[($file, $text)],
            $message,
        )
    };
}

/// `cosim fuzzy eval --fis f.toml`, with `f.toml` holding `text`.
macro_rules! fis_file {
    ($name:expr, $text:expr, $message:expr) => {
        case(
            $name,
            &["fuzzy", "eval", "--fis", "f.toml"],
            &[("f.toml", $text)],
            $message,
        )
    };
}

/// A one-joint model (mm, deg) with `RANGE` and `MASS` to fill in.
const JOINT: &str = r#"
[[joint]]
name = "jN"
alpha = 0.0
a = 100.0
d = 0.0
range = [RANGE]
damping = 0.1
armature = 0.01
torque_limit = 10.0
speed_limit = 180.0
[joint.link]
mass = MASS
com = [50.0, 0.0, 0.0]
inertia = [0.01, 0.01, 0.01, 0.0, 0.0, 0.0]
"#;

/// A one-joint URDF link and joint, `JOINT_TYPE`, `PARENT` and `CHILD` to fill in.
const URDF_LINK: &str = r#"<link name="NAME"><inertial><origin xyz="0 0 0"/><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>"#;
const URDF_JOINT: &str = r#"<joint name="NAME" type="JOINT_TYPE"><origin xyz="0 0 0.1"/><parent link="PARENT"/><child link="CHILD"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="2"/></joint>"#;

fn joint_toml(n: usize, range: &str, mass: &str) -> String {
    JOINT
        .replace("jN", &format!("j{n}"))
        .replace("RANGE", range)
        .replace("MASS", mass)
}

fn urdf(joints: &[(&str, &str, &str, &str)], close: &str) -> String {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<robot name=\"r\">\n");
    for l in ["a", "b"] {
        s += &URDF_LINK.replace("NAME", l);
        s += "\n";
    }
    for (name, kind, parent, child) in joints {
        s += &URDF_JOINT
            .replace("NAME", name)
            .replace("JOINT_TYPE", kind)
            .replace("PARENT", parent)
            .replace("CHILD", child);
        s += "\n";
    }
    s + close
}

const FIS_DUPLICATE_TERM: &str = r#"
rules = [ { if = { e = "N" }, then = { u = "Z" } } ]
[[input]]
name = "e"
range = [-1.0, 1.0]
terms = [
  { name = "N", shape = "triangular", params = [-1.0, -1.0, 0.0] },
  { name = "N", shape = "triangular", params = [0.0, 1.0, 1.0] },
]
[[output]]
name = "u"
range = [-1.0, 1.0]
terms = [ { name = "Z", shape = "triangular", params = [-1.0, 0.0, 1.0] } ]
"#;

const FIS_NO_RULES: &str = r#"
[[input]]
name = "e"
range = [-1.0, 1.0]
terms = [
  { name = "N", shape = "triangular", params = [-1.0, -1.0, 0.0] },
  { name = "P", shape = "triangular", params = [0.0, 1.0, 1.0] },
]
[[output]]
name = "u"
range = [-1.0, 1.0]
terms = [ { name = "Z", shape = "triangular", params = [-1.0, 0.0, 1.0] } ]
"#;

fn table() -> Vec<Case> {
    vec![
        // -- config files --
        case(
            "config file missing",
            &["config", "--config", "missing.toml"],
            &[],
            "could not read config file missing.toml",
        ),
        config_file!("config file empty", "# nothing\n", "sets nothing"),
        config_file!(
            "config syntax error",
            "[study\ndt = 1\n",
            "TOML parse error at line 1"
        ),
        config_file!(
            "config unknown key",
            "[study]\nbogus = 1\n",
            "unknown field `bogus`"
        ),
        config_file!(
            "config wrong type",
            "[study]\ndt = \"fast\"\n",
            "invalid type: string \"fast\""
        ),
        config_file!(
            "config dt NaN",
            "[study]\ndt = nan\n",
            "study.dt: must be in (0, 0.1] s, got NaN"
        ),
        config_file!(
            "config duration inf",
            "[study]\nduration = inf\n",
            "study.duration: must give 1 to 10^7 steps"
        ),
        config_file!(
            "config dt 0",
            "[study]\ndt = 0.0\n",
            "study.dt: must be in (0, 0.1] s, got 0"
        ),
        config_file!(
            "config duration negative",
            "[study]\nduration = -1.0\n",
            "study.duration"
        ),
        config_file!(
            "config lanes 0",
            "[ensemble]\nlanes = 0\n",
            "ensemble.lanes: must be 1 to 256, got 0"
        ),
        config_file!(
            "config lanes 257",
            "[ensemble]\nlanes = 257\n",
            "ensemble.lanes: must be 1 to 256, got 257"
        ),
        config_file!(
            "config workers 0",
            "[ensemble]\nworkers = 0\n",
            "ensemble.workers: must be 1 to 64, got 0"
        ),
        config_file!(
            "config workers 100000",
            "[ensemble]\nworkers = 100000\n",
            "ensemble.workers: must be 1 to 64"
        ),
        config_file!(
            "config bounds min > max",
            "[study.bounds]\ndomain = [10.0, 0.5]\n",
            "swap the two"
        ),
        config_file!(
            "config bounds NaN",
            "[study.bounds]\nkp = [[0.0, nan]]\n",
            "study.bounds.kp[0]"
        ),
        config_file!(
            "config unknown algorithm",
            "[swarm]\nalgorithm = \"bogus\"\n",
            "unknown variant `bogus`, expected one of `pso`"
        ),
        config_file!(
            "config unknown arm",
            "[study]\narm = \"bogus\"\n",
            "expected `single-joint` or `paper-6dof`"
        ),
        config_file!(
            "config unknown controller",
            "[study]\ncontroller = \"bogus\"\n",
            "expected `pid` or `fuzzy-pid`"
        ),
        config_file!(
            "config step timeout 0",
            "[ensemble]\nstep_timeout_ms = 0\n",
            "ensemble.step_timeout_ms: must be 1 to"
        ),
        config_file!(
            "config substeps 0",
            "[study]\nsubsteps = 0\n",
            "study.substeps: must be 1 to 100"
        ),
        config_file!(
            "config gravity nan",
            "[study]\ngravity = [0.0, nan, -9.81]\n",
            "study.gravity: must be three finite numbers (m/s², the base frame's x, y, z), got [0, NaN, -9.81]"
        ),
        config_file!(
            "config gravity a single number",
            "[study]\ngravity = -9.81\n",
            "study.gravity: needs three numbers (m/s², the base frame's x, y, z), got the single number -9.81: for gravity along the base's z write gravity = [0, 0, -9.81]"
        ),
        config_file!(
            "config gravity a string",
            "[study]\ngravity = \"down\"\n",
            "study.gravity: needs three numbers (m/s², the base frame's x, y, z), such as [0, 0, -9.81]"
        ),
        config_file!(
            "config gravity of two numbers",
            "[study]\ngravity = [0.0, -9.81]\n",
            "study.gravity: needs three numbers (m/s², the base frame's x, y, z), got 2"
        ),
        config_file!(
            "config population absurd",
            "[swarm]\npopulation = 100000000\n[swarm.dynamic]\nmax_population = 200000000\n",
            "at most 100000"
        ),
        config_file!(
            "config iterations absurd",
            "[swarm]\niterations = 100000000\n",
            "swarm.iterations: must be 0 to 1000000"
        ),
        config_file!(
            "config bounds absurd",
            "[study.bounds]\nkp = [[0.0, 1e300]]\n",
            "study.bounds.kp[0]: the upper bound 1e300 is past any arm's need: at most 1e9"
        ),
        config_file!(
            "config archive absurd",
            "[swarm]\narchive_size = 1000000000000\n",
            "swarm.archive_size: must be 1 to 100000"
        ),
        config_file!(
            "config max_evals absurd",
            "[swarm]\nmax_evals = 1000000000000\n",
            "swarm.max_evals: 1000000000000 is more evaluations than a study keeps"
        ),
        config_file!(
            "config evaluations planned absurd",
            "[swarm]\niterations = 1000000\npopulation = 50000\n[swarm.dynamic]\nmin_population = 25000\nmax_population = 100000\n",
            "plan up to 100000050000 evaluations"
        ),
        config_file!(
            "config restarts absurd",
            "[ensemble]\nrestarts = 4000000000\n",
            "ensemble.restarts: must be 0 to 100"
        ),
        config_file!(
            "config move_time inf",
            "[study.reference]\nmove_time = inf\n",
            "study.reference.move_time: must be a finite number of seconds > 0, got inf"
        ),
        config_file!(
            "config home_deg of 1 joint on a 6-joint arm",
            "[study.reference]\nhome_deg = [0.0]\n",
            "study.reference.home_deg: has 1 angles and the arm 6 joints"
        ),
        config_file!(
            "config home_deg outside the joint range",
            "[study.reference]\nhome_deg = [1e300, 0, 0, 0, 0, 0]\n",
            "1e300 deg is outside joint `joint1`'s range [-180.0, 180.0] deg"
        ),
        config_file!(
            "config radius absurd",
            "[study.reference]\nradius_mm = 1e300\n",
            "study.reference.radius_mm: must be a positive number of mm, at most 10000, got 1e300"
        ),
        case(
            "amplitude [1, 2, 3] on a 1-joint arm",
            &["config", "--config", "c.toml"],
            &[("c.toml", const_format_amplitude::THREE)],
            "has 3 values and the arm 1 joint",
        ),
        case(
            "amplitude 1e300",
            &["config", "--config", "c.toml"],
            &[("c.toml", const_format_amplitude::HUGE)],
            "a move by 1e300 rad from 0 leaves joint",
        ),
        // -- command-line misuse --
        case(
            "config --gravity of two numbers",
            &["config", "--gravity", "0,-9.81"],
            &[],
            "`0,-9.81` is not three numbers separated by commas (x,y,z, such as 0,0,-9.81)",
        ),
        case(
            "torques --gravity nan",
            &["torques", "--gravity", "0,0,nan", "--out", "out"],
            &[],
            "nan is not a finite number",
        ),
        case(
            "trajectory --duration inf",
            &["trajectory", "--duration", "inf", "--out", "out/t.csv"],
            &[],
            "inf is not a finite number",
        ),
        case(
            "trajectory --dt 1e-300",
            &["trajectory", "--dt", "1e-300", "--out", "out/t.csv"],
            &[],
            "it must be 1 to 10000000",
        ),
        case(
            "trajectory --dt 0",
            &["trajectory", "--dt", "0", "--out", "out/t.csv"],
            &[],
            "0 is not > 0",
        ),
        case(
            "ik --timeout-ms 1e300",
            &["ik", "--timeout-ms", "1e300"],
            &[],
            "--timeout-ms 1e300 is too long",
        ),
        case(
            "ik --pos-tol-mm nan",
            &["ik", "--pos-tol-mm", "nan"],
            &[],
            "nan is not a finite number",
        ),
        case(
            "fuzzy surface --points 100000",
            &["fuzzy", "surface", "--points", "100000", "--out", "out"],
            &[],
            "100000 is not in 2..=1001",
        ),
        case(
            "config --arm bogus",
            &["config", "--arm", "bogus"],
            &[],
            "invalid value 'bogus' for '--arm <ARM>'",
        ),
        case(
            "config --population 0",
            &["config", "--population", "0"],
            &[],
            "0 is not in 2..=100000",
        ),
        case(
            "bench --particles 0",
            &["bench", "--particles", "0"],
            &[],
            "0 is not in 1..=100000",
        ),
        case(
            "bench --rounds 0",
            &["bench", "--rounds", "0"],
            &[],
            "0 is not in 1..=1000",
        ),
        case(
            "bench --lanes 257",
            &["bench", "--lanes", "1,257"],
            &[],
            "257 is not in 1..=256",
        ),
        case(
            "bench study --rounds 0",
            &["bench", "study", "--rounds", "0"],
            &[],
            "0 is not in 1..=1000",
        ),
        case(
            "bench study --workers 0",
            &["bench", "study", "--workers", "0"],
            &[],
            "0 is not in 1..=64",
        ),
        case(
            "bench plant --lanes 0",
            &["bench", "plant", "--lanes", "0"],
            &[],
            "0 is not in 1..=256",
        ),
        case(
            "bench fuzzy --seconds inf",
            &["bench", "fuzzy", "--seconds", "inf"],
            &[],
            "inf is not a finite number",
        ),
        case(
            "bench ik --poses 0",
            &["bench", "ik", "--poses", "0"],
            &[],
            "0 is not in 1..=10000000",
        ),
        case(
            "bench swarm --threads 0",
            &["bench", "swarm", "--threads", "0"],
            &[],
            "0 is not in 1..=1024",
        ),
        case(
            "run --workers 100000",
            &["run", "--workers", "100000", "--out", "out"],
            &[],
            "100000 is not in 0..=64",
        ),
        case(
            "run --workers 0 without hosts",
            &["run", "--workers", "0", "--out", "out"],
            &[],
            "ensemble.workers: must be 1 to 64, got 0 (0 only with hosts to serve the run",
        ),
        case(
            "run --connect not an endpoint",
            &["run", "--connect", "10.0.0.2", "--out", "out"],
            &[],
            "`10.0.0.2` is not a Zenoh endpoint such as tcp/10.0.0.2:7447",
        ),
        case(
            "run --hosts missing file",
            &["run", "--hosts", "missing.json5", "--out", "out"],
            &[],
            "--hosts missing.json5: no such file",
        ),
        case(
            "run --host-timeout 0",
            &["run", "--host-timeout", "0", "--out", "out"],
            &[],
            "0 is not in 1..=86400000",
        ),
        case(
            "host --name with a slash",
            &["host", "--name", "lab/1"],
            &[],
            "--name: host name `lab/1`: use 1 to 64 letters, digits",
        ),
        case(
            "host --zenoh-config missing file",
            &["host", "--name", "x", "--zenoh-config", "missing.json5"],
            &[],
            "--zenoh-config missing.json5: no such file",
        ),
        case(
            "host --workers 0",
            &["host", "--workers", "0"],
            &[],
            "0 is not in 1..=64",
        ),
        case(
            "run --lanes 0",
            &["run", "--lanes", "0", "--out", "out"],
            &[],
            "0 is not in 1..=256",
        ),
        case(
            "run --duration -1",
            &["run", "--duration", "-1", "--out", "out"],
            &[],
            "-1 is not > 0: give a positive number",
        ),
        case(
            "eval --duration=-1",
            &["eval", "--duration=-1", "--params", "1,1,1"],
            &[],
            "-1 is not > 0",
        ),
        case(
            "compare --seeds 5..1",
            &["compare", "--seeds", "5..1", "--out", "out"],
            &[],
            "--seeds: expected A..B",
        ),
        case(
            "compare --seeds 1..100000000",
            &["compare", "--seeds", "1..100000000", "--out", "out"],
            &[],
            "is 100000000 seeds; a comparison takes at most 1000",
        ),
        case(
            "optimize --evals 0",
            &[
                "optimize",
                "--problem",
                "zdt1",
                "--evals",
                "0",
                "--out",
                "out",
            ],
            &[],
            "0 is not in 1..=1000000000",
        ),
        case(
            "torques --dt 0",
            &["torques", "--dt", "0", "--out", "out"],
            &[],
            "0 is not > 0",
        ),
        Case {
            name: "cosim-plant --substeps 0",
            bin: "cosim-plant",
            args: &["--substeps", "0"],
            files: &[],
            message: "0 is not in 1..=100",
        },
        // -- model files --
        model_file!("model file empty", "m.toml", "", "missing field `name`"),
        case(
            "model file does not exist",
            &["fk", "--model", "none.toml"],
            &[],
            "none.toml: No such file or directory",
        ),
        case(
            "model file is a device",
            &["fk", "--model", "/dev/zero"],
            &[],
            "/dev/zero: not a regular file: give a model file",
        ),
        case(
            "config file is a device",
            &["config", "--config", "/dev/zero"],
            &[],
            "config file /dev/zero: not a regular file",
        ),
        // The TOML model cases are built at run time (see `model_cases`).
        // -- FIS files --
        fis_file!(
            "FIS duplicate term",
            FIS_DUPLICATE_TERM,
            "term \"N\" (line 8): a second term of this name"
        ),
        fis_file!("FIS without rules", FIS_NO_RULES, "the FIS has no rules"),
        fis_file!(
            "FIS malformed",
            "rules = [\n[[input]]\n",
            "TOML parse error at line 2"
        ),
        fis_file!(
            "FIS without inputs",
            "name = \"x\"\n",
            "a FIS needs at least one input variable"
        ),
    ]
}

/// The amplitude configs (a single-joint study with a quintic move).
mod const_format_amplitude {
    macro_rules! with_amplitude {
        ($a:literal) => {
            concat!(
                "[study]\narm = \"single-joint\"\ncontroller = \"pid\"\nobjectives = \"itae\"\n[study.reference]\nkind = \"quintic\"\namplitude = ",
                $a,
                "\n"
            )
        };
    }
    pub const THREE: &str = with_amplitude!("[1.0, 2.0, 3.0]");
    pub const HUGE: &str = with_amplitude!("[1e300]");
}

/// Model files built from [`JOINT`] and the URDF pieces: (name, file name, text, message).
fn model_cases() -> Vec<(&'static str, &'static str, String, &'static str)> {
    let one = |range: &str, mass: &str| format!("name = \"m\"\n{}", joint_toml(1, range, mass));
    vec![
        (
            "model zero mass",
            "m.toml",
            one("-90.0, 90.0", "0.0"),
            "its link has no mass",
        ),
        (
            "model inverted limits (in the file's degrees)",
            "m.toml",
            one("90.0, -90.0", "1.0"),
            "`range` [90, -90] (deg) must be [min, max] with min < max, both finite: swap the two",
        ),
        (
            "model length absurd",
            "m.toml",
            one("-90.0, 90.0", "1.0").replace("a = 100.0", "a = 1e300"),
            "a length of 1e300 mm (in `a`, `d`, `origin_xyz` or `link.com`) is not a finite number within 1e6 mm",
        ),
        (
            "model 0 joints",
            "m.toml",
            "name = \"m\"\njoint = []\n".into(),
            "has 0 joints; 1 to 16 are supported",
        ),
        (
            "model 20 joints",
            "m.toml",
            format!(
                "name = \"m\"\n{}",
                (1..=20)
                    .map(|n| joint_toml(n, "-90.0, 90.0", "1.0"))
                    .collect::<String>()
            ),
            "has 20 joints; 1 to 16 are supported",
        ),
        (
            "URDF loop",
            "m.urdf",
            urdf(
                &[("j1", "revolute", "a", "b"), ("j2", "revolute", "b", "a")],
                "</robot>\n",
            ),
            "the joints form a loop",
        ),
        (
            "URDF prismatic joint",
            "m.urdf",
            urdf(&[("j1", "prismatic", "a", "b")], "</robot>\n"),
            "joint `j1` is prismatic: only revolute, continuous and fixed joints are supported",
        ),
        (
            "URDF malformed XML",
            "m.urdf",
            urdf(&[("j1", "revolute", "a", "b")], "</robt>\n"),
            "line 6, column 8: malformed XML",
        ),
        (
            "URDF cut short",
            "m.urdf",
            urdf(&[("j1", "revolute", "a", "b")], ""),
            "a closing tag is missing",
        ),
        (
            "URDF empty",
            "m.urdf",
            String::new(),
            "the file holds no XML element",
        ),
        (
            "URDF mass not a number",
            "m.urdf",
            urdf(&[("j1", "revolute", "a", "b")], "</robot>\n").replacen(
                "value=\"1\"",
                "value=\"abc\"",
                1,
            ),
            "line 3, column 66: <mass value=\"abc\">: expected finite numbers",
        ),
        (
            "URDF inverted limits (in the file's radians)",
            "m.urdf",
            urdf(&[("j1", "revolute", "a", "b")], "</robot>\n")
                .replace("lower=\"-1\" upper=\"1\"", "lower=\"1\" upper=\"-1\""),
            "range [1, -1] (rad; a URDF's <limit lower upper>) must have min < max: swap the two",
        ),
    ]
}

/// Every file under `dir` with its content (directories as empty entries).
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            let key = p.strip_prefix(dir).unwrap().display().to_string();
            if p.is_dir() {
                out.insert(key + "/", Vec::new());
                stack.push(p);
            } else {
                out.insert(key, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

/// Runs one case in `dir`; returns what is wrong with its outcome, if anything.
fn check(dir: &Path, name: &str, bin_name: &str, args: &[&str], message: &str) -> Option<String> {
    let mut cmd = Command::new(bin(bin_name));
    cmd.current_dir(dir).args(args).env_remove("RUST_BACKTRACE");
    let done = run_with_deadline(cmd, Duration::from_secs(60));
    let err = done.stderr();
    let mut wrong = Vec::new();
    if done.output.status.success() {
        wrong.push("exited 0".to_string());
    }
    if done.output.status.code().is_none() {
        wrong.push(format!("ended by a signal ({:?})", done.output.status));
    }
    if done.output.status.code() == Some(101) {
        wrong.push("exit status 101 (a panic)".into());
    }
    for bad in ["panicked", "RUST_BACKTRACE", "Some(", "Err(", "Ok("] {
        if err.contains(bad) {
            wrong.push(format!("stderr holds `{bad}`"));
        }
    }
    if !err.contains(message) {
        wrong.push(format!("stderr lacks `{message}`"));
    }
    (!wrong.is_empty()).then(|| {
        format!(
            "{name} ({bin_name} {}): {}\n  stderr: {}",
            args.join(" "),
            wrong.join("; "),
            err.trim()
        )
    })
}

#[test]
fn every_bad_input_is_refused_in_words_and_leaves_the_output_directory_alone() {
    let base = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    let mut count = 0;
    let prepare = |k: usize| {
        let dir = base.path().join(format!("case{k}"));
        let out = dir.join("out");
        std::fs::create_dir_all(out.join("keep")).unwrap();
        std::fs::write(out.join("result.json"), "{\"precious\": true}\n").unwrap();
        std::fs::write(out.join("keep").join("notes.txt"), "do not touch\n").unwrap();
        dir
    };
    for c in table() {
        let dir = prepare(count);
        for (name, text) in c.files {
            std::fs::write(dir.join(name), text).unwrap();
        }
        let before = snapshot(&dir.join("out"));
        failures.extend(check(&dir, c.name, c.bin, c.args, c.message));
        if snapshot(&dir.join("out")) != before {
            failures.push(format!("{}: changed the existing output directory", c.name));
        }
        count += 1;
    }
    for (name, file, text, message) in model_cases() {
        let dir = prepare(count);
        std::fs::write(dir.join(file), text).unwrap();
        let args = [
            "config",
            "--model",
            file,
            "--controller",
            "pid",
            "--reference",
            "quintic",
        ];
        failures.extend(check(&dir, name, "cosim", &args, message));
        count += 1;
    }
    assert!(count >= 30, "only {count} cases");
    assert!(
        failures.is_empty(),
        "{} of {count} bad inputs were not refused as they must be:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn a_partial_table_in_a_config_file_keeps_the_presets_other_keys() {
    // `[swarm]` with `iterations = 0` alone: the algorithm and population stay the
    // preset's (not the swarm library's dp-dzia-pso, 200).
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("c.toml"), "[swarm]\niterations = 0\n").unwrap();
    for preset in ["quick", "single-joint", "paper"] {
        let plain = run_with_deadline(
            cosim(dir.path(), &["config", "--preset", preset]),
            Duration::from_secs(60),
        );
        let layered = run_with_deadline(
            cosim(
                dir.path(),
                &["config", "--preset", preset, "--config", "c.toml"],
            ),
            Duration::from_secs(60),
        );
        assert!(layered.output.status.success(), "{}", layered.stderr());
        let expected = plain
            .stdout()
            .lines()
            .map(|l| {
                if l.starts_with("iterations = ") {
                    "iterations = 0"
                } else {
                    l
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
        assert_eq!(
            layered.stdout().trim_end(),
            expected.trim_end(),
            "preset {preset}"
        );
    }
}

#[test]
fn a_closed_stdout_ends_quietly_with_status_0() {
    // `cosim fuzzy eval < lines | head -0`: far more output than a pipe holds, its reader
    // gone before the first line.
    let mut child = Command::new(bin("cosim"))
        .args(["fuzzy", "eval"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let mut stdin = child.stdin.take().unwrap();
    let feeder = std::thread::spawn(move || {
        let line = b"{\"e\": 0.1, \"ec\": -0.2}\n";
        for _ in 0..50_000 {
            if stdin.write_all(line).is_err() {
                break; // the child has gone: what is being tested
            }
        }
    });
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    feeder.join().unwrap();
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        err.trim().is_empty(),
        "a closed stdout is not an error: {err}"
    );
    assert_eq!(status.code(), Some(0), "{err}");
}

#[test]
fn a_closed_stdout_ends_print_quietly_too() {
    // `cosim config | head -0`: `print!` (which panics on a closed pipe) rather than a
    // returned error. The reader is gone before the child has started.
    let mut child = Command::new(bin("cosim"))
        .args(["config", "--preset", "paper"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    assert!(
        err.trim().is_empty(),
        "a closed stdout is not an error: {err}"
    );
    assert_eq!(status.code(), Some(0), "{err}");
}
