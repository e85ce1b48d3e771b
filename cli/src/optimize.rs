//! `cosim optimize`: run one swarm on one test problem and write its front and history.
//!
//! ```text
//! cosim optimize --problem zdt1 --algorithm dp-dzia-pso --evals 25000 --seed 1 --out run/
//! ```
//!
//! Writes `DIR/front.json` (two objectives: `{"points": [[f1, f2], ...], "params": [...]}`;
//! one: `{"best": f, "params": [...]}`), `DIR/front.csv` (the same), and
//! `DIR/history.csv` (per iteration: evaluations, population, best or hypervolume, archive
//! size, dead-zone resets, ESE state). Prints the hypervolume (reference (1.1, 1.1),
//! objectives normalised by the true front's ideal and nadir) and the IGD, or the best
//! value for one objective.

use std::path::{Path, PathBuf};

use anyhow::Context;

use cosim_swarm::metrics;
use cosim_swarm::problems::{self, TestProblem};
use cosim_swarm::{Algorithm, Executor, IterationReport, Outcome, SwarmConfig};

/// Reference point of the reported hypervolume (after normalisation).
pub const HV_REFERENCE: [f64; 2] = [1.1, 1.1];

/// Points sampled on the analytic Pareto front for IGD and normalisation.
pub const FRONT_SAMPLES: usize = 10_000;

/// Arguments of `cosim optimize`.
#[derive(Debug, Clone, clap::Args)]
pub struct OptimizeArgs {
    /// Test problem: one of [`problems::NAMES`].
    #[arg(long, help = format!("Test problem: {}", problems::NAMES.join(", ")))]
    pub problem: String,
    /// Number of decision variables (default 30).
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=10_000))]
    pub dim: Option<usize>,
    /// Swarm: pso, dzia-pso or dp-dzia-pso.
    // Parsed with `FromStr` (not as a `ValueEnum`) so the help and the error for an
    // unknown name stay what they always were.
    #[arg(long, default_value = "dp-dzia-pso", value_parser = <Algorithm as std::str::FromStr>::from_str)]
    pub algorithm: Algorithm,
    /// Evaluation budget (counted exactly).
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1_000_000_000))]
    pub evals: usize,
    /// Seed of the run's random generator.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output directory (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Optional TOML file with a `SwarmConfig` (its algorithm and budget are overridden
    /// by the flags).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Initial population (overrides the config; default 200).
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(2..=100_000))]
    pub population: Option<usize>,
}

/// One history line with the two-objective hypervolume filled in.
#[derive(Clone, Debug, PartialEq)]
pub struct HistoryLine {
    /// Iteration.
    pub iteration: usize,
    /// Evaluations used so far.
    pub evaluations: usize,
    /// Population after the iteration.
    pub population: usize,
    /// One objective: the best value; two: the normalised hypervolume of the archive.
    pub value: f64,
    /// Archive size.
    pub archive_size: usize,
    /// Dead-zone re-initialisations this iteration.
    pub dead_zone_resets: usize,
    /// ESE classification (`-` when off).
    pub ese: String,
}

/// A finished benchmark run: the outcome and its quality figures.
#[derive(Clone, Debug)]
pub struct ProblemRun {
    /// The swarm's outcome.
    pub outcome: Outcome,
    /// Two objectives: normalised hypervolume against [`HV_REFERENCE`].
    pub hypervolume: Option<f64>,
    /// Two objectives: IGD against the analytic front.
    pub igd: Option<f64>,
    /// One objective: the best value.
    pub best: Option<f64>,
    /// Per-iteration history.
    pub history: Vec<HistoryLine>,
}

/// An analytic Pareto front sampled at [`FRONT_SAMPLES`] points, its ideal and its nadir.
pub type FrontNormalisation = (Vec<[f64; 2]>, [f64; 2], [f64; 2]);

/// The front's ideal and nadir points, from the analytic front.
pub fn front_normalisation(p: &dyn TestProblem) -> Option<FrontNormalisation> {
    let front = p.pareto_front(FRONT_SAMPLES)?;
    let (ideal, nadir) = metrics::ideal_nadir(&front);
    Some((front, ideal, nadir))
}

fn points_of(front: &[cosim_swarm::Solution]) -> Vec<[f64; 2]> {
    front
        .iter()
        .map(|s| [s.objectives[0], s.objectives[1]])
        .collect()
}

/// Runs `config` on the named test problem from `seed`.
pub fn run_problem(
    name: &str,
    dim: Option<usize>,
    config: SwarmConfig,
    seed: u64,
) -> anyhow::Result<ProblemRun> {
    let mut problem = problems::by_name(name, dim)?;
    let norm = front_normalisation(problem.as_ref());
    let mut history = Vec::new();
    let outcome = {
        let norm = norm.clone();
        Executor::new(config, seed)
            .observer(|r: &IterationReport<'_>| {
                let value = match &norm {
                    Some((_, ideal, nadir)) => metrics::normalized_hypervolume_2d(
                        &points_of(r.state.archive.members()),
                        *ideal,
                        *nadir,
                        HV_REFERENCE,
                    ),
                    None => r.record.best.first().copied().unwrap_or(f64::NAN),
                };
                history.push(HistoryLine {
                    iteration: r.iteration,
                    evaluations: r.record.evaluations,
                    population: r.record.population,
                    value,
                    archive_size: r.record.archive_size,
                    dead_zone_resets: r.record.dead_zone_resets,
                    ese: r
                        .record
                        .ese
                        .map_or("-".into(), |e| format!("{e:?}").to_lowercase()),
                });
            })
            .run(problem.as_mut())
            .with_context(|| format!("swarm on `{name}` failed"))?
    };
    let (hypervolume, igd, best) = match &norm {
        Some((front, ideal, nadir)) => {
            let pts = points_of(&outcome.front);
            (
                Some(metrics::normalized_hypervolume_2d(
                    &pts,
                    *ideal,
                    *nadir,
                    HV_REFERENCE,
                )),
                Some(metrics::igd(&pts, front)),
                None,
            )
        }
        None => (None, None, outcome.best.as_ref().map(|b| b.objectives[0])),
    };
    Ok(ProblemRun {
        outcome,
        hypervolume,
        igd,
        best,
        history,
    })
}

fn write_outputs(dir: &Path, run: &ProblemRun) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output directory {}", dir.display()))?;
    let mut front = run.outcome.front.clone();
    front.sort_by(|a, b| a.objectives[0].total_cmp(&b.objectives[0]));
    let two = front.first().is_some_and(|s| s.objectives.len() == 2);
    let json = if two {
        serde_json::json!({
            "points": front.iter().map(|s| s.objectives.clone()).collect::<Vec<_>>(),
            "params": front.iter().map(|s| s.params.clone()).collect::<Vec<_>>(),
        })
    } else {
        let b = run
            .outcome
            .best
            .as_ref()
            .context("the run produced no solution")?;
        serde_json::json!({ "best": b.objectives[0], "params": b.params })
    };
    let path = dir.join("front.json");
    std::fs::write(&path, serde_json::to_string_pretty(&json)?)
        .with_context(|| format!("cannot write {}", path.display()))?;

    let path = dir.join("front.csv");
    let mut w = csv::Writer::from_path(&path)
        .with_context(|| format!("cannot write {}", path.display()))?;
    let dim = front.first().map_or(0, |s| s.params.len());
    let mut header: Vec<String> = if two {
        vec!["f1".into(), "f2".into()]
    } else {
        vec!["f".into()]
    };
    header.extend((0..dim).map(|i| format!("x{i}")));
    w.write_record(&header)?;
    let rows: Vec<_> = if two {
        front.iter().collect()
    } else {
        run.outcome.best.iter().collect()
    };
    for s in rows {
        let rec: Vec<String> = s
            .objectives
            .iter()
            .chain(&s.params)
            .map(|v| v.to_string())
            .collect();
        w.write_record(&rec)?;
    }
    w.flush()?;

    let path = dir.join("history.csv");
    let mut w = csv::Writer::from_path(&path)
        .with_context(|| format!("cannot write {}", path.display()))?;
    w.write_record([
        "iteration",
        "evaluations",
        "population",
        if two { "hypervolume" } else { "best" },
        "archive_size",
        "dead_zone_resets",
        "ese",
    ])?;
    for h in &run.history {
        w.write_record([
            h.iteration.to_string(),
            h.evaluations.to_string(),
            h.population.to_string(),
            h.value.to_string(),
            h.archive_size.to_string(),
            h.dead_zone_resets.to_string(),
            h.ese.clone(),
        ])?;
    }
    w.flush()?;
    Ok(())
}

/// The `SwarmConfig` of the TOML file at `path` (a `--config` flag), or the defaults
/// without one. Not validated: the caller overrides fields first.
pub fn swarm_config(path: Option<&Path>) -> anyhow::Result<SwarmConfig> {
    Ok(match path {
        Some(p) => {
            let text = cosim_model::files::read_text(
                p,
                cosim_model::files::MAX_TEXT_BYTES,
                "a swarm config",
                "give a TOML file of swarm settings",
            )
            .with_context(|| format!("cannot read swarm config {}", p.display()))?;
            toml::from_str::<SwarmConfig>(&text)
                .with_context(|| format!("{} is not a valid SwarmConfig", p.display()))?
        }
        None => SwarmConfig::default(),
    })
}

/// Runs `cosim optimize`.
pub fn run(args: OptimizeArgs) -> anyhow::Result<()> {
    let mut config = swarm_config(args.config.as_deref())?;
    config.algorithm = args.algorithm;
    config.max_evals = Some(args.evals);
    config.iterations = None;
    if let Some(n) = args.population {
        config.population = n;
    }
    config
        .validate()
        .context("fix the swarm configuration (flags or --config file)")?;
    let run = run_problem(&args.problem, args.dim, config, args.seed)?;
    write_outputs(&args.out, &run)?;
    let o = &run.outcome;
    println!(
        "{} on {}: {} evaluations, {} iterations, ended by {:?}",
        o.algorithm, args.problem, o.evaluations, o.iterations, o.termination
    );
    if let (Some(hv), Some(igd)) = (run.hypervolume, run.igd) {
        println!("hypervolume {hv:.6} (reference (1.1, 1.1), normalised by the true front's ideal and nadir)");
        println!("igd {igd:.6}");
        println!("archive {} points", o.front.len());
    }
    if let Some(b) = run.best {
        println!("best {b:.6e}");
    }
    println!(
        "wrote {}/front.json, front.csv, history.csv",
        args.out.display()
    );
    Ok(())
}
