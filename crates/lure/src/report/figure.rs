//! A figure of a report.

/// An SVG figure with the file name the command line gives it.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File name, e.g. `nyquist.svg`.
    pub name: &'static str,
    /// The SVG document.
    pub svg: String,
}

impl Figure {
    pub(crate) fn new(name: &'static str, figure: &lure_plot::Figure) -> Self {
        Figure { name, svg: figure.to_svg() }
    }
}
