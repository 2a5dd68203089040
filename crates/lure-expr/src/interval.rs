//! Closed intervals $[lo, hi]$ with outward rounding, for rigorous enclosures.
//!
//! Each operation widens its result by one unit in the last place on each side
//! (`next_down`/`next_up`), which covers the rounding error of the correctly rounded IEEE
//! operations; the transcendental functions of the standard library are accurate to within an
//! ulp or two, and are widened by a few more.

use crate::Func;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A closed interval of reals; `lo > hi` never occurs, NaN bounds mean "unknown".
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

fn down(x: f64) -> f64 {
    if x.is_finite() {
        x.next_down()
    } else {
        x
    }
}

fn up(x: f64) -> f64 {
    if x.is_finite() {
        x.next_up()
    } else {
        x
    }
}

fn down_n(x: f64, n: usize) -> f64 {
    (0..n).fold(x, |v, _| down(v))
}

fn up_n(x: f64, n: usize) -> f64 {
    (0..n).fold(x, |v, _| up(v))
}

impl Interval {
    /// $[lo, hi]$ (bounds swapped if given in the wrong order).
    pub fn new(lo: f64, hi: f64) -> Self {
        if lo <= hi {
            Interval { lo, hi }
        } else {
            Interval { lo: hi, hi: lo }
        }
    }

    /// The degenerate interval $[x, x]$.
    pub fn point(x: f64) -> Self {
        Interval { lo: x, hi: x }
    }

    /// $(-\infty, \infty)$.
    pub fn entire() -> Self {
        Interval { lo: f64::NEG_INFINITY, hi: f64::INFINITY }
    }

    /// Whether a bound is NaN (the enclosure is void of information).
    pub fn is_nan(&self) -> bool {
        self.lo.is_nan() || self.hi.is_nan()
    }

    /// Width $hi - lo$.
    pub fn width(&self) -> f64 {
        self.hi - self.lo
    }

    /// Whether $x$ lies in the interval.
    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// Smallest interval holding both.
    pub fn hull(self, o: Interval) -> Interval {
        Interval { lo: self.lo.min(o.lo), hi: self.hi.max(o.hi) }
    }

    /// $\\{x^2\\}$ (tighter than $x \cdot x$).
    pub fn sqr(self) -> Interval {
        let (a, c) = (self.lo * self.lo, self.hi * self.hi);
        if self.lo <= 0.0 && self.hi >= 0.0 {
            Interval { lo: 0.0, hi: up(a.max(c)) }
        } else {
            Interval { lo: down(a.min(c)).max(0.0), hi: up(a.max(c)) }
        }
    }

    /// Integer power.
    pub fn powi(self, n: i32) -> Interval {
        if n == 0 {
            return Interval::point(1.0);
        }
        // `unsigned_abs`: `-i32::MIN` does not exist.
        let p = self.powu(n.unsigned_abs());
        let r = if n < 0 { Interval::point(1.0) / p } else { p };
        if (n % 2 == 0 || self.lo >= 0.0) && !r.is_nan() {
            // Even powers, and powers of a non-negative base, are non-negative (the reciprocal
            // of an underflowed [0, hi] is not).
            Interval { lo: r.lo.max(0.0), hi: r.hi }
        } else {
            r
        }
    }

    /// $x^k$ for $k \ge 1$: the monotone closed forms for moderate $k$ (tight), binary
    /// exponentiation beyond (still an enclosure, in $O(\log k)$ operations).
    fn powu(self, k: u32) -> Interval {
        if k.is_multiple_of(2) {
            let m = self.sqr();
            let half = k / 2;
            if half <= 64 {
                let mut r = Interval::point(1.0);
                for _ in 0..half {
                    r = r * m;
                }
                r
            } else {
                m.pow_binary(half)
            }
        } else if k <= 1025 {
            // Odd powers are monotone; `powi` rounds at most once per multiplication.
            let n = k as i32;
            let ulps = k as usize + 1;
            Interval { lo: down_n(self.lo.powi(n), ulps), hi: up_n(self.hi.powi(n), ulps) }
        } else {
            self * self.sqr().pow_binary(k / 2)
        }
    }

    /// $m^k$ by square and multiply on intervals (each product outward rounded).
    fn pow_binary(self, mut k: u32) -> Interval {
        let mut r = Interval::point(1.0);
        let mut b = self;
        while k > 0 {
            if k & 1 == 1 {
                r = r * b;
            }
            k >>= 1;
            if k > 0 {
                b = b * b;
            }
        }
        r
    }

    /// Applies a built-in function.
    pub fn apply(self, f: Func) -> Interval {
        if self.is_nan() {
            return self;
        }
        match f {
            Func::Exp => Interval { lo: down_n(self.lo.exp(), 2).max(0.0), hi: up_n(self.hi.exp(), 2) },
            Func::Ln => {
                if self.hi <= 0.0 {
                    Interval { lo: f64::NAN, hi: f64::NAN }
                } else {
                    Interval {
                        lo: if self.lo <= 0.0 { f64::NEG_INFINITY } else { down_n(self.lo.ln(), 2) },
                        hi: up_n(self.hi.ln(), 2),
                    }
                }
            }
            Func::Sqrt => {
                if self.hi < 0.0 {
                    Interval { lo: f64::NAN, hi: f64::NAN }
                } else {
                    Interval { lo: down(self.lo.max(0.0).sqrt()).max(0.0), hi: up(self.hi.sqrt()) }
                }
            }
            Func::Abs => {
                if self.lo >= 0.0 {
                    self
                } else if self.hi <= 0.0 {
                    -self
                } else {
                    Interval { lo: 0.0, hi: (-self.lo).max(self.hi) }
                }
            }
            Func::Sgn => Interval { lo: Func::Sgn.apply(self.lo), hi: Func::Sgn.apply(self.hi) },
            Func::Sat => Interval { lo: Func::Sat.apply(self.lo), hi: Func::Sat.apply(self.hi) },
            Func::SatSlope => {
                if self.lo > -1.0 && self.hi < 1.0 {
                    Interval::point(1.0)
                } else if self.hi <= -1.0 || self.lo >= 1.0 {
                    Interval::point(0.0)
                } else {
                    Interval { lo: 0.0, hi: 1.0 }
                }
            }
            Func::Sin | Func::Cos => self.trig(f),
            Func::Tan => {
                let c = self.apply(Func::Cos);
                if c.lo <= 0.0 && c.hi >= 0.0 {
                    Interval::entire()
                } else {
                    self.apply(Func::Sin) / c
                }
            }
        }
    }

    fn trig(self, f: Func) -> Interval {
        use std::f64::consts::{FRAC_PI_2, PI};
        if !(self.lo.is_finite() && self.hi.is_finite()) || self.width() >= 2.0 * PI {
            return Interval { lo: -1.0, hi: 1.0 };
        }
        // sin has maxima at pi/2 + 2k pi and minima at -pi/2 + 2k pi; cos is sin shifted.
        let shift = if f == Func::Cos { FRAC_PI_2 } else { 0.0 };
        let (a, c) = (self.lo + shift, self.hi + shift);
        let ev = |x: f64| if f == Func::Cos { x.cos() } else { x.sin() };
        let (fa, fc) = (ev(self.lo), ev(self.hi));
        let mut lo = fa.min(fc);
        let mut hi = fa.max(fc);
        // Extrema inside (a, c): the critical points are pi/2 + k pi in the shifted variable.
        // The shift itself is rounded; a critical point within a few ulps of an end point is
        // counted as inside (which only widens the enclosure).
        let slack = 4.0 * f64::EPSILON * (1.0 + a.abs().max(c.abs()));
        let kmin = ((a - slack - FRAC_PI_2) / PI).ceil() as i64;
        let kmax = ((c + slack - FRAC_PI_2) / PI).floor() as i64;
        for k in kmin..=kmax {
            if k.rem_euclid(2) == 0 {
                hi = 1.0;
            } else {
                lo = -1.0;
            }
        }
        Interval { lo: down_n(lo, 2).max(-1.0), hi: up_n(hi, 2).min(1.0) }
    }
}

/// Bisects a box across its widest side (the step of every branch-and-bound search here).
pub fn bisect(b: [Interval; 2]) -> [[Interval; 2]; 2] {
    if b[0].width() >= b[1].width() {
        let m = 0.5 * (b[0].lo + b[0].hi);
        [[Interval::new(b[0].lo, m), b[1]], [Interval::new(m, b[0].hi), b[1]]]
    } else {
        let m = 0.5 * (b[1].lo + b[1].hi);
        [[b[0], Interval::new(b[1].lo, m)], [b[0], Interval::new(m, b[1].hi)]]
    }
}

impl Neg for Interval {
    type Output = Interval;
    fn neg(self) -> Interval {
        Interval { lo: -self.hi, hi: -self.lo }
    }
}

impl Add for Interval {
    type Output = Interval;
    fn add(self, o: Interval) -> Interval {
        Interval { lo: down(self.lo + o.lo), hi: up(self.hi + o.hi) }
    }
}

impl Sub for Interval {
    type Output = Interval;
    fn sub(self, o: Interval) -> Interval {
        Interval { lo: down(self.lo - o.hi), hi: up(self.hi - o.lo) }
    }
}

fn mul0(a: f64, c: f64) -> f64 {
    // 0 * inf = 0 for interval products.
    if a == 0.0 || c == 0.0 {
        0.0
    } else {
        a * c
    }
}

impl Mul for Interval {
    type Output = Interval;
    fn mul(self, o: Interval) -> Interval {
        let p = [mul0(self.lo, o.lo), mul0(self.lo, o.hi), mul0(self.hi, o.lo), mul0(self.hi, o.hi)];
        let lo = p.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = p.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if p.iter().any(|v| v.is_nan()) {
            return Interval { lo: f64::NAN, hi: f64::NAN };
        }
        Interval { lo: down(lo), hi: up(hi) }
    }
}

impl Div for Interval {
    type Output = Interval;
    fn div(self, o: Interval) -> Interval {
        if o.lo <= 0.0 && o.hi >= 0.0 {
            return Interval::entire();
        }
        self * Interval { lo: down(1.0 / o.hi), hi: up(1.0 / o.lo) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Function;

    #[test]
    fn enclosures_contain_sampled_values() {
        let srcs = [
            "x1^2 - 3*x1*x2 + sin(x2)",
            "exp(x1)*cos(x2) - x1^3",
            "(x1 - x2)/(3 + x1^2)",
            "abs(x1)*sgn(x2) + sat(x1 + x2)",
            "-x1^2 - 10*sin(x1)*x2",
        ];
        for src in srcs {
            let f = Function::parse(src, &["x1", "x2"]).unwrap();
            for (lo1, hi1, lo2, hi2) in [(-1.0, 0.5, 0.2, 0.3), (-7.0, 7.0, -6.0, 6.0), (1.0, 1.0001, -2.0, -1.9999)] {
                let r = f.expr().eval_interval(&[Interval::new(lo1, hi1), Interval::new(lo2, hi2)]);
                for i in 0..=20 {
                    for j in 0..=20 {
                        let x = lo1 + (hi1 - lo1) * i as f64 / 20.0;
                        let y = lo2 + (hi2 - lo2) * j as f64 / 20.0;
                        let v = f.eval(&[x, y]);
                        assert!(r.contains(v), "{src}: {v} not in {r:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn trig_ranges() {
        let s = Interval::new(0.0, 3.0).apply(Func::Sin);
        assert!(s.hi == 1.0 && s.lo <= 0.0 && s.lo > -1e-15);
        let c = Interval::new(-0.1, 0.1).apply(Func::Cos);
        assert!(c.hi == 1.0 && c.lo < 0.1f64.cos() && c.lo > 0.99);
    }
}
