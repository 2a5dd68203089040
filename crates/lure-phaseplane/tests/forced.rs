//! Periodic orbits of periodically forced planar systems, against independent references:
//! closed forms (the linear forced oscillator), a hand-written fixed-step RK4 integrator, the
//! harmonic-balance approximation and Liouville's formula.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use approx::{assert_abs_diff_eq, assert_relative_eq};
use lure_phaseplane::{
    check_periodic, forced_portrait, ExprSystem, ForcedOptions, ForcedOrbit, ForcedStability, PhaseError, Window,
};
use num_complex::Complex64;
use std::f64::consts::PI;

/// Classical RK4 with `n` fixed steps over `[t0, t0 + dt]` for $\dot x = f(t, x)$ — an
/// integrator independent of lure-ode's Dormand–Prince.
fn rk4(f: &dyn Fn(f64, [f64; 2]) -> [f64; 2], t0: f64, x0: [f64; 2], dt: f64, n: usize) -> [f64; 2] {
    let h = dt / n as f64;
    let mut x = x0;
    for i in 0..n {
        let t = t0 + i as f64 * h;
        let add = |x: [f64; 2], k: [f64; 2], s: f64| [x[0] + s * k[0], x[1] + s * k[1]];
        let k1 = f(t, x);
        let k2 = f(t + 0.5 * h, add(x, k1, 0.5 * h));
        let k3 = f(t + 0.5 * h, add(x, k2, 0.5 * h));
        let k4 = f(t + h, add(x, k3, h));
        for c in 0..2 {
            x[c] += h / 6.0 * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c]);
        }
    }
    x
}

fn of_k(orbits: &[ForcedOrbit], k: usize) -> Vec<&ForcedOrbit> {
    orbits.iter().filter(|o| o.k == k).collect()
}

/// The moduli sorted, for comparing multiplier sets.
fn sorted_pair(mu: [Complex64; 2]) -> [Complex64; 2] {
    if (mu[0].re, mu[0].im) <= (mu[1].re, mu[1].im) {
        mu
    } else {
        [mu[1], mu[0]]
    }
}

/// $\ddot x + \delta\dot x + \omega_0^2 x = B\cos\omega t$ with $\omega_0 = 2$ (not the unit
/// oscillator) on a non-square window: the periodic response is
/// $x = A\cos(\omega t - \varphi)$, $A = B/\sqrt{(\omega_0^2 - \omega^2)^2 + (\delta\omega)^2}$,
/// $\tan\varphi = \delta\omega/(\omega_0^2 - \omega^2)$, and the multipliers are
/// $e^{\lambda T}$ for the eigenvalues $\lambda = -\delta/2 \pm j\sqrt{\omega_0^2 - \delta^2/4}$.
fn linear_case(delta: f64) -> (ForcedOrbit, usize) {
    let (w0sq, b, omega) = (4.0, 2.0, 1.7);
    let sys = ExprSystem::parse("x2", &format!("-({delta})*x2 - {w0sq}*x1 + {b}*cos({omega}*t)")).unwrap();
    let w = Window::new([-3.0, 3.0], [-6.0, 6.0]).unwrap();
    let opts =
        ForcedOptions { grid: 3, simulation_grid: 2, transient_periods: 40, section_periods: 5, ..Default::default() };
    let p = forced_portrait(&sys, omega, &w, &opts).unwrap();
    assert_eq!(p.orbits.len(), 1, "a linear system has one periodic orbit (period T, not also 2T, 3T): {:?}", p.orbits);
    let o = p.orbits[0].clone();
    assert_eq!(o.k, 1);
    let a = b / ((w0sq - omega * omega).powi(2) + (delta * omega).powi(2)).sqrt();
    let phi = (delta * omega).atan2(w0sq - omega * omega);
    assert_abs_diff_eq!(o.points[0][0], a * phi.cos(), epsilon = 1e-9);
    assert_abs_diff_eq!(o.points[0][1], a * omega * phi.sin(), epsilon = 1e-9);
    assert_relative_eq!(o.amplitude[0], a, max_relative = 1e-7);
    assert_relative_eq!(o.amplitude[1], a * omega, max_relative = 1e-7);
    let t = 2.0 * PI / omega;
    let im = (w0sq - delta * delta / 4.0).sqrt();
    let want =
        sorted_pair([(Complex64::new(-delta / 2.0, im) * t).exp(), (Complex64::new(-delta / 2.0, -im) * t).exp()]);
    let got = sorted_pair(o.multipliers);
    for i in 0..2 {
        assert_abs_diff_eq!(got[i].re, want[i].re, epsilon = 1e-8);
        assert_abs_diff_eq!(got[i].im, want[i].im, epsilon = 1e-8);
    }
    assert!(o.isolated);
    assert!(o.residual < 1e-9);
    (o, p.escaped)
}

#[test]
fn linear_forced_oscillator_matches_the_closed_form() {
    let (o, escaped) = linear_case(0.3);
    assert_eq!(o.stability, ForcedStability::Stable);
    assert_eq!(escaped, 0);
}

#[test]
fn negatively_damped_linear_oscillator_has_an_unstable_periodic_orbit() {
    // delta < 0: the same closed form, |mu| = exp(-delta T / 2) > 1; long simulations grow.
    let (o, escaped) = linear_case(-0.2);
    assert_eq!(o.stability, ForcedStability::Unstable);
    assert!(escaped > 0, "growing oscillations leave the window");
}

#[test]
fn undamped_linear_oscillator_gets_no_stability_verdict() {
    // delta = 0 (conservative): |mu| = 1 exactly, so linear stability cannot decide.
    let (o, _) = linear_case(0.0);
    assert_eq!(o.stability, ForcedStability::Undecided);
}

/// The hardening Duffing oscillator of `examples/duffing-hardening.toml`.
const HARD: (f64, f64, f64, f64, f64) = (0.1, 1.0, 1.0, 0.5, 1.6);

#[test]
fn duffing_period_one_orbits_return_under_an_independent_rk4() {
    let (d, al, be, b, om) = HARD;
    let sys = ExprSystem::parse("x2", &format!("-{d}*x2 - {al}*x1 - {be}*x1^3 + {b}*cos({om}*t)")).unwrap();
    let w = Window::new([-3.0, 3.0], [-4.0, 4.0]).unwrap();
    let p = forced_portrait(&sys, om, &w, &ForcedOptions::default()).unwrap();
    let ones = of_k(&p.orbits, 1);
    assert_eq!(ones.len(), 3, "two stable responses and a saddle: {:?}", p.orbits);
    let t = 2.0 * PI / om;
    let f = |t: f64, x: [f64; 2]| [x[1], -d * x[1] - al * x[0] - be * x[0].powi(3) + b * (om * t).cos()];
    for o in &ones {
        let x0 = o.points[0];
        let x1 = rk4(&f, 0.0, x0, t, 20_000);
        let r = (x1[0] - x0[0]).hypot(x1[1] - x0[1]);
        assert!(r <= 1e-8, "RK4 return residual {r} from {x0:?}");
        // Liouville: det M = exp(-delta T), the trace of the Jacobian being -delta.
        let det = o.multipliers[0] * o.multipliers[1];
        assert_abs_diff_eq!(det.re, (-d * t).exp(), epsilon = 1e-9);
    }
    let stable: Vec<_> = ones.iter().filter(|o| o.stability == ForcedStability::Stable).collect();
    let saddle: Vec<_> = ones.iter().filter(|o| o.stability == ForcedStability::Saddle).collect();
    assert_eq!((stable.len(), saddle.len()), (2, 1));
    // Harmonic balance x = A cos(omega t - phi): A^2 [(alpha - omega^2 + 3/4 beta A^2)^2 +
    // (delta omega)^2] = B^2, whose three roots (numpy.roots of the cubic in A^2) are
    // A = 0.33697, 1.26421, 1.56494. One harmonic neglects the 3 omega one: a sanity check
    // to 3 %.
    let mut amps: Vec<f64> = ones.iter().map(|o| o.amplitude[0]).collect();
    amps.sort_by(f64::total_cmp);
    for (a, hb) in amps.iter().zip([0.33697, 1.26421, 1.56494]) {
        assert_relative_eq!(*a, hb, max_relative = 0.03);
    }
    // No subharmonics here: nothing of period 2T or 3T (and no period-T orbit listed twice).
    assert!(p.orbits.iter().all(|o| o.k == 1));
}

#[test]
fn subharmonic_of_period_two_is_an_attractor_of_an_independent_rk4() {
    // examples/duffing-subharmonic.toml: x'' + 0.1 x' + x + x^3 = 6 cos(3.3 t).
    let sys = ExprSystem::parse("x2", "-0.1*x2 - x1 - x1^3 + 6*cos(3.3*t)").unwrap();
    let w = Window::new([-5.0, 5.0], [-14.0, 14.0]).unwrap();
    let p = forced_portrait(&sys, 3.3, &w, &ForcedOptions::default()).unwrap();
    let twos: Vec<_> = of_k(&p.orbits, 2).into_iter().filter(|o| o.stability == ForcedStability::Stable).collect();
    assert!(!twos.is_empty(), "a stable 2T subharmonic: {:?}", p.orbits);
    assert!(of_k(&p.orbits, 1).iter().any(|o| o.stability == ForcedStability::Stable), "coexisting T response");
    let t = 2.0 * PI / 3.3;
    let f = |t: f64, x: [f64; 2]| [x[1], -0.1 * x[1] - x[0] - x[0].powi(3) + 6.0 * (3.3 * t).cos()];
    for o in twos {
        let x0 = o.points[0];
        // Started 0.05 away, RK4 over 400 forcing periods returns to the fixed point of P^2
        // (an attractor), and not to it after an odd number of periods (minimal period 2T).
        let mut x = [x0[0] + 0.05, x0[1] - 0.05];
        for n in 0..400 {
            x = rk4(&f, n as f64 * t, x, t, 400);
        }
        assert!((x[0] - x0[0]).hypot(x[1] - x0[1]) < 1e-6, "{x:?} vs {x0:?}");
        let y = rk4(&f, 400.0 * t, x, t, 400);
        assert!((y[0] - x0[0]).hypot(y[1] - x0[1]) > 0.5);
        assert_abs_diff_eq!(o.points[1][0], y[0], epsilon = 1e-6);
        assert_abs_diff_eq!(o.points[1][1], y[1], epsilon = 1e-6);
    }
}

/// The monodromy of the linearisation at $x = 0$ of the parametrically excited
/// $\ddot x + \delta\dot x + (1 + b\cos 2t)x + x^3 = 0$ (Mathieu's equation) over
/// $T = \pi$, by RK4: its eigenvalues.
fn mathieu_multipliers(b: f64) -> [f64; 2] {
    let f = |t: f64, x: [f64; 2]| [x[1], -0.1 * x[1] - (1.0 + b * (2.0 * t).cos()) * x[0]];
    let c1 = rk4(&f, 0.0, [1.0, 0.0], PI, 20_000);
    let c2 = rk4(&f, 0.0, [0.0, 1.0], PI, 20_000);
    let (tr, det) = (c1[0] + c2[1], c1[0] * c2[1] - c2[0] * c1[1]);
    let disc = tr * tr / 4.0 - det;
    assert!(disc > 0.0, "real multipliers in the resonance tongue");
    [tr / 2.0 - disc.sqrt(), tr / 2.0 + disc.sqrt()]
}

#[test]
fn period_doubling_where_a_multiplier_crosses_minus_one() {
    // x = 0 is a period-T orbit for every b. The RK4 monodromy gives its multipliers:
    // b = 0.1: -0.924 (stable, no 2T orbit born yet); b = 0.3: -1.081 (a flip: x = 0 is a
    // saddle and a stable 2T orbit surrounds it, the cubic term limiting its amplitude).
    let w = Window::new([-1.5, 1.5], [-1.5, 1.5]).unwrap();
    for (b, flipped) in [(0.1, false), (0.3, true)] {
        let sys = ExprSystem::parse("x2", &format!("-0.1*x2 - (1 + {b}*cos(2*t))*x1 - x1^3")).unwrap();
        let p = forced_portrait(&sys, 2.0, &w, &ForcedOptions::default()).unwrap();
        let origin = p
            .orbits
            .iter()
            .find(|o| o.k == 1 && o.points[0][0].abs() < 1e-9 && o.points[0][1].abs() < 1e-9)
            .expect("x = 0 is a period-T orbit");
        let want = mathieu_multipliers(b);
        let mut got = [origin.multipliers[0].re, origin.multipliers[1].re];
        got.sort_by(f64::total_cmp);
        assert_abs_diff_eq!(origin.multipliers[0].im, 0.0, epsilon = 1e-12);
        assert_abs_diff_eq!(got[0], want[0], epsilon = 1e-8);
        assert_abs_diff_eq!(got[1], want[1], epsilon = 1e-8);
        let near_two: Vec<_> = of_k(&p.orbits, 2);
        if flipped {
            assert!(want[0] < -1.0);
            assert_eq!(origin.stability, ForcedStability::Saddle);
            let stable2: Vec<_> = near_two.iter().filter(|o| o.stability == ForcedStability::Stable).collect();
            assert!(!stable2.is_empty(), "the period-doubled orbit: {:?}", p.orbits);
            let f = |t: f64, x: [f64; 2]| [x[1], -0.1 * x[1] - (1.0 + b * (2.0 * t).cos()) * x[0] - x[0].powi(3)];
            for o in stable2 {
                // Its two section points are x and -x (the symmetry x -> -x), and RK4 returns
                // after 2T.
                assert_abs_diff_eq!(o.points[0][0], -o.points[1][0], epsilon = 1e-8);
                assert_abs_diff_eq!(o.points[0][1], -o.points[1][1], epsilon = 1e-8);
                let x0 = o.points[0];
                let x2 = rk4(&f, 0.0, x0, 2.0 * PI, 40_000);
                assert!((x2[0] - x0[0]).hypot(x2[1] - x0[1]) <= 1e-8);
            }
        } else {
            assert!(want[0] > -1.0);
            assert_eq!(origin.stability, ForcedStability::Stable);
            assert!(near_two.is_empty(), "no 2T orbit before the flip: {near_two:?}");
        }
    }
}

#[test]
fn refusals_name_the_field() {
    let sys = ExprSystem::parse("x2", "-x1 + cos(2*t)").unwrap();
    let w = Window::new([-2.0, 2.0], [-2.0, 2.0]).unwrap();
    // A wrong frequency: cos(2 t) is not 2 pi / 1.5-periodic.
    match check_periodic(&sys, 1.5, &w) {
        Err(PhaseError::Invalid { field, .. }) => assert_eq!(field, "forcing.frequency"),
        other => panic!("{other:?}"),
    }
    assert!(check_periodic(&sys, 2.0, &w).is_ok());
    // A subharmonic frequency is a legitimate (longer) period of cos(2 t).
    assert!(check_periodic(&sys, 1.0, &w).is_ok());
    for omega in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        match forced_portrait(&sys, omega, &w, &ForcedOptions::default()) {
            Err(PhaseError::Invalid { field, .. }) => assert_eq!(field, "forcing.frequency"),
            other => panic!("{other:?}"),
        }
    }
    for (o, field) in [
        (ForcedOptions { max_k: 0, ..Default::default() }, "forcing.periods"),
        (ForcedOptions { max_k: 6, ..Default::default() }, "forcing.periods"),
        (ForcedOptions { grid: 0, ..Default::default() }, "grid"),
        (ForcedOptions { grid: 17, ..Default::default() }, "grid"),
        (ForcedOptions { transient_periods: 5000, ..Default::default() }, "transient_periods"),
        (ForcedOptions { rtol: 0.0, ..Default::default() }, "rtol"),
    ] {
        match forced_portrait(&sys, 2.0, &w, &o) {
            Err(PhaseError::Invalid { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{other:?}"),
        }
    }
    // Not finite on the window.
    let bad = ExprSystem::parse("x2", "ln(x1) + cos(t)").unwrap();
    assert!(matches!(check_periodic(&bad, 1.0, &w), Err(PhaseError::NotFinite { .. })));
}
