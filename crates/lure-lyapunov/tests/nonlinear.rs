//! dV/dt and region-of-attraction estimates.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use approx::{abs_diff_eq, assert_abs_diff_eq};
use lure_expr::Function;
use lure_lyapunov::{check_negative, roa, vdot, LimitedBy, LyapunovError};

const V: [&str; 3] = ["x1", "x2", "t"];

fn f(s: &str) -> Function {
    Function::parse(s, &V).unwrap()
}

#[test]
fn example5_vdot_is_negative_definite() {
    let f1 = f("x2 - x1*(x1^2 + x2^2)");
    let f2 = f("-x1 - x2*(x1^2 + x2^2)");
    let vd = vdot(&f("x1^2 + x2^2"), [&f1, &f2]);
    // dV/dt = -2 (x1^2 + x2^2)^2 at sample points.
    for p in [[0.3f64, -0.7], [1.5, 2.0], [-3.0, 0.1]] {
        let want = -2.0 * (p[0] * p[0] + p[1] * p[1]).powi(2);
        assert_abs_diff_eq!(vd.eval(&[p[0], p[1], 0.0]), want, epsilon = 1e-12 * want.abs());
    }
    let s = check_negative(&vd, [-2.0, 2.0], [-2.0, 2.0]).unwrap();
    assert!(s.negative_definite && s.counterexample.is_none());
    // A wrong candidate is caught: V = x1^2 for the same system.
    let bad = vdot(&f("x1^2"), [&f1, &f2]);
    let s = check_negative(&bad, [-2.0, 2.0], [-2.0, 2.0]).unwrap();
    assert!(!s.negative_definite);
    let p = s.counterexample.unwrap();
    assert!(bad.eval(&[p[0], p[1], 0.0]) >= 0.0);
}

#[test]
fn problem9_vdot() {
    // x1' = -x1 + x1 x2, x2' = -x2 - x1^2, V = x1^2 + x2^2: dV/dt = -2 x1^2 - 2 x2^2.
    let vd = vdot(&f("x1^2 + x2^2"), [&f("-x1 + x1*x2"), &f("-x2 - x1^2")]);
    for p in [[0.3, -0.7], [1.5, 2.0]] {
        assert_abs_diff_eq!(vd.eval(&[p[0], p[1], 0.0]), -(2.0 * (p[0] * p[0] + p[1] * p[1])), epsilon = 1e-12);
    }
}

/// min V on {dV/dt = 0, x != 0} by a fine independent ray search (20 000 rays, bisection).
fn true_c(vd: &Function, p: [[f64; 2]; 2]) -> f64 {
    let mut best = f64::INFINITY;
    for k in 0..20_000 {
        let th = 2.0 * std::f64::consts::PI * k as f64 / 20_000.0;
        let d = [th.cos(), th.sin()];
        let g = |r: f64| vd.eval(&[r * d[0], r * d[1], 0.0]);
        let mut lo = 1e-3;
        let mut hi = None;
        let mut r = 1e-3;
        while r < 10.0 {
            r += 1e-2;
            if g(r) >= 0.0 {
                hi = Some(r);
                break;
            }
            lo = r;
        }
        if let Some(mut h) = hi {
            for _ in 0..60 {
                let m = 0.5 * (lo + h);
                if g(m) < 0.0 {
                    lo = m
                } else {
                    h = m
                }
            }
            let vv = p[0][0] * d[0] * d[0] + 2.0 * p[0][1] * d[0] * d[1] + p[1][1] * d[1] * d[1];
            best = best.min(vv * h * h);
        }
    }
    best
}

#[test]
fn reversed_van_der_pol_region_of_attraction() {
    let f1 = f("-x2");
    let f2 = f("x1 + (x1^2 - 1)*x2");
    let est = roa([&f1, &f2], None, [-3.0, 3.0], [-3.0, 3.0]).unwrap();
    // P from A = [[0, -1], [1, -1]]: [[1.5, -0.5], [-0.5, 1]].
    assert_abs_diff_eq!(est.p[0][0], 1.5, epsilon = 1e-12);
    assert_abs_diff_eq!(est.p[0][1], -0.5, epsilon = 1e-12);
    assert_abs_diff_eq!(est.p[1][1], 1.0, epsilon = 1e-12);
    let vd = vdot(&lure_expr::Function::parse("1.5*x1^2 - x1*x2 + x2^2", &V).unwrap(), [&f1, &f2]);
    let truth = true_c(&vd, est.p);
    assert!(est.certified, "{}", est.method);
    assert_eq!(est.limited_by, LimitedBy::Vdot);
    assert!(est.c <= truth, "c = {} exceeds the true {truth}", est.c);
    assert!(est.c >= 0.99 * truth, "c = {} more than 1% below {truth}", est.c);
    // The candidate from the ray search approaches the same minimum (from above, up to the
    // angular resolution of the reference search).
    assert!(abs_diff_eq!(est.candidate, truth, epsilon = 1e-6 * truth), "candidate {} vs {truth}", est.candidate);
    eprintln!("c = {}, candidate = {}, reference = {truth}, boxes = {}", est.c, est.candidate, est.boxes);
}

#[test]
fn window_limited_estimate() {
    // x' = -x (both components): dV/dt < 0 everywhere, the window binds.
    let est = roa([&f("-x1"), &f("-x2 + 0*x1")], None, [-1.0, 2.0], [-3.0, 3.0]).unwrap();
    assert_eq!(est.limited_by, LimitedBy::Window);
    // P = I/2: V = (x1^2 + x2^2)/2, window edge x1 = -1 gives c = 1/2.
    assert_abs_diff_eq!(est.c, 0.5, epsilon = 1e-12);
    assert!(est.certified);
}

#[test]
fn roa_errors() {
    assert!(matches!(
        roa([&f("x2 + 1"), &f("-x1")], None, [-1.0, 1.0], [-1.0, 1.0]),
        Err(LyapunovError::Invalid { field: "system", .. })
    ));
    assert!(matches!(
        roa([&f("x1"), &f("x2")], None, [-1.0, 1.0], [-1.0, 1.0]),
        Err(LyapunovError::Invalid { field: "system", .. })
    ));
    assert!(matches!(
        roa([&f("-x1"), &f("-x2")], Some([[1.0, 2.0], [2.0, 1.0]]), [-1.0, 1.0], [-1.0, 1.0]),
        Err(LyapunovError::Invalid { field: "lyapunov.p", .. })
    ));
    assert!(matches!(
        roa([&f("-x1"), &f("-x2")], None, [0.5, 1.0], [-1.0, 1.0]),
        Err(LyapunovError::Invalid { field: "window", .. })
    ));
}
