//! Pseudo-arclength continuation of the solution curves of $F(u, \lambda) = 0$,
//! $F: \mathbb R^n \times \mathbb R \to \mathbb R^n$.
//!
//! A regular solution curve is followed as $w(s) = (u(s), \lambda(s)) \in \mathbb R^{n+1}$,
//! parametrised by (pseudo-)arclength, so that it is followed through folds (turning points in
//! $\lambda$), where a continuation in $\lambda$ itself breaks down (Keller, "Numerical solution
//! of bifurcation and nonlinear eigenvalue problems", in *Applications of Bifurcation Theory*,
//! 1977; Allgower & Georg, *Introduction to Numerical Continuation Methods*, 1990, ch. 2 and 9;
//! Seydel, *Practical Bifurcation and Stability Analysis*, 3rd ed. 2010, ch. 4).
//!
//! | entry point | what it does |
//! |---|---|
//! | [`System`] | the problem: residual $F$, optional Jacobian $[F_u \mid F_\lambda]$, optional test functions |
//! | [`FnSystem`] | a [`System`] from closures |
//! | [`continue_curve`] | follows the curve from a starting point, returns a [`Branch`] |
//! | [`Options`] | step sizes, budgets, tolerances, the $\lambda$ range and the domain of $u$ |
//! | [`Branch`] | the accepted [`Point`]s, the located [`Fold`]s, [`TestEvent`]s and [`TargetPoint`]s, the [`StopReason`] |
//! | [`ContinuationError`] | bad options or dimensions, a non-finite residual, a start that does not converge |
//!
//! ## The algorithm (one step)
//! With $w_k$ on the curve and its unit tangent $t_k$ (the null vector of the $n\times(n+1)$
//! Jacobian $J = [F_u \mid F_\lambda]$, oriented by $t_k^\top t_{k-1} > 0$):
//!
//! 1. **Predictor** (tangent, Euler): $v = w_k + h\\,t_k$.
//! 2. **Corrector** (Keller's pseudo-arclength condition): Newton's method on the square system
//!    $$H(w) = \begin{pmatrix} F(w) \\\\ t_k^\top (w - v)\end{pmatrix} = 0,\qquad
//!    H'(w) = \begin{pmatrix} J(w) \\\\ t_k^\top \end{pmatrix},$$
//!    whose Jacobian is nonsingular at every regular point of the curve, folds included. It
//!    stops when the Newton step is below `tolerance` $\cdot (1 + \\|w\\|_\infty)$; it fails when
//!    it needs more than `corrector_iterations` steps, when a step grows (no contraction), or
//!    when the bordered matrix is singular.
//! 3. **New tangent**: $t_{k+1}$ solves $\begin{pmatrix} J(w_{k+1}) \\ t_k^\top\end{pmatrix} t =
//!    e_{n+1}$, normalised; the step is rejected (and $h$ halved) when
//!    $t_{k+1}^\top t_k <$ `min_tangent_cosine` (the curve turned too much: branch jumping).
//! 4. **Step size**: halved after a failure (the continuation stops below `min_step`), multiplied
//!    by 1.5 after a corrector that converged in at most 3 iterations and by 0.7 after one that
//!    needed 6 or more, always within $[h_{\min}, h_{\max}]$ (Allgower & Georg 1990, §6.1).
//!
//! ## Events inside a step
//! Each event is a sign change of a scalar $g$ between $w_k$ and $w_{k+1}$ and is located by
//! Brent's method on the arclength $\sigma \in (0, h)$ of the point $w(\sigma)$ that the corrector
//! finds on the hyperplane $t_k^\top(w - w_k) = \sigma$ — every trial point is a solution of
//! $F = 0$ to the corrector's tolerance, so the located event solves $F = 0$ together with its
//! own condition $g = 0$:
//!
//! * **Folds**: $g = t_\lambda$, the $\lambda$-component of the tangent; $t_\lambda = 0$ with
//!   $F = 0$ is exactly the condition that $F_u$ is singular with $F_\lambda \notin
//!   \operatorname{range} F_u$ (for $t = (\dot u, 0)$, $F_u\dot u = 0$). This is the extended
//!   system $F = 0$, $t_\lambda(w) = 0$ solved by bisection-type iteration on the arclength
//!   with Newton on $F$ at every trial point (Seydel 2010, §5.1, the "test function $\tau =
//!   t_\lambda$"; Allgower & Georg 1990, §9.1).
//! * **Test functions** of the user ([`System::test_functions`]), e.g. a Floquet multiplier
//!   plus one for a period doubling: each sign change is located and reported with the index of
//!   the function.
//! * **Requested parameter values** (`lambda_targets`, e.g. the frequencies of a grid):
//!   $g = \lambda - \lambda_k$, every crossing reported in [`Branch::at_targets`].
//! * **Range ends**: when $\lambda$ leaves `lambda_range` or $u$ leaves `domain`, the point on the
//!   boundary is located the same way and ends the branch.
//!
//! ## Budgets
//! Every loop is bounded: at most `max_steps` steps (accepted or rejected), at most
//! `max_newton_iterations` Newton iterations in total (checked before each step; the location
//! of the events of one step is itself bounded by 200 Brent iterations of at most
//! `corrector_iterations` Newton steps each). Reaching a budget ends the branch with
//! [`StopReason::StepBudget`] or [`StopReason::NewtonBudget`], keeping what was found.
//!
//! ```
//! use lure_continuation::{continue_curve, FnSystem, Options};
//! use nalgebra::DVector;
//! // The unit circle u^2 + lambda^2 = 1 from (1, 0): folds at lambda = +-1.
//! let mut sys = FnSystem::new(1, |u: &DVector<f64>, l: f64| DVector::from_element(1, u[0] * u[0] + l * l - 1.0));
//! let b = continue_curve(&mut sys, &DVector::from_element(1, 1.0), 0.0, &Options::default())?;
//! assert_eq!(b.folds.len(), 2);
//! assert!(b.folds.iter().any(|f| (f.point.lambda - 1.0).abs() < 1e-9));
//! assert!(b.folds.iter().any(|f| (f.point.lambda + 1.0).abs() < 1e-9));
//! # Ok::<(), lure_continuation::ContinuationError>(())
//! ```

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

/// What can go wrong before or during a continuation.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ContinuationError {
    /// An option outside its allowed range.
    #[error("invalid continuation option `{name}` = {value}: {reason}")]
    InvalidOption {
        /// The option's field name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// A vector or matrix of the wrong size.
    #[error("{what} has size {got}, expected {expected}")]
    Dimension {
        /// Which quantity.
        what: &'static str,
        /// The size required.
        expected: usize,
        /// The size given.
        got: usize,
    },
    /// The residual, the Jacobian or a test function returned NaN or an infinity.
    #[error("{what} is not finite at lambda = {lambda}")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
        /// The parameter value where it happened.
        lambda: f64,
    },
    /// Newton's method at fixed $\lambda$ did not converge from the starting point.
    #[error("the starting point did not converge to a solution of F = 0 within {iterations} Newton iterations")]
    StartNotConverged {
        /// The iteration bound.
        iterations: usize,
    },
    /// The Jacobian at the start has rank below $n$: no unique tangent (a bifurcation point
    /// or a degenerate problem).
    #[error("the Jacobian [F_u | F_lambda] at the starting point has rank below n: no unique tangent")]
    SingularStart,
}

/// A problem $F(u, \lambda) = 0$ for [`continue_curve`].
pub trait System {
    /// $n$, the number of unknowns $u$ and of equations.
    fn dim(&self) -> usize;
    /// $F(u, \lambda) \in \mathbb R^n$.
    fn residual(&mut self, u: &DVector<f64>, lambda: f64) -> DVector<f64>;
    /// The $n \times (n+1)$ Jacobian $[F_u \mid F_\lambda]$, or `None` to let the engine use
    /// central differences: column $j$ is $(F(w + h_j e_j) - F(w - h_j e_j))/(2h_j)$ with
    /// $h_j = $ `fd_step` $\cdot\max(1, |w_j|)$; the default `fd_step` $= \varepsilon^{1/3}
    /// \approx 6\cdot10^{-6}$ balances the $O(h^2)$ truncation against the $O(\varepsilon/h)$
    /// rounding (Nocedal & Wright, *Numerical Optimization*, 2nd ed. 2006, §8.1), for a
    /// relative accuracy of about $10^{-10}$ in the Jacobian.
    fn jacobian(&mut self, _u: &DVector<f64>, _lambda: f64) -> Option<DMatrix<f64>> {
        None
    }
    /// The number of test functions (default 0).
    fn test_count(&self) -> usize {
        0
    }
    /// The test functions $g_i(u, \lambda)$, `test_count` values, whose sign changes along the
    /// curve are located and reported (default: none).
    fn test_functions(&mut self, _u: &DVector<f64>, _lambda: f64) -> Vec<f64> {
        Vec::new()
    }
}

type Residual<'a> = Box<dyn FnMut(&DVector<f64>, f64) -> DVector<f64> + 'a>;
type Jacobian<'a> = Box<dyn FnMut(&DVector<f64>, f64) -> DMatrix<f64> + 'a>;
type Tests<'a> = Box<dyn FnMut(&DVector<f64>, f64) -> Vec<f64> + 'a>;

/// A [`System`] made of closures.
pub struct FnSystem<'a> {
    n: usize,
    f: Residual<'a>,
    jac: Option<Jacobian<'a>>,
    tests: Option<(usize, Tests<'a>)>,
}

impl<'a> FnSystem<'a> {
    /// $F$ from a closure; the Jacobian by central differences ([`System::jacobian`]).
    pub fn new(n: usize, f: impl FnMut(&DVector<f64>, f64) -> DVector<f64> + 'a) -> Self {
        FnSystem { n, f: Box::new(f), jac: None, tests: None }
    }
    /// With the exact Jacobian $[F_u \mid F_\lambda]$ ($n \times (n+1)$).
    pub fn with_jacobian(mut self, j: impl FnMut(&DVector<f64>, f64) -> DMatrix<f64> + 'a) -> Self {
        self.jac = Some(Box::new(j));
        self
    }
    /// With `count` test functions.
    pub fn with_tests(mut self, count: usize, g: impl FnMut(&DVector<f64>, f64) -> Vec<f64> + 'a) -> Self {
        self.tests = Some((count, Box::new(g)));
        self
    }
}

impl System for FnSystem<'_> {
    fn dim(&self) -> usize {
        self.n
    }
    fn residual(&mut self, u: &DVector<f64>, lambda: f64) -> DVector<f64> {
        (self.f)(u, lambda)
    }
    fn jacobian(&mut self, u: &DVector<f64>, lambda: f64) -> Option<DMatrix<f64>> {
        self.jac.as_mut().map(|j| j(u, lambda))
    }
    fn test_count(&self) -> usize {
        self.tests.as_ref().map_or(0, |t| t.0)
    }
    fn test_functions(&mut self, u: &DVector<f64>, lambda: f64) -> Vec<f64> {
        self.tests.as_mut().map_or_else(Vec::new, |t| (t.1)(u, lambda))
    }
}

/// The initial direction of travel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Start towards increasing $\lambda$ (when the tangent has $t_\lambda = 0$: increasing
    /// first component of $u$).
    Increasing,
    /// Start towards decreasing $\lambda$.
    Decreasing,
}

/// Options of [`continue_curve`]. All lengths are in the Euclidean norm of $(u, \lambda)$.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// First step $h_0$ (default 0.05).
    pub initial_step: f64,
    /// Smallest step $h_{\min}$: a failure below it ends the branch (default $10^{-10}$).
    pub min_step: f64,
    /// Largest step $h_{\max}$ (default 0.5).
    pub max_step: f64,
    /// Steps at most, accepted or rejected (default 2000).
    pub max_steps: usize,
    /// Newton iterations at most, over the whole continuation (default 100 000).
    pub max_newton_iterations: usize,
    /// Newton iterations at most per corrector (default 12).
    pub corrector_iterations: usize,
    /// Relative size of the last Newton step for convergence (default $10^{-12}$).
    pub tolerance: f64,
    /// The continuation ends where $\lambda$ leaves $[\lambda_{lo}, \lambda_{hi}]$ (default
    /// unbounded).
    pub lambda_range: (f64, f64),
    /// Optional box $u_i \in [lo_i, hi_i]$; leaving it ends the branch.
    pub domain: Option<Vec<(f64, f64)>>,
    /// The initial direction (default increasing $\lambda$).
    pub direction: Direction,
    /// Smallest cosine between successive tangents (default 0.9, about 26°).
    pub min_tangent_cosine: f64,
    /// Relative finite-difference step (default $\varepsilon^{1/3}$).
    pub fd_step: f64,
    /// Stop when the curve returns to its starting point (a closed curve; default true).
    pub detect_closed: bool,
    /// Parameter values $\lambda_k$ at which the curve's points are wanted (e.g. the grid
    /// frequencies of a sweep): every crossing of each is located like an event and reported
    /// in [`Branch::at_targets`] (default none; at most 100 000).
    pub lambda_targets: Vec<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            initial_step: 0.05,
            min_step: 1e-10,
            max_step: 0.5,
            max_steps: 2000,
            max_newton_iterations: 100_000,
            corrector_iterations: 12,
            tolerance: 1e-12,
            lambda_range: (f64::NEG_INFINITY, f64::INFINITY),
            domain: None,
            direction: Direction::Increasing,
            min_tangent_cosine: 0.9,
            fd_step: f64::EPSILON.cbrt(),
            detect_closed: true,
            lambda_targets: Vec::new(),
        }
    }
}

/// A point of the curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// $u$.
    pub u: DVector<f64>,
    /// $\lambda$.
    pub lambda: f64,
    /// The unit tangent $(\dot u, \dot\lambda)$ in the direction of travel ($n+1$ components).
    pub tangent: DVector<f64>,
    /// The arclength travelled from the start (sum of the chord lengths).
    pub arclength: f64,
}

impl Point {
    /// $\dot\lambda$, the last component of the tangent.
    pub fn lambda_tangent(&self) -> f64 {
        self.tangent[self.tangent.len() - 1]
    }
}

/// A fold (turning point in $\lambda$): $F = 0$ and $t_\lambda = 0$.
#[derive(Debug, Clone, PartialEq)]
pub struct Fold {
    /// The fold point (its tangent has $t_\lambda \approx 0$).
    pub point: Point,
    /// Whether the location converged (Brent on the arclength); when `false`, `point` is the
    /// end of the step with the smaller $|t_\lambda|$.
    pub located: bool,
}

/// A sign change of a user test function.
#[derive(Debug, Clone, PartialEq)]
pub struct TestEvent {
    /// Which test function (index into [`System::test_functions`]).
    pub index: usize,
    /// The point where it vanishes.
    pub point: Point,
    /// Whether the location converged (as for [`Fold::located`]).
    pub located: bool,
}

/// The curve's point at a requested parameter value ([`Options::lambda_targets`]).
#[derive(Debug, Clone, PartialEq)]
pub struct TargetPoint {
    /// Index into `lambda_targets`.
    pub index: usize,
    /// The point, with $\lambda = \lambda_k$ to rounding.
    pub point: Point,
    /// Whether the location converged (as for [`Fold::located`]).
    pub located: bool,
}

/// Why the continuation ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// $\lambda$ reached an end of `lambda_range` (the last point lies on it).
    LambdaBound,
    /// $u$ reached the boundary of `domain` (the last point lies on it).
    LeftDomain,
    /// The curve came back to its starting point.
    Closed,
    /// `max_steps` steps were taken.
    StepBudget,
    /// `max_newton_iterations` Newton iterations were spent.
    NewtonBudget,
    /// The corrector failed with the step at `min_step`.
    MinimumStep,
}

impl StopReason {
    /// Whether the branch ended on a budget or a failure rather than on a boundary or by
    /// closing.
    pub fn is_exhausted(self) -> bool {
        matches!(self, StopReason::StepBudget | StopReason::NewtonBudget | StopReason::MinimumStep)
    }
}

/// A continued branch.
#[derive(Debug, Clone, PartialEq)]
pub struct Branch {
    /// The accepted points, in order of travel (the corrected start first).
    pub points: Vec<Point>,
    /// The folds met, in order of travel.
    pub folds: Vec<Fold>,
    /// The sign changes of the test functions, in order of travel.
    pub events: Vec<TestEvent>,
    /// The points at the requested parameter values, in order of travel (a value the curve
    /// crosses several times, e.g. on both sides of a fold, appears once per crossing; the
    /// starting point counts when it lies on one).
    pub at_targets: Vec<TargetPoint>,
    /// Why it ended.
    pub stop: StopReason,
    /// Steps taken (accepted and rejected).
    pub steps: usize,
    /// Newton iterations spent.
    pub newton_iterations: usize,
}

struct Engine<'s> {
    sys: &'s mut dyn System,
    n: usize,
    opts: Options,
    newton: usize,
}

fn finite(v: &DVector<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn split(w: &DVector<f64>, n: usize) -> (DVector<f64>, f64) {
    (w.rows(0, n).into_owned(), w[n])
}

fn join(u: &DVector<f64>, l: f64) -> DVector<f64> {
    let n = u.len();
    DVector::from_fn(n + 1, |i, _| if i < n { u[i] } else { l })
}

impl Engine<'_> {
    fn residual(&mut self, w: &DVector<f64>) -> Result<DVector<f64>, ContinuationError> {
        let (u, l) = split(w, self.n);
        let f = self.sys.residual(&u, l);
        if f.len() != self.n {
            return Err(ContinuationError::Dimension {
                what: "the residual F(u, lambda)",
                expected: self.n,
                got: f.len(),
            });
        }
        if !finite(&f) {
            return Err(ContinuationError::NonFinite { what: "the residual F(u, lambda)", lambda: l });
        }
        Ok(f)
    }

    fn jacobian(&mut self, w: &DVector<f64>) -> Result<DMatrix<f64>, ContinuationError> {
        let n = self.n;
        let (u, l) = split(w, n);
        if let Some(j) = self.sys.jacobian(&u, l) {
            if j.nrows() != n || j.ncols() != n + 1 {
                return Err(ContinuationError::Dimension {
                    what: "the Jacobian [F_u | F_lambda] (rows x columns, as rows * (n+1))",
                    expected: n * (n + 1),
                    got: j.nrows() * j.ncols(),
                });
            }
            if !j.iter().all(|x| x.is_finite()) {
                return Err(ContinuationError::NonFinite { what: "the Jacobian [F_u | F_lambda]", lambda: l });
            }
            return Ok(j);
        }
        let mut j = DMatrix::zeros(n, n + 1);
        for c in 0..=n {
            let h0 = self.opts.fd_step * w[c].abs().max(1.0);
            let mut wp = w.clone();
            let mut wm = w.clone();
            wp[c] += h0;
            wm[c] -= h0;
            let h = wp[c] - wm[c];
            let d = (self.residual(&wp)? - self.residual(&wm)?) / h;
            j.set_column(c, &d);
        }
        Ok(j)
    }

    fn tests(&mut self, w: &DVector<f64>) -> Result<Vec<f64>, ContinuationError> {
        let m = self.sys.test_count();
        if m == 0 {
            return Ok(Vec::new());
        }
        let (u, l) = split(w, self.n);
        let g = self.sys.test_functions(&u, l);
        if g.len() != m {
            return Err(ContinuationError::Dimension { what: "the test functions", expected: m, got: g.len() });
        }
        if !g.iter().all(|x| x.is_finite()) {
            return Err(ContinuationError::NonFinite { what: "a test function", lambda: l });
        }
        Ok(g)
    }

    /// The bordered matrix $[J; t^\top]$.
    fn bordered(&self, j: &DMatrix<f64>, t: &DVector<f64>) -> DMatrix<f64> {
        let n = self.n;
        DMatrix::from_fn(n + 1, n + 1, |r, c| if r < n { j[(r, c)] } else { t[c] })
    }

    /// The unit tangent at a point with Jacobian `j`, oriented along `prev`.
    fn tangent(&self, j: &DMatrix<f64>, prev: &DVector<f64>) -> Option<DVector<f64>> {
        let n = self.n;
        let mut rhs = DVector::zeros(n + 1);
        rhs[n] = 1.0;
        let t = self.bordered(j, prev).lu().solve(&rhs)?;
        let norm = t.norm();
        (norm.is_finite() && norm > 0.0).then(|| t / norm)
    }

    /// Newton on $[F(w); t^\top(w - v)] = 0$ from $v$. `Ok(None)`: no convergence.
    fn correct(
        &mut self,
        v: &DVector<f64>,
        t: &DVector<f64>,
    ) -> Result<Option<(DVector<f64>, usize)>, ContinuationError> {
        let n = self.n;
        let mut w = v.clone();
        let mut last = f64::INFINITY;
        for it in 1..=self.opts.corrector_iterations {
            self.newton += 1;
            let f = self.residual(&w)?;
            let j = self.jacobian(&w)?;
            let mut rhs = DVector::zeros(n + 1);
            rhs.rows_mut(0, n).copy_from(&(-f));
            rhs[n] = -t.dot(&(&w - v));
            let Some(d) = self.bordered(&j, t).lu().solve(&rhs) else { return Ok(None) };
            if !finite(&d) {
                return Ok(None);
            }
            let size = d.amax();
            w += &d;
            if size <= self.opts.tolerance * (1.0 + w.amax()) {
                // The residual at the accepted point must be finite too.
                self.residual(&w)?;
                return Ok(Some((w, it)));
            }
            if it > 1 && size > 2.0 * last {
                return Ok(None);
            }
            last = size;
        }
        Ok(None)
    }

    /// The curve point at arclength `s` from `w` along `t`, with its tangent.
    #[allow(clippy::type_complexity)]
    fn point_at(
        &mut self,
        w: &DVector<f64>,
        t: &DVector<f64>,
        s: f64,
    ) -> Result<Option<(DVector<f64>, DVector<f64>)>, ContinuationError> {
        let v = w + t * s;
        let Some((p, _)) = self.correct(&v, t)? else { return Ok(None) };
        let j = self.jacobian(&p)?;
        Ok(self.tangent(&j, t).map(|tp| (p, tp)))
    }

    /// Locates a zero of `g(point, tangent)` for $\sigma \in (0, h)$, given its values at the
    /// ends. Returns the point, its tangent and the arclength, or `None`.
    #[allow(clippy::type_complexity)]
    fn locate(
        &mut self,
        w: &DVector<f64>,
        t: &DVector<f64>,
        h: f64,
        g0: f64,
        g1: f64,
        g: &mut dyn FnMut(&mut Self, &DVector<f64>, &DVector<f64>) -> Result<f64, ContinuationError>,
    ) -> Result<Option<(DVector<f64>, DVector<f64>, f64)>, ContinuationError> {
        let mut best: Option<(DVector<f64>, DVector<f64>, f64)> = None;
        let mut err = None;
        let root = {
            let mut f = |s: f64| -> f64 {
                if err.is_some() {
                    return f64::NAN;
                }
                match self.point_at(w, t, s) {
                    Ok(Some((p, tp))) => match g(self, &p, &tp) {
                        Ok(v) => {
                            best = Some((p, tp, s));
                            v
                        }
                        Err(e) => {
                            err = Some(e);
                            f64::NAN
                        }
                    },
                    Ok(None) => f64::NAN,
                    Err(e) => {
                        err = Some(e);
                        f64::NAN
                    }
                }
            };
            brent(&mut f, (0.0, g0), (h, g1))
        };
        if let Some(e) = err {
            return Err(e);
        }
        let Some(s) = root else { return Ok(None) };
        // The last evaluation is not necessarily at the root: evaluate there.
        if best.as_ref().is_some_and(|b| b.2 == s) {
            return Ok(best);
        }
        Ok(self.point_at(w, t, s)?.map(|(p, tp)| (p, tp, s)))
    }

    fn outside(&self, w: &DVector<f64>) -> f64 {
        // Positive outside: the largest violation of the lambda range and of the domain.
        let n = self.n;
        let (lo, hi) = self.opts.lambda_range;
        let mut v = (lo - w[n]).max(w[n] - hi);
        if let Some(d) = &self.opts.domain {
            for (i, &(a, b)) in d.iter().enumerate() {
                v = v.max((a - w[i]).max(w[i] - b));
            }
        }
        v
    }

    fn outside_lambda(&self, w: &DVector<f64>) -> bool {
        let (lo, hi) = self.opts.lambda_range;
        w[self.n] < lo || w[self.n] > hi
    }
}

fn check_options(o: &Options, n: usize) -> Result<(), ContinuationError> {
    let bad = |name, value, reason| Err(ContinuationError::InvalidOption { name, value, reason });
    let pos = |x: f64| x.is_finite() && x > 0.0;
    if !pos(o.initial_step) {
        return bad("initial_step", o.initial_step, "must be finite and > 0");
    }
    if !pos(o.min_step) {
        return bad("min_step", o.min_step, "must be finite and > 0");
    }
    if !(pos(o.max_step) && o.max_step >= o.min_step) {
        return bad("max_step", o.max_step, "must be finite and >= min_step");
    }
    if !(o.initial_step >= o.min_step && o.initial_step <= o.max_step) {
        return bad("initial_step", o.initial_step, "must lie in [min_step, max_step]");
    }
    if o.max_steps == 0 || o.max_steps > 10_000_000 {
        return bad("max_steps", o.max_steps as f64, "must be in 1..=10^7");
    }
    if o.max_newton_iterations == 0 || o.max_newton_iterations > 100_000_000 {
        return bad("max_newton_iterations", o.max_newton_iterations as f64, "must be in 1..=10^8");
    }
    if o.corrector_iterations == 0 || o.corrector_iterations > 100 {
        return bad("corrector_iterations", o.corrector_iterations as f64, "must be in 1..=100");
    }
    if !(o.tolerance >= 1e-15 && o.tolerance < 1e-2) {
        return bad("tolerance", o.tolerance, "must be in [1e-15, 1e-2)");
    }
    if !(o.lambda_range.0 < o.lambda_range.1) {
        return bad("lambda_range", o.lambda_range.0, "the lower end must be below the upper end");
    }
    if !(o.min_tangent_cosine > 0.0 && o.min_tangent_cosine < 1.0) {
        return bad("min_tangent_cosine", o.min_tangent_cosine, "must be in (0, 1)");
    }
    if !(o.fd_step > 0.0 && o.fd_step < 0.1) {
        return bad("fd_step", o.fd_step, "must be in (0, 0.1)");
    }
    if o.lambda_targets.len() > 100_000 {
        return bad("lambda_targets", o.lambda_targets.len() as f64, "at most 100000 values");
    }
    if let Some(x) = o.lambda_targets.iter().find(|x| !x.is_finite()) {
        return bad("lambda_targets", *x, "every value must be finite");
    }
    if let Some(d) = &o.domain {
        if d.len() != n {
            return Err(ContinuationError::Dimension { what: "the domain", expected: n, got: d.len() });
        }
        for &(a, b) in d {
            if !(a < b) {
                return bad("domain", a, "each interval must have lower end < upper end");
            }
        }
    }
    Ok(())
}

/// Follows the solution curve of $F(u, \lambda) = 0$ through $(u_0, \lambda_0)$ (first corrected
/// by Newton's method at fixed $\lambda_0$), in the direction `opts.direction`, until a range
/// end, the starting point again, a budget or a failure (see the crate documentation).
///
/// # Errors
/// [`ContinuationError::InvalidOption`] / [`ContinuationError::Dimension`] for bad options or
/// sizes (a starting point outside the range or the domain is an `InvalidOption` named
/// `lambda0` / `u0`); [`ContinuationError::NonFinite`] as soon as the residual, the Jacobian or
/// a test function is not finite; [`ContinuationError::StartNotConverged`],
/// [`ContinuationError::SingularStart`].
pub fn continue_curve(
    sys: &mut dyn System,
    u0: &DVector<f64>,
    lambda0: f64,
    opts: &Options,
) -> Result<Branch, ContinuationError> {
    let n = sys.dim();
    if n == 0 {
        return Err(ContinuationError::Dimension { what: "the system (dim)", expected: 1, got: 0 });
    }
    if u0.len() != n {
        return Err(ContinuationError::Dimension { what: "the starting point u0", expected: n, got: u0.len() });
    }
    check_options(opts, n)?;
    if !lambda0.is_finite() {
        return Err(ContinuationError::InvalidOption { name: "lambda0", value: lambda0, reason: "must be finite" });
    }
    if let Some(x) = u0.iter().find(|x| !x.is_finite()) {
        return Err(ContinuationError::InvalidOption { name: "u0", value: *x, reason: "must be finite" });
    }
    let mut e = Engine { sys, n, opts: opts.clone(), newton: 0 };
    // Correct the start at fixed lambda: the border row e_{n+1} keeps lambda = lambda0.
    let w_start = join(u0, lambda0);
    let mut e_l = DVector::zeros(n + 1);
    e_l[n] = 1.0;
    let (w0, _) = e
        .correct(&w_start, &e_l)?
        .ok_or(ContinuationError::StartNotConverged { iterations: opts.corrector_iterations })?;
    if e.outside(&w0) > 0.0 {
        let name = if e.outside_lambda(&w0) { "lambda0" } else { "u0" };
        return Err(ContinuationError::InvalidOption {
            name,
            value: if name == "lambda0" { w0[n] } else { f64::NAN },
            reason: "the starting point lies outside lambda_range / domain",
        });
    }
    let j0 = e.jacobian(&w0)?;
    // The initial tangent: the bordering row e_k that makes [J; e_k^T] best conditioned (its
    // determinant is proportional to t_k, so this is the largest tangent component).
    let mut t0: Option<DVector<f64>> = None;
    let mut best_det = 0.0;
    for k in (0..=n).rev() {
        let mut ek = DVector::zeros(n + 1);
        ek[k] = 1.0;
        let det = e.bordered(&j0, &ek).determinant().abs();
        if det.is_finite() && det > best_det {
            if let Some(t) = e.tangent(&j0, &ek) {
                best_det = det;
                t0 = Some(t);
            }
        }
    }
    let mut t0 = t0.ok_or(ContinuationError::SingularStart)?;
    // The null vector must really be one (rank n).
    if (&j0 * &t0).amax() > 1e-8 * (1.0 + j0.amax()) {
        return Err(ContinuationError::SingularStart);
    }
    let lead = if t0[n].abs() > 1e-14 { t0[n] } else { t0.iter().copied().find(|x| *x != 0.0).unwrap_or(1.0) };
    let want = if opts.direction == Direction::Increasing { 1.0 } else { -1.0 };
    if lead * want < 0.0 {
        t0 = -t0;
    }
    let tests0 = e.tests(&w0)?;
    let (u, l) = split(&w0, n);
    let mut points = vec![Point { u, lambda: l, tangent: t0.clone(), arclength: 0.0 }];
    let mut folds = Vec::new();
    let mut events = Vec::new();
    let mut at_targets: Vec<TargetPoint> = opts
        .lambda_targets
        .iter()
        .enumerate()
        .filter(|(_, lk)| **lk == l)
        .map(|(k, _)| TargetPoint { index: k, point: points[0].clone(), located: true })
        .collect();
    let (mut w, mut t, mut g) = (w0.clone(), t0.clone(), tests0);
    let mut arclength = 0.0;
    let mut h = opts.initial_step;
    let mut steps = 0;
    let mk = |w: &DVector<f64>, t: &DVector<f64>, s: f64| {
        let (u, l) = split(w, n);
        Point { u, lambda: l, tangent: t.clone(), arclength: s }
    };
    let stop = loop {
        if steps >= opts.max_steps {
            break StopReason::StepBudget;
        }
        if e.newton >= opts.max_newton_iterations {
            break StopReason::NewtonBudget;
        }
        steps += 1;
        let v = &w + &t * h;
        let accepted = match e.correct(&v, &t)? {
            Some((w1, it)) => {
                let j1 = e.jacobian(&w1)?;
                match e.tangent(&j1, &t) {
                    Some(t1) if t1.dot(&t) >= opts.min_tangent_cosine => Some((w1, t1, it)),
                    _ => None,
                }
            }
            None => None,
        };
        let Some((mut w1, mut t1, it)) = accepted else {
            if h <= opts.min_step {
                break StopReason::MinimumStep;
            }
            h = (h * 0.5).max(opts.min_step);
            continue;
        };
        let mut step = h;
        let mut end = None;
        // A range end inside the step: locate the boundary point, which ends the branch.
        if e.outside(&w1) > 0.0 {
            let (o0, o1) = (e.outside(&w), e.outside(&w1));
            let reason = if e.outside_lambda(&w1) { StopReason::LambdaBound } else { StopReason::LeftDomain };
            let found = e.locate(&w, &t, h, o0, o1, &mut |en, p, _| Ok(en.outside(p)))?;
            match found {
                Some((p, tp, s)) => {
                    w1 = p;
                    t1 = tp;
                    step = s;
                }
                None => {
                    // Not located: end at the last point inside.
                    break reason;
                }
            }
            end = Some(reason);
        }
        // A fold: sign change of t_lambda.
        if t[n] * t1[n] < 0.0 {
            let found = e.locate(&w, &t, step, t[n], t1[n], &mut |_, _, tp| Ok(tp[n]))?;
            let s_base = arclength;
            folds.push(match found {
                Some((p, tp, s)) => Fold { point: mk(&p, &tp, s_base + s), located: true },
                None => {
                    let (pw, pt) = if t[n].abs() <= t1[n].abs() { (&w, &t) } else { (&w1, &t1) };
                    Fold { point: mk(pw, pt, s_base), located: false }
                }
            });
        }
        // The user's test functions.
        let g1 = e.tests(&w1)?;
        for i in 0..g1.len() {
            if g[i] * g1[i] < 0.0 || (g1[i] == 0.0 && g[i] != 0.0) {
                let found = e.locate(&w, &t, step, g[i], g1[i], &mut |en, p, _| Ok(en.tests(p)?[i]))?;
                let s_base = arclength;
                events.push(match found {
                    Some((p, tp, s)) => TestEvent { index: i, point: mk(&p, &tp, s_base + s), located: true },
                    None => TestEvent { index: i, point: mk(&w1, &t1, s_base + step), located: false },
                });
            }
        }
        // The requested parameter values crossed in the step (the start of the step excluded:
        // it was reported with the previous step).
        for (k, &lk) in opts.lambda_targets.iter().enumerate() {
            let (d0, d1) = (w[n] - lk, w1[n] - lk);
            if d0 != 0.0 && (d1 == 0.0 || (d0 > 0.0) != (d1 > 0.0)) {
                let found = e.locate(&w, &t, step, d0, d1, &mut |_, p, _| Ok(p[n] - lk))?;
                let s_base = arclength;
                at_targets.push(match found {
                    Some((p, tp, s)) => TargetPoint { index: k, point: mk(&p, &tp, s_base + s), located: true },
                    None => TargetPoint { index: k, point: mk(&w1, &t1, s_base + step), located: false },
                });
            }
        }
        let chord = (&w1 - &w).norm();
        arclength += chord;
        // Back at the start: the step crossed the start's normal hyperplane, close to it, in
        // the direction of the first tangent.
        let closed = opts.detect_closed
            && points.len() > 2
            && arclength > 4.0 * h
            && t0.dot(&(&w - &w0)) < 0.0
            && t0.dot(&(&w1 - &w0)) >= 0.0
            && (&w1 - &w0).norm() <= 2.0 * chord.max(h)
            && t1.dot(&t0) > 0.0;
        points.push(mk(&w1, &t1, arclength));
        if let Some(r) = end {
            break r;
        }
        if closed {
            break StopReason::Closed;
        }
        (w, t, g) = (w1, t1, g1);
        if it <= 3 {
            h *= 1.5;
        } else if it >= 6 {
            h *= 0.7;
        }
        h = h.clamp(opts.min_step, opts.max_step);
    };
    Ok(Branch { points, folds, events, at_targets, stop, steps, newton_iterations: e.newton })
}

/// Brent's root finder (Brent, *Algorithms for Minimization without Derivatives*, 1973, ch. 4;
/// lure-numerics' implementation) on a sign-changing bracket, to a bracket width of
/// $4\varepsilon|x|$ (plus $10^{-300}$), at most 200 iterations. `None` when the ends do not
/// bracket or `f` returns NaN.
fn brent(f: &mut dyn FnMut(f64) -> f64, (a, fa): (f64, f64), (b, fb): (f64, f64)) -> Option<f64> {
    let tol = lure_numerics::roots::Tolerance::new(2.0 * f64::EPSILON, 1e-300, 200);
    lure_numerics::roots::brent(f, a, b, fa, fb, tol).ok().map(|r| r.x)
}
