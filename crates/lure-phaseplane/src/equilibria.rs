//! Equilibria in a window and their classification.
//!
//! Every cell of a $40 \times 40$ grid starts a damped Newton iteration (a least-squares step
//! through the pseudo-inverse where the Jacobian is singular), at most 60 iterations each. A
//! limit point is accepted when it lies in the window and
//! $\|f\| \le 10^{-9}(1 + \max_{\text{grid}}\|f\|)$; accepted points closer than $10^{-7}$ of
//! the window's size are merged. A point whose Jacobian is singular and whose null direction
//! continues along $f = 0$ belongs to a curve of equilibria; such curves are traced by
//! predictor–corrector continuation and reported as polylines instead of as points.

use crate::error::PhaseError;
use crate::system::{Field, Window};
use num_complex::Complex64;
use rayon::prelude::*;

/// The kinds of an isolated equilibrium, from its Jacobian's eigenvalues.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Real eigenvalues, both negative.
    StableNode,
    /// Real eigenvalues, both positive.
    UnstableNode,
    /// Real eigenvalues of opposite signs.
    Saddle,
    /// Complex pair with negative real part.
    StableFocus,
    /// Complex pair with positive real part.
    UnstableFocus,
    /// Purely imaginary pair ($|\operatorname{Re}\lambda| \le 10^{-9}|\lambda|$): the linearisation is
    /// inconclusive.
    Centre,
    /// A zero eigenvalue.
    Degenerate,
}

impl Kind {
    /// The name used in reports (`stable_node`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Kind::StableNode => "stable_node",
            Kind::UnstableNode => "unstable_node",
            Kind::Saddle => "saddle",
            Kind::StableFocus => "stable_focus",
            Kind::UnstableFocus => "unstable_focus",
            Kind::Centre => "centre",
            Kind::Degenerate => "degenerate",
        }
    }
}

/// An isolated equilibrium.
#[derive(Debug, Clone, PartialEq)]
pub struct Equilibrium {
    /// Location.
    pub x: [f64; 2],
    /// Eigenvalues of the Jacobian (ascending real part, then imaginary part).
    pub eigenvalues: [Complex64; 2],
    /// Eigenvectors (unit length; for a complex pair, of the first eigenvalue's real and
    /// imaginary parts).
    pub eigenvectors: [[f64; 2]; 2],
    /// Kind.
    pub kind: Kind,
    /// $\|f(x)\|$ there.
    pub residual: f64,
    /// The Jacobian.
    pub jacobian: [[f64; 2]; 2],
}

/// All equilibria found in a window.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Equilibria {
    /// Isolated equilibria, sorted by $x_1$ then $x_2$.
    pub points: Vec<Equilibrium>,
    /// Curves of non-isolated equilibria, as polylines.
    pub curves: Vec<Vec<[f64; 2]>>,
    /// The field scale used in the residual test, $\max\|f\|$ on the coarse grid.
    pub field_scale: f64,
}

fn norm(v: [f64; 2]) -> f64 {
    v[0].hypot(v[1])
}

/// Eigenvalues and classification of a $2\times2$ matrix.
pub fn classify(j: [[f64; 2]; 2]) -> ([Complex64; 2], [[f64; 2]; 2], Kind) {
    let tr = j[0][0] + j[1][1];
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    let half = 0.5 * tr;
    let disc = half * half - det;
    let scale = j.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    let (l1, l2) = if disc >= 0.0 {
        let r = disc.sqrt();
        // Avoid cancellation: the larger-magnitude root first.
        let big = if half >= 0.0 { half + r } else { half - r };
        let small = if big != 0.0 { det / big } else { 0.0 };
        let (a, b) = if big < small { (big, small) } else { (small, big) };
        (Complex64::new(a, 0.0), Complex64::new(b, 0.0))
    } else {
        let im = (-disc).sqrt();
        (Complex64::new(half, -im), Complex64::new(half, im))
    };
    let kind = if l1.im != 0.0 {
        if half.abs() <= 1e-9 * l1.norm() {
            Kind::Centre
        } else if half < 0.0 {
            Kind::StableFocus
        } else {
            Kind::UnstableFocus
        }
    } else if l1.re.abs().min(l2.re.abs()) <= 1e-12 * scale {
        Kind::Degenerate
    } else if l1.re < 0.0 && l2.re < 0.0 {
        Kind::StableNode
    } else if l1.re > 0.0 && l2.re > 0.0 {
        Kind::UnstableNode
    } else {
        Kind::Saddle
    };
    let vec_for = |l: f64| -> [f64; 2] {
        // (J - l I) v = 0: take the row with the larger entries.
        let a = [j[0][0] - l, j[0][1]];
        let b = [j[1][0], j[1][1] - l];
        let r = if norm(a) >= norm(b) { a } else { b };
        let v = if norm(r) == 0.0 { [1.0, 0.0] } else { [-r[1], r[0]] };
        let n = norm(v);
        [v[0] / n, v[1] / n]
    };
    let vecs = if l1.im == 0.0 {
        [vec_for(l1.re), vec_for(l2.re)]
    } else {
        // Complex eigenvector of l2 = a + jb: from the first row (j00 - l) v0 + j01 v1 = 0.
        let v0 = Complex64::new(j[0][1], 0.0);
        let v1 = -(Complex64::new(j[0][0], 0.0) - l2);
        let n = (v0.norm_sqr() + v1.norm_sqr()).sqrt().max(f64::MIN_POSITIVE);
        [[v0.re / n, v1.re / n], [v0.im / n, v1.im / n]]
    };
    ([l1, l2], vecs, kind)
}

/// Solves the $2\times2$ system $Jd = -f$, by the pseudo-inverse when $J$ is (nearly) singular.
fn newton_step(j: [[f64; 2]; 2], f: [f64; 2]) -> [f64; 2] {
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    let scale = j.iter().flatten().map(|v| v * v).sum::<f64>();
    if det.abs() > 1e-10 * scale {
        [-(j[1][1] * f[0] - j[0][1] * f[1]) / det, -(-j[1][0] * f[0] + j[0][0] * f[1]) / det]
    } else {
        // Minimum-norm least squares: d = -J^T (J J^T)^+ f, rank one: J = s u v^T.
        let g = [j[0][0] * f[0] + j[1][0] * f[1], j[0][1] * f[0] + j[1][1] * f[1]]; // J^T f
        if scale == 0.0 {
            return [0.0, 0.0];
        }
        [-g[0] / scale, -g[1] / scale]
    }
}

/// A few more full Newton steps while the residual keeps falling: the acceptance tolerance is
/// relative to the field's scale over the whole window, which on a large window is far above
/// what a converged Newton iterate reaches.
fn polish(sys: &dyn Field, mut x: [f64; 2], mut fx: [f64; 2]) -> [f64; 2] {
    for _ in 0..6 {
        let d = newton_step(sys.jacobian(0.0, x), fx);
        let xn = [x[0] + d[0], x[1] + d[1]];
        let fn_ = sys.f(0.0, xn);
        if !(norm(fn_) < norm(fx)) {
            break;
        }
        x = xn;
        fx = fn_;
    }
    x
}

fn newton(sys: &dyn Field, mut x: [f64; 2], tol: f64) -> Option<[f64; 2]> {
    let mut fx = sys.f(0.0, x);
    for _ in 0..60 {
        let r = norm(fx);
        if !r.is_finite() {
            return None;
        }
        if r <= tol {
            return Some(polish(sys, x, fx));
        }
        let d = newton_step(sys.jacobian(0.0, x), fx);
        let mut lam = 1.0;
        let mut moved = false;
        for _ in 0..30 {
            let xn = [x[0] + lam * d[0], x[1] + lam * d[1]];
            let fn_ = sys.f(0.0, xn);
            if norm(fn_) < r {
                x = xn;
                fx = fn_;
                moved = true;
                break;
            }
            lam *= 0.5;
        }
        if !moved {
            return (r <= tol).then_some(x);
        }
    }
    (norm(fx) <= tol).then_some(x)
}

/// The largest $\|f\|$ on a $40 \times 40$ grid of the window (checking that $f$ is finite).
///
/// # Errors
/// [`PhaseError::NotFinite`] at the first grid point where $f$ is NaN or infinite.
pub fn field_scale(sys: &dyn Field, w: &Window) -> Result<f64, PhaseError> {
    let mut m: f64 = 0.0;
    for p in w.grid(40) {
        let f = sys.f(0.0, p);
        for (k, v) in f.iter().enumerate() {
            if !v.is_finite() {
                return Err(PhaseError::NotFinite {
                    field: if k == 0 { "x1" } else { "x2" },
                    x1: p[0],
                    x2: p[1],
                    value: *v,
                });
            }
        }
        m = m.max(norm(f));
    }
    Ok(m)
}

/// Finds and classifies every equilibrium of an autonomous field in the window.
///
/// # Errors
/// [`PhaseError::NotFinite`] when the field is not finite on the window's grid.
pub fn equilibria(sys: &dyn Field, w: &Window) -> Result<Equilibria, PhaseError> {
    let scale = field_scale(sys, w)?;
    let tol = 1e-9 * (1.0 + scale);
    let starts = w.grid(40);
    let found: Vec<[f64; 2]> =
        starts.par_iter().filter_map(|&p| newton(sys, p, tol * 1e-3).or_else(|| newton(sys, p, tol))).collect();
    let merge = 1e-7 * w.size();
    let mut pts: Vec<[f64; 2]> = Vec::new();
    for p in found {
        if !w.contains(p) || norm(sys.f(0.0, p)) > tol {
            continue;
        }
        if !pts.iter().any(|q| norm([p[0] - q[0], p[1] - q[1]]) <= merge) {
            pts.push(p);
        }
    }
    // Separate points on curves of equilibria.
    let mut curves: Vec<Vec<[f64; 2]>> = Vec::new();
    let mut isolated = Vec::new();
    for p in pts {
        if curves.iter().any(|c| near_polyline(p, c, 1e-4 * w.size())) {
            continue;
        }
        if let Some(c) = trace_curve(sys, p, w, tol) {
            curves.push(c);
        } else {
            isolated.push(p);
        }
    }
    let mut points: Vec<Equilibrium> = isolated
        .into_iter()
        .map(|x| {
            let j = sys.jacobian(0.0, x);
            let (eigenvalues, eigenvectors, kind) = classify(j);
            Equilibrium { x, eigenvalues, eigenvectors, kind, residual: norm(sys.f(0.0, x)), jacobian: j }
        })
        .collect();
    points.sort_by(|a, b| a.x[0].total_cmp(&b.x[0]).then(a.x[1].total_cmp(&b.x[1])));
    Ok(Equilibria { points, curves, field_scale: scale })
}

fn near_polyline(p: [f64; 2], c: &[[f64; 2]], tol: f64) -> bool {
    c.windows(2).any(|s| {
        let (a, b) = (s[0], s[1]);
        let ab = [b[0] - a[0], b[1] - a[1]];
        let l2 = ab[0] * ab[0] + ab[1] * ab[1];
        let t = if l2 == 0.0 { 0.0 } else { (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / l2).clamp(0.0, 1.0) };
        norm([p[0] - a[0] - t * ab[0], p[1] - a[1] - t * ab[1]]) <= tol
    }) || c.iter().any(|q| norm([p[0] - q[0], p[1] - q[1]]) <= tol)
}

/// If `p` lies on a curve of equilibria (singular Jacobian whose null direction stays on
/// $f = 0$), traces it both ways to the window's edge (at most 2000 points each way).
fn trace_curve(sys: &dyn Field, p: [f64; 2], w: &Window, tol: f64) -> Option<Vec<[f64; 2]>> {
    let j = sys.jacobian(0.0, p);
    let scale = j.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max);
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    if det.abs() > 1e-8 * scale * scale.max(1e-300) && scale > 0.0 {
        return None;
    }
    let null = |j: [[f64; 2]; 2]| -> [f64; 2] {
        let a = [j[0][0], j[0][1]];
        let b = [j[1][0], j[1][1]];
        let r = if norm(a) >= norm(b) { a } else { b };
        if norm(r) == 0.0 {
            return [1.0, 0.0];
        }
        let n = norm(r);
        [-r[1] / n, r[0] / n]
    };
    let h = 2e-3 * w.size();
    let v = null(j);
    let probe = [p[0] + h * v[0], p[1] + h * v[1]];
    let corrected = newton(sys, probe, tol)?;
    if norm([corrected[0] - probe[0], corrected[1] - probe[1]]) > 0.1 * h {
        return None;
    }
    let mut both = Vec::new();
    for sgn in [1.0, -1.0] {
        let mut pts = Vec::new();
        let mut x = p;
        let mut dir = [sgn * v[0], sgn * v[1]];
        for _ in 0..2000 {
            let guess = [x[0] + h * dir[0], x[1] + h * dir[1]];
            let Some(xn) = newton(sys, guess, tol) else { break };
            if !w.contains(xn) || norm([xn[0] - x[0], xn[1] - x[1]]) < 0.1 * h {
                break;
            }
            let nd = null(sys.jacobian(0.0, xn));
            dir = if nd[0] * dir[0] + nd[1] * dir[1] >= 0.0 { nd } else { [-nd[0], -nd[1]] };
            pts.push(xn);
            x = xn;
        }
        both.push(pts);
    }
    let mut curve: Vec<[f64; 2]> = both[1].iter().rev().copied().collect();
    curve.push(p);
    curve.extend(both[0].iter().copied());
    Some(curve)
}
