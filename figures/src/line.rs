//! Line charts: several named series over a shared x axis (torques against time,
//! tracking errors, convergence histories).

use crate::style::Style;
use crate::{frame, register_fonts, FigureError};
use plotters::coord::Shift;
use plotters::prelude::*;

/// One named curve.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Its name in the legend (legends are drawn when any series has a name).
    pub name: String,
    /// `(x, y)` points, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// Its colour; `None` picks the series' index in plotters' 99-colour palette.
    pub colour: Option<RGBColor>,
    /// Stroke width (pixels). Default 1.
    pub width: u32,
}

impl Series {
    /// A series named `name` through `points`, palette colour, width 1.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            colour: None,
            width: 1,
        }
    }

    /// Sets the colour.
    #[must_use]
    pub fn colour(mut self, colour: RGBColor) -> Self {
        self.colour = Some(colour);
        self
    }

    /// Sets the stroke width.
    #[must_use]
    pub fn width(mut self, width: u32) -> Self {
        self.width = width;
        self
    }

    pub(crate) fn colour_or_pick(&self, index: usize) -> RGBColor {
        self.colour.unwrap_or_else(|| {
            let c = Palette99::pick(index).to_rgba();
            RGBColor(c.0, c.1, c.2)
        })
    }
}

/// A line chart.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct LineChart {
    /// Title above the chart (empty: none).
    pub caption: String,
    /// x axis description.
    pub x_desc: String,
    /// y axis description.
    pub y_desc: String,
    /// The curves.
    pub series: Vec<Series>,
    /// x range; default: the data's (padded).
    pub x_range: Option<(f64, f64)>,
    /// y range; default: the data's (padded).
    pub y_range: Option<(f64, f64)>,
}

/// Draws `chart` on `area` (a whole figure or one panel of it).
pub fn draw_line_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &LineChart,
    style: &Style,
) -> Result<(), FigureError> {
    register_fonts()?;
    let ranges = frame::ranges(
        &chart.series,
        chart.x_range,
        chart.y_range,
        "line chart",
        &chart.caption,
    )?;
    let caption = (!chart.caption.is_empty()).then_some(chart.caption.as_str());
    let mut ctx = frame::chart_on(area, caption, ranges, style)?;
    frame::draw_axes(&mut ctx, &chart.x_desc, &chart.y_desc, true, style)?;
    for (i, s) in chart.series.iter().enumerate() {
        let colour = s.colour_or_pick(i);
        let drawn = ctx
            .draw_series(LineSeries::new(
                s.points.iter().copied(),
                colour.stroke_width(s.width),
            ))
            .map_err(FigureError::draw)?;
        if !s.name.is_empty() {
            drawn.label(s.name.clone()).legend(move |(x, y)| {
                PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        }
    }
    frame::draw_legend(&mut ctx, &chart.series, style)
}
