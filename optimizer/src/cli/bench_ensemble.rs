//! `cosim bench` (ensemble): the same particles through the in-process transport (W
//! worker threads) and through the ensemble (W plant + controller process pairs over
//! iceoryx2), in one run, for W in {1, 2} and B in {1, 16, 64}; plus the cost per
//! lane-step split into plant, controller and exchange.

use crate::coordinator::{ensemble_setup, interrupt, study_arm, study_bounds, ArmStudy, Ensemble, RunConfig, Transport};
use anyhow::Context;
use clap::Args;
use cosim_bus::{zeroed_box, Command, ControllerNode, ParamsHeader};
use cosim_controller::{ControllerKind, TrackingController};
use cosim_plant::{Plant, RapierArm, RapierOptions};
use rand::{Rng, SeedableRng};
use serde::Serialize;
use std::time::Instant;

/// `cosim bench` (ensemble) arguments.
#[derive(Debug, Clone, Args)]
pub struct BenchEnsembleArgs {
    /// Particles evaluated per configuration.
    #[arg(long, default_value_t = 128)]
    pub particles: usize,
    /// Episode length (s).
    #[arg(long, default_value_t = 2.0)]
    pub duration: f64,
    /// Built-in arm: single-joint or paper-6dof.
    #[arg(long, default_value = "single-joint")]
    pub arm: String,
    /// Reference trajectory (paper-6dof: cartesian or ramp).
    #[arg(long, value_enum, default_value = "quintic")]
    pub reference: super::study_args::ReferenceArg,
    /// Worker counts to measure.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub workers: Vec<usize>,
    /// Lane counts to measure.
    #[arg(long, value_delimiter = ',', default_value = "1,16,64")]
    pub lanes: Vec<usize>,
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
    particles: usize,
    steps: usize,
    cores: usize,
    rows: Vec<Row>,
    /// Per lane-step cost at W = 1: plant and controller timed alone, exchange the rest of
    /// the ensemble's time.
    split: Vec<Split>,
    best_workers: usize,
    best_lanes: usize,
    best_ratio: f64,
    scaling_2w: Option<f64>,
}

fn time_points(config: &RunConfig, points: &[Vec<f64>]) -> anyhow::Result<(f64, Vec<String>)> {
    let arm = study_arm(config)?;
    let (setup, reference) = ensemble_setup(config, &arm)?;
    let mut ensemble = Ensemble::start(&setup)?;
    let mut study = ArmStudy::new(config, arm, reference, &mut ensemble);
    // Warm up: page in shared memory, build worlds.
    let warm = points.len().min(config.ensemble.lanes * config.ensemble.workers);
    study.evaluate_points(&points[..warm])?;
    let start = Instant::now();
    let results = study.evaluate_points(points)?;
    let seconds = start.elapsed().as_secs_f64();
    drop(study);
    ensemble.close();
    let fingerprint = results.iter().map(|(o, s)| format!("{:?}{:?}", o.itae.to_bits(), s)).collect();
    Ok((seconds, fingerprint))
}

/// Plant-alone and controller-alone cost per lane-step (us) for `lanes` lanes.
fn split_costs(config: &RunConfig, points: &[Vec<f64>], lanes: usize) -> anyhow::Result<(f64, f64)> {
    let arm = study_arm(config)?;
    let dof = arm.dof();
    let steps = config.study.steps();
    let (setup, reference) = ensemble_setup(config, &arm)?;
    let mut plant = RapierArm::new(arm.clone(), RapierOptions { substeps: config.study.substeps, ..Default::default() })?;
    let mut controller = TrackingController::new();
    let mut spec = zeroed_box::<cosim_bus::EpisodeSpec>();
    spec.episode = 1;
    spec.reference = reference.tag;
    spec.dt = config.study.dt;
    spec.command = Command::Run as u32;
    spec.lanes = lanes as u32;
    spec.dof = dof as u32;
    spec.steps = steps as u32;
    for (j, joint) in arm.joints.iter().enumerate() {
        spec.torque_limit[j] = joint.torque_limit;
    }
    let n_params = setup.max_param_values / config.ensemble.lanes.max(1);
    let values: Vec<f64> = (0..lanes).flat_map(|l| points[l % points.len()].clone()).collect();
    let header =
        ParamsHeader { episode: 1, lanes: lanes as u32, n_params: n_params as u32, controller: ControllerKind::Pid as u32, layout: 0 };
    controller.begin(&spec, &header, &values, &reference).map_err(|s| anyhow::anyhow!("controller refused: {s:?}"))?;
    plant.set_lanes(lanes).map_err(|s| anyhow::anyhow!("plant refused: {s:?}"))?;
    let n = lanes * dof;
    let (mut q, mut qd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut plant_s = 0.0;
    let mut controller_s = 0.0;
    for k in 0..steps {
        plant.read_state(&mut q, &mut qd);
        let t0 = Instant::now();
        controller.step(k, &q, &qd, &mut tau);
        let t1 = Instant::now();
        plant.step(&tau, config.study.dt);
        let t2 = Instant::now();
        controller_s += (t1 - t0).as_secs_f64();
        plant_s += (t2 - t1).as_secs_f64();
    }
    let lane_steps = (lanes * steps) as f64;
    Ok((plant_s / lane_steps * 1e6, controller_s / lane_steps * 1e6))
}

/// Runs the benchmark and prints the table (or JSON).
pub fn run(args: BenchEnsembleArgs) -> anyhow::Result<()> {
    interrupt::install_handler();
    let mut base = RunConfig::default();
    base.study.duration = args.duration;
    base.study.arm = args.arm.clone();
    base.study.reference.kind = match args.reference {
        super::study_args::ReferenceArg::Quintic => crate::coordinator::ReferenceKind::Quintic,
        super::study_args::ReferenceArg::Cartesian => crate::coordinator::ReferenceKind::Cartesian,
        super::study_args::ReferenceArg::Ramp => crate::coordinator::ReferenceKind::Ramp,
    };
    base.validate()?;
    let arm = study_arm(&base)?;
    let bounds = study_bounds(&base, arm.dof());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let points: Vec<Vec<f64>> =
        (0..args.particles).map(|_| bounds.iter().map(|b| rng.random_range(b.lo..=b.hi)).collect()).collect();
    let steps = base.study.steps();
    let mut rows = Vec::new();
    for &w in &args.workers {
        for &b in &args.lanes {
            let mut cfg = base.clone();
            cfg.ensemble.workers = w;
            cfg.ensemble.lanes = b;
            cfg.validate()?;
            cfg.ensemble.transport = Transport::Inproc;
            let (ti, fi) = time_points(&cfg, &points).with_context(|| format!("in-process W={w} B={b}"))?;
            cfg.ensemble.transport = Transport::Shm;
            let (ts, fs) = time_points(&cfg, &points).with_context(|| format!("ensemble W={w} B={b}"))?;
            let lane_steps = (points.len() * steps) as f64;
            rows.push(Row {
                workers: w,
                lanes: b,
                inproc_evals_per_s: points.len() as f64 / ti,
                shm_evals_per_s: points.len() as f64 / ts,
                ratio: ti / ts,
                identical: fi == fs,
                inproc_us_per_lane_step: ti * w as f64 / lane_steps * 1e6,
                shm_us_per_lane_step: ts * w as f64 / lane_steps * 1e6,
            });
            if !args.json {
                let r = rows.last().expect("just pushed");
                eprintln!("measured W={w} B={b}: ratio {:.3}", r.ratio);
            }
        }
    }
    let mut split = Vec::new();
    for &b in &args.lanes {
        let (plant_us, controller_us) = split_costs(&base, &points, b)?;
        let shm = rows.iter().find(|r| r.workers == 1 && r.lanes == b).map(|r| r.shm_us_per_lane_step);
        let exchange_us = shm.map(|s| (s - plant_us - controller_us).max(0.0)).unwrap_or(f64::NAN);
        split.push(Split { lanes: b, plant_us, controller_us, exchange_us });
    }
    let best = rows
        .iter()
        .max_by(|a, b| a.shm_evals_per_s.total_cmp(&b.shm_evals_per_s))
        .context("no configuration measured")?;
    let at = |w: usize, b: usize| rows.iter().find(|r| r.workers == w && r.lanes == b).map(|r| r.shm_evals_per_s);
    let scaling_2w = match (at(2, best.lanes), at(1, best.lanes)) {
        (Some(two), Some(one)) => Some(two / one),
        _ => None,
    };
    let report = Report {
        arm: arm.name.clone(),
        particles: points.len(),
        steps,
        cores: std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        best_workers: best.workers,
        best_lanes: best.lanes,
        best_ratio: best.ratio,
        scaling_2w,
        rows,
        split,
    };
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
        return Ok(());
    }
    println!(
        "ensemble benchmark: {} particles x {} steps of `{}`, {} cores",
        report.particles, report.steps, report.arm, report.cores
    );
    println!("{:>3} {:>4} {:>14} {:>14} {:>7} {:>10} {:>10} {:>9}", "W", "B", "inproc eval/s", "shm eval/s", "ratio", "inproc us", "shm us", "identical");
    for r in &report.rows {
        println!(
            "{:>3} {:>4} {:>14.1} {:>14.1} {:>7.3} {:>10.3} {:>10.3} {:>9}",
            r.workers, r.lanes, r.inproc_evals_per_s, r.shm_evals_per_s, r.ratio, r.inproc_us_per_lane_step, r.shm_us_per_lane_step, r.identical
        );
    }
    println!("cost per lane-step at W=1 (us): plant / controller / exchange");
    for s in &report.split {
        println!("  B={:<3} {:>8.3} {:>8.3} {:>8.3}", s.lanes, s.plant_us, s.controller_us, s.exchange_us);
    }
    println!(
        "best (W, B) = ({}, {}): ensemble / in-process = {:.3} (target >= 0.95)",
        report.best_workers, report.best_lanes, report.best_ratio
    );
    if let Some(s) = report.scaling_2w {
        println!("2 workers / 1 worker at B={}: {:.3} (target >= 1.9)", report.best_lanes, s);
    }
    Ok(())
}
