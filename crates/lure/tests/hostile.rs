//! The facade's library entry points on inputs that once ran without bound.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure::prelude::*;
use std::time::Instant;

/// `Loop::report` on 5/(s+1) e^{-1e9 s} with saturation: the dead time puts about 3e10
/// crossings of the real axis below the frequency range, so the analysis is refused at once,
/// naming the dead time, instead of running without end.
#[test]
fn a_loop_with_a_dead_time_of_1e9_s_is_refused_at_once() {
    let g = Tf::new(&[5.0], &[1.0, 1.0]).unwrap().with_delay(1e9).unwrap();
    let lp = lure::Loop::new(g, Element::saturation(1.0, 1.0).unwrap());
    let t = Instant::now();
    let r = lp.report();
    // A hang guard, not a timing claim: the refusal needs no computation.
    assert!(t.elapsed().as_secs() < 30, "{:?}", t.elapsed());
    let err = r.expect_err("the crossings exceed the budget").to_string();
    assert!(err.contains("plant.delay"), "{err}");
}
