//! `cosim compare`: the three swarms on the same study, seeds and budget (see
//! [`cosim_report::compare`]); writes `DIR/compare.md`, `DIR/compare.json` and three figures.

use super::study_args::StudyArgs;
use anyhow::Context;
use clap::Args;
use cosim_optimizer::coordinator::interrupt;
use cosim_report::compare;
use cosim_swarm::Algorithm;
use std::path::PathBuf;

/// `cosim compare` arguments.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The study (preset, config file, flags), as for `cosim run`; its algorithm and seed
    /// are replaced per run.
    #[command(flatten)]
    pub study: StudyArgs,
    /// Seeds: `A..B` (inclusive) or a comma-separated list.
    #[arg(long, default_value = "1..5")]
    pub seeds: String,
    /// Evaluations per run (default: the study's population x (1 + iterations), what
    /// PSO spends in `cosim run`).
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1_000_000_000))]
    pub evals: Option<usize>,
    /// Algorithms, comma-separated (default all three).
    #[arg(long, value_delimiter = ',')]
    pub algorithms: Option<Vec<Algorithm>>,
    /// Output directory; every run's result.json is kept in it, and a comparison run
    /// again in the same directory reads the runs it already has.
    #[arg(long, default_value = "compare")]
    pub out: PathBuf,
    /// No progress lines.
    #[arg(long, short = 'q')]
    pub quiet: bool,
}

/// The most seeds `--seeds` may give.
pub const MAX_SEEDS: usize = 1000;

/// Parses `A..B` or `a,b,c`.
pub fn parse_seeds(text: &str) -> anyhow::Result<Vec<u64>> {
    let bad = || {
        anyhow::anyhow!("--seeds: expected A..B (inclusive, A <= B) or a comma-separated list of whole numbers, got `{text}`")
    };
    let seeds: Vec<u64> = if let Some((a, b)) = text.split_once("..") {
        let (a, b): (u64, u64) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        );
        if a > b {
            return Err(bad());
        }
        if b - a >= MAX_SEEDS as u64 {
            anyhow::bail!(
                "--seeds {text} is {} seeds; a comparison takes at most {MAX_SEEDS}",
                (b - a).saturating_add(1)
            );
        }
        (a..=b).collect()
    } else {
        text.split(',')
            .map(|s| s.trim().parse().map_err(|_| bad()))
            .collect::<Result<_, _>>()?
    };
    if seeds.len() > MAX_SEEDS {
        anyhow::bail!(
            "--seeds lists {} seeds; a comparison takes at most {MAX_SEEDS}",
            seeds.len()
        );
    }
    if seeds.is_empty() {
        return Err(bad());
    }
    Ok(seeds)
}

/// Runs the comparison and writes its files.
pub fn run(args: CompareArgs) -> anyhow::Result<()> {
    let base = args.study.to_config()?;
    let seeds = parse_seeds(&args.seeds)?;
    let algorithms = args
        .algorithms
        .clone()
        .unwrap_or_else(|| Algorithm::ALL.to_vec());
    let evals = args
        .evals
        .unwrap_or_else(|| base.swarm.population * (1 + base.swarm.iterations.unwrap_or(0)));
    if evals == 0 {
        anyhow::bail!("--evals must be at least 1");
    }
    interrupt::install_handler();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    if !args.quiet {
        eprintln!(
            "cosim compare: {} x {} seeds, {} evaluations each, readings {}, into {}",
            algorithms
                .iter()
                .map(|a| a.name())
                .collect::<Vec<_>>()
                .join(", "),
            seeds.len(),
            evals,
            base.swarm.readings.name(),
            args.out.display()
        );
        if let Some(note) = base.study.gravity_note() {
            eprintln!("  {note}");
        }
    }
    let quiet = args.quiet;
    let (c, results) = compare::compare(&base, &algorithms, &seeds, evals, &args.out, |line| {
        if !quiet {
            eprintln!("  {line}");
        }
    })?;
    let json = args.out.join("compare.json");
    std::fs::write(&json, serde_json::to_string_pretty(&c)? + "\n")
        .with_context(|| format!("writing {}", json.display()))?;
    let md = args.out.join("compare.md");
    std::fs::write(&md, compare::markdown(&c))
        .with_context(|| format!("writing {}", md.display()))?;
    // The figures last: compare.json and compare.md are written whatever they meet.
    compare::write_figures(&args.out, &c, &results)?;
    println!("{}", c.verdict);
    println!("wrote {} and {}", md.display(), json.display());
    Ok(())
}
