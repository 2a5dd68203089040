//! Exact periodic orbits of the Lur'e loop by shooting on a Poincaré section, and their
//! pairing with describing-function predictions.
//!
//! The section is $\Sigma = \\{x : e(x) = \bar e\\}$ crossed upwards ($\bar e$ the predicted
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

use crate::error::OrbitError;
use crate::harmonic::GL8;
use crate::periodic::{ExactOrbit, OrbitErrors, PeriodicOrbit, Predicted};
use lure_lti::{Poly, Tf};
use lure_nonlinearities::Element;
use lure_ode::{drive, Action, Control, Crossing, Ending, OdeError, Options, Segment, Step, Stop};
use lure_sim::{maybe_slide, switch, GuardKind, Loop, LoopState, Mode, PlantError, SimError};
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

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
        rec: Option<&mut Recorder>,
    ) -> Result<Option<Return>, OrbitError> {
        let mut st = LoopState::new(maybe_slide(&self.lp, self.section_mode(x0), x0));
        let mut ctl = Returns { flow: self, t_min, t_max, armed: false, with_section: false, rec, returned: false };
        let lp = &self.lp;
        let run = drive(
            &mut st,
            (0.0, x0.to_vec()),
            ode,
            MAX_SWITCHES,
            &mut |st, _, xx, dx| lp.state_rhs(st, xx, dx),
            &mut |st, _, xx, gv| lp.state_guards(st, xx, gv),
            &mut ctl,
        )?;
        match run.ending {
            Ending::Budget => Err(OrbitError::Sim(SimError::Zeno { time: run.t, count: run.events, window: run.t })),
            _ if ctl.returned => Ok(Some(Return { x: run.x, t: run.t })),
            _ => Ok(None),
        }
    }
}

/// Most switches of one return before it is reported as Zeno behaviour.
const MAX_SWITCHES: usize = 10_000;

/// The control of one return of the hybrid flow: at least `t_min`, then to the next upward
/// crossing of the section (the section guard armed), within `t_max`.
struct Returns<'f, 'a, 'r> {
    flow: &'f Flow<'a>,
    t_min: f64,
    t_max: f64,
    armed: bool,
    with_section: bool,
    rec: Option<&'r mut Recorder>,
    returned: bool,
}

impl Control<LoopState> for Returns<'_, '_, '_> {
    type Error = OrbitError;

    fn segment(&mut self, st: &mut LoopState, _t: f64, _x: &[f64]) -> Result<Option<Segment>, OrbitError> {
        let (t_stop, with_section) =
            if self.armed { (self.t_max, self.flow.backlash.is_none()) } else { (self.t_min, false) };
        self.with_section = with_section;
        // The section guard comes first, so that it wins a tie with a switching guard on the
        // same surface (an ideal relay switches exactly on the section).
        st.spec.clear();
        if with_section {
            st.spec.push((GuardKind::Level(self.flow.level), Crossing::Rising));
        }
        st.spec.extend(self.flow.lp.guard_spec(&st.mode));
        Ok(Some(Segment { t_end: t_stop, directions: st.directions() }))
    }

    fn step(&mut self, st: &LoopState, step: &Step) {
        if let Some(r) = self.rec.as_deref_mut() {
            record_step(&self.flow.lp, &st.mode, step, r);
        }
    }

    fn event(&mut self, st: &mut LoopState, _t: f64, x: &mut Vec<f64>, stop: &Stop) -> Result<Action, OrbitError> {
        match *stop {
            Stop::End => {
                if self.armed {
                    return Ok(Action::Stop);
                }
                self.armed = true;
            }
            Stop::Event { index, .. } => {
                let backlash_return = self.armed
                    && self.flow.backlash.is_some()
                    && st.spec[index].0 == GuardKind::Reversal
                    && matches!(st.mode, Mode::Memory(lure_nonlinearities::State::Backlash { mode: -1, .. }));
                if (self.with_section && index == 0) || backlash_return {
                    self.returned = true;
                    return Ok(Action::Stop);
                }
                let lp = &self.flow.lp;
                st.mode = maybe_slide(lp, switch(lp, st.mode, st.spec[index].0, x), x);
            }
        }
        Ok(Action::Continue)
    }
}

/// One accepted step into the recorder: $e$ at its ends and at the roots of $\dot e$ inside
/// it, and the Gauss–Legendre nodes of its $e$.
fn record_step(lp: &Loop<'_>, m: &Mode, step: &Step, r: &mut Recorder) {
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

/// Orthonormal basis of the hyperplane $\\{x : c^Tx = 0\\}$ and the particular point $x_p$ with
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
fn time_scaled(g: &Tf, p: i32) -> Result<Tf, OrbitError> {
    let n = g.order() as i32;
    let scaled = |q: &Poly| {
        Poly::from_ascending(q.coeffs().iter().enumerate().map(|(k, v)| v * 2f64.powi(p * (k as i32 - n))).collect())
    };
    Ok(Tf::from_polys(scaled(g.num()), scaled(g.den()))?)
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
    ) -> Result<Option<Self>, OrbitError> {
        let p = frequency.log2().round().clamp(-1000.0, 1000.0) as i32;
        let gt = time_scaled(g, p)?;
        // The loop with only the breakpoints within reach of the orbit (a quantiser has a
        // million): the measured orbit is rejected if its input leaves that range.
        if gt.relative_degree() == 0 {
            return Err(PlantError::Biproper.into());
        }
        let ss = gt.to_state_space()?;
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
    ) -> Result<Option<(DVector<f64>, f64)>, OrbitError> {
        let x = self.point(z);
        match self.flow.run(ode, &x, (0.5 * period, bound), None) {
            Ok(None) => Ok(None),
            Ok(Some(r)) => Ok(Some((self.coordinates(&r.x), r.t))),
            // A trial point far from the orbit may leave along a divergent or endless path:
            // no return.
            Err(OrbitError::Ode(
                OdeError::Diverged { .. } | OdeError::TooManySteps { .. } | OdeError::StepSizeTooSmall { .. },
            )) => Ok(None),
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
    ) -> Result<Option<Shot>, OrbitError> {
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
    fn measure(&self, ode: &Options, shot: &Shot) -> Result<Option<Measures>, OrbitError> {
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
        let mut h = lure_numerics::harmonic::FirstHarmonic::new(w);
        for &(t, wt, e) in &rec.nodes {
            h.add(t, wt, e);
        }
        Ok(Some(Measures {
            period,
            amplitude: 0.5 * (rec.hi - rec.lo),
            fundamental: h.amplitude(period),
            bias: h.mean(period),
        }))
    }

    /// The orbit from the normalised state `x0` (a guess) and period guess (normalised time),
    /// with its error estimates.
    fn orbit(&self, x0: &[f64], period_guess: f64) -> Result<Option<ExactOrbit>, OrbitError> {
        let z0 = self.coordinates(x0);
        let Some(shot) = self.solve(&self.ode, z0, period_guess, 40)? else { return Ok(None) };
        let Some(m) = self.measure(&self.ode, &shot)? else { return Ok(None) };
        let dim = self.order - 1;
        let floquet: Vec<Complex64> = if dim == 0 {
            Vec::new()
        } else {
            lure_numerics::schur::eigenvalues_of(&shot.jac).map_err(|_| OrbitError::MonodromyEigenvalues)?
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
            let other = if dim == 0 { Ok(Vec::new()) } else { lure_numerics::schur::eigenvalues_of(&cs.jac) };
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
/// $x_1 = \operatorname{Im}[(j\tilde\omega I - A)^{-1}B\\,N A]$ (so that $e = B + A\sin\tilde\omega t$ at $t = 0$;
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
) -> Result<Option<PeriodicOrbit>, OrbitError> {
    let p = Predicted { amplitude, frequency, n, bias: 0.0, stable: true };
    Ok(exact_from_guess(g, e, &p)?.map(|o| o.orbit))
}

/// The exact orbit from the describing-function state of `p` (bias included), with its error
/// estimates; `Ok(None)` when Newton's method does not converge.
///
/// # Errors
/// As [`find_orbit`].
pub fn exact_from_guess(g: &Tf, e: &Element, p: &Predicted) -> Result<Option<ExactOrbit>, OrbitError> {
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
pub(crate) fn exact_from_state(
    g: &Tf,
    e: &Element,
    p: &Predicted,
    x: &[f64],
    period: f64,
) -> Result<Option<ExactOrbit>, OrbitError> {
    let reach = reach_of(e, p);
    let Some(probe) = Shooter::new(g, e, p.frequency, p.bias, (1.0, reach))? else { return Ok(None) };
    let xt = probe.to_normalised(x);
    let size = state_size(&xt);
    let Some(s) = Shooter::new(g, e, p.frequency, p.bias, (size, reach))? else { return Ok(None) };
    s.orbit(&xt, period * s.w0)
}
