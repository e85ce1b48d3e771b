//! `front.csv` and `evaluations.csv`: `result.json`'s front and evaluations as tables, one
//! row per point, every measure (objectives and constrained quantities), the constraint
//! violation (0: feasible) and every parameter (named) in its own column.

use super::points::Chosen;
use super::tables::param_names;
use anyhow::Context;
use cosim_controller::objectives::Objective;
use cosim_optimizer::coordinator::RunResult;
use cosim_swarm::problem::EvalStatus;
use std::path::Path;

/// The status as `result.json` spells it (`ok`, `diverged`, `failed`).
pub fn status_name(s: EvalStatus) -> &'static str {
    match s {
        EvalStatus::Ok => "ok",
        EvalStatus::Diverged => "diverged",
        EvalStatus::Failed => "failed",
    }
}

fn writer(path: &Path) -> anyhow::Result<csv::Writer<std::fs::File>> {
    csv::Writer::from_path(path).with_context(|| format!("could not write {}", path.display()))
}

/// Writes `front.csv`: `index`, `role` (the letters of A/B/C it is, space-separated, or
/// empty), the measures, `violation`, the parameters.
pub fn write_front(
    result: &RunResult,
    points: &[Chosen; 3],
    dof: usize,
    path: &Path,
) -> anyhow::Result<()> {
    let mut w = writer(path)?;
    let mut header = vec!["index".to_string(), "role".to_string()];
    header.extend(Objective::NAMES.iter().map(|n| n.to_string()));
    header.push("violation".into());
    header.extend(param_names(&result.config, dof));
    w.write_record(&header)?;
    for (i, p) in result.front.iter().enumerate() {
        let roles: Vec<&str> = points
            .iter()
            .filter(|c| c.front_index == Some(i))
            .map(|c| c.role.letter())
            .collect();
        let mut row = vec![i.to_string(), roles.join(" ")];
        row.extend(Objective::ALL.iter().map(|&o| p.objectives[o].to_string()));
        row.push(p.violation.to_string());
        row.extend(p.params.iter().map(f64::to_string));
        w.write_record(&row)?;
    }
    w.flush()
        .with_context(|| format!("could not write {}", path.display()))?;
    Ok(())
}

/// Writes `evaluations.csv`: `evaluation` (order, from 0), `iteration`, `particle`,
/// `status`, the measures, `violation`, the parameters.
pub fn write_evaluations(result: &RunResult, dof: usize, path: &Path) -> anyhow::Result<()> {
    let mut w = writer(path)?;
    let mut header: Vec<String> = ["evaluation", "iteration", "particle", "status"]
        .map(String::from)
        .to_vec();
    header.extend(Objective::NAMES.iter().map(|n| n.to_string()));
    header.push("violation".into());
    header.extend(param_names(&result.config, dof));
    w.write_record(&header)?;
    for (n, e) in result.evaluations.iter().enumerate() {
        let mut row = vec![
            n.to_string(),
            e.iteration.to_string(),
            e.particle.to_string(),
            status_name(e.status).to_string(),
        ];
        row.extend(Objective::ALL.iter().map(|&o| e.objectives[o].to_string()));
        row.push(e.violation.to_string());
        row.extend(e.params.iter().map(f64::to_string));
        w.write_record(&row)?;
    }
    w.flush()
        .with_context(|| format!("could not write {}", path.display()))?;
    Ok(())
}
