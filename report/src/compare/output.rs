//! What `cosim compare` writes beside `compare.json`: `compare.md` and two figures.

use super::{feasible_front, hypervolume_curve, normalised, Comparison, REFERENCE};
use crate::figures::{axis, legend_strip, save, style, LEGEND};
use crate::tables::num;
use cosim_figures::plotters::prelude::*;
use cosim_figures::{draw_line_chart, draw_scatter, LineChart, Scatter, Series};
use cosim_optimizer::coordinator::RunResult;
use cosim_swarm::Algorithm;
use std::fmt::Write as _;
use std::path::Path;

const COLOURS: [RGBColor; 3] = [
    RGBColor(120, 120, 120),
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
];

fn colour(a: Algorithm) -> RGBColor {
    match a {
        Algorithm::Pso => COLOURS[0],
        Algorithm::DziaPso => COLOURS[1],
        Algorithm::DpDziaPso => COLOURS[2],
    }
}

/// The figure names.
pub const FRONTS: &str = "compare_fronts.png";
/// See [`FRONTS`].
pub const HYPERVOLUME: &str = "compare_hypervolume.png";
/// See [`FRONTS`].
pub const MEDIAN_FRONTS: &str = "compare_median_fronts.png";

/// Draws the three figures of a comparison into `dir`: the feasible fronts of every run,
/// the feasible fronts of each algorithm's median run in normalised objectives (with the
/// reference point's box), and the hypervolume against evaluations per swarm.
pub fn write_figures(dir: &Path, c: &Comparison, results: &[RunResult]) -> anyhow::Result<()> {
    let algs: Vec<Algorithm> = c.algorithms.iter().map(|a| a.algorithm).collect();
    let entries: Vec<(String, RGBColor)> = algs
        .iter()
        .map(|&a| (a.name().to_string(), colour(a)))
        .collect();
    let mut fronts = Vec::new();
    let mut curves = Vec::new();
    for r in results {
        let a = r.config.swarm.algorithm;
        let [x, y] = c.objectives;
        let _ = (x, y);
        let pts: Vec<(f64, f64)> = feasible_front(r, c.objectives)
            .into_iter()
            .map(|p| (p[0], p[1]))
            .collect();
        fronts.push(Series::new("", pts).colour(colour(a)).width(3));
        let step = (c.evals / 100).max(1);
        curves.push(
            Series::new(
                "",
                hypervolume_curve(r, c.objectives, c.ideal, c.nadir, step),
            )
            .colour(colour(a))
            .width(2),
        );
    }
    let pad = |lo: f64, hi: f64| {
        let p = ((hi - lo) * 0.06).max(1e-12);
        (lo - p, hi + p)
    };
    let extent = |sets: &[Series], k: usize, seed: (f64, f64)| {
        sets.iter()
            .flat_map(|s| s.points.iter())
            .map(|p| if k == 0 { p.0 } else { p.1 })
            .fold(seed, |(lo, hi), v| (lo.min(v), hi.max(v)))
    };
    let none = (f64::INFINITY, f64::NEG_INFINITY);
    let range = |sets: &[Series], k: usize| {
        let (lo, hi) = extent(sets, k, none);
        (lo.is_finite() && hi.is_finite()).then(|| pad(lo, hi))
    };
    let plot = Scatter {
        caption: "Final feasible fronts, every algorithm and seed (Fig. 9 analogue)".into(),
        x_desc: axis(c.objectives[0]),
        y_desc: axis(c.objectives[1]),
        x_range: range(&fronts, 0),
        y_range: range(&fronts, 1),
        sets: fronts,
    };
    let st = style(1100, 750);
    // No run found a feasible point: there is no front to draw (compare.md says so).
    if plot.sets.iter().any(|f| !f.points.is_empty()) {
        let path = dir.join(FRONTS);
        save(&path, st.size, |root| {
            let (top, chart) = root.split_vertically(LEGEND);
            legend_strip(&top, &entries, true)?;
            draw_scatter(&chart, &plot, &st)
        })?;
    }
    // The median runs' feasible fronts, normalised, with the reference point's box.
    let mut medians: Vec<Series> = Vec::new();
    for a in &c.algorithms {
        let Some(m) = &a.median_run else { continue };
        let Some(r) = results
            .iter()
            .find(|r| r.config.swarm.algorithm == a.algorithm && r.config.seed == m.seed)
        else {
            continue;
        };
        let mut pts: Vec<(f64, f64)> = feasible_front(r, c.objectives)
            .into_iter()
            .map(|p| normalised(p, c.ideal, c.nadir))
            .map(|p| (p[0], p[1]))
            .collect();
        pts.sort_by(|p, q| p.0.total_cmp(&q.0));
        medians.push(Series::new("", pts).colour(colour(a.algorithm)).width(4));
    }
    let boxed = vec![Series::new(
        "",
        (0..=110)
            .map(|i| (f64::from(i) * REFERENCE[0] / 110.0, REFERENCE[1]))
            .chain((0..110).map(|i| (REFERENCE[0], f64::from(i) * REFERENCE[1] / 110.0)))
            .collect(),
    )
    .colour(RGBColor(0, 0, 0))
    .width(1)];
    let unit = |k: usize| {
        let (lo, hi) = extent(&medians, k, (0.0, REFERENCE[k]));
        pad(lo, hi)
    };
    let [x, y] = c.objectives;
    let plot = Scatter {
        caption:
            "Feasible fronts of each algorithm's median run, normalised (box: the reference point)"
                .into(),
        x_desc: format!("{} (0: ideal, 1: nadir)", x.label()),
        y_desc: format!("{} (0: ideal, 1: nadir)", y.label()),
        x_range: Some(unit(0)),
        y_range: Some(unit(1)),
        sets: medians.into_iter().chain(boxed).collect(),
    };
    let path = dir.join(MEDIAN_FRONTS);
    save(&path, st.size, |root| {
        let (top, chart) = root.split_vertically(LEGEND);
        legend_strip(&top, &entries, true)?;
        draw_scatter(&chart, &plot, &st)
    })?;
    let chart = LineChart {
        caption:
            "Hypervolume of the feasible evaluations against evaluations, every algorithm and seed"
                .into(),
        x_desc: "evaluations".into(),
        y_desc: "hypervolume (normalised by the study's ideal and nadir)".into(),
        series: curves,
        x_range: None,
        y_range: None,
    };
    let path = dir.join(HYPERVOLUME);
    save(&path, st.size, |root| {
        let (top, area) = root.split_vertically(LEGEND);
        legend_strip(&top, &entries, false)?;
        draw_line_chart(&area, &chart, &st)
    })
}

/// `compare.md`: the comparison's tables, tests and verdict, and its figures.
pub fn markdown(c: &Comparison) -> String {
    let mut s = String::new();
    let b = &c.base;
    let [ox, oy] = c.objectives;
    let _ = writeln!(s, "# Comparison of the three swarms\n");
    let readings = b.swarm.readings.name();
    let _ = writeln!(
        s,
        "Written by `cosim compare`. Study: arm `{}`, {} controller, objectives {} and {}, {} s episodes; every run {} evaluations, seeds {:?}. Each run's `result.json` (and `front.csv`) is in `ALGORITHM-seedS/`: anyone can recompute every number below from them.\n",
        b.study.arm.name(),
        b.study.controller.name(),
        ox.label(),
        oy.label(),
        b.study.duration,
        c.evals,
        c.seeds
    );
    let _ = writeln!(
        s,
        "**Set: readings `{readings}`** ({}). PSO runs {}.\n",
        if readings == "paper" {
            "DZIA-PSO and DP-DZIA-PSO as the paper prints them, docs/paper.md"
        } else {
            "DZIA-PSO and DP-DZIA-PSO with the project's tuned readings, not the paper's"
        },
        c.pso
    );
    let _ = writeln!(s, "**Verdict.** {}\n", c.verdict);
    s += "Per pair:\n\n";
    for t in &c.tests {
        let _ = writeln!(s, "- {}.", t.reading);
    }
    let n = &c.normalisation;
    let _ = writeln!(
        s,
        "\n## Hypervolume\n\nEach run's hypervolume is that of the feasible points of its final front (a run with no feasible point scores 0 and is flagged), {ox} and {oy} mapped to 0 at the ideal and 1 at the nadir, reference point (1.1, 1.1); higher is better, 1.21 fills the box. The ideal and the nadir depend on the study alone, not on the runs, so adding a run or a seed changes no other run's value, and comparisons of the same study share one scale:\n\n| | {} | {} |\n|---|---:|---:|\n| ideal | {} ({}) | {} ({}) |\n| nadir | {} ({}) | {} ({}) |\n",
        ox.label(),
        oy.label(),
        num(c.ideal[0]),
        n.ideal_source[0],
        num(c.ideal[1]),
        n.ideal_source[1],
        num(c.nadir[0]),
        n.nadir_source[0],
        num(c.nadir[1]),
        n.nadir_source[1],
    );
    if let Some(l) = &n.lag {
        let _ = writeln!(
            s,
            "The ITAE nadir is the reference followed late: the path traced exactly, {} control steps ({} ms) behind, the most that keeps the tool within the tool-deviation limit (it reaches {} mm). Trailing is how a feasible controller saves torque, and a pure delay is the laziest way to meet the limit, so the feasible front lies inside the box on ITAE.\n",
            l.steps,
            num(l.seconds * 1e3),
            num(l.max_tool_deviation_mm),
        );
    }
    let bl = &n.baseline;
    let _ = writeln!(
        s,
        "The baseline is {}: {} {}, {} {}, max tool deviation {} mm, {}.{} A point beyond the nadir in one objective adds nothing; one below the ideal (less effort than the reference's inverse dynamics, possible only by lagging within the limits) adds more than the box. The ideal and the nadir map each objective affinely, so they scale every run's hypervolume alike; how the runs rank depends on the reference point alone.\n",
        bl.description,
        ox.label(),
        num(bl.objectives[0]),
        oy.label(),
        num(bl.objectives[1]),
        num(bl.max_tool_deviation_mm),
        if bl.violation <= 0.0 {
            "feasible".to_string()
        } else if bl.violation.is_finite() {
            format!(
                "**infeasible** (violation {}; it still serves as the scale)",
                num(bl.violation)
            )
        } else {
            "not evaluated".to_string()
        },
        bl.error
            .as_ref()
            .map_or(String::new(), |e| format!(" Its episode failed: {e}.")),
    );
    s += "| algorithm | hypervolume per seed | median | min | max | IQR (q1-q3) | runs without a feasible point | dead-zone resets (median) | population changes (median) | archive mutations (median) |\n|---|---|---:|---:|---:|---|---:|---:|---:|---:|\n";
    for a in &c.algorithms {
        let per: Vec<String> = a.hypervolumes.iter().map(|h| format!("{h:.4}")).collect();
        let _ = writeln!(
            s,
            "| {} | {} | {:.4} | {:.4} | {:.4} | {:.4} ({:.4}-{:.4}) | {} | {} | {} | {} |",
            a.algorithm.name(),
            per.join(", "),
            a.median,
            a.min,
            a.max,
            a.iqr,
            a.q1,
            a.q3,
            a.infeasible_runs,
            a.dead_zone_resets,
            a.population_changes,
            a.archive_mutations
        );
    }
    s += "\nTwo-sided Mann-Whitney U tests of the hypervolumes, and the Vargha-Delaney A12 of the first over the second (the probability that a run of the first scores more than one of the second, ties half; |A12 - 0.5| < 0.06 negligible, < 0.14 small, < 0.21 medium, else large):\n\n| pair | U | p | | A12 | effect |\n|---|---:|---:|---|---:|---|\n";
    for t in &c.tests {
        let _ = writeln!(
            s,
            "| {} vs {} | {} | {:.4} | {} | {:.3} | {} |",
            t.a.name(),
            t.b.name(),
            t.test.u,
            t.test.p,
            if t.test.exact {
                "exact"
            } else {
                "normal approximation"
            },
            t.a12,
            t.magnitude.name()
        );
    }
    let _ = writeln!(
        s,
        "\n## A, B and C of each algorithm's median run\n\nThe median run is the one whose hypervolume is the median (for an even count the lower middle). A is its front's best tracking point, B the middle, C the least effort (`cosim_report::points`).\n"
    );
    let _ = write!(s, "| algorithm (median run) | hypervolume |");
    for r in ["A", "B", "C"] {
        let _ = write!(
            s,
            " {r}: {} | {r}: {} | {r}: max tool deviation (mm) |",
            ox.label(),
            oy.label()
        );
    }
    s += "\n|---|---:|";
    s += &"---:|".repeat(9);
    s += "\n";
    for a in &c.algorithms {
        let Some(m) = &a.median_run else { continue };
        let _ = write!(
            s,
            "| {} (seed {}) | {:.4} |",
            a.algorithm.name(),
            m.seed,
            m.hypervolume
        );
        for p in &m.points {
            let flag = if p.feasible { "" } else { " (infeasible)" };
            let _ = write!(
                s,
                " {} | {} | {}{flag} |",
                num(p.objectives[0]),
                num(p.objectives[1]),
                num(p.max_tool_deviation_mm)
            );
        }
        s += "\n";
    }
    s += "\nStrategies outside the paper that were on (never for PSO): ";
    if c.non_paper.is_empty() {
        s += "none (`--readings paper`).\n";
    } else {
        s += &c.non_paper.join("; ");
        s += ". Those not marked with an algorithm apply to DZIA-PSO and DP-DZIA-PSO alike.\n";
    }
    s += "\n| run | evaluations | hypervolume | feasible | front points | dead-zone resets | population min-max | inertia | c1 |\n|---|---:|---:|---|---:|---:|---|---|---|\n";
    let range = |r: Option<[f64; 2]>| r.map_or("-".into(), |[lo, hi]| format!("{lo:.2}-{hi:.2}"));
    for r in &c.runs {
        let m = &r.mechanisms;
        let _ = writeln!(
            s,
            "| {} seed {} | {} | {:.4} | {} | {} | {} | {}-{} | {} | {} |",
            r.algorithm.name(),
            r.seed,
            r.evaluations,
            r.hypervolume,
            if r.feasible { "yes" } else { "**no**" },
            r.front_points,
            m.dead_zone_resets,
            m.population[0],
            m.population[1],
            range(m.inertia),
            range(m.c1)
        );
    }
    let _ = writeln!(
        s,
        "\n![median fronts]({MEDIAN_FRONTS})\n\n![fronts]({FRONTS})\n\n![hypervolume]({HYPERVOLUME})"
    );
    s
}
