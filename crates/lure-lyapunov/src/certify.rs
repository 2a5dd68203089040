//! Certified verdicts on $A^TP + PA = -Q$: whether $A$ is Hurwitz, whether the exact solution
//! $P$ is positive definite, and a rigorous bound on the error of the computed $P$.
//!
//! # Method
//! Everything is done in the balanced coordinates of [`crate::equation`] ($B = D^{-1}AD$,
//! $Q_D = DQD$, $P_D = DPD$; every statement below is invariant under this congruence).
//!
//! 1. **Refinement.** The computed $P_h$ is refined once or twice: the residual
//!    $R = B^T\tilde P + \tilde PB + Q_D$ of $\tilde P = P_h + P_l$ is enclosed by accurate dot
//!    products ([`crate::rigor::dot_enclosure`]), and the correction solving
//!    $B^T\Delta + \Delta B = -R$ is added to $P_l$. The pair $P_h + P_l$ carries about twice the
//!    working precision, so a solution entry such as $b^2/4 + 1/2$ with $b = 10^{10}$ (whose
//!    $1/2$ is below the last bit of $b^2/4$) still has a residual far below $Q$.
//! 2. **Hurwitz.** With $M \succ 0$ (the user's $Q_D$ when interval $LDL^T$ proves it positive
//!    definite, otherwise $M = I$ and a second, auxiliary solve) and its refined solution
//!    $\tilde P_M$, a bound $-\beta M \preceq R_M \preceq \beta M$ is proved. If $\beta < 1$, then
//!    $\tilde P_M$ solves the equation exactly for $\tilde M = M - R_M \succeq (1 - \beta)M \succ 0$,
//!    so if $\tilde P_M \succ 0$ (proved by interval $LDL^T$), $V = x^T\tilde P_Mx$ is a strict
//!    Lyapunov function and $A$ is Hurwitz (Lyapunov's theorem); if $\tilde P_M$ is proved not
//!    positive definite, $A$ has an eigenvalue with positive real part (the inertia theorem of
//!    Ostrowski & Schneider, *Some theorems on the inertia of general matrices*, J. Math. Anal.
//!    Appl. 4, 1962: $A^T H + HA \prec 0$ implies that $H$ is nonsingular with as many negative
//!    eigenvalues as $A$ has eigenvalues in the open right half-plane). Failing both, the trace
//!    ($\operatorname{tr}A \ge 0$) and, for $n = 2$, the determinant ($\det A \le 0$) are tried
//!    as rigorous certificates that $A$ is not Hurwitz.
//! 3. **Positive definiteness of the exact $P$ and the error bound.** For Hurwitz $A$, the
//!    error $E = P - \tilde P$ solves $B^TE + EB = -R$, so $E = \int_0^\infty e^{B^Tt}Re^{Bt}dt$,
//!    which is monotone in $R$: from $-\rho M \preceq R \preceq \rho M$,
//!    $-\rho P_M \preceq E \preceq \rho P_M$ with $P_M \preceq \tilde P_M/(1 - \beta)$. Hence
//!    $P \succeq \tilde P - N$ and $P \preceq \tilde P + N$, $N = \rho\tilde P_M/(1-\beta)$; $P$ is
//!    proved positive definite when $\tilde P - N \succ 0$ is (for $Q \succ 0$ it is immediate:
//!    $P = \int e^{A^Tt}Qe^{At}dt \succ 0$), and proved not positive definite by a vector $x$ with
//!    $x^T(\tilde P + N)x \le 0$. The entries obey $|E_{ij}| \le \sqrt{N_{ii}N_{jj}}$, which gives
//!    the rigorous Frobenius bound on $P - P_{\text{reported}}$ (mapped back by $D^{-1}$, plus the
//!    rounding of $P_h + P_l$ to the reported floating-point $P$). When $A$ is proved to have an
//!    eigenvalue in the open right half-plane and $Q \succ 0$, no solution is positive definite
//!    (inertia theorem again).
//!
//! What cannot be proved is reported as undecided, never as a yes or a no.

use crate::definite::{interval_pd, jacobi_eigenvalues};
use crate::equation::{measure, prepare, Kind, LyapunovSolution, Prepared};
use crate::error::LyapunovError;
use crate::rigor::{add, apply, div, dot_enclosure, mid, mul, pt, sqr, sub, two_sum};
use lure_expr::{Func, Interval};
use nalgebra::DMatrix;

/// The proved verdicts on a Lyapunov equation (`None`: undecided).
#[derive(Debug, Clone, PartialEq)]
pub struct Certificate {
    /// $A$ proved Hurwitz (`Some(true)`) or proved not Hurwitz (`Some(false)`).
    pub hurwitz: Option<bool>,
    /// The exact solution $P$ proved positive definite, or proved not.
    pub positive_definite: Option<bool>,
    /// A rigorous bound on $\\|P - P_{\text{reported}}\\|_F$ for the exact $P$ (when $A$ is
    /// proved Hurwitz and the bound is finite).
    pub error_bound: Option<f64>,
    /// The proved $\beta$ of the refined residual of the matrix used for the Hurwitz proof,
    /// $-\beta M \preceq R_M \preceq \beta M$ (`None` if no finite bound was proved).
    pub beta: Option<f64>,
    /// Which matrix $M$ the Hurwitz proof used: `"Q"` or `"I"` (the auxiliary equation).
    pub reference: &'static str,
    /// How the verdicts were reached, or why they were not.
    pub method: String,
}

/// A solution with its certificate.
#[derive(Debug, Clone, PartialEq)]
pub struct CertifiedSolution {
    /// The solution (the refined $P$, rounded to floating point, with its measures).
    pub solution: LyapunovSolution,
    /// What is proved about it.
    pub certificate: Certificate,
}

type IMat = Vec<Vec<Interval>>;

/// Solves $A^TP + PA = -Q$ and certifies what can be proved about it (see the module
/// documentation).
///
/// # Errors
/// As [`crate::solve_continuous`].
pub fn solve_continuous_certified(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<CertifiedSolution, LyapunovError> {
    let prep = prepare(a, q, Kind::Continuous)?;
    let n = a.nrows();
    let d = &prep.d;
    // The symmetric part of Q (the quadratic form is all that matters), balanced, enclosed.
    let qz: IMat = (0..n)
        .map(|i| {
            (0..n).map(|j| mul(mul(mul(add(pt(q[(i, j)]), pt(q[(j, i)])), pt(0.5)), pt(d[i])), pt(d[j]))).collect()
        })
        .collect();
    let qz_mid = DMatrix::from_fn(n, n, |i, j| mid(qz[i][j]));
    let main = refine(&prep, &qz_mid, &qz)?;
    let q_pd = interval_pd(&qz);
    // Reference matrices M for the Hurwitz proof, tried in turn: Q itself when it is proved
    // positive definite; then auxiliary equations with M = I in coordinates x = Sz, S = I and
    // S = diag(2^round(-log2(p_ii)/2)) from the computed P (unit-diagonal coordinates, where
    // an ill-scaled P is well scaled).
    let mut method = Vec::new();
    let mut unstable_eigenvalue = false;
    let mut hurwitz = None;
    let mut chosen: Option<Reference> = None;
    let mut tried: Vec<Reference> = Vec::new();
    if q_pd == Some(true) {
        tried.push(Reference {
            name: "Q",
            m: qz.clone(),
            beta: relative_bound(&main.r, &qz),
            pm: main.enclosure(),
            ph: main.ph.clone(),
        });
    }
    let from_p: Vec<f64> = (0..n)
        .map(|i| {
            let v = (main.ph[(i, i)] / d[i] / d[i]).abs();
            if v.is_normal() {
                2f64.powi((-0.5 * v.log2()).round().clamp(-400.0, 400.0) as i32)
            } else {
                1.0
            }
        })
        .collect();
    let scalings: [(&'static str, Vec<f64>); 2] = [("I", vec![1.0; n]), ("I in unit-diagonal coordinates", from_p)];
    let mut k = 0;
    loop {
        if k >= tried.len() {
            // Build the next auxiliary reference lazily (each costs a Schur form and solves).
            let next = tried.len() - usize::from(q_pd == Some(true));
            if next >= scalings.len() {
                break;
            }
            match auxiliary(a, &prep, scalings[next].0, &scalings[next].1) {
                Some(r) => tried.push(r),
                None => {
                    // (an inexact scaling or a failed solve: skip it)
                    tried.push(Reference {
                        name: scalings[next].0,
                        m: Vec::new(),
                        beta: None,
                        pm: Vec::new(),
                        ph: DMatrix::zeros(0, 0),
                    });
                }
            }
        }
        let r = &tried[k];
        k += 1;
        if r.m.is_empty() {
            continue;
        }
        match r.beta {
            Some(bm) if bm < 1.0 => {
                let pm_pd = interval_pd(&r.pm).or_else(|| nonpositive_direction(&r.ph, &r.pm).then_some(false));
                match pm_pd {
                    Some(true) => {
                        hurwitz = Some(true);
                        method.push(format!(
                            "refined solution for M = {}: -beta M <= R <= beta M with beta = {bm:.3e} < 1 and P > 0 (interval LDL'): x'Px is a strict Lyapunov function, so A is Hurwitz",
                            r.name
                        ));
                    }
                    Some(false) => {
                        hurwitz = Some(false);
                        unstable_eigenvalue = true;
                        method.push(format!(
                            "refined solution for M = {}: -beta M <= R <= beta M with beta = {bm:.3e} < 1 and P not positive definite: by the inertia theorem A has an eigenvalue with positive real part",
                            r.name
                        ));
                    }
                    None => method
                        .push(format!("M = {}: the definiteness of its P is not decided at rounding level", r.name)),
                }
            }
            Some(bm) => method.push(format!("M = {}: residual too large (beta = {bm:.3e} >= 1)", r.name)),
            None => method.push(format!("M = {}: no bound on the residual", r.name)),
        }
        if hurwitz.is_some() {
            chosen = Some(tried[k - 1].clone());
            break;
        }
    }
    let reference = chosen.as_ref().map(|r| r.name).unwrap_or("none");
    let beta_m = chosen.as_ref().and_then(|r| r.beta);
    if hurwitz.is_none() {
        if let Some(why) = not_hurwitz_by_coefficients(a) {
            hurwitz = Some(false);
            method.push(why);
        }
    }
    // Definiteness of the exact P and the error bound.
    let mut positive_definite = None;
    let mut error_bound = None;
    if let (Some(true), Some(refm)) = (hurwitz, &chosen) {
        if q_pd == Some(true) {
            positive_definite = Some(true);
            method.push("Q > 0 and A Hurwitz: the exact P is positive definite".to_string());
        }
        let rho = if refm.name == "Q" { refm.beta } else { relative_bound(&main.r, &refm.m) };
        if let (Some(bm), Some(rho)) = (refm.beta, rho) {
            // N = rho / (1 - beta) * P_M.
            let k = div(pt(rho), sub(pt(1.0), pt(bm)));
            let nmat: IMat = refm.pm.iter().map(|r| r.iter().map(|v| mul(k, *v)).collect()).collect();
            let p = main.enclosure();
            if positive_definite.is_none() {
                let lower: IMat = (0..n).map(|i| (0..n).map(|j| sub(p[i][j], nmat[i][j])).collect()).collect();
                let upper: IMat = (0..n).map(|i| (0..n).map(|j| add(p[i][j], nmat[i][j])).collect()).collect();
                if interval_pd(&lower) == Some(true) {
                    positive_definite = Some(true);
                    method.push("P - N > 0 (N the proved error bound): the exact P is positive definite".to_string());
                } else if nonpositive_direction(&main.ph, &upper) {
                    positive_definite = Some(false);
                    method.push("x'(P + N)x <= 0 for some x: the exact P is not positive definite".to_string());
                } else {
                    method.push("the definiteness of the exact P is not decided within its error bound".to_string());
                }
            }
            error_bound = frobenius_error(&prep, &main, &nmat);
        } else if positive_definite.is_none() {
            method.push("no bound on the error of P: its definiteness is not decided".to_string());
        }
    } else if hurwitz == Some(false) && unstable_eigenvalue && q_pd == Some(true) {
        positive_definite = Some(false);
        method.push(
            "Q > 0 and A has an eigenvalue with positive real part: no solution is positive definite".to_string(),
        );
    } else if hurwitz == Some(false) && q_pd == Some(true) && trace_nonnegative_strict(a) {
        positive_definite = Some(false);
        method.push("Q > 0 and tr A > 0: no solution is positive definite".to_string());
    }
    let p = prep.to_original(&main.rounded());
    let solution = measure(a, q, p, &prep);
    Ok(CertifiedSolution {
        solution,
        certificate: Certificate {
            hurwitz,
            positive_definite,
            error_bound,
            beta: beta_m,
            reference,
            method: method.join("; "),
        },
    })
}

/// A reference equation for the Hurwitz proof, in the main (balanced) coordinates: its matrix
/// $M \succ 0$, the proved $\beta$ of its refined solution's residual, that solution's
/// enclosure, and its floating-point part.
#[derive(Debug, Clone)]
struct Reference {
    name: &'static str,
    m: IMat,
    beta: Option<f64>,
    pm: IMat,
    ph: DMatrix<f64>,
}

/// The auxiliary equation $\hat A^T\hat P + \hat P\hat A = -I$ for $\hat A = S^{-1}AS$ (its own
/// balancing on top), solved, refined, and mapped exactly into the main coordinates: with
/// $x = Tw$ the total diagonal scaling of the auxiliary and $k_i = d_i/t_i$, the matrix is
/// $M = \operatorname{diag}(k_i^2)$ and its solution $K\hat P_wK$. `None` when a scaling is not
/// exact in floating point or the solve fails.
fn auxiliary(a: &DMatrix<f64>, main: &Prepared, name: &'static str, s: &[f64]) -> Option<Reference> {
    let n = a.nrows();
    let a2 = DMatrix::from_fn(n, n, |i, j| a[(i, j)] * s[j] / s[i]);
    if (0..n).any(|i| (0..n).any(|j| a2[(i, j)] * s[i] / s[j] != a[(i, j)])) {
        return None;
    }
    let prep2 = prepare(&a2, &DMatrix::identity(n, n), Kind::Continuous).ok()?;
    let id: IMat = (0..n).map(|i| (0..n).map(|j| pt(if i == j { 1.0 } else { 0.0 })).collect()).collect();
    let r = refine(&prep2, &DMatrix::identity(n, n), &id).ok()?;
    let beta = relative_bound(&r.r, &id);
    let k: Vec<f64> = (0..n).map(|i| main.d[i] / (s[i] * prep2.d[i])).collect();
    let exact = |v: f64, f: f64| v == 0.0 || ((v * f).is_normal() && (v * f) / f == v);
    let mut pm = vec![vec![pt(0.0); n]; n];
    let mut ph = DMatrix::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            let f = k[i] * k[j];
            if !exact(r.ph[(i, j)], f) || !exact(r.pl[(i, j)], f) {
                return None;
            }
            ph[(i, j)] = r.ph[(i, j)] * f;
            pm[i][j] = add(pt(r.ph[(i, j)] * f), pt(r.pl[(i, j)] * f));
        }
    }
    let m: IMat =
        (0..n).map(|i| (0..n).map(|j| if i == j { mul(pt(k[i]), pt(k[i])) } else { pt(0.0) }).collect()).collect();
    if m.iter().enumerate().any(|(i, r)| !(r[i].lo > 0.0 && r[i].lo == r[i].hi)) {
        return None;
    }
    Some(Reference { name, m, beta, pm, ph })
}

/// A refined solution $P_h + P_l$ with the enclosure of its residual.
struct Refined {
    ph: DMatrix<f64>,
    pl: DMatrix<f64>,
    r: IMat,
}

impl Refined {
    fn enclosure(&self) -> IMat {
        let n = self.ph.nrows();
        (0..n).map(|i| (0..n).map(|j| add(pt(self.ph[(i, j)]), pt(self.pl[(i, j)]))).collect()).collect()
    }

    fn rounded(&self) -> DMatrix<f64> {
        &self.ph + &self.pl
    }
}

/// Solves for the right-hand side `c` (enclosed by `c_iv`) and refines (at most 3 steps, while
/// the residual decreases).
fn refine(prep: &Prepared, c: &DMatrix<f64>, c_iv: &IMat) -> Result<Refined, LyapunovError> {
    let n = c.nrows();
    let ph = prep.solve_balanced(c)?;
    let mut pl = DMatrix::zeros(n, n);
    let mut r = residual(&prep.b, &ph, &pl, c_iv);
    let mut rn = frobenius_upper(&r).unwrap_or(f64::INFINITY);
    for _ in 0..3 {
        if rn == 0.0 || !rn.is_finite() {
            break;
        }
        let rmid = DMatrix::from_fn(n, n, |i, j| mid(r[i][j]));
        if rmid.iter().any(|v| !v.is_finite()) {
            break;
        }
        let delta = prep.solve_balanced(&rmid)?;
        let pl2 = &pl + delta;
        let r2 = residual(&prep.b, &ph, &pl2, c_iv);
        let rn2 = frobenius_upper(&r2).unwrap_or(f64::INFINITY);
        if !(rn2 < rn) {
            break;
        }
        pl = pl2;
        r = r2;
        rn = rn2;
    }
    Ok(Refined { ph, pl, r })
}

/// Encloses $B^T(P_h + P_l) + (P_h + P_l)B + C$ (symmetric; the upper triangle is computed).
fn residual(b: &DMatrix<f64>, ph: &DMatrix<f64>, pl: &DMatrix<f64>, c: &IMat) -> IMat {
    let n = b.nrows();
    let mut r = vec![vec![pt(0.0); n]; n];
    for i in 0..n {
        for j in i..n {
            // A point C entry joins the accurate sum (the residual is the small difference of
            // B'P + PB and -C); an interval one is added afterwards.
            let cij = c[i][j];
            let exact_c = cij.lo == cij.hi;
            let terms = (0..n)
                .flat_map(|k| {
                    [(b[(k, i)], ph[(k, j)]), (b[(k, i)], pl[(k, j)]), (ph[(i, k)], b[(k, j)]), (pl[(i, k)], b[(k, j)])]
                })
                .chain(std::iter::once(if exact_c { (cij.lo, 1.0) } else { (0.0, 0.0) }));
            let v = dot_enclosure(terms);
            let v = if exact_c { v } else { add(v, cij) };
            r[i][j] = v;
            r[j][i] = v;
        }
    }
    r
}

/// An upper bound on the Frobenius norm of every matrix in the enclosure: the smaller of
/// $\sqrt{\sum m_{ij}^2}$ and $n\max|m_{ij}|$ (the second avoids the underflow of the squares
/// of tiny entries).
fn frobenius_upper(m: &IMat) -> Option<f64> {
    let mut s = pt(0.0);
    let mut amax = 0.0f64;
    for row in m {
        for v in row {
            if v.is_nan() || !v.lo.is_finite() || !v.hi.is_finite() {
                return None;
            }
            s = add(s, pt(sqr(*v).hi));
            amax = amax.max(v.lo.abs()).max(v.hi.abs());
        }
    }
    let r = apply(s, Func::Sqrt).hi.min(mul(pt(m.len() as f64), pt(amax)).hi);
    r.is_finite().then_some(r)
}

/// A proved $\beta$ with $-\beta M \preceq R \preceq \beta M$ for $M \succ 0$: for diagonal $M$
/// the Frobenius norm of $M^{-1/2}RM^{-1/2}$; otherwise a float estimate inflated until
/// interval $LDL^T$ proves $\beta M \mp R \succ 0$.
fn relative_bound(r: &IMat, m: &IMat) -> Option<f64> {
    let n = m.len();
    if r.iter().all(|row| row.iter().all(|v| v.lo == 0.0 && v.hi == 0.0)) {
        return Some(0.0);
    }
    let diagonal = (0..n).all(|i| (0..n).all(|j| i == j || (m[i][j].lo == 0.0 && m[i][j].hi == 0.0)));
    if diagonal {
        let s: Vec<Interval> = (0..n).map(|i| apply(m[i][i], Func::Sqrt)).collect();
        if s.iter().any(|v| !(v.lo > 0.0)) {
            return None;
        }
        let scaled: IMat = (0..n).map(|i| (0..n).map(|j| div(div(r[i][j], s[i]), s[j])).collect()).collect();
        return frobenius_upper(&scaled);
    }
    let rmid = DMatrix::from_fn(n, n, |i, j| mid(r[i][j]));
    let mmid = DMatrix::from_fn(n, n, |i, j| mid(m[i][j]));
    let lmin = jacobi_eigenvalues(&mmid)
        .or_else(|| {
            nalgebra::SymmetricEigen::try_new(mmid.clone(), f64::EPSILON, 100 * n)
                .map(|e| e.eigenvalues.iter().copied().collect())
        })?
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    if !(lmin > 0.0) {
        return None;
    }
    let mut beta = (2.0 * rmid.norm() / lmin).max(f64::MIN_POSITIVE);
    for _ in 0..6 {
        if !beta.is_finite() {
            return None;
        }
        let plus: IMat = (0..n).map(|i| (0..n).map(|j| add(mul(pt(beta), m[i][j]), r[i][j])).collect()).collect();
        let minus: IMat = (0..n).map(|i| (0..n).map(|j| sub(mul(pt(beta), m[i][j]), r[i][j])).collect()).collect();
        if interval_pd(&plus) == Some(true) && interval_pd(&minus) == Some(true) {
            return Some(beta);
        }
        beta *= 8.0;
    }
    None
}

/// Whether some $x$ (an eigenvector of the smallest eigenvalue of `approx`) has
/// $x^TMx \le 0$ for every matrix in the enclosure `m`.
fn nonpositive_direction(approx: &DMatrix<f64>, m: &IMat) -> bool {
    let n = approx.nrows();
    let Some(eig) = nalgebra::SymmetricEigen::try_new(approx.clone(), f64::EPSILON, 100 * n.max(1)) else {
        return false;
    };
    let (k, _) =
        eig.eigenvalues.iter().enumerate().fold((0, f64::INFINITY), |a, (i, v)| if *v < a.1 { (i, *v) } else { a });
    let x: Vec<f64> = eig.eigenvectors.column(k).iter().copied().collect();
    if x.iter().all(|v| *v == 0.0) || x.iter().any(|v| !v.is_finite()) {
        return false;
    }
    let mut acc = pt(0.0);
    for i in 0..n {
        let mut y = pt(0.0);
        for j in 0..n {
            y = add(y, mul(m[i][j], pt(x[j])));
        }
        acc = add(acc, mul(pt(x[i]), y));
    }
    acc.hi <= 0.0
}

/// The rigorous Frobenius bound on $P - P_{\text{reported}}$ in the original coordinates:
/// $|E_{ij}| \le \sqrt{N_{ii}N_{jj}}$ plus the rounding of $P_h + P_l$, divided by $d_id_j$.
fn frobenius_error(prep: &Prepared, main: &Refined, nmat: &IMat) -> Option<f64> {
    let n = main.ph.nrows();
    let d = &prep.d;
    let mut t = vec![vec![pt(0.0); n]; n];
    for i in 0..n {
        for j in 0..n {
            let (_, round) = two_sum(main.ph[(i, j)], main.pl[(i, j)]);
            let e =
                mul(apply(pt(nmat[i][i].hi.max(0.0)), Func::Sqrt), apply(pt(nmat[j][j].hi.max(0.0)), Func::Sqrt)).hi;
            t[i][j] = pt(div(div(add(pt(e), pt(round.abs())), pt(d[i])), pt(d[j])).hi);
        }
    }
    frobenius_upper(&t)
}

/// Rigorous necessary conditions for a Hurwitz matrix that fail: $\operatorname{tr}A \ge 0$, or
/// for $n = 2$, $\det A \le 0$ (the characteristic polynomial $s^2 - \operatorname{tr}A\,s +
/// \det A$ of a Hurwitz matrix has positive coefficients).
fn not_hurwitz_by_coefficients(a: &DMatrix<f64>) -> Option<String> {
    let n = a.nrows();
    let tr = (0..n).fold(pt(0.0), |s, i| add(s, pt(a[(i, i)])));
    if tr.lo >= 0.0 {
        return Some("tr A >= 0: A is not Hurwitz".to_string());
    }
    if n == 2 {
        let det = sub(mul(pt(a[(0, 0)]), pt(a[(1, 1)])), mul(pt(a[(0, 1)]), pt(a[(1, 0)])));
        if det.hi <= 0.0 {
            return Some("det A <= 0 (n = 2): A is not Hurwitz".to_string());
        }
    }
    None
}

/// Whether $\operatorname{tr}A > 0$ is proved (then some eigenvalue has positive real part).
fn trace_nonnegative_strict(a: &DMatrix<f64>) -> bool {
    (0..a.nrows()).fold(pt(0.0), |s, i| add(s, pt(a[(i, i)]))).lo > 0.0
}

/// Whether $A$ is proved not Hurwitz by its trace or ($n = 2$) determinant; for the case where
/// the Lyapunov equation has no unique solution.
pub fn not_hurwitz_certificate(a: &DMatrix<f64>) -> Option<String> {
    not_hurwitz_by_coefficients(a)
}
