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
    /// Switches accumulate (Zeno behaviour): the intervals between the latest switches
    /// decrease geometrically, with a limit point before the end time.
    #[error("switches accumulate near t = {time} (the last {count} switches, over {window:e} s, have intervals shrinking geometrically towards that limit point): Zeno behaviour")]
    Zeno {
        /// The estimated limit point of the switching instants.
        time: f64,
        /// How many switches were tested.
        count: usize,
        /// From the first of them to the limit point.
        window: f64,
    },
    /// The switches follow each other at the resolution of the time axis (an accumulation or
    /// a sliding motion the simulation cannot resolve).
    #[error("{count} switches within {window:e} s near t = {time}: the time axis cannot resolve them")]
    SwitchResolution {
        /// Where.
        time: f64,
        /// How many switches.
        count: usize,
        /// In how long a window.
        window: f64,
    },
    /// The switch budget was exhausted before the end time.
    #[error("switch budget exhausted: more than {max_switches} switches before t = {time}")]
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
