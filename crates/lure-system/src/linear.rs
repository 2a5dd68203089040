//! Linearisation $\dot{\delta x} = A\\,\delta x + B\\,\delta u$, $\delta y = C\\,\delta x + D\\,\delta u$
//! at a point, with controllability, observability, their distances and the transfer function.

use crate::error::SystemError;
use crate::spectrum::{eigenvalues, sigma_min};
use crate::system::System;
use lure_lti::{Poly, Tf};
use nalgebra::DMatrix;
use num_complex::Complex64;

/// A numerical rank from the singular values.
#[derive(Debug, Clone, PartialEq)]
pub struct RankTest {
    /// The number of singular values above `tolerance`.
    pub rank: usize,
    /// $\max(r, c)\\,\varepsilon\\,\sigma_{\max}$ for an $r \times c$ matrix (the convention of
    /// LAPACK-based `rank` functions; Golub & Van Loan, *Matrix Computations*, 4th ed., §5.4.1).
    pub tolerance: f64,
    /// All singular values, descending.
    pub singular_values: Vec<f64>,
}

/// A local minimum of $\sigma_{\min}$ over $\lambda \in \mathbb{C}$: see [`distance_to_uncontrollability`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Distance {
    /// $\sigma_{\min}([A - \lambda I,\ B])$ at [`Distance::at`]: an upper bound of the distance
    /// (attained at a point), equal to it when the global minimiser was reached.
    pub value: f64,
    /// The minimiser $\lambda$ found.
    pub at: Complex64,
    /// Singular value decompositions used.
    pub evaluations: usize,
}

/// The linearisation of a [`System`] at $(x^*, u^*, t)$: every field of the `lure linearise`
/// JSON and more.
#[derive(Debug, Clone, PartialEq)]
pub struct Linearisation {
    /// $x^*$.
    pub x: Vec<f64>,
    /// $u^*$.
    pub u: Vec<f64>,
    /// The time $t$ of the point (0 unless asked).
    pub t: f64,
    /// $A = \partial f/\partial x$ ($n \times n$).
    pub a: DMatrix<f64>,
    /// $B = \partial f/\partial u$ ($n \times m$); `None` without inputs.
    pub b: Option<DMatrix<f64>>,
    /// $C = \partial h/\partial x$ ($p \times n$); `None` without outputs.
    pub c: Option<DMatrix<f64>>,
    /// $D = \partial h/\partial u$ ($p \times m$); `None` without outputs, or without inputs.
    pub d: Option<DMatrix<f64>>,
    /// Eigenvalues of $A$, sorted by real part.
    pub eigenvalues: Vec<Complex64>,
    /// $\operatorname{rank}[B, AB, \dots, A^{n-1}B] = n$; `None` without inputs.
    pub controllable: Option<bool>,
    /// $\operatorname{rank}[C; CA; \dots; CA^{n-1}] = n$; `None` without outputs.
    pub observable: Option<bool>,
    /// The rank test behind `controllable`.
    pub controllability: Option<RankTest>,
    /// The rank test behind `observable`.
    pub observability: Option<RankTest>,
    /// $\min_\lambda \sigma_{\min}([A - \lambda I,\ B])$ (local search, see
    /// [`distance_to_uncontrollability`]).
    pub distance_to_uncontrollability: Option<Distance>,
    /// $\min_\lambda \sigma_{\min}([A - \lambda I;\ C])$.
    pub distance_to_unobservability: Option<Distance>,
    /// $G(s) = C(sI - A)^{-1}B + D$ when $m = p = 1$.
    pub transfer_function: Option<Tf>,
    /// $\\|f(x^*, u^*, t)\\|_\infty$.
    pub residual: f64,
    /// The scale it is judged against: $\\|A\\|_\infty\\|x^*\\|_\infty + \\|B\\|_\infty\\|u^*\\|_\infty$.
    pub residual_scale: f64,
    /// Whether the point is an equilibrium: residual $\le 10^{-9}\cdot$ scale.
    pub is_equilibrium: bool,
}

/// The numerical rank of `k` ([`RankTest`]).
///
/// # Errors
/// [`SystemError::NotFinite`] when the SVD does not converge or an entry is not finite.
pub fn rank(k: &DMatrix<f64>) -> Result<RankTest, SystemError> {
    if k.iter().any(|v| !v.is_finite()) {
        return Err(SystemError::NotFinite { what: "a Kalman matrix" });
    }
    if k.is_empty() {
        return Ok(RankTest { rank: 0, tolerance: 0.0, singular_values: Vec::new() });
    }
    let mut s = crate::svd::singular_values(crate::svd::complexify(k));
    if s.iter().any(|v| !v.is_finite()) {
        return Err(SystemError::NotFinite { what: "the singular values of a Kalman matrix" });
    }
    s.sort_by(|a, b| b.total_cmp(a));
    let tolerance = k.nrows().max(k.ncols()) as f64 * f64::EPSILON * s[0];
    let rank = s.iter().filter(|&&v| v > tolerance).count();
    Ok(RankTest { rank, tolerance, singular_values: s })
}

/// The controllability matrix $[B, AB, \dots, A^{n-1}B]$ (Kalman, 1960).
pub fn controllability_matrix(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let (n, m) = (a.nrows(), b.ncols());
    let mut k = DMatrix::zeros(n, n * m);
    let mut blk = b.clone();
    for i in 0..n {
        k.view_mut((0, i * m), (n, m)).copy_from(&blk);
        blk = a * &blk;
    }
    k
}

/// $\min_{\lambda \in \mathbb{C}} \sigma_{\min}([A - \lambda I,\ B])$, Eising's distance from
/// $(A, B)$ to the nearest uncontrollable pair (Eising, "Between controllable and
/// uncontrollable", Systems & Control Letters 4, 1984; the pair is uncontrollable iff the
/// minimum is 0, by the Popov–Belevitch–Hautus test).
///
/// **Search.** $\sigma_{\min}$ at every eigenvalue of $A$ (upper half-plane: for real data
/// $\sigma(\bar\lambda) = \sigma(\lambda)$), then a descent from the three best seeds along
/// $-\nabla\sigma$, with $\partial\sigma/\partial\operatorname{Re}\lambda =
/// -\operatorname{Re}(u^H v_x)$ and $\partial\sigma/\partial\operatorname{Im}\lambda =
/// \operatorname{Im}(u^H v_x)$ from the singular vectors $(u, v)$ of $\sigma_{\min}$ ($v_x$: the
/// first $n$ entries of $v$, so $u^H v_x = \overline{u^H (A - \lambda I) u}/\sigma$), the step
/// grown by 1.5 on success and halved on failure, at most 60 steps per seed, stopping when the
/// step is below $10^{-7}(1 + |\lambda|)$. During the search $\sigma_{\min}^2$ is the smallest
/// eigenvalue of $(A - \lambda I)(A - \lambda I)^H + BB^H$ by warm-started inverse iteration
/// (a Cholesky factorisation per point); the value reported is recomputed at the minimiser by
/// the one-sided Jacobi SVD of the pencil, accurate to about $\varepsilon\\|[A, B]\\|$.
///
/// **Accuracy.** The value is $\sigma_{\min}$ at an actual $\lambda$, so it is an upper bound
/// of the distance (to that rounding), and a local minimum: $\lambda$ to about
/// $10^{-7}(1 + |\lambda|)$, $\sigma$ to second order in that. It is the global minimum when the
/// minimiser's basin contains an eigenvalue of $A$ (typical: the minimiser tends to an
/// eigenvalue as the distance tends to 0), but that is not guaranteed; no lower bound is
/// computed.
///
/// Returns `None` when an SVD fails to converge.
pub fn distance_to_uncontrollability(a: &DMatrix<f64>, b: &DMatrix<f64>, eigs: &[Complex64]) -> Option<Distance> {
    let n = a.nrows();
    let m = b.ncols();
    let ac = a.map(|x| Complex64::new(x, 0.0));
    let bb = b.map(|x| Complex64::new(x, 0.0));
    let bbh = &bb * bb.adjoint();
    let pencil = |l: Complex64| {
        DMatrix::from_fn(n, n + m, |i, j| {
            if j < n {
                ac[(i, j)] - if i == j { l } else { Complex64::new(0.0, 0.0) }
            } else {
                bb[(i, j - n)]
            }
        })
    };
    // sigma_min^2 = lambda_min((A - l I)(A - l I)^H + B B^H) by inverse iteration (Cholesky),
    // warm-started: cheap, accurate to eps ||M||^2 / sigma, used for the search only. The Gram
    // matrix is formed in O(n^2) per point from K = A A^H + B B^H:
    // (A - l I)(A - l I)^H + B B^H = K - conj(l) A - l A^H + |l|^2 I.
    let ah = ac.adjoint();
    let kk = &ac * &ah + &bbh;
    let fast =
        |l: Complex64, warm: &nalgebra::DVector<Complex64>| -> Option<(f64, nalgebra::DVector<Complex64>, Complex64)> {
            let (lc, l2) = (l.conj(), l.norm_sqr());
            let mut g = kk.clone();
            for j in 0..n {
                for i in 0..n {
                    g[(i, j)] -= lc * ac[(i, j)] + l * ah[(i, j)];
                }
                g[(j, j)] += l2;
            }
            let gn = g.norm();
            let chol = g.cholesky()?;
            let mut x = warm.clone();
            let mut y = x.clone();
            let mut mu = 0.0;
            for _ in 0..40 {
                y.copy_from(&x);
                chol.solve_mut(&mut y);
                let yn = y.norm();
                if !(yn.is_finite() && yn > 0.0) {
                    return None;
                }
                x.copy_from(&y);
                x.unscale_mut(yn);
                // 1/||G^-1 x|| for the previous unit x: converges to lambda_min from above.
                let next = 1.0 / yn;
                let done = (mu - next).abs() <= 1e-13 * next + 1e-15 * gn;
                mu = next;
                if done {
                    break;
                }
            }
            let sigma = mu.max(0.0).sqrt();
            if sigma == 0.0 {
                return None;
            }
            // u^H v_x with v = M^H u / sigma: conj(u^H (A - l I) u) / sigma.
            let alx = &ac * &x - &x * l;
            let w = x.dotc(&alx).conj() / sigma;
            Some((sigma, x, w))
        };
    let start = nalgebra::DVector::from_element(n, Complex64::new(1.0 / (n as f64).sqrt(), 0.0));
    let mut evaluations = 0;
    let mut seeds: Vec<(f64, Complex64, nalgebra::DVector<Complex64>)> = Vec::new();
    let mut candidates: Vec<Complex64> = Vec::new();
    for z in eigs {
        let z = Complex64::new(z.re, z.im.abs());
        if candidates.iter().any(|s| (s - z).norm() <= 1e-12 * (1.0 + z.norm())) {
            continue;
        }
        candidates.push(z);
    }
    if candidates.is_empty() {
        candidates.push(Complex64::new(0.0, 0.0));
    }
    for &z in &candidates {
        evaluations += 1;
        match fast(z, &start) {
            Some((s, u, _)) => seeds.push((s, z, u)),
            // Cholesky breaks down: (numerically) singular, the distance is at rounding level.
            None => seeds.push((0.0, z, start.clone())),
        }
    }
    seeds.sort_by(|p, q| p.0.total_cmp(&q.0));
    let scale = a.norm() + b.norm();
    let mut points: Vec<Complex64> = Vec::new();
    for (s0, z0, u0) in seeds.iter().take(3) {
        let (mut l, mut s, mut u) = (*z0, *s0, u0.clone());
        if s == 0.0 {
            points.push(l);
            continue;
        }
        let Some((_, _, mut w)) = fast(l, &u) else {
            points.push(l);
            continue;
        };
        evaluations += 1;
        let mut step = s.max(1e-6 * scale).max(f64::MIN_POSITIVE);
        for _ in 0..60 {
            let g = Complex64::new(-w.re, w.im);
            let gn = g.norm();
            if gn < 1e-14 {
                break;
            }
            let trial = l - g * (step / gn);
            evaluations += 1;
            match fast(trial, &u) {
                Some((st, ut, wt)) if st < s => {
                    (l, s, u, w) = (trial, st, ut, wt);
                    step *= 1.5;
                }
                Some(_) => step *= 0.5,
                None => {
                    l = trial;
                    break;
                }
            }
            if step < 1e-7 * (1.0 + l.norm()) {
                break;
            }
        }
        points.push(l);
    }
    // The values reported come from the accurate (Jacobi) SVD at the points found.
    let mut best: Option<Distance> = None;
    for l in points {
        evaluations += 1;
        let v = sigma_min(pencil(l))?;
        if best.is_none_or(|d| v < d.value) {
            best = Some(Distance { value: v, at: Complex64::new(l.re, l.im.abs()), evaluations: 0 });
        }
    }
    best.map(|d| Distance { evaluations, ..d })
}

/// The transfer function $C(sI - A)^{-1}B + D$ of a single-input single-output model, from
/// $\det(sI - A + BC) = \det(sI - A)\\,(1 + C(sI - A)^{-1}B)$: numerator
/// $\det(sI - A + BC) - \det(sI - A) + D\det(sI - A)$ over $\det(sI - A)$, the
/// characteristic polynomials from the eigenvalues. Numerator coefficients below
/// $10^3\\,n\\,\varepsilon$ times the larger of the two characteristic polynomials'
/// coefficients at that power are rounding and are dropped. The ratio is not reduced: an
/// uncontrollable or unobservable mode appears as a pole–zero cancellation.
///
/// # Errors
/// [`SystemError::EigenNotConverged`], or [`SystemError::TransferFunction`] when the
/// polynomials are not finite.
pub fn transfer_function(a: &DMatrix<f64>, b: &DMatrix<f64>, c: &DMatrix<f64>, d: f64) -> Result<Tf, SystemError> {
    let n = a.nrows();
    let p0 = Poly::from_roots(&eigenvalues(a)?);
    let p1 = Poly::from_roots(&eigenvalues(&(a - b * c))?);
    let coeff = |p: &Poly, k: usize| p.coeffs().get(k).copied().unwrap_or(0.0);
    let num: Vec<f64> = (0..=n)
        .map(|k| {
            let (c1, c0) = (coeff(&p1, k), coeff(&p0, k));
            let v = c1 - c0 + d * c0;
            let noise = 1e3 * n as f64 * f64::EPSILON * c1.abs().max(c0.abs());
            if (c1 - c0).abs() <= noise && d == 0.0 {
                0.0
            } else {
                v
            }
        })
        .collect();
    Ok(Tf::from_polys(Poly::from_ascending(num), p0)?)
}

fn inf_norm(m: &DMatrix<f64>) -> f64 {
    m.row_iter().map(|r| r.iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max)
}

impl System {
    /// The linearisation at $(x^*, u^*)$ and $t = 0$; `u = None` takes the nominal inputs.
    /// See [`System::linearise_at`].
    ///
    /// ```
    /// use lure_system::{System, SystemSpec};
    /// // A double integrator x1' = x2, x2' = u1, measured by x1: controllable and observable,
    /// // G(s) = 1/s^2.
    /// let s = System::new(&SystemSpec { states: &["x2", "u1"], inputs: &[0.0], outputs: &["x1"], ..Default::default() })?;
    /// let l = s.linearise(&[0.0, 0.0], None)?;
    /// assert_eq!((l.controllable, l.observable), (Some(true), Some(true)));
    /// let g = l.transfer_function.unwrap();
    /// assert!((g.eval(lure_lti::Complex64::new(2.0, 0.0)).re - 0.25).abs() < 1e-12);
    /// assert!(l.is_equilibrium);
    /// # Ok::<(), lure_system::SystemError>(())
    /// ```
    ///
    /// # Errors
    /// As [`System::linearise_at`].
    pub fn linearise(&self, x: &[f64], u: Option<&[f64]>) -> Result<Linearisation, SystemError> {
        self.linearise_at(x, u, 0.0)
    }

    /// The linearisation at $(x^*, u^*, t)$: $A, B, C, D$ from the exact symbolic
    /// derivatives, the eigenvalues of $A$, controllability and observability by the rank
    /// ([`rank`]) of the Kalman matrices (observability by duality, $(A^T, C^T)$), Eising's
    /// distances ([`distance_to_uncontrollability`]), the transfer function when $m = p = 1$
    /// ([`transfer_function`]) and whether the point is an equilibrium.
    ///
    /// # Errors
    /// [`SystemError::WrongCount`] (field `x` or `u`), [`SystemError::NonFinite`] naming the
    /// coordinate (`x2`, `u1`, `t`), [`SystemError::NotFinite`] when $f$ or a Jacobian is not
    /// finite at the point, [`SystemError::EigenNotConverged`].
    pub fn linearise_at(&self, x: &[f64], u: Option<&[f64]>, t: f64) -> Result<Linearisation, SystemError> {
        let (n, m, p) = (self.states(), self.inputs(), self.outputs());
        let u = u.unwrap_or(self.nominal_inputs());
        if x.len() != n {
            return Err(SystemError::WrongCount { field: "x", expected: n, got: x.len() });
        }
        if u.len() != m {
            return Err(SystemError::WrongCount { field: "u", expected: m, got: u.len() });
        }
        for (i, v) in x.iter().enumerate() {
            if !v.is_finite() {
                return Err(SystemError::NonFinite { field: format!("x{}", i + 1), value: *v });
            }
        }
        for (i, v) in u.iter().enumerate() {
            if !v.is_finite() {
                return Err(SystemError::NonFinite { field: format!("u{}", i + 1), value: *v });
            }
        }
        if !t.is_finite() {
            return Err(SystemError::NonFinite { field: "t".to_string(), value: t });
        }
        let fv = self.eval(x, u, t);
        if fv.iter().any(|v| !v.is_finite()) {
            return Err(SystemError::NotFinite { what: "f(x, u)" });
        }
        let a = self.jacobian_x(x, u, t);
        let bm = self.jacobian_u(x, u, t);
        let cm = self.output_jacobian_x(x, u, t);
        let dm = self.output_jacobian_u(x, u, t);
        for (what, mat) in
            [("the Jacobian A", &a), ("the Jacobian B", &bm), ("the Jacobian C", &cm), ("the Jacobian D", &dm)]
        {
            if mat.iter().any(|v| !v.is_finite()) {
                return Err(SystemError::NotFinite { what });
            }
        }
        let eigs = eigenvalues(&a)?;
        let (controllability, distance_c) = if m > 0 {
            (Some(rank(&controllability_matrix(&a, &bm))?), distance_to_uncontrollability(&a, &bm, &eigs))
        } else {
            (None, None)
        };
        let (observability, distance_o) = if p > 0 {
            let at = a.transpose();
            let ct = cm.transpose();
            (Some(rank(&controllability_matrix(&at, &ct))?), distance_to_uncontrollability(&at, &ct, &eigs))
        } else {
            (None, None)
        };
        let transfer = if m == 1 && p == 1 { Some(transfer_function(&a, &bm, &cm, dm[(0, 0)])?) } else { None };
        let residual = fv.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let xn = x.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let un = u.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let residual_scale = inf_norm(&a) * xn + if m > 0 { inf_norm(&bm) * un } else { 0.0 };
        Ok(Linearisation {
            x: x.to_vec(),
            u: u.to_vec(),
            t,
            controllable: controllability.as_ref().map(|r| r.rank == n),
            observable: observability.as_ref().map(|r| r.rank == n),
            a,
            b: (m > 0).then_some(bm),
            d: (m > 0 && p > 0).then_some(dm),
            c: (p > 0).then_some(cm),
            eigenvalues: eigs,
            controllability,
            observability,
            distance_to_uncontrollability: distance_c,
            distance_to_unobservability: distance_o,
            transfer_function: transfer,
            residual,
            residual_scale,
            is_equilibrium: residual <= 1e-9 * residual_scale,
        })
    }
}
