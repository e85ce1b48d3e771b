//! `cosim stress`: real 6-DOF fuzzy-PID episodes through the ensemble while plant and
//! controller processes are killed with SIGKILL at random (seeded) moments; every
//! objective is compared with a fault-free in-process run of the same episodes, and what
//! the run left behind is counted by listing `/dev/shm`, iceoryx2's directory and `/proc`
//! directly (not through the cleanup code).

use crate::soak::files_with;
use anyhow::Context;
use clap::Args;
use cosim_bus::{EpisodeResult, Params, ParamsHeader, RunNamespace};
use cosim_optimizer::coordinator::{
    controller_code, ensemble_setup, episode_spec, interrupt, preset, study_arm, study_bounds,
    CoordinatorError, Ensemble, EnsembleWatch, Job, JobOutcome, RunConfig, Transport,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// `cosim stress` arguments.
#[derive(Debug, Clone, Args)]
pub struct StressArgs {
    /// Workers (plant + controller process pairs).
    #[arg(long, short = 'w', default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..=cosim_bus::MAX_WORKERS as i64))]
    pub workers: u32,
    /// Lanes per episode (particles simulated together).
    #[arg(long, short = 'b', default_value_t = 16, value_parser = clap::value_parser!(u32).range(1..=256))]
    pub lanes: u32,
    /// Episodes to run.
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub episodes: u32,
    /// Plant or controller processes to kill (SIGKILL), spread over the run.
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u32).range(0..=100_000))]
    pub kills: u32,
    /// Seed of the particles, of the kill moments and of their victims.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Episode length (s): short, so that thousands fit in minutes.
    #[arg(long, default_value_t = 0.25)]
    pub duration: f64,
    /// An FMU of the quick preset's arm (paper-6dof) as the plant, one instance per lane
    /// (as `cosim run --plant-fmu`): the kills then land in plant processes that run it.
    #[arg(long, value_name = "FILE")]
    pub plant_fmu: Option<std::path::PathBuf>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// What `cosim stress` found.
#[derive(Debug, Clone, Serialize)]
pub struct StressReport {
    /// Workers x lanes.
    pub workers: u32,
    /// Lanes per episode.
    pub lanes: u32,
    /// Episode length (s).
    pub duration: f64,
    /// Episodes asked for.
    pub requested: u64,
    /// Episodes whose result came back.
    pub completed: u64,
    /// Episodes without a result.
    pub lost: u64,
    /// Results for an episode already answered, or not the episode asked for.
    pub duplicated: u64,
    /// Completed episodes whose objectives or lane statuses differ (bit for bit) from the
    /// fault-free in-process run.
    pub differing: u64,
    /// Processes killed.
    pub kills: u64,
    /// Worker restarts (process pairs brought up again).
    pub restarts: u64,
    /// Longest time from a kill to its worker's processes being up again (ms).
    pub max_recovery_ms: f64,
    /// Files of the run left in /dev/shm or iceoryx2's directory, listed directly.
    pub leftover_shm: u64,
    /// Processes of the run still alive, found in /proc.
    pub leftover_processes: u64,
    /// Wall-clock seconds of the ensemble run (with kills).
    pub seconds: f64,
    /// Wall-clock seconds of the fault-free in-process run.
    pub reference_seconds: f64,
    /// The error that ended the ensemble run early, if any.
    pub error: Option<String>,
}

/// The stress study: the quick preset (6-DOF arm, fuzzy PID) with `args`' ensemble and
/// episode length.
fn stress_config(args: &StressArgs, run_id: &str) -> anyhow::Result<RunConfig> {
    if !(args.duration.is_finite() && args.duration > 0.0 && args.duration <= 60.0) {
        anyhow::bail!(
            "--duration {} is not an episode length; give seconds in (0, 60]",
            args.duration
        );
    }
    let mut c = preset::layered_config(Some("quick"), None)?;
    c.study.duration = args.duration;
    c.ensemble.workers = args.workers as usize;
    c.ensemble.lanes = args.lanes as usize;
    c.ensemble.transport = Transport::Shm;
    c.ensemble.run_id = Some(run_id.to_owned());
    if let Some(file) = &args.plant_fmu {
        c.study.fmu = Some(cosim_fmu::plant::FmuSource {
            file: std::fs::canonicalize(file).unwrap_or_else(|_| file.clone()),
            map: Default::default(),
        });
    }
    c.validate()?;
    Ok(c)
}

/// `episodes` jobs of `lanes` random particles each (seeded), numbered from 1.
fn jobs(
    config: &RunConfig,
    arm: &cosim_model::model::ArmModel,
    reference: &cosim_bus::Reference,
    points: &[Vec<f64>],
) -> Vec<Job> {
    let lanes = config.ensemble.lanes;
    let (controller, layout) = controller_code(config);
    points
        .chunks(lanes)
        .enumerate()
        .map(|(k, chunk)| {
            let spec = episode_spec(config, arm, reference, k as u64 + 1, chunk.len());
            let header = ParamsHeader {
                episode: spec.episode,
                lanes: chunk.len() as u32,
                n_params: chunk[0].len() as u32,
                controller,
                layout,
            };
            Job {
                spec,
                params: Params {
                    header,
                    values: chunk.iter().flatten().copied().collect(),
                },
            }
        })
        .collect()
}

/// Whether two results of one episode agree bit for bit (objectives and lane statuses).
fn same(a: &EpisodeResult, b: &EpisodeResult) -> bool {
    let n = a.lanes as usize;
    let m = a.n_objectives as usize;
    a.lanes == b.lanes
        && a.n_objectives == b.n_objectives
        && a.status == b.status
        && a.lane_status[..n] == b.lane_status[..n]
        && a.objectives[..n * m]
            .iter()
            .zip(&b.objectives[..n * m])
            .all(|(x, y)| x.to_bits() == y.to_bits())
}

/// Kills processes from `table` until `kills` are done or `done` is set: each after a
/// seeded gap of about `gap`, a seeded worker's plant or controller, once that worker is
/// up. Returns (kills, longest recovery).
fn killer(
    watch: EnsembleWatch,
    kills: u32,
    gap: Duration,
    seed: u64,
    done: Arc<AtomicBool>,
) -> (u64, Duration) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6b69_6c6c);
    let workers = watch.worker_pids().len();
    let mut made = 0u64;
    let mut worst = Duration::ZERO;
    // Kills whose worker has not come back yet: (worker, its starts when killed, when).
    let mut pending: Vec<(usize, u32, Instant)> = Vec::new();
    let poll = Duration::from_millis(1);
    let mut next = Instant::now() + gap.mul_f64(rng.random_range(0.5..1.5));
    while !done.load(Ordering::SeqCst) && !interrupt::interrupted() {
        let now = Instant::now();
        pending.retain(|&(w, starts, at)| {
            let back = watch.starts(w) > starts;
            if back {
                worst = worst.max(now - at);
            }
            !back
        });
        if made < kills as u64 && now >= next && workers > 0 {
            let w = rng.random_range(0..workers);
            let plant = rng.random_bool(0.5);
            let starts = watch.starts(w);
            let (p, c) = watch.worker_pids().get(w).copied().unwrap_or((None, None));
            // A worker still recovering from an earlier kill is left alone (its new
            // processes are not up): a new draw is taken on the next poll.
            let victim = (starts > 0 && !pending.iter().any(|k| k.0 == w))
                .then_some(if plant { p } else { c })
                .flatten();
            if let Some(pid) = victim {
                // SAFETY: kill(2) on a process this ensemble started (from its table).
                let rc = unsafe { libc::kill(pid as libc::pid_t, libc::SIGKILL) };
                if rc == 0 {
                    made += 1;
                    pending.push((w, starts, Instant::now()));
                }
                next = Instant::now() + gap.mul_f64(rng.random_range(0.5..1.5));
            }
        }
        std::thread::sleep(poll);
    }
    (made, worst)
}

/// Processes whose environment names run `id` (`COSIM_RUN=<id>`), other than this one.
fn processes_of(id: &str) -> u64 {
    let needle = format!("{}={id}\0", cosim_bus::ENV_RUN);
    let me = std::process::id();
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return 0;
    };
    entries
        .flatten()
        .filter_map(|e| e.file_name().to_string_lossy().parse::<u32>().ok())
        .filter(|&pid| pid != me)
        .filter(|pid| {
            std::fs::read(format!("/proc/{pid}/environ"))
                .map(|env| {
                    let mut env = env;
                    env.push(0);
                    String::from_utf8_lossy(&env).contains(&needle)
                })
                .unwrap_or(false)
        })
        .count() as u64
}

/// Runs the stress test and returns its report.
pub fn stress(args: &StressArgs) -> anyhow::Result<StressReport> {
    let ns = RunNamespace::generate();
    let run_id = format!("stress-{}", ns.run_id());
    let config = stress_config(args, &run_id)?;
    let arm = study_arm(&config)?;
    let points = random_points(&config, &arm, args);
    let (expected, reference, reference_seconds) = fault_free_run(&config, &arm, &points)?;
    let gap = Duration::from_secs_f64(reference_seconds / (args.kills as f64 + 1.0));
    let killed = run_with_kills(&config, &arm, &reference, &points, args, gap)?;
    let requested = args.episodes as u64;
    let tally = Tally::of(&killed.outcome, &expected);
    let (leftover_shm, leftover_processes) = leftovers(&run_id)?;
    Ok(StressReport {
        workers: args.workers,
        lanes: args.lanes,
        duration: args.duration,
        requested,
        completed: tally.completed,
        lost: requested - tally.completed.min(requested),
        duplicated: tally.duplicated,
        differing: tally.differing,
        kills: killed.kills,
        restarts: killed.restarts,
        max_recovery_ms: killed.recovery.as_secs_f64() * 1e3,
        leftover_shm,
        leftover_processes,
        seconds: killed.seconds,
        reference_seconds,
        error: tally.error,
    })
}

/// `--episodes` x `--lanes` particles drawn uniformly (seeded by `--seed`) from the
/// study's decision space.
fn random_points(
    config: &RunConfig,
    arm: &cosim_model::model::ArmModel,
    args: &StressArgs,
) -> Vec<Vec<f64>> {
    let bounds = study_bounds(config, arm);
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let n = args.episodes as usize * args.lanes as usize;
    (0..n)
        .map(|_| {
            bounds
                .iter()
                .map(|b| rng.random_range(b.lo..=b.hi))
                .collect()
        })
        .collect()
}

/// The fault-free reference: the episodes in-process, one worker thread per core; their
/// outcomes, the reference trajectory and the seconds it took.
fn fault_free_run(
    config: &RunConfig,
    arm: &cosim_model::model::ArmModel,
    points: &[Vec<f64>],
) -> anyhow::Result<(Vec<JobOutcome>, cosim_bus::Reference, f64)> {
    let mut reference_cfg = config.clone();
    reference_cfg.ensemble.transport = Transport::Inproc;
    reference_cfg.ensemble.workers = cosim_optimizer::coordinator::process::affinity_cores()
        .len()
        .max(1);
    reference_cfg.ensemble.run_id = None;
    let (setup, reference) = ensemble_setup(&reference_cfg, arm)?;
    let started = Instant::now();
    let mut inproc = Ensemble::start(&setup).context("starting the in-process reference")?;
    let expected = inproc
        .run(jobs(config, arm, &reference, points))
        .context("the fault-free in-process run")?;
    inproc.close();
    Ok((expected, reference, started.elapsed().as_secs_f64()))
}

/// The ensemble's run with the killer beside it.
struct KilledRun {
    /// What the ensemble's run came to.
    outcome: Result<Vec<JobOutcome>, CoordinatorError>,
    /// Processes killed.
    kills: u64,
    /// Longest recovery from a kill.
    recovery: Duration,
    /// Worker restarts.
    restarts: u64,
    /// Wall-clock seconds, bring-up to close.
    seconds: f64,
}

/// Runs the episodes on the ensemble while a killer thread kills `--kills` of its
/// processes, about `gap` apart.
fn run_with_kills(
    config: &RunConfig,
    arm: &cosim_model::model::ArmModel,
    reference: &cosim_bus::Reference,
    points: &[Vec<f64>],
    args: &StressArgs,
    gap: Duration,
) -> anyhow::Result<KilledRun> {
    let (setup, _) = ensemble_setup(config, arm)?;
    let started = Instant::now();
    let mut ensemble = Ensemble::start(&setup).context("starting the ensemble")?;
    let done = Arc::new(AtomicBool::new(false));
    let killer = {
        let (watch, done, kills, seed) = (ensemble.watch(), done.clone(), args.kills, args.seed);
        std::thread::spawn(move || killer(watch, kills, gap, seed, done))
    };
    let outcome = ensemble.run(jobs(config, arm, reference, points));
    done.store(true, Ordering::SeqCst);
    let (kills, recovery) = killer.join().unwrap_or((0, Duration::ZERO));
    let restarts = ensemble.restarts();
    ensemble.close();
    drop(ensemble);
    Ok(KilledRun {
        outcome,
        kills,
        recovery,
        restarts,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// The ensemble's results counted against the fault-free run's.
struct Tally {
    completed: u64,
    duplicated: u64,
    differing: u64,
    /// The error that ended the run early, if any.
    error: Option<String>,
}

impl Tally {
    /// Counts `outcome`'s results: completed, duplicated (or not the episode asked for),
    /// and completed but differing from `expected`.
    fn of(outcome: &Result<Vec<JobOutcome>, CoordinatorError>, expected: &[JobOutcome]) -> Self {
        let (mut completed, mut duplicated, mut differing) = (0u64, 0u64, 0u64);
        let mut error = None;
        match outcome {
            Ok(results) => {
                let mut seen = std::collections::HashSet::new();
                for (k, outcome) in results.iter().enumerate() {
                    let r = &outcome.result;
                    // Retries run under ids in their own range; the low bits are the episode.
                    let episode = r.episode & ((1 << 40) - 1);
                    if !seen.insert(episode) || episode != k as u64 + 1 {
                        duplicated += 1;
                        continue;
                    }
                    // A lane given up on (its particle "failed") is an episode not completed.
                    if outcome.failures.iter().any(Option::is_some) {
                        continue;
                    }
                    completed += 1;
                    if !expected.get(k).is_some_and(|e| same(&e.result, r)) {
                        differing += 1;
                    }
                }
            }
            Err(e) => error = Some(cosim_bus::logging::error_line(e)),
        }
        Self {
            completed,
            duplicated,
            differing,
            error,
        }
    }
}

/// What run `run_id` left, listed directly: (files in /dev/shm and iceoryx2's directory,
/// live processes); processes get a moment to be reaped.
fn leftovers(run_id: &str) -> anyhow::Result<(u64, u64)> {
    let run_ns = RunNamespace::new(run_id)?;
    let prefix = run_ns.file_prefix();
    let deadline = Instant::now() + Duration::from_secs(5);
    let mut leftover_processes = processes_of(run_id);
    while leftover_processes > 0 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
        leftover_processes = processes_of(run_id);
    }
    let prefixes = [prefix];
    let leftover_shm = files_with(std::path::Path::new("/dev/shm"), &prefixes)
        + files_with(&run_ns.root_dir(), &prefixes);
    Ok((leftover_shm, leftover_processes))
}

/// `cosim stress`.
pub fn run(args: StressArgs) -> anyhow::Result<()> {
    interrupt::install_handler();
    let r = stress(&args)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        println!(
            "cosim stress: {} workers x {} lanes, {} episodes of {} s, {} kills asked (seed {})",
            r.workers, r.lanes, r.requested, r.duration, args.kills, args.seed
        );
        for (what, v) in [
            ("requested", r.requested.to_string()),
            ("completed", r.completed.to_string()),
            ("lost", r.lost.to_string()),
            ("duplicated", r.duplicated.to_string()),
            ("differing", r.differing.to_string()),
            ("kills", r.kills.to_string()),
            ("restarts", r.restarts.to_string()),
            ("max recovery", format!("{:.1} ms", r.max_recovery_ms)),
            ("leftover shm files", r.leftover_shm.to_string()),
            ("leftover processes", r.leftover_processes.to_string()),
            (
                "time",
                format!(
                    "{:.1} s with kills, {:.1} s fault-free in-process",
                    r.seconds, r.reference_seconds
                ),
            ),
        ] {
            println!("  {what:<20} {v}");
        }
        if let Some(e) = &r.error {
            println!("  error                {e}");
        }
    }
    let clean = r.lost == 0
        && r.duplicated == 0
        && r.differing == 0
        && r.leftover_shm == 0
        && r.leftover_processes == 0
        && r.error.is_none();
    if !clean {
        anyhow::bail!("the stress run lost, duplicated or changed episodes, or left something behind (see above)");
    }
    Ok(())
}
