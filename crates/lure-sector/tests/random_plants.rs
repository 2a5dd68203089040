//! Random low-order plants (stable and unstable, with and without zeros, given factored and
//! expanded) and random sectors: no panic, and every claim lure makes — a proved sector, a
//! `max_k2` — survives an independent Routh test of constant gains sampled across it. The
//! generator is a fixed linear congruential sequence, so the cases are the same on every run.
//! Each case is also analysed in another time unit (10^-6 to 10^6), and every gain answer must
//! agree to 1e-8.
//!
//! Longer runs: `LURE_RANDOM_CASES=4000 LURE_RANDOM_SEED=42 LURE_RANDOM_ORDER=7` (the order is
//! at most the given number); `LURE_SHOW=1` prints every withheld or undecided verdict.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use approx::abs_diff_eq;
use lure_lti::{Complex64, Poly, Tf};
use lure_sector::{analyse, SectorBounds, SectorPlant};

struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

/// Roots, real or in conjugate pairs, up to `n` of them, real parts in `[lo, hi]`.
fn roots(r: &mut Lcg, n: usize, lo: f64, hi: f64) -> Vec<Complex64> {
    let mut out = Vec::new();
    while out.len() < n {
        let re = (r.range(lo, hi) * 8.0).round() / 8.0;
        if out.len() + 2 <= n && r.next() < 0.4 {
            let im = (r.range(0.25, 3.0) * 8.0).round() / 8.0;
            out.push(Complex64::new(re, im));
            out.push(Complex64::new(re, -im));
        } else {
            out.push(Complex64::new(re, 0.0));
        }
    }
    out
}

/// Routh–Hurwitz on descending coefficients; a zero in the first column counts as not Hurwitz.
fn routh_hurwitz(desc: &[f64]) -> bool {
    let c: Vec<f64> = desc.iter().copied().skip_while(|v| *v == 0.0).collect();
    let n = c.len();
    if n <= 1 {
        return true;
    }
    let width = n.div_ceil(2);
    let mut rows: Vec<Vec<f64>> = vec![vec![0.0; width + 1], vec![0.0; width + 1]];
    for (i, v) in c.iter().enumerate() {
        rows[i % 2][i / 2] = *v;
    }
    for k in 2..n {
        let (a, b) = (&rows[k - 2], &rows[k - 1]);
        if b[0] == 0.0 {
            return false;
        }
        let next: Vec<f64> = (0..width).map(|j| (b[0] * a[j + 1] - a[0] * b[j + 1]) / b[0]).chain([0.0]).collect();
        rows.push(next);
    }
    let sign = rows[0][0].signum();
    rows.iter().take(n).all(|r| r[0] * sign > 0.0)
}

fn check_range(num: &Poly, den: &Poly, lo: f64, hi: f64, lo_open: bool, what: &str) {
    let top = if hi.is_finite() { hi } else { 1e6 * lo.abs().max(1.0) };
    let a = if lo_open { lo + 1e-7 * (top - lo) } else { lo };
    let mut ks: Vec<f64> = (0..=60).map(|i| a + (top - a) * i as f64 / 60.0).collect();
    if a > 0.0 {
        ks.extend((0..=30).map(|i| a * (top / a).powf(i as f64 / 30.0)));
    }
    for k in ks {
        let c = den.add(&num.scale(k)).coeffs_descending();
        assert!(routh_hurwitz(&c), "{what}: claimed, but the constant gain {k} is not stabilising (Routh)");
    }
}

#[test]
fn every_claim_survives_an_independent_routh_check() {
    let seed = std::env::var("LURE_RANDOM_SEED").ok().and_then(|v| v.parse().ok()).unwrap_or(0x5eed_1234_abcd_0001);
    let max_order: f64 = std::env::var("LURE_RANDOM_ORDER").ok().and_then(|v| v.parse().ok()).unwrap_or(5.0);
    let mut r = Lcg(seed);
    let mut proved = 0;
    let mut hurwitz_checked = 0;
    let mut scaled = 0;
    let (mut withheld, mut undecided) = (0usize, 0usize);
    let cases: usize = std::env::var("LURE_RANDOM_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(250);
    for case in 0..cases {
        let n = 1 + (r.next() * max_order) as usize;
        let poles = roots(&mut r, n, -3.0, 0.75);
        let m = (r.next() * n as f64) as usize;
        let zeros = roots(&mut r, m, -3.0, 1.0);
        let gain = if r.next() < 0.3 { -1.0 } else { 1.0 } * 10f64.powf(r.range(-1.0, 1.0));
        let tf = Tf::from_zpk(&zeros, &poles, gain).unwrap();
        let k1 = (r.range(-2.0, 2.0) * 4.0).round() / 4.0;
        let k2 = if r.next() < 0.15 { f64::INFINITY } else { k1 + 10f64.powf(r.range(-2.0, 1.0)) };
        let s = SectorBounds::new(k1, k2).unwrap();
        for (form, plant) in
            [("factored", SectorPlant::from_zpk(&zeros, &poles, gain)), ("expanded", SectorPlant::from_tf(&tf))]
        {
            let what = format!("case {case} ({form}): zeros {zeros:?} poles {poles:?} gain {gain} sector [{k1}, {k2}]");
            let Ok(plant) = plant else { continue };
            let rep = analyse(&plant, s).unwrap_or_else(|e| panic!("{what}: {e}"));
            let (num, den) = (tf.num(), tf.den());
            for (f, d) in [(rep.circle.falsified_by, rep.circle.decided), (rep.popov.falsified_by, rep.popov.decided)] {
                withheld += usize::from(f.is_some());
                if f.is_some() && std::env::var("LURE_SHOW").is_ok() {
                    eprintln!("WITHHELD {what}: {:?} {:?}", rep.circle, rep.popov);
                }
                undecided += usize::from(!d);
                if !d && std::env::var("LURE_SHOW").is_ok() {
                    eprintln!("UNDECIDED {what}: {} | {}", rep.circle.note, rep.popov.note);
                }
            }
            let open = den.add(&num.scale(k1)).coeffs().first().is_none_or(|c| *c == 0.0);
            if rep.circle.proved {
                proved += 1;
                check_range(num, den, k1, k2, false, &format!("{what}, circle"));
            }
            if rep.popov.proved {
                proved += 1;
                check_range(num, den, k1, k2, open, &format!("{what}, Popov"));
            }
            for (name, v) in [
                (
                    "circle",
                    (
                        rep.circle.max_k2,
                        rep.circle.applicable && rep.circle.decided && rep.circle.falsified_by.is_none(),
                    ),
                ),
                (
                    "Popov",
                    (rep.popov.max_k2, rep.popov.applicable && rep.popov.decided && rep.popov.falsified_by.is_none()),
                ),
            ] {
                let (mk, claimed) = v;
                if claimed {
                    let top = if mk.is_finite() { mk - 1e-6 * (mk - k1) } else { f64::INFINITY };
                    check_range(num, den, k1, top, open, &format!("{what}, {name} max_k2 = {mk}"));
                }
            }
            // The Hurwitz sector's ends against a Routh scan: from 0 (G Hurwitz: every generated
            // pole in the open left half-plane) outwards on a fine grid to the first gain that
            // fails, then bisection.
            let hurwitz = |k: f64| routh_hurwitz(&den.add(&num.scale(k)).coeffs_descending());
            if poles.iter().all(|p| p.re < 0.0) {
                assert_eq!(rep.hurwitz.plant_hurwitz, Some(true), "{what}");
                let i = rep.hurwitz.interval.unwrap_or_else(|| panic!("{what}: G is Hurwitz but no interval"));
                for dir in [1.0, -1.0] {
                    let grid: Vec<f64> =
                        (0..=2400).map(|j| dir * 10f64.powf(-6.0 + 12.0 * j as f64 / 2400.0)).collect();
                    let first_bad = grid.iter().position(|k| !hurwitz(*k));
                    let end = if dir > 0.0 { i.k2 } else { i.k1 };
                    match first_bad {
                        None => assert!(
                            end.abs() >= 1e6 * 0.999,
                            "{what}: Routh finds no boundary up to |k| = 1e6, lure says {end}"
                        ),
                        Some(j) => {
                            let (mut a, mut b) = (if j == 0 { 0.0 } else { grid[j - 1] }, grid[j]);
                            for _ in 0..100 {
                                let c = 0.5 * (a + b);
                                if hurwitz(c) {
                                    a = c;
                                } else {
                                    b = c;
                                }
                            }
                            assert!(
                                abs_diff_eq!(end, a, epsilon = 1e-7 * a.abs().max(1e-9)),
                                "{what}: Hurwitz end {end} vs Routh {a}"
                            );
                        }
                    }
                }
                hurwitz_checked += 1;
            }
            // The same loop in another time unit, G(s/a): poles and zeros times a, gain times
            // a^(n-m). Every gain answer must agree to 1e-8. (Not for roots on the imaginary
            // axis: rounding the rescaled coefficients moves them off it, a different plant, and
            // a zero there puts the criteria's infimum exactly at 0 and closed-loop roots within
            // rounding of the axis at large gains, where either scale may decline.)
            let a = 10f64.powf(r.range(-6.0, 6.0));
            let on_axis = poles.iter().chain(zeros.iter()).any(|c| c.re == 0.0);
            if !on_axis {
                let za: Vec<Complex64> = zeros.iter().map(|z| z * a).collect();
                let pa: Vec<Complex64> = poles.iter().map(|p| p * a).collect();
                let ga = gain * a.powi(n as i32 - m as i32);
                let pl = if form == "factored" {
                    SectorPlant::from_zpk(&za, &pa, ga)
                } else {
                    SectorPlant::from_tf(&Tf::from_zpk(&za, &pa, ga).unwrap())
                };
                let ra = analyse(&pl.unwrap(), s).unwrap_or_else(|e| panic!("{what} at a = {a}: {e}"));
                let same = |x: f64, y: f64| x == y || (x - y).abs() <= 1e-8 * x.abs().max(y.abs());
                for (name, x, y) in [
                    ("circle max_k2", rep.circle.max_k2, ra.circle.max_k2),
                    ("Popov max_k2", rep.popov.max_k2, ra.popov.max_k2),
                    ("hurwitz k", rep.hurwitz.k, ra.hurwitz.k),
                ] {
                    assert!(same(x, y), "{what}: {name} {x} vs {y} at time scale a = {a}");
                }
                assert_eq!(
                    (rep.circle.proved, rep.popov.proved),
                    (ra.circle.proved, ra.popov.proved),
                    "{what} at a = {a}"
                );
                scaled += 1;
            }
            // The Hurwitz sector: sampled gains inside it stabilise.
            if let Some(i) = rep.hurwitz.interval {
                let lo = if i.k1.is_finite() { i.k1 + 1e-6 * (1.0 + i.k1.abs()) } else { -1e6 };
                let hi = if i.k2.is_finite() { i.k2 - 1e-6 * (1.0 + i.k2.abs()) } else { 1e6 };
                if lo < hi {
                    check_range(num, den, lo, hi, false, &format!("{what}, Hurwitz sector {i:?}"));
                }
            }
        }
    }
    eprintln!("{proved} proofs and {hurwitz_checked} Hurwitz sectors checked");
    eprintln!("{scaled} rescaled cases compared; {withheld} verdicts withheld, {undecided} undecided");
    assert!(proved > 50 && hurwitz_checked > 50, "the random cases must exercise proofs ({proved}, {hurwitz_checked})");
}
