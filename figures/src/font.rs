//! The embedded font: DejaVu Sans (Bitstream Vera license, `fonts/DejaVuSans.LICENSE` in
//! this crate), registered with plotters as [`FAMILY`] so that no system font (and no
//! fontconfig) is ever looked up.

use crate::FigureError;
use plotters::style::FontStyle;
use std::sync::OnceLock;

/// The font family every figure uses; after [`register_fonts`] it is the embedded font.
pub const FAMILY: &str = "sans-serif";

static FONT: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// Registers the embedded font as [`FAMILY`] (normal style; bold and oblique fall back to
/// it). Idempotent and cheap after the first call; every `draw_*` function and
/// [`save_png`](crate::save_png) calls it.
pub fn register_fonts() -> Result<(), FigureError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE
        .get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok {
        Ok(())
    } else {
        Err(FigureError::Font)
    }
}
