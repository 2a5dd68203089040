//! Lur'e-loop simulation: the chapter's Examples 2, 3 and 4 against exact results.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_descfn::predict;
use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_ode::OdeError;
use lure_sim::{simulate, PlantError, SimError, SimOptions};

#[test]
fn example2_position_feedback_is_a_closed_orbit() {
    // x'' = u, u = -sgn(x) from (1, 0): G = 1/s^2 with an ideal relay (e = -y). Each quarter
    // period takes sqrt(2) (x = 1 - t^2/2 reaches 0 at t = sqrt 2): period 4 sqrt 2.
    let g = Tf::new(&[1.0], &[1.0, 0.0, 0.0]).unwrap();
    let relay = Element::relay(1.0, 0.0, 0.0).unwrap();
    let period = 4.0 * 2f64.sqrt();
    let opts = SimOptions { t_end: 50.0 * period, y0: 1.0, dt: Some(period / 400.0), ..Default::default() };
    let tr = simulate(&g, &relay, &opts).unwrap();
    let amp = tr.y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(approx::abs_diff_eq!(amp, 1.0, epsilon = 1e-9), "amplitude after 50 periods {amp}");
    // Switching instants at odd multiples of sqrt 2.
    let switch_times: Vec<f64> =
        tr.t.windows(2).zip(tr.u.windows(2)).filter(|(_, u)| u[0] != u[1]).map(|(t, _)| t[1]).collect();
    assert_eq!(tr.switches, 100);
    for (k, ts) in switch_times.iter().enumerate() {
        assert!(approx::abs_diff_eq!(*ts, (2 * k + 1) as f64 * 2f64.sqrt(), epsilon = 1e-8), "switch {k} at {ts}");
    }
}

#[test]
fn example2_rate_feedback_slides_to_the_origin() {
    // u = -sgn(x + x'): G = (s + 1)/s^2 (y = x + x', e = -y). From (1, 0) the parabola meets
    // x + x' = 0 at x = sqrt(3) - 1 (the chapter's 0.732), then slides along x' = -x.
    let g = Tf::new(&[1.0, 1.0], &[1.0, 0.0, 0.0]).unwrap();
    let relay = Element::relay(1.0, 0.0, 0.0).unwrap();
    // y(0) = x + x' = 1 with x'(0) = 0 means x(0) = 1: in controllable form x1 = x.
    let opts = SimOptions { t_end: 6.0, y0: 1.0, dt: Some(0.001), ..Default::default() };
    let tr = simulate(&g, &relay, &opts).unwrap();
    assert_eq!(tr.sliding_starts.len(), 1);
    let ts = tr.sliding_starts[0];
    // Reaching time: x = 1 - t^2/2, x' = -t, x + x' = 0 at t = sqrt(3) - 1.
    assert!(approx::abs_diff_eq!(ts, (3f64.sqrt() - 1.0), epsilon = 1e-9), "{ts}");
    let x_s = 1.0 - ts * ts / 2.0;
    approx::assert_abs_diff_eq!(x_s, (3f64.sqrt() - 1.0), epsilon = 1e-9);
    // On the line x(t) = x_s exp(-(t - ts)); x = y - x' ... use the final state (x1 = x).
    let t_end = 6.0;
    let want = x_s * (-(t_end - ts)).exp();
    assert!(approx::abs_diff_eq!(tr.final_state[0], want, epsilon = 1e-8), "{} vs {want}", tr.final_state[0]);
    assert!(tr.switches <= 3, "chattering: {} switches", tr.switches);
}

#[test]
fn example3_and_example4_settle_near_the_prediction() {
    // Example 3: DF amplitude 2.4754 at sqrt 2. Example 4: 1.6391 at 1.2418. The true orbits
    // differ by a few percent (the harmonics the describing function drops).
    for (num, e) in [(12.0, Element::saturation(1.0, 1.0).unwrap()), (6.0, Element::relay(1.0, 0.0, 0.2).unwrap())] {
        let g = Tf::new(&[num], &[1.0, 3.0, 2.0, 0.0]).unwrap();
        let p = predict(&g, &e).unwrap();
        let lc = &p.limit_cycles[0];
        let opts = SimOptions { t_end: 200.0, dt: Some(0.005), ..Default::default() };
        let tr = simulate(&g, &e, &opts).unwrap();
        let osc = tr.oscillation(0.25).unwrap();
        let da = (osc.amplitude - lc.amplitude) / lc.amplitude;
        let dw = (osc.frequency - lc.frequency) / lc.frequency;
        assert!(
            da.abs() < 0.06 && dw.abs() < 0.03,
            "{e:?}: sim A {} w {} vs DF A {} w {}",
            osc.amplitude,
            osc.frequency,
            lc.amplitude,
            lc.frequency
        );
    }
}

#[test]
fn bad_options_and_plants() {
    let g = Tf::new(&[1.0], &[1.0, 1.0]).unwrap();
    let e = Element::saturation(1.0, 1.0).unwrap();
    for t_end in [0.0, -1.0, f64::NAN] {
        assert!(matches!(
            simulate(&g, &e, &SimOptions { t_end, ..Default::default() }),
            Err(SimError::InvalidOption { field: "t_end", .. })
        ));
    }
    assert!(matches!(
        simulate(&g, &e, &SimOptions { dt: Some(0.0), ..Default::default() }),
        Err(SimError::InvalidOption { field: "dt", .. })
    ));
    let biproper = Tf::new(&[1.0, 1.0], &[1.0, 2.0]).unwrap();
    assert!(matches!(simulate(&biproper, &e, &SimOptions::default()), Err(SimError::Plant(PlantError::Biproper))));
    // A state of the wrong dimension.
    let g3 = Tf::new(&[6.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    let r = lure_sim::simulate_from_state(&g3, &e, &[0.1, 0.0], &SimOptions::default());
    assert!(matches!(r, Err(SimError::Dimension { field: "x0", expected: 3, got: 2 })));
    let r = lure_sim::simulate_from_state(&g3, &e, &[0.1, f64::NAN, 0.0], &SimOptions::default());
    assert!(matches!(r, Err(SimError::InvalidOption { field: "x0", .. })));
    assert!(lure_sim::simulate_from_state(&g3, &e, &[0.1, 0.0, 0.0], &SimOptions { t_end: 1.0, ..Default::default() })
        .is_ok());
    // Non-positive tolerances.
    let bad = SimOptions { ode: lure_ode::Options { rtol: 0.0, ..Default::default() }, ..Default::default() };
    assert!(matches!(simulate(&g3, &e, &bad), Err(SimError::InvalidOption { field: "rtol", .. })));
    // An unstable loop diverges and says so: 1/(s - 1) with unit saturation, x' = x - sat(x),
    // grows like e^t from x = 5.
    let unstable = Tf::new(&[1.0], &[1.0, -1.0]).unwrap();
    let r = simulate(&unstable, &e, &SimOptions { t_end: 100.0, y0: 5.0, ..Default::default() });
    assert!(matches!(r, Err(SimError::Ode(OdeError::Diverged { .. }))), "{:?}", r.as_ref().err());
}

#[test]
fn custom_sgn_switches_at_events_like_the_relay() {
    // A custom element sgn(x) is switched at located events, as the catalogue relay is: the two
    // simulations of 6/(s(s+1)(s+2)) agree.
    let g = Tf::new(&[6.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    let opts = SimOptions { t_end: 60.0, dt: Some(0.01), ..Default::default() };
    let a = simulate(&g, &Element::relay(1.0, 0.0, 0.0).unwrap(), &opts).unwrap();
    let b = simulate(&g, &Element::custom("sgn(x)").unwrap(), &opts).unwrap();
    assert_eq!(a.switches, b.switches);
    let (oa, ob) = (a.oscillation(0.3).unwrap(), b.oscillation(0.3).unwrap());
    assert!((oa.amplitude - ob.amplitude).abs() < 1e-9 && (oa.frequency - ob.frequency).abs() < 1e-9);
}

/// The chapter's Examples 3 and 4 rescaled: time by a (G(s) -> G(as), t_end and dt times a)
/// and amplitude by b (the element's breakpoint, or the relay's level and hysteresis, and
/// y(0), times b). Theory: the response is e_ab(t) = b e(t/a), so the steady oscillation's
/// amplitude is b A and its frequency w/a, the number of switches is unchanged.
///
/// The anchor is the exact symmetric limit cycle of each unscaled loop, computed independently
/// by matrix exponentials of the piecewise-linear flows in mpmath at 40 digits (Newton on the
/// switching conditions x(T/2) = -x(0); amplitude = the maximum of e on the half period):
/// Example 3 (unit saturation, 12/(s(s+1)(s+2))): A = 2.5264546885624904,
/// w = 1.3952431255700941; Example 4 (relay M = 1, h = 0.2, 6/(s(s+1)(s+2))):
/// A = 1.6911259641770093, w = 1.2164845006343594. The simulated amplitude (half peak-to-peak
/// of the samples) lies below A by at most the sampling error of a peak, |e''| (dt/2)^2 / 2
/// <= A w^2 dt^2 / 8 (relative 1e-6 with dt = 0.002); each scaled run must meet the same bound
/// against b A, and agree with the unscaled run to 1e-8.
#[test]
fn examples_3_and_4_transform_under_rescaling_of_time_and_amplitude() {
    struct Case {
        name: &'static str,
        num: f64,
        element: fn(f64) -> Element,
        amplitude: f64,
        omega: f64,
    }
    let cases = [
        Case {
            name: "Example 3",
            num: 12.0,
            element: |b| Element::saturation(1.0, b).unwrap(),
            amplitude: 2.5264546885624904,
            omega: 1.3952431255700941,
        },
        Case {
            name: "Example 4",
            num: 6.0,
            element: |b| Element::relay(b, 0.0, 0.2 * b).unwrap(),
            amplitude: 1.6911259641770093,
            omega: 1.2164845006343594,
        },
    ];
    let dt = 0.002;
    for c in &cases {
        let run = |a: f64, b: f64| {
            let g = Tf::new(&[c.num], &[a * a * a, 3.0 * a * a, 2.0 * a, 0.0]).unwrap();
            let opts = SimOptions { t_end: 150.0 * a, dt: Some(dt * a), y0: 0.1 * b, ..Default::default() };
            let tr = simulate(&g, &(c.element)(b), &opts).unwrap_or_else(|e| panic!("{} a = {a} b = {b}: {e}", c.name));
            let osc = tr.oscillation(0.25).unwrap_or_else(|| panic!("{} a = {a} b = {b}: {:?}", c.name, tr.tail(0.25)));
            (osc, tr.switches)
        };
        let (base, n_base) = run(1.0, 1.0);
        let sampling = c.omega * c.omega * dt * dt / 8.0;
        let da = base.amplitude / c.amplitude - 1.0;
        assert!(da <= 1e-9 && -da <= sampling + 1e-8, "{}: amplitude {} vs {}", c.name, base.amplitude, c.amplitude);
        assert!(
            approx::abs_diff_eq!(base.frequency / c.omega, 1.0, epsilon = 1e-6),
            "{}: frequency {} vs {}",
            c.name,
            base.frequency,
            c.omega
        );
        for a in [1e-3, 1.0, 1e3] {
            for b in [1e-9, 1e-4, 1.0, 1e4, 1e12] {
                let (o, n) = run(a, b);
                let (amp, w) = (o.amplitude / b, o.frequency * a);
                let da = amp / c.amplitude - 1.0;
                assert!(
                    da <= 1e-9 && -da <= sampling + 1e-8,
                    "{} a = {a} b = {b}: amplitude/b {amp} vs {}",
                    c.name,
                    c.amplitude
                );
                assert!(
                    approx::abs_diff_eq!(w / c.omega, 1.0, epsilon = 1e-6),
                    "{} a = {a} b = {b}: frequency*a {w} vs {}",
                    c.name,
                    c.omega
                );
                assert!(
                    approx::abs_diff_eq!(amp / base.amplitude, 1.0, epsilon = 1e-8),
                    "{} a = {a} b = {b}: {amp} vs {}",
                    c.name,
                    base.amplitude
                );
                assert!(
                    approx::abs_diff_eq!(w / base.frequency, 1.0, epsilon = 1e-8),
                    "{} a = {a} b = {b}: {w} vs {}",
                    c.name,
                    base.frequency
                );
                assert_eq!(n, n_base, "{} a = {a} b = {b}: switch count", c.name);
            }
        }
    }
}

/// A steady oscillation followed over an enormous horizon spends the switch budget; the
/// intervals between its switches do not shrink, so it is not Zeno behaviour (the relay loop of
/// Example 4 has period 5.165 s, the saturation loop of Example 3 mode changes every ~1.1 s).
#[test]
fn long_runs_spend_the_switch_budget_and_are_not_called_zeno() {
    let g3 = Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    let sat = Element::saturation(1.0, 1.0).unwrap();
    let opts = SimOptions { t_end: 1e12, dt: Some(1e6), max_switches: 1000, ..Default::default() };
    match simulate(&g3, &sat, &opts) {
        Err(SimError::TooManySwitches { max_switches: 1000, time }) => assert!(time > 500.0 && time < 2000.0, "{time}"),
        other => panic!("{other:?}"),
    }
    // The relay experiment of lure-design on e^{-s}/(s+1) over 1e7 s (period 2.98 s).
    let g = Tf::new(&[1.0], &[1.0, 1.0]).unwrap().with_delay(1.0).unwrap();
    let (lp, n) = lure_sim::switched::SwitchedLoop::relay_feedback(&g, 1.0, 0.0).unwrap();
    let mut so = lure_sim::switched::SwitchedOptions::new(1e7);
    so.max_switches = 1000;
    match lp.simulate(&vec![0.0; n], &so) {
        Err(SimError::TooManySwitches { max_switches: 1000, time }) => {
            // 1000 switches of half-period 1.48988 s (closed form L + T ln(2 - e^{-L/T})).
            let half = 1.0 + (2.0 - (-1.0f64).exp()).ln();
            assert!(approx::abs_diff_eq!(time / (1000.0 * half), 1.0, epsilon = 0.01), "{time}");
        }
        other => panic!("{other:?}"),
    }
}

/// Divergence is judged against the loop's own scale, not a fixed bound: Example 3 started at
/// y(0) = 2e13 is a bounded response (the saturated input drives y back at most 6 t^2), while
/// x' = x - sat(x) (1/(s - 1) with unit-slope saturation of breakpoint 1e-20) grows like
/// (x0 - S) e^t from x0 = 5e-20 and is reported divergent once it has grown by the bound's factor
/// 1e12, at t >= ln(1e12) ~ 27.6.
#[test]
fn divergence_is_relative_to_the_loop_scale() {
    let g3 = Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    let sat = Element::saturation(1.0, 1.0).unwrap();
    let tr = simulate(&g3, &sat, &SimOptions { y0: 2e13, ..Default::default() }).unwrap();
    let y_end = *tr.y.last().unwrap();
    // y'' ... bounded by the saturated input: |y(50) - 2e13| <= 12 * 50^3 / 6 (|u| <= 1 through
    // 12/s^3 at most).
    assert!(approx::abs_diff_eq!(y_end, 2e13, epsilon = 12.0 * 50f64.powi(3) / 6.0), "{y_end}");
    let unstable = Tf::new(&[1.0], &[1.0, -1.0]).unwrap();
    let tiny = Element::saturation(1.0, 1e-20).unwrap();
    match simulate(&unstable, &tiny, &SimOptions { t_end: 100.0, y0: 5e-20, ..Default::default() }) {
        Err(SimError::Ode(OdeError::Diverged { time, .. })) => assert!(time > 27.0 && time < 40.0, "{time}"),
        other => panic!("{other:?}"),
    }
}

/// examples/relay-dead-time.toml, the relay (M = 1) around e^{-s}/(s+1), simulated by the
/// method of steps, rescaled: e^{-as}/(as + 1), the relay's level and y(0) times b. Closed form of
/// the oscillation: y tends to +-Kh exponentially and each switch reaches the plant L later, so
/// |e| peaks at Kh(1 - e^{-L/T}) = 1 - e^{-1} and the period is 2(L + T ln(2 - e^{-L/T})). The
/// peaks are corners (where the delayed switch arrives), which the samples every dt miss by at
/// most max|e'| dt/2 <= (1 + 1) dt/2; each scaled run meets that bound against b(1 - e^{-1}) and
/// agrees with the unscaled run to 1e-8.
#[test]
fn relay_with_dead_time_transforms_under_rescaling() {
    let amp = 1.0 - (-1.0f64).exp();
    let omega = std::f64::consts::PI / (1.0 + (2.0 - (-1.0f64).exp()).ln());
    let dt = 2e-3;
    let run = |a: f64, b: f64| {
        let g = Tf::new(&[1.0], &[a, 1.0]).unwrap().with_delay(a).unwrap();
        let opts = SimOptions { t_end: 60.0 * a, dt: Some(dt * a), y0: 0.1 * b, ..Default::default() };
        let tr = simulate(&g, &Element::relay(b, 0.0, 0.0).unwrap(), &opts).unwrap();
        tr.oscillation(0.25).unwrap_or_else(|| panic!("a = {a} b = {b}: {:?}", tr.tail(0.25)))
    };
    let base = run(1.0, 1.0);
    for a in [1e-3, 1.0, 1e3] {
        for b in [1e-9, 1e-4, 1.0, 1e4, 1e12] {
            let o = run(a, b);
            let d = o.amplitude / (b * amp) - 1.0;
            assert!(d <= 1e-9 && -d * amp <= dt, "a = {a} b = {b}: amplitude {} vs {}", o.amplitude, b * amp);
            assert!(
                approx::abs_diff_eq!(o.frequency * a / omega, 1.0, epsilon = 1e-4),
                "a = {a} b = {b}: {}",
                o.frequency * a
            );
            assert!(
                approx::abs_diff_eq!(o.amplitude / (b * base.amplitude), 1.0, epsilon = 1e-8),
                "a = {a} b = {b}: {} vs b {}",
                o.amplitude,
                base.amplitude
            );
            assert!(approx::abs_diff_eq!(o.frequency * a / base.frequency, 1.0, epsilon = 1e-8), "a = {a} b = {b}");
        }
    }
}
