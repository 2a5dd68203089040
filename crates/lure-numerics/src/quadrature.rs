//! Gauss–Legendre quadrature: the fixed table [`GL8`], the rules [`GaussLegendre::new`],
//! [`gl12`], [`gl24`], and [`adaptive`] integration.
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
    fn adaptive_handles_a_kink() {
        let got = adaptive(-1.0, 2.0, &mut |x: f64| x.abs(), 1e-14, 40, &mut 100_000).unwrap();
        assert_abs_diff_eq!(got, 2.5, epsilon = 1e-13);
    }
}
