//! Exact periodic orbits of the Lur'e loop by shooting on a Poincaré section, and their
//! pairing with describing-function predictions.
//!
//! The section is $\Sigma = \{x : e(x) = \bar e\}$ crossed upwards ($\bar e$ the predicted
//! bias of $e$, 0 for an odd element), parametrised by an orthonormal basis $N$ of the
//! hyperplane $Cx = r - \bar e$: $x = x_p + Nz$. The return map
//! $\Phi(z) = N^T(\Pi(x_p + Nz) - x_p)$, with $\Pi$ the hybrid flow (switches located as events)
//! to the next upward crossing, is solved for $\Phi(z) = z$ by Newton's method with a
//! finite-difference Jacobian. The Jacobian of $\Phi$ at the fixed point is the Poincaré map's
//! linearisation: its eigenvalues are the orbit's nontrivial Floquet multipliers (the
//! saltation matrices of the switches are included implicitly, because each perturbed return
//! is computed with its own switching instants; Parker & Chua, *Practical Numerical Algorithms
//! for Chaotic Systems*, 1989, §3). The orbit is stable when all have modulus < 1. Newton's
//! method converges to an unstable orbit as readily as to a stable one.
//!
//! **Scale.** The flow is integrated for $\tilde G(s) = G(2^p s)$ with $2^p$ the power of two
//! nearest the predicted frequency (time measured in periods, exactly: powers of two), and the
//! absolute tolerances, finite-difference steps and divergence bound are relative to the size
//! of the predicted orbit's state, so an orbit at $10^{-9}$ or $10^{12}$, at $10^{-6}$ or
//! $10^{6}$ rad/s, is computed like one at 1.
//!
//! **Measures.** On the converged orbit every accepted step's dense output is examined: the
//! extrema of $e$ are located as the roots of $\dot e = -C(Ax + Bu)$ (bisection on the
//! interpolated state) and at the step ends (switches, where $\dot e$ may jump), so the
//! amplitude (half the peak-to-peak of $e$) is not limited by sampling; the bias (mean of $e$)
//! and the first Fourier harmonic are integrated by 8-point Gauss–Legendre on each step, where
//! the integrand is smooth. **Accuracy:** the orbit is solved at the integration tolerance
//! $10^{-13}$ and again at $10^{-12}$; the differences of the measures, with a floor of $10^{-12}$
//! relative and the Newton residual carried through $(I - J)^{-1}$, are reported as their error
//! estimates (conservative: the error of the looser solution).
//!
//! **Pairing** ([`continue_prediction`]). An exact orbit belongs to a predicted cycle only if it is
//! that prediction's continuation: the same stability type, amplitude and frequency within a
//! factor of 2 (and the bias within half the amplitude), no other prediction closer, and — the
//! falsifier of an isolated orbit — no nontrivial multiplier within $10^{-4}$ of 1. Newton's
//! method is started from the describing-function state; if what it finds does not pair, from
//! the exact switching conditions of a relay, from a harmonic balance continued from the
//! prediction, and from the prediction scaled in amplitude and frequency. When nothing pairs the
//! reason is reported instead of an orbit.

use crate::dopri::{integrate, Crossing, Options, Stop};
use crate::error::SimError;
use crate::lure_loop::{maybe_slide, switch, GuardKind, Loop, Mode};
use lure_lti::{Poly, Tf};
use lure_nonlinearities::Element;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

/// A periodic orbit of the loop.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicOrbit {
    /// Period $T$, s.
    pub period: f64,
    /// $2\pi/T$.
    pub frequency: f64,
    /// Half the peak-to-peak of $e$ over one period.
    pub amplitude: f64,
    /// Amplitude of the first Fourier harmonic of $e$.
    pub fundamental_amplitude: f64,
    /// Nontrivial Floquet multipliers (eigenvalues of the Poincaré map's Jacobian).
    pub floquet: Vec<Complex64>,
    /// All multipliers inside the unit circle.
    pub stable: bool,
    /// The plant state where the orbit crosses the section upwards (controllable canonical
    /// form of the plant).
    pub state: Vec<f64>,
    /// Newton's final residual $\|\Phi(z) - z\|$.
    pub residual: f64,
}

/// Estimated absolute errors of an orbit's measures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitErrors {
    /// Of the amplitude.
    pub amplitude: f64,
    /// Of the fundamental amplitude.
    pub fundamental: f64,
    /// Of the frequency.
    pub frequency: f64,
    /// Of the bias.
    pub bias: f64,
    /// Of the Floquet multipliers (the largest distance; 0 when there are none).
    pub floquet: f64,
}

/// An exact orbit with what was measured on it beyond [`PeriodicOrbit`].
#[derive(Debug, Clone, PartialEq)]
pub struct ExactOrbit {
    /// The orbit.
    pub orbit: PeriodicOrbit,
    /// The mean of $e$ over a period (`None` where not measured).
    pub bias: Option<f64>,
    /// Error estimates (`None`: not estimated, e.g. an orbit measured on a simulation).
    pub errors: Option<OrbitErrors>,
    /// How it was found.
    pub method: &'static str,
}

/// A predicted cycle, as the pairing sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Predicted {
    /// Amplitude $A$ of the sinusoidal part of $e$.
    pub amplitude: f64,
    /// Frequency, rad/s.
    pub frequency: f64,
    /// The describing function there.
    pub n: Complex64,
    /// The bias $B$ of $e$.
    pub bias: f64,
    /// The predicted stability.
    pub stable: bool,
}

/// Most exact orbits computed for one analysis: the predictions beyond (a loop with a long dead
/// time predicts one cycle per phase crossing, hundreds for a dead time of 1000 s) are
/// reported without one, with [`budget_note`] as the reason, so that the work stays bounded.
pub const MAX_EXACT_ORBITS: usize = 16;

/// Longest dead time, in periods of the cycle, for which an exact delay orbit is computed: the
/// method of steps and the stability run integrate the orbit's past over the whole delay.
pub const MAX_DELAY_PERIODS: f64 = 64.0;

/// The reason given for a prediction beyond [`MAX_EXACT_ORBITS`] (`total` predictions).
pub fn budget_note(total: usize) -> String {
    format!(
        "not computed: the exact orbits of the first {MAX_EXACT_ORBITS} of the {total} predicted cycles (in ascending amplitude) are computed, a work budget"
    )
}

/// The exact orbit of prediction `i`, or [`budget_note`] beyond [`MAX_EXACT_ORBITS`].
///
/// # Errors
/// As [`continue_prediction`].
pub fn continue_prediction_within_budget(
    g: &Tf,
    e: &Element,
    preds: &[Predicted],
    i: usize,
) -> Result<Continuation, SimError> {
    if i >= MAX_EXACT_ORBITS {
        return Ok(Continuation::Missing(budget_note(preds.len())));
    }
    if let Some(p) = preds.get(i) {
        let period = std::f64::consts::TAU / p.frequency;
        let ratio = g.delay() / period;
        if ratio > MAX_DELAY_PERIODS {
            return Ok(Continuation::Missing(format!(
                "not computed: the dead time is {ratio:.0} periods of this cycle, more than the budget of {MAX_DELAY_PERIODS:.0} (the delay-orbit solvers integrate the orbit's whole past)"
            )));
        }
    }
    continue_prediction(g, e, preds, i)
}

/// The exact orbit of one prediction, or why there is none.
#[derive(Debug, Clone, PartialEq)]
pub enum Continuation {
    /// The orbit that continues the prediction.
    Paired(ExactOrbit),
    /// No orbit pairs with the prediction: the reason.
    Missing(String),
}

struct Flow<'a> {
    lp: Loop<'a>,
    level: f64,
    /// For backlash $(K, c)$: the section is the input's reversal at its minimum (contact-down
    /// to hold), where the held output $K(e + c)$ is a function of the plant state.
    backlash: Option<(f64, f64)>,
}

/// One return: state and time at the next upward crossing of $e = \bar e$.
struct Return {
    x: Vec<f64>,
    t: f64,
}

use crate::harmonic::GL8;

/// What the measuring run collects: the extreme values of $e$ and the quadrature nodes.
#[derive(Debug)]
struct Recorder {
    lo: f64,
    hi: f64,
    /// $(t, w, e)$: Gauss–Legendre node, weight (times the half-step) and $e$.
    nodes: Vec<(f64, f64, f64)>,
}

impl Recorder {
    fn new() -> Self {
        Recorder { lo: f64::INFINITY, hi: f64::NEG_INFINITY, nodes: Vec::new() }
    }

    fn push(&mut self, v: f64) {
        self.lo = self.lo.min(v);
        self.hi = self.hi.max(v);
    }
}

impl Flow<'_> {
    /// Section mode: the element state just below the section, approached from below.
    fn section_mode(&self, x: &[f64]) -> Mode {
        let e = self.lp.err(x);
        if let Some((k, c)) = self.backlash {
            return Mode::Memory(lure_nonlinearities::State::Backlash { y: k * (e + c), mode: 0 });
        }
        if self.lp.e.has_memory() {
            // Coming up from the negative half-wave: the state just below the section (a
            // two-level relay is still at -M there).
            Mode::Memory(self.lp.e.initial_state(e - (e.abs() + 1.0) * 1e-12 - 1e-300))
        } else {
            Mode::Region(self.lp.region_of(e, true))
        }
    }

    /// Integrates the hybrid flow from `x` for at least `t_min`, then to the next upward
    /// crossing of the section, within `t_max`; feeds `rec` when given.
    fn run(
        &self,
        ode: &Options,
        x0: &[f64],
        (t_min, t_max): (f64, f64),
        mut rec: Option<&mut Recorder>,
    ) -> Result<Option<Return>, SimError> {
        let mut mode = maybe_slide(&self.lp, self.section_mode(x0), x0);
        let mut x = x0.to_vec();
        let mut t = 0.0;
        let mut switches = 0usize;
        let mut armed = false;
        loop {
            if switches > 10_000 {
                return Err(SimError::Zeno { time: t, count: switches, window: t });
            }
            let (t_stop, with_section) = if armed { (t_max, self.backlash.is_none()) } else { (t_min, false) };
            // The section guard comes first, so that it wins a tie with a switching guard on the
            // same surface (an ideal relay switches exactly on the section).
            let mut spec = Vec::new();
            if with_section {
                spec.push((GuardKind::Level(self.level), Crossing::Rising));
            }
            spec.extend(self.lp.guard_spec(&mode));
            let offset = usize::from(with_section);
            let dirs: Vec<Crossing> = spec.iter().map(|s| s.1).collect();
            let m = mode;
            let lp = &self.lp;
            let level = self.level;
            let out = {
                let mut on_step = |step: &crate::dopri::Step| {
                    if let Some(r) = rec.as_deref_mut() {
                        record_step(lp, &m, step, r);
                    }
                };
                integrate(
                    &mut |_, xx, dx| lp.rhs(&m, xx, dx),
                    t,
                    &x,
                    t_stop,
                    ode,
                    &dirs,
                    &mut |_, xx, gv| {
                        for (k, s) in spec.iter().enumerate() {
                            gv[k] = if k >= offset { lp.guard_value(&s.0, &m, xx) } else { lp.err(xx) - level };
                        }
                    },
                    &mut on_step,
                )?
            };
            t = out.t;
            x = out.x;
            match out.stop {
                Stop::End => {
                    if armed {
                        return Ok(None);
                    }
                    armed = true;
                }
                Stop::Event { index, .. } => {
                    let backlash_return = armed
                        && self.backlash.is_some()
                        && spec[index].0 == GuardKind::Reversal
                        && matches!(mode, Mode::Memory(lure_nonlinearities::State::Backlash { mode: -1, .. }));
                    if (with_section && index == 0) || backlash_return {
                        return Ok(Some(Return { x, t }));
                    }
                    mode = maybe_slide(&self.lp, switch(&self.lp, mode, spec[index].0, &x), &x);
                    switches += 1;
                }
            }
        }
    }
}

/// One accepted step into the recorder: $e$ at its ends and at the roots of $\dot e$ inside
/// it, and the Gauss–Legendre nodes of its $e$.
fn record_step(lp: &Loop<'_>, m: &Mode, step: &crate::dopri::Step, r: &mut Recorder) {
    let n = step.r_len();
    let mut xs = vec![0.0; n];
    let (t0, t1) = (step.t0, step.t1);
    if !(t1 > t0) {
        return;
    }
    let e_at = |t: f64, xs: &mut Vec<f64>| {
        step.eval(t, xs);
        lp.err(xs)
    };
    r.push(e_at(t0, &mut xs));
    r.push(e_at(t1, &mut xs));
    let h = 0.5 * (t1 - t0);
    let mid = 0.5 * (t0 + t1);
    for (x, w) in GL8 {
        let t = mid + h * x;
        let v = e_at(t, &mut xs);
        r.nodes.push((t, w * h, v));
    }
    // Roots of edot: sign changes over five sub-intervals, each bisected.
    let edot = |t: f64, xs: &mut Vec<f64>| {
        step.eval(t, xs);
        lp.edot(xs, lp.u(m, xs))
    };
    let k = 5;
    let mut prev = (t0, edot(t0, &mut xs));
    for i in 1..=k {
        let t = t0 + (t1 - t0) * i as f64 / k as f64;
        let v = edot(t, &mut xs);
        if prev.1 != 0.0 && v != 0.0 && (prev.1 < 0.0) != (v < 0.0) {
            let (mut a, mut b) = (prev.0, t);
            let sa = prev.1 < 0.0;
            for _ in 0..60 {
                let c = 0.5 * (a + b);
                if c <= a || c >= b {
                    break;
                }
                if (edot(c, &mut xs) < 0.0) == sa {
                    a = c;
                } else {
                    b = c;
                }
            }
            r.push(e_at(0.5 * (a + b), &mut xs));
        } else if v == 0.0 {
            r.push(e_at(t, &mut xs));
        }
        prev = (t, v);
    }
}

/// Orthonormal basis of the hyperplane $\{x : c^Tx = 0\}$ and the particular point $x_p$ with
/// $c^Tx_p = $ `rhs`.
fn section_basis(c: &[f64], rhs: f64) -> (DVector<f64>, DMatrix<f64>) {
    let n = c.len();
    let cv = DVector::from_column_slice(c);
    let c2 = cv.norm_squared();
    let xp = &cv * (rhs / c2);
    // Householder-free: QR of [c, I] gives an orthonormal basis whose last n-1 columns span c-perp.
    let mut m = DMatrix::<f64>::identity(n, n);
    m.set_column(0, &cv);
    let q = m.qr().q();
    let basis = q.columns(1, n - 1).into_owned();
    (xp, basis)
}

/// $G(2^p s)$ for a rational plant (coefficients scaled by powers of two: exact).
fn time_scaled(g: &Tf, p: i32) -> Result<Tf, SimError> {
    let n = g.order() as i32;
    let scaled = |q: &Poly| {
        Poly::from_ascending(q.coeffs().iter().enumerate().map(|(k, v)| v * 2f64.powi(p * (k as i32 - n))).collect())
    };
    Tf::from_polys(scaled(g.num()), scaled(g.den())).map_err(|err| SimError::Plant(err.to_string()))
}

/// The shooting problem of one loop at one time scale.
struct Shooter<'a> {
    flow: Flow<'a>,
    /// The integration options of the main solution.
    ode: Options,
    /// $2^p$: time of the normalised loop is $2^p t$.
    w0: f64,
    p: i32,
    order: usize,
    xp: DVector<f64>,
    basis: DMatrix<f64>,
    /// The size of the orbit's state (for tolerances and steps).
    size: f64,
    /// The largest $|e|$ whose breakpoints are kept.
    reach: f64,
}

/// A converged fixed point of the return map.
struct Shot {
    z: DVector<f64>,
    period: f64,
    jac: DMatrix<f64>,
    residual: f64,
}

/// What the measuring run gives, in the normalised time.
#[derive(Debug, Clone, Copy)]
struct Measures {
    period: f64,
    amplitude: f64,
    fundamental: f64,
    bias: f64,
}

impl<'a> Shooter<'a> {
    /// The shooter for the loop $(G, f)$ with the section at `level`, its time normalised by the
    /// power of two nearest `frequency`, its tolerances set for a state of size `size`.
    fn new(
        g: &Tf,
        e: &'a Element,
        frequency: f64,
        level: f64,
        (size, reach): (f64, f64),
    ) -> Result<Option<Self>, SimError> {
        let p = frequency.log2().round().clamp(-1000.0, 1000.0) as i32;
        let gt = time_scaled(g, p)?;
        // The loop with only the breakpoints within reach of the orbit (a quantiser has a
        // million): the measured orbit is rejected if its input leaves that range.
        if gt.relative_degree() == 0 {
            return Err(SimError::Plant("the plant is biproper (direct feed-through): the loop u = f(r - y) would be algebraic; use a strictly proper plant".into()));
        }
        let ss = gt.to_state_space().map_err(|err| SimError::Plant(err.to_string()))?;
        let bps = if e.has_memory() { Vec::new() } else { e.breakpoints(reach) };
        let size = size.max(f64::MIN_POSITIVE);
        // Canonical coordinates (no balancing: D = I); equality with a breakpoint is judged
        // relative to the orbit's own size.
        let n = ss.order();
        let lp = Loop { ss, e, bps, r: 0.0, scale: size, d: vec![1.0; n] };
        let nx = lp.ss.order();
        if nx == 0 {
            return Ok(None);
        }
        let ode = Options { rtol: 1e-13, atol: 1e-15 * size, divergence_bound: 1e8 * size, ..Default::default() };
        let backlash = match *e {
            Element::Backlash { slope, gap } if gap > 0.0 => Some((slope, gap / 2.0)),
            _ => None,
        };
        let flow = Flow { lp, level, backlash };
        let c: Vec<f64> = flow.lp.ss.c.iter().copied().collect();
        let (xp, basis) = match backlash {
            None => section_basis(&c, -level),
            Some((k, half)) => {
                // e at its minimum. With the contact-down output u = K(e + c),
                // de/dt = -C(Ax + Bu) = 0 is the hyperplane (-CA + K CB C) x = K CB c.
                let ss = &flow.lp.ss;
                let cb: f64 = (0..nx).map(|i| ss.c[i] * ss.b[i]).sum();
                let ca = &ss.c * &ss.a;
                let normal: Vec<f64> = (0..nx).map(|j| -ca[j] + k * cb * ss.c[j]).collect();
                section_basis(&normal, k * cb * half)
            }
        };
        Ok(Some(Shooter { flow, ode, w0: 2f64.powi(p), p, order: nx, xp, basis, size, reach }))
    }

    /// A state of the original plant in the normalised realisation ($\tilde x_k = 2^{p(n-k)}x_k$)
    /// and back.
    fn to_normalised(&self, x: &[f64]) -> Vec<f64> {
        let n = self.order as i32;
        x.iter().enumerate().map(|(k, v)| v * 2f64.powi(self.p * (n - k as i32))).collect()
    }

    fn to_original(&self, x: &[f64]) -> Vec<f64> {
        let n = self.order as i32;
        x.iter().enumerate().map(|(k, v)| v * 2f64.powi(-self.p * (n - k as i32))).collect()
    }

    fn point(&self, z: &DVector<f64>) -> Vec<f64> {
        (&self.xp + &self.basis * z).iter().copied().collect()
    }

    fn coordinates(&self, x: &[f64]) -> DVector<f64> {
        self.basis.transpose() * (DVector::from_column_slice(x) - &self.xp)
    }

    /// The return map $\Phi(z)$ and the return time.
    /// `period` is the current estimate (the return is looked for after half of it), `bound`
    /// the largest return time accepted.
    fn phi(
        &self,
        ode: &Options,
        z: &DVector<f64>,
        (period, bound): (f64, f64),
    ) -> Result<Option<(DVector<f64>, f64)>, SimError> {
        let x = self.point(z);
        match self.flow.run(ode, &x, (0.5 * period, bound), None) {
            Ok(None) => Ok(None),
            Ok(Some(r)) => Ok(Some((self.coordinates(&r.x), r.t))),
            // A trial point far from the orbit may leave along a divergent or endless path:
            // no return.
            Err(SimError::Diverged { .. } | SimError::TooManySteps { .. } | SimError::StepSizeTooSmall { .. }) => {
                Ok(None)
            }
            Err(err) => Err(err),
        }
    }

    /// Newton's method on $\Phi(z) = z$ from `z` (at most `iterations` steps).
    fn solve(
        &self,
        ode: &Options,
        mut z: DVector<f64>,
        mut period: f64,
        iterations: usize,
    ) -> Result<Option<Shot>, SimError> {
        // Returns later than three times the first estimate are not this orbit's.
        let bound = 3.0 * period;
        let dim = self.order - 1;
        let mut jac = DMatrix::<f64>::identity(dim, dim);
        let tol = 1e-12 * self.size;
        let mut last: Option<Shot> = None;
        for _ in 0..iterations {
            let Some((pz, t)) = self.phi(ode, &z, (period, bound))? else { return Ok(None) };
            period = t;
            let f = &pz - &z;
            let residual = f.norm();
            // Jacobian of Phi by central differences, steps relative to the orbit's size.
            for k in 0..dim {
                let h = 1e-6 * self.size;
                let mut zp = z.clone();
                let mut zm = z.clone();
                zp[k] += h;
                zm[k] -= h;
                let (Some((fp, _)), Some((fm, _))) =
                    (self.phi(ode, &zp, (period, bound))?, self.phi(ode, &zm, (period, bound))?)
                else {
                    return Ok(None);
                };
                jac.set_column(k, &((fp - fm) / (2.0 * h)));
            }
            if residual <= tol {
                return Ok(Some(Shot { z, period, jac, residual }));
            }
            if residual <= 1e3 * tol {
                last = Some(Shot { z: z.clone(), period, jac: jac.clone(), residual });
            }
            let Some(step) = (&jac - DMatrix::identity(dim, dim)).lu().solve(&(-&f)) else { return Ok(None) };
            // Damped update.
            let mut lam = 1.0;
            let mut accepted = false;
            for _ in 0..12 {
                let zn = &z + &step * lam;
                if let Some((pzn, _)) = self.phi(ode, &zn, (period, bound))? {
                    if (&pzn - &zn).norm() < residual {
                        z = zn;
                        accepted = true;
                        break;
                    }
                }
                lam *= 0.5;
            }
            if !accepted {
                // At the noise level of the integration the residual stops falling: converged.
                return Ok((residual <= 1e3 * tol).then_some(Shot { z, period, jac, residual }));
            }
        }
        // Out of iterations while creeping at the noise level: the last point there.
        Ok(last)
    }

    /// The measuring run on a converged orbit.
    fn measure(&self, ode: &Options, shot: &Shot) -> Result<Option<Measures>, SimError> {
        let x = self.point(&shot.z);
        let mut rec = Recorder::new();
        let Some(ret) = self.flow.run(ode, &x, (0.5 * shot.period, 2.0 * shot.period), Some(&mut rec))? else {
            return Ok(None);
        };
        if !(rec.lo >= -self.reach && rec.hi <= self.reach) {
            return Ok(None);
        }
        let period = ret.t;
        let w = 2.0 * std::f64::consts::PI / period;
        let (mut a1, mut b1, mut mean) = (0.0, 0.0, 0.0);
        for &(t, wt, e) in &rec.nodes {
            a1 += wt * e * (w * t).cos();
            b1 += wt * e * (w * t).sin();
            mean += wt * e;
        }
        Ok(Some(Measures {
            period,
            amplitude: 0.5 * (rec.hi - rec.lo),
            fundamental: 2.0 / period * a1.hypot(b1),
            bias: mean / period,
        }))
    }

    /// The orbit from the normalised state `x0` (a guess) and period guess (normalised time),
    /// with its error estimates.
    fn orbit(&self, x0: &[f64], period_guess: f64) -> Result<Option<ExactOrbit>, SimError> {
        let z0 = self.coordinates(x0);
        let Some(shot) = self.solve(&self.ode, z0, period_guess, 40)? else { return Ok(None) };
        let Some(m) = self.measure(&self.ode, &shot)? else { return Ok(None) };
        let dim = self.order - 1;
        let floquet: Vec<Complex64> = if dim == 0 {
            Vec::new()
        } else {
            lure_lti::schur::eigenvalues_of(&shot.jac)
                .map_err(|_| SimError::Orbit("eigenvalues of the monodromy did not converge".into()))?
        };
        let stable = floquet.iter().all(|m| m.norm() < 1.0);
        // The same orbit at a looser tolerance: the differences bound the errors.
        let loose = Options { rtol: 1e-12, atol: 1e-14 * self.size, ..self.ode };
        let checked = match self.solve(&loose, shot.z.clone(), shot.period, 6)? {
            Some(s) => self.measure(&loose, &s)?.map(|m| (m, s)),
            None => None,
        };
        // The Newton residual, carried to the fixed point.
        let carry = (&shot.jac - DMatrix::identity(dim, dim))
            .lu()
            .solve(&DVector::from_element(dim, shot.residual / (dim.max(1) as f64).sqrt()))
            .map_or(shot.residual, |v| v.norm());
        let errors = checked.map(|(c, cs)| {
            let rel = carry / self.size;
            let err = |a: f64, b: f64, scale: f64| (a - b).abs() + 1e-12 * scale.abs() + rel * scale.abs();
            // Each multiplier against the nearest of the looser solution's (the finite-difference
            // steps are 1e-6 of the orbit's size, so at least 1e-9).
            let other = if dim == 0 { Ok(Vec::new()) } else { lure_lti::schur::eigenvalues_of(&cs.jac) };
            let floquet_err = match other {
                Ok(o) if o.len() == floquet.len() => floquet
                    .iter()
                    .map(|m| o.iter().map(|q| (m - q).norm()).fold(f64::INFINITY, f64::min))
                    .fold(1e-9, f64::max),
                _ => f64::INFINITY,
            };
            OrbitErrors {
                amplitude: err(m.amplitude, c.amplitude, m.amplitude),
                fundamental: err(m.fundamental, c.fundamental, m.fundamental),
                frequency: err(1.0 / m.period, 1.0 / c.period, 1.0 / m.period) * 2.0 * std::f64::consts::PI * self.w0,
                bias: err(m.bias, c.bias, m.amplitude),
                floquet: floquet_err,
            }
        });
        let period = m.period / self.w0;
        let state = self.to_original(&self.point(&shot.z));
        Ok(Some(ExactOrbit {
            orbit: PeriodicOrbit {
                period,
                frequency: 2.0 * std::f64::consts::PI / period,
                amplitude: m.amplitude,
                fundamental_amplitude: m.fundamental,
                floquet,
                stable,
                state,
                residual: shot.residual,
            },
            bias: Some(m.bias),
            errors,
            method: "shooting on a Poincare section (Newton, finite-difference monodromy)",
        }))
    }
}

/// The describing-function state of a guess in the normalised realisation: the fundamental
/// $x_1 = \operatorname{Im}[(j\tilde\omega I - A)^{-1}B\,N A]$ (so that $e = B + A\sin\tilde\omega t$ at $t = 0$;
/// for backlash at $\tilde\omega t = -\pi/2$, its section), plus the steady state of the bias:
/// $Ax_0 + Bu_0 = 0$, $-Cx_0 = B$.
fn guess_state(s: &Shooter<'_>, p: &Predicted) -> Option<Vec<f64>> {
    let ss = &s.flow.lp.ss;
    let nx = ss.order();
    let w = p.frequency / s.w0;
    let jw = Complex64::new(0.0, w);
    let m = DMatrix::<Complex64>::from_fn(
        nx,
        nx,
        |i, j| if i == j { jw } else { Complex64::new(0.0, 0.0) } - Complex64::new(ss.a[(i, j)], 0.0),
    );
    let b = DVector::<Complex64>::from_iterator(nx, ss.b.iter().map(|v| Complex64::new(*v, 0.0) * p.n * p.amplitude));
    let xc = m.lu().solve(&b)?;
    // At t = 0 (e rising through its mean), or for backlash at its minimum (wt = -pi/2).
    let mut x: Vec<f64> =
        if s.flow.backlash.is_some() { xc.iter().map(|z| -z.re).collect() } else { xc.iter().map(|z| z.im).collect() };
    if p.bias != 0.0 {
        let mut big = DMatrix::<f64>::zeros(nx + 1, nx + 1);
        big.view_mut((0, 0), (nx, nx)).copy_from(&ss.a);
        for i in 0..nx {
            big[(i, nx)] = ss.b[i];
            big[(nx, i)] = ss.c[i];
        }
        let mut rhs = DVector::<f64>::zeros(nx + 1);
        rhs[nx] = -p.bias;
        if let Some(sol) = big.lu().solve(&rhs) {
            for i in 0..nx {
                x[i] += sol[i];
            }
        }
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// How far the shooting follows the element's breakpoints: $10^3$ times the predicted range of
/// $e$ (and the element's threshold).
fn reach_of(e: &Element, p: &Predicted) -> f64 {
    1e3 * (p.amplitude + p.bias.abs() + e.threshold())
}

/// The size of a guess's state (for tolerances): the largest component, at least
/// $10^{-300}$.
fn state_size(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(1e-300)
}

/// Finds the periodic orbit near a describing-function prediction $(A, \omega)$ with
/// $N = N(A)$ (no bias): Newton's iteration on the return map from the quasi-linear state.
///
/// Returns `Ok(None)` when no periodic orbit is found near the prediction (Newton does not
/// converge, or the flow does not return to the section).
///
/// # Errors
/// A plant that cannot be simulated; Zeno behaviour.
pub fn find_orbit(
    g: &Tf,
    e: &Element,
    amplitude: f64,
    frequency: f64,
    n: Complex64,
) -> Result<Option<PeriodicOrbit>, SimError> {
    let p = Predicted { amplitude, frequency, n, bias: 0.0, stable: true };
    Ok(exact_from_guess(g, e, &p)?.map(|o| o.orbit))
}

/// The exact orbit from the describing-function state of `p` (bias included), with its error
/// estimates; `Ok(None)` when Newton's method does not converge.
///
/// # Errors
/// As [`find_orbit`].
pub fn exact_from_guess(g: &Tf, e: &Element, p: &Predicted) -> Result<Option<ExactOrbit>, SimError> {
    if !(p.amplitude > 0.0 && p.frequency > 0.0 && p.amplitude.is_finite() && p.frequency.is_finite()) {
        return Ok(None);
    }
    // The size from a first realisation, then the shooter with its tolerances.
    let reach = reach_of(e, p);
    let Some(probe) = Shooter::new(g, e, p.frequency, p.bias, (1.0, reach))? else { return Ok(None) };
    let Some(x0) = guess_state(&probe, p) else { return Ok(None) };
    let size = state_size(&x0);
    let Some(s) = Shooter::new(g, e, p.frequency, p.bias, (size, reach))? else { return Ok(None) };
    s.orbit(&x0, 2.0 * std::f64::consts::PI / (p.frequency / s.w0))
}

/// The exact orbit from a plant state `x` (original realisation) on or near the section and a
/// period guess.
fn exact_from_state(
    g: &Tf,
    e: &Element,
    p: &Predicted,
    x: &[f64],
    period: f64,
) -> Result<Option<ExactOrbit>, SimError> {
    let reach = reach_of(e, p);
    let Some(probe) = Shooter::new(g, e, p.frequency, p.bias, (1.0, reach))? else { return Ok(None) };
    let xt = probe.to_normalised(x);
    let size = state_size(&xt);
    let Some(s) = Shooter::new(g, e, p.frequency, p.bias, (size, reach))? else { return Ok(None) };
    s.orbit(&xt, period * s.w0)
}

/// A number for a message: six decimals for moderate magnitudes, seven significant digits
/// otherwise.
fn short(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if (1e-3..1e6).contains(&x.abs()) {
        format!("{x:.6}")
    } else {
        format!("{x:.6e}")
    }
}

/// How far an orbit is from a prediction: the largest of $|\ln(A_o/A_p)|$, $|\ln(\omega_o/\omega_p)|$
/// and $|B_o - B_p|/A_p$.
fn distance(o: &ExactOrbit, p: &Predicted) -> f64 {
    let da = (o.orbit.amplitude / p.amplitude).ln().abs();
    let dw = (o.orbit.frequency / p.frequency).ln().abs();
    let db = o.bias.map_or(0.0, |b| (b - p.bias).abs() / p.amplitude);
    if da.is_finite() && dw.is_finite() {
        da.max(dw).max(db)
    } else {
        f64::INFINITY
    }
}

/// Why an orbit found from prediction `i` does not pair with it (`None`: it pairs).
fn pairing_failure(o: &ExactOrbit, all: &[Predicted], i: usize) -> Option<String> {
    let p = &all[i];
    let kind = |s: bool| if s { "stable" } else { "unstable" };
    let describe = format!(
        "the periodic orbit found from this prediction (A = {}, w = {} rad/s, {})",
        short(o.orbit.amplitude),
        short(o.orbit.frequency),
        kind(o.orbit.stable)
    );
    if let Some(m) = o.orbit.floquet.iter().find(|m| (*m - 1.0).norm() < 1e-4) {
        return Some(format!(
            "{describe} has the multiplier {:.6} + {:.6}j at 1: not isolated, not a continuation of the prediction",
            m.re, m.im
        ));
    }
    if o.orbit.stable != p.stable {
        return Some(format!(
            "{describe} is {}, the prediction {}: not its continuation",
            kind(o.orbit.stable),
            kind(p.stable)
        ));
    }
    let d = distance(o, p);
    if !(d <= std::f64::consts::LN_2) {
        return Some(format!("{describe} is too far from it (more than a factor 2 in amplitude or frequency, or the bias off by half the amplitude)"));
    }
    if let Some((j, _)) =
        all.iter().enumerate().filter(|(j, _)| *j != i).map(|(j, q)| (j, distance(o, q))).find(|(_, dq)| *dq < d)
    {
        return Some(format!("{describe} is nearer the prediction of cycle {} than this one", j + 1));
    }
    None
}

/// Starting states from the exact switching conditions of a relay (or a quantiser below its
/// second level, which is a relay with dead zone $q/2$ and output $q$) for a rational plant:
/// the plant state where $e$ rises through the section level, and the period.
fn relay_start(g: &Tf, e: &Element, p: &Predicted) -> Result<Option<(Vec<f64>, f64)>, SimError> {
    let (m, d, h) = match *e {
        Element::Relay { output, deadzone, hysteresis } => (output, deadzone, hysteresis),
        Element::Quantizer { step } if p.amplitude < 1.5 * step => (step, 0.5 * step, 0.0),
        _ => return Ok(None),
    };
    let relay = Element::relay(m, d, h).map_err(|err| SimError::Plant(err.to_string()))?;
    let half = std::f64::consts::PI / p.frequency;
    let frac = if d == 0.0 {
        1.0
    } else {
        let a = p.amplitude;
        let on = ((d + h) / a).clamp(-1.0, 1.0).asin();
        let off = ((d - h) / a).clamp(-1.0, 1.0).asin();
        ((std::f64::consts::PI - on - off) / std::f64::consts::PI).clamp(0.05, 0.95)
    };
    let Some(ro) = crate::relay::relay_orbit(g, &relay, half, frac)? else { return Ok(None) };
    let mats = crate::relay::mats(g)?;
    let pieces: Vec<(f64, f64)> =
        if ro.off_time > 0.0 { vec![(ro.on_time, m), (ro.off_time, 0.0)] } else { vec![(ro.on_time, m)] };
    let Some(sym) = crate::delay_relay::SymOrbit::new(&mats, &pieces) else { return Ok(None) };
    // The last upward crossing of the level before the switch to +M at t = 0.
    let tau = sym.half;
    let level = p.bias;
    let n = 400;
    let mut found = None;
    let mut next = (0.0, sym.error(0.0) - level);
    for k in 1..=n {
        let t = -tau * k as f64 / n as f64;
        let v = sym.error(t) - level;
        if v < 0.0 && next.1 >= 0.0 {
            let (mut a, mut b) = (t, next.0);
            for _ in 0..80 {
                let c = 0.5 * (a + b);
                if sym.error(c) - level < 0.0 {
                    a = c;
                } else {
                    b = c;
                }
            }
            found = Some(b);
            break;
        }
        next = (t, v);
    }
    let Some(t) = found else { return Ok(None) };
    Ok(Some((sym.state(t).iter().copied().collect(), ro.period)))
}

/// The exact orbit that continues prediction `i` of `all` (their describing-function cycles),
/// or why there is none (see the module documentation).
///
/// # Errors
/// A plant that cannot be simulated; Zeno behaviour.
pub fn continue_prediction(g: &Tf, e: &Element, all: &[Predicted], i: usize) -> Result<Continuation, SimError> {
    let Some(p) = all.get(i).copied() else {
        return Err(SimError::Orbit("no such prediction".into()));
    };
    if g.relative_degree() == 0 {
        return Ok(Continuation::Missing("not computed for a biproper plant (algebraic loop)".into()));
    }
    if !g.is_rational() {
        return continue_delayed(g, e, all, i);
    }
    let mut reasons: Vec<String> = Vec::new();
    // A start whose flow fails (Zeno switching, a runaway trial) gives no orbit; the failure
    // is one of the reasons.
    let consider = |o: Result<Option<ExactOrbit>, SimError>, reasons: &mut Vec<String>| -> Option<ExactOrbit> {
        let o = match o {
            Ok(o) => o?,
            Err(err) => {
                let why = format!("shooting failed: {err}");
                if !reasons.contains(&why) {
                    reasons.push(why);
                }
                return None;
            }
        };
        match pairing_failure(&o, all, i) {
            None => Some(o),
            Some(why) => {
                if !reasons.contains(&why) {
                    reasons.push(why);
                }
                None
            }
        }
    };
    // 1. The describing-function state.
    if let Some(o) = consider(exact_from_guess(g, e, &p), &mut reasons) {
        return Ok(Continuation::Paired(o));
    }
    // 2. The exact switching conditions of a relay.
    if let Some((x, period)) = relay_start(g, e, &p)? {
        if let Some(o) = consider(exact_from_state(g, e, &p, &x, period), &mut reasons) {
            return Ok(Continuation::Paired(ExactOrbit {
                method: "shooting from the relay's exact switching conditions",
                ..o
            }));
        }
    }
    // 3. A harmonic balance continued from the prediction.
    if !e.has_memory() || matches!(e, Element::Backlash { .. }) {
        if let Some((x, w)) = crate::harmonic::balance_state(g, e, p.amplitude, p.frequency, p.bias)? {
            if let Some(o) = consider(exact_from_state(g, e, &p, &x, 2.0 * std::f64::consts::PI / w), &mut reasons) {
                return Ok(Continuation::Paired(ExactOrbit {
                    method: "shooting from a harmonic balance continued from the prediction",
                    ..o
                }));
            }
        }
    }
    // 4. The prediction scaled.
    for (fa, fw) in [(0.85, 1.0), (1.15, 1.0), (0.85, 0.9), (1.15, 1.1), (0.7, 0.85), (1.3, 1.0)] {
        let q = Predicted { amplitude: p.amplitude * fa, frequency: p.frequency * fw, ..p };
        if let Some(o) = consider(exact_from_guess(g, e, &q), &mut reasons) {
            return Ok(Continuation::Paired(o));
        }
    }
    Ok(Continuation::Missing(if reasons.is_empty() {
        "Newton's method on the return map converged to no periodic orbit from the prediction or near it".into()
    } else {
        reasons.join("; ")
    }))
}

/// An orbit of a loop with dead time from one of the methods of [`crate::delay`],
/// [`crate::delay_relay`] and [`crate::harmonic`], with the errors they can estimate.
fn delayed_candidate(g: &Tf, e: &Element, p: &Predicted) -> Result<Result<ExactOrbit, String>, SimError> {
    let measured = |o: PeriodicOrbit, method: &'static str| ExactOrbit { orbit: o, bias: None, errors: None, method };
    match *e {
        Element::Relay { deadzone, .. } => {
            let exact = if deadzone == 0.0 {
                crate::delay_relay::conditions_with_errors(g, e, None, p.frequency)?
            } else {
                crate::delay_relay::conditions_with_errors(g, e, Some(p.amplitude), p.frequency)?
            };
            if let Some((o, errors)) = exact {
                return Ok(Ok(ExactOrbit {
                    orbit: o,
                    bias: Some(0.0),
                    errors: Some(errors),
                    method: "exact switching conditions with the dead time",
                }));
            }
            if p.stable {
                let sim = if deadzone == 0.0 {
                    crate::delay::delayed_relay_orbit(g, e, p.frequency, 300.0)?
                } else {
                    crate::delay::delayed_orbit(g, e, p.amplitude, p.frequency, 300.0)?
                };
                if let Some(o) = sim {
                    return Ok(Ok(measured(
                        o,
                        "event-exact simulation by the method of steps (measured on the trace)",
                    )));
                }
            }
            Ok(Err("the exact switching conditions have no solution near the prediction".into()))
        }
        _ => {
            let balanced = !e.has_memory() || matches!(e, Element::Backlash { .. });
            if balanced {
                if let Some(b) = crate::harmonic::harmonic_balance_biased(g, e, p.amplitude, p.frequency, p.bias)? {
                    let rel = b.truncation.max(b.orbit.residual).max(1e-12);
                    let bias = if e.is_odd() { 0.0 } else { 0.5 * b.coefficients.first().map_or(0.0, |c| c.re) };
                    let errors = OrbitErrors {
                        amplitude: rel * b.orbit.amplitude,
                        fundamental: rel * b.orbit.fundamental_amplitude,
                        frequency: rel * b.orbit.frequency,
                        bias: rel * b.orbit.amplitude,
                        floquet: 0.0,
                    };
                    return Ok(Ok(ExactOrbit {
                        orbit: b.orbit,
                        bias: Some(bias),
                        errors: Some(errors),
                        method: "harmonic balance checked by the method of steps",
                    }));
                }
            }
            if p.stable {
                if let Some(o) = crate::delay::delayed_orbit(g, e, p.amplitude, p.frequency, 300.0)? {
                    return Ok(Ok(measured(
                        o,
                        "event-exact simulation by the method of steps (measured on the trace)",
                    )));
                }
                return Ok(Err(
                    "neither harmonic balance nor a simulation from rest reaches a periodic orbit near the prediction"
                        .into(),
                ));
            }
            if balanced {
                Ok(Err("harmonic balance finds no periodic orbit near the prediction".into()))
            } else {
                Ok(Err("an unstable cycle of a loop with dead time and an element with memory other than a relay or backlash is not reached by simulation or harmonic balance: not computed".into()))
            }
        }
    }
}

/// [`continue_prediction`] for a loop with dead time.
fn continue_delayed(g: &Tf, e: &Element, all: &[Predicted], i: usize) -> Result<Continuation, SimError> {
    let p = all[i];
    match delayed_candidate(g, e, &p)? {
        Err(why) => Ok(Continuation::Missing(why)),
        Ok(o) => Ok(match pairing_failure(&o, all, i) {
            None => Continuation::Paired(o),
            Some(why) => Continuation::Missing(why),
        }),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn orbit(amplitude: f64, frequency: f64, stable: bool, floquet: Vec<Complex64>) -> ExactOrbit {
        ExactOrbit {
            orbit: PeriodicOrbit {
                period: 2.0 * std::f64::consts::PI / frequency,
                frequency,
                amplitude,
                fundamental_amplitude: amplitude,
                floquet,
                stable,
                state: vec![],
                residual: 0.0,
            },
            bias: Some(0.0),
            errors: None,
            method: "test",
        }
    }

    fn pred(amplitude: f64, stable: bool) -> Predicted {
        Predicted { amplitude, frequency: 1.0, n: Complex64::new(1.0, 0.0), bias: 0.0, stable }
    }

    /// The pairing rules one by one: a multiplier at 1 (a continuum of orbits, not an isolated
    /// one), the wrong stability type, too far, another prediction nearer; and a clean pair.
    #[test]
    fn pairing_rules() {
        let all = [pred(0.6, false), pred(0.87, true)];
        let m = |r: f64| Complex64::new(r, 0.0);
        let at_one = orbit(0.6, 1.0, false, vec![m(1.00001), m(0.1)]);
        assert!(pairing_failure(&at_one, &all, 0).unwrap().contains("not isolated"));
        let stable = orbit(0.88, 1.0, true, vec![m(0.4)]);
        assert!(pairing_failure(&stable, &all, 0).unwrap().contains("stable, the prediction unstable"));
        assert!(pairing_failure(&stable, &all, 1).is_none());
        let far = orbit(2.0, 1.0, false, vec![m(3.0)]);
        assert!(pairing_failure(&far, &all, 0).unwrap().contains("too far"));
        let nearer = orbit(0.85, 1.0, false, vec![m(3.0)]);
        assert!(pairing_failure(&nearer, &all, 0).unwrap().contains("nearer the prediction of cycle 2"));
        let own = orbit(0.56, 1.2, false, vec![m(3.0), m(1e-6)]);
        assert!(pairing_failure(&own, &all, 0).is_none());
    }
}
