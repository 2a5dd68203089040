//! Errors of the `lure-ode` crate.

use thiserror::Error;

/// What can go wrong in an integration.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OdeError {
    /// An option out of range (names the option).
    #[error("{field} must be {requirement} (got {value})")]
    InvalidOption {
        /// The option.
        field: &'static str,
        /// What it must be.
        requirement: &'static str,
        /// The value given.
        value: f64,
    },
    /// The step size fell below the resolution of the time axis.
    #[error("step size too small at t = {time} (stiff or singular problem)")]
    StepSizeTooSmall {
        /// Where it happened.
        time: f64,
    },
    /// The step budget was exhausted.
    #[error("more than {max_steps} steps before t = {time}")]
    TooManySteps {
        /// The budget.
        max_steps: usize,
        /// Where it ran out.
        time: f64,
    },
    /// The state became non-finite or exceeded the divergence bound.
    #[error("the solution diverges (|x| > {bound:e} at t = {time})")]
    Diverged {
        /// Where.
        time: f64,
        /// The bound.
        bound: f64,
    },
}
