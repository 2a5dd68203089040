//! Krasovskii's method: $V = f^TPf$ with $\dot V = f^T(J^TP + PJ)f$, so the origin is
//! asymptotically stable on a region where $J^TP + PJ$ is negative definite (Krasovskii 1959;
//! Khalil, *Nonlinear Systems*, Exercise 4.x; the chapter names $V = f^Tf$).
//!
//! The test is decided on the region by interval branch and bound: on a box the symmetric
//! interval matrix $M = J^TP + PJ$ is negative definite when $m_{11}^{hi} < 0$, $m_{22}^{hi} < 0$ and
//! $m_{11}^{hi}m_{22}^{hi} > \max m_{12}^2$; boxes that fail are bisected, to a depth bound.

use crate::definite::{certify_pd, interval_pd};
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

/// The verdict of Krasovskii's test in $n$ dimensions ([`krasovskii_n`]).
#[derive(Debug, Clone, PartialEq)]
pub struct KrasovskiiVerdictN {
    /// $J^TP + PJ$ proved negative definite on the whole box.
    pub negative_definite: bool,
    /// A point of the box where $J^TP + PJ$ is proved **not** negative definite (a pivot of the
    /// interval $LDL^T$ of $-(J^TP + PJ)$ at that point is $\le 0$), if one was found.
    pub counterexample: Option<Vec<f64>>,
    /// Whether the verdict is proved either way.
    pub certified: bool,
    /// Boxes examined.
    pub boxes: usize,
    /// Whether the budget ran out.
    pub budget_exhausted: bool,
    /// How the verdict was reached.
    pub method: String,
}

/// $M = J^TP + PJ$ over a box in $n$ dimensions.
fn m_of_n(j: &[Expr], p: &DMatrix<f64>, arg: &[Interval]) -> Vec<Vec<Interval>> {
    let n = p.nrows();
    let jv: Vec<Interval> = j.iter().map(|e| ieval(e, arg)).collect();
    (0..n)
        .map(|i| {
            (0..n)
                .map(|k| {
                    let mut s = pt(0.0);
                    for l in 0..n {
                        s = add(s, add(mul(jv[l * n + i], pt(p[(l, k)])), mul(pt(p[(i, l)]), jv[l * n + k])));
                    }
                    s
                })
                .collect()
        })
        .collect()
}

/// Krasovskii's test in $n$ dimensions: $V = f^TPf$, $\dot V = f^T(J^TP + PJ)f$, and the
/// question whether $F(x) = J(x)^TP + PJ(x)$ is negative definite at every $x$ of the box
/// $\prod_k [a_k, b_k]$ (Krasovskii 1959; Khalil, *Nonlinear Systems*, 3rd ed., the exercises of ch. 4;
/// Slotine & Li, *Applied Nonlinear Control*, §3.5.3, with $P = I$: $F = J + J^T$). If it is and
/// the origin is an equilibrium in the box, the origin is asymptotically stable and the only
/// equilibrium of the (convex) box, since $(x - y)^TP(f(x) - f(y)) < 0$ for $x \ne y$.
///
/// Interval branch and bound: on a box, $-F$ is enclosed entrywise (the exact Jacobian trees of
/// [`crate::rigor::deriv`]) and proved positive definite by the interval $LDL^T$ of
/// [`crate::definite::interval_pd`]; otherwise the box's centre is tested (a pivot proved
/// $\le 0$ there is a certified counterexample) and the box bisected along its widest side
/// (relative to the window's), down to $10^{-6}$ of the window's sides, within `max_boxes`.
///
/// `f`: functions of exactly $x_1, \dots, x_n$.
///
/// # Errors
/// [`LyapunovError::Invalid`] for an empty system, a window of the wrong length or with a
/// side that is not finite with `lo < hi`, a $P$ of the wrong shape or not symmetric and
/// proved positive definite, or a zero budget.
pub fn krasovskii_n(
    f: &[&Function],
    p: &DMatrix<f64>,
    window: &[[f64; 2]],
    max_boxes: usize,
) -> Result<KrasovskiiVerdictN, LyapunovError> {
    let n = f.len();
    if n == 0 || window.len() != n || window.iter().any(|w| !(w[0].is_finite() && w[1].is_finite() && w[0] < w[1])) {
        return Err(LyapunovError::Invalid {
            field: "window",
            reason: "must be one finite [min, max] with min < max per state".into(),
        });
    }
    if p.nrows() != n || p.ncols() != n {
        return Err(LyapunovError::Shape { field: "p", expected: n, rows: p.nrows(), cols: p.ncols() });
    }
    if (0..n).any(|i| (0..n).any(|k| p[(i, k)] != p[(k, i)])) || certify_pd(p) != Some(true) {
        return Err(LyapunovError::Invalid { field: "p", reason: "must be symmetric positive definite".into() });
    }
    if max_boxes == 0 {
        return Err(LyapunovError::Invalid { field: "max_boxes", reason: "must be positive".into() });
    }
    let j: Vec<Expr> = (0..n).flat_map(|i| (0..n).map(move |k| (i, k))).map(|(i, k)| deriv(f[i].expr(), k)).collect();
    let neg = |m: Vec<Vec<Interval>>| -> Vec<Vec<Interval>> {
        m.into_iter().map(|r| r.into_iter().map(|v| Interval { lo: -v.hi, hi: -v.lo }).collect()).collect()
    };
    let mut stack: Vec<Vec<Interval>> = vec![window.iter().map(|w| Interval::new(w[0], w[1])).collect()];
    let mut boxes = 0usize;
    let mut unresolved = false;
    while let Some(b) = stack.pop() {
        if boxes >= max_boxes {
            return Ok(KrasovskiiVerdictN {
                negative_definite: false,
                counterexample: None,
                certified: false,
                boxes,
                budget_exhausted: true,
                method: format!("undecided: the budget of {max_boxes} boxes was spent"),
            });
        }
        boxes += 1;
        if interval_pd(&neg(m_of_n(&j, p, &b))) == Some(true) {
            continue;
        }
        let c: Vec<f64> = b.iter().map(|v| 0.5 * (v.lo + v.hi)).collect();
        let at_c: Vec<Interval> = c.iter().map(|&v| pt(v)).collect();
        if interval_pd(&neg(m_of_n(&j, p, &at_c))) == Some(false) {
            return Ok(KrasovskiiVerdictN {
                negative_definite: false,
                counterexample: Some(c),
                certified: true,
                boxes,
                budget_exhausted: false,
                method: format!(
                    "J'P + PJ is not negative definite at the point (an LDL' pivot of -(J'P + PJ) proved <= 0 there), found by interval branch and bound over {boxes} boxes"
                ),
            });
        }
        let (k, rel) = b
            .iter()
            .zip(window)
            .map(|(v, w)| v.width() / (w[1] - w[0]))
            .enumerate()
            .fold((0, 0.0f64), |a, (k, r)| if r > a.1 { (k, r) } else { a });
        if rel < 1e-6 {
            unresolved = true;
            continue;
        }
        let m = 0.5 * (b[k].lo + b[k].hi);
        let (mut lo, mut hi) = (b.clone(), b);
        lo[k].hi = m;
        hi[k].lo = m;
        stack.push(lo);
        stack.push(hi);
    }
    Ok(if unresolved {
        KrasovskiiVerdictN {
            negative_definite: false,
            counterexample: None,
            certified: false,
            boxes,
            budget_exhausted: false,
            method: format!("undecided: boxes reached the resolution limit ({boxes} boxes) without a proof or a certified counterexample"),
        }
    } else {
        KrasovskiiVerdictN {
            negative_definite: true,
            counterexample: None,
            certified: true,
            boxes,
            budget_exhausted: false,
            method: format!("J'P + PJ negative definite on the window proved by interval LDL' over {boxes} boxes"),
        }
    })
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

    fn fs(rhs: &[&str]) -> Vec<Function> {
        let vars = ["x1", "x2", "x3"];
        rhs.iter().map(|s| Function::parse(s, &vars).unwrap()).collect()
    }

    #[test]
    fn three_dimensions() {
        // f = (-x1 - x1^3 + x2, -x1 - x2 - x2^3 + x3, -x2 - x3 - x3^3): the couplings are
        // skew, so J + J' = diag(-2 - 6 x1^2, -2 - 6 x2^2, -2 - 6 x3^2), negative definite
        // everywhere (closed form).
        let f = fs(&["-x1 - x1^3 + x2", "-x1 - x2 - x2^3 + x3", "-x2 - x3 - x3^3"]);
        let refs: Vec<&Function> = f.iter().collect();
        let v = krasovskii_n(&refs, &DMatrix::identity(3, 3), &[[-3.0, 3.0]; 3], 200_000).unwrap();
        assert!(v.negative_definite && v.certified, "{v:?}");
        // x3' = -x3 + x3^3 instead: (J + J')_33 = -2 + 6 x3^2 > 0 for |x3| > 1/sqrt 3, so on
        // [-1, 1]^3 the test fails, and the certified point must have |x3| > 1/sqrt 3 or an
        // indefinite leading block (here the leading 2x2 block is -2 I: only x3 can fail).
        let f = fs(&["-x1 - x1^3 + x2", "-x1 - x2 - x2^3", "-x3 + x3^3"]);
        let refs: Vec<&Function> = f.iter().collect();
        let v = krasovskii_n(&refs, &DMatrix::identity(3, 3), &[[-1.0, 1.0]; 3], 200_000).unwrap();
        assert!(!v.negative_definite && v.certified, "{v:?}");
        let x = v.counterexample.unwrap();
        assert!(x[2].abs() > 1.0 / 3f64.sqrt(), "{x:?}");
        // ... but on |x3| <= 1/2 (-2 + 6/4 = -1/2 < 0) it holds.
        let v =
            krasovskii_n(&refs, &DMatrix::identity(3, 3), &[[-1.0, 1.0], [-1.0, 1.0], [-0.5, 0.5]], 200_000).unwrap();
        assert!(v.negative_definite, "{v:?}");
        // A Hurwitz linear system, f = (-x1 + 3 x2, -x2, -x3) (eigenvalues -1, -1, -1), for
        // which J + J' = [[-2, 3, 0], [3, -2, 0], [0, 0, -2]] is indefinite (eigenvalue 1):
        // Krasovskii with P = I fails everywhere; with P solving A'P + PA = -I it holds.
        let f = fs(&["-x1 + 3*x2", "-x2", "-x3"]);
        let refs: Vec<&Function> = f.iter().collect();
        let v = krasovskii_n(&refs, &DMatrix::identity(3, 3), &[[-1.0, 1.0]; 3], 200_000).unwrap();
        assert!(!v.negative_definite && v.counterexample.is_some(), "{v:?}");
        // A'P + PA = -I for A = [[-1, 3, 0], [0, -1, 0], [0, 0, -1]]: P = [[1/2, 3/4, 0],
        // [3/4, 11/4, 0], [0, 0, 1/2]] (solved by hand: p11 = 1/2, -2 p12 + 3 p11 = 0,
        // -2 p22 + 6 p12 = -1), and J'P + PJ = -I.
        let p = DMatrix::from_row_slice(3, 3, &[0.5, 0.75, 0.0, 0.75, 2.75, 0.0, 0.0, 0.0, 0.5]);
        let v = krasovskii_n(&refs, &p, &[[-1.0, 1.0]; 3], 200_000).unwrap();
        assert!(v.negative_definite && v.certified, "{v:?}");
        assert!(krasovskii_n(&refs, &DMatrix::identity(2, 2), &[[-1.0, 1.0]; 3], 10).is_err());
    }
}
