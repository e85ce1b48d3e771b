//! `cosim run`: a study on a preset (default: quick), a config file and flags; says what
//! it runs, shows its progress, and says where the result is.

use super::study_args::StudyArgs;
use clap::Args;
use cosim_controller::objectives::Objective;
use cosim_optimizer::coordinator::{
    interrupt, preset::DEFAULT_PRESET, remote::HostsView, run_study_in_with, CoordinatorError,
    OpenMode, RunConfig, RunDir, RunResult, Start,
};
use cosim_swarm::IterationReport;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// `cosim run` arguments.
#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    /// The study: preset, config file, flags.
    #[command(flatten)]
    pub study: StudyArgs,
    /// Directory for result.json, the report and, while the run lasts, its checkpoint.
    /// A directory that holds another run's result or checkpoint is refused.
    #[arg(long, default_value = "out", value_name = "DIR")]
    pub out: PathBuf,
    /// Replace what `--out` holds (another run's result or an unfinished run's
    /// checkpoint).
    #[arg(long, conflicts_with = "resume")]
    pub force: bool,
    /// Continue the run whose `--out` directory is DIR from its checkpoint (written after
    /// every iteration), with the study, swarm and seed it started with; ensemble flags
    /// (--workers, --lanes, --transport, ...) may differ. The result is the one the run
    /// would have given uninterrupted.
    #[arg(long, value_name = "DIR", conflicts_with = "out")]
    pub resume: Option<PathBuf>,
    /// No progress bar, no progress lines, no summary on stderr.
    #[arg(long, short = 'q')]
    pub quiet: bool,
}

/// The number of evaluations of a run: exact for a fixed population, an upper bound
/// (`population + iterations x max_population`) when the population is dynamic.
/// `(count, exact)`.
pub fn planned_evaluations(config: &RunConfig) -> (u64, bool) {
    let s = &config.swarm;
    let iterations = s.iterations.unwrap_or(0) as u64;
    if s.algorithm.is_dynamic() {
        (
            s.population as u64 + iterations * s.dynamic.max_population as u64,
            false,
        )
    } else {
        (s.population as u64 * (iterations + 1), true)
    }
}

/// What a run runs, in one paragraph (stderr at the start of `cosim run`).
pub fn describe(config: &RunConfig, preset: &str) -> String {
    let s = &config.study;
    let e = &config.ensemble;
    let (evals, exact) = planned_evaluations(config);
    let count = if exact {
        format!("{evals} evaluations")
    } else {
        format!("at most {evals} evaluations (the population is dynamic)")
    };
    let transport = match e.transport {
        cosim_optimizer::coordinator::Transport::Shm => "shared memory",
        cosim_optimizer::coordinator::Transport::Inproc => "in-process",
    };
    let hosts = if e.has_hosts() {
        let mut at: Vec<String> = e.connect.clone();
        if let Some(f) = &e.hosts_file {
            at.push(format!("those of {}", f.display()));
        }
        format!(", and the cosim hosts at {}", at.join(", "))
    } else {
        String::new()
    };
    // A model file replaces the built-in arm: name the file, not the preset's arm.
    let arm = match &s.model {
        Some(path) => format!("model {}", path.display()),
        None => format!("arm {}", s.arm.name()),
    };
    format!(
        "cosim run: preset {preset}: {arm}, controller {}, objectives {}, algorithm {}\n  population {}, {} iterations, episodes of {} s at dt {} s ({} steps), {} workers x {} lanes ({transport}){hosts}\n  {count}",
        s.controller.name(),
        s.objectives.joined(","),
        config.swarm.algorithm.name(),
        config.swarm.population,
        config.swarm.iterations.unwrap_or(0),
        s.duration,
        s.dt,
        s.steps(),
        e.workers,
        e.lanes,
    )
}

/// The line of a run's announcement on the study's gravity: the note when a model file's
/// study takes the default, the gravity when one is given, nothing for none.
fn gravity_line(config: &RunConfig) -> String {
    let s = &config.study;
    match (s.gravity_note(), s.gravity()) {
        (Some(note), _) => format!("\n  {note}"),
        (None, g) if g == [0.0; 3] => String::new(),
        (None, g) => format!(
            "\n  gravity [{}] m/s² in the base frame (study.gravity)",
            g.map(cosim_model::show).join(", ")
        ),
    }
}

/// Progress on stderr: a bar on a terminal, a line every few seconds (and at the last
/// iteration) otherwise, nothing when quiet.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    lines: bool,
    total: u64,
    exact: bool,
    iterations: usize,
    started: Instant,
    last_line: Option<Instant>,
    /// The names of the minimised objectives, in the swarm's order.
    objectives: Vec<&'static str>,
    /// The study sets constraints: the line says whether the archive is feasible yet.
    constrained: bool,
    /// What the remote hosts did (a run with `--connect`).
    hosts: Option<HostsView>,
}

const LINE_EVERY: Duration = Duration::from_secs(5);

impl Progress {
    fn new(config: &RunConfig, quiet: bool, hosts: Option<HostsView>) -> Self {
        let (total, exact) = planned_evaluations(config);
        let terminal = std::io::stderr().is_terminal();
        let bar = (!quiet && terminal).then(|| {
            let bar = indicatif::ProgressBar::new(total);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{elapsed_precise} [{bar:30}] {pos}/{len} evals, ETA {eta}  {msg}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            bar
        });
        Self {
            bar,
            lines: !quiet && !terminal,
            total,
            exact,
            iterations: config.swarm.iterations.unwrap_or(0),
            started: Instant::now(),
            last_line: None,
            objectives: config.study.objectives().iter().map(|o| o.name()).collect(),
            constrained: !config.study.constraints.is_empty(),
            hosts,
        }
    }

    fn update(&mut self, r: &IterationReport<'_>) {
        let done = r.record.evaluations as u64;
        // Per objective, the least value found so far (with two objectives, each from its
        // own end of the front).
        let least: Vec<String> = r
            .record
            .best
            .iter()
            .zip(&self.objectives)
            .map(|(v, name)| format!("least {name} {v:.4}"))
            .collect();
        let mut status = if r.record.best.len() > 1 {
            format!("archive {}, {}", r.record.archive_size, least.join(", "))
        } else {
            least.join(", ")
        };
        // With constraints: whether the archive holds feasible controllers yet.
        if self.constrained {
            let members = r.state.archive.members();
            if members.iter().all(|m| !m.is_feasible()) {
                let v = members
                    .iter()
                    .map(|m| m.violation)
                    .fold(f64::INFINITY, f64::min);
                status = format!("no feasible controller yet (least violation {v:.4}), {status}");
            } else {
                status.push_str(", feasible");
            }
        }
        let mut message = format!(
            "iteration {}/{}, population {}, {status}",
            r.iteration, self.iterations, r.record.population
        );
        if let Some(hosts) = &self.hosts {
            message.push_str(&format!("; episodes: {}", hosts.snapshot().line()));
        }
        if let Some(bar) = &self.bar {
            // A dynamic population may end below its upper bound, or (never) above it.
            if done > bar.length().unwrap_or(0) {
                bar.set_length(done);
            }
            bar.set_position(done);
            let rate = done as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
            bar.set_message(format!("{rate:.1} evals/s, {message}"));
        } else if self.lines {
            let now = Instant::now();
            let due = self
                .last_line
                .is_none_or(|t| now.duration_since(t) >= LINE_EVERY);
            if due || r.iteration >= self.iterations {
                self.last_line = Some(now);
                let secs = self.started.elapsed().as_secs_f64();
                eprintln!(
                    "[{secs:>7.1} s] {done}/{}{} evals, {:.1} evals/s, {message}",
                    if done > self.total { done } else { self.total },
                    if self.exact || r.iteration >= self.iterations {
                        ""
                    } else {
                        " (at most)"
                    },
                    done as f64 / secs.max(1e-9),
                );
            }
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// Runs the study (or resumes it) and writes `DIR/result.json`.
pub fn run(args: RunArgs) -> anyhow::Result<()> {
    let (dir, start, config) = match &args.resume {
        Some(path) => open_resumed(&args, path)?,
        None => open_new(&args)?,
    };
    let out = dir.path().to_path_buf();
    if !args.quiet {
        eprintln!("{}", announcement(&args, &start, &config, &out));
    }
    interrupt::install_handler();
    let hosts = config.ensemble.has_hosts().then(HostsView::default);
    let mut progress = Progress::new(&config, args.quiet, hosts.clone());
    let result = run_study_in_with(&dir, start, hosts, |r| progress.update(r));
    progress.finish();
    let result = explain_stop(result, &dir, &out)?;
    let path = dir.write_result(&cosim_optimizer::coordinator::result_json(&result)?)?;
    dir.remove_checkpoint()?;
    let report = cosim_report::write_run_report(&result, &out)?;
    print_outcome(&result);
    println!("wrote {}", path.display());
    println!("report: {}", report.display());
    if !args.quiet {
        eprintln!(
            "cosim run: done; the result (config, best, front, every evaluation) is in {}, the report in {}",
            path.display(),
            report.display()
        );
    }
    Ok(())
}

/// The run `--resume` names, with the config it started with and the ensemble flags
/// given now (study flags are refused).
fn open_resumed(
    args: &RunArgs,
    path: &std::path::Path,
) -> anyhow::Result<(RunDir, Start, RunConfig)> {
    let study_flags = args.study.study_flags();
    if !study_flags.is_empty() {
        anyhow::bail!(
            "--resume continues a run with the study, swarm and seed it started with; leave out {} (only ensemble flags such as --workers, --lanes and --transport may change)",
            study_flags.join(", ")
        );
    }
    let dir = RunDir::open(path, OpenMode::Resume)?;
    let mut config = dir.journal().run_record()?.config;
    // A fresh run id unless one is given: the killed run's worker processes may
    // still be on their way out under the old one (the results do not depend on
    // the id).
    config.ensemble.run_id = None;
    args.study.apply_ensemble(&mut config)?;
    Ok((dir, Start::Resume(config.clone()), config))
}

/// A new run in `--out` (replacing what it holds with `--force`) of the config the
/// preset, config file and flags make.
fn open_new(args: &RunArgs) -> anyhow::Result<(RunDir, Start, RunConfig)> {
    let config = args.study.to_config()?;
    let mode = if args.force {
        OpenMode::Replace
    } else {
        OpenMode::New
    };
    let dir = RunDir::open(&args.out, mode)?;
    Ok((dir, Start::New(config.clone()), config))
}

/// What the run in `out` runs, said at its start.
fn announcement(
    args: &RunArgs,
    start: &Start,
    config: &RunConfig,
    out: &std::path::Path,
) -> String {
    let preset = args.study.preset.as_deref().unwrap_or(DEFAULT_PRESET);
    let mut text = match start {
        Start::Resume(_) => format!(
            "cosim run: resuming {} from its checkpoint\n{}",
            out.display(),
            describe(config, "of the run")
        ),
        Start::New(_) => describe(config, preset),
    };
    if matches!(start, Start::New(_)) && (args.study.config.is_some() || args.study.has_overrides())
    {
        text.push_str(" (the preset with your config file and flags on top)");
    }
    text + &gravity_line(config)
}

/// The run's result; a run that stopped with its checkpoint kept says how to continue
/// it.
fn explain_stop(
    result: Result<RunResult, CoordinatorError>,
    dir: &RunDir,
    out: &std::path::Path,
) -> anyhow::Result<RunResult> {
    let resume = format!("cosim run --resume {}", shell_word(out));
    match result {
        Err(CoordinatorError::Interrupted) => anyhow::bail!(
            "interrupted: every worker process was stopped and its shared memory removed; the run is checkpointed up to its last complete iteration: continue it with `{resume}`"
        ),
        Err(e) if dir.journal().run_record().is_ok() => Err(anyhow::Error::new(e).context(format!(
            "the run stopped; its checkpoint is kept: once the cause is fixed, continue it with `{resume}`"
        ))),
        other => Ok(other?),
    }
}

/// Prints the front's span (two objectives), the best point and the hosts' episodes.
fn print_outcome(result: &RunResult) {
    let b = &result.best;
    let params = if b.params.len() <= 9 {
        format!("{:?}", b.params)
    } else {
        format!("({} values, see result.json)", b.params.len())
    };
    // The study's objectives, then (for a study of one objective) effort, which the
    // summary has always shown beside ITAE.
    let mut shown: Vec<Objective> = result.config.study.objectives().to_vec();
    if shown.len() == 1 {
        shown.extend(Objective::ALL.into_iter().find(|o| !shown.contains(o)));
    }
    let what = if result.front.len() > 1 {
        let span = |o: Objective| {
            let v = result.front.iter().map(|p| p.objectives[o]);
            let lo = v.clone().fold(f64::INFINITY, f64::min);
            let hi = v.fold(f64::NEG_INFINITY, f64::max);
            format!("{} {lo:.4}-{hi:.4}", o.label())
        };
        let spans: Vec<String> = shown.iter().map(|&o| span(o)).collect();
        println!("front: {} points, {}", result.front.len(), spans.join(", "));
        "best (the swarm's knee)"
    } else {
        "best"
    };
    let values: Vec<String> = shown
        .iter()
        .map(|&o| format!("{} {}", o.label(), precise(b.objectives[o])))
        .collect();
    println!(
        "{what}: params {params}  {}  ({} evaluations in {:.2} s, {:.0} evals/s)",
        values.join("  "),
        result.evaluations.len(),
        result.run.seconds,
        result.run.evals_per_second
    );
    if let Some(hosts) = &result.run.hosts {
        println!("episodes: {}", hosts.line());
    }
    if !result.feasible {
        println!(
            "no feasible controller: no evaluation met the study's constraints (study.constraints); best and front are the least-violating points (least violation {}). Loosen the constraints, widen the bounds or give the swarm more evaluations.",
            precise(b.violation)
        );
    }
}

/// `v` with six significant digits (ITAE 0.000124, effort 0.778012).
fn precise(v: f64) -> String {
    let digits = if v == 0.0 || !v.is_finite() {
        0
    } else {
        (5 - v.abs().log10().floor() as i64).clamp(0, 12) as usize
    };
    format!("{v:.digits$}")
}

/// `path` as one shell word (quoted when it needs to be), for a command to copy.
fn shell_word(path: &std::path::Path) -> String {
    let s = path.display().to_string();
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+=:,@".contains(c))
    {
        s
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}
