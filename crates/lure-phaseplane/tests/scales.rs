//! The portrait does not depend on the field's time scale or on the window's scale. Reference:
//! Van der Pol, mu = 1, by SciPy 1.17.1 shooting on x2 = 0 (`solve_ivp(DOP853, rtol=1e-13,
//! atol=1e-15)`, Brent on the return map): period 6.66328685932312, half-ranges
//! 2.00861986087484 (x1) and 2.67844147960698 (x2), Floquet multiplier
//! exp(-7.058932808799) = 8.59695063604e-4 (the published period is 6.663286859323130).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;
use common::*;
use lure_phaseplane::*;

const T: f64 = 6.663_286_859_323_12;
const A1: f64 = 2.008_619_860_874_84;
const A2: f64 = 2.678_441_479_606_98;
const MU: f64 = 8.596_950_636_04e-4;

/// x1' = c x2 / s * s, ...: Van der Pol with time scaled by 1/c and amplitude by s.
fn vdp(c: f64, s: f64) -> (ExprSystem, Window) {
    let sys = ExprSystem::parse(&format!("{c}*x2"), &format!("{c}*((1 - (x1/{s})^2)*x2 - x1)")).unwrap();
    (sys, w([-4.0 * s, 4.0 * s], [-4.0 * s, 4.0 * s]))
}

fn points(p: &Portrait) -> usize {
    p.trajectories.iter().chain(&p.separatrices).map(|t| t.x.len()).sum()
}

#[test]
fn van_der_pol_at_every_time_and_amplitude_scale() {
    // Before: x 1000 took 33 s and 2.7 GB (a fixed 20 s horizon: 3 000 periods per trajectory),
    // x 0.001 found no cycle, the 1e-6 amplitude four copies of it.
    let opts = PortraitOptions { trajectories: 16, ..Default::default() };
    let (sys, win) = vdp(1.0, 1.0);
    let t0 = std::time::Instant::now();
    let base = portrait(&sys, &win, &opts).unwrap();
    let t_base = t0.elapsed().as_secs_f64();
    let n_base = points(&base);
    for (c, s) in [(1.0, 1.0), (1e-3, 1.0), (1e3, 1.0), (1.0, 1e-6), (1.0, 1e4)] {
        let (sys, win) = vdp(c, s);
        let t0 = std::time::Instant::now();
        let p = portrait(&sys, &win, &opts).unwrap();
        let dt = t0.elapsed().as_secs_f64();
        assert_eq!(p.equilibria.points.len(), 1);
        assert_eq!(p.equilibria.points[0].kind, Kind::UnstableFocus);
        assert!(p.families.is_empty() && p.unverified_orbits.is_empty(), "c {c} s {s}");
        assert_eq!(
            p.limit_cycles.len(),
            1,
            "c {c}, s {s}: {:?}",
            p.limit_cycles.iter().map(|l| l.period).collect::<Vec<_>>()
        );
        let lc = &p.limit_cycles[0];
        assert!(lc.stable);
        assert!(approx::abs_diff_eq!(lc.period * c / T, 1.0, epsilon = 1e-9), "c {c} s {s}: {}", lc.period);
        assert!(
            approx::abs_diff_eq!(lc.amplitude[0] / (s * A1), 1.0, epsilon = 1e-7),
            "c {c} s {s}: {:?}",
            lc.amplitude
        );
        assert!(
            approx::abs_diff_eq!(lc.amplitude[1] / (s * A2), 1.0, epsilon = 1e-7),
            "c {c} s {s}: {:?}",
            lc.amplitude
        );
        assert!(approx::abs_diff_eq!(lc.multiplier / MU, 1.0, epsilon = 1e-7), "c {c} s {s}: {}", lc.multiplier);
        // The same work at every scale: the drawn trajectories store about as many points (the
        // horizon is 20 time scales, not 20 s), and the run takes about as long.
        approx::assert_abs_diff_eq!(p.time_scale * c, base.time_scale, epsilon = 1e-9 * base.time_scale);
        let n = points(&p);
        assert!(n < 2 * n_base && 2 * n > n_base, "c {c} s {s}: {n} points, {n_base} unscaled");
        assert!(dt < 3.0 * t_base + 1.0, "c {c} s {s}: {dt} s, unscaled {t_base} s");
    }
}

#[test]
fn van_der_pol_reversed_is_unstable() {
    // Time reversed: the same orbit, multiplier 1/MU.
    let sys = ExprSystem::parse("-x2", "x1 + (x1^2 - 1)*x2").unwrap();
    let win = w([-3.0, 3.0], [-3.0, 3.0]);
    let eq = equilibria(&sys, &win).unwrap();
    let co = closed_orbits(&sys, &win, &eq, time_scale(&sys, &win, &eq)).unwrap();
    assert_eq!(co.limit_cycles.len(), 1);
    let lc = &co.limit_cycles[0];
    assert!(!lc.stable && (lc.period / T - 1.0).abs() < 1e-9 && (lc.multiplier * MU - 1.0).abs() < 1e-7);
}
