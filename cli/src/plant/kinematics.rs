//! `cosim fk`, `cosim ik` and `cosim trajectory`: kinematics on the command line.
//!
//! `fk` and `ik` read JSON lines on stdin and write one JSON line per input line; lengths
//! on the wire are millimetres, angles radians.

use anyhow::Context;
use cosim_model::kinematics::{Chain, Frame, IkError, IkOptions, IkSolver};
use cosim_model::model::{ArmModel, BuiltinArm};
use cosim_model::trajectory::{self, BuiltinPath};
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The arm the plant commands use when no `--model` is given.
pub const DEFAULT_ARM: BuiltinArm = BuiltinArm::Paper6Dof;

/// The help text of the plant commands' `--model` flag.
pub fn model_help() -> String {
    format!(
        "Robot model file (TOML, or URDF if it ends in .urdf); default: the built-in {DEFAULT_ARM}"
    )
}

/// The robot model flags of the plant commands: `--model FILE`, and for a URDF the chain's
/// `--tip LINK` and `--base LINK`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ModelArgs {
    /// Robot model file (TOML, or URDF if it ends in .urdf); default: [`DEFAULT_ARM`].
    #[arg(long, help = model_help())]
    pub model: Option<PathBuf>,
    /// The URDF link the chain ends at (its tool frame). Needed when the URDF has several
    /// leaf links, as every ROS-Industrial arm does (`base`, `tool0`): `--tip tool0`.
    #[arg(long, value_name = "LINK", requires = "model")]
    pub tip: Option<String>,
    /// The URDF link the chain starts at (its frame is the base frame); default: the root.
    #[arg(long, value_name = "LINK", requires = "model")]
    pub base: Option<String>,
}

impl ModelArgs {
    /// The model's file, or the built-in arm's name: what an error names.
    pub fn label(&self) -> String {
        self.model
            .as_ref()
            .map_or_else(|| DEFAULT_ARM.to_string(), |p| p.display().to_string())
    }

    /// The model (see [`load_model`]), with the URDF's tip and base links.
    pub fn load(&self) -> anyhow::Result<ArmModel> {
        match &self.model {
            None => Ok(DEFAULT_ARM.model()),
            Some(p) => {
                let urdf = cosim_model::urdf::UrdfImport {
                    tip_link: self.tip.clone(),
                    base_link: self.base.clone(),
                    ..cosim_model::urdf::UrdfImport::default()
                };
                Ok(cosim_model::model_file::load_model_with(p, &urdf)?)
            }
        }
    }
}

/// The model named by `--model` (TOML, or URDF if the name ends in `.urdf`), or the
/// built-in [`DEFAULT_ARM`].
pub fn load_model(path: Option<&Path>) -> anyhow::Result<ArmModel> {
    ModelArgs {
        model: path.map(Path::to_path_buf),
        ..ModelArgs::default()
    }
    .load()
}

/// Arguments of `cosim fk`.
#[derive(Debug, clap::Args)]
pub struct FkArgs {
    /// The robot model: `--model`, `--tip`, `--base`.
    #[command(flatten)]
    pub model: ModelArgs,
}

/// Arguments of `cosim ik`.
#[derive(Debug, clap::Args)]
pub struct IkArgs {
    /// The robot model: `--model`, `--tip`, `--base`.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Position tolerance (mm).
    #[arg(long, default_value_t = 1e-3, value_parser = crate::args::positive, allow_negative_numbers = true, allow_negative_numbers = true)]
    pub pos_tol_mm: f64,
    /// Rotation tolerance (rad).
    #[arg(long, default_value_t = 1e-6, value_parser = crate::args::positive, allow_negative_numbers = true, allow_negative_numbers = true)]
    pub rot_tol: f64,
    /// Budget of search steps per pose: the answer is the same on an idle or a busy machine.
    #[arg(long, value_name = "N", default_value_t = cosim_model::kinematics::DEFAULT_MAX_STEPS, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1_000_000_000))]
    pub max_steps: usize,
    /// An optional wall-clock cap per pose (ms), on top of --max-steps. With one, a hard
    /// pose may fail on a busy machine and succeed on an idle one.
    #[arg(long, value_name = "MS", value_parser = crate::args::positive, allow_negative_numbers = true, allow_negative_numbers = true)]
    pub timeout_ms: Option<f64>,
    /// Seed of the restart RNG.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Every closed-form branch within the joint limits, nearest the seed first (needs a
    /// chain with a closed form: six joints, a spherical wrist, axes 2 and 3 parallel).
    #[arg(long, conflicts_with = "numeric")]
    pub all: bool,
    /// Use the numeric solver even where the chain has a closed form.
    #[arg(long)]
    pub numeric: bool,
}

/// The budget of `--max-steps` and `--timeout-ms`, checked.
pub(crate) fn ik_budget(
    max_steps: usize,
    timeout_ms: Option<f64>,
) -> anyhow::Result<(usize, Option<Duration>)> {
    if max_steps == 0 {
        anyhow::bail!("--max-steps must be at least 1");
    }
    let cap = match timeout_ms {
        None => None,
        Some(ms) => match Duration::try_from_secs_f64(ms * 1e-3) {
            Ok(cap) if ms > 0.0 => Some(cap),
            _ => anyhow::bail!(
                "--timeout-ms {} is too long: give at most 10^15 milliseconds, or leave it out (--max-steps bounds the search)",
                cosim_model::show(ms)
            ),
        },
    };
    Ok((max_steps, cap))
}

/// Arguments of `cosim trajectory`.
#[derive(Debug, clap::Args)]
pub struct TrajectoryArgs {
    /// The robot model: `--model`, `--tip`, `--base`.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Which trajectory.
    #[arg(long, value_enum, default_value_t = BuiltinPath::Cartesian)]
    pub kind: BuiltinPath,
    /// Sample period (s).
    #[arg(long, default_value_t = 0.001, value_parser = crate::args::positive, allow_negative_numbers = true, allow_negative_numbers = true)]
    pub dt: f64,
    /// Duration (s); at most 10^7 samples of --dt.
    #[arg(long, default_value_t = 10.0, value_parser = crate::args::positive, allow_negative_numbers = true, allow_negative_numbers = true)]
    pub duration: f64,
    /// Tool speed (mm/s).
    #[arg(long, default_value_t = 180.0, value_parser = crate::args::positive, allow_negative_numbers = true, allow_negative_numbers = true)]
    pub speed_mm_s: f64,
    /// Output CSV (columns t, q1..qn, qd1..qdn; s, rad, rad/s).
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct FkLine {
    q: Vec<f64>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct IkLine {
    #[serde(rename = "T")]
    t: [[f64; 4]; 4],
    #[serde(default)]
    seed: Option<Vec<f64>>,
}

/// Answers JSON lines on stdin, one JSON line on stdout each: blank lines are skipped, a
/// line that does not parse as a `T` stops with "line N: expected {expected}", and
/// `answer` gets the line's number (from 1) and what it holds.
fn answer_json_lines<T: serde::de::DeserializeOwned>(
    expected: &str,
    mut answer: impl FnMut(usize, T) -> anyhow::Result<serde_json::Value>,
) -> anyhow::Result<()> {
    let stdin = std::io::stdin();
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for (i, line) in stdin.lock().lines().enumerate() {
        let line = line.context("reading stdin")?;
        if line.trim().is_empty() {
            continue;
        }
        let no = i + 1;
        let req: T = serde_json::from_str(&line)
            .with_context(|| format!("line {no}: expected {expected}"))?;
        let reply = answer(no, req)?;
        writeln!(out, "{reply}")?;
    }
    out.flush()?;
    Ok(())
}

/// Runs `cosim fk`.
pub fn run_fk(args: FkArgs) -> anyhow::Result<()> {
    let model = args.model.load()?;
    let chain = Chain::new(&model)?;
    let expected = format!("{{\"q\": [{} numbers]}}", chain.dof());
    answer_json_lines(&expected, |no, req: FkLine| {
        if req.q.len() != chain.dof() || !req.q.iter().all(|v| v.is_finite()) {
            anyhow::bail!(
                "line {no}: `q` must hold {} finite numbers (rad), got {}",
                chain.dof(),
                req.q.len()
            );
        }
        let f = chain.fk_frame(&req.q);
        Ok(serde_json::json!({ "q": req.q, "T": f.to_rows(1e3) }))
    })
}

/// Runs `cosim ik`.
pub fn run_ik(args: IkArgs) -> anyhow::Result<()> {
    if !(args.pos_tol_mm > 0.0 && args.rot_tol > 0.0) {
        anyhow::bail!("--pos-tol-mm and --rot-tol must be positive numbers");
    }
    let (max_steps, timeout) = ik_budget(args.max_steps, args.timeout_ms)?;
    let model = args.model.load()?;
    let chain = Chain::new(&model)?;
    let options = IkOptions {
        pos_tol: args.pos_tol_mm * 1e-3,
        rot_tol: args.rot_tol,
        timeout,
        max_steps,
        seed: args.seed,
        closed_form: !args.numeric,
        ..IkOptions::default()
    };
    let ik = IkSolver::new(chain.clone(), options);
    if args.all && !ik.uses_closed_form() {
        let why = cosim_model::kinematics::why_no_closed_form(&chain).unwrap_or_default();
        anyhow::bail!("--all lists the closed form's branches, and this chain has none ({why}); leave out --all for the numeric solver's answer");
    }
    let expected = format!(
        "{{\"T\": [[4 numbers] x 4] (mm), \"seed\": [optional {} numbers]}}",
        chain.dof()
    );
    answer_json_lines(&expected, |no, req: IkLine| {
        let target = Frame::from_rows(&req.t, 1e-3)
            .with_context(|| format!("line {no}: `T` is not a rigid transform (rotation block orthonormal, last row 0 0 0 1)"))?;
        let seed = req.seed.unwrap_or_else(|| chain.mid_range());
        let start = Instant::now();
        if args.all {
            let all = match ik.solve_all(&target, &seed) {
                Ok(all) => all,
                Err(IkError::Unreachable { distance, reach }) => {
                    return Ok(serde_json::json!({
                        "ok": false, "solutions": [], "error": "unreachable",
                        "pos_err_mm": (distance - reach) * 1e3,
                    }))
                }
                Err(e) => anyhow::bail!("line {no}: {e}"),
            };
            let micros = start.elapsed().as_micros() as u64;
            let solutions: Vec<_> = all
                .iter()
                .map(|s| serde_json::json!({
                    "q": s.q, "pos_err_mm": s.pos_err * 1e3, "rot_err_rad": s.rot_err, "solver": s.found_by,
                }))
                .collect();
            return Ok(
                serde_json::json!({ "ok": !all.is_empty(), "solutions": solutions, "micros": micros }),
            );
        }
        let result = ik.solve_frame(&target, &seed);
        let micros = start.elapsed().as_micros() as u64;
        Ok(match result {
            Ok(s) => serde_json::json!({
                "q": s.q, "ok": true, "pos_err_mm": s.pos_err * 1e3, "rot_err_rad": s.rot_err,
                "solver": s.found_by, "iterations": s.iterations, "micros": micros,
            }),
            Err(IkError::Timeout {
                best_q,
                pos_err,
                rot_err,
                iterations,
                ..
            }) => serde_json::json!({
                "q": best_q, "ok": false, "pos_err_mm": pos_err * 1e3, "rot_err_rad": rot_err,
                "iterations": iterations, "micros": micros, "error": "no solution within the budget",
            }),
            Err(IkError::Unreachable { distance, reach }) => serde_json::json!({
                "q": serde_json::Value::Null, "ok": false, "pos_err_mm": (distance - reach) * 1e3, "rot_err_rad": serde_json::Value::Null,
                "iterations": 0, "micros": micros, "error": "unreachable",
            }),
            Err(IkError::NoSolution) => serde_json::json!({
                "q": serde_json::Value::Null, "ok": false, "pos_err_mm": serde_json::Value::Null,
                "rot_err_rad": serde_json::Value::Null, "solver": "closed_form",
                "iterations": 0, "micros": micros, "error": "no solution within the limits",
            }),
            Err(e @ (IkError::BadInput { .. } | IkError::NoClosedForm { .. })) => {
                anyhow::bail!("line {no}: {e}")
            }
        })
    })
}

/// Runs `cosim trajectory`.
pub fn run_trajectory(args: TrajectoryArgs) -> anyhow::Result<()> {
    let model = args.model.load()?;
    let chain = Chain::new(&model)?;
    let speed = args.speed_mm_s * 1e-3;
    let traj = trajectory::builtin(&chain, args.kind, speed, args.duration, args.dt)?;
    let file = std::fs::File::create(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    traj.write_csv(std::io::BufWriter::new(file))
        .with_context(|| format!("writing {}", args.out.display()))?;
    eprintln!(
        "wrote {} samples of {} joints to {}",
        traj.steps() + 1,
        traj.dof,
        args.out.display()
    );
    Ok(())
}
