//! Inputs found by fuzzing the public API: typed errors, never a non-finite root.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_lti::{LtiError, Tf};

#[test]
fn roots_beyond_the_range_of_doubles_are_an_error() {
    // 0.15625 s^2 + 1e183 s + 0.125 (times s^3): roots near -6.4e183 and -1.25e-184 (the
    // quadratic formula), whose companion matrix overflows; found by fuzzing (a pole of -inf).
    let g = Tf::new(&[1.53125], &[0.15625, 1e183, 0.125, 0.0, 0.0, 0.0]).unwrap();
    match g.poles() {
        Err(LtiError::RootsOutOfRange { degree: 5, .. }) => {}
        Ok(p) => assert!(p.iter().all(|z| z.re.is_finite() && z.im.is_finite()), "{p:?}"),
        Err(e) => panic!("{e}"),
    }
}
