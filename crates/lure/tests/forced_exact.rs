//! The exact forced orbits of `lure forced` against an independent integration written here:
//! classical fourth-order Runge–Kutta with a fixed small step on the same loop (saturation
//! before $4/(s^2 + 0.2s + 1)$ driven by $r = \sin\omega t$), and the exact folds bracketed by
//! simulated frequency sweeps (natural-parameter continuation by simulation to steady state).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use approx::{assert_abs_diff_eq, assert_relative_eq};

const LOOP: &str = r#"
[plant]
num = [4.0]
den = [1.0, 0.2, 1.0]
[nonlinearity]
kind = "saturation"
slope = 1.0
breakpoint = 1.0
"#;

/// The loop in the controllable canonical form of `StateSpace::from_tf`, written out by hand:
/// $x_1' = x_2$, $x_2' = -x_1 - 0.2x_2 + \mathrm{sat}(e)$, $y = 4x_1$, $e = R\sin\omega t - y$.
fn rhs(t: f64, x: [f64; 2], w: f64, r: f64) -> [f64; 2] {
    let e = r * (w * t).sin() - 4.0 * x[0];
    [x[1], -x[0] - 0.2 * x[1] + e.clamp(-1.0, 1.0)]
}

fn rk4_step(t: f64, x: [f64; 2], h: f64, w: f64, r: f64) -> [f64; 2] {
    let add = |a: [f64; 2], b: [f64; 2], s: f64| [a[0] + s * b[0], a[1] + s * b[1]];
    let k1 = rhs(t, x, w, r);
    let k2 = rhs(t + h / 2.0, add(x, k1, h / 2.0), w, r);
    let k3 = rhs(t + h / 2.0, add(x, k2, h / 2.0), w, r);
    let k4 = rhs(t + h, add(x, k3, h), w, r);
    [
        x[0] + h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
        x[1] + h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
    ]
}

/// One period by RK4 with `steps` steps: the end state, half the peak-to-peak of y (samples
/// refined by a parabola through the extreme sample and its neighbours) and |Y1| (trapezoid
/// rule, spectrally accurate for a periodic integrand).
fn rk4_period(x0: [f64; 2], w: f64, r: f64, steps: usize) -> ([f64; 2], f64, f64) {
    let tp = std::f64::consts::TAU / w;
    let h = tp / steps as f64;
    let mut x = x0;
    let mut ys = Vec::with_capacity(steps);
    let (mut s, mut c) = (0.0, 0.0);
    for k in 0..steps {
        let t = k as f64 * h;
        let y = 4.0 * x[0];
        ys.push(y);
        s += y * (w * t).sin();
        c += y * (w * t).cos();
        x = rk4_step(t, x, h, w, r);
    }
    let ext = |sign: f64| {
        let (i, _) = ys.iter().enumerate().max_by(|a, b| (sign * a.1).total_cmp(&(sign * b.1))).unwrap();
        let (ym, y0, yp) = (ys[(i + steps - 1) % steps], ys[i], ys[(i + 1) % steps]);
        let d = ym - 2.0 * y0 + yp;
        if d == 0.0 {
            y0
        } else {
            y0 - (yp - ym) * (yp - ym) / (8.0 * d)
        }
    };
    let amp = 0.5 * (ext(1.0) - ext(-1.0));
    let y1 = (2.0 / steps as f64) * s.hypot(c);
    (x, amp, y1)
}

fn report(r: f64, w1: f64, w2: f64, n: usize) -> lure::ForcedReport {
    let lp = lure::io::loop_text(LOOP, "test").unwrap();
    lure::forced(&lp, r, w1, w2, n).unwrap()
}

#[test]
fn exact_orbits_are_periodic_under_an_independent_rk4_and_their_amplitudes_agree() {
    // Inside the band of three solutions (the describing function's folds are 1.4779 and 1.7408).
    let rep = report(1.0, 1.55, 1.65, 3);
    assert!(rep.exact.missing_reason.is_none(), "{:?}", rep.exact.missing_reason);
    for w in [1.55, 1.65] {
        let orbits: Vec<_> = rep.exact.orbits.iter().filter(|o| (o.frequency - w).abs() < 1e-12).collect();
        assert_eq!(orbits.len(), 3, "three exact orbits at w = {w}");
        // Ascending amplitude: stable, unstable, stable.
        assert_eq!(orbits.iter().map(|o| o.stable).collect::<Vec<_>>(), vec![true, false, true]);
        for o in orbits {
            let x0 = [o.initial_state[0], o.initial_state[1]];
            let (x1, amp, y1) = rk4_period(x0, w, 1.0, 200_000);
            assert_abs_diff_eq!(x1[0], x0[0], epsilon = 1e-9);
            assert_abs_diff_eq!(x1[1], x0[1], epsilon = 1e-9);
            assert_abs_diff_eq!(o.amplitude, amp, epsilon = 1e-8);
            assert_abs_diff_eq!(o.fundamental_amplitude, y1, epsilon = 1e-8);
            // Stability by simulation: a 1e-4 push grows on the unstable orbit, decays on the stable ones.
            let mut x = [x0[0] + 1e-4, x0[1]];
            for _ in 0..40 {
                x = rk4_period(x, w, 1.0, 2000).0;
            }
            let dev = (x[0] - x0[0]).hypot(x[1] - x0[1]);
            if o.stable {
                assert!(dev < 1e-4, "stable orbit at w = {w}: deviation {dev}");
            } else {
                assert!(dev > 1e-3, "unstable orbit at w = {w}: deviation {dev}");
            }
        }
    }
}

/// Steady-state amplitude of y after `periods` forcing periods from `x0` (RK4, 400 steps a period).
fn settle(x0: [f64; 2], w: f64, periods: usize) -> f64 {
    let mut x = x0;
    for _ in 0..periods {
        x = rk4_period(x, w, 1.0, 400).0;
    }
    rk4_period(x, w, 1.0, 400).1
}

#[test]
fn exact_folds_bracketed_by_simulated_sweeps_and_carry_a_multiplier_at_one() {
    let rep = report(1.0, 1.3, 2.0, 30);
    let jumps = &rep.exact.jumps;
    assert_eq!(jumps.len(), 2, "{jumps:?}");
    assert!(rep.exact.warnings.is_empty(), "{:?}", rep.exact.warnings);
    let (down, up) = (&jumps[0], &jumps[1]);
    assert_eq!(down.sweep, lure::descfn::Sweep::Decreasing);
    assert_eq!(up.sweep, lure::descfn::Sweep::Increasing);
    // The describing function puts them at 1.47788 and 1.74076: the exact folds lie 0.09 % and
    // 0.08 % above.
    assert!(down.frequency > rep.df.jumps[0].frequency && up.frequency > rep.df.jumps[1].frequency);
    let d = 2e-3;
    // Upper fold (met by an increasing sweep): from the fold orbit, just below it the loop stays
    // on the low branch, just above it climbs to the upper branch.
    let x0 = [up.initial_state[0], up.initial_state[1]];
    let below = settle(x0, up.frequency * (1.0 - d), 600);
    let above = settle(x0, up.frequency * (1.0 + d), 600);
    assert!(approx::abs_diff_eq!(below, up.amplitude, epsilon = 0.1), "below the fold: {below} vs {}", up.amplitude);
    assert!(above > 2.2, "above the fold the sweep has jumped up: {above}");
    // Lower fold (met by a decreasing sweep): just above it the upper branch holds, just below
    // it the loop falls to the low branch.
    let x0 = [down.initial_state[0], down.initial_state[1]];
    let above = settle(x0, down.frequency * (1.0 + d), 600);
    let below = settle(x0, down.frequency * (1.0 - d), 600);
    assert!(
        approx::abs_diff_eq!(above, down.amplitude, epsilon = 0.2),
        "above the fold: {above} vs {}",
        down.amplitude
    );
    assert!(below < 1.6, "below the fold the sweep has dropped: {below}");
    // The fold orbits are periodic under RK4 and their monodromy matrix (central differences of
    // the RK4 flow) has a multiplier at 1.
    for j in [down, up] {
        let x0 = [j.initial_state[0], j.initial_state[1]];
        let (x1, amp, _) = rk4_period(x0, j.frequency, 1.0, 100_000);
        assert_abs_diff_eq!(x1[0], x0[0], epsilon = 1e-9);
        assert_abs_diff_eq!(x1[1], x0[1], epsilon = 1e-9);
        assert_abs_diff_eq!(j.amplitude, amp, epsilon = 1e-7);
        let h = 1e-6;
        let col = |k: usize| {
            let (mut a, mut b) = (x0, x0);
            a[k] += h;
            b[k] -= h;
            let (fa, fb) = (rk4_period(a, j.frequency, 1.0, 20_000).0, rk4_period(b, j.frequency, 1.0, 20_000).0);
            [(fa[0] - fb[0]) / (2.0 * h), (fa[1] - fb[1]) / (2.0 * h)]
        };
        let (c0, c1) = (col(0), col(1));
        // det(M - I) = 0 at a fold.
        let det = (c0[0] - 1.0) * (c1[1] - 1.0) - c1[0] * c0[1];
        assert!(det.abs() < 1e-4, "det(M - I) = {det} at the fold w = {}", j.frequency);
    }
}

#[test]
fn dead_time_and_backlash_say_why_no_exact_orbit() {
    let delay = "[plant]\nnum = [4.0]\nden = [1.0, 0.2, 1.0]\ndelay = 0.1\n[nonlinearity]\nkind = \"saturation\"\nslope = 1.0\nbreakpoint = 1.0\n";
    let lp = lure::io::loop_text(delay, "t").unwrap();
    let rep = lure::forced(&lp, 1.0, 1.0, 2.0, 5).unwrap();
    assert_eq!(rep.exact.missing_reason.as_deref(), Some("dead time: exact forced orbits not computed"));
    assert!(rep.exact.orbits.is_empty() && rep.exact.jumps.is_empty());
    let backlash =
        "[plant]\nnum = [4.0]\nden = [1.0, 0.2, 1.0]\n[nonlinearity]\nkind = \"backlash\"\nslope = 1.0\ngap = 0.2\n";
    let rep = lure::forced(&lure::io::loop_text(backlash, "t").unwrap(), 1.0, 1.0, 2.0, 5).unwrap();
    assert!(rep.exact.missing_reason.is_some() && rep.exact.orbits.is_empty());
}

/// The exact orbit at `w` of `loop_toml` forced at `r` with the grid `w, 1.1 w`: its
/// amplitude, |Y1|, Floquet multipliers (ascending modulus) and y(0), y'(0).
fn relay_orbit(loop_toml: &str, r: f64, w: f64) -> (f64, f64, Vec<f64>, f64, f64) {
    let lp = lure::io::loop_text(loop_toml, "t").unwrap();
    let rep = lure::forced(&lp, r, w, 1.1 * w, 2).unwrap();
    assert!(rep.exact.missing_reason.is_none(), "{:?}", rep.exact.missing_reason);
    let o: Vec<_> = rep.exact.orbits.iter().filter(|o| o.frequency == w).collect();
    assert_eq!(o.len(), 1, "{:?}", rep.exact.orbits);
    let o = o[0];
    let ss = lure::lti::StateSpace::from_tf(&lp.plant).unwrap();
    let x = lure::nalgebra::DVector::from_column_slice(&o.initial_state);
    let y0 = (&ss.c * &x)[0];
    let yd0 = (&ss.c * &ss.a * &x)[0];
    let mut mu: Vec<f64> = o
        .floquet
        .iter()
        .map(|m| {
            assert!(m.im.abs() < 1e-12, "real multipliers expected: {m}");
            m.re
        })
        .collect();
    mu.sort_by(f64::total_cmp);
    assert!(o.stable);
    (o.amplitude, o.fundamental_amplitude, mu, y0, yd0)
}

/// A two-level relay with hysteresis (output 1, h = 0.3) before $2/(s^2 + 0.6s + 1)$,
/// $r = 2\sin 1.3t$. Independent values: mpmath at 40 digits (script in the comment below):
/// the half-wave symmetric orbit switching up at $t_s$ (where $e = h$) solves
/// $e^{AT/2}x_s + A^{-1}(e^{AT/2} - I)B = -x_s$ in closed form, $t_s$ from
/// $R\sin\omega t_s - y_s = h$ (Brent/secant, `findroot`); the amplitude is $y$ where $\dot y = 0$
/// on the $u = +1$ arc; $|Y_1|$ by `quad` of the closed-form $y(t)$; the multipliers are the
/// eigenvalues of $S_2e^{AT/2}S_1e^{AT/2}$ with the saltation matrices
/// $S = I + (f^+ - f^-)\nabla h^{\mathsf T}/\dot h^-$. (Without the saltation the multipliers
/// would be a complex pair of modulus $e^{-0.3T} = 0.234$.) A scipy simulation of 400 periods
/// from rest settles on the same orbit (switches at $t \bmod T$ = 1.738922, 4.155532).
#[test]
fn relay_with_hysteresis_forced_orbit_matches_the_closed_form() {
    let toml = "[plant]\nnum = [2.0]\nden = [1.0, 0.6, 1.0]\n[nonlinearity]\nkind = \"relay\"\noutput = 1.0\nhysteresis = 0.3\n";
    let (amp, y1, mu, y0, yd0) = relay_orbit(toml, 2.0, 1.3);
    assert_relative_eq!(amp, 2.4827942871140856, max_relative = 1e-10);
    assert_relative_eq!(y1, 2.445261646752446, max_relative = 1e-10);
    assert_abs_diff_eq!(mu[0], 0.13528256542886333, epsilon = 1e-9);
    assert_abs_diff_eq!(mu[1], 0.4067558830197289, epsilon = 1e-9);
    assert_abs_diff_eq!(y0, -2.4238808946397903, epsilon = 1e-9);
    assert_abs_diff_eq!(yd0, 0.700974442226145, epsilon = 1e-9);
}

/// A three-level relay (output 1, dead zone 0.4, no hysteresis: memoryless and discontinuous)
/// before $2/(s^2 + 0.6s + 1)$, $r = 1.5\sin 1.2t$: four switches a period. Independent values:
/// mpmath at 40 digits, `findroot` on the four conditions of the half-wave symmetric orbit
/// (state $x_a$ where $e$ rises through 0.4, the duration $t_1$ of the $u = +1$ phase:
/// $e(t_a) = e(t_a + t_1) = 0.4$ and $x(t_a + T/2) = -x_a$, each arc in closed form), started
/// from a scipy simulation's steady state; amplitude, $|Y_1|$ and multipliers (four saltation
/// matrices) as above.
#[test]
fn relay_with_dead_zone_forced_orbit_matches_the_closed_form() {
    let toml =
        "[plant]\nnum = [2.0]\nden = [1.0, 0.6, 1.0]\n[nonlinearity]\nkind = \"relay\"\noutput = 1.0\ndeadzone = 0.4\n";
    let (amp, y1, mu, y0, yd0) = relay_orbit(toml, 1.5, 1.2);
    assert_relative_eq!(amp, 1.609527366193073, max_relative = 1e-10);
    assert_relative_eq!(y1, 1.6757021239878536, max_relative = 1e-10);
    assert_abs_diff_eq!(mu[0], 0.05018448257982951, epsilon = 1e-9);
    assert_abs_diff_eq!(mu[1], 0.8611012018512089, epsilon = 1e-9);
    assert_abs_diff_eq!(y0, -0.5304444450486384, epsilon = 1e-9);
    assert_abs_diff_eq!(yd0, 2.0912530312831428, epsilon = 1e-9);
}

/// The chapter's Problem 7 at the describing function's critical gain: a relay with dead zone
/// 0.5 before $54.98/(s(s+2)(s+5))$, so that the describing-function fold is at $K = 1$
/// ($N_{\max} = 2/(0.5\pi)$ at $A = 0.5\sqrt2$, $|G(j\sqrt{10})| = 54.98/70$, in closed form).
const PROBLEM7: &str = r#"
[plant]
zeros = []
poles = [0.0, -2.0, -5.0]
gain = 54.97787143782138
[nonlinearity]
kind = "relay"
output = 1.0
deadzone = 0.5
"#;

#[test]
fn problem7_exact_fold_is_below_the_describing_function_fold_and_bracketed_by_simulation() {
    use lure::prelude::*;
    let lp = lure::io::loop_text(PROBLEM7, "p7").unwrap();
    let rep = lure::branch(&lp, 0.8, 1.2, 5).unwrap();
    assert!(rep.exact_missing_reason.is_none());
    // The describing-function fold in closed form.
    assert_eq!(rep.df.folds.len(), 1);
    assert_abs_diff_eq!(rep.df.folds[0].gain, 1.0, epsilon = 1e-9);
    assert_abs_diff_eq!(rep.df.folds[0].amplitude, 0.5 * 2f64.sqrt(), epsilon = 1e-7);
    // The exact orbits are born in a fold too, at a lower gain.
    assert_eq!(rep.exact_folds.len(), 1, "{:?}", rep.exact_folds);
    let kf = rep.exact_folds[0].gain;
    assert!(kf < 0.99 && kf > 0.9, "exact fold at K = {kf}");
    // Event-exact simulation from a large start (y(0) = 2): 2 % above the fold the loop keeps
    // hunting (|e| swings past the dead zone to about 0.7 at the end of the run), 2 % below it
    // comes to rest inside the dead zone (|e| < 0.5, the relay silent).
    let e = Element::relay(1.0, 0.5, 0.0).unwrap();
    let late_peak = |k: f64| {
        let g = Tf::new(&[54.97787143782138 * k], &[1.0, 7.0, 10.0, 0.0]).unwrap();
        let opts = lure::sim::SimOptions { t_end: 400.0, y0: 2.0, ..Default::default() };
        let tr = lure::sim::simulate(&g, &e, &opts).unwrap();
        let n = tr.e.len();
        tr.e[3 * n / 4..].iter().fold(0.0f64, |m, x| m.max(x.abs()))
    };
    let above = late_peak(kf * 1.02);
    let below = late_peak(kf * 0.98);
    assert!(above > 0.6 && above < 0.9, "above the exact fold: late |e| peak {above}");
    assert!(below < 0.5, "below the exact fold: late |e| peak {below}");
}
