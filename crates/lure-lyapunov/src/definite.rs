//! Definiteness of symmetric matrices: a rigorous interval $LDL^T$ test, Sylvester's leading
//! minors, eigenvalues by Jacobi's method.
//!
//! The verdict `positive_definite` is *proved* for the floating-point matrix given: the
//! elimination $P = LDL^T$ is carried out in interval arithmetic (every pivot an enclosure of
//! the exact pivot of exact elimination), so positive pivot enclosures prove $P \succ 0$, and a
//! pivot enclosure $\le 0$ after positive ones proves that a leading minor is $\le 0$. A
//! rounding-level ambiguity is reported as undecided, never as a yes or no. The test is
//! invariant under diagonal scaling by powers of two, so a matrix such as
//! $\begin{bmatrix}1/2 & 2.5\cdot10^9\\\\ 2.5\cdot10^9 & 2.5\cdot10^{19}\end{bmatrix}$, positive
//! definite with condition number $10^{20}$, is decided.
//!
//! The eigenvalues come from the cyclic Jacobi method with the relative off-diagonal test
//! $|p_{ij}| \le u\sqrt{|p_{ii}p_{jj}|}$, which computes the eigenvalues of a positive definite
//! $P = DAD$ ($D$ diagonal) to a relative accuracy governed by the condition of $A$ rather
//! than that of $P$ (Demmel & Veselić, *Jacobi's method is more accurate than QR*, SIAM J.
//! Matrix Anal. Appl. 13, 1992); above order 128 the symmetric QR iteration of nalgebra is used.

use crate::error::LyapunovError;
use crate::rigor::{add, div, dot_enclosure, mul, pt, sqr, sub};
use lure_expr::Interval;
use nalgebra::DMatrix;

/// The verdict on a symmetric matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct Definiteness {
    /// Proved positive definite (interval $LDL^T$); false when disproved or undecided.
    pub positive_definite: bool,
    /// Whether the verdict is proved either way (false: undecided at rounding level).
    pub decided: bool,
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
    crate::equation::check_matrix("p", p, None)?;
    crate::equation::check_symmetric("p", p)?;
    let n = p.nrows();
    let verdict = certify_pd(p);
    let leading_minors = (1..=n).map(|k| p.view((0, 0), (k, k)).into_owned().lu().determinant()).collect();
    let ev = match jacobi_eigenvalues(p) {
        Some(ev) => ev,
        None => {
            let eig = nalgebra::SymmetricEigen::try_new(p.clone(), f64::EPSILON, 100 * n.max(1)).ok_or(
                LyapunovError::NotConverged { what: "the symmetric eigenvalue iteration", iterations: 100 * n.max(1) },
            )?;
            eig.eigenvalues.iter().copied().collect()
        }
    };
    let min_eigenvalue = ev.iter().copied().fold(f64::INFINITY, f64::min);
    let max_eigenvalue = ev.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Ok(Definiteness {
        positive_definite: verdict == Some(true),
        decided: verdict.is_some(),
        leading_minors,
        min_eigenvalue,
        max_eigenvalue,
    })
}

/// Whether the symmetric floating-point matrix is positive definite: `Some(true)` proved,
/// `Some(false)` disproved (a leading minor $\le 0$, or a vector $x$ with $x^TPx \le 0$
/// evaluated rigorously), `None` undecided.
pub fn certify_pd(p: &DMatrix<f64>) -> Option<bool> {
    if p.nrows() == 0 || p.nrows() != p.ncols() {
        return None;
    }
    let m: Vec<Vec<Interval>> = (0..p.nrows()).map(|i| (0..p.ncols()).map(|j| pt(p[(i, j)])).collect()).collect();
    match interval_pd(&m) {
        Some(v) => Some(v),
        None => nonpositive_direction(p).then_some(false),
    }
}

/// Rigorous $LDL^T$ of a symmetric interval matrix (each entry encloses the exact one; entry
/// $(i, j)$ and $(j, i)$ are intersected). `Some(true)`: every matrix in it is positive
/// definite; `Some(false)`: none is (a pivot enclosure $\le 0$ after positive ones, so the
/// corresponding leading minor is $\le 0$); `None`: undecided. NaN entries give `None`.
pub fn interval_pd(m: &[Vec<Interval>]) -> Option<bool> {
    let n = m.len();
    if n == 0 || m.iter().any(|row| row.len() != n) {
        return None;
    }
    let mut s: Vec<Vec<Interval>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    let (a, c) = (m[i][j], m[j][i]);
                    let v = Interval { lo: a.lo.max(c.lo), hi: a.hi.min(c.hi) };
                    if v.lo > v.hi {
                        // Inconsistent enclosures: keep the hull (still sound for either).
                        a.hull(c)
                    } else {
                        v
                    }
                })
                .collect()
        })
        .collect();
    for k in 0..n {
        let piv = s[k][k];
        if piv.is_nan() {
            return None;
        }
        if piv.hi <= 0.0 {
            return Some(false);
        }
        if !(piv.lo > 0.0) {
            return None;
        }
        for i in k + 1..n {
            let sik = s[i][k];
            for j in i..n {
                let upd = if i == j { div(sqr(sik), piv) } else { div(mul(sik, s[k][j]), piv) };
                let v = sub(s[i][j], upd);
                s[i][j] = v;
                s[j][i] = v;
            }
        }
    }
    Some(true)
}

/// Whether an eigenvector of the smallest computed eigenvalue gives $x^TPx \le 0$, evaluated
/// rigorously ($y = Px$ by [`dot_enclosure`], then $x^Ty$ in interval arithmetic).
fn nonpositive_direction(p: &DMatrix<f64>) -> bool {
    let n = p.nrows();
    let Some(eig) = nalgebra::SymmetricEigen::try_new(p.clone(), f64::EPSILON, 100 * n.max(1)) else {
        return false;
    };
    let (k, _) =
        eig.eigenvalues.iter().enumerate().fold((0, f64::INFINITY), |a, (i, v)| if *v < a.1 { (i, *v) } else { a });
    let x: Vec<f64> = eig.eigenvectors.column(k).iter().copied().collect();
    if x.iter().all(|v| *v == 0.0) || x.iter().any(|v| !v.is_finite()) {
        return false;
    }
    quadratic_form(p, &x).hi <= 0.0
}

/// An enclosure of $x^TPx$ (the whole line when the shapes do not match).
pub fn quadratic_form(p: &DMatrix<f64>, x: &[f64]) -> Interval {
    let n = p.nrows();
    if p.ncols() != n || x.len() != n {
        return Interval::entire();
    }
    let mut acc = pt(0.0);
    for i in 0..n {
        let y = dot_enclosure((0..n).map(|j| (p[(i, j)], x[j])));
        acc = add(acc, mul(pt(x[i]), y));
    }
    acc
}

/// Eigenvalues of a symmetric matrix by the cyclic Jacobi method (at most 60 sweeps), for
/// orders up to 128; `None` above that or without convergence.
pub fn jacobi_eigenvalues(p: &DMatrix<f64>) -> Option<Vec<f64>> {
    let n = p.nrows();
    if n > 128 || p.ncols() != n || p.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let mut a = p.clone();
    for _ in 0..60 {
        let mut rotated = false;
        for ip in 0..n {
            for iq in ip + 1..n {
                let apq = a[(ip, iq)];
                if apq == 0.0 {
                    continue;
                }
                let (app, aqq) = (a[(ip, ip)], a[(iq, iq)]);
                if apq.abs() <= f64::EPSILON * (app.abs().sqrt() * aqq.abs().sqrt()) {
                    a[(ip, iq)] = 0.0;
                    a[(iq, ip)] = 0.0;
                    continue;
                }
                rotated = true;
                let zeta = (aqq - app) / (2.0 * apq);
                let t = if zeta.abs() > 1e150 {
                    0.5 / zeta
                } else {
                    let sg = if zeta >= 0.0 { 1.0 } else { -1.0 };
                    sg / (zeta.abs() + zeta.hypot(1.0))
                };
                let c = 1.0 / t.hypot(1.0);
                let s = t * c;
                let tau = s / (1.0 + c);
                a[(ip, ip)] = app - t * apq;
                a[(iq, iq)] = aqq + t * apq;
                a[(ip, iq)] = 0.0;
                a[(iq, ip)] = 0.0;
                for r in 0..n {
                    if r == ip || r == iq {
                        continue;
                    }
                    let (g, h) = (a[(r, ip)], a[(r, iq)]);
                    let rp = g - s * (h + tau * g);
                    let rq = h + s * (g - tau * h);
                    a[(r, ip)] = rp;
                    a[(ip, r)] = rp;
                    a[(r, iq)] = rq;
                    a[(iq, r)] = rq;
                }
            }
        }
        if !rotated {
            let ev: Vec<f64> = (0..n).map(|i| a[(i, i)]).collect();
            return ev.iter().all(|v| v.is_finite()).then_some(ev);
        }
    }
    None
}

/// Whether every symmetric matrix $\begin{bmatrix}a & b\\\\ b & d\end{bmatrix}$ with entries in the
/// given intervals is negative definite: $a^{hi} < 0$, $d^{hi} < 0$ and
/// $a^{hi}d^{hi} > \max b^2$ (then $ad - b^2 > 0$ for every choice, since $|a| \ge |a^{hi}|$),
/// with the product and the square rounded in the safe direction.
pub fn interval_negative_definite(a: Interval, b: Interval, d: Interval) -> bool {
    a.hi < 0.0 && d.hi < 0.0 && mul(pt(a.hi), pt(d.hi)).lo > sqr(b).hi
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::abs_diff_eq;

    #[test]
    fn badly_scaled_positive_definite_matrix() {
        // A = [[-1, b], [0, -1]], Q = I: P = [[1/2, b/4], [b/4, b^2/4 + 1/2]] (by hand), with
        // eigenvalues about 1/4 and b^2/4.
        let b = 1e10;
        let p = DMatrix::from_row_slice(2, 2, &[0.5, b / 4.0, b / 4.0, b * b / 4.0 + 0.5]);
        let d = definiteness(&p).unwrap();
        assert!(d.positive_definite && d.decided);
        // det = b^2/16 + 1/4, lambda_max ~ b^2/4 + 1/2 + 1/(4 b^2)...: lambda_min = det / lambda_max.
        let want = (b * b / 16.0 + 0.25) / (b * b / 4.0 + 0.5);
        assert!(abs_diff_eq!(d.min_eigenvalue, want, epsilon = 1e-12 * want), "{} vs {want}", d.min_eigenvalue);
        // Indefinite and singular matrices.
        let d = definiteness(&DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0])).unwrap();
        assert!(!d.positive_definite && d.decided);
        let d = definiteness(&DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0])).unwrap();
        assert!(!d.positive_definite && d.decided);
    }

    #[test]
    fn rounding_level_ambiguity_is_undecided() {
        // [[1, 1], [1, 1 + 2^-52]] is positive definite (det = 2^-52, exact in floating point).
        let e = f64::EPSILON;
        let d = definiteness(&DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0 + e])).unwrap();
        assert!(d.positive_definite && d.decided);
        // [[1, a], [a, fl(a^2)]] with a = fl(1/3): det = fl(a^2) - a^2 = +6.17e-18 exactly
        // (Python's fractions), below the rounding of the elimination: not claimed either way.
        let a = 1.0 / 3.0;
        let d = definiteness(&DMatrix::from_row_slice(2, 2, &[1.0, a, a, a * a])).unwrap();
        assert!(!d.positive_definite && !d.decided, "{d:?}");
    }
}
