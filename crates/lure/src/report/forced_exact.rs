//! Exact forced periodic orbits of the loop driven by $r = R\sin\omega t$.
//!
//! This is the only module of the facade that calls the ODE integrator directly (one `use`
//! line), so that moving the integrator changes one path.

use lure_continuation::{continue_curve, Direction, FnSystem, Options as ContOptions};
use lure_descfn::{ForcedResponse, Sweep};
use lure_lti::{Complex64, StateSpace, Tf};
use lure_nonlinearities::Element;
// The one path to the integrator.
use crate::report::branch::{ExactFold, ExactGainPoint, GainOrbit};
use lure_ode::{eval_steps, integrate, Crossing, Options, Step, Stop};
use lure_orbit::{Continuation, Predicted};
use nalgebra::{DMatrix, DVector, RowDVector};
use std::cell::RefCell;

/// One exact forced orbit of period $2\pi/\omega$ (or a multiple of it).
#[derive(Debug, Clone, PartialEq)]
pub struct ForcedOrbit {
    /// $\omega$, rad/s (the forcing frequency).
    pub frequency: f64,
    /// Half the peak-to-peak of the output $y$ on the orbit.
    pub amplitude: f64,
    /// $|Y_1|$, the amplitude of the first Fourier harmonic (at $\omega$) of $y$.
    pub fundamental_amplitude: f64,
    /// Every Floquet multiplier inside the unit circle.
    pub stable: bool,
    /// The Floquet multipliers (eigenvalues of the monodromy matrix).
    pub floquet: Vec<Complex64>,
    /// The period in units of $2\pi/\omega$ (1 for the orbits of the forced branch).
    pub period_multiple: u32,
    /// The plant state at $t = 0$ (where $r = 0$ and rising), in the controllable canonical
    /// form of [`lure_lti::StateSpace::from_tf`].
    pub initial_state: Vec<f64>,
}

/// A fold of the exact branch: where a sweep of the forcing frequency jumps.
#[derive(Debug, Clone, PartialEq)]
pub struct ExactJump {
    /// The fold frequency.
    pub frequency: f64,
    /// The sweep that meets it (the branch it ends exists on the lower side: increasing).
    pub sweep: Sweep,
    /// Half the peak-to-peak of $y$ at the fold.
    pub amplitude: f64,
    /// The plant state at $t = 0$ on the fold orbit (as [`ForcedOrbit::initial_state`]).
    pub initial_state: Vec<f64>,
}

/// A period-multiplying bifurcation of the exact branch (a Floquet multiplier through $-1$).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Subharmonic {
    /// The forcing frequency where the multiplier crosses $-1$.
    pub frequency: f64,
    /// The period of the orbit born there in units of $2\pi/\omega$.
    pub period_multiple: u32,
    /// Whether the period-1 orbit is stable on the side of larger $\omega$ (the crossing's direction).
    pub stable: bool,
}

/// The exact forced orbits on a frequency grid.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ExactForced {
    /// Every orbit found, ascending frequency then amplitude.
    pub orbits: Vec<ForcedOrbit>,
    /// The folds of the exact branches, ascending frequency.
    pub jumps: Vec<ExactJump>,
    /// Multipliers crossing $-1$.
    pub subharmonics: Vec<Subharmonic>,
    /// Why no exact orbit was computed (`None` when they were).
    pub missing_reason: Option<String>,
    /// Remarks (a check that failed, a branch that could not be continued).
    pub warnings: Vec<String>,
}

impl ExactForced {
    /// Nothing computed, for the reason given.
    pub fn missing(reason: impl Into<String>) -> Self {
        ExactForced { missing_reason: Some(reason.into()), ..Default::default() }
    }
}

/// The loop in state space, $\dot x = Ax + Bf(e)$, $e = R\sin\omega t - Cx$, in the time
/// $\tau = \omega t$, with the element's characteristic split at its kinks.
pub(crate) struct ForcedLoop {
    a: DMatrix<f64>,
    b: DVector<f64>,
    c: RowDVector<f64>,
    e: Element,
    r: f64,
    /// The kinks of $f$, ascending: the regions between them are integrated separately.
    kinks: Vec<f64>,
}

/// What one period of the flow gives.
#[derive(Debug, Clone)]
pub(crate) struct Period {
    /// $x(2\pi/\omega)$.
    pub x: DVector<f64>,
    /// The monodromy matrix $\partial x(T)/\partial x_0$.
    pub m: DMatrix<f64>,
    /// $\partial x(T)/\partial\ln\omega$.
    pub dl: DVector<f64>,
    /// $|Y_1|$ of $y = Cx$.
    pub fundamental: f64,
    /// The accepted steps (dense output), kept on request.
    pub steps: Vec<Step>,
}

/// Relative and absolute tolerances of the shooting integrations that give the reported orbits
/// (Newton at the grid frequencies, the measured orbits).
const RTOL: f64 = 1e-12;
const ATOL: f64 = 1e-13;
/// Tolerances of the integrations inside the continuation (the branch and its folds: a
/// perturbation $\delta$ of $F$ moves a fold's parameter by $O(\delta)$).
const RTOL_CONT: f64 = 1e-10;
const ATOL_CONT: f64 = 1e-11;
/// Region changes at most in one period.
const MAX_SEGMENTS: usize = 100_000;

impl ForcedLoop {
    /// The loop, or why the exact orbits are not computed for it.
    pub(crate) fn new(g: &Tf, e: &Element, r: f64) -> Result<Self, String> {
        if !g.is_rational() {
            return Err("dead time: exact forced orbits not computed".into());
        }
        if e.has_memory() {
            return Err("element with memory: exact forced orbits not computed".into());
        }
        if e.is_discontinuous() {
            return Err(
                "discontinuous element: exact forced orbits not computed (only continuous characteristics)".into()
            );
        }
        if g.relative_degree() == 0 {
            return Err("biproper plant (algebraic loop): exact forced orbits not computed".into());
        }
        let ss = StateSpace::from_tf(g).map_err(|err| err.to_string())?;
        let kinks = e.breakpoints(f64::INFINITY);
        Ok(ForcedLoop { a: ss.a, b: ss.b, c: ss.c, e: e.clone(), r, kinks })
    }

    /// Number of states.
    pub(crate) fn n(&self) -> usize {
        self.a.nrows()
    }

    /// The region `(lo, hi)` between kinks with index `k`.
    fn region(&self, k: usize) -> (f64, f64) {
        let lo = if k == 0 { f64::NEG_INFINITY } else { self.kinks[k - 1] };
        let hi = self.kinks.get(k).copied().unwrap_or(f64::INFINITY);
        (lo, hi)
    }

    /// $f$ on region `k`, extended beyond its ends by its one-sided tangent there (so that a
    /// step that overshoots a kink sees the smooth piece, not the next one).
    fn f_region(&self, k: usize, x: f64) -> f64 {
        let (lo, hi) = self.region(k);
        let xc = x.clamp(lo, hi);
        let f = self.e.characteristic(xc);
        if xc == x {
            return f;
        }
        let h = 1e-7 * (1.0 + xc.abs());
        let s = if x < lo {
            (self.e.characteristic(lo + h) - self.e.characteristic(lo)) / h
        } else {
            (self.e.characteristic(hi) - self.e.characteristic(hi - h)) / h
        };
        f + s * (x - xc)
    }

    /// $f'$ on region `k` (central differences of the region's piece).
    fn df_region(&self, k: usize, x: f64) -> f64 {
        let h = 1e-6 * (1.0 + x.abs());
        (self.f_region(k, x + h) - self.f_region(k, x - h)) / (2.0 * h)
    }

    /// The region index containing `e`, ties (at a kink) broken by the direction `de`.
    fn region_of(&self, e: f64, de: f64) -> usize {
        let k = self.kinks.partition_point(|&b| b < e);
        if self.kinks.get(k) == Some(&e) && de > 0.0 {
            k + 1
        } else {
            k
        }
    }

    /// One forcing period from `x0` at $\omega = e^\lambda$: the state, the monodromy matrix,
    /// $\partial x(T)/\partial\lambda$ and $|Y_1|$ (variational equations integrated with the
    /// flow, every kink of $f$ an event).
    pub(crate) fn period(&self, x0: &DVector<f64>, lambda: f64, keep_steps: bool) -> Result<Period, String> {
        self.period_with(x0, lambda, keep_steps, (RTOL, ATOL))
    }

    /// [`ForcedLoop::period`] with the tolerances `(rtol, atol)`.
    fn period_with(&self, x0: &DVector<f64>, lambda: f64, keep_steps: bool, tol: (f64, f64)) -> Result<Period, String> {
        let n = self.n();
        let w = lambda.exp();
        let dim = n + n * n + n + 2;
        let mut z = vec![0.0; dim];
        z[..n].copy_from_slice(x0.as_slice());
        for i in 0..n {
            z[n + i * n + i] = 1.0;
        }
        let tau_end = std::f64::consts::TAU;
        let mut tau = 0.0;
        let mut steps = Vec::new();
        let opts = Options { rtol: tol.0, atol: tol.1, max_steps: 200_000, ..Options::default() };
        let cx = |z: &[f64]| -> f64 { (0..n).map(|i| self.c[i] * z[i]).sum() };
        let mut segments = 0;
        while tau < tau_end {
            segments += 1;
            if segments > MAX_SEGMENTS {
                return Err("too many kink crossings in one period".into());
            }
            // The region at the start, a tie broken by the direction of e.
            let e0 = self.r * tau.sin() - cx(&z);
            let probe = self.f_region(self.region_of(e0, 0.0), e0);
            let xdot: f64 = (0..n)
                .map(|i| self.c[i] * ((0..n).map(|j| self.a[(i, j)] * z[j]).sum::<f64>() + self.b[i] * probe))
                .sum();
            let de = self.r * tau.cos() - xdot / w;
            let k = self.region_of(e0, de);
            let (lo, hi) = self.region(k);
            let mut rhs = |t: f64, z: &[f64], out: &mut [f64]| {
                let y = cx(z);
                let e = self.r * t.sin() - y;
                let (fe, s) = (self.f_region(k, e), self.df_region(k, e));
                // x' = (Ax + B f)/w
                for i in 0..n {
                    out[i] = ((0..n).map(|j| self.a[(i, j)] * z[j]).sum::<f64>() + self.b[i] * fe) / w;
                }
                // J = A - s B C; Phi' = J Phi / w; v' = J v / w - fx / w^2
                let jm = |i: usize, j: usize| self.a[(i, j)] - s * self.b[i] * self.c[j];
                for col in 0..n {
                    for i in 0..n {
                        out[n + col * n + i] = (0..n).map(|j| jm(i, j) * z[n + col * n + j]).sum::<f64>() / w;
                    }
                }
                let v0 = n + n * n;
                for i in 0..n {
                    out[v0 + i] = (0..n).map(|j| jm(i, j) * z[v0 + j]).sum::<f64>() / w - out[i] / w;
                }
                out[v0 + n] = y * t.sin();
                out[v0 + n + 1] = y * t.cos();
            };
            let dirs = [Crossing::Falling, Crossing::Rising];
            let mut guards = |t: f64, z: &[f64], out: &mut [f64]| {
                let e = self.r * t.sin() - cx(z);
                out[0] = if lo.is_finite() { e - lo } else { 1.0 };
                out[1] = if hi.is_finite() { e - hi } else { -1.0 };
            };
            let mut on_step = |st: &Step| {
                if keep_steps {
                    steps.push(st.clone());
                }
            };
            let out = integrate(&mut rhs, tau, &z, tau_end, &opts, &dirs, &mut guards, &mut on_step)
                .map_err(|err| err.to_string())?;
            z = out.x;
            tau = match out.stop {
                Stop::End => tau_end,
                Stop::Event { t, .. } => t,
            };
        }
        let x = DVector::from_column_slice(&z[..n]);
        let m = DMatrix::from_column_slice(n, n, &z[n..n + n * n]);
        let v0 = n + n * n;
        let dl = DVector::from_column_slice(&z[v0..v0 + n]) * w;
        // The first harmonic of y over the period (tau = w t from 0 to 2 pi): its two integrals
        // are carried along the flow as two extra states, integrated to the solver's tolerance,
        // rather than summed from samples with lure_numerics::harmonic (the orbit is not
        // sampled here).
        let fundamental = z[v0 + n].hypot(z[v0 + n + 1]) / std::f64::consts::PI;
        Ok(Period { x, m, dl, fundamental, steps })
    }

    /// Half the peak-to-peak of $y = Cx$ over the steps of one period: the dense output sampled
    /// 16 times per step, each extreme sample refined by golden-section search over the sample
    /// spacing either side (across step boundaries).
    pub(crate) fn amplitude(&self, steps: &[Step]) -> f64 {
        let n = self.n();
        let mut buf = vec![0.0; steps.first().map_or(0, Step::r_len)];
        let mut y_at = |t: f64| -> f64 {
            eval_steps(steps, t, false, &mut buf);
            (0..n).map(|i| self.c[i] * buf[i]).sum()
        };
        let (mut best_max, mut best_min) = ((f64::NEG_INFINITY, 0.0, 0.0), (f64::INFINITY, 0.0, 0.0));
        for st in steps {
            let h = (st.t1 - st.t0) / 16.0;
            for j in 0..=16 {
                let t = st.t0 + h * j as f64;
                let y = y_at(t);
                if y > best_max.0 {
                    best_max = (y, t, h);
                }
                if y < best_min.0 {
                    best_min = (y, t, h);
                }
            }
        }
        let (t_lo, t_hi) = (steps.first().map_or(0.0, |s| s.t0), steps.last().map_or(0.0, |s| s.t1));
        let mut refine = |(y0, t, h): (f64, f64, f64), sign: f64| -> f64 {
            // The neighbouring steps may be longer: search a bracket of twice the larger spacing.
            let w = 2.0 * h.max(1e-300);
            let (mut a, mut b) = ((t - w).max(t_lo), (t + w).min(t_hi));
            let g = 0.5 * (5f64.sqrt() - 1.0);
            let mut best = sign * y0;
            for _ in 0..100 {
                let (c, d) = (b - g * (b - a), a + g * (b - a));
                let (fc, fd) = (sign * y_at(c), sign * y_at(d));
                best = best.max(fc).max(fd);
                if fc > fd {
                    b = d;
                } else {
                    a = c;
                }
            }
            sign * best
        };
        let hi = refine(best_max, 1.0);
        let lo = refine(best_min, -1.0);
        0.5 * (hi - lo)
    }
}

/// Eigenvalues of a small real matrix (`None` when the Schur iteration does not converge).
pub(crate) fn eigenvalues(m: &DMatrix<f64>) -> Option<Vec<Complex64>> {
    let s = nalgebra::linalg::Schur::try_new(m.clone(), f64::EPSILON, 10_000)?;
    let mut v: Vec<Complex64> = s.complex_eigenvalues().iter().map(|z| Complex64::new(z.re, z.im)).collect();
    v.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    Some(v)
}

/// Newton's method on $\varphi_T(x_0) - x_0 = 0$ at fixed $\lambda$ (at most 20 iterations;
/// converged when the step is below $10^{-12}(1 + \\|x_0\\|_\infty)$).
pub(crate) fn newton_at(lp: &ForcedLoop, guess: &DVector<f64>, lambda: f64) -> Option<DVector<f64>> {
    let n = lp.n();
    let mut u = guess.clone();
    for _ in 0..20 {
        let p = lp.period(&u, lambda, false).ok()?;
        let step = (&p.m - DMatrix::identity(n, n)).lu().solve(&(&p.x - &u))?;
        u -= &step;
        if !u.iter().all(|x| x.is_finite()) {
            return None;
        }
        if step.amax() <= 1e-12 * (1.0 + u.amax()) {
            return Some(u);
        }
    }
    None
}

/// The initial state of the describing-function solution with error amplitude `ea` at `w`:
/// $u \approx \operatorname{Im}(N\varepsilon e^{j\omega t})$, $\varepsilon = R/(1 + NG)$, and
/// $x(0) = \operatorname{Im}\big((j\omega I - A)^{-1}BN\varepsilon\big)$.
fn df_start(lp: &ForcedLoop, g: &Tf, w: f64, ea: f64) -> Option<DVector<f64>> {
    let n_e = lure_descfn::describing_function(&lp.e, ea, lure_descfn::default_method(&lp.e)).ok()?;
    let eps = Complex64::new(lp.r, 0.0) / (1.0 + n_e * g.freq(w));
    let u = n_e * eps;
    let nn = lp.n();
    let m = DMatrix::from_fn(nn, nn, |i, j| Complex64::new(-lp.a[(i, j)], if i == j { w } else { 0.0 }));
    let rhs = DVector::from_fn(nn, |i, _| Complex64::new(lp.b[i], 0.0) * u);
    let x = m.lu().solve(&rhs)?;
    Some(DVector::from_fn(nn, |i, _| x[i].im))
}

/// The exact forced orbits of `g` with `e` at amplitude `r` on the frequency grid `ws`
/// (ascending), continued from the describing-function solutions `df`.
///
/// Shooting on one forcing period $T = 2\pi/\omega$: $F(x_0, \lambda) = \varphi_T(x_0) - x_0$
/// with $\lambda = \ln\omega$, its Jacobian $[M - I \mid \partial_\lambda\varphi_T]$ from the
/// variational equations (exact for the piecewise-smooth flow: $f$ is continuous, so no
/// saltation term arises at a kink, which is an integration event), followed through folds by
/// pseudo-arclength continuation ([`lure_continuation`]) with the grid frequencies as
/// `lambda_targets`. Floquet multipliers are the eigenvalues of $M$ (Seydel, *Practical
/// Bifurcation and Stability Analysis*, 3rd ed. 2010, ch. 7); a fold of the branch must carry a
/// multiplier at $+1$ (checked), a sign change of $\det(M + I)$ is a multiplier through $-1$
/// (a period-doubling, reported as a subharmonic of order 2).
pub fn exact_forced(g: &Tf, e: &Element, df: &ForcedResponse) -> ExactForced {
    let lp = match ForcedLoop::new(g, e, df.input_amplitude) {
        Ok(lp) => lp,
        Err(why) => return ExactForced::missing(why),
    };
    let ws: Vec<f64> = df.response.iter().map(|p| p.frequency).collect();
    let (Some(&w1), Some(&w2)) = (ws.first(), ws.last()) else {
        return ExactForced::missing("empty frequency grid");
    };
    let mut out = ExactForced::default();
    // Starts: every describing-function solution at each end of the grid.
    let mut starts: Vec<(f64, DVector<f64>, Direction)> = Vec::new();
    for (idx, dir) in [(0, Direction::Increasing), (ws.len() - 1, Direction::Decreasing)] {
        let p = &df.response[idx];
        for s in &p.solutions {
            if let Some(x0) = df_start(&lp, g, p.frequency, s.error_amplitude) {
                starts.push((p.frequency, x0, dir));
            }
        }
    }
    let targets: Vec<f64> = ws.iter().map(|w| w.ln()).collect();
    let (lo, hi) = (w1.ln(), w2.ln());
    // Orbits found, per grid index: (x0, orbit).
    let mut found: Vec<Vec<(DVector<f64>, ForcedOrbit)>> = vec![Vec::new(); ws.len()];
    let mut folds: Vec<ExactJump> = Vec::new();
    let mut unconverged = 0usize;
    let same = |a: &DVector<f64>, b: &DVector<f64>| (a - b).amax() <= 1e-6 * (1.0 + b.amax());
    for (w0, x0, dir) in starts {
        // Skip a start whose corrected orbit is already on a traced branch.
        let k0 = if dir == Direction::Increasing { 0 } else { ws.len() - 1 };
        let cache: RefCell<Option<(DVector<f64>, f64, Period)>> = RefCell::new(None);
        let eval = |u: &DVector<f64>, l: f64| -> Option<Period> {
            if let Some((cu, cl, p)) = cache.borrow().as_ref() {
                if cu == u && *cl == l {
                    return Some(p.clone());
                }
            }
            let p = lp.period_with(u, l, false, (RTOL_CONT, ATOL_CONT)).ok()?;
            *cache.borrow_mut() = Some((u.clone(), l, p.clone()));
            Some(p)
        };
        let nn = lp.n();
        let nan = || DVector::from_element(nn, f64::NAN);
        let mut f = |u: &DVector<f64>, l: f64| eval(u, l).map_or_else(nan, |p| &p.x - u);
        let mut jac = |u: &DVector<f64>, l: f64| match eval(u, l) {
            Some(p) => {
                let mut j = DMatrix::zeros(nn, nn + 1);
                j.view_mut((0, 0), (nn, nn)).copy_from(&(&p.m - DMatrix::identity(nn, nn)));
                j.set_column(nn, &p.dl);
                j
            }
            None => DMatrix::from_element(nn, nn + 1, f64::NAN),
        };
        let mut tests = |u: &DVector<f64>, l: f64| {
            vec![eval(u, l).map_or(f64::NAN, |p| (&p.m + DMatrix::identity(nn, nn)).determinant())]
        };
        let mut sys = FnSystem::new(nn, &mut f).with_jacobian(&mut jac).with_tests(1, &mut tests);
        let scale = 1.0 + x0.amax();
        let copts = ContOptions {
            lambda_range: (lo - 1e-12, hi + 1e-12),
            direction: dir,
            initial_step: 0.02 * scale,
            max_step: 0.1 * scale,
            max_steps: 4000,
            tolerance: 1e-10,
            domain: Some(vec![(-1e6 * scale, 1e6 * scale); nn]),
            ..ContOptions::default()
        };
        let br = match continue_curve(&mut sys, &x0, w0.ln(), &copts) {
            Ok(b) => b,
            Err(err) => {
                out.warnings
                    .push(format!("the exact branch from the solution at w = {w0:.6} could not be continued: {err}"));
                continue;
            }
        };
        drop(sys);
        if let Some(first) = br.points.first() {
            if found[k0].iter().any(|(x, _)| same(x, &first.u)) {
                continue;
            }
        }
        // The orbit at every grid frequency the branch passes: Newton at fixed lambda from the
        // branch's points interpolated to it.
        for seg in br.points.windows(2) {
            let (pa, pb) = (&seg[0], &seg[1]);
            let (la, lb) = (pa.lambda, pb.lambda);
            let (l0, l1) = if la <= lb { (la, lb) } else { (lb, la) };
            let first = targets.partition_point(|t| *t < l0);
            let last = targets.partition_point(|t| *t <= l1);
            for k in first..last {
                let lt = targets[k];
                let th = if lb == la { 0.5 } else { (lt - la) / (lb - la) };
                let guess = &pa.u + (&pb.u - &pa.u) * th;
                let Some(u) = newton_at(&lp, &guess, lt) else {
                    unconverged += 1;
                    continue;
                };
                if found[k].iter().any(|(x, _)| same(x, &u)) {
                    continue;
                }
                let Ok(p) = lp.period(&u, lt, true) else { continue };
                let floquet = eigenvalues(&p.m).unwrap_or_default();
                let stable = !floquet.is_empty() && floquet.iter().all(|m| m.norm() < 1.0);
                let orbit = ForcedOrbit {
                    frequency: ws[k],
                    amplitude: lp.amplitude(&p.steps),
                    fundamental_amplitude: p.fundamental,
                    stable,
                    floquet,
                    period_multiple: 1,
                    initial_state: u.as_slice().to_vec(),
                };
                found[k].push((u, orbit));
            }
        }
        for fo in &br.folds {
            let lf = fo.point.lambda;
            let wf = lf.exp();
            if folds.iter().any(|j| (j.frequency / wf - 1.0).abs() < 1e-9) {
                continue;
            }
            // The side where the two branches exist: the neighbouring points of the branch.
            let near: Vec<f64> =
                br.points.iter().filter(|p| (p.arclength - fo.point.arclength).abs() < 0.5).map(|p| p.lambda).collect();
            let below = near.iter().filter(|l| **l < lf).count() >= near.iter().filter(|l| **l > lf).count();
            let sweep = if below { Sweep::Increasing } else { Sweep::Decreasing };
            match lp.period(&fo.point.u, lf, true) {
                Ok(p) => {
                    let mu = eigenvalues(&p.m).unwrap_or_default();
                    let d1 = mu.iter().map(|m| (m - 1.0).norm()).fold(f64::INFINITY, f64::min);
                    if !(d1 < 1e-5) {
                        out.warnings.push(format!(
                            "the fold of the exact branch at w = {wf:.9} has no Floquet multiplier at +1 (nearest at distance {d1:.1e}): the fold is not confirmed"
                        ));
                    }
                    folds.push(ExactJump {
                        frequency: wf,
                        sweep,
                        amplitude: lp.amplitude(&p.steps),
                        initial_state: fo.point.u.as_slice().to_vec(),
                    });
                }
                Err(err) => out.warnings.push(format!("the exact fold at w = {wf:.9} could not be measured: {err}")),
            }
            if !fo.located {
                out.warnings.push(format!("the exact fold near w = {wf:.9} was not located to full accuracy"));
            }
        }
        for ev in &br.events {
            let wf = ev.point.lambda.exp();
            let stable_after = lp
                .period(&ev.point.u, ev.point.lambda + 1e-6, false)
                .ok()
                .and_then(|p| eigenvalues(&p.m))
                .is_some_and(|m| m.iter().all(|z| z.norm() < 1.0));
            out.subharmonics.push(Subharmonic { frequency: wf, period_multiple: 2, stable: stable_after });
        }
        if br.stop.is_exhausted() {
            out.warnings.push(format!("the exact branch from w = {w0:.6} ended on a budget ({:?})", br.stop));
        }
    }
    if unconverged > 0 {
        out.warnings.push(format!("{unconverged} grid point(s) of the exact branches did not converge (Newton at fixed frequency) and are missing"));
    }
    folds.sort_by(|a, b| a.frequency.total_cmp(&b.frequency));
    out.jumps = folds;
    out.subharmonics.sort_by(|a, b| a.frequency.total_cmp(&b.frequency));
    for v in found {
        let mut v: Vec<ForcedOrbit> = v.into_iter().map(|(_, o)| o).collect();
        v.sort_by(|a, b| a.amplitude.total_cmp(&b.amplitude));
        out.orbits.extend(v);
    }
    // Falsifier: the describing function and the exact branches should agree on how many
    // folds there are; say so when they do not.
    if out.jumps.len() != df.jumps.len() {
        out.warnings.push(format!(
            "the exact branches have {} fold(s), the describing function {}",
            out.jumps.len(),
            df.jumps.len()
        ));
    }
    out
}

/// $KG$ (dead time kept).
fn scaled(g: &Tf, k: f64) -> Option<Tf> {
    let t = Tf::from_polys(g.num().scale(k), g.den().clone()).ok()?;
    if g.delay() > 0.0 {
        t.with_delay(g.delay()).ok()
    } else {
        Some(t)
    }
}

/// The exact orbits of the loop $KG$: each describing-function cycle's continuation
/// ([`lure_orbit::continue_prediction_within_budget`], as `lure analyze` pairs them) and the
/// orbits Newton's method finds from each of `guesses` (orbits at a neighbouring gain),
/// duplicates removed, ascending amplitude.
fn orbits_at(g: &Tf, e: &Element, k: f64, guesses: &[GainOrbit]) -> Vec<GainOrbit> {
    let Some(gk) = scaled(g, k) else { return Vec::new() };
    let mut out: Vec<GainOrbit> = Vec::new();
    let push = |o: &lure_orbit::ExactOrbit, out: &mut Vec<GainOrbit>| {
        let c = GainOrbit { amplitude: o.orbit.amplitude, frequency: o.orbit.frequency, stable: o.orbit.stable };
        if !out
            .iter()
            .any(|d| (d.amplitude / c.amplitude - 1.0).abs() < 1e-6 && (d.frequency / c.frequency - 1.0).abs() < 1e-6)
        {
            out.push(c);
        }
    };
    if let Ok(p) = lure_descfn::predict(&gk, e) {
        let preds: Vec<Predicted> = p
            .limit_cycles
            .iter()
            .map(|lc| Predicted {
                amplitude: lc.amplitude,
                frequency: lc.frequency,
                n: lc.n,
                bias: lc.bias,
                stable: lc.stable,
            })
            .collect();
        for i in 0..preds.len() {
            if let Ok(Continuation::Paired(o)) = lure_orbit::continue_prediction_within_budget(&gk, e, &preds, i) {
                push(&o, &mut out);
            }
        }
    }
    // The neighbour's orbits as predictions: each paired (same stability type) by
    // the same strategies (Newton from the quasi-linear state, the relay's exact switching
    // conditions, harmonic balance).
    let preds: Vec<Predicted> = guesses
        .iter()
        .filter_map(|gs| {
            let n = lure_descfn::describing_function(e, gs.amplitude, lure_descfn::default_method(e)).ok()?;
            Some(Predicted { amplitude: gs.amplitude, frequency: gs.frequency, n, bias: 0.0, stable: gs.stable })
        })
        .collect();
    for p in &preds {
        // One at a time, so that no other guess is "nearer" to the orbit it finds.
        if let Ok(Continuation::Paired(o)) =
            lure_orbit::continue_prediction_within_budget(&gk, e, std::slice::from_ref(p), 0)
        {
            push(&o, &mut out);
        }
    }
    out.sort_by(|a, b| a.amplitude.total_cmp(&b.amplitude));
    out
}

/// Bisection steps at most for an exact fold.
const FOLD_BISECTIONS: usize = 40;

/// The exact autonomous orbits continuing the describing-function cycles of `df` at every grid
/// gain, the exact folds, or why they were not computed.
///
/// At each grid gain the cycles of $KG$ are paired with their exact orbits (as `lure analyze`
/// does); where the count differs between neighbouring gains, the orbits of the side with more
/// are continued to the other (natural-parameter continuation: Newton from the neighbour's
/// orbit), and a count that still differs is a fold, located by bisection in $K$ (geometric
/// midpoints, at most 40 steps, to a relative width $10^{-7}$) on the number of orbits found
/// from the side with more. Near the fold Newton's method itself degrades (the two orbits
/// coalesce), so the located gain lies where the orbits are still found: on the side of their
/// existence, within the bracket reported as `gain_error` plus that loss.
pub fn exact_gain_branches(
    g: &Tf,
    e: &Element,
    df: &lure_descfn::GainBranches,
) -> (Vec<ExactGainPoint>, Vec<ExactFold>, Option<String>) {
    use rayon::prelude::*;
    if e.has_memory() && !matches!(e.kind(), lure_nonlinearities::Kind::Relay) && !g.is_rational() {
        return (Vec::new(), Vec::new(), Some("element with memory and dead time: exact orbits not computed".into()));
    }
    let gains: Vec<f64> = df.df.iter().map(|p| p.gain).collect();
    let mut pts: Vec<ExactGainPoint> =
        gains.par_iter().map(|&k| ExactGainPoint { gain: k, orbits: orbits_at(g, e, k, &[]) }).collect();
    // Continue orbits into neighbours that have fewer (both directions, once each).
    for i in 0..pts.len().saturating_sub(1) {
        if pts[i].orbits.len() > pts[i + 1].orbits.len() {
            let guesses = pts[i].orbits.clone();
            pts[i + 1].orbits = orbits_at(g, e, pts[i + 1].gain, &guesses);
        }
    }
    for i in (0..pts.len().saturating_sub(1)).rev() {
        if pts[i + 1].orbits.len() > pts[i].orbits.len() {
            let guesses = pts[i + 1].orbits.clone();
            let mut merged = orbits_at(g, e, pts[i].gain, &guesses);
            for o in &pts[i].orbits {
                if !merged.iter().any(|d| (d.amplitude / o.amplitude - 1.0).abs() < 1e-6) {
                    merged.push(*o);
                }
            }
            merged.sort_by(|a, b| a.amplitude.total_cmp(&b.amplitude));
            pts[i].orbits = merged;
        }
    }
    let mut folds = Vec::new();
    for i in 0..pts.len().saturating_sub(1) {
        let (a, b) = (&pts[i], &pts[i + 1]);
        if a.orbits.len() == b.orbits.len() {
            continue;
        }
        let more_low = a.orbits.len() > b.orbits.len();
        let (mut k_more, mut k_less) = if more_low { (a.gain, b.gain) } else { (b.gain, a.gain) };
        let mut orbits_more = if more_low { a.orbits.clone() } else { b.orbits.clone() };
        let n_more = orbits_more.len();
        for _ in 0..FOLD_BISECTIONS {
            if (k_more - k_less).abs() <= 1e-7 * k_more.abs().max(k_less.abs()) {
                break;
            }
            let mid = (k_more * k_less).sqrt();
            let o = orbits_at(g, e, mid, &orbits_more);
            if o.len() >= n_more {
                k_more = mid;
                orbits_more = o;
            } else {
                k_less = mid;
            }
        }
        // The pair born there: the two orbits closest in amplitude.
        let amplitude = orbits_more
            .windows(2)
            .min_by(|p, q| (p[1].amplitude - p[0].amplitude).total_cmp(&(q[1].amplitude - q[0].amplitude)))
            .map_or_else(
                || orbits_more.first().map_or(f64::NAN, |o| o.amplitude),
                |w| 0.5 * (w[0].amplitude + w[1].amplitude),
            );
        if amplitude.is_finite() {
            folds.push(ExactFold {
                gain: 0.5 * (k_more + k_less),
                gain_error: 0.5 * (k_more - k_less).abs(),
                amplitude,
            });
        }
    }
    (pts, folds, None)
}
