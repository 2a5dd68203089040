//! `System::simulate` against independent references: the matrix exponential, a hand-written
//! classical Runge–Kutta integration, closed-form switching times of piecewise-constant and
//! piecewise-linear fields, Filippov sliding, and the refusals.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use approx::assert_abs_diff_eq;
use lure_system::simulate::{Ending, SimulationOptions};
use lure_system::{System, SystemError, SystemSpec};

fn opts(t_end: f64, dt: f64) -> SimulationOptions {
    SimulationOptions { t_end, dt, ..Default::default() }
}

/// The sample at time `t` (which must be one of the sample times).
fn at(r: &lure_system::Trajectory, t: f64) -> Vec<f64> {
    let k = r.t.iter().position(|&s| (s - t).abs() < 1e-12).unwrap_or_else(|| panic!("no sample at {t}"));
    r.x.iter().map(|col| col[k]).collect()
}

#[test]
fn linear_three_states_with_a_constant_input_match_the_matrix_exponential() {
    // x' = A x + B u0, A non-normal with a complex pair, B = e3, u0 = 0.7.
    let s = System::new(&SystemSpec {
        states: &["-0.5*x1 + 2*x2", "-2*x1 - 0.5*x2 + x3", "0.3*x2 - 4*x3 + u1"],
        inputs: &[0.7],
        outputs: &["x1 + x3"],
        ..Default::default()
    })
    .unwrap();
    let r = s.simulate(&[1.0, -2.0, 0.5], &opts(5.0, 0.5)).unwrap();
    assert_eq!(r.ending, Ending::Finished);
    assert_eq!(r.switches, 0);
    assert_eq!(r.t.len(), 11);
    // x(t) = e^{At} x0 + A^{-1} (e^{At} - I) B u0, by scipy.linalg.expm (SciPy 1.17.1).
    let expected = [
        (1.0, [-1.2604722569143745, -0.008778954222864246, 0.1336142237757924]),
        (2.5, [0.73933306039713, 0.1455223382967547, 0.2081347456594033]),
        (5.0, [0.09712231196359979, 0.22543223851260252, 0.19016360806268812]),
    ];
    for (t, x) in expected {
        let got = at(&r, t);
        for i in 0..3 {
            assert_abs_diff_eq!(got[i], x[i], epsilon = 1e-8);
        }
    }
    // The output y1 = x1 + x3 at the same samples.
    let k = r.t.iter().position(|&s| s == 5.0).unwrap();
    assert_abs_diff_eq!(r.y[0][k], 0.09712231196359979 + 0.19016360806268812, epsilon = 1e-8);
}

/// Classical fourth-order Runge–Kutta for the Lorenz system at a fixed step.
fn lorenz_rk4(mut x: [f64; 3], t_end: f64, h: f64) -> [f64; 3] {
    let f = |x: [f64; 3]| [10.0 * (x[1] - x[0]), x[0] * (28.0 - x[2]) - x[1], x[0] * x[1] - 8.0 / 3.0 * x[2]];
    let steps = (t_end / h).round() as usize;
    let add = |x: [f64; 3], k: [f64; 3], c: f64| [x[0] + c * k[0], x[1] + c * k[1], x[2] + c * k[2]];
    for _ in 0..steps {
        let k1 = f(x);
        let k2 = f(add(x, k1, h / 2.0));
        let k3 = f(add(x, k2, h / 2.0));
        let k4 = f(add(x, k3, h));
        for i in 0..3 {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    x
}

#[test]
fn lorenz_matches_a_fine_runge_kutta_integration_before_chaos_amplifies_errors() {
    let s = System::new(&SystemSpec {
        states: &["sigma*(x2 - x1)", "x1*(rho - x3) - x2", "x1*x2 - beta*x3"],
        parameters: &[("sigma", 10.0), ("rho", 28.0), ("beta", 8.0 / 3.0)],
        ..Default::default()
    })
    .unwrap();
    let x0 = [1.0, 1.0, 1.0];
    let r = s.simulate(&x0, &opts(1.0, 0.25)).unwrap();
    for t in [0.5, 1.0] {
        // RK4 with h = 1e-5: global error O(h^4), far below the 1e-7 asked here.
        let want = lorenz_rk4(x0, t, 1e-5);
        let got = at(&r, t);
        for i in 0..3 {
            assert_abs_diff_eq!(got[i], want[i], epsilon = 1e-7);
        }
    }
}

#[test]
fn a_relay_oscillator_switches_at_the_closed_form_times() {
    // x1'' = -g sgn(x1 - c) from x1 = c + d at rest: conservative, the surface x1 = c is
    // crossed at t_k = (2k - 1) sqrt(2 d / g) with speed sqrt(2 g d) (free fall under +-g).
    let (g, c, d) = (3.0, 0.5, 2.0);
    let s = System::parse(&["x2", "-3*sgn(x1 - 0.5)"]).unwrap();
    let r = s.simulate(&[c + d, 0.0], &opts(20.0, 0.1)).unwrap();
    assert_eq!(r.ending, Ending::Finished);
    assert!(r.sliding_starts.is_empty());
    let quarter = (2.0 * d / g).sqrt();
    let expected: Vec<f64> = (1..).map(|k| (2 * k - 1) as f64 * quarter).take_while(|&t| t <= 20.0).collect();
    assert_eq!(r.switch_times.len(), expected.len());
    for (got, want) in r.switch_times.iter().zip(&expected) {
        assert_abs_diff_eq!(*got, *want, epsilon = 1e-10);
    }
    // The energy x2^2/2 + g |x1 - c| = g d is conserved at every sample.
    for k in 0..r.t.len() {
        let e = 0.5 * r.x[1][k].powi(2) + g * (r.x[0][k] - c).abs();
        assert_abs_diff_eq!(e, g * d, epsilon = 1e-8);
    }
}

#[test]
fn a_sat_kink_and_an_abs_kink_are_located_and_the_pieces_are_exact() {
    // x' = -sat(x) from 3: x = 3 - t until t = 2, then x = e^{-(t - 2)}.
    let s = System::parse(&["-sat(x1)"]).unwrap();
    let r = s.simulate(&[3.0], &opts(5.0, 0.5)).unwrap();
    assert_eq!(r.switch_times.len(), 1);
    assert_abs_diff_eq!(r.switch_times[0], 2.0, epsilon = 1e-10);
    assert_abs_diff_eq!(at(&r, 1.5)[0], 1.5, epsilon = 1e-10);
    assert_abs_diff_eq!(at(&r, 5.0)[0], (-3.0f64).exp(), epsilon = 1e-10);
    // x' = |x| - 2 from 1: x = 2 - e^t until t = ln 2, then x = -2 + 2 e^{-(t - ln 2)}.
    let s = System::parse(&["abs(x1) - 2"]).unwrap();
    let r = s.simulate(&[1.0], &opts(2.0, 0.25)).unwrap();
    assert_eq!(r.switch_times.len(), 1);
    assert_abs_diff_eq!(r.switch_times[0], 2f64.ln(), epsilon = 1e-10);
    assert_abs_diff_eq!(at(&r, 0.5)[0], 2.0 - 0.5f64.exp(), epsilon = 1e-10);
    assert_abs_diff_eq!(at(&r, 2.0)[0], -2.0 + 2.0 * (2f64.ln() - 2.0).exp(), epsilon = 1e-10);
}

#[test]
fn sliding_on_a_surface_follows_filippov_and_leaves_it_when_the_drive_reverses() {
    // x' = -sgn(x) + 0.5 cos(t) with x(0) = 1: x = 1 - t + 0.5 sin t reaches 0 at the root
    // t* of 1 - t + 0.5 sin t (Newton below, independent of the integrator); there |0.5 cos t|
    // < 1, so x stays at 0 (Filippov: lambda = (1 + 0.5 cos t)/2) to the end.
    let s = System::parse(&["-sgn(x1) + 0.5*cos(t)"]).unwrap();
    let r = s.simulate(&[1.0], &opts(6.0, 0.5)).unwrap();
    let mut ts = 1.5f64;
    for _ in 0..50 {
        ts -= (1.0 - ts + 0.5 * ts.sin()) / (-1.0 + 0.5 * ts.cos());
    }
    assert_eq!(r.sliding_starts.len(), 1);
    assert_abs_diff_eq!(r.sliding_starts[0], ts, epsilon = 1e-10);
    assert_abs_diff_eq!(r.switch_times[0], ts, epsilon = 1e-10);
    assert_eq!(r.ending, Ending::Finished);
    for (k, &t) in r.t.iter().enumerate() {
        if t > ts {
            assert_abs_diff_eq!(r.x[0][k], 0.0, epsilon = 1e-9);
        }
    }
    // A drive that sometimes exceeds the relay: x' = -sgn(x) + 2 cos(t) from x = 0 at t = 0.
    // There L+ = -1 + 2 > 0: x leaves to x > 0 at once, x = 2 sin t - t, back at 0 at the root
    // t1 of 2 sin t = t (Newton below). Below the surface x' = 1 + 2 cos t1 > 0 pushes back:
    // sliding until 1 + 2 cos t = 0 (t = 2 pi/3), then x leaves to x < 0,
    // x = (t - 2 pi/3) + 2 (sin t - sin(2 pi/3)).
    let s = System::parse(&["-sgn(x1) + 2*cos(t)"]).unwrap();
    let r = s.simulate(&[0.0], &opts(3.0, 0.05)).unwrap();
    let mut t1 = 1.9f64;
    for _ in 0..50 {
        t1 -= (2.0 * t1.sin() - t1) / (2.0 * t1.cos() - 1.0);
    }
    let exit = 2.0 * std::f64::consts::PI / 3.0;
    assert_abs_diff_eq!(at(&r, 1.0)[0], 2.0 * 1f64.sin() - 1.0, epsilon = 1e-10);
    assert_eq!(r.sliding_starts.len(), 1);
    assert_abs_diff_eq!(r.sliding_starts[0], t1, epsilon = 1e-10);
    assert_eq!(r.switch_times.len(), 2);
    assert_abs_diff_eq!(r.switch_times[1], exit, epsilon = 1e-9);
    assert_abs_diff_eq!(at(&r, 2.0)[0], 0.0, epsilon = 1e-9);
    assert_abs_diff_eq!(at(&r, 2.5)[0], (2.5 - exit) + 2.0 * (2.5f64.sin() - exit.sin()), epsilon = 1e-9);
}

#[test]
fn time_optimal_double_integrator_reaches_the_origin_in_two_seconds() {
    // x'' = -sgn(x + x'|x'|/2) from (1, 0): one switch at t = 1 (at (0.5, -1)), then the
    // trajectory rides the switching curve (u = +1 is tangent to it) to the origin at t = 2,
    // where both sides are tangent and the run ends.
    let s = System::parse(&["x2", "-sgn(x1 + 0.5*x2*abs(x2))"]).unwrap();
    let r = s.simulate(&[1.0, 0.0], &opts(4.0, 0.25)).unwrap();
    assert_abs_diff_eq!(r.switch_times[0], 1.0, epsilon = 1e-10);
    assert_abs_diff_eq!(r.sliding_starts[0], 1.0, epsilon = 1e-10);
    // x1 = 0.5 - (t-1) + (t-1)^2/2, x2 = -1 + (t - 1) on the curve.
    let x = at(&r, 1.5);
    assert_abs_diff_eq!(x[0], 0.125, epsilon = 1e-9);
    assert_abs_diff_eq!(x[1], -0.5, epsilon = 1e-9);
    match r.ending {
        Ending::Sliding { t, .. } => assert_abs_diff_eq!(t, 2.0, epsilon = 1e-6),
        other => panic!("expected the run to end at the origin, got {other:?}"),
    }
}

#[test]
fn the_twisting_relay_loop_reaches_the_origin_at_its_zeno_time() {
    // x'' = -2 sgn(x) - sgn(x') from (1, 0): each half turn takes (4/3) sqrt(2 X) and shrinks
    // X to X/3 (accelerations -1 then 3), so the switches are at sqrt(2), (4/3) sqrt(2), ... and
    // accumulate at T = (4/3) sqrt(2) / (1 - 1/sqrt(3)) (geometric series); the run ends
    // there, at the origin, where both sides of the surfaces are tangent.
    let s = System::parse(&["x2", "-2*sgn(x1) - sgn(x2)"]).unwrap();
    let r = s.simulate(&[1.0, 0.0], &SimulationOptions { max_switches: 1000, ..opts(10.0, 0.1) }).unwrap();
    let r2 = 2f64.sqrt();
    let x1: f64 = 1.0 / 3.0;
    let first = [r2, 4.0 / 3.0 * r2, 4.0 / 3.0 * r2 + (2.0 * x1).sqrt(), 4.0 / 3.0 * r2 * (1.0 + (x1).sqrt())];
    for (got, want) in r.switch_times.iter().zip(first) {
        assert_abs_diff_eq!(*got, want, epsilon = 1e-10);
    }
    let zeno = 4.0 / 3.0 * r2 / (1.0 - 1.0 / 3f64.sqrt());
    match r.ending {
        Ending::Sliding { t, .. } => assert_abs_diff_eq!(t, zeno, epsilon = 1e-6),
        other => panic!("expected the run to end at the Zeno time, got {other:?}"),
    }
}

#[test]
fn refusals_name_the_field() {
    let s = System::parse(&["x2", "-x1"]).unwrap();
    assert_eq!(
        s.simulate(&[1.0], &opts(1.0, 0.1)).unwrap_err(),
        SystemError::WrongCount { field: "x0", expected: 2, got: 1 }
    );
    assert!(matches!(
        s.simulate(&[1.0, f64::NAN], &opts(1.0, 0.1)).unwrap_err(),
        SystemError::NonFinite { ref field, .. } if field == "x0 x2"
    ));
    for (o, name) in [(opts(0.0, 0.1), "t_end"), (opts(1.0, f64::NAN), "dt"), (opts(f64::INFINITY, 0.1), "t_end")] {
        assert!(
            matches!(s.simulate(&[1.0, 0.0], &o).unwrap_err(), SystemError::InvalidOption { field, .. } if field == name)
        );
    }
    // A field that stops being finite (sqrt of a negative level) is an integration error.
    let tank = System::parse(&["-1 - sqrt(x1)"]).unwrap();
    assert!(matches!(tank.simulate(&[1.0], &opts(5.0, 0.1)).unwrap_err(), SystemError::Integration(_)));
    // A step budget too small for the horizon ends the run early, with the samples so far.
    let lorenz = System::parse(&["10*(x2 - x1)", "x1*(28 - x3) - x2", "x1*x2 - 8/3*x3"]).unwrap();
    let r = lorenz.simulate(&[1.0, 1.0, 1.0], &SimulationOptions { max_steps: 100, ..opts(50.0, 0.01) }).unwrap();
    match r.ending {
        Ending::Steps { t } => assert!(t > 0.0 && t < 50.0 && *r.t.last().unwrap() <= t),
        other => panic!("expected the step budget to end the run, got {other:?}"),
    }
    // A budget too small for the run ends it with Budget, at the last event it allowed.
    let relay = System::parse(&["x2", "-3*sgn(x1 - 0.5)"]).unwrap();
    let r = relay.simulate(&[2.5, 0.0], &SimulationOptions { max_switches: 3, ..opts(20.0, 0.1) }).unwrap();
    // Crossings at (2k - 1) sqrt(4/3): the fourth one exceeds the budget of three.
    match r.ending {
        Ending::Budget { t } => assert_abs_diff_eq!(t, 7.0 * (4.0f64 / 3.0).sqrt(), epsilon = 1e-9),
        other => panic!("expected the budget to end the run, got {other:?}"),
    }
    assert_eq!(r.switches, 4);
}
