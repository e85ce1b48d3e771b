//! Scatter plots: points of one or more named sets (Pareto fronts, evaluations).

use crate::line::Series;
use crate::style::{padded_range, Style};
use crate::{register_fonts, FigureError};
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
    let all = || plot.sets.iter().flat_map(|s| s.points.iter());
    let no_data = || FigureError::Data(format!("scatter `{}` has no finite point", plot.caption));
    let x = match plot.x_range {
        Some(r) => r,
        None => padded_range(all().map(|p| p.0)).ok_or_else(no_data)?,
    };
    let y = match plot.y_range {
        Some(r) => r,
        None => padded_range(all().map(|p| p.1)).ok_or_else(no_data)?,
    };
    let inside = |p: &(f64, f64)| p.0 >= x.0 && p.0 <= x.1 && p.1 >= y.0 && p.1 <= y.1;
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(style.margin)
        .x_label_area_size(style.x_label_area)
        .y_label_area_size(style.y_label_area);
    if !plot.caption.is_empty() {
        builder.caption(&plot.caption, style.caption_font());
    }
    let mut ctx = builder
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(FigureError::draw)?;
    ctx.configure_mesh()
        .x_desc(&plot.x_desc)
        .y_desc(&plot.y_desc)
        .label_style(style.tick_font())
        .axis_desc_style(style.label_font())
        .draw()
        .map_err(FigureError::draw)?;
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
    if plot.sets.iter().any(|s| !s.name.is_empty()) {
        ctx.configure_series_labels()
            .label_font(style.tick_font())
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(FigureError::draw)?;
    }
    Ok(())
}
