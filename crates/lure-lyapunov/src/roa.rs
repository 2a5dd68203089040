//! Region-of-attraction estimates $\\{V \le c\\}$ for planar systems with $V = x^TPx$.
//!
//! The true bound is $c^* = \min\\{V(x) : \dot V(x) = 0,\ x \ne 0\\}$ (and the level set must fit
//! in the window). A search along rays approaches $c^*$ from above (a ray stops at the first
//! point where $\dot V \ge 0$ is *proved*, so rounding noise near the origin does not stop it),
//! so its result is only a candidate; the inclusion $\{V \le c\} \subset \{\dot V < 0\} \cup
//! \{0\}$ is then **proved** by interval branch and bound ([`crate::prover`]: boxes in
//! $x = su$, $s = \\|x\\|_\infty$, discarded when $V > c$ on them, accepted when $\dot V < 0$ on
//! them — through the exact polynomial expansion of $\dot V$ when it is a polynomial, so that
//! degenerate minima such as Example 5's $\dot V = -2\\|x\\|^4$ are decided at every scale, or
//! through the second-order mean-value form near the origin for smooth systems). The inclusion
//! in the window is proved by $c \le$ a rigorous lower bound of the window's own level (the
//! minimum of $V$ on the window's edge lines, $a^2\det P/p_{22}$ and $b^2\det P/p_{11}$, in
//! interval arithmetic). When the proof fails, $c$ is backed off and the proof repeated; a
//! proof that finds a certified point with $\dot V \ge 0$ inside $\\{V \le c\\}$ backs $c$ off to
//! below that point's level at once. The estimate is planar.

use crate::certify::solve_continuous_certified;
use crate::definite::certify_pd;
use crate::error::LyapunovError;
use crate::prover::{Outcome, Prover};
use crate::rigor::{self, add, apply, div, ieval, mul, pt, sqr, sub};
use crate::vdot::VARS;
use lure_expr::{Expr, Func, Function, Interval};
use nalgebra::DMatrix;

/// Which constraint binds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LimitedBy {
    /// $\\{V \le c\\}$ touches $\\{\dot V \ge 0\\}$.
    Vdot,
    /// $\\{V \le c\\}$ touches the window's edge.
    Window,
}

impl LimitedBy {
    /// `"vdot"` or `"window"`.
    pub fn name(self) -> &'static str {
        match self {
            LimitedBy::Vdot => "vdot",
            LimitedBy::Window => "window",
        }
    }
}

/// A region-of-attraction estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct RoaEstimate {
    /// $P$ of $V = x^TPx$.
    pub p: [[f64; 2]; 2],
    /// The level $c$.
    pub c: f64,
    /// The binding constraint.
    pub limited_by: LimitedBy,
    /// Whether the inclusion was proved by interval arithmetic (otherwise only sampled).
    pub certified: bool,
    /// The ray-search candidate (an upper estimate of $c^*$).
    pub candidate: f64,
    /// The largest $c$ allowed by the window (a rigorous lower bound of it).
    pub window_c: f64,
    /// Boxes examined by the last proof.
    pub boxes: usize,
    /// A description of the method.
    pub method: String,
}

fn quad(p: [[f64; 2]; 2]) -> Function {
    use Expr::*;
    let x1 = || Box::new(Var(0));
    let x2 = || Box::new(Var(1));
    let e = Add(
        Box::new(Add(
            Box::new(Mul(Box::new(Num(p[0][0])), Box::new(Mul(x1(), x1())))),
            Box::new(Mul(Box::new(Num(2.0 * p[0][1])), Box::new(Mul(x1(), x2())))),
        )),
        Box::new(Mul(Box::new(Num(p[1][1])), Box::new(Mul(x2(), x2())))),
    );
    Function::from_expr(e, &VARS)
}

/// An enclosure of $u^TPu$.
fn quad_iv(p: [[f64; 2]; 2], u: [Interval; 2]) -> Interval {
    add(add(mul(pt(p[0][0]), sqr(u[0])), mul(pt(2.0 * p[0][1]), mul(u[0], u[1]))), mul(pt(p[1][1]), sqr(u[1])))
}

/// Estimates the region of attraction of the origin of $\dot x = f(x)$ in the window.
///
/// `p`: the quadratic form, or `None` for the solution of $A^TP + PA = -I$ with $A$ the
/// Jacobian at the origin (which must then be proved Hurwitz, [`crate::certify`]).
///
/// # Errors
/// [`LyapunovError::Invalid`] when the origin is not an equilibrium, is not proved
/// asymptotically stable by its linearisation (without a given `p`), when a given `p` is not
/// symmetric and proved positive definite, or for a window that does not contain the origin.
pub fn roa(
    f: [&Function; 2],
    p: Option<[[f64; 2]; 2]>,
    x1: [f64; 2],
    x2: [f64; 2],
) -> Result<RoaEstimate, LyapunovError> {
    let z = [pt(0.0), pt(0.0), pt(0.0)];
    let at0 = [ieval(f[0].expr(), &z), ieval(f[1].expr(), &z)];
    if at0.iter().any(|v| v.is_nan() || v.lo > 0.0 || v.hi < 0.0) {
        return Err(LyapunovError::Invalid {
            field: "system",
            reason: format!(
                "the origin is not an equilibrium (f(0) = ({}, {}))",
                f[0].eval(&[0.0, 0.0, 0.0]),
                f[1].eval(&[0.0, 0.0, 0.0])
            ),
        });
    }
    if !(x1[0] < 0.0 && x1[1] > 0.0 && x2[0] < 0.0 && x2[1] > 0.0) {
        return Err(LyapunovError::Invalid {
            field: "window",
            reason: "must contain the origin in its interior".into(),
        });
    }
    let p = match p {
        Some(p) => {
            let m = DMatrix::from_row_slice(2, 2, &[p[0][0], p[0][1], p[1][0], p[1][1]]);
            if p[0][1] != p[1][0] || certify_pd(&m) != Some(true) {
                return Err(LyapunovError::Invalid {
                    field: "lyapunov.p",
                    reason: "must be symmetric and positive definite (proved at rounding level)".into(),
                });
            }
            p
        }
        None => {
            // The Jacobian at the origin from the exact derivative trees (midpoints of their
            // enclosures at 0, which are points for the usual systems).
            let jac = |i: usize, j: usize| rigor::mid(ieval(&rigor::deriv(f[i].expr(), j), &z));
            let a = DMatrix::from_row_slice(2, 2, &[jac(0, 0), jac(0, 1), jac(1, 0), jac(1, 1)]);
            if a.iter().any(|v| !v.is_finite()) {
                return Err(LyapunovError::Invalid {
                    field: "system",
                    reason: "the Jacobian at the origin is not finite".into(),
                });
            }
            let s = solve_continuous_certified(&a, &DMatrix::identity(2, 2)).map_err(|e| LyapunovError::Invalid {
                field: "system",
                reason: format!("the origin is not asymptotically stable by its linearisation ({e})"),
            })?;
            match s.certificate.hurwitz {
                Some(true) => {}
                Some(false) => {
                    return Err(LyapunovError::Invalid {
                        field: "system",
                        reason: "the origin is not asymptotically stable by its linearisation (A is not Hurwitz)"
                            .to_string(),
                    })
                }
                None => {
                    return Err(LyapunovError::Invalid {
                        field: "system",
                        reason: format!(
                            "the linearisation at the origin is not proved Hurwitz ({}); give [lyapunov] p",
                            s.certificate.method
                        ),
                    })
                }
            }
            let sp = &s.solution.p;
            let p = [[sp[(0, 0)], sp[(0, 1)]], [sp[(1, 0)], sp[(1, 1)]]];
            if certify_pd(sp) != Some(true) || p[0][1] != p[1][0] {
                return Err(LyapunovError::Invalid {
                    field: "system",
                    reason: "the computed P of the linearisation is not proved positive definite; give [lyapunov] p"
                        .into(),
                });
            }
            p
        }
    };
    let v = quad(p);
    let vd = rigor::vdot_exact(v.expr(), [f[0].expr(), f[1].expr()]);
    let prover = Prover::new(&vd);
    let det = sub(mul(pt(p[0][0]), pt(p[1][1])), sqr(pt(p[0][1])));
    // Window: min of V on the lines x1 = a is a^2 det/p22, on x2 = b it is b^2 det/p11; the
    // lower end of the enclosure is a level {V <= c} provably inside the window.
    let edge = |a: f64, q: f64| div(mul(sqr(pt(a)), det), pt(q)).lo;
    let window_c = edge(x1[0], p[1][1]).min(edge(x1[1], p[1][1])).min(edge(x2[0], p[0][0])).min(edge(x2[1], p[0][0]));
    let candidate = ray_candidate(&prover, p, window_c);
    let (mut c, limited_by) =
        if candidate < window_c { (candidate * (1.0 - 1e-4), LimitedBy::Vdot) } else { (window_c, LimitedBy::Window) };
    let provable = prover.handles_origin();
    let vdf = Function::from_expr(vd.clone(), &VARS);
    let mut boxes = 0;
    let mut total = 0usize;
    let mut certified = false;
    let mut origin_undecided = false;
    for _ in 0..80 {
        if !(c > 0.0) || total > MAX_TOTAL_BOXES {
            break;
        }
        let (outcome, nb) =
            if provable { prove(&prover, p, det, c) } else { (Outcome::Undecided { at_origin: false }, 0) };
        boxes = nb;
        total += nb;
        match outcome {
            Outcome::Proved => {
                certified = true;
                break;
            }
            Outcome::Counterexample(x) => {
                // {V <= c} contains a point with dV/dt >= 0: c must be below V(x).
                let vx = quad_iv(p, [pt(x[0]), pt(x[1])]).lo;
                c = (c * (1.0 - 2e-3)).min(vx * (1.0 - 1e-3));
                continue;
            }
            Outcome::Undecided { at_origin } => {
                if at_origin {
                    // Backing off does not change the sign question next to the origin.
                    origin_undecided = true;
                    break;
                }
            }
        }
        if !provable && sampled(&vdf, p, c) {
            break;
        }
        c *= 1.0 - 2e-3;
    }
    if !certified && provable {
        c = 0.0;
    }
    let method = if certified || provable {
        if certified {
            format!("V = x'Px; candidate c by a ray search (upper estimate), then {{V <= c}} in {{dV/dt < 0}} proved by interval branch and bound over {boxes} boxes")
        } else {
            if origin_undecided {
                "V = x'Px; the interval proof cannot decide the sign of dV/dt next to the origin: no certified estimate (c = 0)".to_string()
            } else {
                "V = x'Px; the interval proof failed at every level tried: no certified estimate (c = 0)".to_string()
            }
        }
    } else {
        "V = x'Px; candidate c by a ray search, backed off until a dense sampling of {V <= c} found dV/dt < 0 (not a proof: the sign of dV/dt near the origin cannot be decided for this system)".to_string()
    };
    Ok(RoaEstimate { p, c, limited_by, certified, candidate, window_c, boxes, method })
}

/// Bound on the boxes of all proof attempts together.
const MAX_TOTAL_BOXES: usize = 4_000_000;

/// The smallest $V$ at the first point along each of 720 rays where $\dot V \ge 0$ is proved,
/// refined by bisection in $r$ and golden-section search in the angle; capped at `cap`.
fn ray_candidate(prover: &Prover, p: [[f64; 2]; 2], cap: f64) -> f64 {
    let first_nonneg = |th: f64| -> f64 {
        let d = [th.cos(), th.sin()];
        let vv = p[0][0] * d[0] * d[0] + 2.0 * p[0][1] * d[0] * d[1] + p[1][1] * d[1] * d[1];
        let rmax = (cap / vv).sqrt();
        let g = |r: f64| prover.certainly_nonnegative_on_ray(r, d);
        let n = 400;
        let mut prev = rmax * 1e-6;
        for k in 1..=n {
            let r = rmax * k as f64 / n as f64;
            if g(r) {
                let (mut lo, mut hi) = (prev, r);
                for _ in 0..60 {
                    let m = 0.5 * (lo + hi);
                    if !g(m) {
                        lo = m;
                    } else {
                        hi = m;
                    }
                }
                return vv * hi * hi;
            }
            prev = r;
        }
        f64::INFINITY
    };
    let n = 720;
    let vals: Vec<f64> = (0..n).map(|k| first_nonneg(2.0 * std::f64::consts::PI * k as f64 / n as f64)).collect();
    let (i, best) = vals.iter().enumerate().fold((0, f64::INFINITY), |a, (i, v)| if *v < a.1 { (i, *v) } else { a });
    if !best.is_finite() {
        return f64::INFINITY;
    }
    let step = 2.0 * std::f64::consts::PI / n as f64;
    let (mut a, mut b) = ((i as f64 - 1.0) * step, (i as f64 + 1.0) * step);
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let mut best = best;
    for _ in 0..60 {
        let c1 = b - r * (b - a);
        let c2 = a + r * (b - a);
        let (f1, f2) = (first_nonneg(c1), first_nonneg(c2));
        best = best.min(f1).min(f2);
        if f1 < f2 {
            b = c2;
        } else {
            a = c1;
        }
    }
    best
}

/// Interval branch and bound: $\dot V < 0$ on $\\{V \le c\\}\setminus\\{0\\}$, at most 400 000
/// boxes. Returns the outcome and the number of boxes examined.
fn prove(prover: &Prover, p: [[f64; 2]; 2], det: Interval, c: f64) -> (Outcome, usize) {
    // The level set lies in |x1| <= sqrt(c p22/det), |x2| <= sqrt(c p11/det) (upper bounds).
    let half = |q: f64| apply(div(mul(pt(c), pt(q)), det), Func::Sqrt).hi;
    let smax = half(p[1][1]).max(half(p[0][0]));
    let keep = |s: Interval, u: [Interval; 2], _x: [Interval; 2]| mul(sqr(s), quad_iv(p, u)).lo <= c;
    let inside = |x: [f64; 2]| quad_iv(p, [pt(x[0]), pt(x[1])]).hi <= c;
    prover.run(smax, keep, inside, 400_000)
}

/// Dense sampling of $\\{V \le c\\}$ (polar grid, 720 angles x 400 radii).
fn sampled(vd: &Function, p: [[f64; 2]; 2], c: f64) -> bool {
    for k in 0..720 {
        let th = 2.0 * std::f64::consts::PI * k as f64 / 720.0;
        let d = [th.cos(), th.sin()];
        let vv = p[0][0] * d[0] * d[0] + 2.0 * p[0][1] * d[0] * d[1] + p[1][1] * d[1] * d[1];
        let rmax = (c / vv).sqrt();
        for j in 1..=400 {
            let r = rmax * j as f64 / 400.0;
            if !(vd.eval(&[r * d[0], r * d[1], 0.0]) < 0.0) {
                return false;
            }
        }
    }
    true
}
