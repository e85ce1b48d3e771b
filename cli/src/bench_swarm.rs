//! `cosim bench swarm`: the three swarms side by side on the standard test problems,
//! medians over seeds.
//!
//! ZDT1-3 (30 variables, 25 000 evaluations): normalised hypervolume (reference
//! (1.1, 1.1)) and IGD; targets are the hypervolume of a good NSGA-II at that budget
//! (0.870 / 0.536 / 0.725). Sphere, Rastrigin, Rosenbrock, Ackley (30-D, 100 000
//! evaluations): best value; Rastrigin's target is a DP-DZIA-PSO median below 15. Runs
//! use `SwarmConfig::default()` (Table 5 plus the documented multi-objective readings,
//! see `cosim_swarm::SwarmConfig`), or the `--config` TOML file, with the budget as the only
//! limit; plain PSO always runs canonically (`SwarmConfig::canonical`), as in `cosim
//! compare`, and the table ends with the best median per problem. Seeds run in
//! parallel on std threads; the results do not depend on the thread count.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use anyhow::Context;
use serde::Serialize;

use super::optimize::{run_problem, swarm_config};
use cosim_swarm::problems::NAMES;
use cosim_swarm::{Algorithm, SwarmConfig};

/// Arguments of `cosim bench swarm`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchSwarmArgs {
    /// Seeds per (problem, algorithm): 0..N.
    #[arg(long, default_value_t = 5, value_parser = clap::builder::RangedU64ValueParser::<u64>::new().range(1..=10_000))]
    pub seeds: u64,
    /// Problems to run, comma-separated (default: all seven).
    #[arg(long, value_delimiter = ',')]
    pub problems: Option<Vec<String>>,
    /// Algorithms to run, comma-separated (default: all three).
    // Parsed with `FromStr` (not as a `ValueEnum`) so the help and the error for an
    // unknown name stay what they always were.
    #[arg(long, value_delimiter = ',', value_parser = <Algorithm as std::str::FromStr>::from_str)]
    pub algorithms: Option<Vec<Algorithm>>,
    /// Override the evaluation budget of every problem.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1_000_000_000))]
    pub evals: Option<usize>,
    /// Override the initial population (default 200).
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(2..=100_000))]
    pub population: Option<usize>,
    /// Optional TOML file with a `SwarmConfig` used as the base of every run instead of
    /// the defaults (its algorithm and budget are overridden per run).
    #[arg(long)]
    pub config: Option<std::path::PathBuf>,
    /// Worker threads.
    #[arg(long, default_value_t = 2, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1024))]
    pub threads: usize,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// What one run contributes to the table: the main metric (hypervolume or best value),
/// the IGD (two objectives) and the final population.
type RunFigures = (f64, Option<f64>, usize);

/// Budget and target of one benchmark problem.
fn spec(name: &str) -> (usize, Option<f64>) {
    match name {
        "zdt1" => (25_000, Some(0.870)),
        "zdt2" => (25_000, Some(0.536)),
        "zdt3" => (25_000, Some(0.725)),
        "rastrigin" => (100_000, Some(15.0)),
        _ => (100_000, None),
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// One cell of the table.
#[derive(Clone, Debug, Serialize)]
pub struct Cell {
    /// Algorithm.
    pub algorithm: String,
    /// Median of the main metric (hypervolume, or best value).
    pub median: f64,
    /// Median IGD (two objectives).
    pub igd: Option<f64>,
    /// Per-seed values of the main metric, by seed.
    pub values: Vec<f64>,
    /// Median final population.
    pub population: f64,
}

/// One row of the table.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// Problem.
    pub problem: String,
    /// `hypervolume` (higher is better) or `best` (lower is better).
    pub metric: String,
    /// Evaluations per run.
    pub evals: usize,
    /// Target for DP-DZIA-PSO, if any.
    pub target: Option<f64>,
    /// Whether DP-DZIA-PSO met the target.
    pub target_met: Option<bool>,
    /// Whether DP-DZIA-PSO >= DZIA-PSO > PSO (the paper's ordering) held.
    pub ordering_holds: Option<bool>,
    /// One cell per algorithm.
    pub cells: Vec<Cell>,
}

/// Runs the benchmark.
pub fn run(args: BenchSwarmArgs) -> anyhow::Result<()> {
    let problems = problem_names(&args)?;
    let algorithms = args
        .algorithms
        .clone()
        .unwrap_or_else(|| Algorithm::ALL.to_vec());
    if args.seeds == 0 {
        anyhow::bail!("--seeds must be >= 1");
    }
    let base = swarm_config(args.config.as_deref())?;
    let jobs = bench_jobs(&problems, &algorithms, args.seeds);
    let results = run_jobs(&jobs, &base, &args)?;
    let rows = problems
        .iter()
        .enumerate()
        .map(|(pi, p)| row(pi, p, &algorithms, &jobs, &results, args.evals))
        .collect::<anyhow::Result<Vec<_>>>()?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "seeds": args.seeds,
                "population": args.population.unwrap_or(base.population),
                "rows": rows,
            }))?
        );
        return Ok(());
    }
    print_table(&rows, &algorithms, args.seeds);
    Ok(())
}

/// One run of the benchmark: (problem index, problem, algorithm index, algorithm, seed).
type BenchJob = (usize, String, usize, Algorithm, u64);

/// What came of each job, by job (`None`: it did not finish).
type JobResults = Vec<Option<anyhow::Result<RunFigures>>>;

/// The problems `--problems` names (lowercased), or all of them; an unknown name is an
/// error.
fn problem_names(args: &BenchSwarmArgs) -> anyhow::Result<Vec<String>> {
    let problems: Vec<String> = match &args.problems {
        Some(p) => p.iter().map(|s| s.to_ascii_lowercase()).collect(),
        None => NAMES.iter().map(|s| s.to_string()).collect(),
    };
    for p in &problems {
        if !NAMES.contains(&p.as_str()) {
            anyhow::bail!(
                "unknown problem `{p}` in --problems; expected some of {}",
                NAMES.join(",")
            );
        }
    }
    Ok(problems)
}

/// Every (problem, algorithm, seed) run, problem-major.
fn bench_jobs(problems: &[String], algorithms: &[Algorithm], seeds: u64) -> Vec<BenchJob> {
    let mut jobs = Vec::new();
    for (pi, p) in problems.iter().enumerate() {
        for (ai, a) in algorithms.iter().enumerate() {
            for s in 0..seeds {
                jobs.push((pi, p.clone(), ai, *a, s));
            }
        }
    }
    jobs
}

/// Runs every job on `--threads` threads (with a progress count unless `--json`).
fn run_jobs(
    jobs: &[BenchJob],
    base: &SwarmConfig,
    args: &BenchSwarmArgs,
) -> anyhow::Result<JobResults> {
    let results: Mutex<JobResults> = Mutex::new((0..jobs.len()).map(|_| None).collect());
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    std::thread::scope(|sc| {
        for _ in 0..args.threads.max(1) {
            sc.spawn(|| loop {
                let j = next.fetch_add(1, Ordering::Relaxed);
                let Some((_, p, _, a, s)) = jobs.get(j) else {
                    break;
                };
                let r = run_one(p, *a, *s, base, args);
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                if !args.json {
                    eprint!("\r{d}/{} runs", jobs.len());
                }
                if let Ok(mut g) = results.lock() {
                    g[j] = Some(r);
                }
            });
        }
    });
    if !args.json {
        eprintln!();
    }
    results
        .into_inner()
        .map_err(|_| anyhow::anyhow!("a benchmark thread panicked"))
}

/// One run of `algorithm` on problem `p` (30 variables) with `seed`, at the problem's
/// budget unless `--evals` sets one.
fn run_one(
    p: &str,
    algorithm: Algorithm,
    seed: u64,
    base: &SwarmConfig,
    args: &BenchSwarmArgs,
) -> anyhow::Result<RunFigures> {
    let (evals, _) = spec(p);
    let mut cfg = base.clone();
    cfg.algorithm = algorithm;
    // Plain PSO is the canonical algorithm, as in `cosim compare`.
    let mut cfg = cfg.canonical();
    cfg.iterations = None;
    cfg.max_evals = Some(args.evals.unwrap_or(evals));
    if let Some(n) = args.population {
        cfg.population = n;
    }
    run_problem(p, Some(30), cfg, seed).map(|run| {
        let v = run.hypervolume.or(run.best).unwrap_or(f64::NAN);
        let pop = run.outcome.history.last().map_or(0, |h| h.population);
        (v, run.igd, pop)
    })
}

/// The table's row of problem `p` (index `pi`): a cell per algorithm, and whether the
/// target and the paper's ordering held.
fn row(
    pi: usize,
    p: &str,
    algorithms: &[Algorithm],
    jobs: &[BenchJob],
    results: &JobResults,
    evals_override: Option<usize>,
) -> anyhow::Result<Row> {
    let (evals, target) = spec(p);
    let two = p.starts_with("zdt");
    let cells = algorithms
        .iter()
        .enumerate()
        .map(|(ai, a)| cell(pi, ai, *a, jobs, results))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let get = |alg: Algorithm| {
        cells
            .iter()
            .find(|c| c.algorithm == alg.name())
            .map(|c| c.median)
    };
    let better = |a: f64, b: f64, strict: bool| {
        if two {
            if strict {
                a > b
            } else {
                a >= b
            }
        } else if strict {
            a < b
        } else {
            a <= b
        }
    };
    let ordering_holds = match (
        get(Algorithm::Pso),
        get(Algorithm::DziaPso),
        get(Algorithm::DpDziaPso),
    ) {
        (Some(p0), Some(d), Some(dp)) => Some(better(dp, d, false) && better(d, p0, true)),
        _ => None,
    };
    let target_met = match (target, get(Algorithm::DpDziaPso)) {
        (Some(t), Some(v)) => Some(if two { v >= t } else { v < t }),
        _ => None,
    };
    Ok(Row {
        problem: p.to_string(),
        metric: if two {
            "hypervolume".into()
        } else {
            "best".into()
        },
        evals: evals_override.unwrap_or(evals),
        target,
        target_met,
        ordering_holds,
        cells,
    })
}

/// The cell of algorithm `a` (index `ai`) on problem index `pi`: medians over its seeds.
fn cell(
    pi: usize,
    ai: usize,
    a: Algorithm,
    jobs: &[BenchJob],
    results: &JobResults,
) -> anyhow::Result<Cell> {
    let mut vals = Vec::new();
    let mut igds = Vec::new();
    let mut pops = Vec::new();
    for (j, job) in jobs.iter().enumerate() {
        if job.0 == pi && job.2 == ai {
            let r = results[j]
                .as_ref()
                .context("a benchmark run did not finish")?;
            let (v, igd, pop) = r.as_ref().map_err(|e| anyhow::anyhow!("{e:#}"))?;
            vals.push(*v);
            igds.extend(igd);
            pops.push(*pop as f64);
        }
    }
    Ok(Cell {
        algorithm: a.name().into(),
        median: median(&mut vals.clone()),
        igd: (!igds.is_empty()).then(|| median(&mut igds)),
        values: vals,
        population: median(&mut pops),
    })
}

/// The algorithm with the best median on `r`, in words (`None` for fewer than two).
fn best_of(r: &Row) -> Option<String> {
    if r.cells.len() < 2 {
        return None;
    }
    let hv = r.metric == "hypervolume";
    let key = |c: &&Cell| if hv { -c.median } else { c.median };
    let best = r.cells.iter().min_by(|a, b| key(a).total_cmp(&key(b)))?;
    Some(format!(
        "{} ({})",
        best.algorithm,
        if hv {
            "highest hypervolume"
        } else {
            "lowest best value"
        }
    ))
}

/// Prints the rows as a table, the IGD under each two-objective row.
fn print_table(rows: &[Row], algorithms: &[Algorithm], seeds: u64) {
    println!("swarm benchmark: medians over {seeds} seeds (30 variables)");
    print!("{:<11} {:<12} {:>7}", "problem", "metric", "evals");
    for a in algorithms {
        print!(" {:>13}", a.name());
    }
    println!(" {:>8} {:>7} {:>9}", "target", "met", "ordering");
    for r in rows {
        print!("{:<11} {:<12} {:>7}", r.problem, r.metric, r.evals);
        for c in &r.cells {
            if r.metric == "hypervolume" {
                print!(" {:>13.4}", c.median);
            } else {
                print!(" {:>13.4e}", c.median);
            }
        }
        let t = r.target.map_or("-".into(), |t| format!("{t}"));
        let yn = |b: Option<bool>| b.map_or("-", |b| if b { "yes" } else { "NO" });
        println!(
            " {:>8} {:>7} {:>9}",
            t,
            yn(r.target_met),
            yn(r.ordering_holds)
        );
        if r.metric == "hypervolume" {
            print!("{:<11} {:<12} {:>7}", "", "igd", "");
            for c in &r.cells {
                print!(" {:>13.5}", c.igd.unwrap_or(f64::NAN));
            }
            println!();
        }
    }
    println!("ordering = DP-DZIA-PSO >= DZIA-PSO > PSO (the paper's claim); NO means it did not hold here.");
    println!("PSO runs canonically (Table 5 alone, the paper's readings, as in `cosim compare`); DZIA-PSO and DP-DZIA-PSO under the configured readings.");
    for r in rows {
        if let Some(best) = best_of(r) {
            println!("  {}: best median {best}", r.problem);
        }
    }
}
