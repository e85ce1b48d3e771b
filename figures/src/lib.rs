//! cosim-figures: the figures of cosim, drawn with plotters in one style and with an
//! embedded font, so that they render the same on any machine, with or without fonts
//! installed.
//!
//! - [`font`]: the embedded font (DejaVu Sans, `fonts/` with its license), registered once
//!   as plotters' `sans-serif`.
//! - [`style`]: sizes, margins and text sizes shared by every figure.
//! - `frame` (crate-private): what every chart shares: its ranges, coordinate system in the
//!   style's margins, caption, axes and legend.
//! - [`line`](mod@line): several named series over a shared x axis (time series, tracking errors).
//! - [`scatter`]: points of one or more named sets (Pareto fronts).
//! - [`heat_map`]: a value over a grid of two inputs, with a colour bar (viridis).
//! - [`output`]: drawing a figure into a PNG file or an in-memory RGB buffer.
//! - [`error`]: why a figure could not be drawn, [`FigureError`].
//!
//! Every chart is drawn on a plotters drawing area (`draw_*` functions), so a figure can
//! hold several panels: split the area (`split_evenly`, `titled`) and draw one chart in
//! each.

pub mod error;
pub mod font;
mod frame;
pub mod heat_map;
pub mod line;
pub mod output;
pub mod scatter;
pub mod style;

pub use error::FigureError;
pub use font::{register_fonts, FAMILY};
pub use heat_map::{draw_heat_map, HeatMap};
pub use line::{draw_line_chart, LineChart, Series};
pub use output::{render_rgb, save_png};
pub use plotters;
pub use scatter::{draw_scatter, Scatter};
pub use style::Style;
