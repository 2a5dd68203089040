//! Krasovskii's method: $V = f^TPf$ with $\dot V = f^T(J^TP + PJ)f$, so the origin is
//! asymptotically stable on a region where $J^TP + PJ$ is negative definite (Krasovskii 1959;
//! Khalil, *Nonlinear Systems*, Exercise 4.x; the chapter names $V = f^Tf$).
//!
//! The test is decided on the region by interval branch and bound: on a box the symmetric
//! interval matrix $M = J^TP + PJ$ is negative definite when $m_{11}^{hi} < 0$, $m_{22}^{hi} < 0$ and
//! $m_{11}^{hi}m_{22}^{hi} > \max m_{12}^2$; boxes that fail are bisected, to a depth bound.

use crate::error::LyapunovError;
use lure_expr::{Function, Interval};

/// The verdict of Krasovskii's test on a box.
#[derive(Debug, Clone, PartialEq)]
pub struct KrasovskiiVerdict {
    /// $J^TP + PJ$ proved negative definite on the whole box.
    pub certified: bool,
    /// A point where it is not negative definite (sampled at the centre of a failing box that
    /// reached the resolution limit), if found.
    pub counterexample: Option<[f64; 2]>,
    /// Boxes examined.
    pub boxes: usize,
}

/// Runs Krasovskii's test for $\dot x = f(x)$ with the given $P$ (symmetric positive definite)
/// on the box `x1 × x2`.
///
/// # Errors
/// [`LyapunovError::Invalid`] for an inverted box or a $P$ that is not symmetric positive
/// definite.
pub fn krasovskii(
    f: [&Function; 2],
    p: [[f64; 2]; 2],
    x1: [f64; 2],
    x2: [f64; 2],
) -> Result<KrasovskiiVerdict, LyapunovError> {
    if !(x1[0] < x1[1] && x2[0] < x2[1]) {
        return Err(LyapunovError::Invalid { field: "window", reason: "must be [min, max] with min < max".into() });
    }
    if p[0][1] != p[1][0] || !(p[0][0] > 0.0 && p[0][0] * p[1][1] - p[0][1] * p[0][1] > 0.0) {
        return Err(LyapunovError::Invalid { field: "p", reason: "must be symmetric positive definite".into() });
    }
    let j = [[f[0].derivative(0), f[0].derivative(1)], [f[1].derivative(0), f[1].derivative(1)]];
    let t0 = Interval::point(0.0);
    let pi = |a: f64| Interval::point(a);
    let mut stack = vec![[Interval::new(x1[0], x1[1]), Interval::new(x2[0], x2[1])]];
    let min_w = 1e-6 * ((x1[1] - x1[0]) + (x2[1] - x2[0]));
    let mut boxes = 0;
    while let Some(b) = stack.pop() {
        boxes += 1;
        if boxes > 200_000 {
            return Ok(KrasovskiiVerdict { certified: false, counterexample: None, boxes });
        }
        let arg = [b[0], b[1], t0];
        let jv: Vec<Vec<Interval>> =
            j.iter().map(|r| r.iter().map(|e| e.expr().eval_interval(&arg)).collect()).collect();
        // M = J^T P + P J; (J^T P)_{ik} = sum_l J_{li} P_{lk}.
        let mut m = [[t0; 2]; 2];
        for i in 0..2 {
            for k in 0..2 {
                let mut s = t0;
                for l in 0..2 {
                    s = s + jv[l][i] * pi(p[l][k]) + pi(p[i][l]) * jv[l][k];
                }
                m[i][k] = s;
            }
        }
        if crate::definite::interval_negative_definite(m[0][0], m[0][1].hull(m[1][0]), m[1][1]) {
            continue;
        }
        let (w0, w1) = (b[0].width(), b[1].width());
        if w0.max(w1) < min_w {
            let c = [0.5 * (b[0].lo + b[0].hi), 0.5 * (b[1].lo + b[1].hi)];
            return Ok(KrasovskiiVerdict { certified: false, counterexample: Some(c), boxes });
        }
        stack.extend(lure_expr::bisect(b));
    }
    Ok(KrasovskiiVerdict { certified: true, counterexample: None, boxes })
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
