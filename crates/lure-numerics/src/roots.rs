//! A bracketed scalar root finder: [`brent`] (end values known) and [`brent_bracket`] (end
//! values computed), stopped by a [`Tolerance`] on the bracket's width.
//!
//! Brent's method (R. P. Brent, *Algorithms for Minimization without Derivatives*,
//! Prentice-Hall 1973, ch. 4, the `zeroin` algorithm): on a bracket $[b, c]$ with
//! $f(b)f(c) < 0$ and $|f(b)| \le |f(c)|$, each step takes inverse quadratic interpolation
//! through the last three iterates (the secant through two), and falls back to bisection
//! whenever the interpolated step would not shrink the bracket fast enough. It stops when the
//! half-width satisfies
//! $$\tfrac12|c - b| \le r\\,|b| + t_{\mathrm{abs}},$$
//! never on the size of $f$, whose scale the caller may not know (a function of order $10^{-30}$
//! near its root still has its root located to the last place). Every run is bounded by
//! [`Tolerance::max_iterations`] evaluations of $f$.
//!
//! The [`Root`] carries the final bracket: an event locator that needs the first point past a
//! sign change of $g$ from $g(a)$ takes [`Root::x`] when $g(x) = 0$ or $g(x)$ has the sign
//! opposite to $g(a)$, and [`Root::other`] otherwise.
//!
//! ```
//! use lure_numerics::roots::{brent_bracket, Tolerance};
//! let r = brent_bracket(&mut |x| x * x - 2.0, 1.0, 2.0, Tolerance::LAST_PLACE)?;
//! assert!(r.converged);
//! assert!((r.x - 2f64.sqrt()).abs() <= 4.0 * f64::EPSILON);
//! # Ok::<(), lure_numerics::roots::RootError>(())
//! ```

use thiserror::Error;

/// Why [`brent`] found no root.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum RootError {
    /// The end values have the same sign (neither is zero): no root is bracketed.
    #[error("f(a) = {fa} and f(b) = {fb} do not bracket a root (same sign)")]
    NotBracketed {
        /// $f(a)$.
        fa: f64,
        /// $f(b)$.
        fb: f64,
    },
    /// The function returned NaN (at an end or an iterate).
    #[error("f({x}) is NaN")]
    NotANumber {
        /// Where.
        x: f64,
    },
}

/// When [`brent`] stops: at a half-width $\tfrac12|c - b| \le r|b| + t_{\mathrm{abs}}$, or
/// after [`max_iterations`](Tolerance::max_iterations) evaluations of $f$.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// The relative part $r$ (at least $2\varepsilon$ to be attainable).
    pub relative: f64,
    /// The absolute part $t_{\mathrm{abs}}$, which decides for a root at or near $0$.
    pub absolute: f64,
    /// Evaluations of $f$ inside the iteration at most.
    pub max_iterations: usize,
}

impl Tolerance {
    /// To the last place: $r = 2\varepsilon$, $t_{\mathrm{abs}}$ the smallest normal double,
    /// at most 300 evaluations (the bracket at least halves every three steps, so this covers a
    /// width of $2^{100}$ times the tolerance even in the slowest case).
    pub const LAST_PLACE: Tolerance =
        Tolerance { relative: 2.0 * f64::EPSILON, absolute: f64::MIN_POSITIVE, max_iterations: 300 };

    /// A tolerance with the given parts.
    pub const fn new(relative: f64, absolute: f64, max_iterations: usize) -> Self {
        Tolerance { relative, absolute, max_iterations }
    }

    /// The half-width accepted at the iterate $b$.
    #[inline]
    fn at(&self, b: f64) -> f64 {
        self.relative * b.abs() + self.absolute
    }
}

/// The result of [`brent`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Root {
    /// The estimate of the root: the end of the final bracket with the smaller $|f|$ (an exact
    /// zero when one was hit).
    pub x: f64,
    /// $f$ at [`x`](Root::x).
    pub fx: f64,
    /// The other end of the final bracket ($f$ of the opposite sign there; equal to `x` when
    /// $f(x) = 0$).
    pub other: f64,
    /// Whether the width test was met; `false` when the iteration bound was reached first
    /// (`x` is then still the best iterate and the bracket still holds a root).
    pub converged: bool,
}

/// A root of $f$ on the bracket $[a, b]$ (either order) with the end values $f(a) = f_a$,
/// $f(b) = f_b$ known, of opposite signs or one of them zero, by Brent's method (see the
/// [module notes](self)).
///
/// # Errors
/// [`RootError::NotBracketed`] when $f_a$, $f_b$ are non-zero of the same sign,
/// [`RootError::NotANumber`] when an end value or an iterate's value is NaN (infinite values are
/// accepted and only move the bracket).
pub fn brent(
    f: &mut dyn FnMut(f64) -> f64,
    a: f64,
    b: f64,
    fa: f64,
    fb: f64,
    tol: Tolerance,
) -> Result<Root, RootError> {
    if fa.is_nan() {
        return Err(RootError::NotANumber { x: a });
    }
    if fb.is_nan() {
        return Err(RootError::NotANumber { x: b });
    }
    if fa == 0.0 {
        return Ok(Root { x: a, fx: fa, other: a, converged: true });
    }
    if fb == 0.0 {
        return Ok(Root { x: b, fx: fb, other: b, converged: true });
    }
    if (fa < 0.0) == (fb < 0.0) {
        return Err(RootError::NotBracketed { fa, fb });
    }
    let (mut a, mut fa, mut b, mut fb) = (a, fa, b, fb);
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..tol.max_iterations {
        if (fb < 0.0) == (fc < 0.0) {
            (c, fc) = (a, fa);
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            (a, fa) = (b, fb);
            (b, fb) = (c, fc);
            (c, fc) = (a, fa);
        }
        let t = tol.at(b);
        let m = 0.5 * (c - b);
        if m.abs() <= t || fb == 0.0 {
            return Ok(Root { x: b, fx: fb, other: if fb == 0.0 { b } else { c }, converged: true });
        }
        if e.abs() >= t && fa.abs() > fb.abs() {
            // Inverse quadratic interpolation, or the secant when only two points are distinct.
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                let qa = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * m * qa * (qa - r) - (b - a) * (r - 1.0));
                q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (t * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        (a, fa) = (b, fb);
        b += if d.abs() > t { d } else { t.copysign(m) };
        fb = f(b);
        if fb.is_nan() {
            return Err(RootError::NotANumber { x: b });
        }
    }
    // The bound reached: the bracket is [b, c] unless the last step crossed the root.
    if (fb < 0.0) == (fc < 0.0) {
        c = a;
    }
    Ok(Root { x: b, fx: fb, other: if fb == 0.0 { b } else { c }, converged: fb == 0.0 })
}

/// [`brent`] on $[a, b]$, evaluating $f$ at the ends first.
///
/// # Errors
/// As [`brent`].
pub fn brent_bracket(f: &mut dyn FnMut(f64) -> f64, a: f64, b: f64, tol: Tolerance) -> Result<Root, RootError> {
    let (fa, fb) = (f(a), f(b));
    brent(f, a, b, fa, fb, tol)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn roots_to_the_last_place_at_any_scale() {
        for scale in [1e-300, 1e-12, 1.0, 1e15, 1e300] {
            // f = x/scale - sqrt 2 has its root at sqrt(2) scale (closed form); |f| is O(1).
            let r = brent_bracket(&mut |x| x / scale - 2f64.sqrt(), 0.5 * scale, 3.0 * scale, Tolerance::LAST_PLACE)
                .unwrap();
            assert!(r.converged);
            assert_abs_diff_eq!(r.x / scale, 2f64.sqrt(), epsilon = 8.0 * f64::EPSILON);
            // A flat function near its root: the width, not |f|, decides.
            let r = brent_bracket(&mut |x| 1e-30 * (x / scale - 1.5), 0.0, 2.0 * scale, Tolerance::LAST_PLACE).unwrap();
            assert_abs_diff_eq!(r.x / scale, 1.5, epsilon = 8.0 * f64::EPSILON);
        }
    }

    #[test]
    fn the_final_bracket_holds_the_root() {
        // Decreasing function, bracket given in reverse order: the root of cos on [0, 3] is pi/2.
        let mut f = |x: f64| x.cos();
        let r = brent_bracket(&mut f, 3.0, 0.0, Tolerance::LAST_PLACE).unwrap();
        assert_abs_diff_eq!(r.x, std::f64::consts::FRAC_PI_2, epsilon = 4.0 * f64::EPSILON);
        let (lo, hi) = (r.x.min(r.other), r.x.max(r.other));
        assert!(lo <= std::f64::consts::FRAC_PI_2 && std::f64::consts::FRAC_PI_2 <= hi, "{r:?}");
        assert!(r.fx == 0.0 || (r.fx < 0.0) != (f(r.other) < 0.0), "{r:?}");
    }

    #[test]
    fn a_loose_tolerance_stops_early_and_the_bound_is_kept() {
        let mut calls = 0;
        let mut f = |x: f64| {
            calls += 1;
            x.powi(3) - 0.001
        };
        let r = brent_bracket(&mut f, 0.0, 1.0, Tolerance::new(0.0, 1e-3, 300)).unwrap();
        // The root is 0.1 (cube root of 1e-3); the bracket half-width is at most 1e-3.
        assert!(r.converged);
        assert_abs_diff_eq!(r.x, 0.1, epsilon = 2e-3);
        // Two iterations allowed: the bound, not the width, stops the run.
        calls = 0;
        let mut g = |x: f64| {
            calls += 1;
            x.powi(3) - 0.001
        };
        let r = brent_bracket(&mut g, 0.0, 1.0, Tolerance::new(2.0 * f64::EPSILON, 0.0, 2)).unwrap();
        assert!(!r.converged);
        assert_eq!(calls, 4);
        let (lo, hi) = (r.x.min(r.other), r.x.max(r.other));
        assert!(lo <= 0.1 && 0.1 <= hi, "{r:?}");
    }

    #[test]
    fn bad_brackets_and_nan_are_errors() {
        let t = Tolerance::LAST_PLACE;
        assert!(matches!(brent_bracket(&mut |x| x * x + 1.0, -1.0, 1.0, t), Err(RootError::NotBracketed { .. })));
        assert!(
            matches!(brent_bracket(&mut |_| f64::NAN, -1.0, 1.0, t), Err(RootError::NotANumber { x }) if x == -1.0)
        );
        // NaN inside the bracket only.
        let r = brent_bracket(&mut |x: f64| if x.abs() < 0.5 { f64::NAN } else { x }, -1.0, 1.0, t);
        assert!(matches!(r, Err(RootError::NotANumber { .. })), "{r:?}");
        // A zero at an end, and a root at 0 found to the absolute floor.
        assert_eq!(brent(&mut |x| x, 0.0, 1.0, 0.0, 1.0, t).unwrap().x, 0.0);
        assert!(brent_bracket(&mut |x| x, -1.0, 1.0, t).unwrap().x.abs() < 1e-300);
        // An infinite end value only moves the bracket: 1/(1 - x) - 2 is +inf at x = 1 and has
        // its root at 1/2.
        let r = brent_bracket(&mut |x: f64| 1.0 / (1.0 - x) - 2.0, 0.0, 1.0, t).unwrap();
        assert!(r.converged);
        assert_abs_diff_eq!(r.x, 0.5, epsilon = 4.0 * f64::EPSILON);
    }
}
