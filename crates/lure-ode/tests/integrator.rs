//! The integrator on problems with known solutions, and its events.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_ode::{integrate, Crossing, OdeError, Options, Stop};

fn run(f: &mut lure_ode::VectorFn<'_>, x0: &[f64], t_end: f64, rtol: f64) -> Vec<f64> {
    let opts = Options { rtol, atol: rtol * 1e-2, ..Default::default() };
    integrate(f, 0.0, x0, t_end, &opts, &[], &mut |_, _, _| {}, &mut |_| {}).unwrap().x
}

#[test]
fn harmonic_oscillator_over_100_periods() {
    // x'' = -x from (1, 0): after 100 periods back at (1, 0). Achieved errors recorded here:
    // rtol 1e-6 -> ~1e-4 (global error grows linearly with the 628 time units), 1e-10 -> ~1e-8,
    // 1e-12 -> ~1e-10.
    let t = 200.0 * std::f64::consts::PI;
    for (rtol, bound) in [(1e-6, 1e-3), (1e-10, 1e-7), (1e-12, 1e-9)] {
        let x = run(
            &mut |_, x, d| {
                d[0] = x[1];
                d[1] = -x[0];
            },
            &[1.0, 0.0],
            t,
            rtol,
        );
        let err = ((x[0] - 1.0).powi(2) + x[1].powi(2)).sqrt();
        assert!(err < bound, "rtol {rtol}: error {err:e}");
    }
}

#[test]
fn nonlinear_problem_against_its_closed_form() {
    // y' = y cos t, y(0) = 1: y = exp(sin t). And the logistic y' = y (1 - y): y = 1/(1 + 9 e^{-t}).
    let x = run(&mut |t, x, d| d[0] = x[0] * t.cos(), &[1.0], 30.0, 1e-11);
    approx::assert_abs_diff_eq!(x[0], 30f64.sin().exp(), epsilon = 1e-9);
    let x = run(&mut |_, x, d| d[0] = x[0] * (1.0 - x[0]), &[0.1], 10.0, 1e-11);
    approx::assert_abs_diff_eq!(x[0], 1.0 / (1.0 + 9.0 * (-10f64).exp()), epsilon = 1e-11);
    // Backwards in time.
    let opts = Options::default();
    let out =
        integrate(&mut |_, x, d| d[0] = -x[0], 2.0, &[(-2f64).exp()], 0.0, &opts, &[], &mut |_, _, _| {}, &mut |_| {})
            .unwrap();
    approx::assert_abs_diff_eq!(out.x[0], 1.0, epsilon = 1e-10);
}

#[test]
fn events_are_located_to_rounding() {
    // x'' = -x from (1, 0): x crosses 0 falling at t = pi/2.
    let opts = Options { rtol: 1e-12, atol: 1e-14, ..Default::default() };
    let out = integrate(
        &mut |_, x, d| {
            d[0] = x[1];
            d[1] = -x[0];
        },
        0.0,
        &[1.0, 0.0],
        10.0,
        &opts,
        &[Crossing::Falling, Crossing::Rising],
        &mut |_, x, g| {
            g[0] = x[0];
            g[1] = x[0] - 2.0;
        },
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(out.stop, Stop::Event { index: 0, t: out.t });
    assert!(approx::abs_diff_eq!(out.t, std::f64::consts::FRAC_PI_2, epsilon = 1e-11), "{}", out.t);
    assert!(out.x[0].abs() < 1e-11);
}

#[test]
fn bad_options_and_divergence() {
    for (rtol, atol) in [(0.0, 1e-9), (-1.0, 1e-9), (f64::NAN, 1e-9), (1e-6, 0.0)] {
        let opts = Options { rtol, atol, ..Default::default() };
        let r = integrate(&mut |_, _, d| d[0] = 1.0, 0.0, &[0.0], 1.0, &opts, &[], &mut |_, _, _| {}, &mut |_| {});
        assert!(matches!(r, Err(OdeError::InvalidOption { .. })));
    }
    // x' = x^2 from 1 blows up at t = 1.
    let r = integrate(
        &mut |_, x, d| d[0] = x[0] * x[0],
        0.0,
        &[1.0],
        2.0,
        &Options::default(),
        &[],
        &mut |_, _, _| {},
        &mut |_| {},
    );
    assert!(matches!(r, Err(OdeError::Diverged { .. }) | Err(OdeError::StepSizeTooSmall { .. })), "{r:?}");
}
