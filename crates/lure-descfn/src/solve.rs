//! Scalar root finding and maximisation with tolerances relative to the argument.
//!
//! Brent's method (Brent, *Algorithms for Minimization without Derivatives*, 1973, ch. 4, the
//! `zeroin` algorithm, as [`lure_numerics::roots`]) on a sign-changing bracket, stopped when the
//! bracket is a few units in the last place of the root wide — never by the size of $f$, whose
//! scale is unknown to the caller (a describing function of an element with breakpoint $10^{15}$
//! has $N \approx 0.5$, so an absolute tolerance of $10^{15}\varepsilon$ on $f$ would accept any
//! point). Golden section (Kiefer 1953) for the maximum of a unimodal function, stopped on the
//! same relative width.

use lure_numerics::roots::{self, Tolerance};

/// A root of `f` in the bracket $[a, b]$ with $f(a)f(b) \le 0$, to a relative width of
/// $4\varepsilon$ (plus the smallest normal number, for a root at 0): lure-numerics'
/// [`roots::brent_bracket`] with [`Tolerance::LAST_PLACE`] (at most 300 iterations; at the bound
/// the best iterate). `None` when the values do not bracket a root, or `f` returns NaN on the
/// way.
pub fn brent(f: &mut dyn FnMut(f64) -> f64, a: f64, b: f64) -> Option<f64> {
    roots::brent_bracket(f, a, b, Tolerance::LAST_PLACE).ok().map(|r| r.x)
}

/// [`brent`] with the end values already known.
pub fn brent_with(f: &mut dyn FnMut(f64) -> f64, (a, fa): (f64, f64), (b, fb): (f64, f64)) -> Option<f64> {
    roots::brent(f, a, b, fa, fb, Tolerance::LAST_PLACE).ok().map(|r| r.x)
}

/// The maximum of `f` on $[a, b]$ by golden section, assuming one maximum there: the largest
/// value seen and where, after the bracket has shrunk to a relative width of $10^{-14}$ (at
/// most 200 steps).
pub fn golden_max(f: &mut dyn FnMut(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - r * (b - a);
    let mut d = a + r * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    let mut best = if fc >= fd { (c, fc) } else { (d, fd) };
    for _ in 0..200 {
        if (b - a).abs() <= 1e-14 * a.abs().max(b.abs()) {
            break;
        }
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = f(d);
        }
        for (x, v) in [(c, fc), (d, fd)] {
            if v > best.1 {
                best = (x, v);
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use approx::{abs_diff_eq, assert_abs_diff_eq};

    #[test]
    fn roots_to_the_last_place_at_any_scale() {
        for scale in [1e-300, 1e-12, 1.0, 1e15, 1e300] {
            // f = x/scale - sqrt 2 has its root at sqrt(2) scale; |f| is O(1) everywhere.
            let r = brent(&mut |x| x / scale - 2f64.sqrt(), 0.5 * scale, 3.0 * scale).unwrap();
            assert!(abs_diff_eq!(r / scale, 2f64.sqrt(), epsilon = 8.0 * f64::EPSILON), "{scale}: {r}");
            // A flat function near its root: the width, not |f|, decides.
            let r = brent(&mut |x| 1e-30 * (x / scale - 1.5), 0.0, 2.0 * scale).unwrap();
            assert!(abs_diff_eq!(r / scale, 1.5, epsilon = 8.0 * f64::EPSILON), "{scale}: {r}");
        }
        assert!(brent(&mut |x| x * x + 1.0, -1.0, 1.0).is_none());
        assert!(brent(&mut |_| f64::NAN, -1.0, 1.0).is_none());
        assert!(brent(&mut |x| x, -1.0, 1.0).map(f64::abs).unwrap() < 1e-300);
    }

    #[test]
    fn golden_section_finds_a_maximum() {
        let (x, v) = golden_max(&mut |x: f64| -(x - 0.3).powi(2) + 2.0, 0.0, 1.0);
        assert_abs_diff_eq!(x, 0.3, epsilon = 1e-7);
        assert_abs_diff_eq!(v, 2.0, epsilon = 1e-14);
    }
}
