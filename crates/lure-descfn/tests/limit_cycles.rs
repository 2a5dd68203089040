//! Limit-cycle prediction on the chapter's worked examples and on harder loops.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use approx::{abs_diff_eq, assert_abs_diff_eq};
use lure_descfn::{predict, DfError};
use lure_lti::Tf;
use lure_nonlinearities::Element;
use std::f64::consts::PI;

fn plant(num: &[f64], den: &[f64]) -> Tf {
    Tf::new(num, den).unwrap()
}

#[test]
fn example3_saturation() {
    // 12/(s(s+1)(s+2)) with unit saturation: N(A) = 1/2 at w = sqrt(2).
    // Reference amplitude: 2.4754144725... (solve (2/pi)(asin u + u sqrt(1-u^2)) = 1/2, A = 1/u,
    // 30-digit mpmath: 2.47541447246708434640).
    let p = predict(&plant(&[12.0], &[1.0, 3.0, 2.0, 0.0]), &Element::saturation(1.0, 1.0).unwrap()).unwrap();
    assert_eq!(p.limit_cycles.len(), 1);
    let lc = &p.limit_cycles[0];
    assert!(abs_diff_eq!(lc.amplitude, 2.475_414_472_467_084, epsilon = 1e-12), "{}", lc.amplitude);
    assert_abs_diff_eq!(lc.frequency, 2f64.sqrt(), epsilon = 1e-12);
    assert!(lc.stable && lc.loeb > 0.0 && lc.other_roots_stable == Some(true));
    assert_abs_diff_eq!(p.critical_gain.unwrap(), 0.5, epsilon = 1e-12);
    // |G(3jw)|/|G(jw)| for this plant at sqrt(2).
    let g = plant(&[12.0], &[1.0, 3.0, 2.0, 0.0]);
    let w = 2f64.sqrt();
    assert_abs_diff_eq!(lc.harmonic_ratio, g.freq(3.0 * w).norm() / g.freq(w).norm(), epsilon = 1e-15);
}

#[test]
fn example4_relay_with_hysteresis() {
    // 6/(s(s+1)(s+2)), M = 1, h = 0.2: the chapter's w = 1.242, A = 1.64 (to 1e-6 below from the
    // exact level crossing Im G = -pi h / 4).
    let g = plant(&[6.0], &[1.0, 3.0, 2.0, 0.0]);
    let p = predict(&g, &Element::relay(1.0, 0.0, 0.2).unwrap()).unwrap();
    assert_eq!(p.limit_cycles.len(), 1, "{:?}", p.limit_cycles);
    let lc = &p.limit_cycles[0];
    // Independent: w from the exact crossing of the horizontal locus, A from the real part.
    let c = g.level_crossings(-PI * 0.2 / 4.0, 100.0).unwrap().crossings[0];
    let a = ((4.0 * -c.g.re / PI).powi(2) + 0.04).sqrt();
    assert!(abs_diff_eq!(lc.frequency, c.frequency, epsilon = 1e-10), "{} vs {}", lc.frequency, c.frequency);
    assert!(abs_diff_eq!(lc.amplitude, a, epsilon = 1e-10), "{} vs {a}", lc.amplitude);
    assert_abs_diff_eq!(lc.frequency, 1.241_777, epsilon = 1e-6);
    assert_abs_diff_eq!(lc.amplitude, 1.639_063, epsilon = 1e-6);
    assert!(lc.stable);
    // The locus starts at -j pi h / 4 (A = h), the direction in which the integrator sends
    // G(jw) to infinity as w -> 0: arbitrarily small gains meet it.
    assert_eq!(p.critical_gain, Some(0.0));
    // The ideal relay on the same plant: w = sqrt(2), A = 4/pi.
    let p = predict(&g, &Element::relay(1.0, 0.0, 0.0).unwrap()).unwrap();
    assert_eq!(p.limit_cycles.len(), 1);
    assert_abs_diff_eq!(p.limit_cycles[0].frequency, 2f64.sqrt(), epsilon = 1e-12);
    assert_abs_diff_eq!(p.limit_cycles[0].amplitude, 4.0 / PI, epsilon = 1e-12);
    assert!(p.limit_cycles[0].stable);
    assert_eq!(p.critical_gain, Some(0.0));
}

#[test]
fn problem5_relay_and_problem7_dead_zone_threshold() {
    // Problem 5: relay M = 1 on 10/(s(s+2)(s+5)): G(j sqrt10) = -1/7, A = 4/(7 pi).
    let g = plant(&[10.0], &[1.0, 7.0, 10.0, 0.0]);
    let p = predict(&g, &Element::relay(1.0, 0.0, 0.0).unwrap()).unwrap();
    assert_eq!(p.limit_cycles.len(), 1);
    assert_abs_diff_eq!(p.limit_cycles[0].amplitude, 4.0 / (7.0 * PI), epsilon = 1e-13);
    assert!(p.limit_cycles[0].stable);
    // Problem 7: a dead zone of 0.5 needs loop gain above a threshold. kappa G(j sqrt10) = -kappa/7
    // must reach -1/N_max = -pi delta / (2M): kappa > 7 pi / 4.
    let rd = Element::relay(1.0, 0.5, 0.0).unwrap();
    let p = predict(&g, &rd).unwrap();
    assert!(p.limit_cycles.is_empty());
    assert!(abs_diff_eq!(p.critical_gain.unwrap(), 7.0 * PI / 4.0, epsilon = 1e-9), "{:?}", p.critical_gain);
}

#[test]
fn relay_with_dead_zone_above_threshold_has_two_cycles() {
    // Gain 7 pi/4 * 1.5 above the threshold: two cycles, the smaller unstable, the larger stable.
    let k = 7.0 * PI / 4.0 * 1.5;
    let g = plant(&[10.0 * k], &[1.0, 7.0, 10.0, 0.0]);
    let p = predict(&g, &Element::relay(1.0, 0.5, 0.0).unwrap()).unwrap();
    assert_eq!(p.limit_cycles.len(), 2, "{:?}", p.limit_cycles);
    let (small, large) = (&p.limit_cycles[0], &p.limit_cycles[1]);
    assert!(small.amplitude < 0.5 * 2f64.sqrt() && large.amplitude > 0.5 * 2f64.sqrt());
    assert!(!small.stable && large.stable);
    // Each solves N(A) = 7/k: (4/(pi A)) sqrt(1 - 0.25/A^2) = 7/k.
    for lc in [small, large] {
        let n = 4.0 / (PI * lc.amplitude) * (1.0 - 0.25 / lc.amplitude.powi(2)).sqrt();
        assert_abs_diff_eq!(n, 7.0 / k, epsilon = 1e-13);
    }
}

#[test]
fn stable_linear_loop_has_no_cycle() {
    // 1/(s+1)^3 with saturation: G never reaches -1 (|G| = 1/8 at the crossover): no cycle.
    let g = plant(&[1.0], &[1.0, 3.0, 3.0, 1.0]);
    let p = predict(&g, &Element::saturation(1.0, 1.0).unwrap()).unwrap();
    assert!(p.limit_cycles.is_empty());
    assert_abs_diff_eq!(p.critical_gain.unwrap(), 8.0, epsilon = 1e-12);
    // No phase crossover at all: no cycle and no critical gain.
    let g = plant(&[1.0], &[1.0, 1.0]);
    let p = predict(&g, &Element::relay(1.0, 0.0, 0.0).unwrap()).unwrap();
    assert!(p.limit_cycles.is_empty() && p.critical_gain.is_none());
}

#[test]
fn quantizer_gives_several_cycles_on_one_crossover() {
    // N of a unit quantiser oscillates between levels; a target 1/g crossing it several times.
    let g = plant(&[1.05 * 6.0], &[1.0, 3.0, 2.0, 0.0]); // G(j sqrt2) = -1.05
    let p = predict(&g, &Element::quantizer(1.0).unwrap()).unwrap();
    assert!(p.limit_cycles.len() >= 2, "{:?}", p.limit_cycles);
    for lc in &p.limit_cycles {
        assert_abs_diff_eq!(lc.n.re, 1.0 / 1.05, epsilon = 1e-12);
    }
}

#[test]
fn backlash_in_a_servo() {
    // Backlash (gap 0.5) before 4/(s(s+1)): a second-order plant never crosses the real axis,
    // but the backlash lag makes -1/N reach it.
    let g = plant(&[4.0], &[1.0, 1.0, 0.0]);
    let p = predict(&g, &Element::backlash(1.0, 0.5).unwrap()).unwrap();
    for lc in &p.limit_cycles {
        let resid = (1.0 + lc.n * lc.g).norm();
        assert!(resid < 1e-12, "{resid}");
    }
    assert!(!p.limit_cycles.is_empty());
}

#[test]
fn delay_plant_with_saturation() {
    // 2 e^{-s}/(s+1) with unit saturation: crossover at w = 2.028758, |G| = 0.884 < 1: no cycle;
    // with gain 4, |G| = 1.768: one stable cycle where N(A) = 1/1.768.
    let g = Tf::new(&[4.0], &[1.0, 1.0]).unwrap().with_delay(1.0).unwrap();
    let p = predict(&g, &Element::saturation(1.0, 1.0).unwrap()).unwrap();
    assert_eq!(p.limit_cycles.len(), 1, "{:?}", p.limit_cycles);
    let lc = &p.limit_cycles[0];
    assert_abs_diff_eq!(lc.frequency, 2.028_757_838_110_434, epsilon = 1e-9);
    assert_abs_diff_eq!(lc.n.re, -(1.0 / lc.g.re), epsilon = 1e-12);
    assert!(lc.stable && lc.other_roots_stable.is_none());
}

#[test]
fn improper_or_invalid_plants_fail_before_prediction() {
    assert!(Tf::new(&[1.0, 2.0, 3.0], &[1.0, 1.0]).is_err());
    let g = plant(&[1.0], &[1.0, 1.0]);
    let r = lure_descfn::predict_with(
        &g,
        &Element::saturation(1.0, 1.0).unwrap(),
        &lure_descfn::PredictOptions { max_frequency: Some(-1.0), ..Default::default() },
    );
    assert!(matches!(r, Err(DfError::Lti(_))));
}

#[test]
fn dead_zone_loop_has_one_unstable_cycle_and_exact_critical_gain() {
    // 10/(s(s+1)(s+2)) with a dead zone of 0.2: G(j sqrt 2) = -10/6, so N(A) = 0.6 once (N rises
    // from 0 to K = 1): an unstable cycle; the critical gain is 1/(K |G|) = 0.6 exactly (the
    // supremum of N is the limit K).
    let g = plant(&[10.0], &[1.0, 3.0, 2.0, 0.0]);
    let p = predict(&g, &Element::deadzone(1.0, 0.2).unwrap()).unwrap();
    assert_eq!(p.limit_cycles.len(), 1);
    assert!(!p.limit_cycles[0].stable);
    assert_abs_diff_eq!(p.limit_cycles[0].n.re, 0.6, epsilon = 1e-12);
    assert_abs_diff_eq!(p.critical_gain.unwrap(), 0.6, epsilon = 1e-12);
}

#[test]
fn hunting_ranges_say_which_gains_meet_the_locus() {
    use lure_descfn::GainInterval;
    let ex3 = plant(&[12.0], &[1.0, 3.0, 2.0, 0.0]);
    let every = vec![GainInterval { from: 0.0, to: None }];
    // Ideal relay and cubic: N takes every value in (0, inf), so every gain does; the critical
    // gain 0 is the infimum, not a margin.
    for e in [Element::relay(1.0, 0.0, 0.0).unwrap(), Element::cubic(2.0).unwrap()] {
        let p = predict(&ex3, &e).unwrap();
        assert_eq!(p.hunting_range, every, "{e:?}");
        assert_eq!(p.critical_gain, Some(0.0));
    }
    // Saturation: N in (0, 1], so k |G(j sqrt 2)| N = 1 needs k >= 1/2, and every larger gain.
    let p = predict(&ex3, &Element::saturation(1.0, 1.0).unwrap()).unwrap();
    assert_eq!(p.hunting_range, vec![GainInterval { from: 0.5, to: None }]);
    // Problem 7's relay with dead zone: N peaks at 2M/(pi delta), so k >= 7 pi/4.
    let p = predict(&plant(&[10.0], &[1.0, 7.0, 10.0, 0.0]), &Element::relay(1.0, 0.5, 0.0).unwrap()).unwrap();
    assert_eq!(p.hunting_range.len(), 1);
    assert_abs_diff_eq!(p.hunting_range[0].from, 7.0 * PI / 4.0, epsilon = 1e-12);
    assert!(p.hunting_range[0].to.is_none());
    // No crossing: no gain.
    let p = predict(&plant(&[1.0], &[1.0, 1.0]), &Element::saturation(1.0, 1.0).unwrap()).unwrap();
    assert!(p.hunting_range.is_empty() && p.critical_gain.is_none());
}

#[test]
fn conditionally_stable_loop_hunting_ranges() {
    // G = 400 (s+1)^2 / (s^3 (s+10)^2) crosses the negative real axis twice; mpmath (30 digits,
    // Im G = 0 by findroot from a 4000-point scan): w1 = 1.29843788128357565675589116269 with
    // G = -4.82649660733892988895736440379, w2 = 7.70156211871642434324410883731 with
    // G = -0.331503392661070111042635596208.
    let g = plant(&[400.0, 800.0, 400.0], &[1.0, 20.0, 100.0, 0.0, 0.0, 0.0]);
    let (g1, g2) = (4.826_496_607_338_93, 0.331_503_392_661_070_1);
    // Saturation: N in (0, 1] on both crossings; the union starts at the larger |G|: the critical
    // gain is the lower end of the hunting range, 1/|g1|, not a stability margin.
    let p = predict(&g, &Element::saturation(1.0, 1.0).unwrap()).unwrap();
    assert_eq!(p.hunting_range.len(), 1, "{:?}", p.hunting_range);
    assert_abs_diff_eq!(p.hunting_range[0].from, 1.0 / g1, epsilon = 1e-12);
    assert!(p.hunting_range[0].to.is_none());
    assert_eq!(p.limit_cycles.len(), 1, "{:?}", p.limit_cycles);
    assert_abs_diff_eq!(p.limit_cycles[0].frequency, 1.298_437_881_283_575_7, epsilon = 1e-10);
    // x + 0.5 sat(x): N = 1 + N_sat/2 in (1, 1.5], so each crossing gives k in
    // [1/(1.5 |g|), 1/|g|): two disjoint intervals, the loop as given (k = 1) between them.
    let p = predict(&g, &Element::custom("x + 0.5*sat(x)").unwrap()).unwrap();
    assert_eq!(p.hunting_range.len(), 2, "{:?}", p.hunting_range);
    let want = [(1.0 / (1.5 * g1), 1.0 / g1), (1.0 / (1.5 * g2), 1.0 / g2)];
    for (got, (lo, hi)) in p.hunting_range.iter().zip(want) {
        // The upper ends are N's limit 1 at infinite amplitude, approached at the end of the
        // searched range (1 + 2/(pi 10^6) there).
        assert!(abs_diff_eq!(got.from, lo, epsilon = 1e-12 * lo), "{got:?} vs {lo}");
        assert!(abs_diff_eq!(got.to.unwrap(), hi, epsilon = 1e-5 * hi), "{got:?} vs {hi}");
    }
    assert!(p.limit_cycles.is_empty() && !p.search.exhaustive);
}
