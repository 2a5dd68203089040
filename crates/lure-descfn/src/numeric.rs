//! The numeric describing-function engine, for every element.
//!
//! $N(A) = (b_1 + j a_1)/A$ with the Fourier integrals evaluated by Gauss–Legendre quadrature on
//! sub-intervals of $\theta$ split where the output is not smooth, so that each piece is
//! integrated to rounding error with a dozen nodes:
//!
//! * memoryless elements: at $\theta = \sin^{-1}(p/A)$ and $\pi - \sin^{-1}(p/A)$ for every
//!   breakpoint $|p| < A$ of the characteristic; odd elements use quarter-wave symmetry,
//!   $b_1 = \frac4\pi\int_0^{\pi/2} f(A\sin\theta)\sin\theta\\,d\theta$, $a_1 = 0$; custom
//!   expressions are integrated adaptively on the pieces between the angles of their jumps
//!   and kinks (located from the expression: the zeros of the arguments of `sgn`, `abs` and
//!   `sqrt`, where those of `sat` are ±1).
//! * elements with memory: a fresh copy of the element (reset state, nothing carried over from
//!   another amplitude) is driven from $x = -A$ through one settling cycle; on the measured cycle
//!   each switching angle is found exactly from the switching level ($\theta = \sin^{-1}(L/A)$
//!   on the rising leg, $\pi - \sin^{-1}(L/A)$ on the falling leg) and the output, smooth between
//!   switches, is integrated piecewise.

use crate::error::DfError;
use lure_nonlinearities::{Direction, Element};
use lure_numerics::harmonic::gauss_legendre;
use lure_numerics::quadrature::{adaptive, gl12};
use num_complex::Complex64;
use std::f64::consts::{FRAC_PI_2, PI};

/// $N(A)$ by quadrature. `a` must be finite and positive (checked by the caller).
///
/// # Errors
/// [`DfError::NotConverged`] when the adaptive quadrature of a custom element exhausts its
/// budget (an unbounded characteristic, such as `x^sgn(x)` near 0); [`DfError::TooManyPieces`]
/// for a quantiser with more than [`MAX_PIECES`] levels below `a`.
pub fn eval(e: &Element, a: f64) -> Result<Complex64, DfError> {
    if a < e.threshold() {
        return Ok(Complex64::new(0.0, 0.0));
    }
    if let Element::Quantizer { step } = e {
        let pieces = (a / step + 0.5).floor();
        if pieces > MAX_PIECES as f64 {
            return Err(DfError::TooManyPieces { pieces, limit: MAX_PIECES });
        }
    }
    if e.has_memory() {
        Ok(memory(e, a))
    } else if let Element::Custom(c) = e {
        let f = |x: f64| c.function().eval(&[x]);
        custom(&f, e.is_odd(), a, &e.breakpoints(a))
    } else {
        Ok(static_odd(e, a))
    }
}

/// Breakpoints below the amplitude that the numeric method integrates between, at most (each
/// piece costs one 12-point Gauss–Legendre rule).
pub const MAX_PIECES: usize = 100_000;

fn static_odd(e: &Element, a: f64) -> Complex64 {
    // Angles in (0, pi/2) where A sin(theta) meets a positive breakpoint.
    let mut cuts: Vec<f64> = e
        .breakpoints(a)
        .into_iter()
        .filter(|p| *p > 0.0 && *p < a)
        .map(|p| (p / a).atan2(((a - p) * (a + p)).sqrt() / a))
        .collect();
    cuts.push(0.0);
    cuts.push(FRAC_PI_2);
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let rule = gl12();
    let mut b1 = 0.0;
    for w in cuts.windows(2) {
        b1 += rule.integrate(w[0], w[1], |t| {
            let s = t.sin();
            // Evaluate at the midpoint side of a jump: nodes never sit on a cut.
            e.characteristic(a * s) * s
        });
    }
    Complex64::new(4.0 / PI * b1 / a, 0.0)
}

/// Pieces the adaptive quadrature of a custom element may use per amplitude (a smooth or
/// piecewise-smooth characteristic needs a few hundred).
const CUSTOM_BUDGET: usize = 20_000;

/// The angles in $[0, 2\pi]$ where $A\sin\theta$ meets a breakpoint $|p| < A$, with the
/// quadrant boundaries, sorted: the pieces on which the integrand is smooth.
fn custom_cuts(a: f64, bps: &[f64], odd: bool) -> Vec<f64> {
    let end = if odd { FRAC_PI_2 } else { 2.0 * PI };
    let mut cuts: Vec<f64> = (0..=4).map(|q| q as f64 * FRAC_PI_2).filter(|t| *t <= end).collect();
    for &p in bps.iter().filter(|p| p.abs() < a) {
        let base = (p / a).atan2(((a - p.abs()) * (a + p.abs())).sqrt() / a);
        for t in [base, PI - base, base + 2.0 * PI] {
            if t > 0.0 && t < end {
                cuts.push(t);
            }
        }
    }
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    cuts
}

fn custom(f: &dyn Fn(f64) -> f64, odd: bool, a: f64, bps: &[f64]) -> Result<Complex64, DfError> {
    // The tolerance is relative to the element's gain around the amplitude, |f(x)| A/|x| for
    // |x| up to 2A: near a threshold the output over [-A, A] is tiny and computed with
    // cancellation (a dead zone x - 0.5 sat(2x) at A = 0.5 + 1e-9 is 1e-9 with rounding noise
    // 1e-16), so a tolerance relative to that output alone could never be met.
    let scale = (1..=16)
        .flat_map(|k| {
            let x = a * k as f64 / 8.0;
            [f(x).abs(), f(-x).abs()].map(|v| v * a / x)
        })
        .fold(0.0, f64::max)
        .max(1e-300);
    let tol = 1e-15 * scale;
    let mut budget = CUSTOM_BUDGET;
    let fail = DfError::NotConverged {
        what: "the adaptive quadrature of the describing function (is the characteristic unbounded?)",
        iterations: CUSTOM_BUDGET,
    };
    // Adaptive on each piece between the angles of the element's jumps and kinks (located from
    // its expression), so that no piece straddles a corner.
    let cuts = custom_cuts(a, bps, odd);
    let pieces = cuts.windows(2).map(|w| (w[0], w[1]));
    if odd {
        let mut b1 = 0.0;
        for (lo, hi) in pieces {
            b1 += adaptive(lo, hi, &mut |t: f64| f(a * t.sin()) * t.sin(), tol, 30, &mut budget).ok_or(fail.clone())?;
        }
        Ok(Complex64::new(4.0 / PI * b1 / a, 0.0))
    } else {
        let mut b1 = 0.0;
        let mut a1 = 0.0;
        for (lo, hi) in pieces {
            b1 += adaptive(lo, hi, &mut |t: f64| f(a * t.sin()) * t.sin(), tol, 30, &mut budget).ok_or(fail.clone())?;
            a1 += adaptive(lo, hi, &mut |t: f64| f(a * t.sin()) * t.cos(), tol, 30, &mut budget).ok_or(fail.clone())?;
        }
        Ok(Complex64::new(b1 / (PI * a), a1 / (PI * a)))
    }
}

fn memory(e: &Element, a: f64) -> Complex64 {
    let rule = gl12();
    let mut s = e.initial_state(-a);
    let mut b1 = 0.0;
    let mut a1 = 0.0;
    // Two cycles: the first settles the state, the second is measured.
    for cycle in 0..2 {
        for leg in 0..2 {
            let (dir, x_end, t0) =
                if leg == 0 { (Direction::Rising, a, -FRAC_PI_2) } else { (Direction::Falling, -a, FRAC_PI_2) };
            let angle = |level: f64| {
                let base = (level / a).atan2((((a - level.abs()) * (a + level.abs())).max(0.0)).sqrt() / a);
                if leg == 0 {
                    base
                } else {
                    PI - base
                }
            };
            let mut t = t0;
            let t_end = t0 + PI;
            // At most a handful of switches per leg (three relay levels, two backlash modes).
            for _ in 0..8 {
                let next = e.next_switch(&s, dir).filter(|l| match dir {
                    Direction::Rising => *l <= x_end,
                    Direction::Falling => *l >= x_end,
                });
                let t_sw = next.map(angle).map(|v| v.clamp(t, t_end)).unwrap_or(t_end);
                if cycle == 1 && t_sw > t {
                    let st = s;
                    let (sin, cos) = gauss_legendre(rule, t, t_sw, |th| e.output(&st, a * th.sin()));
                    b1 += sin;
                    a1 += cos;
                }
                t = t_sw;
                if next.is_some() {
                    e.cross(&mut s, dir);
                } else {
                    break;
                }
            }
            e.reverse(&mut s, x_end);
        }
    }
    Complex64::new(b1 / (PI * a), a1 / (PI * a))
}
