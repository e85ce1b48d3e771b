//! cosim-report: the report of a run, and the comparison of the swarms. It reads the
//! coordinator's result types ([`cosim_optimizer::coordinator::RunResult`]), never its
//! internals.
//!
//! The report of a run is what `cosim run` writes beside `result.json`, and what `cosim
//! report DIR` rebuilds from the files.
//!
//! - `front.csv`, `evaluations.csv` ([`files`]): the front and every evaluation as tables;
//! - points A, B, C ([`points`]: best tracking, the knee, least effort), each replayed with
//!   the study's own plant and controller code ([`replay`], checked bit for bit against
//!   the study's objectives) and saved as `traces_A.csv` etc. ([`traces`]);
//! - the analogues of the paper's Tables 10, 6 and 7-9 ([`tables`]) and of Figs. 9-12 plus
//!   a convergence curve ([`figures`], PNG);
//! - with plant variants (`[study.robust]`), A, B and C over the variants tuned on and a
//!   held-out set ([`robust`]);
//! - `report.md` ([`markdown`]), which ties them together.
//!
//! [`write_run_report`] does all of it after a run; [`rebuild`] redraws the figures and
//! `report.md` from `result.json` and the trace files (replaying a point whose trace file
//! is missing). Both draw from the same numbers (the trace files hold every `f64` exactly),
//! so the rebuilt files are byte-identical to the first ones.

pub mod compare;
pub mod figures;
pub mod files;
pub mod markdown;
pub mod points;
pub mod replay;
pub mod robust;
pub mod tables;
pub mod traces;

use anyhow::{bail, Context};
use cosim_optimizer::coordinator::{study_arm, RunResult};
use points::{select, select_with, Chosen, PointB};
use std::path::{Path, PathBuf};
use traces::Trace;

/// `traces_A.csv` etc.: the trace file of point `c`.
pub fn trace_file(c: &Chosen) -> String {
    format!("traces_{}.csv", c.role.letter())
}

/// Whether the run's points can be replayed here: the study ran a built-in plant (not an
/// external `--plant-cmd` plant).
pub fn replayable(result: &RunResult) -> bool {
    result.config.ensemble.plant_cmd.is_none()
}

/// Whether one of `points` is an evaluation that diverged or failed (its objectives are
/// the penalty): it has no trajectory to trace, so the report has no traces.
fn any_diverged(points: &[Chosen]) -> bool {
    points.iter().any(|c| {
        c.point
            .objectives
            .0
            .contains(&cosim_controller::objectives::PENALTY)
    })
}

/// Writes the whole report of `result` into `dir` (beside its `result.json`); returns the
/// path of `report.md`.
pub fn write_run_report(result: &RunResult, dir: &Path) -> anyhow::Result<PathBuf> {
    std::fs::create_dir_all(dir).with_context(|| format!("could not create {}", dir.display()))?;
    let dof = study_arm(&result.config)?.dof();
    let points = select(result);
    files::write_front(result, &points, dof, &dir.join("front.csv"))?;
    files::write_evaluations(result, dof, &dir.join("evaluations.csv"))?;
    let traces = if replayable(result) && !any_diverged(&points) {
        let mut done: Vec<(Chosen, Trace)> = Vec::new();
        for c in &points {
            let trace = match done.iter().find(|(d, _)| d.point.params == c.point.params) {
                Some((_, t)) => t.clone(),
                None => replay::replay_point(&result.config, c.role.letter(), &c.point)?,
            };
            trace.write_csv(&dir.join(trace_file(c)))?;
            done.push((c.clone(), trace));
        }
        Some(done)
    } else {
        None
    };
    render(dir, result, dof, &points, traces.as_deref())
}

/// Rebuilds the figures and `report.md` of the run in `dir` from its `result.json` and
/// trace files; returns the path of `report.md`.
pub fn rebuild(dir: &Path) -> anyhow::Result<PathBuf> {
    rebuild_with(dir, PointB::Middle)
}

/// [`rebuild`] with point B chosen by `b`; a point whose trace file is missing, or belongs
/// to another point (B of the other choice), is replayed and its file rewritten.
pub fn rebuild_with(dir: &Path, b: PointB) -> anyhow::Result<PathBuf> {
    let path = dir.join("result.json");
    let text = cosim_model::files::read_text(
        &path,
        cosim_model::files::MAX_RESULT_BYTES,
        "a result.json",
        "give the output directory of a `cosim run`",
    )
    .with_context(|| {
        format!(
            "could not read {}: is {} the output directory of a `cosim run`?",
            path.display(),
            dir.display()
        )
    })?;
    let result = RunResult::from_json(&text).with_context(|| path.display().to_string())?;
    result
        .config
        .validate()
        .with_context(|| format!("{}: its config", path.display()))?;
    let dof = study_arm(&result.config)?.dof();
    let points = select_with(&result, b);
    let traces = if replayable(&result) && !any_diverged(&points) {
        let mut v = Vec::new();
        for c in &points {
            let file = dir.join(trace_file(c));
            // With plant variants a trace is the nominal plant's, which the point's
            // (aggregated) objectives do not check: the point is replayed.
            let kept = if file.exists() && !result.config.study.robust.is_on() {
                Some(Trace::read_csv(&file, dof)?).filter(|t| trace_matches(t, &result, c))
            } else {
                None
            };
            let trace = if let Some(t) = kept {
                t
            } else {
                eprintln!(
                    "{} is missing or holds another point: replaying point {}",
                    file.display(),
                    c.role.letter()
                );
                let t = replay::replay_point(&result.config, c.role.letter(), &c.point)?;
                t.write_csv(&file)?;
                t
            };
            v.push((c.clone(), trace));
        }
        Some(v)
    } else {
        None
    };
    render(dir, &result, dof, &points, traces.as_deref())
}

/// Whether trace `t` is point `c`'s: its recomputed sums equal the recorded ones bit for
/// bit.
fn trace_matches(t: &Trace, result: &RunResult, c: &Chosen) -> bool {
    let again = t.objectives(result.config.study.dt);
    Trace::RECOMPUTED
        .iter()
        .all(|&o| again[o].to_bits() == c.point.objectives[o].to_bits())
}

/// Checks the traces against the recorded objectives, draws the figures and writes
/// `report.md`.
fn render(
    dir: &Path,
    result: &RunResult,
    dof: usize,
    points: &[Chosen; 3],
    traces: Option<&[(Chosen, Trace)]>,
) -> anyhow::Result<PathBuf> {
    let robust = result.config.study.robust.is_on();
    if let Some(traces) = traces.filter(|_| !robust) {
        for (c, t) in traces {
            if !trace_matches(t, result, c) {
                let again = t.objectives(result.config.study.dt);
                bail!(
                    "{}: the objectives recomputed from it ({:?}) differ from point {}'s in result.json ({:?}); the files do not belong together (replay by deleting the trace file)",
                    trace_file(c),
                    again.0,
                    c.role.letter(),
                    c.point.objectives.0
                );
            }
        }
    }
    figures::front(&dir.join(figures::FRONT), result, points)?;
    if let Some(t) = traces {
        figures::joint_panels(
            &dir.join(figures::ERROR),
            "Tracking error per joint (Fig. 10)",
            "q_ref - q (mrad)",
            t,
            |t| &t.e,
            1000.0,
        )?;
        figures::joint_panels(
            &dir.join(figures::TORQUE),
            "Joint torque per joint (Fig. 11)",
            "torque (N m)",
            t,
            |t| &t.tau,
            1.0,
        )?;
        figures::deviation(
            &dir.join(figures::DEVIATION),
            t,
            result.config.study.constraints.max_tool_deviation_mm,
        )?;
    }
    figures::convergence(&dir.join(figures::CONVERGENCE), result)?;
    let mut md = markdown::render(result, dof, points, traces)?;
    if robust && traces.is_some() {
        let assessed = robust::assess(&result.config, points)?;
        robust::figure(
            &dir.join(robust::FIGURE),
            &assessed,
            result.config.study.constraints.max_tool_deviation_mm,
        )?;
        let section = robust::section(&result.config, &assessed);
        let at = md.find("\n## What the swarm did").unwrap_or(md.len());
        md.insert_str(at, &section);
    }
    let path = dir.join("report.md");
    std::fs::write(&path, md).with_context(|| format!("could not write {}", path.display()))?;
    Ok(path)
}
