//! Closed forms against the numeric engine, identities, limits and bad input.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use approx::{abs_diff_eq, assert_abs_diff_eq};
use lure_descfn::{describing_function, numeric, DfError, Method};
use lure_nonlinearities::Element;
use num_complex::Complex64;
use proptest::prelude::*;
use std::f64::consts::PI;

fn catalogue() -> Vec<Element> {
    vec![
        Element::saturation(1.0, 1.0).unwrap(),
        Element::saturation(2.5, 0.3).unwrap(),
        Element::deadzone(1.0, 0.5).unwrap(),
        Element::deadzone(3.0, 2.0).unwrap(),
        Element::relay(1.0, 0.0, 0.0).unwrap(),
        Element::relay(2.0, 0.5, 0.0).unwrap(),
        Element::relay(1.0, 0.0, 0.2).unwrap(),
        Element::relay(1.5, 0.5, 0.1).unwrap(),
        Element::relay(1.0, 0.1, 0.3).unwrap(),
        Element::backlash(1.0, 0.4).unwrap(),
        Element::backlash(2.0, 1.0).unwrap(),
        Element::coulomb(1.0, 0.0).unwrap(),
        Element::coulomb(0.7, 0.3).unwrap(),
        Element::quantizer(1.0).unwrap(),
        Element::quantizer(0.25).unwrap(),
        Element::square_law(1.0).unwrap(),
        Element::cubic(0.5).unwrap(),
    ]
}

/// Amplitudes for a sweep: just above each threshold and breakpoint, and a log grid.
fn sweep_for(e: &Element) -> Vec<f64> {
    let mut v: Vec<f64> = (0..60).map(|k| 10f64.powf(-2.0 + 4.0 * k as f64 / 59.0)).collect();
    let mut marks = e.breakpoints(50.0);
    marks.push(e.threshold());
    for p in marks.into_iter().filter(|p| *p > 0.0) {
        for eps in [1e-12, 1e-9, 1e-5, 1e-3, 0.1] {
            v.push(p * (1.0 + eps));
        }
        v.push(p);
    }
    v
}

#[test]
fn closed_forms_agree_with_quadrature_everywhere() {
    for e in catalogue() {
        let s = e.scale();
        for a in sweep_for(&e) {
            let exact = describing_function(&e, a, Method::Analytic).unwrap();
            let num = describing_function(&e, a, Method::Numeric).unwrap();
            let err = (exact - num).norm() / exact.norm().max(s);
            assert!(err <= 1e-12, "{e:?} at A = {a}: analytic {exact} numeric {num} (rel {err:e})");
        }
    }
}

#[test]
fn deadzone_and_saturation_sum_to_the_slope() {
    for (k, d) in [(1.0, 1.0), (2.0, 0.5), (0.3, 7.0)] {
        let dz = Element::deadzone(k, d).unwrap();
        let sat = Element::saturation(k, d).unwrap();
        for a in [d * (1.0 + 1e-10), d * (1.0 + 1e-5), d * 1.5, d * 10.0, d * 1e4, d * 0.5] {
            let sum = describing_function(&dz, a, Method::Analytic).unwrap()
                + describing_function(&sat, a, Method::Analytic).unwrap();
            assert!(abs_diff_eq!(sum.re, k, epsilon = 2e-16 * k * 4.0), "A = {a}: {sum}");
        }
    }
}

#[test]
fn deadzone_just_above_threshold_keeps_its_digits() {
    // K - N_sat would lose 8 digits at A = delta (1 + 1e-5); the series form does not.
    // Reference by the leading terms of the series 2/pi * (2/3 r^3 + r^5/5 + ...), r^2 = 1 - (d/A)^2.
    let e = Element::deadzone(1.0, 1.0).unwrap();
    let a: f64 = 1.0 + 1e-5;
    let r2 = (a - 1.0) * (a + 1.0) / (a * a);
    let r = r2.sqrt();
    let series = 2.0 / PI * 2.0 * (r2 * r / 3.0 + r2 * r2 * r / 10.0 + 3.0 * r2 * r2 * r2 * r / 56.0);
    let got = describing_function(&e, a, Method::Analytic).unwrap().re;
    assert!(abs_diff_eq!(got, series, epsilon = 1e-13 * series), "{got} vs {series}");
    let num = numeric::eval(&e, a).unwrap().re;
    assert_abs_diff_eq!(got, num, epsilon = 1e-12 * got);
}

#[test]
fn limits_at_thresholds_and_infinity() {
    let c = |re, im| Complex64::new(re, im);
    // Saturation: K at and below S, -> 0 like 4KS/(pi A).
    let sat = Element::saturation(2.0, 1.0).unwrap();
    assert_eq!(describing_function(&sat, 1.0, Method::Analytic).unwrap(), c(2.0, 0.0));
    let big = 1e8;
    let n = describing_function(&sat, big, Method::Analytic).unwrap().re;
    assert_abs_diff_eq!(n, 4.0 * 2.0 / (PI * big), epsilon = 1e-12 * n);
    // Dead zone: 0 at delta, -> K.
    let dz = Element::deadzone(2.0, 1.0).unwrap();
    assert_eq!(describing_function(&dz, 1.0, Method::Analytic).unwrap(), c(0.0, 0.0));
    assert_abs_diff_eq!(describing_function(&dz, 1e9, Method::Analytic).unwrap().re, 2.0, epsilon = 1e-8);
    // Relay with hysteresis at A = h: limit from above, 4M/(pi h) at -90 degrees.
    let r = Element::relay(1.0, 0.0, 0.2).unwrap();
    for m in [Method::Analytic, Method::Numeric] {
        let n = describing_function(&r, 0.2, m).unwrap();
        assert!((n - c(0.0, -4.0 / (PI * 0.2))).norm() < 1e-12 * n.norm(), "{m:?}: {n}");
        assert_eq!(describing_function(&r, 0.199, m).unwrap(), c(0.0, 0.0));
    }
    // Ideal relay.
    let ideal = Element::relay(1.0, 0.0, 0.0).unwrap();
    assert_abs_diff_eq!(describing_function(&ideal, 0.5, Method::Analytic).unwrap().re, 8.0 / PI, epsilon = 1e-15);
    // Relay with dead zone: maximum 2M/(pi delta) at A = sqrt(2) delta.
    let rd = Element::relay(1.0, 0.5, 0.0).unwrap();
    let peak = describing_function(&rd, 0.5 * 2f64.sqrt(), Method::Analytic).unwrap().re;
    assert_abs_diff_eq!(peak, 2.0 / (PI * 0.5), epsilon = 1e-15);
    // Backlash: 0 at the half gap, -> K with vanishing phase.
    let bl = Element::backlash(1.0, 0.4).unwrap();
    assert_eq!(describing_function(&bl, 0.2, Method::Analytic).unwrap(), c(0.0, 0.0));
    let n = describing_function(&bl, 1e6, Method::Analytic).unwrap();
    assert_abs_diff_eq!(n.re, 1.0, epsilon = 1e-6);
    assert!(n.im < 0.0);
    assert!(n.im > -1e-6);
    // Hysteresis and backlash lag.
    assert!(describing_function(&bl, 1.0, Method::Analytic).unwrap().im < 0.0);
}

#[test]
fn textbook_problems() {
    // Problem 3: ideal relay of output 4 at A = 2: N = 8/pi, -1/N = -pi/8.
    let r = Element::relay(4.0, 0.0, 0.0).unwrap();
    let n = describing_function(&r, 2.0, Method::Analytic).unwrap();
    assert_abs_diff_eq!(n.re, 8.0 / PI, epsilon = 1e-15);
    assert_abs_diff_eq!(-1.0 / n.re, -(PI / 8.0), epsilon = 1e-15);
    // Problem 4: saturation slope 2, limit 3 (S = 1.5) at A = 6: N/K = (2/pi)(asin(1/4) + (1/4) sqrt(15/16)).
    let s = Element::saturation(2.0, 1.5).unwrap();
    let n = describing_function(&s, 6.0, Method::Analytic).unwrap().re;
    let frac: f64 = 2.0 / PI * ((0.25f64).asin() + 0.25 * (15.0f64 / 16.0).sqrt());
    assert_abs_diff_eq!(n / 2.0, frac, epsilon = 1e-15);
    // Independent value (Python math): 0.31496235752570745.
    assert_abs_diff_eq!(frac, 0.314_962_357_525_707, epsilon = 1e-14);
}

#[test]
fn custom_elements_match_their_catalogue_twins() {
    let pairs = [
        ("sat(x)", Element::saturation(1.0, 1.0).unwrap()),
        ("2*sat(x/0.5)", Element::saturation(4.0, 0.5).unwrap()),
        ("x^3", Element::cubic(1.0).unwrap()),
        ("x*abs(x)", Element::square_law(1.0).unwrap()),
        ("sgn(x)", Element::relay(1.0, 0.0, 0.0).unwrap()),
    ];
    for (src, twin) in pairs {
        let c = Element::custom(src).unwrap();
        for a in [0.3, 0.99, 1.0, 1.01, 2.0, 7.5] {
            let n = describing_function(&c, a, Method::Numeric).unwrap();
            let want = describing_function(&twin, a, Method::Analytic).unwrap();
            assert!((n - want).norm() <= 1e-11 * want.norm().max(twin.scale()), "{src} at {a}: {n} vs {want}");
        }
    }
    // Kinks inside the pieces used to be crossed by the adaptive quadrature, which then
    // stopped early (errors up to 6e-9): now each piece ends at a kink located from the
    // expression. A dead zone written with sat, and the same plus an even part that adds no
    // fundamental (0.2 |dz(x)| repeats every half-period), against the closed form.
    let dz = Element::deadzone(1.0, 0.5).unwrap();
    for src in ["x - 0.5*sat(2*x)", "x - 0.5*sat(2*x) + 0.2*abs(x - 0.5*sat(2*x))"] {
        let c = Element::custom(src).unwrap();
        for k in 0..200 {
            let a = 0.5 + 0.05 * k as f64 + if k % 3 == 0 { 1e-9 } else { 0.0 };
            let n = describing_function(&c, a, Method::Numeric).unwrap();
            let want = describing_function(&dz, a, Method::Analytic).unwrap();
            assert!((n - want).norm() <= 1e-14, "{src} at {a}: {n} vs {want}");
        }
    }
    // A non-odd element still has a real N (a static characteristic has no phase).
    let c = Element::custom("x + 0.3*x^2").unwrap();
    let n = describing_function(&c, 1.7, Method::Numeric).unwrap();
    assert!(n.im.abs() < 1e-14);
    assert_abs_diff_eq!(n.re, 1.0, epsilon = 1e-14);
    assert!(matches!(describing_function(&c, 1.0, Method::Analytic), Err(DfError::NoClosedForm("custom"))));
}

#[test]
fn bad_amplitudes() {
    let e = Element::saturation(1.0, 1.0).unwrap();
    for a in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(describing_function(&e, a, Method::Analytic), Err(DfError::InvalidAmplitude(_))));
    }
}

proptest! {
    #[test]
    fn random_amplitudes_agree(a in 1e-3..1e3f64, idx in 0usize..17) {
        let e = &catalogue()[idx];
        let exact = describing_function(e, a, Method::Analytic).unwrap();
        let num = describing_function(e, a, Method::Numeric).unwrap();
        prop_assert!((exact - num).norm() <= 1e-12 * exact.norm().max(e.scale()), "{:?} at {}: {} vs {}", e, a, exact, num);
    }
}
