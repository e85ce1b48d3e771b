//! Line charts: several named series over a shared x axis (torques against time,
//! tracking errors, convergence histories).

use crate::style::{padded_range, Style};
use crate::{register_fonts, FigureError};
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
    let all = || chart.series.iter().flat_map(|s| s.points.iter());
    let no_data = || {
        FigureError::Data(format!(
            "line chart `{}` has no finite point",
            chart.caption
        ))
    };
    let x = match chart.x_range {
        Some(r) => r,
        None => padded_range(all().map(|p| p.0)).ok_or_else(no_data)?,
    };
    let y = match chart.y_range {
        Some(r) => r,
        None => padded_range(all().map(|p| p.1)).ok_or_else(no_data)?,
    };
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(style.margin)
        .x_label_area_size(style.x_label_area)
        .y_label_area_size(style.y_label_area);
    if !chart.caption.is_empty() {
        builder.caption(&chart.caption, style.caption_font());
    }
    let mut ctx = builder
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(FigureError::draw)?;
    ctx.configure_mesh()
        .x_desc(&chart.x_desc)
        .y_desc(&chart.y_desc)
        .label_style(style.tick_font())
        .axis_desc_style(style.label_font())
        .draw()
        .map_err(FigureError::draw)?;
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
    if chart.series.iter().any(|s| !s.name.is_empty()) {
        ctx.configure_series_labels()
            .label_font(style.tick_font())
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(FigureError::draw)?;
    }
    Ok(())
}
