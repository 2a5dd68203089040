//! Proofs of $\dot V(x) < 0$ for every $x \ne 0$ of a region, by interval branch and bound in
//! "square polar" coordinates, and certified counterexamples.
//!
//! Every $x \ne 0$ is $x = su$ with $s = \\|x\\|_\infty > 0$ and $u$ on the boundary of the unit
//! square (four edges, $u = (\pm1, \tau)$ or $(\tau, \pm1)$, $\tau \in [-1, 1]$). Boxes in
//! $(s, \tau)$ are tested, bisected, and discarded when outside the region. The sign of
//! $\dot V$ on a box is decided by the first of these that succeeds:
//!
//! * **Polynomial $\dot V$** (an exact expansion, [`crate::rigor::Poly`]): with $m$ the lowest
//!   degree present, $\dot V(su) = s^m\sum_k s^{k-m}H_k(u)$, and the sum is enclosed over the
//!   box, $s = 0$ included. This decides degenerate minima at the origin of any order (Example
//!   5's $\dot V = -2\\|x\\|^4$) at every scale, since nothing of the size of $s^m$ is ever
//!   formed.
//! * **Direct enclosure** of $\dot V$ over the box's $x$-range (for $s > 0$), and for smooth
//!   $\dot V$ the mean-value form $\dot V(m) + \nabla\dot V(X)\cdot(X - m)$ about the box's
//!   centre, whose overestimation shrinks quadratically with the box.
//! * **Mean-value form** for smooth $\dot V$ with $\dot V(0) = 0$ and $\nabla\dot V(0) = 0$
//!   (checked exactly): $\dot V(su) = \tfrac12 s^2u^TH(\xi)u$ for some $\xi$ on the segment
//!   $[0, su]$, so an enclosure of $u^TH u$ with $H$ over the hull of the box and the origin
//!   decides the sign (Moore, Kearfott & Cloud, *Introduction to Interval Analysis*, SIAM 2009,
//!   ch. 6, for the centred forms).
//!
//! A box on which $\dot V \ge 0$ is certain yields a counterexample, which is then certified
//! at a single point (the point enclosure, or the polynomial's, must be $\ge 0$). The search is
//! bounded in boxes and in resolution; hitting a bound is "undecided".

use crate::rigor::{
    add, certainly_negative, certainly_nonnegative, deriv, ieval, mid, mul, pt, smooth, sqr, sub, Poly,
};
use lure_expr::{Expr, Interval};

/// The outcome of a branch-and-bound run.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// $\dot V < 0$ proved on the region minus the origin.
    Proved,
    /// A point $x \ne 0$ of the region with $\dot V(x) \ge 0$ proved.
    Counterexample([f64; 2]),
    /// Neither (box or resolution bound reached); `at_origin`: a box touching the origin
    /// reached the resolution bound (the sign near the origin is what is undecided, so a
    /// smaller region does not help).
    Undecided {
        /// Whether the failure is at the origin.
        at_origin: bool,
    },
}

/// $\dot V$ prepared for proofs.
#[derive(Debug, Clone)]
pub struct Prover {
    vd: Expr,
    poly: Option<(Poly, u32)>,
    grad: Option<[Expr; 2]>,
    hess: Option<[Expr; 3]>,
    /// The range of $t$ the proof covers: $[0, \infty)$ if $\dot V$ depends on $t$.
    t: Interval,
}

/// Which sign a box has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Sign {
    Negative,
    NonNegative,
    Unknown,
}

impl Prover {
    /// Prepares the exact tree `vd` of $\dot V$ (variables $x_1, x_2, t$).
    pub fn new(vd: &Expr) -> Prover {
        let t = if vd.uses(2) { Interval { lo: 0.0, hi: f64::INFINITY } } else { pt(0.0) };
        let poly = Poly::from_expr(vd).and_then(|p| p.lowest_degree().map(|m| (p, m)));
        let origin = [pt(0.0), pt(0.0), t];
        let zero = |e: &Expr| {
            let v = ieval(e, &origin);
            v.lo == 0.0 && v.hi == 0.0
        };
        let grad = smooth(vd).then(|| [deriv(vd, 0), deriv(vd, 1)]);
        let hess = match &grad {
            Some(g) if zero(vd) && zero(&g[0]) && zero(&g[1]) => {
                Some([deriv(&g[0], 0), deriv(&g[0], 1), deriv(&g[1], 1)])
            }
            _ => None,
        };
        Prover { vd: vd.clone(), poly, grad, hess, t }
    }

    /// Whether the origin can be handled (a polynomial, or the mean-value form applies).
    pub fn handles_origin(&self) -> bool {
        self.poly.is_some() || self.hess.is_some()
    }

    /// Whether $\dot V(x) \ge 0$ is proved at the point (at $t = 0$).
    pub fn certify_nonnegative(&self, x: [f64; 2]) -> bool {
        if certainly_nonnegative(ieval(&self.vd, &[pt(x[0]), pt(x[1]), pt(0.0)])) {
            return true;
        }
        // For a polynomial (which does not depend on t) the expansion encloses the same values.
        matches!(&self.poly, Some((p, _)) if certainly_nonnegative(p.eval([pt(x[0]), pt(x[1])])))
    }

    /// Whether $\dot V(x) \ge 0$ is proved at the point $r d$ (for ray searches): like
    /// [`Prover::certify_nonnegative`], through the scaled polynomial when there is one.
    pub fn certainly_nonnegative_on_ray(&self, r: f64, d: [f64; 2]) -> bool {
        match &self.poly {
            // The scaled expansion is the sharpest of the enclosures for a polynomial.
            Some((p, m)) => r > 0.0 && certainly_nonnegative(p.scaled(*m, pt(r), [pt(d[0]), pt(d[1])])),
            None => self.certify_nonnegative([r * d[0], r * d[1]]),
        }
    }

    fn sign(&self, s: Interval, u: [Interval; 2], x: [Interval; 2]) -> Sign {
        if let Some((p, m)) = &self.poly {
            let g = p.scaled(*m, s, u);
            if certainly_negative(g) {
                return Sign::Negative;
            }
            if certainly_nonnegative(g) {
                return Sign::NonNegative;
            }
        }
        if s.lo > 0.0 {
            let v = ieval(&self.vd, &[x[0], x[1], self.t]);
            if certainly_negative(v) {
                return Sign::Negative;
            }
            if certainly_nonnegative(v) {
                return Sign::NonNegative;
            }
            if let Some(g) = &self.grad {
                let m = [mid(x[0]), mid(x[1])];
                let arg = [x[0], x[1], self.t];
                let c = ieval(&self.vd, &[pt(m[0]), pt(m[1]), self.t]);
                let mv = add(
                    c,
                    add(mul(ieval(&g[0], &arg), sub(x[0], pt(m[0]))), mul(ieval(&g[1], &arg), sub(x[1], pt(m[1])))),
                );
                if certainly_negative(mv) {
                    return Sign::Negative;
                }
                if certainly_nonnegative(mv) {
                    return Sign::NonNegative;
                }
            }
        }
        if let Some(h) = &self.hess {
            let z = pt(0.0);
            let hull = [x[0].hull(z), x[1].hull(z), self.t];
            let (h11, h12, h22) = (ieval(&h[0], &hull), ieval(&h[1], &hull), ieval(&h[2], &hull));
            let q = add(add(mul(h11, sqr(u[0])), mul(mul(pt(2.0), h12), mul(u[0], u[1]))), mul(h22, sqr(u[1])));
            if certainly_negative(q) {
                return Sign::Negative;
            }
        }
        Sign::Unknown
    }

    /// Branch and bound over $s \in (0, s_{max}]$: `keep(x)` says whether the box with
    /// $x$-range `x` may meet the region (boxes it rejects are discarded), `inside(x)` whether a
    /// point belongs to the region. At most `max_boxes` boxes; returns the outcome and the
    /// number of boxes examined.
    pub fn run(
        &self,
        smax: f64,
        keep: impl Fn(Interval, [Interval; 2], [Interval; 2]) -> bool,
        inside: impl Fn([f64; 2]) -> bool,
        max_boxes: usize,
    ) -> (Outcome, usize) {
        if !(smax > 0.0 && smax.is_finite()) {
            return (Outcome::Undecided { at_origin: false }, 0);
        }
        let edge_u = |e: u8, tau: Interval| -> [Interval; 2] {
            match e {
                0 => [pt(1.0), tau],
                1 => [pt(-1.0), tau],
                2 => [tau, pt(1.0)],
                _ => [tau, pt(-1.0)],
            }
        };
        let point = |e: u8, s: f64, tau: f64| -> [f64; 2] {
            match e {
                0 => [s, s * tau],
                1 => [-s, s * tau],
                2 => [s * tau, s],
                _ => [s * tau, -s],
            }
        };
        let full = Interval::new(-1.0, 1.0);
        let mut stack: Vec<(u8, Interval, Interval)> = (0..4u8).map(|e| (e, Interval::new(0.0, smax), full)).collect();
        let mut count = 0usize;
        let mut undecided = false;
        let at_origin = false;
        while let Some((e, s, tau)) = stack.pop() {
            count += 1;
            if count > max_boxes {
                return (Outcome::Undecided { at_origin }, count);
            }
            let u = edge_u(e, tau);
            let x = [mul(s, u[0]), mul(s, u[1])];
            if !keep(s, u, x) {
                continue;
            }
            let sign = self.sign(s, u, x);
            if sign == Sign::Negative {
                continue;
            }
            let (sm, tm) = (if s.lo > 0.0 { mid(s) } else { 0.5 * s.hi }, mid(tau));
            let xm = point(e, sm, tm);
            if (sign == Sign::NonNegative || s.width() <= 1e-10 * smax)
                && (xm[0] != 0.0 || xm[1] != 0.0)
                && inside(xm)
                && self.certify_nonnegative(xm)
            {
                return (Outcome::Counterexample(xm), count);
            }
            let radial = s.width();
            let tangential = s.hi * tau.width();
            if s.lo == 0.0 && s.hi <= 1e-10 * smax {
                // Next to the origin nothing decided the sign down to 1e-10 of the region's
                // size: neither the expansion nor the mean-value form applies, or they fail.
                return (Outcome::Undecided { at_origin: true }, count);
            }
            if radial <= 1e-10 * smax && tau.width() <= 1e-10 {
                // The resolution limit: keep looking for a counterexample elsewhere, but the
                // proof has failed.
                undecided = true;
                continue;
            }
            if radial >= tangential {
                let m = if s.lo > 0.0 { mid(s) } else { 0.5 * s.hi };
                stack.push((e, Interval::new(s.lo, m), tau));
                stack.push((e, Interval::new(m, s.hi), tau));
            } else {
                let m = mid(tau);
                stack.push((e, s, Interval::new(tau.lo, m)));
                stack.push((e, s, Interval::new(m, tau.hi)));
            }
        }
        (if undecided { Outcome::Undecided { at_origin } } else { Outcome::Proved }, count)
    }
}
