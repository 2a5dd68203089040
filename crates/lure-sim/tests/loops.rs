//! Lur'e-loop simulation: the chapter's Examples 2, 3 and 4 against exact results.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_descfn::predict;
use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_sim::{simulate, SimError, SimOptions};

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
    assert!((amp - 1.0).abs() < 1e-9, "amplitude after 50 periods {amp}");
    // Switching instants at odd multiples of sqrt 2.
    let switch_times: Vec<f64> =
        tr.t.windows(2).zip(tr.u.windows(2)).filter(|(_, u)| u[0] != u[1]).map(|(t, _)| t[1]).collect();
    assert_eq!(tr.switches, 100);
    for (k, ts) in switch_times.iter().enumerate() {
        assert!((ts - (2 * k + 1) as f64 * 2f64.sqrt()).abs() < 1e-8, "switch {k} at {ts}");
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
    assert!((ts - (3f64.sqrt() - 1.0)).abs() < 1e-9, "{ts}");
    let x_s = 1.0 - ts * ts / 2.0;
    assert!((x_s - (3f64.sqrt() - 1.0)).abs() < 1e-9);
    // On the line x(t) = x_s exp(-(t - ts)); x = y - x' ... use the final state (x1 = x).
    let t_end = 6.0;
    let want = x_s * (-(t_end - ts)).exp();
    assert!((tr.final_state[0] - want).abs() < 1e-8, "{} vs {want}", tr.final_state[0]);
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
    assert!(matches!(simulate(&biproper, &e, &SimOptions::default()), Err(SimError::Plant(_))));
    // A state of the wrong dimension.
    let g3 = Tf::new(&[6.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    let r = lure_sim::simulate_from_state(&g3, &e, &[0.1, 0.0], &SimOptions::default());
    assert!(matches!(r, Err(SimError::Dimension { field: "x0", expected: 3, got: 2 })));
    let r = lure_sim::simulate_from_state(&g3, &e, &[0.1, f64::NAN, 0.0], &SimOptions::default());
    assert!(matches!(r, Err(SimError::InvalidOption { field: "x0", .. })));
    assert!(lure_sim::simulate_from_state(&g3, &e, &[0.1, 0.0, 0.0], &SimOptions { t_end: 1.0, ..Default::default() })
        .is_ok());
    // Non-positive tolerances.
    let bad = SimOptions { ode: lure_sim::Options { rtol: 0.0, ..Default::default() }, ..Default::default() };
    assert!(matches!(simulate(&g3, &e, &bad), Err(SimError::InvalidOption { field: "rtol", .. })));
    // An unstable loop diverges and says so: 1/(s - 1) with unit saturation, x' = x - sat(x),
    // grows like e^t from x = 5.
    let unstable = Tf::new(&[1.0], &[1.0, -1.0]).unwrap();
    let r = simulate(&unstable, &e, &SimOptions { t_end: 100.0, y0: 5.0, ..Default::default() });
    assert!(matches!(r, Err(SimError::Diverged { .. })), "{:?}", r.as_ref().err());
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
