//! The design examples (examples/design-*.toml) rescaled in time and amplitude.
//!
//! Rescaling time by $a$ ($G(s) \to G(as)$, every time constant and time parameter times $a$)
//! and amplitudes by $b$ (every signal level: initial states, steps, actuator limits, relay
//! levels, breakpoints) maps a solution $x(t)$ to $b\,x(t/a)$. Theory then says how each answer
//! transforms: frequencies $\times 1/a$, times $\times a$, amplitudes $\times b$ (a rate such as
//! $s = \dot x + \lambda x$ by $b/a$, an acceleration by $b/a^2$), gains, percentages and
//! verdicts unchanged. Each answer of every scaled run is checked against the theory-transformed
//! value of an independent computation of the unscaled example (closed forms, or mpmath/SciPy
//! as each test names), to a tolerance that the unscaled answer itself meets, and against the
//! unscaled run to a tight relative tolerance.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_design::antiwindup::{AntiWindup, Experiment, Pid};
use lure_design::autotune::{autotune, RelayTest};
use lure_design::compensate::{compensate, Compensator};
use lure_design::sliding::{SlidingMode, SlidingOptions, Surface};
use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_sim::switched::Actuator;
use lure_sim::Tail;

const TIME_SCALES: [f64; 3] = [1e-3, 1.0, 1e3];
const AMPLITUDE_SCALES: [f64; 5] = [1e-9, 1e-4, 1.0, 1e4, 1e12];

fn example(name: &str) -> toml::Table {
    let path = format!("{}/../../examples/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap().parse().unwrap()
}

fn f(t: &toml::Table, section: &str, key: &str) -> f64 {
    let v = &t[section][key];
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64)).unwrap_or_else(|| panic!("{section}.{key}"))
}

fn list(t: &toml::Table, section: &str, key: &str) -> Vec<f64> {
    t[section][key].as_array().unwrap().iter().map(|v| v.as_float().unwrap()).collect()
}

/// $g\,G(as)$ with $G$ the file's plant (descending coefficients), dead time times $a$.
fn plant(doc: &toml::Table, a: f64, g: f64) -> Tf {
    let scale = |c: Vec<f64>| -> Vec<f64> {
        let d = c.len() - 1;
        c.iter().enumerate().map(|(i, v)| v * a.powi((d - i) as i32)).collect()
    };
    let num: Vec<f64> = scale(list(doc, "plant", "num")).iter().map(|v| v * g).collect();
    let tf = Tf::new(&num, &scale(list(doc, "plant", "den"))).unwrap();
    match doc["plant"].get("delay") {
        Some(d) => tf.with_delay(a * d.as_float().unwrap()).unwrap(),
        None => tf,
    }
}

/// |x / want - 1| <= tol.
fn close(x: f64, want: f64, tol: f64, what: &str) {
    assert!(
        approx::abs_diff_eq!(x / want, 1.0, epsilon = tol),
        "{what}: {x} vs {want} (relative {:e})",
        x / want - 1.0
    );
}

/// examples/design-sliding.toml: x'' = u, s = x' + x, M = 1, from (1, 0). Closed forms: the
/// parabola x = 1 - t^2/2 meets s = 0 at t = x = sqrt 3 - 1 (x' = 1 - sqrt 3), where sliding
/// begins; -s' sgn s = 1 + t >= 1 on the way (eta = 1); on the surface u_eq = -x' = x, largest at
/// the start (margin 2 - sqrt 3); then x = (sqrt 3 - 1) e^{-(t - ts)}.
/// Scaled: plant (b/a^2)/s^2, lambda = 1/a, x0 = (b, 0), t_end = 10 a.
#[test]
fn sliding_example_transforms() {
    let doc = example("design-sliding.toml");
    let (lambda, m, t_end) =
        (f(&doc, "sliding", "lambda"), f(&doc, "sliding", "amplitude"), f(&doc, "sliding", "t_end"));
    let x0 = list(&doc, "sliding", "x0");
    assert_eq!((lambda, m, t_end, x0.as_slice()), (1.0, 1.0, 10.0, &[1.0, 0.0][..]));
    let r3 = 3f64.sqrt() - 1.0;
    for a in TIME_SCALES {
        for b in AMPLITUDE_SCALES {
            let sm = SlidingMode::new(
                &plant(&doc, a, b),
                Surface::rate(2, lambda / a).unwrap(),
                m,
                None,
                Actuator::default(),
            )
            .unwrap();
            let o = SlidingOptions { x0: vec![b, 0.0], t_end: t_end * a, dt: None, disturbance: None };
            let r = sm.simulate(&o).unwrap();
            let at = format!("a = {a}, b = {b}");
            close(r.s0, b / a, 1e-15, &format!("s0, {at}"));
            close(r.time_constants[0], a, 1e-12, &format!("time constant, {at}"));
            close(r.reaching_time.unwrap(), a * r3, 1e-9, &format!("reaching time, {at}"));
            let p = r.reaching_point.as_ref().unwrap();
            close(p[0], b * r3, 1e-9, &format!("reaching x, {at}"));
            close(p[1], -b / a * r3, 1e-9, &format!("reaching x', {at}"));
            close(r.sliding_start.unwrap(), a * r3, 1e-9, &format!("sliding start, {at}"));
            close(r.eta.unwrap(), b / (a * a), 1e-9, &format!("eta, {at}"));
            close(r.equivalent_control_margin.unwrap(), 2.0 - 3f64.sqrt(), 1e-9, &format!("margin, {at}"));
            close(r.final_abs_y, b * r3 * (-(10.0 - r3)).exp(), 1e-6, &format!("final |y|, {at}"));
            assert!(r.sliding_deviation.unwrap() < 1e-9, "{at}: deviation {:?}", r.sliding_deviation);
            close(r.deviation_scale.unwrap(), b, 1e-12, &format!("deviation scale, {at}"));
            assert_eq!(r.trace.switch_times.len(), 1, "{at}");
            assert!(r.chattering.is_none() && r.ends_sliding, "{at}");
        }
    }
}

/// The position form s = x + 0.5 x' from (1, 0) (Problem 10's convention) is the time-optimal
/// bang-bang manoeuvre (closed form): u = -1 until s = 0 at t = 1, x = (0.5, -1), where
/// u_eq = -2x' = 2 exceeds M and the relay switches; u = +1 brings the state to rest at the
/// origin at t = 2, where it slides (u_eq = 0). The deviation from the surface dynamics of a
/// motion at rest is measured against the run's own scale, so it stays at the integrator's
/// accuracy at every scale (it was 1150 "relative" before, divided by the vanishing state).
#[test]
fn sliding_at_rest_has_no_deviation_at_any_scale() {
    let doc = example("design-sliding.toml");
    for a in TIME_SCALES {
        for b in AMPLITUDE_SCALES {
            let s = Surface::position(2, 0.5 * a).unwrap();
            let sm = SlidingMode::new(&plant(&doc, a, b), s, 1.0, None, Actuator::default()).unwrap();
            let r = sm
                .simulate(&SlidingOptions { x0: vec![b, 0.0], t_end: 10.0 * a, dt: None, disturbance: None })
                .unwrap();
            let at = format!("a = {a}, b = {b}");
            close(r.reaching_time.unwrap(), a, 1e-9, &format!("reaching time, {at}"));
            let p = r.reaching_point.as_ref().unwrap();
            close(p[0], 0.5 * b, 1e-9, &format!("reaching x, {at}"));
            close(p[1], -b / a, 1e-9, &format!("reaching x', {at}"));
            close(r.sliding_start.unwrap(), 2.0 * a, 1e-9, &format!("sliding start, {at}"));
            assert_eq!(r.trace.switch_times.len(), 2, "{at}");
            close(r.deviation_scale.unwrap(), b, 1e-12, &format!("deviation scale, {at}"));
            assert!(r.sliding_deviation.unwrap() < 1e-9, "{at}: {:?}", r.sliding_deviation);
            assert!(r.sliding_deviation_abs.unwrap() < 1e-9 * b, "{at}: {:?}", r.sliding_deviation_abs);
            assert!(r.final_abs_y < 1e-9 * b, "{at}: {}", r.final_abs_y);
        }
    }
}

/// examples/design-sliding-chattering.toml: an actuator delay tau = 0.01. Computed exactly
/// (mpmath, 50 digits: x is a parabola between applied switches, so every zero of s = x' + x is
/// a root of a quadratic; each commanded switch reaches the plant tau later): 348 switches to
/// t = 8; over [6, 8] s has half peak-to-peak 0.010066068025400947 (its extrema are at the
/// applied switches, which are samples) and y, on lure's samples (every T/4000 and every switch),
/// 0.0015919087383674385; the mid-range up-crossings of s give 156.29224390218515 rad/s;
/// |y(8)| = 5.1126394280717615e-4. The describing function of the relay around
/// (p + 1)/p^2 e^{-tau p}: atan w = w tau, w = 156.44042039811544, amplitude
/// (4M/pi)|G(jw)| = 0.0081389806658282358.
/// Scaled: plant (b/a^2)/s^2, lambda = 1/a, tau a, x0 = (b, 0), t_end = 8 a; s scales by b/a.
#[test]
fn chattering_example_transforms() {
    let doc = example("design-sliding-chattering.toml");
    let (tau, t_end) = (f(&doc, "sliding", "actuator_delay"), f(&doc, "sliding", "t_end"));
    assert_eq!((tau, t_end), (0.01, 8.0));
    for a in TIME_SCALES {
        for b in AMPLITUDE_SCALES {
            let act = Actuator { delay: tau * a, ..Actuator::default() };
            let sm = SlidingMode::new(&plant(&doc, a, b), Surface::rate(2, 1.0 / a).unwrap(), 1.0, None, act).unwrap();
            let r = sm
                .simulate(&SlidingOptions { x0: vec![b, 0.0], t_end: t_end * a, dt: None, disturbance: None })
                .unwrap();
            let at = format!("a = {a}, b = {b}");
            assert_eq!(r.trace.switch_times.len(), 348, "{at}");
            close(r.reaching_time.unwrap(), a * (3f64.sqrt() - 1.0), 1e-9, &format!("reaching, {at}"));
            let c = r.chattering.unwrap_or_else(|| panic!("{at}: {:?}", r.last_quarter));
            close(c.amplitude_s, b / a * 0.010066068025400947, 1e-8, &format!("amplitude of s, {at}"));
            close(c.amplitude_y, b * 0.0015919087383674385, 1e-8, &format!("amplitude of y, {at}"));
            close(c.frequency, 156.29224390218515 / a, 1e-8, &format!("frequency, {at}"));
            let (pa, pw) = c.predicted.unwrap_or_else(|| panic!("{at}: no prediction"));
            close(pa, b / a * 0.008_138_980_665_828_235, 1e-9, &format!("predicted amplitude, {at}"));
            close(pw, 156.44042039811544 / a, 1e-9, &format!("predicted frequency, {at}"));
            close(r.final_abs_y, b * 5.112_639_428_071_762e-4, 1e-8, &format!("final |y|, {at}"));
        }
    }
}

/// examples/design-sliding-boundary-layer.toml: x'' = u + 0.5 sin 3t, u = -2 sat(s/0.05). Exact
/// (mpmath, 40 digits): the reaching phase in closed form, s = phi at t = 0.44932445691151473,
/// x = (0.81881285807245142, -0.76881285807245142); -s' sgn s = 2 - 0.5 sin 3t - x' increases from
/// 2 (eta = 2); inside the layer the loop is linear, solved by its matrix exponential plus the
/// sinusoidal particular solution: |s| <= 0.0399 after entering (it stays inside),
/// |y(20)| = 0.0034125537739160414, and s on the samples of [15, 20] has half peak-to-peak
/// 0.012757301707668444. The layer bound phi ||h||_1 = phi/lambda.
/// Scaled: plant (b/a^2)/s^2, lambda = 1/a, phi b/a, d(t/a), x0 = (b, 0), t_end = 20 a.
#[test]
fn boundary_layer_example_transforms() {
    let doc = example("design-sliding-boundary-layer.toml");
    let (m, phi, t_end) =
        (f(&doc, "sliding", "amplitude"), f(&doc, "sliding", "boundary_layer"), f(&doc, "sliding", "t_end"));
    assert_eq!((m, phi, t_end, doc["sliding"]["disturbance"].as_str()), (2.0, 0.05, 20.0, Some("0.5*sin(3*t)")));
    for a in TIME_SCALES {
        for b in AMPLITUDE_SCALES {
            let sm = SlidingMode::new(
                &plant(&doc, a, b),
                Surface::rate(2, 1.0 / a).unwrap(),
                m,
                Some(phi * b / a),
                Actuator::default(),
            )
            .unwrap();
            let d = move |t: f64| 0.5 * (3.0 * t / a).sin();
            let o = SlidingOptions { x0: vec![b, 0.0], t_end: t_end * a, dt: None, disturbance: Some(&d) };
            let r = sm.simulate(&o).unwrap();
            let at = format!("a = {a}, b = {b}");
            close(r.reaching_time.unwrap(), a * 0.44932445691151473, 1e-9, &format!("reaching, {at}"));
            let p = r.reaching_point.as_ref().unwrap();
            close(p[0], b * 0.818_812_858_072_451_4, 1e-9, &format!("reaching x, {at}"));
            close(p[1], -b / a * 0.768_812_858_072_451_4, 1e-9, &format!("reaching x', {at}"));
            close(r.eta.unwrap(), 2.0 * b / (a * a), 1e-12, &format!("eta, {at}"));
            close(r.max_s_after_reaching.unwrap(), phi * b / a, 1e-9, &format!("max |s|, {at}"));
            close(r.layer_output_bound.unwrap(), phi * b, 1e-12, &format!("layer bound, {at}"));
            close(r.final_abs_y, b * 0.0034125537739160414, 1e-8, &format!("final |y|, {at}"));
            assert_eq!(r.stays_in_stable_layer, Some(true), "{at}");
            assert!(r.chattering.is_none() && r.trace.switch_times.is_empty(), "{at}");
            let amp = match r.last_quarter {
                Tail::Short { amplitude } => amplitude,
                Tail::Oscillating { oscillation, .. } => oscillation.amplitude,
                other => panic!("{at}: {other:?}"),
            };
            close(amp, b / a * 0.012757301707668444, 1e-8, &format!("tail of s, {at}"));
        }
    }
}

/// examples/design-autotune.toml: relay feedback on e^{-s}/(s+1). Closed forms: the relay
/// oscillation has amplitude a = 1 - e^{-1} = 0.63212055882855768 and period
/// 2(1 + ln(2 - e^{-1})) = 2.9797602512895; the estimate Ku = 4/(pi a) = 2.0142353020359331; the
/// exact ultimate point w + atan w = pi, w_u = 2.0287578381104342, K_u = sqrt(1 + w_u^2) =
/// 2.2618263341146514, where the describing function of the relay predicts the cycle
/// A = 4h|G(jw_u)|/pi = 4h/(pi K_u). The margins of the five tunings on the true plant (mpmath: first |L| = 1
/// and first unwrapped phase -180 deg on a logarithmic scan, refined by root finding):
/// PM 166.335904213, 84.2141286202, 65.0582194085, 114.714239422, 125.266236768 deg,
/// GM 2.24584122007, 2.26884119927, 1.86738883861, 3.49113441705, 2.01205769223.
/// Scaled: e^{-as}/(as + 1), relay output and hysteresis times b.
#[test]
fn autotune_example_transforms() {
    let doc = example("design-autotune.toml");
    let h = f(&doc, "relay", "amplitude");
    assert_eq!((h, f(&doc, "relay", "hysteresis")), (1.0, 0.0));
    let (amp, period) = (0.632_120_558_828_557_7, 2.9797602512895);
    let (ku_est, wu, ku) = (2.014_235_302_035_933, 2.028_757_838_110_434, 2.2618263341146514);
    let pm = [166.335904213, 84.2141286202, 65.0582194085, 114.714239422, 125.266236768];
    let gm = [2.24584122007, 2.26884119927, 1.86738883861, 3.49113441705, 2.01205769223];
    // (kp / Ku, ti / Tu, td / Tu) of Ziegler-Nichols P, PI, PID and Tyreus-Luyben PI, PID.
    let rules = [
        (0.5, None, None),
        (0.45, Some(1.0 / 1.2), None),
        (0.6, Some(0.5), Some(0.125)),
        (1.0 / 3.2, Some(2.2), None),
        (1.0 / 2.2, Some(2.2), Some(1.0 / 6.3)),
    ];
    for a in TIME_SCALES {
        for b in AMPLITUDE_SCALES {
            let r =
                autotune(&plant(&doc, a, 1.0), &RelayTest { amplitude: h * b, hysteresis: 0.0, t_end: None }).unwrap();
            let at = format!("a = {a}, b = {b}");
            close(r.amplitude, b * amp, 1e-9, &format!("amplitude, {at}"));
            close(r.period, a * period, 1e-9, &format!("period, {at}"));
            close(r.estimate.gain, ku_est, 1e-9, &format!("estimate, {at}"));
            let ex = r.exact.unwrap();
            close(ex.gain, ku, 1e-10, &format!("exact Ku, {at}"));
            close(ex.frequency, wu / a, 1e-10, &format!("exact wu, {at}"));
            let (pa, pw) = r.predicted.unwrap();
            close(pa, b * 4.0 / std::f64::consts::PI / ku, 1e-9, &format!("predicted amplitude, {at}"));
            close(pw, wu / a, 1e-9, &format!("predicted frequency, {at}"));
            for (k, (t, (kf, ti, td))) in r.tunings.iter().zip(rules).enumerate() {
                close(t.kp, kf * ku_est, 1e-9, &format!("{} kp, {at}", t.rule));
                if let Some(ti) = ti {
                    close(t.ti.unwrap(), ti * a * period, 1e-9, &format!("{} ti, {at}", t.rule));
                }
                if let Some(td) = td {
                    close(t.td.unwrap(), td * a * period, 1e-9, &format!("{} td, {at}", t.rule));
                }
                close(r.margins[k].phase_margin.unwrap(), pm[k], 1e-8, &format!("{} PM, {at}", t.rule));
                close(r.margins[k].gain_margin.unwrap(), gm[k], 1e-8, &format!("{} GM, {at}", t.rule));
            }
        }
    }
}

/// Relay autotuning of 1/(s+1)^3 against Routh: s^3 + 3s^2 + 3s + 1 + K has the imaginary pair
/// s = +-j sqrt 3 at K_u = 8. The relay oscillation itself (mpmath, matrix exponentials, Newton
/// on x(T/2) = -x(0)): period 3.6797506708647977, amplitude 0.16306148343007108, so the
/// describing-function estimate 4h/(pi a) = 7.8083402527194074 is 2.4 % low.
#[test]
fn autotune_third_order_against_routh_at_every_scale() {
    for a in TIME_SCALES {
        for b in AMPLITUDE_SCALES {
            let g = Tf::new(&[1.0], &[a * a * a, 3.0 * a * a, 3.0 * a, 1.0]).unwrap();
            let r = autotune(&g, &RelayTest { amplitude: b, hysteresis: 0.0, t_end: None }).unwrap();
            let at = format!("a = {a}, b = {b}");
            let ex = r.exact.unwrap();
            close(ex.gain, 8.0, 1e-10, &format!("Routh Ku, {at}"));
            close(ex.frequency, 3f64.sqrt() / a, 1e-10, &format!("Routh wu, {at}"));
            close(r.amplitude, b * 0.16306148343007108, 1e-8, &format!("amplitude, {at}"));
            close(r.period, a * 3.679_750_670_864_798, 1e-9, &format!("period, {at}"));
            close(r.estimate.gain, 7.8083402527194074, 1e-8, &format!("estimate, {at}"));
        }
    }
}

/// examples/design-antiwindup.toml: PI (kp = 2, ti = 2) on 1/s through [-0.3, 0.3], unit step,
/// 40 s. Exact (mpmath, 30 digits: the loop is piecewise affine in (y, I), each piece solved by
/// its matrix exponential, mode changes located by bisection to 1e-25), with the figures taken
/// on the samples k T/2000 as lure takes them: overshoot 53.6870702748765, 2.02998433678448,
/// 0.141219224297898 %; peak at 5.34, 4.84, 6.56; rise (90 %) at 3.0, 3.04, 3.18; settling (2 %)
/// at 10.44, 5.02, 4.22; IAE 3.33335006302234, 1.73954171398975, 1.73945762517646; saturated
/// fraction 0.1235, 0.0705, 0.0645; largest |I| 1.66666, 0.0551806953473773, 0.338805788087798
/// (none, clamping, back-calculation with Tt = ti/2). Without protection y = 0.3 t while
/// saturated, which is exactly 0.9 at the sample t = 3: the rise time is 3.0 or, by a rounding
/// of that sample, 3.02.
/// Scaled: plant 1/(as), ti a, t_end a; limits and step times b: times x a, IAE x ab, |I| x b.
#[test]
fn antiwindup_example_transforms() {
    let doc = example("design-antiwindup.toml");
    let (kp, ti) = (f(&doc, "controller", "kp"), f(&doc, "controller", "ti"));
    let (umin, umax) = (f(&doc, "actuator", "min"), f(&doc, "actuator", "max"));
    let (step, t_end) = (f(&doc, "antiwindup", "step"), f(&doc, "antiwindup", "t_end"));
    assert_eq!((kp, ti, umin, umax, step, t_end), (2.0, 2.0, -0.3, 0.3, 1.0, 40.0));
    let want = [
        (53.6870702748765, 5.34, 3.0, 10.44, 3.33335006302234, 0.1235, 1.66666),
        (2.02998433678448, 4.84, 3.04, 5.02, 1.73954171398975, 0.0705, 0.0551806953473773),
        (0.141219224297898, 6.56, 3.18, 4.22, 1.73945762517646, 0.0645, 0.338805788087798),
    ];
    for a in TIME_SCALES {
        for b in AMPLITUDE_SCALES {
            let pid = Pid { kp, ti: ti * a, td: 0.0, n: 10.0 };
            let ex = Experiment::new(&plant(&doc, a, 1.0), pid, (umin * b, umax * b), step * b, t_end * a).unwrap();
            let runs = ex.compare(None).unwrap();
            let at = format!("a = {a}, b = {b}");
            for (run, w) in runs.iter().zip(want) {
                let m = &run.metrics;
                let what = |q: &str| format!("{} {q}, {at}", run.rule.name());
                close(m.overshoot_percent, w.0, 1e-8, &what("overshoot"));
                close(m.peak_time, a * w.1, 1e-12, &what("peak time"));
                let rise = m.rise_time.unwrap();
                if run.rule == AntiWindup::None {
                    assert!(
                        (rise / a - 3.0).abs() < 1e-9 || (rise / a - 3.02).abs() < 1e-9,
                        "{}: {rise}",
                        what("rise")
                    );
                } else {
                    close(rise, a * w.2, 1e-12, &what("rise time"));
                }
                close(m.settling_time.unwrap(), a * w.3, 1e-12, &what("settling time"));
                close(m.iae, a * b * w.4, 1e-9, &what("IAE"));
                close(m.saturated_fraction, w.5, 1e-12, &what("saturated fraction"));
                close(m.max_integral, b * w.6, 1e-9, &what("largest |I|"));
            }
        }
    }
}

/// examples/design-compensate.toml: Example 3 (unit saturation, 12/(s(s+1)(s+2))), margin 2.
/// Closed forms and mpmath: G(j sqrt 2) = -2, so the critical gain is 1/2 and the hunting
/// satisfies N(A) = 1/2, A = 2.4754144724670843 at w = sqrt 2; the gain 1/4 gives C G a critical
/// gain of 2; the lag zero is at sqrt 2/10, its pole (the largest with critical gain 2, by root
/// finding on the real-axis crossing) at 0.029369659346637474; the best lead of the grid reaches
/// 1.852168861 < 2. Simulated without compensation the loop settles on the exact limit cycle
/// (mpmath, matrix exponentials: half peak-to-peak 2.5264546885624904), which the samples every
/// T/8000 see at most (w dt)^2/8 = 4.8e-4 low.
/// Scaled: 12/(as(as+1)(as+2)), breakpoint times b.
#[test]
fn compensate_example_transforms() {
    let doc = example("design-compensate.toml");
    assert_eq!(
        (f(&doc, "nonlinearity", "slope"), f(&doc, "nonlinearity", "breakpoint"), f(&doc, "compensate", "margin")),
        (1.0, 1.0, 2.0)
    );
    let (hunt, orbit, wp) = (2.4754144724670843, 2.5264546885624904, 0.029369659346637474);
    let w = 2f64.sqrt();
    let dt = 80.0 * 2.0 * std::f64::consts::PI / w / 8000.0;
    let sampling = (1.3952431255700941 * dt).powi(2) / 8.0;
    let base = compensate(&plant(&doc, 1.0, 1.0), &Element::saturation(1.0, 1.0).unwrap(), 2.0).unwrap();
    let base_final = base.before_verification.unwrap().final_amplitude;
    for a in TIME_SCALES {
        for b in AMPLITUDE_SCALES {
            let c = compensate(&plant(&doc, a, 1.0), &Element::saturation(1.0, b).unwrap(), 2.0).unwrap();
            let at = format!("a = {a}, b = {b}");
            close(c.before.critical_gain.unwrap(), 0.5, 1e-10, &format!("critical gain, {at}"));
            let l = c.before.limit_cycles.iter().find(|l| l.stable).unwrap();
            close(l.amplitude, b * hunt, 1e-9, &format!("hunting amplitude, {at}"));
            close(l.frequency, w / a, 1e-9, &format!("hunting frequency, {at}"));
            let v = c.before_verification.unwrap();
            let d = v.final_amplitude / (b * orbit) - 1.0;
            assert!(
                d <= 1e-9 && -d <= sampling,
                "{at}: uncompensated amplitude {} vs {}",
                v.final_amplitude,
                b * orbit
            );
            close(v.final_amplitude, b * base_final, 1e-8, &format!("uncompensated amplitude vs unscaled, {at}"));
            assert!(!v.hunting_stops, "{at}");
            let g = c.gain.as_ref().unwrap();
            assert!(
                matches!(g.compensator, Compensator::Gain(k) if (k / 0.25 - 1.0).abs() < 1e-10),
                "{at}: {:?}",
                g.compensator
            );
            close(g.critical_gain.unwrap(), 2.0, 1e-9, &format!("critical gain of C G, {at}"));
            let gv = g.verification.unwrap();
            assert!(gv.hunting_stops && gv.final_amplitude < 1e-6 * b * hunt, "{at}: {gv:?}");
            let lag = c.lag.as_ref().unwrap();
            match lag.compensator {
                Compensator::Lag { wz, wp: p } => {
                    close(wz, w / 10.0 / a, 1e-12, &format!("lag zero, {at}"));
                    // Bisection from below: within its resolution of the boundary.
                    let d = p / (wp / a) - 1.0;
                    assert!(d <= 1e-9 && d > -1e-9, "{at}: lag pole {p} vs {}", wp / a);
                }
                other => panic!("{other:?}"),
            }
            assert!(lag.verification.unwrap().hunting_stops, "{at}");
            assert!(c.lead.is_none(), "{at}");
            assert!(c.notes.iter().any(|n| n.contains("1.8522")), "{at}: {:?}", c.notes);
        }
    }
}

/// examples/design-antiwindup-dead-time.toml: PI (kp = 1, ti = 1.2) on e^{-s}/(s+1) through
/// [0, 1.3], unit step, 40 s. Independent method of steps (SciPy DOP853, rtol 1e-13, atol 1e-15;
/// the plant reads u(t - 1), u = 0 before t = 0; pieces end at every controller mode change and
/// one delay after it), figures on the samples k T/2000: overshoot 21.512899981622,
/// 2.358142034035, 9.187548132546 %; peak 3.92, 7.12, 3.18; rise 2.24 (all three); settling 9.06,
/// 7.48, 7.98; IAE 2.115897549386, 1.912311013305, 1.883250382021; largest |I| 1.333591278977,
/// 1.009786733848, 1.016146435825; saturated fraction 0.0565, 0.016, 0.03 (none, clamping,
/// back-calculation with Tt = 0.6). v = 1 + t/1.2 reaches the limit 1.3 exactly at the sample
/// t = 0.36 (y = 0 until the first input arrives at t = 1), and with clamping is held exactly
/// there (frozen integral) until t = 1: samples at the limit count as saturated. Through the
/// dead time lure's plant reads its own past from the integrator's dense output, accurate to
/// about 1e-9 at the default tolerances (with rtol 1e-13 it meets these numbers to 1e-12), so the
/// figures are compared to 5e-9 of their size, the overshoot as the peak of y, to 5e-9 of the
/// step.
#[test]
fn antiwindup_dead_time_example_transforms() {
    let doc = example("design-antiwindup-dead-time.toml");
    let (kp, ti) = (f(&doc, "controller", "kp"), f(&doc, "controller", "ti"));
    let (umin, umax) = (f(&doc, "actuator", "min"), f(&doc, "actuator", "max"));
    let (step, t_end) = (f(&doc, "antiwindup", "step"), f(&doc, "antiwindup", "t_end"));
    assert_eq!((kp, ti, umin, umax, step, t_end, f(&doc, "plant", "delay")), (1.0, 1.2, 0.0, 1.3, 1.0, 40.0, 1.0));
    let want = [
        (21.512899981622, 3.92, 2.24, 9.06, 2.115897549386, 0.0565, 1.333591278977),
        (2.358142034035, 7.12, 2.24, 7.48, 1.912311013305, 0.016, 1.009786733848),
        (9.187548132546, 3.18, 2.24, 7.98, 1.883250382021, 0.03, 1.016146435825),
    ];
    for a in TIME_SCALES {
        for b in AMPLITUDE_SCALES {
            let pid = Pid { kp, ti: ti * a, td: 0.0, n: 10.0 };
            let ex = Experiment::new(&plant(&doc, a, 1.0), pid, (umin * b, umax * b), step * b, t_end * a).unwrap();
            let runs = ex.compare(None).unwrap();
            let at = format!("a = {a}, b = {b}");
            for (run, w) in runs.iter().zip(want) {
                let m = &run.metrics;
                let what = |q: &str| format!("{} {q}, {at}", run.rule.name());
                assert!(
                    approx::abs_diff_eq!(m.overshoot_percent, w.0, epsilon = 1e-7),
                    "{}: {} vs {}",
                    what("overshoot"),
                    m.overshoot_percent,
                    w.0
                );
                close(m.peak_time, a * w.1, 1e-12, &what("peak time"));
                close(m.rise_time.unwrap(), a * w.2, 1e-12, &what("rise time"));
                close(m.settling_time.unwrap(), a * w.3, 1e-12, &what("settling time"));
                close(m.iae, a * b * w.4, 5e-9, &what("IAE"));
                close(m.saturated_fraction, w.5, 1e-12, &what("saturated fraction"));
                close(m.max_integral, b * w.6, 5e-9, &what("largest |I|"));
            }
        }
    }
}
