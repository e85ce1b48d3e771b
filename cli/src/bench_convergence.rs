//! `cosim bench convergence`: how far the objectives the swarm ranks are from the exact
//! closed loop. The default study's controllers (points A, B and C of the documented
//! quick-preset run, `docs/study/front.csv`) are evaluated by both plant engines at 1, 2,
//! 4, ... substeps per control period, against a reference solution: the rigid-body plant
//! at dt/64 (RK4, fourth order, so its own error is far below the others'). The control
//! loop is the same in every row (the controller runs once per 1 ms period, the torque
//! held over it); only the plant's integration changes. A fixed-gain PID on the same arm
//! and path is measured beside them: its closed loop is smooth, so its rows show the
//! integration error alone, where the tuned fuzzy PIDs' loops may amplify it.

use anyhow::Context;
use clap::Args;
use cosim_controller::objectives::Objective;
use cosim_optimizer::coordinator::{
    ensemble_setup, interrupt, preset, study_arm, ArmStudy, Ensemble, RunConfig, Transport,
};
use cosim_plant::PlantEngine;
use serde::Serialize;
use std::time::Instant;

/// The documented quick-preset run's front (A, B, C are its ends and knee).
const FRONT_CSV: &str = include_str!("../../docs/study/front.csv");

/// Leading columns of `front.csv` before the parameters.
const FRONT_COLUMNS: usize = 6;

/// A fixed-gain PID for the paper's arm (per joint `kp, ki, kd`), inside the derived
/// bounds and stable along the default study's path: ITAE 0.833, effort 18.13.
const PID_GAINS: [f64; 18] = [
    200.0, 200.0, 20.0, 200.0, 200.0, 20.0, 100.0, 100.0, 10.0, 20.0, 20.0, 2.0, 20.0, 20.0, 2.0,
    20.0, 20.0, 2.0,
];

/// `cosim bench convergence` arguments.
#[derive(Debug, Clone, Args)]
pub struct BenchConvergenceArgs {
    /// Largest substep count of rapier's rows (powers of two from 1).
    #[arg(long, default_value_t = 64, value_parser = clap::builder::RangedU64ValueParser::<u32>::new().range(1..=cosim_bus::MAX_SUBSTEPS as u64))]
    pub max_rapier: u32,
    /// Largest substep count of the rigid-body plant's rows.
    #[arg(long, default_value_t = 8, value_parser = clap::builder::RangedU64ValueParser::<u32>::new().range(1..=64))]
    pub max_rigid: u32,
    /// Episode length (s); default: the study's (10 s).
    #[arg(long, value_parser = crate::args::positive)]
    pub duration: Option<f64>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Clone, Serialize)]
struct Row {
    /// `fuzzy-pid` (points A, B, C) or `pid` (the fixed-gain PID).
    controller: String,
    engine: String,
    substeps: u32,
    /// Per controller (A, B, C): ITAE and effort.
    itae: Vec<f64>,
    effort: Vec<f64>,
    /// Largest relative deviation from the reference over the controllers.
    itae_rel_err: f64,
    effort_rel_err: f64,
    /// Wall time of the episode per lane-step, plant and controller together (us).
    us_per_lane_step: f64,
}

#[derive(Debug, Serialize)]
struct Report {
    study: String,
    controllers: Vec<String>,
    steps: usize,
    reference: String,
    reference_itae: Vec<f64>,
    reference_effort: Vec<f64>,
    pid_gains: Vec<f64>,
    pid_reference_itae: f64,
    pid_reference_effort: f64,
    rows: Vec<Row>,
}

/// Points A, B and C of `front.csv` (role, parameters).
fn front_points(n_params: usize) -> anyhow::Result<Vec<(String, Vec<f64>)>> {
    let mut reader = csv::Reader::from_reader(FRONT_CSV.as_bytes());
    let mut out = Vec::new();
    for record in reader.records() {
        let record = record.context("docs/study/front.csv")?;
        let role = record.get(1).unwrap_or("").trim().to_string();
        if role.is_empty() {
            continue;
        }
        let params: Vec<f64> = record
            .iter()
            .skip(FRONT_COLUMNS)
            .map(|v| v.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .context("docs/study/front.csv: a parameter is not a number")?;
        anyhow::ensure!(
            params.len() == n_params,
            "docs/study/front.csv holds {} parameters per point, the default study has {n_params}: the documented run is of another layout; run the study again",
            params.len()
        );
        out.push((role, params));
    }
    anyhow::ensure!(
        !out.is_empty(),
        "docs/study/front.csv names no point A, B or C"
    );
    Ok(out)
}

/// ITAE and effort of `points` under `config`, one in-process episode, and the wall time
/// per lane-step (us).
fn evaluate(config: &RunConfig, points: &[Vec<f64>]) -> anyhow::Result<(Vec<f64>, Vec<f64>, f64)> {
    let arm = study_arm(config)?;
    let (setup, reference) = ensemble_setup(config, &arm)?;
    let mut ensemble = Ensemble::start(&setup)?;
    let mut study = ArmStudy::new(config, arm, reference, &mut ensemble);
    let started = Instant::now();
    let values = study.evaluate_points(points)?;
    let seconds = started.elapsed().as_secs_f64();
    drop(study);
    ensemble.close();
    let us = seconds * 1e6 / (points.len() * config.study.steps()) as f64;
    Ok((
        values.iter().map(|v| v.0[Objective::Itae]).collect(),
        values.iter().map(|v| v.0[Objective::Effort]).collect(),
        us,
    ))
}

/// The largest relative deviation of `values` from `reference`.
fn rel_err(values: &[f64], reference: &[f64]) -> f64 {
    values
        .iter()
        .zip(reference)
        .map(|(v, r)| ((v - r) / r).abs())
        .fold(0.0, f64::max)
}

/// Runs the benchmark.
pub fn run(args: BenchConvergenceArgs) -> anyhow::Result<()> {
    interrupt::install_handler();
    let mut base = bench_config(&args)?;
    let arm = study_arm(&base)?;
    let n_params = cosim_optimizer::coordinator::study_bounds(&base, &arm).len();
    let front = front_points(n_params)?;
    let points: Vec<Vec<f64>> = front.iter().map(|p| p.1.clone()).collect();
    base.ensemble.lanes = points.len();
    let mut pid_base = base.clone();
    pid_base.study.controller = cosim_optimizer::coordinator::ControllerChoice::Pid;
    pid_base.ensemble.lanes = 1;
    let pid_points = vec![PID_GAINS.to_vec()];
    let (ref_itae, ref_effort, _) = evaluate(&with(&base, PlantEngine::Rigid, 64), &points)?;
    let (pid_itae, pid_effort, _) =
        evaluate(&with(&pid_base, PlantEngine::Rigid, 64), &pid_points)?;
    let mut rows = Vec::new();
    for (controller, cfg, pts, r_itae, r_effort) in [
        ("fuzzy-pid", &base, &points, &ref_itae, &ref_effort),
        ("pid", &pid_base, &pid_points, &pid_itae, &pid_effort),
    ] {
        let reference = (r_itae.as_slice(), r_effort.as_slice());
        rows.extend(controller_rows(&args, controller, cfg, pts, reference)?);
    }
    let report = Report {
        study: "the default study (quick preset): paper-6dof, fuzzy PID, Cartesian path".into(),
        controllers: front.iter().map(|p| p.0.clone()).collect(),
        steps: base.study.steps(),
        reference: "rigid at 64 substeps (RK4 at dt/64)".into(),
        reference_itae: ref_itae,
        reference_effort: ref_effort,
        pid_gains: PID_GAINS.to_vec(),
        pid_reference_itae: pid_itae[0],
        pid_reference_effort: pid_effort[0],
        rows,
    };
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
        return Ok(());
    }
    print_report(&report, base.study.dt);
    Ok(())
}

/// The default study with `--duration`, in-process on one worker, validated.
fn bench_config(args: &BenchConvergenceArgs) -> anyhow::Result<RunConfig> {
    let mut base = preset::layered_config(None, None)?;
    if let Some(d) = args.duration {
        base.study.duration = d;
    }
    base.ensemble.transport = Transport::Inproc;
    base.ensemble.workers = 1;
    base.validate()?;
    Ok(base)
}

/// `base` on `engine` at `substeps` physics steps per control period.
fn with(base: &RunConfig, engine: PlantEngine, substeps: u32) -> RunConfig {
    let mut c = base.clone();
    c.study.plant_engine = engine;
    c.study.substeps = substeps;
    c
}

/// The rows of `controller` (its config `cfg`, its points `pts`): each engine at 1, 2,
/// 4, ... substeps up to its `--max-*`, against `reference` (ITAE, effort).
fn controller_rows(
    args: &BenchConvergenceArgs,
    controller: &str,
    cfg: &RunConfig,
    pts: &[Vec<f64>],
    reference: (&[f64], &[f64]),
) -> anyhow::Result<Vec<Row>> {
    let (r_itae, r_effort) = reference;
    let mut rows = Vec::new();
    for (engine, max) in [
        (PlantEngine::Rapier, args.max_rapier),
        (PlantEngine::Rigid, args.max_rigid),
    ] {
        let mut s = 1;
        while s <= max {
            let (itae, effort, us) = evaluate(&with(cfg, engine, s), pts)?;
            rows.push(Row {
                controller: controller.into(),
                engine: engine.to_string(),
                substeps: s,
                itae_rel_err: rel_err(&itae, r_itae),
                effort_rel_err: rel_err(&effort, r_effort),
                itae,
                effort,
                us_per_lane_step: us,
            });
            s *= 2;
        }
    }
    Ok(rows)
}

/// Prints the report as a table (`dt`: the control period).
fn print_report(report: &Report, dt: f64) {
    println!(
        "convergence: {}, controllers {} of docs/study, {} steps at dt {} s; reference: {}",
        report.study,
        report.controllers.join(", "),
        report.steps,
        dt,
        report.reference
    );
    println!(
        "  reference ITAE {:?}, effort {:?}; fixed-gain PID (per joint kp, ki, kd {:?}): ITAE {}, effort {}",
        report.reference_itae,
        report.reference_effort,
        report.pid_gains,
        report.pid_reference_itae,
        report.pid_reference_effort
    );
    println!(
        "  {:<10} {:<7} {:>8} {:>14} {:>14} {:>16}",
        "controller", "engine", "substeps", "ITAE max err", "effort max err", "us/lane-step"
    );
    for r in &report.rows {
        println!(
            "  {:<10} {:<7} {:>8} {:>13.2e}% {:>13.2e}% {:>16.2}",
            r.controller,
            r.engine,
            r.substeps,
            100.0 * r.itae_rel_err,
            100.0 * r.effort_rel_err,
            r.us_per_lane_step
        );
    }
}
