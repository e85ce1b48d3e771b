//! Why a figure could not be drawn.

/// Why a figure could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// plotters failed to draw (the backend, e.g. the PNG file could not be written).
    #[error("drawing failed: {0}")]
    Draw(String),
    /// The embedded font was refused (a broken build: the font file is part of the crate).
    #[error("the embedded font could not be loaded; the cosim-figures build is broken")]
    Font,
    /// The data cannot make this figure (empty, mismatched lengths, non-finite ranges).
    #[error("bad figure data: {0}")]
    Data(String),
}

impl FigureError {
    /// A plotters drawing error as a [`FigureError::Draw`].
    pub fn draw(e: impl std::fmt::Display) -> Self {
        FigureError::Draw(e.to_string())
    }
}
