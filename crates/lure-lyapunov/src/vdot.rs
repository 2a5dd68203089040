//! $\dot V = \nabla V\cdot f$ along a planar system, and its sign on a region.
//!
//! [`vdot()`] forms the derivative symbolically and simplifies it (for display and fast
//! evaluation); [`vdot_exact`] forms the same derivative without inexact constant folding, for
//! the certified checks. [`check_negative`] decides the sign of a given $\dot V$ on a box minus
//! the origin:
//!
//! 1. a $201\times201$ grid of the box is sampled and the largest samples are climbed by a
//!    bounded gradient ascent; every point where the floating-point $\dot V$ is $\ge 0$ is a
//!    *candidate*, and is reported as a counterexample only when $\dot V \ge 0$ there is
//!    **proved** by interval evaluation with outward rounding ([`crate::rigor`]) — a value such
//!    as $\mathrm{fl}(\dot V) = 0$ produced by cancellation is not a counterexample;
//! 2. otherwise $\dot V < 0$ on the box minus the origin is attempted as a **proof** by interval
//!    branch and bound ([`crate::prover`]), which may also find a certified counterexample.
//!
//! `negative_definite` is true only when proved; a run that neither proves nor refutes is
//! reported as undecided (`certified = false`).

use crate::error::LyapunovError;
use crate::prover::{Outcome, Prover};
use crate::rigor;
use lure_expr::{Expr, Function};

/// The variables of planar systems.
pub const VARS: [&str; 3] = ["x1", "x2", "t"];

/// $\dot V = \partial_1 V f_1 + \partial_2 V f_2$, simplified (constants folded in floating point:
/// for display and evaluation).
pub fn vdot(v: &Function, f: [&Function; 2]) -> Function {
    let e = Expr::Add(
        Box::new(Expr::Mul(Box::new(v.derivative(0).expr().clone()), Box::new(f[0].expr().clone()))),
        Box::new(Expr::Mul(Box::new(v.derivative(1).expr().clone()), Box::new(f[1].expr().clone()))),
    )
    .simplify();
    Function::from_expr(e, &VARS)
}

/// $\dot V$ as a tree that denotes exactly $\nabla V\cdot f$ for the given trees (constants folded
/// only when exact), for [`check_negative`] and proofs.
pub fn vdot_exact(v: &Function, f: [&Function; 2]) -> Function {
    Function::from_expr(rigor::vdot_exact(v.expr(), [f[0].expr(), f[1].expr()]), &VARS)
}

/// The verdict of a sign check.
#[derive(Debug, Clone, PartialEq)]
pub struct SignCheck {
    /// $\dot V < 0$ on the box minus the origin, **proved** (false when refuted or undecided).
    pub negative_definite: bool,
    /// A point $x \ne 0$ of the box where $\dot V(x) \ge 0$ is proved, if one was found.
    pub counterexample: Option<[f64; 2]>,
    /// Whether the verdict is proved either way (a proof, or a certified counterexample).
    pub certified: bool,
    /// A point where the floating-point $\dot V$ was $\ge 0$ but its sign could not be
    /// certified (reported only when there is no verdict).
    pub uncertain_point: Option<[f64; 2]>,
    /// The largest floating-point $\dot V$ found by sampling away from the origin.
    pub max_vdot: f64,
    /// Boxes examined by the branch and bound (0 if it was not needed).
    pub boxes: usize,
    /// How the verdict was reached.
    pub method: String,
}

/// Most candidate points certified before the proof is attempted.
const MAX_CANDIDATES: usize = 2000;
/// Box bound of the proof.
const MAX_BOXES: usize = 400_000;

/// Checks the sign of `vd` (variables $x_1, x_2, t$; proofs cover all $t \ge 0$, samples are
/// taken at $t = 0$) on the box `x1 × x2` minus the origin. The samples avoid a ball of radius
/// $10^{-6}$ times the box's size around the origin; the proof does not.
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
    let prover = Prover::new(vd.expr());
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
    let max_vdot = samples.first().map(|s| s.0).unwrap_or(f64::NEG_INFINITY);
    // Candidates: the samples with fl(dV/dt) >= 0, then the end points of the ascents.
    let mut candidates: Vec<[f64; 2]> =
        samples.iter().take_while(|s| s.0 >= 0.0).take(MAX_CANDIDATES).map(|s| s.1).collect();
    let g = [vd.derivative(0), vd.derivative(1)];
    let mut best = max_vdot;
    for &(v0, p0) in samples.iter().take(20) {
        if v0 >= 0.0 {
            continue;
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
        best = best.max(v);
        if v >= 0.0 {
            candidates.push(p);
        }
    }
    let max_vdot = best;
    let uncertain = candidates.first().copied();
    if let Some(&p) = candidates.iter().find(|p| (p[0] != 0.0 || p[1] != 0.0) && prover.certify_nonnegative(**p)) {
        return Ok(SignCheck {
            negative_definite: false,
            counterexample: Some(p),
            certified: true,
            uncertain_point: None,
            max_vdot,
            boxes: 0,
            method: "sampling (201x201 grid) plus local maximisation found the point; dV/dt >= 0 there proved by interval evaluation".into(),
        });
    }
    // The proof over the box minus the origin.
    let smax = [x1[0], x1[1], x2[0], x2[1]].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let keep = |_s: lure_expr::Interval, _u: [lure_expr::Interval; 2], x: [lure_expr::Interval; 2]| {
        !(x[0].lo > x1[1] || x[0].hi < x1[0] || x[1].lo > x2[1] || x[1].hi < x2[0])
    };
    let inside = |p: [f64; 2]| p[0] >= x1[0] && p[0] <= x1[1] && p[1] >= x2[0] && p[1] <= x2[1];
    let (outcome, boxes) = prover.run(smax, keep, inside, MAX_BOXES);
    Ok(match outcome {
        Outcome::Proved => SignCheck {
            negative_definite: true,
            counterexample: None,
            certified: true,
            uncertain_point: None,
            max_vdot,
            boxes,
            method: format!("dV/dt < 0 on the window minus the origin proved by interval branch and bound over {boxes} boxes"),
        },
        Outcome::Counterexample(p) => SignCheck {
            negative_definite: false,
            counterexample: Some(p),
            certified: true,
            uncertain_point: None,
            max_vdot,
            boxes,
            method: format!("interval branch and bound ({boxes} boxes) found the point; dV/dt >= 0 there proved by interval evaluation"),
        },
        Outcome::Undecided { .. } => SignCheck {
            negative_definite: false,
            counterexample: None,
            certified: false,
            uncertain_point: uncertain,
            max_vdot,
            boxes,
            method: format!(
                "undecided: no certified counterexample found (sampling, local maximisation) and no proof (interval branch and bound, {boxes} boxes{})",
                if prover.handles_origin() { "" } else { "; the sign near the origin cannot be decided for this dV/dt" }
            ),
        },
    })
}
