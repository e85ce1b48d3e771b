//! `cosim run`: a study on built-in defaults, or on a config file and flags.

use super::study_args::StudyArgs;
use crate::coordinator::{interrupt, run_study, write_result, CoordinatorError};
use clap::Args;
use cosim_controller::objectives::Objective;
use std::path::PathBuf;

/// `cosim run` arguments.
#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    #[command(flatten)]
    study: StudyArgs,
    /// Directory for result.json.
    #[arg(long, default_value = "out", value_name = "DIR")]
    out: PathBuf,
    /// No progress bar.
    #[arg(long, short = 'q')]
    quiet: bool,
}

/// Runs the study and writes `DIR/result.json`.
pub fn run(args: RunArgs) -> anyhow::Result<()> {
    let config = args.study.to_config()?;
    interrupt::install_handler();
    let iterations = config.swarm.iterations.unwrap_or(0) as u64 + 1;
    let bar = if args.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(iterations)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed:>4} [{bar:30}] iteration {pos}/{len} {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let result = run_study(&config, |r| {
        bar.set_position(r.iteration as u64 + 1);
        let best: Vec<String> = r.record.best.iter().map(|v| format!("{v:.6}")).collect();
        bar.set_message(format!("best {}", best.join(" / ")));
    });
    bar.finish_and_clear();
    let result = match result {
        Err(CoordinatorError::Interrupted) => anyhow::bail!(
            "interrupted: every worker process was stopped and its shared memory removed"
        ),
        other => other?,
    };
    let path = write_result(&result, &args.out)?;
    let report = crate::report::write_run_report(&result, &args.out)?;
    let b = &result.best;
    let params = if b.params.len() <= 9 {
        format!("{:?}", b.params)
    } else {
        format!("({} values, see result.json)", b.params.len())
    };
    println!(
        "best: params {params}  ITAE {:.6}  effort {:.4}  ({} evaluations in {:.2} s, {:.0} evals/s)",
        b.objectives[Objective::Itae],
        b.objectives[Objective::Effort],
        result.evaluations.len(),
        result.run.seconds,
        result.run.evals_per_second
    );
    println!("wrote {}", path.display());
    println!("report: {}", report.display());
    Ok(())
}
