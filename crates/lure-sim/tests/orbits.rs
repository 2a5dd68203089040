//! Exact periodic orbits against simulation and against the describing function.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_descfn::predict;
use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_sim::{find_orbit, simulate, SimOptions};

fn orbit_and_sim(num: f64, e: Element) -> (lure_descfn::LimitCycle, lure_sim::PeriodicOrbit, lure_sim::Oscillation) {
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
        (orbit.amplitude - osc.amplitude).abs() < 1e-4 * orbit.amplitude,
        "{} vs {}",
        orbit.amplitude,
        osc.amplitude
    );
    assert!((orbit.frequency - osc.frequency).abs() < 1e-4 * orbit.frequency);
    assert!(orbit.stable && orbit.floquet.len() == 2 && orbit.floquet.iter().all(|m| m.norm() < 1.0));
    // The describing function is a few percent off (dropped harmonics).
    let da = (orbit.amplitude - lc.amplitude) / lc.amplitude;
    let dw = (orbit.frequency - lc.frequency) / lc.frequency;
    assert!(da.abs() > 1e-3 && da.abs() < 0.05, "amplitude difference {da}");
    assert!(dw.abs() < 0.02, "frequency difference {dw}");
    assert!((orbit.fundamental_amplitude - orbit.amplitude).abs() < 0.05 * orbit.amplitude);
}

#[test]
fn example4_exact_orbit() {
    let (lc, orbit, osc) = orbit_and_sim(6.0, Element::relay(1.0, 0.0, 0.2).unwrap());
    assert!(
        (orbit.amplitude - osc.amplitude).abs() < 1e-4 * orbit.amplitude,
        "{} vs {}",
        orbit.amplitude,
        osc.amplitude
    );
    assert!((orbit.frequency - osc.frequency).abs() < 1e-4 * orbit.frequency);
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
    if let Some(o) = find_orbit(&g, &e, small.amplitude, small.frequency, small.n).unwrap() {
        assert!(!o.stable, "{:?}", o.floquet);
    }
}
