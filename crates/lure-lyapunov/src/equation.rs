//! The Lyapunov equations $A^TP + PA = -Q$ and $A^TPA - P = -Q$.
//!
//! # Method
//! $A$ is first balanced by a diagonal similarity $B = D^{-1}AD$ with powers of two (the
//! scaling loop of LAPACK's `xGEBAL`, Parlett & Reinsch, *Balancing a matrix for calculation
//! of eigenvalues and eigenvectors*, Numer. Math. 13, 1969): the equation becomes
//! $B^TP_DB + \dots = -DQD$ with $P_D = DPD$, and $P = D^{-1}P_DD^{-1}$, all exact. Then
//! Bartels & Stewart (*Solution of the matrix equation AX + XB = C*, CACM 15, 1972): reduce
//! $B = UTU^T$ to real Schur form (quasi-upper-triangular $T$ with $1\times1$ and $2\times2$
//! blocks: a blocked Hessenberg reduction and the multishift QR algorithm with aggressive early
//! deflation, every loop bounded), transform $C = U^TQU$, and solve
//! $T^TX + XT = -C$ for $X = U^TPU$. The continuous equation is solved recursively (halving
//! $T$, the couplings by matrix products; Jonsson & Kågström 2002), down to blocks of 32 rows
//! solved by substitution; the discrete one by substitution throughout,
//! block column by block column:
//! for block column $j$, with $R = -C_{:,j} - \sum_{l<j} X_{:,l}T_{lj}$, forward substitution
//! over block rows $i$ solves the small Sylvester equations
//! $T_{ii}^TX_{ij} + X_{ij}T_{jj} = R_i - \sum_{k<i}T_{ki}^TX_{kj}$ (at most $4\times4$ linear
//! systems, Gaussian elimination with partial pivoting). The discrete equation is handled the
//! same way with $T_{ii}^TX_{ij}T_{jj} - X_{ij}$. The cost is $O(n^3)$.
//!
//! The equation has a unique solution iff $\lambda_i + \lambda_j \ne 0$ for all eigenvalues of
//! $A$ (discrete: $\lambda_i\lambda_j \ne 1$). The closest pair is compared, before solving,
//! with the accuracy of the computed eigenvalues themselves: $\delta_i = \eta$ plus the
//! rounding of a $2\times2$ block's eigenvalue formula, where $\eta$ estimates the backward error
//! of the Schur form, $2nu\\|B\\|_F$ ($u$ the unit roundoff), and is $0$ when the Schur form is
//! exact (a triangular or diagonal $B$, for which $U$ is a signed permutation and $T$ holds $B$'s
//! entries). A pair with $|\lambda_i + \lambda_j| \le \delta_i + \delta_j$ is reported as
//! [`LyapunovError::Singular`]; the decision is relative to the eigenvalues' own accuracy, so
//! $A = \operatorname{diag}(-10^{-13}, -1)$ has its unique solution
//! $P = \operatorname{diag}(5\cdot10^{12}, 1/2)$. (The estimate leaves out the eigenvalue
//! condition numbers; [`crate::certify`] proves what is claimed about $P$ separately.)

use crate::error::LyapunovError;
use lure_numerics::schur;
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
    /// Normalised residual $\\|A^TP + PA + Q\\|_F / (2\\|A\\|_F\\|P\\|_F + \\|Q\\|_F)$ (discrete:
    /// $\\|A^TPA - P + Q\\|_F / (\\|A\\|_F^2\\|P\\|_F + \\|P\\|_F + \\|Q\\|_F)$).
    pub residual: f64,
    /// Estimate of $\operatorname{sep}(A^T, -A) = \min_{\\|X\\|_F=1}\\|A^TX + XA\\|_F$: the smaller of
    /// $\min|\lambda_i + \lambda_j|$ and $\\|Q\\|_F/\\|P\\|_F$ (both upper bounds of sep).
    pub sep: f64,
    /// First-order estimate of the absolute error of $P$ in the Frobenius norm,
    /// $\\|R\\|_F/\operatorname{sep}$ with $R$ the unnormalised residual (not a bound: `sep` is
    /// estimated from above; [`crate::certify`] gives a rigorous bound).
    pub error_bound: f64,
    /// Eigenvalues of $A$.
    pub eigenvalues: Vec<Complex64>,
    /// Whether every computed eigenvalue is strictly inside the stability region (left
    /// half-plane, or unit disc for the discrete equation). Floating-point evidence only; see
    /// [`crate::certify`] for a proof.
    pub a_stable: bool,
}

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
/// $\lambda_i + \lambda_j = 0$ to within the eigenvalues' accuracy;
/// [`LyapunovError::NotConverged`] if the Schur iteration hits its bound.
pub fn solve_continuous(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<LyapunovSolution, LyapunovError> {
    solve(a, q, Kind::Continuous)
}

/// Solves $A^TPA - P = -Q$.
///
/// # Errors
/// As [`solve_continuous`], with the condition $\lambda_i\lambda_j = 1$.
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

/// Largest power-of-two exponent the balancing uses (so that $DQD$ and $D^{-1}P_DD^{-1}$ stay
/// far from overflow and underflow).
const MAX_BALANCE_EXPONENT: i32 = 400;

/// The diagonal of $D$ (powers of two) for which $D^{-1}AD$ has rows and columns of comparable
/// norms, off the diagonal: the scaling loop of LAPACK's `xGEBAL` (job `'S'`), with the
/// convergence factor 0.95, at most 100 passes.
pub fn balance(a: &DMatrix<f64>) -> Vec<f64> {
    let n = a.nrows();
    let mut m = a.clone();
    let mut e = vec![0i32; n];
    for _ in 0..100 {
        let mut changed = false;
        for i in 0..n {
            let c = (0..n).filter(|&k| k != i).map(|k| m[(k, i)] * m[(k, i)]).sum::<f64>().sqrt();
            let r = (0..n).filter(|&k| k != i).map(|k| m[(i, k)] * m[(i, k)]).sum::<f64>().sqrt();
            if !(c > 0.0 && r > 0.0 && c.is_finite() && r.is_finite()) {
                continue;
            }
            let s = c + r;
            let (mut c2, mut r2, mut k) = (c, r, 0i32);
            while c2 < r2 / 2.0 && e[i] + k < MAX_BALANCE_EXPONENT {
                c2 *= 2.0;
                r2 /= 2.0;
                k += 1;
            }
            while c2 / 2.0 >= r2 && e[i] + k > -MAX_BALANCE_EXPONENT {
                c2 /= 2.0;
                r2 *= 2.0;
                k -= 1;
            }
            if k == 0 || c2 + r2 >= 0.95 * s {
                continue;
            }
            // Column i times f = 2^k, row i times 1/f.
            let f = 2f64.powi(k);
            for j in 0..n {
                m[(j, i)] *= f;
                m[(i, j)] /= f;
            }
            e[i] += k;
            changed = true;
        }
        if !changed {
            break;
        }
    }
    e.iter().map(|&k| 2f64.powi(k)).collect()
}

/// A balanced Schur factorisation, reusable for several right-hand sides.
#[derive(Debug, Clone)]
pub(crate) struct Prepared {
    /// $D$ (powers of two).
    pub d: Vec<f64>,
    /// $B = D^{-1}AD$.
    pub b: DMatrix<f64>,
    /// Schur vectors of $B$ and their transpose.
    pub u: DMatrix<f64>,
    pub ut: DMatrix<f64>,
    /// Schur form of $B$.
    pub t: DMatrix<f64>,
    /// Eigenvalues (of $A$ and $B$).
    pub eig: Vec<Complex64>,
    /// The equation.
    pub kind: Kind,
}

/// Whether every column of `u` has one entry $\pm1$ and zeros elsewhere.
fn signed_permutation(u: &DMatrix<f64>) -> bool {
    u.column_iter()
        .all(|c| c.iter().filter(|v| **v != 0.0).count() == 1 && c.iter().all(|v| *v == 0.0 || v.abs() == 1.0))
}

/// Checks, balances, factorises and tests uniqueness.
pub(crate) fn prepare(a: &DMatrix<f64>, q: &DMatrix<f64>, kind: Kind) -> Result<Prepared, LyapunovError> {
    check_matrix("a", a, None)?;
    let n = a.nrows();
    check_matrix("q", q, Some(n))?;
    check_symmetric("q", q)?;
    let mut d = balance(a);
    let mut b = DMatrix::from_fn(n, n, |i, j| a[(i, j)] * d[j] / d[i]);
    // The similarity must be exact (no underflow of scaled entries); otherwise do without.
    let exact = (0..n).all(|i| (0..n).all(|j| b[(i, j)] * d[i] / d[j] == a[(i, j)]))
        && (0..n).all(|i| (0..n).all(|j| q[(i, j)] == 0.0 || ((q[(i, j)] * d[i]) * d[j]).is_normal()));
    if !exact {
        d = vec![1.0; n];
        b = a.clone();
    }
    let schur::RealSchur { u, t } = schur::RealSchur::new(&b).map_err(|e| match e {
        schur::SchurError::NotConverged { order } => {
            LyapunovError::NotConverged { what: "the real Schur iteration", iterations: schur::iteration_bound(order) }
        }
        // (a is checked square and finite above; any other error is reported as it is.)
        other => LyapunovError::Invalid { field: "a", reason: other.to_string() },
    })?;
    let eig = schur::eigenvalues(&t);
    // Accuracy of the computed eigenvalues: the backward error of the Schur form (zero when the
    // form is exact), plus the rounding of the 2x2 blocks' formula.
    let ut = u.transpose();
    let exact_form = signed_permutation(&u) && (&u * &t * &ut) == b;
    let eta = if exact_form { 0.0 } else { 2.0 * n as f64 * f64::EPSILON * b.norm() };
    let delta: Vec<f64> =
        eig.iter().map(|z| eta + if z.im != 0.0 { 4.0 * f64::EPSILON * z.norm() } else { 0.0 }).collect();
    let mut worst: Option<(f64, f64, usize, usize)> = None;
    for i in 0..n {
        for j in i..n {
            let (dist, tol) = match kind {
                Kind::Continuous => ((eig[i] + eig[j]).norm(), delta[i] + delta[j]),
                Kind::Discrete => {
                    let pr = eig[i] * eig[j];
                    (
                        (pr - 1.0).norm(),
                        delta[i] * eig[j].norm()
                            + delta[j] * eig[i].norm()
                            + delta[i] * delta[j]
                            + 2.0 * f64::EPSILON * pr.norm(),
                    )
                }
            };
            if dist <= tol && worst.is_none_or(|w| dist - tol < w.0 - w.1) {
                worst = Some((dist, tol, i, j));
            }
        }
    }
    if let Some((dist, _, i, j)) = worst {
        return Err(LyapunovError::Singular {
            lambda_i: fmt_c(eig[i]),
            lambda_j: fmt_c(eig[j]),
            relation: if kind == Kind::Continuous { "l_i + l_j = 0" } else { "l_i l_j = 1" },
            distance: dist,
        });
    }
    Ok(Prepared { d, b, u, ut, t, eig, kind })
}

impl Prepared {
    /// The smallest $|\lambda_i + \lambda_j|$ (discrete: $|\lambda_i\lambda_j - 1|$) over the
    /// eigenvalue pairs: the distance to the singular condition.
    pub(crate) fn closest_pair(&self) -> f64 {
        let eig = &self.eig;
        let mut closest = f64::INFINITY;
        for i in 0..eig.len() {
            for j in i..eig.len() {
                closest = closest.min(match self.kind {
                    Kind::Continuous => (eig[i] + eig[j]).norm(),
                    Kind::Discrete => (eig[i] * eig[j] - 1.0).norm(),
                });
            }
        }
        closest
    }

    /// $DMD$ for a matrix in the original coordinates.
    pub fn to_balanced_coords(&self, m: &DMatrix<f64>) -> DMatrix<f64> {
        let d = &self.d;
        DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| (m[(i, j)] * d[i]) * d[j])
    }

    /// $D^{-1}MD^{-1}$ for a matrix in the balanced coordinates.
    pub fn to_original(&self, m: &DMatrix<f64>) -> DMatrix<f64> {
        let d = &self.d;
        DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| (m[(i, j)] / d[i]) / d[j])
    }

    /// Solves $B^TX + XB = -C$ (or $B^TXB - X = -C$) for a symmetric `c` in the balanced
    /// coordinates; the result is symmetrised.
    pub fn solve_balanced(&self, c: &DMatrix<f64>) -> Result<DMatrix<f64>, LyapunovError> {
        let n = self.t.nrows();
        // Explicit transposes: nalgebra's transposed products are column dot products, its plain
        // product is the blocked kernel.
        let ct = &self.ut * (c * &self.u);
        let x = match self.kind {
            Kind::Continuous => {
                let mut x = -ct;
                lyapunov_recursive(&self.t, (0, n), &mut x.as_view_mut())?;
                x
            }
            Kind::Discrete => solve_quasi_triangular(&self.t, &ct, self.kind)?,
        };
        let p = &self.u * x * &self.ut;
        // Symmetrise (the exact solution is symmetric).
        let pt = p.transpose();
        Ok((&p + pt) * 0.5)
    }
}

/// Solves the equation of the given kind.
///
/// # Errors
/// See [`solve_continuous`].
pub fn solve(a: &DMatrix<f64>, q: &DMatrix<f64>, kind: Kind) -> Result<LyapunovSolution, LyapunovError> {
    let prep = prepare(a, q, kind)?;
    let pz = prep.solve_balanced(&prep.to_balanced_coords(q))?;
    let p = prep.to_original(&pz);
    if p.iter().any(|v| !v.is_finite()) {
        return Err(LyapunovError::Overflow { distance: prep.closest_pair() });
    }
    Ok(measure(a, q, p, &prep))
}

/// The residual, sep estimate and error estimate of `p` as a solution.
pub(crate) fn measure(a: &DMatrix<f64>, q: &DMatrix<f64>, p: DMatrix<f64>, prep: &Prepared) -> LyapunovSolution {
    let kind = prep.kind;
    let eig = prep.eig.clone();
    let r = match kind {
        // A^T P = (P A)^T for the symmetric P.
        Kind::Continuous => {
            let w = &p * a;
            &w + w.transpose() + q
        }
        Kind::Discrete => a.transpose() * &p * a - &p + q,
    };
    let anorm = a.norm();
    let pn = p.norm();
    let qn = q.norm();
    let residual = match kind {
        Kind::Continuous => r.norm() / (2.0 * anorm * pn + qn),
        Kind::Discrete => r.norm() / (anorm * anorm * pn + pn + qn),
    };
    let closest = prep.closest_pair();
    let sep = closest.min(if pn > 0.0 { qn / pn } else { f64::INFINITY });
    let error_bound = r.norm() / sep;
    let a_stable = match kind {
        Kind::Continuous => eig.iter().all(|z| z.re < 0.0),
        Kind::Discrete => eig.iter().all(|z| z.norm() < 1.0),
    };
    LyapunovSolution { p, residual, sep, error_bound, eigenvalues: eig, a_stable }
}

/// Block boundaries of a quasi-upper-triangular matrix: start index and size of each block.
fn blocks(t: &DMatrix<f64>) -> Vec<(usize, usize)> {
    blocks_in(t, 0, t.nrows())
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

/// Below this order the recursive solvers substitute block by block.
const RECURSION_BASE: usize = 32;

/// A split point of the diagonal range $[r_0, r_0 + m)$ of $T$ near its middle that does not
/// cut a $2\times2$ block.
fn split(t: &DMatrix<f64>, r0: usize, m: usize) -> usize {
    let mut s = m / 2;
    if t[(r0 + s, r0 + s - 1)] != 0.0 {
        s += 1;
    }
    s
}

/// Solves $T_{rr}^TX + XT_{cc} = R$ in place of `c` (rows: the diagonal range `rows` of $T$,
/// columns: `cols`), recursively (Jonsson & Kågström, *Recursive blocked algorithms for
/// solving triangular systems*, ACM TOMS 28, 2002): the larger of the two ranges is halved and
/// the coupling moved to the right-hand side by one matrix product, so that almost all of the
/// $O(mk(m + k))$ work is in matrix multiplication.
fn sylvester_recursive(
    t: &DMatrix<f64>,
    (r0, m): (usize, usize),
    (c0, k): (usize, usize),
    c: &mut nalgebra::DMatrixViewMut<'_, f64>,
) -> Result<(), LyapunovError> {
    if m == 0 || k == 0 {
        return Ok(());
    }
    if m <= RECURSION_BASE && k <= RECURSION_BASE {
        return sylvester_base(t, (r0, m), (c0, k), c);
    }
    if m >= k {
        let m1 = split(t, r0, m);
        let (mut top, mut bottom) = c.rows_range_pair_mut(0..m1, m1..m);
        sylvester_recursive(t, (r0, m1), (c0, k), &mut top)?;
        // R_2 - A_12^T X_1.
        bottom.gemm(-1.0, &t.view((r0, r0 + m1), (m1, m - m1)).transpose(), &top, 1.0);
        sylvester_recursive(t, (r0 + m1, m - m1), (c0, k), &mut bottom)
    } else {
        let k1 = split(t, c0, k);
        let (mut left, mut right) = c.columns_range_pair_mut(0..k1, k1..k);
        sylvester_recursive(t, (r0, m), (c0, k1), &mut left)?;
        // R_2 - X_1 B_12.
        right.gemm(-1.0, &left, &t.view((c0, c0 + k1), (k1, k - k1)), 1.0);
        sylvester_recursive(t, (r0, m), (c0 + k1, k - k1), &mut right)
    }
}

/// The blocks ($1\times1$, $2\times2$) of the diagonal range $[r_0, r_0 + m)$ of $T$, as offsets
/// into the range.
fn blocks_in(t: &DMatrix<f64>, r0: usize, m: usize) -> Vec<(usize, usize)> {
    let mut b = Vec::new();
    let mut i = 0;
    while i < m {
        if i + 1 < m && t[(r0 + i + 1, r0 + i)] != 0.0 {
            b.push((i, 2));
            i += 2;
        } else {
            b.push((i, 1));
            i += 1;
        }
    }
    b
}

/// [`sylvester_recursive`] for small ranges: block column by block column, block row by block
/// row, each a Sylvester equation of order at most 4.
fn sylvester_base(
    t: &DMatrix<f64>,
    (r0, m): (usize, usize),
    (c0, k): (usize, usize),
    c: &mut nalgebra::DMatrixViewMut<'_, f64>,
) -> Result<(), LyapunovError> {
    let (rb, cb) = (blocks_in(t, r0, m), blocks_in(t, c0, k));
    for &(j0, q) in &cb {
        if j0 > 0 {
            let (left, mut right) = c.columns_range_pair_mut(0..j0, j0..j0 + q);
            right.gemm(-1.0, &left, &t.view((c0, c0 + j0), (j0, q)), 1.0);
        }
        let tjj = t.view((c0 + j0, c0 + j0), (q, q)).into_owned();
        for &(i0, p) in &rb {
            let tii = t.view((r0 + i0, r0 + i0), (p, p)).into_owned();
            let y = small_sylvester(&tii, &tjj, &c.view((i0, j0), (p, q)).into_owned(), Kind::Continuous)?;
            c.view_mut((i0, j0), (p, q)).copy_from(&y);
            let below = m - (i0 + p);
            if below > 0 {
                let mut rest = c.view_mut((i0 + p, j0), (below, q));
                rest.gemm(-1.0, &t.view((r0 + i0, r0 + i0 + p), (p, below)).transpose(), &y, 1.0);
            }
        }
    }
    Ok(())
}

/// Solves $T^TX + XT = R$ on the diagonal range `(r0, m)` of $T$ in place of the symmetric `c`,
/// recursively: with $T = \begin{bmatrix}T_{11} & T_{12}\\\\ 0 & T_{22}\end{bmatrix}$,
/// $T_{11}^TX_{11} + X_{11}T_{11} = R_{11}$, then the Sylvester equation
/// $T_{11}^TX_{12} + X_{12}T_{22} = R_{12} - X_{11}T_{12}$, then
/// $T_{22}^TX_{22} + X_{22}T_{22} = R_{22} - W - W^T$ with $W = T_{12}^TX_{12}$ (Jonsson &
/// Kågström 2002, RECLYCT).
fn lyapunov_recursive(
    t: &DMatrix<f64>,
    (r0, m): (usize, usize),
    c: &mut nalgebra::DMatrixViewMut<'_, f64>,
) -> Result<(), LyapunovError> {
    if m <= RECURSION_BASE {
        return sylvester_base(t, (r0, m), (r0, m), c);
    }
    let m1 = split(t, r0, m);
    let m2 = m - m1;
    let t12 = t.view((r0, r0 + m1), (m1, m2));
    {
        let (mut left, mut right) = c.columns_range_pair_mut(0..m1, m1..m);
        let mut x11 = left.rows_mut(0, m1);
        lyapunov_recursive(t, (r0, m1), &mut x11)?;
        let mut x12 = right.rows_mut(0, m1);
        x12.gemm(-1.0, &x11, &t12, 1.0);
        sylvester_recursive(t, (r0, m1), (r0 + m1, m2), &mut x12)?;
    }
    let x12 = c.view((0, m1), (m1, m2)).into_owned();
    let w = t12.transpose() * &x12;
    {
        let mut x22 = c.view_mut((m1, m1), (m2, m2));
        x22 -= &w;
        x22 -= w.transpose();
        lyapunov_recursive(t, (r0 + m1, m2), &mut x22)?;
    }
    c.view_mut((m1, 0), (m2, m1)).copy_from(&x12.transpose());
    Ok(())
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
