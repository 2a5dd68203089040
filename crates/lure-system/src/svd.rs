//! Singular values by the one-sided Jacobi method (Hestenes, "Inversion of matrices by
//! biorthogonalization and related results", J. SIAM 6, 1958; Demmel & Veselić, "Jacobi's
//! method is more accurate than QR", SIAM J. Matrix Anal. Appl. 13, 1992), for complex
//! matrices.
//!
//! Used instead of nalgebra 0.33's bidiagonal SVD, which returns wrong singular values and
//! vectors on some rank-deficient matrices (a spectral projector with a zero first row
//! recomposed with a relative error of 0.16).

use nalgebra::DMatrix;
use num_complex::Complex64;

/// The thin SVD $A = U \Sigma V^H$ of a matrix with at least as many rows as columns:
/// `(sigma, U, V)`, $\sigma$ unsorted, in the order of the columns of $A$. Pairs of columns are
/// rotated until every pair is orthogonal to $\max(p\varepsilon, 10^{-15})$ relative, $p$ the
/// number of rows (at most 80 sweeps).
pub(crate) fn jacobi(a: DMatrix<Complex64>) -> (Vec<f64>, DMatrix<Complex64>, DMatrix<Complex64>) {
    jacobi_impl(a, true)
}

/// Rotates columns `i < j` of a column-major `p`-row buffer by the complex Jacobi rotation.
fn rotate(buf: &mut [Complex64], p: usize, i: usize, j: usize, c: f64, s: f64, e: Complex64) {
    let (left, right) = buf.split_at_mut(j * p);
    let ci = &mut left[i * p..(i + 1) * p];
    let cj = &mut right[..p];
    let ec = e.conj();
    for (x, y) in ci.iter_mut().zip(cj.iter_mut()) {
        let (xv, yv) = (*x, *y * ec);
        *x = xv * c - yv * s;
        *y = xv * s + yv * c;
    }
}

fn jacobi_impl(mut a: DMatrix<Complex64>, want_v: bool) -> (Vec<f64>, DMatrix<Complex64>, DMatrix<Complex64>) {
    let (p, q) = (a.nrows(), a.ncols());
    let mut v = if want_v { DMatrix::<Complex64>::identity(q, q) } else { DMatrix::zeros(0, 0) };
    let norm2 = |col: &[Complex64]| col.iter().map(|z| z.norm_sqr()).sum::<f64>();
    // Orthogonality below the rounding of the inner product (p eps) cannot be asked for.
    let tol = (p as f64 * f64::EPSILON).max(1e-15);
    for _sweep in 0..80 {
        let mut rotated = false;
        for i in 0..q {
            for j in i + 1..q {
                let buf = a.as_slice();
                let (ci, cj) = (&buf[i * p..(i + 1) * p], &buf[j * p..(j + 1) * p]);
                let alpha = norm2(ci);
                let beta = norm2(cj);
                let gamma: Complex64 = ci.iter().zip(cj).map(|(x, y)| x.conj() * y).sum();
                let g = gamma.norm();
                if alpha == 0.0 || beta == 0.0 || g <= tol * (alpha * beta).sqrt() || !g.is_finite() {
                    continue;
                }
                rotated = true;
                // Absorb the phase of gamma into column j, then a real rotation.
                let e = gamma / g;
                let zeta = (beta - alpha) / (2.0 * g);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                rotate(a.as_mut_slice(), p, i, j, c, s, e);
                if want_v {
                    rotate(v.as_mut_slice(), q, i, j, c, s, e);
                }
            }
        }
        if !rotated {
            break;
        }
    }
    let sigma: Vec<f64> = (0..q).map(|k| norm2(&a.as_slice()[k * p..(k + 1) * p]).sqrt()).collect();
    let mut u = a;
    for (k, &s) in sigma.iter().enumerate() {
        if s > 0.0 {
            u.column_mut(k).iter_mut().for_each(|z| *z /= s);
        }
    }
    (sigma, u, v)
}

/// The singular values of any matrix (of $A^H$ when $A$ is wide).
pub(crate) fn singular_values(a: DMatrix<Complex64>) -> Vec<f64> {
    let a = if a.nrows() < a.ncols() { a.adjoint() } else { a };
    jacobi_impl(a, false).0
}

/// Real matrices through the complex routine.
pub(crate) fn complexify(a: &DMatrix<f64>) -> DMatrix<Complex64> {
    a.map(|x| Complex64::new(x, 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recomposes_a_rank_deficient_projector() {
        // The projector onto the stable subspace of a triangular matrix (first row zero),
        // which nalgebra 0.33's SVD recomposes with a relative error of 0.16.
        let p = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0,
                0.0,
                0.0,
                0.0,
                1.0 / 6.0,
                1.0,
                0.0,
                0.0,
                1.0 / 30.0,
                0.2,
                0.0,
                0.0,
                0.269073536866261,
                0.14619519810524548,
                -0.7309759905262271,
                1.0,
            ],
        );
        let (s, u, v) = jacobi(complexify(&p));
        let r = &u
            * DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(4, s.iter().map(|&x| Complex64::new(x, 0.0))))
            * v.adjoint();
        assert!((r - complexify(&p)).norm() < 1e-14);
        // Rank 2: two singular values at rounding level.
        assert_eq!(s.iter().filter(|&&x| x > 1e-12).count(), 2);
        // sigma_1^2 + sigma_2^2 = ||P||_F^2.
        let f2: f64 = p.iter().map(|x| x * x).sum();
        approx::assert_abs_diff_eq!(s.iter().map(|x| x * x).sum::<f64>(), f2, epsilon = 1e-14 * f2);
    }
}
