//! The dual-input describing function and the biased prediction for an element without odd
//! symmetry (Gelb & Vander Velde 1968, ch. 6).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use approx::{abs_diff_eq, assert_abs_diff_eq};
use lure_descfn::{dual_input, predict, Harmonics};
use lure_lti::Tf;
use lure_nonlinearities::Element;
use std::f64::consts::PI;

/// The clamp to [-0.5, 1]: a unit-slope saturation centred on 0.25.
const CLAMP: &str = "0.75*sat((x-0.25)/0.75)+0.25";

#[test]
fn ideal_relay_dual_input_has_its_closed_form() {
    // Relay of output M with bias B and amplitude A > |B|: the input is positive on an arc of
    // pi + 2 asin(B/A), so F0 = (2M/pi) asin(B/A) and N1 = (4M/(pi A)) sqrt(1 - (B/A)^2)
    // (Gelb & Vander Velde 1968, ch. 6); for |B| > A the output is the constant +-M.
    let m = 1.7;
    let e = Element::relay(m, 0.0, 0.0).unwrap();
    for (a, b) in [(1.0, 0.0), (1.0, 0.3), (2.5, -1.9), (1e-7, 3e-8), (4e9, 1e9)] {
        let d = dual_input(&e, a, b).unwrap();
        let r: f64 = b / a;
        let f0 = 2.0 * m / PI * r.asin();
        let n1 = 4.0 * m / (PI * a) * (1.0 - r * r).sqrt();
        assert!(abs_diff_eq!(d.mean, f0, epsilon = 1e-13 * m), "({a}, {b}): mean {} vs {f0}", d.mean);
        assert!(abs_diff_eq!(d.n1, n1, epsilon = 1e-13 * n1.abs().max(m / a)), "({a}, {b}): N1 {} vs {n1}", d.n1);
    }
    let d = dual_input(&e, 1.0, 1.5).unwrap();
    assert!(abs_diff_eq!(d.mean, m, epsilon = 1e-14), "{d:?}");
    assert!(d.n1.abs() < 1e-14, "{d:?}");
}

#[test]
fn clamp_dual_input_matches_an_independent_quadrature() {
    // mpmath quad at 30 digits of f(B + A sin t) and f(B + A sin t) sin t on the pieces
    // between the breakpoint angles (clip(x, -0.5, 1) written directly).
    let refs = [
        (1.8, -0.3, 0.096_262_642_008_935_21, 0.486_475_215_541_693_26),
        (0.6, 0.2, 0.2, 1.0),
        (3.0, 0.9, 0.355_474_649_006_578, 0.307_139_746_328_569_05),
        (1.0, -1.2, -0.449_909_590_746_728_3, 0.094_060_202_187_093_68),
    ];
    let e = Element::custom(CLAMP).unwrap();
    assert!(!e.is_odd());
    for (a, b, f0, n1) in refs {
        let d = dual_input(&e, a, b).unwrap();
        assert!(abs_diff_eq!(d.mean, f0, epsilon = 1e-13), "({a}, {b}): {} vs {f0}", d.mean);
        assert!(abs_diff_eq!(d.n1, n1, epsilon = 1e-13), "({a}, {b}): {} vs {n1}", d.n1);
    }
    // Memory has no dual-input form here; bad amplitudes are refused.
    assert!(dual_input(&Element::relay(1.0, 0.0, 0.2).unwrap(), 1.0, 0.0).is_err());
    assert!(dual_input(&e, 0.0, 0.0).is_err() && dual_input(&e, 1.0, f64::NAN).is_err());
}

fn g_ex3() -> Tf {
    Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0]).unwrap()
}

/// $|G(j\omega)|$ of 12/(s(s+1)(s+2)) in closed form.
fn mag_ex3(w: f64) -> f64 {
    12.0 / (w * (1.0 + w * w).sqrt() * (4.0 + w * w).sqrt())
}

#[test]
fn clamp_before_an_integrator_balances_its_bias() {
    // With the integrator the element's mean output must vanish, F0(A, B) = 0, and the
    // fundamental balances at the crossing sqrt 2 where G = -2: N1(A, B) = 1/2.
    // Reference: mpmath (30 digits) findroot of both equations, the integrals by mp.quad on the
    // pieces between the breakpoint angles: A = 1.56159007599281601411911615478,
    // B = -0.483732298145316158766680434985 (dF0/dB = 0.402378239116765 there).
    let p = predict(&g_ex3(), &Element::custom(CLAMP).unwrap()).unwrap();
    assert_eq!(p.limit_cycles.len(), 1, "{:?}", p.limit_cycles);
    let lc = &p.limit_cycles[0];
    assert!(abs_diff_eq!(lc.amplitude, 1.561_590_075_992_816, epsilon = 1e-10), "{}", lc.amplitude);
    assert!(abs_diff_eq!(lc.bias, -0.483_732_298_145_316_2, epsilon = 1e-10), "{}", lc.bias);
    assert_abs_diff_eq!(lc.frequency, 2f64.sqrt(), epsilon = 1e-12);
    assert_abs_diff_eq!(lc.n.re, 0.5, epsilon = 1e-12);
    assert!(lc.n.im == 0.0);
    // The unbiased answer (A = 1.8358, mean output 0.183) would drive the integrator.
    let unbiased = dual_input(&Element::custom(CLAMP).unwrap(), 1.8358, 0.0).unwrap();
    assert!(unbiased.mean > 0.18, "{unbiased:?}");
    // Every harmonic counts for an element that is not odd: here the second dominates,
    // |G(2jw)|/|G(jw)| = 0.2041 against 0.0692 for the third.
    assert_eq!(lc.harmonics, Harmonics::All);
    let w = 2f64.sqrt();
    let ratio = [2.0, 3.0, 4.0, 5.0].iter().map(|n| mag_ex3(n * w)).fold(0.0, f64::max) / mag_ex3(w);
    assert!(abs_diff_eq!(lc.harmonic_ratio, ratio, epsilon = 1e-12), "{} vs {ratio}", lc.harmonic_ratio);
    assert!(ratio > 0.2, "{} vs {ratio}", lc.harmonic_ratio);
    // The averaged bias is stable on its own (G ~ 6/s, K0 dF0/dB = 6 * 0.4024 > 0), Loeb with
    // the bias following the amplitude is positive, and the cycle is stable.
    assert_eq!(lc.bias_loop_stable, Some(true));
    assert!(lc.undecided.is_none() && lc.loeb > 0.0 && lc.stable);
    // The same search is not exhaustive (a custom element), and says so.
    assert!(!p.search.exhaustive && p.search.bias_note.is_some());
}

#[test]
fn clamp_before_a_plant_with_finite_dc_gain() {
    // 12/(s+1)^3: G(0) = 12, crossing w = sqrt 3 with G = -3/2, so B + 12 F0(A, B) = 0 and
    // N1 = 2/3. mpmath (30 digits): A = 1.11893495593988881005813350443,
    // B = -0.203558229587928976813715971025.
    let g = Tf::new(&[12.0], &[1.0, 3.0, 3.0, 1.0]).unwrap();
    let p = predict(&g, &Element::custom(CLAMP).unwrap()).unwrap();
    assert_eq!(p.limit_cycles.len(), 1, "{:?}", p.limit_cycles);
    let lc = &p.limit_cycles[0];
    assert!(abs_diff_eq!(lc.amplitude, 1.118_934_955_939_889, epsilon = 1e-10), "{}", lc.amplitude);
    assert!(abs_diff_eq!(lc.bias, -0.203_558_229_587_929, epsilon = 1e-10), "{}", lc.bias);
    assert_abs_diff_eq!(lc.frequency, 3f64.sqrt(), epsilon = 1e-12);
    // Small amplitudes stay in the linear piece, N1 = 1 with B = 0: the gain kG meets the
    // locus from k = 1/(1 * 3/2) on.
    assert!(abs_diff_eq!(p.critical_gain.unwrap(), 2.0 / 3.0, epsilon = 1e-9), "{:?}", p.critical_gain);
}

#[test]
fn odd_custom_elements_keep_zero_bias() {
    // sat(x) as an expression is odd: the single-input path, B = 0, harmonics 3 and 5 only,
    // and the saturation's own answer (mpmath: 2.47541447246708434640).
    let p = predict(&g_ex3(), &Element::custom("sat(x)").unwrap()).unwrap();
    let lc = &p.limit_cycles[0];
    assert_eq!((lc.bias, lc.harmonics), (0.0, Harmonics::Odd));
    assert_abs_diff_eq!(lc.amplitude, 2.475_414_472_467_084, epsilon = 1e-9);
}

#[test]
fn an_element_that_never_changes_sign_has_no_balance_with_an_integrator() {
    // f = 1.5 + sat(x) >= 0.5: its mean cannot vanish, so no periodic balance exists.
    let p = predict(&g_ex3(), &Element::custom("1.5 + sat(x)").unwrap()).unwrap();
    assert!(p.limit_cycles.is_empty());
    assert!(p.warnings.iter().any(|w| w.contains("never changes sign")), "{:?}", p.warnings);
}
