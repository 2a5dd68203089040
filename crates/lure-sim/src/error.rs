//! Errors of the `lure-sim` crate.

use lure_lti::LtiError;
use lure_ode::OdeError;
use thiserror::Error;

/// Why a plant cannot be simulated in the loop.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlantError {
    /// The plant has dead time where only rational plants are simulated.
    #[error("simulation of plants with dead time is not supported")]
    DeadTime,
    /// A direct feed-through: the loop $u = f(r - y)$ would be algebraic.
    #[error("the plant is biproper (direct feed-through): the loop u = f(r - y) would be algebraic; use a strictly proper plant")]
    Biproper,
    /// The rational part of the plant is not strictly proper.
    #[error("the plant must be strictly proper")]
    NotStrictlyProper,
    /// The realisation is not observable, so no state has the requested initial output.
    #[error("the plant realisation is not observable (cancelling pole and zero?): cannot set y(0)")]
    Unobservable,
    /// The plant's realisation or frequency scale could not be computed.
    #[error("{0}")]
    Realisation(#[from] LtiError),
}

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
    /// The integrator failed (step size, step budget, divergence); its invalid options are
    /// reported as [`SimError::InvalidOption`].
    #[error(transparent)]
    Ode(OdeError),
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
    Plant(#[from] PlantError),
    /// An actuator delay with a boundary-layer law (simulated exactly for relay laws only).
    #[error(
        "an actuator delay is simulated exactly for relay laws only; model the boundary-layer actuator by its lag"
    )]
    DelayedBoundaryLayer,
    /// A relay history given for a law other than a relay.
    #[error("a relay history needs a relay law")]
    HistoryWithoutRelay,
}

impl SimError {
    /// The integrator's divergence error at `time` past `bound`.
    pub fn diverged(time: f64, bound: f64) -> Self {
        SimError::Ode(OdeError::Diverged { time, bound })
    }

    /// Whether this is the integrator's (or a run's own) divergence.
    pub fn is_divergence(&self) -> bool {
        matches!(self, SimError::Ode(OdeError::Diverged { .. }))
    }
}

impl From<OdeError> for SimError {
    fn from(err: OdeError) -> Self {
        match err {
            OdeError::InvalidOption { field, requirement, value } => {
                SimError::InvalidOption { field, requirement, value }
            }
            other => SimError::Ode(other),
        }
    }
}

impl From<LtiError> for SimError {
    fn from(err: LtiError) -> Self {
        SimError::Plant(PlantError::Realisation(err))
    }
}

/// `v` if it is finite and positive, else [`SimError::InvalidOption`] naming `field`.
///
/// # Errors
/// A non-finite or non-positive `v`.
pub fn positive(field: &'static str, v: f64) -> Result<f64, SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(SimError::InvalidOption { field, requirement: "a finite number > 0", value: v })
    }
}

/// `v` if it is finite and non-negative, else [`SimError::InvalidOption`] naming `field`.
///
/// # Errors
/// A non-finite or negative `v`.
pub fn non_negative(field: &'static str, v: f64) -> Result<f64, SimError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(SimError::InvalidOption { field, requirement: "a finite number >= 0", value: v })
    }
}
