//! Absolute stability of the Lur'e loop for every memoryless nonlinearity in a sector.
//!
//! | item | criterion |
//! |---|---|
//! | [`circle`] | $0<k_1<k_2$: $G(j\omega)$ outside the disc on $[-1/k_1, -1/k_2]$, encircling it $P$ times; $k_1 = 0$: $\operatorname{Re}G > -1/k_2$; $k_1 < 0 < k_2$: inside the disc (Zames 1966; Khalil, *Nonlinear Systems*, Thm. 7.1) |
//! | [`popov`] | $\exists q \ge 0$: $\operatorname{Re}[(1 + j\omega q)G(j\omega)] + 1/k > 0$ $\forall\omega$ (Popov 1961; Khalil Thm. 7.3) |
//! | [`hurwitz_sector`] | $\sup\{k : D + \kappa N \text{ Hurwitz } \forall \kappa\in(0, k)\}$ (the Aizerman sector) |
//!
//! Every frequency-domain inequality is decided **exactly** for rational $G = N/D$: with
//! $N(j\omega)\overline{D(j\omega)} = P(\omega) + jQ(\omega)$ and $M = |D(j\omega)|^2$, each test is the
//! positivity of a rational function of $\omega$ on $(0, \infty)$, whose infimum is taken over the
//! real roots of its derivative's numerator (companion-matrix eigenvalues) and its limits at
//! $0^+$ and $\infty$ — never over a frequency grid. Plants with dead time are reported as not
//! applicable.
//!
//! Verdicts are for the sector as given, with strict inequalities: the supremum `max_k2` itself
//! is not proved. For $k_2 = \infty$ a criterion counts as proving the sector when it proves
//! every finite $k_2$.

pub mod criteria;
pub mod rational;

pub use criteria::{
    circle, hurwitz_sector, popov, popov_plot, CircleVerdict, PopovLine, PopovPoint, PopovVerdict, SectorBounds,
};
pub use rational::{inf_on_half_line, Infimum};

use thiserror::Error;

/// Errors of the sector analysis.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SectorError {
    /// A sector with $k_1 > k_2$, or NaN bounds.
    #[error("sector: {0}")]
    InvalidSector(String),
    /// An error of the plant's polynomials.
    #[error(transparent)]
    Lti(#[from] lure_lti::LtiError),
}
