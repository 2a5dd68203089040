//! Errors of the `lure-phaseplane` crate.

use thiserror::Error;

/// What can go wrong in a phase-plane analysis.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PhaseError {
    /// An expression that does not parse or uses an unknown name.
    #[error("{field}: {source}")]
    Expr {
        /// `system.x1` or `system.x2`.
        field: &'static str,
        /// The parser's error.
        source: lure_expr::ExprError,
    },
    /// An invalid window.
    #[error("{field}: {reason}")]
    Window {
        /// `window.x1` or `window.x2`.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The field is not finite somewhere in the window.
    #[error("system.{field} evaluates to {value} at (x1, x2) = ({x1}, {x2}) in the window")]
    NotFinite {
        /// `x1` or `x2`.
        field: &'static str,
        /// Where.
        x1: f64,
        /// Where.
        x2: f64,
        /// The value.
        value: f64,
    },
    /// An integration failure.
    #[error(transparent)]
    Ode(#[from] lure_ode::OdeError),
    /// An invalid option.
    #[error("{field}: {reason}")]
    Invalid {
        /// The option.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
}
