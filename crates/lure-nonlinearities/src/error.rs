//! Errors of the `lure-nonlinearities` crate.

use thiserror::Error;

/// A rejected element description. Every variant names the kind and the parameter.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum NlError {
    /// The kind is not in the catalogue.
    #[error("unknown nonlinearity kind `{0}` (known: saturation, deadzone, relay, backlash, coulomb, quantizer, square_law, cubic, custom)")]
    UnknownKind(String),
    /// A parameter the kind does not have.
    #[error("{kind}: unknown parameter `{param}` (parameters: {known})")]
    UnknownParameter {
        /// The element kind.
        kind: &'static str,
        /// The unknown name.
        param: String,
        /// The kind's parameters, comma separated.
        known: &'static str,
    },
    /// A required parameter is missing.
    #[error("{kind}: missing parameter `{param}`")]
    MissingParameter {
        /// The element kind.
        kind: &'static str,
        /// The missing parameter.
        param: &'static str,
    },
    /// A parameter given twice, or two parameters that exclude each other.
    #[error("{kind}: give only one of `{first}` and `{second}`")]
    Conflict {
        /// The element kind.
        kind: &'static str,
        /// One parameter.
        first: &'static str,
        /// The other.
        second: String,
    },
    /// A parameter outside its range (or NaN / infinite).
    #[error("{kind}: {param} must be {requirement} (got {value})")]
    InvalidValue {
        /// The element kind.
        kind: &'static str,
        /// The parameter.
        param: &'static str,
        /// What it must be, e.g. "> 0".
        requirement: &'static str,
        /// The given value.
        value: f64,
    },
    /// A parameter that must be a number was given as text, or the reverse.
    #[error("{kind}: {param} must be {expected} (got `{got}`)")]
    WrongType {
        /// The element kind.
        kind: &'static str,
        /// The parameter.
        param: String,
        /// "a number" or "a string".
        expected: &'static str,
        /// The given text.
        got: String,
    },
    /// The custom expression does not parse or uses a name other than `x`.
    #[error("custom: expr: {0}")]
    Expr(#[from] lure_expr::ExprError),
    /// The custom expression is not finite somewhere it was checked.
    #[error("custom: expr evaluates to {value} at x = {x}")]
    NotFinite {
        /// The input where it failed.
        x: f64,
        /// The value obtained.
        value: f64,
    },
    /// The inline form `kind(name=value, ...)` is malformed.
    #[error("cannot read element `{text}`: {reason}")]
    Inline {
        /// The text given.
        text: String,
        /// What is wrong.
        reason: &'static str,
    },
}
