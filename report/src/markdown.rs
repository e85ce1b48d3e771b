//! `report.md`: the run, A/B/C, the tables, the figures and the files, readable on its own.

use super::figures;
use super::points::Chosen;
use super::tables::{self, num};
use super::traces::{Trace, JOINT_COLUMNS, TOOL_COLUMNS};
use cosim_controller::objectives::Objective;
use cosim_model::show;
use cosim_optimizer::coordinator::{
    quintic_amplitudes, ControllerChoice, EnsembleConfig, ReferenceKind, RunResult, StudyConfig,
};
use cosim_swarm::problem::EvalStatus;
use std::fmt::Write as _;

fn serde_name<T: serde::Serialize>(v: &T) -> String {
    match serde_json::to_value(v) {
        Ok(serde_json::Value::String(s)) => s,
        Ok(other) => other.to_string(),
        Err(_) => "?".into(),
    }
}

/// The mechanism counts of the run, one row each, and the readings it took.
fn mechanisms(result: &RunResult) -> String {
    let m = &result.mechanisms;
    let range = |r: Option<[f64; 2]>| match r {
        Some([lo, hi]) => format!("{}-{}", num(lo), num(hi)),
        None => "none".into(),
    };
    let sw = &result.config.swarm;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Readings: `{}` (`--readings`; docs/paper.md, reading 15, says what each reads).\n",
        sw.readings.name()
    );
    s += "| mechanism | what it did |\n|---|---|\n";
    let first = m
        .first_dead_zone_iteration
        .map_or(String::new(), |i| format!(", first at iteration {i}"));
    let rows = [
        (
            "dead zone (Eq. 15-23)",
            format!(
                "{} particles re-initialised in {} iterations{first}; the swarm did not evolve normally (H1 and H2 not both met) in {} iterations; radius {}",
                m.dead_zone_resets,
                m.dead_zone_iterations,
                m.abnormal_iterations,
                range(m.dead_zone_radius)
            ),
        ),
        (
            "dynamic population (Eq. 24)",
            format!(
                "{} converged and {} jumping-out classifications; the population changed in {} iterations, within {}-{}",
                m.ese_converged, m.ese_jumping_out, m.population_changes, m.population[0], m.population[1]
            ),
        ),
        ("inertia w (Eq. 25 for DP-DZIA-PSO)", range(m.inertia)),
        ("learning factor c1 (Eq. 26 for DP-DZIA-PSO)", range(m.c1)),
        ("learning factor c2", range(m.c2)),
        (
            "archive-guided mutation (not in the paper)",
            format!("{} particles moved", m.archive_mutations),
        ),
    ];
    for (what, did) in rows {
        let _ = writeln!(s, "| {what} | {did} |");
    }
    s
}

/// The "reference" row of what was run.
fn reference_text(s: &StudyConfig) -> String {
    match s.reference.kind {
        ReferenceKind::Quintic if s.reference.amplitude.is_empty() => {
            let derived = s
                .arm_model()
                .map(|arm| format!("{:?}", quintic_amplitudes(&s.reference, &arm)))
                .unwrap_or_else(|_| "?".into());
            format!(
                "quintic (minimum-jerk) move per joint by {derived} rad (derived from the joint ranges) over {} s, then hold",
                s.reference.move_time
            )
        }
        ReferenceKind::Quintic => format!(
            "quintic (minimum-jerk) move per joint by {:?} rad over {} s, then hold",
            s.reference.amplitude, s.reference.move_time
        ),
        ReferenceKind::Cartesian => format!(
            "the built-in Cartesian path of the tool at {} mm/s, through IK",
            s.reference.speed_mm_s
        ),
        ReferenceKind::Ramp => format!(
            "the joint-space ramp to cruise at {} mm/s",
            s.reference.speed_mm_s
        ),
    }
}

/// The "controller" row of what was run: the controller and, for the fuzzy PID, what of
/// it was tuned.
fn controller_text(s: &StudyConfig) -> String {
    match s.controller {
        ControllerChoice::Pid => "PID per joint (`kp, ki, kd` per joint tuned)".to_string(),
        ControllerChoice::FuzzyPid => {
            let g = s.fuzzy.groups;
            let placement = match s.fuzzy.vertices {
                cosim_controller::Vertices::Sorted => "membership placement",
                cosim_controller::Vertices::Free => "membership placement (free vertices)",
            };
            let free: Vec<&str> = [
                (g.scales, "scale factors"),
                (g.weights, "rule weights"),
                (g.placement, placement),
                (g.consequents, "rule consequents"),
                (g.base_gains, "base gains"),
            ]
            .iter()
            .filter(|(on, _)| *on)
            .map(|(_, n)| *n)
            .collect();
            format!(
                "fuzzy PID per joint, tuning {} ({} scale factors)",
                free.join(", "),
                if s.fuzzy.shared_scales {
                    "shared"
                } else {
                    "per-joint"
                }
            )
        }
    }
}

/// The "evaluations" row: how many, and how many diverged or failed.
fn evaluations_text(result: &RunResult) -> String {
    let diverged = result
        .evaluations
        .iter()
        .filter(|e| e.status == EvalStatus::Diverged)
        .count();
    let failed = result
        .evaluations
        .iter()
        .filter(|e| e.status == EvalStatus::Failed)
        .count();
    if failed > 0 {
        format!(
            "{} ({diverged} diverged, {failed} failed: their simulation kept failing, see `reason` in result.json)",
            result.evaluations.len()
        )
    } else {
        format!("{} ({diverged} diverged)", result.evaluations.len())
    }
}

/// The "episode" row: its length, step and plant.
fn episode_text(s: &StudyConfig) -> String {
    format!(
        "{} s at dt = {} s ({} steps), {}, {} substep(s) per step{}",
        s.duration,
        s.dt,
        s.steps(),
        // An engine's study reads as it always did.
        match &s.fmu {
            Some(_) => format!("plant {}", s.plant_label()),
            None => format!("plant engine {}", s.plant_engine),
        },
        s.substeps,
        // Said only when there is one, so that a study without reads as before.
        match s.gravity() {
            g if g == [0.0; 3] => String::new(),
            g => format!(
                ", gravity [{}] m/s² in the base frame",
                g.map(cosim_model::show).join(", ")
            ),
        }
    )
}

/// The "ensemble" row: transport, workers and lanes, and an external plant.
fn ensemble_text(e: &EnsembleConfig) -> String {
    format!(
        "{} transport, {} worker(s) x {} lane(s){}",
        e.transport.name(),
        e.workers,
        e.lanes,
        e.plant_cmd
            .as_ref()
            .map_or(String::new(), |p| format!(", plant `{p}`"))
    )
}

/// The table of what was run, one row per key.
fn what_was_run(result: &RunResult, dof: usize, n_params: usize) -> String {
    let c = &result.config;
    let s = &c.study;
    let objectives: Vec<&str> = s.objectives().iter().map(|o| o.name()).collect();
    let mut out = String::new();
    let rows = [
        ("arm", format!("`{}` ({dof} joints)", s.arm_label())),
        ("reference", reference_text(s)),
        ("controller", controller_text(s)),
        ("parameters", n_params.to_string()),
        ("objectives minimised", objectives.join(", ")),
        ("algorithm", c.swarm.algorithm.name().to_string()),
        ("population", c.swarm.population.to_string()),
        (
            "iterations",
            c.swarm
                .iterations
                .map_or("(until max_evals)".into(), |i| i.to_string()),
        ),
        ("evaluations", evaluations_text(result)),
        ("seed", c.seed.to_string()),
        ("episode", episode_text(s)),
        ("ensemble", ensemble_text(&c.ensemble)),
        (
            "wall time",
            format!(
                "{:.2} s ({:.1} evaluations/s)",
                result.run.seconds, result.run.evals_per_second
            ),
        ),
        ("termination", serde_name(&result.run.termination)),
        ("cosim", result.run.version.clone()),
    ];
    out += "| | |\n|---|---|\n";
    for (k, v) in rows {
        let _ = writeln!(out, "| {k} | {v} |");
    }
    out
}

/// The whole `report.md`.
pub fn render(
    result: &RunResult,
    dof: usize,
    points: &[Chosen; 3],
    traces: Option<&[(Chosen, Trace)]>,
) -> anyhow::Result<String> {
    let n_params = result.best.params.len();
    let replayed = traces.is_some();
    let mut s = String::from("# Study report\n\n");
    s += "Written by `cosim run` beside `result.json`; `cosim report DIR` rebuilds this file and the figures from the files in DIR.\n\n";
    s += "## What was run\n\n";
    s += &what_was_run(result, dof, n_params);
    s += "\nThe full effective config is `result.json`'s `config`.\n";
    s += &constraints_section(result);
    s += &points_section(result, points, replayed);
    s += &tables_section(result, dof, points, replayed)?;
    s += "\n## What the swarm did\n\n";
    s += &mechanisms(result);
    s += &figures_section(result, replayed);
    s += &files_section(result, dof, replayed);
    s += NOT_THE_PAPER;
    Ok(s)
}

/// "Points A, B, C": what each point is, and whether they were replayed.
fn points_section(result: &RunResult, points: &[Chosen; 3], replayed: bool) -> String {
    let objectives = result.config.study.objectives();
    let b = if points[1].meaning == "knee" {
        "- **B**, the knee: the run's reported `best`, the archive member with the least sum of the two objectives normalised by the front's range (the swarm's own choice; chosen by `cosim report --point-b knee`, the default is the paper's \"middle\")"
    } else {
        "- **B**, the middle: the front point nearest to the midpoint of A and C, in the two objectives normalised by the front's range (the paper's \"middle\"; `cosim report --point-b knee` makes B the swarm's knee, `result.json`'s `best`)"
    };
    let (first, last) = super::points::ends(objectives);
    let mut s = String::from("\n## Points A, B, C\n\n");
    if objectives.len() == 2 {
        let _ = writeln!(
            s,
            "From the final front ({} points):\n\n- **A**, {}: the front point with the least {} (ties: least {});\n{b};\n- **C**, {}: the front point with the least {} (ties: least {}).\n\nA front of one or two points gives one point more than one role.",
            result.front.len(),
            first.least(),
            first.label(),
            last.label(),
            last.least(),
            last.label(),
            first.label()
        );
    } else {
        let _ = writeln!(
            s,
            "The study minimised one objective ({}), so its front is the best point alone and A = B = C = the best. The other objectives are still measured and tabulated.",
            first.label()
        );
    }
    if replayed {
        let _ = writeln!(
            s,
            "\nEach point was replayed in-process with the study's own plant ({}), controller code, reference and episode, recording every control step; the replay's objectives equal the study's bit for bit (checked when the report is written).",
            match &result.config.study.fmu {
                Some(_) => result.config.study.plant_label(),
                None => result.config.study.plant_engine.to_string(),
            }
        );
    } else if result.config.ensemble.plant_cmd.is_some() {
        s += "\nThe study ran an external plant (`--plant-cmd`), which the report cannot replay in-process: there are no traces and no Figs. 10-12, and the tables come from `result.json` alone.\n";
    } else {
        s += "\nA point above is an evaluation that diverged or failed (its objectives are the penalty, 1e12): it has no trajectory, so there are no traces and no Figs. 10-12, and the tables come from `result.json` alone. Every evaluation of the study may have diverged: look at `evaluations.csv`'s `status`.\n";
    }
    s
}

/// Tables 10, 6 and 7-9.
fn tables_section(
    result: &RunResult,
    dof: usize,
    points: &[Chosen; 3],
    replayed: bool,
) -> anyhow::Result<String> {
    let mut s = String::from("\n## Table 10: what A, B, C measure\n\n");
    s += &tables::table10(points, &result.config.study.constraints);
    if replayed {
        s += "\nThe replay of each point reproduces every value above bit for bit, and its sums (`itae`, `effort`, `error_norm`, `torque_norm`) are recomputed from its traces file (`traces_A.csv` etc.) and found equal bit for bit.\n";
    }
    s += "\n## Table 6: what was tuned\n\n";
    s += &tables::table6(&result.config, dof, points)?;
    s += "\n## Tables 7-9: rule tables\n\n";
    s += &tables::tables7_9(&result.config, dof, points)?;
    Ok(s)
}

/// "Figures": what each figure shows, and the figures.
fn figures_section(result: &RunResult, replayed: bool) -> String {
    let objectives = result.config.study.objectives();
    let (first, _) = super::points::ends(objectives);
    let [x, y] = figures::plane(objectives);
    let mut s = String::from("\n## Figures\n\n");
    let (curve, y_desc) = figures::convergence_curve(result);
    let last = curve.last().map_or("none".into(), |p| num(p.1));
    let _ = writeln!(s, "Fig. 9 analogue: on the left every finite evaluation (grey; with constraints, those that miss them orange: they may lie below the front, because a controller that gives up tracking spends less), the final front (dark) and A, B, C in the {}-{} plane, the axes spanning the front and the better 90 % of the evaluations on each axis; on the right the same close up, the axes spanning the front and A, B, C.\n\n![front]({})\n", x.label(), y.label(), figures::FRONT);
    if replayed {
        let _ = writeln!(s, "Fig. 10 analogue: tracking error `q_ref - q` per joint (mrad).\n\n![tracking error]({})\n", figures::ERROR);
        let _ = writeln!(s, "Fig. 11 analogue: joint torque per joint (N·m), as the controller sent it (clamped to the joint's limit).\n\n![torque]({})\n", figures::TORQUE);
        let _ = writeln!(s, "Fig. 12 analogue: Cartesian deviation of the tool, the distance between the tool position of the joint angles and that of the reference angles, by forward kinematics (mm).\n\n![Cartesian deviation]({})\n", figures::DEVIATION);
    }
    let how = if objectives.len() == 2 {
        "the hypervolume of the non-dominated set of all feasible evaluations so far, in objectives normalised by the final front's range, reference point (1.1, 1.1) (the archive may hold fewer points than that set, never better ones)".to_string()
    } else {
        format!("the least {} so far", first.label())
    };
    let _ = writeln!(s, "Convergence: {how}, after each iteration, against evaluations ({y_desc}; final value {last}).\n\n![convergence]({})\n", figures::CONVERGENCE);
    s
}

/// "Files": every file beside `report.md` and its columns.
fn files_section(result: &RunResult, dof: usize, replayed: bool) -> String {
    let mut s = String::from("## Files\n\n");
    s += "All CSV files have one header line; floats are written with the shortest text that reads back to the same 64-bit value (`pandas.read_csv(path)` loads them; use `float_precision=\"round_trip\"` to keep every bit).\n\n";
    let objs = Objective::NAMES.join("`, `");
    let _ = writeln!(
        s,
        "- `result.json`: the config, `best`, `front`, every evaluation, timing."
    );
    let _ = writeln!(s, "- `front.csv`: one row per front point: `index` (its place in `result.json`'s `front`), `role` (the letters A/B/C it is, space-separated, or empty), the measures `{objs}`, `violation` (0: it meets the study's constraints), then its parameters, one column each, named as below.");
    let _ = writeln!(s, "- `evaluations.csv`: one row per evaluation, in order: `evaluation` (from 0), `iteration` (0 = the initial population), `particle`, `status` (`ok`, `diverged` or `failed`; a diverged or failed evaluation's measures are the penalty {:e}), the measures, `violation`, the parameters.", cosim_controller::objectives::PENALTY);
    let names = tables::param_names(&result.config, dof);
    let shown: Vec<String> = names.iter().take(12).map(|n| format!("`{n}`")).collect();
    let _ = writeln!(
        s,
        "- Parameter columns ({} of them): {}{}. Joints in parameter names count from 0 (as `cosim fuzzy export`); joints in trace columns and figures count from 1 (as the paper's J1-J6).",
        names.len(),
        shown.join(", "),
        if names.len() > shown.len() { ", ..." } else { "" }
    );
    if replayed {
        let _ = writeln!(
            s,
            "- `traces_A.csv`, `traces_B.csv`, `traces_C.csv`: one row per control step k = 0..{}: `t` = k dt (s); per joint j = 1..{dof} the columns `{}` with suffix `_j`: reference angle (rad), angle (rad), angular velocity (rad/s), error `q_ref - q` (rad), torque held over [t, t + dt) (N·m); then `{}`: tool position of the reference angles and of the angles by forward kinematics (mm, base frame) and their distance (mm). These are exactly the samples the objectives sum: ITAE = sum over rows and joints of `t * |e| * dt`, effort = sum of `|tau| * dt`, `error_norm` = sqrt(sum of `e^2`), `torque_norm` = sqrt(sum of `tau^2`); the state after the last torque is not a row (it enters only the tool-deviation and joint-error measures, which are taken at every sample up to the episode's end).",
            result.config.study.steps().saturating_sub(1),
            JOINT_COLUMNS.join("`, `"),
            TOOL_COLUMNS.join("`, `")
        );
    }
    let mut pngs = vec![figures::FRONT];
    if replayed {
        pngs.extend([figures::ERROR, figures::TORQUE, figures::DEVIATION]);
    }
    pngs.push(figures::CONVERGENCE);
    let _ = writeln!(s, "- `{}`: the figures above.", pngs.join("`, `"));
    s
}

/// The study's constraints and what came of them: the limits, how many evaluations met
/// them, and (a run without a feasible one) that no feasible controller was found.
fn constraints_section(result: &RunResult) -> String {
    let c = &result.config.study.constraints;
    if c.is_empty() {
        return "\nThe study sets no constraints (`[study.constraints]`): every controller counts, those that give up tracking too.\n".into();
    }
    let mut s = String::from(
        "\n## Constraints\n\nA controller counts only if it meets, over the whole episode:\n\n",
    );
    if let Some(v) = c.max_tool_deviation_mm {
        let _ = writeln!(s, "- `max_tool_deviation_mm` = {}: the tool point stays within {} mm of the reference path's;", show(v), show(v));
    }
    if let Some(v) = &c.max_joint_error_rad {
        let text = match v {
            cosim_optimizer::coordinator::JointLimits::All(v) => show(*v),
            cosim_optimizer::coordinator::JointLimits::PerJoint(v) => {
                format!(
                    "[{}]",
                    v.iter().map(|x| show(*x)).collect::<Vec<_>>().join(", ")
                )
            }
        };
        let _ = writeln!(s, "- `max_joint_error_rad` = {text}: no joint strays further from its reference angle (rad);");
    }
    if let Some(v) = c.max_torque_fraction {
        let _ = writeln!(
            s,
            "- `max_torque_fraction` = {}: no torque exceeds this fraction of its joint's limit;",
            show(v)
        );
    }
    if let Some(v) = c.max_torque_chatter {
        let _ = writeln!(s, "- `max_torque_chatter` = {} /s: the torque's total variation per second, in torque limits, averaged over joints.", show(v));
    }
    let n = result.evaluations.len();
    let feasible = result
        .evaluations
        .iter()
        .filter(|e| e.violation <= 0.0)
        .count();
    if result.feasible {
        let _ = writeln!(s, "\n{feasible} of the {n} evaluations met them. The swarm compares controllers by Deb's rules (a feasible one beats an infeasible one; two infeasible ones compare by violation), so the front and A, B, C hold feasible controllers only.");
    } else {
        let least = result
            .front
            .iter()
            .map(|p| p.violation)
            .fold(f64::INFINITY, f64::min);
        let _ = writeln!(s, "\n**No feasible controller**: none of the {n} evaluations met them. The front and A, B, C below are the least-violating controllers found (least violation {}), not controllers to use; loosen the constraints, widen the bounds or give the swarm more evaluations.", num(least));
    }
    s
}

/// "What these numbers are not": the report's numbers against the paper's.
const NOT_THE_PAPER: &str = "\n## What these numbers are not\n\nThey are not the paper's numbers. The paper never defines its objectives; cosim reads objective 1 as the ITAE of the joint error summed over joints and objective 2 as the integral of |torque| summed over joints (docs/paper.md, reading 11). Its magnitudes (objective 1 about 32-41, objective 2 about 14 600-15 400, the norms about 4.1-4.3 and 134-138) come from a CAD model whose masses are not given, so cosim's arm, and with it every torque, effort and error here, differs in scale. Compare shapes and orderings (A tracks best, C spends least), not magnitudes.\n";
