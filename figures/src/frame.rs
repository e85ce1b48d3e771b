//! The frame every cartesian chart shares: its value ranges, its coordinate system inside
//! the style's margins and label areas, the caption, the axes with their descriptions, and
//! the legend. Line charts, scatter plots and heat maps draw their data inside it.

use crate::line::Series;
use crate::style::{padded_range, Style};
use crate::FigureError;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

/// A chart's drawing context: `f64` x and y axes.
pub(crate) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// An axis range, `(lo, hi)`.
pub(crate) type Range = (f64, f64);

/// The x and y ranges of a chart of `series`: each the one given, or else the padded range
/// of the series' finite points. `what` and `caption` name the chart in the error raised
/// when there is no finite point to take a range from.
pub(crate) fn ranges(
    series: &[Series],
    x: Option<Range>,
    y: Option<Range>,
    what: &str,
    caption: &str,
) -> Result<(Range, Range), FigureError> {
    let all = || series.iter().flat_map(|s| s.points.iter());
    let no_data = || FigureError::Data(format!("{what} `{caption}` has no finite point"));
    let x = match x {
        Some(r) => r,
        None => padded_range(all().map(|p| p.0)).ok_or_else(no_data)?,
    };
    let y = match y {
        Some(r) => r,
        None => padded_range(all().map(|p| p.1)).ok_or_else(no_data)?,
    };
    Ok((x, y))
}

/// The coordinate system `x` by `y` on `area`, inside `style`'s margin and label areas,
/// with `caption` above it when there is one.
pub(crate) fn chart_on<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: Option<&str>,
    (x, y): (Range, Range),
    style: &Style,
) -> Result<Chart<'a, DB>, FigureError> {
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(style.margin)
        .x_label_area_size(style.x_label_area)
        .y_label_area_size(style.y_label_area);
    if let Some(caption) = caption {
        builder.caption(caption, style.caption_font());
    }
    builder
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(FigureError::draw)
}

/// Draws the axes of `chart` with tick labels and the descriptions `x_desc` and `y_desc`
/// in `style`'s fonts, and the grid lines when `grid`.
pub(crate) fn draw_axes<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    x_desc: &str,
    y_desc: &str,
    grid: bool,
    style: &Style,
) -> Result<(), FigureError> {
    let (xs, ys) = (chart.x_range(), chart.y_range());
    let (x_fmt, y_fmt) = (
        move |v: &f64| tick_label(*v, xs.end - xs.start),
        move |v: &f64| tick_label(*v, ys.end - ys.start),
    );
    let mut mesh = chart.configure_mesh();
    if !grid {
        mesh.disable_mesh();
    }
    mesh.x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(style.tick_font())
        .axis_desc_style(style.label_font())
        .draw()
        .map_err(FigureError::draw)
}

/// A tick label for `v` on an axis spanning `span`: one decimal more than the tick step
/// (about a tenth of the span) needs, trailing zeros and a lone point removed, and no
/// negative zero ("200", "0.25", "17.8525", not "200.0" or "-0.0").
fn tick_label(v: f64, span: f64) -> String {
    let step = (span.abs() / 10.0).max(f64::MIN_POSITIVE);
    let decimals = (1.0 - step.log10().floor()).clamp(0.0, 15.0) as usize;
    let text = format!("{v:.decimals$}");
    let text = if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.')
    } else {
        &text
    };
    if text == "-0" {
        "0".into()
    } else {
        text.into()
    }
}

/// Draws the legend of `chart` (the labels its series were drawn with) when any of
/// `series` has a name.
pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    series: &[Series],
    style: &Style,
) -> Result<(), FigureError> {
    if series.iter().any(|s| !s.name.is_empty()) {
        chart
            .configure_series_labels()
            .label_font(style.tick_font())
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(FigureError::draw)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::tick_label;

    #[test]
    fn tick_labels_show_the_step_and_nothing_more() {
        assert_eq!(tick_label(200.0, 1200.0), "200");
        assert_eq!(tick_label(0.25, 1.2), "0.25");
        assert_eq!(tick_label(0.2, 1.2), "0.2");
        assert_eq!(tick_label(17.8525, 0.0035), "17.8525");
        assert_eq!(tick_label(0.0052, 0.0008), "0.0052");
        assert_eq!(tick_label(-0.000_000_1, 1.0), "0");
        assert_eq!(tick_label(3.0, 6.0), "3");
        assert_eq!(tick_label(-1.5, 4.0), "-1.5");
    }
}
