//! dV/dt sign checks and region-of-attraction estimates at every scale: counterexamples only
//! when their sign is proved, negativity proofs that survive tiny and huge windows, and the
//! level c transforming as theory says (amplitude x -> bx: c -> b^2 c for V from the
//! linearisation; time f -> af: P -> P/a, c -> c/a).
//!
//! Independent references: exact rational evaluation of dV/dt at a point (num-rational), the
//! closed form dV/dt = -2 |x|^4 of Example 5 with V = |x|^2 (so c* is the window's own bound,
//! the square of the smallest edge distance), and an independent fine ray search for the
//! reversed Van der Pol oscillator (the same reference as tests/nonlinear.rs).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use approx::{abs_diff_eq, assert_abs_diff_eq};
use lure_expr::Function;
use lure_lyapunov::{check_negative, roa, vdot, vdot_exact, LimitedBy};
use num_rational::BigRational;
use num_traits::{ToPrimitive, Zero};

const V: [&str; 3] = ["x1", "x2", "t"];
const B_SCALES: [f64; 4] = [1e-9, 1e-4, 1e4, 1e12];
const A_SCALES: [f64; 4] = [1e-6, 1e-3, 1e3, 1e6];

fn f(s: &str) -> Function {
    Function::parse(s, &V).unwrap()
}

fn q(v: f64) -> BigRational {
    BigRational::from_float(v).unwrap()
}

/// Example 5's dV/dt for V = x1^2 (`full = false`) or V = x1^2 + x2^2, exactly:
/// 2 x1 (x2 - x1 r) [+ 2 x2 (-x1 - x2 r)], r = x1^2 + x2^2.
fn example5_vdot_exact(x: [f64; 2], full: bool) -> BigRational {
    let (a, b) = (q(x[0]), q(x[1]));
    let r = &a * &a + &b * &b;
    let two = q(2.0);
    let first = &two * &a * (&b - &a * &r);
    if full {
        first + &two * &b * (-&a - &b * &r)
    } else {
        first
    }
}

/// Example 5 amplitude-scaled: z = b x, z' = b f(z / b).
fn example5_scaled(b: f64) -> [Function; 2] {
    let s = |e: &str| e.replace("x1", &format!("(x1/{b:e})")).replace("x2", &format!("(x2/{b:e})"));
    [f(&format!("{b:e}*({})", s("x2 - x1*(x1^2 + x2^2)"))), f(&format!("{b:e}*({})", s("-x1 - x2*(x1^2 + x2^2)")))]
}

/// Defect: on a +-1e-6 window the sampled "counterexample" dV/dt(-5e-9, -5e-9) = 0 >= 0 was a
/// rounding artefact (the exact value is -5e-33). Now no counterexample is reported and the
/// negativity is proved, on windows from 2e-9 to 2e12.
#[test]
fn example5_tiny_windows_have_no_false_counterexample() {
    let fs = [f("x2 - x1*(x1^2 + x2^2)"), f("-x1 - x2*(x1^2 + x2^2)")];
    let v = f("x1^2 + x2^2");
    // The trap: floating point says 0 where the exact value is negative.
    let shown = vdot(&v, [&fs[0], &fs[1]]);
    let x = [-5e-9, -5e-9];
    assert!(shown.eval(&[x[0], x[1], 0.0]) >= 0.0);
    let exact = example5_vdot_exact(x, true);
    assert!(exact < BigRational::zero());
    assert_abs_diff_eq!(exact.to_f64().unwrap() / -5e-33, 1.0, epsilon = 1e-12);
    let vd = vdot_exact(&v, [&fs[0], &fs[1]]);
    for h in [1e-6, 2e-9, 2e-4, 2.0, 2e4, 2e12] {
        let s = check_negative(&vd, [-h, h], [-h, h]).unwrap();
        assert!(s.negative_definite && s.certified && s.counterexample.is_none(), "h = {h}: {}", s.method);
        // The same for the simplified display form (its constants are exact here).
        let s = check_negative(&shown, [-h, h], [-h, h]).unwrap();
        assert!(s.negative_definite && s.certified, "h = {h}: {}", s.method);
    }
}

/// Counterexamples are genuine: for V = x1^2 (not a Lyapunov function of Example 5) at every
/// amplitude scale, the reported point has dV/dt >= 0 in exact rational arithmetic.
#[test]
fn certified_counterexamples_are_genuine_at_every_scale() {
    for b in [1.0].into_iter().chain(B_SCALES) {
        let fs = example5_scaled(b);
        let vd = vdot_exact(&f("x1^2"), [&fs[0], &fs[1]]);
        let h = 2.0 * b;
        let s = check_negative(&vd, [-h, h], [-h, h]).unwrap();
        assert!(s.certified && !s.negative_definite, "b = {b}: {}", s.method);
        let p = s.counterexample.unwrap();
        assert!(p[0].abs() <= h && p[1].abs() <= h && (p[0] != 0.0 || p[1] != 0.0));
        // dV/dt of the scaled system at z is b^2 times Example 5's at z / b; its sign is that
        // of 2 z1 (z2 - z1 (z1^2 + z2^2) / b^2), evaluated exactly.
        let (z1, z2, bb) = (q(p[0]), q(p[1]), q(b));
        let val = q(2.0) * &z1 * (&z2 - &z1 * (&z1 * &z1 + &z2 * &z2) / (&bb * &bb));
        assert!(val >= BigRational::zero(), "b = {b}: dV/dt({p:?}) < 0 exactly");
    }
    // A zero of dV/dt that is exact: the pendulum's energy V = 10 (1 - cos x1) + x2^2 / 2 has
    // dV/dt = -x2^2 (by hand), zero on x2 = 0 — a genuine counterexample with x2 = 0.
    let vd = vdot_exact(&f("10*(1 - cos(x1)) + x2^2/2"), [&f("x2"), &f("-x2 - 10*sin(x1)")]);
    let s = check_negative(&vd, [-1.0, 1.0], [-1.0, 1.0]).unwrap();
    assert!(s.certified && !s.negative_definite);
    assert_eq!(s.counterexample.unwrap()[1], 0.0);
}

/// A dV/dt that is negative but whose sign next to the origin cannot be decided (non-smooth,
/// not a polynomial): dV/dt = -2 x1^2 (1 + |x2|) - 2 x2^2 < 0 for x != 0 (by hand). Reported
/// as undecided, not as a verdict.
#[test]
fn undecidable_sign_is_reported_undecided() {
    let vd = vdot_exact(&f("x1^2 + x2^2"), [&f("-x1*(1 + abs(x2))"), &f("-x2")]);
    let s = check_negative(&vd, [-1.0, 1.0], [-1.0, 1.0]).unwrap();
    assert!(!s.certified && !s.negative_definite && s.counterexample.is_none(), "{}", s.method);
    assert!(s.max_vdot < 0.0);
}

/// Example 5 with V = |x|^2 given: c* is the window's bound, (smallest edge distance)^2. At
/// every amplitude scale (window x b, P = I) the certified c is at most the exact (2b)^2 and
/// within 1e-12 of it; time scaling leaves it unchanged (P is given).
#[test]
fn example5_region_of_attraction_at_every_scale() {
    let exact_le = |c: f64, h: f64| q(c) <= &q(h) * &q(h);
    for b in [1.0].into_iter().chain(B_SCALES) {
        let fs = example5_scaled(b);
        let h = 2.0 * b;
        let est = roa([&fs[0], &fs[1]], Some([[1.0, 0.0], [0.0, 1.0]]), [-h, h], [-h, h]).unwrap();
        assert!(est.certified && est.limited_by == LimitedBy::Window, "b = {b}: {}", est.method);
        assert!(exact_le(est.c, h), "b = {b}: c = {} exceeds (2b)^2", est.c);
        assert!(est.c >= h * h * (1.0 - 1e-12), "b = {b}: c = {}", est.c);
    }
    for a in A_SCALES {
        let fs = [f(&format!("{a:e}*(x2 - x1*(x1^2 + x2^2))")), f(&format!("{a:e}*(-x1 - x2*(x1^2 + x2^2))"))];
        let est = roa([&fs[0], &fs[1]], Some([[1.0, 0.0], [0.0, 1.0]]), [-2.0, 2.0], [-2.0, 2.0]).unwrap();
        assert!(est.certified && exact_le(est.c, 2.0) && est.c >= 4.0 * (1.0 - 1e-12), "a = {a}: {}", est.c);
    }
}

/// min V on {dV/dt = 0, x != 0} by a fine independent ray search (20 000 rays, bisection), as
/// in tests/nonlinear.rs.
fn true_c(vd: &Function, p: [[f64; 2]; 2]) -> f64 {
    let mut best = f64::INFINITY;
    for k in 0..20_000 {
        let th = 2.0 * std::f64::consts::PI * k as f64 / 20_000.0;
        let d = [th.cos(), th.sin()];
        let g = |r: f64| vd.eval(&[r * d[0], r * d[1], 0.0]);
        let (mut lo, mut r, mut hi) = (1e-3, 1e-3, None);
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

/// The reversed Van der Pol oscillator x1' = -x2, x2' = x1 + (x1^2 - 1) x2 with V from its
/// linearisation: amplitude-scaled (z = bx: z2' = z1 + (z1^2/b^2 - 1) z2, window x b) the
/// certified c is b^2 times the unscaled one to 1e-8, and never above b^2 times the
/// independent reference; time-scaled (f -> af) it is c/a to 1e-8.
#[test]
fn van_der_pol_region_of_attraction_scales_as_theory_says() {
    let base = roa([&f("-x2"), &f("x1 + (x1^2 - 1)*x2")], None, [-3.0, 3.0], [-3.0, 3.0]).unwrap();
    assert!(base.certified);
    let vd = vdot(&f("1.5*x1^2 - x1*x2 + x2^2"), [&f("-x2"), &f("x1 + (x1^2 - 1)*x2")]);
    let truth = true_c(&vd, base.p);
    assert!(base.c <= truth && base.c >= 0.99 * truth);
    for b in B_SCALES {
        let f2 = f(&format!("x1 + (x1^2/{:e} - 1)*x2", b * b));
        let est = roa([&f("-x2"), &f2], None, [-3.0 * b, 3.0 * b], [-3.0 * b, 3.0 * b]).unwrap();
        assert!(est.certified, "b = {b}: {}", est.method);
        assert!(
            abs_diff_eq!(est.c / (b * b * base.c), 1.0, epsilon = 1e-8),
            "b = {b}: c = {} vs {}",
            est.c,
            b * b * base.c
        );
        assert!(est.c <= b * b * truth * (1.0 + 1e-12), "b = {b}");
    }
    for a in A_SCALES {
        let est = roa(
            [&f(&format!("{a:e}*(-x2)")), &f(&format!("{a:e}*(x1 + (x1^2 - 1)*x2)"))],
            None,
            [-3.0, 3.0],
            [-3.0, 3.0],
        )
        .unwrap();
        assert!(est.certified, "a = {a}: {}", est.method);
        assert!(abs_diff_eq!(est.c * a / base.c, 1.0, epsilon = 1e-8), "a = {a}: c = {} vs {}", est.c, base.c / a);
        for i in 0..2 {
            for j in 0..2 {
                assert_abs_diff_eq!(est.p[i][j] * a, base.p[i][j], epsilon = 1e-12 * base.p[i][j].abs().max(1.0));
            }
        }
    }
}

/// The pendulum (chapter's Example 1) x1' = x2, x2' = -x2 - 10 sin x1, amplitude-scaled
/// (z2' = -z2 - 10 b sin(z1/b)) and time-scaled: c transforms as b^2 c and c/a to 1e-8.
#[test]
fn pendulum_region_of_attraction_scales_as_theory_says() {
    let base = roa([&f("x2"), &f("-x2 - 10*sin(x1)")], None, [-7.0, 7.0], [-6.0, 6.0]).unwrap();
    assert!(base.certified && base.limited_by == LimitedBy::Vdot);
    for b in B_SCALES {
        let f2 = f(&format!("-x2 - 10*{b:e}*sin(x1/{b:e})"));
        let est = roa([&f("x2"), &f2], None, [-7.0 * b, 7.0 * b], [-6.0 * b, 6.0 * b]).unwrap();
        assert!(est.certified, "b = {b}: {}", est.method);
        assert!(
            abs_diff_eq!(est.c / (b * b * base.c), 1.0, epsilon = 1e-8),
            "b = {b}: c = {} vs {}",
            est.c,
            b * b * base.c
        );
    }
    for a in A_SCALES {
        let est =
            roa([&f(&format!("{a:e}*x2")), &f(&format!("{a:e}*(-x2 - 10*sin(x1))"))], None, [-7.0, 7.0], [-6.0, 6.0])
                .unwrap();
        assert!(est.certified, "a = {a}: {}", est.method);
        assert!(abs_diff_eq!(est.c * a / base.c, 1.0, epsilon = 1e-8), "a = {a}: c = {} vs {}", est.c, base.c / a);
    }
}
