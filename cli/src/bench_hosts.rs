//! `cosim bench hosts`: the same particles through one local worker, through the local
//! ensemble on two cores, and through two `cosim host` agents on loopback (separate
//! processes, each with one worker pinned to its own core, over Zenoh): evals/s of each,
//! the ratio of the agents to the local ensemble on the same cores, and the overhead of
//! one batch's round trip beyond the agent's own time.
//!
//! `cosim bench hosts --simulate`: one coordinator serving a hundred simulated agents of
//! sixteen slots (`bench_hosts_sim`).

use super::bench_ensemble::random_points;
use super::study_args::StudyArgs;
use anyhow::Context;
use clap::Args;
use cosim_controller::objectives::Objective;
use cosim_model::model::ArmModel;
use cosim_optimizer::coordinator::process::{affinity_cores, pin_child};
use cosim_optimizer::coordinator::remote::{HostsReport, HostsView};
use cosim_optimizer::coordinator::{
    connect_hosts, ensemble_setup, interrupt, study_arm, ArmStudy, Ensemble, RunConfig,
};
use cosim_swarm::problem::EvalStatus;
use serde::Serialize;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// `cosim bench hosts` arguments.
#[derive(Debug, Clone, Args)]
pub struct BenchHostsArgs {
    /// Preset whose episode is measured (default quick: the 6-DOF fuzzy PID, 10 s at
    /// 1 kHz).
    #[arg(long, value_name = "NAME", default_value = "quick")]
    pub preset: String,
    /// Episode length in seconds (default: the preset's).
    #[arg(long, value_parser = crate::args::positive, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Particles per timed batch.
    #[arg(long, default_value_t = 32, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(2..=100_000))]
    pub particles: usize,
    /// Lanes per episode (each episode is one batch sent to a host).
    #[arg(long, short = 'b', value_name = "B", default_value_t = 8, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=cosim_bus::MAX_LANES as u64))]
    pub lanes: usize,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Simulated agents instead: one process of `--hosts` agents of `--slots` slots
    /// answering in the real protocol over Zenoh on loopback, with no plant; measures the
    /// coordinator's CPU, dead-host detection and the makespan against the ideal.
    #[arg(long)]
    pub simulate: bool,
    /// The simulation's settings (with --simulate).
    #[command(flatten)]
    pub sim: super::bench_hosts_sim::SimArgs,
}

#[derive(Debug, Serialize)]
struct Report {
    preset: String,
    arm: String,
    particles: usize,
    lanes: usize,
    steps: usize,
    dt: f64,
    /// Cores of this process's affinity mask (the agents and the local ensemble use the
    /// first two).
    cores: usize,
    /// Load average (1 min) when the benchmark started.
    load_at_start: f64,
    local_1_worker_evals_per_s: f64,
    local_2_workers_evals_per_s: f64,
    hosts_2x1_evals_per_s: f64,
    /// Two agents over two local workers, the same cores (target >= 0.9 at 10 s
    /// episodes).
    ratio_to_local_2_workers: f64,
    /// Batches (episodes) the agents ran in the timed pass.
    batches: u64,
    /// Mean seconds of a batch's round trip beyond the agent's own time on it.
    overhead_per_batch_ms: f64,
    /// Mean seconds an agent spent on one batch.
    host_seconds_per_batch: f64,
    /// Whether the three passes gave bit-identical objectives and statuses.
    identical: bool,
}

/// One `cosim host` started for the benchmark; stopped (SIGTERM, then waited for) on
/// drop.
struct BenchAgent(Option<Child>);

impl BenchAgent {
    fn start(
        endpoint: &str,
        name: &str,
        lanes: usize,
        core: Option<usize>,
    ) -> anyhow::Result<Self> {
        let mut cmd = Command::new(std::env::current_exe()?);
        cmd.args(["host", "--listen", endpoint, "--name", name])
            .args(["--workers", "1", "--lanes", &lanes.to_string()])
            .env(
                "IOX2_LOG_LEVEL",
                std::env::var("IOX2_LOG_LEVEL").unwrap_or_else(|_| "Error".into()),
            )
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        if let Some(core) = core {
            pin_child(&mut cmd, core);
        }
        let child = cmd.spawn().context("starting a cosim host agent")?;
        Ok(Self(Some(child)))
    }
}

impl Drop for BenchAgent {
    fn drop(&mut self) {
        if let Some(mut c) = self.0.take() {
            // SAFETY: kill(2) on the child we started.
            unsafe {
                libc::kill(c.id() as libc::pid_t, libc::SIGTERM);
            }
            let start = Instant::now();
            while start.elapsed() < Duration::from_secs(20) {
                if let Ok(Some(_)) = c.try_wait() {
                    return;
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

type Outcomes = Vec<(cosim_optimizer::coordinator::Objectives, EvalStatus)>;

/// Times `points` on the local ensemble of `workers` workers (a warm-up pass first).
fn time_local(
    config: &RunConfig,
    workers: usize,
    points: &[Vec<f64>],
) -> anyhow::Result<(f64, Outcomes)> {
    let arm = study_arm(config)?;
    let mut c = config.clone();
    c.ensemble.workers = workers;
    let (setup, reference) = ensemble_setup(&c, &arm)?;
    let mut ensemble = Ensemble::start(&setup).context("starting the local ensemble")?;
    let mut study = ArmStudy::new(&c, arm, reference, &mut ensemble);
    study.evaluate_points(&points[..workers.min(points.len())])?;
    let start = Instant::now();
    let out = study.evaluate_points(points)?;
    let t = start.elapsed().as_secs_f64();
    drop(study);
    ensemble.close();
    Ok((t, out))
}

pub(crate) fn free_port() -> anyhow::Result<u16> {
    Ok(std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port())
}

fn load_average() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse().ok()))
        .unwrap_or(f64::NAN)
}

/// Runs the benchmark and prints the figures (or JSON).
pub fn run(args: BenchHostsArgs) -> anyhow::Result<()> {
    if args.simulate || args.sim.serve_simulated.is_some() {
        return super::bench_hosts_sim::run(&args);
    }
    interrupt::install_handler();
    let load_at_start = load_average();
    let config = bench_config(&args)?;
    let arm = study_arm(&config)?;
    let points = random_points(&config, &arm, args.particles);
    let steps = config.study.steps();
    let cores = affinity_cores();
    if !args.json {
        eprintln!(
            "measuring {} particles x {steps} steps in episodes of {} lanes: 1 local worker, 2 local workers, 2 agents x 1 worker (load average {load_at_start:.2}) ...",
            args.particles, args.lanes
        );
    }
    let (t1, out1) = time_local(&config, 1, &points)?;
    let (t2, out2) = time_local(&config, 2, &points)?;
    let (agents, endpoints) = start_agents(args.lanes, &cores)?;
    let hosts = time_hosts(&config, &arm, &points, args.lanes, endpoints)?;
    drop(agents);
    let (batches, overhead, host_s) = batch_figures(&hosts.before, &hosts.after);
    let n = args.particles as f64;
    let th = hosts.seconds;
    let report = Report {
        preset: args.preset.clone(),
        arm: arm.name.clone(),
        particles: args.particles,
        lanes: args.lanes,
        steps,
        dt: config.study.dt,
        cores: cores.len(),
        load_at_start,
        local_1_worker_evals_per_s: n / t1,
        local_2_workers_evals_per_s: n / t2,
        hosts_2x1_evals_per_s: n / th,
        ratio_to_local_2_workers: t2 / th,
        batches,
        overhead_per_batch_ms: if batches > 0 {
            overhead / batches as f64 * 1e3
        } else {
            0.0
        },
        host_seconds_per_batch: if batches > 0 {
            host_s / batches as f64
        } else {
            0.0
        },
        identical: same(&out1, &out2) && same(&out1, &hosts.outcomes),
    };
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
        return Ok(());
    }
    print_report(&report);
    Ok(())
}

/// The study measured: `--preset` with `--lanes` and `--duration`.
pub(crate) fn bench_config(args: &BenchHostsArgs) -> anyhow::Result<RunConfig> {
    let mut config = StudyArgs {
        preset: Some(args.preset.clone()),
        lanes: Some(args.lanes),
        duration: args.duration,
        ..StudyArgs::default()
    }
    .to_config()?;
    config.ensemble.lanes = args.lanes;
    Ok(config)
}

/// Two agents of `lanes` lanes on loopback, each pinned to its own core of `cores`, and
/// their endpoints.
fn start_agents(lanes: usize, cores: &[usize]) -> anyhow::Result<(Vec<BenchAgent>, Vec<String>)> {
    let pid = std::process::id();
    let mut endpoints = Vec::new();
    let mut agents = Vec::new();
    for k in 0..2 {
        let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
        let core = (!cores.is_empty()).then(|| cores[k % cores.len()]);
        agents.push(BenchAgent::start(
            &endpoint,
            &format!("bench-{pid}-{k}"),
            lanes,
            core,
        )?);
        endpoints.push(endpoint);
    }
    Ok((agents, endpoints))
}

/// The timed pass through the agents.
struct HostsTiming {
    /// Seconds it took.
    seconds: f64,
    /// What came of each point.
    outcomes: Outcomes,
    /// The hosts' record before it.
    before: HostsReport,
    /// The hosts' record after it.
    after: HostsReport,
}

/// Times `points` through the agents at `endpoints` (no local worker; a warm-up batch per
/// agent first, which also loads the study on each).
fn time_hosts(
    config: &RunConfig,
    arm: &ArmModel,
    points: &[Vec<f64>],
    lanes: usize,
    endpoints: Vec<String>,
) -> anyhow::Result<HostsTiming> {
    let mut c = config.clone();
    c.ensemble.workers = 0;
    c.ensemble.connect = endpoints;
    let (setup, reference) = ensemble_setup(&c, arm)?;
    let mut ensemble = Ensemble::start(&setup).context("starting the coordinator")?;
    let view = HostsView::default();
    connect_hosts(&mut ensemble, &c, arm, &setup, view.clone())?;
    let started = Instant::now();
    while ensemble.capacity() < 2 {
        if started.elapsed() > Duration::from_secs(60) {
            anyhow::bail!("the two agents did not come up within 60 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut study = ArmStudy::new(&c, arm.clone(), reference, &mut ensemble);
    // Warm-up: one batch per agent, which also loads the study on each.
    study.evaluate_points(&points[..(2 * lanes).min(points.len())])?;
    let before = view.snapshot();
    let start = Instant::now();
    let outcomes = study.evaluate_points(points)?;
    let seconds = start.elapsed().as_secs_f64();
    let after = view.snapshot();
    drop(study);
    ensemble.close();
    Ok(HostsTiming {
        seconds,
        outcomes,
        before,
        after,
    })
}

/// Batches the agents ran between `before` and `after`, the seconds of their round trips
/// beyond the agents' own time, and the agents' seconds.
fn batch_figures(before: &HostsReport, after: &HostsReport) -> (u64, f64, f64) {
    let (mut batches, mut overhead, mut host_s) = (0u64, 0.0, 0.0);
    for h in &after.hosts {
        let b = before.hosts.iter().find(|x| x.name == h.name);
        let (e0, rt0, hs0) = b.map_or((0, 0.0, 0.0), |b| {
            (b.episodes, b.round_trip_seconds, b.host_seconds)
        });
        batches += h.episodes - e0;
        overhead += (h.round_trip_seconds - rt0) - (h.host_seconds - hs0);
        host_s += h.host_seconds - hs0;
    }
    (batches, overhead, host_s)
}

/// Whether two passes gave bit-identical objectives and statuses.
fn same(a: &Outcomes, b: &Outcomes) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| {
            Objective::ALL
                .iter()
                .all(|&o| x.0[o].to_bits() == y.0[o].to_bits())
                && x.1 == y.1
        })
}

/// Prints the report as text.
fn print_report(r: &Report) {
    println!(
        "hosts benchmark: preset {} episode ({} arm, {} steps at dt {} s), {} particles in episodes of {} lanes, {} cores, load average {:.2} at the start",
        r.preset, r.arm, r.steps, r.dt, r.particles, r.lanes, r.cores, r.load_at_start
    );
    println!(
        "  1 local worker {:>8.2} evals/s   2 local workers {:>8.2} evals/s   2 agents x 1 worker (Zenoh, loopback) {:>8.2} evals/s",
        r.local_1_worker_evals_per_s, r.local_2_workers_evals_per_s, r.hosts_2x1_evals_per_s
    );
    println!(
        "  agents / local ensemble on the same cores = {:.3} (target >= 0.9 at 10 s episodes); results bit-identical: {}",
        r.ratio_to_local_2_workers, r.identical
    );
    println!(
        "  {} batches, {:.2} s of agent time each; round trip beyond it: {:.2} ms per batch",
        r.batches, r.host_seconds_per_batch, r.overhead_per_batch_ms
    );
}
