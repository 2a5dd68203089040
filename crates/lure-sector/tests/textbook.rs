//! Circle and Popov criteria on textbook cases outside the chapter: sectors with $k_1 < 0$,
//! unstable plants, $k_1 < k_2 < 0$, and the same loops in other time units.
//!
//! Every expected value comes from a computation independent of lure, named at the case:
//! a closed form, a Routh table, a brute-force frequency sweep of the disc (or Popov)
//! condition done here on a dense grid, or a value computed once with SymPy/mpmath at 40
//! digits (the script: `Re G_t(jw)` as an exact rational function of `w`, its critical points by
//! `Poly.nroots(n=40)`, the minimum over them, `w = 0` and the limit at infinity). Every
//! sector lure calls proved is checked here against constant gains sampled across it with an
//! independent Routh test.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_lti::{Complex64, Tf};
use lure_sector::{analyse, SectorBounds, SectorPlant, SectorReport};

// ---------------------------------------------------------------------------------------------
// Independent tools.

/// Routh–Hurwitz test of a real polynomial (descending coefficients): every entry of the first
/// column strictly of one sign. A zero in the first column counts as not Hurwitz.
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
    for r in 2..n {
        let (a, b) = (&rows[r - 2], &rows[r - 1]);
        if b[0] == 0.0 {
            return false;
        }
        let next: Vec<f64> = (0..width).map(|j| (b[0] * a[j + 1] - a[0] * b[j + 1]) / b[0]).chain([0.0]).collect();
        rows.push(next);
    }
    let sign = rows[0][0].signum();
    rows.iter().take(n).all(|r| r[0] * sign > 0.0)
}

/// Descending coefficients of $D + \kappa N$.
fn closed_loop(num: &[f64], den: &[f64], kappa: f64) -> Vec<f64> {
    let mut c = den.to_vec();
    let off = den.len() - num.len();
    for (i, v) in num.iter().enumerate() {
        c[off + i] += kappa * v;
    }
    c
}

/// Gains sampled across `[lo, hi]` (hi may be infinite): ends, 100 linear, 100 logarithmic.
fn samples(lo: f64, hi: f64, lo_open: bool) -> Vec<f64> {
    let top = if hi.is_finite() { hi } else { 1e9 * lo.abs().max(1.0) };
    let a = if lo_open { lo + 1e-9 * (top - lo) } else { lo };
    let mut k: Vec<f64> = (0..=100).map(|i| a + (top - a) * i as f64 / 100.0).collect();
    let (p, q) = if a > 0.0 { (a, top) } else { (1e-6 * top, top) };
    if q > 0.0 {
        k.extend((0..=100).map(|i| p * (q / p).powf(i as f64 / 100.0)));
    }
    if a < 0.0 {
        k.extend((0..=100).map(|i| -(1e-6 * a.abs()) * (1e6f64).powf(i as f64 / 100.0)));
    }
    k.retain(|x| *x >= a && *x <= top);
    k
}

/// The falsifier, independently: every sampled constant gain of a proved sector stabilises.
fn assert_sampled_gains_stabilise(num: &[f64], den: &[f64], lo: f64, hi: f64, lo_open: bool, what: &str) {
    for k in samples(lo, hi, lo_open) {
        assert!(
            routh_hurwitz(&closed_loop(num, den, k)),
            "{what}: proved, but the constant gain {k} is not stabilising"
        );
    }
}

/// Every proved sector of a report survives the sampled-gain check.
fn check_report(num: &[f64], den: &[f64], s: SectorBounds, r: &SectorReport, what: &str) {
    // With a pole of G/(1 + k1 G) at the origin the Popov sector is (k1, k2]: k1 excluded.
    let open = closed_loop(num, den, s.k1).last() == Some(&0.0);
    if r.circle.proved {
        assert_sampled_gains_stabilise(num, den, s.k1, s.k2, false, &format!("{what}, circle"));
    }
    if r.popov.proved {
        assert_sampled_gains_stabilise(num, den, s.k1, s.k2, open, &format!("{what}, Popov"));
    }
    // max_k2 never exceeds the end of the stabilising interval holding k1.
    let claims = [
        ("circle", r.circle.max_k2, r.circle.applicable && r.circle.decided && r.circle.falsified_by.is_none()),
        ("Popov", r.popov.max_k2, r.popov.applicable && r.popov.decided && r.popov.falsified_by.is_none()),
    ];
    for (name, m, claimed) in claims {
        if claimed {
            assert!(m > s.k1, "{what}: {name} claims max_k2 = {m} <= k1");
            let top = if m.is_finite() { m - 1e-9 * (m - s.k1) } else { f64::INFINITY };
            assert_sampled_gains_stabilise(num, den, s.k1, top, open, &format!("{what}, {name} max_k2 = {m}"));
        }
    }
}

/// $G(j\omega)$ from descending coefficients, by direct complex arithmetic.
fn freq(num: &[f64], den: &[f64], w: f64) -> Complex64 {
    let s = Complex64::new(0.0, w);
    let ev = |c: &[f64]| c.iter().fold(Complex64::new(0.0, 0.0), |acc, v| acc * s + v);
    ev(num) / ev(den)
}

/// A dense logarithmic frequency grid (plus 0) around the plant's band `[w_lo, w_hi]`.
fn grid(w_lo: f64, w_hi: f64) -> Vec<f64> {
    let n = 200_000;
    let (a, b) = ((w_lo * 1e-3).ln(), (w_hi * 1e3).ln());
    std::iter::once(0.0).chain((0..=n).map(|i| (a + (b - a) * i as f64 / n as f64).exp())).collect()
}

/// The disc condition of the circle criterion in its geometric form, on a grid: for
/// $k_1 < 0 < k_2$ inside the disc on $[-1/k_2, -1/k_1]$; for $0 < k_1$ or $k_2 < 0$ outside the
/// disc on the segment between $-1/k_1$ and $-1/k_2$; for $k_1 = 0$, $\operatorname{Re}G > -1/k_2$;
/// for $k_2 = 0$, $\operatorname{Re}G < -1/k_1$.
fn disc_holds(gs: &[Complex64], k1: f64, k2: f64) -> bool {
    if k1 == 0.0 {
        return gs.iter().all(|g| g.re > -1.0 / k2);
    }
    if k2 == 0.0 {
        return gs.iter().all(|g| g.re < -1.0 / k1);
    }
    let (a, b) = (-1.0 / k1, -1.0 / k2);
    let (c, r) = (0.5 * (a + b), 0.5 * (a - b).abs());
    if k1 < 0.0 && k2 > 0.0 {
        gs.iter().all(|g| (g - c).norm() < r)
    } else {
        gs.iter().all(|g| (g - c).norm() > r)
    }
}

/// Brute force: the largest $k_2$ for which the disc condition holds on the grid (bisection
/// from a small positive $k_2$ when $k_1 < 0$). The caller has checked by Routh that $D + k_1N$
/// is Hurwitz (the encirclement condition).
fn brute_circle_max_k2(num: &[f64], den: &[f64], k1: f64, band: (f64, f64)) -> f64 {
    assert!(routh_hurwitz(&closed_loop(num, den, k1)));
    let gs: Vec<Complex64> = grid(band.0, band.1)
        .iter()
        .map(|w| freq(num, den, *w))
        .filter(|g| g.re.is_finite() && g.im.is_finite())
        .collect();
    let start = if k1 < 0.0 { 1e-9 } else { k1 + 1e-12 * (1.0 + k1.abs()) };
    let (mut lo, mut hi) = (start, 1e6);
    assert!(disc_holds(&gs, k1, lo) && !disc_holds(&gs, k1, hi));
    for _ in 0..80 {
        let m = 0.5 * (lo + hi);
        if disc_holds(&gs, k1, m) {
            lo = m;
        } else {
            hi = m;
        }
    }
    lo
}

/// Brute force: $\max_q \min_\omega \operatorname{Re}[(1 + j\omega q)G_t(j\omega)]$ over grids, as the
/// Popov bound $k_1 - 1/m$ (sector $[0, k]$ after the loop transformation).
fn brute_popov_max_k2(num: &[f64], den: &[f64], k1: f64, band: (f64, f64), q_scale: f64) -> f64 {
    let ws: Vec<f64> = grid(band.0, band.1).into_iter().step_by(20).collect();
    let gt: Vec<(f64, Complex64)> = ws
        .iter()
        .map(|w| {
            let g = freq(num, den, *w);
            (*w, g / (g * k1 + 1.0))
        })
        .collect();
    let m = |q: f64| gt.iter().map(|(w, g)| (Complex64::new(1.0, w * q) * g).re).fold(f64::INFINITY, f64::min);
    let mut best = f64::NEG_INFINITY;
    for i in 0..=600 {
        let q = q_scale * 10f64.powf(-3.0 + 6.0 * i as f64 / 600.0);
        best = best.max(m(q));
    }
    if best >= 0.0 {
        f64::INFINITY
    } else {
        k1 - 1.0 / best
    }
}

fn poles(p: &[f64]) -> Vec<Complex64> {
    p.iter().map(|r| Complex64::new(*r, 0.0)).collect()
}

fn report_tf(num: &[f64], den: &[f64], k1: f64, k2: f64) -> SectorReport {
    let p = SectorPlant::from_tf(&Tf::new(num, den).unwrap()).unwrap();
    let s = SectorBounds::new(k1, k2).unwrap();
    let r = analyse(&p, s).unwrap();
    check_report(num, den, s, &r, &format!("{num:?}/{den:?} on [{k1}, {k2}]"));
    r
}

fn rel(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / b.abs().max(1e-300)
    }
}

// ---------------------------------------------------------------------------------------------
// Khalil, Nonlinear Systems (3rd ed.), §7.1: G(s) = 4/((s+1)(s/2+1)(s/3+1)) = 24/((s+1)(s+2)(s+3)).

const P3_NUM: [f64; 1] = [24.0];
const P3_DEN: [f64; 4] = [1.0, 6.0, 11.0, 6.0];

#[test]
fn khalil_lag_hurwitz_sector_is_routh() {
    // Routh on s^3 + 6s^2 + 11s + 6 + 24k: 6 + 24k > 0 and 6*11 > 6 + 24k: (-1/4, 5/2).
    for r in [
        report_tf(&P3_NUM, &P3_DEN, 0.0, 1.0),
        analyse(
            &SectorPlant::from_zpk(&[], &poles(&[-1.0, -2.0, -3.0]), 24.0).unwrap(),
            SectorBounds::new(0.0, 1.0).unwrap(),
        )
        .unwrap(),
    ] {
        let i = r.hurwitz.interval.unwrap();
        assert!(rel(i.k1, -0.25) < 1e-12 && rel(i.k2, 2.5) < 1e-12, "{i:?}");
        assert!(rel(r.hurwitz.k, 2.5) < 1e-12);
        assert_eq!(r.hurwitz.plant_hurwitz, Some(true));
        assert!(r.hurwitz.resolved);
        assert_eq!(r.hurwitz.stabilising.len(), 1);
    }
}

#[test]
fn khalil_lag_circle_with_negative_k1() {
    // k1 = -0.2 < 0 < k2: G(jw) must stay inside the disc on [-1/k2, -1/k1] = [-1/k2, 5].
    // SymPy/mpmath (40 digits): inf Re G/(1 - 0.2G) = -0.95548250484024142459 at w = 1.1719,
    // max k2 = -0.2 + 1/0.9554... = 0.84659163818724445317.
    let want = 0.846_591_638_187_244_5;
    let r = report_tf(&P3_NUM, &P3_DEN, -0.2, 100.0);
    assert!(r.circle.applicable && r.circle.decided && !r.circle.proved, "{:?}", r.circle);
    assert!(rel(r.circle.max_k2, want) < 1e-10, "{}", r.circle.max_k2);
    // The brute-force sweep of the geometric disc condition agrees.
    let brute = brute_circle_max_k2(&P3_NUM, &P3_DEN, -0.2, (1.0, 3.0));
    assert!(rel(r.circle.max_k2, brute) < 1e-6, "{} vs brute force {brute}", r.circle.max_k2);
    // Just below the bound it is proved, just above not.
    assert!(report_tf(&P3_NUM, &P3_DEN, -0.2, want * (1.0 - 1e-7)).circle.proved);
    assert!(!report_tf(&P3_NUM, &P3_DEN, -0.2, want * (1.0 + 1e-7)).circle.proved);
    // Other k1 < 0 (SymPy, as above): k1 = -0.1: 1.0347573010941486410; k1 = -0.24: 0.70476149580558470643.
    for (k1, want) in [(-0.1, 1.034_757_301_094_148_6), (-0.24, 0.704_761_495_805_584_7)] {
        let r = report_tf(&P3_NUM, &P3_DEN, k1, 1.0);
        assert!(rel(r.circle.max_k2, want) < 1e-10, "k1 = {k1}: {}", r.circle.max_k2);
        assert!(rel(r.circle.max_k2, brute_circle_max_k2(&P3_NUM, &P3_DEN, k1, (1.0, 3.0))) < 1e-6);
    }
}

#[test]
fn khalil_lag_symmetric_sector() {
    // [-a, a]: the disc is centred at 0 with radius 1/a; max |G(jw)| = G(0) = 4 (each factor
    // |1/(jw/p + 1)| <= 1), so the circle criterion proves [-a, a] exactly for a < 1/4, which is
    // also the lower end of the Hurwitz sector.
    assert!(report_tf(&P3_NUM, &P3_DEN, -0.24, 0.24).circle.proved);
    assert!(report_tf(&P3_NUM, &P3_DEN, -0.2499, 0.2499).circle.proved);
    let r = report_tf(&P3_NUM, &P3_DEN, -0.25, 0.25);
    assert!(!r.circle.proved && !r.circle.applicable, "{:?}", r.circle);
    // [-1, 1]: -1 is below the Hurwitz sector's lower end: 1 - G has a root in the RHP.
    let r = report_tf(&P3_NUM, &P3_DEN, -1.0, 1.0);
    assert!(!r.circle.proved && !r.popov.proved);
    assert!(!routh_hurwitz(&closed_loop(&P3_NUM, &P3_DEN, -1.0)));
}

#[test]
fn khalil_lag_circle_k1_zero_and_positive() {
    // SymPy (as above): k1 = 0: inf Re G = -0.85877042666740955069, max k2 = 1.1644555622166141483;
    // k1 = 0.5: 1.5861478656754057661; k1 = 1: 1.8767220474504331886.
    for (k1, want) in [(0.0, 1.164_455_562_216_614_1), (0.5, 1.586_147_865_675_405_8), (1.0, 1.876_722_047_450_433_2)] {
        let r = report_tf(&P3_NUM, &P3_DEN, k1, want * 0.999);
        assert!(r.circle.proved, "k1 = {k1}: {:?}", r.circle);
        assert!(rel(r.circle.max_k2, want) < 1e-10, "k1 = {k1}: {}", r.circle.max_k2);
        assert!(rel(r.circle.max_k2, brute_circle_max_k2(&P3_NUM, &P3_DEN, k1, (1.0, 3.0))) < 1e-6);
    }
}

#[test]
fn khalil_lag_popov_against_brute_force() {
    for k1 in [0.0, -0.2] {
        let r = report_tf(&P3_NUM, &P3_DEN, k1, 2.0);
        let brute = brute_popov_max_k2(&P3_NUM, &P3_DEN, k1, (1.0, 3.0), 1.0);
        assert!(rel(r.popov.max_k2, brute.min(2.5)) < 1e-3, "k1 = {k1}: {} vs brute force {brute}", r.popov.max_k2);
        assert!(r.popov.max_k2 <= 2.5, "never beyond the Hurwitz sector");
        assert!(r.popov.proved, "k1 = {k1}");
    }
}

#[test]
fn sector_with_both_bounds_negative() {
    // k1 < k2 < 0 by symmetry: -G on [-1, -0.5] is G on [0.5, 1] (f -> -f). For G,
    // max k2 at k1 = 0.5 is 1.586... > 1 (SymPy above), so both are proved.
    let neg: Vec<f64> = P3_NUM.iter().map(|v| -v).collect();
    let r = report_tf(&neg, &P3_DEN, -1.0, -0.5);
    assert!(r.circle.applicable && r.circle.proved, "{:?}", r.circle);
    assert!(report_tf(&P3_NUM, &P3_DEN, 0.5, 1.0).circle.proved);
    // -G on [-1, k2]: SymPy: max k2 = 0.12249339886381532225 (inside the disc on [-1/k2, 1]).
    let r = report_tf(&neg, &P3_DEN, -1.0, 0.1);
    assert!(r.circle.proved && rel(r.circle.max_k2, 0.122_493_398_863_815_32) < 1e-10, "{:?}", r.circle);
    // -G's Hurwitz sector is G's mirrored: (-2.5, 0.25).
    let i = r.hurwitz.interval.unwrap();
    assert!(rel(i.k1, -2.5) < 1e-12 && rel(i.k2, 0.25) < 1e-12, "{i:?}");
}

// ---------------------------------------------------------------------------------------------
// Unstable plants.

/// Khalil §7.1 with an unstable pole: G(s) = 4/((s-1)(s/2+1)(s/3+1)) = 24/((s-1)(s+2)(s+3)).
const U3_DEN: [f64; 4] = [1.0, 4.0, 1.0, -6.0];

#[test]
fn unstable_lag_needs_k1_in_the_stabilising_interval() {
    // Routh on s^3 + 4s^2 + s - 6 + 24k: 24k - 6 > 0 and 4 > 24k - 6: k in (1/4, 5/12).
    let r = report_tf(&P3_NUM, &U3_DEN, 0.3, 0.32);
    let i = r.hurwitz.stabilising[0];
    assert_eq!(r.hurwitz.stabilising.len(), 1);
    assert!(rel(i.k1, 0.25) < 1e-12 && rel(i.k2, 5.0 / 12.0) < 1e-12, "{i:?}");
    assert_eq!(r.hurwitz.plant_hurwitz, Some(false));
    assert!(r.hurwitz.interval.is_none() && r.hurwitz.k == 0.0, "no gain near 0 stabilises");
    // The Nyquist plot must encircle the disc once counter-clockwise (P = 1).
    // SymPy (as above): k1 = 0.3: max k2 = 0.33166388852005064807; 0.26: 0.28613138153269141124;
    // 0.4: 0.40631155264659972840.
    assert!(r.circle.proved, "{:?}", r.circle);
    for (k1, want) in [(0.3, 0.331_663_888_520_050_6), (0.26, 0.286_131_381_532_691_4), (0.4, 0.406_311_552_646_599_7)]
    {
        let r = report_tf(&P3_NUM, &U3_DEN, k1, k1);
        assert!(rel(r.circle.max_k2, want) < 1e-9, "k1 = {k1}: {}", r.circle.max_k2);
        assert!(rel(r.circle.max_k2, brute_circle_max_k2(&P3_NUM, &U3_DEN, k1, (0.3, 3.0))) < 1e-6);
    }
    // k1 outside (1/4, 5/12): the hypothesis fails, nothing is claimed.
    for k1 in [0.0, 0.2, -0.1, 0.5] {
        let r = report_tf(&P3_NUM, &U3_DEN, k1, k1.max(0.42));
        assert!(!r.circle.applicable && !r.circle.proved && r.circle.max_k2 == 0.0, "k1 = {k1}: {:?}", r.circle);
        assert!(!r.popov.applicable && !r.popov.proved, "k1 = {k1}: {:?}", r.popov);
    }
    // Popov applies after the loop transformation (G/(1 + 0.3G) is Hurwitz) and stays below 5/12.
    let r = report_tf(&P3_NUM, &U3_DEN, 0.3, 0.32);
    assert!(r.popov.applicable && r.popov.max_k2 <= 5.0 / 12.0);
    let brute = brute_popov_max_k2(&P3_NUM, &U3_DEN, 0.3, (0.3, 3.0), 1.0);
    assert!(rel(r.popov.max_k2, brute.min(5.0 / 12.0)) < 1e-3, "{} vs {brute}", r.popov.max_k2);
}

#[test]
fn unstable_second_order_closed_form() {
    // G = 1/((s-1)(s+2)) = 1/(s^2 + s - 2): stabilising for k > 2 (Routh). With k1 = 3,
    // G_t = 1/(s^2 + s + 1): Re G_t = (1 - x)/((1 - x)^2 + x), x = w^2, minimal at x = 2 with
    // value -1/3, so max k2 = 3 + 3 = 6; Re[(1 + jwq)G_t] = (1 - x + qx)/(..) > 0 for q = 1:
    // Popov proves every k2.
    let (num, den) = ([1.0], [1.0, 1.0, -2.0]);
    let r = report_tf(&num, &den, 3.0, 5.9);
    assert!(r.circle.proved && rel(r.circle.max_k2, 6.0) < 1e-12, "{:?}", r.circle);
    assert!(r.popov.proved && r.popov.max_k2.is_infinite(), "{:?}", r.popov);
    assert!(!report_tf(&num, &den, 3.0, 6.0).circle.proved);
    let i = r.hurwitz.stabilising[0];
    assert!(rel(i.k1, 2.0) < 1e-12 && i.k2.is_infinite(), "{i:?}");
    assert!(r.hurwitz.interval.is_none());
    // Popov on [3, inf) is proved (every finite k2) and the falsifier accepts it.
    let r = report_tf(&num, &den, 3.0, f64::INFINITY);
    assert!(r.popov.proved && r.popov.falsified_by.is_none());
}

// ---------------------------------------------------------------------------------------------
// A positive-real plant in the manner of Slotine & Li's (Applied Nonlinear Control, ch. 5)
// absolute-stability examples: G = (s+3)/((s+2)(s+5)).

#[test]
fn positive_real_plant_with_negative_k1() {
    // Re G(jw) = (30 + 4w^2)/|..|^2 > 0, and with k1 = -1, G_t = (s+3)/(s^2 + 6s + 7):
    // Re G_t = (21 + 3w^2)/|..|^2 > 0 (SymPy: inf 0 at infinity): the circle criterion proves
    // [-1, inf). Hurwitz (Routh on s^2 + (7+k)s + 10 + 3k): k > -10/3.
    let (num, den) = ([1.0, 3.0], [1.0, 7.0, 10.0]);
    let r = report_tf(&num, &den, -1.0, f64::INFINITY);
    assert!(r.circle.proved && r.circle.max_k2.is_infinite(), "{:?}", r.circle);
    let i = r.hurwitz.interval.unwrap();
    assert!(rel(i.k1, -10.0 / 3.0) < 1e-12 && i.k2.is_infinite(), "{i:?}");
    // k1 = -3.3, close to the Hurwitz end: G_t = (s+3)/(s^2 + 3.7s + 0.1) is still positive
    // real (SymPy: inf Re G_t = 0, at infinity): every k2 is proved; the brute-force sweep
    // finds the geometric disc condition (inside the disc on [-1/k2, 1/3.3]) holding for
    // k2 = 1e6.
    let r = report_tf(&num, &den, -3.3, 1e6);
    assert!(r.circle.proved && r.circle.max_k2.is_infinite(), "{:?}", r.circle);
    let gs: Vec<Complex64> = grid(0.03, 5.0).iter().map(|w| freq(&num, &den, *w)).collect();
    assert!(disc_holds(&gs, -3.3, 1e6));
    // Below -10/3 nothing: 1 - 3.34 G is not Hurwitz (Routh).
    let r = report_tf(&num, &den, -3.34, 1.0);
    assert!(!r.circle.applicable && !routh_hurwitz(&closed_loop(&num, &den, -3.34)));
}

// ---------------------------------------------------------------------------------------------
// Scale: the same loop in other time units. G_a(s) = G(s/a) has poles a p_i; every gain is
// unchanged, q scales as 1/a.

/// Descending coefficients of N(s/a) and D(s/a), D monic.
fn time_scaled(num: &[f64], den: &[f64], a: f64) -> (Vec<f64>, Vec<f64>) {
    let n = den.len() - 1;
    let d: Vec<f64> = den.iter().enumerate().map(|(i, c)| c * a.powi(i as i32) / den[0]).collect();
    let m = num.len() - 1;
    let nn: Vec<f64> = num.iter().enumerate().map(|(i, c)| c * a.powi((n - m + i) as i32) / den[0]).collect();
    (nn, d)
}

const SCALES: [f64; 5] = [1e-6, 1e-3, 1.0, 1e3, 1e6];

#[test]
fn example3_in_other_time_units() {
    // 12/(s(s+1)(s+2)): Routh on s^3 + 3s^2 + 2s + 12k: 6 > 12k: Hurwitz k = 1/2 at every scale.
    let (num, den) = ([12.0], [1.0, 3.0, 2.0, 0.0]);
    let base = report_tf(&num, &den, 0.0, 0.4);
    let brute = brute_popov_max_k2(&num, &den, 0.0, (1.0, 2.0), 1.0);
    assert!(rel(base.popov.max_k2, brute.min(0.5)) < 1e-3, "{} vs {brute}", base.popov.max_k2);
    let c_base = report_tf(&num, &den, 0.1, 0.2);
    for a in SCALES {
        let (n, d) = time_scaled(&num, &den, a);
        let r = report_tf(&n, &d, 0.0, 0.4);
        assert!(rel(r.hurwitz.k, 0.5) < 1e-10, "a = {a}: {}", r.hurwitz.k);
        let i = r.hurwitz.interval.unwrap();
        assert!(i.k1 == 0.0 && rel(i.k2, 0.5) < 1e-10, "a = {a}: {i:?}");
        assert!(r.popov.proved, "a = {a}: {:?}", r.popov);
        assert!(rel(r.popov.max_k2, base.popov.max_k2) < 1e-8, "a = {a}: {} vs {}", r.popov.max_k2, base.popov.max_k2);
        assert!(!r.circle.applicable, "an integrator: the circle criterion with k1 = 0 does not apply");
        assert!(!report_tf(&n, &d, 0.0, 0.6).popov.proved);
        // k1 = 0.1 > 0: the circle criterion applies (G/(1 + 0.1G) is Hurwitz).
        let c = report_tf(&n, &d, 0.1, 0.2);
        assert!(
            rel(c.circle.max_k2, c_base.circle.max_k2) < 1e-8,
            "a = {a}: {} vs {}",
            c.circle.max_k2,
            c_base.circle.max_k2
        );
        assert_eq!(c.circle.proved, c_base.circle.proved);
    }
    let brute = brute_circle_max_k2(&num, &den, 0.1, (0.3, 3.0));
    assert!(rel(c_base.circle.max_k2, brute) < 1e-6, "{} vs {brute}", c_base.circle.max_k2);
}

#[test]
fn slow_plant_in_other_time_units() {
    // 0.01/(s(50s+1)(25s+1)) = 0.01/(1250s^3 + 75s^2 + s): Routh: 75 > 1250*0.01k, k < 6.
    let (num, den) = ([0.01], [1250.0, 75.0, 1.0, 0.0]);
    let base = report_tf(&num, &den, 0.0, 1.0);
    assert!(rel(base.hurwitz.k, 6.0) < 1e-10, "{}", base.hurwitz.k);
    assert!(base.popov.proved && base.popov.max_k2 <= 6.0);
    let brute = brute_popov_max_k2(&num, &den, 0.0, (0.02, 0.04), 50.0);
    assert!(rel(base.popov.max_k2, brute.min(6.0)) < 1e-3, "{} vs {brute}", base.popov.max_k2);
    for a in SCALES {
        let (n, d) = time_scaled(&num, &den, a);
        let r = report_tf(&n, &d, 0.0, 1.0);
        assert!(rel(r.hurwitz.k, 6.0) < 1e-10, "a = {a}: {}", r.hurwitz.k);
        assert!(rel(r.popov.max_k2, base.popov.max_k2) < 1e-8, "a = {a}");
        let q = r.popov.q.unwrap();
        let q0 = base.popov.q.unwrap();
        assert!(q > 0.0 && q0 > 0.0, "a = {a}");
    }
}

#[test]
fn khalil_lag_in_other_time_units() {
    for a in SCALES {
        let (n, d) = time_scaled(&P3_NUM, &P3_DEN, a);
        let r = report_tf(&n, &d, -0.2, 0.8);
        assert!(r.circle.proved && rel(r.circle.max_k2, 0.846_591_638_187_244_5) < 1e-9, "a = {a}: {:?}", r.circle);
        let i = r.hurwitz.interval.unwrap();
        assert!(rel(i.k1, -0.25) < 1e-10 && rel(i.k2, 2.5) < 1e-10, "a = {a}: {i:?}");
        // The factored form, poles a p_i.
        let p = SectorPlant::from_zpk(&[], &poles(&[-a, -2.0 * a, -3.0 * a]), 24.0 * a * a * a).unwrap();
        let rz = analyse(&p, SectorBounds::new(-0.2, 0.8).unwrap()).unwrap();
        assert!(rel(rz.circle.max_k2, r.circle.max_k2) < 1e-9, "a = {a}");
        assert!(rel(rz.hurwitz.k, 2.5) < 1e-10, "a = {a}");
    }
}

#[test]
fn repeated_pole_hurwitz_sector_closed_form() {
    // (s+1)^n with gain 1: the roots of (s+1)^n + k are -1 + k^(1/n) e^{j pi (2m+1)/n} (k > 0)
    // and -1 + |k|^(1/n) e^{j 2 pi m/n} (k < 0): Hurwitz exactly for -1 < k < sec(pi/n)^n.
    // (With gain a^n so that G(0) = 1; a^110 leaves the double range beyond a = 1e2, so the
    // sixth-decade scales are taken at n = 40.)
    for (n, a) in [(110usize, 1.0), (110, 1e-2), (110, 1e2), (40, 1e-6), (40, 1e6), (8, 1e3), (8, 1e-3)] {
        let p = SectorPlant::from_zpk(&[], &vec![Complex64::new(-a, 0.0); n], a.powi(n as i32)).unwrap();
        let r = analyse(&p, SectorBounds::new(0.0, 1.0).unwrap()).unwrap();
        let want = (std::f64::consts::PI / n as f64).cos().powi(-(n as i32));
        assert_eq!(r.hurwitz.plant_hurwitz, Some(true), "n = {n}, a = {a}");
        let i = r.hurwitz.interval.unwrap();
        assert!(rel(i.k2, want) < 1e-10 && rel(i.k1, -1.0) < 1e-10, "n = {n}, a = {a}: {i:?} vs {want}");
        if n == 110 {
            // The expanded polynomial has coefficients up to C(110, 55) ~ 1e32: the frequency
            // tests would be beyond double precision; lure says so instead of answering.
            assert!(!r.circle.decided && r.circle.note.contains("beyond double precision"), "{:?}", r.circle);
            assert!(!r.popov.decided && !r.popov.proved);
        }
    }
    // Moderate order from coefficients: (s+1)^8 = binomial coefficients.
    let den: Vec<f64> = (0..=8).map(|k| [1.0, 8.0, 28.0, 56.0, 70.0, 56.0, 28.0, 8.0, 1.0][k]).collect();
    let r = report_tf(&[1.0], &den, 0.0, 1.0);
    let want = (std::f64::consts::PI / 8.0).cos().powi(-8);
    assert!(rel(r.hurwitz.k, want) < 1e-10, "{} vs {want}", r.hurwitz.k);
}

#[test]
fn routh_helper_is_right() {
    assert!(routh_hurwitz(&[1.0, 6.0, 11.0, 6.0 + 24.0 * 2.49]));
    assert!(!routh_hurwitz(&[1.0, 6.0, 11.0, 6.0 + 24.0 * 2.51]));
    assert!(!routh_hurwitz(&[1.0, 3.0, 2.0, 0.0]));
    assert!(routh_hurwitz(&[1.0, 2.0, 1.0]));
    assert!(!routh_hurwitz(&[1.0, -1.0, 1.0]));
}

#[test]
fn poles_over_eight_decades() {
    // 30 real poles -a_i, a_i = 10^(-4 + 8i/29), gain prod a_i (G(0) = 1). The phase
    // -sum atan(w/a_i) decreases strictly from 0, so the first negative real crossing is the
    // unique w* with phase -pi (bisection here), and the Hurwitz sector's upper end is
    // 1/|G(jw*)|, |G| = prod a_i/sqrt(a_i^2 + w^2); its lower end is -1/G(0) = -1 (|G| decreases,
    // so every other positive real value is smaller).
    for scale in [1.0, 1e-3, 1e3] {
        let a: Vec<f64> = (0..30).map(|i| scale * 10f64.powf(-4.0 + 8.0 * i as f64 / 29.0)).collect();
        let phase = |w: f64| -> f64 { -a.iter().map(|ai| (w / ai).atan()).sum::<f64>() };
        let (mut lo, mut hi) = (1e-12 * scale, 1e12 * scale);
        for _ in 0..200 {
            let m = (lo * hi).sqrt();
            if phase(m) > -std::f64::consts::PI {
                lo = m;
            } else {
                hi = m;
            }
        }
        let w = (lo * hi).sqrt();
        let mag: f64 = a.iter().map(|ai| ai / (ai * ai + w * w).sqrt()).product();
        let want = 1.0 / mag;
        let poles: Vec<Complex64> = a.iter().map(|ai| Complex64::new(-ai, 0.0)).collect();
        let gain: f64 = a.iter().product();
        let p = SectorPlant::from_zpk(&[], &poles, gain).unwrap();
        let r = analyse(&p, SectorBounds::new(0.0, 1.0).unwrap()).unwrap();
        let i = r.hurwitz.interval.unwrap();
        assert!(rel(i.k2, want) < 1e-9 && rel(i.k1, -1.0) < 1e-9, "scale {scale}: {i:?} vs {want}");
        assert!(r.popov.max_k2 <= i.k2 && r.circle.max_k2 <= i.k2);
        assert!(r.circle.proved && r.circle.falsified_by.is_none(), "scale {scale}: {:?}", r.circle);
    }
}

#[test]
fn biproper_plant_with_a_right_half_plane_zero() {
    // G = (1 - 2s)/(s + 3): D + kN = (1 - 2k)s + 3 + k is Hurwitz for -3 < k < 1/2 (its degree
    // drops at k = 1/2 = -1/G(inf)). Popov's theorem is for strictly proper plants, so only
    // q = 0 may be used: neither criterion proves [0, 1], and both stop at 1/2.
    let (num, den) = ([-2.0, 1.0], [1.0, 3.0]);
    let r = report_tf(&num, &den, 0.0, 1.0);
    let i = r.hurwitz.interval.unwrap();
    assert!(rel(i.k1, -3.0) < 1e-12 && rel(i.k2, 0.5) < 1e-12, "{i:?}");
    assert!(!r.circle.proved && !r.popov.proved, "{:?} {:?}", r.circle, r.popov);
    // Re G(jw) = (3 - 2w^2)/(9 + w^2): its infimum -2 is the limit at infinity: circle max k2 = 1/2.
    assert!(rel(r.circle.max_k2, 0.5) < 1e-12 && r.popov.max_k2 <= 0.5);
    assert!(!routh_hurwitz(&closed_loop(&num, &den, 1.0)));
}
