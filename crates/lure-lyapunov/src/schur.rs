//! The real Schur form $A = UTU^T$ with a bounded iteration, and the eigenvalues from its
//! diagonal blocks.
//!
//! nalgebra's `try_schur`: Householder reduction to Hessenberg form, then Francis double-shift
//! QR with an explicit bound on the iterations (never the unbounded `schur()`).

use crate::error::LyapunovError;
use nalgebra::DMatrix;
use num_complex::Complex64;

/// Iteration bound per row for the Schur iteration.
const ITERATIONS_PER_ROW: usize = 100;

/// $U$ (orthogonal) and $T$ (quasi-upper-triangular) with $A = UTU^T$.
pub(crate) fn real_schur(a: &DMatrix<f64>) -> Result<(DMatrix<f64>, DMatrix<f64>), LyapunovError> {
    let n = a.nrows();
    let s = a
        .clone()
        .try_schur(f64::EPSILON, ITERATIONS_PER_ROW * n.max(1))
        .ok_or(LyapunovError::NotConverged { what: "the real Schur iteration", iterations: ITERATIONS_PER_ROW * n })?;
    Ok(s.unpack())
}

/// The eigenvalues of a quasi-triangular $T$, from its diagonal blocks (a $2\times2$ block
/// $\begin{bmatrix}a & b\\ c & d\end{bmatrix}$ has $\frac{a+d}{2} \pm \sqrt{(a-d)^2/4 + bc}$).
pub(crate) fn eigenvalues(t: &DMatrix<f64>) -> Vec<Complex64> {
    let n = t.nrows();
    let mut ev = Vec::with_capacity(n);
    let mut i = 0;
    while i < n {
        if i + 1 < n && t[(i + 1, i)] != 0.0 {
            let (a, b, c, d) = (t[(i, i)], t[(i, i + 1)], t[(i + 1, i)], t[(i + 1, i + 1)]);
            let mean = 0.5 * (a + d);
            let disc = 0.25 * (a - d) * (a - d) + b * c;
            if disc >= 0.0 {
                let s = disc.sqrt();
                ev.push(Complex64::new(mean + s, 0.0));
                ev.push(Complex64::new(mean - s, 0.0));
            } else {
                let s = (-disc).sqrt();
                ev.push(Complex64::new(mean, s));
                ev.push(Complex64::new(mean, -s));
            }
            i += 2;
        } else {
            ev.push(Complex64::new(t[(i, i)], 0.0));
            i += 1;
        }
    }
    ev
}
