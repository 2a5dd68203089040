//! Inputs found by fuzzing the public API: typed errors, never a non-finite "solution".
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_lyapunov::{solve_continuous, LyapunovError};
use nalgebra::DMatrix;

#[test]
fn an_overflowing_solution_is_an_error_not_infinity() {
    // A = [5e-323]: P = -1/(2a) = -1e322 is not a double (found by fuzzing: Ok with P = -inf).
    let a = DMatrix::from_element(1, 1, 5e-323);
    match solve_continuous(&a, &DMatrix::identity(1, 1)) {
        Err(LyapunovError::Overflow { distance }) => assert_eq!(distance, 1e-322),
        other => panic!("{other:?}"),
    }
    // Just inside the range: a = 1e-300 gives P = -5e299 (closed form -q/(2a)).
    let p = solve_continuous(&DMatrix::from_element(1, 1, 1e-300), &DMatrix::identity(1, 1)).unwrap().p;
    assert!(approx::abs_diff_eq!(p[(0, 0)] / -5e299, 1.0, epsilon = 1e-15), "{}", p[(0, 0)]);
}
