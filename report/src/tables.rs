//! The paper's tables for points A, B, C, as markdown: Table 10 (every measure, the
//! constrained quantities among them, and what each point does),
//! Table 6 (what was tuned: scale factors, membership vertices, base gains; PID gains for
//! a PID study) and Tables 7-9 (the rule tables, as `cosim fuzzy export` prints them).

use super::points::Chosen;
use cosim_controller::objectives::Objective;
use cosim_controller::params::FuzzyPidDesign;
use cosim_optimizer::coordinator::{fuzzy_layout, Constraints, ControllerChoice, RunConfig};
use std::fmt::Write as _;

/// `x` with 6 significant digits: fixed-point between 1e-3 and 1e6, scientific otherwise.
pub fn num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() {
        return x.to_string();
    }
    if (1e-3..1e6).contains(&a) {
        let decimals = (5 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.5e}")
    }
}

/// The names of a study's parameters, in vector order: `kp[j], ki[j], kd[j]` per joint
/// (from 0) for a PID, the fuzzy-PID layout's entry names otherwise.
pub fn param_names(config: &RunConfig, dof: usize) -> Vec<String> {
    match config.study.controller {
        ControllerChoice::Pid => (0..dof)
            .flat_map(|j| ["kp", "ki", "kd"].map(|g| format!("{g}[{j}]")))
            .collect(),
        ControllerChoice::FuzzyPid => fuzzy_layout(config, dof)
            .entries()
            .into_iter()
            .map(|(name, _)| name)
            .collect(),
    }
}

fn role_cell(c: &Chosen) -> String {
    format!("**{}** ({})", c.role.letter(), c.meaning)
}

/// Table 10: every measure of A, B, C (the paper's objectives and the constrained
/// quantities), their constraint violation, and a sentence per point on what it does.
pub fn table10(points: &[Chosen; 3], constraints: &Constraints) -> String {
    let mut s = String::from("| point | ");
    s += &Objective::ALL
        .map(|o| format!("`{}`", o.name()))
        .join(" | ");
    s += " | violation | front index |\n|---|";
    s += &"---:|".repeat(Objective::ALL.len() + 2);
    s += "\n";
    for c in points {
        let values = Objective::ALL.map(|o| num(c.point.objectives[o]));
        let index = c
            .front_index
            .map_or("(not on the front)".into(), |i| i.to_string());
        let _ = writeln!(
            s,
            "| {} | {} | {} | {index} |",
            role_cell(c),
            values.join(" | "),
            num(c.point.violation)
        );
    }
    s += "\n";
    for c in points {
        let _ = writeln!(s, "- {}", what_it_does(c, constraints));
    }
    s += "\n";
    for o in Objective::ALL {
        let _ = writeln!(s, "- `{}`: {}", o.name(), o.doc().trim());
    }
    s += "- `violation`: the sum over the study's constraints of `max(0, (measured - limit) / limit)`; 0 meets them all.\n";
    s
}

/// One sentence on what point `c` does: how far its tool strays, how hard it pushes its
/// motors and how smooth its torque is, and whether it meets the study's constraints.
pub fn what_it_does(c: &Chosen, constraints: &Constraints) -> String {
    let o = &c.point.objectives;
    if !o.has(Objective::MaxToolDeviation) {
        return format!(
            "**{}** ({}): its result file predates the tool and torque measures.",
            c.role.letter(),
            c.meaning
        );
    }
    let mut s = format!(
        "**{}** ({}) keeps the tool within {} mm of the path (RMS {} mm), its largest joint error is {} mrad, its torque peaks at {} % of a joint's limit, and its torque chatter is {} /s",
        c.role.letter(),
        c.meaning,
        num(o[Objective::MaxToolDeviation]),
        num(o[Objective::RmsToolDeviation]),
        num(o[Objective::MaxJointError] * 1000.0),
        num(o[Objective::PeakTorqueFraction] * 100.0),
        num(o[Objective::TorqueChatter]),
    );
    if constraints.is_empty() {
        s += "; the study sets no constraints.";
        return s;
    }
    // Per-joint maxima are not in result.json; a per-joint limit is judged by the
    // recorded violation alone.
    let missed: Vec<String> = constraints
        .readings(o, &[])
        .iter()
        .filter(|r| r.key != "max_joint_error_rad" && r.excess > 0.0)
        .map(|r| format!("`{}` ({} against {})", r.key, num(r.measured), num(r.limit)))
        .collect();
    if c.point.is_feasible() {
        s += ": it meets every constraint of the study.";
    } else if missed.is_empty() {
        let _ = write!(
            s,
            ": it misses the study's constraints (violation {}).",
            num(c.point.violation)
        );
    } else {
        let _ = write!(
            s,
            ": it misses {} (violation {}).",
            missed.join(", "),
            num(c.point.violation)
        );
    }
    s
}

/// The decoded fuzzy PIDs of A, B, C (`None` for a PID study).
pub fn designs(
    config: &RunConfig,
    dof: usize,
    points: &[Chosen; 3],
) -> anyhow::Result<Option<Vec<FuzzyPidDesign>>> {
    if config.study.controller != ControllerChoice::FuzzyPid {
        return Ok(None);
    }
    let layout = fuzzy_layout(config, dof);
    let mut out = Vec::with_capacity(3);
    for c in points {
        let d = layout.decode_design(&c.point.params).map_err(|e| {
            anyhow::anyhow!(
                "point {}: its parameters are not a fuzzy PID of this study: {e}",
                c.role.letter()
            )
        })?;
        out.push(d);
    }
    Ok(Some(out))
}

/// Table 6: for a fuzzy PID its scale factors, membership vertices and base gains (each
/// marked tuned or fixed); for a PID the gains per joint.
pub fn table6(config: &RunConfig, dof: usize, points: &[Chosen; 3]) -> anyhow::Result<String> {
    let mut s = String::new();
    let Some(designs) = designs(config, dof, points)? else {
        s += "The study tuned a PID per joint: its gains (`kp` N·m/rad, `ki` N·m/(rad·s), `kd` N·m·s/rad).\n\n";
        s += "| point | joint | kp | ki | kd |\n|---|---:|---:|---:|---:|\n";
        for c in points {
            for (j, g) in c.point.params.chunks(3).enumerate() {
                let g: Vec<String> = g.iter().map(|&v| num(v)).collect();
                let _ = writeln!(s, "| {} | {} | {} |", role_cell(c), j + 1, g.join(" | "));
            }
        }
        return Ok(s);
    };
    let layout = fuzzy_layout(config, dof);
    let g = layout.groups;
    let tuned = |on: bool| if on { "tuned" } else { "fixed, not tuned" };
    let _ = writeln!(
        s,
        "Scale factors ({}{}): `E = ke e`, `EC = kec ec`, `Kp = Kp0 + kup dKp`, `Ki = Ki0 + kui dKi`, `Kd = Kd0 + kud dKd`.\n",
        tuned(g.scales),
        if layout.shared_scales { ", one set for every joint" } else { ", one set per joint" }
    );
    s += "| point | joint | ke | kec | kup | kui | kud |\n|---|---:|---:|---:|---:|---:|---:|\n";
    for (c, d) in points.iter().zip(&designs) {
        let sets = if layout.shared_scales { 1 } else { dof };
        for (j, sc) in d.scales.iter().take(sets).enumerate() {
            let joint = if layout.shared_scales {
                "all".to_string()
            } else {
                (j + 1).to_string()
            };
            let v = [sc.ke, sc.kec, sc.kup, sc.kui, sc.kud].map(num);
            let _ = writeln!(s, "| {} | {joint} | {} |", role_cell(c), v.join(" | "));
        }
    }
    let _ = writeln!(
        s,
        "\nMembership functions ({}): per variable its domain `D` (universe [-D, D]) and the vertices X1, X2, X3 of PS, PM, PB (NS, NM, NB mirror them, Z is at 0; unsorted only with `vertices = \"free\"`).\n",
        tuned(g.placement)
    );
    s += "| point | variable | D | X1 | X2 | X3 |\n|---|---|---:|---:|---:|---:|\n";
    for (c, d) in points.iter().zip(&designs) {
        let names = ["e", "ec", "dKp", "dKi", "dKd"];
        for (name, p) in names.iter().zip(d.fis.inputs.iter().chain(&d.fis.outputs)) {
            let v = [p.domain, p.x[0], p.x[1], p.x[2]].map(num);
            let _ = writeln!(s, "| {} | {name} | {} |", role_cell(c), v.join(" | "));
        }
    }
    let _ = writeln!(s, "\nBase gains ({}).\n", tuned(g.base_gains));
    s += "| point | joint | Kp0 | Ki0 | Kd0 |\n|---|---:|---:|---:|---:|\n";
    for (c, d) in points.iter().zip(&designs) {
        for (j, b) in d.base.iter().enumerate() {
            let v = [b.kp, b.ki, b.kd].map(num);
            let _ = writeln!(s, "| {} | {} | {} |", role_cell(c), j + 1, v.join(" | "));
        }
    }
    let _ = writeln!(
        s,
        "\nRule weights: {}; rule consequents: {} (both in Tables 7-9 below).",
        tuned(g.weights),
        tuned(g.consequents)
    );
    Ok(s)
}

/// Tables 7-9: per point, the text `cosim fuzzy export` prints for its design (scale
/// factors, base gains, placement, the rule table dKp/dKi/dKd and the rule weights).
pub fn tables7_9(config: &RunConfig, dof: usize, points: &[Chosen; 3]) -> anyhow::Result<String> {
    let Some(designs) = designs(config, dof, points)? else {
        return Ok(
            "Tables 7-9 (the fuzzy rule tables) do not apply: the study tuned a plain PID.\n"
                .into(),
        );
    };
    let mut s = String::from(
        "Per point, what `cosim fuzzy export` prints for its design: the rule table (rows ec, columns e, cells dKp/dKi/dKd, the layout of Tables 7-9) and the rule weights.\n",
    );
    for (c, d) in points.iter().zip(&designs) {
        let _ = write!(
            s,
            "\n#### Point {} ({})\n\n```text\n{}```\n",
            c.role.letter(),
            c.meaning,
            cosim_controller::params::design_report(d)
        );
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn numbers_keep_six_significant_digits() {
        assert_eq!(num(0.0), "0");
        assert_eq!(num(1.0), "1.00000");
        assert_eq!(num(123.456789), "123.457");
        assert_eq!(num(0.00123456789), "0.00123457");
        assert_eq!(num(1.5e-7), "1.50000e-7");
        assert_eq!(num(-2.5e7), "-2.50000e7");
    }
}
