//! Gain scheduling checked against independent references: the tank's operating points and
//! local poles in closed form, PI and pole-placement gains by hand, closed-loop poles as the
//! roots of the hand-written characteristic polynomials, the scheduled loop against a
//! hand-written RK4, and SciPy values for the example's runs.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use approx::{assert_abs_diff_eq, assert_relative_eq};
use lure_design::schedule::{schedule, Method, Schedule, MAX_OPERATING_POINTS, SAMPLES};
use lure_design::DesignError;
use lure_system::{System, SystemSpec};
use num_complex::Complex64;

/// The tank of examples/tank-level.toml: a h' = u - k sqrt(h), y = h (a = 2, k = 0.5).
const A: f64 = 2.0;
const K: f64 = 0.5;
const WINDOW: [(f64, f64); 1] = [(0.01, 10.0)];

fn tank() -> System {
    System::new(&SystemSpec {
        states: &["(u1 - k*sqrt(x1))/a"],
        inputs: &[0.5],
        outputs: &["x1"],
        parameters: &[("a", A), ("k", K)],
    })
    .unwrap()
}

/// The example's problem (examples/design-schedule-tank.toml).
fn example(method: Method) -> Schedule {
    Schedule { range: (0.5, 5.0), points: 10, method, from: 0.5, to: 5.0, t_end: 60.0, u_min: Some(0.0), u_max: None }
}

/// The tank's local pole at level h: -k/(2 a sqrt(h)) (closed form).
fn pole(h: f64) -> f64 {
    -K / (2.0 * A * h.sqrt())
}

/// Roots of s^2 + b s + c, sorted by real part then imaginary part.
fn quadratic(b: f64, c: f64) -> [Complex64; 2] {
    let d = Complex64::new(b * b - 4.0 * c, 0.0).sqrt();
    let mut r = [(-b - d) / 2.0, (-b + d) / 2.0];
    r.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    r
}

fn assert_poles(got: &[Complex64], want: &[Complex64], tol: f64) {
    let mut g = got.to_vec();
    g.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    assert_eq!(g.len(), want.len());
    for (a, b) in g.iter().zip(want) {
        assert!((a - b).norm() <= tol * (1.0 + b.norm()), "poles {g:?} vs {want:?}");
    }
}

#[test]
fn tank_operating_points_and_pi_gains_in_closed_form() {
    let (wn, zeta) = (0.2, 0.7);
    let r = schedule(&tank(), &WINDOW, &example(Method::PiPoles { wn, zeta })).unwrap();
    assert_eq!(r.points.len(), 10);
    for (i, p) in r.points.iter().enumerate() {
        let h = 0.5 + 0.5 * i as f64;
        assert_relative_eq!(p.sigma, h, max_relative = 1e-15);
        // h* = (u*/k)^2: u* = k sqrt(h*).
        assert_relative_eq!(p.x[0], h, max_relative = 1e-12);
        assert_relative_eq!(p.u, K * h.sqrt(), max_relative = 1e-12);
        assert_relative_eq!(p.open_loop_poles[0].re, pole(h), max_relative = 1e-12);
        // s^2 + (kp/a - alpha) s + ki/a = s^2 + 2 zeta wn s + wn^2, alpha = pole(h), b = 1/a.
        assert_relative_eq!(p.gains.kp, A * (2.0 * zeta * wn + pole(h)), max_relative = 1e-12);
        assert_relative_eq!(p.gains.ki, A * wn * wn, max_relative = 1e-12);
        assert_poles(&p.closed_loop_poles, &quadratic(2.0 * zeta * wn, wn * wn), 1e-10);
    }
    // The frozen loops: with the best fixed gains (kp_j, ki_j) at level h the characteristic
    // polynomial is s^2 + (kp_j/a - pole(h)) s + ki_j/a; with the scheduled ones midway between
    // two operating points the gains are the averages of theirs.
    let best = &r.points[r.best_fixed].gains;
    for f in &r.frozen {
        let h = f.sigma;
        assert_poles(&f.fixed, &quadratic(best.kp / A - pole(h), best.ki / A), 1e-10);
        let s = (h - 0.5) / 0.5;
        let (i, w) = ((s.floor() as usize).min(8), s - (s.floor()).min(8.0));
        let kp = |j: usize| A * (2.0 * zeta * wn + pole(0.5 + 0.5 * j as f64));
        let kp_mid = kp(i) + w * (kp(i + 1) - kp(i));
        assert_poles(&f.scheduled, &quadratic(kp_mid / A - pole(h), wn * wn), 1e-10);
    }
    assert_eq!(r.frozen.len(), 19);
}

#[test]
fn bandwidth_design_cancels_the_local_pole() {
    let wc = 0.5;
    let r = schedule(&tank(), &WINDOW, &example(Method::PiBandwidth { bandwidth: wc })).unwrap();
    for p in &r.points {
        let h = p.sigma;
        // C(s) = kp (s + ki/kp)/s with the zero at the pole: kp = a wc, ki = -pole(h) a wc.
        assert_relative_eq!(p.gains.kp, A * wc, max_relative = 1e-12);
        assert_relative_eq!(p.gains.ki, -pole(h) * A * wc, max_relative = 1e-12);
        // Closed loop (s + wc)(s - pole(h)).
        let mut want = [Complex64::new(-wc, 0.0), Complex64::new(pole(h), 0.0)];
        want.sort_by(|x, y| x.re.total_cmp(&y.re));
        assert_poles(&p.closed_loop_poles, &want, 1e-10);
    }
}

/// The scheduled loop by hand: the closed-form gains of the ten levels, interpolated in
/// clamp(h, 0.5, 5), PI with the integrator clamped while u < 0, classical RK4 at dt = 1e-3.
/// Returns y and |h'| at the report's sample times and the IAE.
fn rk4_scheduled(wc: f64) -> (Vec<f64>, Vec<f64>, f64) {
    let levels: Vec<f64> = (0..10).map(|i| 0.5 + 0.5 * i as f64).collect();
    let gains = |h: f64| -> (f64, f64) {
        let s = ((h.clamp(0.5, 5.0) - 0.5) / 0.5).max(0.0);
        let i = (s.floor() as usize).min(8);
        let w = s - i as f64;
        let kp = A * wc;
        let ki = |j: usize| -pole(levels[j]) * A * wc;
        (kp, ki(i) + w * (ki(i + 1) - ki(i)))
    };
    let r = 5.0;
    let field = |s: [f64; 3]| -> [f64; 3] {
        let (h, xi) = (s[0], s[1]);
        let e = r - h;
        let (kp, ki) = gains(h);
        let uc = kp * e + xi;
        let u = uc.max(0.0);
        let dxi = if uc < 0.0 && ki * e < 0.0 { 0.0 } else { ki * e };
        [(u - K * h.sqrt()) / A, dxi, e.abs()]
    };
    let dt = 1e-3;
    let steps = 60_000;
    let mut s = [0.5, K * 0.5f64.sqrt(), 0.0];
    let mut ys = vec![s[0]];
    let mut rates = vec![field(s)[0].abs()];
    let every = steps / (SAMPLES - 1);
    for k in 1..=steps {
        let k1 = field(s);
        let add = |a: [f64; 3], b: [f64; 3], c: f64| [a[0] + c * b[0], a[1] + c * b[1], a[2] + c * b[2]];
        let k2 = field(add(s, k1, dt / 2.0));
        let k3 = field(add(s, k2, dt / 2.0));
        let k4 = field(add(s, k3, dt));
        for (i, si) in s.iter_mut().enumerate() {
            *si += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        if k % every == 0 {
            ys.push(s[0]);
            rates.push(field(s)[0].abs());
        }
    }
    (ys, rates, s[2])
}

#[test]
fn scheduled_run_matches_a_hand_written_rk4() {
    let r = schedule(&tank(), &WINDOW, &example(Method::PiBandwidth { bandwidth: 0.5 })).unwrap();
    let (ys, rates, iae) = rk4_scheduled(0.5);
    assert_eq!(ys.len(), r.scheduled.y.len());
    let worst = ys.iter().zip(&r.scheduled.y).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-6, "largest difference from RK4 {worst:e}");
    assert_relative_eq!(r.scheduled.iae, iae, max_relative = 1e-6);
    // SciPy (solve_ivp DOP853, rtol 1e-13, atol 1e-14, max_step 0.01) on the same loop:
    // IAE 8.98467583783, ISE 20.2050584034, y(15) = 5.00064215437, y(60) = 5.00025341692.
    assert_relative_eq!(r.scheduled.iae, 8.98467583783, max_relative = 1e-8);
    assert_relative_eq!(r.scheduled.ise, 20.2050584034, max_relative = 1e-8);
    assert_abs_diff_eq!(r.scheduled.y[(SAMPLES - 1) / 4], 5.00064215437, epsilon = 1e-8);
    assert_abs_diff_eq!(r.scheduled.y[SAMPLES - 1], 5.00025341692, epsilon = 1e-8);
    // The slow-variation check's largest |dy/dt| over the samples where 0.5 < y < 5.
    let max_rate = rates.iter().zip(&ys).filter(|(_, y)| **y > 0.5 && **y < 5.0).map(|(r, _)| *r).fold(0.0, f64::max);
    assert_relative_eq!(r.slow.max_rate, max_rate, max_relative = 1e-5);
}

#[test]
fn scheduling_beats_every_fixed_design_on_the_tank() {
    let r = schedule(&tank(), &WINDOW, &example(Method::PiBandwidth { bandwidth: 0.5 })).unwrap();
    // SciPy (as above, max_step 0.01) for the fixed gains of each level: the least IAE is at
    // h = 2 m, 9.34085153577, against 8.98467583783 scheduled: 3.81 % lower. The reason: a
    // fixed PI zero cancels the local pole at its own level only; elsewhere the loop keeps a
    // slow pole near it, whose tail the scheduled loop does not have.
    let scipy = [
        10.1107062384,
        9.85792760267,
        9.55205270126,
        9.34085153577,
        9.66717235996,
        10.5739698472,
        11.3956613744,
        12.1474939035,
        12.8405409541,
        13.4832317838,
    ];
    for ((iae, _, _), want) in r.fixed.iter().zip(scipy) {
        assert_relative_eq!(*iae, want, max_relative = 1e-7);
    }
    assert_eq!(r.best_fixed, 3);
    let gain = 1.0 - r.scheduled.iae / r.best_fixed_run.iae;
    assert!(gain > 0.038 && gain < 0.039, "measured IAE improvement {gain}");
    assert!(r.fixed.iter().all(|(iae, _, _)| *iae > r.scheduled.iae));
}

#[test]
fn state_feedback_on_the_tank_equals_pi_with_a_double_pole() {
    // One state, y = x: u = u* - K (x - x*) - kz z with z' = r - y and both poles at -w is the
    // PI with zeta = 1: K = kp = a (2 w + pole(h)), ki = -kz = a w^2.
    let w = 0.3;
    let poles = vec![Complex64::new(-w, 0.0), Complex64::new(-w, 0.0)];
    let r = schedule(&tank(), &WINDOW, &example(Method::StateFeedback { poles })).unwrap();
    for p in &r.points {
        assert_relative_eq!(p.gains.k[0], A * (2.0 * w + pole(p.sigma)), max_relative = 1e-9);
        assert_relative_eq!(p.gains.ki, A * w * w, max_relative = 1e-9);
    }
}

/// An inverted pendulum near the top, open-loop unstable: x1' = x2, x2' = g sin x1 - c x2 + u,
/// y = x1, scheduled on the angle over [-0.6, 0.6].
#[test]
fn state_feedback_places_the_poles_of_an_unstable_two_state_plant() {
    let (g, c) = (9.81, 0.3);
    let sys = System::new(&SystemSpec {
        states: &["x2", "g*sin(x1) - c*x2 + u1"],
        inputs: &[0.0],
        outputs: &["x1"],
        parameters: &[("g", g), ("c", c)],
    })
    .unwrap();
    let poles = vec![Complex64::new(-2.0, 0.0), Complex64::new(-1.5, 1.0), Complex64::new(-1.5, -1.0)];
    let s = Schedule {
        range: (-0.6, 0.6),
        points: 7,
        method: Method::StateFeedback { poles: poles.clone() },
        from: -0.5,
        to: 0.5,
        t_end: 20.0,
        u_min: None,
        u_max: None,
    };
    let r = schedule(&sys, &[(-2.0, 2.0), (-5.0, 5.0)], &s).unwrap();
    // (s + 2)((s + 1.5)^2 + 1) = s^3 + 5 s^2 + 9.25 s + 6.5; the augmented loop's polynomial is
    // s^3 + (c + k2) s^2 + (k1 - g cos(theta)) s - kz (expanded by hand).
    for p in &r.points {
        let th = p.sigma;
        assert_relative_eq!(p.x[0], th, max_relative = 1e-12);
        assert_abs_diff_eq!(p.x[1], 0.0, epsilon = 1e-14);
        assert_abs_diff_eq!(p.u, -g * th.sin(), epsilon = 1e-12);
        assert_relative_eq!(p.gains.k[0], 9.25 + g * th.cos(), max_relative = 1e-9);
        assert_relative_eq!(p.gains.k[1], 5.0 - c, max_relative = 1e-9);
        assert_relative_eq!(p.gains.ki, 6.5, max_relative = 1e-9);
        let mut want = poles.clone();
        want.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
        assert_poles(&p.closed_loop_poles, &want, 1e-8);
    }
    // The loop reaches the new angle.
    assert_abs_diff_eq!(*r.scheduled.y.last().unwrap(), 0.5, epsilon = 1e-4);
}

#[test]
fn bad_problems_are_refused_naming_the_field() {
    let sys = tank();
    let base = example(Method::PiBandwidth { bandwidth: 0.5 });
    let field_of = |s: &Schedule| match schedule(&sys, &WINDOW, s).unwrap_err() {
        DesignError::InvalidParameter { field, .. } | DesignError::Dimension { field, .. } => field.to_string(),
        DesignError::NoEquilibrium { .. } => "range (no equilibrium)".into(),
        DesignError::Unsupported(m) | DesignError::Plant(m) => m,
        other => panic!("unexpected {other}"),
    };
    // A level below the window (x1 >= 0.01) has no equilibrium.
    let s = Schedule { range: (-1.0, 5.0), from: 0.5, ..base.clone() };
    assert_eq!(field_of(&s), "range (no equilibrium)");
    let e = schedule(&sys, &WINDOW, &s).unwrap_err().to_string();
    assert!(e.starts_with("range: no equilibrium with y1 = -1 in the window"), "{e}");
    let s = Schedule { points: MAX_OPERATING_POINTS + 1, ..base.clone() };
    assert_eq!(field_of(&s), "points");
    let s = Schedule { points: 1, ..base.clone() };
    assert_eq!(field_of(&s), "points");
    let s = Schedule { method: Method::PiBandwidth { bandwidth: f64::NAN }, ..base.clone() };
    assert_eq!(field_of(&s), "bandwidth");
    let s = Schedule { method: Method::PiPoles { wn: 0.2, zeta: f64::INFINITY }, ..base.clone() };
    assert_eq!(field_of(&s), "zeta");
    let s = Schedule { t_end: f64::NAN, ..base.clone() };
    assert_eq!(field_of(&s), "t_end");
    let s = Schedule { to: 6.0, ..base.clone() };
    assert_eq!(field_of(&s), "to");
    let s = Schedule { to: 0.5, ..base.clone() };
    assert_eq!(field_of(&s), "to");
    let s = Schedule { method: Method::StateFeedback { poles: vec![Complex64::new(-1.0, 0.0)] }, ..base.clone() };
    assert_eq!(field_of(&s), "poles");
    let s = Schedule { u_min: Some(1.0), u_max: Some(0.5), ..base.clone() };
    assert_eq!(field_of(&s), "u_max");
    // A horizon beyond the step budget.
    let s = Schedule { t_end: 1e12, ..base.clone() };
    assert!(matches!(schedule(&sys, &WINDOW, &s), Err(DesignError::Horizon { field: "t_end", .. })));
    // pi on two states.
    let two = System::new(&SystemSpec {
        states: &["x2", "-x1 + u1"],
        inputs: &[0.0],
        outputs: &["x1"],
        ..Default::default()
    })
    .unwrap();
    let s = Schedule { range: (-1.0, 1.0), from: -1.0, to: 1.0, ..base.clone() };
    let m = field_of_two(&two, &s);
    assert!(m.starts_with("method: pi needs a first-order local model"), "{m}");
}

fn field_of_two(sys: &System, s: &Schedule) -> String {
    schedule(sys, &[(-5.0, 5.0), (-5.0, 5.0)], s).unwrap_err().to_string()
}
