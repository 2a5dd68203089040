//! The errors of this crate: every one names the offending field (`x2`, `u1`, `y1`, a
//! parameter, a window side) and the value or expression at fault.

use lure_expr::ExprError;
use thiserror::Error;

/// Why a system, a window, a point or a request was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SystemError {
    /// A system needs at least one state.
    #[error("a system needs at least one state equation (x1 = ...)")]
    NoStates,
    /// More states, inputs or outputs than the documented limit.
    #[error("{what}: {count} given, at most {max} are supported")]
    TooLarge {
        /// `states`, `inputs` or `outputs`.
        what: &'static str,
        /// How many were given.
        count: usize,
        /// The limit ([`crate::MAX_STATES`], [`crate::MAX_INPUTS`], [`crate::MAX_OUTPUTS`]).
        max: usize,
    },
    /// An expression that does not parse or names an unknown variable.
    #[error("{field}: {source}")]
    Expression {
        /// The equation: `x2` (its right-hand side $f_2$) or `y1` (the output $h_1$).
        field: String,
        /// The parser's error, which names the position or the unknown name.
        source: ExprError,
    },
    /// A parameter name that clashes with a variable, a constant or a function, or is not
    /// an identifier.
    #[error("parameter `{name}`: {reason}")]
    BadParameter {
        /// The name as given.
        name: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A value that must be finite is NaN or infinite.
    #[error("{field} = {value}: must be a finite number")]
    NonFinite {
        /// The field: `u1` (a nominal input), a parameter name, `window x2`, `x3` of a point.
        field: String,
        /// The value given.
        value: f64,
    },
    /// A list of the wrong length.
    #[error("{field}: {got} values given, {expected} expected")]
    WrongCount {
        /// `window`, `x` (a point), `u` (an input value), `outputs`.
        field: &'static str,
        /// The length required.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A window side with `lo >= hi` (an empty or degenerate interval).
    #[error("window {field} = [{lo}, {hi}]: needs lo < hi")]
    EmptyWindow {
        /// The state, `x1` ... `xn`.
        field: String,
        /// Lower bound given.
        lo: f64,
        /// Upper bound given.
        hi: f64,
    },
    /// Equilibria of a system whose right-hand side depends on the time `t`.
    #[error("{field} depends on the time t: equilibria are defined for autonomous systems only")]
    TimeDependent {
        /// The first equation that uses `t`.
        field: String,
    },
    /// A work budget of zero boxes.
    #[error("max_boxes = 0: the search needs a positive budget")]
    ZeroBudget,
    /// A numerical step that did not produce finite numbers (the Jacobian at the point, say).
    #[error("{what} is not finite at the point")]
    NotFinite {
        /// What was computed (`the Jacobian A`, `f(x, u)`).
        what: &'static str,
    },
    /// An eigenvalue computation that did not converge within its iteration bound.
    #[error("the eigenvalue iteration on {what} did not converge")]
    EigenNotConverged {
        /// The matrix (`A`).
        what: &'static str,
    },
    /// The transfer function could not be formed.
    #[error("transfer function: {0}")]
    TransferFunction(#[from] lure_lti::LtiError),
    /// A simulation option that is not a finite number $> 0$.
    #[error("{field} must be {requirement} (got {value})")]
    InvalidOption {
        /// `t_end`, `dt`, `rtol` or `atol`.
        field: &'static str,
        /// What it must be.
        requirement: &'static str,
        /// The value given.
        value: f64,
    },
    /// The integration of a simulation failed.
    #[error("integration: {0}")]
    Integration(#[from] lure_ode::OdeError),
}
