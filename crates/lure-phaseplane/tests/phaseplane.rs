//! The chapter's phase-plane examples and classic systems.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_phaseplane::*;
use std::f64::consts::PI;

fn w(a: [f64; 2], b: [f64; 2]) -> Window {
    Window::new(a, b).unwrap()
}

#[test]
fn example1_pendulum() {
    let sys = ExprSystem::parse("x2", "-x2 - 10*sin(x1)").unwrap();
    let eq = equilibria(&sys, &w([-7.0, 7.0], [-6.0, 6.0])).unwrap();
    assert_eq!(eq.points.len(), 5);
    assert!(eq.curves.is_empty());
    for (e, k) in eq.points.iter().zip(-2..=2) {
        assert!((e.x[0] - k as f64 * PI).abs() < 1e-12 && e.x[1].abs() < 1e-12, "{:?}", e.x);
        if k % 2 == 0 {
            // lambda^2 + lambda + 10 = 0: -0.5 +- j sqrt(39)/2 = -0.5 +- j3.1225.
            assert_eq!(e.kind, Kind::StableFocus);
            assert!(
                (e.eigenvalues[1].re + 0.5).abs() < 1e-12 && (e.eigenvalues[1].im - 39f64.sqrt() / 2.0).abs() < 1e-12
            );
        } else {
            // lambda^2 + lambda - 10 = 0: (-1 +- sqrt(41))/2 = 2.7016, -3.7016.
            assert_eq!(e.kind, Kind::Saddle);
            approx::assert_abs_diff_eq!(e.eigenvalues[1].re, (-1.0 + 41f64.sqrt()) / 2.0, epsilon = 1e-12);
            approx::assert_abs_diff_eq!(e.eigenvalues[0].re, (-1.0 - 41f64.sqrt()) / 2.0, epsilon = 1e-12);
        }
    }
}

#[test]
fn example5_linearisation_is_a_centre() {
    let sys = ExprSystem::parse("x2 - x1*(x1^2 + x2^2)", "-x1 - x2*(x1^2 + x2^2)").unwrap();
    let eq = equilibria(&sys, &w([-2.0, 2.0], [-2.0, 2.0])).unwrap();
    assert_eq!(eq.points.len(), 1);
    assert_eq!(eq.points[0].kind, Kind::Centre);
}

#[test]
fn problem2_equilibria() {
    // x1' = x2, x2' = -x1 + x1^3 - x2: (0,0) stable focus, (+-1, 0) saddles.
    let sys = ExprSystem::parse("x2", "-x1 + x1^3 - x2").unwrap();
    let eq = equilibria(&sys, &w([-3.0, 3.0], [-3.0, 3.0])).unwrap();
    let kinds: Vec<_> = eq.points.iter().map(|e| (e.x[0].round() as i32, e.kind)).collect();
    assert_eq!(kinds, vec![(-1, Kind::Saddle), (0, Kind::StableFocus), (1, Kind::Saddle)]);
}

#[test]
fn a_line_of_equilibria_and_an_empty_window() {
    let sys = ExprSystem::parse("x2", "-x2").unwrap();
    let eq = equilibria(&sys, &w([-2.0, 2.0], [-1.0, 1.0])).unwrap();
    assert!(eq.points.is_empty(), "{:?}", eq.points.iter().map(|e| e.x).collect::<Vec<_>>());
    assert_eq!(eq.curves.len(), 1);
    let c = &eq.curves[0];
    assert!(c.iter().all(|p| p[1].abs() < 1e-9));
    let span =
        c.iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max) - c.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min);
    assert!(span > 3.9, "{span}");
    let sys = ExprSystem::parse("1 + x1^2", "x2").unwrap();
    let eq = equilibria(&sys, &w([-2.0, 2.0], [-1.0, 1.0])).unwrap();
    assert!(eq.points.is_empty() && eq.curves.is_empty());
}

#[test]
fn van_der_pol_limit_cycle() {
    // mu = 1. Reference: the published high-accuracy period 6.663286859323130 and maximum of x1
    // 2.008619860874843; SciPy's DOP853 at rtol 1e-13 (events on x2 = 0) gives 6.66328685932...
    // and 2.00861986087..., agreeing to its tolerance.
    let sys = ExprSystem::parse("x2", "(1 - x1^2)*x2 - x1").unwrap();
    let win = w([-4.0, 4.0], [-4.0, 4.0]);
    let eq = equilibria(&sys, &win).unwrap();
    assert_eq!(eq.points[0].kind, Kind::UnstableFocus);
    let cycles = limit_cycles(&sys, &win, &eq, time_scale(&sys, &win, &eq)).unwrap();
    assert_eq!(cycles.len(), 1, "{:?}", cycles.iter().map(|c| c.period).collect::<Vec<_>>());
    let c = &cycles[0];
    assert!(c.stable && c.multiplier.abs() < 1.0);
    assert!(approx::abs_diff_eq!(c.period, 6.663_286_859_323_13, epsilon = 1e-7), "{}", c.period);
    assert!(approx::abs_diff_eq!(c.amplitude[0], 2.008_619_860_874_843, epsilon = 1e-4), "{}", c.amplitude[0]);
    // Reversed time: the same orbit, unstable.
    let rev = ExprSystem::parse("-x2", "-((1 - x1^2)*x2 - x1)").unwrap();
    let eq_rev = equilibria(&rev, &win).unwrap();
    let cycles = limit_cycles(&rev, &win, &eq_rev, time_scale(&rev, &win, &eq_rev)).unwrap();
    assert_eq!(cycles.len(), 1);
    assert!(!cycles[0].stable && (cycles[0].period - 6.663_286_859_323_13).abs() < 1e-7);
}

#[test]
fn example2_sliding_on_the_switching_line() {
    // x1' = x2, x2' = -sgn(x1 + x2) from (1, 0): reaches x1 + x2 = 0 at x1 = sqrt(3) - 1, then
    // slides along x2 = -x1 (x1 decays like e^{-t}).
    let sys = ExprSystem::parse("x2", "-sgn(x1 + x2)").unwrap();
    let win = w([-3.0, 3.0], [-3.0, 3.0]);
    let opts = TrajectoryOptions {
        duration: 5.0,
        ode: lure_ode::Options { rtol: 1e-12, atol: 1e-14, ..Default::default() },
        ..Default::default()
    };
    let tr = trajectory(&sys, &win, 0.0, [1.0, 0.0], &opts).unwrap();
    assert_eq!(tr.sliding.len(), 1, "{:?}", tr.sliding);
    let ts = tr.sliding[0][0];
    approx::assert_abs_diff_eq!(ts, (3f64.sqrt() - 1.0), epsilon = 1e-9);
    let x_end = *tr.x.last().unwrap();
    let want = (3f64.sqrt() - 1.0) * (-(5.0 - ts)).exp();
    assert!((x_end[0] - want).abs() < 1e-8 && (x_end[1] + want).abs() < 1e-8, "{x_end:?} vs {want}");
    // u = -sgn(x1) alone: a closed orbit of amplitude 1.
    let sys = ExprSystem::parse("x2", "-sgn(x1)").unwrap();
    let tr = trajectory(&sys, &win, 0.0, [1.0, 0.0], &TrajectoryOptions { duration: 50.0 * 4.0 * 2f64.sqrt(), ..opts })
        .unwrap();
    let amp = tr.x.iter().map(|p| p[0].abs()).fold(0.0, f64::max);
    approx::assert_abs_diff_eq!(amp, 1.0, epsilon = 1e-9);
    assert!(tr.sliding.is_empty());
}

#[test]
fn trajectories_are_identical_for_any_thread_count() {
    let sys = ExprSystem::parse("x2", "-x2 - 10*sin(x1)").unwrap();
    let win = w([-7.0, 7.0], [-6.0, 6.0]);
    let opts = PortraitOptions { trajectories: 16, duration: Some(5.0), cycles: false };
    let a = portrait(&sys, &win, &opts).unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let b = pool.install(|| portrait(&sys, &win, &opts).unwrap());
    assert_eq!(a, b);
    assert_eq!(a.separatrices.len(), 8);
}

#[test]
fn bad_input() {
    assert!(matches!(ExprSystem::parse("x2 +", "x1"), Err(PhaseError::Expr { field: "system.x1", .. })));
    assert!(matches!(ExprSystem::parse("x2", "y"), Err(PhaseError::Expr { field: "system.x2", .. })));
    assert!(matches!(Window::new([1.0, -1.0], [0.0, 1.0]), Err(PhaseError::Window { field: "window.x1", .. })));
    assert!(matches!(Window::new([0.0, 1.0], [0.0, 0.0]), Err(PhaseError::Window { field: "window.x2", .. })));
    assert!(matches!(Window::new([0.0, f64::NAN], [0.0, 1.0]), Err(PhaseError::Window { .. })));
    let sys = ExprSystem::parse("ln(x1)", "x2").unwrap();
    assert!(matches!(equilibria(&sys, &w([-1.0, 1.0], [-1.0, 1.0])), Err(PhaseError::NotFinite { field: "x1", .. })));
}

#[test]
fn nullclines_isoclines_and_the_vector_field() {
    // Pendulum: x1' = 0 on x2 = 0; x2' = 0 on x2 = -10 sin x1; isocline of slope m: -x2 - 10 sin x1 = m x2.
    let sys = ExprSystem::parse("x2", "-x2 - 10*sin(x1)").unwrap();
    let win = w([-3.0, 3.0], [-4.0, 4.0]);
    let [n1, n2] = nullclines(&sys, &win, 60);
    assert!(!n1.is_empty() && n1.iter().flatten().all(|p| p[1].abs() < 1e-8));
    let worst = n2.iter().flatten().map(|p| (p[1] + 10.0 * p[0].sin()).abs()).fold(0.0, f64::max);
    let bad: Vec<_> = n2.iter().flatten().filter(|p| (p[1] + 10.0 * p[0].sin()).abs() > 1e-7).take(3).collect();
    assert!(worst < 1e-7, "{worst} {bad:?}");
    let iso = isocline(&sys, &win, 2.0, 60);
    assert!(iso.iter().flatten().all(|p| (-p[1] - 10.0 * p[0].sin() - 2.0 * p[1]).abs() < 1e-7));
    // A jump is not a zero: sgn(x1 + x2) changes sign on x1 + x2 = 0 but never vanishes there
    // except at isolated grid coincidences.
    let disc = ExprSystem::parse("x2", "-sgn(x1 + x2)").unwrap();
    let [_, jumps] = nullclines(&disc, &w([-2.0, 2.0], [-2.0, 2.0]), 41);
    assert!(jumps.is_empty(), "{} spurious segments", jumps.len());
    let vf = vector_field(&sys, &win, 5);
    assert_eq!(vf.len(), 25);
    for (p, f) in vf {
        assert_eq!(f, [p[1], -p[1] - 10.0 * p[0].sin()]);
    }
}

#[test]
fn zeno_behaviour_is_reported_not_a_hang() {
    // The twisting controller x'' = -2 sgn(x) - sgn(x'): finite-time convergence with
    // infinitely many switches (they accumulate at the arrival time).
    let sys = ExprSystem::parse("x2", "-2*sgn(x1) - sgn(x2)").unwrap();
    let opts = TrajectoryOptions { duration: 20.0, ..Default::default() };
    let t = std::time::Instant::now();
    let r = trajectory(&sys, &w([-3.0, 3.0], [-3.0, 3.0]), 0.0, [1.0, 0.0], &opts);
    assert!(t.elapsed() < std::time::Duration::from_secs(20));
    match r {
        Ok(tr) => {
            assert_eq!(tr.end, End::Zeno);
            let (tz, xz) = (*tr.t.last().unwrap(), *tr.x.last().unwrap());
            assert!(tz < 20.0);
            // The accumulation point is the origin, reached in finite time.
            assert!(xz[0].hypot(xz[1]) < 1e-6, "{xz:?}");
        }
        Err(PhaseError::Ode(lure_ode::OdeError::StepSizeTooSmall { .. })) => {}
        other => panic!("expected a Zeno end, got {:?}", other.map(|t| t.end)),
    }
}

#[test]
fn no_limit_cycle_on_a_spiral_with_unbounded_switching_frequency() {
    // x'' = -x' - 10 sgn(x): the switching frequency grows without bound while the amplitude
    // decays like 1/t; there is no limit cycle. (Found by fuzzing: the secant once converged on
    // a 7e-9-wide "cycle" with multiplier -0.001, impossible for a planar return map.)
    let sys = ExprSystem::parse("x2", "-x2 - 10*sgn(x1)").unwrap();
    let win = w([-7.0, 7.0], [-6.0, 6.0]);
    let eq = equilibria(&sys, &win).unwrap();
    let t = time_scale(&sys, &win, &eq);
    // Transients of 60 T and, longer, of 360 T.
    for scale in [1.0, 6.0] {
        let lc = limit_cycles(&sys, &win, &eq, scale * t).unwrap();
        assert!(lc.is_empty(), "{:?}", lc.iter().map(|c| (c.period, c.multiplier)).collect::<Vec<_>>());
    }
}
