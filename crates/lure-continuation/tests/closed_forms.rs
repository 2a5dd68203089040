//! The engine against curves whose folds and events are known in closed form.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use approx::assert_abs_diff_eq;
use lure_continuation::{continue_curve, ContinuationError, Direction, FnSystem, Options, StopReason};
use nalgebra::{DMatrix, DVector};

fn v1(x: f64) -> DVector<f64> {
    DVector::from_element(1, x)
}

/// The circle $u^2 + \lambda^2 = 1$: folds at $\lambda = \pm 1$, $u = 0$ (closed form), and the
/// curve closes on itself.
#[test]
fn circle_has_two_folds_and_closes() {
    for exact in [false, true] {
        let f = |u: &DVector<f64>, l: f64| v1(u[0] * u[0] + l * l - 1.0);
        let mut sys = FnSystem::new(1, f);
        if exact {
            sys = sys.with_jacobian(|u: &DVector<f64>, l: f64| DMatrix::from_row_slice(1, 2, &[2.0 * u[0], 2.0 * l]));
        }
        let b = continue_curve(&mut sys, &v1(1.0), 0.0, &Options::default()).unwrap();
        assert_eq!(b.stop, StopReason::Closed, "{:?}", b.stop);
        assert_eq!(b.folds.len(), 2);
        let (up, down) = (&b.folds[0], &b.folds[1]);
        assert!(up.located && down.located);
        // Met in order: lambda = +1 first (direction increasing), then lambda = -1.
        assert_abs_diff_eq!(up.point.lambda, 1.0, epsilon = 1e-12);
        assert_abs_diff_eq!(up.point.u[0], 0.0, epsilon = 1e-7);
        assert_abs_diff_eq!(down.point.lambda, -1.0, epsilon = 1e-12);
        assert_abs_diff_eq!(down.point.u[0], 0.0, epsilon = 1e-7);
        // Every accepted point is on the circle.
        for p in &b.points {
            assert_abs_diff_eq!(p.u[0].hypot(p.lambda), 1.0, epsilon = 1e-11);
        }
        // The arclength of one turn is 2 pi (chords slightly shorter).
        let s = b.points.last().unwrap().arclength;
        assert!(s > 2.0 * std::f64::consts::PI * 0.98 && s < 2.0 * std::f64::consts::PI + 0.5, "{s}");
    }
}

/// The cubic fold $\lambda = u^3 - u$: $d\lambda/du = 3u^2 - 1 = 0$ at $u = \pm 1/\sqrt3$,
/// $\lambda = \mp 2/(3\sqrt3)$ (closed form). Followed from $u = 2$ ($\lambda = 6$) downwards to
/// the end of the range $\lambda = -6$, which is reached at $u = -2$ exactly.
#[test]
fn cubic_folds_at_one_over_root_three() {
    let r3 = 3f64.sqrt();
    for (exact, tol_u) in [(true, 1e-12), (false, 1e-8)] {
        let mut sys = FnSystem::new(1, |u: &DVector<f64>, l: f64| v1(u[0].powi(3) - u[0] - l));
        if exact {
            sys = sys.with_jacobian(|u: &DVector<f64>, _l: f64| {
                DMatrix::from_row_slice(1, 2, &[3.0 * u[0] * u[0] - 1.0, -1.0])
            });
        }
        let opts = Options { direction: Direction::Decreasing, lambda_range: (-6.0, 6.0), ..Options::default() };
        let b = continue_curve(&mut sys, &v1(2.0), 6.0, &opts).unwrap();
        assert_eq!(b.stop, StopReason::LambdaBound);
        assert_eq!(b.folds.len(), 2);
        // Coming down from u = 2 the first fold is the local minimum at u = +1/sqrt3.
        assert_abs_diff_eq!(b.folds[0].point.u[0], 1.0 / r3, epsilon = tol_u);
        assert_abs_diff_eq!(b.folds[0].point.lambda, -2.0 / (3.0 * r3), epsilon = 1e-13);
        assert_abs_diff_eq!(b.folds[1].point.u[0], -1.0 / r3, epsilon = tol_u);
        assert_abs_diff_eq!(b.folds[1].point.lambda, 2.0 / (3.0 * r3), epsilon = 1e-13);
        assert!(b.folds.iter().all(|f| f.located && f.point.lambda_tangent().abs() < 1e-7));
        let last = b.points.last().unwrap();
        assert_abs_diff_eq!(last.lambda, -6.0, epsilon = 1e-12);
        assert_abs_diff_eq!(last.u[0], -2.0, epsilon = 1e-12);
    }
}

/// A 2-D system: $u_1^2 + u_2^2 = 4$, $u_1u_2 = \lambda$. On the circle of radius 2,
/// $\lambda = 2\sin 2\theta$: folds at $\lambda = \pm 2$ with $|u_1| = |u_2| = \sqrt2$, four in
/// one turn (closed form); the test function $g = u_1$ vanishes at $(0, \pm2)$, $\lambda = 0$.
#[test]
fn two_dimensional_folds_and_test_function() {
    let f = |u: &DVector<f64>, l: f64| DVector::from_vec(vec![u[0] * u[0] + u[1] * u[1] - 4.0, u[0] * u[1] - l]);
    let mut sys = FnSystem::new(2, f).with_tests(1, |u: &DVector<f64>, _| vec![u[0]]);
    // Start near (2, 0) with lambda = 0 (Newton corrects u2 at fixed lambda).
    let b = continue_curve(&mut sys, &DVector::from_vec(vec![1.9, 0.1]), 0.0, &Options::default()).unwrap();
    assert_eq!(b.stop, StopReason::Closed);
    assert_eq!(b.folds.len(), 4);
    let s2 = 2f64.sqrt();
    for fold in &b.folds {
        assert!(fold.located);
        assert_abs_diff_eq!(fold.point.lambda.abs(), 2.0, epsilon = 1e-12);
        assert_abs_diff_eq!(fold.point.u[0].abs(), s2, epsilon = 1e-7);
        assert_abs_diff_eq!(fold.point.u[1].abs(), s2, epsilon = 1e-7);
        assert_abs_diff_eq!(fold.point.u[0] * fold.point.u[1], fold.point.lambda, epsilon = 1e-11);
    }
    // Signs alternate: +2, -2, +2, -2 (the first fold is at +2 going up from 0).
    let signs: Vec<f64> = b.folds.iter().map(|f| f.point.lambda.signum()).collect();
    assert_eq!(signs, vec![1.0, -1.0, 1.0, -1.0]);
    assert_eq!(b.events.len(), 2);
    for ev in &b.events {
        assert_eq!(ev.index, 0);
        assert!(ev.located);
        assert_abs_diff_eq!(ev.point.u[0], 0.0, epsilon = 1e-12);
        assert_abs_diff_eq!(ev.point.u[1].abs(), 2.0, epsilon = 1e-12);
        assert_abs_diff_eq!(ev.point.lambda, 0.0, epsilon = 1e-11);
    }
}

#[test]
fn budgets_end_the_branch_with_a_reason() {
    let f = |u: &DVector<f64>, l: f64| v1(u[0] * u[0] + l * l - 1.0);
    let mut sys = FnSystem::new(1, f);
    let opts = Options { max_steps: 5, ..Options::default() };
    let b = continue_curve(&mut sys, &v1(1.0), 0.0, &opts).unwrap();
    assert_eq!(b.stop, StopReason::StepBudget);
    assert_eq!(b.steps, 5);
    assert!(b.points.len() <= 6);
    assert!(b.stop.is_exhausted());
    let mut sys = FnSystem::new(1, f);
    let opts = Options { max_newton_iterations: 20, ..Options::default() };
    let b = continue_curve(&mut sys, &v1(1.0), 0.0, &opts).unwrap();
    assert_eq!(b.stop, StopReason::NewtonBudget);
    // Checked before each step: at most one corrector (12 iterations) beyond the budget.
    assert!(b.newton_iterations >= 20 && b.newton_iterations <= 20 + 12, "{}", b.newton_iterations);
}

#[test]
fn nan_from_the_residual_is_a_typed_error() {
    // F = u - lambda, undefined (NaN) for lambda > 0.5.
    let f = |u: &DVector<f64>, l: f64| v1(if l > 0.5 { f64::NAN } else { u[0] - l });
    let mut sys = FnSystem::new(1, f);
    match continue_curve(&mut sys, &v1(0.0), 0.0, &Options::default()) {
        Err(ContinuationError::NonFinite { what, lambda }) => {
            assert!(what.contains("residual"));
            assert!(lambda > 0.5);
        }
        other => panic!("{other:?}"),
    }
    // NaN at the start.
    let mut sys = FnSystem::new(1, |_: &DVector<f64>, _| v1(f64::NAN));
    assert!(matches!(
        continue_curve(&mut sys, &v1(0.0), 0.0, &Options::default()),
        Err(ContinuationError::NonFinite { .. })
    ));
}

#[test]
fn bad_inputs_name_the_field() {
    let f = |u: &DVector<f64>, l: f64| v1(u[0] - l);
    let cases: Vec<(Options, &str)> = vec![
        (Options { initial_step: 0.0, ..Options::default() }, "initial_step"),
        (Options { max_step: f64::NAN, ..Options::default() }, "max_step"),
        (Options { max_steps: 0, ..Options::default() }, "max_steps"),
        (Options { tolerance: 0.5, ..Options::default() }, "tolerance"),
        (Options { lambda_range: (1.0, -1.0), ..Options::default() }, "lambda_range"),
        (Options { lambda_range: (1.0, 2.0), ..Options::default() }, "lambda0"),
    ];
    for (o, name) in cases {
        let mut sys = FnSystem::new(1, f);
        match continue_curve(&mut sys, &v1(0.0), 0.0, &o) {
            Err(ContinuationError::InvalidOption { name: got, .. }) => assert_eq!(got, name),
            other => panic!("{name}: {other:?}"),
        }
    }
    let mut sys = FnSystem::new(1, f);
    assert!(matches!(
        continue_curve(&mut sys, &DVector::from_vec(vec![0.0, 1.0]), 0.0, &Options::default()),
        Err(ContinuationError::Dimension { .. })
    ));
    // No real solution: u^2 + 1 = 0.
    let mut sys = FnSystem::new(1, |u: &DVector<f64>, l: f64| v1(u[0] * u[0] + 1.0 + l * 0.0));
    assert!(matches!(
        continue_curve(&mut sys, &v1(0.3), 0.0, &Options::default()),
        Err(ContinuationError::StartNotConverged { .. })
    ));
}

/// Requested parameter values: on the cubic $\lambda = u^3 - u$ the value $\lambda = 0$ is
/// crossed at $u = 1, 0, -1$ (in that order coming down from $u = 2$), and $\lambda = 0.3$
/// three times too, as every $|\lambda| < 2/(3\sqrt3)$; on the circle
/// $\lambda = 0.5$ twice ($u = \pm\sqrt{0.75}$) and $\lambda = 2$ never (closed forms).
#[test]
fn lambda_targets_are_located_at_every_crossing() {
    let mut sys = FnSystem::new(1, |u: &DVector<f64>, l: f64| v1(u[0].powi(3) - u[0] - l));
    let opts = Options {
        direction: Direction::Decreasing,
        lambda_range: (-6.0, 6.0),
        lambda_targets: vec![0.0, 0.3],
        ..Options::default()
    };
    let b = continue_curve(&mut sys, &v1(2.0), 6.0, &opts).unwrap();
    let zeros: Vec<f64> = b.at_targets.iter().filter(|t| t.index == 0).map(|t| t.point.u[0]).collect();
    assert_eq!(zeros.len(), 3);
    for (got, want) in zeros.iter().zip([1.0, 0.0, -1.0]) {
        assert_abs_diff_eq!(*got, want, epsilon = 1e-12);
    }
    // u^3 - u = 0.3: the three real roots (numpy.roots([1, 0, -1, -0.3])).
    let thirds: Vec<f64> = b.at_targets.iter().filter(|t| t.index == 1).map(|t| t.point.u[0]).collect();
    assert_eq!(thirds.len(), 3);
    for u in &thirds {
        assert_abs_diff_eq!(u.powi(3) - u, 0.3, epsilon = 1e-12);
    }
    assert!(b.at_targets.iter().all(|t| t.located));
    let mut sys = FnSystem::new(1, |u: &DVector<f64>, l: f64| v1(u[0] * u[0] + l * l - 1.0));
    let opts = Options { lambda_targets: vec![0.5, 2.0], ..Options::default() };
    let b = continue_curve(&mut sys, &v1(1.0), 0.0, &opts).unwrap();
    assert_eq!(b.at_targets.len(), 2);
    assert!(b.at_targets.iter().all(|t| t.index == 0));
    assert_abs_diff_eq!(b.at_targets[0].point.u[0], 0.75f64.sqrt(), epsilon = 1e-12);
    assert_abs_diff_eq!(b.at_targets[1].point.u[0], -(0.75f64.sqrt()), epsilon = 1e-12);
    assert_abs_diff_eq!(b.at_targets[1].point.lambda, 0.5, epsilon = 1e-14);
}
