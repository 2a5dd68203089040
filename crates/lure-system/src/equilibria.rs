//! Every equilibrium of $f(x, u^0) = 0$ in a box, certified by the Krawczyk operator with
//! branch and bound, and the kind of each.

use crate::error::SystemError;
use crate::rigor::{excludes_zero, fix};
use crate::spectrum::{eigenvalues, hyperbolicity, invariant_subspaces};
use crate::system::{Smoothness, System, Window};
use lure_expr::Interval;
use nalgebra::DMatrix;
use num_complex::Complex64;
use std::collections::VecDeque;

/// The work budget and knobs of [`System::equilibria`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EquilibriumOptions {
    /// Most boxes examined (each: one interval evaluation of $f$ and of its Jacobian, one
    /// $n \times n$ inverse and one Krawczyk step). Default 50 000.
    pub max_boxes: usize,
    /// Most singular value decompositions in each hyperbolicity proof. Default 4000.
    pub hyperbolicity_budget: usize,
}

impl Default for EquilibriumOptions {
    fn default() -> Self {
        EquilibriumOptions { max_boxes: 50_000, hyperbolicity_budget: 4000 }
    }
}

/// The kind of an equilibrium, from its linearisation (CLI names in [`Kind::as_str`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Every eigenvalue in the open left half-plane (proved): locally asymptotically stable.
    Stable,
    /// Every eigenvalue in the open right half-plane (proved).
    Unstable,
    /// Eigenvalues on both sides, none on the imaginary axis (proved).
    Saddle,
    /// Some eigenvalue's real part is not provably away from zero: the linearisation is
    /// inconclusive.
    NonHyperbolic,
}

impl Kind {
    /// `"stable"`, `"unstable"`, `"saddle"` or `"non_hyperbolic"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Stable => "stable",
            Kind::Unstable => "unstable",
            Kind::Saddle => "saddle",
            Kind::NonHyperbolic => "non_hyperbolic",
        }
    }
}

/// One certified equilibrium.
#[derive(Debug, Clone, PartialEq)]
pub struct Equilibrium {
    /// The point reported: the midpoint of [`Equilibrium::enclosure`].
    pub x: Vec<f64>,
    /// A box holding exactly one equilibrium, the one reported (a few ulps wide after the
    /// Krawczyk refinement).
    pub enclosure: Vec<Interval>,
    /// Whether the enclosure reaches past the window's boundary: the equilibrium lies within
    /// it, at most its width outside the window.
    pub on_boundary: bool,
    /// $A = \partial f/\partial x$ at [`Equilibrium::x`] (exact symbolic derivatives).
    pub jacobian: DMatrix<f64>,
    /// Eigenvalues of $A$, sorted by real part.
    pub eigenvalues: Vec<Complex64>,
    /// The kind, proved by [`crate::spectrum::hyperbolicity`] (else non-hyperbolic).
    pub kind: Kind,
    /// The number of eigenvalues with positive real part (proved when the kind is not
    /// [`Kind::NonHyperbolic`]; as computed otherwise).
    pub unstable_dimension: usize,
    /// A lower bound of the distance of the linearisation to the matrices with an
    /// imaginary-axis eigenvalue, after the uncertainty of the Jacobian over the enclosure;
    /// `None` when not proved positive.
    pub hyperbolicity_margin: Option<f64>,
    /// Why the kind is [`Kind::NonHyperbolic`] (`None` otherwise).
    pub reason: Option<String>,
    /// Orthonormal basis ($n \times k$) of the stable invariant subspace of $A$, for a
    /// hyperbolic equilibrium.
    pub stable_basis: Option<DMatrix<f64>>,
    /// Orthonormal basis of the unstable invariant subspace of $A$.
    pub unstable_basis: Option<DMatrix<f64>>,
}

/// What the undecided boxes of one connected cluster look like.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SetShape {
    /// Many small boxes spread along a set much larger than one box: a curve or manifold of
    /// non-isolated equilibria (or of near-equilibria) — not isolated points.
    Manifold,
    /// A compact cluster of small boxes: a degenerate (singular) equilibrium, a tight
    /// group of equilibria, or an equilibrium where the field is not smooth.
    Cluster,
}

/// A connected set of undecided boxes.
#[derive(Debug, Clone, PartialEq)]
pub struct EquilibriumSet {
    /// Curve/manifold or compact cluster.
    pub shape: SetShape,
    /// The number of boxes.
    pub boxes: usize,
    /// Their hull.
    pub hull: Vec<Interval>,
    /// The dimension suggested by how the box count scales with the extent
    /// ($\log N / \log(\text{extent}/\text{box width})$, rounded), for a manifold.
    pub dimension_estimate: Option<usize>,
    /// The midpoints of (up to 256 of) its boxes, sorted along the coordinate of largest
    /// extent: a polyline along a curve of equilibria.
    pub points: Vec<Vec<f64>>,
    /// The largest $\\|f\\|_\infty$ at those midpoints.
    pub max_residual: f64,
}

/// The boxes that remain undecided.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Undecided {
    /// How many.
    pub count: usize,
    /// Their hull (`None` when there are none).
    pub hull: Option<Vec<Interval>>,
    /// Their connected components (boxes that touch), each described.
    pub sets: Vec<EquilibriumSet>,
}

/// The answer of [`System::equilibria`]: every field of the `lure equilibria` JSON.
#[derive(Debug, Clone, PartialEq)]
pub struct EquilibriaReport {
    /// The certified equilibria, sorted by $x_1$, then $x_2$, ...; each once.
    pub equilibria: Vec<Equilibrium>,
    /// Every sub-box of the window was either excluded ($0 \notin F(X)$ or
    /// $K(X) \cap X = \emptyset$) or holds exactly one equilibrium, listed.
    pub complete: bool,
    /// What was left undecided when `complete` is false.
    pub undecided: Undecided,
    /// Boxes examined.
    pub boxes: usize,
    /// The budget it was given.
    pub max_boxes: usize,
    /// Remarks (why the search is incomplete, what was assumed).
    pub notes: Vec<String>,
}

/// Relative width below which a box is no longer bisected.
const MIN_WIDTH: f64 = 1e-10;
/// Relative width below which an epsilon-inflated Krawczyk step is tried around a Newton
/// point.
const INFLATE_WIDTH: f64 = 1e-4;

struct Solver<'a> {
    sys: &'a System,
    n: usize,
    scale: Vec<f64>,
    lipschitz: bool,
}

enum Step {
    Excluded,
    Unique(Vec<Interval>),
    Narrowed(Vec<Interval>),
    Failed,
}

fn mid(v: Interval) -> f64 {
    let m = 0.5 * v.lo + 0.5 * v.hi;
    m.clamp(v.lo, v.hi)
}

fn subset(a: &[Interval], b: &[Interval]) -> bool {
    a.iter().zip(b).all(|(p, q)| q.lo <= p.lo && p.hi <= q.hi)
}

fn meets(a: &[Interval], b: &[Interval]) -> bool {
    a.iter().zip(b).all(|(p, q)| p.lo <= q.hi && q.lo <= p.hi)
}

impl Solver<'_> {
    fn rel_width(&self, x: &[Interval]) -> f64 {
        x.iter().zip(&self.scale).map(|(v, s)| v.width() / s).fold(0.0, f64::max)
    }

    fn jacobian_box(&self, x: &[Interval]) -> Vec<Interval> {
        if self.lipschitz {
            // Clarke's generalised Jacobian at a point of X is made of limits of gradients from
            // a neighbourhood of the point: evaluate on a slightly larger box.
            let wide: Vec<Interval> = x
                .iter()
                .zip(&self.scale)
                .map(|(v, s)| Interval { lo: v.lo - 1e-12 * s, hi: v.hi + 1e-12 * s })
                .collect();
            self.sys.jacobian_box_raw(&wide)
        } else {
            self.sys.jacobian_box_raw(x)
        }
    }

    /// One Krawczyk step $K(X) = c - Y F(c) + (I - Y J(X))(X - c)$ (Krawczyk, "Newton-Algorithmen
    /// zur Bestimmung von Nullstellen mit Fehlerschranken", Computing 4, 1969; Moore, Kearfott
    /// and Cloud, *Introduction to Interval Analysis*, SIAM 2009, ch. 8).
    fn krawczyk(&self, x: &[Interval], center: Option<&[f64]>) -> Step {
        let n = self.n;
        let c: Vec<f64> = match center {
            Some(c) => c.to_vec(),
            None => x.iter().map(|v| mid(*v)).collect(),
        };
        let pc: Vec<Interval> = c.iter().map(|&v| Interval::point(v)).collect();
        let fc = self.sys.eval_box(&pc);
        if fc.iter().any(|v| v.is_nan() || !v.lo.is_finite() || !v.hi.is_finite()) {
            return Step::Failed;
        }
        let jx = self.jacobian_box(x);
        if jx.iter().any(|v| v.is_nan() || !v.lo.is_finite() || !v.hi.is_finite()) {
            return Step::Failed;
        }
        let jm = DMatrix::from_fn(n, n, |i, j| mid(jx[i * n + j]));
        let Some(y) = jm.try_inverse() else {
            return Step::Failed;
        };
        if y.iter().any(|v| !v.is_finite()) {
            return Step::Failed;
        }
        let dx: Vec<Interval> = x.iter().zip(&c).map(|(v, &ci)| fix(*v - Interval::point(ci))).collect();
        // The mean-value form F(c) + J(X)(X - c), often much tighter than F(X) on small boxes.
        for i in 0..n {
            let mut acc = fc[i];
            for j in 0..n {
                acc = fix(acc + fix(jx[i * n + j] * dx[j]));
            }
            if excludes_zero(acc) {
                return Step::Excluded;
            }
        }
        let mut k = Vec::with_capacity(n);
        for i in 0..n {
            let mut acc = Interval::point(c[i]);
            for j in 0..n {
                acc = fix(acc - fix(Interval::point(y[(i, j)]) * fc[j]));
            }
            for l in 0..n {
                let mut m = Interval::point(if i == l { 1.0 } else { 0.0 });
                for j in 0..n {
                    m = fix(m - fix(Interval::point(y[(i, j)]) * jx[j * n + l]));
                }
                acc = fix(acc + fix(m * dx[l]));
            }
            if acc.is_nan() {
                return Step::Failed;
            }
            k.push(acc);
        }
        if k.iter().zip(x).any(|(p, q)| p.hi < q.lo || q.hi < p.lo) {
            return Step::Excluded;
        }
        if k.iter().zip(x).all(|(p, q)| q.lo < p.lo && p.hi < q.hi) {
            return Step::Unique(k);
        }
        Step::Narrowed(k.iter().zip(x).map(|(p, q)| Interval { lo: p.lo.max(q.lo), hi: p.hi.min(q.hi) }).collect())
    }

    /// Narrows a certified box by repeated Krawczyk steps $X \leftarrow K(X) \cap X$ until
    /// nothing changes (at most 60 steps).
    fn refine(&self, mut e: Vec<Interval>) -> Vec<Interval> {
        for _ in 0..60 {
            let next: Vec<Interval> = match self.krawczyk(&e, None) {
                Step::Unique(k) | Step::Narrowed(k) => {
                    k.iter().zip(&e).map(|(p, q)| Interval { lo: p.lo.max(q.lo), hi: p.hi.min(q.hi) }).collect()
                }
                _ => break,
            };
            if next == e {
                break;
            }
            e = next;
        }
        e
    }

    /// A Newton point from the box's midpoint (at most 30 steps with the point Jacobian).
    fn newton(&self, x: &[Interval]) -> Option<Vec<f64>> {
        let n = self.n;
        let u = self.sys.nominal_inputs();
        let mut p: Vec<f64> = x.iter().map(|v| mid(*v)).collect();
        for _ in 0..30 {
            let f = self.sys.eval(&p, u, 0.0);
            let j = self.sys.jacobian_x(&p, u, 0.0);
            let step = j.lu().solve(&nalgebra::DVector::from_vec(f))?;
            let mut small = true;
            for i in 0..n {
                p[i] -= step[i];
                if !p[i].is_finite() {
                    return None;
                }
                if step[i].abs() > 1e-15 * self.scale[i] {
                    small = false;
                }
            }
            if small {
                break;
            }
        }
        Some(p)
    }
}

/// The point reported for an enclosure: Newton's method from its midpoint (at most 8 steps),
/// kept while it stays inside the enclosure and lowers $\\|f\\|_\infty$.
fn polish(sys: &System, e: &[Interval]) -> Vec<f64> {
    let u = sys.nominal_inputs();
    let norm = |p: &[f64]| sys.eval(p, u, 0.0).iter().map(|v| v.abs()).fold(0.0, f64::max);
    let mut x: Vec<f64> = e.iter().map(|v| mid(*v)).collect();
    let mut r = norm(&x);
    for _ in 0..8 {
        let j = sys.jacobian_x(&x, u, 0.0);
        let Some(step) = j.lu().solve(&nalgebra::DVector::from_vec(sys.eval(&x, u, 0.0))) else {
            break;
        };
        let y: Vec<f64> = x.iter().zip(step.iter()).map(|(a, b)| a - b).collect();
        let ry = norm(&y);
        if !(ry < r) || !y.iter().zip(e).all(|(v, b)| b.contains(*v)) {
            break;
        }
        (x, r) = (y, ry);
    }
    x
}

impl System {
    /// Every equilibrium of $f(x, u^0) = 0$ in `window`, each certified unique in a small box,
    /// none twice, with its linearisation and kind.
    ///
    /// **Algorithm.** Branch and bound on boxes, breadth first, within `options.max_boxes`:
    /// a box $X$ is *excluded* when the interval extension $F(X)$ misses 0 in some component,
    /// or when the Krawczyk image $K(X)$ misses $X$; it holds exactly one zero when
    /// $K(X) \subset \operatorname{int} X$ (Krawczyk 1969; Moore, Kearfott & Cloud 2009, ch. 8); else $X \leftarrow K(X) \cap X$ when that halves the box, otherwise $X$ is
    /// bisected across its widest side relative to the window. The interval Jacobian $J(X)$
    /// is the interval evaluation of the exact symbolic derivatives (constants folded only when
    /// exact). A box smaller than $10^{-4}$ of the window that resists is retried by
    /// $\varepsilon$-inflation (Rump, "Solving algebraic problems with high accuracy", 1983): Newton's method from its midpoint, then the
    /// Krawczyk test on the hull of the box and the Newton point widened by 10 % — this
    /// certifies the zeros that lie on a bisection face. A certified zero's box is refined by
    /// repeated $K(X) \cap X$; two certificates whose enclosure lies in the other's box are one
    /// zero.
    ///
    /// **Completeness.** `complete` is true when every box was decided. Boxes still open at the
    /// budget, or smaller than $10^{-10}$ of the window and still undecided (a singular
    /// Jacobian, a curve of equilibria), are reported in `undecided`, grouped into connected
    /// sets; a set spread over many box widths is a [`SetShape::Manifold`]: a curve or manifold
    /// of equilibria rather than points.
    ///
    /// **Nonsmooth fields.** With `abs` or `sat` (Lipschitz), the derivative of `abs` is `sgn`
    /// and of `sat` its slope, whose interval extensions give $[-1, 1]$ and $[0, 1]$ across a
    /// kink: $J$ evaluated on a slightly widened box encloses Clarke's generalised Jacobian,
    /// and Clarke's mean value theorem (Clarke, *Optimization and Nonsmooth Analysis*, 1983,
    /// §2.5–2.6: the gradient formula and the mean value theorem for the generalised Jacobian) keeps the Krawczyk proof valid. With `sgn` (discontinuous) boxes
    /// are only excluded; those that remain are undecided.
    ///
    /// **Kind.** At each equilibrium $A = J(x)$ is evaluated in floating point; the true
    /// Jacobian at the true zero lies in the interval $J(E)$ of the enclosure $E$, so
    /// $|A_{\text{true}} - A| \le R$ entrywise, and [`crate::spectrum::hyperbolicity`] proves
    /// that no eigenvalue of any such matrix is on the imaginary axis; then the kind follows
    /// from the signs of the computed eigenvalues. Otherwise the kind is
    /// [`Kind::NonHyperbolic`] with a reason.
    ///
    /// ```
    /// use lure_system::{EquilibriumOptions, Kind, System, Window};
    /// // x1' = x1 - x1^3, x2' = -x2: equilibria (-1, 0), (0, 0), (1, 0).
    /// let s = System::parse(&["x1 - x1^3", "-x2"])?;
    /// let r = s.equilibria(&Window::cube(2, -2.0, 2.5)?, &EquilibriumOptions::default())?;
    /// assert!(r.complete);
    /// assert_eq!(r.equilibria.len(), 3);
    /// assert_eq!(r.equilibria[1].kind, Kind::Saddle);
    /// assert!((r.equilibria[2].x[0] - 1.0).abs() < 1e-15);
    /// # Ok::<(), lure_system::SystemError>(())
    /// ```
    ///
    /// # Errors
    /// [`SystemError::WrongCount`] when the window's dimension is not $n$,
    /// [`SystemError::TimeDependent`] for a right-hand side using `t`,
    /// [`SystemError::ZeroBudget`].
    pub fn equilibria(&self, window: &Window, options: &EquilibriumOptions) -> Result<EquilibriaReport, SystemError> {
        let n = self.states();
        if window.dim() != n {
            return Err(SystemError::WrongCount { field: "window", expected: n, got: window.dim() });
        }
        if let Some(i) = self.time_dependent() {
            return Err(SystemError::TimeDependent { field: format!("x{}", i + 1) });
        }
        if options.max_boxes == 0 {
            return Err(SystemError::ZeroBudget);
        }
        let win = window.sides().to_vec();
        let solver = Solver {
            sys: self,
            n,
            scale: win.iter().map(|v| v.width()).collect(),
            lipschitz: self.smoothness() == Smoothness::Lipschitz,
        };
        let use_krawczyk = self.smoothness() != Smoothness::Discontinuous;
        let mut notes = Vec::new();
        if !use_krawczyk {
            notes.push(
                "the right-hand side is discontinuous (sgn): boxes are only excluded, never certified".to_string(),
            );
        }
        // (certified box, enclosure)
        let mut found: Vec<(Vec<Interval>, Vec<Interval>)> = Vec::new();
        let mut undecided: Vec<Vec<Interval>> = Vec::new();
        let mut overlap = false;
        let mut queue: VecDeque<Vec<Interval>> = VecDeque::from([win.clone()]);
        let mut boxes = 0usize;
        let record = |found: &mut Vec<(Vec<Interval>, Vec<Interval>)>, overlap: &mut bool, cert: Vec<Interval>| {
            let e = solver.refine(cert.clone());
            if !meets(&e, &win) {
                return;
            }
            for (b, f) in found.iter() {
                if subset(&e, b) || subset(f, &cert) {
                    return;
                }
                if meets(&e, f) {
                    *overlap = true;
                }
            }
            found.push((cert, e));
        };
        while let Some(x) = queue.pop_front() {
            if boxes >= options.max_boxes {
                undecided.push(x);
                undecided.extend(queue.drain(..));
                break;
            }
            boxes += 1;
            let fx = self.eval_box(&x);
            if fx.iter().any(|v| excludes_zero(*v)) {
                continue;
            }
            let w = solver.rel_width(&x);
            if use_krawczyk {
                match solver.krawczyk(&x, None) {
                    Step::Excluded => continue,
                    Step::Unique(_) => {
                        record(&mut found, &mut overlap, x);
                        continue;
                    }
                    Step::Narrowed(k) if solver.rel_width(&k) < 0.5 * w => {
                        queue.push_back(k);
                        continue;
                    }
                    _ => {}
                }
                if w < INFLATE_WIDTH {
                    if let Some(p) = solver.newton(&x) {
                        let wide: Vec<Interval> = x
                            .iter()
                            .zip(&p)
                            .zip(&solver.scale)
                            .map(|((v, &pi), s)| {
                                let h = v.hull(Interval::point(pi));
                                let r = 0.1 * h.width() + 1e-14 * s;
                                Interval { lo: h.lo - r, hi: h.hi + r }
                            })
                            .collect();
                        if let Step::Unique(_) = solver.krawczyk(&wide, Some(&p)) {
                            record(&mut found, &mut overlap, wide);
                            continue;
                        }
                    }
                }
            }
            if w < MIN_WIDTH {
                undecided.push(x);
                continue;
            }
            let (i, _) = x
                .iter()
                .zip(&solver.scale)
                .map(|(v, s)| v.width() / s)
                .enumerate()
                .fold((0, -1.0), |acc, (i, r)| if r > acc.1 { (i, r) } else { acc });
            // Split a little off the midpoint, so that round values (an equilibrium at the
            // origin of a symmetric window) rarely fall on a face.
            let cut = x[i].lo + 0.498_046_875 * x[i].width();
            let (mut a, mut b) = (x.clone(), x);
            a[i] = Interval { lo: a[i].lo, hi: cut };
            b[i] = Interval { lo: cut, hi: b[i].hi };
            queue.push_back(a);
            queue.push_back(b);
        }
        if overlap {
            notes.push(
                "two certified enclosures overlap without one lying in the other's box: they may be one equilibrium"
                    .to_string(),
            );
        }
        let mut equilibria = Vec::with_capacity(found.len());
        for (_, e) in &found {
            equilibria.push(self.classify(e, &win, options.hyperbolicity_budget)?);
        }
        equilibria.sort_by(|p, q| {
            p.x.iter().zip(&q.x).map(|(a, b)| a.total_cmp(b)).find(|o| o.is_ne()).unwrap_or(std::cmp::Ordering::Equal)
        });
        let complete = undecided.is_empty() && !overlap;
        if boxes >= options.max_boxes && !undecided.is_empty() {
            notes.push(format!("the budget of {} boxes was spent", options.max_boxes));
        }
        let undecided = self.describe_undecided(undecided, &solver.scale);
        Ok(EquilibriaReport { equilibria, complete, undecided, boxes, max_boxes: options.max_boxes, notes })
    }

    fn classify(&self, e: &[Interval], win: &[Interval], budget: usize) -> Result<Equilibrium, SystemError> {
        let n = self.states();
        let u = self.nominal_inputs();
        let x = polish(self, e);
        let a = self.jacobian_x(&x, u, 0.0);
        let on_boundary = !subset(e, win);
        let mut reason = None;
        if a.iter().any(|v| !v.is_finite()) {
            return Ok(Equilibrium {
                x,
                enclosure: e.to_vec(),
                on_boundary,
                jacobian: a,
                eigenvalues: Vec::new(),
                kind: Kind::NonHyperbolic,
                unstable_dimension: 0,
                hyperbolicity_margin: None,
                reason: Some("linearisation inconclusive: the Jacobian is not finite there".to_string()),
                stable_basis: None,
                unstable_basis: None,
            });
        }
        let ev = eigenvalues(&a)?;
        let jbox = self.jacobian_enclosure(e);
        let radius = DMatrix::from_fn(n, n, |i, j| {
            let v = jbox[i * n + j];
            let r = (v.hi - a[(i, j)]).max(a[(i, j)] - v.lo);
            if r.is_nan() {
                f64::INFINITY
            } else {
                r.max(0.0)
            }
        });
        let h = hyperbolicity(&a, &radius, budget);
        let unstable = ev.iter().filter(|z| z.re > 0.0).count();
        let (kind, margin) = if h.proved {
            let k = if unstable == 0 {
                Kind::Stable
            } else if unstable == n {
                Kind::Unstable
            } else {
                Kind::Saddle
            };
            (k, h.margin)
        } else {
            reason = Some(if !h.delta.is_finite() {
                "linearisation inconclusive: the Jacobian is not bounded near the equilibrium (a kink or singularity of f)"
                    .to_string()
            } else {
                format!(
                    "linearisation inconclusive: an eigenvalue is not provably off the imaginary axis \
                     (tested radius {:.3e} around the Jacobian)",
                    h.delta
                )
            });
            (Kind::NonHyperbolic, None)
        };
        let (stable_basis, unstable_basis) = if h.proved {
            match invariant_subspaces(&a, n - unstable) {
                Some((s, u)) => (Some(s), Some(u)),
                None => (None, None),
            }
        } else {
            (None, None)
        };
        Ok(Equilibrium {
            x,
            enclosure: e.to_vec(),
            on_boundary,
            jacobian: a,
            eigenvalues: ev,
            kind,
            unstable_dimension: unstable,
            hyperbolicity_margin: margin,
            reason,
            stable_basis,
            unstable_basis,
        })
    }

    fn describe_undecided(&self, boxes: Vec<Vec<Interval>>, scale: &[f64]) -> Undecided {
        if boxes.is_empty() {
            return Undecided::default();
        }
        let n = self.states();
        let hull =
            boxes.iter().skip(1).fold(boxes[0].clone(), |h, b| h.iter().zip(b).map(|(p, q)| p.hull(*q)).collect());
        // Connected components of touching boxes: sweep along the coordinate of largest
        // relative extent, with a bound on the comparisons.
        let axis = (0..n)
            .fold(0, |best, i| if hull[i].width() / scale[i] > hull[best].width() / scale[best] { i } else { best });
        let mut order: Vec<usize> = (0..boxes.len()).collect();
        order.sort_by(|&p, &q| boxes[p][axis].lo.total_cmp(&boxes[q][axis].lo));
        let mut parent: Vec<usize> = (0..boxes.len()).collect();
        fn root(parent: &mut [usize], mut i: usize) -> usize {
            while parent[i] != i {
                parent[i] = parent[parent[i]];
                i = parent[i];
            }
            i
        }
        let mut comparisons = 0usize;
        let mut truncated = false;
        'outer: for (k, &i) in order.iter().enumerate() {
            for &j in &order[k + 1..] {
                if boxes[j][axis].lo > boxes[i][axis].hi {
                    break;
                }
                comparisons += 1;
                if comparisons > 20_000_000 {
                    truncated = true;
                    break 'outer;
                }
                if meets(&boxes[i], &boxes[j]) {
                    let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                    parent[a] = b;
                }
            }
        }
        let mut groups: std::collections::BTreeMap<usize, Vec<usize>> = std::collections::BTreeMap::new();
        if truncated {
            groups.insert(0, (0..boxes.len()).collect());
        } else {
            for i in 0..boxes.len() {
                let r = root(&mut parent, i);
                groups.entry(r).or_default().push(i);
            }
        }
        let u = self.nominal_inputs();
        let mut sets: Vec<EquilibriumSet> = groups
            .values()
            .map(|members| {
                let h = members.iter().skip(1).fold(boxes[members[0]].clone(), |h, &b| {
                    h.iter().zip(&boxes[b]).map(|(p, q)| p.hull(*q)).collect()
                });
                let width = members
                    .iter()
                    .map(|&b| boxes[b].iter().zip(scale).map(|(v, s)| v.width() / s).fold(0.0, f64::max))
                    .fold(0.0, f64::max);
                let extent = h.iter().zip(scale).map(|(v, s)| v.width() / s).fold(0.0, f64::max);
                let count = members.len();
                let spread = extent / width.max(f64::MIN_POSITIVE);
                let shape = if count >= 8 && spread >= 8.0 { SetShape::Manifold } else { SetShape::Cluster };
                let dimension_estimate = (shape == SetShape::Manifold)
                    .then(|| ((count as f64).ln() / spread.ln()).round().clamp(1.0, n as f64) as usize);
                let ax = (0..n)
                    .fold(0, |best, i| if h[i].width() / scale[i] > h[best].width() / scale[best] { i } else { best });
                let stride = count.div_ceil(256);
                let mut pts: Vec<Vec<f64>> =
                    members.iter().step_by(stride).map(|&b| boxes[b].iter().map(|v| mid(*v)).collect()).collect();
                pts.sort_by(|p, q| p[ax].total_cmp(&q[ax]));
                let max_residual = pts
                    .iter()
                    .map(|p| self.eval(p, u, 0.0).iter().map(|v| v.abs()).fold(0.0, f64::max))
                    .fold(0.0, f64::max);
                EquilibriumSet { shape, boxes: count, hull: h, dimension_estimate, points: pts, max_residual }
            })
            .collect();
        sets.sort_by_key(|s| std::cmp::Reverse(s.boxes));
        Undecided { count: boxes.len(), hull: Some(hull), sets }
    }

    fn jacobian_enclosure(&self, e: &[Interval]) -> Vec<Interval> {
        if self.smoothness() == Smoothness::Lipschitz {
            let wide: Vec<Interval> = e
                .iter()
                .map(|v| {
                    let r = 1e-12 * v.lo.abs().max(v.hi.abs()).max(v.width());
                    Interval { lo: v.lo - r, hi: v.hi + r }
                })
                .collect();
            System::jacobian_box_raw(self, &wide)
        } else {
            System::jacobian_box_raw(self, e)
        }
    }
}
