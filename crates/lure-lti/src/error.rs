//! Errors of the `lure-lti` crate.

use lure_numerics::schur::SchurError;
use thiserror::Error;

/// Everything that can go wrong when building or analysing a linear plant.
///
/// Each variant names the offending field (`num`, `den`, `zeros`, `poles`, `gain`, `delay`,
/// `frequency`) so that a front end can report it verbatim.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LtiError {
    /// A coefficient, root or gain is NaN or infinite.
    #[error("{field}[{index}] is not a finite number ({value})")]
    NonFinite {
        /// The field that holds the value.
        field: &'static str,
        /// Position of the value in its list (0 for a scalar).
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A coefficient list is empty.
    #[error("{field} is empty: give at least one coefficient")]
    Empty {
        /// The empty field.
        field: &'static str,
    },
    /// The denominator has no non-zero coefficient.
    #[error("den is identically zero")]
    ZeroDenominator,
    /// A complex zero or pole was given without its conjugate.
    #[error("{field}[{index}] is complex but its conjugate is missing (a real plant needs both)")]
    MissingConjugate {
        /// `zeros` or `poles`.
        field: &'static str,
        /// Position in the list.
        index: usize,
    },
    /// Dividing by the leading denominator coefficient overflows (coefficients spanning more
    /// than the floating-point range).
    #[error("{field} coefficients overflow when the denominator is made monic (leading coefficient of den too small)")]
    BadlyScaled {
        /// `num` or `den`.
        field: &'static str,
    },
    /// The gain of a zero–pole–gain plant is zero.
    #[error("gain must be non-zero")]
    ZeroGain,
    /// deg num > deg den: the plant is improper (not realisable, unbounded at high frequency).
    #[error(
        "improper transfer function: deg num = {num} > deg den = {den} (num must not have higher degree than den)"
    )]
    Improper {
        /// Degree of the numerator.
        num: usize,
        /// Degree of the denominator.
        den: usize,
    },
    /// The dead time is negative or not finite.
    #[error("delay must be a finite number >= 0 (got {0})")]
    InvalidDelay(f64),
    /// A frequency bound or sample count is not usable.
    #[error("{field} must be finite and > 0 (got {value})")]
    InvalidFrequency {
        /// The offending field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// The real Schur form ([`crate::schur`], from lure-numerics) failed: a non-square or
    /// non-finite matrix, the iteration reached its bound ($30\max(10, n)$ sweeps and deflation
    /// windows, [`crate::schur::iteration_bound`]), or the form overflows; the message is the
    /// [`SchurError`]'s.
    #[error(transparent)]
    Schur(#[from] SchurError),
    /// The eigenvalue iteration behind a root computation hit its iteration bound.
    #[error("polynomial root finding did not converge (degree {degree})")]
    RootsNotConverged {
        /// Degree of the polynomial.
        degree: usize,
    },
    /// The polynomial's roots are not all representable: their magnitudes span more than the
    /// range of doubles (e.g. $0.15625s^2 + 10^{183}s + 0.125$, roots near $10^{184}$ and
    /// $10^{-184}$, whose companion matrix overflows).
    #[error("the roots of the degree-{degree} polynomial span more than the range of double precision (coefficients from {min_coefficient:e} to {max_coefficient:e} in magnitude)")]
    RootsOutOfRange {
        /// Degree of the polynomial.
        degree: usize,
        /// Smallest non-zero coefficient magnitude.
        min_coefficient: f64,
        /// Largest coefficient magnitude.
        max_coefficient: f64,
    },
    /// The operation needs a delay-free (rational) plant.
    #[error("{operation} needs a rational plant without dead time")]
    DelayNotSupported {
        /// What was asked.
        operation: &'static str,
    },
    /// The expanded coefficients do not settle on which side of the imaginary axis a pole lies:
    /// its error bound ([`crate::Tf::pole_error_bounds`]) reaches the axis.
    #[error(
        "{field}: the poles of this expanded order-{order} polynomial are determined by its double-precision coefficients only to within {radius:.3e}, which does not settle their side of the imaginary axis (give the plant as zeros/poles/gain)"
    )]
    StabilityUndetermined {
        /// `den` (or `num` for zeros).
        field: &'static str,
        /// Degree of the polynomial.
        order: usize,
        /// The largest error bound of its roots.
        radius: f64,
    },
    /// The frequency range holds more crossings than can be listed (a dead time much longer than
    /// $1/\omega_{\max}$ gives about $\omega_{\max}T/\pi$ of them).
    #[error(
        "with the dead time, G(jw) crosses the real axis about {estimate:.3e} times below {max_frequency:e} rad/s, more than the {limit} lure examines: shorten plant.delay, or give `lure plant` a lower --max-frequency"
    )]
    TooManyCrossings {
        /// The upper frequency of the search.
        max_frequency: f64,
        /// Estimated number of crossings below it.
        estimate: f64,
        /// The most that are listed.
        limit: usize,
    },
    /// The crossing search reached its bound on subdivisions without settling every interval.
    #[error("the crossing search did not settle below max_frequency = {max_frequency:e} rad/s within its bound")]
    CrossingSearchExhausted {
        /// The upper frequency of the search.
        max_frequency: f64,
    },
}
