//! Scale: the same loop in other units of time and amplitude, and loops whose own scale is far
//! from the element's.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_descfn::{predict, GainInterval};
use lure_lti::Tf;
use lure_nonlinearities::Element;
use std::f64::consts::PI;

/// $G(as)$ for $G = $ `num`/`den` (descending coefficients): the loop runs $a$ times slower.
fn time_scaled(num: &[f64], den: &[f64], a: f64) -> Tf {
    let scale = |c: &[f64]| -> Vec<f64> {
        let n = c.len() - 1;
        c.iter().enumerate().map(|(i, v)| v * a.powi((n - i) as i32)).collect()
    };
    Tf::new(&scale(num), &scale(den)).unwrap()
}

const TIMES: [f64; 5] = [1.0, 1e-6, 1e-3, 1e3, 1e6];
const SIZES: [f64; 5] = [1.0, 1e-9, 1e-4, 1e4, 1e12];

fn close(x: f64, y: f64, tol: f64) -> bool {
    (x - y).abs() <= tol * y.abs()
}

#[test]
fn example3_in_every_unit() {
    // Theory: with G(as) and the breakpoint b, the cycle is at w/a with amplitude b A, and the
    // gains are unchanged. Reference: A = 2.47541447246708434640 (mpmath, 30 digits, from
    // (2/pi)(asin u + u sqrt(1 - u^2)) = 1/2, A = 1/u), w = sqrt 2, critical gain 1/2.
    for a in TIMES {
        for b in SIZES {
            let g = time_scaled(&[12.0], &[1.0, 3.0, 2.0, 0.0], a);
            let p = predict(&g, &Element::saturation(1.0, b).unwrap()).unwrap();
            assert_eq!(p.limit_cycles.len(), 1, "a = {a}, b = {b}: {:?}", p.limit_cycles);
            let lc = &p.limit_cycles[0];
            assert!(close(lc.amplitude, b * 2.475_414_472_467_084_3, 1e-8), "a = {a}, b = {b}: {}", lc.amplitude);
            assert!(close(lc.frequency, 2f64.sqrt() / a, 1e-8), "a = {a}, b = {b}: {}", lc.frequency);
            assert!(lc.stable, "a = {a}, b = {b}");
            assert!(close(p.critical_gain.unwrap(), 0.5, 1e-8), "a = {a}, b = {b}: {:?}", p.critical_gain);
            assert_eq!(p.hunting_range.len(), 1);
            assert!(close(p.hunting_range[0].from, 0.5, 1e-8) && p.hunting_range[0].to.is_none());
        }
    }
}

#[test]
fn example4_in_every_unit() {
    // Relay M = 1, h = 0.2 before 6/(s(s+1)(s+2)); scaled: M = b, h = 0.2 b, G(as).
    // Reference (mpmath, 30 digits): Im G(jw) = -pi h/4 at w = 1.24177671611256073757746378808,
    // A = sqrt((4 |Re G|/pi)^2 + h^2) = 1.63906301228722266249354520646. Critical gain 0 (the
    // locus starts at -j pi h/4, where the integrator sends G); every gain meets the locus.
    for a in TIMES {
        for b in SIZES {
            let g = time_scaled(&[6.0], &[1.0, 3.0, 2.0, 0.0], a);
            let p = predict(&g, &Element::relay(b, 0.0, 0.2 * b).unwrap()).unwrap();
            assert_eq!(p.limit_cycles.len(), 1, "a = {a}, b = {b}: {:?}", p.limit_cycles);
            let lc = &p.limit_cycles[0];
            assert!(close(lc.amplitude, b * 1.639_063_012_287_222_7, 1e-8), "a = {a}, b = {b}: {}", lc.amplitude);
            assert!(close(lc.frequency, 1.241_776_716_112_560_7 / a, 1e-8), "a = {a}, b = {b}: {}", lc.frequency);
            assert!(lc.stable, "a = {a}, b = {b}");
            assert_eq!(p.critical_gain, Some(0.0), "a = {a}, b = {b}");
            assert_eq!(p.hunting_range, vec![GainInterval { from: 0.0, to: None }], "a = {a}, b = {b}");
        }
    }
}

#[test]
fn a_relay_with_tiny_hysteresis_is_found_at_the_loops_scale() {
    // h = 1e-6, M = 1 before 12/(s(s+1)(s+2)): the element's own scale is 1e-6, the loop's
    // amplitude 2.5. Reference (mpmath, 30 digits): Im G(jw) = -pi h/4 at
    // w = 1.41421297332508587654336745585, A = 2.54648121078958901088080613245.
    let g = Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    let p = predict(&g, &Element::relay(1.0, 0.0, 1e-6).unwrap()).unwrap();
    assert_eq!(p.limit_cycles.len(), 1, "{:?}", p.limit_cycles);
    let lc = &p.limit_cycles[0];
    assert!(close(lc.amplitude, 2.546_481_210_789_589, 1e-10), "{}", lc.amplitude);
    assert!(close(lc.frequency, 1.414_212_973_325_085_9, 1e-12), "{}", lc.frequency);
    assert!(lc.stable);
}

#[test]
fn small_relays_large_breakpoints_and_large_gains() {
    let g = |k: f64| Tf::new(&[k], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    // Ideal relay of output 1e-7: N = 4M/(pi A) = 1/2 at A = 8M/pi (closed form).
    let p = predict(&g(12.0), &Element::relay(1e-7, 0.0, 0.0).unwrap()).unwrap();
    assert_eq!(p.limit_cycles.len(), 1);
    assert!(close(p.limit_cycles[0].amplitude, 8e-7 / PI, 1e-12), "{}", p.limit_cycles[0].amplitude);
    // Saturation with breakpoint 1e15 (N = 1/2 at b times the unit answer, mpmath as above):
    // a root finder that took its x tolerance (here 1) for a tolerance on N stopped at
    // A/b = 2.2387.
    let p = predict(&g(12.0), &Element::saturation(1.0, 1e15).unwrap()).unwrap();
    assert!(close(p.limit_cycles[0].amplitude, 2.475_414_472_467_084_3e15, 1e-12), "{}", p.limit_cycles[0].amplitude);
    assert!(close(p.limit_cycles[0].n.re, 0.5, 1e-12));
    // Unit saturation before 1e7/(s(s+1)(s+2)): G(j sqrt 2) = -1e7/6, so N = 6e-7 at
    // A = 2122065.90789185927043544375837 (mpmath, 30 digits), and the critical gain is
    // 1/(K |G|) = 6e-7 exactly.
    let p = predict(&g(1e7), &Element::saturation(1.0, 1.0).unwrap()).unwrap();
    assert_eq!(p.limit_cycles.len(), 1);
    assert!(close(p.limit_cycles[0].amplitude, 2_122_065.907_891_859, 1e-12), "{}", p.limit_cycles[0].amplitude);
    assert!(close(p.critical_gain.unwrap(), 6e-7, 1e-12), "{:?}", p.critical_gain);
    // Example 3 ten million times faster: den = [1, 3e7, 2e14, 0], num = [1.2e22].
    let fast = Tf::new(&[1.2e22], &[1.0, 3e7, 2e14, 0.0]).unwrap();
    let p = predict(&fast, &Element::saturation(1.0, 1.0).unwrap()).unwrap();
    assert_eq!(p.limit_cycles.len(), 1, "{:?}", p.limit_cycles);
    assert!(close(p.limit_cycles[0].frequency, 2f64.sqrt() * 1e7, 1e-10));
    assert!(close(p.limit_cycles[0].amplitude, 2.475_414_472_467_084_3, 1e-10));
}
