//! $\dot V = \nabla V\cdot f$ along a planar system, and its sign on a region.
//!
//! The derivative is formed symbolically. Its sign is checked by sampling a $201\times201$
//! grid of the region and then climbing from the largest samples with a bounded gradient
//! ascent on $\dot V$ — which can find a counterexample but cannot prove there is none: the
//! verdict `negative_definite = true` from sampling is evidence, not proof
//! ([`crate::roa()`] gives certified answers by interval arithmetic).

use crate::error::LyapunovError;
use lure_expr::{Expr, Function};

/// The variables of planar systems.
pub const VARS: [&str; 3] = ["x1", "x2", "t"];

/// $\dot V = \partial_1 V f_1 + \partial_2 V f_2$, simplified.
pub fn vdot(v: &Function, f: [&Function; 2]) -> Function {
    let e = Expr::Add(
        Box::new(Expr::Mul(Box::new(v.derivative(0).expr().clone()), Box::new(f[0].expr().clone()))),
        Box::new(Expr::Mul(Box::new(v.derivative(1).expr().clone()), Box::new(f[1].expr().clone()))),
    )
    .simplify();
    Function::from_expr(e, &VARS)
}

/// The verdict of a sampled sign check.
#[derive(Debug, Clone, PartialEq)]
pub struct SignCheck {
    /// No point with $\dot V \ge 0$, $x \ne 0$ was found.
    pub negative_definite: bool,
    /// A point $x \ne 0$ with $\dot V(x) \ge 0$, if one was found.
    pub counterexample: Option<[f64; 2]>,
    /// The largest $\dot V$ found away from the origin.
    pub max_vdot: f64,
}

/// Checks the sign of `vd` on the box `x1 × x2`, away from a ball of radius $10^{-6}$ times the
/// box's size around the origin.
///
/// # Errors
/// [`LyapunovError::Invalid`] for an empty or inverted box.
pub fn check_negative(vd: &Function, x1: [f64; 2], x2: [f64; 2]) -> Result<SignCheck, LyapunovError> {
    if !(x1[0] < x1[1] && x2[0] < x2[1] && [x1[0], x1[1], x2[0], x2[1]].iter().all(|v| v.is_finite())) {
        return Err(LyapunovError::Invalid {
            field: "window",
            reason: "must be finite [min, max] ranges with min < max".into(),
        });
    }
    let size = (x1[1] - x1[0]).hypot(x2[1] - x2[0]);
    let r0 = 1e-6 * size;
    let n = 201;
    let mut samples: Vec<(f64, [f64; 2])> = Vec::with_capacity(n * n);
    for i in 0..n {
        for j in 0..n {
            let p = [
                x1[0] + (x1[1] - x1[0]) * i as f64 / (n - 1) as f64,
                x2[0] + (x2[1] - x2[0]) * j as f64 / (n - 1) as f64,
            ];
            if p[0].hypot(p[1]) < r0 {
                continue;
            }
            let v = vd.eval(&[p[0], p[1], 0.0]);
            samples.push((if v.is_nan() { f64::INFINITY } else { v }, p));
        }
    }
    samples.sort_by(|a, b| b.0.total_cmp(&a.0));
    let g = [vd.derivative(0), vd.derivative(1)];
    let mut best = samples.first().copied().unwrap_or((f64::NEG_INFINITY, [0.0, 0.0]));
    for &(v0, p0) in samples.iter().take(20) {
        if v0 >= 0.0 {
            best = (v0, p0);
            break;
        }
        // Bounded gradient ascent with step halving, inside the box and away from 0.
        let (mut v, mut p) = (v0, p0);
        let mut step = 0.01 * size;
        for _ in 0..200 {
            let d = [g[0].eval(&[p[0], p[1], 0.0]), g[1].eval(&[p[0], p[1], 0.0])];
            let dn = d[0].hypot(d[1]);
            if !(dn > 0.0) || step < 1e-12 * size {
                break;
            }
            let q = [(p[0] + step * d[0] / dn).clamp(x1[0], x1[1]), (p[1] + step * d[1] / dn).clamp(x2[0], x2[1])];
            let vq = vd.eval(&[q[0], q[1], 0.0]);
            if vq > v && q[0].hypot(q[1]) >= r0 {
                v = vq;
                p = q;
                step *= 1.5;
            } else {
                step *= 0.5;
            }
            if v >= 0.0 {
                break;
            }
        }
        if v > best.0 {
            best = (v, p);
        }
        if best.0 >= 0.0 {
            break;
        }
    }
    let negative = best.0 < 0.0;
    Ok(SignCheck { negative_definite: negative, counterexample: (!negative).then_some(best.1), max_vdot: best.0 })
}
