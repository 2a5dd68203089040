//! Scales of a loop: the plant's frequency scale and the element's amplitude scales.
//!
//! * Time: the prediction works on $\tilde G(s) = G(2^p s)$ with $2^p$ the power of two nearest
//!   the plant's frequency scale (the largest of the Fujiwara root bounds
//!   $\max_k |d_k/d_n|^{1/(n-k)}$ of numerator and denominator and $1/T$), whose
//!   coefficients are $O(1)$; a frequency $\tilde\omega$ of $\tilde G$ is $2^p\tilde\omega$ of $G$.
//!   Multiplying by a power of two is exact, so a plant at $10^7$ rad/s is solved like one at
//!   1 rad/s. A plant whose scale is within a factor 64 of 1 rad/s is used as given.
//! * Amplitude: every catalogue element is a line plus a bounded remainder,
//!   $f(x) = kx + d(x)$ with $|d| \le D$ (a relay: $k = 0$, $D = M$; a dead zone: $k = K$,
//!   $D = K\delta$; the quantiser: $k = 1$, $D = q/2$; backlash on its output: $k = K$,
//!   $D = Kb/2$), so
//!   $$|N(A) - k| \le \frac{1}{\pi A}\int_0^{2\pi} |d|\\,|\sin\theta|\\,d\theta \le \frac{4D}{\pi A}$$
//!   (for an element with memory the same bound holds for $|N - k|$ with $N$ complex). Hence
//!   $N(A) = n^*$ has no root beyond $A = 4D/(\pi|n^* - k|)$: the amplitude search is cut
//!   there, wherever the loop puts its target $n^* = -1/G(j\omega)$.

use crate::error::DfError;
use lure_lti::{Poly, Tf};
use lure_nonlinearities::Element;

/// The time-normalised plant $\tilde G(s) = G(2^p s)$ and the factor $2^p$.
#[derive(Debug, Clone)]
pub(crate) struct Normalised {
    /// $\tilde G$.
    pub(crate) g: Tf,
    /// $2^p$: $\omega = 2^p\tilde\omega$.
    pub(crate) w0: f64,
}

/// The largest Fujiwara term $\max_{k<n}|c_k/c_n|^{1/(n-k)}$ of a polynomial (0 for a
/// monomial or a constant).
fn root_scale(p: &Poly) -> f64 {
    let c = p.coeffs();
    let Some(n) = p.degree() else { return 0.0 };
    let lead = c[n];
    (0..n).map(|k| (c[k] / lead).abs().powf(1.0 / (n - k) as f64)).fold(0.0, f64::max)
}

/// $2^e$ for any integer exponent (0 or infinity beyond the range of doubles).
fn pow2(e: i64) -> f64 {
    let mut v = 1.0;
    let mut e = e;
    while e > 1000 {
        v *= 2f64.powi(1000);
        e -= 1000;
    }
    while e < -1000 {
        v *= 2f64.powi(-1000);
        e += 1000;
    }
    v * 2f64.powi(e as i32)
}

/// The plant with its time normalised by the power of two nearest its frequency scale.
///
/// # Errors
/// A plant whose rescaled coefficients are not representable.
pub(crate) fn normalise(g: &Tf) -> Result<Normalised, DfError> {
    let mut s = root_scale(g.den()).max(root_scale(g.num()));
    if g.delay() > 0.0 {
        s = s.max(1.0 / g.delay());
    }
    let p = if s > 0.0 && s.is_finite() { s.log2().round().clamp(-1000.0, 1000.0) as i64 } else { 0 };
    // A plant already within a factor 64 of 1 rad/s is used as it is (nothing to gain, and its
    // results stay bit for bit those of the plant as given).
    if p.abs() <= 6 {
        return Ok(Normalised { g: g.clone(), w0: 1.0 });
    }
    let n = g.order() as i64;
    // Coefficient of s^k times 2^{p k}, divided by the (monic) leading 2^{p n}: exact.
    let scaled = |q: &Poly| {
        Poly::from_ascending(q.coeffs().iter().enumerate().map(|(k, v)| v * pow2(p * (k as i64 - n))).collect())
    };
    let gt = Tf::from_polys(scaled(g.num()), scaled(g.den()))?;
    let gt = if g.delay() > 0.0 { gt.with_delay(g.delay() * pow2(p))? } else { gt };
    Ok(Normalised { g: gt, w0: pow2(p) })
}

/// The line-plus-bounded decomposition $f = kx + d$, $|d| \le D$, of a catalogue element:
/// `Some((k, D))`, so that $|N(A) - k| \le 4D/(\pi A)$ for every $A > 0$. `None` for the
/// power laws (square law, cubic: their $N$ is a power of $A$, inverted exactly) and for a
/// custom element (nothing is known of it beyond the sampled range).
pub(crate) fn line_plus_bounded(e: &Element) -> Option<(f64, f64)> {
    match *e {
        Element::Saturation { slope, breakpoint } => Some((0.0, slope * breakpoint)),
        Element::DeadZone { slope, half_width } => Some((slope, slope * half_width)),
        Element::Relay { output, .. } => Some((0.0, output)),
        Element::Coulomb { force, viscous } => Some((viscous, force)),
        Element::Quantizer { step } => Some((1.0, 0.5 * step)),
        Element::Backlash { slope, gap } => Some((slope, 0.5 * slope * gap)),
        Element::SquareLaw { .. } | Element::Cubic { .. } | Element::Custom(_) => None,
    }
}

/// For a power-law element, the amplitude where $N(A) = n^*$ ($n^* > 0$): the square law
/// $8cA/(3\pi) = n^*$, the cubic $\frac34 cA^2 = n^*$.
pub(crate) fn power_law_root(e: &Element, target: f64) -> Option<f64> {
    match *e {
        Element::SquareLaw { gain } if target > 0.0 => Some(3.0 * std::f64::consts::PI * target / (8.0 * gain)),
        Element::Cubic { gain } if target > 0.0 => Some((4.0 * target / (3.0 * gain)).sqrt()),
        _ => None,
    }
}

/// For a custom element, estimates of $k$ and $D$ from samples of $f$ out to `x_max`
/// ($k = (f(X) - f(-X))/(2X)$ at $X$ = `x_max`, $D$ the largest $|f(x) - kx|$ seen): a guide
/// for where to search, not a bound.
pub(crate) fn sampled_line_plus_bounded(e: &Element, x_max: f64) -> (f64, f64) {
    let k = (e.characteristic(x_max) - e.characteristic(-x_max)) / (2.0 * x_max);
    let mut d: f64 = 0.0;
    for i in 0..=400 {
        let x = x_max * 10f64.powf(-12.0 * (400 - i) as f64 / 400.0);
        for xx in [x, -x] {
            let v = (e.characteristic(xx) - k * xx).abs();
            if v.is_finite() {
                d = d.max(v);
            }
        }
    }
    (if k.is_finite() { k } else { 0.0 }, d)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn normalisation_is_exact_and_maps_frequencies() {
        let g = Tf::new(&[1.2e22], &[1.0, 3e7, 2e14, 0.0]).unwrap();
        let n = normalise(&g).unwrap();
        assert_eq!(n.w0, 2f64.powi(25));
        for w in [1e6, 1.41e7, 3e8] {
            let (a, b) = (g.freq(w), n.g.freq(w / n.w0));
            assert!((a - b).norm() <= 1e-14 * a.norm(), "{a} vs {b}");
        }
        // A power of two in time changes nothing but the factor.
        let g1 = Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
        let a = 2f64.powi(20);
        let ga = Tf::new(&[12.0 / a.powi(3)], &[1.0, 3.0 / a, 2.0 / (a * a), 0.0]).unwrap();
        let gb = Tf::new(&[12.0 * a.powi(3)], &[1.0, 3.0 * a, 2.0 * a * a, 0.0]).unwrap();
        let (na, nb) = (normalise(&ga).unwrap(), normalise(&gb).unwrap());
        assert_eq!(na.g, nb.g);
        assert_eq!(na.w0 * a * a, nb.w0);
        // Moderate scales are left alone.
        let n1 = normalise(&g1).unwrap();
        assert_eq!((n1.g, n1.w0), (g1, 1.0));
    }
}
