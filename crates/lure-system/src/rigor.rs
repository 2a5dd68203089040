//! Interval evaluation of expression trees for the proofs of this crate, and the exact
//! symbolic derivative.
//!
//! [`Interval`]'s operations widen each floating-point result by one ulp outwards, which
//! encloses the correctly rounded IEEE result of `+ - * /` and `sqrt`. One case is not outward
//! there: a lower bound that *overflows* to $+\infty$ (or an upper bound to $-\infty$) is left
//! infinite by `next_down`/`next_up`, which excludes the true, finite value. [`ieval`] repairs
//! every node: such a bound becomes the largest finite double on the inner side
//! ($\pm$`f64::MAX`), so the enclosure stays an enclosure. NaN bounds (an operation outside its
//! domain, $\infty - \infty$) mean "no information" and are never read as an exclusion.
//!
//! The constants of an expression are the doubles they were parsed to; `8/3` stays a quotient
//! and is enclosed, not rounded.

use lure_expr::{Expr, Interval};

/// An overflowed bound becomes the largest finite double on the inner side.
pub(crate) fn fix(v: Interval) -> Interval {
    let lo = if v.lo == f64::INFINITY { f64::MAX } else { v.lo };
    let hi = if v.hi == f64::NEG_INFINITY { -f64::MAX } else { v.hi };
    Interval { lo, hi }
}

/// An enclosure of the range of `e` over the box `x` (the natural interval extension, every
/// node repaired by [`fix`]).
pub(crate) fn ieval(e: &Expr, x: &[Interval]) -> Interval {
    let v = match e {
        Expr::Num(v) => Interval::point(*v),
        Expr::Var(i) => x.get(*i).copied().unwrap_or(Interval::point(0.0)),
        Expr::Neg(a) => -ieval(a, x),
        Expr::Add(a, c) => ieval(a, x) + ieval(c, x),
        Expr::Sub(a, c) => ieval(a, x) - ieval(c, x),
        Expr::Mul(a, c) => {
            if a == c {
                ieval(a, x).sqr()
            } else {
                ieval(a, x) * ieval(c, x)
            }
        }
        Expr::Div(a, c) => ieval(a, x) / ieval(c, x),
        Expr::Pow(a, c) => match **c {
            Expr::Num(n) if n == n.trunc() && n.abs() < 64.0 => ieval(a, x).powi(n as i32),
            _ => Interval::entire(),
        },
        Expr::Call(f, a) => ieval(a, x).apply(*f),
    };
    fix(v)
}

/// Whether an enclosure certainly excludes zero (false for NaN bounds).
pub(crate) fn excludes_zero(v: Interval) -> bool {
    v.lo > 0.0 || v.hi < 0.0
}

fn b(e: Expr) -> Box<Expr> {
    Box::new(e)
}

/// Below this magnitude a product's rounding error may underflow; exactness is not claimed.
const TINY: f64 = 1e-290;

fn exact_sum(x: f64, y: f64) -> Option<f64> {
    // Knuth's TwoSum: s + err = x + y exactly.
    let s = x + y;
    let bb = s - x;
    let err = (x - (s - bb)) + (y - bb);
    (s.is_finite() && err == 0.0).then_some(s)
}

fn exact_product(x: f64, y: f64) -> Option<f64> {
    let p = x * y;
    if x == 0.0 || y == 0.0 {
        return Some(0.0);
    }
    (p.is_finite() && p.abs() > TINY && x.mul_add(y, -p) == 0.0).then_some(p)
}

fn exact_quotient(x: f64, y: f64) -> Option<f64> {
    if y == 0.0 {
        return None;
    }
    if x == 0.0 {
        return Some(0.0);
    }
    let q = x / y;
    (q.is_finite() && q.abs() > TINY && q.mul_add(y, -x) == 0.0).then_some(q)
}

/// Removes additive zeros and multiplicative ones and folds a constant operation only when
/// its result is exact (TwoSum; a fused multiply–add residual for products and quotients), so
/// the folded tree denotes exactly the same real function.
#[allow(clippy::redundant_guards)] // guards on float values read more clearly than float patterns
pub(crate) fn tidy(e: Expr) -> Expr {
    use Expr::*;
    match e {
        Neg(a) => match tidy(*a) {
            Num(v) => Num(-v),
            Neg(x) => *x,
            x => Neg(b(x)),
        },
        Add(a, c) => match (tidy(*a), tidy(*c)) {
            (Num(x), Num(y)) if exact_sum(x, y).is_some() => Num(x + y),
            (Num(z), e) | (e, Num(z)) if z == 0.0 => e,
            (x, y) => Add(b(x), b(y)),
        },
        Sub(a, c) => match (tidy(*a), tidy(*c)) {
            (Num(x), Num(y)) if exact_sum(x, -y).is_some() => Num(x - y),
            (e, Num(z)) if z == 0.0 => e,
            (Num(z), e) if z == 0.0 => tidy(Neg(b(e))),
            (x, y) => Sub(b(x), b(y)),
        },
        Mul(a, c) => match (tidy(*a), tidy(*c)) {
            (Num(x), Num(y)) if exact_product(x, y).is_some() => Num(x * y),
            (Num(z), _) | (_, Num(z)) if z == 0.0 => Num(0.0),
            (Num(o), e) | (e, Num(o)) if o == 1.0 => e,
            (Num(o), e) | (e, Num(o)) if o == -1.0 => tidy(Neg(b(e))),
            (x, y) => Mul(b(x), b(y)),
        },
        Div(a, c) => match (tidy(*a), tidy(*c)) {
            (Num(x), Num(y)) if exact_quotient(x, y).is_some() => Num(x / y),
            (Num(z), _) if z == 0.0 => Num(0.0),
            (e, Num(o)) if o == 1.0 => e,
            (x, y) => Div(b(x), b(y)),
        },
        Pow(a, c) => match (tidy(*a), tidy(*c)) {
            (_, Num(z)) if z == 0.0 => Num(1.0),
            (e, Num(o)) if o == 1.0 => e,
            (x, y) => Pow(b(x), b(y)),
        },
        Call(f, a) => Call(f, b(tidy(*a))),
        e => e,
    }
}

/// $\partial e / \partial x_i$ by the rules of [`Expr::derivative`] without inexact folding.
pub(crate) fn exact_derivative(e: &Expr, i: usize) -> Expr {
    e.derivative_with(i, &tidy)
}

/// Replaces `Var(k)` for `k >= first` by the value `values[k - first]`.
pub(crate) fn substitute(e: Expr, first: usize, values: &[f64]) -> Expr {
    use Expr::*;
    let s = |a: Box<Expr>| b(substitute(*a, first, values));
    match e {
        Var(k) if k >= first => Num(values.get(k - first).copied().unwrap_or(0.0)),
        Neg(a) => Neg(s(a)),
        Add(a, c) => Add(s(a), s(c)),
        Sub(a, c) => Sub(s(a), s(c)),
        Mul(a, c) => Mul(s(a), s(c)),
        Div(a, c) => Div(s(a), s(c)),
        Pow(a, c) => Pow(s(a), s(c)),
        Call(f, a) => Call(f, s(a)),
        e => e,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lure_expr::Function;

    #[test]
    fn overflowed_lower_bounds_stay_finite() {
        // 1e200 * 1e200 overflows; the lower bound of the product must not be +inf.
        let f = Function::parse("x1*x1*1 - 1", &["x1"]).unwrap();
        let v = ieval(f.expr(), &[Interval::new(1e200, 1e200)]);
        assert!(v.lo <= f64::MAX && v.lo.is_finite(), "{v:?}");
        let raw = f.expr().eval_interval(&[Interval::new(1e200, 1e200)]);
        // The unrepaired evaluation claims a lower bound of +inf: not an enclosure.
        assert_eq!(raw.lo, f64::INFINITY);
    }

    #[test]
    fn exact_fold_keeps_inexact_constants() {
        let f = Function::parse("(8/3)*x1 + (1 - 1/2)*x1^3", &["x1"]).unwrap();
        let d = exact_derivative(f.expr(), 0);
        // d/dx1 at 0 is 8/3, enclosed, not rounded to one double.
        let v = ieval(&d, &[Interval::point(0.0)]);
        assert!(v.lo < 8.0 / 3.0 && 8.0 / 3.0 < v.hi || v.lo <= 8.0 / 3.0 && 8.0 / 3.0 <= v.hi);
        assert!(v.width() > 0.0 && v.width() < 1e-14);
        // 3 - 1 folds exactly, so the power stays an integer power with a tight enclosure.
        let w = ieval(&d, &[Interval::new(1.0, 1.0)]);
        assert!(w.contains(8.0 / 3.0 + 1.5) && w.width() < 1e-13, "{w:?}");
    }
}
