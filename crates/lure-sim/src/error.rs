//! Errors of the `lure-sim` crate.

use thiserror::Error;

/// What can go wrong in a simulation.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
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
    /// A state vector of the wrong length.
    #[error("{field} has {got} entries but the system has {expected} states")]
    Dimension {
        /// The argument.
        field: &'static str,
        /// Required length.
        expected: usize,
        /// Given length.
        got: usize,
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
    /// Switches accumulate (Zeno behaviour).
    #[error("switches accumulate near t = {time} ({count} switches within {window:e} s): Zeno behaviour")]
    Zeno {
        /// Where.
        time: f64,
        /// How many switches.
        count: usize,
        /// In how long a window.
        window: f64,
    },
    /// The switch budget was exhausted.
    #[error("more than {max_switches} switches before t = {time}")]
    TooManySwitches {
        /// The budget.
        max_switches: usize,
        /// Where it ran out.
        time: f64,
    },
    /// The plant cannot be simulated in this loop.
    #[error("{0}")]
    Plant(String),
    /// A periodic-orbit computation failed.
    #[error("{0}")]
    Orbit(String),
}
