//! Exact forced periodic orbits of the loop driven by $r = R\sin\omega t$.
//!
//! [`exact_forced`]: the periodic solutions of period $2\pi/\omega$ of the loop
//! $\dot x = Ax + Bf(e)$, $e = R\sin\omega t - Cx$, by shooting over one forcing period with the
//! monodromy from the variational equations (saltation matrices at relay switches), continued
//! in $\ln\omega$ by pseudo-arclength ([`lure_continuation`]) through the folds, with Floquet
//! multipliers, exact folds and period doubling; [`exact_gain_branches`]: the exact orbits of
//! the autonomous loop $KG$ over a gain range; [`sweep::simulate_sweep`]: slow frequency sweeps
//! of the loop. Every integration is a segment loop on the event engine [`lure_ode::drive`]
//! (`segments`).

pub mod sweep;

use crate::{Continuation, Predicted};
use lure_continuation::{continue_curve, Direction, FnSystem, Options as ContOptions};
use lure_descfn::{ForcedResponse, Sweep};
use lure_lti::{Complex64, StateSpace, Tf};
use lure_nonlinearities::Element;
use lure_ode::{eval_steps, Crossing, Options, Step, Stop};
use nalgebra::{DMatrix, DVector, RowDVector};
use std::cell::RefCell;

/// An exact periodic orbit of the loop $KG$ at one grid gain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainOrbit {
    /// Half the peak-to-peak of the element's input $e$.
    pub amplitude: f64,
    /// $\omega = 2\pi/T$.
    pub frequency: f64,
    /// Every nontrivial Floquet multiplier inside the unit circle.
    pub stable: bool,
}

/// The exact orbits at one grid gain, ascending amplitude.
#[derive(Debug, Clone, PartialEq)]
pub struct ExactGainPoint {
    /// $K$.
    pub gain: f64,
    /// The orbits continuing the describing-function cycles at this gain.
    pub orbits: Vec<GainOrbit>,
}

/// Where the exact orbit count changes between two grid gains (located by bisection in $K$).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExactFold {
    /// $K$ (midpoint of the final bracket).
    pub gain: f64,
    /// Half the bracket's width.
    pub gain_error: f64,
    /// Amplitude of the orbit nearest the fold.
    pub amplitude: f64,
}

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
    /// A relay's output $M$, dead zone $\delta$ and hysteresis $h$ (its switches are events
    /// with a saltation of the variational equations).
    relay: Option<(f64, f64, f64)>,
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
    /// $\int y\sin\tau\,d\tau$ and $\int y\cos\tau\,d\tau$ over the period.
    pub fourier: (f64, f64),
    /// For a relay: whether its level at the end is the one the rule for the start gives (an
    /// orbit through this state has the assumed level at $t = 0$); always true otherwise.
    pub consistent: bool,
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
        let relay = match *e {
            Element::Relay { output, deadzone, hysteresis } => Some((output, deadzone, hysteresis)),
            _ => None,
        };
        if e.has_memory() && relay.is_none() {
            return Err("element with memory: exact forced orbits not computed".into());
        }
        if e.is_discontinuous() && relay.is_none() {
            return Err(
                "discontinuous element: exact forced orbits not computed (only continuous characteristics)".into()
            );
        }
        if g.relative_degree() == 0 {
            return Err("biproper plant (algebraic loop): exact forced orbits not computed".into());
        }
        let ss = StateSpace::from_tf(g).map_err(|err| err.to_string())?;
        let kinks = e.breakpoints(f64::INFINITY);
        let kinks = if relay.is_some() { Vec::new() } else { kinks };
        Ok(ForcedLoop { a: ss.a, b: ss.b, c: ss.c, e: e.clone(), r, kinks, relay })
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

    /// The rate of the augmented state $(x, \Phi, \partial x/\partial\lambda, \int y\sin\tau,
    /// \int y\cos\tau)$ in the time $\tau = \omega t$ with the element's output `fe` and slope
    /// `s` on the current piece: $x' = (Ax + Bf)/\omega$, $\Phi' = J\Phi/\omega$,
    /// $v' = Jv/\omega - x'/\omega$ with $J = A - sBC$, and $y\sin\tau$, $y\cos\tau$ for $|Y_1|$.
    fn variational_rate(&self, w: f64, (fe, s): (f64, f64), (t, y): (f64, f64), z: &[f64], out: &mut [f64]) {
        let n = self.n();
        for i in 0..n {
            out[i] = ((0..n).map(|j| self.a[(i, j)] * z[j]).sum::<f64>() + self.b[i] * fe) / w;
        }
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
    }

    /// One forcing period from `x0` at $\omega = e^\lambda$: the state, the monodromy matrix,
    /// $\partial x(T)/\partial\lambda$ and $|Y_1|$ (variational equations integrated with the
    /// flow, every kink of $f$ an event).
    pub(crate) fn period(&self, x0: &DVector<f64>, lambda: f64, keep_steps: bool) -> Result<Period, String> {
        self.period_with(x0, lambda, keep_steps, (RTOL, ATOL))
    }

    /// [`ForcedLoop::period`] with the tolerances `(rtol, atol)`.
    fn period_with(&self, x0: &DVector<f64>, lambda: f64, keep_steps: bool, tol: (f64, f64)) -> Result<Period, String> {
        if let Some(relay) = self.relay {
            return self.period_relay(x0, lambda, keep_steps, tol, relay);
        }
        let n = self.n();
        let w = lambda.exp();
        let dim = n + n * n + n + 2;
        let mut z = vec![0.0; dim];
        z[..n].copy_from_slice(x0.as_slice());
        for i in 0..n {
            z[n + i * n + i] = 1.0;
        }
        let tau_end = std::f64::consts::TAU;
        let tau = 0.0;
        let mut steps = Vec::new();
        let opts = Options { rtol: tol.0, atol: tol.1, max_steps: 200_000, ..Options::default() };
        let cx = |z: &[f64]| -> f64 { (0..n).map(|i| self.c[i] * z[i]).sum() };
        let mut count = 0;
        // The region at each segment's start, a tie broken by the direction of e.
        let mut begin = |k: &mut usize, tau: f64, z: &[f64]| {
            let e0 = self.r * tau.sin() - cx(z);
            let probe = self.f_region(self.region_of(e0, 0.0), e0);
            let xdot: f64 = (0..n)
                .map(|i| self.c[i] * ((0..n).map(|j| self.a[(i, j)] * z[j]).sum::<f64>() + self.b[i] * probe))
                .sum();
            let de = self.r * tau.cos() - xdot / w;
            *k = self.region_of(e0, de);
        };
        let mut rhs = |&k: &usize, t: f64, z: &[f64], out: &mut [f64]| {
            let y = cx(z);
            let e = self.r * t.sin() - y;
            let (fe, s) = (self.f_region(k, e), self.df_region(k, e));
            self.variational_rate(w, (fe, s), (t, y), z, out);
        };
        let mut guards = |&k: &usize, t: f64, z: &[f64], out: &mut [f64]| {
            let (lo, hi) = self.region(k);
            let e = self.r * t.sin() - cx(z);
            out[0] = if lo.is_finite() { e - lo } else { 1.0 };
            out[1] = if hi.is_finite() { e - hi } else { -1.0 };
        };
        let mut on_step = |st: &Step| {
            if keep_steps {
                steps.push(st.clone());
            }
        };
        let z = segments(
            &mut 0usize,
            (tau, z),
            (tau_end, &opts),
            (&mut count, MAX_SEGMENTS, "too many kink crossings in one period"),
            &mut rhs,
            &mut guards,
            &mut begin,
            &mut on_step,
            &mut |_, _, _, _| Ok(()),
        )?;
        let x = DVector::from_column_slice(&z[..n]);
        let m = DMatrix::from_column_slice(n, n, &z[n..n + n * n]);
        let v0 = n + n * n;
        let dl = DVector::from_column_slice(&z[v0..v0 + n]) * w;
        // The first harmonic of y over the period (tau = w t from 0 to 2 pi): its two integrals
        // are carried along the flow as two extra states, integrated to the solver's tolerance,
        // rather than summed from samples with lure_numerics::harmonic (the orbit is not
        // sampled here).
        let fundamental = z[v0 + n].hypot(z[v0 + n + 1]) / std::f64::consts::PI;
        Ok(Period { x, m, dl, fundamental, fourier: (z[v0 + n], z[v0 + n + 1]), consistent: true, steps })
    }

    /// Half the peak-to-peak of $y = Cx$ over the steps of one period: the dense output sampled
    /// 16 times per step, each extreme sample refined by golden-section search over the sample
    /// spacing either side (across step boundaries).
    pub(crate) fn amplitude(&self, steps: &[Step]) -> f64 {
        let (hi, lo) = self.extremes(steps);
        0.5 * (hi - lo)
    }

    /// The largest and smallest $y$ over the steps (as [`ForcedLoop::amplitude`]).
    fn extremes(&self, steps: &[Step]) -> (f64, f64) {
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
        (hi, lo)
    }
}

/// The level after the relay's input reaches its next switching level travelling in the
/// direction `rising` from `level` (in $\{-1, 0, 1\}$), and that switching level: $\delta + h$
/// up from 0, $\delta - h$ down from 1, and symmetrically (a two-level relay, $\delta = 0$,
/// switching between $\pm1$). The same levels as [`Element::next_switch`].
fn relay_next(level: i8, rising: bool, d: f64, h: f64) -> Option<(f64, i8)> {
    let two = d == 0.0;
    match (level, rising) {
        (1, false) => Some((d - h, if two { -1 } else { 0 })),
        (0, true) => Some((d + h, 1)),
        (0, false) => Some((-(d + h), -1)),
        (-1, true) => Some((h - d, if two { 1 } else { 0 })),
        _ => None,
    }
}

/// The relay's level when its input arrives at `e` travelling in the direction `rising` from
/// beyond every switching level (from below when rising, from above when falling): the state
/// of an orbit whose input is monotone between its extrema and whose extrema pass the outer
/// switching levels.
fn relay_level_arriving(e: f64, rising: bool, d: f64, h: f64) -> i8 {
    let mut level: i8 = if rising { -1 } else { 1 };
    if d == 0.0 {
        // Two levels: the switch in this direction is at +h rising, -h falling.
        if rising && e >= h {
            level = 1;
        } else if !rising && e <= -h {
            level = -1;
        }
        return level;
    }
    for _ in 0..2 {
        match relay_next(level, rising, d, h) {
            Some((at, next)) if (rising && e >= at) || (!rising && e <= at) => level = next,
            _ => break,
        }
    }
    level
}

impl ForcedLoop {
    /// [`ForcedLoop::period_with`] for a relay of output $M$, dead zone $\delta$ and hysteresis
    /// $h$: between switches $u = M\ell$ is constant, $\ell \in \{-1, 0, 1\}$; a switch is an
    /// event of the integrator on $e = R\sin\tau - Cx$ reaching the level's switching value in
    /// its direction, located to the integrator's accuracy, after which the variational
    /// solution (monodromy and $\partial x/\partial\omega$) is multiplied by the saltation
    /// matrix $S = I + (f^+ - f^-)\nabla h^{\mathsf T}/\dot h^-$ with $h = e - e_s$,
    /// $\nabla h = -C^{\mathsf T}$, $\dot h^- = R\cos\tau - Cf^-$ and $f^\pm = (Ax + BM\ell^\pm)/\omega$
    /// (Aizerman & Gantmacher 1958; di Bernardo et al., *Piecewise-smooth Dynamical Systems*,
    /// 2008, §2.5). The level at $\tau = 0$ is the one the input arrives with from its last
    /// extremum ([`relay_level_arriving`]), checked at $\tau = 2\pi$ ([`Period::consistent`]:
    /// an orbit for which the rule does not hold is not reported); a switch into a sliding
    /// motion on a switching surface is refused.
    fn period_relay(
        &self,
        x0: &DVector<f64>,
        lambda: f64,
        keep_steps: bool,
        tol: (f64, f64),
        (m, d, h): (f64, f64, f64),
    ) -> Result<Period, String> {
        let n = self.n();
        let w = lambda.exp();
        let dim = n + n * n + n + 2;
        let mut z = vec![0.0; dim];
        z[..n].copy_from_slice(x0.as_slice());
        for i in 0..n {
            z[n + i * n + i] = 1.0;
        }
        let tau_end = std::f64::consts::TAU;
        let cx = |z: &[f64]| -> f64 { (0..n).map(|i| self.c[i] * z[i]).sum() };
        // f = (Ax + B M l)/w at the state z.
        let field = |z: &[f64], level: i8| -> Vec<f64> {
            (0..n)
                .map(|i| ((0..n).map(|j| self.a[(i, j)] * z[j]).sum::<f64>() + self.b[i] * m * f64::from(level)) / w)
                .collect()
        };
        // The direction of e at tau with the field of `level`.
        let edot = |tau: f64, z: &[f64], level: i8| -> f64 {
            let f = field(z, level);
            self.r * tau.cos() - (0..n).map(|i| self.c[i] * f[i]).sum::<f64>()
        };
        // The level at the start: the input arriving from its last extremum (its direction
        // with the field of the level it gives, which matters only when CB != 0).
        let level_at = |tau: f64, z: &[f64]| -> i8 {
            let e0 = self.r * tau.sin() - cx(z);
            let mut rising = edot(tau, z, 0) >= 0.0;
            for _ in 0..2 {
                let l = relay_level_arriving(e0, rising, d, h);
                let r2 = edot(tau, z, l) >= 0.0;
                if r2 == rising {
                    return l;
                }
                rising = r2;
            }
            relay_level_arriving(e0, rising, d, h)
        };
        let start_level = level_at(0.0, &z);
        let mut steps = Vec::new();
        let opts = Options { rtol: tol.0, atol: tol.1, max_steps: 200_000, ..Options::default() };
        let mut count = 0;
        let mut rhs = |&level: &i8, t: f64, z: &[f64], out: &mut [f64]| {
            // u constant between switches: the slope of the element is 0 (J = A).
            self.variational_rate(w, (m * f64::from(level), 0.0), (t, cx(z)), z, out);
        };
        let mut guards = |&level: &i8, t: f64, z: &[f64], out: &mut [f64]| {
            let e = self.r * t.sin() - cx(z);
            out[0] = relay_next(level, false, d, h).map_or(1.0, |(at, _)| e - at);
            out[1] = relay_next(level, true, d, h).map_or(-1.0, |(at, _)| e - at);
        };
        let mut on_step = |st: &Step| {
            if keep_steps {
                steps.push(st.clone());
            }
        };
        let mut switch = |level: &mut i8, tau: f64, z: &mut Vec<f64>, index: usize| -> Result<(), String> {
            let next = relay_next(*level, index == 1, d, h);
            let Some((_, new_level)) = next else { return Err("a relay guard fired without a switch".into()) };
            // Saltation: S = I + (f+ - f-) (-C) / hdot-, applied to every variational column.
            let (fm, fp) = (field(z, *level), field(z, new_level));
            let hdot = edot(tau, z, *level);
            let hdot_after = edot(tau, z, new_level);
            if !(hdot != 0.0 && hdot.signum() == hdot_after.signum()) {
                return Err(format!(
                    "a sliding motion on the relay's switching surface at tau = {tau:.6} (exact forced orbits with sliding not computed)"
                ));
            }
            let df: Vec<f64> = (0..n).map(|i| fp[i] - fm[i]).collect();
            for col in 0..=n {
                let base = n + col * n;
                let cv: f64 = (0..n).map(|j| self.c[j] * z[base + j]).sum();
                for i in 0..n {
                    z[base + i] -= df[i] * cv / hdot;
                }
            }
            *level = new_level;
            Ok(())
        };
        let mut level = start_level;
        let z = segments(
            &mut level,
            (0.0, z),
            (tau_end, &opts),
            (&mut count, MAX_SEGMENTS, "too many relay switches in one period"),
            &mut rhs,
            &mut guards,
            &mut |_, _, _| {},
            &mut on_step,
            &mut switch,
        )?;
        let consistent = level_at(tau_end, &z) == level;
        let x = DVector::from_column_slice(&z[..n]);
        let mm = DMatrix::from_column_slice(n, n, &z[n..n + n * n]);
        let v0 = n + n * n;
        let dl = DVector::from_column_slice(&z[v0..v0 + n]) * w;
        let fundamental = z[v0 + n].hypot(z[v0 + n + 1]) / std::f64::consts::PI;
        Ok(Period { x, m: mm, dl, fundamental, fourier: (z[v0 + n], z[v0 + n + 1]), consistent, steps })
    }
}

/// One simulated frequency sweep: the envelope per forcing cycle.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct SweepRun {
    /// Per cycle: $\omega$ at the cycle's middle phase and half the peak-to-peak of $y$ over
    /// the cycle.
    pub cycles: Vec<(f64, f64)>,
    /// Accepted integration steps.
    pub steps: usize,
}

impl ForcedLoop {
    /// Simulates the loop driven by $r = R\sin\varphi$ with the phase $\varphi$ as the
    /// independent variable and $\omega = d\varphi/dt = \omega_0 e^{\sigma\varepsilon\varphi/2\pi}$:
    /// the frequency changes by the factor $e^{\pm\varepsilon}$ over every forcing cycle.
    /// `x0` is the state at $\varphi = 0$; `settle` cycles at the fixed frequency $\omega_0$
    /// come first (not recorded), then `cycles` swept ones, $\sigma = +1$ when `increasing`.
    /// $dx/d\varphi = (Ax + Bf(e))/\omega(\varphi)$, every kink of $f$ an integration event
    /// (located by the integrator's event finder), so each region is integrated with its own
    /// smooth piece; the envelope of a cycle is the extreme of $y$ over 16 dense-output samples
    /// per step and the step ends.
    pub(crate) fn sweep_run(
        &self,
        x0: &[f64],
        w0: f64,
        eps: f64,
        increasing: bool,
        (settle, cycles): (usize, usize),
    ) -> Result<SweepRun, String> {
        if let Some(relay) = self.relay {
            return self.sweep_run_relay(x0, w0, eps, increasing, (settle, cycles), relay);
        }
        let n = self.n();
        let sigma = if increasing { eps } else { -eps };
        let opts = Options { rtol: 1e-9, atol: 1e-11 * (1.0 + self.r), max_steps: 200_000, ..Options::default() };
        let cx = |z: &[f64]| -> f64 { (0..n).map(|i| self.c[i] * z[i]).sum() };
        let mut z = x0.to_vec();
        let mut out = SweepRun::default();
        let tau = std::f64::consts::TAU;
        let mut buf = vec![0.0; n];
        for cyc in 0..settle + cycles {
            let swept = cyc >= settle;
            // The phase measured from the start of the sweep (0 while settling).
            let base = if swept { (cyc - settle) as f64 * tau } else { 0.0 };
            let rate = if swept { sigma } else { 0.0 };
            let omega = |phi: f64| w0 * (rate * (base + phi) / tau).exp();
            let phi_end = tau;
            let (mut ymax, mut ymin) = (f64::NEG_INFINITY, f64::INFINITY);
            let mut count = 0;
            // The region at each segment's start, a tie broken by the direction of e.
            let mut begin = |k: &mut usize, phi: f64, z: &[f64]| {
                let w = omega(phi);
                let e0 = self.r * phi.sin() - cx(z);
                let probe = self.f_region(self.region_of(e0, 0.0), e0);
                let xdot: f64 = (0..n)
                    .map(|i| self.c[i] * ((0..n).map(|j| self.a[(i, j)] * z[j]).sum::<f64>() + self.b[i] * probe))
                    .sum();
                let de = self.r * phi.cos() - xdot / w;
                *k = self.region_of(e0, de);
            };
            let mut rhs = |&k: &usize, t: f64, z: &[f64], o: &mut [f64]| {
                let e = self.r * t.sin() - cx(z);
                let fe = self.f_region(k, e);
                let w = omega(t);
                for i in 0..n {
                    o[i] = ((0..n).map(|j| self.a[(i, j)] * z[j]).sum::<f64>() + self.b[i] * fe) / w;
                }
            };
            let mut guards = |&k: &usize, t: f64, z: &[f64], o: &mut [f64]| {
                let (lo, hi) = self.region(k);
                let e = self.r * t.sin() - cx(z);
                o[0] = if lo.is_finite() { e - lo } else { 1.0 };
                o[1] = if hi.is_finite() { e - hi } else { -1.0 };
            };
            let mut on_step = |st: &Step| {
                out.steps += 1;
                if !swept {
                    return;
                }
                let h = (st.t1 - st.t0) / 16.0;
                for j in 0..=16 {
                    st.eval(st.t0 + h * j as f64, &mut buf);
                    let y = cx(&buf);
                    ymax = ymax.max(y);
                    ymin = ymin.min(y);
                }
            };
            z = segments(
                &mut 0usize,
                (0.0, z),
                (phi_end, &opts),
                (&mut count, MAX_SEGMENTS, "too many kink crossings in one cycle"),
                &mut rhs,
                &mut guards,
                &mut begin,
                &mut on_step,
                &mut |_, _, _, _| Ok(()),
            )?;
            if swept {
                if !(ymax.is_finite() && ymin.is_finite()) {
                    return Err("the sweep diverged".into());
                }
                out.cycles.push((omega(0.5 * tau), 0.5 * (ymax - ymin)));
            }
        }
        Ok(out)
    }
}

impl ForcedLoop {
    /// [`ForcedLoop::sweep_run`] for a relay: $u = M\ell$ between switches, each switch an
    /// event on $e$ reaching the level's switching value in its direction (as
    /// [`ForcedLoop::period_relay`], without the variational equations), the level at the start
    /// the one the input arrives with from its last extremum.
    fn sweep_run_relay(
        &self,
        x0: &[f64],
        w0: f64,
        eps: f64,
        increasing: bool,
        (settle, cycles): (usize, usize),
        (m, d, h): (f64, f64, f64),
    ) -> Result<SweepRun, String> {
        let n = self.n();
        let sigma = if increasing { eps } else { -eps };
        let opts = Options { rtol: 1e-9, atol: 1e-11 * (1.0 + self.r), max_steps: 200_000, ..Options::default() };
        let cx = |z: &[f64]| -> f64 { (0..n).map(|i| self.c[i] * z[i]).sum() };
        // e' (per unit phase, times w) with the field of `level`.
        let edot = |phi: f64, z: &[f64], level: i8, w: f64| -> f64 {
            let cf: f64 = (0..n)
                .map(|i| {
                    self.c[i] * ((0..n).map(|j| self.a[(i, j)] * z[j]).sum::<f64>() + self.b[i] * m * f64::from(level))
                })
                .sum();
            self.r * phi.cos() - cf / w
        };
        let mut z = x0.to_vec();
        let e0 = -cx(&z);
        let rising = edot(0.0, &z, 0, w0) >= 0.0;
        let mut level = relay_level_arriving(e0, rising, d, h);
        let mut out = SweepRun::default();
        let tau = std::f64::consts::TAU;
        let mut buf = vec![0.0; n];
        let mut switches = 0usize;
        for cyc in 0..settle + cycles {
            let swept = cyc >= settle;
            let base = if swept { (cyc - settle) as f64 * tau } else { 0.0 };
            let rate = if swept { sigma } else { 0.0 };
            let omega = |phi: f64| w0 * (rate * (base + phi) / tau).exp();
            let (mut ymax, mut ymin) = (f64::NEG_INFINITY, f64::INFINITY);
            let mut rhs = |&level: &i8, t: f64, z: &[f64], o: &mut [f64]| {
                let u = m * f64::from(level);
                let w = omega(t);
                for i in 0..n {
                    o[i] = ((0..n).map(|j| self.a[(i, j)] * z[j]).sum::<f64>() + self.b[i] * u) / w;
                }
            };
            let mut guards = |&level: &i8, t: f64, z: &[f64], o: &mut [f64]| {
                let e = self.r * t.sin() - cx(z);
                o[0] = relay_next(level, false, d, h).map_or(1.0, |(at, _)| e - at);
                o[1] = relay_next(level, true, d, h).map_or(-1.0, |(at, _)| e - at);
            };
            let mut on_step = |st: &Step| {
                if !swept {
                    return;
                }
                let hs = (st.t1 - st.t0) / 16.0;
                for j in 0..=16 {
                    st.eval(st.t0 + hs * j as f64, &mut buf);
                    let y = cx(&buf);
                    ymax = ymax.max(y);
                    ymin = ymin.min(y);
                }
            };
            let mut switch = |level: &mut i8, phi: f64, z: &mut Vec<f64>, index: usize| -> Result<(), String> {
                let Some((_, next)) = relay_next(*level, index == 1, d, h) else {
                    return Err("a relay guard fired without a switch".into());
                };
                let w = omega(phi);
                if edot(phi, z, *level, w).signum() != edot(phi, z, next, w).signum() {
                    return Err("a sliding motion on the relay's switching surface (sweep not simulated)".into());
                }
                *level = next;
                Ok(())
            };
            z = segments(
                &mut level,
                (0.0, z),
                (tau, &opts),
                (&mut switches, MAX_SEGMENTS * (1 + cycles / 100), "too many relay switches"),
                &mut rhs,
                &mut guards,
                &mut |_, _, _| {},
                &mut on_step,
                &mut switch,
            )?;
            if swept {
                if !(ymax.is_finite() && ymin.is_finite()) {
                    return Err("the sweep diverged".into());
                }
                out.cycles.push((omega(0.5 * tau), 0.5 * (ymax - ymin)));
            }
        }
        Ok(out)
    }
}

/// A failure of a segment run: the integrator's error or the caller's, as text.
struct SegmentFailure(String);

impl From<lure_ode::OdeError> for SegmentFailure {
    fn from(e: lure_ode::OdeError) -> Self {
        SegmentFailure(e.to_string())
    }
}

/// At a guard event: `(mode, t, state, guard index)`, switching the mode or resetting the
/// state (a saltation), or refusing.
type SwitchFn<'a, M> = dyn FnMut(&mut M, f64, &mut Vec<f64>, usize) -> Result<(), String> + 'a;

/// The caller's side of `segments`: what is set at each segment's start, what is done with
/// each step and at each guard event.
struct SegmentControl<'a, M> {
    t_end: f64,
    counter: &'a mut usize,
    max_segments: usize,
    too_many: &'static str,
    begin: &'a mut dyn FnMut(&mut M, f64, &[f64]),
    step: &'a mut dyn FnMut(&Step),
    switch: &'a mut SwitchFn<'a, M>,
}

impl<M> lure_ode::Control<M> for SegmentControl<'_, M> {
    type Error = SegmentFailure;

    fn segment(&mut self, mode: &mut M, t: f64, x: &[f64]) -> Result<Option<lure_ode::Segment>, SegmentFailure> {
        *self.counter += 1;
        if *self.counter > self.max_segments {
            return Err(SegmentFailure(self.too_many.into()));
        }
        (self.begin)(mode, t, x);
        Ok(Some(lure_ode::Segment { t_end: self.t_end, directions: vec![Crossing::Falling, Crossing::Rising] }))
    }

    fn step(&mut self, _mode: &M, step: &Step) {
        (self.step)(step);
    }

    fn event(
        &mut self,
        mode: &mut M,
        t: f64,
        x: &mut Vec<f64>,
        stop: &Stop,
    ) -> Result<lure_ode::Action, SegmentFailure> {
        match stop {
            Stop::End => Ok(lure_ode::Action::Stop),
            Stop::Event { index, .. } => {
                (self.switch)(mode, t, x, *index).map_err(SegmentFailure)?;
                Ok(lure_ode::Action::Continue)
            }
        }
    }
}

/// The segment loop of every forced-loop integration here, on the event engine
/// ([`lure_ode::drive`]): from $(t_0, x_0)$ to `t_end`, each segment with the two guards
/// (falling, rising) of the mode `begin` sets at its start, `switch` applied at each guard
/// event (a mode change, a reset of the state), at most `max_segments` segments counted in
/// `counter` (refused with `too_many` beyond). Returns the final state.
#[allow(clippy::too_many_arguments)]
fn segments<M>(
    mode: &mut M,
    (t0, x0): (f64, Vec<f64>),
    (t_end, opts): (f64, &Options),
    (counter, max_segments, too_many): (&mut usize, usize, &'static str),
    field: &mut lure_ode::ModeFn<'_, M>,
    guards: &mut lure_ode::ModeFn<'_, M>,
    begin: &mut dyn FnMut(&mut M, f64, &[f64]),
    step: &mut dyn FnMut(&Step),
    switch: &mut SwitchFn<'_, M>,
) -> Result<Vec<f64>, String> {
    let mut control = SegmentControl { t_end, counter, max_segments, too_many, begin, step, switch };
    // Every segment ends at an event or at t_end: the segment bound decides, never the engine's.
    let run = lure_ode::drive(mode, (t0, x0), opts, usize::MAX, field, guards, &mut control).map_err(|e| e.0)?;
    Ok(run.x)
}

/// Eigenvalues of a small real matrix by the workspace's real Schur form
/// ([`lure_numerics::schur::eigenvalues_of`]), largest modulus first (`None` when the iteration
/// does not converge).
pub(crate) fn eigenvalues(m: &DMatrix<f64>) -> Option<Vec<Complex64>> {
    let mut v = lure_numerics::schur::eigenvalues_of(m).ok()?;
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

/// Newton's method on $P^k(x_0) - x_0 = 0$ at fixed $\lambda$ ($P$ the one-period map, its
/// Jacobian the product of the $k$ monodromy matrices; at most 30 iterations, converged as
/// [`newton_at`]).
fn newton_k(lp: &ForcedLoop, guess: &DVector<f64>, lambda: f64, k: usize) -> Option<DVector<f64>> {
    let n = lp.n();
    let mut u = guess.clone();
    for _ in 0..30 {
        let (mut x, mut m) = (u.clone(), DMatrix::identity(n, n));
        for _ in 0..k {
            let p = lp.period(&x, lambda, false).ok()?;
            m = &p.m * m;
            x = p.x;
        }
        let step = (&m - DMatrix::identity(n, n)).lu().solve(&(&x - &u))?;
        u -= &step;
        if !u.iter().all(|x| x.is_finite()) || u.amax() > 1e6 * (1.0 + guess.amax()) {
            return None;
        }
        if step.amax() <= 1e-12 * (1.0 + u.amax()) {
            return Some(u);
        }
    }
    None
}

/// The orbit of period $k \cdot 2\pi/\omega$ through `u` at the grid frequency `w`: its
/// amplitude and $|Y_1|$ (at $\omega$) over the $k$ periods, its Floquet multipliers (of
/// $P^k$), or `None` when it is a period-1 orbit (or of a period dividing $k$) or cannot be
/// measured.
fn orbit_k(lp: &ForcedLoop, u: &DVector<f64>, w: f64, k: usize) -> Option<ForcedOrbit> {
    let n = lp.n();
    let lambda = w.ln();
    let (mut x, mut m) = (u.clone(), DMatrix::identity(n, n));
    let (mut hi, mut lo, mut s, mut c) = (f64::NEG_INFINITY, f64::INFINITY, 0.0, 0.0);
    for j in 0..k {
        let p = lp.period(&x, lambda, true).ok()?;
        if !p.consistent {
            return None;
        }
        // A fixed point of P (k = 2, 3 have no other proper divisor than 1).
        if j == 0 && (&p.x - u).amax() <= 1e-6 * (1.0 + u.amax()) {
            return None;
        }
        let (h, l) = lp.extremes(&p.steps);
        hi = hi.max(h);
        lo = lo.min(l);
        s += p.fourier.0;
        c += p.fourier.1;
        m = &p.m * m;
        x = p.x;
    }
    let floquet = eigenvalues(&m)?;
    let stable = floquet.iter().all(|z| z.norm() < 1.0);
    Some(ForcedOrbit {
        frequency: w,
        amplitude: 0.5 * (hi - lo),
        fundamental_amplitude: s.hypot(c) / (std::f64::consts::PI * k as f64),
        stable,
        floquet,
        period_multiple: k as u32,
        initial_state: u.as_slice().to_vec(),
    })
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
    let mut inconsistent = 0usize;
    // Period-doubling points (lambda, u) of the branches.
    let mut doublings: Vec<(f64, DVector<f64>)> = Vec::new();
    let same = |a: &DVector<f64>, b: &DVector<f64>| (a - b).amax() <= 1e-6 * (1.0 + b.amax());
    for (w0, x0, dir) in starts {
        // Skip a start whose corrected orbit is already on a traced branch.
        let k0 = if dir == Direction::Increasing { 0 } else { ws.len() - 1 };
        // The same test before continuing, on the start corrected at fixed frequency (a few
        // periods instead of a whole branch traced a second time).
        if let Some(u0) = newton_at(&lp, &x0, w0.ln()) {
            if found[k0].iter().any(|(x, _)| same(x, &u0)) {
                continue;
            }
        }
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
                if !p.consistent {
                    inconsistent += 1;
                    continue;
                }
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
                Ok(p) if !p.consistent => out.warnings.push(format!(
                    "the exact fold at w = {wf:.9} is left out: the relay's level at t = 0 is not the one its input arrives with"
                )),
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
            doublings.push((ev.point.lambda, ev.point.u.clone()));
        }
        if br.stop.is_exhausted() {
            out.warnings.push(format!("the exact branch from w = {w0:.6} ended on a budget ({:?})", br.stop));
        }
    }
    if unconverged > 0 {
        out.warnings.push(format!("{unconverged} grid point(s) of the exact branches did not converge (Newton at fixed frequency) and are missing"));
    }
    if inconsistent > 0 {
        out.warnings.push(format!("{inconsistent} relay orbit(s) left out: the relay's level at t = 0 is not the one its input arrives with from its last extremum (an orbit switching more than once per threshold and period)"));
    }
    period_doubled_orbits(&lp, &doublings, &ws, &mut found, &mut out.warnings);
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

/// Grid frequencies searched on each side of a period doubling.
const DOUBLING_NEIGHBOURS: usize = 3;

/// The orbits of period $2\cdot2\pi/\omega$ born where a Floquet multiplier crosses $-1$:
/// at the [`DOUBLING_NEIGHBOURS`] grid frequencies on each side of each doubling point
/// $(\lambda^*, u^*)$, Newton on $P^2(x) = x$ ([`newton_k`]) from the period-1 orbit there
/// displaced by $\pm\delta v$, $v$ the null vector of $M(u^*) + I$ (the eigenvector of the
/// multiplier $-1$, from the SVD) and $\delta/(1 + \lVert u\rVert_\infty)$ from 0.02 to 0.5:
/// near a doubling the period-2 orbit lies along $v$ at a distance growing like
/// $\sqrt{|\lambda - \lambda^*|}$ (Kuznetsov, *Elements of Applied Bifurcation Theory*, 3rd
/// ed. 2004, §4.5). Each orbit found (not a fixed point of $P$, not one already found or its
/// image under $P$) joins `found` with `period_multiple` 2; a doubling near which none is found
/// is a warning.
fn period_doubled_orbits(
    lp: &ForcedLoop,
    doublings: &[(f64, DVector<f64>)],
    ws: &[f64],
    found: &mut [Vec<(DVector<f64>, ForcedOrbit)>],
    warnings: &mut Vec<String>,
) {
    let n = lp.n();
    for (lpd, upd) in doublings {
        let Ok(p) = lp.period(upd, *lpd, false) else { continue };
        let svd = (&p.m + DMatrix::identity(n, n)).svd(false, true);
        let Some(vt) = svd.v_t else { continue };
        let imin = svd.singular_values.imin();
        let v = vt.row(imin).transpose();
        let wpd = lpd.exp();
        let i = ws.partition_point(|w| *w < wpd);
        let lo = i.saturating_sub(DOUBLING_NEIGHBOURS);
        let hi = (i + DOUBLING_NEIGHBOURS).min(ws.len());
        let mut any = false;
        for k in lo..hi {
            let w = ws[k];
            let base = found[k]
                .iter()
                .filter(|(_, o)| o.period_multiple == 1)
                .map(|(x, _)| x)
                .min_by(|a, b| (*a - upd).amax().total_cmp(&(*b - upd).amax()))
                .cloned()
                .unwrap_or_else(|| upd.clone());
            let scale = 1.0 + base.amax();
            for d in [0.02, 0.05, 0.1, 0.2, 0.5] {
                for sign in [1.0, -1.0] {
                    let guess = &base + &v * (sign * d * scale);
                    let Some(x) = newton_k(lp, &guess, w.ln(), 2) else { continue };
                    let Some(orbit) = orbit_k(lp, &x, w, 2) else { continue };
                    let image = lp.period(&x, w.ln(), false).map(|p| p.x).ok();
                    let seen = found[k].iter().any(|(y, o)| {
                        o.period_multiple == 2
                            && ((y - &x).amax() <= 1e-6 * scale
                                || image.as_ref().is_some_and(|im| (y - im).amax() <= 1e-6 * scale))
                    });
                    any = true;
                    if !seen {
                        found[k].push((x, orbit));
                    }
                }
            }
        }
        if !any {
            warnings.push(format!(
                "no orbit of period 2 x 2pi/w found at the grid frequencies beside the period doubling at w = {wpd:.6}"
            ));
        }
    }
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
/// ([`crate::continue_prediction_within_budget`], as `lure analyze` pairs them) and the
/// orbits Newton's method finds from each of `guesses` (orbits at a neighbouring gain),
/// duplicates removed, ascending amplitude.
fn orbits_at(g: &Tf, e: &Element, k: f64, guesses: &[GainOrbit]) -> Vec<GainOrbit> {
    let Some(gk) = scaled(g, k) else { return Vec::new() };
    let mut out: Vec<GainOrbit> = Vec::new();
    let push = |o: &crate::ExactOrbit, out: &mut Vec<GainOrbit>| {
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
            if let Ok(Continuation::Paired(o)) = crate::continue_prediction_within_budget(&gk, e, &preds, i) {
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
            crate::continue_prediction_within_budget(&gk, e, std::slice::from_ref(p), 0)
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
