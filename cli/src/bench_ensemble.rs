//! `cosim bench` (ensemble): the same particles through the in-process transport (W
//! worker threads) and through the ensemble (W plant + controller process pairs over
//! iceoryx2), in one run, for W in {1, 2} and B in {1, 16, 64}; plus the cost per
//! lane-step split into plant, controller and exchange.

use anyhow::Context;
use clap::Args;
use cosim_bus::{ControllerNode, ParamsHeader};
use cosim_controller::objectives::Objective;
use cosim_controller::TrackingController;
use cosim_model::model::BuiltinArm;
use cosim_optimizer::coordinator::{
    controller_code, ensemble_setup, episode_spec, interrupt, study_arm, study_bounds, ArmStudy,
    Ensemble, RunConfig, Transport,
};
use cosim_plant::Plant;
use rand::{Rng, SeedableRng};
use serde::Serialize;
use std::time::Instant;

/// `cosim bench` (ensemble) arguments.
#[derive(Debug, Clone, Args)]
pub struct BenchEnsembleArgs {
    /// Particles evaluated per configuration.
    #[arg(long, default_value_t = 128, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=100_000))]
    pub particles: usize,
    /// Episode length (s).
    #[arg(long, default_value_t = 2.0, value_parser = crate::args::positive, allow_negative_numbers = true, allow_negative_numbers = true)]
    pub duration: f64,
    /// Built-in arm (see [`BuiltinArm`]).
    #[arg(
        long,
        default_value_t = BuiltinArm::SingleJoint,
        hide_possible_values = true,
        help = format!("Built-in arm: {}", BuiltinArm::joined(" or "))
    )]
    pub arm: BuiltinArm,
    /// Reference trajectory (quintic: each joint's move derived from its range).
    #[arg(long, value_enum, default_value = "quintic")]
    pub reference: cosim_optimizer::coordinator::ReferenceKind,
    /// Worker counts to measure.
    #[arg(long, value_delimiter = ',', default_value = "1,2", value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=cosim_bus::MAX_WORKERS as u64))]
    pub workers: Vec<usize>,
    /// Lane counts to measure.
    #[arg(long, value_delimiter = ',', default_value = "1,16,64", value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=cosim_bus::MAX_LANES as u64))]
    pub lanes: Vec<usize>,
    /// Timed rounds per configuration (in-process and ensemble interleaved; the best of
    /// each is reported).
    #[arg(long, default_value_t = 5, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1000))]
    pub rounds: usize,
    /// The plant's physics engine (default: rigid, as a study's).
    #[arg(long, value_enum, default_value_t)]
    pub plant_engine: cosim_plant::PlantEngine,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Serialize)]
struct Row {
    workers: usize,
    lanes: usize,
    inproc_evals_per_s: f64,
    shm_evals_per_s: f64,
    ratio: f64,
    identical: bool,
    inproc_us_per_lane_step: f64,
    shm_us_per_lane_step: f64,
}

#[derive(Debug, Serialize)]
struct Split {
    lanes: usize,
    plant_us: f64,
    controller_us: f64,
    exchange_us: f64,
}

#[derive(Debug, Serialize)]
struct Report {
    arm: String,
    plant_engine: String,
    particles: usize,
    steps: usize,
    rounds: usize,
    cores: usize,
    rows: Vec<Row>,
    /// Per lane-step cost at W = 1: plant and controller timed alone; exchange = ensemble
    /// minus in-process time.
    split: Vec<Split>,
    best_workers: usize,
    best_lanes: usize,
    best_ratio: f64,
    /// Ensemble evals/s at W = 2 over W = 1, at the best B.
    scaling_2w: Option<f64>,
    /// The same for the in-process transport.
    inproc_scaling_2w: Option<f64>,
    /// Two threads of a pure arithmetic loop over one: what this machine's cores give at
    /// all (a VM's two vCPUs may share a physical core).
    machine_scaling_2w: f64,
}

/// Two threads of an arithmetic loop against one (best of 3), measured now.
pub(crate) fn machine_scaling() -> f64 {
    fn spin(n: u64) -> u64 {
        let mut x = 1u64;
        for i in 0..n {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(i);
        }
        x
    }
    let n = 100_000_000;
    let mut best = 0.0f64;
    for _ in 0..3 {
        let t = Instant::now();
        std::hint::black_box(spin(std::hint::black_box(n)));
        let one = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let handles: Vec<_> = (0..2)
            .map(|_| std::thread::spawn(move || spin(std::hint::black_box(n))))
            .collect();
        for h in handles {
            std::hint::black_box(h.join().unwrap_or(0));
        }
        best = best.max(2.0 * one / t.elapsed().as_secs_f64());
    }
    best
}

/// `n` points drawn uniformly (fixed seed) from the decision space of `config`'s study.
pub(crate) fn random_points(
    config: &RunConfig,
    arm: &cosim_model::model::ArmModel,
    n: usize,
) -> Vec<Vec<f64>> {
    let bounds = study_bounds(config, arm);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    (0..n)
        .map(|_| {
            bounds
                .iter()
                .map(|b| rng.random_range(b.lo..=b.hi))
                .collect()
        })
        .collect()
}

/// Times the in-process transport and the ensemble on the same points, `rounds` times
/// each, interleaved (so both see the same machine load); returns the best (least) seconds
/// of each, the usual estimate of a cost on a machine with noisy neighbours, and whether
/// their results were bit-identical. `cosim bench study` uses it too.
pub(crate) fn time_pair(
    config: &RunConfig,
    points: &[Vec<f64>],
    rounds: usize,
) -> anyhow::Result<(f64, f64, bool)> {
    let arm = study_arm(config)?;
    let mut inproc_cfg = config.clone();
    inproc_cfg.ensemble.transport = Transport::Inproc;
    let mut shm_cfg = config.clone();
    shm_cfg.ensemble.transport = Transport::Shm;
    let (setup_i, reference) = ensemble_setup(&inproc_cfg, &arm)?;
    let (setup_s, _) = ensemble_setup(&shm_cfg, &arm)?;
    let mut ens_i = Ensemble::start(&setup_i).context("starting the in-process workers")?;
    let mut ens_s = Ensemble::start(&setup_s).context("starting the ensemble")?;
    let mut study_i = ArmStudy::new(&inproc_cfg, arm.clone(), reference.clone(), &mut ens_i);
    let mut study_s = ArmStudy::new(&shm_cfg, arm, reference, &mut ens_s);
    // Warm up: page in shared memory, build worlds.
    let warm = points
        .len()
        .min(config.ensemble.lanes * config.ensemble.workers);
    study_i.evaluate_points(&points[..warm])?;
    study_s.evaluate_points(&points[..warm])?;
    let (mut ti, mut ts) = (Vec::new(), Vec::new());
    let mut identical = true;
    for _ in 0..rounds.max(1) {
        let start = Instant::now();
        let a = study_i.evaluate_points(points)?;
        ti.push(start.elapsed().as_secs_f64());
        let start = Instant::now();
        let b = study_s.evaluate_points(points)?;
        ts.push(start.elapsed().as_secs_f64());
        identical &= a.iter().zip(&b).all(|(x, y)| {
            Objective::ALL
                .iter()
                .all(|&o| x.0[o].to_bits() == y.0[o].to_bits())
                && x.1 == y.1
        });
    }
    drop(study_s);
    drop(study_i);
    ens_s.close();
    ens_i.close();
    let best = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    Ok((best(&ti), best(&ts), identical))
}

/// What one lane-step costs, split (us of core time, the best of the rounds).
pub(crate) struct CostSplit {
    /// The plant alone.
    pub plant_us: f64,
    /// The controller alone, its measures included.
    pub controller_us: f64,
    /// The controller's tool-path check (one forward kinematics per lane-step): the
    /// controller against the same controller given no kinematics, on the same states.
    pub tool_check_us: f64,
}

/// Plant-alone and controller-alone cost per lane-step (us) for `lanes` lanes, the best
/// of `rounds` episodes, under `config`'s controller (PID or fuzzy PID), and the part of
/// the controller's that is the tool-path check.
pub(crate) fn split_costs(
    config: &RunConfig,
    points: &[Vec<f64>],
    lanes: usize,
    rounds: usize,
) -> anyhow::Result<CostSplit> {
    let arm = study_arm(config)?;
    let dof = arm.dof();
    let steps = config.study.steps();
    let (setup, reference) = ensemble_setup(config, &arm)?;
    let mut plant = config
        .study
        .plant_source()
        .build(arm.clone())
        .map_err(anyhow::Error::msg)?;
    let mut controller = TrackingController::new();
    // The same controller without the arm's kinematics: no tool measures.
    let mut bare = TrackingController::new();
    let bare_reference = cosim_bus::Reference {
        kinematics: Vec::new(),
        ..reference.clone()
    };
    let spec = episode_spec(config, &arm, &reference, 1, lanes);
    let n_params = setup.max_param_values / config.ensemble.lanes.max(1);
    let values: Vec<f64> = (0..lanes)
        .flat_map(|l| points[l % points.len()].clone())
        .collect();
    let (controller_kind, layout) = controller_code(config);
    let header = ParamsHeader {
        episode: 1,
        lanes: lanes as u32,
        n_params: n_params as u32,
        controller: controller_kind,
        layout,
    };
    let n = lanes * dof;
    let (mut q, mut qd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut sin_cos = vec![0.0; 2 * n];
    let mut tau_bare = vec![0.0; n];
    let (mut best_plant, mut best_controller) = (f64::INFINITY, f64::INFINITY);
    let mut best_bare = f64::INFINITY;
    for _ in 0..rounds.max(1) {
        controller
            .begin(&spec, &header, &values, &reference)
            .map_err(|s| anyhow::anyhow!("controller refused: {s:?}"))?;
        bare.begin(&spec, &header, &values, &bare_reference)
            .map_err(|s| anyhow::anyhow!("controller refused: {s:?}"))?;
        plant
            .set_lanes(lanes)
            .map_err(|s| anyhow::anyhow!("plant refused: {s:?}"))?;
        for l in 0..lanes {
            plant.reset_lane(l, reference.q(0), reference.qd(0));
        }
        let mut plant_s = 0.0;
        let mut controller_s = 0.0;
        let mut bare_s = 0.0;
        for k in 0..steps {
            plant.read_state(&mut q, &mut qd);
            // As the transports hand them over: with the plant's sines where it has them.
            let sc = plant.joint_sin_cos(&mut sin_cos).then_some(&sin_cos[..]);
            let t0 = Instant::now();
            controller.step_with_sin_cos(k, &q, &qd, sc, &mut tau);
            let t1 = Instant::now();
            bare.step_with_sin_cos(k, &q, &qd, sc, &mut tau_bare);
            let t2 = Instant::now();
            plant.step(&tau, config.study.dt);
            let t3 = Instant::now();
            controller_s += (t1 - t0).as_secs_f64();
            bare_s += (t2 - t1).as_secs_f64();
            plant_s += (t3 - t2).as_secs_f64();
        }
        best_plant = best_plant.min(plant_s);
        best_controller = best_controller.min(controller_s);
        best_bare = best_bare.min(bare_s);
    }
    let per = |s: f64| s / (lanes * steps) as f64 * 1e6;
    Ok(CostSplit {
        plant_us: per(best_plant),
        controller_us: per(best_controller),
        tool_check_us: per(best_controller - best_bare),
    })
}

/// Runs the benchmark and prints the table (or JSON).
pub fn run(args: BenchEnsembleArgs) -> anyhow::Result<()> {
    interrupt::install_handler();
    let base = bench_config(&args)?;
    let arm = study_arm(&base)?;
    let points = random_points(&base, &arm, args.particles);
    let steps = base.study.steps();
    let mut rows = Vec::new();
    for &w in &args.workers {
        for &b in &args.lanes {
            let r = measure_row(&base, &points, w, b, args.rounds)?;
            if !args.json {
                eprintln!("measured W={w} B={b}: ratio {:.3}", r.ratio);
            }
            rows.push(r);
        }
    }
    let split = args
        .lanes
        .iter()
        .map(|&b| measure_split(&base, &points, &rows, b, args.rounds))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let report = summarise(&args, arm.name.clone(), points.len(), steps, rows, split)?;
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
        return Ok(());
    }
    print_report(&report);
    Ok(())
}

/// The study measured: the defaults with `--duration`, `--arm`, `--reference` and
/// `--plant-engine`, validated.
fn bench_config(args: &BenchEnsembleArgs) -> anyhow::Result<RunConfig> {
    let mut base = RunConfig::default();
    base.study.duration = args.duration;
    base.study.arm = args.arm;
    base.study.reference.kind = args.reference;
    base.study.plant_engine = args.plant_engine;
    base.validate()?;
    Ok(base)
}

/// The table's row for `w` workers of `b` lanes: both transports timed on `points`.
fn measure_row(
    base: &RunConfig,
    points: &[Vec<f64>],
    w: usize,
    b: usize,
    rounds: usize,
) -> anyhow::Result<Row> {
    let steps = base.study.steps();
    let mut cfg = base.clone();
    cfg.ensemble.workers = w;
    cfg.ensemble.lanes = b;
    cfg.validate()?;
    let (ti, ts, identical) =
        time_pair(&cfg, points, rounds).with_context(|| format!("W={w} B={b}"))?;
    let lane_steps = (points.len() * steps) as f64;
    Ok(Row {
        workers: w,
        lanes: b,
        inproc_evals_per_s: points.len() as f64 / ti,
        shm_evals_per_s: points.len() as f64 / ts,
        ratio: ti / ts,
        identical,
        inproc_us_per_lane_step: ti * w as f64 / lane_steps * 1e6,
        shm_us_per_lane_step: ts * w as f64 / lane_steps * 1e6,
    })
}

/// The cost per lane-step at `b` lanes split into plant, controller and exchange (the
/// last from the W = 1 row of `rows`).
fn measure_split(
    base: &RunConfig,
    points: &[Vec<f64>],
    rows: &[Row],
    b: usize,
    rounds: usize,
) -> anyhow::Result<Split> {
    let CostSplit {
        plant_us,
        controller_us,
        ..
    } = split_costs(base, points, b, rounds)?;
    // The exchange is what the ensemble costs beyond the same work in-process, both
    // timed interleaved at W = 1.
    let exchange_us = rows
        .iter()
        .find(|r| r.workers == 1 && r.lanes == b)
        .map(|r| r.shm_us_per_lane_step - r.inproc_us_per_lane_step)
        .unwrap_or(f64::NAN);
    Ok(Split {
        lanes: b,
        plant_us,
        controller_us,
        exchange_us,
    })
}

/// The report of the rows and splits measured: the best configuration, the scaling
/// from 1 to 2 workers at its lane count, and this machine's own.
fn summarise(
    args: &BenchEnsembleArgs,
    arm: String,
    particles: usize,
    steps: usize,
    rows: Vec<Row>,
    split: Vec<Split>,
) -> anyhow::Result<Report> {
    let best = rows
        .iter()
        .max_by(|a, b| a.shm_evals_per_s.total_cmp(&b.shm_evals_per_s))
        .context("no configuration measured")?;
    let at = |w: usize, b: usize| rows.iter().find(|r| r.workers == w && r.lanes == b);
    let scaling = |rate: fn(&Row) -> f64| match (at(2, best.lanes), at(1, best.lanes)) {
        (Some(two), Some(one)) => Some(rate(two) / rate(one)),
        _ => None,
    };
    let scaling_2w = scaling(|r| r.shm_evals_per_s);
    let inproc_scaling_2w = scaling(|r| r.inproc_evals_per_s);
    Ok(Report {
        arm,
        plant_engine: args.plant_engine.to_string(),
        particles,
        steps,
        rounds: args.rounds,
        cores: std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
        best_workers: best.workers,
        best_lanes: best.lanes,
        best_ratio: best.ratio,
        scaling_2w,
        inproc_scaling_2w,
        machine_scaling_2w: machine_scaling(),
        rows,
        split,
    })
}

/// Prints the report as a table.
fn print_report(report: &Report) {
    println!(
        "ensemble benchmark: {} particles x {} steps of `{}` ({} plant), {} cores, best of {} rounds",
        report.particles,
        report.steps,
        report.arm,
        report.plant_engine,
        report.cores,
        report.rounds
    );
    println!(
        "{:>3} {:>4} {:>14} {:>14} {:>7} {:>10} {:>10} {:>9}",
        "W", "B", "inproc eval/s", "shm eval/s", "ratio", "inproc us", "shm us", "identical"
    );
    for r in &report.rows {
        println!(
            "{:>3} {:>4} {:>14.1} {:>14.1} {:>7.3} {:>10.3} {:>10.3} {:>9}",
            r.workers,
            r.lanes,
            r.inproc_evals_per_s,
            r.shm_evals_per_s,
            r.ratio,
            r.inproc_us_per_lane_step,
            r.shm_us_per_lane_step,
            r.identical
        );
    }
    println!("cost per lane-step at W=1 (us): plant / controller (each alone) / exchange (ensemble - in-process)");
    for s in &report.split {
        println!(
            "  B={:<3} {:>8.3} {:>8.3} {:>8.3}",
            s.lanes, s.plant_us, s.controller_us, s.exchange_us
        );
    }
    println!(
        "best (W, B) = ({}, {}): ensemble / in-process = {:.3} (target >= 0.95)",
        report.best_workers, report.best_lanes, report.best_ratio
    );
    if let (Some(s), Some(i)) = (report.scaling_2w, report.inproc_scaling_2w) {
        println!(
            "2 workers / 1 worker at B={}: {:.3} (target >= 1.9; in-process threads: {:.3}; this machine's two cores on pure arithmetic: {:.3})",
            report.best_lanes, s, i, report.machine_scaling_2w
        );
    }
}
