//! Exact periodic orbits against simulation and against the describing function.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_descfn::predict;
use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_orbit::find_orbit;
use lure_sim::{simulate, SimOptions};

fn orbit_and_sim(num: f64, e: Element) -> (lure_descfn::LimitCycle, lure_orbit::PeriodicOrbit, lure_sim::Oscillation) {
    let g = Tf::new(&[num], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    let lc = predict(&g, &e).unwrap().limit_cycles[0].clone();
    let orbit = find_orbit(&g, &e, lc.amplitude, lc.frequency, lc.n).unwrap().expect("an orbit near the prediction");
    let tr = simulate(&g, &e, &SimOptions { t_end: 400.0, dt: Some(0.002), ..Default::default() }).unwrap();
    let osc = tr.oscillation(0.2).unwrap();
    (lc, orbit, osc)
}

#[test]
fn example3_exact_orbit() {
    let (lc, orbit, osc) = orbit_and_sim(12.0, Element::saturation(1.0, 1.0).unwrap());
    // The simulated steady state is the orbit (to the sampling of the trace).
    assert!(
        approx::abs_diff_eq!(orbit.amplitude, osc.amplitude, epsilon = 1e-4 * orbit.amplitude),
        "{} vs {}",
        orbit.amplitude,
        osc.amplitude
    );
    approx::assert_abs_diff_eq!(orbit.frequency, osc.frequency, epsilon = 1e-4 * orbit.frequency);
    assert!(orbit.stable && orbit.floquet.len() == 2 && orbit.floquet.iter().all(|m| m.norm() < 1.0));
    // The describing function is a few percent off (dropped harmonics).
    let da = (orbit.amplitude - lc.amplitude) / lc.amplitude;
    let dw = (orbit.frequency - lc.frequency) / lc.frequency;
    assert!(da.abs() > 1e-3 && da.abs() < 0.05, "amplitude difference {da}");
    assert!(dw.abs() < 0.02, "frequency difference {dw}");
    approx::assert_abs_diff_eq!(orbit.fundamental_amplitude, orbit.amplitude, epsilon = 0.05 * orbit.amplitude);
}

#[test]
fn example4_exact_orbit() {
    let (lc, orbit, osc) = orbit_and_sim(6.0, Element::relay(1.0, 0.0, 0.2).unwrap());
    assert!(
        approx::abs_diff_eq!(orbit.amplitude, osc.amplitude, epsilon = 1e-4 * orbit.amplitude),
        "{} vs {}",
        orbit.amplitude,
        osc.amplitude
    );
    approx::assert_abs_diff_eq!(orbit.frequency, osc.frequency, epsilon = 1e-4 * orbit.frequency);
    assert!(orbit.stable);
    let da = (orbit.amplitude - lc.amplitude) / lc.amplitude;
    assert!(da.abs() > 1e-3 && da.abs() < 0.08, "amplitude difference {da}");
}

#[test]
fn unstable_cycle_of_a_relay_with_dead_zone() {
    // The smaller of the two predicted cycles is unstable; its exact orbit (if it exists) has a
    // multiplier outside the unit circle, the larger one none.
    let k = 7.0 * std::f64::consts::PI / 4.0 * 1.5;
    let g = Tf::new(&[10.0 * k], &[1.0, 7.0, 10.0, 0.0]).unwrap();
    let e = Element::relay(1.0, 0.5, 0.0).unwrap();
    let p = predict(&g, &e).unwrap();
    let large = &p.limit_cycles[1];
    let orbit = find_orbit(&g, &e, large.amplitude, large.frequency, large.n).unwrap().expect("large orbit");
    assert!(orbit.stable, "{:?}", orbit.floquet);
    let small = &p.limit_cycles[0];
    let o = find_orbit(&g, &e, small.amplitude, small.frequency, small.n).unwrap().expect("small orbit");
    assert!(!o.stable && o.floquet.iter().any(|m| m.norm() > 1.0), "{:?}", o.floquet);
}

#[test]
fn relay_conditions_agree_with_shooting() {
    // Example 4 (two-level with hysteresis), the ideal relay, and a three-level relay with
    // hysteresis above its critical gain: the exact switching-time conditions and the shooting
    // orbit give the same period to 1e-9.
    let cases = [
        (vec![6.0], vec![1.0, 3.0, 2.0, 0.0], Element::relay(1.0, 0.0, 0.2).unwrap()),
        (vec![6.0], vec![1.0, 3.0, 2.0, 0.0], Element::relay(1.0, 0.0, 0.0).unwrap()),
        (
            vec![10.0 * 7.0 * std::f64::consts::PI / 4.0 * 1.5],
            vec![1.0, 7.0, 10.0, 0.0],
            Element::relay(1.0, 0.5, 0.05).unwrap(),
        ),
    ];
    for (num, den, e) in cases {
        let g = Tf::new(&num, &den).unwrap();
        let p = predict(&g, &e).unwrap();
        let lc = p.limit_cycles.iter().rev().find(|l| l.stable).unwrap();
        let shot = find_orbit(&g, &e, lc.amplitude, lc.frequency, lc.n).unwrap().expect("shooting orbit");
        // On-time fraction of the half-period from the describing-function switching angles.
        let (d, h) = match e {
            Element::Relay { deadzone, hysteresis, .. } => (deadzone, hysteresis),
            _ => unreachable!(),
        };
        let a = lc.amplitude;
        let frac = if d == 0.0 {
            1.0
        } else {
            (std::f64::consts::PI - ((d - h) / a).asin() - ((d + h) / a).asin()) / std::f64::consts::PI
        };
        let exact =
            lure_orbit::relay_orbit(&g, &e, std::f64::consts::PI / lc.frequency, frac).unwrap().expect("relay orbit");
        assert!(
            approx::abs_diff_eq!(exact.period, shot.period, epsilon = 1e-9 * shot.period),
            "{e:?}: {} vs {}",
            exact.period,
            shot.period
        );
        // Two ways to the Floquet multipliers: the explicit monodromy (flows and saltation
        // matrices) and the finite-difference Jacobian of the shooting's Poincare map.
        if d == 0.0 {
            let mut a: Vec<f64> = exact.floquet.iter().map(|z| z.norm()).collect();
            let mut b: Vec<f64> = shot.floquet.iter().map(|z| z.norm()).collect();
            a.sort_by(f64::total_cmp);
            b.sort_by(f64::total_cmp);
            assert_eq!(a.len(), b.len());
            for (x, y) in a.iter().zip(&b) {
                assert!(approx::abs_diff_eq!(x, y, epsilon = 1e-5 * (1.0 + y)), "{e:?}: multipliers {a:?} vs {b:?}");
            }
        }
    }
}

#[test]
fn backlash_servo_exact_orbit() {
    // 4/(s(s+1)) through a gear with total backlash 0.5: the stable predicted cycle has an exact
    // orbit (section at the input's reversal), which the event-exact simulation settles on.
    let g = Tf::new(&[4.0], &[1.0, 1.0, 0.0]).unwrap();
    let e = Element::backlash(1.0, 0.5).unwrap();
    let p = predict(&g, &e).unwrap();
    let lc = p.limit_cycles.iter().find(|l| l.stable).unwrap();
    let o = find_orbit(&g, &e, lc.amplitude, lc.frequency, lc.n).unwrap().expect("backlash orbit");
    let tr = simulate(&g, &e, &SimOptions { t_end: 400.0, dt: Some(0.002), y0: 0.5, ..Default::default() }).unwrap();
    let osc = tr.oscillation(0.2).unwrap();
    assert!(
        approx::abs_diff_eq!(o.amplitude, osc.amplitude, epsilon = 1e-3 * o.amplitude),
        "{} vs {}",
        o.amplitude,
        osc.amplitude
    );
    assert!(
        approx::abs_diff_eq!(o.frequency, osc.frequency, epsilon = 1e-3 * o.frequency),
        "{} vs {}",
        o.frequency,
        osc.frequency
    );
    assert!(o.stable);
}
