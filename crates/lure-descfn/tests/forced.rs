//! The forced describing-function response against independent references: brute-force dense
//! scans of $E|1 + N(E)G(j\omega)| - R$ written here with the textbook formulas (or a numeric
//! Fourier integral of the element's output), and fold frequencies computed with mpmath.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::too_many_arguments,
    clippy::excessive_precision,
    missing_docs
)]

use approx::assert_relative_eq;
use lure_descfn::{forced_response, gain_branches, ForcedError, StabilityBasis, Sweep};
use lure_lti::Tf;
use lure_nonlinearities::Element;
use num_complex::Complex64;
use std::f64::consts::PI;

/// Saturation of unit slope and breakpoint (Gelb & Vander Velde 1968, table 2.1), written out.
fn n_sat(e: f64) -> Complex64 {
    let v = if e <= 1.0 { 1.0 } else { 2.0 / PI * ((1.0 / e).asin() + (1.0 / e) * (1.0 - 1.0 / (e * e)).sqrt()) };
    Complex64::new(v, 0.0)
}

fn n_cubic(e: f64) -> Complex64 {
    Complex64::new(0.75 * e * e, 0.0)
}

/// Backlash of unit slope and total gap `b` by direct simulation of the play over one steady
/// cycle and the midpoint rule on `m` points (independent of the library's closed form).
fn n_backlash_numeric(e: f64, b: f64, m: usize) -> Complex64 {
    let c = b / 2.0;
    if e <= c {
        return Complex64::new(0.0, 0.0);
    }
    // Steady state at theta = pi/2: the output is e - c and the input starts to fall.
    let mut y = e - c;
    let (mut b1, mut a1) = (0.0, 0.0);
    let h = 2.0 * PI / m as f64;
    for k in 0..m {
        let th = PI / 2.0 + (k as f64 + 0.5) * h;
        let x = e * th.sin();
        if x - y > c {
            y = x - c;
        } else if y - x > c {
            y = x + c;
        }
        b1 += y * th.sin() * h;
        a1 += y * th.cos() * h;
    }
    Complex64::new(b1 / (PI * e), a1 / (PI * e))
}

fn g_of(w: f64, k: f64, delay: f64) -> Complex64 {
    let s = Complex64::new(0.0, w);
    k * (-s * delay).exp() / (s * s + 0.2 * s + 1.0)
}

/// Every root of `r(E) = R` by sign changes on `m` log-spaced points of `[lo, hi]` and
/// bisection to the last place.
fn brute_roots(r: &dyn Fn(f64) -> f64, big_r: f64, lo: f64, hi: f64, m: usize) -> Vec<f64> {
    let mut out = Vec::new();
    let x = |k: usize| lo * (hi / lo).powf(k as f64 / m as f64);
    let mut xa = x(0);
    let mut fa = r(xa) - big_r;
    for k in 1..=m {
        let xb = x(k);
        let fb = r(xb) - big_r;
        if (fa > 0.0) != (fb > 0.0) {
            let (mut a, mut b, mut f_a) = (xa, xb, fa);
            for _ in 0..200 {
                let mid = 0.5 * (a + b);
                if mid <= a || mid >= b {
                    break;
                }
                let fm = r(mid) - big_r;
                if (fm > 0.0) == (f_a > 0.0) {
                    a = mid;
                    f_a = fm;
                } else {
                    b = mid;
                }
            }
            out.push(0.5 * (a + b));
        }
        xa = xb;
        fa = fb;
    }
    out
}

fn big_r(n: &dyn Fn(f64) -> Complex64, g: Complex64) -> impl Fn(f64) -> f64 + '_ {
    move |e: f64| (e + e * n(e) * g).norm()
}

/// Compares every grid frequency of a response with the brute-force roots; the stability with
/// the sign of a central difference of R(E) (the fold criterion, for a stable plant and a
/// memoryless element).
fn compare_with_scan(
    resp: &lure_descfn::ForcedResponse,
    n: &dyn Fn(f64) -> Complex64,
    g: &dyn Fn(f64) -> Complex64,
    lo: f64,
    hi: f64,
    m: usize,
    tol: f64,
    check_stability: bool,
) {
    for p in &resp.response {
        let gw = g(p.frequency);
        let r = big_r(n, gw);
        let roots = brute_roots(&r, resp.input_amplitude, lo, hi, m);
        let got: Vec<f64> = p.solutions.iter().map(|s| s.error_amplitude).collect();
        assert_eq!(got.len(), roots.len(), "w = {}: {got:?} vs {roots:?}", p.frequency);
        for (s, &e) in p.solutions.iter().zip(&roots) {
            assert_relative_eq!(s.error_amplitude, e, max_relative = tol);
            let y = (n(e) * e * gw).norm();
            assert_relative_eq!(s.output_amplitude, y, max_relative = tol * 10.0);
            let ph = (n(e) * gw / (1.0 + n(e) * gw)).arg();
            assert!(approx::abs_diff_eq!(s.output_phase, ph, epsilon = 1e-6), "{} vs {ph}", s.output_phase);
            if check_stability {
                let d = (r(e * (1.0 + 1e-7)) - r(e * (1.0 - 1e-7))) / (2e-7 * e);
                assert_eq!(s.stable, d > 0.0, "w = {}, E = {e}, dR/dE = {d}", p.frequency);
            }
        }
    }
}

/// The number of roots at `w`, by the scan over the whole range plus a dense window around
/// `e_near` (to resolve the two roots that are about to merge at a fold).
fn count_near(n: &dyn Fn(f64) -> Complex64, g: Complex64, big: f64, lo: f64, hi: f64, e_near: f64) -> usize {
    let r = big_r(n, g);
    let (wlo, whi) = (e_near * 0.97, e_near * 1.03);
    let outside: Vec<f64> =
        brute_roots(&r, big, lo, hi, 200_000).into_iter().filter(|e| *e < wlo || *e > whi).collect();
    outside.len() + brute_roots(&r, big, wlo, whi, 1_000_000).len()
}

/// Saturation (softening) before G = 4/(s^2 + 0.2 s + 1), R = 1. Fold frequencies and
/// amplitudes from mpmath (40 digits, findroot on E|1+N(E)G| = R and its E-derivative = 0):
/// w = 1.4778841480984073715 (E = 4.0006647546734521451, Y = 4.1290642173116247861) and
/// w = 1.7407612392824665271 (E = 1.0972542107703904409, Y = 2.0641216152934811265).
#[test]
fn saturation_jump_resonance_against_scan_and_mpmath() {
    let g = Tf::new(&[4.0], &[1.0, 0.2, 1.0]).unwrap();
    let f = Element::saturation(1.0, 1.0).unwrap();
    let resp = forced_response(&g, &f, 1.0, 1.0, 2.5, 61).unwrap();
    assert!(resp.exhaustive, "{:?}", resp.warnings);
    compare_with_scan(&resp, &n_sat, &|w| g_of(w, 4.0, 0.0), 1e-4, 1e3, 1_000_000, 1e-9, true);
    assert_eq!(resp.jumps.len(), 2);
    let (j1, j2) = (&resp.jumps[0], &resp.jumps[1]);
    assert_relative_eq!(j1.frequency, 1.477_884_148_098_407_4, max_relative = 1e-9);
    assert_relative_eq!(j2.frequency, 1.740_761_239_282_466_5, max_relative = 1e-9);
    assert_relative_eq!(j1.error_amplitude, 4.000_664_754_673_452, max_relative = 1e-7);
    assert_relative_eq!(j2.error_amplitude, 1.097_254_210_770_390_4, max_relative = 1e-7);
    assert_relative_eq!(j1.from_output_amplitude, 4.129_064_217_311_625, max_relative = 1e-7);
    assert_relative_eq!(j2.from_output_amplitude, 2.064_121_615_293_481, max_relative = 1e-7);
    // The brute-force counts bracket each fold within 1e-9 (relative) from both sides: the
    // pair exists above w1 (met by a decreasing sweep) and below w2 (an increasing sweep).
    for (j, pair_above) in [(j1, true), (j2, false)] {
        let below = count_near(&n_sat, g_of(j.frequency * (1.0 - 1e-9), 4.0, 0.0), 1.0, 1e-4, 1e3, j.error_amplitude);
        let above = count_near(&n_sat, g_of(j.frequency * (1.0 + 1e-9), 4.0, 0.0), 1.0, 1e-4, 1e3, j.error_amplitude);
        if pair_above {
            assert_eq!((below, above), (1, 3));
            assert_eq!(j.sweep, Sweep::Decreasing);
        } else {
            assert_eq!((below, above), (3, 1));
            assert_eq!(j.sweep, Sweep::Increasing);
        }
        // The landing point: the other root at the fold frequency, by brute force.
        let gw = g_of(j.frequency, 4.0, 0.0);
        let others: Vec<f64> = brute_roots(&big_r(&n_sat, gw), 1.0, 1e-4, 1e3, 1_000_000)
            .into_iter()
            .filter(|e| (e / j.error_amplitude).ln().abs() > 0.05)
            .collect();
        assert_eq!(others.len(), 1, "{others:?}");
        let y = (n_sat(others[0]) * others[0] * gw).norm();
        assert_relative_eq!(j.to_output_amplitude.unwrap(), y, max_relative = 1e-8);
    }
    assert_eq!(resp.three_solution_bands.len(), 1);
    let band = &resp.three_solution_bands[0];
    assert!(band.from_is_fold && band.to_is_fold);
    assert_eq!((band.from, band.to), (j1.frequency, j2.frequency));
    assert_eq!(band.solutions, 3);
}

/// Cubic (hardening) c e^3 with c = 1 before G = 1/(s^2 + 0.2 s + 1), R = 0.5: one fold, from
/// mpmath as above, w = 1.4733392653801149048 (E = 0.75655235742656871126,
/// Y = 0.26901945938481583574); above it three solutions persist (the middle root
/// approaches |1 + N G| = 0 as G -> -1/w^2).
#[test]
fn cubic_hardening_against_scan_and_mpmath() {
    let g = Tf::new(&[1.0], &[1.0, 0.2, 1.0]).unwrap();
    let f = Element::cubic(1.0).unwrap();
    let resp = forced_response(&g, &f, 0.5, 1.0, 3.0, 41).unwrap();
    assert!(resp.exhaustive, "{:?}", resp.warnings);
    compare_with_scan(&resp, &n_cubic, &|w| g_of(w, 1.0, 0.0), 1e-5, 1e3, 1_000_000, 1e-9, true);
    assert_eq!(resp.jumps.len(), 1);
    let j = &resp.jumps[0];
    assert_relative_eq!(j.frequency, 1.473_339_265_380_114_9, max_relative = 1e-9);
    assert_relative_eq!(j.error_amplitude, 0.756_552_357_426_568_7, max_relative = 1e-7);
    assert_relative_eq!(j.from_output_amplitude, 0.269_019_459_384_815_8, max_relative = 1e-7);
    let below = count_near(&n_cubic, g_of(j.frequency * (1.0 - 1e-9), 1.0, 0.0), 0.5, 1e-5, 1e3, j.error_amplitude);
    let above = count_near(&n_cubic, g_of(j.frequency * (1.0 + 1e-9), 1.0, 0.0), 0.5, 1e-5, 1e3, j.error_amplitude);
    assert_eq!((below, above), (1, 3));
    assert_eq!(j.sweep, Sweep::Decreasing);
    assert_eq!(resp.three_solution_bands.len(), 1);
    let band = &resp.three_solution_bands[0];
    assert_eq!(band.from, j.frequency);
    assert!(band.from_is_fold && !band.to_is_fold);
    assert_eq!(band.to, 3.0);
}

/// Saturation before 4 e^{-0.05 s}/(s^2 + 0.2 s + 1), R = 1: folds from mpmath
/// w = 1.4124131793356347551 and w = 1.7336736593681873782; stability by the fold criterion.
#[test]
fn dead_time_plant_against_scan_and_mpmath() {
    let g = Tf::new(&[4.0], &[1.0, 0.2, 1.0]).unwrap().with_delay(0.05).unwrap();
    let f = Element::saturation(1.0, 1.0).unwrap();
    let resp = forced_response(&g, &f, 1.0, 1.0, 2.5, 41).unwrap();
    compare_with_scan(&resp, &n_sat, &|w| g_of(w, 4.0, 0.05), 1e-4, 1e3, 1_000_000, 1e-9, true);
    assert_eq!(resp.jumps.len(), 2);
    assert_relative_eq!(resp.jumps[0].frequency, 1.412_413_179_335_634_8, max_relative = 1e-9);
    assert_relative_eq!(resp.jumps[1].frequency, 1.733_673_659_368_187_4, max_relative = 1e-9);
    assert!(resp
        .response
        .iter()
        .flat_map(|p| &p.solutions)
        .filter(|s| s.stable)
        .all(|s| s.basis == StabilityBasis::FoldOnly));
    assert!(resp.warnings.iter().any(|w| w.contains("dead time")));
}

/// Backlash (memory, complex N) of unit slope and gap 2 before 4/(s^2 + 0.2 s + 1), R = 0.5
/// (below the threshold 1, so E = R with the element at rest is one solution everywhere):
/// the roots against a scan whose N is a numeric Fourier integral of the simulated play
/// (midpoint rule, 20 000 points: about 1e-8 relative), and the count changes against the jumps.
#[test]
fn backlash_against_numeric_scan() {
    let gap = 2.0;
    let g = Tf::new(&[4.0], &[1.0, 0.2, 1.0]).unwrap();
    let f = Element::backlash(1.0, gap).unwrap();
    let resp = forced_response(&g, &f, 0.5, 0.8, 2.5, 35).unwrap();
    assert!(resp.exhaustive, "{:?}", resp.warnings);
    // N on a grid once (it does not depend on w), then linear-in-log interpolation for the
    // sign changes and the exact numeric N for the bisection.
    let (lo, hi, m): (f64, f64, usize) = (1.0 * (1.0 + 1e-9), 100.0, 4000);
    let xs: Vec<f64> = (0..=m).map(|k| lo * (hi / lo).powf(k as f64 / m as f64)).collect();
    let ns: Vec<Complex64> = xs.iter().map(|&e| n_backlash_numeric(e, gap, 20_000)).collect();
    let mut counts = Vec::new();
    for p in &resp.response {
        let gw = g_of(p.frequency, 4.0, 0.0);
        let r = |e: f64| (e + e * n_backlash_numeric(e, gap, 20_000) * gw).norm() - 0.5;
        // At rest below the threshold: e = r, E = R = 0.5.
        let mut roots = vec![0.5];
        for k in 0..m {
            let fa = (xs[k] + xs[k] * ns[k] * gw).norm() - 0.5;
            let fb = (xs[k + 1] + xs[k + 1] * ns[k + 1] * gw).norm() - 0.5;
            if (fa > 0.0) != (fb > 0.0) {
                let (mut a, mut b) = (xs[k], xs[k + 1]);
                for _ in 0..60 {
                    let mid = 0.5 * (a + b);
                    if (r(mid) > 0.0) == (fa > 0.0) {
                        a = mid;
                    } else {
                        b = mid;
                    }
                }
                roots.push(0.5 * (a + b));
            }
        }
        let got: Vec<f64> = p.solutions.iter().map(|s| s.error_amplitude).collect();
        assert_eq!(got.len(), roots.len(), "w = {}: {got:?} vs {roots:?}", p.frequency);
        for (a, b) in got.iter().zip(&roots) {
            assert_relative_eq!(*a, *b, max_relative = 1e-6);
        }
        // The middle root of three is on the falling part of R(E): unstable.
        if got.len() == 3 {
            assert!(!p.solutions[1].stable);
            assert!(p.solutions[1].slope < 0.0);
        }
        counts.push(roots.len() as i64);
    }
    // Every change of the count between grid frequencies is explained by jumps in the cell.
    let ws: Vec<f64> = resp.response.iter().map(|p| p.frequency).collect();
    for i in 0..ws.len() - 1 {
        let inside: Vec<_> = resp.jumps.iter().filter(|j| j.frequency > ws[i] && j.frequency < ws[i + 1]).collect();
        let net: i64 = inside.iter().map(|j| if j.sweep == Sweep::Increasing { -2 } else { 2 }).sum();
        assert_eq!(net, counts[i + 1] - counts[i], "cell {} .. {}", ws[i], ws[i + 1]);
    }
    // Two bands of three solutions (the scan above: 0.97..1.10 and 2.11..2.23 rad/s).
    assert_eq!(resp.jumps.len(), 4);
    assert_eq!(resp.three_solution_bands.len(), 2);
}

#[test]
fn bad_inputs_are_typed_errors_naming_the_field() {
    let g = Tf::new(&[4.0], &[1.0, 0.2, 1.0]).unwrap();
    let f = Element::saturation(1.0, 1.0).unwrap();
    let field = |r: Result<lure_descfn::ForcedResponse, ForcedError>| match r {
        Err(ForcedError::InvalidInput { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    assert_eq!(field(forced_response(&g, &f, 0.0, 1.0, 2.0, 10)), "amplitude");
    assert_eq!(field(forced_response(&g, &f, -1.0, 1.0, 2.0, 10)), "amplitude");
    assert_eq!(field(forced_response(&g, &f, f64::NAN, 1.0, 2.0, 10)), "amplitude");
    assert_eq!(field(forced_response(&g, &f, 1.0, 2.0, 2.0, 10)), "frequencies");
    assert_eq!(field(forced_response(&g, &f, 1.0, 3.0, 2.0, 10)), "frequencies");
    assert_eq!(field(forced_response(&g, &f, 1.0, 0.0, 2.0, 10)), "frequencies");
    assert_eq!(field(forced_response(&g, &f, 1.0, f64::NAN, 2.0, 10)), "frequencies");
    assert_eq!(field(forced_response(&g, &f, 1.0, 1.0, f64::INFINITY, 10)), "frequencies");
    assert_eq!(field(forced_response(&g, &f, 1.0, 1.0, 2.0, 0)), "points");
    assert_eq!(field(forced_response(&g, &f, 1.0, 1.0, 2.0, 1)), "points");
    assert_eq!(field(forced_response(&g, &f, 1.0, 1.0, 2.0, 10_000_000)), "points");
    let gfield = |r: Result<lure_descfn::GainBranches, ForcedError>| match r {
        Err(ForcedError::InvalidInput { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    assert_eq!(gfield(gain_branches(&g, &f, 0.0, 2.0, 10)), "gain");
    assert_eq!(gfield(gain_branches(&g, &f, 2.0, 1.0, 10)), "gain");
    assert_eq!(gfield(gain_branches(&g, &f, 1.0, f64::NAN, 10)), "gain");
    assert_eq!(gfield(gain_branches(&g, &f, 1.0, 2.0, 0)), "points");
    // A pole on the imaginary axis at a grid frequency.
    let gi = Tf::new(&[1.0], &[1.0, 0.0, 1.0]).unwrap();
    assert_eq!(field(forced_response(&gi, &f, 1.0, 0.5, 1.0, 2)), "frequencies");
}

/// Problem 7 of the chapter: a relay of output 1 with dead zone 0.5 before
/// K * 10/(s (s+2) (s+5)). The crossover is at w = sqrt(10) where G = -1/7 (Routh:
/// D(jw) = -7 j w^2 ... = -70 at w^2 = 10), and N has its maximum 2M/(pi delta) = 4/pi at
/// A = delta sqrt 2, so the two cycles are born in a fold at K = 7 pi / 4, which is also the
/// critical gain (closed form).
#[test]
fn problem_7_fold_in_the_gain_is_the_closed_form() {
    let g = Tf::new(&[10.0], &[1.0, 7.0, 10.0, 0.0]).unwrap();
    let f = Element::relay(1.0, 0.5, 0.0).unwrap();
    let b = gain_branches(&g, &f, 4.0, 8.0, 41).unwrap();
    let k_fold = 7.0 * PI / 4.0;
    assert_eq!(b.folds.len(), 1, "{:?}", b.folds);
    assert_relative_eq!(b.folds[0].gain, k_fold, max_relative = 1e-9);
    assert_relative_eq!(b.folds[0].amplitude, 0.5 * 2f64.sqrt(), max_relative = 1e-7);
    assert_relative_eq!(b.folds[0].frequency, 10f64.sqrt(), max_relative = 1e-9);
    assert_relative_eq!(b.critical_gain.unwrap(), k_fold, max_relative = 1e-9);
    for p in &b.df {
        if p.gain < k_fold {
            assert!(p.cycles.is_empty(), "K = {}: {:?}", p.gain, p.cycles);
        } else {
            // Two cycles: K N(A) / 7 = 1, N(A) = (4/(pi A)) sqrt(1 - 0.25/A^2); the small one
            // unstable, the large one stable (N decreasing there).
            assert_eq!(p.cycles.len(), 2, "K = {}", p.gain);
            for c in &p.cycles {
                let n = 4.0 / (PI * c.amplitude) * (1.0 - 0.25 / (c.amplitude * c.amplitude)).sqrt();
                assert_relative_eq!(p.gain * n / 7.0, 1.0, max_relative = 1e-9);
                assert_relative_eq!(c.frequency, 10f64.sqrt(), max_relative = 1e-9);
            }
            assert!(!p.cycles[0].stable && p.cycles[1].stable);
        }
    }
}

/// In the linear regime (a saturation whose breakpoint 10 is never reached at R = 0.1) the
/// forced solution is $E = R/|1 + G|$ and its stability is that of the closed loop $D + N_G$
/// (closed form / Routh): 1/(s^2 - 0.1 s + 1) gives s^2 - 0.1 s + 2 (unstable),
/// 1/(s^2 + 0.1 s + 1) gives s^2 + 0.1 s + 2 (stable), 3/(s - 1) (unstable plant) gives s + 2
/// (stable) and 0.5/(s - 1) gives s - 0.5 (unstable), although dR/dE = |1 + G| > 0 in every case.
#[test]
fn linear_regime_stability_is_the_closed_loops() {
    let f = Element::saturation(1.0, 10.0).unwrap();
    let cases: [(&[f64], &[f64], bool); 4] = [
        (&[1.0], &[1.0, -0.1, 1.0], false),
        (&[1.0], &[1.0, 0.1, 1.0], true),
        (&[3.0], &[1.0, -1.0], true),
        (&[0.5], &[1.0, -1.0], false),
    ];
    for (num, den, stable) in cases {
        let g = Tf::new(num, den).unwrap();
        let resp = forced_response(&g, &f, 0.1, 0.3, 3.0, 7).unwrap();
        for p in &resp.response {
            assert_eq!(p.solutions.len(), 1);
            let s = &p.solutions[0];
            let gw = g.freq(p.frequency);
            assert_relative_eq!(s.error_amplitude, 0.1 / (1.0 + gw).norm(), max_relative = 1e-12);
            assert!(s.slope > 0.0);
            assert_eq!(s.basis, StabilityBasis::Characteristic);
            assert_eq!(s.stable, stable, "{num:?}/{den:?} at w = {}", p.frequency);
        }
        assert!(resp.jumps.is_empty());
    }
}

/// The ideal relay (m = 4M/pi constant, solved exactly as a quadratic) and Coulomb friction
/// against the brute-force scan with the textbook N = 4M/(pi E) (+ viscous c).
#[test]
fn relay_and_coulomb_against_scan() {
    let g = Tf::new(&[4.0], &[1.0, 0.2, 1.0]).unwrap();
    let relay = Element::relay(1.0, 0.0, 0.0).unwrap();
    let resp = forced_response(&g, &relay, 2.0, 0.5, 3.0, 31).unwrap();
    let n_relay = |e: f64| Complex64::new(4.0 / (PI * e), 0.0);
    compare_with_scan(&resp, &n_relay, &|w| g_of(w, 4.0, 0.0), 1e-6, 1e4, 1_000_000, 1e-9, true);
    let coulomb = Element::coulomb(0.5, 0.3).unwrap();
    let resp = forced_response(&g, &coulomb, 1.0, 0.5, 3.0, 31).unwrap();
    let n_coulomb = |e: f64| Complex64::new(2.0 / (PI * e) + 0.3, 0.0);
    compare_with_scan(&resp, &n_coulomb, &|w| g_of(w, 4.0, 0.0), 1e-6, 1e4, 1_000_000, 1e-9, true);
}

/// Relay with hysteresis (memory) in the gain branches of the chapter's Example 4 plant
/// 6/(s(s+1)(s+2)): every cycle on the grid solves 1 + K N(A) G(jw) = 0 with the textbook
/// N = (4M/(pi A)) e^{-j asin(h/A)}, and the locus (a horizontal half-line) gives no fold.
#[test]
fn hysteresis_relay_branches_solve_the_balance() {
    let g = Tf::new(&[6.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    let f = Element::relay(1.0, 0.0, 0.2).unwrap();
    let b = gain_branches(&g, &f, 0.5, 2.0, 7).unwrap();
    assert!(b.folds.is_empty(), "{:?}", b.folds);
    for p in &b.df {
        assert_eq!(p.cycles.len(), 1, "K = {}", p.gain);
        let c = &p.cycles[0];
        let n = 4.0 / (PI * c.amplitude) * Complex64::from_polar(1.0, -(0.2 / c.amplitude).asin());
        let s = Complex64::new(0.0, c.frequency);
        let gw = 6.0 / (s * (s + 1.0) * (s + 2.0));
        assert!((1.0 + p.gain * n * gw).norm() < 1e-9, "K = {}: {}", p.gain, (1.0 + p.gain * n * gw).norm());
        assert!(c.stable);
    }
}

/// Off the comfortable path: the saturation case of `saturation_jump_resonance_against_scan_and_mpmath`
/// rescaled in time (G(s/1000): every frequency times 1000) and in amplitude (slope 2,
/// breakpoint 1e-3, plant 2/(...), R = 1e-3: N_{K,S}(E) = K N_{1,1}(E/S), so every E is
/// times 1e-3 and the loop gain unchanged). The fold frequencies are the mpmath ones, scaled.
#[test]
fn rescaled_saturation_folds_scale_exactly() {
    let f = Element::saturation(1.0, 1.0).unwrap();
    let g = Tf::new(&[4e6], &[1.0, 200.0, 1e6]).unwrap();
    let resp = forced_response(&g, &f, 1.0, 1000.0, 2500.0, 31).unwrap();
    assert!(resp.exhaustive);
    assert_eq!(resp.jumps.len(), 2);
    assert_relative_eq!(resp.jumps[0].frequency, 1_477.884_148_098_407_4, max_relative = 1e-9);
    assert_relative_eq!(resp.jumps[1].frequency, 1_740.761_239_282_466_5, max_relative = 1e-9);
    let f = Element::saturation(2.0, 1e-3).unwrap();
    let g = Tf::new(&[2.0], &[1.0, 0.2, 1.0]).unwrap();
    let resp = forced_response(&g, &f, 1e-3, 1.0, 2.5, 31).unwrap();
    assert!(resp.exhaustive);
    assert_eq!(resp.jumps.len(), 2);
    assert_relative_eq!(resp.jumps[0].frequency, 1.477_884_148_098_407_4, max_relative = 1e-9);
    assert_relative_eq!(resp.jumps[1].frequency, 1.740_761_239_282_466_5, max_relative = 1e-9);
    assert_relative_eq!(resp.jumps[0].error_amplitude, 4.000_664_754_673_452e-3, max_relative = 1e-7);
    assert_relative_eq!(resp.jumps[1].from_output_amplitude, 2.064_121_615_293_481e-3, max_relative = 1e-7);
    // Several input amplitudes: the counts and roots against the scan.
    let g = Tf::new(&[4.0], &[1.0, 0.2, 1.0]).unwrap();
    let f = Element::saturation(1.0, 1.0).unwrap();
    for r in [0.3, 0.7, 2.0, 5.0] {
        let resp = forced_response(&g, &f, r, 0.8, 3.0, 23).unwrap();
        assert!(resp.exhaustive, "R = {r}: {:?}", resp.warnings);
        compare_with_scan(&resp, &n_sat, &|w| g_of(w, 4.0, 0.0), 1e-4, 1e4, 300_000, 1e-9, true);
        assert_eq!(resp.jumps.len(), 2, "R = {r}");
    }
}

/// A custom element `sat(x)` (numeric describing function, no tail bound): the same roots as
/// the brute-force scan with the textbook saturation, and the response marked not exhaustive.
#[test]
fn custom_element_against_scan() {
    let g = Tf::new(&[4.0], &[1.0, 0.2, 1.0]).unwrap();
    let f = Element::custom("sat(x)").unwrap();
    let resp = forced_response(&g, &f, 1.0, 1.2, 2.0, 9).unwrap();
    assert!(!resp.exhaustive);
    compare_with_scan(&resp, &n_sat, &|w| g_of(w, 4.0, 0.0), 1e-4, 1e4, 300_000, 1e-8, true);
    assert_eq!(resp.jumps.len(), 2);
    assert_relative_eq!(resp.jumps[0].frequency, 1.477_884_148_098_407_4, max_relative = 1e-8);
}
