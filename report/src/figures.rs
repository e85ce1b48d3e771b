//! The report's PNG figures, drawn with `cosim-figures`: the front with A/B/C (Fig. 9),
//! per-joint tracking error (Fig. 10) and torque (Fig. 11), the tool's Cartesian deviation
//! (Fig. 12) and the convergence of the run.

use super::points::{Chosen, Role};
use super::traces::Trace;
use anyhow::Context;
use cosim_controller::objectives::Objective;
use cosim_figures::plotters::prelude::*;
use cosim_figures::{draw_line_chart, draw_scatter, save_png, LineChart, Scatter, Series, Style};
use cosim_optimizer::coordinator::{EvaluationRecord, RunResult};
use cosim_swarm::metrics::{hypervolume_2d, insert_nondominated};
use cosim_swarm::problem::EvalStatus;
use std::path::Path;

/// The front (Fig. 9).
pub const FRONT: &str = "fig09_front.png";
/// Per-joint tracking error (Fig. 10).
pub const ERROR: &str = "fig10_tracking_error.png";
/// Per-joint torque (Fig. 11).
pub const TORQUE: &str = "fig11_torque.png";
/// The tool's Cartesian deviation (Fig. 12).
pub const DEVIATION: &str = "fig12_cartesian_deviation.png";
/// Convergence.
pub const CONVERGENCE: &str = "convergence.png";

/// The colour of what misses the study's constraints (and of a limit).
const INFEASIBLE: RGBColor = RGBColor(240, 150, 60);

/// A curve of point `role` (unnamed: the figure's legend strip names the roles), in its
/// colour and with A drawn widest, so that overlapping curves stay visible.
fn role_series(role: Role, points: Vec<(f64, f64)>) -> Series {
    Series::new("", points)
        .colour(colour(role))
        .width(match role {
            Role::A => 3,
            Role::B => 2,
            Role::C => 1,
        })
}

/// A's, B's and C's colour in every figure.
pub fn colour(role: Role) -> RGBColor {
    match role {
        Role::A => RGBColor(214, 39, 40),
        Role::B => RGBColor(44, 160, 44),
        Role::C => RGBColor(31, 119, 180),
    }
}

fn label(c: &Chosen) -> String {
    format!("{} ({})", c.role.letter(), c.meaning)
}

pub(crate) fn save(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&cosim_figures::output::BitmapArea<'_>) -> Result<(), cosim_figures::FigureError>,
) -> anyhow::Result<()> {
    save_png(path, size, draw).with_context(|| format!("could not draw {}", path.display()))
}

/// The report's style at `width` x `height`, with room for long tick labels.
pub(crate) fn style(width: u32, height: u32) -> Style {
    Style {
        y_label_area: 85,
        ..Style::default().with_size(width, height)
    }
}

type Area<'a> = cosim_figures::output::BitmapArea<'a>;

/// Height of the legend strip above the charts (pixels).
pub(crate) const LEGEND: u32 = 44;

/// Draws a one-line legend centred in `area`: per entry a line (or a dot) in its colour
/// and its name. One legend per figure, outside the charts, so it never hides a curve.
pub(crate) fn legend_strip(
    area: &Area<'_>,
    entries: &[(String, RGBColor)],
    dots: bool,
) -> Result<(), cosim_figures::FigureError> {
    let font = (cosim_figures::FAMILY, 18).into_font();
    let widths: Vec<i32> = entries
        .iter()
        .map(|(name, _)| {
            area.estimate_text_size(name, &TextStyle::from(font.clone()))
                .map_or(8 * name.len() as i32, |s| s.0 as i32)
        })
        .collect();
    let total: i32 = widths.iter().map(|w| w + 30 + 28).sum::<i32>() - 28;
    let (w, h) = area.dim_in_pixel();
    let mut x = (w as i32 - total).max(0) / 2;
    let y = h as i32 / 2;
    for ((name, colour), tw) in entries.iter().zip(widths) {
        if dots {
            area.draw(&Circle::new((x + 12, y), 6, colour.filled()))
                .map_err(cosim_figures::FigureError::draw)?;
        } else {
            area.draw(&PathElement::new(
                [(x, y), (x + 24, y)],
                colour.stroke_width(3),
            ))
            .map_err(cosim_figures::FigureError::draw)?;
        }
        area.draw(&Text::new(name.clone(), (x + 30, y - 9), font.clone()))
            .map_err(cosim_figures::FigureError::draw)?;
        x += 30 + tw + 28;
    }
    Ok(())
}

/// The legend entries of A, B, C.
fn abc_entries(points: &[Chosen]) -> Vec<(String, RGBColor)> {
    points.iter().map(|c| (label(c), colour(c.role))).collect()
}

/// `[lo, hi]` padded by 5 %, or around `lo` when the span is zero.
fn padded(lo: f64, hi: f64) -> (f64, f64) {
    let pad = ((hi - lo) * 0.05).max(lo.abs() * 0.05).max(1e-12);
    (lo - pad, hi + pad)
}

/// The 90 % quantile of `v` (0 if empty).
fn quantile90(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[(v.len() - 1) * 9 / 10]
}

/// A close-up range around `lo..hi`: padded by 8 % of the span alone (not of the values,
/// so a front that spans 0.02 % of its effort still fills the panel), or by 1 % of the
/// value when the span is zero.
fn close_up(lo: f64, hi: f64) -> (f64, f64) {
    let span = hi - lo;
    let pad = if span > 0.0 {
        span * 0.08
    } else {
        (lo.abs() * 0.01).max(1e-12)
    };
    (lo - pad, hi + pad)
}

/// The plane of Fig. 9 for a study minimising `objectives`: the first and the last of
/// them (ITAE and effort for the paper's study); with one objective, it against the first
/// other objective of the table (ITAE against effort).
pub fn plane(objectives: &[Objective]) -> [Objective; 2] {
    let (first, last) = super::points::ends(objectives);
    if first != last {
        return [first, last];
    }
    let other = Objective::ALL.into_iter().find(|&o| o != first);
    [first, other.unwrap_or(first)]
}

/// An axis' description: the objective's label and unit (`ITAE (rad s^2)`).
pub fn axis(o: Objective) -> String {
    format!("{} ({})", o.label(), o.unit())
}

/// Fig. 9 in two panels, in the plane of the study's objectives ([`plane`]; ITAE-effort
/// for the paper's study): on the left every finite evaluation, the front and A, B, C, the
/// axes spanning the front and the better 90 % of the evaluations on each axis; on the
/// right the same close up, the axes spanning the front and A, B, C alone (a front is
/// often far narrower than the cloud of evaluations).
pub fn front(path: &Path, result: &RunResult, points: &[Chosen; 3]) -> anyhow::Result<()> {
    let [x, y] = plane(result.config.study.objectives());
    let xy = |o: &cosim_controller::objectives::ObjectiveValues| (o[x], o[y]);
    let finite = |e: &&EvaluationRecord| {
        e.status == EvalStatus::Ok && e.objectives[x].is_finite() && e.objectives[y].is_finite()
    };
    let evals: Vec<(f64, f64)> = result
        .evaluations
        .iter()
        .filter(finite)
        .map(|e| xy(&e.objectives))
        .collect();
    // With constraints, the evaluations that miss them apart: they may lie below the
    // front (a controller that gives up tracking spends less), and count for nothing.
    let infeasible: Vec<(f64, f64)> = result
        .evaluations
        .iter()
        .filter(finite)
        .filter(|e| e.violation > 0.0)
        .map(|e| xy(&e.objectives))
        .collect();
    let front: Vec<(f64, f64)> = result.front.iter().map(|b| xy(&b.objectives)).collect();
    let marked: Vec<(f64, f64)> = points.iter().map(|c| xy(&c.point.objectives)).collect();
    let ends: Vec<(f64, f64)> = front.iter().chain(&marked).copied().collect();
    let min = |v: &mut dyn Iterator<Item = f64>| v.fold(f64::INFINITY, f64::min);
    let max = |v: &mut dyn Iterator<Item = f64>| v.fold(f64::NEG_INFINITY, f64::max);
    let lo_x = min(&mut ends.iter().chain(&evals).map(|p| p.0));
    let lo_y = min(&mut ends.iter().chain(&evals).map(|p| p.1));
    let hi_x =
        max(&mut ends.iter().map(|p| p.0)).max(quantile90(evals.iter().map(|p| p.0).collect()));
    let hi_y =
        max(&mut ends.iter().map(|p| p.1)).max(quantile90(evals.iter().map(|p| p.1).collect()));
    let near_x = close_up(
        min(&mut ends.iter().map(|p| p.0)),
        max(&mut ends.iter().map(|p| p.0)),
    );
    let near_y = close_up(
        min(&mut ends.iter().map(|p| p.1)),
        max(&mut ends.iter().map(|p| p.1)),
    );
    let constrained = !result.config.study.constraints.is_empty();
    let feasible: Vec<(f64, f64)> = result
        .evaluations
        .iter()
        .filter(finite)
        .filter(|e| e.violation <= 0.0)
        .map(|e| xy(&e.objectives))
        .collect();
    let mut sets = vec![
        Series::new("", infeasible).colour(INFEASIBLE).width(1),
        Series::new("", feasible)
            .colour(RGBColor(150, 150, 150))
            .width(1),
        Series::new("", front).colour(RGBColor(60, 60, 60)).width(2),
    ];
    // C first, A last: where points coincide (one objective) A's marker is drawn on top
    // of the larger B and C, so every letter stays visible.
    for c in points.iter().rev() {
        sets.push(
            Series::new("", vec![xy(&c.point.objectives)])
                .colour(colour(c.role))
                .width(match c.role {
                    Role::A => 4,
                    Role::B => 6,
                    Role::C => 8,
                }),
        );
    }
    let all = Scatter {
        caption: "Every evaluation".into(),
        x_desc: axis(x),
        y_desc: axis(y),
        sets,
        x_range: Some(padded(lo_x, hi_x)),
        y_range: Some(padded(lo_y, hi_y)),
    };
    let near = Scatter {
        caption: "The front, close up".into(),
        x_range: Some(near_x),
        y_range: Some(near_y),
        ..all.clone()
    };
    let mut entries = if constrained {
        vec![
            ("feasible evaluations".to_string(), RGBColor(150, 150, 150)),
            ("infeasible".to_string(), INFEASIBLE),
        ]
    } else {
        vec![("evaluations".to_string(), RGBColor(150, 150, 150))]
    };
    entries.push(("front".to_string(), RGBColor(60, 60, 60)));
    entries.extend(abc_entries(points));
    let style = style(1500, 650);
    save(path, style.size, |root| {
        let (top, chart) = root.split_vertically(LEGEND);
        legend_strip(&top, &entries, true)?;
        let (left, right) = chart.split_horizontally(style.size.0 / 2);
        draw_scatter(&left, &all, &style)?;
        draw_scatter(&right, &near, &style)
    })
}

/// Figs. 10 and 11: one panel per joint, A, B and C over time; `value` picks the
/// step-major per-joint vector of a trace, `scale` multiplies it.
pub fn joint_panels(
    path: &Path,
    title: &str,
    y_desc: &str,
    traces: &[(Chosen, Trace)],
    value: impl Fn(&Trace) -> &[f64],
    scale: f64,
) -> anyhow::Result<()> {
    let dof = traces.first().map_or(1, |(_, t)| t.dof);
    let cols = if dof == 1 { 1 } else { 2 };
    let rows = dof.div_ceil(cols);
    let size = (
        if cols == 1 { 900 } else { 1400 },
        60 + LEGEND + 330 * rows as u32,
    );
    let style = style(size.0, size.1);
    let chosen: Vec<Chosen> = traces.iter().map(|(c, _)| c.clone()).collect();
    save(path, size, |root| {
        let root = root
            .margin(10, 0, 0, 0)
            .titled(title, (cosim_figures::FAMILY, 28).into_font())
            .map_err(cosim_figures::FigureError::draw)?;
        let (top, root) = root.split_vertically(LEGEND);
        legend_strip(&top, &abc_entries(&chosen), false)?;
        for (j, area) in root.split_evenly((rows, cols)).iter().enumerate().take(dof) {
            let series = traces
                .iter()
                .map(|(c, t)| {
                    let points = t
                        .joint_series(value(t), j)
                        .into_iter()
                        .map(|(x, y)| (x, y * scale))
                        .collect();
                    role_series(c.role, points)
                })
                .collect();
            let chart = LineChart {
                caption: format!("joint {}", j + 1),
                x_desc: "t (s)".into(),
                y_desc: y_desc.into(),
                series,
                ..LineChart::default()
            };
            draw_line_chart(area, &chart, &style)?;
        }
        Ok(())
    })
}

/// Fig. 12: the tool's distance from where the reference angles put it, A, B, C, and the
/// study's limit on it (`max_tool_deviation_mm`), if it sets one.
pub fn deviation(
    path: &Path,
    traces: &[(Chosen, Trace)],
    limit: Option<f64>,
) -> anyhow::Result<()> {
    let mut series: Vec<Series> = traces
        .iter()
        .map(|(c, t)| {
            let points = t.t.iter().copied().zip(t.dev.iter().copied()).collect();
            role_series(c.role, points)
        })
        .collect();
    let end = traces
        .iter()
        .filter_map(|(_, t)| t.t.last().copied())
        .fold(0.0, f64::max);
    if let Some(l) = limit {
        series.insert(
            0,
            Series::new("", vec![(0.0, l), (end, l)])
                .colour(INFEASIBLE)
                .width(2),
        );
    }
    let chart = LineChart {
        caption: "Cartesian deviation of the tool |p(q) - p(q_ref)|".into(),
        x_desc: "t (s)".into(),
        y_desc: "deviation (mm)".into(),
        series,
        ..LineChart::default()
    };
    let style = style(900, 600 + LEGEND);
    let chosen: Vec<Chosen> = traces.iter().map(|(c, _)| c.clone()).collect();
    save(path, style.size, |root| {
        let (top, area) = root.split_vertically(LEGEND);
        let mut entries = abc_entries(&chosen);
        if let Some(l) = limit {
            entries.push((format!("limit {} mm", cosim_model::show(l)), INFEASIBLE));
        }
        legend_strip(&top, &entries, false)?;
        draw_line_chart(&area, &chart, &style)
    })
}

/// The convergence curve: for two objectives the hypervolume of the non-dominated set of
/// the evaluations so far (in the study's two objectives, normalised by the final front's
/// range, reference point (1.1, 1.1)), for one the least of it so far; both against
/// evaluations, once per iteration. Returns its y-axis description (for the report's text).
pub fn convergence_curve(result: &RunResult) -> (Vec<(f64, f64)>, String) {
    let objectives = result.config.study.objectives();
    let two = objectives.len() == 2;
    let [x, y] = plane(objectives);
    let front: Vec<[f64; 2]> = result
        .front
        .iter()
        .map(|b| [b.objectives[x], b.objectives[y]])
        .collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &front {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let span = |k: usize| {
        if hi[k] > lo[k] {
            hi[k] - lo[k]
        } else {
            lo[k].abs().max(1.0)
        }
    };
    let mut kept: Vec<[f64; 2]> = Vec::new();
    let mut best = f64::INFINITY;
    let mut out = Vec::new();
    let evals = &result.evaluations;
    for (n, e) in evals.iter().enumerate() {
        // Only feasible controllers count (with constraints; without, every one is).
        if e.status == EvalStatus::Ok && e.violation <= 0.0 {
            let (f1, f2) = (e.objectives[x], e.objectives[y]);
            best = best.min(f1);
            let p = [(f1 - lo[0]) / span(0), (f2 - lo[1]) / span(1)];
            insert_nondominated(&mut kept, p);
        }
        let last_of_iteration = evals
            .get(n + 1)
            .is_none_or(|next| next.iteration != e.iteration);
        if last_of_iteration {
            let y = if two {
                hypervolume_2d(&kept, [1.1, 1.1])
            } else {
                best
            };
            if y.is_finite() {
                out.push(((n + 1) as f64, y));
            }
        }
    }
    let desc = if two {
        "hypervolume (normalised)".to_string()
    } else {
        format!("least {} so far ({})", x.label(), x.unit())
    };
    (out, desc)
}

/// Draws the convergence curve.
pub fn convergence(path: &Path, result: &RunResult) -> anyhow::Result<()> {
    let (points, y_desc) = convergence_curve(result);
    let chart = LineChart {
        caption: "Convergence".into(),
        x_desc: "evaluations".into(),
        y_desc,
        series: vec![Series::new("", points)
            .colour(RGBColor(60, 60, 60))
            .width(2)],
        ..LineChart::default()
    };
    let style = style(900, 600);
    save(path, style.size, |a| draw_line_chart(a, &chart, &style))
}
