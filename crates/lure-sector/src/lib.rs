//! Absolute stability of the Lur'e loop for every memoryless nonlinearity in a sector.
//!
//! | item | criterion |
//! |---|---|
//! | [`circle`] | $G_t = G/(1 + k_1G)$ Hurwitz and $1 + (k_2 - k_1)\operatorname{Re}G_t(j\omega) > 0$: for $0<k_1<k_2$, $G(j\omega)$ outside the disc on $[-1/k_1, -1/k_2]$ encircling it $P$ times; $k_1 = 0$: $\operatorname{Re}G > -1/k_2$, $G$ Hurwitz; $k_1 < 0 < k_2$: $G$ Hurwitz and inside the disc on $[-1/k_2, -1/k_1]$ (Zames 1966; Khalil, *Nonlinear Systems*, 3rd ed., Thm. 7.1) |
//! | [`popov`] | $\exists q \ge 0$: $\operatorname{Re}[(1 + j\omega q)G_t(j\omega)] + 1/(k_2 - k_1) > 0$ $\forall\omega$ (Popov 1961; Khalil Thm. 7.3) |
//! | [`hurwitz_interval`] | $\\{\kappa : D + \kappa N \text{ Hurwitz}\\}$ and its interval at 0, the Hurwitz (Aizerman) sector; [`hurwitz_sector`] its upper end |
//!
//! Every frequency-domain inequality is decided **exactly** for rational $G = N/D$: with
//! $N(j\omega)\overline{D(j\omega)} = P(\omega) + jQ(\omega)$ and $M = |D(j\omega)|^2$, each test is the
//! positivity of a rational function of $\omega$ on $(0, \infty)$, whose infimum is taken over the
//! real roots of its derivative's numerator (companion-matrix eigenvalues) and its limits at
//! $0^+$ and $\infty$ — never over a frequency grid. Plants with dead time are reported as not
//! applicable.
//!
//! Three things make the answers independent of the plant's time unit and order:
//! - the plant is rescaled to its own characteristic frequency by a power of two (exact) before
//!   any polynomial, root or crossing computation ([`scale`]); gains are invariant, frequencies
//!   and $q$ are mapped back;
//! - a plant given by its poles is kept factored ([`SectorPlant::from_zpk`], [`Factored`]):
//!   Hurwitz-ness of $G$ is read off the pole list, the closed loop $D + \kappa N$ is evaluated
//!   from the factors, and the real-axis crossings come from the phase;
//! - every closed-loop stability decision is a certified inclusion of the roots
//!   ([`stability`]), which says "undecided" rather than guess when a root is within rounding
//!   error of the imaginary axis, and the criteria are not computed when the expanded
//!   polynomials lose more than eight digits.
//!
//! Every verdict is checked before it is returned (the falsifier of [`criteria`]): a sector or
//! a `max_k2` a criterion claims must lie in an interval of stabilising constant gains, and
//! about seventy sampled gains across it must each give a certified Hurwitz closed loop;
//! otherwise the verdict is withheld and `falsified_by` names the gain.
//!
//! Verdicts are for the sector as given, with strict inequalities: the supremum `max_k2` itself
//! is not proved. For $k_2 = \infty$ a criterion counts as proving the sector when it proves
//! every finite $k_2$.

pub mod criteria;
pub mod factored;
pub mod gains;
pub mod plant;
pub mod rational;
pub mod scale;
pub mod stability;

pub use criteria::{
    analyse, circle, hurwitz_interval, hurwitz_sector, popov, popov_plot, CircleVerdict, PopovLine, PopovPoint,
    PopovVerdict, SectorBounds, SectorReport,
};
pub use factored::Factored;
pub use gains::{stabilising_gains, GainInterval, HurwitzSector};
pub use plant::SectorPlant;
pub use rational::{inf_on_half_line, Infimum};
pub use stability::Stability;

use thiserror::Error;

/// Errors of the sector analysis.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SectorError {
    /// A sector with $k_1 > k_2$, or NaN bounds.
    #[error("sector: {0}")]
    InvalidSector(String),
    /// A factored plant that is not a valid real, proper plant.
    #[error("plant: {0}")]
    InvalidPlant(String),
    /// The plant cannot be represented in its own time unit in double precision.
    #[error("plant: {0}")]
    BeyondRange(String),
    /// A computation that double precision (or its work budget) cannot settle.
    #[error("sector analysis: {0}")]
    Undecided(String),
    /// An error of the plant's polynomials.
    #[error(transparent)]
    Lti(#[from] lure_lti::LtiError),
}
