//! `cosim bench study`: the study's own episode (by default the `paper` preset's: the
//! 6-DOF arm under the fuzzy PID along the Cartesian reference, 10 s at 1 kHz), the same
//! particles in-process and over the ensemble on the same cores; evals/s of each, their
//! ratio, the cost per lane-step split into plant, controller, constraint check (the
//! tool-path check) and exchange, and the wall time `cosim run --preset paper` would take
//! on this machine.
//!
//! The timing machinery is `cosim bench ensemble`'s ([`super::bench_ensemble`]).

use super::bench_ensemble::{machine_scaling, random_points, split_costs, time_pair};
use super::run::planned_evaluations;
use super::study_args::StudyArgs;
use anyhow::Context;
use clap::Args;
use cosim_optimizer::coordinator::{interrupt, preset, study_arm, RunConfig};
use serde::Serialize;

/// `cosim bench study` arguments.
#[derive(Debug, Clone, Args)]
pub struct BenchStudyArgs {
    /// Preset whose episode is measured (quick or paper; the projection is always of
    /// `--preset paper`).
    #[arg(long, value_name = "NAME", default_value = "paper")]
    pub preset: String,
    /// Episode length in seconds (default: the preset's, 10 s for paper); a shorter one
    /// measures faster, and the projection scales by the number of steps.
    #[arg(long, value_parser = crate::args::positive, allow_negative_numbers = true, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Particles per timed batch (default: the preset's population, one iteration's batch,
    /// split over the workers as a run splits it).
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=100_000))]
    pub particles: Option<usize>,
    /// Workers (default: the preset's, the cores this process may run on).
    #[arg(long, short = 'w', value_name = "W", value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=cosim_bus::MAX_WORKERS as u64))]
    pub workers: Option<usize>,
    /// Lanes per worker episode (default: the preset's).
    #[arg(long, short = 'b', value_name = "B", value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=cosim_bus::MAX_LANES as u64))]
    pub lanes: Option<usize>,
    /// Timed rounds (in-process and ensemble interleaved; the best of each is reported).
    #[arg(long, default_value_t = 3, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1000))]
    pub rounds: usize,
    /// The plant's physics engine (default: the preset's, rigid).
    #[arg(long, value_enum)]
    pub plant_engine: Option<cosim_plant::PlantEngine>,
    /// An FMU as the plant (as `cosim run --plant-fmu`): the study's episode with one FMU
    /// instance per lane.
    #[arg(long, value_name = "FILE", conflicts_with = "plant_engine")]
    pub plant_fmu: Option<std::path::PathBuf>,
    /// Plant variants per particle to measure instead (comma-separated, e.g. `1,4,16`):
    /// the episode with `docs/robust/robust.toml`'s perturbations on K variants, each a
    /// lane of the same batch, against the nominal episode in the same process. Prints
    /// evals/s and the cost per lane-step for each K, which stays flat in K.
    #[arg(long, value_name = "K,K,...", value_delimiter = ',', value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=cosim_model::variant::MAX_VARIANTS as u64))]
    pub variants: Vec<usize>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The perturbations `cosim bench study --variants` measures: the robust comparison's of
/// `docs/robust/` (payload, masses, friction, noise, one period of delay).
pub const BENCH_ROBUST: &str = include_str!("../../docs/robust/robust.toml");

/// One row of `--variants`: the nominal episode (`variants` 0) or K variants.
#[derive(Debug, Serialize)]
struct VariantRow {
    variants: usize,
    /// Particles (evaluations) per second through the ensemble.
    evals_per_s: f64,
    /// Lane-steps per second through the ensemble (particles x variants x steps / s).
    lane_steps_per_s: f64,
    /// Core time per lane-step through the ensemble (us).
    us_per_lane_step: f64,
    /// `us_per_lane_step` over the K = first row's (the nominal episode's).
    ratio_to_nominal: f64,
    /// Whether in-process and the ensemble gave bit-identical results.
    identical: bool,
}

/// `--variants`: times the nominal episode, then each K, through both transports.
fn variants_scan(args: &BenchStudyArgs, config: &RunConfig) -> anyhow::Result<()> {
    let arm = study_arm(config)?;
    let particles = args.particles.unwrap_or(config.swarm.population);
    let points = random_points(config, &arm, particles);
    let table: toml::Table = toml::from_str(BENCH_ROBUST).context("the bench's perturbations")?;
    let robust: cosim_model::variant::Robust = table
        .get("study")
        .and_then(|s| s.get("robust"))
        .cloned()
        .context("the bench's [study.robust]")?
        .try_into()
        .context("the bench's [study.robust]")?;
    let workers = config.ensemble.workers as f64;
    let steps = config.study.steps();
    let mut rows: Vec<VariantRow> = Vec::new();
    for k in std::iter::once(0).chain(args.variants.iter().copied()) {
        let mut c = config.clone();
        if k > 0 {
            c.study.robust = cosim_model::variant::Robust {
                variants: k,
                ..robust.clone()
            };
        }
        if !args.json {
            eprintln!(
                "measuring {particles} particles x {} variants ...",
                k.max(1)
            );
        }
        let (_, ts, identical) =
            time_pair(&c, &points, args.rounds).with_context(|| format!("timing {k} variants"))?;
        let lane_steps = (particles * k.max(1) * steps) as f64;
        let us = ts * workers / lane_steps * 1e6;
        rows.push(VariantRow {
            variants: k,
            evals_per_s: particles as f64 / ts,
            lane_steps_per_s: lane_steps / ts,
            us_per_lane_step: us,
            ratio_to_nominal: us / rows.first().map_or(us, |r| r.us_per_lane_step),
            identical,
        });
    }
    if args.json {
        println!("{}", serde_json::to_string(&rows)?);
        return Ok(());
    }
    println!(
        "variants benchmark: preset {} episode, {particles} particles, {} workers x {} lanes, {steps} steps, best of {} rounds",
        args.preset, config.ensemble.workers, config.ensemble.lanes, args.rounds
    );
    println!(
        "  variants  evals/s   lane-steps/s   us/lane-step (core)   vs nominal   bit-identical"
    );
    for r in &rows {
        println!(
            "  {:>8}  {:>7.2}   {:>12.0}   {:>19.3}   {:>10.3}   {}",
            if r.variants == 0 {
                "nominal".to_string()
            } else {
                r.variants.to_string()
            },
            r.evals_per_s,
            r.lane_steps_per_s,
            r.us_per_lane_step,
            r.ratio_to_nominal,
            r.identical
        );
    }
    Ok(())
}

#[derive(Debug, Serialize)]
struct Report {
    preset: String,
    plant_engine: String,
    arm: String,
    controller: String,
    particles: usize,
    workers: usize,
    lanes: usize,
    steps: usize,
    dt: f64,
    rounds: usize,
    cores: usize,
    inproc_evals_per_s: f64,
    shm_evals_per_s: f64,
    /// Ensemble evals/s over in-process evals/s (target >= 0.95).
    ratio: f64,
    /// Whether both transports gave bit-identical objectives and statuses.
    identical: bool,
    /// Core time per lane-step (us): wall time x workers / (particles x steps).
    inproc_us_per_lane_step: f64,
    shm_us_per_lane_step: f64,
    /// Plant alone, per lane-step at `lanes` lanes (us).
    plant_us: f64,
    /// Controller alone, per lane-step at `lanes` lanes (us), its measures included.
    controller_us: f64,
    /// The controller's tool-path check (one forward kinematics per lane-step) within
    /// `controller_us` (us): the same controller without kinematics, on the same states,
    /// timed in the same run.
    tool_check_us: f64,
    /// `controller_us` without the tool-path check (us): the control law and the other
    /// measures.
    controller_without_check_us: f64,
    /// Ensemble minus in-process, per lane-step (us).
    exchange_us: f64,
    /// Evaluations of `--preset paper`: population x (1 + iterations).
    paper_preset_evaluations: u64,
    /// Their upper bound under the dynamic population.
    paper_preset_evaluations_max: u64,
    /// Steps of one paper-preset episode.
    paper_preset_steps: usize,
    /// `paper_preset_evaluations` at the measured ensemble rate, scaled to the paper's
    /// episode length (minutes).
    paper_preset_minutes: f64,
    /// The same for `paper_preset_evaluations_max`.
    paper_preset_minutes_max: f64,
    /// Core time of one 10 s episode at 1 kHz through the ensemble (ms):
    /// `shm_us_per_lane_step` x 10 000.
    episode_ms_per_core_10s: f64,
    /// Two threads of a pure arithmetic loop over one, measured in this run: 2.0 when the
    /// two vCPUs are two real cores (a VM's may share one).
    machine_scaling_2w: f64,
}

/// Runs the benchmark and prints the figures (or JSON).
pub fn run(args: BenchStudyArgs) -> anyhow::Result<()> {
    interrupt::install_handler();
    let config = bench_config(&args)?;
    if !args.variants.is_empty() {
        return variants_scan(&args, &config);
    }
    let arm = study_arm(&config)?;
    let (workers, lanes) = (config.ensemble.workers, config.ensemble.lanes);
    let particles = args.particles.unwrap_or(config.swarm.population);
    if particles == 0 {
        anyhow::bail!("--particles must be at least 1");
    }
    if args.rounds == 0 {
        anyhow::bail!("--rounds must be at least 1");
    }
    let points = random_points(&config, &arm, particles);
    let steps = config.study.steps();
    if !args.json {
        eprintln!(
            "measuring {particles} particles x {steps} steps, {workers} workers x {lanes} lanes, {} rounds ...",
            args.rounds
        );
    }
    let measured = measure(&args, &config, &points)?;
    let paper = PaperPreset::planned()?;
    let report = summarise(&args, &config, &arm.name, particles, &measured, &paper)?;
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
        return Ok(());
    }
    print_report(&report);
    Ok(())
}

/// The study measured: `--preset` with `--workers`, `--lanes`, `--duration`,
/// `--plant-engine` and `--plant-fmu`.
fn bench_config(args: &BenchStudyArgs) -> anyhow::Result<RunConfig> {
    StudyArgs {
        preset: Some(args.preset.clone()),
        workers: args.workers,
        lanes: args.lanes,
        duration: args.duration,
        plant_engine: args.plant_engine,
        plant_fmu: args.plant_fmu.clone(),
        ..StudyArgs::default()
    }
    .to_config()
}

/// What was timed: both transports on the same points, and the plant and controller
/// alone.
struct Measured {
    /// Best seconds in-process.
    ti: f64,
    /// Best seconds over the ensemble.
    ts: f64,
    /// Whether both transports gave bit-identical results.
    identical: bool,
    /// Plant alone per lane-step (us).
    plant_us: f64,
    /// Controller alone per lane-step (us).
    controller_us: f64,
    /// Its tool-path check per lane-step (us).
    tool_check_us: f64,
}

/// Times `points` in-process and over the ensemble, then the plant and the controller
/// alone, `--rounds` times each.
fn measure(
    args: &BenchStudyArgs,
    config: &RunConfig,
    points: &[Vec<f64>],
) -> anyhow::Result<Measured> {
    let (ti, ts, identical) = time_pair(config, points, args.rounds)
        .with_context(|| format!("timing the preset {} episode", args.preset))?;
    let split = split_costs(config, points, config.ensemble.lanes, args.rounds)?;
    Ok(Measured {
        ti,
        ts,
        identical,
        plant_us: split.plant_us,
        controller_us: split.controller_us,
        tool_check_us: split.tool_check_us,
    })
}

/// What `cosim run --preset paper` plans.
struct PaperPreset {
    /// Steps of one episode.
    steps: usize,
    /// Evaluations: population x (1 + iterations).
    nominal: u64,
    /// Their upper bound under the dynamic population.
    max: u64,
}

impl PaperPreset {
    /// The paper preset's episode length and evaluations.
    fn planned() -> anyhow::Result<Self> {
        let paper = preset::layered_config(Some("paper"), None)?;
        let nominal =
            paper.swarm.population as u64 * (1 + paper.swarm.iterations.unwrap_or(0) as u64);
        let (max, _) = planned_evaluations(&paper);
        Ok(Self {
            steps: paper.study.steps(),
            nominal,
            max,
        })
    }
}

/// The report of what was measured on `particles` particles of `config`'s study, with
/// the paper preset's projected wall time.
fn summarise(
    args: &BenchStudyArgs,
    config: &RunConfig,
    arm: &str,
    particles: usize,
    m: &Measured,
    paper: &PaperPreset,
) -> anyhow::Result<Report> {
    let (workers, lanes) = (config.ensemble.workers, config.ensemble.lanes);
    let steps = config.study.steps();
    let lane_steps = (particles * steps) as f64;
    let inproc_us = m.ti * workers as f64 / lane_steps * 1e6;
    let shm_us = m.ts * workers as f64 / lane_steps * 1e6;
    let shm_evals_per_s = particles as f64 / m.ts;
    // One paper-preset evaluation costs paper.steps / steps of the measured ones.
    let paper_evals_per_s = shm_evals_per_s * steps as f64 / paper.steps.max(1) as f64;
    let minutes = |evals: u64| evals as f64 / paper_evals_per_s / 60.0;
    Ok(Report {
        preset: args.preset.clone(),
        plant_engine: match &config.study.fmu {
            Some(_) => config.study.plant_label(),
            None => config.study.plant_engine.to_string(),
        },
        arm: arm.to_string(),
        controller: serde_json::to_value(config.study.controller)?
            .as_str()
            .unwrap_or("?")
            .to_string(),
        particles,
        workers,
        lanes,
        steps,
        dt: config.study.dt,
        rounds: args.rounds,
        cores: std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
        inproc_evals_per_s: particles as f64 / m.ti,
        shm_evals_per_s,
        ratio: m.ti / m.ts,
        identical: m.identical,
        inproc_us_per_lane_step: inproc_us,
        shm_us_per_lane_step: shm_us,
        plant_us: m.plant_us,
        controller_us: m.controller_us,
        tool_check_us: m.tool_check_us,
        controller_without_check_us: m.controller_us - m.tool_check_us,
        exchange_us: shm_us - inproc_us,
        paper_preset_evaluations: paper.nominal,
        paper_preset_evaluations_max: paper.max,
        paper_preset_steps: paper.steps,
        paper_preset_minutes: minutes(paper.nominal),
        paper_preset_minutes_max: minutes(paper.max),
        episode_ms_per_core_10s: shm_us * 10.0,
        machine_scaling_2w: machine_scaling(),
    })
}

/// Prints the report as text.
fn print_report(r: &Report) {
    println!(
        "study benchmark: preset {} episode ({} arm, {} controller, {} plant, {} steps at dt {} s), {} particles, {} workers x {} lanes, {} cores, best of {} rounds",
        r.preset, r.arm, r.controller, r.plant_engine, r.steps, r.dt, r.particles, r.workers, r.lanes, r.cores, r.rounds
    );
    println!(
        "  in-process {:>8.2} evals/s   ensemble {:>8.2} evals/s (target >= 20 at 10 s episodes)",
        r.inproc_evals_per_s, r.shm_evals_per_s
    );
    println!(
        "  ensemble / in-process = {:.3} (target >= 0.95); results bit-identical: {}",
        r.ratio, r.identical
    );
    println!(
        "  per lane-step (us of core time): in-process {:.3}, ensemble {:.3}; plant {:.3}, controller {:.3}, constraint check {:.3}, exchange {:.3}",
        r.inproc_us_per_lane_step,
        r.shm_us_per_lane_step,
        r.plant_us,
        r.controller_without_check_us,
        r.tool_check_us,
        r.exchange_us
    );
    println!(
        "  the constraint check (the tool's deviation from the reference path, one forward kinematics per lane-step): {:.1} % of a lane-step in-process; controller / plant = {:.2} (target <= 1), {:.2} with the check",
        100.0 * r.tool_check_us / r.inproc_us_per_lane_step.max(1e-12),
        r.controller_without_check_us / r.plant_us.max(1e-12),
        r.controller_us / r.plant_us.max(1e-12)
    );
    println!(
        "  one 10 s episode (10 000 steps) through the ensemble: {:.1} ms per core (MuJoCo's C rollout with a fixed-gain PID: about 50)",
        r.episode_ms_per_core_10s
    );
    println!(
        "  cosim run --preset paper on this machine: {} evaluations of {} steps -> {:.1} min (at most {} with the dynamic population -> {:.1} min; target <= 18 min with rapier, <= 5 with rigid)",
        r.paper_preset_evaluations,
        r.paper_preset_steps,
        r.paper_preset_minutes,
        r.paper_preset_evaluations_max,
        r.paper_preset_minutes_max
    );
    println!(
        "  this machine's two cores on pure arithmetic, measured now: {:.3} x one core (2.0 = two real cores)",
        r.machine_scaling_2w
    );
}
