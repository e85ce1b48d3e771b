//! `cosim torques`: drive the arm along a reference trajectory and size its drives (the
//! analogue of the paper's Table 4 and Fig. 8).
//!
//! The torques are computed by RNEA along the reference (feed-forward) under the arm's
//! gravity (`--gravity`; default none for the built-in arm, Earth's for `--model`, by
//! `cosim_model::dynamics::effective_gravity`) and applied to the plant under the same
//! gravity, plus a light joint PD on the tracking error (`--pd-omega`, critically
//! damped at that bandwidth on each joint's own inertia; 0 turns it off) that stops the
//! open-loop drift. Reported per joint: peak and RMS torque and peak speed, both of the RNEA
//! torques and of what the plant needed, and how far the plant moved off the reference
//! (with the PD, and open-loop for comparison). Written to `--out`: `torques.csv` (the
//! curves), `torques.png` (a panel per joint) and `summary.json`. With `--motors`, the
//! smallest adequate motor per joint is picked (rated >= safety x RMS, peak >= safety x
//! peak, speed >= safety x peak speed, on the larger of the RNEA and plant figures).

use super::kinematics::ModelArgs;
use anyhow::Context;
use cosim_model::dynamics::{InverseDynamics, RneaOptions};
use cosim_model::kinematics::Chain;
use cosim_model::model::ArmModel;
use cosim_model::torque_sizing::{self, JointStats, Motor, PdGains};
use cosim_model::trajectory::{self, BuiltinPath, Trajectory};
use cosim_plant::drive::{drive, DriveRecord};
use cosim_plant::{EnginePlant, Plant, PlantEngine};
use std::path::{Path, PathBuf};

/// Arguments of `cosim torques`.
#[derive(Debug, clap::Args)]
pub struct TorquesArgs {
    /// Physics engine the arm is driven in: rigid (the default) or rapier.
    #[arg(long, value_enum, default_value_t = PlantEngine::default())]
    pub plant_engine: PlantEngine,
    /// The robot model: `--model`, `--tip`, `--base`.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Which reference trajectory.
    #[arg(long, value_enum, default_value_t = BuiltinPath::Cartesian)]
    pub kind: BuiltinPath,
    /// Motor list (CSV: name,rated_torque_nm,peak_torque_nm,speed_rpm; see examples/motors.csv).
    #[arg(long)]
    pub motors: Option<PathBuf>,
    /// Sizing factor on torques and speed when picking motors (>= 1).
    #[arg(long, default_value_t = 1.5, value_parser = crate::args::positive, allow_negative_numbers = true, allow_negative_numbers = true)]
    pub safety: f64,
    /// Output directory (created if missing): torques.csv, torques.png, summary.json.
    #[arg(long, default_value = "torques")]
    pub out: PathBuf,
    /// Control period (s).
    #[arg(long, default_value_t = 0.001, value_parser = crate::args::positive, allow_negative_numbers = true, allow_negative_numbers = true)]
    pub dt: f64,
    /// Duration (s); at most 10^7 steps of --dt.
    #[arg(long, default_value_t = 10.0, value_parser = crate::args::positive, allow_negative_numbers = true, allow_negative_numbers = true)]
    pub duration: f64,
    /// Tool speed (mm/s).
    #[arg(long, default_value_t = 180.0, value_parser = crate::args::positive, allow_negative_numbers = true, allow_negative_numbers = true)]
    pub speed_mm_s: f64,
    /// Bandwidth of the tracking PD (rad/s); 0 applies the RNEA torques open-loop.
    #[arg(long, default_value_t = 10.0, value_parser = crate::args::non_negative, allow_negative_numbers = true, allow_negative_numbers = true)]
    pub pd_omega: f64,
    /// Gravity in the arm's base frame, m/s² (`0,0,-9.81`: Earth's with the base's z up;
    /// `0,0,0`: none). Default: none for the built-in arm, Earth's for --model.
    #[arg(long, value_name = "X,Y,Z", value_parser = crate::args::vector3, allow_hyphen_values = true)]
    pub gravity: Option<[f64; 3]>,
    /// Print the summary as one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

impl TorquesArgs {
    /// The gravity the arm is driven under: `--gravity`, else the default of its source
    /// (the one rule, `cosim_model::dynamics::effective_gravity`).
    fn gravity(&self) -> [f64; 3] {
        cosim_model::dynamics::effective_gravity(self.gravity, self.model.model.is_some())
    }
}

/// One joint's line of the summary.
#[derive(Debug, serde::Serialize)]
struct JointLine {
    joint: usize,
    name: String,
    rnea: JointStats,
    plant: JointStats,
    torque_limit_nm: f64,
    speed_limit_rad_s: f64,
    max_deviation_rad: f64,
    open_loop_deviation_rad: f64,
    motor: Option<Motor>,
}

/// The `--kind` reference for `model` at `--speed-mm-s`, `--duration` and `--dt`.
fn reference(model: &ArmModel, args: &TorquesArgs) -> anyhow::Result<Trajectory> {
    let chain = Chain::new(model)?;
    let speed = args.speed_mm_s * 1e-3;
    Ok(trajectory::builtin(
        &chain,
        args.kind,
        speed,
        args.duration,
        args.dt,
    )?)
}

/// Runs `cosim torques`.
pub fn run(args: TorquesArgs) -> anyhow::Result<()> {
    check(&args)?;
    let motors = match &args.motors {
        Some(p) => Some(
            torque_sizing::load_motors(p)
                .context("reading the motor list (see examples/motors.csv for the format)")?,
        ),
        None => None,
    };
    let model = args.model.load()?;
    if args.gravity.is_none() && args.model.model.is_some() {
        eprintln!(
            "note: {}",
            cosim_model::dynamics::default_gravity_note("--gravity")
        );
    }
    let drives = drive_along_reference(&model, &args)?;
    let lines = joint_lines(&model, &drives, motors.as_deref(), args.safety);
    let written = write_outputs(&args, &model, &drives, &lines)?;
    if args.json {
        println!("{}", written.summary);
        return Ok(());
    }
    print_summary(
        &args,
        &model,
        &drives.traj,
        &lines,
        motors.is_some(),
        &written,
    );
    Ok(())
}

/// Refuses a non-positive `--dt` or `--duration`, a negative `--pd-omega` and a
/// `--safety` below 1.
fn check(args: &TorquesArgs) -> anyhow::Result<()> {
    if !(args.dt > 0.0 && args.dt.is_finite() && args.duration > 0.0 && args.duration.is_finite()) {
        anyhow::bail!("--dt and --duration must be positive numbers");
    }
    if !(args.pd_omega >= 0.0 && args.pd_omega.is_finite()) {
        anyhow::bail!("--pd-omega must be a number >= 0 (0: open loop)");
    }
    if !(args.safety >= 1.0 && args.safety.is_finite()) {
        anyhow::bail!("--safety must be a number >= 1");
    }
    Ok(())
}

/// The arm driven along its reference: the RNEA torques, and the plant's runs open-loop
/// and with the tracking PD.
struct Drives {
    /// The reference.
    traj: Trajectory,
    /// The RNEA feed-forward torques along it.
    ff: Vec<f64>,
    /// The plant driven by `ff` alone.
    open: DriveRecord,
    /// The plant driven by `ff` plus the PD (`open` again without one).
    closed: DriveRecord,
}

/// Drives `model` in `--plant-engine` along the `--kind` reference, open-loop and (with
/// `--pd-omega` > 0) with the tracking PD, the RNEA and the plant under the same gravity.
fn drive_along_reference(model: &ArmModel, args: &TorquesArgs) -> anyhow::Result<Drives> {
    let traj = reference(model, args)?;
    let gravity = args.gravity();
    let id = InverseDynamics::new(
        model,
        RneaOptions {
            gravity,
            ..RneaOptions::default()
        },
    )?;
    let ff = torque_sizing::feedforward(&id, &traj)?;
    let mut arm = EnginePlant::new(
        args.plant_engine,
        model.clone(),
        cosim_plant::EngineOptions::default(),
    )?;
    arm.set_gravity(gravity).map_err(|s| {
        anyhow::anyhow!(
            "the {} plant refused gravity [{}] (plant status {}): give --gravity as three finite numbers",
            args.plant_engine,
            gravity.map(cosim_model::show).join(", "),
            s as u32
        )
    })?;
    let open = drive(&mut arm, &traj, &ff, None).context("open-loop drive")?;
    let closed = if args.pd_omega > 0.0 {
        let gains = PdGains::light(&id, traj.q_at(0), args.pd_omega)?;
        drive(&mut arm, &traj, &ff, Some(&gains)).context("drive with the tracking PD")?
    } else {
        open.clone()
    };
    Ok(Drives {
        traj,
        ff,
        open,
        closed,
    })
}

/// The summary's line per joint, with the smallest adequate motor of `motors` (if given)
/// at `safety`.
fn joint_lines(
    model: &ArmModel,
    drives: &Drives,
    motors: Option<&[Motor]>,
    safety: f64,
) -> Vec<JointLine> {
    let Drives {
        traj,
        ff,
        open,
        closed,
    } = drives;
    let n = traj.dof;
    let rnea = JointStats::of_run(ff, &traj.qd, n);
    let plant = JointStats::of_run(&closed.tau, &closed.qd, n);
    (0..n)
        .map(|j| {
            let need = rnea[j].max(&plant[j]);
            JointLine {
                joint: j + 1,
                name: model.joints[j].name.clone(),
                rnea: rnea[j],
                plant: plant[j],
                torque_limit_nm: model.joints[j].torque_limit,
                speed_limit_rad_s: model.joints[j].speed_limit,
                max_deviation_rad: closed.max_deviation[j],
                open_loop_deviation_rad: open.max_deviation[j],
                motor: motors.and_then(|m| torque_sizing::pick_motor(m, &need, safety).cloned()),
            }
        })
        .collect()
}

/// What [`write_outputs`] wrote.
struct Written {
    csv_path: PathBuf,
    png_path: PathBuf,
    summary_path: PathBuf,
    /// The contents of `summary.json`.
    summary: serde_json::Value,
}

/// Writes `torques.csv`, `torques.png` and `summary.json` into `--out` (created if
/// missing).
fn write_outputs(
    args: &TorquesArgs,
    model: &ArmModel,
    drives: &Drives,
    lines: &[JointLine],
) -> anyhow::Result<Written> {
    let Drives {
        traj,
        ff,
        open,
        closed,
    } = drives;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let csv_path = args.out.join("torques.csv");
    write_curves(&csv_path, traj, ff, closed)
        .with_context(|| format!("writing {}", csv_path.display()))?;
    let png_path = args.out.join("torques.png");
    plot(&png_path, model, traj, ff, closed)?;
    let summary = serde_json::json!({
        "model": model.name,
        "kind": format!("{:?}", args.kind).to_lowercase(),
        "dt": traj.dt,
        "steps": traj.steps(),
        "pd_omega": args.pd_omega,
        "gravity": args.gravity(),
        "safety": args.safety,
        "max_deviation_rad": closed.max_deviation.iter().copied().fold(0.0, f64::max),
        "open_loop_deviation_rad": open.max_deviation.iter().copied().fold(0.0, f64::max),
        "joints": lines,
        "files": { "csv": csv_path, "png": png_path },
    });
    let summary_path = args.out.join("summary.json");
    std::fs::write(
        &summary_path,
        serde_json::to_string_pretty(&summary)? + "\n",
    )
    .with_context(|| format!("writing {}", summary_path.display()))?;
    Ok(Written {
        csv_path,
        png_path,
        summary_path,
        summary,
    })
}

/// Prints the summary as a table (motors if a list was given) and the files written.
fn print_summary(
    args: &TorquesArgs,
    model: &ArmModel,
    traj: &Trajectory,
    lines: &[JointLine],
    motor_list: bool,
    written: &Written,
) {
    let gravity = args.gravity();
    println!(
        "{} along the {} reference ({} steps of {} ms); RNEA feed-forward{}; {}",
        model.name,
        format!("{:?}", args.kind).to_lowercase(),
        traj.steps(),
        traj.dt * 1e3,
        if args.pd_omega > 0.0 {
            format!(" + PD at {} rad/s", args.pd_omega)
        } else {
            " only (open loop)".into()
        },
        if gravity == [0.0; 3] {
            "no gravity".to_string()
        } else {
            format!(
                "gravity [{}] m/s²",
                gravity.map(cosim_model::show).join(", ")
            )
        }
    );
    println!(
        "{:>5} {:>10} {:>10} {:>10} {:>10} {:>11} {:>10} {:>11}  motor (x{})",
        "joint",
        "RNEA pk",
        "RNEA rms",
        "plant pk",
        "plant rms",
        "pk speed",
        "limit",
        "max dev",
        args.safety
    );
    println!(
        "{:>5} {:>10} {:>10} {:>10} {:>10} {:>11} {:>10} {:>11}",
        "", "N m", "N m", "N m", "N m", "rad/s", "N m", "mrad"
    );
    for l in lines {
        let motor = match (motor_list, &l.motor) {
            (false, _) => "-".to_string(),
            (true, Some(m)) => m.name.clone(),
            (true, None) => "none adequate".to_string(),
        };
        println!(
            "{:>5} {:>10.4} {:>10.4} {:>10.4} {:>10.4} {:>11.4} {:>10.1} {:>11.4}  {motor}",
            l.joint,
            l.rnea.peak_torque,
            l.rnea.rms_torque,
            l.plant.peak_torque,
            l.plant.rms_torque,
            l.plant.peak_speed,
            l.torque_limit_nm,
            l.max_deviation_rad * 1e3
        );
    }
    let summary = &written.summary;
    println!(
        "plant off the reference: max {:.3} mrad with the PD, {:.3} mrad open-loop",
        summary["max_deviation_rad"].as_f64().unwrap_or(f64::NAN) * 1e3,
        summary["open_loop_deviation_rad"]
            .as_f64()
            .unwrap_or(f64::NAN)
            * 1e3
    );
    println!(
        "wrote {}, {}, {}",
        written.csv_path.display(),
        written.png_path.display(),
        written.summary_path.display()
    );
}

/// Columns: t, q_ref1..n, q1..n (plant), qd1..n (plant), tau_rnea1..n, tau_plant1..n.
fn write_curves(
    path: &Path,
    traj: &Trajectory,
    ff: &[f64],
    rec: &DriveRecord,
) -> anyhow::Result<()> {
    let n = traj.dof;
    let mut w = csv::Writer::from_path(path)?;
    let mut header = vec!["t".to_string()];
    for prefix in ["q_ref", "q", "qd", "tau_rnea", "tau_plant"] {
        header.extend((1..=n).map(|i| format!("{prefix}{i}")));
    }
    w.write_record(&header)?;
    for k in 0..=traj.steps() {
        let r = k * n..(k + 1) * n;
        let mut row = vec![format!("{}", k as f64 * traj.dt)];
        for v in traj
            .q_at(k)
            .iter()
            .chain(&rec.q[r.clone()])
            .chain(&rec.qd[r.clone()])
            .chain(&ff[r.clone()])
            .chain(&rec.tau[r])
        {
            row.push(v.to_string());
        }
        w.write_record(&row)?;
    }
    w.flush()?;
    Ok(())
}

// -- the figure ----------------------------------------------------------------------

/// The figure `torques.png`: a panel per joint, the RNEA torque and the plant's closed-loop
/// torque against time. Drawn by `cosim-figures` with its embedded font.
fn plot(
    path: &Path,
    model: &ArmModel,
    traj: &Trajectory,
    ff: &[f64],
    rec: &DriveRecord,
) -> anyhow::Result<()> {
    use cosim_figures::plotters::prelude::{IntoFont, RGBColor, BLUE, RED};
    use cosim_figures::{draw_line_chart, save_png, FigureError, LineChart, Series, Style};

    let n = traj.dof;
    let cols = if n > 1 { 2 } else { 1 };
    let rows = n.div_ceil(cols);
    let style = Style {
        caption: 18,
        tick: 14,
        label: 14,
        margin: 10,
        x_label_area: 35,
        y_label_area: 60,
        ..Style::default()
    };
    let size = (1200, 300 * rows as u32 + 40);
    let t_end = traj.steps() as f64 * traj.dt;
    let title = format!("{}: joint torques along the reference", model.name);
    save_png(path, size, |root| {
        let root = root
            .titled(&title, (cosim_figures::FAMILY, 24).into_font())
            .map_err(FigureError::draw)?;
        for (j, area) in root.split_evenly((rows, cols)).iter().enumerate().take(n) {
            let series = |src: &[f64]| -> Vec<(f64, f64)> {
                (0..=traj.steps())
                    .map(|k| (k as f64 * traj.dt, src[k * n + j]))
                    .collect()
            };
            let colour = |c: &RGBColor| RGBColor(c.0, c.1, c.2);
            let chart = LineChart {
                caption: format!("joint {} ({})", j + 1, model.joints[j].name),
                x_desc: "t (s)".into(),
                y_desc: "torque (N m)".into(),
                series: vec![
                    Series::new("RNEA", series(ff))
                        .colour(colour(&BLUE))
                        .width(2),
                    Series::new("plant", series(&rec.tau)).colour(colour(&RED)),
                ],
                x_range: Some((0.0, t_end)),
                y_range: None,
            };
            draw_line_chart(area, &chart, &style)?;
        }
        Ok(())
    })
    .with_context(|| format!("drawing {}", path.display()))
}
