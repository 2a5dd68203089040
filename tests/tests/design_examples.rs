//! The design worked examples in examples/: each file is read and its claim checked by an
//! independent computation.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_design::linearise::{FeedbackLinearisation, Pendulum};
use lure_design::optimal::{simulate_time_optimal, time_optimal};
use lure_phaseplane::{equilibria, trajectory, End, ExprSystem, Field, Kind, TrajectoryOptions, Window};

fn system(name: &str) -> (ExprSystem, Window) {
    let path = format!("{}/../examples/{name}", env!("CARGO_MANIFEST_DIR"));
    let doc: toml::Table = std::fs::read_to_string(path).unwrap().parse().unwrap();
    let s = doc["system"].as_table().unwrap();
    let sys = ExprSystem::parse(s["x1"].as_str().unwrap(), s["x2"].as_str().unwrap()).unwrap();
    let w = doc["window"].as_table().unwrap();
    let r = |k: &str| {
        let a = w[k].as_array().unwrap();
        [a[0].as_float().unwrap(), a[1].as_float().unwrap()]
    };
    (sys, Window::new(r("x1"), r("x2")).unwrap())
}

/// examples/bang-bang-double-integrator.toml: the phase-plane trajectory of the bang-bang law
/// (an expression with sgn, simulated with Filippov sliding along the switching curve) agrees
/// with the closed-form time-optimal manoeuvre and with lure-design's event-exact flight: from
/// (1, 0) one switch at t = 1, arrival at the origin at t = 2, where the motion ends.
#[test]
fn bang_bang_example_reaches_the_origin_in_minimum_time() {
    let (sys, w) = system("bang-bang-double-integrator.toml");
    for &(x0, v0) in &[(1.0, 0.0), (-1.5, 0.5), (0.5, 1.0)] {
        let plan = time_optimal(x0, v0, 1.0).unwrap();
        let flight = simulate_time_optimal(x0, v0, 1.0).unwrap();
        approx::assert_abs_diff_eq!(flight.arrival_time, plan.final_time, epsilon = 1e-9);
        let o = TrajectoryOptions { duration: plan.final_time + 1.0, stop_at_window: false, ..Default::default() };
        let tr = trajectory(&sys, &w, 0.0, [x0, v0], &o).unwrap();
        assert_eq!(tr.end, End::Equilibrium, "({x0}, {v0})");
        let (te, xe) = (*tr.t.last().unwrap(), *tr.x.last().unwrap());
        assert!(xe[0].hypot(xe[1]) < 1e-9, "({x0}, {v0}) ends at {xe:?}");
        assert!(approx::abs_diff_eq!(te, plan.final_time, epsilon = 1e-6), "({x0}, {v0}): {te} vs {}", plan.final_time);
        // The sliding motion along the switching curve starts at the closed-form switch.
        approx::assert_abs_diff_eq!(tr.sliding[0][0], plan.switch_time, epsilon = 1e-9);
    }
}

/// examples/pendulum-feedback-linearised.toml: the closed loop written by hand in the file is
/// the one lure-design's FeedbackLinearisation builds (same field at random points), a stable
/// node with eigenvalues -1 and -4, and the only equilibrium in the window.
#[test]
fn feedback_linearised_pendulum_example() {
    let (sys, w) = system("pendulum-feedback-linearised.toml");
    let p = Pendulum { a: 9.81, c: 0.1, b: 2.0 };
    let fl = FeedbackLinearisation::new(p, 2.0, 1.25).unwrap();
    let built = fl.closed_loop(&p).unwrap();
    for &x in &[[0.3, -1.0], [2.9, 0.4], [-6.0, 5.0]] {
        let (a, b) = (sys.f(0.0, x), built.f(0.0, x));
        assert!((a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12 * (1.0 + a[1].abs()));
        // And both are theta'' = -4 theta - 5 theta'.
        assert!((a[1] + 4.0 * x[0] + 5.0 * x[1]).abs() < 1e-12);
    }
    let eq = equilibria(&sys, &w).unwrap();
    assert_eq!(eq.points.len(), 1);
    assert_eq!(eq.points[0].kind, Kind::StableNode);
}
