//! The Lyapunov equations $A^TP + PA = -Q$ and $A^TPA - P = -Q$.
//!
//! # Method
//! Bartels & Stewart (*Solution of the matrix equation AX + XB = C*, CACM 15, 1972): reduce
//! $A = UTU^T$ to real Schur form (quasi-upper-triangular $T$ with $1\times1$ and $2\times2$
//! blocks; nalgebra's `try_schur` with an explicit iteration bound), transform
//! $C = U^TQU$, and solve $T^TX + XT = -C$ for $X = U^TPU$ block column by block column:
//! for block column $j$, with $R = -C_{:,j} - \sum_{l<j} X_{:,l}T_{lj}$, forward substitution
//! over block rows $i$ solves the small Sylvester equations
//! $T_{ii}^TX_{ij} + X_{ij}T_{jj} = R_i - \sum_{k<i}T_{ki}^TX_{kj}$ (at most $4\times4$ linear
//! systems, Gaussian elimination with partial pivoting). The discrete equation is handled the
//! same way with $T_{ii}^TX_{ij}T_{jj} - X_{ij}$. The cost is $O(n^3)$.
//!
//! The equation has a unique solution iff $\lambda_i + \lambda_j \ne 0$ for all eigenvalues of
//! $A$ (discrete: $\lambda_i\lambda_j \ne 1$); the closest pair is checked before solving and
//! reported as [`LyapunovError::Singular`].

use crate::error::LyapunovError;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

/// Which Lyapunov equation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// $A^TP + PA = -Q$.
    Continuous,
    /// $A^TPA - P = -Q$.
    Discrete,
}

/// A solution with its quality measures.
#[derive(Debug, Clone, PartialEq)]
pub struct LyapunovSolution {
    /// $P$ (symmetric).
    pub p: DMatrix<f64>,
    /// Normalised residual $\|A^TP + PA + Q\|_F / (2\|A\|_F\|P\|_F + \|Q\|_F)$ (discrete:
    /// $\|A^TPA - P + Q\|_F / (\|A\|_F^2\|P\|_F + \|P\|_F + \|Q\|_F)$).
    pub residual: f64,
    /// Estimate of $\operatorname{sep}(A^T, -A) = \min_{\|X\|_F=1}\|A^TX + XA\|_F$: the smaller of
    /// $\min|\lambda_i + \lambda_j|$ and $\|Q\|_F/\|P\|_F$ (both upper bounds of sep).
    pub sep: f64,
    /// First-order bound on the absolute error of $P$ in the Frobenius norm,
    /// $\|R\|_F/\operatorname{sep}$ with $R$ the unnormalised residual.
    pub error_bound: f64,
    /// Eigenvalues of $A$.
    pub eigenvalues: Vec<Complex64>,
    /// Whether every eigenvalue is strictly inside the stability region (left half-plane, or
    /// unit disc for the discrete equation).
    pub a_stable: bool,
}

/// Iteration bound per row for the Schur iteration.
const SCHUR_ITERATIONS_PER_ROW: usize = 100;

/// Checks that `m` is square of size `n` (if given) and finite.
pub fn check_matrix(field: &'static str, m: &DMatrix<f64>, n: Option<usize>) -> Result<(), LyapunovError> {
    if m.nrows() == 0 || m.ncols() == 0 {
        return Err(LyapunovError::Empty { field });
    }
    let expected = n.unwrap_or(m.nrows());
    if m.nrows() != expected || m.ncols() != expected {
        return Err(LyapunovError::Shape { field, expected, rows: m.nrows(), cols: m.ncols() });
    }
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            if !m[(i, j)].is_finite() {
                return Err(LyapunovError::NonFinite { field, row: i, col: j, value: m[(i, j)] });
            }
        }
    }
    Ok(())
}

/// Checks symmetry to rounding ($|q_{ij} - q_{ji}| \le 10^{-12}\max|q|$).
pub fn check_symmetric(field: &'static str, m: &DMatrix<f64>) -> Result<(), LyapunovError> {
    let scale = m.amax();
    for i in 0..m.nrows() {
        for j in 0..i {
            if (m[(i, j)] - m[(j, i)]).abs() > 1e-12 * scale {
                return Err(LyapunovError::NotSymmetric { field, row: i, col: j, a: m[(i, j)], b: m[(j, i)] });
            }
        }
    }
    Ok(())
}

/// Solves $A^TP + PA = -Q$.
///
/// # Errors
/// Shape, finiteness and symmetry errors naming `a` or `q`; [`LyapunovError::Singular`] when
/// $\lambda_i + \lambda_j \approx 0$; [`LyapunovError::NotConverged`] if the Schur iteration hits
/// its bound.
pub fn solve_continuous(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<LyapunovSolution, LyapunovError> {
    solve(a, q, Kind::Continuous)
}

/// Solves $A^TPA - P = -Q$.
///
/// # Errors
/// As [`solve_continuous`], with the condition $\lambda_i\lambda_j \approx 1$.
pub fn solve_discrete(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<LyapunovSolution, LyapunovError> {
    solve(a, q, Kind::Discrete)
}

fn fmt_c(z: Complex64) -> String {
    if z.im == 0.0 {
        format!("{}", z.re)
    } else {
        format!("{}{:+}j", z.re, z.im)
    }
}

/// Solves the equation of the given kind.
///
/// # Errors
/// See [`solve_continuous`].
pub fn solve(a: &DMatrix<f64>, q: &DMatrix<f64>, kind: Kind) -> Result<LyapunovSolution, LyapunovError> {
    check_matrix("a", a, None)?;
    let n = a.nrows();
    check_matrix("q", q, Some(n))?;
    check_symmetric("q", q)?;
    let schur = a.clone().try_schur(f64::EPSILON, SCHUR_ITERATIONS_PER_ROW * n).ok_or(LyapunovError::NotConverged {
        what: "the real Schur iteration",
        iterations: SCHUR_ITERATIONS_PER_ROW * n,
    })?;
    let eig: Vec<Complex64> = schur.complex_eigenvalues().iter().copied().collect();
    let (u, t) = schur.unpack();
    let anorm = a.norm();
    // Uniqueness: closest pair to the singular relation.
    let mut worst = (f64::INFINITY, 0, 0);
    for i in 0..n {
        for j in i..n {
            let d = match kind {
                Kind::Continuous => (eig[i] + eig[j]).norm(),
                Kind::Discrete => (eig[i] * eig[j] - 1.0).norm(),
            };
            if d < worst.0 {
                worst = (d, i, j);
            }
        }
    }
    let scale = match kind {
        Kind::Continuous => anorm.max(f64::MIN_POSITIVE),
        Kind::Discrete => 1.0 + anorm * anorm,
    };
    if worst.0 <= 1e3 * (n as f64) * f64::EPSILON * scale {
        return Err(LyapunovError::Singular {
            lambda_i: fmt_c(eig[worst.1]),
            lambda_j: fmt_c(eig[worst.2]),
            relation: if kind == Kind::Continuous { "l_i + l_j = 0" } else { "l_i l_j = 1" },
            distance: worst.0,
        });
    }
    let c = u.transpose() * q * &u;
    let x = solve_quasi_triangular(&t, &c, kind)?;
    let mut p = &u * x * u.transpose();
    // Symmetrise (the exact solution is symmetric).
    let pt = p.transpose();
    p = (&p + pt) * 0.5;
    let r = match kind {
        Kind::Continuous => a.transpose() * &p + &p * a + q,
        Kind::Discrete => a.transpose() * &p * a - &p + q,
    };
    let pn = p.norm();
    let qn = q.norm();
    let residual = match kind {
        Kind::Continuous => r.norm() / (2.0 * anorm * pn + qn),
        Kind::Discrete => r.norm() / (anorm * anorm * pn + pn + qn),
    };
    let sep = worst.0.min(if pn > 0.0 { qn / pn } else { f64::INFINITY });
    let error_bound = r.norm() / sep;
    let a_stable = match kind {
        Kind::Continuous => eig.iter().all(|z| z.re < 0.0),
        Kind::Discrete => eig.iter().all(|z| z.norm() < 1.0),
    };
    Ok(LyapunovSolution { p, residual, sep, error_bound, eigenvalues: eig, a_stable })
}

/// Block boundaries of a quasi-upper-triangular matrix: start index and size of each block.
fn blocks(t: &DMatrix<f64>) -> Vec<(usize, usize)> {
    let n = t.nrows();
    let mut b = Vec::new();
    let mut i = 0;
    while i < n {
        if i + 1 < n && t[(i + 1, i)] != 0.0 {
            b.push((i, 2));
            i += 2;
        } else {
            b.push((i, 1));
            i += 1;
        }
    }
    b
}

/// Solves $T^TX + XT = -C$ (continuous) or $T^TXT - X = -C$ (discrete) for quasi-upper-
/// triangular $T$.
fn solve_quasi_triangular(t: &DMatrix<f64>, c: &DMatrix<f64>, kind: Kind) -> Result<DMatrix<f64>, LyapunovError> {
    let n = t.nrows();
    let bl = blocks(t);
    let mut x = DMatrix::<f64>::zeros(n, n);
    for &(j0, q) in &bl {
        // R = -C[:, j] - sum_{l<j} X[:, l] T[l, j]   (continuous)
        // R = -C[:, j] - T^T (sum_{l<j} X[:, l] T[l, j])   (discrete)
        let mut s = DMatrix::<f64>::zeros(n, q);
        if j0 > 0 {
            let xl = x.columns(0, j0);
            let tl = t.view((0, j0), (j0, q));
            s = xl * tl;
        }
        let mut r = -c.columns(j0, q).into_owned();
        match kind {
            Kind::Continuous => r -= &s,
            Kind::Discrete => r -= t.transpose() * &s,
        }
        let tjj = t.view((j0, j0), (q, q)).into_owned();
        for &(i0, p) in &bl {
            let tii = t.view((i0, i0), (p, p)).into_owned();
            let rhs = r.view((i0, 0), (p, q)).into_owned();
            let y = small_sylvester(&tii, &tjj, &rhs, kind)?;
            x.view_mut((i0, j0), (p, q)).copy_from(&y);
            // Update the rows below with the contribution T[i, i']^T Y (times T_jj for discrete).
            let below = n - (i0 + p);
            if below > 0 {
                let tib = t.view((i0, i0 + p), (p, below));
                let contrib = match kind {
                    Kind::Continuous => tib.transpose() * &y,
                    Kind::Discrete => tib.transpose() * (&y * &tjj),
                };
                let mut rb = r.view_mut((i0 + p, 0), (below, q));
                rb -= contrib;
            }
        }
    }
    Ok(x)
}

/// Solves $T_{ii}^TY + YT_{jj} = R$ (continuous) or $T_{ii}^TYT_{jj} - Y = R$ (discrete) for
/// blocks of size at most 2, via the Kronecker form.
fn small_sylvester(
    tii: &DMatrix<f64>,
    tjj: &DMatrix<f64>,
    r: &DMatrix<f64>,
    kind: Kind,
) -> Result<DMatrix<f64>, LyapunovError> {
    let (p, q) = (tii.nrows(), tjj.nrows());
    let m = p * q;
    let mut k = DMatrix::<f64>::zeros(m, m);
    // vec(A Y B) = (B^T kron A) vec(Y), column-major vec.
    for bj in 0..q {
        for bi in 0..q {
            for ai in 0..p {
                for aj in 0..p {
                    let row = bj * p + ai;
                    let col = bi * p + aj;
                    match kind {
                        Kind::Continuous => {
                            // I_q kron T_ii^T  +  T_jj^T kron I_p
                            if bi == bj {
                                k[(row, col)] += tii[(aj, ai)];
                            }
                            if ai == aj {
                                k[(row, col)] += tjj[(bi, bj)];
                            }
                        }
                        Kind::Discrete => {
                            k[(row, col)] += tjj[(bi, bj)] * tii[(aj, ai)];
                            if row == col {
                                k[(row, col)] -= 1.0;
                            }
                        }
                    }
                }
            }
        }
    }
    let b = DVector::from_iterator(m, r.iter().copied());
    let y = gauss_solve(k, b).ok_or(LyapunovError::Singular {
        lambda_i: "(block)".into(),
        lambda_j: "(block)".into(),
        relation: if kind == Kind::Continuous { "l_i + l_j = 0" } else { "l_i l_j = 1" },
        distance: 0.0,
    })?;
    Ok(DMatrix::from_column_slice(p, q, y.as_slice()))
}

/// Gaussian elimination with partial pivoting for a small dense system; `None` if singular.
fn gauss_solve(mut a: DMatrix<f64>, mut b: DVector<f64>) -> Option<DVector<f64>> {
    let n = a.nrows();
    let scale = a.amax();
    for col in 0..n {
        let (piv, mx) =
            (col..n).map(|r| (r, a[(r, col)].abs())).fold((col, -1.0), |acc, v| if v.1 > acc.1 { v } else { acc });
        if mx <= f64::EPSILON * scale * 1e-3 || mx == 0.0 {
            return None;
        }
        a.swap_rows(col, piv);
        b.swap_rows(col, piv);
        for r in col + 1..n {
            let f = a[(r, col)] / a[(col, col)];
            if f != 0.0 {
                for c in col..n {
                    a[(r, c)] -= f * a[(col, c)];
                }
                b[r] -= f * b[col];
            }
        }
    }
    for r in (0..n).rev() {
        let mut s = b[r];
        for c in r + 1..n {
            s -= a[(r, c)] * b[c];
        }
        b[r] = s / a[(r, r)];
    }
    Some(b)
}
