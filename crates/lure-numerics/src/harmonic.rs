//! The first harmonic of a periodic signal: the one place where lure projects a signal on
//! $\cos\omega t$ and $\sin\omega t$.
//!
//! For a signal $v(t)$ of period $T = 2\pi/\omega$ the Fourier coefficients of the
//! fundamental are
//! $$a_1 = \frac{2}{T}\int_0^T v(t)\cos\omega t\\,dt,\qquad b_1 = \frac{2}{T}\int_0^T v(t)\sin\omega t\\,dt,$$
//! and its amplitude is $|V_1| = \sqrt{a_1^2 + b_1^2}$, its mean $\frac1T\int_0^T v\\,dt$.
//! [`FirstHarmonic`] accumulates the three integrals from the nodes and weights of any
//! quadrature rule the caller uses along an orbit (the Gauss nodes of an integrator's steps,
//! the trapezoidal rule on samples, Simpson's rule on a piece); [`gauss_legendre`] evaluates
//! $\int_a^b g(\theta)\sin\theta\\,d\theta$ and $\int_a^b g(\theta)\cos\theta\\,d\theta$ on one
//! Gauss–Legendre rule with a single evaluation of $g$ per node (the describing-function
//! integrals, Gelb & Vander Velde, *Multiple-Input Describing Functions*, 1968, eq. 2.3-9).
//!
//! ```
//! use lure_numerics::harmonic::FirstHarmonic;
//! // v = 1 + 3 cos t - 4 sin t sampled by the trapezoidal rule over one period (exact for a
//! // trigonometric polynomial of degree below the number of samples): |V1| = 5, mean 1.
//! let (n, period) = (64, 2.0 * std::f64::consts::PI);
//! let mut h = FirstHarmonic::new(1.0);
//! for k in 0..n {
//!     let t = period * k as f64 / n as f64;
//!     h.add(t, period / n as f64, 1.0 + 3.0 * t.cos() - 4.0 * t.sin());
//! }
//! assert!((h.amplitude(period) - 5.0).abs() < 1e-13);
//! assert!((h.mean(period) - 1.0).abs() < 1e-13);
//! ```

use crate::quadrature::GaussLegendre;

/// The running integrals $\int v\cos\omega t$, $\int v\sin\omega t$ and $\int v$ of a signal,
/// summed from quadrature nodes $(t_i, w_i, v_i)$ as $\sum_i (w_i v_i)\cos\omega t_i$, etc.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstHarmonic {
    omega: f64,
    /// $\sum_i w_i v_i \cos\omega t_i$.
    pub cos: f64,
    /// $\sum_i w_i v_i \sin\omega t_i$.
    pub sin: f64,
    /// $\sum_i w_i v_i$.
    pub integral: f64,
}

impl FirstHarmonic {
    /// Empty sums at the angular frequency $\omega$.
    pub fn new(omega: f64) -> Self {
        FirstHarmonic { omega, cos: 0.0, sin: 0.0, integral: 0.0 }
    }

    /// Adds the node $t$ with the weight $w$ and the value $v$.
    #[inline]
    pub fn add(&mut self, t: f64, weight: f64, value: f64) {
        let wv = weight * value;
        let (s, c) = (self.omega * t).sin_cos();
        self.cos += wv * c;
        self.sin += wv * s;
        self.integral += wv;
    }

    /// The fundamental's amplitude $\frac{2}{T}\sqrt{(\int v\cos)^2 + (\int v\sin)^2}$ when the
    /// sums cover one period $T$.
    pub fn amplitude(&self, period: f64) -> f64 {
        2.0 / period * self.cos.hypot(self.sin)
    }

    /// The mean $\frac1T\int v$ over one period $T$.
    pub fn mean(&self, period: f64) -> f64 {
        self.integral / period
    }
}

/// $\left(\int_a^b g(\theta)\sin\theta\\,d\theta,\ \int_a^b g(\theta)\cos\theta\\,d\theta\right)$ on
/// the Gauss–Legendre `rule` mapped to $[a, b]$, with one evaluation of $g$ per node (each sum
/// is the one [`GaussLegendre::integrate`] would form for that integrand alone).
pub fn gauss_legendre(rule: &GaussLegendre, a: f64, b: f64, mut g: impl FnMut(f64) -> f64) -> (f64, f64) {
    let h = 0.5 * (b - a);
    let m = 0.5 * (a + b);
    let (mut s, mut c) = (0.0, 0.0);
    for (x, w) in rule.nodes.iter().zip(&rule.weights) {
        let th = m + h * x;
        let v = g(th);
        s += w * (v * th.sin());
        c += w * (v * th.cos());
    }
    (s * h, c * h)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn gauss_legendre_matches_the_separate_integrals_bit_for_bit() {
        let rule = GaussLegendre::new(12);
        let g = |t: f64| (3.0 * t).tanh() + 0.25 * t * t;
        let (s, c) = gauss_legendre(&rule, -0.3, 1.7, g);
        assert_eq!(s, rule.integrate(-0.3, 1.7, |t| g(t) * t.sin()));
        assert_eq!(c, rule.integrate(-0.3, 1.7, |t| g(t) * t.cos()));
        // Closed form for g = 1 on [0, pi/2]: both integrals are 1.
        let (s, c) = gauss_legendre(&rule, 0.0, std::f64::consts::FRAC_PI_2, |_| 1.0);
        assert_abs_diff_eq!(s, 1.0, epsilon = 1e-15);
        assert_abs_diff_eq!(c, 1.0, epsilon = 1e-15);
    }

    #[test]
    fn the_first_harmonic_of_a_square_wave_at_any_time_scale() {
        // sgn(sin wt) has |V1| = 4/pi (closed form); midpoint rule on 2^14 samples, with the
        // period from 1e-6 to 1e6 s.
        for period in [1e-6, 1.0, 1e6] {
            let w = 2.0 * std::f64::consts::PI / period;
            let n = 1 << 14;
            let mut h = FirstHarmonic::new(w);
            for k in 0..n {
                let t = period * (k as f64 + 0.5) / n as f64;
                h.add(t, period / n as f64, (w * t).sin().signum());
            }
            assert_abs_diff_eq!(h.amplitude(period), 4.0 / std::f64::consts::PI, epsilon = 1e-7);
            assert_abs_diff_eq!(h.mean(period), 0.0, epsilon = 1e-12);
        }
    }
}
