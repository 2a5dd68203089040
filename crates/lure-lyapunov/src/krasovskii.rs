//! Krasovskii's method: $V = f^TPf$ with $\dot V = f^T(J^TP + PJ)f$, so the origin is
//! asymptotically stable on a region where $J^TP + PJ$ is negative definite (Krasovskii 1959;
//! Khalil, *Nonlinear Systems*, Exercise 4.x; the chapter names $V = f^Tf$).
//!
//! The test is decided on the region by interval branch and bound: on a box the symmetric
//! interval matrix $M = J^TP + PJ$ is negative definite when $m_{11}^{hi} < 0$, $m_{22}^{hi} < 0$ and
//! $m_{11}^{hi}m_{22}^{hi} > \max m_{12}^2$; boxes that fail are bisected, to a depth bound.

use crate::definite::certify_pd;
use crate::error::LyapunovError;
use crate::rigor::{add, deriv, ieval, mul, pt, sqr, sub};
use lure_expr::{Expr, Function, Interval};
use nalgebra::DMatrix;

/// The verdict of Krasovskii's test on a box.
#[derive(Debug, Clone, PartialEq)]
pub struct KrasovskiiVerdict {
    /// $J^TP + PJ$ proved negative definite on the whole box.
    pub certified: bool,
    /// A point where $J^TP + PJ$ is proved not negative definite (a diagonal entry $\ge 0$ or
    /// the determinant $\le 0$ at that point, by interval evaluation), if one was found.
    pub counterexample: Option<[f64; 2]>,
    /// Boxes examined.
    pub boxes: usize,
}

/// $M = J^TP + PJ$ over a box, $(J^TP)_{ik} = \sum_l J_{li}P_{lk}$.
fn m_of(j: &[[Expr; 2]; 2], p: [[f64; 2]; 2], arg: &[Interval; 3]) -> [[Interval; 2]; 2] {
    let jv: Vec<Vec<Interval>> = j.iter().map(|r| r.iter().map(|e| ieval(e, arg)).collect()).collect();
    let mut m = [[pt(0.0); 2]; 2];
    for i in 0..2 {
        for k in 0..2 {
            let mut s = pt(0.0);
            for l in 0..2 {
                s = add(s, add(mul(jv[l][i], pt(p[l][k])), mul(pt(p[i][l]), jv[l][k])));
            }
            m[i][k] = s;
        }
    }
    m
}

/// Runs Krasovskii's test for $\dot x = f(x)$ with the given $P$ (symmetric positive definite)
/// on the box `x1 × x2`. The Jacobian is differentiated exactly ([`crate::rigor::deriv`]).
///
/// # Errors
/// [`LyapunovError::Invalid`] for an inverted box or a $P$ that is not symmetric and proved
/// positive definite.
pub fn krasovskii(
    f: [&Function; 2],
    p: [[f64; 2]; 2],
    x1: [f64; 2],
    x2: [f64; 2],
) -> Result<KrasovskiiVerdict, LyapunovError> {
    if !(x1[0] < x1[1] && x2[0] < x2[1]) {
        return Err(LyapunovError::Invalid { field: "window", reason: "must be [min, max] with min < max".into() });
    }
    let pm = DMatrix::from_row_slice(2, 2, &[p[0][0], p[0][1], p[1][0], p[1][1]]);
    if p[0][1] != p[1][0] || certify_pd(&pm) != Some(true) {
        return Err(LyapunovError::Invalid { field: "p", reason: "must be symmetric positive definite".into() });
    }
    let d = |i: usize, k: usize| deriv(f[i].expr(), k);
    let j = [[d(0, 0), d(0, 1)], [d(1, 0), d(1, 1)]];
    let t0 = pt(0.0);
    let mut stack = vec![[Interval::new(x1[0], x1[1]), Interval::new(x2[0], x2[1])]];
    let min_w = 1e-6 * ((x1[1] - x1[0]) + (x2[1] - x2[0]));
    let mut boxes = 0;
    let mut proved = true;
    while let Some(b) = stack.pop() {
        boxes += 1;
        if boxes > 200_000 {
            return Ok(KrasovskiiVerdict { certified: false, counterexample: None, boxes });
        }
        let m = m_of(&j, p, &[b[0], b[1], t0]);
        let off = m[0][1].hull(m[1][0]);
        if crate::definite::interval_negative_definite(m[0][0], off, m[1][1]) {
            continue;
        }
        let (w0, w1) = (b[0].width(), b[1].width());
        if w0.max(w1) < min_w {
            // A counterexample only when proved at the box's centre.
            let c = [0.5 * (b[0].lo + b[0].hi), 0.5 * (b[1].lo + b[1].hi)];
            let mc = m_of(&j, p, &[pt(c[0]), pt(c[1]), t0]);
            let det = sub(mul(mc[0][0], mc[1][1]), sqr(mc[0][1].hull(mc[1][0])));
            if mc[0][0].lo >= 0.0 || mc[1][1].lo >= 0.0 || det.hi <= 0.0 {
                return Ok(KrasovskiiVerdict { certified: false, counterexample: Some(c), boxes });
            }
            proved = false;
            continue;
        }
        stack.extend(lure_expr::bisect(b));
    }
    Ok(KrasovskiiVerdict { certified: proved, counterexample: None, boxes })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(s: &str) -> Function {
        Function::parse(s, &["x1", "x2", "t"]).unwrap()
    }

    #[test]
    fn a_textbook_system() {
        // A classic Krasovskii example, x1' = -6 x1 + 2 x2, x2' = 2 x1 - 6 x2 - 2 x2^3: with P = I,
        // J + J^T = [[-12, 4], [4, -12 - 12 x2^2]] is negative definite everywhere.
        let v = krasovskii(
            [&f("-6*x1 + 2*x2"), &f("2*x1 - 6*x2 - 2*x2^3")],
            [[1.0, 0.0], [0.0, 1.0]],
            [-5.0, 5.0],
            [-5.0, 5.0],
        )
        .unwrap();
        assert!(v.certified, "{v:?}");
        // The pendulum with P = I fails (J + J^T has a positive eigenvalue).
        let v =
            krasovskii([&f("x2"), &f("-x2 - 10*sin(x1)")], [[1.0, 0.0], [0.0, 1.0]], [-1.0, 1.0], [-1.0, 1.0]).unwrap();
        assert!(!v.certified);
        let c = v.counterexample.unwrap();
        assert!(c[0].abs() <= 1.0 && c[1].abs() <= 1.0);
    }
}
