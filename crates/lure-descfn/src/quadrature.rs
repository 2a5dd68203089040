//! Gauss–Legendre quadrature (Golub & Welsch 1969; nodes by Newton on $P_n$).

use std::sync::OnceLock;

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
    use super::*;

    #[test]
    fn rules_integrate_polynomials_exactly() {
        for n in [1, 2, 5, 12, 24] {
            let r = GaussLegendre::new(n);
            assert!((r.weights.iter().sum::<f64>() - 2.0).abs() < 1e-14);
            let deg = 2 * n - 1;
            let exact = if deg % 2 == 0 { 2.0 / (deg as f64 + 1.0) } else { 0.0 };
            let got = r.integrate(-1.0, 1.0, |x| x.powi(deg as i32));
            assert!((got - exact).abs() < 1e-14, "n = {n}");
            let even = 2 * n - 2;
            let got = r.integrate(0.0, 1.0, |x| x.powi(even as i32));
            assert!((got - 1.0 / (even as f64 + 1.0)).abs() < 1e-14, "n = {n}");
        }
    }

    #[test]
    fn adaptive_handles_a_kink() {
        let got = adaptive(-1.0, 2.0, &mut |x: f64| x.abs(), 1e-14, 40, &mut 100_000).unwrap();
        assert!((got - 2.5).abs() < 1e-13);
    }
}
