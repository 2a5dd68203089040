//! Region-of-attraction estimates $\{V \le c\}$ for planar systems with $V = x^TPx$.
//!
//! The true bound is $c^* = \min\{V(x) : \dot V(x) = 0,\ x \ne 0\}$ (and the level set must fit
//! in the window). A search along rays approaches $c^*$ from above, so its result is only a
//! candidate; the inclusion $\{V \le c\} \subset \{\dot V < 0\} \cup \{0\}$ is then **proved** by
//! branch and bound with interval arithmetic (outward-rounded, `lure-expr`): a box is discarded
//! when $V > c$ on it, accepted when $\dot V < 0$ on it, and otherwise bisected. Boxes near the
//! origin, where $\dot V \to 0$, are accepted by the second-order mean-value form: since
//! $\dot V(0) = 0$ and $\nabla\dot V(0) = 0$, $\dot V(x) = \tfrac12 x^T H(\xi) x$ for some $\xi$ on the
//! segment $[0, x]$, so an interval Hessian $H$ that is negative definite on the hull of the box
//! and the origin proves $\dot V < 0$ there (for smooth systems). When the proof fails, $c$ is
//! backed off and the proof repeated. The estimate is planar.

use crate::definite::definiteness;
use crate::equation::solve_continuous;
use crate::error::LyapunovError;
use crate::vdot::{vdot, VARS};
use lure_expr::{Expr, Function, Interval};
use nalgebra::DMatrix;

/// Which constraint binds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LimitedBy {
    /// $\{V \le c\}$ touches $\{\dot V \ge 0\}$.
    Vdot,
    /// $\{V \le c\}$ touches the window's edge.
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
    /// The largest $c$ allowed by the window.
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

/// Estimates the region of attraction of the origin of $\dot x = f(x)$ in the window.
///
/// `p`: the quadratic form, or `None` for the solution of $A^TP + PA = -I$ with $A$ the
/// Jacobian at the origin.
///
/// # Errors
/// [`LyapunovError::Invalid`] when the origin is not an equilibrium, is not asymptotically
/// stable by its linearisation (without a given `p`), when a given `p` is not symmetric
/// positive definite, or for a window that does not contain the origin.
pub fn roa(
    f: [&Function; 2],
    p: Option<[[f64; 2]; 2]>,
    x1: [f64; 2],
    x2: [f64; 2],
) -> Result<RoaEstimate, LyapunovError> {
    let at0 = [f[0].eval(&[0.0, 0.0, 0.0]), f[1].eval(&[0.0, 0.0, 0.0])];
    if !(at0[0].abs() <= 1e-12 && at0[1].abs() <= 1e-12) {
        return Err(LyapunovError::Invalid {
            field: "system",
            reason: format!("the origin is not an equilibrium (f(0) = ({}, {}))", at0[0], at0[1]),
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
            if (p[0][1] - p[1][0]).abs() > 1e-12 * m.amax() || !definiteness(&m)?.positive_definite {
                return Err(LyapunovError::Invalid {
                    field: "lyapunov.p",
                    reason: "must be symmetric positive definite".into(),
                });
            }
            p
        }
        None => {
            let z = [0.0, 0.0, 0.0];
            let a = DMatrix::from_row_slice(
                2,
                2,
                &[
                    f[0].derivative(0).eval(&z),
                    f[0].derivative(1).eval(&z),
                    f[1].derivative(0).eval(&z),
                    f[1].derivative(1).eval(&z),
                ],
            );
            let s = solve_continuous(&a, &DMatrix::identity(2, 2)).map_err(|e| LyapunovError::Invalid {
                field: "system",
                reason: format!("the origin is not asymptotically stable by its linearisation ({e})"),
            })?;
            if !s.a_stable {
                return Err(LyapunovError::Invalid {
                    field: "system",
                    reason: "the origin is not asymptotically stable by its linearisation (A is not Hurwitz)".into(),
                });
            }
            [[s.p[(0, 0)], s.p[(0, 1)]], [s.p[(1, 0)], s.p[(1, 1)]]]
        }
    };
    let v = quad(p);
    let vd = vdot(&v, f);
    let det = p[0][0] * p[1][1] - p[0][1] * p[0][1];
    // Window: min of V on the lines x1 = a is a^2 det/p22, on x2 = b it is b^2 det/p11.
    let window_c =
        (x1[0].powi(2).min(x1[1].powi(2)) * det / p[1][1]).min(x2[0].powi(2).min(x2[1].powi(2)) * det / p[0][0]);
    let candidate = ray_candidate(&vd, p, window_c);
    let (mut c, limited_by) =
        if candidate < window_c { (candidate * (1.0 - 1e-4), LimitedBy::Vdot) } else { (window_c, LimitedBy::Window) };
    let smooth = f[0].is_smooth() && f[1].is_smooth();
    let hess = [vd.derivative(0).derivative(0), vd.derivative(0).derivative(1), vd.derivative(1).derivative(1)];
    let mut boxes = 0;
    let mut certified = false;
    for _ in 0..80 {
        let (ok, nb) = if smooth { prove(&v, &vd, &hess, p, c) } else { (false, 0) };
        boxes = nb;
        if ok {
            certified = true;
            break;
        }
        if !smooth && sampled(&v, &vd, p, c) {
            break;
        }
        c *= 1.0 - 2e-3;
    }
    if !certified && smooth {
        c = 0.0;
    }
    let method = if certified || smooth {
        if certified {
            format!("V = x'Px; candidate c by a ray search (upper estimate), then {{V <= c}} in {{dV/dt < 0}} proved by interval branch and bound over {boxes} boxes")
        } else {
            "V = x'Px; the interval proof failed at every level tried: no certified estimate (c = 0)".to_string()
        }
    } else {
        "V = x'Px; candidate c by a ray search, backed off until a dense sampling of {V <= c} found dV/dt < 0 (not a proof: the system is not smooth)".to_string()
    };
    Ok(RoaEstimate { p, c, limited_by, certified, candidate, window_c, boxes, method })
}

/// The smallest $V$ at the first point along each of 720 rays where $\dot V \ge 0$, refined by
/// bisection in $r$ and golden-section search in the angle; capped at `cap`.
fn ray_candidate(vd: &Function, p: [[f64; 2]; 2], cap: f64) -> f64 {
    let first_nonneg = |th: f64| -> f64 {
        let d = [th.cos(), th.sin()];
        let vv = p[0][0] * d[0] * d[0] + 2.0 * p[0][1] * d[0] * d[1] + p[1][1] * d[1] * d[1];
        let rmax = (cap / vv).sqrt();
        let g = |r: f64| vd.eval(&[r * d[0], r * d[1], 0.0]);
        let n = 400;
        let mut prev = rmax * 1e-6;
        for k in 1..=n {
            let r = rmax * k as f64 / n as f64;
            if !(g(r) < 0.0) {
                let (mut lo, mut hi) = (prev, r);
                for _ in 0..60 {
                    let m = 0.5 * (lo + hi);
                    if g(m) < 0.0 {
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

/// Interval branch and bound: $\dot V < 0$ on $\{V \le c\}\setminus\{0\}$. Returns the verdict and
/// the number of boxes examined (at most 400 000).
fn prove(v: &Function, vd: &Function, hess: &[Function; 3], p: [[f64; 2]; 2], c: f64) -> (bool, usize) {
    let det = p[0][0] * p[1][1] - p[0][1] * p[0][1];
    let b1 = (c * p[1][1] / det).sqrt() * (1.0 + 1e-9);
    let b2 = (c * p[0][0] / det).sqrt() * (1.0 + 1e-9);
    let mut stack = vec![[Interval::new(-b1, b1), Interval::new(-b2, b2)]];
    let min_w = 1e-9 * (b1 + b2);
    let near = 0.5 * (b1.min(b2));
    let mut count = 0usize;
    let t0 = Interval::point(0.0);
    while let Some(bx) = stack.pop() {
        count += 1;
        if count > 400_000 {
            return (false, count);
        }
        let arg = [bx[0], bx[1], t0];
        if v.expr().eval_interval(&arg).lo > c {
            continue;
        }
        let contains_origin = bx[0].contains(0.0) && bx[1].contains(0.0);
        if !contains_origin && vd.expr().eval_interval(&arg).hi < 0.0 {
            continue;
        }
        let far = bx[0].lo.abs().max(bx[0].hi.abs()).hypot(bx[1].lo.abs().max(bx[1].hi.abs()));
        if far <= near {
            // Mean-value (Taylor) form on the hull of the box and the origin.
            let hull = [bx[0].hull(t0), bx[1].hull(t0), t0];
            let h11 = hess[0].expr().eval_interval(&hull);
            let h12 = hess[1].expr().eval_interval(&hull);
            let h22 = hess[2].expr().eval_interval(&hull);
            if crate::definite::interval_negative_definite(h11, h12, h22) {
                continue;
            }
        }
        let (w0, w1) = (bx[0].width(), bx[1].width());
        if w0.max(w1) < min_w {
            return (false, count);
        }
        stack.extend(lure_expr::bisect(bx));
    }
    (true, count)
}

/// Dense sampling of $\{V \le c\}$ (polar grid, 720 angles x 400 radii).
fn sampled(_v: &Function, vd: &Function, p: [[f64; 2]; 2], c: f64) -> bool {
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
