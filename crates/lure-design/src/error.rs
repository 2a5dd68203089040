//! Errors of the `lure-design` crate.

use thiserror::Error;

/// What can go wrong in a design computation.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DesignError {
    /// A parameter out of range (names the parameter).
    #[error("{field} must be {requirement} (got {value})")]
    InvalidParameter {
        /// The parameter.
        field: &'static str,
        /// What it must be.
        requirement: &'static str,
        /// The value given.
        value: f64,
    },
    /// A vector of the wrong length.
    #[error("{field} has {got} entries but {expected} are needed")]
    Dimension {
        /// The argument.
        field: &'static str,
        /// Required length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// The plant does not have the structure the method needs (says which and why).
    #[error("plant: {0}")]
    Plant(String),
    /// A combination of options the method does not support (says which).
    #[error("{0}")]
    Unsupported(String),
    /// A simulated horizon longer than the step budget allows: refused before the simulation
    /// starts (see [`MAX_HORIZON_RADIANS`]).
    #[error("{field} = {value} s is more than the simulation's budget allows: at most {limit:.3e} s ({budget:e} of the loop's time scale {scale:.3e} s, from its fastest rate)", budget = MAX_HORIZON_RADIANS)]
    Horizon {
        /// The parameter.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The longest accepted horizon.
        limit: f64,
        /// The loop's time scale $1/\omega$.
        scale: f64,
    },
    /// An expression (e.g. a disturbance) did not parse.
    #[error("{field}: {message}")]
    Expression {
        /// The field holding the expression.
        field: &'static str,
        /// The parser's message.
        message: String,
    },
    /// The experiment or simulation did not reach a steady oscillation (says what happened).
    #[error("{0}")]
    NoOscillation(String),
    /// No operating point: Newton found no equilibrium with the output at the set point
    /// `sigma` (says why).
    #[error("range: no equilibrium with y1 = {sigma} in the window ({reason})")]
    NoEquilibrium {
        /// The set point.
        sigma: f64,
        /// What Newton's method met.
        reason: String,
    },
    /// The simulation failed.
    #[error("simulation: {0}")]
    Sim(#[from] lure_sim::SimError),
    /// The integrator failed.
    #[error("simulation: {0}")]
    Ode(#[from] lure_ode::OdeError),
    /// The linear-systems layer failed.
    #[error("plant: {0}")]
    Lti(#[from] lure_lti::LtiError),
    /// The describing-function layer failed.
    #[error("describing function: {0}")]
    Df(#[from] lure_descfn::DfError),
}

/// The longest simulated horizon, in units of the loop's fastest time scale $1/\omega$: the
/// integrator takes a few steps per radian of the fastest mode at most, so $\omega T \le 10^6$
/// keeps a design simulation within its step budget and within seconds.
pub const MAX_HORIZON_RADIANS: f64 = 1e6;

/// Refuses a horizon `t_end` longer than [`MAX_HORIZON_RADIANS`] times the time scale of the
/// fastest of `rates` (rad/s; non-finite and non-positive ones are ignored, and with none left
/// any horizon is accepted).
pub(crate) fn horizon(field: &'static str, t_end: f64, rates: &[f64]) -> Result<(), DesignError> {
    let w = rates.iter().copied().filter(|r| r.is_finite() && *r > 0.0).fold(0.0f64, f64::max);
    if w > 0.0 && t_end * w > MAX_HORIZON_RADIANS {
        return Err(DesignError::Horizon { field, value: t_end, limit: MAX_HORIZON_RADIANS / w, scale: 1.0 / w });
    }
    Ok(())
}

/// Checks that `v` is finite and positive.
pub(crate) fn positive(field: &'static str, v: f64) -> Result<f64, DesignError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(DesignError::InvalidParameter { field, requirement: "a finite number > 0", value: v })
    }
}

/// Checks that `v` is finite and non-negative.
pub(crate) fn non_negative(field: &'static str, v: f64) -> Result<f64, DesignError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(DesignError::InvalidParameter { field, requirement: "a finite number >= 0", value: v })
    }
}

/// Checks that `v` is finite.
pub(crate) fn finite(field: &'static str, v: f64) -> Result<f64, DesignError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(DesignError::InvalidParameter { field, requirement: "finite", value: v })
    }
}
