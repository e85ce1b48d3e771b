//! Scatter plots: points of one or more named sets (Pareto fronts, evaluations).

use crate::line::Series;
use crate::style::Style;
use crate::{frame, register_fonts, FigureError};
use plotters::coord::Shift;
use plotters::prelude::*;

/// A scatter plot; each [`Series`] is one set of points (its `width` is the marker radius).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Scatter {
    /// Title above the chart (empty: none).
    pub caption: String,
    /// x axis description.
    pub x_desc: String,
    /// y axis description.
    pub y_desc: String,
    /// The point sets.
    pub sets: Vec<Series>,
    /// x range; default: the data's (padded). Points outside the ranges are not drawn.
    pub x_range: Option<(f64, f64)>,
    /// y range; default: the data's (padded).
    pub y_range: Option<(f64, f64)>,
}

/// Draws `plot` on `area`.
pub fn draw_scatter<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    plot: &Scatter,
    style: &Style,
) -> Result<(), FigureError> {
    register_fonts()?;
    let ranges = frame::ranges(
        &plot.sets,
        plot.x_range,
        plot.y_range,
        "scatter",
        &plot.caption,
    )?;
    let (x, y) = ranges;
    let inside = |p: &(f64, f64)| p.0 >= x.0 && p.0 <= x.1 && p.1 >= y.0 && p.1 <= y.1;
    let caption = (!plot.caption.is_empty()).then_some(plot.caption.as_str());
    let mut ctx = frame::chart_on(area, caption, ranges, style)?;
    frame::draw_axes(&mut ctx, &plot.x_desc, &plot.y_desc, true, style)?;
    for (i, s) in plot.sets.iter().enumerate() {
        let colour = s.colour_or_pick(i);
        let r = s.width.max(1) + 1;
        let drawn = ctx
            .draw_series(
                s.points
                    .iter()
                    .filter(|p| inside(p))
                    .map(|&p| Circle::new(p, r, colour.filled())),
            )
            .map_err(FigureError::draw)?;
        if !s.name.is_empty() {
            drawn
                .label(s.name.clone())
                .legend(move |(x, y)| Circle::new((x + 10, y), r, colour.filled()));
        }
    }
    frame::draw_legend(&mut ctx, &plot.sets, style)
}
