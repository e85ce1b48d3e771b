//! The look shared by every figure: size, margins, text sizes, label areas.

use crate::font::FAMILY;
use plotters::style::{FontDesc, IntoFont};

/// Size, margins and text sizes of a figure (pixels).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Style {
    /// Width and height of the whole figure. Default 800 x 600.
    pub size: (u32, u32),
    /// Margin around each chart. Default 12.
    pub margin: u32,
    /// Caption (chart title) text size. Default 26.
    pub caption: u32,
    /// Axis description text size. Default 16.
    pub label: u32,
    /// Tick label text size. Default 16.
    pub tick: u32,
    /// Height of the x label area. Default 45.
    pub x_label_area: u32,
    /// Width of the y label area. Default 55.
    pub y_label_area: u32,
}

impl Default for Style {
    fn default() -> Self {
        Style {
            size: (800, 600),
            margin: 12,
            caption: 26,
            label: 16,
            tick: 16,
            x_label_area: 45,
            y_label_area: 55,
        }
    }
}

impl Style {
    /// The same style at another size.
    #[must_use]
    pub fn with_size(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self
    }

    /// The caption font.
    pub fn caption_font(&self) -> FontDesc<'static> {
        (FAMILY, self.caption).into_font()
    }

    /// The axis-description font.
    pub fn label_font(&self) -> FontDesc<'static> {
        (FAMILY, self.label).into_font()
    }

    /// The tick-label font.
    pub fn tick_font(&self) -> FontDesc<'static> {
        (FAMILY, self.tick).into_font()
    }
}

/// `[lo, hi]` of the finite values, padded by 5 % (at least `1e-9`), or `None` if there is
/// no finite value.
pub(crate) fn padded_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return None;
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    Some((lo - pad, hi + pad))
}
