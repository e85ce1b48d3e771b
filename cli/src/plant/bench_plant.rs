//! `cosim bench plant`: the cost of an arm plant per lane-step (the rapier plant by
//! default, `--plant-engine rigid` for the rigid-body plant), against a bare rapier
//! `PhysicsPipeline::step` of the same arm and lanes, measured interleaved in one process.
//!
//! A "lane-step" is one control period of one arm. The plant's figure is what a worker pays
//! per period: [`Plant::step`] (poisoning checks, torque clamping, equal-and-opposite body
//! torques replacing the last ones, the pipeline step) plus [`Plant::read_state`], fed a
//! precomputed torque pattern so that no controller work is timed. The bare
//! figure is [`RapierArm::step_bare`] on a second plant of the same model and lane count: the
//! pipeline step alone (one plant step first leaves the same kind of body torques applied).
//! Each round times a block of plant steps, then a block of bare steps;
//! the medians over rounds are reported, and the ratio is the median of per-round ratios.
//! With `--plant-engine rigid` the bare figure is still rapier's, so that the two engines
//! are compared in one process on the same torques.

use super::kinematics::ModelArgs;
use anyhow::Context;
use cosim_plant::{EngineOptions, EnginePlant, Plant, PlantEngine, RapierArm, RapierOptions};
use std::time::Instant;

/// Arguments of `cosim bench plant`.
#[derive(Debug, clap::Args)]
pub struct BenchPlantArgs {
    /// The robot model: `--model`, `--tip`, `--base`.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Lane counts to measure, comma-separated; the first is the headline figure.
    #[arg(long, value_delimiter = ',', default_values_t = vec![64usize, 1], value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=cosim_bus::MAX_LANES as u64))]
    pub lanes: Vec<usize>,
    /// Timed rounds per lane count (each: one plant block, one bare block); medians reported.
    #[arg(long, default_value_t = 31, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=10_000))]
    pub rounds: usize,
    /// Lane-steps per block (divided by the lane count to give world steps, at least 10).
    #[arg(long, default_value_t = 12_800, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=100_000_000))]
    pub lane_steps: usize,
    /// Control period (s).
    #[arg(long, default_value_t = 1e-3, value_parser = crate::args::positive, allow_negative_numbers = true, allow_negative_numbers = true)]
    pub dt: f64,
    /// The plant measured: rigid (default) or rapier.
    #[arg(long, value_enum, default_value_t = PlantEngine::default())]
    pub plant_engine: PlantEngine,
    /// Physics (rapier) or RK4 (rigid) steps per control period of the measured plant.
    #[arg(long, default_value_t = 1)]
    pub substeps: u32,
    /// Measure with the model's joint limits off.
    #[arg(long)]
    pub no_limits: bool,
    /// Measure an FMI 3.0 co-simulation FMU of the arm (one instance per lane; as
    /// `cosim export fmu` writes) against the built-in rigid plant, instead of the plant
    /// against bare rapier.
    #[arg(long, value_name = "FILE.fmu")]
    pub plant_fmu: Option<std::path::PathBuf>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The figures of one lane count.
#[derive(Debug, Clone, serde::Serialize)]
struct Figures {
    lanes: usize,
    plant_us_per_step: f64,
    rapier_us_per_step: f64,
    overhead_pct: f64,
    plant_min_us: f64,
    rapier_min_us: f64,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Period (steps) of the benchmark's torque pattern.
const PATTERN: usize = 256;

/// The state every lane starts from: each joint at the middle of its range, moving at
/// 0.2 rad/s.
fn start_state(model: &cosim_model::model::ArmModel) -> (Vec<f64>, Vec<f64>) {
    let mid = model
        .joints
        .iter()
        .map(|j| 0.5 * (j.range[0] + j.range[1]))
        .collect();
    (mid, vec![0.2; model.dof()])
}

/// A precomputed torque pattern, `PATTERN` rows of `lanes * dof` (so that no controller
/// work is timed): smooth, different per lane and joint, a tenth of each torque limit.
fn pattern(model: &cosim_model::model::ArmModel, lanes: usize) -> Vec<f64> {
    let dof = model.dof();
    let mut out = Vec::with_capacity(PATTERN * lanes * dof);
    for k in 0..PATTERN {
        for l in 0..lanes {
            for (j, joint) in model.joints.iter().enumerate() {
                let phase = std::f64::consts::TAU * k as f64 / PATTERN as f64
                    + 0.7 * l as f64
                    + 1.3 * j as f64;
                out.push(0.1 * joint.torque_limit * phase.sin());
            }
        }
    }
    out
}

fn measure(
    model: &cosim_model::model::ArmModel,
    options: EngineOptions,
    lanes: usize,
    args: &BenchPlantArgs,
) -> anyhow::Result<Figures> {
    let dof = model.dof();
    let mut plant = EnginePlant::new(args.plant_engine, model.clone(), options)?;
    let mut bare = RapierArm::new(
        model.clone(),
        RapierOptions {
            substeps: 1,
            joint_limits: options.joint_limits,
            ..RapierOptions::default()
        },
    )?;
    plant
        .set_lanes(lanes)
        .map_err(|s| anyhow::anyhow!("{lanes} lanes refused: {s:?}"))?;
    bare.set_lanes(lanes)
        .map_err(|s| anyhow::anyhow!("{lanes} lanes refused: {s:?}"))?;
    let (mid, qd0) = start_state(model);
    let torques = pattern(model, lanes);
    let reset = |arm: &mut dyn Plant| {
        for l in 0..lanes {
            arm.reset_lane(l, &mid, &qd0);
        }
    };
    let steps = (args.lane_steps / lanes).max(10);
    let n = lanes * dof;
    let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
    let mut plant_us = Vec::new();
    let mut bare_us = Vec::new();
    let mut ratios = Vec::new();
    // One untimed warm-up round, then the timed ones.
    for round in 0..=args.rounds.max(1) {
        reset(&mut plant);
        reset(&mut bare);
        let t = Instant::now();
        for k in 0..steps {
            let row = k % PATTERN;
            plant.step(&torques[row * n..(row + 1) * n], args.dt);
            plant.read_state(&mut q, &mut qd);
        }
        let p = t.elapsed().as_secs_f64() * 1e6 / (steps * lanes) as f64;
        // One plant step first, so the bare steps integrate the same kind of (non-zero)
        // body torques; `step_bare` leaves them applied.
        bare.step(&torques[..n], args.dt);
        let t = Instant::now();
        for _ in 0..steps {
            bare.step_bare(args.dt);
        }
        let b = t.elapsed().as_secs_f64() * 1e6 / (steps * lanes) as f64;
        if !q.iter().all(|v| v.is_finite()) {
            anyhow::bail!("the plant diverged during the benchmark ({} lanes)", lanes);
        }
        if round > 0 {
            plant_us.push(p);
            bare_us.push(b);
            ratios.push(p / b);
        }
    }
    let plant_min_us = plant_us.iter().copied().fold(f64::INFINITY, f64::min);
    let rapier_min_us = bare_us.iter().copied().fold(f64::INFINITY, f64::min);
    Ok(Figures {
        lanes,
        plant_us_per_step: median(&mut plant_us),
        rapier_us_per_step: median(&mut bare_us),
        overhead_pct: (median(&mut ratios) - 1.0) * 100.0,
        plant_min_us,
        rapier_min_us,
    })
}

/// The FMU's figures at one lane count: its plant against the rigid plant, interleaved.
#[derive(Debug, Clone, serde::Serialize)]
struct FmuFigures {
    lanes: usize,
    fmu_us_per_step: f64,
    rigid_us_per_step: f64,
    ratio: f64,
    /// The largest difference of joint angle between the two at the end of a round (rad):
    /// 0 for cosim's own FMU of the same arm (the same code runs).
    max_q_difference: f64,
}

fn measure_fmu(
    model: &cosim_model::model::ArmModel,
    fmu: &mut cosim_fmu::import::FmuPlant,
    lanes: usize,
    args: &BenchPlantArgs,
) -> anyhow::Result<FmuFigures> {
    let dof = model.dof();
    let mut rigid = EnginePlant::new(PlantEngine::Rigid, model.clone(), EngineOptions::default())?;
    for p in [fmu as &mut dyn Plant, &mut rigid] {
        p.set_lanes(lanes)
            .map_err(|s| anyhow::anyhow!("{lanes} lanes refused: {s:?}"))?;
    }
    let (mid, qd0) = start_state(model);
    let torques = pattern(model, lanes);
    let steps = (args.lane_steps / lanes).max(10);
    let n = lanes * dof;
    let (mut q, mut qd, mut q2, mut qd2) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut fmu_us, mut rigid_us, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
    let mut max_q_difference: f64 = 0.0;
    let time = |arm: &mut dyn Plant, q: &mut [f64], qd: &mut [f64]| {
        for l in 0..lanes {
            arm.reset_lane(l, &mid, &qd0);
        }
        let t = Instant::now();
        for k in 0..steps {
            let row = k % PATTERN;
            arm.step(&torques[row * n..(row + 1) * n], args.dt);
            arm.read_state(q, qd);
        }
        t.elapsed().as_secs_f64() * 1e6 / (steps * lanes) as f64
    };
    for round in 0..=args.rounds.max(1) {
        let a = time(fmu, &mut q, &mut qd);
        let b = time(&mut rigid, &mut q2, &mut qd2);
        if !q.iter().all(|v| v.is_finite()) {
            anyhow::bail!(
                "the FMU's plant failed or diverged during the benchmark ({lanes} lanes): a lane read NaN"
            );
        }
        for (x, y) in q.iter().zip(&q2) {
            max_q_difference = max_q_difference.max((x - y).abs());
        }
        if round > 0 {
            fmu_us.push(a);
            rigid_us.push(b);
            ratios.push(a / b);
        }
    }
    Ok(FmuFigures {
        lanes,
        fmu_us_per_step: median(&mut fmu_us),
        rigid_us_per_step: median(&mut rigid_us),
        ratio: median(&mut ratios),
        max_q_difference,
    })
}

/// `cosim bench plant --plant-fmu FILE`.
fn run_fmu(args: &BenchPlantArgs, path: &std::path::Path) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.substeps == 1 && !args.no_limits && args.plant_engine == PlantEngine::Rigid,
        "--plant-fmu is measured against the rigid plant at one substep with joint limits: leave out --substeps, --no-limits and --plant-engine"
    );
    let model = args.model.load()?;
    let mut fmu = cosim_fmu::import::FmuPlant::open(path, model.dof(), &Default::default(), 1)
        .with_context(|| format!("--plant-fmu {}", path.display()))?;
    let mut all = Vec::new();
    for &lanes in &args.lanes {
        all.push(measure_fmu(&model, &mut fmu, lanes, args).with_context(|| args.model.label())?);
    }
    if args.json {
        println!(
            "{}",
            serde_json::json!({ "model": model.name, "dof": model.dof(), "plant_fmu": path, "runs": all })
        );
        return Ok(());
    }
    println!(
        "model {} ({} DOF), FMU {} (one instance per lane) against the rigid plant, {} rounds (medians), us per lane-step",
        model.name,
        model.dof(),
        path.display(),
        args.rounds
    );
    println!(
        "{:>6} {:>10} {:>10} {:>7} {:>12}",
        "lanes", "fmu", "rigid", "ratio", "max |dq|"
    );
    for f in &all {
        println!(
            "{:>6} {:>10.3} {:>10.3} {:>7.2} {:>12.3e}",
            f.lanes, f.fmu_us_per_step, f.rigid_us_per_step, f.ratio, f.max_q_difference
        );
    }
    Ok(())
}

/// Runs the benchmark.
pub fn run(args: BenchPlantArgs) -> anyhow::Result<()> {
    if args.lanes.is_empty()
        || args
            .lanes
            .iter()
            .any(|&l| cosim_bus::check_lane_count(l).is_err())
    {
        anyhow::bail!(
            "--lanes must list lane counts in 1..={}",
            cosim_bus::MAX_LANES
        );
    }
    if !(args.dt > 0.0 && args.dt.is_finite()) || args.rounds == 0 || args.lane_steps == 0 {
        anyhow::bail!("--dt, --rounds and --lane-steps must be positive");
    }
    if let Some(path) = &args.plant_fmu {
        return run_fmu(&args, path);
    }
    let model = args.model.load()?;
    anyhow::ensure!(args.substeps >= 1, "--substeps must be at least 1");
    let options = EngineOptions {
        substeps: args.substeps,
        joint_limits: !args.no_limits,
    };
    let mut all = Vec::new();
    for &lanes in &args.lanes {
        all.push(measure(&model, options, lanes, &args).with_context(|| args.model.label())?);
    }
    let head = &all[0];
    if args.json {
        let obj = serde_json::json!({
            "model": model.name,
            "dof": model.dof(),
            "joint_limits": options.joint_limits,
            "plant_engine": args.plant_engine,
            "substeps": options.substeps,
            "lanes": head.lanes,
            "plant_us_per_step": head.plant_us_per_step,
            "rapier_us_per_step": head.rapier_us_per_step,
            "overhead_pct": head.overhead_pct,
            "runs": all,
        });
        println!("{obj}");
    } else {
        println!(
            "model {} ({} DOF), {} plant at {} substep(s), joint limits {}, {} rounds (medians; min in brackets), us per lane-step",
            model.name,
            model.dof(),
            args.plant_engine,
            options.substeps,
            if options.joint_limits { "on" } else { "off" },
            args.rounds
        );
        println!(
            "{:>6} {:>16} {:>16} {:>10}",
            "lanes", "plant", "bare rapier", "overhead"
        );
        for f in &all {
            println!(
                "{:>6} {:>7.2} ({:>5.2}) {:>7.2} ({:>5.2}) {:>9.1}%",
                f.lanes,
                f.plant_us_per_step,
                f.plant_min_us,
                f.rapier_us_per_step,
                f.rapier_min_us,
                f.overhead_pct
            );
        }
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        args: BenchPlantArgs,
    }

    fn parse(line: &str) -> BenchPlantArgs {
        Cli::try_parse_from(std::iter::once("bench").chain(line.split_whitespace()))
            .unwrap()
            .args
    }

    #[test]
    fn bench_plant_takes_the_engine_and_runs_it() {
        assert_eq!(parse("").plant_engine, PlantEngine::Rigid);
        let args = parse("--plant-engine rigid --json --lanes 4 --rounds 1 --lane-steps 40");
        assert_eq!(args.plant_engine, PlantEngine::Rigid);
        assert!(Cli::try_parse_from(["bench", "--plant-engine", "mujoco"]).is_err());
        run(args).unwrap();
        assert!(run(parse("--plant-engine rigid --substeps 0")).is_err());
    }

    /// The engines compared in one process, in release:
    /// `cargo test --release -p cosim-plant --lib bench_plant_engines -- --ignored --nocapture`
    /// (`BENCH_ENGINES=rigid` for one engine only, e.g. under a profiler).
    #[test]
    #[ignore]
    fn bench_plant_engines() {
        let engines = std::env::var("BENCH_ENGINES").unwrap_or_else(|_| "rapier,rigid".into());
        for engine in engines.split(',') {
            run(parse(&format!(
                "--plant-engine {engine} --lanes 64,1 --rounds 15"
            )))
            .unwrap();
        }
    }
}
