//! Errors of the `lure-descfn` crate.

use thiserror::Error;

/// What can go wrong in a describing-function computation.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DfError {
    /// An amplitude that is not a finite positive number.
    #[error("amplitude must be a finite number > 0 (got {0})")]
    InvalidAmplitude(f64),
    /// `--method analytic` for an element without a closed form.
    #[error("no closed-form describing function for a `{0}` element (use the numeric method)")]
    NoClosedForm(&'static str),
    /// An error from the linear plant.
    #[error(transparent)]
    Lti(#[from] lure_lti::LtiError),
    /// A bounded iteration that did not converge.
    #[error("{what} did not converge within {iterations} iterations")]
    NotConverged {
        /// The algorithm.
        what: &'static str,
        /// Its bound.
        iterations: usize,
    },
    /// A computation that needs a memoryless element (the dual-input describing function).
    #[error("the dual-input describing function needs a memoryless element (got `{0}` with memory)")]
    NotMemoryless(&'static str),
    /// The numeric method integrates piece by piece between the element's breakpoints; a
    /// quantiser with more levels below the amplitude than [`crate::numeric::MAX_PIECES`] is
    /// refused (the closed form, the default method, has no such limit).
    #[error("the numeric method integrates between breakpoints: the element has about {pieces:.3e} below the amplitude, more than {limit} (use the analytic method)")]
    TooManyPieces {
        /// The breakpoints below the amplitude.
        pieces: f64,
        /// The limit.
        limit: usize,
    },
    /// The computation produced a non-finite number.
    #[error("{0} produced a non-finite value")]
    NonFinite(&'static str),
}
