//! The design methods against closed forms and independent computations.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_design::antiwindup::{AntiWindup, Experiment, Pid};
use lure_design::autotune::{autotune, exact_ultimate, RelayTest};
use lure_design::compensate::{compensate, Compensator};
use lure_design::linearise::{FeedbackLinearisation, Pendulum};
use lure_design::optimal::{simulate_time_optimal, switching_function, time_optimal};
use lure_design::sliding::{SlidingMode, SlidingOptions, Surface};
use lure_design::DesignError;
use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_sim::switched::Actuator;

fn double_integrator() -> Tf {
    Tf::new(&[1.0], &[1.0, 0.0, 0.0]).unwrap()
}

fn opts(x0: Vec<f64>, t_end: f64) -> SlidingOptions<'static> {
    SlidingOptions { x0, t_end, dt: None, disturbance: None }
}

/// Example 2 of the chapter: u = -sgn(x + x') on x'' = u from (1, 0). The state reaches the
/// line at t = sqrt(3) - 1 with x = sqrt(3) - 1 and then slides along x' = -x.
#[test]
fn example2_reaching_point_and_sliding_with_time_constant_one_over_lambda() {
    let sm =
        SlidingMode::new(&double_integrator(), Surface::rate(2, 1.0).unwrap(), 1.0, None, Actuator::default()).unwrap();
    let r = sm.simulate(&opts(vec![1.0, 0.0], 10.0)).unwrap();
    let tr = r.reaching_time.unwrap();
    let s3 = 3f64.sqrt() - 1.0;
    assert!(approx::abs_diff_eq!(tr, s3, epsilon = 1e-10), "reaching time {tr}");
    approx::assert_abs_diff_eq!(r.reaching_point.as_ref().unwrap()[0], s3, epsilon = 1e-10);
    assert_eq!(r.sliding_start, Some(tr));
    assert_eq!(r.time_constants.len(), 1);
    approx::assert_abs_diff_eq!(r.time_constants[0], 1.0, epsilon = 1e-12);
    // x(t) = (sqrt 3 - 1) e^{-(t - tr)} on the surface, checked sample by sample.
    let mut worst = 0.0f64;
    for (t, x) in r.trace.t.iter().zip(&r.trace.x) {
        if *t >= tr {
            worst = worst.max((x[0] - s3 * (-(t - tr)).exp()).abs());
        }
    }
    assert!(worst < 1e-8, "deviation from the exponential {worst:e}");
    assert!(r.sliding_deviation.unwrap() < 1e-8);
    // Reaching condition: s s' <= -eta |s| with eta > 0 along the reaching phase.
    assert!(r.eta.unwrap() > 0.0);
    assert!(r.equivalent_control_margin.unwrap() > 0.0);
    assert!(r.chattering.is_none());
}

/// The sliding motion does not depend on the plant's coefficients nor on a matched
/// disturbance (invariance): an unstable plant x'' = -2x' + 3x + u + 0.3 sin 2t slides along
/// the same exponential with time constant 1/lambda = 0.5.
#[test]
fn sliding_motion_is_invariant_to_plant_parameters_and_matched_disturbance() {
    let lambda = 2.0;
    let d = |t: f64| 0.3 * (2.0 * t).sin();
    for den in [[1.0, 0.0, 0.0], [1.0, 2.0, -3.0]] {
        let g = Tf::new(&[1.0], &den).unwrap();
        let sm = SlidingMode::new(&g, Surface::rate(2, lambda).unwrap(), 4.0, None, Actuator::default()).unwrap();
        let o = SlidingOptions { x0: vec![1.0, 0.5], t_end: 10.0, dt: None, disturbance: Some(&d) };
        let r = sm.simulate(&o).unwrap();
        let ts = r.sliding_start.unwrap();
        assert_eq!(r.trace.sliding.len(), 1, "one sliding motion to the end");
        let i0 = r.trace.t.iter().position(|t| *t >= ts).unwrap();
        let x_s = r.trace.x[i0][0];
        for (t, x) in r.trace.t.iter().zip(&r.trace.x).skip(i0) {
            approx::assert_abs_diff_eq!(x[0], x_s * (-lambda * (t - ts)).exp(), epsilon = 1e-8 * (1.0 + x_s.abs()));
        }
        assert!(r.final_abs_y < 1e-4, "{den:?}: {} {:?}", r.final_abs_y, r.trace.sliding);
    }
}

/// Problem 10's form s = x + lambda x' has time constant lambda.
#[test]
fn position_form_has_time_constant_lambda() {
    let sf = Surface::position(2, 0.5).unwrap();
    assert_eq!(sf.coefficients(), &[1.0, 0.5]);
    approx::assert_abs_diff_eq!(sf.time_constants().unwrap()[0], 0.5, epsilon = 1e-12);
    let sm = SlidingMode::new(&double_integrator(), sf, 2.0, None, Actuator::default()).unwrap();
    let r = sm.simulate(&opts(vec![1.0, 0.0], 5.0)).unwrap();
    assert!(r.sliding_deviation.unwrap() < 1e-8);
    let ts = r.sliding_start.unwrap();
    let i0 = r.trace.t.iter().position(|t| *t >= ts).unwrap();
    let i1 = r.trace.t.iter().position(|t| *t >= ts + 1.0).unwrap();
    let rate = (r.trace.x[i1][0] / r.trace.x[i0][0]).ln() / (r.trace.t[i1] - r.trace.t[i0]);
    assert!((rate + 2.0).abs() < 1e-7, "decay rate {rate}");
}

/// Third order: s = (d/dt + 1)^2 x on x''' = u; the sliding motion is the critically damped
/// second-order response, and the matrix-exponential check of it passes.
#[test]
fn third_order_surface_slides_on_repeated_root_dynamics() {
    let g = Tf::new(&[1.0], &[1.0, 0.0, 0.0, 0.0]).unwrap();
    let sf = Surface::rate(3, 1.0).unwrap();
    assert_eq!(sf.coefficients(), &[1.0, 2.0, 1.0]);
    let sm = SlidingMode::new(&g, sf, 3.0, None, Actuator::default()).unwrap();
    let r = sm.simulate(&opts(vec![0.5, 0.0, 0.0], 12.0)).unwrap();
    assert!(r.sliding_start.is_some());
    assert!(r.sliding_deviation.unwrap() < 1e-7, "{:?}", r.sliding_deviation);
}

/// Boundary layer with a bounded matched disturbance: after reaching, |s| <= phi for good,
/// and |x(t)| <= |x(te)| e^{-lambda (t - te)} + (phi/lambda)(1 - e^{-lambda (t - te)}).
#[test]
fn boundary_layer_keeps_s_within_phi_and_x_within_phi_over_lambda() {
    let (lambda, phi, m) = (1.0, 0.05, 2.0);
    let d = |t: f64| 0.5 * (3.0 * t).sin();
    let sm =
        SlidingMode::new(&double_integrator(), Surface::rate(2, lambda).unwrap(), m, Some(phi), Actuator::default())
            .unwrap();
    let o = SlidingOptions { x0: vec![1.0, 0.0], t_end: 20.0, dt: None, disturbance: Some(&d) };
    let r = sm.simulate(&o).unwrap();
    let te = r.reaching_time.unwrap();
    assert!(r.max_s_after_reaching.unwrap() <= phi * (1.0 + 1e-9), "{:?}", r.max_s_after_reaching);
    assert_eq!(r.layer_output_bound, Some(phi / lambda));
    let i0 = r.trace.t.iter().position(|t| *t >= te).unwrap();
    let x_e = r.trace.x[i0][0].abs();
    for (t, x) in r.trace.t.iter().zip(&r.trace.x).skip(i0) {
        let decay = (-lambda * (t - te)).exp();
        assert!(x[0].abs() <= x_e * decay + phi / lambda * (1.0 - decay) + 1e-9);
    }
    // The disturbance is not rejected exactly inside the layer: the error is small but not
    // zero (so the bound above is the real content of the test).
    let tail = r.trace.x.iter().rev().take(500).fold(0.0f64, |a, x| a.max(x[0].abs()));
    assert!(tail > 1e-3 && tail < phi / lambda, "tail {tail}");
}

/// An actuator delay tau turns ideal sliding into chattering. For s' = u near the surface
/// (the integrator dominates at the chattering frequency) s is a triangle wave of amplitude
/// M tau and period 4 tau; the describing function predicts amplitude 8 M tau / pi^2
/// (19 % low, the triangle wave's harmonics) at the frequency pi/(2 tau).
#[test]
fn actuator_delay_chattering_measured_and_predicted() {
    let tau = 0.01;
    let sm = SlidingMode::new(
        &double_integrator(),
        Surface::rate(2, 1.0).unwrap(),
        1.0,
        None,
        Actuator { delay: tau, ..Actuator::default() },
    )
    .unwrap();
    let o = SlidingOptions { x0: vec![1.0, 0.0], t_end: 8.0, dt: Some(1e-5), disturbance: None };
    let r = sm.simulate(&o).unwrap();
    let ch = r.chattering.expect("chattering");
    assert!(approx::abs_diff_eq!(ch.amplitude_s / tau, 1.0, epsilon = 0.05), "s amplitude {}", ch.amplitude_s);
    let w0 = std::f64::consts::PI / (2.0 * tau);
    assert!(approx::abs_diff_eq!(ch.frequency / w0, 1.0, epsilon = 0.05), "frequency {}", ch.frequency);
    let (pa, pw) = ch.predicted.unwrap();
    assert!(
        approx::abs_diff_eq!(pa / (8.0 * tau / std::f64::consts::PI.powi(2)), 1.0, epsilon = 0.03),
        "predicted {pa}"
    );
    assert!(approx::abs_diff_eq!(pw / w0, 1.0, epsilon = 0.03), "predicted frequency {pw}");
}

/// One fast actuator pole on a surface of relative degree one leaves a loop of relative
/// degree two: no finite chattering cycle (the describing function predicts none), and the
/// relay's switching frequency keeps rising as the oscillation shrinks. The switches do not
/// accumulate in finite time, though: an independent event-exact computation (mpmath, 60
/// digits, matrix exponentials of the piecewise-linear flow and bisection on s) gives
/// intervals shrinking like 1/k (t_10 = 0.9521700344338778, t_50 = 1.042726541552687,
/// t_100 = 1.083180734172625, t_150 = 1.107047801729568: the time grows like log k), so the sum of
/// the intervals diverges. lure follows those switches one by one (each within a thousandth of
/// its own interval: the dense output the events are located on drifts by a few 1e-8 over a
/// hundred switches), reports no Zeno behaviour, and stops at its switch budget, saying so.
#[test]
fn single_fast_pole_switches_faster_and_faster_without_zeno() {
    let act = Actuator { lag: 0.02, lag_order: 1, ..Actuator::default() };
    let sm = SlidingMode::new(&double_integrator(), Surface::rate(2, 1.0).unwrap(), 1.0, None, act).unwrap();
    assert!(sm.predicted_chattering().unwrap().is_none());
    let r = sm.simulate(&opts(vec![1.0, 0.0], 1.11)).unwrap();
    let sw = &r.trace.switch_times;
    for (k, want) in [
        (0, 0.7320508075688773),
        (1, 0.8650160182477028),
        (2, 0.8732858917339855),
        (10, 0.9521700344338778),
        (50, 1.042726541552687),
        (100, 1.083180734172625),
        (101, 1.084056649019389),
        (150, 1.107047801729568),
        (151, 1.1076315911108),
    ] {
        let interval = sw[k + 1] - sw[k];
        assert!(
            approx::abs_diff_eq!(sw[k], want, epsilon = 1e-3 * interval),
            "switch {k}: {} vs {want} (interval {interval})",
            sw[k]
        );
    }
    // Full periods halve when k doubles (1/k), they do not fall geometrically.
    let p = |k: usize| sw[k + 2] - sw[k];
    assert!(approx::abs_diff_eq!(p(100) / p(50), 0.5, epsilon = 0.02), "{}", p(100) / p(50));
    let r = sm.simulate(&opts(vec![1.0, 0.0], 10.0));
    assert!(
        matches!(
            r,
            Err(DesignError::Sim(lure_sim::SimError::TooManySwitches { max_switches, time }))
                if max_switches == lure_design::sliding::SWITCH_BUDGET && time < 10.0
        ),
        "{r:?}"
    );
}

/// Two fast poles (relative degree three from u to s): a finite chattering cycle, predicted by
/// the describing function; a boundary layer wide enough removes it.
#[test]
fn two_fast_poles_chatter_and_a_boundary_layer_removes_it() {
    let act = Actuator { lag: 0.02, lag_order: 2, ..Actuator::default() };
    let sf = || Surface::rate(2, 1.0).unwrap();
    let relay = SlidingMode::new(&double_integrator(), sf(), 1.0, None, act).unwrap();
    let r = relay.simulate(&opts(vec![1.0, 0.0], 10.0)).unwrap();
    let ch =
        r.chattering.unwrap_or_else(|| panic!("no chattering: {:?} {}", r.trace.sliding, r.trace.switch_times.len()));
    let (pa, pw) = ch.predicted.unwrap();
    // Measured: |s| 0.01373 at 47.87 rad/s; predicted 0.01326 at 48.99 rad/s.
    assert!(approx::abs_diff_eq!(pa / ch.amplitude_s, 1.0, epsilon = 0.1), "predicted {pa} vs {}", ch.amplitude_s);
    approx::assert_abs_diff_eq!(pw / ch.frequency, 1.0, epsilon = 0.05);
    let bl = SlidingMode::new(&double_integrator(), sf(), 1.0, Some(0.2), act).unwrap();
    assert!(bl.predicted_chattering().unwrap().is_none());
    let r = bl.simulate(&opts(vec![1.0, 0.0], 10.0)).unwrap();
    assert!(r.chattering.is_none(), "{:?}", r.chattering);
    assert!(r.final_abs_y < 1e-3);
}

#[test]
fn sliding_bad_input_is_typed() {
    let g = double_integrator();
    assert!(matches!(Surface::rate(2, 0.0), Err(DesignError::InvalidParameter { field: "lambda", .. })));
    assert!(matches!(
        Surface::from_coefficients(&[-1.0, 1.0]),
        Err(DesignError::InvalidParameter { field: "coefficients", .. })
    ));
    assert!(matches!(
        SlidingMode::new(&g, Surface::rate(3, 1.0).unwrap(), 1.0, None, Actuator::default()),
        Err(DesignError::Dimension { field: "surface", .. })
    ));
    assert!(matches!(
        SlidingMode::new(&g, Surface::rate(2, 1.0).unwrap(), f64::NAN, None, Actuator::default()),
        Err(DesignError::InvalidParameter { field: "amplitude", .. })
    ));
    assert!(matches!(
        SlidingMode::new(
            &g,
            Surface::rate(2, 1.0).unwrap(),
            1.0,
            Some(0.1),
            Actuator { delay: 0.1, ..Actuator::default() }
        ),
        Err(DesignError::Unsupported(_))
    ));
    let with_zero = Tf::new(&[1.0, 1.0], &[1.0, 0.0, 0.0]).unwrap();
    assert!(matches!(
        SlidingMode::new(&with_zero, Surface::rate(2, 1.0).unwrap(), 1.0, None, Actuator::default()),
        Err(DesignError::Plant(_))
    ));
    let sm = SlidingMode::new(&g, Surface::rate(2, 1.0).unwrap(), 1.0, None, Actuator::default()).unwrap();
    assert!(matches!(sm.simulate(&opts(vec![1.0], 1.0)), Err(DesignError::Dimension { field: "x0", .. })));
    assert!(matches!(
        sm.simulate(&opts(vec![1.0, 0.0], -1.0)),
        Err(DesignError::InvalidParameter { field: "t_end", .. })
    ));
}

/// PI on 1/s without saturation is (2s + 1)/(s + 1)^2 for kp = 2, ti = 2: the step response
/// 1 - e^{-t} + t e^{-t}, reproduced by every rule (they differ only when saturated).
#[test]
fn antiwindup_unsaturated_response_matches_closed_form() {
    let g = Tf::new(&[1.0], &[1.0, 0.0]).unwrap();
    let pid = Pid { kp: 2.0, ti: 2.0, td: 0.0, n: 10.0 };
    let ex = Experiment::new(&g, pid, (-1e6, 1e6), 1.0, 10.0).unwrap();
    for resp in ex.compare(None).unwrap() {
        for (t, y) in resp.t.iter().zip(&resp.y) {
            let exact = 1.0 - (-t).exp() + t * (-t).exp();
            assert!(approx::abs_diff_eq!(*y, exact, epsilon = 1e-8), "{} at t = {t}: {y} vs {exact}", resp.rule.name());
        }
    }
}

/// With the actuator limited to +-0.3 the integral winds up: the unprotected PI overshoots by
/// 53.7 % and settles (2 %) at 10.4 s; clamping gives 2.0 % and 5.0 s, back-calculation
/// (Tt = Ti/2) 0.14 % and 4.2 s.
#[test]
fn antiwindup_reduces_overshoot_on_a_saturated_step() {
    let g = Tf::new(&[1.0], &[1.0, 0.0]).unwrap();
    let pid = Pid { kp: 2.0, ti: 2.0, td: 0.0, n: 10.0 };
    let ex = Experiment::new(&g, pid, (-0.3, 0.3), 1.0, 40.0).unwrap();
    let r = ex.compare(None).unwrap();
    let (none, clamp, back) = (&r[0].metrics, &r[1].metrics, &r[2].metrics);
    assert!(none.overshoot_percent > 50.0);
    for m in [clamp, back] {
        assert!(m.overshoot_percent < 2.5);
        assert!(m.settling_time.unwrap() < none.settling_time.unwrap());
        assert!(m.max_integral < none.max_integral);
    }
}

/// PID (with filtered derivative) on 1/(s+1)^3 through a tight actuator: 20.0 % overshoot
/// without protection, 0.4 % with clamping, 2.3 % with back-calculation (Tt = sqrt(Ti Td)).
#[test]
fn antiwindup_pid_on_third_order_plant() {
    let g = Tf::new(&[1.0], &[1.0, 3.0, 3.0, 1.0]).unwrap();
    let pid = Pid { kp: 4.8, ti: 1.81, td: 0.45, n: 10.0 };
    let ex = Experiment::new(&g, pid, (-1.2, 1.2), 1.0, 60.0).unwrap();
    let r = ex.compare(None).unwrap();
    let (none, clamp, back) = (&r[0].metrics, &r[1].metrics, &r[2].metrics);
    assert!(none.overshoot_percent > 15.0);
    assert!(clamp.overshoot_percent < 1.0 && back.overshoot_percent < 3.0);
    assert!(clamp.settling_time.unwrap() < none.settling_time.unwrap());
    assert!(back.settling_time.unwrap() < none.settling_time.unwrap());
}

#[test]
fn antiwindup_bad_input_is_typed() {
    let g = Tf::new(&[1.0], &[1.0, 0.0]).unwrap();
    let pid = Pid { kp: 2.0, ti: 2.0, td: 0.0, n: 10.0 };
    assert!(matches!(
        Experiment::new(&g, Pid { ti: 0.0, ..pid }, (-1.0, 1.0), 1.0, 10.0),
        Err(DesignError::InvalidParameter { field: "ti", .. })
    ));
    assert!(matches!(
        Experiment::new(&g, pid, (1.0, -1.0), 1.0, 10.0),
        Err(DesignError::InvalidParameter { field: "actuator.min", .. })
    ));
    let ex = Experiment::new(&g, pid, (-1.0, 1.0), 1.0, 10.0).unwrap();
    assert!(matches!(
        ex.run(AntiWindup::BackCalculation { tracking_time: -1.0 }),
        Err(DesignError::InvalidParameter { field: "tracking_time", .. })
    ));
    let biproper = Tf::new(&[1.0, 1.0], &[1.0, 2.0]).unwrap();
    assert!(matches!(Experiment::new(&biproper, pid, (-1.0, 1.0), 1.0, 10.0), Err(DesignError::Plant(_))));
}

/// Relay feedback on e^{-s}/(s+1) (K = T = L = h = 1). The exact relay oscillation is known in
/// closed form (y approaches +-Kh exponentially and the plant sees each switch L later):
/// a = Kh(1 - e^{-L/T}) = 0.632120558829, half-period L + T ln(2 - e^{-L/T}). The exact
/// ultimate point: w_u = 2.028757838110 (w + atan w = pi), K_u = sqrt(1 + w_u^2) =
/// 2.261826... The relay estimate K_u = 4h/(pi a) = 2.014275 is 10.94 % low — the error the
/// describing function's neglect of harmonics predicts here, computed in closed form.
#[test]
fn autotune_first_order_plus_dead_time_against_closed_forms() {
    let g = Tf::new(&[1.0], &[1.0, 1.0]).unwrap().with_delay(1.0).unwrap();
    let r = autotune(&g, &RelayTest { amplitude: 1.0, hysteresis: 0.0, t_end: None }).unwrap();
    let a = 1.0 - (-1.0f64).exp();
    let half = 1.0 + (2.0 - (-1.0f64).exp()).ln();
    assert!(approx::abs_diff_eq!(r.amplitude / a, 1.0, epsilon = 1e-9), "a = {}", r.amplitude);
    assert!(approx::abs_diff_eq!(r.period / (2.0 * half), 1.0, epsilon = 1e-9), "T = {}", r.period);
    let ex = r.exact.unwrap();
    approx::assert_abs_diff_eq!(ex.frequency + ex.frequency.atan(), std::f64::consts::PI, epsilon = 1e-12);
    approx::assert_abs_diff_eq!(ex.frequency, 2.028757838110434, epsilon = 1e-9);
    approx::assert_abs_diff_eq!(ex.gain, (1.0 + ex.frequency.powi(2)).sqrt(), epsilon = 1e-12);
    let ku_hat = 4.0 / (std::f64::consts::PI * a);
    let predicted_error = ku_hat / ex.gain - 1.0;
    approx::assert_abs_diff_eq!(r.gain_error.unwrap(), predicted_error, epsilon = 1e-8);
    assert!((predicted_error + 0.1094).abs() < 5e-4, "{predicted_error}");
    approx::assert_abs_diff_eq!(r.period_error.unwrap(), (2.0 * half / ex.period - 1.0), epsilon = 1e-8);
    // The describing-function prediction of the relay loop sits exactly on the ultimate point.
    let (pa, pw) = r.predicted.unwrap();
    assert!((pw - ex.frequency).abs() < 1e-9 && (pa - 4.0 / (std::f64::consts::PI * ex.gain)).abs() < 1e-9);
    // Ziegler-Nichols PID from the estimate.
    let zn = r.tunings.iter().find(|t| t.rule == "Ziegler-Nichols PID").unwrap();
    assert!((zn.kp - 0.6 * ku_hat).abs() < 1e-8 && (zn.ti.unwrap() - half).abs() < 1e-8);
}

/// With hysteresis eps the closed form becomes a = Kh - (Kh - eps) e^{-L/T}, half-period
/// L + T ln((Kh + a)/(Kh - eps)), and K_u = 4h/(pi sqrt(a^2 - eps^2)).
#[test]
fn autotune_with_hysteresis_against_closed_form() {
    let g = Tf::new(&[1.0], &[1.0, 1.0]).unwrap().with_delay(1.0).unwrap();
    let eps = 0.1;
    let r = autotune(&g, &RelayTest { amplitude: 1.0, hysteresis: eps, t_end: None }).unwrap();
    let e1 = (-1.0f64).exp();
    let a = 1.0 - (1.0 - eps) * e1;
    let half = 1.0 + ((1.0 + a) / (1.0 - eps)).ln();
    assert!(approx::abs_diff_eq!(r.amplitude / a, 1.0, epsilon = 1e-9), "a = {} vs {a}", r.amplitude);
    approx::assert_abs_diff_eq!(r.period / (2.0 * half), 1.0, epsilon = 1e-9);
    approx::assert_abs_diff_eq!(
        r.estimate.gain,
        4.0 / (std::f64::consts::PI * (a * a - eps * eps).sqrt()),
        epsilon = 1e-8
    );
}

/// 1/(s+1)^3 without delay: K_u = 8, w_u = sqrt 3. The relay oscillation is checked against
/// the exact relay-orbit conditions of lure-sim (matrix exponentials): same period to 1e-9.
#[test]
fn autotune_third_order_matches_exact_relay_orbit() {
    let g = Tf::new(&[1.0], &[1.0, 3.0, 3.0, 1.0]).unwrap();
    let ex = exact_ultimate(&g).unwrap().unwrap();
    assert!((ex.gain - 8.0).abs() < 1e-9 && (ex.frequency - 3f64.sqrt()).abs() < 1e-9);
    let r = autotune(&g, &RelayTest { amplitude: 1.0, hysteresis: 0.0, t_end: None }).unwrap();
    let relay = Element::relay(1.0, 0.0, 0.0).unwrap();
    let orbit = lure_orbit::relay_orbit(&g, &relay, 0.5 * r.period, 1.0).unwrap().unwrap();
    assert!(approx::abs_diff_eq!(r.period / orbit.period, 1.0, epsilon = 1e-9), "{} vs {}", r.period, orbit.period);
    // The amplitude independently: y(t) = C(Phi(t) x0 + Gamma(t) M) over the exact orbit's
    // half-period from its state x0 at the switch (block matrix exponential), maximised on a
    // fine grid and refined by golden section.
    let ss = g.to_state_space().unwrap();
    let n = ss.order();
    let y_at = |t: f64| {
        let mut m = nalgebra::DMatrix::<f64>::zeros(n + 1, n + 1);
        m.view_mut((0, 0), (n, n)).copy_from(&(&ss.a * t));
        m.view_mut((0, n), (n, 1)).copy_from(&(&ss.b * t));
        let e = m.exp();
        let x = e.view((0, 0), (n, n)) * nalgebra::DVector::from_vec(orbit.state.clone())
            + e.view((0, n), (n, 1)).column(0);
        (ss.c.clone() * x)[0]
    };
    let half = 0.5 * orbit.period;
    let k = (0..=2000)
        .max_by(|a, b| y_at(half * *a as f64 / 2000.0).abs().total_cmp(&y_at(half * *b as f64 / 2000.0).abs()))
        .unwrap();
    let (mut lo, mut hi) = (half * (k.max(1) - 1) as f64 / 2000.0, half * (k + 1).min(2000) as f64 / 2000.0);
    for _ in 0..80 {
        let (c, d) = (hi - 0.618_033_988_75 * (hi - lo), lo + 0.618_033_988_75 * (hi - lo));
        if y_at(c).abs() > y_at(d).abs() {
            hi = d;
        } else {
            lo = c;
        }
    }
    let a = y_at(0.5 * (lo + hi)).abs();
    assert!(approx::abs_diff_eq!(r.amplitude / a, 1.0, epsilon = 1e-8), "{} vs {a}", r.amplitude);
    // So the estimate K_u = 4/(pi a) and its error against K_u = 8 follow: -2.4 % (T_u +1.4 %),
    // the harmonics being well filtered by the third-order lag, unlike the dead-time plant.
    let ku_hat = 4.0 / (std::f64::consts::PI * a);
    approx::assert_abs_diff_eq!(r.gain_error.unwrap(), (ku_hat / 8.0 - 1.0), epsilon = 1e-7);
    approx::assert_abs_diff_eq!(r.period_error.unwrap(), (orbit.period / ex.period - 1.0), epsilon = 1e-8);
    assert!((r.gain_error.unwrap() + 0.024).abs() < 1e-3);
}

#[test]
fn autotune_bad_input_is_typed() {
    let g = Tf::new(&[1.0], &[1.0, 1.0]).unwrap();
    assert!(matches!(
        autotune(&g, &RelayTest { amplitude: 0.0, hysteresis: 0.0, t_end: None }),
        Err(DesignError::InvalidParameter { field: "relay.amplitude", .. })
    ));
    assert!(matches!(
        autotune(&g, &RelayTest { amplitude: 1.0, hysteresis: -0.1, t_end: None }),
        Err(DesignError::InvalidParameter { field: "relay.hysteresis", .. })
    ));
    // Relative degree 1, no delay, no hysteresis: the relay would slide, not oscillate.
    assert!(matches!(
        autotune(&g, &RelayTest { amplitude: 1.0, hysteresis: 0.0, t_end: None }),
        Err(DesignError::NoOscillation(_))
    ));
}

/// Example 3 (unit saturation, 12/(s(s+1)(s+2)), critical gain 0.5) hunts; the gain 0.25
/// gives a margin of 2 and the hunting stops in simulation; a lag with unit DC gain does too.
#[test]
fn compensate_example3_gain_and_lag_stop_the_hunting() {
    let g = Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    let e = Element::saturation(1.0, 1.0).unwrap();
    let c = compensate(&g, &e, 2.0).unwrap();
    let before = c.before_verification.unwrap();
    assert!(!before.hunting_stops && (before.final_amplitude - 2.5265).abs() < 2e-3, "{before:?}");
    let gain = c.gain.unwrap();
    let Compensator::Gain(k) = gain.compensator else { panic!("not a gain") };
    approx::assert_abs_diff_eq!(k, 0.25, epsilon = 1e-12);
    approx::assert_abs_diff_eq!(gain.critical_gain.unwrap(), 2.0, epsilon = 1e-9);
    assert!(gain.verification.unwrap().hunting_stops);
    let lag = c.lag.unwrap();
    assert!(lag.meets_margin && lag.remaining_cycles == 0);
    assert!(lag.verification.unwrap().hunting_stops, "{lag:?}");
    if let Compensator::Lag { wz, wp } = lag.compensator {
        assert!(wp < wz);
    } else {
        panic!("not a lag");
    }
}

/// An ideal relay's locus covers the whole negative real axis: no gain helps (critical gain 0)
/// and no proper lag or lead removes the intersection for a plant of relative degree 3.
#[test]
fn compensate_relay_loop_reports_that_no_gain_helps() {
    let g = Tf::new(&[1.0], &[1.0, 3.0, 3.0, 1.0]).unwrap();
    let e = Element::relay(1.0, 0.0, 0.0).unwrap();
    let c = compensate(&g, &e, 2.0).unwrap();
    assert!(c.gain.is_none() && c.lag.is_none() && c.lead.is_none());
    assert!(c.notes.iter().any(|n| n.contains("critical gain is 0")));
    assert!(matches!(compensate(&g, &e, 0.5), Err(DesignError::InvalidParameter { field: "margin", .. })));
    let stable = Tf::new(&[0.1], &[1.0, 1.0]).unwrap();
    let sat = Element::saturation(1.0, 1.0).unwrap();
    assert!(matches!(compensate(&stable, &sat, 2.0), Err(DesignError::NoOscillation(_))));
}

/// Bang-bang control of x'' = u, |u| <= U: the event-exact flight of the feedback law arrives
/// at the origin at the closed-form minimum time, with the switch where the formula puts it.
#[test]
fn time_optimal_flight_matches_closed_form() {
    let p = time_optimal(1.0, 0.0, 1.0).unwrap();
    assert_eq!((p.first, p.switch_time, p.final_time), (-1.0, 1.0, 2.0));
    for &(x0, v0, u) in &[(1.0, 0.0, 1.0), (-2.0, 1.5, 0.5), (0.3, -2.0, 2.0), (-0.5, -0.5, 1.0), (0.0, 1.0, 1.0)] {
        let p = time_optimal(x0, v0, u).unwrap();
        let f = simulate_time_optimal(x0, v0, u).unwrap();
        assert!(
            approx::abs_diff_eq!(f.arrival_time, p.final_time, epsilon = 1e-9),
            "{x0},{v0}: {} vs {}",
            f.arrival_time,
            p.final_time
        );
        assert!(f.miss < 1e-9, "miss {}", f.miss);
        if let Some(ts) = f.switch_time {
            approx::assert_abs_diff_eq!(ts, p.switch_time, epsilon = 1e-9);
            assert!(switching_function(p.switch_point.0, p.switch_point.1, u).abs() < 1e-12);
        }
    }
    // Starting on the curve: one arc, no switch.
    let f = simulate_time_optimal(-0.5, 1.0, 1.0).unwrap();
    assert!(f.switch_time.is_none() && (f.arrival_time - 1.0).abs() < 1e-9);
    assert!(matches!(time_optimal(1.0, 0.0, 0.0), Err(DesignError::InvalidParameter { field: "umax", .. })));
}

/// Feedback linearisation of the pendulum: with the exact model the closed loop is linear
/// (only the origin is an equilibrium, the saddles at +-pi are gone, eigenvalues -1 and -4 for
/// wn = 2, zeta = 1.25), and a trajectory equals the linear closed form.
#[test]
fn feedback_linearised_pendulum_is_linear() {
    use lure_phaseplane::{equilibria, trajectory, Kind, TrajectoryOptions, Window};
    let p = Pendulum { a: 9.81, c: 0.1, b: 2.0 };
    let fl = FeedbackLinearisation::new(p, 2.0, 1.25).unwrap();
    let sys = fl.closed_loop(&p).unwrap();
    let w = Window::new([-7.0, 7.0], [-7.0, 7.0]).unwrap();
    let eq = equilibria(&sys, &w).unwrap();
    assert_eq!(eq.points.len(), 1);
    assert_eq!(eq.points[0].kind, Kind::StableNode);
    let mut ev: Vec<f64> = eq.points[0].eigenvalues.iter().map(|z| z.re).collect();
    ev.sort_by(f64::total_cmp);
    assert!((ev[0] + 4.0).abs() < 1e-9 && (ev[1] + 1.0).abs() < 1e-9);
    // theta(0) = 2.5 rad (beyond pi/2), theta'(0) = 0: theta = (4 e^{-t} - e^{-4t}) 2.5/3.
    let o = TrajectoryOptions { duration: 5.0, stop_at_window: false, ..Default::default() };
    let tr = trajectory(&sys, &w, 0.0, [2.5, 0.0], &o).unwrap();
    for (t, x) in tr.t.iter().zip(&tr.x) {
        let exact = 2.5 / 3.0 * (4.0 * (-t).exp() - (-4.0 * t).exp());
        assert!(approx::abs_diff_eq!(x[0], exact, epsilon = 1e-6), "t = {t}: {} vs {exact}", x[0]);
    }
    // The uncontrolled pendulum has saddles at +-pi.
    let open = lure_phaseplane::ExprSystem::parse("x2", "-9.81*sin(x1) - 0.1*x2").unwrap();
    let eq = equilibria(&open, &w).unwrap();
    assert!(eq.points.iter().filter(|e| e.kind == Kind::Saddle).count() >= 2);
    assert!((fl.control(0.0, 0.0)).abs() < 1e-15);
}

/// With dead time (4 e^{-s}/(s+1), unit saturation) the candidates are verified by the
/// method-of-steps simulation: the loop hunts at the exact orbit's amplitude 2.2427 without
/// compensation, and the gain k = 0.5655/2 stops it.
#[test]
fn compensate_with_dead_time_is_verified_by_simulation() {
    let g = Tf::new(&[4.0], &[1.0, 1.0]).unwrap().with_delay(1.0).unwrap();
    let e = Element::saturation(1.0, 1.0).unwrap();
    let c = compensate(&g, &e, 2.0).unwrap();
    let before = c.before_verification.unwrap();
    // 2.242653: the orbit lure-sim's test checks against an independent RK4 to 1e-5.
    assert!(!before.hunting_stops && (before.final_amplitude - 2.242653).abs() < 1e-4, "{before:?}");
    let gain = c.gain.unwrap();
    let Compensator::Gain(k) = gain.compensator else { panic!("not a gain") };
    approx::assert_abs_diff_eq!(k, c.before.critical_gain.unwrap() / 2.0, epsilon = 1e-12);
    assert!(gain.verification.unwrap().hunting_stops);
    assert!(c.notes.iter().all(|n| !n.contains("cannot be simulated")));
}

/// PI on a first-order process with dead time, e^{-s}/(s+1) (the textbook windup case). Without
/// saturation the step response equals an independent fixed-step RK4 of the delayed loop to
/// 1e-6. With kp = 1, Ti = 1.2 and the actuator limited to [0, 1.3] the unprotected integral
/// winds up: 21.5 % overshoot, against 2.4 % with clamping and 9.2 % with back-calculation.
#[test]
fn antiwindup_with_dead_time() {
    let g = Tf::new(&[1.0], &[1.0, 1.0]).unwrap().with_delay(1.0).unwrap();
    let pid = Pid { kp: 0.6, ti: 1.4, td: 0.0, n: 10.0 };
    let lin = Experiment::new(&g, pid, (-1e6, 1e6), 1.0, 30.0).unwrap().run(AntiWindup::None).unwrap();
    // RK4 on (x, I): x' = -x + u(t - 1), I' = kp/ti (1 - x), u = kp (1 - x) + I, u = 0 for t < 0.
    let h = 1e-3;
    let steps = 30_000;
    let lag = 1000;
    let (mut x, mut i) = (vec![0.0; steps + 1], vec![0.0; steps + 1]);
    // `left`: the limit from the left (the input jumps from 0 to kp at t = L, which a step may
    // end on).
    let u_at = |x: &[f64], i: &[f64], k: f64, left: bool| -> f64 {
        let j = k - lag as f64;
        if j < 0.0 || (j == 0.0 && left) {
            return 0.0;
        }
        let (a, f) = (j.floor() as usize, j - j.floor());
        let ua = 0.6 * (1.0 - x[a]) + i[a];
        let ub = 0.6 * (1.0 - x[(a + 1).min(steps)]) + i[(a + 1).min(steps)];
        ua + f * (ub - ua)
    };
    for k in 0..steps {
        let kf = k as f64;
        let rhs = |xx: f64, kk: f64, left: bool, xs: &[f64], is: &[f64]| {
            (-xx + u_at(xs, is, kk, left), 0.6 / 1.4 * (1.0 - xx))
        };
        let (a1, b1) = rhs(x[k], kf, false, &x, &i);
        let (a2, b2) = rhs(x[k] + 0.5 * h * a1, kf + 0.5, false, &x, &i);
        let (a3, b3) = rhs(x[k] + 0.5 * h * a2, kf + 0.5, false, &x, &i);
        let (a4, b4) = rhs(x[k] + h * a3, kf + 1.0, true, &x, &i);
        x[k + 1] = x[k] + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
        i[k + 1] = i[k] + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
    }
    for (t, y) in lin.t.iter().zip(&lin.y) {
        let k = (t / h).round() as usize;
        assert!(approx::abs_diff_eq!(*y, x[k], epsilon = 1e-6), "t = {t}: {y} vs {}", x[k]);
    }
    let tight = Pid { kp: 1.0, ti: 1.2, td: 0.0, n: 10.0 };
    let ex = Experiment::new(&g, tight, (0.0, 1.3), 1.0, 40.0).unwrap();
    let r = ex.compare(None).unwrap();
    let (none, clamp, back) = (&r[0].metrics, &r[1].metrics, &r[2].metrics);
    assert!(none.overshoot_percent > 20.0, "{none:?}");
    assert!(clamp.overshoot_percent < 3.0 && back.overshoot_percent < 10.0, "{clamp:?} {back:?}");
    assert!(clamp.settling_time.unwrap() < none.settling_time.unwrap());
    assert!(none.max_integral > clamp.max_integral);
}

/// Margins of the tuned loops on e^{-s}/(s+1), checked by brute force on a dense grid (the
/// phase of e^{-jw}/(1 + jw) is -w - atan w, exactly, so no unwrapping is needed there):
/// Ziegler-Nichols PID from the exact ultimate point, and P control at 0.5 Ku, whose gain margin
/// is 2 by construction.
#[test]
fn tuning_margins_against_brute_force() {
    use lure_design::autotune::{margins, Tuning};
    let g = Tf::new(&[1.0], &[1.0, 1.0]).unwrap().with_delay(1.0).unwrap();
    let u = exact_ultimate(&g).unwrap().unwrap();
    let p = Tuning { rule: "P", kp: 0.5 * u.gain, ti: None, td: None };
    let m = margins(&g, &p).unwrap();
    assert!(approx::abs_diff_eq!(m.gain_margin.unwrap(), 2.0, epsilon = 1e-9), "{m:?}");
    approx::assert_abs_diff_eq!(m.phase_crossover.unwrap(), u.frequency, epsilon = 1e-9);
    let zn = Tuning { rule: "ZN PID", kp: 0.6 * u.gain, ti: Some(0.5 * u.period), td: Some(0.125 * u.period) };
    let m = margins(&g, &zn).unwrap();
    // Brute force: phase = atan(w Td - 1/(w Ti)) - w - atan w; |L| = kp sqrt(1 + (w Td - 1/(w Ti))^2)/sqrt(1 + w^2).
    let (ti, td, kp) = (0.5 * u.period, 0.125 * u.period, 0.6 * u.gain);
    let mag = |w: f64| kp * (1.0 + (w * td - 1.0 / (w * ti)).powi(2)).sqrt() / (1.0 + w * w).sqrt();
    let ph = |w: f64| (w * td - 1.0 / (w * ti)).atan() - w - w.atan();
    let (mut wc, mut w180) = (None, None);
    let mut w = 1e-3;
    while w < 100.0 {
        let w2 = w * 1.000_01;
        if wc.is_none() && (mag(w) - 1.0) * (mag(w2) - 1.0) <= 0.0 {
            wc = Some(w);
        }
        if w180.is_none() && (ph(w) + std::f64::consts::PI) * (ph(w2) + std::f64::consts::PI) <= 0.0 {
            w180 = Some(w);
        }
        w = w2;
    }
    let (wc, w180) = (wc.unwrap(), w180.unwrap());
    approx::assert_abs_diff_eq!(m.crossover.unwrap() / wc, 1.0, epsilon = 2e-5);
    assert!(approx::abs_diff_eq!(m.phase_margin.unwrap(), (180.0 + ph(wc).to_degrees()), epsilon = 1e-3), "{m:?}");
    assert!(approx::abs_diff_eq!(m.gain_margin.unwrap(), 1.0 / mag(w180), epsilon = 1e-4), "{m:?}");
}
