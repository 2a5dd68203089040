//! Event-exact simulation of a linear plant under a switching law on $\sigma = k^Tx - \sigma_0$,
//! with a matched disturbance and actuator dead time: the engine of `lure-design`'s sliding-mode
//! control and relay-feedback experiment, and of the exact relay orbits of plants with dead time.
//!
//! $$\dot x = Ax + b\,\big(u_a(t) + d(t)\big),\qquad \sigma = k^Tx - \sigma_0,$$
//! with the commanded input $u = -M\operatorname{sgn}\sigma$ (a relay, optionally with
//! hysteresis $h$: it switches to $-M$ when $\sigma$ rises through $+h$ and to $+M$ when it
//! falls through $-h$) or $u = -M\operatorname{sat}(\sigma/\varphi)$ (a boundary layer), and an
//! actuator between $u$ and $u_a$: a transport delay $\tau$ (for the relay) and/or a chain of
//! $q$ first-order lags $1/(T_as + 1)^q$ (fast unmodelled poles).
//!
//! Switches happen only at located events (the guards of [`crate::integrate`]); a delayed
//! relay switch is scheduled $\tau$ after the crossing and the integration stops exactly there,
//! so the delayed loop is simulated exactly, not with a history buffer. When the surface
//! $\sigma = 0$ attracts from both sides ($\dot\sigma > 0$ under $+M$ and $\dot\sigma < 0$ under
//! $-M$) the state slides on it with Filippov's equivalent control
//! $u_{eq} = -k^TAx/(k^Tb) - d(t)$ (Filippov 1960; Utkin 1977) until $|u_{eq}|$ reaches $M$.

use crate::dopri::{integrate, Crossing, Options, Outcome, Step, Stop};
use crate::error::SimError;
use lure_lti::Tf;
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
    /// Integrator tolerances.
    pub ode: Options,
    /// Largest number of switches before giving up.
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
        let rational = crate::delay::strictly_proper_part(g)?;
        let ss = rational.to_state_space().map_err(|e| SimError::Plant(e.to_string()))?;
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
                    return Err(SimError::Plant(
                        "an actuator delay is simulated exactly for relay laws only; model the boundary-layer actuator by its lag".into(),
                    ));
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
            return Err(SimError::Plant("a relay history needs a relay law".into()));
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
        let m = self.law.amplitude();
        let lag = self.actuator.lag;
        let delay = self.actuator.delay;
        let q = self.actuator.states();
        let nz = n + q;
        let mut z = x0.to_vec();
        let mut t = 0.0;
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
        let mut tr = SwitchedTrace::default();
        let mut next_sample = 0usize;
        let dt = opts.dt;
        let mut sliding_since: Option<f64> = if mode == Mode::Sliding { Some(0.0) } else { None };
        let record = |tr: &mut SwitchedTrace, t: f64, z: &[f64], u: f64| {
            tr.t.push(t);
            tr.x.push(z[..n].to_vec());
            tr.sigma.push(self.sigma(z));
            tr.u.push(u);
        };
        let mut recent: std::collections::VecDeque<f64> = std::collections::VecDeque::new();
        loop {
            let seg_end = pending.front().map_or(opts.t_end, |p| p.0.min(opts.t_end));
            // The command delivered to the actuator in this segment, as a function of (t, z).
            let (mode_now, level_now) = (mode, applied_level);
            let cmd = move |t: f64, z: &[f64]| self.command(mode_now, level_now, t, z);
            let applied = move |t: f64, z: &[f64]| if q > 0 { z[n + q - 1] } else { cmd(t, z) };
            if tr.t.is_empty() {
                record(&mut tr, t, &z, applied(t, &z));
                next_sample = 1;
            }
            let mut f = |tt: f64, zz: &[f64], out: &mut [f64]| {
                let u = applied(tt, zz) + self.d(tt);
                for i in 0..n {
                    let mut v = self.b[i] * u;
                    for j in 0..n {
                        v += self.a[(i, j)] * zz[j];
                    }
                    out[i] = v;
                }
                for j in 0..q {
                    let input = if j == 0 { cmd(tt, zz) } else { zz[n + j - 1] };
                    out[n + j] = (input - zz[n + j]) / lag;
                }
            };
            let (dirs, kind): (Vec<Crossing>, u8) = match (mode, self.law) {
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
            let h = match self.law {
                Law::Relay { hysteresis, .. } => hysteresis,
                Law::BoundaryLayer { width, .. } => width,
            };
            let mut guards = |tt: f64, zz: &[f64], out: &mut [f64]| match kind {
                // The threshold is moved by the smallest positive double towards the side the
                // relay is on, so that a start exactly on it (sigma = 0) counts as that side.
                0 => {
                    out[0] = if matches!(mode_now, Mode::Level(l) if l > 0.0) {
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
            };
            let mut samples: Vec<(f64, Vec<f64>)> = Vec::new();
            let mut on_step = |s: &Step| {
                let mut buf = vec![0.0; nz];
                while (next_sample as f64) * dt <= s.t1 + 1e-12 * dt && (next_sample as f64) * dt <= opts.t_end {
                    let ts = ((next_sample as f64) * dt).min(s.t1);
                    s.eval(ts, &mut buf);
                    samples.push((ts, buf.clone()));
                    next_sample += 1;
                }
            };
            let out = if seg_end > t {
                integrate(&mut f, t, &z, seg_end, &opts.ode, &dirs, &mut guards, &mut on_step)?
            } else {
                Outcome { t, x: z.clone(), stop: Stop::End, steps: 0, evaluations: 0 }
            };
            for (ts, zs) in &samples {
                if *ts > t && *ts < out.t {
                    record(&mut tr, *ts, zs, applied(*ts, zs));
                }
            }
            t = out.t;
            z = out.x;
            let at_end = t >= opts.t_end;
            // Transition.
            let mut switched = false;
            match out.stop {
                Stop::End => {
                    if let Some(&(ts, level)) = pending.front() {
                        if ts <= t {
                            pending.pop_front();
                            applied_level = level;
                            if q == 0 {
                                record(&mut tr, t, &z, level);
                                tr.input_jumps.push(t);
                            }
                        }
                    }
                }
                Stop::Event { index, .. } => {
                    switched = true;
                    match mode {
                        Mode::Level(l) => {
                            if self.can_slide() && self.attracts(t, &z, m) {
                                mode = Mode::Sliding;
                                sliding_since = Some(t);
                            } else {
                                let new = -l;
                                mode = Mode::Level(new);
                                if delay > 0.0 {
                                    pending.push_back((t + delay, new * m));
                                } else {
                                    applied_level = new * m;
                                    if q == 0 {
                                        tr.input_jumps.push(t);
                                    }
                                }
                            }
                        }
                        Mode::Sliding => {
                            let new = if index == 0 { 1.0 } else { -1.0 };
                            mode = Mode::Level(new);
                            applied_level = new * m;
                            if let Some(s) = sliding_since.take() {
                                tr.sliding.push((s, t));
                            }
                        }
                        Mode::Region(r) => {
                            mode = Mode::Region(match (r, index) {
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
                if matches!(self.law, Law::Relay { .. }) {
                    tr.switch_times.push(t);
                    if tr.switch_times.len() > opts.max_switches {
                        return Err(SimError::TooManySwitches { max_switches: opts.max_switches, time: t });
                    }
                }
                recent.push_back(t);
                if recent.len() > 200 {
                    recent.pop_front();
                }
                if recent.len() == 200 {
                    let window = t - recent[0];
                    // Accumulating switches: 200 within a negligible window, or 200 whose full
                    // periods shrink monotonically down to a millionth of the run (a switching
                    // frequency growing without bound, as a relay closing a loop of relative
                    // degree two does).
                    let periods: Vec<f64> = (2..recent.len()).map(|i| recent[i] - recent[i - 2]).collect();
                    let shrinking = periods.windows(2).all(|p| p[1] <= p[0] * (1.0 + 1e-9))
                        && periods[periods.len() - 1] < 1e-6 * opts.t_end;
                    if window <= 1e-9 * (1.0 + t.abs()) || shrinking {
                        return Err(SimError::Zeno { time: t, count: 200, window });
                    }
                }
                let u = if q > 0 { z[n + q - 1] } else { self.command(mode, applied_level, t, &z) };
                record(&mut tr, t, &z, u);
            }
            if at_end {
                if tr.t.last().is_none_or(|&tl| tl < t) {
                    let u = if q > 0 { z[n + q - 1] } else { self.command(mode, applied_level, t, &z) };
                    record(&mut tr, t, &z, u);
                }
                if let Some(s) = sliding_since.take() {
                    tr.sliding.push((s, t));
                }
                return Ok(tr);
            }
        }
    }
}

/// `v` if it is finite and positive, else the typed error naming `field`.
pub(crate) fn positive(field: &'static str, v: f64) -> Result<f64, SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(SimError::InvalidOption { field, requirement: "a finite number > 0", value: v })
    }
}

fn non_negative(field: &'static str, v: f64) -> Result<f64, SimError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(SimError::InvalidOption { field, requirement: "a finite number >= 0", value: v })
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
