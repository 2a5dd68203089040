//! Certified Lyapunov verdicts at every scale: uniqueness decided by the eigenvalues' accuracy,
//! positive definiteness of the exact solution proved (or reported undecided), rigorous error
//! bounds, and the transformation of the answers under time scaling ($A \to aA$:
//! $P \to P/a$), amplitude scaling ($Q \to sQ$: $P \to sP$) and state scaling
//! ($A \to D^{-1}AD$: $P \to DPD$).
//!
//! Expected values come from closed forms solved by hand (stated at each test) or from the
//! Kronecker form $(I\otimes A^T + A^T\otimes I)\,\mathrm{vec}\,P = -\mathrm{vec}\,Q$ solved here in
//! exact rational arithmetic.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use approx::{abs_diff_eq, assert_abs_diff_eq};
use lure_lyapunov::{definiteness, solve_continuous, solve_continuous_certified, LyapunovError};
use nalgebra::DMatrix;
use num_rational::BigRational;
use num_traits::{ToPrimitive, Zero};

const A_SCALES: [f64; 4] = [1e-6, 1e-3, 1e3, 1e6];
const B_SCALES: [f64; 4] = [1e-9, 1e-4, 1e4, 1e12];

fn rel(got: f64, want: f64) -> f64 {
    if want == 0.0 {
        got.abs()
    } else {
        ((got - want) / want).abs()
    }
}

fn q(v: f64) -> BigRational {
    BigRational::from_float(v).unwrap()
}

/// The exact solution of $A^TP + PA = -Q$ for floating-point data, by Gaussian elimination
/// over the rationals on the Kronecker form (column-major vec).
fn exact_lyapunov(a: &DMatrix<f64>, qm: &DMatrix<f64>) -> Vec<Vec<BigRational>> {
    let n = a.nrows();
    let m = n * n;
    let zero = BigRational::zero();
    let mut k = vec![vec![zero.clone(); m + 1]; m];
    // (A^T P + P A)_{ij} = sum_l a_li p_lj + sum_l p_il a_lj; unknown p_{ij} at index j*n + i.
    for i in 0..n {
        for j in 0..n {
            let row = j * n + i;
            for l in 0..n {
                k[row][j * n + l] += q(a[(l, i)]);
                k[row][l * n + i] += q(a[(l, j)]);
            }
            k[row][m] = -q(qm[(i, j)]);
        }
    }
    for col in 0..m {
        let piv = (col..m).find(|&r| !k[r][col].is_zero()).expect("singular Kronecker system");
        k.swap(col, piv);
        let p = k[col][col].clone();
        for c in col..=m {
            k[col][c] = &k[col][c] / &p;
        }
        for r in 0..m {
            if r != col && !k[r][col].is_zero() {
                let f = k[r][col].clone();
                for c in col..=m {
                    let v = &f * &k[col][c];
                    k[r][c] -= v;
                }
            }
        }
    }
    (0..n).map(|i| (0..n).map(|j| k[j * n + i][m].clone()).collect()).collect()
}

/// Whether the Frobenius norm of (computed - exact), evaluated exactly, is at most `bound`.
fn within(p: &DMatrix<f64>, exact: &[Vec<BigRational>], bound: f64) -> bool {
    let mut s = BigRational::zero();
    for i in 0..p.nrows() {
        for j in 0..p.ncols() {
            let d = q(p[(i, j)]) - &exact[i][j];
            s += &d * &d;
        }
    }
    let b = q(bound);
    s <= &b * &b
}

/// The Frobenius norm of (computed - exact), for messages.
fn exact_error(p: &DMatrix<f64>, exact: &[Vec<BigRational>]) -> f64 {
    let mut s = BigRational::zero();
    for i in 0..p.nrows() {
        for j in 0..p.ncols() {
            let d = q(p[(i, j)]) - &exact[i][j];
            s += &d * &d;
        }
    }
    s.to_f64().unwrap().sqrt()
}

/// Defect: A = diag(-1e-13, -1) was reported as having no unique solution (a threshold
/// relative to ||A||), though lambda_i + lambda_j >= 2e-13 exactly. Closed form for diagonal A
/// and Q = I: p_ii = 1 / (-2 a_ii). Time-scaled: A -> aA gives P -> P/a.
#[test]
fn tiny_eigenvalue_has_its_unique_solution_at_every_time_scale() {
    for &a in [1.0].iter().chain(A_SCALES.iter()) {
        let am = DMatrix::from_row_slice(2, 2, &[-1e-13 * a, 0.0, 0.0, -a]);
        let s = solve_continuous_certified(&am, &DMatrix::identity(2, 2)).unwrap();
        let want = [1.0 / (2.0 * 1e-13 * a), 1.0 / (2.0 * a)];
        assert!(rel(s.solution.p[(0, 0)], want[0]) < 1e-15 && rel(s.solution.p[(1, 1)], want[1]) < 1e-15, "a = {a}");
        assert_eq!(s.solution.p[(0, 1)], 0.0);
        assert_eq!(s.certificate.hurwitz, Some(true), "a = {a}: {}", s.certificate.method);
        assert_eq!(s.certificate.positive_definite, Some(true), "a = {a}");
        let bound = s.certificate.error_bound.unwrap();
        assert!(bound <= 1e-14 * want[0], "a = {a}: bound {bound}");
    }
    // Non-normal: A = [[t, 1], [0, -1]], t = -1e-13. By hand (Q = I): p11 = -1/(2t),
    // p12 = -p11/(t - 1), p22 = (1 + 2 p12)/2. Exact rational check of the error bound.
    let t = -1e-13;
    let am = DMatrix::from_row_slice(2, 2, &[t, 1.0, 0.0, -1.0]);
    let s = solve_continuous_certified(&am, &DMatrix::identity(2, 2)).unwrap();
    let p11 = -1.0 / (2.0 * t);
    let p12 = -p11 / (t - 1.0);
    let p22 = (1.0 + 2.0 * p12) / 2.0;
    for (got, want) in [(s.solution.p[(0, 0)], p11), (s.solution.p[(0, 1)], p12), (s.solution.p[(1, 1)], p22)] {
        assert!(rel(got, want) < 1e-13, "{got} vs {want}");
    }
    assert_eq!(s.certificate.hurwitz, Some(true), "{}", s.certificate.method);
    assert_eq!(s.certificate.positive_definite, Some(true));
    let exact = exact_lyapunov(&am, &DMatrix::identity(2, 2));
    let err = exact_error(&s.solution.p, &exact);
    assert!(
        within(&s.solution.p, &exact, s.certificate.error_bound.unwrap()),
        "error {err} above the bound {:?}",
        s.certificate.error_bound
    );
}

/// Eigenvalues whose sum is exactly zero are still "no unique solution", at every scale:
/// +-j (a rotation) and +-1 (a reflection).
#[test]
fn exactly_singular_equations_stay_singular() {
    for &a in [1.0].iter().chain(A_SCALES.iter()) {
        for m in [[0.0, 1.0, -1.0, 0.0], [0.0, 1.0, 1.0, 0.0]] {
            let am = DMatrix::from_row_slice(2, 2, &m.map(|v| v * a));
            assert!(matches!(
                solve_continuous_certified(&am, &DMatrix::identity(2, 2)),
                Err(LyapunovError::Singular { .. })
            ));
        }
    }
}

/// Defect: A = [[-1, b], [0, -1]], b = 1e10, was reported "not positive definite" although its
/// leading minors are [0.5, 6.25e18]. By hand (Q = I): p11 = 1/2, p12 = b/4, p22 = b^2/4 + 1/2,
/// det P = b^2/16 + 1/4, and lambda_min = det P / lambda_max. For every b and every time
/// scale a, P/a is proved positive definite, A proved Hurwitz, and the rigorous error bound
/// holds against the exact rational solution.
#[test]
fn badly_scaled_solution_is_proved_positive_definite() {
    for &b in [1e10].iter().chain(B_SCALES.iter()).chain([1e20].iter()) {
        for &a in [1.0].iter().chain(A_SCALES.iter()) {
            let am = DMatrix::from_row_slice(2, 2, &[-a, a * b, 0.0, -a]);
            let s = solve_continuous_certified(&am, &DMatrix::identity(2, 2)).unwrap();
            let c = &s.certificate;
            assert_eq!(c.hurwitz, Some(true), "a = {a}, b = {b}: {}", c.method);
            assert_eq!(c.positive_definite, Some(true), "a = {a}, b = {b}: {}", c.method);
            let p = &s.solution.p;
            let want = [0.5 / a, b / 4.0 / a, (b * b / 4.0 + 0.5) / a];
            for (got, w) in [p[(0, 0)], p[(0, 1)], p[(1, 1)]].iter().zip(want) {
                assert!(rel(*got, w) < 1e-14, "a = {a}, b = {b}: {got} vs {w}");
            }
            let d = definiteness(p).unwrap();
            let det = (b * b / 16.0 + 0.25) / (a * a);
            let lmin = det / d.max_eigenvalue;
            assert!(rel(d.min_eigenvalue, lmin) < 1e-10, "a = {a}, b = {b}: {} vs {lmin}", d.min_eigenvalue);
            if a == 1.0 && b.abs() <= 1e12 {
                let exact = exact_lyapunov(&am, &DMatrix::identity(2, 2));
                let err = exact_error(p, &exact);
                let bound = c.error_bound.unwrap();
                assert!(within(p, &exact, bound), "b = {b}: error {err} above the bound {bound}");
                // Not vacuous: within a few ulps of the largest entry.
                assert!(bound <= 1e-14 * want[2], "b = {b}: bound {bound}");
            }
        }
    }
}

/// A 3x3 integer matrix, Q = I, against the exact rational Kronecker solution; the answers at
/// every time scale (P -> P/a), every amplitude scale (Q -> Q/b^2: P -> P/b^2) and under the
/// state scaling x = Dz with D = diag(1, b, 1/b) (A -> D^{-1}AD, Q -> DQD, P -> DPD).
#[test]
fn integer_matrix_against_the_exact_kronecker_solution() {
    let base = DMatrix::from_row_slice(3, 3, &[-3.0, 1.0, 0.0, 2.0, -4.0, 1.0, 0.0, 1.0, -2.0]);
    let exact = exact_lyapunov(&base, &DMatrix::identity(3, 3));
    let ex = |i: usize, j: usize| exact[i][j].to_f64().unwrap();
    let s = solve_continuous_certified(&base, &DMatrix::identity(3, 3)).unwrap();
    assert_eq!(s.certificate.hurwitz, Some(true));
    assert_eq!(s.certificate.positive_definite, Some(true));
    let bound = s.certificate.error_bound.unwrap();
    assert!(within(&s.solution.p, &exact, bound), "error {} above {bound}", exact_error(&s.solution.p, &exact));
    for a in A_SCALES {
        let s = solve_continuous_certified(&(&base * a), &DMatrix::identity(3, 3)).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                assert!(rel(s.solution.p[(i, j)] * a, ex(i, j)) < 1e-13, "a = {a} ({i}, {j})");
            }
        }
        assert_eq!(s.certificate.positive_definite, Some(true));
    }
    for b in B_SCALES {
        let qs = DMatrix::identity(3, 3) / (b * b);
        let s = solve_continuous_certified(&base, &qs).unwrap();
        let d = [1.0, b, 1.0 / b];
        let ad = DMatrix::from_fn(3, 3, |i, j| base[(i, j)] * d[j] / d[i]);
        let qd = DMatrix::from_fn(3, 3, |i, j| if i == j { d[i] * d[i] } else { 0.0 });
        let sd = solve_continuous_certified(&ad, &qd).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                assert!(rel(s.solution.p[(i, j)] * b * b, ex(i, j)) < 1e-13, "b = {b} ({i}, {j})");
                assert!(rel(sd.solution.p[(i, j)] / (d[i] * d[j]), ex(i, j)) < 1e-12, "D: b = {b} ({i}, {j})");
            }
        }
        assert_eq!(s.certificate.positive_definite, Some(true), "b = {b}");
        assert_eq!(sd.certificate.positive_definite, Some(true), "D: b = {b}: {}", sd.certificate.method);
    }
}

/// Balancing: A = D^{-1}BD with D = diag(1, 2^40, 2^-40) has the solution DP_BD^... exactly
/// P_A = D P_B D (for Q_A = D Q_B D); solving the badly scaled A directly agrees with the
/// well-scaled B mapped back, entry by entry relative to sqrt(p_ii p_jj).
#[test]
fn balancing_maps_answers_back_exactly() {
    let b = DMatrix::from_row_slice(3, 3, &[-2.0, 1.0, 0.5, -1.0, -3.0, 1.0, 0.25, -0.5, -1.5]);
    let d = [1.0, 2f64.powi(40), 2f64.powi(-40)];
    let a = DMatrix::from_fn(3, 3, |i, j| b[(i, j)] * d[j] / d[i]);
    let qa = DMatrix::from_fn(3, 3, |i, j| if i == j { d[i] * d[i] } else { 0.0 });
    let pb = solve_continuous(&b, &DMatrix::identity(3, 3)).unwrap().p;
    let pa = solve_continuous(&a, &qa).unwrap().p;
    let exact = exact_lyapunov(&b, &DMatrix::identity(3, 3));
    for i in 0..3 {
        for j in 0..3 {
            let want = exact[i][j].to_f64().unwrap();
            let scale = (exact[i][i].to_f64().unwrap() * exact[j][j].to_f64().unwrap()).sqrt();
            assert_abs_diff_eq!(pb[(i, j)], want, epsilon = 1e-14 * scale);
            assert!(abs_diff_eq!(pa[(i, j)] / (d[i] * d[j]), want, epsilon = 1e-14 * scale), "({i}, {j})");
        }
    }
}

/// Unstable and indefinite cases are decided the other way: an eigenvalue 1 (inertia theorem),
/// and a Hurwitz A with an indefinite Q whose exact P = diag(1/2, -1/4) (by hand, diagonal A)
/// is proved not positive definite while A is proved Hurwitz.
#[test]
fn negative_verdicts_are_proved_too() {
    for &a in [1.0].iter().chain(A_SCALES.iter()) {
        let am = DMatrix::from_row_slice(2, 2, &[a, 0.0, 0.0, -2.0 * a]);
        let s = solve_continuous_certified(&am, &DMatrix::identity(2, 2)).unwrap();
        assert_eq!(s.certificate.hurwitz, Some(false), "{}", s.certificate.method);
        assert_eq!(s.certificate.positive_definite, Some(false));
        let am = DMatrix::from_row_slice(2, 2, &[-a, 0.0, 0.0, -2.0 * a]);
        let qm = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let s = solve_continuous_certified(&am, &qm).unwrap();
        assert_eq!(s.certificate.hurwitz, Some(true), "{}", s.certificate.method);
        assert_eq!(s.certificate.positive_definite, Some(false), "{}", s.certificate.method);
        assert!(rel(s.solution.p[(0, 0)], 0.5 / a) < 1e-15 && rel(s.solution.p[(1, 1)], -0.25 / a) < 1e-15);
    }
}

/// A positive semidefinite Q with an observable pair (A = Example 6's [[0, 1], [-2, -3]],
/// Q = diag(0, 1)): the exact P (Kronecker, rational) is positive definite, and that is proved
/// through the auxiliary equation; an unobservable one (A = diag(-1, -2), Q = diag(1, 0),
/// P = diag(1/2, 0) by hand) is singular, which the certificate may not call positive definite.
#[test]
fn semidefinite_q() {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -2.0, -3.0]);
    let qm = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 1.0]);
    let s = solve_continuous_certified(&a, &qm).unwrap();
    let exact = exact_lyapunov(&a, &qm);
    assert!(exact[0][0] > BigRational::zero() && &exact[0][0] * &exact[1][1] > &exact[0][1] * &exact[1][0]);
    assert_eq!(s.certificate.hurwitz, Some(true));
    assert_eq!(s.certificate.positive_definite, Some(true), "{}", s.certificate.method);
    let bound = s.certificate.error_bound.unwrap();
    assert!(within(&s.solution.p, &exact, bound), "error {} above {bound}", exact_error(&s.solution.p, &exact));
    let a = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -2.0]);
    let qm = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]);
    let s = solve_continuous_certified(&a, &qm).unwrap();
    assert_eq!(s.certificate.hurwitz, Some(true));
    assert_ne!(s.certificate.positive_definite, Some(true));
}
