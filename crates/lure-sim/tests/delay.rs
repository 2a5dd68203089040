//! Relay loops with dead time against closed forms.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_sim::{delayed_relay_orbit, exact_orbit, SimError};

/// e^{-Ls}/(Ts+1) under a relay M with hysteresis h: y approaches +-KM exponentially and the
/// plant sees each switch L later, so a = KM - (KM - h) e^{-L/T} and the half-period is
/// L + T ln((KM + a)/(KM - h)). The first harmonic of e is computed independently by Simpson's
/// rule on that closed-form waveform.
#[test]
fn first_order_plus_dead_time_relay_orbit_matches_the_closed_form() {
    for &(h, m, l) in &[(0.0, 1.0, 1.0), (0.1, 1.0, 1.0), (0.05, 2.0, 0.3)] {
        let g = Tf::new(&[1.0], &[1.0, 1.0]).unwrap().with_delay(l).unwrap();
        let e = Element::relay(m, 0.0, h).unwrap();
        let a = m - (m - h) * (-l).exp();
        let half = l + ((m + a) / (m - h)).ln();
        let w = std::f64::consts::PI / half;
        let o = delayed_relay_orbit(&g, &e, w, 300.0).unwrap().expect("an orbit");
        assert!((o.amplitude / a - 1.0).abs() < 1e-9, "h = {h}: {} vs {a}", o.amplitude);
        assert!((o.period / (2.0 * half) - 1.0).abs() < 1e-9, "h = {h}: {} vs {}", o.period, 2.0 * half);
        assert!(o.stable && o.floquet.is_empty());
        // y(t) = M - (M + a) e^{-t} on [0, half] after the plant's switch to +M; e = -y, and
        // the second half mirrors the first.
        let n = 200_000;
        let (mut c, mut s) = (0.0, 0.0);
        for k in 0..=n {
            let t = 2.0 * half * k as f64 / n as f64;
            let y = if t <= half { m - (m + a) * (-t).exp() } else { -(m - (m + a) * (-(t - half)).exp()) };
            let wt = if k == 0 || k == n {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            c += wt * (-y) * (w * t).cos();
            s += wt * (-y) * (w * t).sin();
        }
        let step = 2.0 * half / n as f64;
        let fundamental = (2.0 / (2.0 * half)) * (step / 3.0) * c.hypot(s);
        assert!(
            (o.fundamental_amplitude / fundamental - 1.0).abs() < 1e-5,
            "{} vs {fundamental}",
            o.fundamental_amplitude
        );
    }
}

#[test]
fn exact_orbit_dispatch_and_refusals() {
    let g = Tf::new(&[1.0], &[1.0, 1.0]).unwrap().with_delay(1.0).unwrap();
    let relay = Element::relay(1.0, 0.0, 0.0).unwrap();
    let p = lure_descfn::predict(&g, &relay).unwrap();
    // The fundamental (lowest-frequency) prediction has an orbit; the spurious high-frequency
    // solutions of the delay plant have none near them.
    let lowest = p.limit_cycles.iter().min_by(|a, b| a.frequency.total_cmp(&b.frequency)).unwrap();
    let o = exact_orbit(&g, &relay, lowest.amplitude, lowest.frequency, lowest.n, lowest.stable).unwrap().unwrap();
    assert!((o.amplitude - (1.0 - (-1.0f64).exp())).abs() < 1e-9);
    let highest = p.limit_cycles.iter().max_by(|a, b| a.frequency.total_cmp(&b.frequency)).unwrap();
    assert!(exact_orbit(&g, &relay, highest.amplitude, highest.frequency, highest.n, true).unwrap().is_none());
    // Refusals with a reason.
    let sat = Element::saturation(1.0, 1.0).unwrap();
    assert!(matches!(exact_orbit(&g, &sat, 1.0, 2.0, lowest.n, true), Err(SimError::Plant(_))));
    assert!(matches!(exact_orbit(&g, &relay, 1.0, 2.0, lowest.n, false), Err(SimError::Plant(_))));
    assert!(matches!(delayed_relay_orbit(&g, &sat, 2.0, 300.0), Err(SimError::Plant(_))));
    assert!(matches!(
        delayed_relay_orbit(&g, &relay, -1.0, 300.0),
        Err(SimError::InvalidOption { field: "frequency_guess", .. })
    ));
}
