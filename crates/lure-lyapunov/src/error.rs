//! Errors of the `lure-lyapunov` crate.

use thiserror::Error;

/// What can go wrong in a Lyapunov computation.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LyapunovError {
    /// A matrix that is not square, or of the wrong size.
    #[error("{field} must be a square {expected}x{expected} matrix (got {rows}x{cols})")]
    Shape {
        /// The matrix (`a`, `q`, `p`).
        field: &'static str,
        /// Required dimension.
        expected: usize,
        /// Rows given.
        rows: usize,
        /// Columns given.
        cols: usize,
    },
    /// An empty matrix.
    #[error("{field} is empty")]
    Empty {
        /// The matrix.
        field: &'static str,
    },
    /// A NaN or infinite entry.
    #[error("{field}[{row}][{col}] is not a finite number ({value})")]
    NonFinite {
        /// The matrix.
        field: &'static str,
        /// Row.
        row: usize,
        /// Column.
        col: usize,
        /// Value.
        value: f64,
    },
    /// Q must be symmetric.
    #[error("{field} must be symmetric ({field}[{row}][{col}] = {a} but {field}[{col}][{row}] = {b})")]
    NotSymmetric {
        /// The matrix.
        field: &'static str,
        /// Row.
        row: usize,
        /// Column.
        col: usize,
        /// Entry (row, col).
        a: f64,
        /// Entry (col, row).
        b: f64,
    },
    /// $\lambda_i + \lambda_j \approx 0$ (continuous) or $\lambda_i\lambda_j \approx 1$ (discrete):
    /// the equation has no unique solution.
    #[error("the Lyapunov equation has no unique solution: eigenvalues {lambda_i} and {lambda_j} of A satisfy {relation} (distance {distance:e})")]
    Singular {
        /// One eigenvalue (as text, complex).
        lambda_i: String,
        /// The other.
        lambda_j: String,
        /// "l_i + l_j = 0" or "l_i l_j = 1".
        relation: &'static str,
        /// How close.
        distance: f64,
    },
    /// The bounded Schur or eigenvalue iteration did not converge.
    #[error("{what} did not converge within {iterations} iterations")]
    NotConverged {
        /// The algorithm.
        what: &'static str,
        /// Its bound.
        iterations: usize,
    },
    /// The solution exists but is not representable in double precision: an entry of $P$
    /// exceeds the largest double (A is closer to the singular condition than Q's size allows).
    #[error("the solution P overflows the range of doubles (A is too close to a singular Lyapunov operator for this Q: the smallest |l_i + l_j| or |l_i l_j - 1| is {distance:e})")]
    Overflow {
        /// The smallest distance of A's eigenvalue pairs to the singular condition.
        distance: f64,
    },
    /// A system or candidate function error.
    #[error("{0}")]
    Expr(#[from] lure_expr::ExprError),
    /// Bad input to a region-of-attraction or sign check, naming the field.
    #[error("{field}: {reason}")]
    Invalid {
        /// The field.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
}
