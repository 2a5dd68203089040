//! Equilibria where the linearisation decides nothing: each listed once, classified only when
//! hyperbolic; Filippov equilibria of discontinuous fields. Expected values are closed forms
//! (stated at each test).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;
use common::*;
use lure_phaseplane::*;

#[test]
fn cubic_damping_one_degenerate_equilibrium() {
    // x1' = x2, x2' = -x1^3 - x2: one equilibrium, eigenvalues 0 and -1 (before: 12 "stable
    // nodes" within |x1| <= 4.3e-5). At every scale of the window.
    for s in [1e-6, 1.0, 1e4] {
        let sys = ExprSystem::parse("x2", &format!("-(x1/{s})^3*{s} - x2")).unwrap();
        let win = w([-2.0 * s, 2.0 * s], [-2.0 * s, 2.0 * s]);
        let eq = equilibria(&sys, &win).unwrap();
        assert_eq!(eq.points.len(), 1, "scale {s}: {:?}", eq.points.iter().map(|e| e.x).collect::<Vec<_>>());
        let e = &eq.points[0];
        assert_eq!(e.kind, Kind::Degenerate, "scale {s}");
        assert_eq!(e.nature, Nature::Smooth);
        // The blob |x1|^3 <= tau: the point is within 1e-2 of the window's size of the root.
        assert!(win.unit_dist(e.x, [0.0, 0.0]) < 1e-2, "{:?}", e.x);
        assert!(e.eigenvalues.iter().any(|l| (l.re + 1.0).abs() < 1e-6));
        assert!(e.eigenvalues.iter().any(|l| l.norm() <= e.zero_tolerance[0].max(e.zero_tolerance[1])));
    }
}

#[test]
fn saddle_node_is_not_a_stable_node() {
    // x1' = x1^2, x2' = -x2: a saddle-node (unstable: x1 grows for x1 > 0), eigenvalues 0, -1.
    let sys = ExprSystem::parse("x1^2", "-x2").unwrap();
    let win = w([-2.0, 2.0], [-2.0, 2.0]);
    let eq = equilibria(&sys, &win).unwrap();
    assert_eq!(eq.points.len(), 1);
    assert_eq!(eq.points[0].kind, Kind::Degenerate);
    // A pair of hyperbolic equilibria that the tolerance resolves: x1' = x1^2 - 1e-6 has roots
    // +-1e-3: a saddle (eigenvalues 2e-3, -1) and a stable node (-2e-3, -1).
    let sys = ExprSystem::parse("x1^2 - 1e-6", "-x2").unwrap();
    let eq = equilibria(&sys, &win).unwrap();
    let got: Vec<(f64, Kind)> = eq.points.iter().map(|e| (e.x[0], e.kind)).collect();
    assert_eq!(got.len(), 2, "{got:?}");
    assert!((got[0].0 + 1e-3).abs() < 1e-12 && got[0].1 == Kind::StableNode, "{got:?}");
    assert!((got[1].0 - 1e-3).abs() < 1e-12 && got[1].1 == Kind::Saddle, "{got:?}");
    // Roots +-1e-7 whose field in between (1e-14) is far below the residual tolerance
    // (1e-9 max|f| = 4.5e-9): one equilibrium, degenerate, not two of arbitrary kinds.
    let sys = ExprSystem::parse("x1^2 - 1e-14", "-x2").unwrap();
    let eq = equilibria(&sys, &win).unwrap();
    assert_eq!(eq.points.len(), 1, "{:?}", eq.points.iter().map(|e| (e.x, e.kind)).collect::<Vec<_>>());
    assert_eq!(eq.points[0].kind, Kind::Degenerate);
}

#[test]
fn lines_of_equilibria_are_curves_not_points() {
    // x1' = x2, x2' = 0: every point of x2 = 0 is an equilibrium.
    let sys = ExprSystem::parse("x2", "0").unwrap();
    let win = w([-2.0, 2.0], [-2.0, 2.0]);
    let eq = equilibria(&sys, &win).unwrap();
    assert!(eq.points.is_empty(), "{:?}", eq.points.iter().map(|e| e.x).collect::<Vec<_>>());
    assert_eq!(eq.curves.len(), 1);
    assert!(eq.curves[0].iter().all(|p| p[1].abs() < 1e-12));
    let xs: Vec<f64> = eq.curves[0].iter().map(|p| p[0]).collect();
    let span = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max) - xs.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(span > 3.98, "{span}");
    // A field that vanishes everywhere: said so, nothing listed.
    let sys = ExprSystem::parse("0", "0*x1").unwrap();
    let eq = equilibria(&sys, &win).unwrap();
    assert!(eq.field_vanishes && eq.points.is_empty() && eq.curves.is_empty());
}

#[test]
fn nilpotent_jacobian_is_degenerate_not_a_centre() {
    // x1' = x2, x2' = -x1^3: J = [[0, 1], [0, 0]] at the root; a computed point x1 = d off it
    // has eigenvalues +-j sqrt(3) d, which look like a centre but are zero within accuracy.
    let sys = ExprSystem::parse("x2", "-x1^3").unwrap();
    let win = w([-2.0, 2.0], [-2.0, 2.0]);
    let eq = equilibria(&sys, &win).unwrap();
    assert_eq!(eq.points.len(), 1);
    assert_eq!(eq.points[0].kind, Kind::Degenerate);
}

#[test]
fn hyperbolic_kinds_are_kept_and_scale_free() {
    // The damped pendulum x'' + x' + 10 sin x = 0 at time scales 1e-3, 1, 1e3 and amplitude
    // scales 1e-6, 1e4 (x -> s x with the window): foci at 2k pi (lambda^2 + c lambda + 10 c^2
    // = 0) and saddles at (2k+1) pi; eigenvalues scale with c, kinds do not change.
    for (c, s) in [(1.0, 1.0), (1e-3, 1.0), (1e3, 1.0), (1.0, 1e-6), (1.0, 1e4)] {
        let sys = ExprSystem::parse(&format!("{c}*x2"), &format!("{c}*(-x2 - 10*{s}*sin(x1/{s}))")).unwrap();
        let win = w([-7.0 * s, 7.0 * s], [-6.0 * s, 6.0 * s]);
        let eq = equilibria(&sys, &win).unwrap();
        let kinds: Vec<Kind> = eq.points.iter().map(|e| e.kind).collect();
        use Kind::*;
        assert_eq!(kinds, vec![StableFocus, Saddle, StableFocus, Saddle, StableFocus], "c {c}, s {s}");
        assert_each_once(&eq, &win, 1e-3);
        let f = &eq.points[2];
        assert!(
            (f.eigenvalues[1].re / c + 0.5).abs() < 1e-9 && (f.eigenvalues[1].im / c - 39f64.sqrt() / 2.0).abs() < 1e-9
        );
    }
}

#[test]
fn kink_equilibrium_has_no_linearisation() {
    // x1' = x2, x2' = -x1 - 0.5|x2|: the origin is on the kink of |x2|; one-sided Jacobians
    // [[0, 1], [-1, -+0.5]] (eigenvalues -+0.25 +- j sqrt(1 - 1/16)).
    let sys = ExprSystem::parse("x2", "-x1 - 0.5*abs(x2)").unwrap();
    let win = w([-3.0, 3.0], [-3.0, 3.0]);
    let eq = equilibria(&sys, &win).unwrap();
    assert_eq!(eq.points.len(), 1);
    assert_eq!(eq.points[0].kind, Kind::Degenerate);
    assert!(matches!(eq.points[0].nature, Nature::Nonsmooth { .. }));
    // A kink elsewhere does not matter: x2' = -x1 - x2 - 0.1|x1 - 1| + 0.1 is smooth near the
    // origin, its only equilibrium in [-0.5, 0.5]^2.
    let sys = ExprSystem::parse("x2", "-x1 - x2 - 0.1*abs(x1 - 1) + 0.1").unwrap();
    let eq = equilibria(&sys, &w([-0.5, 0.5], [-0.5, 0.5])).unwrap();
    assert_eq!(eq.points.len(), 1);
    assert_eq!(eq.points[0].nature, Nature::Smooth);
    // Near x1 = 0: |x1 - 1| = 1 - x1, so x2' = -0.9 x1 - x2: lambda^2 + lambda + 0.9 = 0.
    assert_eq!(eq.points[0].kind, Kind::StableFocus);
    approx::assert_abs_diff_eq!(eq.points[0].eigenvalues[1].im, (0.9f64 - 0.25).sqrt(), epsilon = 1e-9);
}

#[test]
fn filippov_equilibria() {
    // x'' = -sgn x: f(0) = 0 with sgn 0 = 0, and 0 = (f+ + f-)/2 with f+- = (0, -+1): the
    // one-sided fields are tangent to x1 = 0 and opposite.
    let win = w([-2.0, 2.0], [-2.0, 2.0]);
    let eq = equilibria(&ExprSystem::parse("x2", "-sgn(x1)").unwrap(), &win).unwrap();
    assert_eq!(eq.points.len(), 1);
    assert!(eq.points[0].x[0].abs() < 1e-12 && eq.points[0].x[1].abs() < 1e-12);
    assert!(matches!(eq.points[0].nature, Nature::Filippov { sliding: Sliding::Tangent, .. }));
    // The chapter's Example 2 with rate feedback: the origin is the pseudo-equilibrium of the
    // attracting sliding motion on x1 + x2 = 0 (before: "no equilibrium in the window").
    let eq = equilibria(&ExprSystem::parse("x2", "-sgn(x1 + x2)").unwrap(), &win).unwrap();
    assert_eq!(eq.points.len(), 1);
    assert!(eq.points[0].x[0].abs() < 1e-12 && eq.points[0].x[1].abs() < 1e-12, "{:?}", eq.points[0].x);
    assert_eq!(eq.points[0].kind, Kind::Degenerate);
    assert!(matches!(eq.points[0].nature, Nature::Filippov { sliding: Sliding::Attracting, .. }));
    // A pseudo-equilibrium that is no zero of f with sgn 0 = 0: x1' = 0.5 - sgn(x1 - 1),
    // x2' = 2 - x2. On x1 = 1, f+ = (-0.5, 2 - x2) and f- = (1.5, 2 - x2) are antiparallel only at
    // x2 = 2, where 0.75 f+ + 0.25 f- = 0; both point into the curve (attracting). With the
    // sign reversed both point away (repelling).
    for (e, sliding) in [("0.5 - sgn(x1 - 1)", Sliding::Attracting), ("sgn(x1 - 1) - 0.5", Sliding::Repelling)] {
        let eq = equilibria(&ExprSystem::parse(e, "2 - x2").unwrap(), &w([-3.0, 3.0], [-3.0, 3.0])).unwrap();
        assert_eq!(eq.points.len(), 1, "{e}");
        let p = &eq.points[0];
        assert!((p.x[0] - 1.0).abs() < 1e-12 && (p.x[1] - 2.0).abs() < 1e-12, "{e}: {:?}", p.x);
        assert!(matches!(&p.nature, Nature::Filippov { sliding: s, .. } if *s == sliding), "{e}: {:?}", p.nature);
        assert!(p.residual < 1e-12);
    }
    // The twisting controller x'' = -2 sgn x - sgn x': two switching lines meet at the origin,
    // the hull of (0, -+3), (0, -+1) contains 0.
    let eq =
        equilibria(&ExprSystem::parse("x2", "-2*sgn(x1) - sgn(x2)").unwrap(), &w([-3.0, 3.0], [-3.0, 3.0])).unwrap();
    assert_eq!(eq.points.len(), 1);
    assert!(matches!(eq.points[0].nature, Nature::Filippov { sliding: Sliding::Intersection, .. }));
    // Outside the window: none listed.
    let eq =
        equilibria(&ExprSystem::parse("0.5 - sgn(x1 - 1)", "2 - x2").unwrap(), &w([-3.0, 0.9], [-3.0, 3.0])).unwrap();
    assert!(eq.points.is_empty());
}

#[test]
fn coulomb_friction_stiction_segment() {
    // x'' = -x - sgn(x'): on x2 = 0, f+- = (0, -x1 -+ 1); the hull contains 0 exactly for
    // |x1| <= 1: a segment of Filippov equilibria (before: three "centres" at -1, 0, 1).
    let sys = ExprSystem::parse("x2", "-x1 - sgn(x2)").unwrap();
    let win = w([-3.0, 3.0], [-3.0, 3.0]);
    let eq = equilibria(&sys, &win).unwrap();
    assert!(eq.points.is_empty(), "{:?}", eq.points.iter().map(|e| (e.x, e.kind)).collect::<Vec<_>>());
    assert!(eq.curves.is_empty());
    assert_eq!(eq.filippov_curves.len(), 1);
    let c = &eq.filippov_curves[0];
    assert!(c.iter().all(|p| p[1].abs() < 1e-12));
    let lo = c.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min);
    let hi = c.iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max);
    // The ends to the residual tolerance (a side's field is |x1 -+ 1| <= 1e-9 max|f| there).
    assert!((lo + 1.0).abs() < 1e-7 && (hi - 1.0).abs() < 1e-7, "[{lo}, {hi}]");
}

#[test]
fn equilibria_on_kinks_and_curves_with_a_zero_jacobian() {
    // x1' = -0.5 sin x1, x2' = 0.5 x2^2 + 0.5 sin x1 - 0.1|x2|: at x1 = k pi, x2 = 0 or |x2| = 0.2.
    // The three on the kink x2 = 0 have Newton basins (|x2| < 0.1) narrower than the grid's
    // cells; found from starts on the kink, and without a linearisation. (Found by a random
    // sweep; the grid alone listed only the six at x2 = +-0.2.)
    let sys = ExprSystem::parse("-0.5*sin(x1)", "0.5*x2^2 + 0.5*sin(x1) - 0.1*abs(x2)").unwrap();
    let win = w([-5.0, 5.0], [-5.0, 5.0]);
    let eq = equilibria(&sys, &win).unwrap();
    assert_eq!(eq.points.len(), 9, "{:?}", eq.points.iter().map(|e| e.x).collect::<Vec<_>>());
    assert_each_once(&eq, &win, 1e-3);
    for e in &eq.points {
        let k = (e.x[0] / std::f64::consts::PI).round();
        approx::assert_abs_diff_eq!(e.x[0], k * std::f64::consts::PI, epsilon = 1e-12);
        if e.x[1].abs() < 1e-12 {
            assert!(matches!(e.nature, Nature::Nonsmooth { .. }) && e.kind == Kind::Degenerate);
        } else {
            assert!((e.x[1].abs() - 0.2).abs() < 1e-12 && e.kind.is_hyperbolic());
        }
    }
    // x1' = 0.1 x1^3, x2' = 0.1 x1^3 - x1^2 x2: the whole line x1 = 0 is equilibria and the
    // Jacobian vanishes on it (every direction is a null direction; before: dozens of
    // "saddles" within 1e-4 of the origin).
    let sys = ExprSystem::parse("0.1*x1^3", "0.1*x1^3 - x1^2*x2").unwrap();
    let eq = equilibria(&sys, &win).unwrap();
    assert!(eq.points.is_empty(), "{:?}", eq.points.iter().map(|e| e.x).collect::<Vec<_>>());
    assert_eq!(eq.curves.len(), 1);
    assert!(eq.curves[0].iter().all(|p| p[0].abs() < 1e-12));
    // A closed curve of equilibria (the unit circle of x1' = x1^2 + x2^2 - 1, x2' = 0) is traced
    // once around.
    let sys = ExprSystem::parse("x1^2 + x2^2 - 1", "0").unwrap();
    let eq = equilibria(&sys, &w([-2.0, 2.0], [-2.0, 2.0])).unwrap();
    assert!(eq.points.is_empty());
    assert_eq!(eq.curves.len(), 1);
    let c = &eq.curves[0];
    assert!(c.iter().all(|p| (p[0].hypot(p[1]) - 1.0).abs() < 1e-12));
    let length: f64 = c.windows(2).map(|s| (s[1][0] - s[0][0]).hypot(s[1][1] - s[0][1])).sum();
    assert!(approx::abs_diff_eq!(length, std::f64::consts::TAU, epsilon = 0.05), "{length}");
}
