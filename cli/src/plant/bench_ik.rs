//! `cosim bench ik`: the IK benchmark. FK of seeded random joint vectors within the limits
//! gives reachable poses; each is solved from the mid-range pose by the closed form (every
//! branch, where the chain has one) and by the numeric solver, in the same process;
//! success rates, solve times and the errors recomputed by FK are reported.

use super::kinematics::ModelArgs;
use anyhow::Context;
use cosim_model::kinematics::{pose_error, Chain, Frame, IkMode, IkOptions, IkSolver};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

/// Arguments of `cosim bench ik`.
#[derive(Debug, clap::Args)]
pub struct BenchIkArgs {
    /// The robot model: `--model`, `--tip`, `--base`.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Number of random poses.
    #[arg(long, default_value_t = 10_000, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=10_000_000))]
    pub poses: usize,
    /// Seed of the pose generator (and of the solver's restarts).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Position tolerance (m).
    #[arg(long, default_value_t = 1e-6, value_parser = crate::args::positive, allow_negative_numbers = true, allow_negative_numbers = true)]
    pub pos_tol: f64,
    /// Rotation tolerance (rad).
    #[arg(long, default_value_t = 1e-6, value_parser = crate::args::positive, allow_negative_numbers = true, allow_negative_numbers = true)]
    pub rot_tol: f64,
    /// Budget of search steps per solve.
    #[arg(long, value_name = "N", default_value_t = cosim_model::kinematics::DEFAULT_MAX_STEPS, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1_000_000_000))]
    pub max_steps: usize,
    /// An optional wall-clock cap per solve (ms), on top of --max-steps.
    #[arg(long, value_name = "MS", value_parser = crate::args::positive, allow_negative_numbers = true, allow_negative_numbers = true)]
    pub timeout_ms: Option<f64>,
    /// How the two searches share the budget.
    #[arg(long, value_enum, default_value_t = ModeArg::Interleaved)]
    pub mode: ModeArg,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `--mode` values.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum ModeArg {
    /// Both searches in turn in one thread.
    Interleaved,
    /// Both searches on two threads, first success wins.
    Concurrent,
    /// Newton-Raphson only.
    Newton,
    /// Bounded Levenberg-Marquardt only.
    Optimizer,
}

impl From<ModeArg> for IkMode {
    fn from(m: ModeArg) -> Self {
        match m {
            ModeArg::Interleaved => IkMode::Interleaved,
            ModeArg::Concurrent => IkMode::Concurrent,
            ModeArg::Newton => IkMode::Newton,
            ModeArg::Optimizer => IkMode::Optimizer,
        }
    }
}

/// One solver's figures on the benchmark's poses.
struct SolverFigures {
    success_rate: f64,
    failures: usize,
    times_us: Vec<f64>,
    max_pos_err_m: f64,
    max_rot_err_rad: f64,
    mean_branches: f64,
    mean_steps: f64,
}

impl SolverFigures {
    /// `solve` returns the joint vectors it answers with (empty: failed) and its steps;
    /// every answer's errors are recomputed here by FK against the pose as given.
    fn measure(
        chain: &Chain,
        targets: &[Frame],
        pos_tol: f64,
        rot_tol: f64,
        mut solve: impl FnMut(&Frame) -> (Vec<Vec<f64>>, usize),
    ) -> Self {
        // Warm up caches and the clock.
        for t in targets.iter().take(100) {
            let _ = solve(t);
        }
        let mut times_us = Vec::with_capacity(targets.len());
        let (mut ok, mut branches, mut steps) = (0usize, 0usize, 0usize);
        let (mut max_pos, mut max_rot) = (0.0f64, 0.0f64);
        for t in targets {
            let start = Instant::now();
            let (answers, s) = solve(t);
            times_us.push(start.elapsed().as_secs_f64() * 1e6);
            steps += s;
            let mut all_within = !answers.is_empty();
            for q in &answers {
                let e = pose_error(&chain.fk_frame(q), t);
                let (p, r) = (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm());
                max_pos = max_pos.max(p);
                max_rot = max_rot.max(r);
                all_within &= p <= pos_tol && r <= rot_tol && chain.within_limits(q);
            }
            ok += usize::from(all_within);
            branches += answers.len();
        }
        times_us.sort_by(f64::total_cmp);
        let n = targets.len();
        Self {
            success_rate: ok as f64 / n as f64,
            failures: n - ok,
            times_us,
            max_pos_err_m: max_pos,
            max_rot_err_rad: max_rot,
            mean_branches: branches as f64 / n as f64,
            mean_steps: steps as f64 / n as f64,
        }
    }

    fn mean_us(&self) -> f64 {
        self.times_us.iter().sum::<f64>() / self.times_us.len() as f64
    }

    fn quantile_us(&self, f: f64) -> f64 {
        let n = self.times_us.len();
        self.times_us[((n as f64 * f) as usize).min(n - 1)]
    }

    fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "success_rate": self.success_rate,
            "failures": self.failures,
            "mean_us": self.mean_us(),
            "median_us": self.quantile_us(0.5),
            "p99_us": self.quantile_us(0.99),
            "max_us": self.quantile_us(1.0),
            "max_pos_err_m": self.max_pos_err_m,
            "max_rot_err_rad": self.max_rot_err_rad,
            "mean_solutions": self.mean_branches,
            "mean_steps": self.mean_steps,
        })
    }

    fn line(&self, name: &str) -> String {
        format!(
            "  {name:<12} success {:.3} % ({} failures); time mean {:.2} us, median {:.2} us, p99 {:.2} us; max error by FK {:.1e} m / {:.1e} rad; {:.2} solutions per pose",
            100.0 * self.success_rate,
            self.failures,
            self.mean_us(),
            self.quantile_us(0.5),
            self.quantile_us(0.99),
            self.max_pos_err_m,
            self.max_rot_err_rad,
            self.mean_branches,
        )
    }
}

/// Runs the benchmark: the closed form (every branch) and the numeric solver (one answer)
/// on the same poses, in the same process.
pub fn run(args: BenchIkArgs) -> anyhow::Result<()> {
    if args.poses == 0 {
        anyhow::bail!("--poses must be at least 1");
    }
    if !(args.pos_tol > 0.0 && args.rot_tol > 0.0) {
        anyhow::bail!("--pos-tol and --rot-tol must be positive numbers");
    }
    let (max_steps, timeout) = super::kinematics::ik_budget(args.max_steps, args.timeout_ms)?;
    let model = args.model.load()?;
    let chain = Chain::new(&model).with_context(|| args.model.label())?;
    let targets = random_targets(&chain, args.poses, args.seed);
    let options = IkOptions {
        pos_tol: args.pos_tol,
        rot_tol: args.rot_tol,
        timeout,
        max_steps,
        seed: args.seed,
        mode: args.mode.into(),
        closed_form: false,
    };
    let figures = Figures {
        numeric: measure_numeric(&chain, &targets, options),
        closed: measure_closed_form(&chain, &targets, options),
        why_not: cosim_model::kinematics::why_no_closed_form(&chain),
    };
    if args.json {
        print_json(&args, &model.name, targets.len(), max_steps, &figures);
    } else {
        print_table(&args, &model.name, targets.len(), max_steps, &figures);
    }
    Ok(())
}

/// `n` reachable poses: FK of joint vectors drawn uniformly within the limits (seeded).
fn random_targets(chain: &Chain, n: usize, seed: u64) -> Vec<Frame> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let q: Vec<f64> = chain
                .lower()
                .iter()
                .zip(chain.upper())
                .map(|(l, u)| rng.random_range(*l..=*u))
                .collect();
            chain.fk_frame(&q)
        })
        .collect()
}

/// The numeric solver's figures on `targets`, each solved from the mid-range pose.
fn measure_numeric(chain: &Chain, targets: &[Frame], options: IkOptions) -> SolverFigures {
    let seed = chain.mid_range();
    let numeric_ik = IkSolver::new(chain.clone(), options);
    SolverFigures::measure(
        chain,
        targets,
        options.pos_tol,
        options.rot_tol,
        |t| match numeric_ik.solve_frame(t, &seed) {
            Ok(s) => (vec![s.q], s.iterations),
            Err(cosim_model::kinematics::IkError::Timeout { iterations, .. }) => {
                (Vec::new(), iterations)
            }
            Err(_) => (Vec::new(), 0),
        },
    )
}

/// The closed form's figures on `targets` (every branch), if the chain has one.
fn measure_closed_form(
    chain: &Chain,
    targets: &[Frame],
    options: IkOptions,
) -> Option<SolverFigures> {
    let seed = chain.mid_range();
    let closed_ik = IkSolver::new(
        chain.clone(),
        IkOptions {
            closed_form: true,
            ..options
        },
    );
    closed_ik.uses_closed_form().then(|| {
        SolverFigures::measure(
            chain,
            targets,
            options.pos_tol,
            options.rot_tol,
            |t| match closed_ik.solve_all(t, &seed) {
                Ok(all) => {
                    let steps = all.iter().map(|s| s.iterations).sum();
                    (all.into_iter().map(|s| s.q).collect(), steps)
                }
                Err(_) => (Vec::new(), 0),
            },
        )
    })
}

/// Both solvers' figures, and why the chain has no closed form if it has none.
struct Figures {
    numeric: SolverFigures,
    closed: Option<SolverFigures>,
    why_not: Option<String>,
}

/// Prints the figures as one JSON object.
fn print_json(args: &BenchIkArgs, model: &str, poses: usize, max_steps: usize, f: &Figures) {
    let report = serde_json::json!({
        "model": model,
        "poses": poses,
        "seed": args.seed,
        "pos_tol_m": args.pos_tol,
        "rot_tol_rad": args.rot_tol,
        "max_steps": max_steps,
        "timeout_ms": args.timeout_ms,
        "mode": format!("{:?}", args.mode).to_lowercase(),
        "closed_form": f.closed.as_ref().map(SolverFigures::json),
        "closed_form_unavailable": f.why_not,
        "numeric": f.numeric.json(),
        "speedup_mean": f.closed.as_ref().map(|c| f.numeric.mean_us() / c.mean_us()),
    });
    println!("{report}");
}

/// Prints the figures as text, a line per solver and their ratio.
fn print_table(args: &BenchIkArgs, model: &str, poses: usize, max_steps: usize, f: &Figures) {
    let cap = args
        .timeout_ms
        .map_or(String::new(), |ms| format!(", capped at {ms} ms"));
    println!(
        "IK benchmark: {} ({} poses, seed {}, tolerance {:e} m / {:e} rad; numeric: mode {:?}, budget {max_steps} steps{cap}; each from the mid-range pose)",
        model,
        poses,
        args.seed,
        args.pos_tol,
        args.rot_tol,
        args.mode
    );
    match &f.closed {
        Some(c) => {
            println!("{}", c.line("closed form"));
            println!("               (every branch within the limits; success: at least one, and all within tolerance)");
        }
        None => println!(
            "  closed form  not available: {}",
            f.why_not.clone().unwrap_or_default()
        ),
    }
    println!("{}", f.numeric.line("numeric"));
    println!(
        "               ({:.1} steps per pose)",
        f.numeric.mean_steps
    );
    if let Some(c) = &f.closed {
        println!(
            "  ratio        closed form (all branches) {:.1}x faster than numeric (one answer), mean against mean",
            f.numeric.mean_us() / c.mean_us()
        );
    }
}
