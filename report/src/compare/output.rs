//! What `cosim compare` writes beside `compare.json`: `compare.md` and two figures.

use super::{hypervolume_curve, Comparison};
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

/// Draws the two figures of a comparison into `dir`: the fronts of every run, and the
/// hypervolume against evaluations per swarm.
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
        let pts: Vec<(f64, f64)> = r
            .front
            .iter()
            .map(|b| (b.objectives[x], b.objectives[y]))
            .filter(|p| p.0.is_finite() && p.1.is_finite())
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
    let plot = Scatter {
        caption: "Final fronts, every algorithm and seed (Fig. 9 analogue)".into(),
        x_desc: axis(c.objectives[0]),
        y_desc: axis(c.objectives[1]),
        sets: fronts,
        x_range: Some(pad(c.ideal[0], c.nadir[0])),
        y_range: Some(pad(c.ideal[1], c.nadir[1])),
    };
    let st = style(1100, 750);
    let path = dir.join(FRONTS);
    save(&path, st.size, |root| {
        let (top, chart) = root.split_vertically(LEGEND);
        legend_strip(&top, &entries, true)?;
        draw_scatter(&chart, &plot, &st)
    })?;
    let chart = LineChart {
        caption: "Hypervolume against evaluations, every algorithm and seed".into(),
        x_desc: "evaluations".into(),
        y_desc: "hypervolume (normalised over all fronts)".into(),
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
    let _ = writeln!(s, "# Comparison of the three swarms\n");
    let _ = writeln!(
        s,
        "Written by `cosim compare`. Study: arm `{}`, {} controller, objectives {} and {}, {} s episodes; readings `{}`; every run {} evaluations, seeds {:?}. Each run's `result.json` is in `ALGORITHM-seedS/`.\n",
        b.study.arm.name(),
        b.study.controller.name(),
        c.objectives[0].label(),
        c.objectives[1].label(),
        b.study.duration,
        b.swarm.readings.name(),
        c.evals,
        c.seeds
    );
    let _ = writeln!(s, "**Verdict.** {}\n", c.verdict);
    let _ = writeln!(
        s,
        "Hypervolume of each final front after one normalisation for the whole comparison: {} and {} mapped by the ideal ({}, {}) and nadir ({}, {}) of the union of all final fronts, reference point (1.1, 1.1), so at most 1.21; higher is better.\n",
        c.objectives[0].label(), c.objectives[1].label(),
        num(c.ideal[0]), num(c.ideal[1]), num(c.nadir[0]), num(c.nadir[1])
    );
    s += "| algorithm | hypervolume per seed | median | min-max | dead-zone resets (median) | population changes (median) | archive mutations (median) |\n|---|---|---:|---|---:|---:|---:|\n";
    for a in &c.algorithms {
        let per: Vec<String> = a.hypervolumes.iter().map(|h| format!("{h:.4}")).collect();
        let _ = writeln!(
            s,
            "| {} | {} | {:.4} | {:.4}-{:.4} | {} | {} | {} |",
            a.algorithm.name(),
            per.join(", "),
            a.median,
            a.min,
            a.max,
            a.dead_zone_resets,
            a.population_changes,
            a.archive_mutations
        );
    }
    s += "\nTwo-sided Mann-Whitney U tests of the hypervolumes:\n\n| pair | U | p | |\n|---|---:|---:|---|\n";
    for t in &c.tests {
        let _ = writeln!(
            s,
            "| {} vs {} | {} | {:.4} | {} |",
            t.a.name(),
            t.b.name(),
            t.test.u,
            t.test.p,
            if t.test.exact {
                "exact"
            } else {
                "normal approximation"
            }
        );
    }
    s += "\nStrategies outside the paper that were on: ";
    if c.non_paper.is_empty() {
        s += "none (`--readings paper`).\n";
    } else {
        s += &c.non_paper.join("; ");
        s += ". Those not marked with an algorithm apply to all three alike.\n";
    }
    s += "\n| run | evaluations | hypervolume | front points | dead-zone resets | population min-max | inertia | c1 |\n|---|---:|---:|---:|---:|---|---|---|\n";
    let range = |r: Option<[f64; 2]>| r.map_or("-".into(), |[lo, hi]| format!("{lo:.2}-{hi:.2}"));
    for r in &c.runs {
        let m = &r.mechanisms;
        let _ = writeln!(
            s,
            "| {} seed {} | {} | {:.4} | {} | {} | {}-{} | {} | {} |",
            r.algorithm.name(),
            r.seed,
            r.evaluations,
            r.hypervolume,
            r.front_points,
            m.dead_zone_resets,
            m.population[0],
            m.population[1],
            range(m.inertia),
            range(m.c1)
        );
    }
    let _ = writeln!(s, "\n![fronts]({FRONTS})\n\n![hypervolume]({HYPERVOLUME})");
    s
}
