//! Scale invariance and the form a plant was given in.
//!
//! Expected values come from closed forms named at each test (the phase condition
//! $\sum\arg = k\pi$, Vieta, Routh), from scalar equations solved here by bisection, or from
//! mpmath at 60 digits (the script is quoted where used).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use approx::{abs_diff_eq, assert_abs_diff_eq};
use lure_lti::{Complex64, LtiError, Tf};
use proptest::prelude::*;
use std::f64::consts::PI;

fn c(re: f64, im: f64) -> Complex64 {
    Complex64::new(re, im)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The time scales of the scale-invariance checks.
const SCALES: [f64; 6] = [1e-6, 1e-3, 1.0, 1e3, 1e6, 1e7];

/// Bisection of a scalar function with a sign change on [a, b] to the last bits.
fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let fa = f(a);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if (f(m) > 0.0) == (fa > 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// Example 3, $12/(s(s+1)(s+2))$, with time scaled by $a$:
/// $12a^3/(s(s+a)(s+2a)) = 12a^3/(s^3 + 3a s^2 + 2a^2 s)$. Closed form: $\operatorname{Im}D(j\omega)
/// = \omega(2a^2 - \omega^2) = 0$ at $\omega = \sqrt2\,a$, where $G = 12a^3/(-3a\cdot 2a^2) = -2$.
#[test]
fn example3_time_scaled_crosses_at_sqrt2_a() {
    for a in SCALES {
        let by_coefficients = Tf::new(&[12.0 * a * a * a], &[1.0, 3.0 * a, 2.0 * a * a, 0.0]).unwrap();
        let by_factors = Tf::from_zpk(&[], &[c(0.0, 0.0), c(-a, 0.0), c(-2.0 * a, 0.0)], 12.0 * a * a * a).unwrap();
        for g in [by_coefficients, by_factors] {
            let wmax = g.default_max_frequency().unwrap();
            // Default: 100 x the largest pole magnitude (2a), at least 100 rad/s.
            assert_eq!(wmax, (200.0 * a).max(100.0), "a = {a}");
            let all = g.real_axis_crossings(wmax).unwrap();
            assert!(!all.degenerate);
            assert_eq!(all.crossings.len(), 1, "a = {a}: {:?}", all.crossings);
            let x = all.crossings[0];
            assert!(rel(x.frequency, 2f64.sqrt() * a) < 1e-12, "a = {a}: {}", x.frequency);
            assert!(rel(x.g.re, -2.0) < 1e-12, "a = {a}: {}", x.g);
            assert!(x.g.im.abs() < 1e-12);
            assert_eq!(g.rhp_poles().unwrap(), 0);
            assert!(!g.is_hurwitz().unwrap(), "an integrator is not Hurwitz");
            // Poles 0, -a, -2a (exact roots of s(s+a)(s+2a)).
            let p = g.poles().unwrap();
            for (z, want) in p.iter().zip([-2.0 * a, -a, 0.0]) {
                assert!(abs_diff_eq!(z.re, want, epsilon = 1e-14 * a), "a = {a}: {p:?}");
                assert!(z.im == 0.0, "a = {a}: {p:?}");
            }
        }
    }
}

/// The slow plant $0.01/(s(50s+1)(25s+1))$: $\operatorname{Im}D(j\omega) = \omega(1 - 1250\omega^2)$
/// vanishes at $\omega = 1/\sqrt{1250}$, where $D = -75\omega^2 = -0.06$ and $G = -1/6$; poles
/// $0, -1/50, -1/25$.
#[test]
fn slow_plant_crossing_and_poles() {
    let g = Tf::new(&[0.01], &[1250.0, 75.0, 1.0, 0.0]).unwrap();
    let p = g.poles().unwrap();
    for (z, want) in p.iter().zip([-0.04, -0.02, 0.0]) {
        assert!(abs_diff_eq!(z.re, want, epsilon = 1e-16), "{p:?}");
        assert!(z.im == 0.0, "{p:?}");
    }
    let wmax = g.default_max_frequency().unwrap();
    assert_eq!(wmax, 100.0, "100 x 0.04 = 4 rad/s is widened to the contract's 100 rad/s");
    let pc = g.phase_crossovers(wmax).unwrap();
    assert_eq!(pc.len(), 1);
    assert!(rel(pc[0].frequency, 1.0 / 1250f64.sqrt()) < 1e-13, "{}", pc[0].frequency);
    assert!(rel(pc[0].g.re, -1.0 / 6.0) < 1e-13, "{}", pc[0].g);
    // The same plant slowed down further: every frequency scales.
    for a in [1e-6, 1e-3, 1e3] {
        let ga = Tf::new(&[0.01 * a * a * a], &[1250.0, 75.0 * a, a * a, 0.0]).unwrap();
        let pc = ga.phase_crossovers(100.0 * ga.frequency_scale().unwrap()).unwrap();
        assert_eq!(pc.len(), 1);
        assert!(rel(pc[0].frequency, a / 1250f64.sqrt()) < 1e-12);
        assert!(rel(pc[0].g.re, -1.0 / 6.0) < 1e-12);
    }
}

/// $(s+1)^{-n}$ from its poles: $1 + j\omega = e^{j\theta}/\cos\theta$ with $\theta = \arctan\omega$,
/// so $G = \cos^n\theta\,e^{-jn\theta}$ is real exactly at $\omega_k = \tan(k\pi/n)$,
/// $k = 1, \dots, \lceil n/2 \rceil - 1$, where $G = (-1)^k\cos^n(k\pi/n)$.
#[test]
fn repeated_poles_keep_their_form() {
    for n in [20usize, 80, 110] {
        let g = Tf::from_zpk(&[], &vec![c(-1.0, 0.0); n], 1.0).unwrap();
        assert!(g.factors().is_some());
        assert_eq!(g.poles().unwrap(), vec![c(-1.0, 0.0); n], "poles are returned as given");
        assert!(g.pole_error_bounds().unwrap().iter().all(|r| *r == 0.0));
        assert_eq!(g.rhp_poles().unwrap(), 0);
        assert!(g.is_hurwitz().unwrap());
        assert!(g.imaginary_axis_poles().unwrap().is_empty());
        let all = g.real_axis_crossings(g.default_max_frequency().unwrap()).unwrap();
        let kmax = n.div_ceil(2) - 1;
        assert_eq!(all.crossings.len(), kmax, "n = {n}");
        for (k, x) in (1..=kmax).zip(&all.crossings) {
            let th = k as f64 * PI / n as f64;
            assert!(rel(x.frequency, th.tan()) < 1e-12, "n = {n}, k = {k}: {} vs {}", x.frequency, th.tan());
            let want = if k % 2 == 0 { 1.0 } else { -1.0 } * th.cos().powi(n as i32);
            assert!(rel(x.g.re, want) < 1e-11, "n = {n}, k = {k}: {} vs {want}", x.g.re);
        }
    }
}

/// $G(j\omega)$ from the factors where the expanded polynomial cancels: $(1 + j)^{-110} =
/// 2^{-55}e^{-j\,27.5\pi} = j\,2^{-55}$.
#[test]
fn factored_evaluation_is_accurate_where_the_expansion_is_not() {
    let g = Tf::from_zpk(&[], &vec![c(-1.0, 0.0); 110], 1.0).unwrap();
    let v = g.freq(1.0);
    let want = 2f64.powi(-55);
    assert!(v.re.abs() <= 1e-13 * want && rel(v.im, want) < 1e-13, "{v}");
    // dG/dw = j G'(jw) with G'/G = -110/(s+1): at w = 1, -110 j G/(1 + j).
    let d = g.freq_derivative(1.0);
    let dwant = c(0.0, 1.0) * v * (-110.0 / c(1.0, 1.0));
    assert!((d - dwant).norm() <= 1e-12 * dwant.norm());
    // The coefficient form knows it cannot do this: the relative evaluation error bound there is
    // about 111 eps 2^55 ~ 1.
    let x = Tf::new(&[1.0], g.den().coeffs_descending().as_slice()).unwrap();
    let band = x.evaluation_error_band(100.0, 1e-9).unwrap().expect("flagged");
    assert!(band.0 < 1.0 && band.1 > 1.0, "{band:?}");
    assert_eq!(g.evaluation_error_band(100.0, 1e-9).unwrap(), None);
    // Example 3 by coefficients is accurate everywhere.
    let e3 = Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    assert_eq!(e3.evaluation_error_band(200.0, 1e-9).unwrap(), None);
}

/// The coefficient form is evaluated on its scaled polynomials: the same bits as Horner's rule
/// on the coefficients where that stays in range, and finite where it overflows. Closed form:
/// $s^{40}/(s+1)^{40}$ at $j\omega$ is $(j\omega/(1 + j\omega))^{40}$.
#[test]
fn coefficient_evaluation_is_scale_free() {
    let g = Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    for w in [0.1, 1.0, 3.7, 1e3] {
        let s = c(0.0, w);
        assert_eq!(g.freq(w), g.num().eval_complex(s) / g.den().eval_complex(s));
    }
    let mut den = vec![1.0f64];
    for _ in 0..40 {
        let mut next = vec![1.0; den.len() + 1];
        for k in 1..den.len() {
            next[k] = den[k - 1] + den[k];
        }
        den = next;
    }
    let mut num = vec![0.0; 41];
    num[0] = 1.0;
    let g = Tf::new(&num, &den).unwrap();
    for w in [1e8, 1e10] {
        let want = (c(0.0, w) / c(1.0, w)).powi(40);
        let direct = g.num().eval_complex(c(0.0, w)) / g.den().eval_complex(c(0.0, w));
        assert!(!direct.re.is_finite(), "Horner on the raw coefficients overflows at w = {w}");
        assert!((g.freq(w) - want).norm() <= 1e-12 * want.norm(), "w = {w}: {}", g.freq(w));
    }
}

/// Expanded $(s+1)^n$: the computed roots scatter (by 0.39 at $n = 20$), and the error bounds
/// say so and contain the true root $-1$; the stability verdict is given only when the inclusion
/// discs settle it. $(s+1)^{20}$ has exact integer coefficients ($\binom{20}{10} < 2^{53}$) and is
/// Hurwitz (all roots at $-1$); $\binom{110}{55} \approx 10^{32}$ is rounded and its discs reach
/// the right half-plane, so the verdict must be withheld, not printed wrong (the computed roots
/// have 12 with positive real part).
#[test]
fn expanded_repeated_roots_are_flagged() {
    fn binomial_row(n: usize) -> Vec<f64> {
        let mut row = vec![1.0f64];
        for _ in 0..n {
            let mut next = vec![1.0; row.len() + 1];
            for k in 1..row.len() {
                next[k] = row[k - 1] + row[k];
            }
            row = next;
        }
        row
    }
    for n in [20usize, 110] {
        let g = Tf::new(&[1.0], &binomial_row(n)).unwrap();
        let p = g.poles().unwrap();
        let b = g.pole_error_bounds().unwrap();
        for (z, r) in p.iter().zip(&b) {
            assert!((z + 1.0).norm() <= *r, "n = {n}: the bound {r} misses -1 from {z}");
        }
        assert!(g.pole_relative_error().unwrap() > lure_lti::tf::ROOT_ACCURACY);
        if n == 20 {
            assert!(p.iter().map(|z| (z + 1.0).norm()).fold(0.0, f64::max) > 0.1, "the scatter itself");
            assert!(g.is_hurwitz().unwrap());
            assert_eq!(g.rhp_poles().unwrap(), 0);
        } else {
            assert!(p.iter().any(|z| z.re > 0.0), "the computed roots are wrong (why the verdict is withheld)");
            assert!(matches!(g.rhp_poles(), Err(LtiError::StabilityUndetermined { field: "den", order: 110, .. })));
            assert!(matches!(g.is_hurwitz(), Err(LtiError::StabilityUndetermined { .. })));
        }
    }
}

/// Error bounds against closed forms: a relative change $\varepsilon$ of the constant term of
/// $(s+1)^2$ moves its roots to $-1 \pm \sqrt{\varepsilon}$, so the bound must exceed
/// $\sqrt\varepsilon$; a simple well-separated root is determined to a few $\varepsilon$.
#[test]
fn error_bounds_against_perturbation_theory() {
    let g = Tf::new(&[1.0], &[1.0, 2.0, 1.0]).unwrap();
    let b = g.pole_error_bounds().unwrap();
    assert!(b.iter().all(|r| *r >= f64::EPSILON.sqrt() && *r < 1e-6), "{b:?}");
    let g = Tf::new(&[1.0], &[1.0, 3.0, 2.0]).unwrap();
    let b = g.pole_error_bounds().unwrap();
    assert!(b.iter().all(|r| *r < 1e-13), "{b:?}");
    // Exact zero roots (vanishing low-order coefficients) stay exact.
    let g = Tf::new(&[1.0], &[1.0, 3.0, 2.0, 0.0, 0.0]).unwrap();
    let (p, b) = (g.poles().unwrap(), g.pole_error_bounds().unwrap());
    for (z, r) in p.iter().zip(&b) {
        if z.norm() == 0.0 {
            assert_eq!(*r, 0.0);
        }
    }
}

/// $e^{-s}/(s+1)$ with time scaled by $a$: $a\,e^{-s/a}/(s + a)$. Closed form: $G$ is real where
/// $\omega/a + \arctan(\omega/a) = k\pi$, and there $G = (-1)^k/\sqrt{1 + (\omega/a)^2}$.
#[test]
fn delay_plant_time_scaled() {
    let want: Vec<f64> = (1..=32).map(|k| bisect(|x| x + x.atan() - k as f64 * PI, 0.0, k as f64 * PI)).collect();
    for a in SCALES {
        let by_coefficients = Tf::new(&[a], &[1.0, a]).unwrap().with_delay(1.0 / a).unwrap();
        let by_factors = Tf::from_zpk(&[], &[c(-a, 0.0)], a).unwrap().with_delay(1.0 / a).unwrap();
        for g in [by_coefficients, by_factors] {
            // The scale-free range: 100 x max(|pole|, 1/T) = 100 a.
            let wmax = 100.0 * g.frequency_scale().unwrap();
            let all = g.real_axis_crossings(wmax).unwrap();
            assert_eq!(all.crossings.len(), 32, "a = {a}");
            for (k, (x, w)) in all.crossings.iter().zip(&want).enumerate() {
                assert!(rel(x.frequency, a * w) < 1e-12, "a = {a}, k = {}: {} vs {}", k + 1, x.frequency, a * w);
                let gw = if k % 2 == 0 { -1.0 } else { 1.0 } / (1.0 + w * w).sqrt();
                assert!(rel(x.g.re, gw) < 1e-12, "a = {a}, k = {}", k + 1);
            }
        }
        // The contract's default range is at least 100 rad/s: for a = 1e-6 that holds
        // 100 T / pi = 3e7 crossings, which is reported rather than listed (or missed).
        let g = Tf::new(&[a], &[1.0, a]).unwrap().with_delay(1.0 / a).unwrap();
        let wmax = g.default_max_frequency().unwrap();
        assert_eq!(wmax, (100.0 * a).max(100.0));
        if a == 1e-6 {
            assert!(matches!(g.real_axis_crossings(wmax), Err(LtiError::TooManyCrossings { .. })));
        }
    }
}

/// The rotated condition: $e^{j\pi/4}G$ real for Example 3, i.e.
/// $\arg G = -\pi/2 - \arctan\omega - \arctan(\omega/2) \equiv -\pi/4 \pmod\pi$; with
/// $\tan(A + B) = -1$: $\omega^2 - 3\omega - 2 = 0$, $\omega = (3 + \sqrt{17})/2$.
#[test]
fn rotated_crossings_of_example3() {
    let want = (3.0 + 17f64.sqrt()) / 2.0;
    for a in [1e-3, 1.0, 1e7] {
        let by_coefficients = Tf::new(&[12.0 * a * a * a], &[1.0, 3.0 * a, 2.0 * a * a, 0.0]).unwrap();
        let by_factors = Tf::from_zpk(&[], &[c(0.0, 0.0), c(-a, 0.0), c(-2.0 * a, 0.0)], 12.0 * a * a * a).unwrap();
        for g in [by_coefficients, by_factors] {
            let r = g.rotated_level_crossings(PI / 4.0, 0.0, 1e3 * a).unwrap();
            assert_eq!(r.crossings.len(), 1, "a = {a}: {:?}", r.crossings);
            let x = r.crossings[0];
            assert!(rel(x.frequency, want * a) < 1e-12, "a = {a}: {}", x.frequency);
            assert!((c(1.0, 1.0) * x.g).im.abs() <= 1e-12 * x.g.norm());
        }
    }
}

/// Example 4's level $\operatorname{Im}G = -\pi h/(4M) = -0.05\pi$ for $6/(s(s+1)(s+2))$ in both
/// forms and at several time scales. Closed form: $\operatorname{Im}G(j\omega) =
/// -6(2 - \omega^2)/(\omega(9\omega^2 + (2-\omega^2)^2))$, solved here by bisection.
#[test]
fn level_crossings_in_both_forms_and_scales() {
    let level = -0.05 * PI;
    let im = |w: f64| -6.0 * (2.0 - w * w) / (w * (9.0 * w * w + (2.0 - w * w).powi(2)));
    let want = bisect(|w| im(w) - level, 1.0, 1.4);
    assert!(abs_diff_eq!(want, 1.241_777, epsilon = 1e-6), "the chapter's value");
    for a in SCALES {
        let by_coefficients = Tf::new(&[6.0 * a * a * a], &[1.0, 3.0 * a, 2.0 * a * a, 0.0]).unwrap();
        let by_factors = Tf::from_zpk(&[], &[c(0.0, 0.0), c(-a, 0.0), c(-2.0 * a, 0.0)], 6.0 * a * a * a).unwrap();
        for g in [by_coefficients, by_factors] {
            let r = g.level_crossings(level, 200.0 * a).unwrap();
            assert_eq!(r.crossings.len(), 1, "a = {a}: {:?}", r.crossings);
            assert!(rel(r.crossings[0].frequency, want * a) < 1e-12, "a = {a}");
            assert_abs_diff_eq!(r.crossings[0].g.im, level, epsilon = 1e-13);
        }
    }
    // A level far out on an integrator's asymptote: Im G(jw) = -1/(w (1 + w^2)) for 1/(s(s+1))
    // reaches -1e6 at w ~ 1e-6, far below the plant's own scale.
    let g = Tf::from_zpk(&[], &[c(0.0, 0.0), c(-1.0, 0.0)], 1.0).unwrap();
    let w = bisect(|w| -1.0 / (w * (1.0 + w * w)) + 1e6, 1e-7, 1e-5);
    let r = g.level_crossings(-1e6, 100.0).unwrap();
    assert_eq!(r.crossings.len(), 1, "{:?}", r.crossings);
    assert!(rel(r.crossings[0].frequency, w) < 1e-12);
}

/// An unstable, non-minimum-phase plant with a lightly damped resonance,
/// $G = 5(s-2)(s^2+0.2s+4)/((s-1)(s^2+0.01s+1)(s+3)(s+0.1))$. Reference: mpmath at 60 digits,
/// the positive real roots (`polyroots`) of $\operatorname{Im}(N\bar D) - c|D|^2$ interpolated
/// exactly in $\omega$, G evaluated there.
#[test]
fn unstable_resonant_plant_against_mpmath() {
    // Roots of s^2 + b s + c: -b/2 +- j sqrt(c - b^2/4).
    let (zi, pi_) = (3.99f64.sqrt(), 0.999_975f64.sqrt());
    let zeros = [c(2.0, 0.0), c(-0.1, zi), c(-0.1, -zi)];
    let poles = [c(1.0, 0.0), c(-0.005, pi_), c(-0.005, -pi_), c(-3.0, 0.0), c(-0.1, 0.0)];
    let by_factors = Tf::from_zpk(&zeros, &poles, 5.0).unwrap();
    let by_coefficients = Tf::from_polys(by_factors.num().clone(), by_factors.den().clone()).unwrap();
    assert_eq!(by_factors.rhp_poles().unwrap(), 1);
    assert_eq!(by_coefficients.rhp_poles().unwrap(), 1);
    let want0 =
        [(1.000_838_465_577_258_2, -735.759_932_297_446_9), (2.022_114_937_184_191_4, -0.115_368_496_786_010_32)];
    let want2 =
        [(0.001_532_012_498_559_454_7, 133.302_786_743_911_6), (1.000_824_507_415_413_8, -736.120_584_841_406_4)];
    for g in [by_factors, by_coefficients] {
        let r = g.real_axis_crossings(100.0).unwrap();
        assert_eq!(r.crossings.len(), 2, "{:?}", r.crossings);
        for (x, (w, re)) in r.crossings.iter().zip(want0) {
            assert!(rel(x.frequency, w) < 1e-12, "{} vs {w}", x.frequency);
            assert!(rel(x.g.re, re) < 1e-9, "{} vs {re}", x.g.re);
        }
        let r = g.level_crossings(-2.0, 100.0).unwrap();
        assert_eq!(r.crossings.len(), 2, "{:?}", r.crossings);
        for (x, (w, re)) in r.crossings.iter().zip(want2) {
            assert!(rel(x.frequency, w) < 1e-12, "{} vs {w}", x.frequency);
            assert!(rel(x.g.re, re) < 1e-9, "{} vs {re}", x.g.re);
        }
    }
}

/// Poles spread over eight decades, given as poles: $\prod_k (1 + s/p_k)^{-1}$ with
/// $p_k = 10^{8k/11}$ is real where $\sum_k \arctan(\omega/p_k) = m\pi$ (closed form of the
/// phase, solved here by bisection); its expanded coefficients span about 50 decades.
#[test]
fn widely_spread_poles() {
    let p: Vec<f64> = (0..12).map(|k| 10f64.powf(8.0 * k as f64 / 11.0)).collect();
    let gain: f64 = p.iter().product();
    let g = Tf::from_zpk(&[], &p.iter().map(|&x| c(-x, 0.0)).collect::<Vec<_>>(), gain).unwrap();
    let phase = |w: f64| p.iter().map(|pk| (w / pk).atan()).sum::<f64>();
    let wmax = g.default_max_frequency().unwrap();
    let mut want = Vec::new();
    for m in 1..6 {
        let target = m as f64 * PI;
        if phase(wmax) > target {
            want.push(bisect(|w| phase(w) - target, 1e-3, wmax));
        }
    }
    // The phase tends to 6 pi; 100 x the fastest pole reaches past 5 pi.
    assert_eq!(want.len(), 5);
    let r = g.real_axis_crossings(wmax).unwrap();
    assert_eq!(r.crossings.len(), want.len(), "{:?}", r.crossings);
    for (x, w) in r.crossings.iter().zip(&want) {
        assert!(rel(x.frequency, *w) < 1e-12, "{} vs {w}", x.frequency);
    }
}

/// Routh on $s^2 + bs + c$ (Hurwitz iff $b, c > 0$) and on $s^3 + 2s^2 + 3s + 10$ (first column
/// $1, 2, -2, 10$: two sign changes, two right-half-plane roots), with time scales.
#[test]
fn stability_verdicts_against_routh() {
    for a in SCALES {
        let g = Tf::new(&[1.0], &[1.0, 2.0 * a, 10.0 * a * a]).unwrap();
        assert!(g.is_hurwitz().unwrap(), "a = {a}");
        let g = Tf::new(&[1.0], &[1.0, 2.0 * a, 3.0 * a * a, 10.0 * a * a * a]).unwrap();
        assert_eq!(g.rhp_poles().unwrap(), 2, "a = {a}");
        assert!(!g.is_hurwitz().unwrap());
        // An undamped pair: on the axis, not in either half-plane.
        let g = Tf::from_zpk(&[], &[c(0.0, a), c(0.0, -a), c(-a, 0.0)], 1.0).unwrap();
        assert_eq!(g.rhp_poles().unwrap(), 0);
        assert_eq!(g.imaginary_axis_poles().unwrap().len(), 2);
        assert!(!g.is_hurwitz().unwrap());
    }
}

/// The characteristic frequency is a power of two near the geometric mean of the non-zero pole
/// and zero magnitudes (Vieta for coefficients).
#[test]
fn characteristic_frequency_is_the_geometric_mean() {
    // Poles 1e7, 2e7 (and 0): geometric mean sqrt(2) 1e7, nearest power of two 2^24.
    let g = Tf::new(&[1.2e22], &[1.0, 3e7, 2e14, 0.0]).unwrap();
    assert_eq!(g.characteristic_frequency(), 2f64.powi(24));
    let h = Tf::from_zpk(&[], &[c(0.0, 0.0), c(-1e7, 0.0), c(-2e7, 0.0)], 1.2e22).unwrap();
    assert_eq!(h.characteristic_frequency(), 2f64.powi(24));
    assert_eq!(Tf::new(&[1.0], &[1.0, 0.0, 0.0]).unwrap().characteristic_frequency(), 1.0);
}

/// Random stable plants of order at most 8 (poles and zeros with magnitudes in [0.05, 20], some
/// zeros in the right half-plane, and half of them with a dead time $T \in [0.01, 2]$) with
/// their time scaled by $a$: $G_a(s) = G(s/a)$ has zeros $a z_i$, poles $a p_i$, gain
/// $k a^{n-m}$ and dead time $T/a$. Its crossings must be those of $G$ times $a$ and
/// the values of $G$ there unchanged, in both forms.
fn plant_strategy() -> impl Strategy<Value = (Vec<Complex64>, Vec<Complex64>, f64)> {
    // (magnitude, angle from the negative real axis, conjugate pair?, right half-plane?)
    let root = (0.05..20.0f64, 0.05..1.5f64, any::<bool>(), any::<bool>());
    (proptest::collection::vec(root.clone(), 1..=4), proptest::collection::vec(root, 0..=4), -5.0..5.0f64).prop_map(
        |(pr, zr, k)| {
            let expand = |list: &[(f64, f64, bool, bool)], allow_rhp: bool, most: usize| {
                let mut out = Vec::new();
                for &(m, psi, pair, rhp) in list {
                    let sign = if allow_rhp && rhp { 1.0 } else { -1.0 };
                    let need = if pair { 2 } else { 1 };
                    if out.len() + need > most {
                        break;
                    }
                    if pair {
                        out.push(c(sign * m * psi.cos(), m * psi.sin()));
                        out.push(c(sign * m * psi.cos(), -m * psi.sin()));
                    } else {
                        out.push(c(sign * m, 0.0));
                    }
                }
                out
            };
            let poles = expand(&pr, false, 8);
            let zeros = expand(&zr, true, poles.len());
            (zeros, poles, if k.abs() < 0.1 { 1.0 } else { k })
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, .. ProptestConfig::default() })]
    #[test]
    fn time_scaling_maps_crossings(
        (zeros, poles, k) in plant_strategy(),
        e in -6i32..=7,
        delay in prop_oneof![Just(0.0), 0.01..2.0f64],
    ) {
        let a = 10f64.powi(e);
        let g = Tf::from_zpk(&zeros, &poles, k).unwrap().with_delay(delay).unwrap();
        prop_assert!(g.is_hurwitz().unwrap());
        let n = poles.len() as i32;
        let gap = n - zeros.len() as i32;
        let za: Vec<Complex64> = zeros.iter().map(|z| z * a).collect();
        let pa: Vec<Complex64> = poles.iter().map(|p| p * a).collect();
        let ga = Tf::from_zpk(&za, &pa, k * a.powi(gap)).unwrap().with_delay(delay / a).unwrap();
        let wmax = 100.0 * g.frequency_scale().unwrap();
        let base = g.real_axis_crossings(wmax).unwrap();
        let scaled = ga.real_axis_crossings(wmax * a).unwrap();
        // The same plant by coefficients: a^n N(s/a) / (a^n D(s/a)), coefficient i times a^(n-i).
        let stretch = |c: &[f64]| c.iter().enumerate().map(|(i, v)| v * a.powi(n - i as i32)).rev().collect::<Vec<f64>>();
        let gc = Tf::new(&stretch(g.num().coeffs()), &stretch(g.den().coeffs())).unwrap().with_delay(delay / a).unwrap();
        let by_coefficients = gc.real_axis_crossings(wmax * a).unwrap();
        let inner = |c: &lure_lti::Crossings, w: f64| {
            // Away from the window's end (a crossing at the edge may fall either side).
            c.crossings.iter().filter(|x| x.frequency < 0.99 * w).copied().collect::<Vec<_>>()
        };
        let b = inner(&base, wmax);
        for other in [&scaled, &by_coefficients] {
            let s = inner(other, wmax * a);
            prop_assert_eq!(b.len(), s.len(), "{:?} vs {:?}", b, s);
            for (x, y) in b.iter().zip(&s) {
                prop_assert!(rel(y.frequency, a * x.frequency) < 1e-9, "{} vs {}", y.frequency, a * x.frequency);
                prop_assert!((y.g - x.g).norm() <= 1e-9 * x.g.norm(), "{} vs {}", y.g, x.g);
            }
        }
    }
}
