//! The linear part of the loop: $\dot x = Ax + Bu$ for a scalar input, and the rational part
//! of a plant with dead time.

use crate::error::{PlantError, SimError};
use nalgebra::{DMatrix, DVector};

/// $\dot x = Ax + bu$ into `out` (the first `x.len()` entries), each row summed from $b_iu$
/// then over $j$ in order (the one evaluation of the plant's rate for every simulation here).
pub fn linear_rate(a: &DMatrix<f64>, b: &DVector<f64>, x: &[f64], u: f64, out: &mut [f64]) {
    let n = x.len();
    for i in 0..n {
        let mut v = b[i] * u;
        for j in 0..n {
            v += a[(i, j)] * x[j];
        }
        out[i] = v;
    }
}

/// $c^T(Ax + bu)$: the rate of the output $c^Tx$, each row of $Ax + bu$ summed as in
/// [`linear_rate`].
pub fn output_rate(a: &DMatrix<f64>, b: &DVector<f64>, c: impl Fn(usize) -> f64, x: &[f64], u: f64) -> f64 {
    let n = x.len();
    let mut s = 0.0;
    for i in 0..n {
        let mut ax = b[i] * u;
        for j in 0..n {
            ax += a[(i, j)] * x[j];
        }
        s += c(i) * ax;
    }
    s
}

/// The rational part of $G = (N/D)e^{-sL}$ ([`lure_lti::Tf::rational_part`]), which must be
/// strictly proper.
///
/// # Errors
/// [`PlantError::Realisation`] for invalid coefficients, [`PlantError::NotStrictlyProper`].
pub fn strictly_proper_part(g: &lure_lti::Tf) -> Result<lure_lti::Tf, SimError> {
    let rational = g.rational_part().map_err(PlantError::from)?;
    if rational.relative_degree() == 0 {
        return Err(PlantError::NotStrictlyProper.into());
    }
    Ok(rational)
}
