//! Closed orbits of conservative (and reversible) systems are families, never limit cycles; limit
//! cycles are isolated, however weakly. Expected values: closed forms (named at each test), an
//! independent fixed-step RK4 (tests/common), and SciPy 1.17.1 `solve_ivp(DOP853, rtol=1e-13,
//! atol=1e-15)` computed once (the shooting script's numbers are quoted where used).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;
use common::*;
use lure_phaseplane::*;
use std::f64::consts::{PI, TAU};

fn orbits(sys: &ExprSystem, win: &Window) -> (Equilibria, ClosedOrbits) {
    let eq = equilibria(sys, win).unwrap();
    let t = time_scale(sys, win, &eq);
    let co = closed_orbits(sys, win, &eq, t).unwrap();
    (eq, co)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The one family around `centre`, with at least `n` verified orbits.
fn family(co: &ClosedOrbits, centre: [f64; 2], n: usize) -> &OrbitFamily {
    let f: Vec<&OrbitFamily> = co
        .families
        .iter()
        .filter(|f| f.centre.is_some_and(|c| (c[0] - centre[0]).hypot(c[1] - centre[1]) < 1e-6))
        .collect();
    assert_eq!(
        f.len(),
        1,
        "families: {:?}",
        co.families.iter().map(|f| (f.centre, f.period_range)).collect::<Vec<_>>()
    );
    assert!(f[0].orbits.len() >= n, "{} orbits", f[0].orbits.len());
    assert_eq!(f[0].orbits.len(), f[0].periods.len());
    f[0]
}

#[test]
fn harmonic_oscillator_is_one_family_of_period_2pi() {
    // x'' = -x: every orbit is a circle of period 2 pi (before: 35 "limit cycles", 19 stable and
    // 16 unstable, all with multiplier 1.000000).
    let sys = ExprSystem::parse("x2", "-x1").unwrap();
    let win = w([-5.0, 5.0], [-5.0, 5.0]);
    let (eq, co) = orbits(&sys, &win);
    assert_eq!(eq.points.len(), 1);
    assert_eq!(eq.points[0].kind, Kind::Centre);
    assert!(co.limit_cycles.is_empty() && co.unverified.is_empty());
    let f = family(&co, [0.0, 0.0], 10);
    for t in f.periods.iter().chain(&f.period_range) {
        assert!(rel(*t, TAU) < 1e-9, "{t}");
    }
    // From near the centre to near the window's edge.
    assert!(f.amplitude_range[0][0] < 0.05 && f.amplitude_range[1][0] > 4.0, "{:?}", f.amplitude_range);
}

#[test]
fn undamped_pendulum_periods_are_4k() {
    // x'' = -sin x: T(theta0) = 4 K(sin(theta0/2)), theta0 = arccos(-E), E = x2^2/2 - cos x1
    // (conserved); T -> 2 pi at the centre and -> infinity at the separatrix through the saddles.
    let sys = ExprSystem::parse("x2", "-sin(x1)").unwrap();
    let win = w([-5.0, 5.0], [-5.0, 5.0]);
    let (eq, co) = orbits(&sys, &win);
    let kinds: Vec<Kind> = eq.points.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, vec![Kind::Saddle, Kind::Centre, Kind::Saddle]);
    assert!(co.limit_cycles.is_empty() && co.unverified.is_empty());
    let f = family(&co, [0.0, 0.0], 10);
    for (o, t) in f.orbits.iter().zip(&f.periods) {
        let x = o[0];
        let theta0 = (-(0.5 * x[1] * x[1] - x[0].cos())).acos();
        let want = 4.0 * ellipk((0.5 * theta0).sin());
        // 1e-8, and more for the orbits that pass the saddles closely (pi - theta0 = 0.007 for
        // the outermost): the saddles' expansion amplifies the integration error there.
        let tol = 1e-8 * (1.0 + 0.1 / (PI - theta0));
        assert!(rel(*t, want) < tol, "theta0 {theta0}: {t} vs {want}");
        // Every orbit of the family stays inside the separatrix.
        assert!(o.iter().all(|p| p[0].abs() < PI));
    }
    assert!(rel(f.period_range[0], TAU) < 1e-4, "{:?}", f.period_range);
    assert!(f.period_range[1] > 20.0, "{:?}", f.period_range);
    // The same on the chapter's wider window: a family around each of the three centres.
    let win = w([-7.0, 7.0], [-3.0, 3.0]);
    let (eq, co) = orbits(&sys, &win);
    assert_each_once(&eq, &win, 1e-6);
    assert!(co.limit_cycles.is_empty());
    for c in [-TAU, 0.0, TAU] {
        let f = family(&co, [c, 0.0], 3);
        for (o, t) in f.orbits.iter().zip(&f.periods) {
            let x = o[0];
            let theta0 = (-(0.5 * x[1] * x[1] - (x[0] - c).cos())).acos();
            assert!(rel(*t, 4.0 * ellipk((0.5 * theta0).sin())) < 1e-8 * (1.0 + 0.1 / (PI - theta0)));
        }
    }
}

#[test]
fn lotka_volterra_is_a_family_with_its_first_integral() {
    // x1' = x1 - x1 x2, x2' = -x2 + x1 x2: V = x1 - ln x1 + x2 - ln x2 is conserved, every
    // orbit around (1, 1) is closed. Periods against an independent RK4 (h = 1e-3) from the
    // orbit's own start, which reproduces SciPy's periods of the orbits through (a, 1):
    // a = 1.5: 6.3825677073928, 2: 6.6084826712351, 2.5: 6.9082927111662, 3: 7.2587924823371.
    let f = |x: [f64; 2]| [x[0] - x[0] * x[1], -x[1] + x[0] * x[1]];
    for (a, t) in [(1.5, 6.3825677073928), (2.0, 6.6084826712351), (2.5, 6.9082927111662), (3.0, 7.2587924823371)] {
        assert!(rel(rk4_period(&f, [a, 1.0], 1e-3, 50.0), t) < 1e-10);
    }
    let sys = ExprSystem::parse("x1 - x1*x2", "-x2 + x1*x2").unwrap();
    let win = w([0.0, 4.0], [0.0, 4.0]);
    let (eq, co) = orbits(&sys, &win);
    assert_eq!(eq.points.len(), 2);
    assert_eq!(eq.points[1].kind, Kind::Centre);
    assert!(co.limit_cycles.is_empty() && co.unverified.is_empty(), "{:?}", co.limit_cycles);
    let fam = family(&co, [1.0, 1.0], 10);
    let v = |x: [f64; 2]| x[0] - x[0].ln() + x[1] - x[1].ln();
    for (o, t) in fam.orbits.iter().zip(&fam.periods) {
        let v0 = v(o[0]);
        assert!(o.iter().all(|p| ((v(*p) - v0) / (v0 - 2.0)).abs() < 1e-6), "V not constant");
        assert!(rel(*t, rk4_period(&f, o[0], 1e-3, 50.0)) < 1e-8, "{t}");
        assert!(o.iter().all(|p| win.contains(*p)));
    }
    assert!(rel(fam.period_range[0], TAU) < 1e-4);
    assert!(fam.period_range[1] > 7.5, "{:?}", fam.period_range);
}

#[test]
fn example2_without_rate_feedback_is_a_family_around_a_filippov_centre() {
    // x'' = -sgn x: E = x2^2/2 + |x1| is conserved, the orbit of amplitude a = E has period
    // 4 sqrt(2a) (four arcs x1 = a - t^2/2). The origin is a Filippov equilibrium (before: "no
    // equilibrium", and 4 "limit cycles" with multipliers 0.99997 to 1.00017).
    let sys = ExprSystem::parse("x2", "-sgn(x1)").unwrap();
    let win = w([-2.0, 2.0], [-2.0, 2.0]);
    let (eq, co) = orbits(&sys, &win);
    assert_eq!(eq.points.len(), 1);
    let e = &eq.points[0];
    assert!(e.x[0].abs() < 1e-12 && e.x[1].abs() < 1e-12);
    assert_eq!(e.kind, Kind::Degenerate);
    assert!(matches!(e.nature, Nature::Filippov { sliding: Sliding::Tangent, .. }), "{:?}", e.nature);
    assert!(co.limit_cycles.is_empty() && co.unverified.is_empty());
    let f = family(&co, [0.0, 0.0], 10);
    for (o, t) in f.orbits.iter().zip(&f.periods) {
        let a = 0.5 * o[0][1] * o[0][1] + o[0][0].abs();
        assert!(rel(*t, 4.0 * (2.0 * a).sqrt()) < 1e-9, "a = {a}: {t}");
    }
}

#[test]
fn nilpotent_centre_period_grows_like_one_over_amplitude() {
    // x'' = -x^3: E = x2^2/2 + x1^4/4, amplitude a = (4E)^(1/4), T a = 4 sqrt2 Gamma(1/4)^2 /
    // (4 sqrt(2 pi)) = 7.4162987092054876737 (mpmath). The Jacobian at the origin is nilpotent:
    // degenerate, not a centre.
    let sys = ExprSystem::parse("x2", "-x1^3").unwrap();
    let win = w([-2.0, 2.0], [-2.0, 2.0]);
    let (eq, co) = orbits(&sys, &win);
    assert_eq!(eq.points.len(), 1);
    assert_eq!(eq.points[0].kind, Kind::Degenerate);
    assert!(co.limit_cycles.is_empty() && co.unverified.is_empty());
    let f = family(&co, eq.points[0].x, 8);
    for (o, t) in f.orbits.iter().zip(&f.periods) {
        let e = 0.5 * o[0][1] * o[0][1] + 0.25 * o[0][0].powi(4);
        let a = (4.0 * e).powf(0.25);
        assert!(rel(*t * a, 7.416_298_709_205_488) < 1e-8, "a = {a}: {t}");
    }
}

#[test]
fn reversible_family_on_a_kink() {
    // x'' = -x - 0.5|x'| is not conservative but reversible ((x, x', t) -> (x, -x', -t)): the
    // upper half-plane is a stable focus, the lower an unstable one with the same frequency
    // w = sqrt(1 - 1/16), and every orbit closes with period 2 pi / w = 6.4892458815577790351
    // (mpmath). The origin is on the kink of |x2|: no linearisation.
    let sys = ExprSystem::parse("x2", "-x1 - 0.5*abs(x2)").unwrap();
    let win = w([-3.0, 3.0], [-3.0, 3.0]);
    let (eq, co) = orbits(&sys, &win);
    assert_eq!(eq.points.len(), 1);
    let e = &eq.points[0];
    assert_eq!(e.kind, Kind::Degenerate);
    let Nature::Nonsmooth { one_sided } = &e.nature else { panic!("{:?}", e.nature) };
    let wn = (1.0 - 1.0 / 16.0f64).sqrt();
    let mut res: Vec<f64> = one_sided.iter().flat_map(|l| l.iter().map(|z| z.re)).collect();
    res.sort_by(f64::total_cmp);
    assert!((res[0] + 0.25).abs() < 1e-9 && (res[3] - 0.25).abs() < 1e-9, "{res:?}");
    assert!(one_sided.iter().flatten().all(|z| (z.im.abs() - wn).abs() < 1e-9));
    assert!(co.limit_cycles.is_empty() && co.unverified.is_empty());
    let f = family(&co, [0.0, 0.0], 8);
    for t in &f.periods {
        assert!(rel(*t, 6.489_245_881_557_779) < 1e-9, "{t}");
    }
}

#[test]
fn duffing_double_well_families_inside_and_around_the_figure_eight() {
    // x'' = x - x^3: centres at (+-1, 0) (small orbits: period 2 pi / sqrt 2 = 4.4428829381584),
    // a saddle at 0; orbits inside each lobe of the homoclinic figure eight, and outside it
    // around all three equilibria (a family with no single centre). H = x2^2/2 - x1^2/2 + x1^4/4.
    let sys = ExprSystem::parse("x2", "x1 - x1^3").unwrap();
    let win = w([-2.0, 2.0], [-2.0, 2.0]);
    let (eq, co) = orbits(&sys, &win);
    let kinds: Vec<Kind> = eq.points.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, vec![Kind::Centre, Kind::Saddle, Kind::Centre]);
    assert!(co.limit_cycles.is_empty() && co.unverified.is_empty());
    let h = |x: [f64; 2]| 0.5 * x[1] * x[1] - 0.5 * x[0] * x[0] + 0.25 * x[0].powi(4);
    for c in [-1.0, 1.0] {
        let f = family(&co, [c, 0.0], 5);
        assert!(rel(f.period_range[0], TAU / 2f64.sqrt()) < 1e-4, "{:?}", f.period_range);
        for o in &f.orbits {
            // Inside the figure eight: H < 0 and on the centre's side.
            assert!(h(o[0]) < 0.0 && o.iter().all(|p| p[0] * c > 0.0));
        }
    }
    let outer: Vec<&OrbitFamily> = co.families.iter().filter(|f| f.centre.is_none()).collect();
    assert_eq!(outer.len(), 1);
    assert_eq!(outer[0].encloses.len(), 3);
    assert!(outer[0].orbits.iter().all(|o| h(o[0]) > 0.0));
}

#[test]
fn anisotropic_window_oscillator() {
    // x1' = 1e-6 x2, x2' = -1e6 x1 (the harmonic oscillator with x1 in micro-units): period 2 pi
    // on a window 1e-5 by 10.
    let sys = ExprSystem::parse("1e-6*x2", "-1e6*x1").unwrap();
    let win = w([-5e-6, 5e-6], [-5.0, 5.0]);
    let (eq, co) = orbits(&sys, &win);
    assert_eq!(eq.points.len(), 1);
    assert_eq!(eq.points[0].kind, Kind::Centre);
    assert!(co.limit_cycles.is_empty() && co.unverified.is_empty());
    let f = family(&co, [0.0, 0.0], 10);
    assert!(f.periods.iter().all(|t| rel(*t, TAU) < 1e-9));
}

#[test]
fn weak_damping_is_neither_a_cycle_nor_a_family() {
    // x'' + 1e-9 x' + x = 0: every orbit spirals in by 2 pi 1e-9 per turn, far below the accuracy
    // of a return map but not of Liouville's formula (ln mu = -2 pi 1e-9 on every loop). The
    // linearisation is a centre by the contract's 1e-9 relative threshold; nothing is claimed
    // about closed orbits.
    let sys = ExprSystem::parse("x2", "-x1 - 1e-9*x2").unwrap();
    let win = w([-5.0, 5.0], [-5.0, 5.0]);
    let (eq, co) = orbits(&sys, &win);
    assert_eq!(eq.points[0].kind, Kind::Centre);
    assert!(co.families.is_empty(), "{:?}", co.families.iter().map(|f| f.period_range).collect::<Vec<_>>());
    assert!(co.limit_cycles.is_empty() && co.unverified.is_empty());
}

#[test]
fn weakly_nonlinear_van_der_pol_cycle_is_isolated() {
    // mu = 0.01: the return map is within 0.061 of the identity, yet the cycle is isolated.
    // SciPy shooting (DOP853, rtol 1e-13): period 6.28322457698549, x1 half-range
    // 2.00000104164772, Floquet multiplier exp(-0.06283263846986) = 0.9391006298562.
    let sys = ExprSystem::parse("x2", "0.01*(1 - x1^2)*x2 - x1").unwrap();
    let win = w([-4.0, 4.0], [-4.0, 4.0]);
    let (_, co) = orbits(&sys, &win);
    assert!(co.families.is_empty() && co.unverified.is_empty());
    assert_eq!(co.limit_cycles.len(), 1, "{:?}", co.limit_cycles.iter().map(|c| c.period).collect::<Vec<_>>());
    let c = &co.limit_cycles[0];
    assert!(c.stable);
    assert!(rel(c.period, 6.283_224_576_985_49) < 1e-9, "{}", c.period);
    assert!(rel(c.amplitude[0], 2.000_001_041_647_72) < 1e-7, "{}", c.amplitude[0]);
    assert!(rel(c.multiplier, 0.939_100_629_856_2) < 1e-8, "{}", c.multiplier);
}

#[test]
fn rayleigh_oscillator_with_coulomb_friction() {
    // x'' = -x - 0.05 sgn(x') + x'(1 - x'^2): a stiction segment |x1| <= 0.05 on x2 = 0 (Filippov
    // equilibria), an unstable cycle just around it and a stable one further out; both cross
    // x2 = 0, where n.f jumps by 0.1, so their multipliers include saltation factors
    // (-x1 - 0.05)/(-x1 + 0.05) != 1. Reference: SciPy 1.17.1 DOP853 (rtol 1e-13) branch by
    // branch with events on x2 = 0, Brent on the return map to x2 = 0 (x1 > 0), multiplier by a
    // central difference of that map: unstable x1 = 0.069629982309181, T = 7.2455448437431,
    // mu = 36.195821; stable x1 = 1.2007536444394, T = 6.585517428244, mu = 0.001773762959.
    let sys = ExprSystem::parse("x2", "-x1 - 0.05*sgn(x2) + x2*(1 - x2^2)").unwrap();
    let win = w([-4.0, 4.0], [-4.0, 4.0]);
    let (eq, co) = orbits(&sys, &win);
    assert!(eq.points.is_empty());
    assert_eq!(eq.filippov_curves.len(), 1);
    let xs: Vec<f64> = eq.filippov_curves[0].iter().map(|p| p[0]).collect();
    let (lo, hi) =
        (xs.iter().copied().fold(f64::INFINITY, f64::min), xs.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    assert!((lo + 0.05).abs() < 1e-7 && (hi - 0.05).abs() < 1e-7, "[{lo}, {hi}]");
    assert!(co.families.is_empty() && co.unverified.is_empty());
    assert_eq!(co.limit_cycles.len(), 2, "{:?}", co.limit_cycles.iter().map(|c| c.period).collect::<Vec<_>>());
    let (u, s) = (&co.limit_cycles[0], &co.limit_cycles[1]);
    assert!(!u.stable && s.stable);
    assert!(rel(u.amplitude[0], 0.069_629_982_309_181) < 1e-7 && rel(u.period, 7.245_544_843_743_1) < 1e-9);
    assert!(rel(u.multiplier, 36.195_821) < 1e-6, "{}", u.multiplier);
    assert!(rel(s.amplitude[0], 1.200_753_644_439_4) < 1e-8 && rel(s.period, 6.585_517_428_244) < 1e-9);
    assert!(rel(s.multiplier, 0.001_773_762_959) < 1e-6, "{}", s.multiplier);
}

#[test]
fn slowly_attracting_cycle_is_reported_once() {
    // x'' = 0.05 x' - 0.015 x'^3 - 4x - 0.2 sgn x: multiplier 0.861 per turn, so the search
    // transients end away from the cycle and all converge to it (it was listed 16 times).
    // SciPy (DOP853, rtol 1e-13, branch by branch, Brent on the return map to x1 = 0): x2 =
    // 2.1283890639168 there, period 3.0478131084909, multiplier 0.861231769.
    let sys = ExprSystem::parse("x2", "0.05*x2 - 0.015*x2^3 - 4*x1 - 0.2*sgn(x1)").unwrap();
    let (_, co) = orbits(&sys, &w([-6.0, 6.0], [-6.0, 6.0]));
    assert_eq!(co.limit_cycles.len(), 1, "{:?}", co.limit_cycles.iter().map(|c| c.period).collect::<Vec<_>>());
    let c = &co.limit_cycles[0];
    assert!(c.stable && co.unverified.is_empty() && co.families.is_empty());
    assert!(rel(c.period, 3.047_813_108_490_9) < 1e-9 && rel(c.multiplier, 0.861_231_769) < 1e-7);
    assert!(rel(c.amplitude[1], 2.128_389_063_916_8) < 1e-8, "{:?}", c.amplitude);
}
