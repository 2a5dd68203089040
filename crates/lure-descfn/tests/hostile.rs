//! Inputs found by fuzzing the public API: each must answer quickly with a value or a typed
//! error, never hang.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use lure_descfn::{describing_function, DfError, Method};
use lure_nonlinearities::Element;

/// The quantiser's closed form summed term by term with compensated (Kahan) summation: the
/// independent reference for the constant-time evaluation above 4096 levels.
fn quantizer_by_direct_sum(q: f64, a: f64) -> f64 {
    let n = (a / q + 0.5).floor() as u64;
    let (mut s, mut c) = (0.0f64, 0.0f64);
    for k in 1..=n {
        let x = (k as f64 - 0.5) * q / a;
        let y = ((1.0 - x) * (1.0 + x)).max(0.0).sqrt() - c;
        let t = s + y;
        c = (t - s) - y;
        s = t;
    }
    4.0 * q / (std::f64::consts::PI * a) * s
}

#[test]
fn many_level_quantizers_match_the_direct_sum() {
    for (q, a) in [(1.0, 4096.7), (1.0, 5000.3), (0.5, 12_345.6), (1e-3, 77.77), (3.0, 3.0e6 + 1.2)] {
        let want = quantizer_by_direct_sum(q, a);
        let got = describing_function(&Element::quantizer(q).unwrap(), a, Method::Analytic).unwrap().re;
        assert!(approx::abs_diff_eq!(got, want, epsilon = 1e-13 * want), "q = {q}, A = {a}: {got} vs {want}");
    }
}

#[test]
fn a_quantizer_with_1e322_levels_answers_at_once() {
    // Found by fuzzing: step 5e-324 at A = 0.125 summed (and integrated) level by level.
    let e = Element::quantizer(5e-324).unwrap();
    let n = describing_function(&e, 0.125, Method::Analytic).unwrap();
    // A fine quantiser is the identity: N = 1 - O((q/A)^(3/2)).
    assert!((n.re - 1.0).abs() < 1e-15 && n.im == 0.0, "{n}");
    match describing_function(&e, 0.125, Method::Numeric) {
        Err(DfError::TooManyPieces { limit, .. }) => assert_eq!(limit, lure_descfn::numeric::MAX_PIECES),
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_dual_input_function_of_a_1e322_level_quantizer_is_refused_at_once() {
    // Found by fuzzing: the quadrature ran piece by piece over a million clamped levels.
    let e = Element::quantizer(5e-324).unwrap();
    match lure_descfn::dual_input(&e, 0.125, 0.0) {
        Err(DfError::TooManyPieces { .. }) => {}
        other => panic!("{other:?}"),
    }
    // A quantiser of 40 levels below B + A still works: with B = 0 the fundamental is N(A).
    let q = Element::quantizer(0.05).unwrap();
    let d = lure_descfn::dual_input(&q, 2.0, 0.0).unwrap();
    let n = describing_function(&q, 2.0, Method::Analytic).unwrap().re;
    assert!((d.n1 - n).abs() < 1e-12 && d.mean.abs() < 1e-15, "{d:?} vs {n}");
}
