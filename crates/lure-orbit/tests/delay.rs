//! Relay loops with dead time against closed forms.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_orbit::{delayed_relay_orbit, exact_orbit, NotComputed, OrbitError};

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
        assert!(approx::abs_diff_eq!(o.amplitude / a, 1.0, epsilon = 1e-9), "h = {h}: {} vs {a}", o.amplitude);
        assert!(
            approx::abs_diff_eq!(o.period / (2.0 * half), 1.0, epsilon = 1e-9),
            "h = {h}: {} vs {}",
            o.period,
            2.0 * half
        );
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
            approx::abs_diff_eq!(o.fundamental_amplitude / fundamental, 1.0, epsilon = 1e-5),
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
    // The fundamental (lowest-frequency) prediction has a stable orbit.
    let lowest = p.limit_cycles.iter().min_by(|a, b| a.frequency.total_cmp(&b.frequency)).unwrap();
    let o = exact_orbit(&g, &relay, lowest.amplitude, lowest.frequency, lowest.n, lowest.stable).unwrap().unwrap();
    approx::assert_abs_diff_eq!(o.amplitude, (1.0 - (-1.0f64).exp()), epsilon = 1e-9);
    // The highest-frequency solution is a real orbit too, but unstable (see below).
    let highest = p.limit_cycles.iter().max_by(|a, b| a.frequency.total_cmp(&b.frequency)).unwrap();
    let oh = exact_orbit(&g, &relay, highest.amplitude, highest.frequency, highest.n, true).unwrap().unwrap();
    assert!(!oh.stable && (oh.frequency / highest.frequency - 1.0).abs() < 0.05);
    // Refusals with a reason.
    let sat = Element::saturation(1.0, 1.0).unwrap();
    let backlash = Element::backlash(1.0, 0.2).unwrap();
    assert!(matches!(exact_orbit(&g, &backlash, 1.0, 2.0, lowest.n, false), Ok(None)));
    // An element without odd symmetry around an integrating plant: the bias cannot be balanced.
    let lopsided = Element::custom("sat(x) + 0.25*abs(sat(x))").unwrap();
    assert!(!lopsided.is_odd());
    let integrating = Tf::new(&[2.0], &[1.0, 1.0, 0.0]).unwrap().with_delay(0.5).unwrap();
    assert!(matches!(
        exact_orbit(&integrating, &lopsided, 2.0, 1.3, lowest.n, false),
        Err(OrbitError::MonodromyEigenvalues | OrbitError::Grazing) | Ok(None)
    ));
    // A saturation around e^{-s}/(s+1) (|G| < 1 at every phase crossover) has no orbit: the
    // harmonic balance finds none near a made-up prediction.
    assert!(matches!(exact_orbit(&g, &sat, 1.0, 2.0, lowest.n, false), Ok(None)));
    let hysteretic = Element::relay(1.0, 0.0, 0.1).unwrap();
    assert!(matches!(
        lure_orbit::harmonic_balance(&g, &hysteretic, 1.0, 2.0),
        Err(OrbitError::NotComputed(NotComputed::BalanceNeedsMemorylessOrBacklash))
    ));
    assert!(matches!(
        lure_orbit::harmonic_balance(&g, &sat, 0.0, 2.0),
        Err(OrbitError::InvalidOption { field: "amplitude_guess", .. })
    ));
    assert!(matches!(
        delayed_relay_orbit(&g, &sat, 2.0, 300.0),
        Err(OrbitError::NotComputed(NotComputed::DelayNeedsRelay))
    ));
    assert!(matches!(
        delayed_relay_orbit(&g, &relay, -1.0, 300.0),
        Err(OrbitError::InvalidOption { field: "frequency_guess", .. })
    ));
}

/// An independent integrator for y' = -y + K f(-y(t - L)): classical RK4 with a fixed step h
/// that divides L, the delayed value interpolated linearly in the stored samples. Returns the
/// samples of y.
fn rk4_delay(k: f64, l: f64, f: &dyn Fn(f64) -> f64, y0: f64, t_end: f64, h: f64) -> Vec<f64> {
    let lag = (l / h).round() as usize;
    let n = (t_end / h).round() as usize;
    let mut y = vec![y0; n + 1];
    let past = |y: &[f64], i: f64| -> f64 {
        // y at step index i - lag (fractional), y0 before 0.
        let j = i - lag as f64;
        if j <= 0.0 {
            return y0;
        }
        let (a, frac) = (j.floor() as usize, j - j.floor());
        y[a] + frac * (y[(a + 1).min(y.len() - 1)] - y[a])
    };
    for i in 0..n {
        let fi = i as f64;
        let rhs = |yy: f64, ii: f64, ys: &[f64]| -yy + k * f(-past(ys, ii));
        let k1 = rhs(y[i], fi, &y);
        let k2 = rhs(y[i] + 0.5 * h * k1, fi + 0.5, &y);
        let k3 = rhs(y[i] + 0.5 * h * k2, fi + 0.5, &y);
        let k4 = rhs(y[i] + h * k3, fi + 1.0, &y);
        y[i + 1] = y[i] + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    y
}

/// Period (spacing of the last ten upward zero crossings, linearly interpolated) and amplitude
/// (largest |y| since the second-to-last crossing) of fixed-step samples.
fn steady(y: &[f64], h: f64) -> (f64, f64) {
    let ups: Vec<f64> = (1..y.len())
        .filter(|&i| y[i - 1] < 0.0 && y[i] >= 0.0)
        .map(|i| ((i - 1) as f64 + y[i - 1] / (y[i - 1] - y[i])) * h)
        .collect();
    let m = ups.len();
    let i0 = (ups[m - 2] / h) as usize;
    ((ups[m - 1] - ups[m - 11]) / 10.0, y[i0..].iter().fold(0.0f64, |a, v| a.max(v.abs())))
}

/// examples/delay-saturation.toml, 4 e^{-s}/(s+1) with unit saturation: the method-of-steps
/// orbit against the independent fixed-step integrator (amplitude from the largest |y| over the
/// last period, period from the spacing of the upward zero crossings): agreement to 1e-5.
/// The describing function (A = 2.1692, w = 2.0288) is 3.3 % and 2.1 % off the orbit.
#[test]
fn saturation_with_dead_time_orbit_against_an_independent_integrator() {
    let g = Tf::new(&[4.0], &[1.0, 1.0]).unwrap().with_delay(1.0).unwrap();
    let e = Element::saturation(1.0, 1.0).unwrap();
    let o = lure_orbit::delayed_orbit(&g, &e, 2.169187, 2.028758, 300.0).unwrap().expect("an orbit");
    let h = 2e-4;
    let y = rk4_delay(4.0, 1.0, &|x: f64| x.clamp(-1.0, 1.0), 2.169187, 400.0, h);
    let (period, amp) = steady(&y, h);
    assert!(approx::abs_diff_eq!(o.period / period, 1.0, epsilon = 1e-5), "{} vs {period}", o.period);
    assert!(approx::abs_diff_eq!(o.amplitude / amp, 1.0, epsilon = 1e-5), "{} vs {amp}", o.amplitude);
    assert!((o.amplitude - 2.242653).abs() < 1e-5 && (o.frequency - 2.072201).abs() < 1e-5);
    // The simulation through lure_sim::simulate (which dispatches to the method of steps)
    // follows the same trajectory from y(0) = 1.
    let tr =
        lure_sim::simulate(&g, &e, &lure_sim::SimOptions { t_end: 20.0, y0: 1.0, dt: Some(0.5), ..Default::default() })
            .unwrap();
    let yr = rk4_delay(4.0, 1.0, &|x: f64| x.clamp(-1.0, 1.0), 1.0, 20.0, h);
    // The regular samples (located events are sampled too, between the fixed steps).
    for (t, yv) in tr.t.iter().zip(&tr.y).filter(|(t, _)| ((*t / 0.5) - (*t / 0.5).round()).abs() < 1e-9) {
        let i = (t / h).round() as usize;
        assert!(approx::abs_diff_eq!(*yv, yr[i], epsilon = 1e-5), "t = {t}: {yv} vs {}", yr[i]);
    }
}

/// A relay with dead zone (memoryless, discontinuous) before 2 e^{-0.5s}/(s+1): the method of
/// steps schedules the jumps of the applied input exactly; the independent integrator agrees.
#[test]
fn relay_with_dead_zone_and_dead_time_against_an_independent_integrator() {
    let g = Tf::new(&[2.0], &[1.0, 1.0]).unwrap().with_delay(0.5).unwrap();
    let e = Element::relay(1.0, 0.3, 0.0).unwrap();
    let p = lure_descfn::predict(&g, &e).unwrap();
    let lc = p.limit_cycles.iter().filter(|c| c.stable).max_by(|a, b| a.amplitude.total_cmp(&b.amplitude)).unwrap();
    let o = lure_orbit::delayed_orbit(&g, &e, lc.amplitude, lc.frequency, 300.0).unwrap().expect("an orbit");
    let h = 1e-4;
    let f = |x: f64| {
        if x > 0.3 {
            1.0
        } else if x < -0.3 {
            -1.0
        } else {
            0.0
        }
    };
    let y = rk4_delay(2.0, 0.5, &f, lc.amplitude, 150.0, h);
    let (period, amp) = steady(&y, h);
    // A jump at a sample of the fixed-step integrator costs it first order: 1e-4.
    assert!(approx::abs_diff_eq!(o.period / period, 1.0, epsilon = 2e-4), "{} vs {period}", o.period);
    assert!(approx::abs_diff_eq!(o.amplitude / amp, 1.0, epsilon = 2e-4), "{} vs {amp}", o.amplitude);
}

/// The exact switching conditions with the delay agree with the closed form (and so with the
/// simulation from rest) on e^{-s}/(s+1), with and without hysteresis.
#[test]
fn delayed_relay_conditions_match_the_closed_form() {
    for &h in &[0.0, 0.1] {
        let g = Tf::new(&[1.0], &[1.0, 1.0]).unwrap().with_delay(1.0).unwrap();
        let e = Element::relay(1.0, 0.0, h).unwrap();
        let a = 1.0 - (1.0 - h) * (-1.0f64).exp();
        let half = 1.0 + ((1.0 + a) / (1.0 - h)).ln();
        let o = lure_orbit::delayed_relay_conditions(&g, &e, std::f64::consts::PI / half * 1.05).unwrap().unwrap();
        assert!(approx::abs_diff_eq!(o.amplitude / a, 1.0, epsilon = 1e-10), "{} vs {a}", o.amplitude);
        approx::assert_abs_diff_eq!(o.period / (2.0 * half), 1.0, epsilon = 1e-12);
        assert!(o.stable);
        let s = delayed_relay_orbit(&g, &e, o.frequency, 300.0).unwrap().unwrap();
        approx::assert_abs_diff_eq!(s.fundamental_amplitude / o.fundamental_amplitude, 1.0, epsilon = 1e-5);
    }
}

/// The describing function calls every solution of a relay with dead time stable. The exact
/// conditions find that the higher ones are real orbits but unstable: started on the orbit
/// (with the switches in flight), the loop repeats the half-period to 1e-8 for the first
/// switches, then departs and ends on the fundamental oscillation.
#[test]
fn higher_relay_delay_orbits_exist_and_are_unstable() {
    let g = Tf::new(&[1.0], &[1.0, 1.0]).unwrap().with_delay(1.0).unwrap();
    let e = Element::relay(1.0, 0.0, 0.0).unwrap();
    let p = lure_descfn::predict(&g, &e).unwrap();
    let mut lcs = p.limit_cycles.clone();
    lcs.sort_by(|a, b| a.frequency.total_cmp(&b.frequency));
    assert!(lcs.iter().all(|c| c.stable), "the describing function calls them all stable");
    let second = &lcs[1];
    let o = lure_orbit::delayed_relay_conditions(&g, &e, second.frequency).unwrap().unwrap();
    assert!(!o.stable);
    // Near the describing function's second solution (w = 7.9787), as a true orbit should be.
    assert!(approx::abs_diff_eq!(o.frequency / second.frequency, 1.0, epsilon = 0.01), "{}", o.frequency);
    // Independent look: run the loop from the orbit itself.
    let tau = o.period / 2.0;
    let (lp, _) = lure_sim::switched::SwitchedLoop::relay_feedback(&g, 1.0, 0.0).unwrap();
    // Orbit state at the relay's switch (time -L): x(-L) = (-1)^j (Phi(u) xs + Gamma(u)), here
    // from the closed form of the first-order plant: y(t) = 1 + (y_s - 1) e^{-t} on [0, tau].
    let ys = o.state[0];
    let j = (-1.0 / tau).floor();
    let u = -1.0 - j * tau;
    let y_at = (1.0 + (ys - 1.0) * (-u).exp()) * if (j as i64).rem_euclid(2) == 0 { 1.0 } else { -1.0 };
    let applied = if (j as i64).rem_euclid(2) == 0 { 1.0 } else { -1.0 };
    let mut queue = Vec::new();
    let mut k = 0;
    while 1.0 - k as f64 * tau > 0.0 {
        queue.push((1.0 - k as f64 * tau, if k % 2 == 0 { 1.0 } else { -1.0 }));
        k += 1;
    }
    queue.sort_by(|a: &(f64, f64), b| a.0.total_cmp(&b.0));
    let mut opts = lure_sim::switched::SwitchedOptions::new(60.0);
    opts.dt = 1e-3;
    let tr = lp
        .simulate_with_history(
            &[y_at],
            Some(lure_sim::switched::RelayHistory { level: 1.0, applied, in_flight: &queue }),
            &opts,
        )
        .unwrap();
    let sw = &tr.switch_times;
    for i in 1..6 {
        assert!(
            approx::abs_diff_eq!((sw[i] - sw[i - 1]), tau, epsilon = 1e-8 * tau),
            "interval {i}: {}",
            sw[i] - sw[i - 1]
        );
    }
    let last = sw[sw.len() - 1] - sw[sw.len() - 2];
    let fundamental_half = 1.0 + (2.0 - (-1.0f64).exp()).ln();
    assert!(approx::abs_diff_eq!(last, fundamental_half, epsilon = 1e-6), "ends with half-period {last}");
}

/// RK4 on y'' = -y' + 2 B(e(t - 0.5)), e = -y, with the backlash as the play operator
/// u = clamp(u_prev, x - c, x + c) applied to the sampled delayed input and held over each
/// step (first order in h); at rest before 0 with e = -1 and u = -0.8.
fn backlash_reference(h: f64, t_end: f64) -> Vec<f64> {
    let steps = (t_end / h).round() as usize;
    let lag = (0.5 / h).round() as usize;
    let (mut y, mut v) = (vec![1.0; steps + 1], vec![0.0; steps + 1]);
    let mut ub: f64 = -0.8;
    for k in 0..steps {
        let ein = if k >= lag { -y[k - lag] } else { -1.0 };
        ub = ub.clamp(ein - 0.2, ein + 0.2);
        let f = |vv: f64| (vv, -vv + 2.0 * ub);
        let (a1, b1) = f(v[k]);
        let (a2, b2) = f(v[k] + 0.5 * h * b1);
        let (a3, b3) = f(v[k] + 0.5 * h * b2);
        let (a4, b4) = f(v[k] + h * b3);
        y[k + 1] = y[k] + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
        v[k + 1] = v[k] + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
    }
    y
}

/// Backlash (slope 1, gap 0.4) before 2 e^{-0.5s}/(s(s+1)): the method of steps switches the
/// element where its delayed input reverses or meets the far side of the gap. The reference
/// (RK4 with the play operator, first order in h: the differences at h = 1e-4 and 5e-5 were
/// 2.9e-3 and 1.4e-3) is extrapolated from h and h/2 (Richardson); the trajectory agrees to
/// 2e-4 over 60 s, and the orbit's period (5.0801) and amplitude to 2e-4.
#[test]
fn backlash_with_dead_time_against_an_independent_integrator() {
    let g = Tf::new(&[2.0], &[1.0, 1.0, 0.0]).unwrap().with_delay(0.5).unwrap();
    let e = Element::backlash(1.0, 0.4).unwrap();
    let tr =
        lure_sim::simulate(&g, &e, &lure_sim::SimOptions { t_end: 60.0, y0: 1.0, dt: Some(0.5), ..Default::default() })
            .unwrap();
    let h = 1e-4;
    let (y1, y2) = (backlash_reference(h, 60.0), backlash_reference(h / 2.0, 60.0));
    let mut worst = 0.0f64;
    for (t, yv) in tr.t.iter().zip(&tr.y).filter(|(t, _)| ((*t / 0.5) - (*t / 0.5).round()).abs() < 1e-9) {
        let k = (t / h).round() as usize;
        let reference = 2.0 * y2[2 * k] - y1[k];
        worst = worst.max((yv - reference).abs());
    }
    assert!(worst < 2e-4, "largest difference {worst}");
    let p = lure_descfn::predict(&g, &e).unwrap();
    let lc = p.limit_cycles.iter().filter(|c| c.stable).max_by(|a, b| a.amplitude.total_cmp(&b.amplitude)).unwrap();
    let o = lure_orbit::delayed_orbit(&g, &e, lc.amplitude, lc.frequency, 200.0).unwrap().expect("an orbit");
    // The approach to the orbit is slow (the period is still 5.13 at t = 60 s): the reference
    // runs to 400 s for it.
    let (h1, h2) = (2e-4, 1e-4);
    let (z1, z2) = (backlash_reference(h1, 400.0), backlash_reference(h2, 400.0));
    let (p1, a1) = steady(&z1, h1);
    let (p2, a2) = steady(&z2, h2);
    let (period, amp) = (2.0 * p2 - p1, 2.0 * a2 - a1);
    assert!(approx::abs_diff_eq!(o.period / period, 1.0, epsilon = 2e-4), "{} vs {period}", o.period);
    assert!(approx::abs_diff_eq!(o.amplitude / amp, 1.0, epsilon = 2e-4), "{} vs {amp}", o.amplitude);
}

/// An independent event-exact simulation of y' = -y + K v(t), v(t) = M * level(t - L), with a
/// three-level relay (dead zone d, hysteresis h) on e = -y: between events y is an exponential,
/// so each threshold crossing is found in closed form. `queue`: plant-input changes still in
/// flight (time, level); `level`: the relay's level now. Returns (relay switch times, y at
/// each, and the largest |y| since the second-to-last switch to +M).
fn three_level_events(
    (k, m): (f64, f64),
    (d, h, l): (f64, f64, f64),
    y0: f64,
    (applied, level): (f64, i8),
    queue: &[(f64, f64)],
    t_end: f64,
) -> (Vec<f64>, Vec<f64>, f64) {
    let mut q: std::collections::VecDeque<(f64, f64)> = queue.iter().copied().collect();
    let (mut t, mut y, mut v, mut lev) = (0.0f64, y0, applied, level);
    let (mut sw, mut ys) = (Vec::new(), Vec::new());
    let mut ups: Vec<usize> = Vec::new();
    let mut peaks: Vec<f64> = Vec::new();
    let mut peak = 0.0f64;
    while t < t_end && sw.len() < 100_000 {
        let yinf = k * m * v;
        // Relay thresholds in e from this level, as (e level, new relay level).
        let targets: Vec<(f64, i8)> = match lev {
            1 => vec![(d - h, 0)],
            -1 => vec![(h - d, 0)],
            _ => vec![(d + h, 1), (-(d + h), -1)],
        };
        let mut next = (q.front().map_or(f64::INFINITY, |p| p.0), None);
        for (c, nl) in targets {
            // y(s) = yinf + (y - yinf) e^{-(s - t)} = -c, travelling the right way: e rising
            // (y falling) to switch up, e falling (y rising) to switch down.
            let e_rising = yinf < y;
            if e_rising != (nl > lev) {
                continue;
            }
            let r = (y - yinf) / (-c - yinf);
            if r > 1.0 {
                let s = t + r.ln();
                if s < next.0 {
                    next = (s, Some(nl));
                }
            }
        }
        let s = next.0.min(t_end);
        // Track |y| (monotone between events, so the ends suffice).
        let y_new = yinf + (y - yinf) * (-(s - t)).exp();
        peak = peak.max(y.abs()).max(y_new.abs());
        (t, y) = (s, y_new);
        if s >= t_end {
            break;
        }
        match next.1 {
            Some(nl) => {
                lev = nl;
                sw.push(t);
                ys.push(y);
                if nl == 1 {
                    ups.push(sw.len() - 1);
                    peaks.push(peak);
                    peak = 0.0;
                }
                q.push_back((t + l, f64::from(nl)));
            }
            None => {
                if let Some((_, lv)) = q.pop_front() {
                    v = lv;
                }
            }
        }
    }
    let last_peak = peaks.last().copied().unwrap_or(peak).max(peak);
    (sw, ys, last_peak)
}

/// A relay with dead zone (d = 0.2, with and without hysteresis h = 0.02) before e^{-s}/(s+1)
/// has two describing-function cycles (A = 0.2167 unstable, 0.5195 stable for h = 0, both at
/// w = 2.0288). The exact three-level conditions with the delay find both true orbits; the
/// small one is 22 % smaller in amplitude and 16 % faster than predicted (A = 0.278384,
/// w = 2.360885). Checked independently: the conditions hold on the closed-form waveform of the
/// first-order plant, and an event-exact simulation of its own (exponentials, crossings in
/// closed form) started on the small orbit's past repeats its period to 1e-9, and with y(0)
/// moved by 1e-6 either way grows onto the large orbit (whose amplitude it reproduces to 1e-9)
/// or dies out: the small orbit is the unstable boundary between the two.
#[test]
fn three_level_relay_with_dead_time_stable_and_unstable_orbits() {
    let l = 1.0;
    let g = Tf::new(&[1.0], &[1.0, 1.0]).unwrap().with_delay(l).unwrap();
    let ss = Tf::new(&[1.0], &[1.0, 1.0]).unwrap().to_state_space().unwrap();
    for &(d, h) in &[(0.2, 0.0), (0.2, 0.02)] {
        let e = Element::relay(1.0, d, h).unwrap();
        let p = lure_descfn::predict(&g, &e).unwrap();
        let mut lcs = p.limit_cycles.clone();
        lcs.sort_by(|a, b| a.amplitude.total_cmp(&b.amplitude));
        assert_eq!(lcs.len(), 2, "{lcs:?}");
        assert!(!lcs[0].stable && lcs[1].stable);
        let small =
            lure_orbit::delayed_three_level_conditions(&g, &e, lcs[0].amplitude, lcs[0].frequency).unwrap().unwrap();
        let large =
            lure_orbit::delayed_three_level_conditions(&g, &e, lcs[1].amplitude, lcs[1].frequency).unwrap().unwrap();
        assert!(!small.stable && large.stable, "{small:?} {large:?}");
        if h == 0.0 {
            // Independently: scipy.optimize.fsolve on the first-order closed form of the two
            // conditions gives t1 = 0.43380269, t2 = 0.89688141, so w = pi/(t1 + t2) = 2.360885;
            // the peak |y| of that waveform is y at the plant's switch to 0, 0.278384.
            assert!((small.amplitude - 0.278384).abs() < 1e-6 && (small.frequency - 2.360885).abs() < 1e-6);
        }
        // exact_orbit dispatches there.
        let via = exact_orbit(&g, &e, lcs[0].amplitude, lcs[0].frequency, lcs[0].n, false).unwrap().unwrap();
        assert_eq!(via.period, small.period);
        // Closed form: over the half-period tau the input is +1 for t1, then 0; y_s = y(0).
        let tau = small.period / 2.0;
        let ys = ss.c[0] * small.state[0];
        let t1 = (1.0 - ys * (tau.exp() + 1.0)).ln();
        let y_at = |t: f64| {
            let j = (t / tau).floor();
            let u = t - j * tau;
            let v = if u <= t1 {
                1.0 + (ys - 1.0) * (-u).exp()
            } else {
                (1.0 + (ys - 1.0) * (-t1).exp()) * (-(u - t1)).exp()
            };
            if (j as i64).rem_euclid(2) == 0 {
                v
            } else {
                -v
            }
        };
        assert!(approx::abs_diff_eq!(-y_at(-l), (d + h), epsilon = 1e-10), "{}", -y_at(-l));
        assert!(approx::abs_diff_eq!(-y_at(t1 - l), (d - h), epsilon = 1e-10), "{}", -y_at(t1 - l));
        // The relay's switches over (-L, 0) reach the plant over (0, L).
        let mut queue = Vec::new();
        for k in 0..4 {
            let base = -l + k as f64 * tau;
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            for (off, lv) in [(0.0, sign), (t1, 0.0)] {
                if base + off > -l && base + off < 0.0 {
                    queue.push((base + off + l, lv));
                }
            }
        }
        queue.sort_by(|a: &(f64, f64), b| a.0.total_cmp(&b.0));
        // The relay's level at 0 (input time), and the plant input at 0+.
        let level_at = |s: f64| -> i8 {
            let j = ((s + l) / tau).floor();
            let u = s + l - j * tau;
            let sign: i8 = if (j as i64).rem_euclid(2) == 0 { 1 } else { -1 };
            if u < t1 {
                sign
            } else {
                0
            }
        };
        let (sw, _, _) = three_level_events((1.0, 1.0), (d, h, l), ys, (1.0, level_at(0.0)), &queue, 4.0 * tau);
        // On the orbit: relay switches every t1 or t2, repeating with the period.
        for i in 4..sw.len() {
            assert!(
                approx::abs_diff_eq!((sw[i] - sw[i - 4]), 2.0 * tau, epsilon = 1e-9),
                "switch {i}: {}",
                sw[i] - sw[i - 4]
            );
        }
        let (sw_up, _, peak) =
            three_level_events((1.0, 1.0), (d, h, l), ys * (1.0 - 1e-6), (1.0, level_at(0.0)), &queue, 400.0);
        assert!(approx::abs_diff_eq!(peak / large.amplitude, 1.0, epsilon = 1e-9), "{peak} vs {}", large.amplitude);
        assert!(sw_up.len() > 200);
        let (sw_down, _, _) =
            three_level_events((1.0, 1.0), (d, h, l), ys * (1.0 + 1e-6), (1.0, level_at(0.0)), &queue, 400.0);
        assert!(sw_down.last().copied().unwrap_or(0.0) < 100.0, "dies out: last switch {:?}", sw_down.last());
    }
}

/// e(theta) from harmonic-balance coefficients E_k (odd k): Re sum E_k e^{ik theta}, and its
/// theta-derivative.
fn waveform(c: &[num_complex::Complex64], theta: f64) -> (f64, f64) {
    c.iter().enumerate().fold((0.0, 0.0), |(v, d), (j, cj)| {
        let k = (2 * j + 1) as f64;
        let p = cj * num_complex::Complex64::from_polar(1.0, k * theta);
        (v + p.re, d - k * p.im)
    })
}

/// RK4 on y'' + a1 y' + a0 y = K f(e(t - L)), e = -y, from a given past e(s), s <= 0, and
/// (y, y') at 0; the delayed value linearly interpolated in the stored samples once t - L >= 0.
fn rk4_second_order(
    (k, a1, a0): (f64, f64, f64),
    l: f64,
    f: &dyn Fn(f64) -> f64,
    past: &dyn Fn(f64) -> f64,
    y0: (f64, f64),
    t_end: f64,
    h: f64,
) -> Vec<f64> {
    let n = (t_end / h).round() as usize;
    let (mut y, mut v) = (vec![y0.0; n + 1], vec![y0.1; n + 1]);
    let delayed = |y: &[f64], i: f64| -> f64 {
        let s = i * h - l;
        if s < 0.0 {
            return past(s);
        }
        let j = s / h;
        let (a, frac) = (j.floor() as usize, j - j.floor());
        -(y[a] + frac * (y[(a + 1).min(y.len() - 1)] - y[a]))
    };
    for i in 0..n {
        let fi = i as f64;
        let rhs = |yy: f64, vv: f64, ii: f64, ys: &[f64]| (vv, -a1 * vv - a0 * yy + k * f(delayed(ys, ii)));
        let (p1, q1) = rhs(y[i], v[i], fi, &y);
        let (p2, q2) = rhs(y[i] + 0.5 * h * p1, v[i] + 0.5 * h * q1, fi + 0.5, &y);
        let (p3, q3) = rhs(y[i] + 0.5 * h * p2, v[i] + 0.5 * h * q2, fi + 0.5, &y);
        let (p4, q4) = rhs(y[i] + h * p3, v[i] + h * q3, fi + 1.0, &y);
        y[i + 1] = y[i] + h / 6.0 * (p1 + 2.0 * p2 + 2.0 * p3 + p4);
        v[i + 1] = v[i] + h / 6.0 * (q1 + 2.0 * q2 + 2.0 * q3 + q4);
    }
    y
}

/// A dead zone (slope 1, half-width 0.5) before 3 e^{-0.5 s}/(s(s+1)): the describing function
/// predicts one cycle, unstable (A = 2.2270, w = 1.3065): a disturbance above it grows, below it
/// dies out in the dead zone. No simulation converges to it; harmonic balance with up to 128 odd
/// harmonics finds it at A = 2.179273, w = 1.299916 (the describing function is 2.2 % and 0.5 %
/// off). Checked independently by RK4 on y'' + y' = 3 f(e(t - 0.5)) from the balance's own
/// past: it follows the waveform over the first period to 1e-6, and started 1e-4 above or below
/// it grows away or dies out, so the orbit is the threshold between the two.
#[test]
fn harmonic_balance_finds_the_unstable_dead_zone_cycle_with_dead_time() {
    let (k, l, d) = (3.0, 0.5, 0.5);
    let g = Tf::new(&[k], &[1.0, 1.0, 0.0]).unwrap().with_delay(l).unwrap();
    let e = Element::deadzone(1.0, d).unwrap();
    let p = lure_descfn::predict(&g, &e).unwrap();
    assert_eq!(p.limit_cycles.len(), 1);
    let lc = &p.limit_cycles[0];
    assert!(!lc.stable);
    let b = lure_orbit::harmonic_balance(&g, &e, lc.amplitude, lc.frequency).unwrap().expect("a balance");
    let o = &b.orbit;
    assert!(!o.stable);
    assert!((o.amplitude - 2.179273).abs() < 1e-6 && (o.frequency - 1.299916).abs() < 1e-6, "{o:?}");
    assert!(b.truncation < 1e-8 && b.deviation < 1e-6, "{} {}", b.truncation, b.deviation);
    // exact_orbit uses it for the unstable prediction.
    let via = exact_orbit(&g, &e, lc.amplitude, lc.frequency, lc.n, false).unwrap().unwrap();
    assert_eq!(via.amplitude, o.amplitude);
    let dz = move |x: f64| {
        if x > d {
            x - d
        } else if x < -d {
            x + d
        } else {
            0.0
        }
    };
    let w = o.frequency;
    let h = 1e-4;
    let run = |scale: f64, t_end: f64| {
        let past = |s: f64| scale * waveform(&b.coefficients, w * s).0;
        let (e0, de0) = waveform(&b.coefficients, 0.0);
        rk4_second_order((k, 1.0, 0.0), l, &dz, &past, (-scale * e0, -scale * w * de0), t_end, h)
    };
    let y = run(1.0, o.period);
    for (i, yv) in y.iter().enumerate() {
        let ev = waveform(&b.coefficients, w * i as f64 * h).0;
        assert!((yv + ev).abs() < 1e-6 * o.amplitude, "t = {}: {} vs {}", i as f64 * h, -yv, ev);
    }
    // The public run from the balance follows the waveform too (method of steps), and departs
    // upwards from 1 % above.
    let tr = lure_orbit::run_from_balance(&g, &e, &b, 1.0, (o.period, o.period / 200.0)).unwrap();
    for (t, ev) in tr.t.iter().zip(&tr.e) {
        assert!(approx::abs_diff_eq!(*ev, waveform(&b.coefficients, w * t).0, epsilon = 1e-6 * o.amplitude), "t = {t}");
    }
    let above = lure_orbit::run_from_balance(&g, &e, &b, 1.01, (8.0 * o.period, o.period / 200.0)).unwrap();
    assert!(above.e.iter().fold(0.0f64, |a, v| a.max(v.abs())) > 1.2 * o.amplitude);
    assert!(matches!(
        lure_orbit::run_from_balance(&g, &e, &b, 0.0, (1.0, 0.1)),
        Err(OrbitError::InvalidOption { field: "scale", .. })
    ));
    let t_end = 15.0 * o.period;
    let n_last = (o.period / h) as usize;
    let last_peak = |y: &[f64]| y[y.len() - n_last..].iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let up = run(1.0 + 1e-4, t_end);
    let down = run(1.0 - 1e-4, t_end);
    assert!(last_peak(&up) > 1.05 * o.amplitude, "above: {}", last_peak(&up));
    assert!(last_peak(&down) < 0.95 * o.amplitude, "below: {}", last_peak(&down));
}

/// On a stable cycle (examples/delay-saturation.toml) the harmonic balance and the method of
/// steps, two independent computations, give the same orbit: amplitude and frequency to 2e-6
/// (the balance's truncation estimate at 128 harmonics of a first-order plant is 1e-6).
#[test]
fn harmonic_balance_agrees_with_the_method_of_steps_on_a_stable_cycle() {
    let g = Tf::new(&[4.0], &[1.0, 1.0]).unwrap().with_delay(1.0).unwrap();
    let e = Element::saturation(1.0, 1.0).unwrap();
    let b = lure_orbit::harmonic_balance(&g, &e, 2.169187, 2.028758).unwrap().expect("a balance");
    let s = lure_orbit::delayed_orbit(&g, &e, 2.169187, 2.028758, 300.0).unwrap().expect("an orbit");
    assert!(b.orbit.stable);
    assert!(
        approx::abs_diff_eq!(b.orbit.amplitude / s.amplitude, 1.0, epsilon = 2e-6),
        "{} vs {}",
        b.orbit.amplitude,
        s.amplitude
    );
    assert!(
        approx::abs_diff_eq!(b.orbit.frequency / s.frequency, 1.0, epsilon = 2e-6),
        "{} vs {}",
        b.orbit.frequency,
        s.frequency
    );
    assert!(
        approx::abs_diff_eq!(b.orbit.fundamental_amplitude / s.fundamental_amplitude, 1.0, epsilon = 1e-5),
        "{} vs {}",
        b.orbit.fundamental_amplitude,
        s.fundamental_amplitude
    );
    assert!(b.truncation < 2e-6);
}

/// A quantiser (step 0.5) before 4 e^{-0.5 s}/(s+1)^2: the describing function gives an
/// unstable cycle (A = 0.2998, w = 1.9204) below a stable one (A = 0.4530). Harmonic balance,
/// with the jumps of the quantiser in its Jacobian as J/|e'| at each crossing, finds the true
/// unstable orbit at A = 0.260132, w = 1.751730 (13 % and 9 % off the prediction) and the stable
/// one at the amplitude and frequency the converged simulation gives, to 1e-6. RK4 from the
/// unstable orbit's own past, started 1e-3 above or below, ends on the stable orbit or at rest.
#[test]
fn harmonic_balance_with_jumps_finds_the_unstable_quantiser_cycle() {
    let (k, l, q) = (4.0, 0.5, 0.5);
    let g = Tf::new(&[k], &[1.0, 2.0, 1.0]).unwrap().with_delay(l).unwrap();
    let e = Element::quantizer(q).unwrap();
    let p = lure_descfn::predict(&g, &e).unwrap();
    let mut lcs = p.limit_cycles.clone();
    lcs.sort_by(|a, b| a.amplitude.total_cmp(&b.amplitude));
    assert_eq!(lcs.len(), 2);
    assert!(!lcs[0].stable && lcs[1].stable);
    let small = lure_orbit::harmonic_balance(&g, &e, lcs[0].amplitude, lcs[0].frequency).unwrap().expect("a balance");
    let large = lure_orbit::harmonic_balance(&g, &e, lcs[1].amplitude, lcs[1].frequency).unwrap().expect("a balance");
    assert!(!small.orbit.stable && large.orbit.stable);
    assert!((small.orbit.amplitude - 0.260132).abs() < 1e-5 && (small.orbit.frequency - 1.751730).abs() < 1e-5);
    let sim = lure_orbit::delayed_orbit(&g, &e, lcs[1].amplitude, lcs[1].frequency, 300.0).unwrap().unwrap();
    assert!(
        approx::abs_diff_eq!(large.orbit.amplitude / sim.amplitude, 1.0, epsilon = 1e-6),
        "{} vs {}",
        large.orbit.amplitude,
        sim.amplitude
    );
    approx::assert_abs_diff_eq!(large.orbit.frequency / sim.frequency, 1.0, epsilon = 1e-6);
    let quant = move |x: f64| q * (x / q).round();
    let w = small.orbit.frequency;
    let h = 1e-4;
    let run = |scale: f64, t_end: f64| {
        let past = |s: f64| scale * waveform(&small.coefficients, w * s).0;
        let (e0, de0) = waveform(&small.coefficients, 0.0);
        rk4_second_order((k, 2.0, 1.0), l, &quant, &past, (-scale * e0, -scale * w * de0), t_end, h)
    };
    let t_end = 40.0 * small.orbit.period;
    let n_last = (sim.period / h) as usize;
    let last_peak = |y: &[f64]| y[y.len() - n_last..].iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let up = run(1.0 + 1e-3, t_end);
    let down = run(1.0 - 1e-3, t_end);
    // Fixed-step RK4 with jumps between its steps is first order: 1e-3 of the amplitude.
    assert!(
        approx::abs_diff_eq!(last_peak(&up) / sim.amplitude, 1.0, epsilon = 1e-3),
        "above: {} vs {}",
        last_peak(&up),
        sim.amplitude
    );
    assert!(last_peak(&down) < 1e-3, "below: {}", last_peak(&down));
}

/// A quantiser (step 0.5) before 5 e^{-0.5 s}/(s+1)^2 diverges (|G| = 1.067 at the phase
/// crossover, and the quantiser's gain tends to 1). The method of steps once watched only the
/// breakpoints within 100 times the starting size: beyond that the input was held between
/// delays, and a spurious periodic orbit of amplitude 389 appeared. It now follows the growth,
/// checked against RK4 to 1e-3 of the peak over t <= 160 (|y| beyond 500).
#[test]
fn method_of_steps_follows_a_quantiser_loop_beyond_its_first_breakpoints() {
    let g = Tf::new(&[5.0], &[1.0, 2.0, 1.0]).unwrap().with_delay(0.5).unwrap();
    let e = Element::quantizer(0.5).unwrap();
    let t_end = 160.0;
    let tr = lure_sim::simulate(&g, &e, &lure_sim::SimOptions { t_end, y0: 1.3, dt: Some(0.5), ..Default::default() })
        .unwrap();
    let h = 1e-4;
    let y = rk4_second_order((5.0, 2.0, 1.0), 0.5, &|x: f64| 0.5 * (x / 0.5).round(), &|_| -1.3, (1.3, 0.0), t_end, h);
    let peak = y.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(peak > 500.0, "{peak}");
    for (t, yv) in tr.t.iter().zip(&tr.y).filter(|(t, _)| ((*t / 0.5) - (*t / 0.5).round()).abs() < 1e-9) {
        let i = (t / h).round() as usize;
        assert!(approx::abs_diff_eq!(*yv, y[i], epsilon = 1e-3 * peak), "t = {t}: {yv} vs {}", y[i]);
    }
    // The orbit search from the describing function's outer prediction finds none.
    assert!(lure_orbit::delayed_orbit(&g, &e, 1.2525587, 1.9203777, 300.0).unwrap().is_none());
}

/// Backlash (slope 1, gap 0.5) before 2 e^{-0.5 s}/(s(s+1)): harmonic balance with the hold term
/// (the held output depends on e at its maximum) and the method of steps, two independent
/// computations, give the same stable orbit: amplitude 5.006269 and frequency 1.236819 to 1e-8
/// (the describing function: 4.9712 at 1.2364). The describing function's small cycle
/// (A = 0.2968, w = 0.3697, called unstable) has no balance near it: the residual stalls at
/// 1.7e-2, and `exact_orbit` reports none.
#[test]
fn harmonic_balance_with_backlash_agrees_with_the_method_of_steps() {
    let g = Tf::new(&[2.0], &[1.0, 1.0, 0.0]).unwrap().with_delay(0.5).unwrap();
    let e = Element::backlash(1.0, 0.5).unwrap();
    let p = lure_descfn::predict(&g, &e).unwrap();
    let mut lcs = p.limit_cycles.clone();
    lcs.sort_by(|a, b| a.amplitude.total_cmp(&b.amplitude));
    assert_eq!(lcs.len(), 2);
    let b = lure_orbit::harmonic_balance(&g, &e, lcs[1].amplitude, lcs[1].frequency).unwrap().expect("a balance");
    let s = lure_orbit::delayed_orbit(&g, &e, lcs[1].amplitude, lcs[1].frequency, 300.0).unwrap().expect("an orbit");
    assert!(b.orbit.stable);
    assert!(
        approx::abs_diff_eq!(b.orbit.amplitude / s.amplitude, 1.0, epsilon = 1e-8),
        "{} vs {}",
        b.orbit.amplitude,
        s.amplitude
    );
    assert!(
        approx::abs_diff_eq!(b.orbit.frequency / s.frequency, 1.0, epsilon = 1e-8),
        "{} vs {}",
        b.orbit.frequency,
        s.frequency
    );
    assert!((b.orbit.amplitude - 5.006269).abs() < 1e-6 && b.deviation < 1e-6);
    assert!(lure_orbit::harmonic_balance(&g, &e, lcs[0].amplitude, lcs[0].frequency).unwrap().is_none());
    assert!(exact_orbit(&g, &e, lcs[0].amplitude, lcs[0].frequency, lcs[0].n, false).unwrap().is_none());
}

/// An element without odd symmetry, the saturation sat(x) + 0.25|sat(x)| (limits +1.25 and
/// -0.75), before 4 e^{-s}/(s+1): the orbit has a bias and even harmonics, so the balance keeps
/// every harmonic (up to 128) and the mean. It agrees with the method of steps on the stable
/// cycle: amplitude (half peak-to-peak) to 1e-6, frequency to 1e-8; the bias of e is -0.41216
/// (the describing function, which assumes none, says A = 2.1692 at w = 2.0288).
#[test]
fn harmonic_balance_with_a_bias_for_an_element_without_odd_symmetry() {
    let g = Tf::new(&[4.0], &[1.0, 1.0]).unwrap().with_delay(1.0).unwrap();
    let e = Element::custom("sat(x) + 0.25*abs(sat(x))").unwrap();
    assert!(!e.is_odd());
    let b = lure_orbit::harmonic_balance(&g, &e, 2.169187, 2.028758).unwrap().expect("a balance");
    let s = lure_orbit::delayed_orbit(&g, &e, 2.169187, 2.028758, 300.0).unwrap().expect("an orbit");
    assert!(b.orbit.stable);
    assert!(
        approx::abs_diff_eq!(b.orbit.amplitude / s.amplitude, 1.0, epsilon = 1e-6),
        "{} vs {}",
        b.orbit.amplitude,
        s.amplitude
    );
    assert!(
        approx::abs_diff_eq!(b.orbit.frequency / s.frequency, 1.0, epsilon = 1e-8),
        "{} vs {}",
        b.orbit.frequency,
        s.frequency
    );
    assert!((0.5 * b.coefficients[0].re + 0.41216).abs() < 1e-4, "bias {}", 0.5 * b.coefficients[0].re);
    // The bias is the mean of e over the last period of a simulation from rest too
    // (trapezoidal on 4000 samples plus the located events).
    let tr = lure_sim::simulate(
        &g,
        &e,
        &lure_sim::SimOptions {
            t_end: 200.0 * s.period,
            y0: 2.169187,
            dt: Some(s.period / 4000.0),
            ..Default::default()
        },
    )
    .unwrap();
    let t_end = *tr.t.last().unwrap();
    let pts: Vec<(f64, f64)> =
        tr.t.iter().zip(&tr.e).filter(|(t, _)| **t >= t_end - s.period - 1e-12).map(|(t, e)| (*t, *e)).collect();
    let integral: f64 = pts.windows(2).map(|w| 0.5 * (w[1].0 - w[0].0) * (w[0].1 + w[1].1)).sum();
    let mean = integral / (pts[pts.len() - 1].0 - pts[0].0);
    assert!(
        approx::abs_diff_eq!(mean, 0.5 * b.coefficients[0].re, epsilon = 1e-4),
        "{mean} vs {}",
        0.5 * b.coefficients[0].re
    );
}

/// With a long delay a perturbation comes back only once per delay. e^{-5s}/(s+1) under a relay:
/// the describing-function solution near 60 rad/s has a period of 0.1 s, so 40 periods are less
/// than one delay, and a stability test that watched only those saw the plant run open loop
/// (the perturbation decaying with the plant's own pole) and called the orbit stable. Watched
/// over 8 and more delays, it is unstable, as the lower ones are; an independent simulation
/// (scheduled relay switches) started on it departs from its half-period.
#[test]
fn long_delay_orbits_are_judged_over_many_delays() {
    let l = 5.0;
    let g = Tf::new(&[1.0], &[1.0, 1.0]).unwrap().with_delay(l).unwrap();
    let e = Element::relay(1.0, 0.0, 0.0).unwrap();
    let p = lure_descfn::predict(&g, &e).unwrap();
    let lc =
        p.limit_cycles.iter().min_by(|a, b| (a.frequency - 60.0).abs().total_cmp(&(b.frequency - 60.0).abs())).unwrap();
    assert!(lc.stable, "the describing function calls it stable");
    let o = lure_orbit::delayed_relay_conditions(&g, &e, lc.frequency).unwrap().unwrap();
    assert!(2.0 * std::f64::consts::PI / o.frequency * 40.0 < l);
    assert!(!o.stable, "{o:?}");
    // The fundamental is stable.
    let low = p.limit_cycles.iter().min_by(|a, b| a.frequency.total_cmp(&b.frequency)).unwrap();
    assert!(lure_orbit::delayed_relay_conditions(&g, &e, low.frequency).unwrap().unwrap().stable);
    // Independent look: the switched simulator started on the orbit (y(t) = 1 + (y_s - 1)e^{-t}
    // after the plant's switch to +1), with the switches of the last delay in flight.
    let tau = o.period / 2.0;
    let ys = o.state[0];
    let j = (-l / tau).floor();
    let u = -l - j * tau;
    let sign = |j: f64| if (j as i64).rem_euclid(2) == 0 { 1.0 } else { -1.0 };
    let y_at = (1.0 + (ys - 1.0) * (-u).exp()) * sign(j);
    let mut queue = Vec::new();
    let mut k = 0;
    while l - k as f64 * tau > 0.0 {
        queue.push((l - k as f64 * tau, if k % 2 == 0 { 1.0 } else { -1.0 }));
        k += 1;
    }
    queue.sort_by(|a: &(f64, f64), b| a.0.total_cmp(&b.0));
    let (lp, _) = lure_sim::switched::SwitchedLoop::relay_feedback(&g, 1.0, 0.0).unwrap();
    let mut opts = lure_sim::switched::SwitchedOptions::new(20.0 * l);
    opts.dt = 1e-3;
    let tr = lp
        .simulate_with_history(
            &[y_at * (1.0 + 1e-9)],
            Some(lure_sim::switched::RelayHistory { level: 1.0, applied: sign(j), in_flight: &queue }),
            &opts,
        )
        .unwrap();
    let sw = &tr.switch_times;
    let dev = |i: usize| ((sw[i] - sw[i - 1]) - tau).abs();
    assert!(dev(2) < 1e-6 * tau, "starts on the orbit: {}", dev(2));
    let worst = (sw.len() - 10..sw.len()).map(dev).fold(0.0f64, f64::max);
    assert!(worst > 1e-3 * tau, "departs: {worst}");
}

/// Saturation around 20e^{-2s}/(s+1): the describing function gives a cycle at every phase
/// crossover up to ~20 rad/s, the highest with a period of ~0.3 s, a seventh of the delay, so
/// the balance's past holds many periods (its breakpoint crossings are found over one period and
/// repeated; the unit test `past_crossings_repeat_every_period` checks them against a scan of the
/// whole delay). The balance exists and the method of steps from its past repeats it.
#[test]
fn harmonic_balance_with_many_periods_inside_the_delay() {
    let g = Tf::new(&[20.0], &[1.0, 1.0]).unwrap().with_delay(2.0).unwrap();
    let e = Element::saturation(1.0, 1.0).unwrap();
    let p = lure_descfn::predict(&g, &e).unwrap();
    let lc = p.limit_cycles.iter().max_by(|a, b| a.frequency.total_cmp(&b.frequency)).unwrap();
    assert!(std::f64::consts::TAU / lc.frequency < 2.0 / 6.0, "w = {}", lc.frequency);
    let b = lure_orbit::harmonic_balance(&g, &e, lc.amplitude, lc.frequency).unwrap().expect("a balance");
    assert!(b.truncation < 1e-5 && b.deviation < 1e-5, "{} {}", b.truncation, b.deviation);
    // The run from the balance's past follows its waveform over a period.
    let o = &b.orbit;
    let tr = lure_orbit::run_from_balance(&g, &e, &b, 1.0, (o.period, o.period / 100.0)).unwrap();
    for (t, ev) in tr.t.iter().zip(&tr.e) {
        assert!(
            approx::abs_diff_eq!(*ev, waveform(&b.coefficients, o.frequency * t).0, epsilon = 1e-5 * o.amplitude),
            "t = {t}"
        );
    }
}
