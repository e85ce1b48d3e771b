//! Where a figure goes: a PNG file, or an in-memory RGB buffer (tests, embedding).

use crate::{register_fonts, FigureError};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// A drawing area of the bitmap backend, as [`save_png`] and [`render_rgb`] hand it out.
pub type BitmapArea<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Draws a figure of `size` pixels with `draw` (on a white background) and writes it as a
/// PNG file at `path`.
pub fn save_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&BitmapArea<'_>) -> Result<(), FigureError>,
) -> Result<(), FigureError> {
    register_fonts()?;
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(FigureError::draw)?;
    draw(&root)?;
    root.present()
        .map_err(|e| FigureError::Draw(format!("could not write {}: {e}", path.display())))
}

/// Draws a figure of `size` pixels with `draw` (on a white background) into memory: RGB,
/// 3 bytes per pixel, row-major from the top left.
pub fn render_rgb(
    size: (u32, u32),
    draw: impl FnOnce(&BitmapArea<'_>) -> Result<(), FigureError>,
) -> Result<Vec<u8>, FigureError> {
    register_fonts()?;
    let mut buf = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(FigureError::draw)?;
        draw(&root)?;
        root.present().map_err(FigureError::draw)?;
    }
    Ok(buf)
}
