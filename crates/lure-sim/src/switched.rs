//! Event-exact simulation of a linear plant under a switching law on $\sigma = k^Tx - \sigma_0$,
//! with a matched disturbance and actuator dead time: the engine of `lure-design`'s sliding-mode
//! control and relay-feedback experiment, and of the exact relay orbits of plants with dead time.
//!
//! $$\dot x = Ax + b\\,\big(u_a(t) + d(t)\big),\qquad \sigma = k^Tx - \sigma_0,$$
//! with the commanded input $u = -M\operatorname{sgn}\sigma$ (a relay, optionally with
//! hysteresis $h$: it switches to $-M$ when $\sigma$ rises through $+h$ and to $+M$ when it
//! falls through $-h$) or $u = -M\operatorname{sat}(\sigma/\varphi)$ (a boundary layer), and an
//! actuator between $u$ and $u_a$: a transport delay $\tau$ (for the relay) and/or a chain of
//! $q$ first-order lags $1/(T_as + 1)^q$ (fast unmodelled poles).
//!
//! Switches happen only at located events (the guards of [`lure_ode::integrate`]); a delayed
//! relay switch is scheduled $\tau$ after the crossing and the integration stops exactly there,
//! so the delayed loop is simulated exactly, not with a history buffer. When the surface
//! $\sigma = 0$ attracts from both sides ($\dot\sigma > 0$ under $+M$ and $\dot\sigma < 0$ under
//! $-M$) the state slides on it with Filippov's equivalent control
//! $u_{eq} = -k^TAx/(k^Tb) - d(t)$ (Filippov 1960; Utkin 1977) until $|u_{eq}|$ reaches $M$.

use crate::error::{non_negative, positive, SimError};
use crate::linear::linear_rate;
use lure_lti::Tf;
use lure_ode::{drive, Action, Control, Crossing, Options, Segment, Step, Stop};
use nalgebra::{DMatrix, DVector};

/// The switching law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Law {
    /// $u = -M\operatorname{sgn}\sigma$ with hysteresis half-width $h \ge 0$.
    Relay {
        /// Output level $M > 0$.
        amplitude: f64,
        /// Hysteresis half-width $h \ge 0$.
        hysteresis: f64,
    },
    /// $u = -M\operatorname{sat}(\sigma/\varphi)$.
    BoundaryLayer {
        /// Output level $M > 0$.
        amplitude: f64,
        /// Layer half-width $\varphi > 0$.
        width: f64,
    },
}

impl Law {
    /// The output level $M$.
    pub fn amplitude(&self) -> f64 {
        match *self {
            Law::Relay { amplitude, .. } | Law::BoundaryLayer { amplitude, .. } => amplitude,
        }
    }
}

/// Unmodelled actuator dynamics between the commanded and the applied input.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Actuator {
    /// Transport delay $\tau \ge 0$ (relay laws only).
    pub delay: f64,
    /// Time constant $T_a \ge 0$ of the fast poles (0: none).
    pub lag: f64,
    /// Number $q$ of repeated fast poles $1/(T_as + 1)^q$ (used when `lag > 0`; 0 counts as 1).
    pub lag_order: usize,
}

impl Actuator {
    /// The number of actuator states.
    pub fn states(&self) -> usize {
        if self.lag > 0.0 {
            self.lag_order.max(1)
        } else {
            0
        }
    }
}

/// The plant and the law.
pub struct SwitchedLoop<'a> {
    /// State matrix $A$.
    pub a: DMatrix<f64>,
    /// Input vector $b$.
    pub b: DVector<f64>,
    /// Switching-function gradient $k$.
    pub k: DVector<f64>,
    /// Offset $\sigma_0$ (e.g. a reference).
    pub offset: f64,
    /// The law.
    pub law: Law,
    /// The actuator.
    pub actuator: Actuator,
    /// A matched disturbance $d(t)$, added to the applied input.
    pub disturbance: Option<&'a dyn Fn(f64) -> f64>,
}

/// The state of a relay with a delayed actuator at the start of a simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelayHistory<'a> {
    /// The relay's current level, $+1$ or $-1$.
    pub level: f64,
    /// The input the plant receives now ($\pm M$).
    pub applied: f64,
    /// Switches still on their way through the delay: (time, new input $\pm M$), ascending.
    pub in_flight: &'a [(f64, f64)],
}

/// Options of [`SwitchedLoop::simulate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchedOptions {
    /// End time $T > 0$.
    pub t_end: f64,
    /// Sampling interval (switching instants are sampled as well).
    pub dt: f64,
    /// Integrator tolerances: `rtol` as given; `atol` and `divergence_bound` are relative,
    /// multiplied by the size of the (balanced) state, the larger of its initial size and the
    /// loop's amplitude scale seen through the output map.
    pub ode: Options,
    /// Largest number of switches before giving up ([`SimError::TooManySwitches`]).
    pub max_switches: usize,
}

impl SwitchedOptions {
    /// Options for a run of length `t_end` sampled 4000 times.
    pub fn new(t_end: f64) -> Self {
        SwitchedOptions { t_end, dt: t_end / 4000.0, ode: Options::default(), max_switches: 2_000_000 }
    }
}

/// A simulated response.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SwitchedTrace {
    /// Sample times, ascending (every `dt` and every event).
    pub t: Vec<f64>,
    /// Plant states at the samples.
    pub x: Vec<Vec<f64>>,
    /// $\sigma$ at the samples.
    pub sigma: Vec<f64>,
    /// The input applied to the plant (after the actuator, before the disturbance).
    pub u: Vec<f64>,
    /// Times of the relay's switches (commanded, before any delay) and of entering and leaving
    /// a sliding motion.
    pub switch_times: Vec<f64>,
    /// Sliding intervals $[t_{start}, t_{end}]$ (an unfinished one ends at the end time).
    pub sliding: Vec<(f64, f64)>,
    /// Times at which the applied input jumps (relay switches after the actuator delay; none
    /// with an actuator lag). Each is also a sample.
    pub input_jumps: Vec<f64>,
}

impl SwitchedTrace {
    /// The steady oscillation of $\sigma$ after time `from`: (half its peak-to-peak, the period).
    /// The period comes from the located switching instants (every second one); the extrema
    /// are the samples refined by the parabola through their neighbours, except where the
    /// applied input jumps (a kink, itself a sample). `None` with fewer than five switches or
    /// no variation.
    pub fn steady_oscillation(&self, from: f64) -> Option<(f64, f64)> {
        let sw: Vec<f64> = self.switch_times.iter().copied().filter(|t| *t >= from).collect();
        if sw.len() < 5 {
            return None;
        }
        let k = (sw.len() - 1) / 2;
        let period = (sw[2 * k] - sw[0]) / k as f64;
        let i0 = self.t.iter().position(|t| *t >= from)?;
        let y = &self.sigma;
        let is_kink = |t: f64| self.input_jumps.binary_search_by(|p| p.total_cmp(&t)).is_ok();
        let (mut hi, mut lo) = (f64::NEG_INFINITY, f64::INFINITY);
        for i in i0.max(1)..y.len().saturating_sub(1) {
            let (a, b, c) = (y[i - 1], y[i], y[i + 1]);
            if !((b >= a && b >= c) || (b <= a && b <= c)) {
                continue;
            }
            let v = if is_kink(self.t[i]) {
                b
            } else {
                let (ha, hc) = (self.t[i] - self.t[i - 1], self.t[i + 1] - self.t[i]);
                let (d1, d2) = ((b - a) / ha, (c - b) / hc);
                let curv = (d2 - d1) / (0.5 * (ha + hc));
                let slope = d1 + 0.5 * curv * ha;
                let s = if curv != 0.0 { -slope / curv } else { 0.0 };
                if curv != 0.0 && s.abs() <= ha.max(hc) {
                    b + slope * s + 0.5 * curv * s * s
                } else {
                    b
                }
            };
            hi = hi.max(v);
            lo = lo.min(v);
        }
        (hi > lo).then_some((0.5 * (hi - lo), period))
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    /// Relay output $\pm M$ (the sign).
    Level(f64),
    /// Sliding on $\sigma = 0$.
    Sliding,
    /// Boundary-layer region: $+1$ above, $0$ inside, $-1$ below.
    Region(i8),
}

impl SwitchedLoop<'static> {
    /// Relay feedback around $G$ (unity negative feedback, $r = 0$): $\sigma = y$, so
    /// $u = -M\operatorname{sgn}(y) = M\operatorname{sgn}(e)$, with $G$'s dead time as the actuator
    /// delay. Returns the loop and the plant order.
    ///
    /// # Errors
    /// A plant that is not strictly proper; invalid coefficients.
    pub fn relay_feedback(g: &Tf, output: f64, hysteresis: f64) -> Result<(Self, usize), SimError> {
        let rational = crate::linear::strictly_proper_part(g)?;
        let ss = rational.to_state_space()?;
        let n = ss.order();
        let lp = SwitchedLoop {
            a: ss.a,
            b: ss.b,
            k: DVector::from_iterator(n, ss.c.iter().copied()),
            offset: 0.0,
            law: Law::Relay { amplitude: output, hysteresis },
            actuator: Actuator { delay: g.delay(), ..Actuator::default() },
            disturbance: None,
        };
        Ok((lp, n))
    }
}

impl SwitchedLoop<'_> {
    fn n(&self) -> usize {
        self.a.nrows()
    }

    fn check(&self) -> Result<(), SimError> {
        let n = self.n();
        if self.a.ncols() != n || n == 0 {
            return Err(SimError::Dimension { field: "A", expected: n.max(1), got: self.a.ncols() });
        }
        if self.b.len() != n {
            return Err(SimError::Dimension { field: "b", expected: n, got: self.b.len() });
        }
        if self.k.len() != n {
            return Err(SimError::Dimension { field: "k", expected: n, got: self.k.len() });
        }
        match self.law {
            Law::Relay { amplitude, hysteresis } => {
                positive("amplitude", amplitude)?;
                non_negative("hysteresis", hysteresis)?;
            }
            Law::BoundaryLayer { amplitude, width } => {
                positive("amplitude", amplitude)?;
                positive("boundary_layer", width)?;
                if self.actuator.delay > 0.0 {
                    return Err(SimError::DelayedBoundaryLayer);
                }
            }
        }
        non_negative("actuator_delay", self.actuator.delay)?;
        non_negative("actuator_lag", self.actuator.lag)?;
        Ok(())
    }

    fn sigma(&self, x: &[f64]) -> f64 {
        self.k.iter().zip(x).map(|(k, x)| k * x).sum::<f64>() - self.offset
    }

    fn d(&self, t: f64) -> f64 {
        self.disturbance.map_or(0.0, |d| d(t))
    }

    /// $k^TAx$ and $k^Tb$.
    fn sigma_rates(&self, x: &[f64]) -> (f64, f64) {
        let n = self.n();
        let mut kax = 0.0;
        for i in 0..n {
            let mut ax = 0.0;
            for j in 0..n {
                ax += self.a[(i, j)] * x[j];
            }
            kax += self.k[i] * ax;
        }
        (kax, self.k.dot(&self.b))
    }

    fn u_eq(&self, t: f64, x: &[f64]) -> f64 {
        let (kax, kb) = self.sigma_rates(x);
        -kax / kb - self.d(t)
    }

    /// Whether the surface attracts from both sides at `x` (ideal relay, no actuator).
    fn attracts(&self, t: f64, x: &[f64], m: f64) -> bool {
        let (kax, kb) = self.sigma_rates(x);
        let d = self.d(t);
        kb > 0.0 && kax + kb * (m + d) > 0.0 && kax + kb * (-m + d) < 0.0
    }

    /// The command delivered to the actuator in `mode` (relay levels after any delay).
    fn command(&self, mode: Mode, level: f64, t: f64, z: &[f64]) -> f64 {
        let m = self.law.amplitude();
        match (mode, self.law) {
            (Mode::Sliding, _) => self.u_eq(t, z),
            (Mode::Region(r), Law::BoundaryLayer { width, .. }) => {
                if r == 0 {
                    -m * self.sigma(z) / width
                } else {
                    -m * f64::from(r)
                }
            }
            _ => level,
        }
    }

    fn can_slide(&self) -> bool {
        matches!(self.law, Law::Relay { hysteresis, .. } if hysteresis == 0.0)
            && self.actuator.delay == 0.0
            && self.actuator.lag == 0.0
    }

    /// Simulates from the plant state `x0` (the actuator output starts at the first command).
    ///
    /// # Errors
    /// Invalid parameters or dimensions; the integrator's errors (divergence, step budget);
    /// [`SimError::Zeno`] when switches accumulate; more than
    /// [`SwitchedOptions::max_switches`] switches.
    pub fn simulate(&self, x0: &[f64], opts: &SwitchedOptions) -> Result<SwitchedTrace, SimError> {
        self.simulate_with_history(x0, None, opts)
    }

    /// Simulates from the plant state `x0` with a relay history (a relay law with an actuator
    /// delay); `None` is [`SwitchedLoop::simulate`]'s start from rest.
    ///
    /// # Errors
    /// As [`SwitchedLoop::simulate`]; a history for a law other than a relay.
    pub fn simulate_with_history(
        &self,
        x0: &[f64],
        history: Option<RelayHistory<'_>>,
        opts: &SwitchedOptions,
    ) -> Result<SwitchedTrace, SimError> {
        self.check()?;
        if history.is_some() && !matches!(self.law, Law::Relay { .. }) {
            return Err(SimError::HistoryWithoutRelay);
        }
        let n = self.n();
        if x0.len() != n {
            return Err(SimError::Dimension { field: "x0", expected: n, got: x0.len() });
        }
        if let Some(v) = x0.iter().find(|v| !v.is_finite()) {
            return Err(SimError::InvalidOption { field: "x0", requirement: "finite", value: *v });
        }
        positive("t_end", opts.t_end)?;
        positive("dt", opts.dt)?;
        if opts.t_end / opts.dt > 2e7 {
            return Err(SimError::InvalidOption { field: "dt", requirement: "at least t_end / 2e7", value: opts.dt });
        }
        opts.ode.validate()?;
        // The state is integrated in balanced coordinates x = D z (D diagonal, powers of two,
        // so the change is exact), with the absolute tolerance and the divergence bound taken
        // relative to the loop's own amplitude scale.
        let rho = self.frequency_scale();
        let d = companion_balance(&self.a, rho);
        let bal = SwitchedLoop {
            a: DMatrix::from_fn(n, n, |i, j| self.a[(i, j)] * d[j] / d[i]),
            b: DVector::from_fn(n, |i, _| self.b[i] / d[i]),
            k: DVector::from_fn(n, |i, _| self.k[i] * d[i]),
            offset: self.offset,
            law: self.law,
            actuator: self.actuator,
            disturbance: self.disturbance,
        };
        let z0: Vec<f64> = x0.iter().zip(&d).map(|(x, di)| x / di).collect();
        let s_sigma = self.sigma_scale(x0, rho);
        let kmax = bal.k.amax();
        let zmax = z0.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let mut scale = if kmax > 0.0 { zmax.max(s_sigma / kmax) } else { zmax };
        if self.actuator.states() > 0 {
            // The actuator's states carry the input, of size M.
            scale = if scale > 0.0 { scale.min(self.law.amplitude()) } else { self.law.amplitude() };
        }
        if !(scale.is_finite() && scale > 0.0) {
            scale = 1.0;
        }
        let mut run_opts = *opts;
        run_opts.ode.atol = opts.ode.atol * scale;
        run_opts.ode.divergence_bound = opts.ode.divergence_bound * scale;
        bal.run(&z0, &d, history, &run_opts)
    }

    /// The frequency scale of the loop: for a companion-form $A$ the largest modulus of the
    /// plant's poles (the roots of its characteristic polynomial) and of the roots of $k^T$ read
    /// as a polynomial in $d/dt$ (the surface's poles, or the plant's zeros); for any other $A$
    /// its row-sum norm (a bound on the poles' moduli); and the actuator's $1/\tau$ and $1/T_a$.
    /// 0 when none is defined (pure integrators, no actuator).
    pub fn frequency_scale(&self) -> f64 {
        let n = self.n();
        let mut rho: f64 = 0.0;
        if is_companion(&self.a) {
            let mut cp: Vec<f64> = (0..n).map(|j| -self.a[(n - 1, j)]).collect();
            cp.push(1.0);
            let kpoly: Vec<f64> = self.k.iter().copied().collect();
            for p in [cp, kpoly] {
                if p.len() > 1 && p[1..].iter().any(|c| *c != 0.0) {
                    if let Ok(r) = lure_lti::Poly::from_ascending(p).roots() {
                        rho = r.iter().fold(rho, |m, z| m.max(z.norm()));
                    }
                }
            }
        } else {
            rho = (0..n).map(|i| (0..n).map(|j| self.a[(i, j)].abs()).sum::<f64>()).fold(0.0, f64::max);
        }
        for tc in [self.actuator.delay, self.actuator.lag] {
            if tc > 0.0 {
                rho = rho.max(1.0 / tc);
            }
        }
        if rho.is_finite() {
            rho
        } else {
            0.0
        }
    }

    /// The amplitude scale of $\sigma$: the largest of $|\sigma(x_0)|$, the offset, the hysteresis
    /// or layer width, and $M$ times the gain from the input to $\sigma$ near the loop's
    /// frequency scale `rho` (the median of $|k^T(j\omega I - A)^{-1}b|$ over five frequencies
    /// around it, so that a pole on the imaginary axis cannot make it infinite).
    fn sigma_scale(&self, x0: &[f64], rho: f64) -> f64 {
        let width = match self.law {
            Law::Relay { hysteresis, .. } => hysteresis,
            Law::BoundaryLayer { width, .. } => width,
        };
        let mut s = self.sigma(x0).abs().max(self.offset.abs()).max(width);
        if rho > 0.0 {
            let n = self.n();
            let gain = median_gain(rho, |w| {
                let m = DMatrix::<num_complex::Complex64>::from_fn(n, n, |i, j| {
                    let id = if i == j {
                        num_complex::Complex64::new(0.0, w)
                    } else {
                        num_complex::Complex64::new(0.0, 0.0)
                    };
                    id - self.a[(i, j)]
                });
                let rhs = DVector::<num_complex::Complex64>::from_fn(n, |i, _| self.b[i].into());
                m.lu().solve(&rhs).map_or(f64::INFINITY, |x| {
                    x.iter().zip(self.k.iter()).map(|(xi, ki)| xi * *ki).sum::<num_complex::Complex64>().norm()
                })
            });
            if let Some(g) = gain {
                s = s.max(self.law.amplitude() * g);
            }
        }
        s
    }

    /// The simulation proper, in the balanced coordinates (`d`: the scaling back, $x = Dz$).
    fn run(
        &self,
        x0: &[f64],
        dscale: &[f64],
        history: Option<RelayHistory<'_>>,
        opts: &SwitchedOptions,
    ) -> Result<SwitchedTrace, SimError> {
        let n = self.n();
        let m = self.law.amplitude();
        let lag = self.actuator.lag;
        let q = self.actuator.states();
        let mut z = x0.to_vec();
        let s0 = self.sigma(x0);
        // Initial mode.
        let mut mode = match self.law {
            Law::Relay { hysteresis, .. } => {
                if s0 > hysteresis || (s0 > 0.0 && hysteresis == 0.0) {
                    Mode::Level(-1.0)
                } else if s0 < -hysteresis || (s0 < 0.0 && hysteresis == 0.0) {
                    Mode::Level(1.0)
                } else if self.can_slide() && self.attracts(0.0, x0, m) {
                    Mode::Sliding
                } else {
                    // Inside the hysteresis band (or on the surface without attraction): the
                    // relay starts at the level that drives sigma towards zero from above.
                    Mode::Level(if s0 > 0.0 { -1.0 } else { 1.0 })
                }
            }
            Law::BoundaryLayer { width, .. } => Mode::Region(region(s0, width)),
        };
        // The command the actuator delivers now (relay with delay: the level before t = 0 is
        // taken to be the initial one).
        let mut applied_level = match mode {
            Mode::Level(l) => l * m,
            _ => 0.0,
        };
        let mut pending: std::collections::VecDeque<(f64, f64)> = std::collections::VecDeque::new();
        if let Some(hist) = history {
            mode = Mode::Level(if hist.level > 0.0 { 1.0 } else { -1.0 });
            applied_level = hist.applied;
            pending.extend(hist.in_flight.iter().copied());
        }
        if q > 0 {
            let c0 = match (mode, self.law) {
                (Mode::Level(l), _) => l * m,
                (Mode::Region(_), Law::BoundaryLayer { width, .. }) => -m * (s0 / width).clamp(-1.0, 1.0),
                _ => 0.0,
            };
            z.extend(std::iter::repeat_n(c0, q));
        }
        let mut st = Segmented { mode, level: applied_level, kind: 0 };
        let mut rec = SwitchedRecorder {
            lp: self,
            opts,
            dscale,
            tr: SwitchedTrace::default(),
            next_sample: 0,
            sliding_since: if mode == Mode::Sliding { Some(0.0) } else { None },
            recent: std::collections::VecDeque::new(),
            pending,
            samples: Vec::new(),
            t_start: 0.0,
        };
        let h = match self.law {
            Law::Relay { hysteresis, .. } => hysteresis,
            Law::BoundaryLayer { width, .. } => width,
        };
        drive(
            &mut st,
            (0.0, z),
            &opts.ode,
            usize::MAX,
            &mut |st, tt, zz, out| {
                let u = self.applied(st, tt, zz) + self.d(tt);
                linear_rate(&self.a, &self.b, &zz[..n], u, out);
                for j in 0..q {
                    let input = if j == 0 { self.command(st.mode, st.level, tt, zz) } else { zz[n + j - 1] };
                    out[n + j] = (input - zz[n + j]) / lag;
                }
            },
            &mut |st, tt, zz, out| match st.kind {
                // The threshold is moved by the smallest positive double towards the side the
                // relay is on, so that a start exactly on it (sigma = 0) counts as that side.
                0 => {
                    out[0] = if matches!(st.mode, Mode::Level(l) if l > 0.0) {
                        self.sigma(zz) - h - f64::MIN_POSITIVE
                    } else {
                        self.sigma(zz) + h + f64::MIN_POSITIVE
                    }
                }
                1 => {
                    let ueq = self.u_eq(tt, zz);
                    out[0] = ueq - m;
                    out[1] = ueq + m;
                }
                2 => out[0] = self.sigma(zz) - h,
                3 => {
                    out[0] = self.sigma(zz) - h;
                    out[1] = self.sigma(zz) + h;
                }
                4 => out[0] = self.sigma(zz) + h,
                _ => {}
            },
            &mut rec,
        )?;
        Ok(rec.tr)
    }

    /// The input the plant receives in state `st` (the last actuator state with a lag, else
    /// the command).
    fn applied(&self, st: &Segmented, t: f64, z: &[f64]) -> f64 {
        let (n, q) = (self.n(), self.actuator.states());
        if q > 0 {
            z[n + q - 1]
        } else {
            self.command(st.mode, st.level, t, z)
        }
    }
}

/// The switched loop's state between events: the law's mode, the relay level the actuator
/// delivers, and which guards hold.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Segmented {
    mode: Mode,
    level: f64,
    /// The guard set of the mode (0: relay level, 1: sliding exits, 2-4: boundary-layer
    /// regions above, inside, below; 5: none).
    kind: u8,
}

/// What [`SwitchedLoop::simulate`] records while the engine drives it, and the relay switches
/// in flight through the actuator delay.
struct SwitchedRecorder<'l, 'o, 'a> {
    lp: &'l SwitchedLoop<'a>,
    opts: &'o SwitchedOptions,
    dscale: &'o [f64],
    tr: SwitchedTrace,
    next_sample: usize,
    sliding_since: Option<f64>,
    recent: std::collections::VecDeque<f64>,
    pending: std::collections::VecDeque<(f64, f64)>,
    /// The dense-output samples of the current segment.
    samples: Vec<(f64, Vec<f64>)>,
    /// Where the current segment began.
    t_start: f64,
}

impl SwitchedRecorder<'_, '_, '_> {
    fn record(&mut self, t: f64, z: &[f64], u: f64) {
        let n = self.lp.n();
        self.tr.t.push(t);
        self.tr.x.push(z[..n].iter().zip(self.dscale).map(|(v, di)| v * di).collect());
        self.tr.sigma.push(self.lp.sigma(z));
        self.tr.u.push(u);
    }
}

impl Control<Segmented> for SwitchedRecorder<'_, '_, '_> {
    type Error = SimError;

    fn segment(&mut self, st: &mut Segmented, t: f64, z: &[f64]) -> Result<Option<Segment>, SimError> {
        let lp = self.lp;
        let seg_end = self.pending.front().map_or(self.opts.t_end, |p| p.0.min(self.opts.t_end));
        if self.tr.t.is_empty() {
            self.record(t, z, lp.applied(st, t, z));
            self.next_sample = 1;
        }
        let (dirs, kind): (Vec<Crossing>, u8) = match (st.mode, lp.law) {
            (Mode::Level(l), Law::Relay { .. }) => {
                (vec![if l > 0.0 { Crossing::Rising } else { Crossing::Falling }], 0)
            }
            (Mode::Sliding, _) => (vec![Crossing::Rising, Crossing::Falling], 1),
            (Mode::Region(r), _) => match r {
                1 => (vec![Crossing::Falling], 2),
                0 => (vec![Crossing::Rising, Crossing::Falling], 3),
                _ => (vec![Crossing::Rising], 4),
            },
            (Mode::Level(_), Law::BoundaryLayer { .. }) => (vec![], 5),
        };
        st.kind = kind;
        self.samples.clear();
        self.t_start = t;
        // A segment that would end before it begins (a switch in flight already due) is empty.
        Ok(Some(Segment { t_end: if seg_end > t { seg_end } else { t }, directions: dirs }))
    }

    fn step(&mut self, _st: &Segmented, s: &Step) {
        let (dt, t_end) = (self.opts.dt, self.opts.t_end);
        let mut buf = vec![0.0; s.r_len()];
        while (self.next_sample as f64) * dt <= s.t1 + 1e-12 * dt && (self.next_sample as f64) * dt <= t_end {
            let ts = ((self.next_sample as f64) * dt).min(s.t1);
            s.eval(ts, &mut buf);
            self.samples.push((ts, buf.clone()));
            self.next_sample += 1;
        }
    }

    fn event(&mut self, st: &mut Segmented, t: f64, z: &mut Vec<f64>, stop: &Stop) -> Result<Action, SimError> {
        let lp = self.lp;
        let (n, q) = (lp.n(), lp.actuator.states());
        let m = lp.law.amplitude();
        let delay = lp.actuator.delay;
        let t_start = self.t_start;
        for (ts, zs) in std::mem::take(&mut self.samples) {
            if ts > t_start && ts < t {
                let u = lp.applied(st, ts, &zs);
                self.record(ts, &zs, u);
            }
        }
        let at_end = t >= self.opts.t_end;
        // Transition.
        let mut switched = false;
        match *stop {
            Stop::End => {
                if let Some(&(ts, level)) = self.pending.front() {
                    if ts <= t {
                        self.pending.pop_front();
                        st.level = level;
                        if q == 0 {
                            self.record(t, z, level);
                            self.tr.input_jumps.push(t);
                        }
                    }
                }
            }
            Stop::Event { index, .. } => {
                switched = true;
                match st.mode {
                    Mode::Level(l) => {
                        if lp.can_slide() && lp.attracts(t, z, m) {
                            st.mode = Mode::Sliding;
                            self.sliding_since = Some(t);
                        } else {
                            let new = -l;
                            st.mode = Mode::Level(new);
                            if delay > 0.0 {
                                self.pending.push_back((t + delay, new * m));
                            } else {
                                st.level = new * m;
                                if q == 0 {
                                    self.tr.input_jumps.push(t);
                                }
                            }
                        }
                    }
                    Mode::Sliding => {
                        let new = if index == 0 { 1.0 } else { -1.0 };
                        st.mode = Mode::Level(new);
                        st.level = new * m;
                        if let Some(s) = self.sliding_since.take() {
                            self.tr.sliding.push((s, t));
                        }
                    }
                    Mode::Region(r) => {
                        st.mode = Mode::Region(match (r, index) {
                            (1, _) => 0,
                            (-1, _) => 0,
                            (_, 0) => 1,
                            _ => -1,
                        });
                    }
                }
            }
        }
        if switched {
            if matches!(lp.law, Law::Relay { .. }) {
                self.tr.switch_times.push(t);
                if self.tr.switch_times.len() > self.opts.max_switches {
                    return Err(SimError::TooManySwitches { max_switches: self.opts.max_switches, time: t });
                }
            }
            self.recent.push_back(t);
            if self.recent.len() > ACCUMULATION_WINDOW {
                self.recent.pop_front();
            }
            if let Some(err) = accumulation(self.recent.make_contiguous(), self.opts.t_end) {
                return Err(err);
            }
            let u = if q > 0 { z[n + q - 1] } else { lp.command(st.mode, st.level, t, z) };
            self.record(t, z, u);
        }
        if at_end {
            if self.tr.t.last().is_none_or(|&tl| tl < t) {
                let u = if q > 0 { z[n + q - 1] } else { lp.command(st.mode, st.level, t, z) };
                self.record(t, z, u);
            }
            if let Some(s) = self.sliding_since.take() {
                self.tr.sliding.push((s, t));
            }
            return Ok(Action::Stop);
        }
        Ok(Action::Continue)
    }
}

fn region(s: f64, width: f64) -> i8 {
    if s > width {
        1
    } else if s < -width {
        -1
    } else {
        0
    }
}

/// How many of the latest switching instants [`accumulation`] looks at.
pub(crate) const ACCUMULATION_WINDOW: usize = 64;

/// The largest ratio of consecutive full periods that counts as a geometric decrease.
const GEOMETRIC_RATIO: f64 = 0.99;

/// Whether the latest switching instants `recent` (ascending, the last
/// [`ACCUMULATION_WINDOW`] of them) show an accumulation before `t_end`.
///
/// With $P_i = t_{i+2} - t_i$ the full periods (two consecutive intervals, so that the
/// alternating intervals of an asymmetric oscillation compare like with like), the switches
/// accumulate when every ratio $P_{i+1}/P_i$ over the window is at most $q \le 0.99$: the
/// intervals then decrease at least geometrically, the remaining ones sum to at most
/// $P_{last}\\,q/(1 - q)$, and the limit point lies before that bound. Zeno behaviour is reported
/// only when the bound lies before `t_end` (the run cannot pass the limit point), with the
/// limit point estimated from the mean ratio $\bar q$ as $t_{last} + P_{last}\bar q^2/(1 - \bar q^2)$
/// (exact for intervals in a geometric progression). A decrease that is not geometric (intervals
/// shrinking like $1/k$, whose sum diverges: the frequency grows without bound but the
/// switches do not accumulate in finite time) is not Zeno behaviour; such a run ends at the
/// switch budget. The window of 64 switches spanning no more than $10^{-12}$ of the time axis
/// is reported separately: the integrator can no longer resolve the switches.
pub(crate) fn accumulation(recent: &[f64], t_end: f64) -> Option<SimError> {
    let n = recent.len();
    if n < ACCUMULATION_WINDOW {
        return None;
    }
    let t = recent[n - 1];
    let window = t - recent[0];
    if window <= 1e-12 * t_end.abs().max(t.abs()) {
        return Some(SimError::SwitchResolution { time: t, count: n, window });
    }
    let periods: Vec<f64> = (2..n).map(|i| recent[i] - recent[i - 2]).collect();
    let q = periods.windows(2).map(|p| p[1] / p[0]).fold(0.0f64, |a, r| if r.is_nan() { f64::NAN } else { a.max(r) });
    if !(q <= GEOMETRIC_RATIO) {
        return None;
    }
    let (first, last) = (periods[0], periods[periods.len() - 1]);
    if !(last > 0.0) {
        return None;
    }
    let bound = t + last * q / (1.0 - q);
    if bound >= t_end {
        return None;
    }
    let qm = (last / first).powf(1.0 / (periods.len() - 1) as f64);
    // Intervals d q^k after the last full period P = d_(L-2) + d_(L-1) sum to P q^2/(1 - q^2).
    let limit = t + last * qm * qm / (1.0 - qm * qm);
    Some(SimError::Zeno { time: limit, count: n, window: limit - recent[0] })
}

/// Whether `a` is a companion (phase-variable) matrix: ones on the superdiagonal, zeros
/// elsewhere above its last row.
fn is_companion(a: &DMatrix<f64>) -> bool {
    let n = a.nrows();
    (0..n.saturating_sub(1)).all(|i| (0..n).all(|j| a[(i, j)] == if j == i + 1 { 1.0 } else { 0.0 }))
}

/// The diagonal scaling $D = \operatorname{diag}(1, \rho, \rho^2, \dots)$ (each entry rounded to
/// a power of two) of a companion-form realisation with frequency scale $\rho$: its states are
/// successive derivatives, of sizes $\rho^i$ times the first, and $z = D^{-1}x$ has components
/// of one size, so that one absolute tolerance suits all of them. The identity for other
/// realisations, for $\rho = 0$, and when a power would leave the exponent range.
pub fn companion_balance(a: &DMatrix<f64>, rho: f64) -> Vec<f64> {
    let n = a.nrows();
    let ones = vec![1.0; n];
    if !(rho.is_finite() && rho > 0.0 && is_companion(a)) {
        return ones;
    }
    let l = rho.log2();
    let mut d = Vec::with_capacity(n);
    for i in 0..n {
        let e = (i as f64 * l).round();
        if e.abs() > 900.0 {
            return ones;
        }
        d.push(2f64.powi(e as i32));
    }
    d
}

/// The median of the finite values of `gain` at $\rho\\,e^{k/2}$, $k = -2, \dots, 2$ (`None`
/// when none is finite): a size of the frequency response near $\rho$ that a resonance at one
/// of the points cannot make infinite.
pub fn median_gain(rho: f64, gain: impl Fn(f64) -> f64) -> Option<f64> {
    let mut v: Vec<f64> = (-2..=2).map(|k| gain(rho * (0.5 * f64::from(k)).exp())).filter(|g| g.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::panic)]
    use super::*;

    /// Switching instants t_k = T(1 - q^k): intervals shrinking geometrically towards T.
    fn geometric(t_limit: f64, q: f64, count: usize) -> Vec<f64> {
        (1..=count).map(|k| t_limit * (1.0 - q.powi(k as i32))).collect()
    }

    #[test]
    fn geometric_switching_is_zeno_with_its_limit_point() {
        // Limit point T = 2 (sum of the geometric series), q = 0.9 per switch.
        let t = geometric(2.0, 0.9, 120);
        let recent = &t[t.len() - ACCUMULATION_WINDOW..];
        match accumulation(recent, 10.0) {
            Some(SimError::Zeno { time, count, .. }) => {
                assert_eq!(count, ACCUMULATION_WINDOW);
                // The remaining sum from t_120 is 2 * 0.9^120 exactly.
                assert!(approx::abs_diff_eq!(time, 2.0, epsilon = 1e-9), "limit point {time}");
            }
            other => panic!("{other:?}"),
        }
        // A limit point after the end time is no obstacle to the run: not reported.
        assert!(accumulation(recent, 2.0 - 1e-6).is_none());
        // Alternating intervals (an asymmetric oscillation) shrinking geometrically: the full
        // periods compare like with like.
        let mut t = vec![0.0];
        let (mut a, mut b) = (0.3, 0.1);
        for _ in 0..40 {
            t.push(t[t.len() - 1] + a);
            t.push(t[t.len() - 1] + b);
            a *= 0.8;
            b *= 0.8;
        }
        let limit = 0.4 / (1.0 - 0.8);
        let recent = &t[t.len() - ACCUMULATION_WINDOW..];
        match accumulation(recent, 10.0) {
            Some(SimError::Zeno { time, .. }) => {
                assert!(approx::abs_diff_eq!(time, limit, epsilon = 1e-3 * limit), "{time} vs {limit}")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn shrinking_like_one_over_k_or_steady_is_not_zeno() {
        // t_k = log k: intervals ~ 1/k, whose sum diverges: no accumulation point.
        let t: Vec<f64> = (1000..1000 + ACCUMULATION_WINDOW).map(|k| (k as f64).ln()).collect();
        assert!(accumulation(&t, 1e9).is_none());
        // A steady oscillation, with rounding noise, over a very long run.
        let t: Vec<f64> =
            (0..ACCUMULATION_WINDOW).map(|k| 1e6 + 2.2 * k as f64 * (1.0 + 1e-15 * (k % 3) as f64)).collect();
        assert!(accumulation(&t, 1e12).is_none());
        // Intervals that shrink geometrically for a while and then stop shrinking.
        let mut t = geometric(1.0, 0.9, 40);
        let last = t[t.len() - 1] - t[t.len() - 2];
        for k in 1..=40 {
            t.push(t[39] + last * k as f64);
        }
        assert!(accumulation(&t[t.len() - ACCUMULATION_WINDOW..], 10.0).is_none());
    }

    #[test]
    fn switches_at_the_resolution_of_the_time_axis_are_reported_as_such() {
        let t: Vec<f64> = (0..ACCUMULATION_WINDOW).map(|k| 5.0 + 1e-15 * k as f64).collect();
        assert!(matches!(accumulation(&t, 10.0), Some(SimError::SwitchResolution { count: 64, .. })));
    }

    #[test]
    fn companion_balance_uses_powers_of_the_frequency_scale() {
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -8e6, -12e4, -600.0]);
        // rho = 200 (poles at -200, three times): 2^8 = 256 is the nearest power of two.
        // rho^2 = 40000: 2^15 = 32768 is the nearest power of two.
        assert_eq!(companion_balance(&a, 200.0), vec![1.0, 256.0, 32768.0]);
        let modal = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -2.0]);
        assert_eq!(companion_balance(&modal, 2.0), vec![1.0, 1.0]);
        assert_eq!(companion_balance(&a, 0.0), vec![1.0, 1.0, 1.0]);
    }
}
