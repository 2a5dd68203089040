//! Lyapunov solutions against residuals, closed forms and the chapter's Example 6.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use approx::assert_abs_diff_eq;
use lure_lyapunov::{definiteness, solve_continuous, solve_discrete, LyapunovError};
use nalgebra::DMatrix;

/// A small deterministic generator (xorshift) so the tests need no RNG crate.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// A random matrix shifted to be stable with spectral abscissa about -margin.
fn stable(n: usize, seed: u64, margin: f64) -> DMatrix<f64> {
    let mut r = Rng(seed);
    let m = DMatrix::from_fn(n, n, |_, _| r.next());
    let eig = m.clone().try_schur(f64::EPSILON, 100 * n).unwrap().complex_eigenvalues();
    let abscissa = eig.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
    m - DMatrix::identity(n, n) * (abscissa + margin)
}

#[test]
fn example6() {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -2.0, -3.0]);
    let s = solve_continuous(&a, &DMatrix::identity(2, 2)).unwrap();
    for (got, want) in s.p.iter().zip([1.25, 0.25, 0.25, 0.25]) {
        assert_abs_diff_eq!(*got, want, epsilon = 1e-14);
    }
    let d = definiteness(&s.p).unwrap();
    assert!(d.positive_definite);
    assert_abs_diff_eq!(d.leading_minors[0], 1.25, epsilon = 1e-14);
    assert_abs_diff_eq!(d.leading_minors[1], 0.25, epsilon = 1e-14);
    assert!(s.a_stable && s.residual < 1e-15);
}

#[test]
fn problem8() {
    // A = [[0,1],[-1,-2]]: P = [[1.5, 0.5], [0.5, 0.5]] (solve by hand: -2 p12 = -1, p11 - 2 p12 - p22 = 0, 2 p12 - 4 p22 = -1).
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, -2.0]);
    let s = solve_continuous(&a, &DMatrix::identity(2, 2)).unwrap();
    for (got, want) in s.p.iter().zip([1.5, 0.5, 0.5, 0.5]) {
        assert_abs_diff_eq!(*got, want, epsilon = 1e-14);
    }
}

#[test]
fn diagonal_and_complex_block_closed_forms() {
    // Diagonal A: p_ii = q_ii / (-2 a_ii).
    let a = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![-1.0, -2.0, -5.0]));
    let s = solve_continuous(&a, &DMatrix::identity(3, 3)).unwrap();
    for (i, d) in [-1.0, -2.0, -5.0].iter().enumerate() {
        assert_abs_diff_eq!(s.p[(i, i)], 1.0 / (-2.0 * d), epsilon = 1e-15);
    }
    // A = [[-s, w], [-w, -s]] (eigenvalues -s +- jw): P = I / (2 s).
    let (sg, w) = (0.3, 4.0);
    let a = DMatrix::from_row_slice(2, 2, &[-sg, w, -w, -sg]);
    let s = solve_continuous(&a, &DMatrix::identity(2, 2)).unwrap();
    assert!((s.p.clone() - DMatrix::identity(2, 2) / (2.0 * sg)).norm() < 1e-14);
}

#[test]
fn residuals_on_random_stable_matrices() {
    for (k, n) in [2usize, 3, 5, 10, 20, 50, 100, 200].iter().enumerate() {
        for (margin, seed) in [(1.0, 11 + k as u64), (1e-3, 101 + k as u64)] {
            let a = stable(*n, seed, margin);
            let q = DMatrix::identity(*n, *n);
            let s = solve_continuous(&a, &q).unwrap();
            assert!(s.residual <= 1e-14 * *n as f64, "n = {n}, margin {margin}: residual {:e}", s.residual);
            assert!(s.a_stable);
            assert!(definiteness(&s.p).unwrap().positive_definite, "n = {n}");
        }
    }
}

#[test]
fn discrete_equation() {
    // Scalar: a^2 p - p = -q  =>  p = q / (1 - a^2).
    let a = DMatrix::from_element(1, 1, 0.5);
    let s = solve_discrete(&a, &DMatrix::from_element(1, 1, 3.0)).unwrap();
    assert_abs_diff_eq!(s.p[(0, 0)], 4.0, epsilon = 1e-15);
    for n in [2usize, 7, 30] {
        let mut a = stable(n, 7 + n as u64, 0.5);
        let rho = a
            .clone()
            .try_schur(f64::EPSILON, 1000)
            .unwrap()
            .complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max);
        a /= rho * 1.25;
        let q = DMatrix::identity(n, n);
        let s = solve_discrete(&a, &q).unwrap();
        let r = a.transpose() * &s.p * &a - &s.p + &q;
        assert!(r.norm() <= 1e-13 * s.p.norm() * n as f64, "n = {n}: {:e}", r.norm());
        assert!(s.a_stable);
    }
}

#[test]
fn ill_posed_and_unstable() {
    // Eigenvalues +-1: lambda_1 + lambda_2 = 0.
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 1.0, 0.0]);
    assert!(matches!(solve_continuous(&a, &DMatrix::identity(2, 2)), Err(LyapunovError::Singular { .. })));
    // +-j (Example 5's linearisation).
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
    assert!(matches!(solve_continuous(&a, &DMatrix::identity(2, 2)), Err(LyapunovError::Singular { .. })));
    // Unstable but solvable: P exists, is not positive definite, and A is reported unstable.
    let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -2.0]);
    let s = solve_continuous(&a, &DMatrix::identity(2, 2)).unwrap();
    assert!(!s.a_stable);
    assert!(!definiteness(&s.p).unwrap().positive_definite);
}

#[test]
fn bad_matrices() {
    let a = DMatrix::from_row_slice(2, 3, &[0.0; 6]);
    assert!(matches!(solve_continuous(&a, &DMatrix::identity(2, 2)), Err(LyapunovError::Shape { field: "a", .. })));
    let a = DMatrix::from_row_slice(2, 2, &[0.0, f64::NAN, -1.0, -1.0]);
    assert!(matches!(
        solve_continuous(&a, &DMatrix::identity(2, 2)),
        Err(LyapunovError::NonFinite { field: "a", row: 0, col: 1, .. })
    ));
    let a = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -1.0]);
    let q = DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.0, 1.0]);
    assert!(matches!(solve_continuous(&a, &q), Err(LyapunovError::NotSymmetric { field: "q", .. })));
    assert!(matches!(solve_continuous(&a, &DMatrix::identity(3, 3)), Err(LyapunovError::Shape { field: "q", .. })));
}

/// The recursive solver (blocks of 32 rows at the bottom, halving above) on matrices made of
/// 2x2 rotation blocks, so that complex pairs straddle every candidate split point: odd and
/// even orders around the recursion threshold and well above it. Checked by the unnormalised
/// residual with a general Q and against the Kronecker form solved by LU at n = 40.
#[test]
fn recursive_solver_with_complex_pairs_at_the_splits() {
    let mut r = Rng(99);
    for n in [31usize, 32, 33, 40, 65, 97, 130] {
        let mut a = DMatrix::from_fn(n, n, |_, _| 0.05 * r.next());
        for k in (0..n - 1).step_by(2) {
            let w = 1.0 + k as f64;
            a[(k, k)] -= 1.0;
            a[(k + 1, k + 1)] -= 1.0;
            a[(k, k + 1)] += w;
            a[(k + 1, k)] -= w;
        }
        if n % 2 == 1 {
            a[(n - 1, n - 1)] -= 2.0;
        }
        let g = DMatrix::from_fn(n, n, |_, _| r.next());
        let q = &g * g.transpose() + DMatrix::identity(n, n);
        let s = solve_continuous(&a, &q).unwrap();
        let res = a.transpose() * &s.p + &s.p * &a + &q;
        assert!(s.residual <= 1e-14 * n as f64, "n = {n}: {:e}", s.residual);
        assert!(res.norm() <= 1e-12 * (a.norm() * s.p.norm() + q.norm()), "n = {n}: {:e}", res.norm());
        if n == 40 {
            // vec(A^T P + P A) = (I kron A^T + A^T kron I) vec(P).
            let mut k = DMatrix::<f64>::zeros(n * n, n * n);
            for j in 0..n {
                for i in 0..n {
                    for l in 0..n {
                        k[(j * n + i, j * n + l)] += a[(l, i)];
                        k[(j * n + i, l * n + i)] += a[(l, j)];
                    }
                }
            }
            let rhs = nalgebra::DVector::from_iterator(n * n, q.iter().map(|v| -v));
            let p = k.lu().solve(&rhs).unwrap();
            let pk = DMatrix::from_column_slice(n, n, p.as_slice());
            assert!((&pk - &s.p).norm() <= 1e-11 * pk.norm(), "{:e}", (&pk - &s.p).norm());
        }
    }
}

/// Empty, mis-shaped, non-finite and unsymmetric matrices are typed errors naming `p`, never a
/// panic; the lower-level checks answer "undecided".
#[test]
fn definiteness_rejects_bad_shapes() {
    use lure_lyapunov::definite::{certify_pd, definiteness, quadratic_form};
    use lure_lyapunov::LyapunovError;
    use nalgebra::DMatrix;
    let empty = DMatrix::<f64>::zeros(0, 0);
    assert!(matches!(definiteness(&empty), Err(LyapunovError::Empty { field: "p" })));
    let wide = DMatrix::<f64>::from_row_slice(2, 3, &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    assert!(matches!(definiteness(&wide), Err(LyapunovError::Shape { field: "p", .. })));
    let nan = DMatrix::<f64>::from_row_slice(2, 2, &[1.0, f64::NAN, f64::NAN, 1.0]);
    assert!(matches!(definiteness(&nan), Err(LyapunovError::NonFinite { field: "p", .. })));
    let unsym = DMatrix::<f64>::from_row_slice(2, 2, &[1.0, 0.5, 0.0, 1.0]);
    assert!(matches!(definiteness(&unsym), Err(LyapunovError::NotSymmetric { field: "p", .. })));
    assert_eq!(certify_pd(&empty), None);
    assert_eq!(certify_pd(&wide), None);
    let q = quadratic_form(&DMatrix::identity(2, 2), &[1.0, 2.0, 3.0]);
    assert!(q.lo == f64::NEG_INFINITY && q.hi == f64::INFINITY);
    // A good one still works: diag(2, 3) has minors 2 and 6 (closed form).
    let d = definiteness(&DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 3.0])).expect("valid");
    assert!(d.positive_definite && d.decided);
    assert_eq!(d.leading_minors.len(), 2);
    assert_abs_diff_eq!(d.leading_minors[1], 6.0, epsilon = 1e-12);
}
