//! Heat maps: a value over a grid of two inputs, coloured with viridis, with a colour bar
//! (fuzzy control surfaces).

use crate::style::Style;
use crate::{frame, register_fonts, FigureError};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

/// Width of the colour bar's panel, right of the map (pixels).
const BAR_WIDTH: u32 = 120;

/// A value `z` over the grid `xs` x `ys`.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct HeatMap {
    /// Title above the map.
    pub caption: String,
    /// x axis description.
    pub x_desc: String,
    /// y axis description.
    pub y_desc: String,
    /// Colour bar description.
    pub z_desc: String,
    /// Grid points along x, increasing (two or more).
    pub xs: Vec<f64>,
    /// Grid points along y, increasing (two or more).
    pub ys: Vec<f64>,
    /// Values, row-major: `z[j * xs.len() + i]` is at `(xs[i], ys[j])`.
    pub z: Vec<f64>,
    /// The value range the colours span (viridis, low to high); values beyond it take the
    /// end colours, non-finite values the low one.
    pub range: (f64, f64),
}

impl HeatMap {
    fn check(&self) -> Result<(), FigureError> {
        let bad = |m: String| {
            Err(FigureError::Data(format!(
                "heat map `{}`: {m}",
                self.caption
            )))
        };
        if self.xs.len() < 2 || self.ys.len() < 2 {
            return bad("needs two or more grid points along each axis".into());
        }
        if self.z.len() != self.xs.len() * self.ys.len() {
            return bad(format!(
                "{} values for a {} x {} grid",
                self.z.len(),
                self.xs.len(),
                self.ys.len()
            ));
        }
        let (lo, hi) = self.range;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return bad(format!(
                "the range [{lo}, {hi}] must be finite with lo < hi"
            ));
        }
        Ok(())
    }

    fn colour(&self, v: f64) -> RGBColor {
        let (lo, hi) = self.range;
        let v = if v.is_finite() { v.clamp(lo, hi) } else { lo };
        ViridisRGB::get_color_normalized(v, lo, hi)
    }
}

/// Draws `map` on `area`: the map, and its colour bar in a panel on the right.
pub fn draw_heat_map<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    map: &HeatMap,
    style: &Style,
) -> Result<(), FigureError> {
    register_fonts()?;
    map.check()?;
    let (width, _) = area.dim_in_pixel();
    let (main, bar) = area.split_horizontally(width.saturating_sub(BAR_WIDTH));
    let (xs, ys) = (&map.xs, &map.ys);
    let (x0, x1) = (xs[0], xs[xs.len() - 1]);
    let (y0, y1) = (ys[0], ys[ys.len() - 1]);
    let mut chart = frame::chart_on(&main, Some(&map.caption), ((x0, x1), (y0, y1)), style)?;
    frame::draw_axes(&mut chart, &map.x_desc, &map.y_desc, false, style)?;
    let n = xs.len();
    let dx = (x1 - x0) / (n - 1) as f64;
    let dy = (y1 - y0) / (ys.len() - 1) as f64;
    chart
        .draw_series(ys.iter().enumerate().flat_map(|(j, &y)| {
            xs.iter().enumerate().map(move |(i, &x)| {
                Rectangle::new(
                    [
                        ((x - dx / 2.0).max(x0), (y - dy / 2.0).max(y0)),
                        ((x + dx / 2.0).min(x1), (y + dy / 2.0).min(y1)),
                    ],
                    map.colour(map.z[j * n + i]).filled(),
                )
            })
        }))
        .map_err(FigureError::draw)?;
    // The bar lines up with the map's plotting area: below the caption, above the x labels.
    let top = style.margin + style.caption + 4;
    let (lo, hi) = map.range;
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(top)
        .margin_bottom(style.margin + style.x_label_area)
        .margin_right(style.margin)
        .y_label_area_size(BAR_WIDTH / 2)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(FigureError::draw)?;
    // plotters' ab_glyph layout underestimates text width a little; long ticks keep the
    // right-aligned labels off the bar.
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .set_tick_mark_size(LabelAreaPosition::Left, 8)
        .y_desc(&map.z_desc)
        .label_style(style.tick_font())
        .axis_desc_style(style.label_font())
        .draw()
        .map_err(FigureError::draw)?;
    let steps = 200;
    cb.draw_series((0..steps).map(|k| {
        let a = lo + (hi - lo) * k as f64 / steps as f64;
        let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
        Rectangle::new([(0.0, a), (1.0, b)], map.colour(0.5 * (a + b)).filled())
    }))
    .map_err(FigureError::draw)?;
    Ok(())
}
