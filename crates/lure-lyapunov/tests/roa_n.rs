//! Region-of-attraction estimates in n dimensions against closed forms.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use approx::assert_relative_eq;
use lure_expr::Function;
use lure_lyapunov::roa_n::{roa_n, QuadraticForm, RoaEstimateN, DEFAULT_ROA_BOXES};
use lure_lyapunov::{LimitedBy, LyapunovError};
use nalgebra::DMatrix;

fn system(rhs: &[String]) -> Vec<Function> {
    let names: Vec<String> = (1..=rhs.len()).map(|i| format!("x{i}")).collect();
    let vars: Vec<&str> = names.iter().map(String::as_str).collect();
    rhs.iter().map(|s| Function::parse(s, &vars).unwrap()).collect()
}

fn run(rhs: &[String], form: QuadraticForm<'_>, window: &[[f64; 2]]) -> Result<RoaEstimateN, LyapunovError> {
    let f = system(rhs);
    roa_n(&f.iter().collect::<Vec<_>>(), form, window, DEFAULT_ROA_BOXES)
}

/// x' = -x (1 - |x|^2) in n dimensions.
fn ball(n: usize) -> Vec<String> {
    let norm: Vec<String> = (1..=n).map(|i| format!("x{i}^2")).collect();
    (1..=n).map(|i| format!("-x{i}*(1 - ({}))", norm.join(" + "))).collect()
}

#[test]
fn unit_ball_in_three_dimensions() {
    // x' = -x(1 - |x|^2): the region of attraction is the open unit ball (|x| = 1 is invariant,
    // d|x|^2/dt = -2|x|^2(1 - |x|^2)). With V = |x|^2, dV/dt = 0 exactly on the unit sphere,
    // so the true level is c* = 1; the window [-2, 2]^3 allows V up to 4.
    let p = DMatrix::identity(3, 3);
    let est = run(&ball(3), QuadraticForm::Given(&p), &[[-2.0, 2.0]; 3]).unwrap();
    assert!(est.certified, "{est:?}");
    // The default budget resolves the sphere to a few parts in a thousand.
    assert!(est.c <= 1.0 && est.c >= 1.0 - 5e-3, "{est:?}");
    assert_eq!(est.limited_by, LimitedBy::Vdot);
    // Any certified point with dV/dt >= 0 lies outside the open ball.
    if let Some(up) = est.upper {
        assert!(up >= 1.0, "{est:?}");
    }
    // The window's level: min side^2 = 4 for P = I.
    assert_relative_eq!(est.window_c, 4.0, max_relative = 1e-12);
}

#[test]
fn unit_ball_with_the_lyapunov_p() {
    // A = -I, so A'P + PA = -2P = -I gives P = I/2 and c* = 1/2 (the same unit sphere).
    let a = -DMatrix::identity(3, 3);
    let est = run(&ball(3), QuadraticForm::Lyapunov(&a), &[[-2.0, 2.0]; 3]).unwrap();
    for i in 0..3 {
        for j in 0..3 {
            assert_relative_eq!(est.p[i][j], if i == j { 0.5 } else { 0.0 }, epsilon = 1e-14);
        }
    }
    assert!(est.certified && est.c <= 0.5 && est.c >= 0.5 * (1.0 - 5e-3), "{est:?}");
}

#[test]
fn an_ellipsoidal_level_set() {
    // x_i' = -a_i x_i (1 - g(x)), a = (1, 2, 3), g(x) = x1^2 + 2 x2^2 + x3^2/2.
    // Derivation: A = diag(-1, -2, -3), so A'P + PA = -I gives P = diag(1/2, 1/4, 1/6), and
    // dV/dt = sum_i 2 P_ii x_i x_i' = -(1 - g(x)) sum_i (2 P_ii a_i) x_i^2 = -(1 - g(x)) |x|^2.
    // dV/dt >= 0 (x != 0) exactly where g(x) >= 1, so c* = min { x'Px : g(x) = 1 }
    //  = min_i P_ii / g_i = min(1/2, 1/8, 1/3) = 1/8, at x = (0, 1/sqrt 2, 0).
    // The window [-3, 3]^3 allows 9 min_i P_ii = 3/2.
    let g = "(1 - (x1^2 + 2*x2^2 + x3^2/2))";
    let rhs = vec![format!("-x1*{g}"), format!("-2*x2*{g}"), format!("-3*x3*{g}")];
    let a = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![-1.0, -2.0, -3.0]));
    let est = run(&rhs, QuadraticForm::Lyapunov(&a), &[[-3.0, 3.0]; 3]).unwrap();
    assert_relative_eq!(est.p[1][1], 0.25, epsilon = 1e-14);
    assert_relative_eq!(est.p[2][2], 1.0 / 6.0, epsilon = 1e-14);
    assert!(est.certified && est.c <= 0.125 && est.c >= 0.125 * (1.0 - 1e-3), "{est:?}");
    assert_eq!(est.limited_by, LimitedBy::Vdot);
    assert_relative_eq!(est.window_c, 1.5, max_relative = 1e-12);
    let x = est.counterexample.unwrap();
    assert!(x[0].abs() < 0.05 && x[2].abs() < 0.05 && (x[1].abs() - 0.5f64.sqrt()).abs() < 0.05, "{x:?}");
}

#[test]
fn four_states() {
    // The unit ball in four dimensions: c* = 1 with P = I.
    let p = DMatrix::identity(4, 4);
    let est = run(&ball(4), QuadraticForm::Given(&p), &[[-1.5, 1.5]; 4]).unwrap();
    // In four dimensions the default budget stops short of the sphere (0.88 of c* when this
    // test was written); the level is proved whatever the budget, and never above c*.
    assert!(est.certified && est.c <= 1.0, "{est:?}");
    assert!(est.c >= 0.85, "{est:?}");
}

#[test]
fn the_window_limits() {
    // x' = -x - x^3 (componentwise) with a coupled P: dV/dt = -2 x'P(x + x^3)... is negative
    // for P = I; take P = I and the window [-1, 2] x [-0.5, 3] x [-3, 3]: the largest ball in it
    // has radius 0.5, so c* = 0.25 (dV/dt = -2 sum x_i^2 (1 + x_i^2) < 0 everywhere).
    let rhs: Vec<String> = (1..=3).map(|i| format!("-x{i} - x{i}^3")).collect();
    let p = DMatrix::identity(3, 3);
    let est = run(&rhs, QuadraticForm::Given(&p), &[[-1.0, 2.0], [-0.5, 3.0], [-3.0, 3.0]]).unwrap();
    assert!(est.certified, "{est:?}");
    assert_eq!(est.limited_by, LimitedBy::Window);
    assert!(est.c <= 0.25 && est.c >= 0.25 * (1.0 - 1e-12), "{est:?}");
    // A non-diagonal P = [[2, 1, 0], [1, 2, 0], [0, 0, 1]]: (P^-1)_11 = (P^-1)_22 = 2/3,
    // (P^-1)_33 = 1, so on [-1, 1]^3 the window's level is min(3/2, 3/2, 1) = 1.
    // dV/dt = -2 x'P(x + x^3) is negative there? x'P x^3 can be negative; restrict to the
    // linear x' = -x, where dV/dt = -2 x'Px < 0.
    let lin: Vec<String> = (1..=3).map(|i| format!("-x{i}")).collect();
    let p = DMatrix::from_row_slice(3, 3, &[2.0, 1.0, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 1.0]);
    let est = run(&lin, QuadraticForm::Given(&p), &[[-1.0, 1.0]; 3]).unwrap();
    assert!(est.certified && est.limited_by == LimitedBy::Window, "{est:?}");
    assert!(est.c <= 1.0 && est.c >= 1.0 - 1e-12, "{est:?}");
}

#[test]
fn an_unstable_origin() {
    // x1' = x1 - x1^3 (unstable at 0), x2' = -x2, x3' = -x3: A = diag(1, -1, -1) is not
    // Hurwitz, so there is no P from the Lyapunov equation: refused.
    let rhs = vec!["x1 - x1^3".to_string(), "-x2".to_string(), "-x3".to_string()];
    let a = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![1.0, -1.0, -1.0]));
    let e = run(&rhs, QuadraticForm::Lyapunov(&a), &[[-2.0, 2.0]; 3]).unwrap_err();
    assert!(e.to_string().contains("not asymptotically stable"), "{e}");
    // With a given P = I, dV/dt = 2 x1^2 (1 - x1^2) - 2 x2^2 - 2 x3^2 > 0 at (r, 0, 0) for any
    // small r: no level c > 0 is valid, so c = 0 and nothing is certified.
    let p = DMatrix::identity(3, 3);
    let est = run(&rhs, QuadraticForm::Given(&p), &[[-2.0, 2.0]; 3]).unwrap();
    assert_eq!(est.c, 0.0);
    assert!(!est.certified, "{est:?}");
}

#[test]
fn refusals() {
    let p = DMatrix::identity(5, 5);
    let e = run(&ball(5), QuadraticForm::Given(&p), &[[-2.0, 2.0]; 5]).unwrap_err();
    assert!(e.to_string().contains("1 to 4 states"), "{e}");
    // The origin is not an equilibrium: x1' = 1 - x1.
    let rhs = vec!["1 - x1".to_string(), "-x2".to_string(), "-x3".to_string()];
    let p = DMatrix::identity(3, 3);
    let e = run(&rhs, QuadraticForm::Given(&p), &[[-2.0, 2.0]; 3]).unwrap_err();
    assert!(e.to_string().contains("not an equilibrium"), "{e}");
    // A P that is not positive definite (eigenvalues 3, -1, 1) or not symmetric.
    let bad = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    let e = run(&ball(3), QuadraticForm::Given(&bad), &[[-2.0, 2.0]; 3]).unwrap_err();
    assert!(e.to_string().contains("positive definite"), "{e}");
    let bad = DMatrix::from_row_slice(3, 3, &[1.0, 0.1, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    let e = run(&ball(3), QuadraticForm::Given(&bad), &[[-2.0, 2.0]; 3]).unwrap_err();
    assert!(e.to_string().contains("symmetric"), "{e}");
    // A window that does not hold the origin.
    let e = run(&ball(3), QuadraticForm::Given(&p), &[[0.5, 2.0], [-2.0, 2.0], [-2.0, 2.0]]).unwrap_err();
    assert!(e.to_string().contains("lo < 0 < hi"), "{e}");
    // The origin outside the window and not an equilibrium: the equilibrium is what is named.
    let rhs = vec!["1 - x1".to_string()];
    let e = run(&rhs, QuadraticForm::Given(&DMatrix::identity(1, 1)), &[[0.5, 2.0]]).unwrap_err();
    assert!(e.to_string().contains("not an equilibrium"), "{e}");
}

#[test]
fn a_small_budget_gives_a_smaller_but_proved_level() {
    let p = DMatrix::identity(3, 3);
    let f = system(&ball(3));
    let est = roa_n(&f.iter().collect::<Vec<_>>(), QuadraticForm::Given(&p), &[[-2.0, 2.0]; 3], 2_000).unwrap();
    assert!(est.budget_exhausted && est.boxes <= 2_000, "{est:?}");
    assert!(est.c <= 1.0, "{est:?}");
}

#[test]
fn a_coupled_cascade_against_scipy() {
    // examples/roa-3state.toml: x1' = -x1 + x2, x2' = -2 x2 + x3, x3' = -x3 + x1^2, with P from
    // A'P + PA = -I, A = [[-1, 1, 0], [0, -2, 1], [0, 0, -1]]. Reference: SciPy,
    // solve_continuous_lyapunov for P, then min V s.t. dV/dt = 0, |x| > 0 by SLSQP from 300
    // random starts (ftol 1e-14): c* = 1.7586915852705343 at x = (1.47696, 0.00260, 0.84644).
    let rhs = vec!["-x1 + x2".to_string(), "-2*x2 + x3".to_string(), "-x3 + x1^2".to_string()];
    let a = DMatrix::from_row_slice(3, 3, &[-1.0, 1.0, 0.0, 0.0, -2.0, 1.0, 0.0, 0.0, -1.0]);
    let est = run(&rhs, QuadraticForm::Lyapunov(&a), &[[-3.0, 3.0], [-3.0, 3.0], [-3.0, 5.0]]).unwrap();
    assert_relative_eq!(est.p[0][1], 1.0 / 6.0, epsilon = 1e-14);
    assert_relative_eq!(est.p[2][2], 23.0 / 36.0, epsilon = 1e-14);
    let c_star = 1.758_691_585_270_534_3;
    assert!(est.certified && est.limited_by == LimitedBy::Vdot, "{est:?}");
    // Never above c* (up to the reference's own accuracy), and close to it.
    assert!(est.c <= c_star * (1.0 + 1e-9) && est.c >= c_star * (1.0 - 1e-3), "{est:?}");
}
