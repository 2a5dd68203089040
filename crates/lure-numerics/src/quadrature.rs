//! Gauss–Legendre quadrature: the fixed table [`GL8`], the rules [`GaussLegendre::new`],
//! [`gl12`], [`gl24`], [`adaptive`] integration, and the 15-point Gauss–Kronrod table
//! ([`GK15_NODES`]).
//!
//! The $n$-point rule $\int_{-1}^1 f \approx \sum_i w_i f(x_i)$ has the zeros of the Legendre
//! polynomial $P_n$ as nodes and the weights $w_i = 2/\big((1 - x_i^2)P_n'(x_i)^2\big)$; it is
//! exact for polynomials of degree $2n - 1$ (Golub & Welsch, "Calculation of Gauss quadrature
//! rules", Math. Comp. 23, 1969; Abramowitz & Stegun 25.4.29). The nodes are computed by Newton's
//! method on $P_n$.

use std::sync::OnceLock;

/// The 8-point Gauss–Legendre rule on $[-1, 1]$ as (node, weight) pairs, nodes ascending
/// (exact for polynomials of degree 15). The nodes are the doubles nearest the zeros of $P_8$,
/// the weights within one unit in the last place of the exact ones (the third and sixth are one
/// unit above the nearest double, as in the table lure's orbit measurements were computed with).
pub const GL8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
];

/// The 15-point Gauss–Kronrod rule on $[-1, 1]$ (QUADPACK's `qk15`; Piessens et al.,
/// *QUADPACK*, 1983; Kronrod, *Nodes and Weights of Quadrature Formulas*, 1965): the nodes
/// $\pm x_i$ of the symmetric half, descending to $x_7 = 0$ (the odd-indexed ones are the
/// 7-point Gauss–Legendre nodes). Exact for polynomials of degree 22.
pub const GK15_NODES: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
/// The Kronrod weights of [`GK15_NODES`] (each for both $\pm x_i$).
pub const GK15_WEIGHTS: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
/// The weights of the embedded 7-point Gauss–Legendre rule, on [`GK15_NODES`] 1, 3, 5 and 7
/// (exact for degree 13; the difference from the Kronrod sum is QUADPACK's error estimate).
pub const GK15_GAUSS_WEIGHTS: [f64; 4] =
    [0.129_484_966_168_869_7, 0.279_705_391_489_276_7, 0.381_830_050_505_118_9, 0.417_959_183_673_469_4];

/// Nodes and weights of the $n$-point Gauss–Legendre rule on $[-1, 1]$.
#[derive(Debug)]
pub struct GaussLegendre {
    /// Nodes, ascending.
    pub nodes: Vec<f64>,
    /// Weights.
    pub weights: Vec<f64>,
}

impl GaussLegendre {
    /// Computes the rule by Newton iteration on the Legendre polynomial from Chebyshev-like
    /// starting points (Abramowitz & Stegun 25.4.29); accurate to rounding for $n \le 100$.
    pub fn new(n: usize) -> Self {
        let mut nodes = vec![0.0; n];
        let mut weights = vec![0.0; n];
        for i in 0..n.div_ceil(2) {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                if n == 1 {
                    p1 = x;
                    p0 = 1.0;
                }
                dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() <= 1e-16 {
                    break;
                }
            }
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            nodes[i] = -x;
            nodes[n - 1 - i] = x;
            weights[i] = w;
            weights[n - 1 - i] = w;
        }
        GaussLegendre { nodes, weights }
    }

    /// $\int_a^b f$ by the rule mapped to $[a, b]$.
    #[inline]
    pub fn integrate(&self, a: f64, b: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
        let h = 0.5 * (b - a);
        let m = 0.5 * (a + b);
        let mut s = 0.0;
        for (x, w) in self.nodes.iter().zip(&self.weights) {
            s += w * f(m + h * x);
        }
        s * h
    }
}

/// The 12-point rule (exact for polynomials of degree 23).
pub fn gl12() -> &'static GaussLegendre {
    static R: OnceLock<GaussLegendre> = OnceLock::new();
    R.get_or_init(|| GaussLegendre::new(12))
}

/// The 24-point rule, the error estimate of adaptive integration.
pub fn gl24() -> &'static GaussLegendre {
    static R: OnceLock<GaussLegendre> = OnceLock::new();
    R.get_or_init(|| GaussLegendre::new(24))
}

/// Adaptive integration: bisects $[a, b]$ until the 12- and 24-point rules agree to `tol`
/// (absolute) on every piece, to at most `max_depth` levels and at most `*budget` pieces in all
/// (decremented); returns the 24-point sum, or `None` when the budget ran out (an integrand
/// that will not settle, such as an unbounded one: without the budget the depth bound alone
/// allows 2^depth pieces).
pub fn adaptive(
    a: f64,
    b: f64,
    f: &mut dyn FnMut(f64) -> f64,
    tol: f64,
    max_depth: usize,
    budget: &mut usize,
) -> Option<f64> {
    if *budget == 0 {
        return None;
    }
    *budget -= 1;
    let coarse = gl12().integrate(a, b, &mut *f);
    let fine = gl24().integrate(a, b, &mut *f);
    if max_depth == 0 || (fine - coarse).abs() <= tol {
        return Some(fine);
    }
    let m = 0.5 * (a + b);
    Some(adaptive(a, m, f, tol / 2.0, max_depth - 1, budget)? + adaptive(m, b, f, tol / 2.0, max_depth - 1, budget)?)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use approx::{assert_abs_diff_eq, assert_relative_eq};

    #[test]
    fn rules_integrate_polynomials_exactly() {
        for n in [1, 2, 5, 8, 12, 24] {
            let r = GaussLegendre::new(n);
            assert_abs_diff_eq!(r.weights.iter().sum::<f64>(), 2.0, epsilon = 1e-14);
            let deg = 2 * n - 1;
            let exact = if deg % 2 == 0 { 2.0 / (deg as f64 + 1.0) } else { 0.0 };
            let got = r.integrate(-1.0, 1.0, |x| x.powi(deg as i32));
            assert_abs_diff_eq!(got, exact, epsilon = 1e-14);
            let even = 2 * n - 2;
            let got = r.integrate(0.0, 1.0, |x| x.powi(even as i32));
            assert_abs_diff_eq!(got, 1.0 / (even as f64 + 1.0), epsilon = 1e-14);
        }
    }

    #[test]
    #[allow(clippy::excessive_precision)]
    fn the_8_point_table_is_correctly_rounded() {
        // The zeros of P_8 and their weights to 25 digits (mpmath 1.3, 40-digit findroot on
        // legendre(8, x), weights 2 / ((1 - x^2) P_8'(x)^2)).
        let exact = [
            (0.960_289_856_497_536_231_683_560_9, 0.101_228_536_290_376_259_152_531_4),
            (0.796_666_477_413_626_739_591_553_9, 0.222_381_034_453_374_470_544_356),
            (0.525_532_409_916_328_985_817_739, 0.313_706_645_877_887_287_337_962_2),
            (0.183_434_642_495_649_804_939_476_1, 0.362_683_783_378_361_982_965_150_4),
        ];
        for (k, &(x, w)) in exact.iter().enumerate() {
            // The nodes are the nearest doubles; the weights within one unit in the last place.
            assert_eq!((GL8[7 - k].0, GL8[k].0), (x, -x), "node {k}");
            assert_eq!(GL8[7 - k].1, GL8[k].1, "weight {k}");
            assert_relative_eq!(GL8[k].1, w, max_relative = f64::EPSILON);
        }
        // The Newton-computed rule agrees to rounding.
        let r = GaussLegendre::new(8);
        for (i, &(x, w)) in GL8.iter().enumerate() {
            assert_abs_diff_eq!(r.nodes[i], x, epsilon = 4.0 * f64::EPSILON);
            assert_abs_diff_eq!(r.weights[i], w, epsilon = 4.0 * f64::EPSILON);
        }
        // Degree 15 exactly, degree 16 not: the integral of x^16 over [-1, 1] is 2/17.
        let q = |f: &dyn Fn(f64) -> f64| GL8.iter().map(|&(x, w)| w * f(x)).sum::<f64>();
        assert_abs_diff_eq!(q(&|x| x.powi(14) + x.powi(15)), 2.0 / 15.0, epsilon = 1e-15);
        assert!((q(&|x| x.powi(16)) - 2.0 / 17.0).abs() > 1e-6);
    }

    #[test]
    fn the_kronrod_table_extends_the_7_point_rule() {
        let g7 = GaussLegendre::new(7);
        for (j, &w) in GK15_GAUSS_WEIGHTS.iter().enumerate() {
            // Kronrod nodes 1, 3, 5, 7 are the 7-point nodes x = 0.949..., 0.741..., 0.405..., 0.
            assert_abs_diff_eq!(GK15_NODES[2 * j + 1], g7.nodes[6 - j], epsilon = 4.0 * f64::EPSILON);
            assert_abs_diff_eq!(w, g7.weights[6 - j], epsilon = 4.0 * f64::EPSILON);
        }
        let rule = |f: &dyn Fn(f64) -> f64, w: &[f64], nodes: &mut dyn Iterator<Item = f64>| {
            nodes.zip(w).map(|(x, w)| if x == 0.0 { w * f(0.0) } else { w * (f(x) + f(-x)) }).sum::<f64>()
        };
        let kronrod = |f: &dyn Fn(f64) -> f64| rule(f, &GK15_WEIGHTS, &mut GK15_NODES.iter().copied());
        let gauss =
            |f: &dyn Fn(f64) -> f64| rule(f, &GK15_GAUSS_WEIGHTS, &mut GK15_NODES.iter().copied().skip(1).step_by(2));
        // Closed forms: the integral of x^k over [-1, 1] is 2/(k + 1) for even k.
        assert_abs_diff_eq!(kronrod(&|_| 1.0), 2.0, epsilon = 1e-15);
        assert_abs_diff_eq!(kronrod(&|x| x.powi(22)), 2.0 / 23.0, epsilon = 1e-15);
        assert_abs_diff_eq!(gauss(&|x| x.powi(12)), 2.0 / 13.0, epsilon = 1e-15);
        // Beyond their degrees both rules err (the Gauss rule by much more).
        assert!((kronrod(&|x| x.powi(24)) - 2.0 / 25.0).abs() > 1e-12);
        assert!((gauss(&|x| x.powi(14)) - 2.0 / 15.0).abs() > 1e-6);
    }

    #[test]
    fn adaptive_handles_a_kink() {
        let got = adaptive(-1.0, 2.0, &mut |x: f64| x.abs(), 1e-14, 40, &mut 100_000).unwrap();
        assert_abs_diff_eq!(got, 2.5, epsilon = 1e-13);
    }
}
