//! Eigenvalues, a certified hyperbolicity test, and the stable and unstable invariant
//! subspaces of a real matrix.

use crate::error::SystemError;
use nalgebra::DMatrix;
use num_complex::Complex64;

/// Diagonal balancing $B = D^{-1} A D$ with $D$ a diagonal of powers of two (exact), by the
/// iteration of Parlett and Reinsch ("Balancing a matrix for calculation of eigenvalues and
/// eigenvectors", Numer. Math. 13, 1969; EISPACK `balanc` without permutations). Returns
/// $B$ and the diagonal of $D$.
pub fn balance(a: &DMatrix<f64>) -> (DMatrix<f64>, Vec<f64>) {
    let n = a.nrows();
    let mut b = a.clone();
    let mut d = vec![1.0f64; n];
    for _sweep in 0..64 {
        let mut converged = true;
        for i in 0..n {
            let c: f64 = (0..n).filter(|&j| j != i).map(|j| b[(j, i)].abs()).sum();
            let r: f64 = (0..n).filter(|&j| j != i).map(|j| b[(i, j)].abs()).sum();
            if c == 0.0 || r == 0.0 || !c.is_finite() || !r.is_finite() {
                continue;
            }
            let s = c + r;
            let (mut f, mut cc) = (1.0f64, c);
            let mut guard = 0;
            while cc < r / 2.0 && guard < 1100 {
                f *= 2.0;
                cc *= 4.0;
                guard += 1;
            }
            while cc >= r * 2.0 && guard < 2200 {
                f /= 2.0;
                cc /= 4.0;
                guard += 1;
            }
            if (cc + r) / f < 0.95 * s && f.is_finite() && f > 0.0 {
                converged = false;
                d[i] *= f;
                for j in 0..n {
                    b[(i, j)] /= f;
                    b[(j, i)] *= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    (b, d)
}

/// The eigenvalues of a finite square matrix, sorted by real part then imaginary part:
/// balancing ([`balance`]) then nalgebra's real Schur form (Francis double-shift QR) with a
/// bounded iteration count.
///
/// # Errors
/// [`SystemError::NotFinite`] for a non-finite entry, [`SystemError::EigenNotConverged`] when
/// the iteration reaches its bound.
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex64>, SystemError> {
    if a.iter().any(|v| !v.is_finite()) {
        return Err(SystemError::NotFinite { what: "the matrix whose eigenvalues are asked" });
    }
    let n = a.nrows();
    if n == 0 {
        return Ok(Vec::new());
    }
    let (b, _) = balance(a);
    let schur = nalgebra::linalg::Schur::try_new(b, f64::EPSILON, 200 * n.max(10))
        .ok_or(SystemError::EigenNotConverged { what: "A" })?;
    let mut ev: Vec<Complex64> = schur.complex_eigenvalues().iter().copied().collect();
    if ev.iter().any(|z| !z.re.is_finite() || !z.im.is_finite()) {
        return Err(SystemError::EigenNotConverged { what: "A" });
    }
    ev.sort_by(|p, q| p.re.total_cmp(&q.re).then(p.im.total_cmp(&q.im)));
    Ok(ev)
}

/// The smallest singular value of a complex matrix (one-sided Jacobi).
pub(crate) fn sigma_min(m: DMatrix<Complex64>) -> Option<f64> {
    crate::svd::singular_values(m).into_iter().reduce(f64::min).filter(|v| v.is_finite())
}

fn shifted(b: &DMatrix<f64>, w: f64) -> DMatrix<Complex64> {
    DMatrix::from_fn(b.nrows(), b.ncols(), |i, j| Complex64::new(b[(i, j)], if i == j { -w } else { 0.0 }))
}

/// The outcome of [`hyperbolicity`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hyperbolicity {
    /// Whether every matrix within `delta` of $A$ (2-norm) was proved free of eigenvalues on
    /// the imaginary axis.
    pub proved: bool,
    /// The radius $\delta$ tested: the bound on $\\|A_{\text{true}} - A\\|_2$ plus the rounding
    /// allowance of the singular value computation.
    pub delta: f64,
    /// A lower bound of $\min_\omega \sigma_{\min}(A - j\omega I)$ (of the balanced matrix)
    /// when proved.
    pub margin: Option<f64>,
    /// Singular value decompositions used.
    pub evaluations: usize,
}

/// Proves that no matrix $A + E$ with $\\|E\\|_2 \le \delta$ has an eigenvalue on the
/// imaginary axis, where $\delta$ bounds $\\|R\\|_F$ for the entrywise radius matrix `radius`
/// (so that every $A_{\text{true}}$ with $|A_{\text{true}} - A| \le R$ is covered).
///
/// $A + E$ has the eigenvalue $j\omega$ only if $\sigma_{\min}(A - j\omega I) \le \\|E\\|_2$, so it
/// suffices that $g(\omega) = \sigma_{\min}(A - j\omega I) > \delta$ for all $\omega$ (the
/// complex stability radius of Hinrichsen and Pritchard, and the quantity bisected by Byers,
/// "A bisection method for measuring the distance of a stable matrix to the unstable
/// matrices", SIAM J. Sci. Stat. Comput. 9, 1988). $g$ is 1-Lipschitz, even in $\omega$ for a
/// real $A$, and $g(\omega) \ge \omega - \\|A\\|_2$; so $[0, \\|A\\|_F + \delta]$ is covered by a
/// branch and bound on intervals $[a, b]$ with the lower bound $(g(a) + g(b) - (b - a))/2$,
/// at most `budget` evaluations. The test runs on the balanced matrix (a similarity, which
/// does not move eigenvalues), with the radius scaled alike; the rounding of each singular
/// value, of order $\varepsilon \\|A\\|$, is added to $\delta$ ($16 n \varepsilon \\|A\\|_F$).
/// When it holds, the inertia of every such matrix equals that of $A$ (no eigenvalue crosses
/// the axis along the segment from $A$).
pub fn hyperbolicity(a: &DMatrix<f64>, radius: &DMatrix<f64>, budget: usize) -> Hyperbolicity {
    let n = a.nrows();
    let (b, d) = balance(a);
    let rb = DMatrix::from_fn(n, n, |i, j| radius[(i, j)] * d[j] / d[i]);
    let bf = b.norm();
    let delta = rb.norm() * (1.0 + 1e-12) + 16.0 * n as f64 * f64::EPSILON * bf;
    let mut evals = 0usize;
    let fail = |evals| Hyperbolicity { proved: false, delta, margin: None, evaluations: evals };
    if !delta.is_finite() || !bf.is_finite() {
        return fail(evals);
    }
    let g = |w: f64, evals: &mut usize| {
        *evals += 1;
        sigma_min(shifted(&b, w))
    };
    let top = bf + delta + 1.0e-300;
    let (Some(g0), Some(g1)) = (g(0.0, &mut evals), g(top, &mut evals)) else {
        return fail(evals);
    };
    let mut stack = vec![(0.0, top, g0, g1)];
    let mut margin = f64::INFINITY;
    while let Some((lo, hi, glo, ghi)) = stack.pop() {
        if glo <= delta || ghi <= delta {
            return fail(evals);
        }
        let bound = 0.5 * (glo + ghi - (hi - lo));
        if bound > delta {
            margin = margin.min(bound);
            continue;
        }
        if evals >= budget {
            return fail(evals);
        }
        let mid = 0.5 * (lo + hi);
        let Some(gm) = g(mid, &mut evals) else {
            return fail(evals);
        };
        stack.push((mid, hi, gm, ghi));
        stack.push((lo, mid, glo, gm));
    }
    Hyperbolicity { proved: true, delta, margin: Some(margin), evaluations: evals }
}

/// Orthonormal bases of the stable and unstable invariant subspaces of a matrix with no
/// eigenvalue on the imaginary axis, from the matrix sign function
/// $\operatorname{sign}(A)$: $P_\mp = (I \mp \operatorname{sign} A)/2$ are the spectral
/// projectors onto them (Roberts, "Linear model reduction and solution of the algebraic
/// Riccati equation by use of the sign function", Int. J. Control 32, 1980). The sign is
/// computed by the Newton iteration $S \leftarrow (\mu S + (\mu S)^{-1})/2$ with Byers'
/// determinant scaling $\mu = |\det S|^{-1/n}$ (Higham, *Functions of Matrices*, SIAM 2008,
/// §5.5), at most 100 steps, on the balanced matrix; the basis is the leading left singular
/// vectors of each projector, mapped back and re-orthonormalised. Also handles defective
/// eigenvalues (Jordan blocks), unlike eigenvectors.
///
/// Returns `None` when the iteration fails or the subspaces found are not invariant to a
/// relative $10^{-8}$, or their dimensions differ from `stable_dim` and $n$ − `stable_dim`.
pub fn invariant_subspaces(a: &DMatrix<f64>, stable_dim: usize) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    let n = a.nrows();
    let (b, d) = balance(a);
    let mut s = b.clone();
    let mut converged = false;
    let mut scale = true;
    let mut previous = f64::INFINITY;
    for _ in 0..100 {
        let lu = s.clone().lu();
        let inv = lu.try_inverse()?;
        let mu = if scale {
            let logdet: f64 = lu_log_abs_det(&s)?;
            (-logdet / n as f64).exp()
        } else {
            1.0
        };
        let next = (&s * mu + inv / mu) * 0.5;
        let change = (&next - &s).norm() / next.norm();
        if !change.is_finite() {
            return None;
        }
        s = next;
        if change < 1e-2 {
            scale = false;
        }
        // Quadratic convergence ends in rounding noise: stop when the change is at that level
        // or has stopped decreasing once small.
        if change < 1e-14 * n as f64 || (change < 1e-8 && change >= previous) {
            converged = true;
            break;
        }
        previous = change;
    }
    if !converged {
        return None;
    }
    let id = DMatrix::<f64>::identity(n, n);
    let basis = |p: DMatrix<f64>, k: usize| -> Option<DMatrix<f64>> {
        if k == 0 {
            return Some(DMatrix::zeros(n, 0));
        }
        let (sv, u, _) = crate::svd::jacobi(crate::svd::complexify(&p));
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&i, &j| sv[j].total_cmp(&sv[i]));
        // A projector's singular values are 0 or >= 1: the rank must show.
        if sv[order[k - 1]] < 0.5 || (k < n && sv[order[k]] > 0.5) {
            return None;
        }
        // P is real, so its range has a real basis: the real parts of the (phase-free)
        // leading vectors of a real matrix are those vectors.
        let v = DMatrix::from_fn(n, k, |i, c| u[(i, order[c])].re * d[i]);
        Some(v.qr().q())
    };
    let vs = basis((&id - &s) * 0.5, stable_dim)?;
    let vu = basis((&id + &s) * 0.5, n - stable_dim)?;
    let an = a.norm().max(f64::MIN_POSITIVE);
    for v in [&vs, &vu] {
        if v.ncols() > 0 {
            let r = a * v - v * (v.transpose() * a * v);
            if !(r.norm() <= 1e-8 * an) {
                return None;
            }
        }
    }
    Some((vs, vu))
}

fn lu_log_abs_det(s: &DMatrix<f64>) -> Option<f64> {
    let lu = s.clone().lu();
    let u = lu.u();
    let v: f64 = (0..s.nrows()).map(|i| u[(i, i)].abs().ln()).sum();
    v.is_finite().then_some(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn balancing_is_a_similarity_by_powers_of_two() {
        let a = DMatrix::from_row_slice(3, 3, &[1.0, 1e6, 0.0, 1e-6, 2.0, 1e8, 0.0, 1e-8, 3.0]);
        let (b, d) = balance(&a);
        for i in 0..3 {
            assert_eq!(d[i].log2().fract(), 0.0);
            for j in 0..3 {
                assert_eq!(b[(i, j)], a[(i, j)] * d[j] / d[i]);
            }
        }
        assert!(b.norm() < 10.0, "{b}");
    }

    #[test]
    fn hyperbolicity_fails_for_a_centre() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        assert!(!hyperbolicity(&a, &DMatrix::zeros(2, 2), 1000).proved);
        let s = DMatrix::from_row_slice(2, 2, &[-0.01, 1.0, -1.0, -0.01]);
        let h = hyperbolicity(&s, &DMatrix::zeros(2, 2), 10000);
        // sigma_min(A - j w I) is at least |Re lambda| = 0.01 for a normal A: exactly 0.01.
        assert!(h.proved && h.margin.is_some_and(|m| m <= 0.01 && m > 0.0), "{h:?}");
        // A perturbation radius larger than the distance to the axis is refused.
        assert!(!hyperbolicity(&s, &DMatrix::from_element(2, 2, 0.01), 10000).proved);
    }
}
