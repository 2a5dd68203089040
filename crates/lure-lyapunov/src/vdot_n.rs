//! $\dot V = \nabla V\cdot f$ along a system with any number of states, and its sign on a box.
//!
//! [`vdot_n`] and [`vdot_exact_n`] form the derivative for $n$ states (the planar
//! [`crate::vdot()`] and [`crate::vdot_exact`] for $n = 2$ are unchanged). [`check_negative_n`]
//! decides the sign of $\dot V$ on a box minus the origin:
//!
//! 1. a deterministic low-discrepancy sample (Kronecker sequence) of the box: a point where
//!    the floating-point $\dot V \ge 0$ is a candidate, reported as a counterexample only when
//!    $\dot V \ge 0$ there is **proved** by interval evaluation with outward rounding;
//! 2. otherwise interval branch and bound in "cube polar" coordinates $x = su$, $s > 0$, $u$ on
//!    a face of the unit cube ($u_a = \pm1$, the other coordinates in $[-1, 1]$): a box with
//!    $s > 0$ is decided by the enclosure of $\dot V$ over its $x$-range (and, for smooth
//!    $\dot V$, the mean-value form about its centre); a box reaching $s = 0$ by the
//!    second-order mean-value form $\dot V(su) = \tfrac12 s^2 u^T H(\xi) u$, valid when $\dot V$
//!    is smooth with $\dot V(0) = 0$ and $\nabla \dot V(0) = 0$ (both checked exactly), the
//!    Hessian $H$ enclosed over the box's $x$-range (Moore, Kearfott & Cloud, *Introduction to
//!    Interval Analysis*, SIAM 2009, ch. 6). The search is bounded in boxes and in resolution.

use crate::error::LyapunovError;
use crate::rigor::{add, certainly_negative, certainly_nonnegative, deriv, ieval, mul, pt, sub, tidy};
use lure_expr::{Expr, Func, Function, Interval};

/// The most states [`check_negative_n`] takes.
pub const MAX_STATES_N: usize = 32;
/// Samples drawn before the branch and bound.
const SAMPLES: usize = 20_000;

/// $\dot V = \sum_i \partial_i V f_i$, simplified (for display and evaluation); `vars` are the
/// variables of `v` and of every $f_i$ ($x_1, \dots, x_n$).
pub fn vdot_n(v: &Function, f: &[&Function], vars: &[&str]) -> Function {
    Function::from_expr(sum(v, f, |e| e.simplify()).simplify(), vars)
}

/// $\dot V$ as a tree that denotes exactly $\nabla V \cdot f$ (constants folded only when
/// exact), for [`check_negative_n`].
pub fn vdot_exact_n(v: &Function, f: &[&Function], vars: &[&str]) -> Function {
    Function::from_expr(tidy(sum(v, f, tidy)), vars)
}

fn sum(v: &Function, f: &[&Function], fold: impl Fn(Expr) -> Expr) -> Expr {
    let mut acc = Expr::Num(0.0);
    for (i, fi) in f.iter().enumerate() {
        let term = Expr::Mul(Box::new(fold(v.expr().derivative_with(i, &tidy))), Box::new(fi.expr().clone()));
        acc = Expr::Add(Box::new(acc), Box::new(term));
    }
    acc
}

/// The verdict of [`check_negative_n`].
#[derive(Debug, Clone, PartialEq)]
pub struct SignCheckN {
    /// $\dot V < 0$ on the box minus the origin, **proved** (false when refuted or undecided).
    pub negative_definite: bool,
    /// A point $x \ne 0$ of the box where $\dot V(x) \ge 0$ is proved, if one was found.
    pub counterexample: Option<Vec<f64>>,
    /// Whether the verdict is proved either way.
    pub certified: bool,
    /// The largest floating-point $\dot V$ among the samples.
    pub max_vdot: f64,
    /// Boxes examined by the branch and bound (0 if it was not needed).
    pub boxes: usize,
    /// How the verdict was reached.
    pub method: String,
}

pub(crate) fn smooth_n(e: &Expr, nvars: usize) -> bool {
    match e {
        Expr::Num(_) | Expr::Var(_) => true,
        Expr::Call(f, a) => !matches!(f, Func::Abs | Func::Sgn | Func::Sat | Func::SatSlope) && smooth_n(a, nvars),
        Expr::Neg(a) => smooth_n(a, nvars),
        Expr::Pow(a, c) => {
            let ex = ieval(c, &[]);
            !(0..nvars).any(|i| c.uses(i)) && ex.lo == ex.hi && ex.lo == ex.lo.trunc() && smooth_n(a, nvars)
        }
        Expr::Add(a, c) | Expr::Sub(a, c) | Expr::Mul(a, c) | Expr::Div(a, c) => {
            smooth_n(a, nvars) && smooth_n(c, nvars)
        }
    }
}

fn is_exact_zero(v: Interval) -> bool {
    v.lo == 0.0 && v.hi == 0.0
}

/// Whether $\dot V < 0$ on the box minus the origin: a certified counterexample, a proof, or
/// undecided within `max_boxes` (see the module's front page).
///
/// `vd` is a function of exactly $x_1, \dots, x_n$ ($n$ = `window.len()`).
///
/// ```
/// use lure_expr::Function;
/// use lure_lyapunov::vdot_n::{check_negative_n, vdot_exact_n};
/// let vars = ["x1", "x2", "x3"];
/// let f: Vec<Function> = ["-x1 + x2*x3", "-x2 - x1*x3", "-2*x3"].iter().map(|s| Function::parse(s, &vars).unwrap()).collect();
/// let v = Function::parse("x1^2 + x2^2 + x3^2", &vars)?;
/// let vd = vdot_exact_n(&v, &f.iter().collect::<Vec<_>>(), &vars);
/// let s = check_negative_n(&vd, &[[-1.0, 1.0]; 3], 100_000)?;
/// assert!(s.negative_definite && s.certified);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`LyapunovError::Invalid`] for an empty, too large or non-finite window, a side with
/// `lo >= hi`, or a zero budget.
pub fn check_negative_n(vd: &Function, window: &[[f64; 2]], max_boxes: usize) -> Result<SignCheckN, LyapunovError> {
    let n = window.len();
    if n == 0 || n > MAX_STATES_N || window.iter().any(|w| !(w[0] < w[1] && w[0].is_finite() && w[1].is_finite())) {
        return Err(LyapunovError::Invalid {
            field: "window",
            reason: format!("must be 1 to {MAX_STATES_N} finite [min, max] ranges with min < max"),
        });
    }
    if max_boxes == 0 {
        return Err(LyapunovError::Invalid { field: "max_boxes", reason: "must be positive".into() });
    }
    let e = vd.expr();
    let point = |x: &[f64]| -> Interval { ieval(e, &x.iter().map(|&v| pt(v)).collect::<Vec<_>>()) };
    // 1. Sampling: x_k = lo_k + frac(i * alpha_k) (hi_k - lo_k), alpha_k = frac(sqrt(prime_k)).
    const PRIMES: [f64; 32] = [
        2.0, 3.0, 5.0, 7.0, 11.0, 13.0, 17.0, 19.0, 23.0, 29.0, 31.0, 37.0, 41.0, 43.0, 47.0, 53.0, 59.0, 61.0, 67.0,
        71.0, 73.0, 79.0, 83.0, 89.0, 97.0, 101.0, 103.0, 107.0, 109.0, 113.0, 127.0, 131.0,
    ];
    let mut max_vdot = f64::NEG_INFINITY;
    let mut x = vec![0.0; n];
    for i in 1..=SAMPLES {
        for k in 0..n {
            let a = PRIMES[k].sqrt().fract();
            x[k] = window[k][0] + (i as f64 * a).fract() * (window[k][1] - window[k][0]);
        }
        if x.iter().all(|v| *v == 0.0) {
            continue;
        }
        let v = vd.eval(&x);
        let v = if v.is_nan() { f64::INFINITY } else { v };
        max_vdot = max_vdot.max(v);
        if v >= 0.0 && certainly_nonnegative(point(&x)) {
            return Ok(SignCheckN {
                negative_definite: false,
                counterexample: Some(x),
                certified: true,
                max_vdot,
                boxes: 0,
                method: format!(
                    "sampling ({SAMPLES} points) found the point; dV/dt >= 0 there proved by interval evaluation"
                ),
            });
        }
    }
    // 2. Branch and bound in cube polar coordinates.
    let smooth = smooth_n(e, n);
    let grad: Vec<Expr> = if smooth { (0..n).map(|i| deriv(e, i)).collect() } else { Vec::new() };
    let zero: Vec<Interval> = vec![pt(0.0); n];
    let origin_ok = smooth && is_exact_zero(ieval(e, &zero)) && grad.iter().all(|g| is_exact_zero(ieval(g, &zero)));
    let hess: Vec<Expr> = if origin_ok {
        (0..n).flat_map(|i| (0..n).map(move |j| (i, j))).map(|(i, j)| deriv(&grad[i], j)).collect()
    } else {
        Vec::new()
    };
    let smax = window.iter().fold(0.0f64, |m, w| m.max(w[0].abs()).max(w[1].abs()));
    // A box: (face axis, face sign, s, the other coordinates' ranges in [-1, 1]).
    type Cell = (usize, f64, Interval, Vec<Interval>);
    let mut stack: Vec<Cell> = Vec::new();
    for a in 0..n {
        for sign in [-1.0, 1.0] {
            stack.push((a, sign, Interval { lo: 0.0, hi: smax }, vec![Interval { lo: -1.0, hi: 1.0 }; n - 1]));
        }
    }
    let mut boxes = 0usize;
    let mut at_origin = false;
    let undecided = |boxes: usize, at_origin: bool, max_vdot: f64, reason: &str| {
        SignCheckN {
        negative_definite: false,
        counterexample: None,
        certified: false,
        max_vdot,
        boxes,
        method: format!(
            "undecided: no certified counterexample (sampling) and no proof (interval branch and bound, {boxes} boxes: {reason}){}",
            if at_origin { "; the sign near the origin could not be decided" } else { "" }
        ),
    }
    };
    while let Some((a, sign, s, tau)) = stack.pop() {
        if boxes >= max_boxes {
            return Ok(undecided(boxes, at_origin, max_vdot, "the budget was spent"));
        }
        boxes += 1;
        let u: Vec<Interval> = (0..n)
            .map(|k| match k.cmp(&a) {
                std::cmp::Ordering::Equal => pt(sign),
                std::cmp::Ordering::Less => tau[k],
                std::cmp::Ordering::Greater => tau[k - 1],
            })
            .collect();
        let xr: Vec<Interval> = u.iter().map(|&uk| mul(s, uk)).collect();
        if xr.iter().zip(window).any(|(v, w)| v.lo > w[1] || v.hi < w[0]) {
            continue;
        }
        let decided = if s.lo > 0.0 {
            let direct = ieval(e, &xr);
            if certainly_negative(direct) {
                true
            } else if certainly_nonnegative(direct) {
                // Certify at the centre of the box's part inside the window.
                let c: Vec<f64> = xr.iter().zip(window).map(|(v, w)| 0.5 * (v.lo.max(w[0]) + v.hi.min(w[1]))).collect();
                if c.iter().any(|v| *v != 0.0) && certainly_nonnegative(point(&c)) {
                    return Ok(SignCheckN {
                        negative_definite: false,
                        counterexample: Some(c),
                        certified: true,
                        max_vdot,
                        boxes,
                        method: format!("interval branch and bound ({boxes} boxes) found the point; dV/dt >= 0 there proved by interval evaluation"),
                    });
                }
                false
            } else if smooth {
                // Mean-value form about the centre m: V'(m) + grad V'(X) . (X - m).
                let m: Vec<f64> = xr.iter().map(|v| 0.5 * (v.lo + v.hi)).collect();
                let mut acc = point(&m);
                for (k, g) in grad.iter().enumerate() {
                    acc = add(acc, mul(ieval(g, &xr), sub(xr[k], pt(m[k]))));
                }
                certainly_negative(acc)
            } else {
                false
            }
        } else if origin_ok {
            // V'(su) = s^2/2 u^T H(xi) u with xi in the box's x-range (which holds the origin).
            let mut q = pt(0.0);
            for i in 0..n {
                for j in 0..n {
                    q = add(q, mul(ieval(&hess[i * n + j], &xr), mul(u[i], u[j])));
                }
            }
            certainly_negative(q)
        } else {
            false
        };
        if decided {
            continue;
        }
        // Bisect the widest side (s relative to smax, tau relative to 2).
        let mut best = (usize::MAX, s.width() / smax);
        for (k, t) in tau.iter().enumerate() {
            if t.width() / 2.0 > best.1 {
                best = (k, t.width() / 2.0);
            }
        }
        if best.1 < 1e-9 {
            if s.lo == 0.0 {
                at_origin = true;
            }
            return Ok(undecided(boxes, at_origin, max_vdot, "a box reached the resolution bound"));
        }
        if best.0 == usize::MAX {
            let c = 0.5 * (s.lo + s.hi);
            stack.push((a, sign, Interval { lo: s.lo, hi: c }, tau.clone()));
            stack.push((a, sign, Interval { lo: c, hi: s.hi }, tau));
        } else {
            let k = best.0;
            let c = 0.5 * (tau[k].lo + tau[k].hi);
            let (mut t1, mut t2) = (tau.clone(), tau);
            t1[k].hi = c;
            t2[k].lo = c;
            stack.push((a, sign, s, t1));
            stack.push((a, sign, s, t2));
        }
    }
    Ok(SignCheckN {
        negative_definite: true,
        counterexample: None,
        certified: true,
        max_vdot,
        boxes,
        method: format!(
            "dV/dt < 0 on the window minus the origin proved by interval branch and bound over {boxes} boxes"
        ),
    })
}
