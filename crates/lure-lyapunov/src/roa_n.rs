//! Region-of-attraction estimates $\\{V \le c\\}$ with $V = x^TPx$ for systems of
//! $n \le$ [`MAX_ROA_STATES`] states, proved by interval branch and bound.
//!
//! **The estimate** (Khalil, *Nonlinear Systems*, 3rd ed., §8.2): if $V$ is positive definite,
//! $\Omega_c = \\{V \le c\\}$ is bounded, lies in the region $D$ where the system is considered,
//! and $\dot V < 0$ on $\Omega_c \setminus \\{0\\}$, then $\Omega_c$ is positively invariant and
//! every trajectory starting in it tends to the origin: $\Omega_c$ is inside the region of
//! attraction. With $V = x^TPx$ the largest such $c$ is
//! $$c^* = \min\Big(c_W,\ \inf\\{V(x) : \dot V(x) \ge 0,\ x \ne 0,\ x \in W\\}\Big),$$
//! $c_W$ the largest level that fits in the window $W = \prod_k [a_k, b_k]$. $P$ is the
//! solution of $A^TP + PA = -I$ for the Jacobian $A$ of $f$ at the origin (Khalil §8.2's
//! choice; $A$ must be proved Hurwitz, [`crate::certify`]) or a given symmetric positive
//! definite matrix.
//!
//! **The window.** $\max\\{x_k : x^TPx \le c\\} = \sqrt{c\,(P^{-1})_{kk}}$, and
//! $(P^{-1})_{kk} = \det P_{\hat k\hat k}/\det P$ ($P_{\hat k\hat k}$: $P$ without row and column
//! $k$), so $c_W = \min_k \min(a_k^2, b_k^2)\det P/\det P_{\hat k\hat k}$; the determinants
//! are expanded in interval arithmetic and the lower end of the enclosure is used.
//!
//! **The proof** is a best-first interval branch and bound for the minimum of $V$ over
//! $\{\dot V \ge 0\}$ (Hansen & Walster, *Global Optimization Using Interval Analysis*, 2nd
//! ed., Dekker 2004, ch. 12), in "V-polar" coordinates $x = r\,w(u)$,
//! $w(u) = u/\sqrt{u^TPu}$, $u$ on a face of the unit cube ($u_a = \pm1$, the other
//! coordinates $\tau \in [-1, 1]^{n-1}$): every $x \ne 0$ is such a point with
//! $r = \sqrt{V(x)}$, so on a box $(r, \tau)$ the range of $V$ is exactly $[r_{lo}^2, r_{hi}^2]$,
//! and $r \le \sqrt{c_W}$ covers the window's largest level set. A box is *resolved* when
//! $\dot V < 0$ is proved on its part inside the window by the direct enclosure, by the
//! mean-value form in the parameters, $g(m) + G_r(r - r_m) + \sum_j G_j(\tau_j - m_j)$ with
//! $G$ the chain-rule enclosures $\partial_r = \nabla\dot V\cdot w$,
//! $\partial_{\tau_j} = r\,\nabla\dot V\cdot\partial_{\tau_j}w$ (tangentially second order
//! where $\dot V$ is nearly constant on level sets, which is where the bound is decided), or,
//! near the origin, by the second-order form $\dot V(x) = \tfrac12 x^TH(\xi)x$,
//! $\xi \in [0, x]$, valid when $\dot V$ is smooth with $\dot V(0) = 0$ and
//! $\nabla\dot V(0) = 0$ (checked exactly), $H$ enclosed over the hull of the box and the
//! origin (Moore, Kearfott & Cloud, *Introduction to Interval Analysis*, SIAM 2009, ch. 6).
//! Unresolved boxes wait in a queue ordered by $r_{lo}^2$; the first is bisected next, along
//! the parameter of largest smear $|G|\cdot$width (Kearfott). At every moment every point
//! of the window with $\dot V \ge 0$ lies in an unresolved box, so any $c < \min r_{lo}^2$
//! (and $c \le c_W$) is **proved**; the search stops when that bound reaches $c_W$, when it is
//! within a relative $5 \cdot 10^{-4}$ of the level of a point where $\dot V \ge 0$ is proved
//! (an upper bound of $c^*$), when the box budget is spent, or when a box reaches the
//! resolution limit. The $c$ reported is therefore never above $c^*$, whatever the budget, and
//! the certified upper bound, when one was found, brackets it.

use crate::certify::solve_continuous_certified;
use crate::definite::certify_pd;
use crate::error::LyapunovError;
use crate::rigor::{add, apply, certainly_negative, certainly_nonnegative, deriv, div, ieval, mul, pt, sqr, sub};
use crate::roa::LimitedBy;
use crate::vdot_n::vdot_exact_n;
use lure_expr::{Expr, Func, Function, Interval};
use nalgebra::DMatrix;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// The most states [`roa_n`] takes (the cost of the branch and bound grows like the
/// $(n-1)$-th power of the resolution needed on the level set's boundary).
pub const MAX_ROA_STATES: usize = 4;

/// The default work budget of [`roa_n`]: boxes examined.
pub const DEFAULT_ROA_BOXES: usize = 400_000;

/// The relative gap between the proved level and a certified upper bound of $c^*$ at which the
/// search stops.
pub const ROA_GAP: f64 = 5e-4;

/// The quadratic form $V = x^TPx$ to use.
#[derive(Debug, Clone, Copy)]
pub enum QuadraticForm<'a> {
    /// A given $P$ (checked symmetric and proved positive definite).
    Given(&'a DMatrix<f64>),
    /// The solution of $A^TP + PA = -I$ for this Jacobian $A$ at the origin.
    Lyapunov(&'a DMatrix<f64>),
}

/// A region-of-attraction estimate in $n$ dimensions.
#[derive(Debug, Clone, PartialEq)]
pub struct RoaEstimateN {
    /// $P$ of $V = x^TPx$ (rows).
    pub p: Vec<Vec<f64>>,
    /// The level $c$ ($\\{V \le c\\}$ proved inside the region of attraction when `certified`).
    pub c: f64,
    /// The binding constraint.
    pub limited_by: LimitedBy,
    /// Whether $c > 0$ and the inclusion was proved.
    pub certified: bool,
    /// A certified upper bound of $c^*$: the level of a point $x \ne 0$ of the window where
    /// $\dot V(x) \ge 0$ is proved (upper end of its enclosure), if one was found.
    pub upper: Option<f64>,
    /// That point.
    pub counterexample: Option<Vec<f64>>,
    /// The largest $c$ allowed by the window (a rigorous lower bound of it).
    pub window_c: f64,
    /// Boxes examined.
    pub boxes: usize,
    /// The budget (boxes).
    pub budget: usize,
    /// Whether the budget ran out before the bound was tight.
    pub budget_exhausted: bool,
    /// A description of the method.
    pub method: String,
}

fn invalid(field: &'static str, reason: impl Into<String>) -> LyapunovError {
    LyapunovError::Invalid { field, reason: reason.into() }
}

/// The determinant of a small interval matrix by Laplace expansion along the first row.
fn det(m: &[Vec<Interval>]) -> Interval {
    let n = m.len();
    match n {
        0 => pt(1.0),
        1 => m[0][0],
        _ => {
            let mut acc = pt(0.0);
            for j in 0..n {
                let minor: Vec<Vec<Interval>> = m[1..]
                    .iter()
                    .map(|r| r.iter().enumerate().filter(|(k, _)| *k != j).map(|(_, v)| *v).collect())
                    .collect();
                let term = mul(m[0][j], det(&minor));
                acc = if j % 2 == 0 { add(acc, term) } else { sub(acc, term) };
            }
            acc
        }
    }
}

/// $V = \sum_i p_{ii}x_i^2 + \sum_{i<j} 2p_{ij}x_ix_j$ as an expression tree.
fn quad_expr(p: &DMatrix<f64>) -> Expr {
    use Expr::*;
    let n = p.nrows();
    let mut acc = Num(0.0);
    for i in 0..n {
        for j in i..n {
            let coef = if i == j { p[(i, i)] } else { 2.0 * p[(i, j)] };
            if coef == 0.0 {
                continue;
            }
            let term = Mul(Box::new(Num(coef)), Box::new(Mul(Box::new(Var(i)), Box::new(Var(j)))));
            acc = Add(Box::new(acc), Box::new(term));
        }
    }
    acc
}

/// The $P$ to use, checked.
fn form_matrix(form: QuadraticForm<'_>, n: usize) -> Result<DMatrix<f64>, LyapunovError> {
    let shape = |m: &DMatrix<f64>, field: &'static str| -> Result<(), LyapunovError> {
        if m.nrows() != n || m.ncols() != n {
            return Err(LyapunovError::Shape { field, expected: n, rows: m.nrows(), cols: m.ncols() });
        }
        if let Some((k, v)) = m.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            // nalgebra stores column-major.
            return Err(LyapunovError::NonFinite { field, row: k % n, col: k / n, value: *v });
        }
        Ok(())
    };
    match form {
        QuadraticForm::Given(p) => {
            shape(p, "lyapunov.p")?;
            if (0..n).any(|i| (0..n).any(|j| p[(i, j)] != p[(j, i)])) {
                return Err(invalid("lyapunov.p", "must be symmetric"));
            }
            if certify_pd(p) != Some(true) {
                return Err(invalid("lyapunov.p", "must be positive definite (proved at rounding level)"));
            }
            Ok(p.clone())
        }
        QuadraticForm::Lyapunov(a) => {
            shape(a, "system")?;
            let s = solve_continuous_certified(a, &DMatrix::identity(n, n)).map_err(|e| {
                invalid("system", format!("the origin is not asymptotically stable by its linearisation ({e})"))
            })?;
            match s.certificate.hurwitz {
                Some(true) => {}
                Some(false) => {
                    return Err(invalid(
                        "system",
                        "the origin is not asymptotically stable by its linearisation (A is proved not Hurwitz)",
                    ))
                }
                None => {
                    return Err(invalid(
                        "system",
                        format!(
                            "the linearisation at the origin is not proved Hurwitz ({}); give [lyapunov] p",
                            s.certificate.method
                        ),
                    ))
                }
            }
            // Only the symmetric part of P enters x'Px.
            let sp = &s.solution.p;
            let p = DMatrix::from_fn(n, n, |i, j| if i == j { sp[(i, i)] } else { 0.5 * (sp[(i, j)] + sp[(j, i)]) });
            if certify_pd(&p) != Some(true) {
                return Err(invalid(
                    "system",
                    "the computed P of the linearisation is not proved positive definite; give [lyapunov] p",
                ));
            }
            Ok(p)
        }
    }
}

/// A box of the branch and bound: face axis, face sign, $s$, the other coordinates of $u$.
#[derive(Debug, Clone)]
struct Cell {
    axis: usize,
    sign: f64,
    s: Interval,
    tau: Vec<Interval>,
    vlo: f64,
    /// The parameter to bisect next ($0$: $s$, $k + 1$: $\tau_k$), `None` for the geometric
    /// rule.
    split: Option<usize>,
}

impl PartialEq for Cell {
    fn eq(&self, o: &Self) -> bool {
        self.vlo.total_cmp(&o.vlo) == Ordering::Equal
    }
}
impl Eq for Cell {}
impl PartialOrd for Cell {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Cell {
    // The heap pops the largest: invert, so the smallest lower bound comes first.
    fn cmp(&self, o: &Self) -> Ordering {
        o.vlo.total_cmp(&self.vlo)
    }
}

struct Bnb<'a> {
    n: usize,
    p: DMatrix<f64>,
    window: &'a [[f64; 2]],
    v: Expr,
    vd: Expr,
    grad: Option<Vec<Expr>>,
    hess: Option<Vec<Expr>>,
}

/// What evaluating a box gives.
enum Eval {
    /// Outside the window, or $\dot V < 0$ proved on it.
    Resolved,
    /// Kept, with these fields set.
    Open(Cell),
    /// A point of the window, $x \ne 0$, with $\dot V(x) \ge 0$ proved, and its level's
    /// enclosure; the box is kept too.
    Witness(Cell, Vec<f64>, Interval),
}

impl Bnb<'_> {
    fn u_of(&self, c: &Cell) -> Vec<Interval> {
        (0..self.n)
            .map(|k| match k.cmp(&c.axis) {
                Ordering::Equal => pt(c.sign),
                Ordering::Less => c.tau[k],
                Ordering::Greater => c.tau[k - 1],
            })
            .collect()
    }

    /// The free coordinate of $u$ that $\tau_j$ is.
    fn free(&self, c: &Cell, j: usize) -> usize {
        if j < c.axis {
            j
        } else {
            j + 1
        }
    }

    /// $w(u) = u/\sqrt{u^TPu}$ and $Pu$, $u^TPu$ over an interval $u$.
    fn w_of(&self, u: &[Interval]) -> (Vec<Interval>, Vec<Interval>, Interval) {
        let n = self.n;
        let pu: Vec<Interval> =
            (0..n).map(|i| (0..n).fold(pt(0.0), |acc, j| add(acc, mul(pt(self.p[(i, j)]), u[j])))).collect();
        // q = u'Pu >= lambda_min(P) |u|^2 > 0; a wide box's enclosure may reach 0, and such a
        // box is only bisected (see `eval`).
        let q = (0..n).fold(pt(0.0), |acc, i| add(acc, mul(u[i], pu[i])));
        let rq = apply(q, Func::Sqrt);
        (u.iter().map(|&uk| div(uk, rq)).collect(), pu, q)
    }

    fn eval(&self, mut c: Cell) -> Eval {
        let n = self.n;
        let u = self.u_of(&c);
        let (w, pu, q) = self.w_of(&u);
        if !(q.lo > 0.0) {
            // The enclosure of u'Pu reaches 0 (a wide box): undecided, bisect.
            c.split = None;
            return Eval::Open(c);
        }
        c.vlo = sqr(c.s).lo.max(0.0);
        let mut xc = Vec::with_capacity(n);
        // Whether the box's x-range pokes out of the window (then only the window's part is
        // examined, and the mean-value form, which needs the derivatives on the whole box, is
        // not used).
        let mut clipped = false;
        for (k, wk) in w.iter().enumerate() {
            let x = mul(c.s, *wk);
            clipped |= x.lo < self.window[k][0] || x.hi > self.window[k][1];
            let (lo, hi) = (x.lo.max(self.window[k][0]), x.hi.min(self.window[k][1]));
            if !(lo <= hi) {
                return Eval::Resolved;
            }
            xc.push(Interval { lo, hi });
        }
        let contains_origin = c.s.lo == 0.0;
        c.split = None;
        if !contains_origin {
            let direct = ieval(&self.vd, &xc);
            if certainly_negative(direct) {
                return Eval::Resolved;
            }
            // The parameter point at the cell's centre, its x enclosed.
            let rm = 0.5 * (c.s.lo + c.s.hi);
            let um: Vec<Interval> = u.iter().map(|v| pt(0.5 * (v.lo + v.hi))).collect();
            let (wm, _, _) = self.w_of(&um);
            let xm: Vec<Interval> = wm.iter().map(|&v| mul(pt(rm), v)).collect();
            if certainly_nonnegative(direct) {
                let m: Vec<f64> = xm.iter().map(|v| 0.5 * (v.lo + v.hi)).collect();
                let inside = m.iter().zip(self.window).all(|(v, w)| w[0] <= *v && *v <= w[1]);
                let at = |x: &[f64]| x.iter().map(|&v| pt(v)).collect::<Vec<_>>();
                if inside && m.iter().any(|v| *v != 0.0) && certainly_nonnegative(ieval(&self.vd, &at(&m))) {
                    let level = ieval(&self.v, &at(&m));
                    return Eval::Witness(c, m, level);
                }
                return Eval::Open(c);
            }
            if let (Some(g), false) = (&self.grad, clipped) {
                // Mean-value form in the parameters (r, tau): g(m) + G_r (r - r_m) + sum_j
                // G_j (tau_j - tau_mj), G the chain-rule enclosures of the partial derivatives
                // over the cell: d/dr = grad . w, d/dtau_j = r grad . dw/dtau_j with
                // dw_k/dtau_j = delta_{k j'}/sqrt(q) - u_k (Pu)_{j'} / q^{3/2}.
                let gv: Vec<Interval> = g.iter().map(|gk| ieval(gk, &xc)).collect();
                let dot =
                    |a: &[Interval], b: &[Interval]| a.iter().zip(b).fold(pt(0.0), |acc, (x, y)| add(acc, mul(*x, *y)));
                let gr = dot(&gv, &w);
                let rq = apply(q, Func::Sqrt);
                let q32 = mul(q, rq);
                let mut acc = add(ieval(&self.vd, &xm), mul(gr, sub(c.s, pt(rm))));
                let mag = |v: Interval| v.lo.abs().max(v.hi.abs());
                let mut best = (0usize, mag(gr) * c.s.width());
                for (j, t) in c.tau.iter().enumerate() {
                    let jj = self.free(&c, j);
                    let dw: Vec<Interval> = (0..n)
                        .map(|k| {
                            let cross = div(mul(u[k], pu[jj]), q32);
                            if k == jj {
                                sub(div(pt(1.0), rq), cross)
                            } else {
                                Interval { lo: -cross.hi, hi: -cross.lo }
                            }
                        })
                        .collect();
                    let gj = mul(c.s, dot(&gv, &dw));
                    acc = add(acc, mul(gj, sub(*t, pt(0.5 * (t.lo + t.hi)))));
                    let sm = mag(gj) * t.width();
                    if sm > best.1 {
                        best = (j + 1, sm);
                    }
                }
                if certainly_negative(acc) {
                    return Eval::Resolved;
                }
                c.split = best.1.is_finite().then_some(best.0);
            }
        }
        let near_origin = c.s.lo < c.s.width();
        if let (Some(h), true) = (&self.hess, near_origin) {
            // dV/dt(x) = x'H(xi)x / 2 with xi on [0, x]: the sign of u'H u, H over the hull of
            // the box and the origin (inside the window, which is convex and holds 0).
            let hull: Vec<Interval> = xc.iter().map(|v| v.hull(pt(0.0))).collect();
            let mut q = pt(0.0);
            for i in 0..n {
                q = add(q, mul(ieval(&h[i * n + i], &hull), sqr(u[i])));
                for j in i + 1..n {
                    q = add(q, mul(mul(pt(2.0), ieval(&h[i * n + j], &hull)), mul(u[i], u[j])));
                }
            }
            if certainly_negative(q) {
                return Eval::Resolved;
            }
        }
        Eval::Open(c)
    }
}

/// Estimates the region of attraction of the origin of $\dot x = f(x)$ in the window (see the
/// module's front page), examining at most `max_boxes` boxes.
///
/// `f`: functions of exactly $x_1, \dots, x_n$; `window`: $[a_k, b_k]$ with $a_k < 0 < b_k$.
///
/// ```
/// use lure_expr::Function;
/// use lure_lyapunov::roa_n::{roa_n, QuadraticForm};
/// use nalgebra::DMatrix;
/// // x' = -x (1 - |x|^2) in three dimensions: the region of attraction is the open unit ball,
/// // so with P = I the true level is c* = 1.
/// let vars = ["x1", "x2", "x3"];
/// let f: Vec<Function> = (1..=3)
///     .map(|i| Function::parse(&format!("-x{i}*(1 - x1^2 - x2^2 - x3^2)"), &vars).unwrap())
///     .collect();
/// let p = DMatrix::identity(3, 3);
/// let est = roa_n(&f.iter().collect::<Vec<_>>(), QuadraticForm::Given(&p), &[[-2.0, 2.0]; 3], 400_000)?;
/// assert!(est.certified && est.c <= 1.0 && est.c > 0.99);
/// # Ok::<(), lure_lyapunov::LyapunovError>(())
/// ```
///
/// # Errors
/// [`LyapunovError::Invalid`] for more than [`MAX_ROA_STATES`] states (field `system`), a
/// window of the wrong length, not finite or not holding the origin in its interior, an origin
/// that is not an equilibrium (an enclosure of some $f_i(0)$ that excludes 0), a linearisation
/// not proved Hurwitz (with [`QuadraticForm::Lyapunov`]), a given $P$ that is not symmetric
/// or not proved positive definite, or a zero budget; [`LyapunovError::Shape`] or
/// [`LyapunovError::NonFinite`] for a malformed matrix.
pub fn roa_n(
    f: &[&Function],
    form: QuadraticForm<'_>,
    window: &[[f64; 2]],
    max_boxes: usize,
) -> Result<RoaEstimateN, LyapunovError> {
    let n = f.len();
    if n == 0 || n > MAX_ROA_STATES {
        return Err(invalid(
            "system",
            format!("the region-of-attraction estimate takes 1 to {MAX_ROA_STATES} states (this system has {n})"),
        ));
    }
    let zero = vec![pt(0.0); n];
    let at0: Vec<Interval> = f.iter().map(|fi| ieval(fi.expr(), &zero)).collect();
    if at0.iter().any(|v| v.is_nan() || v.lo > 0.0 || v.hi < 0.0) {
        let vals: Vec<String> = f.iter().map(|fi| format!("{}", fi.eval(&vec![0.0; n]))).collect();
        return Err(invalid(
            "system",
            format!(
                "the origin is not an equilibrium at the nominal inputs (f(0) = ({})); the estimate is of the equilibrium at the origin",
                vals.join(", ")
            ),
        ));
    }
    if window.len() != n || window.iter().any(|w| !(w[0].is_finite() && w[1].is_finite() && w[0] < 0.0 && 0.0 < w[1])) {
        return Err(invalid(
            "window",
            "must be one finite range [lo, hi] with lo < 0 < hi per state (the origin inside)",
        ));
    }
    if max_boxes == 0 {
        return Err(invalid("max_boxes", "must be positive"));
    }
    let p = form_matrix(form, n)?;
    let prows: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|j| p[(i, j)]).collect()).collect();
    let names: Vec<String> = (1..=n).map(|i| format!("x{i}")).collect();
    let vars: Vec<&str> = names.iter().map(String::as_str).collect();
    let v = Function::from_expr(quad_expr(&p), &vars);
    let vd = vdot_exact_n(&v, f, &vars).expr().clone();
    // The window's level: min_k min(a_k^2, b_k^2) det P / det P_kk (lower end).
    let pm: Vec<Vec<Interval>> = prows.iter().map(|r| r.iter().map(|&x| pt(x)).collect()).collect();
    let dp = det(&pm);
    let mut window_c = f64::INFINITY;
    for k in 0..n {
        let minor: Vec<Vec<Interval>> =
            (0..n).filter(|&i| i != k).map(|i| (0..n).filter(|&j| j != k).map(|j| pm[i][j]).collect()).collect();
        let dk = det(&minor);
        let side = window[k][0].abs().min(window[k][1]);
        let lvl = if dp.lo > 0.0 && dk.lo > 0.0 { div(mul(sqr(pt(side)), dp), dk).lo } else { 0.0 };
        window_c = window_c.min(lvl.max(0.0));
    }
    let smooth_vd = crate::vdot_n::smooth_n(&vd, n);
    let grad: Option<Vec<Expr>> = smooth_vd.then(|| (0..n).map(|i| deriv(&vd, i)).collect());
    let exact_zero = |e: &Expr| {
        let r = ieval(e, &zero);
        r.lo == 0.0 && r.hi == 0.0
    };
    let origin_ok = grad.as_ref().is_some_and(|g| exact_zero(&vd) && g.iter().all(exact_zero));
    let hess: Option<Vec<Expr>> = if origin_ok {
        let g = grad.as_deref().unwrap_or(&[]);
        Some((0..n).flat_map(|i| (0..n).map(move |j| (i, j))).map(|(i, j)| deriv(&g[i], j)).collect())
    } else {
        None
    };
    let budget = max_boxes;
    let base = |c: f64, limited_by, method: String, boxes: usize, exhausted: bool| RoaEstimateN {
        p: prows.clone(),
        c,
        limited_by,
        certified: c > 0.0,
        upper: None,
        counterexample: None,
        window_c,
        boxes,
        budget,
        budget_exhausted: exhausted,
        method,
    };
    if !origin_ok {
        return Ok(base(
            0.0,
            LimitedBy::Vdot,
            "V = x'Px; dV/dt is not smooth at the origin, or its value or gradient there is not exactly 0, so the sign of dV/dt next to the origin cannot be proved: no certified estimate (c = 0)".into(),
            0,
            false,
        ));
    }
    if !(window_c > 0.0) {
        return Ok(base(
            0.0,
            LimitedBy::Window,
            "V = x'Px; no level set of V was proved to fit in the window: no certified estimate (c = 0)".into(),
            0,
            false,
        ));
    }
    let bnb = Bnb { n, p: p.clone(), window, v: v.expr().clone(), vd, grad, hess };
    // The cells cover r = sqrt(V) in [0, R], R >= sqrt(window_c): all of {V <= window_c}.
    let smax = apply(pt(window_c), Func::Sqrt).hi;
    let mut heap = BinaryHeap::new();
    let mut boxes = 0usize;
    // The level of the best certified witness (lower and upper end of its enclosure).
    let mut witness: Option<(Vec<f64>, Interval)> = None;
    let push =
        |cell: Cell, heap: &mut BinaryHeap<Cell>, witness: &mut Option<(Vec<f64>, Interval)>| match bnb.eval(cell) {
            Eval::Resolved => {}
            Eval::Open(c) => heap.push(c),
            Eval::Witness(c, x, level) => {
                if witness.as_ref().is_none_or(|(_, l)| level.hi < l.hi) {
                    *witness = Some((x, level));
                }
                heap.push(c);
            }
        };
    for axis in 0..n {
        for sign in [-1.0, 1.0] {
            boxes += 1;
            let cell = Cell {
                axis,
                sign,
                s: Interval { lo: 0.0, hi: smax },
                tau: vec![Interval { lo: -1.0, hi: 1.0 }; n - 1],
                vlo: 0.0,
                split: None,
            };
            push(cell, &mut heap, &mut witness);
        }
    }
    #[derive(PartialEq)]
    enum Stop {
        Done,
        Gap,
        Budget,
        Resolution,
        Origin,
    }
    let stop = loop {
        let Some(cell) = heap.pop() else { break Stop::Done };
        let cap = witness.as_ref().map_or(window_c, |(_, l)| window_c.min(l.lo));
        if cell.vlo > cap {
            heap.push(cell);
            break Stop::Done;
        }
        if let Some((_, l)) = &witness {
            if cell.vlo >= l.hi * (1.0 - ROA_GAP) {
                heap.push(cell);
                break Stop::Gap;
            }
        }
        if boxes + 2 > max_boxes {
            heap.push(cell);
            break Stop::Budget;
        }
        let radial = cell.s.width();
        let (mut k, tw) =
            cell.tau.iter().enumerate().fold((0, 0.0f64), |a, (k, t)| if t.width() > a.1 { (k, t.width()) } else { a });
        // The geometric rule compares the sides relative to the search's: s to R, tau to 2.
        let tangential = tw / 2.0 * smax;
        if cell.s.lo == 0.0 && cell.s.hi <= 1e-10 * smax {
            heap.push(cell);
            break Stop::Origin;
        }
        if radial <= 1e-10 * smax && tw <= 1e-10 {
            heap.push(cell);
            break Stop::Resolution;
        }
        let by_s = match cell.split {
            Some(0) => true,
            Some(j) => {
                k = j - 1;
                false
            }
            None => radial >= tangential,
        };
        // A parameter already at the resolution limit is not split again (one of them is
        // above it, or the resolution stop above was taken).
        let widest =
            cell.tau.iter().enumerate().fold((0, 0.0f64), |a, (j, t)| if t.width() > a.1 { (j, t.width()) } else { a });
        let by_s = if cell.tau.is_empty() {
            true
        } else if by_s && radial <= 1e-10 * smax {
            k = widest.0;
            false
        } else if !by_s && cell.tau[k].width() <= 1e-10 {
            if radial > 1e-10 * smax {
                true
            } else {
                k = widest.0;
                false
            }
        } else {
            by_s
        };
        let halves: [Cell; 2] = if by_s {
            let m = 0.5 * (cell.s.lo + cell.s.hi);
            let mut a = cell.clone();
            let mut b = cell;
            a.s.hi = m;
            b.s.lo = m;
            [a, b]
        } else {
            let m = 0.5 * (cell.tau[k].lo + cell.tau[k].hi);
            let mut a = cell.clone();
            let mut b = cell;
            a.tau[k].hi = m;
            b.tau[k].lo = m;
            [a, b]
        };
        for h in halves {
            boxes += 1;
            push(h, &mut heap, &mut witness);
        }
    };
    // Every point of the window with dV/dt >= 0 lies in a box left in the heap: any c below
    // their smallest lower bound of V is proved (strictly below it, and below the witness).
    let frontier = heap.peek().map_or(f64::INFINITY, |c| c.vlo);
    let strict = |x: f64| {
        if x.is_finite() && x > 0.0 {
            x.next_down()
        } else if x > 0.0 {
            x
        } else {
            0.0
        }
    };
    let mut c = window_c.min(strict(frontier));
    if let Some((_, l)) = &witness {
        c = c.min(strict(l.lo));
    }
    let c = c.max(0.0);
    let limited_by = if c >= window_c { LimitedBy::Window } else { LimitedBy::Vdot };
    let what = match stop {
        Stop::Done if limited_by == LimitedBy::Window => "the whole level set of the window's level proved",
        Stop::Done | Stop::Gap => "the bound met the level of a point where dV/dt >= 0 is proved",
        Stop::Budget => "the budget was spent (a larger budget may give a larger c)",
        Stop::Resolution => "a box next to {dV/dt >= 0} reached the resolution limit",
        Stop::Origin => "the sign of dV/dt next to the origin could not be decided",
    };
    let method = if c > 0.0 {
        format!(
            "V = x'Px; {{V <= c}} in {{dV/dt < 0}} u {{0}} proved by best-first interval branch and bound over {boxes} boxes (budget {max_boxes}): {what}"
        )
    } else {
        format!("V = x'Px; interval branch and bound over {boxes} boxes proved no positive level: {what} (c = 0)")
    };
    let mut est = base(c, limited_by, method, boxes, stop == Stop::Budget);
    if let Some((x, l)) = witness {
        est.upper = Some(l.hi);
        est.counterexample = Some(x);
    }
    Ok(est)
}
