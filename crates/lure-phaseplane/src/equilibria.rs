//! Equilibria in a window and their classification.
//!
//! **Search.** Every cell of a $40 \times 40$ grid starts a damped Newton iteration (a
//! least-squares step through the pseudo-inverse where the Jacobian is singular), at most 60
//! iterations, then Newton steps while the residual keeps falling (at most 100). A limit point is
//! accepted when it lies in the window and $\\|f\\| \le \tau = 10^{-9}\max_{\text{grid}}\\|f\\|$
//! (never above the contract's $10^{-9}(1 + \max_{\text{grid}}\\|f\\|)$). A point whose Jacobian
//! is singular and whose null direction continues along $f = 0$ belongs to a curve of
//! equilibria; such curves are traced by predictor–corrector continuation and reported as
//! polylines instead of as points.
//!
//! **One equilibrium, once.** Near a degenerate root the set $\\{\\|f\\| \le \tau\\}$ is a blob, not
//! a point ($\\|x\\|^3 \le \tau$ for $\dot x_2 = -x_1^3 - x_2$ is $|x_1| \lesssim 10^{-3}$), and
//! Newton from different starts stops at different points of it. Two accepted points are one
//! equilibrium when the segment between them stays in $\\{\\|f\\| \le 4\tau\\}$ (sampled at 17
//! points); distances are measured in window coordinates (each side has length 1), so the test
//! does not depend on the window's scale or aspect ratio. The point of least residual
//! represents the cluster.
//!
//! **Hyperbolicity.** The linearisation decides the local phase portrait only at a hyperbolic
//! equilibrium (Hartman–Grobman; Guckenheimer & Holmes, *Nonlinear Oscillations, Dynamical
//! Systems, and Bifurcations of Vector Fields*, 1983, §1.3). A computed point is known only up
//! to the blob above, so the Jacobian is known only up to its variation over the blob: it is
//! evaluated at probes $x + s\\,d$ in 8 directions, $s$ the largest (doubling) step with
//! $\\|f\\| \le \tau$, and the eigenvalues' real parts are decided only when
//! $|\operatorname{Re}\lambda_i| > 2\max_{\text{probes}}|\Delta\operatorname{Re}\lambda_i| +
//! 10^{-9}\|J\|$. Otherwise a real eigenvalue is zero (`Degenerate`) or a complex pair is
//! purely imaginary (`Centre`): the linearisation is inconclusive (Strogatz, *Nonlinear Dynamics
//! and Chaos*, 1994, §6.3).
//!
//! **Nonsmooth fields.** At an equilibrium on a kink of the field (`abs`, `sat`, ...) whose
//! one-sided Jacobians differ there is no linearisation: the point is `Degenerate` with
//! [`Nature::Nonsmooth`] and the one-sided eigenvalues. A field with `sgn` is discontinuous on
//! its switching curves $s_k(x) = 0$; there a point is an equilibrium in Filippov's sense when
//! $0$ lies in the convex hull of the one-sided limits of $f$ (Filippov, *Differential Equations
//! with Discontinuous Righthand Sides*, 1988, §2.4, §4.3 — with one curve,
//! $\alpha f^+ + (1-\alpha) f^- = 0$ for some $\alpha \in [0, 1]$: a pseudo-equilibrium of the
//! sliding motion, or a point where one side's field vanishes). They are found along each
//! switching curve (contoured on a $161 \times 161$ grid) as the zeros of
//! $\sigma = (f^+ \times f^-)/(|f^+||f^-|)$, refined by bisection with projection onto the
//! curve, and accepted by the hull test (all sign combinations of the switching functions that
//! vanish there); where $\sigma \equiv 0$ along the curve and the hull contains 0 (Coulomb
//! friction's stiction segment), the equilibria form a curve.

use crate::error::PhaseError;
use crate::nullclines::contour;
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
    /// Purely imaginary pair ($|\operatorname{Re}\lambda| \le 10^{-9}|\lambda|$, or within the
    /// eigenvalues' uncertainty): the linearisation is inconclusive.
    Centre,
    /// A zero eigenvalue (within the eigenvalues' uncertainty), or no linearisation at all (a
    /// [`Nature::Nonsmooth`] or [`Nature::Filippov`] point): the linearisation is inconclusive.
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

    /// Whether the linearisation decides the local phase portrait (a hyperbolic kind).
    pub fn is_hyperbolic(self) -> bool {
        !matches!(self, Kind::Centre | Kind::Degenerate)
    }
}

/// How the one-sided fields of a Filippov equilibrium meet its switching curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sliding {
    /// Both fields point into the curve ($\nabla s\cdot f^+ < 0 < \nabla s\cdot f^-$): a
    /// pseudo-equilibrium of attracting sliding motion.
    Attracting,
    /// Both point away from it: a pseudo-equilibrium of repelling (escaping) sliding motion.
    Repelling,
    /// Both are tangent to it (and opposite), as for $\dot x_2 = -\operatorname{sgn} x_1$ at the
    /// origin.
    Tangent,
    /// One side's field vanishes there (a boundary equilibrium).
    Boundary,
    /// Two or more switching curves meet there; the hull is that of all their sides.
    Intersection,
}

impl Sliding {
    /// The name used in reports.
    pub fn name(self) -> &'static str {
        match self {
            Sliding::Attracting => "attracting",
            Sliding::Repelling => "repelling",
            Sliding::Tangent => "tangent",
            Sliding::Boundary => "boundary",
            Sliding::Intersection => "intersection",
        }
    }
}

/// What the field is like at an equilibrium, and so what its linearisation can say.
#[derive(Debug, Clone, PartialEq)]
pub enum Nature {
    /// Differentiable there: the kind is from the Jacobian.
    Smooth,
    /// Continuous but not differentiable (on a kink whose one-sided Jacobians differ): no
    /// linearisation.
    Nonsmooth {
        /// The eigenvalues of each one-sided Jacobian.
        one_sided: Vec<[Complex64; 2]>,
    },
    /// On a switching curve of a discontinuous field, with $0$ in the convex hull of the
    /// one-sided fields (Filippov): no linearisation.
    Filippov {
        /// The indices (into [`Field::switching`]) of the switching curves through the point.
        switching: Vec<usize>,
        /// How the one-sided fields meet the curve.
        sliding: Sliding,
    },
}

impl Nature {
    /// `smooth`, `nonsmooth` or `filippov`.
    pub fn name(&self) -> &'static str {
        match self {
            Nature::Smooth => "smooth",
            Nature::Nonsmooth { .. } => "nonsmooth",
            Nature::Filippov { .. } => "filippov",
        }
    }
}

/// An isolated equilibrium.
#[derive(Debug, Clone, PartialEq)]
pub struct Equilibrium {
    /// Location.
    pub x: [f64; 2],
    /// Eigenvalues of the Jacobian (ascending real part, then imaginary part). For a
    /// [`Nature::Filippov`] point, of the Jacobian of the smooth part ($\operatorname{sgn}$ held
    /// constant), which decides nothing.
    pub eigenvalues: [Complex64; 2],
    /// Eigenvectors (unit length; for a complex pair, of the first eigenvalue's real and
    /// imaginary parts).
    pub eigenvectors: [[f64; 2]; 2],
    /// Kind.
    pub kind: Kind,
    /// $\\|f(x)\\|$ there (for a Filippov point, the distance of $0$ from the convex hull of the
    /// one-sided fields).
    pub residual: f64,
    /// The Jacobian.
    pub jacobian: [[f64; 2]; 2],
    /// Smooth, nonsmooth or Filippov.
    pub nature: Nature,
    /// The uncertainty of the eigenvalues' real parts (per eigenvalue): a real part below it is
    /// not decided.
    pub eigenvalue_tolerance: [f64; 2],
    /// The uncertainty of the eigenvalues themselves: an eigenvalue of smaller modulus may be 0.
    pub zero_tolerance: [f64; 2],
}

/// All equilibria found in a window.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Equilibria {
    /// Isolated equilibria, sorted by $x_1$ then $x_2$.
    pub points: Vec<Equilibrium>,
    /// Curves of non-isolated equilibria of the (smooth) field, as polylines.
    pub curves: Vec<Vec<[f64; 2]>>,
    /// Curves of Filippov equilibria on switching curves (e.g. the stiction segment of Coulomb
    /// friction), as polylines.
    pub filippov_curves: Vec<Vec<[f64; 2]>>,
    /// The field scale used in the residual test, $\max\\|f\\|$ on the coarse grid.
    pub field_scale: f64,
    /// The residual tolerance $\tau$.
    pub tolerance: f64,
    /// The field vanishes on the whole grid: every point is an equilibrium (nothing is listed).
    pub field_vanishes: bool,
}

fn norm(v: [f64; 2]) -> f64 {
    v[0].hypot(v[1])
}

fn max_abs(j: &[[f64; 2]; 2]) -> f64 {
    j.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max)
}

/// Eigenvalues (ascending real part, then imaginary part) and eigenvectors of a $2\times2$
/// matrix.
fn eig(j: [[f64; 2]; 2]) -> ([Complex64; 2], [[f64; 2]; 2]) {
    let tr = j[0][0] + j[1][1];
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    let half = 0.5 * tr;
    let disc = half * half - det;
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
    ([l1, l2], vecs)
}

/// The kind from eigenvalues whose real parts are known to within `tol` (per eigenvalue).
pub fn kind_of(l: [Complex64; 2], tol: [f64; 2]) -> Kind {
    if l[0].im != 0.0 {
        let t = tol[0].max(tol[1]);
        if l[0].norm() <= t {
            Kind::Degenerate
        } else if l[0].re.abs() <= t.max(1e-9 * l[0].norm()) {
            Kind::Centre
        } else if l[0].re < 0.0 {
            Kind::StableFocus
        } else {
            Kind::UnstableFocus
        }
    } else if l[0].re.abs() <= tol[0] || l[1].re.abs() <= tol[1] {
        Kind::Degenerate
    } else if l[0].re < 0.0 && l[1].re < 0.0 {
        Kind::StableNode
    } else if l[0].re > 0.0 && l[1].re > 0.0 {
        Kind::UnstableNode
    } else {
        Kind::Saddle
    }
}

/// Eigenvalues, eigenvectors and classification of a $2\times2$ matrix taken as exact: a real
/// eigenvalue below $10^{-12}\max_{ij}|J_{ij}|$ is zero, a complex pair with
/// $|\operatorname{Re}\lambda| \le 10^{-9}|\lambda|$ is purely imaginary. [`equilibria`]
/// classifies with the eigenvalues' uncertainty at the computed point instead.
pub fn classify(j: [[f64; 2]; 2]) -> ([Complex64; 2], [[f64; 2]; 2], Kind) {
    let (l, v) = eig(j);
    let t = 1e-12 * max_abs(&j).max(f64::MIN_POSITIVE);
    (l, v, kind_of(l, [t, t]))
}

/// Solves $Jd = -f$ in window coordinates ($J_u = L^{-1}JL$, $f_u = L^{-1}f$, $d = L d_u$ with
/// $L$ the diagonal of the window's sides), so that the singularity test does not depend on the
/// window's aspect ratio.
fn newton_step(w: &Window, j: [[f64; 2]; 2], f: [f64; 2]) -> [f64; 2] {
    let l = w.sides();
    let ju = [[j[0][0], j[0][1] * l[1] / l[0]], [j[1][0] * l[0] / l[1], j[1][1]]];
    let du = newton_step_unit(ju, [f[0] / l[0], f[1] / l[1]]);
    [du[0] * l[0], du[1] * l[1]]
}

/// The plain Newton step $-J^{-1}f$ whenever $\det J \ne 0$ (`None` otherwise): near a
/// degenerate isolated root the Jacobian looks singular to [`newton_step`]'s test, and its
/// least-squares direction stalls where the full step still converges.
fn full_step(j: [[f64; 2]; 2], f: [f64; 2]) -> Option<[f64; 2]> {
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    let d = [-(j[1][1] * f[0] - j[0][1] * f[1]) / det, -(-j[1][0] * f[0] + j[0][0] * f[1]) / det];
    (det != 0.0 && d[0].is_finite() && d[1].is_finite()).then_some(d)
}

/// Solves the $2\times2$ system $Jd = -f$, by the pseudo-inverse when $J$ is (nearly) singular.
fn newton_step_unit(j: [[f64; 2]; 2], f: [f64; 2]) -> [f64; 2] {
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

/// More full Newton steps while the residual keeps falling and the step is above $10^{-17}$ of
/// the window (at most 100): the acceptance
/// tolerance is relative to the field's scale over the whole window, far above what a
/// converged iterate reaches; at a multiple root Newton converges only linearly, and these
/// steps bring the point into the root's blob as far as rounding allows.
fn polish(sys: &dyn Field, w: &Window, mut x: [f64; 2], mut fx: [f64; 2]) -> [f64; 2] {
    'steps: for _ in 0..100 {
        let j = sys.jacobian(0.0, x);
        let steps = [Some(newton_step(w, j, fx)), full_step(j, fx)];
        for d in steps.into_iter().flatten() {
            // Below the window's resolution a step only walks into subnormal numbers.
            if !(norm(w.vec_to_unit(d)) > 1e-17) {
                continue;
            }
            let xn = [x[0] + d[0], x[1] + d[1]];
            let fn_ = sys.f(0.0, xn);
            if norm(fn_) < norm(fx) {
                x = xn;
                fx = fn_;
                continue 'steps;
            }
        }
        break;
    }
    // A coordinate below 1e-15 of the window's side is 0 at the window's resolution: taken as
    // 0 when that is at least as good a root.
    let l = w.sides();
    for i in 0..2 {
        if x[i] != 0.0 && x[i].abs() <= 1e-15 * l[i] {
            let mut y = x;
            y[i] = 0.0;
            let fy = sys.f(0.0, y);
            if norm(fy) <= norm(fx) {
                x = y;
                fx = fy;
            }
        }
    }
    x
}

fn newton(sys: &dyn Field, w: &Window, mut x: [f64; 2], tol: f64) -> Option<[f64; 2]> {
    let mut fx = sys.f(0.0, x);
    for _ in 0..60 {
        let r = norm(fx);
        if !r.is_finite() {
            return None;
        }
        if r <= tol {
            return Some(polish(sys, w, x, fx));
        }
        let j = sys.jacobian(0.0, x);
        let mut moved = false;
        // The (least-squares where singular) Newton direction, damped; failing that, the full
        // step: a direction that does not reduce |f| by a tenth is tried with the other too.
        'dirs: for d in [Some(newton_step(w, j, fx)), full_step(j, fx)].into_iter().flatten() {
            let mut lam = 1.0;
            for _ in 0..30 {
                let xn = [x[0] + lam * d[0], x[1] + lam * d[1]];
                let fn_ = sys.f(0.0, xn);
                if norm(fn_) < r {
                    let good = norm(fn_) < 0.9 * r;
                    x = xn;
                    fx = fn_;
                    moved = true;
                    if good {
                        break 'dirs;
                    }
                    break;
                }
                lam *= 0.5;
            }
        }
        if !moved {
            return (r <= tol).then_some(x);
        }
    }
    (norm(fx) <= tol).then_some(x)
}

/// The largest $\\|f\\|$ on a $40 \times 40$ grid of the window (checking that $f$ is finite).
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

/// The residual tolerance $\tau = 10^{-9}\max_{\text{grid}}\\|f\\|$ (at most the contract's
/// $10^{-9}(1 + \max_{\text{grid}}\\|f\\|)$, and scale-free).
pub fn residual_tolerance(field_scale: f64) -> f64 {
    (1e-9 * field_scale).max(f64::MIN_POSITIVE)
}

/// Whether `p` and `q` belong to one connected piece of $\\{\\|f\\| \le 4\tau\\}$ (the segment
/// between them, sampled at 17 points, stays in it).
fn same_blob(sys: &dyn Field, p: [f64; 2], q: [f64; 2], tau: f64) -> bool {
    (0..=16).all(|k| {
        let s = k as f64 / 16.0;
        let x = [p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1])];
        norm(sys.f(0.0, x)) <= 4.0 * tau
    })
}

/// The 8 probe directions (unit vectors in window coordinates).
const PROBES: [[f64; 2]; 8] = [
    [1.0, 0.0],
    [-1.0, 0.0],
    [0.0, 1.0],
    [0.0, -1.0],
    [std::f64::consts::FRAC_1_SQRT_2, std::f64::consts::FRAC_1_SQRT_2],
    [-std::f64::consts::FRAC_1_SQRT_2, -std::f64::consts::FRAC_1_SQRT_2],
    [std::f64::consts::FRAC_1_SQRT_2, -std::f64::consts::FRAC_1_SQRT_2],
    [-std::f64::consts::FRAC_1_SQRT_2, std::f64::consts::FRAC_1_SQRT_2],
];

/// The largest step $s$ (window coordinates, doubling from $10^{-15}$ up to $10^{-2}$) with
/// $\\|f(x + s\\,d)\\| \le \tau$: how far the true root may be from `x` in direction `d`.
fn probe_radius(sys: &dyn Field, w: &Window, x: [f64; 2], d: [f64; 2], tau: f64) -> f64 {
    let l = w.sides();
    let at = |s: f64| [x[0] + s * d[0] * l[0], x[1] + s * d[1] * l[1]];
    let mut s = 1e-15;
    while s < 1e-2 {
        if !(norm(sys.f(0.0, at(2.0 * s))) <= tau) {
            break;
        }
        s *= 2.0;
    }
    s
}

/// The classification of a computed equilibrium of the smooth field.
struct PointClass {
    l: [Complex64; 2],
    v: [[f64; 2]; 2],
    kind: Kind,
    /// Uncertainties of the real parts and of the eigenvalues.
    tol: [f64; 2],
    zero: [f64; 2],
    j: [[f64; 2]; 2],
    /// The largest probe radius (window coordinates).
    radius: f64,
}

/// Eigenvalues, eigenvectors, kind, tolerances and the largest probe radius at a computed
/// equilibrium of the smooth field.
fn classify_point(sys: &dyn Field, w: &Window, x: [f64; 2], tau: f64) -> PointClass {
    let j = sys.jacobian(0.0, x);
    let (l, v) = eig(j);
    let l_sides = w.sides();
    // Spreads of the real parts (which decide stability) and of the eigenvalues themselves
    // (which decide whether one is zero: a nilpotent Jacobian's eigenvalues move like the
    // square root of the perturbation, along the imaginary axis as often as the real one).
    let mut spread = [0.0f64; 2];
    let mut spread_abs = [0.0f64; 2];
    let mut rmax: f64 = 0.0;
    let fin = |v: f64| if v.is_finite() { v } else { f64::INFINITY };
    for d in PROBES {
        let s = probe_radius(sys, w, x, d, tau);
        rmax = rmax.max(s);
        let xp = [x[0] + s * d[0] * l_sides[0], x[1] + s * d[1] * l_sides[1]];
        let (lp, _) = eig(sys.jacobian(0.0, xp));
        for i in 0..2 {
            spread[i] = spread[i].max(fin((lp[i].re - l[i].re).abs()));
            // Either pairing of the eigenvalues (a complex pair's order is a convention).
            let c = (lp[i] - l[i]).norm().min((lp[1 - i] - l[i]).norm());
            spread_abs[i] = spread_abs[i].max(fin(c));
        }
    }
    let floor = 1e-9 * max_abs(&j);
    let tol = [2.0 * spread[0] + floor, 2.0 * spread[1] + floor];
    let zero = [2.0 * spread_abs[0] + floor, 2.0 * spread_abs[1] + floor];
    let kind = if l[0].norm() <= zero[0] || l[1].norm() <= zero[1] { Kind::Degenerate } else { kind_of(l, tol) };
    PointClass { l, v, kind, tol, zero, j, radius: rmax }
}

/// Whether 0 lies in the convex hull of the vectors (an angular gap of at most $\pi$, to
/// $10^{-9}$ rad), with the distance of 0 from the hull (0 inside).
fn hull_contains_zero(vs: &[[f64; 2]], zero: f64) -> (bool, f64) {
    if vs.iter().any(|v| norm(*v) <= zero) {
        return (true, vs.iter().map(|v| norm(*v)).fold(f64::INFINITY, f64::min));
    }
    let mut ang: Vec<f64> = vs.iter().map(|v| v[1].atan2(v[0])).collect();
    ang.sort_by(f64::total_cmp);
    let n = ang.len();
    let mut gap = ang[0] + std::f64::consts::TAU - ang[n - 1];
    for k in 1..n {
        gap = gap.max(ang[k] - ang[k - 1]);
    }
    let inside = gap <= std::f64::consts::PI + 1e-9;
    // The distance from 0 to the hull's edges through pairs of the vectors.
    let mut dist = f64::INFINITY;
    for a in 0..n {
        for b in 0..n {
            let (p, q) = (vs[a], vs[b]);
            let pq = [q[0] - p[0], q[1] - p[1]];
            let l2 = pq[0] * pq[0] + pq[1] * pq[1];
            let t = if l2 == 0.0 { 0.0 } else { (-(p[0] * pq[0] + p[1] * pq[1]) / l2).clamp(0.0, 1.0) };
            dist = dist.min(norm([p[0] + t * pq[0], p[1] + t * pq[1]]));
        }
    }
    if inside && gap < std::f64::consts::PI - 1e-9 {
        dist = 0.0;
    }
    (inside, dist)
}

/// Signs of the switching functions at `x` (0 taken as +).
fn signs_at(sw: &[f64]) -> Vec<f64> {
    sw.iter().map(|v| if *v < 0.0 { -1.0 } else { 1.0 }).collect()
}

/// The one-sided fields $f^\pm$ of switching function `k` at `x`.
fn one_sided(sys: &dyn Field, k: usize, x: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    let mut s = signs_at(&sys.switching(x));
    s[k] = 1.0;
    let fp = sys.f_signed(0.0, x, &s);
    s[k] = -1.0;
    (fp, sys.f_signed(0.0, x, &s))
}

/// Distance from `x` to the switching curve `k` in window coordinates (first order).
fn unit_distance_to(sys: &dyn Field, w: &Window, k: usize, x: [f64; 2]) -> f64 {
    let s = sys.switching(x)[k];
    let g = sys.switching_gradient(k, x);
    let l = w.sides();
    let gu = norm([g[0] * l[0], g[1] * l[1]]);
    if s == 0.0 {
        0.0
    } else if gu > 0.0 {
        s.abs() / gu
    } else {
        f64::INFINITY
    }
}

/// The Filippov hull test at `x`: the switching curves through it, whether 0 is in the hull of
/// the one-sided fields of all their sign combinations, the distance of 0 from that hull, and
/// how the fields meet the curve.
fn filippov_test(sys: &dyn Field, w: &Window, x: [f64; 2], tau: f64) -> Option<(Vec<usize>, f64, Sliding)> {
    let sw = sys.switching(x);
    let active: Vec<usize> = (0..sw.len()).filter(|&k| unit_distance_to(sys, w, k, x) <= 1e-8).take(4).collect();
    if active.is_empty() {
        return None;
    }
    let base = signs_at(&sw);
    let mut vs = Vec::new();
    for m in 0..(1usize << active.len()) {
        let mut s = base.clone();
        for (b, &k) in active.iter().enumerate() {
            s[k] = if m >> b & 1 == 1 { 1.0 } else { -1.0 };
        }
        vs.push(w.vec_to_unit(sys.f_signed(0.0, x, &s)));
    }
    let l = w.sides();
    let tau_u = tau / l[0].min(l[1]);
    let (inside, dist) = hull_contains_zero(&vs, tau_u);
    if !inside {
        return None;
    }
    let sliding = if active.len() > 1 {
        Sliding::Intersection
    } else {
        let k = active[0];
        let (fp, fm) = one_sided(sys, k, x);
        if norm(fp) <= tau || norm(fm) <= tau {
            Sliding::Boundary
        } else {
            let n = sys.switching_gradient(k, x);
            let (a, b) = (n[0] * fp[0] + n[1] * fp[1], n[0] * fm[0] + n[1] * fm[1]);
            let tol = 1e-9 * norm(n) * norm(fp).max(norm(fm));
            if a < -tol && b > tol {
                Sliding::Attracting
            } else if a > tol && b < -tol {
                Sliding::Repelling
            } else {
                Sliding::Tangent
            }
        }
    };
    // The residual in the field's units (the hull test ran in window units).
    let dist_x = dist * l[0].min(l[1]);
    Some((active, dist_x, sliding))
}

/// $\sigma = (f^+\times f^-)/(|f^+||f^-|)$ in window coordinates on switching curve `k` (0
/// where a side's field vanishes).
fn sigma(sys: &dyn Field, w: &Window, k: usize, x: [f64; 2], tau: f64) -> f64 {
    let (fp, fm) = one_sided(sys, k, x);
    if norm(fp) <= tau || norm(fm) <= tau {
        return 0.0;
    }
    let (a, b) = (w.vec_to_unit(fp), w.vec_to_unit(fm));
    (a[0] * b[1] - a[1] * b[0]) / (norm(a) * norm(b))
}

/// Newton steps onto switching curve `k` along its gradient.
fn project(sys: &dyn Field, k: usize, mut q: [f64; 2]) -> [f64; 2] {
    for _ in 0..8 {
        let s = sys.switching(q)[k];
        let g = sys.switching_gradient(k, q);
        let gg = g[0] * g[0] + g[1] * g[1];
        if s == 0.0 || !(gg > 0.0) {
            break;
        }
        let qn = [q[0] - s * g[0] / gg, q[1] - s * g[1] / gg];
        if !(qn[0].is_finite() && qn[1].is_finite()) {
            break;
        }
        q = qn;
    }
    q
}

/// Filippov equilibria on the switching curves: isolated points and curves.
#[allow(clippy::type_complexity)]
fn filippov_equilibria(
    sys: &dyn Field,
    w: &Window,
    tau: f64,
) -> (Vec<([f64; 2], Vec<usize>, f64, Sliding)>, Vec<Vec<[f64; 2]>>) {
    let nsw = sys.switching(w.centre()).len();
    let mut points: Vec<([f64; 2], Vec<usize>, f64, Sliding)> = Vec::new();
    let mut segs: Vec<[[f64; 2]; 2]> = Vec::new();
    let member = |x: [f64; 2]| filippov_test(sys, w, x, tau).is_some();
    for k in 0..nsw {
        let curve = contour(&|x| sys.switching(x)[k], w, 161);
        for seg in curve {
            let (a, b) = (project(sys, k, seg[0]), project(sys, k, seg[1]));
            let m = project(sys, k, [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])]);
            let (sa, sb, sm) = (sigma(sys, w, k, a, tau), sigma(sys, w, k, b, tau), sigma(sys, w, k, m, tau));
            if sa.abs() <= 1e-9 && sb.abs() <= 1e-9 && sm.abs() <= 1e-9 {
                // sigma vanishes along the segment: a curve of equilibria where the hull holds.
                let (ma, mb) = (member(a), member(b));
                let cut = |inside: [f64; 2], outside: [f64; 2]| {
                    let (mut lo, mut hi) = (0.0, 1.0);
                    for _ in 0..50 {
                        let t = 0.5 * (lo + hi);
                        let q = [inside[0] + t * (outside[0] - inside[0]), inside[1] + t * (outside[1] - inside[1])];
                        if member(project(sys, k, q)) {
                            lo = t;
                        } else {
                            hi = t;
                        }
                    }
                    project(
                        sys,
                        k,
                        [inside[0] + lo * (outside[0] - inside[0]), inside[1] + lo * (outside[1] - inside[1])],
                    )
                };
                match (ma, mb) {
                    (true, true) => segs.push([a, b]),
                    (true, false) => segs.push([a, cut(a, b)]),
                    (false, true) => segs.push([cut(b, a), b]),
                    (false, false) => {}
                }
                continue;
            }
            if !(sa == 0.0 || sb == 0.0 || (sa < 0.0) != (sb < 0.0)) {
                continue;
            }
            // Bisection on the segment for the sign change of sigma.
            let at = |t: f64| project(sys, k, [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
            let q = if sa == 0.0 {
                a
            } else if sb == 0.0 {
                b
            } else {
                let (mut lo, mut hi, mut slo) = (0.0, 1.0, sa);
                for _ in 0..64 {
                    let t = 0.5 * (lo + hi);
                    let st = sigma(sys, w, k, at(t), tau);
                    if st == 0.0 {
                        lo = t;
                        hi = t;
                        break;
                    }
                    if (st < 0.0) == (slo < 0.0) {
                        lo = t;
                        slo = st;
                    } else {
                        hi = t;
                    }
                }
                at(0.5 * (lo + hi))
            };
            if !w.contains(q) {
                continue;
            }
            if let Some((active, res, sliding)) = filippov_test(sys, w, q, tau) {
                if !points.iter().any(|(p, ..)| w.unit_dist(*p, q) <= 1e-6) {
                    points.push((q, active, res, sliding));
                }
            }
        }
    }
    (points, chain(w, segs))
}

/// Joins segments that share end points (to $10^{-9}$ in window coordinates) into polylines.
fn chain(w: &Window, mut segs: Vec<[[f64; 2]; 2]>) -> Vec<Vec<[f64; 2]>> {
    let mut out = Vec::new();
    let close = |p: [f64; 2], q: [f64; 2]| w.unit_dist(p, q) <= 1e-9;
    while let Some(s) = segs.pop() {
        let mut line = vec![s[0], s[1]];
        loop {
            let mut grown = false;
            let mut i = 0;
            while i < segs.len() {
                let t = segs[i];
                let (first, last) = (line[0], line[line.len() - 1]);
                if close(t[0], last) {
                    line.push(t[1]);
                } else if close(t[1], last) {
                    line.push(t[0]);
                } else if close(t[1], first) {
                    line.insert(0, t[0]);
                } else if close(t[0], first) {
                    line.insert(0, t[1]);
                } else {
                    i += 1;
                    continue;
                }
                segs.swap_remove(i);
                grown = true;
            }
            if !grown {
                break;
            }
        }
        out.push(line);
    }
    out
}

/// At a smooth-field equilibrium on a kink: the eigenvalues of the one-sided Jacobians when
/// they differ (the field is not differentiable there).
fn kink_sides(sys: &dyn Field, w: &Window, x: [f64; 2], radius: f64) -> Option<Vec<[Complex64; 2]>> {
    let ks = sys.kinks(x);
    if ks.is_empty() {
        return None;
    }
    let l = w.sides();
    let h = 1e-7;
    let mut sides = Vec::new();
    for (j, v) in ks.iter().enumerate() {
        let kj = |p: [f64; 2]| sys.kinks(p)[j];
        let g = [
            (kj([x[0] + h * l[0], x[1]]) - kj([x[0] - h * l[0], x[1]])) / (2.0 * h),
            (kj([x[0], x[1] + h * l[1]]) - kj([x[0], x[1] - h * l[1]])) / (2.0 * h),
        ];
        let gn = norm(g);
        if !(gn > 0.0) || v.abs() / gn > radius.max(1e-9) {
            continue;
        }
        let n = [g[0] / gn, g[1] / gn];
        let eta = 1e-7;
        let jp = sys.jacobian(0.0, [x[0] + eta * n[0] * l[0], x[1] + eta * n[1] * l[1]]);
        let jm = sys.jacobian(0.0, [x[0] - eta * n[0] * l[0], x[1] - eta * n[1] * l[1]]);
        let scale = max_abs(&jp).max(max_abs(&jm));
        let diff = (0..4).map(|e| (jp[e / 2][e % 2] - jm[e / 2][e % 2]).abs()).fold(0.0, f64::max);
        if diff > 1e-5 * scale {
            sides.push(eig(jp).0);
            sides.push(eig(jm).0);
        }
    }
    (!sides.is_empty()).then_some(sides)
}

/// Finds and classifies every equilibrium of an autonomous field in the window.
///
/// # Errors
/// [`PhaseError::NotFinite`] when the field is not finite on the window's grid.
pub fn equilibria(sys: &dyn Field, w: &Window) -> Result<Equilibria, PhaseError> {
    let scale = field_scale(sys, w)?;
    let tau = residual_tolerance(scale);
    if scale == 0.0 {
        return Ok(Equilibria { field_scale: 0.0, tolerance: 0.0, field_vanishes: true, ..Default::default() });
    }
    let mut starts = w.grid(40);
    // Starts on the kinks too: an equilibrium on a kink (the origin of x2' = ... - |x2|) can
    // have a Newton basin narrower than the grid's spacing.
    let nk = sys.kinks(w.centre()).len().min(16);
    for j in 0..nk {
        for seg in contour(&|x| sys.kinks(x)[j], w, 81) {
            starts.push(seg[0]);
        }
    }
    let found: Vec<[f64; 2]> =
        starts.par_iter().filter_map(|&p| newton(sys, w, p, tau * 1e-3).or_else(|| newton(sys, w, p, tau))).collect();
    let mut pts: Vec<[f64; 2]> = Vec::new();
    for p in found {
        if !w.contains(p) || !(norm(sys.f(0.0, p)) <= tau) {
            continue;
        }
        if !pts.iter().any(|q| w.unit_dist(p, *q) <= 1e-9) {
            pts.push(p);
        }
    }
    // Points on switching curves: Filippov's test decides (the field's value there, with
    // sgn(0) = 0, is not one of its one-sided limits).
    let nsw = sys.switching(w.centre()).len();
    let (mut fil, fil_curves) = if nsw > 0 { filippov_equilibria(sys, w, tau) } else { (Vec::new(), Vec::new()) };
    let mut smooth = Vec::new();
    for p in pts {
        if (0..nsw).any(|k| unit_distance_to(sys, w, k, p) <= 1e-8) {
            if let Some((active, res, sliding)) = filippov_test(sys, w, p, tau) {
                if !fil.iter().any(|(q, ..)| w.unit_dist(*q, p) <= 1e-6) {
                    fil.push((p, active, res, sliding));
                }
            }
        } else {
            smooth.push(p);
        }
    }
    fil.retain(|(p, ..)| !fil_curves.iter().any(|c| near_polyline(w, *p, c, 1e-6)));
    // Separate points on curves of equilibria.
    let speed = w.grid(40).iter().map(|q| norm(w.vec_to_unit(sys.f(0.0, *q)))).fold(0.0, f64::max);
    let mut curves: Vec<Vec<[f64; 2]>> = Vec::new();
    let mut isolated = Vec::new();
    // A point in the same near-zero set as a curve belongs to it (for a very degenerate root
    // the set where |f| is at rounding level is itself a short arc).
    let on_curve = |p: [f64; 2], c: &[[f64; 2]]| {
        near_polyline(w, p, c, 1e-4) || c.iter().any(|q| w.unit_dist(p, *q) <= 0.01 && same_blob(sys, p, *q, tau))
    };
    for p in smooth {
        if curves.iter().any(|c| on_curve(p, c)) {
            continue;
        }
        if let Some(c) = trace_curve(sys, p, w, tau, speed) {
            curves.push(c);
        } else {
            isolated.push(p);
        }
    }
    // Clusters of near-roots: one equilibrium each, represented by the least residual.
    let mut reps: Vec<[f64; 2]> = Vec::new();
    let mut order: Vec<[f64; 2]> = isolated.into_iter().filter(|p| !curves.iter().any(|c| on_curve(*p, c))).collect();
    order.sort_by(|a, b| norm(sys.f(0.0, *a)).total_cmp(&norm(sys.f(0.0, *b))));
    for p in order {
        if !reps.iter().any(|q| w.unit_dist(p, *q) <= 1e-9 || (w.unit_dist(p, *q) <= 0.1 && same_blob(sys, p, *q, tau)))
        {
            reps.push(p);
        }
    }
    let mut points: Vec<Equilibrium> = reps
        .into_iter()
        .map(|x| {
            let c = classify_point(sys, w, x, tau);
            let residual = norm(sys.f(0.0, x));
            let (kind, nature) = match kink_sides(sys, w, x, c.radius) {
                Some(one_sided) => (Kind::Degenerate, Nature::Nonsmooth { one_sided }),
                None => (c.kind, Nature::Smooth),
            };
            Equilibrium {
                x,
                eigenvalues: c.l,
                eigenvectors: c.v,
                kind,
                residual,
                jacobian: c.j,
                nature,
                eigenvalue_tolerance: c.tol,
                zero_tolerance: c.zero,
            }
        })
        .collect();
    for (x, switching, residual, sliding) in fil {
        let j = sys.jacobian(0.0, x);
        let (eigenvalues, eigenvectors) = eig(j);
        points.push(Equilibrium {
            x,
            eigenvalues,
            eigenvectors,
            kind: Kind::Degenerate,
            residual,
            jacobian: j,
            nature: Nature::Filippov { switching, sliding },
            eigenvalue_tolerance: [f64::INFINITY; 2],
            zero_tolerance: [f64::INFINITY; 2],
        });
    }
    points.sort_by(|a, b| a.x[0].total_cmp(&b.x[0]).then(a.x[1].total_cmp(&b.x[1])));
    Ok(Equilibria {
        points,
        curves,
        filippov_curves: fil_curves,
        field_scale: scale,
        tolerance: tau,
        field_vanishes: false,
    })
}

/// Whether `p` is within `tol` (window coordinates) of the polyline `c`.
fn near_polyline(w: &Window, p: [f64; 2], c: &[[f64; 2]], tol: f64) -> bool {
    let pu = w.to_unit(p);
    let cu: Vec<[f64; 2]> = c.iter().map(|q| w.to_unit(*q)).collect();
    cu.windows(2).any(|s| {
        let (a, b) = (s[0], s[1]);
        let ab = [b[0] - a[0], b[1] - a[1]];
        let l2 = ab[0] * ab[0] + ab[1] * ab[1];
        let t = if l2 == 0.0 { 0.0 } else { (((pu[0] - a[0]) * ab[0] + (pu[1] - a[1]) * ab[1]) / l2).clamp(0.0, 1.0) };
        norm([pu[0] - a[0] - t * ab[0], pu[1] - a[1] - t * ab[1]]) <= tol
    }) || cu.iter().any(|q| norm([pu[0] - q[0], pu[1] - q[1]]) <= tol)
}

/// If `p` lies on a curve of equilibria (singular Jacobian whose null direction stays on
/// $f = 0$), traces it both ways to the window's edge (steps of $2\cdot10^{-3}$ in window
/// coordinates, at most 2000 points each way). Every point must be polished to
/// $10^{-3}\tau$: on a true curve $f$ vanishes to rounding, while the near-zero blob of a
/// degenerate isolated root (residuals about $\tau$) only looks like a short curve.
fn trace_curve(sys: &dyn Field, p: [f64; 2], w: &Window, tol: f64, speed: f64) -> Option<Vec<[f64; 2]>> {
    let l = w.sides();
    let unit_j = |x: [f64; 2]| {
        let j = sys.jacobian(0.0, x);
        [[j[0][0], j[0][1] * l[1] / l[0]], [j[1][0] * l[0] / l[1], j[1][1]]]
    };
    let ju = unit_j(p);
    let scale = max_abs(&ju);
    let det = ju[0][0] * ju[1][1] - ju[0][1] * ju[1][0];
    if det.abs() > 1e-8 * scale * scale.max(1e-300) && scale > 0.0 {
        return None;
    }
    let tight = 1e-3 * tol;
    if !(norm(sys.f(0.0, p)) <= tight) {
        return None;
    }
    // A Jacobian that changes the field by less than 1e-9 of its scale across the window is
    // zero: every direction is a null direction.
    let rank0 = |ju: &[[f64; 2]; 2]| max_abs(ju) <= 1e-9 * speed;
    // The null direction in window coordinates, mapped back to x.
    let null = |ju: [[f64; 2]; 2]| -> [f64; 2] {
        let a = [ju[0][0], ju[0][1]];
        let b = [ju[1][0], ju[1][1]];
        let r = if norm(a) >= norm(b) { a } else { b };
        let n = norm(r);
        let u = if n == 0.0 { [1.0, 0.0] } else { [-r[1] / n, r[0] / n] };
        [u[0] * l[0], u[1] * l[1]]
    };
    let hu = 2e-3;
    let step = |v: [f64; 2]| hu / norm(w.vec_to_unit(v)).max(f64::MIN_POSITIVE);
    let candidates = if rank0(&ju) { vec![[l[0], 0.0], [0.0, l[1]]] } else { vec![null(ju)] };
    let on_curve = |guess: [f64; 2]| -> Option<[f64; 2]> {
        let xn = newton(sys, w, guess, tol)?;
        (norm(sys.f(0.0, xn)) <= tight && w.unit_dist(xn, guess) <= 0.1 * hu).then_some(xn)
    };
    let v = candidates.into_iter().find(|v| {
        let h = step(*v);
        on_curve([p[0] + h * v[0], p[1] + h * v[1]]).is_some()
    })?;
    let mut both = Vec::new();
    for sgn in [1.0, -1.0] {
        let mut pts = Vec::new();
        let mut x = p;
        let mut dir = [sgn * v[0], sgn * v[1]];
        for _ in 0..2000 {
            let h = step(dir);
            let guess = [x[0] + h * dir[0], x[1] + h * dir[1]];
            let Some(xn) = on_curve(guess) else { break };
            if !w.contains(xn) || w.unit_dist(xn, x) < 0.1 * hu {
                break;
            }
            let jn = unit_j(xn);
            if !rank0(&jn) {
                let nd = null(jn);
                dir = if dot2(nd, w.vec_to_unit(dir), l) >= 0.0 { nd } else { [-nd[0], -nd[1]] };
            }
            pts.push(xn);
            x = xn;
            // A closed curve of equilibria: back at the start.
            if pts.len() > 10 && w.unit_dist(xn, p) < 0.5 * hu {
                break;
            }
        }
        let closed = pts.len() > 10 && pts.last().is_some_and(|q| w.unit_dist(*q, p) < 0.5 * hu);
        both.push(pts);
        if closed {
            both.push(Vec::new());
            break;
        }
    }
    let mut curve: Vec<[f64; 2]> = both[1].iter().rev().copied().collect();
    curve.push(p);
    curve.extend(both[0].iter().copied());
    Some(curve)
}

/// The dot product of `a` (x coordinates) with `bu` (window coordinates), in window coordinates.
fn dot2(a: [f64; 2], bu: [f64; 2], l: [f64; 2]) -> f64 {
    a[0] / l[0] * bu[0] + a[1] / l[1] * bu[1]
}
