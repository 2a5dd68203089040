//! Adversarial numerics: every case ends in a correct answer with a stated accuracy, or a typed
//! error or warning — never a panic, a hang or a silent wrong answer. Each runs under a
//! timeout. The table in docs/RELIABILITY.md lists these cases and their outcomes.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_descfn::predict;
use lure_lti::{Complex64, Tf};
use lure_nonlinearities::Element;
use lure_phaseplane::{equilibria, ExprSystem, Window};
use lure_sim::{simulate, PlantError, SimError, SimOptions};
use nalgebra::DMatrix;
use std::sync::mpsc;
use std::time::Duration;

/// Runs `f` on its own thread and fails the test if it takes longer than `secs`.
fn within<T: Send + 'static>(secs: u64, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    let h = std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(Duration::from_secs(secs)) {
        Ok(v) => v,
        Err(mpsc::RecvTimeoutError::Disconnected) => match h.join() {
            Err(p) => std::panic::resume_unwind(p),
            Ok(()) => panic!("the case ended without a result"),
        },
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("did not finish within {secs} s"),
    }
}

/// A pole-zero pair 1e-9 apart: the roots are recovered to the conditioning's limit (the pair
/// splits by ~1e-9 and each is found to ~1e-9 relative — a double root's sensitivity), the
/// describing function sees the plant's response (the pair cancels to 1e-9 in G(jw)), and
/// the simulation either runs or refuses with the unobservability it detects.
#[test]
fn nearly_cancelling_pole_zero_pair() {
    within(30, || {
        let eps = 1e-9;
        let g = Tf::from_zpk(
            &[Complex64::new(-1.0 - eps, 0.0)],
            &[
                Complex64::new(-1.0, 0.0),
                Complex64::new(-0.5, 0.0),
                Complex64::new(-2.0, 0.0),
                Complex64::new(0.0, 0.0),
            ],
            10.0,
        )
        .unwrap();
        let reduced =
            Tf::from_zpk(&[], &[Complex64::new(-0.5, 0.0), Complex64::new(-2.0, 0.0), Complex64::new(0.0, 0.0)], 10.0)
                .unwrap();
        let mut z = g.zeros().unwrap();
        z.sort_by(|a, b| a.re.total_cmp(&b.re));
        assert!((z[0].re + 1.0 + eps).abs() < 1e-8, "{z:?}");
        for w in [0.1, 0.7, 3.0] {
            let (a, b) = (g.freq(w), reduced.freq(w));
            assert!((a - b).norm() <= 2e-9 * b.norm());
        }
        let e = Element::saturation(1.0, 1.0).unwrap();
        let (p, q) = (predict(&g, &e).unwrap(), predict(&reduced, &e).unwrap());
        assert_eq!(p.limit_cycles.len(), q.limit_cycles.len());
        for (a, b) in p.limit_cycles.iter().zip(&q.limit_cycles) {
            assert!((a.amplitude / b.amplitude - 1.0).abs() < 1e-6 && (a.frequency / b.frequency - 1.0).abs() < 1e-6);
        }
        match simulate(&g, &e, &SimOptions { t_end: 20.0, ..Default::default() }) {
            Ok(tr) => assert!(tr.y.iter().all(|v| v.is_finite())),
            Err(SimError::Plant(PlantError::Unobservable)) => {}
            Err(other) => panic!("unexpected {other:?}"),
        }
    });
}

/// Thirty real poles with time constants from 1e-4 to 1e4 (eight decades). The exact phase is
/// the sum of the poles' arctangents, so every real-axis crossing is known independently: the
/// k-th is where that sum is k pi. All fourteen are found, in order, to 1e-12 in phase; the poles
/// come back to 1e-6 relative. (This case found a real defect: the crossing polynomial of degree
/// 60 lost the two lowest crossings and placed the third 0.1 rad off; polynomial roots are now
/// polished on G itself and, for orders above 6, merged with a logarithmic scan.)
#[test]
fn order_thirty_with_widely_spread_time_constants() {
    within(30, || {
        let taus: Vec<f64> = (0..30).map(|k| 10f64.powf(-4.0 + 8.0 * k as f64 / 29.0)).collect();
        let poles: Vec<Complex64> = taus.iter().map(|t| Complex64::new(-1.0 / t, 0.0)).collect();
        let gain: f64 = taus.iter().product::<f64>().recip();
        let g = Tf::from_zpk(&[], &poles, gain).unwrap();
        let mut p = g.poles().unwrap();
        p.sort_by(|a, b| a.re.total_cmp(&b.re));
        let mut exact: Vec<f64> = poles.iter().map(|z| z.re).collect();
        exact.sort_by(f64::total_cmp);
        let worst =
            p.iter().zip(&exact).map(|(a, b)| (a - Complex64::new(*b, 0.0)).norm() / b.abs()).fold(0.0, f64::max);
        assert!(worst < 1e-6, "worst relative pole error {worst:e}");
        let phase = |w: f64| taus.iter().map(|t| (w * t).atan()).sum::<f64>();
        let cr = g.real_axis_crossings(g.default_max_frequency().unwrap()).unwrap().crossings;
        assert_eq!(cr.len(), 14, "{:?}", cr.iter().map(|c| c.frequency).collect::<Vec<_>>());
        for (k, c) in cr.iter().enumerate() {
            let err = phase(c.frequency) - (k + 1) as f64 * std::f64::consts::PI;
            assert!(err.abs() < 1e-12, "crossing {}: phase error {err:e}", k + 1);
        }
        let pc = g.phase_crossovers(g.default_max_frequency().unwrap()).unwrap();
        approx::assert_abs_diff_eq!(phase(pc[0].frequency), std::f64::consts::PI, epsilon = 1e-12);
    });
}

/// Repeated poles on the imaginary axis, 1/(s^2 + 1)^2: reported as imaginary-axis poles; the
/// describing-function prediction and the sector criteria do not pretend.
#[test]
fn repeated_imaginary_axis_poles() {
    within(30, || {
        let g = Tf::new(&[1.0], &[1.0, 0.0, 2.0, 0.0, 1.0]).unwrap();
        let ia = g.imaginary_axis_poles().unwrap();
        assert_eq!(ia.len(), 4, "{ia:?}");
        assert!(ia.iter().all(|p| (p.norm() - 1.0).abs() < 1e-6));
        let e = Element::saturation(1.0, 1.0).unwrap();
        match predict(&g, &e) {
            Ok(p) => {
                for lc in &p.limit_cycles {
                    // Any predicted cycle must satisfy the harmonic-balance equation.
                    let r = Complex64::new(1.0, 0.0) + lc.n * g.freq(lc.frequency);
                    assert!(r.norm() < 1e-8, "{r}");
                }
            }
            Err(err) => assert!(!err.to_string().is_empty()),
        }
        let s = lure_sector::SectorBounds::new(0.0, 1.0).unwrap();
        if let Ok(c) = lure_sector::circle(&g, s) {
            assert!(!c.proved, "the circle criterion cannot prove a loop with poles on the axis stable");
        }
    });
}

/// e^{-10s}/(s+1): the phase -10w - atan(w) passes every odd multiple of pi; every crossover
/// below 50 rad/s is found (the count is known in closed form: 80) and each satisfies the phase
/// condition. (This case found a real defect: Brent's absolute tolerance of 1e-15 is below the
/// spacing of doubles above w = 8, so it reported failure and five crossovers were dropped.)
#[test]
fn delay_with_many_crossovers() {
    within(30, || {
        let g = Tf::new(&[1.0], &[1.0, 1.0]).unwrap().with_delay(10.0).unwrap();
        let pc = g.phase_crossovers(50.0).unwrap();
        // Count of k >= 0 with (2k+1) pi < 10*50 + atan(50).
        let expected = ((500.0 + 50f64.atan()) / std::f64::consts::PI + 1.0) / 2.0;
        assert_eq!(pc.len(), expected.floor() as usize);
        for (k, c) in pc.iter().enumerate() {
            let phase = -10.0 * c.frequency - c.frequency.atan();
            let target = -((2 * k + 1) as f64) * std::f64::consts::PI;
            assert!(approx::abs_diff_eq!(phase, target, epsilon = 1e-9), "crossover {k}: phase {phase} vs {target}");
        }
        let p = predict(&g, &Element::relay(1.0, 0.0, 0.0).unwrap()).unwrap();
        assert!(!p.limit_cycles.is_empty());
    });
}

/// A relay around 1/(s+1): the switching surface attracts from both sides at once — Filippov
/// sliding, not endless switching. A relay around 1/s^2 with a twisting term would be Zeno;
/// the phase-plane version of that is covered in lure-phaseplane's tests.
#[test]
fn relay_loop_that_would_chatter_slides() {
    within(30, || {
        let g = Tf::new(&[1.0], &[1.0, 1.0]).unwrap();
        let e = Element::relay(1.0, 0.0, 0.0).unwrap();
        match simulate(&g, &e, &SimOptions { t_end: 10.0, y0: 0.5, ..Default::default() }) {
            Ok(tr) => {
                assert!(!tr.sliding_starts.is_empty());
                assert!(tr.switches < 100, "{} switches", tr.switches);
                assert!(tr.e.last().unwrap().abs() < 1e-9);
            }
            Err(SimError::Zeno { .. }) => {}
            Err(other) => panic!("unexpected {other:?}"),
        }
    });
}

/// A Lyapunov equation with sep ~ 1e-12 (eigenvalues of A at -5e-13 and -1): either no P, or a
/// P whose residual is small and whose error bound says how little it can be trusted.
#[test]
fn lyapunov_with_tiny_separation() {
    within(30, || {
        let a = DMatrix::from_row_slice(2, 2, &[-5e-13, 1.0, 0.0, -1.0]);
        let q = DMatrix::identity(2, 2);
        match lure_lyapunov::solve_continuous(&a, &q) {
            Ok(s) => {
                assert!(s.residual < 1e-12, "residual {}", s.residual);
                assert!(s.sep < 1e-10, "sep {}", s.sep);
                assert!(s.error_bound > 1e-6 || !s.error_bound.is_finite(), "error bound {}", s.error_bound);
            }
            Err(e) => assert!(!e.to_string().is_empty()),
        }
    });
}

/// Windows of size 1e-8 and 1e8: the same linear system's equilibrium at the origin is found and
/// classified in both; the pendulum on a 1e8 window (thirty million equilibria) comes back in
/// bounded time with genuine equilibria only.
#[test]
fn phase_plane_windows_of_extreme_size() {
    within(60, || {
        let sys = ExprSystem::parse("x2", "-x1 - x2").unwrap();
        for h in [1e-8, 1e8] {
            let w = Window::new([-h, h], [-h * 0.7, h * 1.3]).unwrap();
            let eq = equilibria(&sys, &w).unwrap();
            assert_eq!(eq.points.len(), 1, "window {h}");
            assert!(eq.points[0].x[0].abs() <= 1e-12 * h.max(1.0) && eq.points[0].x[1].abs() <= 1e-12 * h.max(1.0));
            assert_eq!(eq.points[0].kind, lure_phaseplane::Kind::StableFocus);
        }
        let pend = ExprSystem::parse("x2", "-sin(x1) - 0.5*x2").unwrap();
        let w = Window::new([-1e8, 1e8], [-1e8, 1e8]).unwrap();
        let eq = equilibria(&pend, &w).unwrap();
        for p in &eq.points {
            let k = p.x[0] / std::f64::consts::PI;
            assert!((k - k.round()).abs() < 1e-6 && p.x[1].abs() < 1e-6, "{:?}", p.x);
        }
    });
}

/// An asymmetric dead zone given as an expression around 6e^{-0.5s}/(s+1)^2. Its kinks at
/// x = ±0.5 used to be unknown to the element: the numeric describing function near A = 0.5
/// cost tens of ms per evaluation and failed to converge, and Brent's method once ran its 200
/// iterations on such a bracket at every crossover (an absolute tolerance below the spacing of
/// doubles, NaNs not stopping it): more than five minutes. Brent now stops at a NaN and
/// converges relative to the amplitude; the kinks are now located from the expression (where
/// the argument of `sat` is ±1), so the quadrature runs between them and the amplitude grid is
/// refined at them. The whole analysis, with the harmonic balance of the unstable cycle (bias
/// and all harmonics: the element is not odd), takes a fraction of a second. The prediction is
/// checked against mpmath; the exact orbit's amplitude is a regression value (the balance for
/// elements without odd symmetry is checked against the method of steps in lure-sim's
/// `harmonic_balance_with_a_bias_for_an_element_without_odd_symmetry`).
#[test]
fn custom_element_with_kinks_and_dead_time() {
    within(120, || {
        let g = Tf::new(&[6.0], &[1.0, 2.0, 1.0]).unwrap().with_delay(0.5).unwrap();
        let e = Element::custom("x - 0.5*sat(2*x) + 0.2*abs(x - 0.5*sat(2*x))").unwrap();
        let p = predict(&g, &e).unwrap();
        assert_eq!(p.limit_cycles.len(), 1);
        let lc = &p.limit_cycles[0];
        // The bias balances through G(0) = 6: B + 6 F0(A, B) = 0 with N1(A, B) = -1/G(jw) at
        // the crossing w = 1.920377747829566 (G = -1.279904244224330). mpmath (25 digits,
        // quad on the pieces between the kink angles, findroot): A = 3.228767298459595,
        // B = -0.2977027723018011. (The describing function without the bias said 2.896517.)
        assert!(!lc.stable && (lc.amplitude - 3.228_767_298_459_595).abs() < 1e-9, "{lc:?}");
        assert!((lc.bias + 0.297_702_772_301_801_1).abs() < 1e-9, "{lc:?}");
        let pred = lure_orbit::Predicted {
            amplitude: lc.amplitude,
            frequency: lc.frequency,
            n: lc.n,
            bias: lc.bias,
            stable: lc.stable,
        };
        let o = match lure_orbit::continue_prediction(&g, &e, &[pred], 0).unwrap() {
            lure_orbit::Continuation::Paired(o) => o,
            lure_orbit::Continuation::Missing(why) => panic!("{why}"),
        };
        assert!(!o.orbit.stable && (o.orbit.amplitude - 3.162542).abs() < 1e-5, "{o:?}");
    });
}
