//! How points A, B and C fare over plant variants (a study with `[study.robust]`): each
//! replayed on every variant it was tuned on and on a held-out set it was not (drawn from
//! another seed, [`held_out_seed`]), with each measure's min, median and max, the share of
//! feasible variants, and a figure of the tool deviation on every variant.

use super::figures::{colour, legend_strip, save, style, LEGEND};
use super::points::Chosen;
use super::replay::replay_variants;
use anyhow::Context;
use cosim_controller::objectives::Objective;
use cosim_figures::plotters::prelude::*;
use cosim_figures::{draw_line_chart, LineChart, Series};
use cosim_optimizer::coordinator::robust::{held_out, VariantSummary, DEFAULT_HELD_OUT};
use cosim_optimizer::coordinator::{study_arm, PointOutcome, RunConfig};
use std::fmt::Write as _;
use std::path::Path;

/// The figure of the tool deviation on every variant.
pub const FIGURE: &str = "robust_deviation.png";

/// The seed of the report's held-out variants for a study whose variants come from
/// `seed`: `seed + 1000` (each seed draws a stream of its own).
pub fn held_out_seed(seed: u64) -> u64 {
    seed.wrapping_add(1000)
}

/// One point over the variants.
#[derive(Clone, Debug)]
pub struct PointRobustness {
    /// The point.
    pub chosen: Chosen,
    /// On the study's variants.
    pub study: VariantSummary,
    /// On the held-out variants.
    pub held_out: VariantSummary,
    /// Tool deviation on each study variant.
    study_dev: Vec<Deviation>,
    /// The same on each held-out variant.
    held_dev: Vec<Deviation>,
}

/// Every `STRIDE`th sample of a deviation is drawn (a 10 s episode at 1 kHz: 1 000 of
/// 10 001), so that a hundred variants stay a readable figure.
const STRIDE: usize = 10;

/// Replays each of `points` on the study's variants and on [`DEFAULT_HELD_OUT`] held-out
/// ones. Points that share their parameters are replayed once.
pub fn assess(config: &RunConfig, points: &[Chosen; 3]) -> anyhow::Result<Vec<PointRobustness>> {
    let arm = study_arm(config)?;
    let trained = config.study.lane_variants(&arm);
    let seed = held_out_seed(config.study.robust.seed);
    let other = held_out(config, seed, DEFAULT_HELD_OUT);
    let unseen = other.study.lane_variants(&arm);
    let mut out: Vec<PointRobustness> = Vec::new();
    for c in points {
        if let Some(done) = out.iter().find(|d| d.chosen.point.params == c.point.params) {
            let mut again = done.clone();
            again.chosen = c.clone();
            out.push(again);
            continue;
        }
        let run = |cfg: &RunConfig, variants| {
            on_variants(cfg, &c.point.params, variants)
                .with_context(|| format!("point {}", c.role.letter()))
        };
        let (study, study_dev) = run(config, &trained)?;
        let (held, held_dev) = run(&other, &unseen)?;
        out.push(PointRobustness {
            chosen: c.clone(),
            study: VariantSummary::of(config.study.robust.seed, &study),
            held_out: VariantSummary::of(seed, &held),
            study_dev,
            held_dev,
        });
    }
    Ok(out)
}

/// A tool deviation over time: `(t, mm)`, every `STRIDE`th sample of an episode.
pub type Deviation = Vec<(f64, f64)>;

/// Replays `params` on each of `variants` of the study `config`: each episode's outcome,
/// and its tool deviation.
pub fn on_variants(
    config: &RunConfig,
    params: &[f64],
    variants: &[cosim_bus::LaneVariant],
) -> anyhow::Result<(Vec<PointOutcome>, Vec<Deviation>)> {
    let on = replay_variants(config, params, variants)?;
    let dev = on
        .iter()
        .map(|(t, _)| {
            t.t.iter()
                .zip(&t.dev)
                .step_by(STRIDE)
                .map(|(&t, &d)| (t, d))
                .collect()
        })
        .collect();
    Ok((on.into_iter().map(|(_, o)| o).collect(), dev))
}

/// One panel: the tool deviation on every variant of `devs`, in `colour`, with the
/// study's limit if it sets one.
fn panel(
    area: &cosim_figures::output::BitmapArea<'_>,
    caption: String,
    devs: &[Deviation],
    colour: RGBColor,
    limit: Option<f64>,
    style: &cosim_figures::Style,
) -> Result<(), cosim_figures::FigureError> {
    let end = devs
        .iter()
        .filter_map(|d| d.last().map(|x| x.0))
        .fold(0.0, f64::max);
    let mut series: Vec<Series> = devs
        .iter()
        .map(|d| Series::new("", d.clone()).colour(colour).width(1))
        .collect();
    if let Some(l) = limit {
        series.push(
            Series::new("", vec![(0.0, l), (end, l)])
                .colour(RGBColor(240, 150, 60))
                .width(2),
        );
    }
    let chart = LineChart {
        caption,
        x_desc: "t (s)".into(),
        y_desc: "deviation (mm)".into(),
        series,
        ..LineChart::default()
    };
    draw_line_chart(area, &chart, style)
}

/// A figure of one controller's tool deviation on every one of `devs`' variants (what
/// `cosim eval --plot` draws), titled `title`.
pub fn variants_figure(
    path: &Path,
    title: &str,
    devs: &[Deviation],
    limit: Option<f64>,
) -> anyhow::Result<()> {
    let size = (900, 600);
    let style = style(size.0, size.1);
    save(path, size, |root| {
        let caption = format!("{title} ({} variants)", devs.len());
        panel(root, caption, devs, RGBColor(31, 119, 180), limit, &style)
    })
}

/// The measures the report tabulates over variants: the study's objectives, then the tool
/// deviation, the peak torque and the chatter (what constraints bound), each once.
fn measures(config: &RunConfig) -> Vec<Objective> {
    let mut m: Vec<Objective> = config.study.objectives().to_vec();
    for o in [
        Objective::MaxToolDeviation,
        Objective::PeakTorqueFraction,
        Objective::TorqueChatter,
    ] {
        if !m.contains(&o) {
            m.push(o);
        }
    }
    m
}

/// The report's section on robustness.
pub fn section(config: &RunConfig, points: &[PointRobustness]) -> String {
    let r = &config.study.robust;
    let Some(first) = points.first() else {
        return String::new();
    };
    let mut s = String::from("\n## Robustness over plant variants\n\n");
    let _ = writeln!(
        s,
        "Every controller was scored on the same {} plant variants (`study.robust`, seed {}), its objectives aggregated by `{}`; a controller is feasible only if it meets the constraints on every variant. Here points A, B and C are replayed on those variants and on {} held-out variants drawn from seed {} with the same perturbations (`cosim eval --params-file result.json --variants-seed {} --variants {}` scores any controller on them). Columns: min / median / max over the variants.\n",
        r.variants,
        r.seed,
        r.aggregate,
        first.held_out.count,
        first.held_out.seed,
        first.held_out.seed,
        first.held_out.count
    );
    s += "| point | measure | tuned-on variants | held-out variants |\n|---|---|---|---|\n";
    let show = |x: f64| format!("{x:.4}");
    for p in points {
        for o in measures(config) {
            let (Some(a), Some(b)) = (p.study.measure(o), p.held_out.measure(o)) else {
                continue;
            };
            let _ = writeln!(
                s,
                "| {} | {} ({}) | {} / {} / {} | {} / {} / {} |",
                p.chosen.role.letter(),
                o.label(),
                o.unit(),
                show(a.min),
                show(a.median),
                show(a.max),
                show(b.min),
                show(b.median),
                show(b.max)
            );
        }
        let _ = writeln!(
            s,
            "| {} | feasible variants | {:.0} % | {:.0} % |",
            p.chosen.role.letter(),
            100.0 * p.study.feasible_share,
            100.0 * p.held_out.feasible_share
        );
    }
    let _ = writeln!(
        s,
        "\n![tool deviation on every variant]({FIGURE})\n\n`{FIGURE}`: the tool's deviation from the reference path on every variant (top: the variants tuned on; bottom: the held-out ones), one panel per point, with the study's limit if it sets one.\n"
    );
    s
}

/// Draws [`FIGURE`]: a panel per point and set of variants, a line per variant.
pub fn figure(path: &Path, points: &[PointRobustness], limit: Option<f64>) -> anyhow::Result<()> {
    let cols = points.len().max(1);
    let size = (500 * cols as u32, 60 + LEGEND + 2 * 380);
    let style = style(size.0, size.1);
    save(path, size, |root| {
        let root = root
            .margin(10, 0, 0, 0)
            .titled(
                "Tool deviation on every plant variant",
                (cosim_figures::FAMILY, 28).into_font(),
            )
            .map_err(cosim_figures::FigureError::draw)?;
        let (top, root) = root.split_vertically(LEGEND);
        let entries: Vec<(String, RGBColor)> = points
            .iter()
            .map(|p| {
                (
                    format!("{} ({})", p.chosen.role.letter(), p.chosen.meaning),
                    colour(p.chosen.role),
                )
            })
            .collect();
        legend_strip(&top, &entries, false)?;
        let areas = root.split_evenly((2, cols));
        for (row, held) in [false, true].into_iter().enumerate() {
            for (col, p) in points.iter().enumerate() {
                let devs = if held { &p.held_dev } else { &p.study_dev };
                let caption = format!(
                    "{}: {} {} variants",
                    p.chosen.role.letter(),
                    devs.len(),
                    if held { "held-out" } else { "tuned-on" }
                );
                let area = &areas[row * cols + col];
                panel(area, caption, devs, colour(p.chosen.role), limit, &style)?;
            }
        }
        Ok(())
    })
}
