//! Exact orbits paired with the predictions they continue, their accuracy, and their scale.
//!
//! Reference values from SciPy (computed once): `solve_ivp` (DOP853, rtol 1e-13, atol 1e-15)
//! integrating the loop piecewise between breakpoint events, shooting on the section e = level
//! by `fsolve`, the extrema of e located as events of de/dt = 0 and the mean and fundamental by
//! `quad` on the dense output; for relays, the exact switching conditions with `scipy.linalg.expm`
//! solved by `brentq`/`fsolve`, the amplitude by bounded scalar maximisation of the analytic e(t).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_descfn::predict;
use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_orbit::{continue_prediction, Continuation, ExactOrbit, Predicted};

fn predictions(g: &Tf, e: &Element) -> Vec<Predicted> {
    predict(g, e)
        .unwrap()
        .limit_cycles
        .iter()
        .map(|lc| Predicted {
            amplitude: lc.amplitude,
            frequency: lc.frequency,
            n: lc.n,
            bias: lc.bias,
            stable: lc.stable,
        })
        .collect()
}

fn paired(g: &Tf, e: &Element, all: &[Predicted], i: usize) -> ExactOrbit {
    match continue_prediction(g, e, all, i).unwrap() {
        Continuation::Paired(o) => o,
        Continuation::Missing(why) => panic!("cycle {i} of {e:?}: no orbit ({why})"),
    }
}

/// A loop (numerator, denominator), its element and the reference amplitude and frequency.
type Case<'a> = (&'a [f64], &'a [f64], Element, f64, f64);
/// A numerator, the element at amplitude scale b, and the reference amplitude and frequency.
type ScaledCase<'a> = (&'a [f64], fn(f64) -> Element, f64, f64);

/// `got` agrees with `want` within its own error estimate, and that estimate is below `rel`.
fn within_estimate(what: &str, got: f64, err: f64, want: f64, rel: f64) {
    assert!(err <= rel * want.abs(), "{what}: error estimate {err:e} above {rel:e} relative");
    assert!(approx::abs_diff_eq!(got, want, epsilon = err), "{what}: {got} vs {want} (estimate {err:e})");
}

#[test]
fn each_predicted_cycle_gets_its_own_continuation() {
    // 5/(s(s+1)(s+2)) with a unit quantiser (below its second level a relay with dead zone 0.5)
    // and with that relay: the unstable prediction (A = 0.612) gets the unstable orbit, the
    // stable one (A = 0.867) the stable orbit — never the same orbit for both.
    // SciPy (exact switching conditions): unstable A = 0.5609850962138936,
    // w = 1.2362299616847654; stable A = 0.8871745524018738, w = 1.4042002084956997.
    let g = Tf::new(&[5.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    for e in [Element::quantizer(1.0).unwrap(), Element::relay(1.0, 0.5, 0.0).unwrap()] {
        let all = predictions(&g, &e);
        assert_eq!(all.len(), 2, "{e:?}");
        assert!(!all[0].stable && all[1].stable);
        let (small, large) = (paired(&g, &e, &all, 0), paired(&g, &e, &all, 1));
        assert!(!small.orbit.stable && large.orbit.stable, "{e:?}");
        let (es, el) = (small.errors.unwrap(), large.errors.unwrap());
        within_estimate("unstable amplitude", small.orbit.amplitude, es.amplitude, 0.560_985_096_213_893_6, 1e-10);
        within_estimate("unstable frequency", small.orbit.frequency, es.frequency, 1.236_229_961_684_765_4, 1e-10);
        within_estimate("stable amplitude", large.orbit.amplitude, el.amplitude, 0.887_174_552_401_873_8, 1e-10);
        within_estimate("stable frequency", large.orbit.frequency, el.frequency, 1.404_200_208_495_699_7, 1e-10);
        // The falsifier: one multiplier outside the unit circle on the unstable orbit, none on
        // the stable one, none at 1 (both isolated).
        assert_eq!(small.orbit.floquet.iter().filter(|m| m.norm() > 1.0).count(), 1);
        for o in [&small, &large] {
            assert!(o.orbit.floquet.iter().all(|m| (m - 1.0).norm() > 1e-4));
        }
    }
}

#[test]
fn a_stable_prediction_is_not_paired_with_an_unstable_orbit() {
    // e^{-s}/(s+1) with a relay: a prediction on every crossover, all "stable"; near each of
    // the higher ones the exact switching conditions find an orbit, but an unstable one. Only
    // the lowest (a = 1 - e^{-1}, w = 2.108621) is the continuation of its prediction.
    let g = Tf::new(&[1.0], &[1.0, 1.0]).unwrap().with_delay(1.0).unwrap();
    let e = Element::relay(1.0, 0.0, 0.0).unwrap();
    let all = predictions(&g, &e);
    assert!(all.len() > 5 && all.iter().all(|p| p.stable));
    for i in 0..all.len() {
        match continue_prediction(&g, &e, &all, i).unwrap() {
            Continuation::Paired(o) => {
                // The lowest crossover's prediction is the largest amplitude.
                assert_eq!(i, all.len() - 1, "only the lowest pairs");
                assert!(o.orbit.stable);
                assert!(
                    approx::abs_diff_eq!(o.orbit.amplitude, (1.0 - (-1f64).exp()), epsilon = 1e-9),
                    "{}",
                    o.orbit.amplitude
                );
            }
            Continuation::Missing(why) => {
                assert!(i + 1 < all.len());
                assert!(why.contains("unstable"), "{why}");
            }
        }
    }
}

#[test]
fn exact_amplitudes_to_the_digits_estimated() {
    let cases: [Case<'_>; 5] = [
        // Saturation before 8/(s^3 + 2 s^2 + 2 s + 1): SciPy 3.3799086456061866, 1.4067018863043699.
        (
            &[8.0],
            &[1.0, 2.0, 2.0, 1.0],
            Element::saturation(1.0, 1.0).unwrap(),
            3.379_908_645_606_186_6,
            1.406_701_886_304_369_9,
        ),
        // Example 3: SciPy 2.5264546885625445, 1.3952431255700808.
        (
            &[12.0],
            &[1.0, 3.0, 2.0, 0.0],
            Element::saturation(1.0, 1.0).unwrap(),
            2.526_454_688_562_544_5,
            1.395_243_125_570_080_8,
        ),
        // Example 4 (switching conditions): 1.6911259641770127, 1.2164845006343588.
        (
            &[6.0],
            &[1.0, 3.0, 2.0, 0.0],
            Element::relay(1.0, 0.0, 0.2).unwrap(),
            1.691_125_964_177_012_7,
            1.216_484_500_634_358_8,
        ),
        // Ideal relay on Example 3's plant: 2.6404448789844954, 1.380594869024754.
        (
            &[12.0],
            &[1.0, 3.0, 2.0, 0.0],
            Element::relay(1.0, 0.0, 0.0).unwrap(),
            2.640_444_878_984_495_4,
            1.380_594_869_024_754,
        ),
        // Hysteresis 1e-6 on the same: 2.640447003156866, 1.3805943156094809.
        (
            &[12.0],
            &[1.0, 3.0, 2.0, 0.0],
            Element::relay(1.0, 0.0, 1e-6).unwrap(),
            2.640_447_003_156_866,
            1.380_594_315_609_480_9,
        ),
    ];
    for (num, den, e, a, w) in cases {
        let g = Tf::new(num, den).unwrap();
        let all = predictions(&g, &e);
        assert_eq!(all.len(), 1, "{e:?}");
        let o = paired(&g, &e, &all, 0);
        let err = o.errors.unwrap();
        within_estimate("amplitude", o.orbit.amplitude, err.amplitude, a, 1e-10);
        within_estimate("frequency", o.orbit.frequency, err.frequency, w, 1e-10);
        assert!(o.orbit.stable);
    }
}

#[test]
fn a_biased_orbit_with_its_mean() {
    // The clamp 0.75 sat((x - 0.25)/0.75) + 0.25 (limits -0.5 and 1) before 12/(s(s+1)(s+2)):
    // SciPy on the section e = -0.55 (rising): A = 1.7881917256119384, w = 1.341341687726203,
    // mean of e -0.5518650724085935, fundamental 1.779450272894223, multipliers 0.18404, 4e-6.
    let g = Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    let e = Element::custom("0.75*sat((x-0.25)/0.75)+0.25").unwrap();
    let all = predictions(&g, &e);
    assert_eq!(all.len(), 1);
    assert!(all[0].bias < -0.4);
    let o = paired(&g, &e, &all, 0);
    let err = o.errors.unwrap();
    within_estimate("amplitude", o.orbit.amplitude, err.amplitude, 1.788_191_725_611_938_4, 1e-10);
    within_estimate("frequency", o.orbit.frequency, err.frequency, 1.341_341_687_726_203, 1e-10);
    within_estimate("fundamental", o.orbit.fundamental_amplitude, err.fundamental, 1.779_450_272_894_223, 1e-10);
    within_estimate("bias", o.bias.unwrap(), err.bias, -0.551_865_072_408_593_5, 1e-10);
    assert!(o.orbit.stable && (o.orbit.floquet[0].re - 0.184_04).abs() < 1e-4);
}

/// $G(as)$ from descending coefficients.
fn time_scaled(num: &[f64], den: &[f64], a: f64) -> Tf {
    let scale = |c: &[f64]| -> Vec<f64> {
        let n = c.len() - 1;
        c.iter().enumerate().map(|(i, v)| v * a.powi((n - i) as i32)).collect()
    };
    Tf::new(&scale(num), &scale(den)).unwrap()
}

#[test]
fn exact_orbits_transform_with_the_units() {
    // Examples 3 and 4 with time scaled by a (G(as)) and amplitude by b (the element's
    // breakpoint, or output and hysteresis): the orbit is at w/a with amplitude b A, with the
    // same multipliers. References as above (SciPy).
    let cases: [ScaledCase<'_>; 2] = [
        (&[12.0], |b| Element::saturation(1.0, b).unwrap(), 2.526_454_688_562_544_5, 1.395_243_125_570_080_8),
        (&[6.0], |b| Element::relay(b, 0.0, 0.2 * b).unwrap(), 1.691_125_964_177_012_7, 1.216_484_500_634_358_8),
    ];
    for (num, element, a_ref, w_ref) in cases {
        let base = {
            let g = Tf::new(num, &[1.0, 3.0, 2.0, 0.0]).unwrap();
            let e = element(1.0);
            paired(&g, &e, &predictions(&g, &e), 0)
        };
        for a in [1e-6, 1e-3, 1e3, 1e6] {
            for b in [1e-9, 1e-4, 1e4, 1e12] {
                let g = time_scaled(num, &[1.0, 3.0, 2.0, 0.0], a);
                let e = element(b);
                let o = paired(&g, &e, &predictions(&g, &e), 0);
                let rel = |x: f64, y: f64| (x - y).abs() / y.abs();
                assert!(rel(o.orbit.amplitude, b * a_ref) < 1e-8, "a = {a}, b = {b}: {}", o.orbit.amplitude);
                assert!(rel(o.orbit.frequency, w_ref / a) < 1e-8, "a = {a}, b = {b}: {}", o.orbit.frequency);
                assert!(o.orbit.stable);
                // Error estimates scale too.
                let (e0, e1) = (base.errors.unwrap(), o.errors.unwrap());
                assert!(e1.amplitude <= 1e-10 * o.orbit.amplitude && e0.amplitude <= 1e-10 * base.orbit.amplitude);
                for (m0, m1) in base.orbit.floquet.iter().zip(&o.orbit.floquet) {
                    assert!((m0 - m1).norm() < 1e-5, "a = {a}, b = {b}: {m0} vs {m1}");
                }
            }
        }
    }
}

#[test]
fn biased_stability_verdicts_agree_with_the_multipliers() {
    // Two elements that are not odd before 12/(s(s+1)(s+2)); the describing function with the
    // bias (averaged amplitude and bias dynamics) calls the first unstable and the second
    // stable, and the exact orbits agree. SciPy (solve_ivp DOP853 rtol 1e-13, shooting on the
    // section e = mean): x^2 sgn(x) + 0.1 x^2 has the unstable orbit A = 0.5866034373566613,
    // w = 1.4028463619228408, mean of e -0.023582346464430734, multipliers 2.4798, 5.9e-7.
    let g = Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    let e = Element::custom("x^2*sgn(x) + 0.1*x^2").unwrap();
    let all = predictions(&g, &e);
    assert_eq!(all.len(), 1);
    assert!(!all[0].stable && all[0].bias < 0.0);
    let o = paired(&g, &e, &all, 0);
    let err = o.errors.unwrap();
    within_estimate("amplitude", o.orbit.amplitude, err.amplitude, 0.586_603_437_356_661_3, 1e-10);
    within_estimate("frequency", o.orbit.frequency, err.frequency, 1.402_846_361_922_840_8, 1e-10);
    within_estimate("bias", o.bias.unwrap(), err.bias, -0.023_582_346_464_430_734, 1e-9);
    assert!(!o.orbit.stable && (o.orbit.floquet.iter().map(|m| m.norm()).fold(0.0, f64::max) - 2.4798).abs() < 1e-3);
    // sgn(x) + 0.5, a relay with a bias in its output: the prediction is stable, and so is the
    // orbit that continues it (paired: the same stability type).
    let e = Element::custom("sgn(x) + 0.5").unwrap();
    let all = predictions(&g, &e);
    assert_eq!(all.len(), 1);
    assert!(all[0].stable && all[0].bias < -1.0);
    assert!(paired(&g, &e, &all, 0).orbit.stable);
}
