//! Rigorous arithmetic for the certificates of this crate.
//!
//! * **Tight interval operations.** [`Interval`]'s own operations widen every result by one ulp
//!   on each side. Here an operation whose floating-point result is *exact* is not widened: the
//!   exactness is detected by error-free transformations (Knuth's TwoSum for sums, Dekker's
//!   TwoProduct $ab - \mathrm{fl}(ab)$ for products and quotients; Ogita, Rump & Oishi,
//!   *Accurate sum and dot product*, SIAM J. Sci. Comput. 26, 2005), valid away from
//!   underflow and overflow, which are detected and widened (an overflowed bound becomes the
//!   largest finite number on the inner side, never an infinity that excludes the true value).
//!   So an expression whose value is exactly zero, such as $2x_1x_2 - 2x_1x_2$ at a point, has
//!   the enclosure $[0, 0]$, and the sign test "$\ge 0$" can succeed on it.
//! * **Exact symbolic derivatives.** [`deriv`] differentiates an [`Expr`] with the rules of
//!   `lure-expr` but folds constants only when the folded value is exact, so the derivative
//!   tree denotes exactly the derivative of the function the input tree denotes.
//! * **Polynomials with interval coefficients.** [`Poly::from_expr`] expands a polynomial
//!   expression in $x_1, x_2$ exactly (every coefficient an enclosure). Cancellation then happens
//!   in the coefficients, where it is exact, rather than between the large terms of a point
//!   evaluation.
//! * **Accurate dot products.** [`dot_enclosure`] encloses $\sum_k a_kb_k$ with an error of the
//!   order of $u^2\sum_k|a_kb_k|$ plus one rounding of the result (TwoProduct and a cascade of
//!   TwoSum, algorithm Dot2 of Ogita, Rump & Oishi, with a rigorous bound on the compensation's
//!   own rounding).
//!
//! Dekker, *A floating-point technique for extending the available precision*, Numer. Math.
//! 18, 1971, for TwoProduct and the splitting.
//!
//! The constants in an expression are taken as the floating-point numbers they were parsed to.

use lure_expr::{Expr, Func, Interval};
use num_rational::BigRational;
use num_traits::{Signed, ToPrimitive, Zero};
use std::collections::BTreeMap;

/// Below this magnitude the error term of a product or quotient may underflow: exactness is
/// not claimed there ($2^{-969} = 2^{-1022 + 53}$).
fn tiny() -> f64 {
    2f64.powi(-969)
}

/// Above this magnitude quotient remainders may overflow: exactness is not claimed there.
fn huge() -> f64 {
    2f64.powi(969)
}

fn down(x: f64) -> f64 {
    if x.is_finite() {
        x.next_down()
    } else if x == f64::INFINITY {
        // A lower bound that overflowed: the true value is finite.
        f64::MAX
    } else {
        x
    }
}

fn up(x: f64) -> f64 {
    if x.is_finite() {
        x.next_up()
    } else if x == f64::NEG_INFINITY {
        -f64::MAX
    } else {
        x
    }
}

/// $s + e = a + b$ exactly (Knuth's TwoSum; $s$ finite).
pub fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    let e = (a - (s - bb)) + (b - bb);
    (s, e)
}

/// Veltkamp's splitting $a = a_h + a_l$ into halves of 26 bits ($|a| < 2^{995}$).
fn split(a: f64) -> (f64, f64) {
    let c = 134_217_729.0 * a; // 2^27 + 1
    let h = c - (c - a);
    (h, a - h)
}

/// $p + e = ab$ exactly, with $p = \mathrm{fl}(ab)$ (Dekker's TwoProduct, without a fused
/// multiply-add: valid when $|a|, |b| < 2^{995}$ and $|p| \ge 2^{-969}$, which the callers
/// check).
pub fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    let (ah, al) = split(a);
    let (bh, bl) = split(b);
    let e = ((ah * bh - p) + ah * bl + al * bh) + al * bl;
    (p, e)
}

/// Whether [`two_prod`] is exact for these operands and product.
fn splittable(a: f64, b: f64, p: f64) -> bool {
    let big = 2f64.powi(995);
    a.abs() < big && b.abs() < big && p.is_finite() && p.abs() >= tiny() && p.abs() <= huge()
}

/// An enclosure $[lo, hi]$ of the exact $a + b$.
fn sum_enc(a: f64, b: f64) -> (f64, f64) {
    if a.is_nan() || b.is_nan() {
        return (f64::NAN, f64::NAN);
    }
    if !(a.is_finite() && b.is_finite()) {
        let s = a + b;
        return if s.is_nan() { (f64::NEG_INFINITY, f64::INFINITY) } else { (s, s) };
    }
    let s = a + b;
    if !s.is_finite() {
        return if s > 0.0 { (f64::MAX, f64::INFINITY) } else { (f64::NEG_INFINITY, -f64::MAX) };
    }
    let (_, e) = two_sum(a, b);
    if e == 0.0 {
        (s, s)
    } else {
        (down(s), up(s))
    }
}

/// An enclosure of the exact $ab$ ($0\cdot\infty = 0$, as for interval products).
fn prod_enc(a: f64, b: f64) -> (f64, f64) {
    if a.is_nan() || b.is_nan() {
        return (f64::NAN, f64::NAN);
    }
    if a == 0.0 || b == 0.0 {
        return (0.0, 0.0);
    }
    let p = a * b;
    if !(a.is_finite() && b.is_finite()) {
        return (p, p);
    }
    if !p.is_finite() {
        return if p > 0.0 { (f64::MAX, f64::INFINITY) } else { (f64::NEG_INFINITY, -f64::MAX) };
    }
    if splittable(a, b, p) && two_prod(a, b).1 == 0.0 {
        (p, p)
    } else {
        (down(p), up(p))
    }
}

/// An enclosure of the exact $a/b$, $b \ne 0$.
fn quot_enc(a: f64, b: f64) -> (f64, f64) {
    if a.is_nan() || b.is_nan() {
        return (f64::NAN, f64::NAN);
    }
    if a == 0.0 {
        return (0.0, 0.0);
    }
    let q = a / b;
    if !(a.is_finite() && b.is_finite()) {
        return (q, q);
    }
    if !q.is_finite() {
        return if q > 0.0 { (f64::MAX, f64::INFINITY) } else { (f64::NEG_INFINITY, -f64::MAX) };
    }
    let fine = |v: f64| v.abs() >= tiny() && v.abs() <= huge();
    // a - qb = (a - p) - e with p + e = qb; a - p is exact (Sterbenz), so q is exact iff
    // a - p == e.
    if fine(a) && fine(b) && fine(q) && splittable(q, b, q * b) && {
        let (p, e) = two_prod(q, b);
        a - p == e
    } {
        (q, q)
    } else {
        (down(q), up(q))
    }
}

fn nan() -> Interval {
    Interval { lo: f64::NAN, hi: f64::NAN }
}

/// $[x, x]$.
pub fn pt(x: f64) -> Interval {
    Interval::point(x)
}

/// $x + y$, not widened when exact.
pub fn add(x: Interval, y: Interval) -> Interval {
    if x.is_nan() || y.is_nan() {
        return nan();
    }
    Interval { lo: sum_enc(x.lo, y.lo).0, hi: sum_enc(x.hi, y.hi).1 }
}

/// $-x$ (exact).
pub fn neg(x: Interval) -> Interval {
    Interval { lo: -x.hi, hi: -x.lo }
}

/// $x - y$, not widened when exact.
pub fn sub(x: Interval, y: Interval) -> Interval {
    add(x, neg(y))
}

fn is_zero(x: Interval) -> bool {
    x.lo == 0.0 && x.hi == 0.0
}

/// $xy$, not widened when exact ($0\cdot[\text{anything finite or not}] = 0$).
pub fn mul(x: Interval, y: Interval) -> Interval {
    if x.is_nan() || y.is_nan() {
        return nan();
    }
    if is_zero(x) || is_zero(y) {
        return pt(0.0);
    }
    let c = [prod_enc(x.lo, y.lo), prod_enc(x.lo, y.hi), prod_enc(x.hi, y.lo), prod_enc(x.hi, y.hi)];
    Interval {
        lo: c.iter().map(|v| v.0).fold(f64::INFINITY, f64::min),
        hi: c.iter().map(|v| v.1).fold(f64::NEG_INFINITY, f64::max),
    }
}

/// $\\{v^2 : v \in x\\}$.
pub fn sqr(x: Interval) -> Interval {
    if x.is_nan() {
        return nan();
    }
    let (a, b) = (prod_enc(x.lo, x.lo), prod_enc(x.hi, x.hi));
    if x.lo <= 0.0 && x.hi >= 0.0 {
        Interval { lo: 0.0, hi: a.1.max(b.1) }
    } else {
        Interval { lo: a.0.min(b.0).max(0.0), hi: a.1.max(b.1) }
    }
}

/// $x / y$ (the whole line when $0 \in y$).
pub fn div(x: Interval, y: Interval) -> Interval {
    if x.is_nan() || y.is_nan() {
        return nan();
    }
    if y.lo <= 0.0 && y.hi >= 0.0 {
        return Interval::entire();
    }
    if is_zero(x) {
        return pt(0.0);
    }
    let c = [quot_enc(x.lo, y.lo), quot_enc(x.lo, y.hi), quot_enc(x.hi, y.lo), quot_enc(x.hi, y.hi)];
    Interval {
        lo: c.iter().map(|v| v.0).fold(f64::INFINITY, f64::min),
        hi: c.iter().map(|v| v.1).fold(f64::NEG_INFINITY, f64::max),
    }
}

/// $x^n$ by repeated multiplication (even powers through [`sqr`]).
pub fn powi(x: Interval, n: i32) -> Interval {
    if n == 0 {
        return pt(1.0);
    }
    if n < 0 {
        return div(pt(1.0), powi(x, -n));
    }
    let m = sqr(x);
    let mut r = if n % 2 == 1 { x } else { pt(1.0) };
    for _ in 0..n / 2 {
        r = mul(r, m);
    }
    r
}

/// A built-in function, with the exact values at the points where they are exact
/// ($\sin 0 = \tan 0 = 0$, $\cos 0 = e^0 = 1$, $\ln 1 = 0$, square roots of exact squares);
/// NaN bounds (no enclosure) when the interval leaves the domain of `sqrt` or `ln`.
pub fn apply(x: Interval, f: Func) -> Interval {
    if x.is_nan() {
        return nan();
    }
    if x.lo == x.hi {
        let v = x.lo;
        match f {
            Func::Sin | Func::Tan if v == 0.0 => return pt(0.0),
            Func::Cos | Func::Exp if v == 0.0 => return pt(1.0),
            Func::Ln if v == 1.0 => return pt(0.0),
            Func::Sqrt if v >= 0.0 && v.is_finite() => {
                let s = v.sqrt();
                if v == 0.0 || (splittable(s, s, v) && two_prod(s, s) == (v, 0.0)) {
                    return pt(s);
                }
            }
            _ => {}
        }
    }
    // Outside the domain the function is undefined: no enclosure (where `Interval::apply`
    // would clip to the domain, which would let a proof ignore undefined points).
    if (f == Func::Sqrt && x.lo < 0.0) || (f == Func::Ln && x.lo <= 0.0) {
        return nan();
    }
    // abs, sgn, sat and its slope are exact in `Interval::apply`; the others are widened there.
    x.apply(f)
}

/// The enclosure of an expression over a box, with the operations above. A power whose
/// exponent evaluates to an exact integer of magnitude at most 64 is an integer power; other
/// powers of positive bases go through $e^{c\ln a}$.
pub fn ieval(e: &Expr, x: &[Interval]) -> Interval {
    match e {
        Expr::Num(v) => pt(*v),
        Expr::Var(i) => x.get(*i).copied().unwrap_or(pt(0.0)),
        Expr::Neg(a) => neg(ieval(a, x)),
        Expr::Add(a, c) => add(ieval(a, x), ieval(c, x)),
        Expr::Sub(a, c) => sub(ieval(a, x), ieval(c, x)),
        Expr::Mul(a, c) => {
            if a == c {
                sqr(ieval(a, x))
            } else {
                mul(ieval(a, x), ieval(c, x))
            }
        }
        Expr::Div(a, c) => div(ieval(a, x), ieval(c, x)),
        Expr::Pow(a, c) => {
            let ex = ieval(c, x);
            let base = ieval(a, x);
            if ex.lo == ex.hi && ex.lo == ex.lo.trunc() && ex.lo.abs() <= 64.0 {
                powi(base, ex.lo as i32)
            } else if base.lo > 0.0 && !ex.is_nan() {
                apply(mul(ex, apply(base, Func::Ln)), Func::Exp)
            } else {
                Interval::entire()
            }
        }
        Expr::Call(f, a) => apply(ieval(a, x), *f),
    }
}

/// Whether the enclosure is certainly $< 0$ (false for NaN bounds).
pub fn certainly_negative(v: Interval) -> bool {
    v.hi < 0.0
}

/// Whether the enclosure is certainly $\ge 0$ (false for NaN bounds).
pub fn certainly_nonnegative(v: Interval) -> bool {
    v.lo >= 0.0
}

fn b(e: Expr) -> Box<Expr> {
    Box::new(e)
}

/// An exact fold of a constant operation: the value when it is exactly representable.
fn exact(v: Interval) -> Option<f64> {
    (v.lo == v.hi && v.lo.is_finite()).then_some(v.lo)
}

/// Removes additive zeros and multiplicative ones and folds constants whose result is exact:
/// every rewrite keeps the real function the tree denotes (where it is defined).
#[allow(clippy::redundant_guards)] // guards on float values read more clearly than float patterns
pub fn tidy(e: Expr) -> Expr {
    use Expr::*;
    match e {
        Neg(a) => match tidy(*a) {
            Num(v) => Num(-v),
            Neg(x) => *x,
            x => Neg(b(x)),
        },
        Add(a, c) => match (tidy(*a), tidy(*c)) {
            (Num(x), Num(y)) if exact(add(pt(x), pt(y))).is_some() => Num(x + y),
            (Num(z), e) | (e, Num(z)) if z == 0.0 => e,
            (x, y) => Add(b(x), b(y)),
        },
        Sub(a, c) => match (tidy(*a), tidy(*c)) {
            (Num(x), Num(y)) if exact(sub(pt(x), pt(y))).is_some() => Num(x - y),
            (e, Num(z)) if z == 0.0 => e,
            (Num(z), e) if z == 0.0 => tidy(Neg(b(e))),
            (x, y) => Sub(b(x), b(y)),
        },
        Mul(a, c) => match (tidy(*a), tidy(*c)) {
            (Num(x), Num(y)) if exact(mul(pt(x), pt(y))).is_some() => Num(x * y),
            (Num(z), _) | (_, Num(z)) if z == 0.0 => Num(0.0),
            (Num(o), e) | (e, Num(o)) if o == 1.0 => e,
            (Num(o), e) | (e, Num(o)) if o == -1.0 => tidy(Neg(b(e))),
            (x, y) => Mul(b(x), b(y)),
        },
        Div(a, c) => match (tidy(*a), tidy(*c)) {
            (Num(x), Num(y)) if y != 0.0 && exact(div(pt(x), pt(y))).is_some() => Num(x / y),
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

/// $\partial e/\partial x_i$ by the rules of [`Expr::derivative`], tidied by [`tidy`] (so
/// without inexact constant folding).
pub fn deriv(e: &Expr, i: usize) -> Expr {
    e.derivative_with(i, &tidy)
}

/// Whether the tree is $C^\infty$ wherever it is defined: no `abs`, `sgn`, `sat` and no power
/// with a non-integer or variable exponent (`sqrt`, `ln` and quotients are smooth on their
/// domains; their singularities show up as unbounded enclosures).
pub fn smooth(e: &Expr) -> bool {
    match e {
        Expr::Num(_) | Expr::Var(_) => true,
        Expr::Call(f, a) => !matches!(f, Func::Abs | Func::Sgn | Func::Sat | Func::SatSlope) && smooth(a),
        Expr::Neg(a) => smooth(a),
        Expr::Pow(a, c) => {
            let ex = ieval(c, &[]);
            !c.uses(0) && !c.uses(1) && !c.uses(2) && ex.lo == ex.hi && ex.lo == ex.lo.trunc() && smooth(a)
        }
        Expr::Add(a, c) | Expr::Sub(a, c) | Expr::Mul(a, c) | Expr::Div(a, c) => smooth(a) && smooth(c),
    }
}

/// $\dot V = \partial_1V\\,f_1 + \partial_2V\\,f_2$ as an exact tree (see [`deriv`]).
pub fn vdot_exact(v: &Expr, f: [&Expr; 2]) -> Expr {
    tidy(Expr::Add(b(Expr::Mul(b(deriv(v, 0)), b(f[0].clone()))), b(Expr::Mul(b(deriv(v, 1)), b(f[1].clone())))))
}

/// A coefficient during a polynomial expansion: an exact rational (every float is one, and
/// sums, products and quotients of rationals are exact), or an enclosure once a transcendental
/// constant such as $\sin 1$ enters.
#[derive(Debug, Clone, PartialEq)]
enum Coef {
    Exact(BigRational),
    Approx(Interval),
}

/// The tightest floating-point enclosure of a rational.
fn rational_enclosure(r: &BigRational) -> Interval {
    let f = r.to_f64().unwrap_or(f64::NAN);
    if !f.is_finite() {
        return if r.is_positive() {
            Interval { lo: f64::MAX, hi: f64::INFINITY }
        } else {
            Interval { lo: f64::NEG_INFINITY, hi: -f64::MAX }
        };
    }
    let exact = |x: f64| BigRational::from_float(x);
    let (mut lo, mut hi) = (f, f);
    // `to_f64` is within an ulp or so; step outwards until the bounds hold (bounded).
    for _ in 0..8 {
        match exact(lo) {
            Some(v) if v <= *r => break,
            _ => lo = down(lo),
        }
    }
    for _ in 0..8 {
        match exact(hi) {
            Some(v) if v >= *r => break,
            _ => hi = up(hi),
        }
    }
    let ok = exact(lo).is_some_and(|v| v <= *r) && exact(hi).is_some_and(|v| v >= *r);
    if ok {
        Interval { lo, hi }
    } else {
        Interval::entire()
    }
}

impl Coef {
    fn num(v: f64) -> Coef {
        match BigRational::from_float(v) {
            Some(r) => Coef::Exact(r),
            None => Coef::Approx(pt(v)),
        }
    }

    fn enclosure(&self) -> Interval {
        match self {
            Coef::Exact(r) => rational_enclosure(r),
            Coef::Approx(v) => *v,
        }
    }

    fn is_zero(&self) -> bool {
        match self {
            Coef::Exact(r) => r.is_zero(),
            Coef::Approx(v) => is_zero(*v),
        }
    }

    fn add(&self, o: &Coef) -> Coef {
        match (self, o) {
            (Coef::Exact(a), Coef::Exact(c)) => Coef::Exact(a + c),
            _ => Coef::Approx(add(self.enclosure(), o.enclosure())),
        }
    }

    fn neg(&self) -> Coef {
        match self {
            Coef::Exact(a) => Coef::Exact(-a),
            Coef::Approx(v) => Coef::Approx(neg(*v)),
        }
    }

    fn mul(&self, o: &Coef) -> Coef {
        match (self, o) {
            (Coef::Exact(a), Coef::Exact(c)) => Coef::Exact(a * c),
            _ => Coef::Approx(mul(self.enclosure(), o.enclosure())),
        }
    }

    fn recip(&self) -> Option<Coef> {
        match self {
            Coef::Exact(a) if !a.is_zero() => Some(Coef::Exact(a.recip())),
            Coef::Exact(_) => None,
            Coef::Approx(v) => {
                let r = div(pt(1.0), *v);
                (r.lo.is_finite() && r.hi.is_finite()).then_some(Coef::Approx(r))
            }
        }
    }
}

/// A polynomial in $x_1, x_2$ with interval coefficients: `terms[(i, j)]` encloses the
/// coefficient of $x_1^ix_2^j$.
#[derive(Debug, Clone, PartialEq)]
pub struct Poly {
    /// Coefficients by exponent pair; exactly-zero coefficients are dropped.
    pub terms: BTreeMap<(u32, u32), Interval>,
}

/// Largest total degree expanded.
const MAX_DEGREE: u32 = 48;
/// Largest number of terms kept.
const MAX_TERMS: usize = 1300;

/// The expansion with exact coefficients where possible.
#[derive(Debug, Clone)]
struct ExactPoly {
    terms: BTreeMap<(u32, u32), Coef>,
}

impl ExactPoly {
    fn constant(c: Coef) -> ExactPoly {
        let mut terms = BTreeMap::new();
        if !c.is_zero() {
            terms.insert((0, 0), c);
        }
        ExactPoly { terms }
    }

    fn var(i: usize) -> ExactPoly {
        let mut terms = BTreeMap::new();
        terms.insert(if i == 0 { (1, 0) } else { (0, 1) }, Coef::num(1.0));
        ExactPoly { terms }
    }

    fn as_constant(&self) -> Option<Coef> {
        match self.terms.len() {
            0 => Some(Coef::num(0.0)),
            1 => self.terms.get(&(0, 0)).cloned(),
            _ => None,
        }
    }

    fn add_scaled(mut self, o: &ExactPoly, negate: bool) -> ExactPoly {
        for (k, v) in &o.terms {
            let v = if negate { v.neg() } else { v.clone() };
            let s = match self.terms.get(k) {
                Some(w) => w.add(&v),
                None => v,
            };
            if s.is_zero() {
                self.terms.remove(k);
            } else {
                self.terms.insert(*k, s);
            }
        }
        self
    }

    fn mul(&self, o: &ExactPoly) -> Option<ExactPoly> {
        let mut terms: BTreeMap<(u32, u32), Coef> = BTreeMap::new();
        for (&(i1, j1), a) in &self.terms {
            for (&(i2, j2), c) in &o.terms {
                let k = (i1 + i2, j1 + j2);
                if k.0 + k.1 > MAX_DEGREE {
                    return None;
                }
                let p = a.mul(c);
                let s = match terms.get(&k) {
                    Some(w) => w.add(&p),
                    None => p,
                };
                terms.insert(k, s);
            }
        }
        terms.retain(|_, v| !v.is_zero());
        (terms.len() <= MAX_TERMS).then_some(ExactPoly { terms })
    }

    fn from_expr(e: &Expr) -> Option<ExactPoly> {
        Some(match e {
            Expr::Num(v) => ExactPoly::constant(Coef::num(*v)),
            Expr::Var(i) if *i < 2 => ExactPoly::var(*i),
            Expr::Var(_) => return None,
            Expr::Neg(a) => ExactPoly::constant(Coef::num(0.0)).add_scaled(&ExactPoly::from_expr(a)?, true),
            Expr::Add(a, c) => ExactPoly::from_expr(a)?.add_scaled(&ExactPoly::from_expr(c)?, false),
            Expr::Sub(a, c) => ExactPoly::from_expr(a)?.add_scaled(&ExactPoly::from_expr(c)?, true),
            Expr::Mul(a, c) => ExactPoly::from_expr(a)?.mul(&ExactPoly::from_expr(c)?)?,
            Expr::Div(a, c) => {
                let inv = ExactPoly::from_expr(c)?.as_constant()?.recip()?;
                ExactPoly::from_expr(a)?.mul(&ExactPoly::constant(inv))?
            }
            Expr::Pow(a, c) => {
                let ex = ExactPoly::from_expr(c)?.as_constant()?.enclosure();
                if !(ex.lo == ex.hi && ex.lo == ex.lo.trunc() && (0.0..=MAX_DEGREE as f64).contains(&ex.lo)) {
                    return None;
                }
                let base = ExactPoly::from_expr(a)?;
                let mut r = ExactPoly::constant(Coef::num(1.0));
                for _ in 0..ex.lo as u32 {
                    r = r.mul(&base)?;
                }
                r
            }
            Expr::Call(f, a) => {
                ExactPoly::constant(Coef::Approx(apply(ExactPoly::from_expr(a)?.as_constant()?.enclosure(), *f)))
            }
        })
    }
}

impl Poly {
    /// The expansion of `e`, if it is a polynomial in $x_1, x_2$ (variables 0 and 1; any other
    /// variable, or a function of a non-constant argument, or a division by a non-constant, is
    /// not) of total degree at most 48. The coefficients are computed exactly (as rationals)
    /// and then enclosed, so exact cancellations, such as $b\cdot(1/b) - b\cdot(1/b)$ for a
    /// constant $b$, give exactly zero.
    pub fn from_expr(e: &Expr) -> Option<Poly> {
        let p = ExactPoly::from_expr(e)?;
        Some(Poly { terms: p.terms.iter().map(|(k, c)| (*k, c.enclosure())).collect() })
    }

    /// The lowest total degree with a coefficient that is not exactly zero (`None` for the zero
    /// polynomial).
    pub fn lowest_degree(&self) -> Option<u32> {
        self.terms.keys().map(|(i, j)| i + j).min()
    }

    /// An enclosure of $\sum_k s^{k-m}H_k(u)$, where $H_k$ is the homogeneous part of degree
    /// $k$ and $m$ the lowest degree: for $s > 0$, $p(su) = s^m$ times this, so its sign is the
    /// sign of $p$ at $su$, without the cancellation of a point evaluation near the origin.
    pub fn scaled(&self, m: u32, s: Interval, u: [Interval; 2]) -> Interval {
        let mut acc = pt(0.0);
        for (&(i, j), c) in &self.terms {
            let t = mul(*c, mul(powi(u[0], i as i32), powi(u[1], j as i32)));
            acc = add(acc, mul(t, powi(s, (i + j - m) as i32)));
        }
        acc
    }

    /// An enclosure of the polynomial over a box.
    pub fn eval(&self, x: [Interval; 2]) -> Interval {
        self.terms
            .iter()
            .fold(pt(0.0), |acc, (&(i, j), c)| add(acc, mul(*c, mul(powi(x[0], i as i32), powi(x[1], j as i32)))))
    }
}

/// An enclosure of $\sum_k a_kb_k$ (Dot2 of Ogita, Rump & Oishi with a rigorous bound): each
/// product is split exactly into $p + e$ by [`two_prod`], the $p$ summed by a cascade
/// of TwoSum, whose errors and the $e$ are summed in floating point with a running bound on
/// their rounding. Products near underflow or overflow are enclosed by outward rounding instead.
pub fn dot_enclosure(terms: impl IntoIterator<Item = (f64, f64)>) -> Interval {
    let mut s = 0.0f64;
    // Compensation: sum of the exact errors, its rounding bounded by `err`, plus the
    // enclosure of products that could not be split exactly.
    let mut c = 0.0f64;
    let mut err = 0.0f64;
    let mut extra = pt(0.0);
    let add_c = |c: &mut f64, err: &mut f64, v: f64| {
        let (t, e) = two_sum(*c, v);
        *c = t;
        *err = up(*err + e.abs());
    };
    for (a, b2) in terms {
        if a == 0.0 || b2 == 0.0 {
            continue;
        }
        let p = a * b2;
        if !splittable(a, b2, p) {
            let (lo, hi) = prod_enc(a, b2);
            extra = add(extra, Interval { lo, hi });
            continue;
        }
        let (_, e) = two_prod(a, b2);
        let (t, q) = two_sum(s, p);
        if !t.is_finite() {
            extra = add(extra, pt(p));
            continue;
        }
        s = t;
        add_c(&mut c, &mut err, q);
        add_c(&mut c, &mut err, e);
    }
    if !(s.is_finite() && c.is_finite() && err.is_finite()) {
        return add(extra, Interval::entire());
    }
    // s + c exactly as an interval, then the compensation's rounding bound.
    let core = add(pt(s), pt(c));
    add(add(core, Interval { lo: -err, hi: err }), extra)
}

/// The midpoint of an enclosure as a double-double-accurate float (for refinement).
pub fn mid(v: Interval) -> f64 {
    if v.lo.is_finite() && v.hi.is_finite() {
        v.lo + 0.5 * (v.hi - v.lo)
    } else {
        f64::NAN
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lure_expr::Function;

    fn e(s: &str) -> Expr {
        Function::parse(s, &["x1", "x2", "t"]).unwrap().expr().clone()
    }

    #[test]
    fn exact_operations_are_not_widened() {
        assert_eq!(add(pt(1.0), pt(2.0)), pt(3.0));
        assert_eq!(mul(pt(3.0), pt(0.25)), pt(0.75));
        let t = add(pt(1.0), pt(1e-30));
        assert!(t.lo < 1.0 + 1e-30 && t.hi > 1.0 && t.lo <= 1.0);
        // 0.1 * 3 is not exact.
        let p = mul(pt(0.1), pt(3.0));
        assert!(p.lo < p.hi);
        // An underflowing product is widened, never claimed exact.
        let u = mul(pt(1e-200), pt(1e-200));
        assert!(u.lo < 0.0 && u.hi > 0.0);
        // An overflowing lower bound stays finite.
        let o = mul(pt(1e200), pt(1e200));
        assert!(o.lo == f64::MAX && o.hi == f64::INFINITY);
    }

    #[test]
    fn cancellation_to_an_exact_zero() {
        // Example 5's dV/dt at a tiny point, in the unsimplified form: the 2 x1 x2 terms cancel.
        let v = e("x1^2 + x2^2");
        let f = [e("x2 - x1*(x1^2 + x2^2)"), e("-x1 - x2*(x1^2 + x2^2)")];
        let vd = vdot_exact(&v, [&f[0], &f[1]]);
        let x = [pt(-5e-9), pt(-5e-9), pt(0.0)];
        let r = ieval(&vd, &x);
        // The exact value is -2 (2.5e-17 + 2.5e-17)^2 = -8 x^4 = -5e-33 (x = fl(5e-9)),
        // far below the rounding of the 1e-17 terms: the point enclosure cannot decide it...
        assert!(r.lo < 0.0);
        // ...but the expanded polynomial can: its x1 x2 coefficients cancel exactly.
        let p = Poly::from_expr(&vd).unwrap();
        assert_eq!(p.lowest_degree(), Some(4));
        assert!(p.terms.keys().all(|(i, j)| i + j == 4));
        let s = p.eval([pt(-5e-9), pt(-5e-9)]);
        let want = -8.0 * 5e-9f64.powi(4);
        assert!(s.lo <= want * (1.0 - 1e-15) && s.hi >= want * (1.0 + 1e-15), "{s:?}");
        assert!(s.hi < 0.0 && s.lo > want * (1.0 + 1e-14) && s.hi < want * (1.0 - 1e-14), "{s:?}");
    }

    #[test]
    fn dot_enclosure_is_tight_and_sound() {
        // 2.5e19 - 2.5e19 + 1: the naive sum of the rounded products loses the 1.
        let r = dot_enclosure([(1e10, 2.5e9), (-1.0, 2.5e19), (1.0, 1.0)]);
        assert!(r.lo <= 1.0 && r.hi >= 1.0 && r.hi - r.lo < 1e-10, "{r:?}");
        // Products that are not exact: fl(0.1)^2 - fl(0.01) = 9.020562075079397e-19 (the exact
        // value for the floating-point data, mpmath at 50 digits).
        let r = dot_enclosure([(0.1, 0.1), (-0.01, 1.0)]);
        let want = 9.020562075079397e-19;
        assert!(r.lo <= want * (1.0 + 1e-12) && r.hi >= want * (1.0 - 1e-12), "{r:?}");
    }

    #[test]
    fn derivatives_fold_only_exact_constants() {
        let d = deriv(&e("0.1*x1^3"), 0);
        // 0.1 * 3 is kept unfolded: the tree still denotes exactly 3 * 0.1 * x1^2.
        let x = [pt(1.0), pt(0.0), pt(0.0)];
        let v = ieval(&d, &x);
        assert!(v.lo <= 0.30000000000000004 && v.hi >= 0.3);
        assert!(smooth(&e("sin(x1)*x2^2")) && !smooth(&e("abs(x1)")) && !smooth(&e("x1^0.5")));
    }

    #[test]
    fn no_enclosure_outside_the_domain() {
        // sqrt and ln are undefined on part of the box: nothing may be proved there.
        assert!(apply(Interval::new(-1.0, 1.0), Func::Sqrt).is_nan());
        assert!(apply(Interval::new(0.0, 1.0), Func::Ln).is_nan());
        assert_eq!(apply(pt(0.0), Func::Sqrt), pt(0.0));
        assert_eq!(apply(pt(0.25), Func::Sqrt), pt(0.5));
        assert!(!certainly_negative(ieval(&e("-1 - sqrt(x1)"), &[Interval::new(-1.0, 1.0)])));
    }
}
