//! SVG figures for lure. Each figure is first built as data ([`Figure`]: ranges, polylines,
//! markers, labels) from an analysis result, then rendered by [`Figure::to_svg`] — a small
//! deterministic SVG writer (no system libraries, no fonts needed to produce the file).
//!
//! | figure | content |
//! |---|---|
//! | [`nyquist_with_locus`] | $G(j\omega)$, $-1/N(A)$ with amplitude ticks, predicted cycles |
//! | [`time_response`] | $e$, $u$, $y$ against $t$ |
//! | [`state_panels`], [`state_response_svg`] | every state of an $n$-state response against $t$, and the projections on $(x_1, x_2)$, $(x_1, x_3)$, $(x_2, x_3)$ |
//! | [`phase_portrait`] | trajectories with arrows, separatrices, nullclines, limit cycles, equilibria by kind |
//! | [`poincare_section`] | a forced system's stroboscopic points, its periodic orbits and their fixed points of $P^k$ by stability |
//! | [`circle_plot`] | $G(j\omega)$ and the circle criterion's disc |
//! | [`popov_plot`] | $(\operatorname{Re}G, \omega\operatorname{Im}G)$ and the Popov line |

pub mod figures;
pub mod svg;

/// A figure that cannot be drawn from its parameters (names the parameter).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    /// A parameter out of range.
    #[error("{field} must be {requirement} (got {value})")]
    InvalidParameter {
        /// The parameter.
        field: &'static str,
        /// What it must be.
        requirement: &'static str,
        /// The value given.
        value: f64,
    },
}

pub use figures::{
    circle_plot, lines, locus_points, nyquist_compensated, nyquist_with_locus, phase_portrait, poincare_section,
    popov_plot, state_panels, state_response_svg, time_response, Series,
};
pub use svg::{ticks, Figure, Item, Shape, Style};
