//! Gain scheduling of a one-input, one-output nonlinear plant $\dot x = f(x, u)$, $y = h(x)$
//! on its output's set point.
//!
//! The classical procedure (Rugh & Shamma, *Research on gain scheduling*, Automatica 36, 2000;
//! Khalil, *Nonlinear Systems*, 3rd ed., §12.5):
//!
//! 1. **Family of equilibria.** For $N$ set points $\sigma_i$ evenly spaced over
//!    $[\sigma_{\min}, \sigma_{\max}]$ solve $f(x^*, u^*) = 0$, $h(x^*) = \sigma_i$ for
//!    $(x^*, u^*)$ by Newton's method with a backtracking line search, the states kept in the
//!    system's window ([`MAX_NEWTON_ITERATIONS`] iterations at most; each point starts from the
//!    previous one).
//! 2. **Local models.** $A, B, C$ at each, by [`System::linearise`].
//! 3. **Local designs**, each with integral action so that $y \to r$ at every level:
//!    * [`Method::PiBandwidth`]: a PI controller $u = k_p e + k_i\int e$ ($e = r - y$) on the
//!      first-order local model $G(s) = \beta/(s - \alpha)$ ($\beta = CB$) whose zero cancels
//!      the local pole, $k_p = \omega_c/\beta$, $k_i = -\alpha\omega_c/\beta$: the local loop is
//!      $\omega_c/(s + \omega_c)$, closed-loop poles $-\omega_c$ and $\alpha$ (needs $\alpha < 0$).
//!    * [`Method::PiPoles`]: the PI gains matching the closed-loop characteristic polynomial
//!      $s^2 + (\beta k_p - \alpha)s + \beta k_i$ to $s^2 + 2\zeta\omega_n s + \omega_n^2$:
//!      $k_p = (2\zeta\omega_n + \alpha)/\beta$, $k_i = \omega_n^2/\beta$.
//!    * [`Method::StateFeedback`]: $u = u^* - K(x - x^*) - k_z z$, $\dot z = r - y$, with
//!      $[K, k_z]$ placing the $n + 1$ poles of the plant augmented by the integrator
//!      $(\begin{smallmatrix}A & 0\\ -C & 0\end{smallmatrix}), (\begin{smallmatrix}B\\ 0\end{smallmatrix})$
//!      by Ackermann's formula $[K, k_z] = e_{n+1}^T\mathcal C^{-1}\varphi(A_a)$ (Ackermann,
//!      *Der Entwurf linearer Regelungssysteme im Zustandsraum*, Regelungstechnik 20, 1972).
//! 4. **Interpolation.** The gains are interpolated linearly in the scheduling variable, which
//!    is the **measured output** $y$, clamped to the range:
//!    $\sigma = \operatorname{clamp}(y, \sigma_{\min}, \sigma_{\max})$. The integral term
//!    integrates $k_i(\sigma)e$, so a changing gain does not make $u$ jump. For state feedback
//!    the equilibrium $(x^*, u^*)$ it is built around is interpolated in the **set point** $r$:
//!    scheduled on $y$ it would add the hidden coupling terms $\partial u^*/\partial\sigma$,
//!    $K\partial x^*/\partial\sigma$ to the linearised controller, so that the frozen design
//!    would not be the loop's linearisation (Lawrence & Rugh, *Gain scheduling dynamic linear
//!    controllers for a nonlinear plant*, Automatica 31, 1995); on a pendulum-like plant
//!    scheduled on its angle, this turns the designed stable loop into a limit cycle.
//! 5. **Check by simulation** of the set-point step $r: \sigma_a \to \sigma_b$ (Dormand–Prince,
//!    [`lure_ode::integrate`]) for the scheduled loop and for every fixed-gain design (the
//!    gains of one operating point used everywhere); the best fixed design is the one with the
//!    least integral of the absolute error (IAE).
//! 6. **Slow-variation check.** With $A_{cl}(\sigma)$ the frozen closed loop in $(\delta x, \xi)$
//!    and $P(\sigma)$ the solution of $PA_{cl} + A_{cl}^TP = -I$, the function $V = \delta^TP(\sigma(t))\delta$
//!    gives $\dot V = \delta^T(\dot P - I)\delta$, so $\sup_t\\|\dot P\\|_2 < 1$ with
//!    $\dot P = \frac{dP}{d\sigma}\dot\sigma$ proves the frozen-time linear family
//!    $\dot\delta = A_{cl}(\sigma(t))\delta$ exponentially stable along the simulated
//!    $\sigma(t)$ (Khalil, §9.6, slowly varying systems). $dP/d\sigma$ is estimated by
//!    differences on a grid four times finer than the operating points, $\dot\sigma = h_x f$ on
//!    the samples of the run.
//!
//! **No global guarantee**: the design is checked only by linearisation at frozen operating
//! points and by the simulation; the slow-variation test concerns the linearised family, not
//! the nonlinear loop far from its equilibria.
//!
//! **Actuator limits** $u_{\min} \le u \le u_{\max}$, when given, saturate the plant input; the
//! integrator is then clamped (it stops while the actuator is saturated and the error would
//! drive it further), in every run alike.

use crate::error::{finite, positive, DesignError};
use lure_ode::{integrate, Options, Step};
use lure_system::System;
use nalgebra::DMatrix;
use num_complex::Complex64;

/// The most operating points a schedule may have: each costs a Newton solve, a linearisation
/// and a fixed-gain simulation of the transition.
pub const MAX_OPERATING_POINTS: usize = 100;

/// The most states a scheduled plant may have (the Lyapunov equation of the slow-variation
/// check is solved as an $(n+1)^2$ linear system).
pub const MAX_SCHEDULE_STATES: usize = 10;

/// Newton iterations per operating point.
pub const MAX_NEWTON_ITERATIONS: usize = 100;

/// Samples of each simulated run.
pub const SAMPLES: usize = 801;

/// The settling band: $|e| \le 2\\,\%$ of the step $|\sigma_b - \sigma_a|$.
pub const SETTLING_BAND: f64 = 0.02;

/// The local design method.
#[derive(Debug, Clone, PartialEq)]
pub enum Method {
    /// PI cancelling the local pole: closed loop $\omega_c/(s + \omega_c)$.
    PiBandwidth {
        /// $\omega_c$, rad/s.
        bandwidth: f64,
    },
    /// PI placing the local closed-loop poles at $s^2 + 2\zeta\omega_n s + \omega_n^2 = 0$.
    PiPoles {
        /// $\omega_n$, rad/s.
        wn: f64,
        /// $\zeta$.
        zeta: f64,
    },
    /// State feedback with integral action placing the $n + 1$ poles (closed under
    /// conjugation).
    StateFeedback {
        /// The desired closed-loop poles.
        poles: Vec<Complex64>,
    },
}

impl Method {
    /// `pi` or `state_feedback`.
    pub fn name(&self) -> &'static str {
        match self {
            Method::PiBandwidth { .. } | Method::PiPoles { .. } => "pi",
            Method::StateFeedback { .. } => "state_feedback",
        }
    }
}

/// A gain-scheduling problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    /// $[\sigma_{\min}, \sigma_{\max}]$: the range of the output's set point.
    pub range: (f64, f64),
    /// The number $N \ge 2$ of operating points.
    pub points: usize,
    /// The local design.
    pub method: Method,
    /// The set point before the step, $\sigma_a$ (in the range).
    pub from: f64,
    /// The set point after it, $\sigma_b$ (in the range, $\ne \sigma_a$).
    pub to: f64,
    /// The end of the runs, s.
    pub t_end: f64,
    /// The actuator's lower limit, if any.
    pub u_min: Option<f64>,
    /// The actuator's upper limit, if any.
    pub u_max: Option<f64>,
}

/// The controller's gains at one operating point: $u = u_{ff} + k_p e - K(x - x^*) + \xi$,
/// $\dot\xi = k_i e$.
#[derive(Debug, Clone, PartialEq)]
pub struct Gains {
    /// $k_p$ (0 for state feedback).
    pub kp: f64,
    /// $k_i$ ($-k_z$ for state feedback).
    pub ki: f64,
    /// $K$ (empty for PI).
    pub k: Vec<f64>,
    /// Whether $u_{ff} = u^*$ (state feedback) or 0 (PI).
    pub feedforward: bool,
}

/// One operating point of the family.
#[derive(Debug, Clone, PartialEq)]
pub struct OperatingPoint {
    /// The scheduling variable $\sigma$ (the output's set point).
    pub sigma: f64,
    /// $x^*$.
    pub x: Vec<f64>,
    /// $u^*$.
    pub u: f64,
    /// Eigenvalues of $A$ (the local open-loop poles).
    pub open_loop_poles: Vec<Complex64>,
    /// The local design.
    pub gains: Gains,
    /// The frozen closed-loop poles with the local design (the designed ones).
    pub closed_loop_poles: Vec<Complex64>,
}

/// The frozen closed-loop poles at one value of $\sigma$ of the check grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Frozen {
    /// $\sigma$.
    pub sigma: f64,
    /// With the interpolated (scheduled) gains.
    pub scheduled: Vec<Complex64>,
    /// With the best fixed gains.
    pub fixed: Vec<Complex64>,
}

/// One simulated run of the transition.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Sample times.
    pub t: Vec<f64>,
    /// $y$ at the samples.
    pub y: Vec<f64>,
    /// The plant input (after the actuator) at the samples.
    pub u: Vec<f64>,
    /// $\int_0^T |e|\\,dt$.
    pub iae: f64,
    /// $\int_0^T e^2\\,dt$.
    pub ise: f64,
    /// The time after which $|e| \le$ [`SETTLING_BAND`] $\cdot|\sigma_b - \sigma_a|$ on every
    /// sample; `None` when the last sample is outside the band.
    pub settling_time: Option<f64>,
    /// Samples at which the actuator was saturated.
    pub saturated_samples: usize,
}

/// The slow-variation check (module documentation, step 6).
#[derive(Debug, Clone, PartialEq)]
pub struct SlowVariation {
    /// $\max_t|\dot\sigma|$ over the samples with $y$ inside the range.
    pub max_rate: f64,
    /// The time of that maximum.
    pub max_rate_time: f64,
    /// $\sigma$ there.
    pub max_rate_sigma: f64,
    /// The local closed-loop bandwidth there: the smallest $|\lambda|$ of the frozen scheduled
    /// loop.
    pub bandwidth_at_max_rate: f64,
    /// The smallest frozen bandwidth over the check grid.
    pub min_bandwidth: f64,
    /// $\max_t\\|\dot P\\|_2$ (`None` when a frozen loop is not Hurwitz).
    pub max_p_dot: Option<f64>,
    /// The time of that maximum.
    pub max_p_dot_time: f64,
    /// The verdict.
    pub verdict: SlowVerdict,
}

/// The verdict of the slow-variation check.
#[derive(Debug, Clone, PartialEq)]
pub enum SlowVerdict {
    /// $\sup\\|\dot P\\|_2 < 1$: slow enough for the frozen-time argument.
    Slow,
    /// $\sup\\|\dot P\\|_2 \ge 1$: the frozen-time argument does not cover the run.
    Fast,
    /// A frozen closed loop is not Hurwitz (at this $\sigma$): no Lyapunov function to test.
    Unstable(f64),
}

/// The result of [`schedule`].
#[derive(Debug, Clone, PartialEq)]
pub struct ScheduleResult {
    /// The operating points.
    pub points: Vec<OperatingPoint>,
    /// The frozen closed-loop poles at the operating points and midway between them.
    pub frozen: Vec<Frozen>,
    /// The scheduled run.
    pub scheduled: Run,
    /// `(IAE, ISE, settling time)` of the fixed-gain run with each operating point's gains.
    pub fixed: Vec<(f64, f64, Option<f64>)>,
    /// The index of the best fixed design (least IAE).
    pub best_fixed: usize,
    /// Its run.
    pub best_fixed_run: Run,
    /// The slow-variation check on the scheduled run.
    pub slow: SlowVariation,
}

fn invalid(field: &'static str, requirement: &'static str, value: f64) -> DesignError {
    DesignError::InvalidParameter { field, requirement, value }
}

/// Checks the problem against the plant.
fn validate(sys: &System, s: &Schedule) -> Result<(), DesignError> {
    if sys.inputs() != 1 {
        return Err(DesignError::Plant(format!(
            "gain scheduling needs exactly one input u1 (the file has {})",
            sys.inputs()
        )));
    }
    if sys.outputs() != 1 {
        return Err(DesignError::Plant(format!(
            "gain scheduling needs exactly one output y1 (the file has {})",
            sys.outputs()
        )));
    }
    if sys.states() > MAX_SCHEDULE_STATES {
        return Err(DesignError::Plant(format!(
            "gain scheduling takes at most {MAX_SCHEDULE_STATES} states (the file has {})",
            sys.states()
        )));
    }
    if sys.time_dependent().is_some() {
        return Err(DesignError::Plant("the system depends on t: operating points need a time-invariant plant".into()));
    }
    let (lo, hi) = s.range;
    finite("range", lo)?;
    finite("range", hi)?;
    if !(lo < hi) {
        return Err(invalid("range", "[lo, hi] with lo < hi", hi));
    }
    if s.points < 2 || s.points > MAX_OPERATING_POINTS {
        return Err(invalid("points", "an integer from 2 to 100", s.points as f64));
    }
    match &s.method {
        Method::PiBandwidth { bandwidth } => {
            positive("bandwidth", *bandwidth)?;
        }
        Method::PiPoles { wn, zeta } => {
            positive("wn", *wn)?;
            positive("zeta", *zeta)?;
        }
        Method::StateFeedback { poles } => {
            if poles.len() != sys.states() + 1 {
                return Err(DesignError::Dimension { field: "poles", expected: sys.states() + 1, got: poles.len() });
            }
            for p in poles {
                finite("poles", p.re)?;
                finite("poles", p.im)?;
            }
        }
    }
    if matches!(s.method, Method::PiBandwidth { .. } | Method::PiPoles { .. }) && sys.states() != 1 {
        return Err(DesignError::Unsupported(format!(
            "method: pi needs a first-order local model (one state; the file has {}): use state_feedback",
            sys.states()
        )));
    }
    for (field, v) in [("from", s.from), ("to", s.to)] {
        finite(field, v)?;
        if v < lo || v > hi {
            return Err(invalid(field, "inside the range", v));
        }
    }
    if s.from == s.to {
        return Err(invalid("to", "different from `from`", s.to));
    }
    positive("t_end", s.t_end)?;
    if let Some(v) = s.u_min {
        finite("u_min", v)?;
    }
    if let Some(v) = s.u_max {
        finite("u_max", v)?;
    }
    if let (Some(a), Some(b)) = (s.u_min, s.u_max) {
        if !(a < b) {
            return Err(invalid("u_max", "greater than u_min", b));
        }
    }
    Ok(())
}

/// The equilibrium $(x^*, u^*)$ with $h(x^*) = \sigma$, by damped Newton from `start`, the
/// states kept in `window`.
fn equilibrium(
    sys: &System,
    window: &[(f64, f64)],
    sigma: f64,
    start: &(Vec<f64>, f64),
) -> Result<(Vec<f64>, f64), String> {
    let n = sys.states();
    let residual = |x: &[f64], u: f64| -> Vec<f64> {
        let mut r = sys.eval(x, &[u], 0.0);
        r.push(sys.eval_outputs(x, &[u], 0.0)[0] - sigma);
        r
    };
    let norm = |r: &[f64]| r.iter().fold(0.0f64, |m, v| if v.is_nan() { f64::INFINITY } else { m.max(v.abs()) });
    let clamp = |x: &mut [f64]| {
        for (xi, (a, b)) in x.iter_mut().zip(window) {
            *xi = xi.clamp(*a, *b);
        }
    };
    let (mut x, mut u) = start.clone();
    clamp(&mut x);
    let mut r = residual(&x, u);
    let mut rn = norm(&r);
    for _ in 0..MAX_NEWTON_ITERATIONS {
        let mut j = DMatrix::zeros(n + 1, n + 1);
        let (fx, fu) = (sys.jacobian_x(&x, &[u], 0.0), sys.jacobian_u(&x, &[u], 0.0));
        let (hx, hu) = (sys.output_jacobian_x(&x, &[u], 0.0), sys.output_jacobian_u(&x, &[u], 0.0));
        for i in 0..n {
            for k in 0..n {
                j[(i, k)] = fx[(i, k)];
            }
            j[(i, n)] = fu[(i, 0)];
            j[(n, i)] = hx[(0, i)];
        }
        j[(n, n)] = hu[(0, 0)];
        if j.iter().any(|v| !v.is_finite()) {
            return Err(format!("the Jacobian is not finite at x = {x:?}"));
        }
        let rhs = nalgebra::DVector::from_iterator(n + 1, r.iter().map(|v| -v));
        let Some(d) = j.lu().solve(&rhs) else {
            return Err(format!("the Jacobian of (f, h) is singular at x = {x:?}, u1 = {u}"));
        };
        // Backtracking: halve the step until the residual decreases (at most 40 times).
        let mut lambda = 1.0;
        let mut accepted = false;
        for _ in 0..40 {
            let mut xt: Vec<f64> = (0..n).map(|i| x[i] + lambda * d[i]).collect();
            clamp(&mut xt);
            let ut = u + lambda * d[n];
            let rt = residual(&xt, ut);
            let rtn = norm(&rt);
            if rtn < rn || rtn == 0.0 {
                let step = (0..n).map(|i| (xt[i] - x[i]).abs()).fold((ut - u).abs(), f64::max);
                let size = x.iter().fold(u.abs(), |m, v| m.max(v.abs()));
                x = xt;
                u = ut;
                r = rt;
                rn = rtn;
                accepted = true;
                if step <= 1e-14 * (1.0 + size) {
                    return Ok((x, u));
                }
                break;
            }
            lambda *= 0.5;
        }
        if !accepted {
            // No decrease along the Newton direction: converged to rounding, or stuck.
            let scale = 1.0 + sigma.abs() + u.abs();
            if rn <= 1e-12 * scale {
                return Ok((x, u));
            }
            return Err(format!("Newton stalled at x = {x:?}, u1 = {u} with residual {rn:.3e}"));
        }
    }
    let scale = 1.0 + sigma.abs() + u.abs();
    if rn <= 1e-12 * scale {
        Ok((x, u))
    } else {
        Err(format!("Newton did not converge in {MAX_NEWTON_ITERATIONS} iterations (residual {rn:.3e})"))
    }
}

/// The local model $(A, B, C)$ at an equilibrium, with $D = \partial h/\partial u$ required to
/// vanish.
struct Local {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    eig: Vec<Complex64>,
}

fn local(sys: &System, x: &[f64], u: f64, sigma: f64) -> Result<Local, DesignError> {
    let l = sys
        .linearise(x, Some(&[u]))
        .map_err(|e| DesignError::NoEquilibrium { sigma, reason: format!("linearisation failed: {e}") })?;
    if !l.is_equilibrium {
        return Err(DesignError::NoEquilibrium {
            sigma,
            reason: format!("the Newton point has residual {:.3e}", l.residual),
        });
    }
    let d = l.d.as_ref().map_or(0.0, |d| d[(0, 0)]);
    if d != 0.0 {
        return Err(DesignError::Plant(format!(
            "y1 depends on u1 at y1 = {sigma} (D = {d}): the loop needs a strictly proper plant"
        )));
    }
    let (Some(b), Some(c)) = (l.b, l.c) else {
        return Err(DesignError::Plant("the linearisation has no input or no output matrix".into()));
    };
    Ok(Local { a: l.a, b, c, eig: l.eigenvalues })
}

/// The coefficients $c_0, \dots, c_{m-1}$ (monic) of $\prod (s - p_k)$.
fn char_poly(poles: &[Complex64]) -> Result<Vec<f64>, DesignError> {
    let mut c = vec![Complex64::new(1.0, 0.0)];
    for p in poles {
        let mut next = vec![Complex64::new(0.0, 0.0); c.len() + 1];
        for (k, ck) in c.iter().enumerate() {
            next[k + 1] += ck;
            next[k] -= ck * p;
        }
        c = next;
    }
    let scale = c.iter().fold(1.0f64, |m, v| m.max(v.norm()));
    if c.iter().any(|v| v.im.abs() > 1e-9 * scale) {
        return Err(DesignError::Plant("poles: the list must be closed under conjugation".into()));
    }
    Ok(c.iter().map(|v| v.re).collect())
}

/// The design at one operating point.
fn design(method: &Method, l: &Local, sigma: f64) -> Result<Gains, DesignError> {
    let n = l.a.nrows();
    match method {
        Method::PiBandwidth { bandwidth } => {
            let (alpha, beta) = (l.a[(0, 0)], l.c[(0, 0)] * l.b[(0, 0)]);
            if beta == 0.0 {
                return Err(DesignError::Plant(format!("the local gain CB is zero at y1 = {sigma}")));
            }
            if !(alpha < 0.0) {
                return Err(DesignError::Plant(format!(
                    "bandwidth: the PI zero would cancel the local pole {alpha} at y1 = {sigma}, which is not stable (give wn and zeta)"
                )));
            }
            Ok(Gains { kp: bandwidth / beta, ki: -alpha * bandwidth / beta, k: Vec::new(), feedforward: false })
        }
        Method::PiPoles { wn, zeta } => {
            let (alpha, beta) = (l.a[(0, 0)], l.c[(0, 0)] * l.b[(0, 0)]);
            if beta == 0.0 {
                return Err(DesignError::Plant(format!("the local gain CB is zero at y1 = {sigma}")));
            }
            Ok(Gains { kp: (2.0 * zeta * wn + alpha) / beta, ki: wn * wn / beta, k: Vec::new(), feedforward: false })
        }
        Method::StateFeedback { poles } => {
            let m = n + 1;
            let mut aa = DMatrix::zeros(m, m);
            let mut ba = DMatrix::zeros(m, 1);
            for i in 0..n {
                for j in 0..n {
                    aa[(i, j)] = l.a[(i, j)];
                }
                aa[(n, i)] = -l.c[(0, i)];
                ba[(i, 0)] = l.b[(i, 0)];
            }
            let mut w = DMatrix::zeros(m, m);
            let mut col = ba.clone();
            for k in 0..m {
                w.set_column(k, &col.column(0));
                col = &aa * col;
            }
            let sv = w.clone().svd(false, false).singular_values;
            let (smax, smin) = (sv.max(), sv.min());
            if !(smin > 1e-10 * smax) {
                return Err(DesignError::Plant(format!(
                    "the plant with the integrator is not controllable at y1 = {sigma} (singular values of the controllability matrix {smin:.3e} .. {smax:.3e})"
                )));
            }
            let c = char_poly(poles)?;
            // phi(A) = A^m + c_{m-1} A^{m-1} + ... + c_0 I (Horner).
            let mut phi = DMatrix::identity(m, m);
            for ck in c[..m].iter().rev() {
                phi = &aa * phi + DMatrix::identity(m, m) * *ck;
            }
            let mut e = nalgebra::DVector::zeros(m);
            e[m - 1] = 1.0;
            let v =
                w.transpose().lu().solve(&e).ok_or_else(|| {
                    DesignError::Plant(format!("the controllability matrix is singular at y1 = {sigma}"))
                })?;
            let ka = v.transpose() * phi;
            Ok(Gains { kp: 0.0, ki: -ka[(0, n)], k: (0..n).map(|i| ka[(0, i)]).collect(), feedforward: true })
        }
    }
}

/// The frozen closed loop in $(\delta x, \xi)$: $\delta u = -(k_pC + K)\delta x + \xi$,
/// $\dot\xi = -k_iC\delta x$.
fn closed_loop(l: &Local, g: &Gains) -> DMatrix<f64> {
    let n = l.a.nrows();
    let mut acl = DMatrix::zeros(n + 1, n + 1);
    for i in 0..n {
        for j in 0..n {
            let kj = g.kp * l.c[(0, j)] + g.k.get(j).copied().unwrap_or(0.0);
            acl[(i, j)] = l.a[(i, j)] - l.b[(i, 0)] * kj;
        }
        acl[(i, n)] = l.b[(i, 0)];
        acl[(n, i)] = -g.ki * l.c[(0, i)];
    }
    acl
}

fn poles(acl: &DMatrix<f64>) -> Result<Vec<Complex64>, DesignError> {
    lure_system::spectrum::eigenvalues(acl).map_err(|e| DesignError::Plant(format!("closed-loop poles: {e}")))
}

/// $P$ with $PA + A^TP = -I$ (Kronecker form), for Hurwitz $A$.
fn lyapunov(a: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let m = a.nrows();
    let mut k = DMatrix::zeros(m * m, m * m);
    // vec(PA + A^T P) = (A^T ⊗ I + I ⊗ A^T) vec(P), column-major vec.
    for i in 0..m {
        for j in 0..m {
            for r in 0..m {
                // (A^T ⊗ I): block (i, j) = A[j][i] I.
                k[(i * m + r, j * m + r)] += a[(j, i)];
                // (I ⊗ A^T): block (i, i) = A^T.
                k[(i * m + r, i * m + j)] += a[(j, r)];
            }
        }
    }
    let mut rhs = nalgebra::DVector::zeros(m * m);
    for i in 0..m {
        rhs[i * m + i] = -1.0;
    }
    let p = k.lu().solve(&rhs)?;
    let p = DMatrix::from_column_slice(m, m, p.as_slice());
    Some((&p + p.transpose()) * 0.5)
}

/// Interpolation weights of $\sigma$ on the uniform grid `lo + i*step`, `i < count`.
fn cell(sigma: f64, lo: f64, step: f64, count: usize) -> (usize, f64) {
    let s = ((sigma - lo) / step).max(0.0);
    let i = (s.floor() as usize).min(count - 2);
    (i, (s - i as f64).clamp(0.0, 1.0))
}

/// What the controller uses: the gains and the equilibrium it is built around.
#[derive(Clone)]
struct Law {
    gains: Gains,
    x: Vec<f64>,
    u: f64,
}

fn lerp_law(points: &[OperatingPoint], i: usize, w: f64) -> Law {
    let (p, q) = (&points[i], &points[i + 1]);
    let mix = |a: f64, b: f64| a + w * (b - a);
    Law {
        gains: Gains {
            kp: mix(p.gains.kp, q.gains.kp),
            ki: mix(p.gains.ki, q.gains.ki),
            k: p.gains.k.iter().zip(&q.gains.k).map(|(a, b)| mix(*a, *b)).collect(),
            feedforward: p.gains.feedforward,
        },
        x: p.x.iter().zip(&q.x).map(|(a, b)| mix(*a, *b)).collect(),
        u: mix(p.u, q.u),
    }
}

/// The controller's output $u_{ff} + k_pe - K(x - x^*) + \xi$ before the actuator.
fn control(law: &Law, e: f64, x: &[f64], xi: f64) -> f64 {
    let ff = if law.gains.feedforward { law.u } else { 0.0 };
    let fb: f64 = law.gains.k.iter().zip(x.iter().zip(&law.x)).map(|(k, (x, xs))| k * (x - xs)).sum();
    ff + law.gains.kp * e - fb + xi
}

/// Simulates the step with the law `law_at(y)`.
fn simulate(
    sys: &System,
    s: &Schedule,
    x0: &[f64],
    u0: f64,
    law_at: &dyn Fn(f64, f64) -> Law,
) -> Result<(Run, Vec<Vec<f64>>), DesignError> {
    let n = sys.states();
    let (umin, umax) = (s.u_min.unwrap_or(f64::NEG_INFINITY), s.u_max.unwrap_or(f64::INFINITY));
    let r = s.to;
    let y_of = |x: &[f64]| sys.eval_outputs(x, &[0.0], 0.0)[0];
    // Controller state that makes u = u0 at t = 0 (the loop at rest at `from`).
    let law0 = law_at(y_of(x0), s.from);
    let xi0 = u0 - control(&law0, 0.0, x0, 0.0);
    let mut state0 = x0.to_vec();
    state0.extend([xi0, 0.0, 0.0]);
    // The input and whether the integrator runs, at a state.
    let input = |st: &[f64]| -> (f64, f64, bool) {
        let x = &st[..n];
        let y = y_of(x);
        let law = law_at(y, r);
        let e = r - y;
        let uc = control(&law, e, x, st[n]);
        let u = uc.clamp(umin, umax);
        let drive = law.gains.ki * e;
        let frozen = (uc > umax && drive > 0.0) || (uc < umin && drive < 0.0);
        (u, if frozen { 0.0 } else { drive }, u != uc)
    };
    let mut rhs = |_t: f64, st: &[f64], out: &mut [f64]| {
        let (u, dxi, _) = input(st);
        let dx = sys.eval(&st[..n], &[u], 0.0);
        out[..n].copy_from_slice(&dx);
        let e = r - y_of(&st[..n]);
        out[n] = dxi;
        out[n + 1] = e.abs();
        out[n + 2] = e * e;
    };
    let times: Vec<f64> = (0..SAMPLES).map(|k| s.t_end * k as f64 / (SAMPLES - 1) as f64).collect();
    let mut samples: Vec<Vec<f64>> = Vec::with_capacity(SAMPLES);
    samples.push(state0.clone());
    let mut next = 1usize;
    let mut on_step = |st: &Step| {
        while next < SAMPLES && times[next] <= st.t1 {
            let mut v = vec![0.0; n + 3];
            st.eval(times[next], &mut v);
            samples.push(v);
            next += 1;
        }
    };
    let opts = Options { rtol: 1e-10, atol: 1e-12, max_step: s.t_end / 400.0, ..Options::default() };
    let out = integrate(&mut rhs, 0.0, &state0, s.t_end, &opts, &[], &mut |_, _, _| {}, &mut on_step)?;
    while samples.len() < SAMPLES {
        samples.push(out.x.clone());
    }
    let band = SETTLING_BAND * (s.to - s.from).abs();
    let mut y = Vec::with_capacity(SAMPLES);
    let mut u = Vec::with_capacity(SAMPLES);
    let mut saturated_samples = 0;
    let mut last_out = None;
    for (k, st) in samples.iter().enumerate() {
        let yk = y_of(&st[..n]);
        let (uk, _, sat) = input(st);
        if sat {
            saturated_samples += 1;
        }
        if (r - yk).abs() > band {
            last_out = Some(k);
        }
        y.push(yk);
        u.push(uk);
    }
    let settling_time = match last_out {
        None => Some(0.0),
        Some(k) if k + 1 < SAMPLES => Some(times[k + 1]),
        Some(_) => None,
    };
    let run = Run { t: times, y, u, iae: out.x[n + 1], ise: out.x[n + 2], settling_time, saturated_samples };
    Ok((run, samples))
}

/// Designs, interpolates and checks a gain schedule for `sys` (one input, one output,
/// time-invariant) whose states stay in `window` (one `(lo, hi)` per state).
///
/// # Errors
/// [`DesignError::InvalidParameter`] naming the field (`range`, `points`, `bandwidth`, `wn`,
/// `zeta`, `poles`, `from`, `to`, `t_end`, `u_min`, `u_max`); [`DesignError::Dimension`] for
/// the number of poles; [`DesignError::Unsupported`] for `pi` on more than one state;
/// [`DesignError::Plant`] for a plant without one input and one output, a zero local gain, an
/// uncontrollable local model; [`DesignError::NoEquilibrium`] when Newton finds no operating
/// point; [`DesignError::Horizon`]; a failed simulation.
pub fn schedule(sys: &System, window: &[(f64, f64)], s: &Schedule) -> Result<ScheduleResult, DesignError> {
    validate(sys, s)?;
    let n = sys.states();
    if window.len() != n {
        return Err(DesignError::Dimension { field: "window", expected: n, got: window.len() });
    }
    let (lo, hi) = s.range;
    let count = s.points;
    let step = (hi - lo) / (count - 1) as f64;
    let grid = |i: usize, count: usize, step: f64| if i + 1 == count { hi } else { lo + step * i as f64 };
    // 1-3: the family, continued from the window's centre.
    let centre: Vec<f64> = window.iter().map(|(a, b)| 0.5 * (a + b)).collect();
    let mut guess = (centre.clone(), sys.nominal_inputs()[0]);
    let mut points: Vec<OperatingPoint> = Vec::with_capacity(count);
    let solve = |sigma: f64, guess: &(Vec<f64>, f64)| -> Result<(Vec<f64>, f64), DesignError> {
        equilibrium(sys, window, sigma, guess)
            .or_else(|first| {
                equilibrium(sys, window, sigma, &(centre.clone(), sys.nominal_inputs()[0])).map_err(|_| first)
            })
            .map_err(|reason| DesignError::NoEquilibrium { sigma, reason })
    };
    for i in 0..count {
        let sigma = grid(i, count, step);
        let (x, u) = solve(sigma, &guess)?;
        let l = local(sys, &x, u, sigma)?;
        let gains = design(&s.method, &l, sigma)?;
        let closed_loop_poles = poles(&closed_loop(&l, &gains))?;
        guess = (x.clone(), u);
        points.push(OperatingPoint { sigma, x, u, open_loop_poles: l.eig.clone(), gains, closed_loop_poles });
    }
    // The check grid, four cells per operating-point cell.
    let fine_count = 4 * (count - 1) + 1;
    let fine_step = step / 4.0;
    let mut fine: Vec<(f64, Local, DMatrix<f64>)> = Vec::with_capacity(fine_count);
    for g in 0..fine_count {
        let sigma = grid(g, fine_count, fine_step);
        let near = &points[(g + 2) / 4];
        let (x, u) = solve(sigma, &(near.x.clone(), near.u))?;
        let l = local(sys, &x, u, sigma)?;
        let (i, w) = cell(sigma, lo, step, count);
        let acl = closed_loop(&l, &lerp_law(&points, i, w).gains);
        fine.push((sigma, l, acl));
    }
    let mut rates: Vec<f64> = Vec::new();
    let mut fine_poles = Vec::with_capacity(fine_count);
    for (_, l, acl) in &fine {
        let p = poles(acl)?;
        rates.extend(p.iter().map(|z| z.norm()));
        rates.extend(l.eig.iter().map(|z| z.norm()));
        fine_poles.push(p);
    }
    crate::error::horizon("t_end", s.t_end, &rates)?;
    // 5: the runs.
    let (x0, u0) = solve(s.from, &(points[cell(s.from, lo, step, count).0].x.clone(), points[0].u))?;
    // Gains on the measured output; the equilibrium of state feedback on the set point.
    let scheduled_law = |y: f64, r: f64| {
        let (i, w) = cell(y.clamp(lo, hi), lo, step, count);
        let (j, v) = cell(r.clamp(lo, hi), lo, step, count);
        let on_r = lerp_law(&points, j, v);
        Law { gains: lerp_law(&points, i, w).gains, x: on_r.x, u: on_r.u }
    };
    let (scheduled, samples) = simulate(sys, s, &x0, u0, &scheduled_law)?;
    let mut fixed = Vec::with_capacity(count);
    let mut best: Option<(usize, Run)> = None;
    for (j, p) in points.iter().enumerate() {
        let law = Law { gains: p.gains.clone(), x: p.x.clone(), u: p.u };
        let (run, _) = simulate(sys, s, &x0, u0, &|_, _| law.clone())?;
        fixed.push((run.iae, run.ise, run.settling_time));
        if best.as_ref().is_none_or(|(_, b)| run.iae < b.iae) {
            best = Some((j, run));
        }
    }
    let Some((best_fixed, best_fixed_run)) = best else {
        return Err(DesignError::Unsupported("no fixed-gain run".into()));
    };
    // The frozen poles at the operating points and midway.
    let best_gains = &points[best_fixed].gains;
    let mut frozen = Vec::new();
    for g in (0..fine_count).step_by(2) {
        let (sigma, l, _) = &fine[g];
        frozen.push(Frozen {
            sigma: *sigma,
            scheduled: fine_poles[g].clone(),
            fixed: poles(&closed_loop(l, best_gains))?,
        });
    }
    // 6: the slow-variation check.
    let bandwidth = |g: usize| fine_poles[g].iter().map(|z| z.norm()).fold(f64::INFINITY, f64::min);
    let min_bandwidth = (0..fine_count).map(bandwidth).fold(f64::INFINITY, f64::min);
    let unstable = fine.iter().zip(&fine_poles).find(|(_, p)| p.iter().any(|z| !(z.re < 0.0)));
    let solved: Vec<Option<DMatrix<f64>>> =
        if unstable.is_some() { Vec::new() } else { fine.iter().map(|(_, _, acl)| lyapunov(acl)).collect() };
    let unsolved = solved.iter().position(Option::is_none).map(|g| fine[g].0);
    let ps: Option<Vec<DMatrix<f64>>> = if unstable.is_some() { None } else { solved.into_iter().collect() };
    let mut max_rate = 0.0f64;
    let mut max_rate_time = 0.0;
    let mut max_rate_sigma = s.from;
    let mut max_p_dot = 0.0f64;
    let mut max_p_dot_time = 0.0;
    for (k, st) in samples.iter().enumerate() {
        let x = &st[..n];
        let y = scheduled.y[k];
        if !(y > lo && y < hi) {
            continue;
        }
        let f = sys.eval(x, &[scheduled.u[k]], 0.0);
        let hx = sys.output_jacobian_x(x, &[scheduled.u[k]], 0.0);
        let rate: f64 = (0..n).map(|i| hx[(0, i)] * f[i]).sum::<f64>().abs();
        if rate > max_rate {
            max_rate = rate;
            max_rate_time = scheduled.t[k];
            max_rate_sigma = y;
        }
        if let Some(ps) = &ps {
            let (g, _) = cell(y, lo, fine_step, fine_count);
            let dp = (&ps[g + 1] - &ps[g]) / (fine[g + 1].0 - fine[g].0);
            let norm = dp.symmetric_eigenvalues().iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if rate * norm > max_p_dot {
                max_p_dot = rate * norm;
                max_p_dot_time = scheduled.t[k];
            }
        }
    }
    let (gi, _) = cell(max_rate_sigma.clamp(lo, hi), lo, fine_step, fine_count);
    let verdict = match (unstable, &ps) {
        (Some((f, _)), _) => SlowVerdict::Unstable(f.0),
        // A Lyapunov equation without a numerical solution (eigenvalues summing to 0).
        (None, None) => SlowVerdict::Unstable(unsolved.unwrap_or(lo)),
        (None, Some(_)) if max_p_dot < 1.0 => SlowVerdict::Slow,
        _ => SlowVerdict::Fast,
    };
    let slow = SlowVariation {
        max_rate,
        max_rate_time,
        max_rate_sigma,
        bandwidth_at_max_rate: bandwidth(gi).min(bandwidth(gi + 1)),
        min_bandwidth,
        max_p_dot: ps.as_ref().map(|_| max_p_dot),
        max_p_dot_time,
        verdict,
    };
    Ok(ScheduleResult { points, frozen, scheduled, fixed, best_fixed, best_fixed_run, slow })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lyapunov_solves_the_equation() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -2.0, -3.0]);
        let p = lyapunov(&a).unwrap();
        let r = &p * &a + a.transpose() * &p + DMatrix::identity(2, 2);
        assert!(r.norm() < 1e-12, "{r}");
        // Closed form for this A (solved by hand): P = [[5/4, 1/4], [1/4, 1/4]].
        approx::assert_abs_diff_eq!(p[(0, 0)], 1.25, epsilon = 1e-12);
        approx::assert_abs_diff_eq!(p[(0, 1)], 0.25, epsilon = 1e-12);
        approx::assert_abs_diff_eq!(p[(1, 1)], 0.25, epsilon = 1e-12);
    }

    #[test]
    fn char_poly_of_a_conjugate_pair() {
        let c = char_poly(&[Complex64::new(-1.0, 2.0), Complex64::new(-1.0, -2.0)]).unwrap();
        // (s + 1)^2 + 4 = s^2 + 2 s + 5.
        assert_eq!(c, vec![5.0, 2.0, 1.0]);
        assert!(char_poly(&[Complex64::new(-1.0, 2.0)]).is_err());
    }
}
