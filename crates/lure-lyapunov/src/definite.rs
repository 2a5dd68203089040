//! Definiteness of symmetric matrices: Cholesky, Sylvester's leading minors, eigenvalue bounds.

use crate::error::LyapunovError;
use nalgebra::DMatrix;

/// The verdict on a symmetric matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct Definiteness {
    /// Whether a Cholesky factorisation $P = LL^T$ exists (the numerically sound test).
    pub positive_definite: bool,
    /// Leading principal minors $\det P_{1:k,1:k}$, $k = 1..n$ (Sylvester's criterion).
    pub leading_minors: Vec<f64>,
    /// Smallest eigenvalue.
    pub min_eigenvalue: f64,
    /// Largest eigenvalue.
    pub max_eigenvalue: f64,
}

/// Tests a symmetric matrix.
///
/// # Errors
/// [`LyapunovError::NotConverged`] if the bounded symmetric eigenvalue iteration fails.
pub fn definiteness(p: &DMatrix<f64>) -> Result<Definiteness, LyapunovError> {
    let n = p.nrows();
    let positive_definite = nalgebra::Cholesky::new(p.clone()).is_some();
    let leading_minors = (1..=n).map(|k| p.view((0, 0), (k, k)).into_owned().lu().determinant()).collect();
    let eig = nalgebra::SymmetricEigen::try_new(p.clone(), f64::EPSILON, 100 * n.max(1)).ok_or(
        LyapunovError::NotConverged { what: "the symmetric eigenvalue iteration", iterations: 100 * n.max(1) },
    )?;
    let min_eigenvalue = eig.eigenvalues.iter().copied().fold(f64::INFINITY, f64::min);
    let max_eigenvalue = eig.eigenvalues.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Ok(Definiteness {
        positive_definite: positive_definite && min_eigenvalue > 0.0,
        leading_minors,
        min_eigenvalue,
        max_eigenvalue,
    })
}

/// Whether every symmetric matrix $\begin{bmatrix}a & b\\ b & d\end{bmatrix}$ with entries in the
/// given intervals is negative definite: $a^{hi} < 0$, $d^{hi} < 0$ and
/// $a^{hi}d^{hi} > \max b^2$ (then $ad - b^2 > 0$ for every choice, since $|a| \ge |a^{hi}|$).
pub fn interval_negative_definite(a: lure_expr::Interval, b: lure_expr::Interval, d: lure_expr::Interval) -> bool {
    let b2 = b.lo.powi(2).max(b.hi.powi(2));
    a.hi < 0.0 && d.hi < 0.0 && a.hi * d.hi > b2
}
