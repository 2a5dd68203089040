//! Linearisation with inputs against hand derivations, SVDs computed here with nalgebra, and
//! brute-force sweeps.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use approx::assert_relative_eq;
use lure_system::{System, SystemError, SystemSpec, Window, MAX_STATES};
use nalgebra::DMatrix;
use num_complex::Complex64;

/// The cart-pendulum: cart position x1 = x, x2 = x', pole angle x3 = theta from upright,
/// x4 = theta', force u1 on the cart; cart mass M, point mass m at length l, no friction.
/// Lagrange's equations:
///   (M + m) x'' + m l theta'' cos(theta) - m l theta'^2 sin(theta) = u
///   x'' cos(theta) + l theta'' - g sin(theta) = 0
/// solved for the accelerations:
///   x''     = (u + m l theta'^2 sin(theta) - m g sin(theta) cos(theta)) / (M + m sin^2(theta))
///   theta'' = ((M + m) g sin(theta) - cos(theta) (u + m l theta'^2 sin(theta))) / (l (M + m sin^2(theta)))
/// By hand at the upright (theta = 0, u = 0; sin = theta, cos = 1, squares dropped):
///   x'' = (u - m g theta)/M, theta'' = ((M + m) g theta - u)/(M l), so
///   A = [[0, 1, 0, 0], [0, 0, -m g/M, 0], [0, 0, 0, 1], [0, 0, (M + m) g/(M l), 0]],
///   B = [0, 1/M, 0, -1/(M l)]^T.
/// At the hanging position (theta = pi: cos = -1, d(sin cos)/dtheta = cos 2theta = 1,
/// d sin/dtheta = -1): A[1][2] = -m g/M, A[3][2] = -(M + m) g/(M l), B = [0, 1/M, 0, 1/(M l)]^T.
fn cart_pendulum(outputs: &'static [&'static str]) -> System {
    System::new(&SystemSpec {
        states: &[
            "x2",
            "(u1 + m*l*x4^2*sin(x3) - m*g*sin(x3)*cos(x3)) / (M + m*sin(x3)^2)",
            "x4",
            "((M + m)*g*sin(x3) - cos(x3)*(u1 + m*l*x4^2*sin(x3))) / (l*(M + m*sin(x3)^2))",
        ],
        inputs: &[0.0],
        outputs,
        parameters: &[("M", 1.0), ("m", 0.1), ("l", 0.5), ("g", 9.81)],
    })
    .unwrap()
}

const M: f64 = 1.0;
const MP: f64 = 0.1;
const L: f64 = 0.5;
const G: f64 = 9.81;

#[test]
fn cart_pendulum_matches_the_hand_linearisation() {
    let sys = cart_pendulum(&["x1"]);
    let up = sys.linearise(&[0.3, 0.0, 0.0, 0.0], None).unwrap();
    let a = DMatrix::from_row_slice(
        4,
        4,
        &[0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -MP * G / M, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, (M + MP) * G / (M * L), 0.0],
    );
    let b = DMatrix::from_column_slice(4, 1, &[0.0, 1.0 / M, 0.0, -1.0 / (M * L)]);
    assert!((&up.a - &a).norm() <= 1e-14 * a.norm(), "{}", up.a);
    assert!((up.b.as_ref().unwrap() - &b).norm() <= 1e-15 * b.norm());
    assert_eq!(up.c.as_ref().unwrap(), &DMatrix::from_row_slice(1, 4, &[1.0, 0.0, 0.0, 0.0]));
    assert_eq!(up.d.as_ref().unwrap(), &DMatrix::zeros(1, 1));
    assert!(up.is_equilibrium);
    // Eigenvalues by hand: 0, 0, ±sqrt((M + m) g/(M l)).
    let w = ((M + MP) * G / (M * L)).sqrt();
    let re: Vec<f64> = up.eigenvalues.iter().map(|z| z.re).collect();
    assert_relative_eq!(re[0], -w, max_relative = 1e-13);
    assert_relative_eq!(re[3], w, max_relative = 1e-13);
    assert!(re[1].abs() < 1e-12 && re[2].abs() < 1e-12);
    // Controllable from the force, observable from the cart position (the textbook result:
    // the Kalman matrices have full rank; checked independently below).
    assert_eq!(up.controllable, Some(true));
    assert_eq!(up.observable, Some(true));

    let down = sys.linearise(&[0.0, 0.0, std::f64::consts::PI, 0.0], None).unwrap();
    assert_relative_eq!(down.a[(1, 2)], -MP * G / M, max_relative = 1e-12);
    assert_relative_eq!(down.a[(3, 2)], -(M + MP) * G / (M * L), max_relative = 1e-12);
    assert_relative_eq!(down.b.as_ref().unwrap()[(3, 0)], 1.0 / (M * L), max_relative = 1e-12);
    // sin(pi) is 1.2e-16 in doubles: an equilibrium to rounding.
    assert!(down.is_equilibrium);
    // Not an equilibrium: the pole tilted by 0.1 rad, at rest.
    let tilted = sys.linearise(&[0.0, 0.0, 0.1, 0.0], None).unwrap();
    assert!(!tilted.is_equilibrium && tilted.residual > 1.0);
}

/// Transfer function from the force to the angle, by hand from theta'' = a theta - u/(M l):
/// G(s) = -1/(M l) / (s^2 - a), a = (M + m) g/(M l) (the cart's double pole at 0 cancels).
/// With the angle as the only output, the cart position is unobservable.
#[test]
fn cart_pendulum_angle_output() {
    let sys = cart_pendulum(&["x3"]);
    let l = sys.linearise(&[0.0; 4], Some(&[0.0])).unwrap();
    let g = l.transfer_function.as_ref().unwrap();
    let a = (M + MP) * G / (M * L);
    for s in [Complex64::new(1.0, 0.0), Complex64::new(0.3, 2.0), Complex64::new(-7.0, 0.5)] {
        let want = -1.0 / (M * L) / (s * s - a);
        assert!((g.eval(s) - want).norm() <= 1e-11 * want.norm(), "{s}: {} vs {want}", g.eval(s));
    }
    assert_eq!(l.observable, Some(false));
    assert_eq!(l.observability.as_ref().unwrap().rank, 2);
    // An unobservable mode: the distance to unobservability is 0 (to rounding).
    assert!(l.distance_to_unobservability.unwrap().value < 1e-12);
    assert_eq!(l.controllable, Some(true));
}

fn kalman_rank_by_svd(a: &DMatrix<f64>, b: &DMatrix<f64>) -> usize {
    // Independent: the Kalman matrix assembled here and nalgebra's SVD with the tolerance
    // max(rows, cols) eps sigma_max.
    let n = a.nrows();
    let mut blocks = Vec::new();
    let mut p = b.clone();
    for _ in 0..n {
        blocks.push(p.clone());
        p = a * p;
    }
    let k = DMatrix::from_fn(n, n * b.ncols(), |i, j| blocks[j / b.ncols()][(i, j % b.ncols())]);
    let svd = k.clone().svd(true, true);
    // The reference is only valid when it recomposes K.
    assert!((svd.clone().recompose().unwrap() - &k).norm() <= 1e-13 * k.norm(), "reference SVD failed");
    let s = svd.singular_values;
    let tol = (k.nrows().max(k.ncols()) as f64) * f64::EPSILON * s.max();
    s.iter().filter(|&&v| v > tol).count()
}

/// Rank deficiency: two identical decoupled modes driven by one input (rank 1 of 2), and a
/// 3-state chain with a mode hidden from the input; the ranks against an SVD computed here.
#[test]
fn controllability_ranks_against_an_independent_svd() {
    let twin =
        System::new(&SystemSpec { states: &["-x1 + u1", "-x2 + u1"], inputs: &[0.0], ..Default::default() }).unwrap();
    let l = twin.linearise(&[0.0, 0.0], None).unwrap();
    assert_eq!(l.controllability.as_ref().unwrap().rank, 1);
    assert_eq!(kalman_rank_by_svd(&l.a, l.b.as_ref().unwrap()), 1);
    assert_eq!(l.controllable, Some(false));
    assert!(l.observable.is_none() && l.c.is_none() && l.d.is_none());
    // PBH: [A + I, B] has rank 1 at lambda = -1, so the distance is 0.
    let d = l.distance_to_uncontrollability.unwrap();
    assert!(d.value < 1e-14 && (d.at - Complex64::new(-1.0, 0.0)).norm() < 1e-12);

    // Distinct modes: controllable.
    let pair =
        System::new(&SystemSpec { states: &["-x1 + u1", "-2*x2 + u1"], inputs: &[0.0], ..Default::default() }).unwrap();
    let l = pair.linearise(&[0.0, 0.0], None).unwrap();
    assert_eq!(l.controllability.as_ref().unwrap().rank, 2);
    assert_eq!(kalman_rank_by_svd(&l.a, l.b.as_ref().unwrap()), 2);

    // x1' = x2, x2' = -x1 + u1, x3' = -x3 + x1 (driven only through x1... controllable) and
    // x4' = -3 x4 (untouched): rank 3 of 4.
    let chain = System::new(&SystemSpec {
        states: &["x2", "-x1 + u1 + u2", "-x3 + x1", "-3*x4"],
        inputs: &[0.0, 0.0],
        ..Default::default()
    })
    .unwrap();
    let l = chain.linearise(&[0.0; 4], None).unwrap();
    let r = l.controllability.as_ref().unwrap();
    assert_eq!(r.rank, kalman_rank_by_svd(&l.a, l.b.as_ref().unwrap()));
    assert_eq!(r.rank, 3);
    assert_eq!(l.controllable, Some(false));
    assert_relative_eq!(r.tolerance, 8.0 * f64::EPSILON * r.singular_values[0]);
}

/// Eising's distance against a brute-force sweep of sigma_min([A - lambda I, B]) over a grid
/// of lambda (nalgebra's SVD here). sigma_min is 1-Lipschitz in lambda, so the true minimum
/// is within h/sqrt(2) of the grid's minimum for grid step h. And the scalar closed form:
/// for A = [a], B = [b], the distance is |b| (attained at lambda = a).
#[test]
fn distance_to_uncontrollability_against_a_sweep() {
    let scalar =
        System::new(&SystemSpec { states: &["-2*x1 + 0.3*u1"], inputs: &[0.0], ..Default::default() }).unwrap();
    let d = scalar.linearise(&[0.0], None).unwrap().distance_to_uncontrollability.unwrap();
    assert_relative_eq!(d.value, 0.3, max_relative = 1e-14);

    // Nearly uncontrollable: modes -1 and -1.2 with inputs 1 and 1 + 0.05, plus a complex pair.
    let sys = System::new(&SystemSpec {
        states: &["-x1 + u1", "-1.2*x2 + 1.05*u1", "-0.5*x3 + 2*x4 + 0.1*u1", "-2*x3 - 0.5*x4"],
        inputs: &[0.0],
        ..Default::default()
    })
    .unwrap();
    let l = sys.linearise(&[0.0; 4], None).unwrap();
    let d = l.distance_to_uncontrollability.unwrap();
    let (a, b) = (&l.a, l.b.as_ref().unwrap());
    let sigma = |z: Complex64| {
        let m = DMatrix::from_fn(4, 5, |i, j| {
            if j < 4 {
                Complex64::new(a[(i, j)], 0.0) - if i == j { z } else { Complex64::new(0.0, 0.0) }
            } else {
                Complex64::new(b[(i, 0)], 0.0)
            }
        });
        // sigma_min^2 = lambda_min(M M^H), by nalgebra's Hermitian eigensolver (accurate to
        // eps ||M||^2 / sigma here, far below the grid's resolution).
        let g = &m * m.adjoint();
        g.symmetric_eigen().eigenvalues.min().max(0.0).sqrt()
    };
    let h = 0.01;
    let mut grid_min = f64::INFINITY;
    for i in 0..=400 {
        for j in 0..=300 {
            grid_min = grid_min.min(sigma(Complex64::new(-3.0 + h * i as f64, h * j as f64)));
        }
    }
    // The value is attained (an upper bound), and no grid point is lower than it by more
    // than the rounding; the true minimum is at least grid_min - h/sqrt 2.
    assert_relative_eq!(sigma(d.at), d.value, max_relative = 1e-10);
    assert!(d.value <= grid_min + 1e-10, "{} vs grid {grid_min}", d.value);
    assert!(d.value >= grid_min - h / 2f64.sqrt());
}

#[test]
fn bad_inputs_are_typed_errors_naming_the_field() {
    match System::parse(&["x2", "-x1 - y"]) {
        Err(SystemError::Expression { field, source }) => {
            assert_eq!(field, "x2");
            assert!(source.to_string().contains("unknown variable `y`"), "{source}");
        }
        other => panic!("{other:?}"),
    }
    // x3 in a two-state system is unknown.
    assert!(matches!(System::parse(&["x3", "x1"]), Err(SystemError::Expression { field, .. }) if field == "x1"));
    let many: Vec<String> = (0..MAX_STATES + 1).map(|i| format!("-x{}", i + 1)).collect();
    let refs: Vec<&str> = many.iter().map(|s| s.as_str()).collect();
    assert!(matches!(System::parse(&refs), Err(SystemError::TooLarge { what: "states", count: 33, max: 32 })));
    assert!(matches!(System::parse(&[]), Err(SystemError::NoStates)));
    assert!(
        matches!(Window::new(&[(0.0, 1.0), (2.0, 1.0)]), Err(SystemError::EmptyWindow { field, .. }) if field == "x2")
    );
    assert!(
        matches!(Window::new(&[(f64::NAN, 1.0)]), Err(SystemError::NonFinite { field, .. }) if field == "window x1")
    );
    assert!(matches!(Window::new(&[]), Err(SystemError::WrongCount { field: "window", .. })));
    let s = System::new(&SystemSpec { states: &["x2 + u1", "-x1"], inputs: &[0.0], ..Default::default() }).unwrap();
    let w3 = Window::cube(3, -1.0, 1.0).unwrap();
    assert!(matches!(
        s.equilibria(&w3, &Default::default()),
        Err(SystemError::WrongCount { field: "window", expected: 2, got: 3 })
    ));
    assert!(matches!(s.linearise(&[0.0, f64::NAN], None), Err(SystemError::NonFinite { field, .. }) if field == "x2"));
    assert!(
        matches!(s.linearise(&[0.0, 0.0], Some(&[f64::INFINITY])), Err(SystemError::NonFinite { field, .. }) if field == "u1")
    );
    assert!(matches!(s.linearise(&[0.0], None), Err(SystemError::WrongCount { field: "x", expected: 2, got: 1 })));
    assert!(matches!(
        System::new(&SystemSpec { states: &["x1"], inputs: &[f64::NAN], ..Default::default() }),
        Err(SystemError::NonFinite { field, .. }) if field == "u1"
    ));
    assert!(matches!(
        System::new(&SystemSpec { states: &["k*x1"], parameters: &[("k", f64::NAN)], ..Default::default() }),
        Err(SystemError::NonFinite { field, .. }) if field == "k"
    ));
    assert!(matches!(
        System::new(&SystemSpec { states: &["x1"], parameters: &[("x1", 1.0)], ..Default::default() }),
        Err(SystemError::BadParameter { name, .. }) if name == "x1"
    ));
    assert!(matches!(
        System::new(&SystemSpec { states: &["-x1"], outputs: &["x1 + z"], ..Default::default() }),
        Err(SystemError::Expression { field, .. }) if field == "y1"
    ));
    let timed = System::parse(&["-x1 + sin(t)"]).unwrap();
    assert!(matches!(
        timed.equilibria(&Window::cube(1, -1.0, 1.0).unwrap(), &Default::default()),
        Err(SystemError::TimeDependent { field }) if field == "x1"
    ));
    assert!(matches!(timed.vector_field(), Err(SystemError::TimeDependent { .. })));
    // A point where f is not finite.
    let pole = System::parse(&["1/x1"]).unwrap();
    assert!(matches!(pole.linearise(&[0.0], None), Err(SystemError::NotFinite { .. })));
    // Zero budget.
    let opts = lure_system::EquilibriumOptions { max_boxes: 0, ..Default::default() };
    assert!(matches!(pole.equilibria(&Window::cube(1, -1.0, 1.0).unwrap(), &opts), Err(SystemError::ZeroBudget)));
}

/// The vector field for n-dimensional Lyapunov work: variables exactly x1..xn, the nominal
/// input substituted.
#[test]
fn vector_field_has_the_state_variables_only() {
    let s = System::new(&SystemSpec {
        states: &["x2", "-k*x1 - x2 + u1", "x1*x3 - u1"],
        inputs: &[0.5],
        parameters: &[("k", 2.0)],
        ..Default::default()
    })
    .unwrap();
    let f = s.vector_field().unwrap();
    assert_eq!(f.len(), 3);
    assert_eq!(f[2].vars(), ["x1", "x2", "x3"]);
    // By hand at (1, 2, 3): (2, -2 - 2 + 0.5, 3 - 0.5).
    let v: Vec<f64> = f.iter().map(|g| g.eval(&[1.0, 2.0, 3.0])).collect();
    assert_eq!(v, vec![2.0, -3.5, 2.5]);
}
