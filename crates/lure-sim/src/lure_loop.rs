//! Simulation of the Lur'e loop: $\dot x = Ax + Bu$, $y = Cx$, $e = r - y$, $u = f(e)$.
//!
//! The element switches only at located events: for a memoryless element at its breakpoints
//! (each region between breakpoints is integrated with that region's smooth piece of the
//! characteristic, [`Element::branch`]), for an element with memory at its guards (input
//! levels with a direction, and input reversals for backlash in contact, $\dot e = -C(Ax + Bu)$).
//! When a switching surface $e = b$ attracts from both sides ($\dot e < 0$ above and $\dot e > 0$
//! below) the state slides on it with Filippov's equivalent control
//! $u_{eq} = -CAx/(CB)$ (Filippov 1960; Utkin 1977), until $u_{eq}$ leaves the interval between
//! the two neighbouring outputs. Switches are reported as Zeno behaviour only when they are shown
//! to accumulate (intervals decreasing geometrically towards a limit point before the end time);
//! a run that spends its switch budget says so. Tolerances, the divergence bound and the
//! measures of a trace are relative to the loop's own scale ([`error_scale`]).

use crate::error::{PlantError, SimError};
use crate::linear::{linear_rate, output_rate};
use lure_lti::{StateSpace, Tf};
use lure_nonlinearities::{Direction, Element, Guard, State};
use lure_ode::{drive, Action, Crossing, Ending, Options, Segment, Step, Stop};
use nalgebra::{DMatrix, DVector};

/// Options of [`simulate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimOptions {
    /// End time $T > 0$.
    pub t_end: f64,
    /// Sampling interval (default $T/2000$).
    pub dt: Option<f64>,
    /// Initial plant output $y(0)$ (its derivatives start at 0).
    pub y0: f64,
    /// Constant reference $r$.
    pub reference: f64,
    /// Integrator tolerances: `rtol` as given; `atol` and `divergence_bound` are relative,
    /// multiplied by the size of the (balanced) state, the larger of its initial size and the
    /// loop's amplitude scale seen through the output map.
    pub ode: Options,
    /// Largest number of switches before giving up ([`SimError::TooManySwitches`]).
    pub max_switches: usize,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions { t_end: 50.0, dt: None, y0: 0.1, reference: 0.0, ode: Options::default(), max_switches: 1_000_000 }
    }
}

/// A simulated response.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trace {
    /// Sample times (every `dt` and every switching instant), ascending.
    pub t: Vec<f64>,
    /// Error $e = r - y$.
    pub e: Vec<f64>,
    /// Element output $u$.
    pub u: Vec<f64>,
    /// Plant output $y$.
    pub y: Vec<f64>,
    /// Number of switching events of the element (mode changes, including entering and leaving
    /// a sliding motion).
    pub switches: usize,
    /// Times at which a sliding motion began.
    pub sliding_starts: Vec<f64>,
    /// The final plant state.
    pub final_state: Vec<f64>,
}

/// A measured steady oscillation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Oscillation {
    /// Half the peak-to-peak of $e$ over the measured periods.
    pub amplitude: f64,
    /// $2\pi/T$ from the mean spacing of upward crossings of the mean.
    pub frequency: f64,
    /// Mean of $e$.
    pub mean: f64,
}

/// What $e$ does over the last part of a run ([`Trace::tail`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tail {
    /// $e$ varies over the window by at most $10^{-9}$ of its largest magnitude over the whole
    /// run: constant to the integrator's accuracy (settled, or moving too slowly to tell).
    Constant {
        /// Half the peak-to-peak of $e$ over the window.
        spread: f64,
    },
    /// $e$ moves monotonically over the window (no extremum between its samples).
    Monotone {
        /// $e$ at the start of the window.
        from: f64,
        /// $e$ at the end.
        to: f64,
    },
    /// $e$ varies but completes fewer than two full periods (three upward crossings of its
    /// mid-range) in the window: too short a window to judge an oscillation.
    Short {
        /// Half the peak-to-peak of $e$ over the window.
        amplitude: f64,
    },
    /// At least two full periods.
    Oscillating {
        /// The oscillation over the window.
        oscillation: Oscillation,
        /// Half the peak-to-peak of $e$ over the first full period of the window.
        first: f64,
        /// The same over the last full period.
        last: f64,
    },
}

impl Tail {
    /// Relative change of the half peak-to-peak between the first and the last full period
    /// below which an oscillation counts as steady.
    pub const STEADY_TOLERANCE: f64 = 0.01;

    /// The oscillation when it is steady: at least two full periods in the window, whose first
    /// and last have amplitudes within [`Tail::STEADY_TOLERANCE`] of each other.
    pub fn steady(&self) -> Option<Oscillation> {
        match *self {
            Tail::Oscillating { oscillation, first, last }
                if (last - first).abs() <= Self::STEADY_TOLERANCE * first.max(last) =>
            {
                Some(oscillation)
            }
            _ => None,
        }
    }
}

impl Trace {
    /// Classifies the last `fraction` of the run ([`Tail`]). Every threshold is relative to
    /// the trace itself: "constant" means a spread of $e$ at most $10^{-9}$ of the largest $|e|$
    /// over the whole run, so the verdict does not depend on the units of the problem.
    pub fn tail(&self, fraction: f64) -> Tail {
        let n = self.t.len();
        let t_last = self.t.last().copied().unwrap_or(0.0);
        let t_start = t_last - fraction * (t_last - self.t.first().copied().unwrap_or(0.0));
        let i0 = self.t.iter().position(|t| *t >= t_start).unwrap_or(n);
        let e = &self.e[i0.min(n)..];
        let t = &self.t[i0.min(n)..];
        let scale = self.e.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let (mn, mx) = e.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| (a.0.min(*v), a.1.max(*v)));
        if e.len() < 2 || !(mx > mn) {
            return Tail::Constant { spread: 0.0 };
        }
        let mean = 0.5 * (mn + mx);
        let amp = 0.5 * (mx - mn);
        if amp <= 1e-9 * scale {
            return Tail::Constant { spread: amp };
        }
        let mut turns = 0usize;
        let mut last_sign = 0.0f64;
        for w in e.windows(2) {
            let d = w[1] - w[0];
            if d != 0.0 {
                if last_sign != 0.0 && d.signum() != last_sign {
                    turns += 1;
                }
                last_sign = d.signum();
            }
        }
        if turns == 0 {
            return Tail::Monotone { from: e[0], to: e[e.len() - 1] };
        }
        let mut ups = Vec::new();
        for k in 1..e.len() {
            if e[k - 1] < mean && e[k] >= mean {
                let s = (mean - e[k - 1]) / (e[k] - e[k - 1]);
                ups.push((k, t[k - 1] + s * (t[k] - t[k - 1])));
            }
        }
        if ups.len() < 3 {
            return Tail::Short { amplitude: amp };
        }
        let half_range = |a: usize, b: usize| {
            let (lo, hi) = e[a..=b].iter().fold((f64::INFINITY, f64::NEG_INFINITY), |m, v| (m.0.min(*v), m.1.max(*v)));
            0.5 * (hi - lo)
        };
        let first = half_range(ups[0].0 - 1, ups[1].0);
        let last = half_range(ups[ups.len() - 2].0 - 1, ups[ups.len() - 1].0);
        let period = (ups[ups.len() - 1].1 - ups[0].1) / (ups.len() - 1) as f64;
        Tail::Oscillating {
            oscillation: Oscillation { amplitude: amp, frequency: 2.0 * std::f64::consts::PI / period, mean },
            first,
            last,
        }
    }

    /// Measures the steady oscillation of $e$ over the last `fraction` of the run: at least two
    /// full periods whose first and last amplitudes agree to 1 % ([`Tail::steady`]); `None`
    /// otherwise (a response that settles, drifts, still grows or decays, or a window too
    /// short — [`Trace::tail`] says which).
    pub fn oscillation(&self, fraction: f64) -> Option<Oscillation> {
        self.tail(fraction).steady()
    }
}

/// The element's mode while integrating the loop (the discrete state of the hybrid system).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mode {
    /// Memoryless element in region `k` (between breakpoints `k-1` and `k`).
    Region(usize),
    /// Element with memory.
    Memory(State),
    /// Sliding on breakpoint `k` (between regions `k` and `k + 1`).
    Sliding(usize),
}

/// The Lur'e loop as a hybrid system: the plant's realisation, the element, its breakpoints
/// and the reference, with the mode-dependent field ([`Loop::rhs`]) and guards
/// ([`Loop::guard_spec`], [`Loop::guard_value`]) that [`simulate`] and the orbit solvers drive.
pub struct Loop<'a> {
    /// The plant's realisation (balanced by [`Loop::balanced`]).
    pub ss: StateSpace,
    /// The element.
    pub e: &'a Element,
    /// The breakpoints of a memoryless element, ascending (none for an element with memory).
    pub bps: Vec<f64>,
    /// The constant reference $r$.
    pub r: f64,
    /// The amplitude scale of $e$ that tolerances on it are relative to.
    pub scale: f64,
    /// The realisation's diagonal scaling: the controllable canonical state is $x = Dz$.
    pub d: Vec<f64>,
}

impl<'a> Loop<'a> {
    /// The loop of a rational, strictly proper plant.
    ///
    /// # Errors
    /// [`PlantError::DeadTime`], [`PlantError::Biproper`], the realisation's errors.
    pub fn new(g: &Tf, e: &'a Element, r: f64) -> Result<Self, SimError> {
        if !g.is_rational() {
            return Err(PlantError::DeadTime.into());
        }
        let ss = g.to_state_space()?;
        if ss.d != 0.0 {
            return Err(PlantError::Biproper.into());
        }
        let n = ss.order();
        Ok(Loop {
            bps: if e.has_memory() { Vec::new() } else { e.breakpoints(1e300) },
            ss,
            e,
            r,
            scale: 1.0,
            d: vec![1.0; n],
        })
    }

    /// The loop in balanced coordinates $z = D^{-1}x$ (see
    /// [`crate::switched`]'s companion balance: the controllable canonical states are successive
    /// derivatives, $D = \operatorname{diag}(\rho^i)$ with $\rho$ the plant's frequency scale),
    /// with tolerances on $e$ relative to [`error_scale`].
    ///
    /// # Errors
    /// As [`Loop::new`]; the plant's frequency scale.
    pub fn balanced(g: &Tf, e: &'a Element, r: f64, y0: f64) -> Result<Self, SimError> {
        let mut lp = Loop::new(g, e, r)?;
        let rho = g.frequency_scale()?;
        let d = crate::switched::companion_balance(&lp.ss.a, rho);
        let n = lp.ss.order();
        lp.ss.a = DMatrix::from_fn(n, n, |i, j| lp.ss.a[(i, j)] * d[j] / d[i]);
        lp.ss.b = DVector::from_fn(n, |i, _| lp.ss.b[i] / d[i]);
        lp.ss.c = nalgebra::RowDVector::from_fn(n, |_, j| lp.ss.c[j] * d[j]);
        lp.d = d;
        lp.scale = error_scale(g, e, y0, r);
        Ok(lp)
    }
}

/// The input and output scales of an element: its breakpoint, threshold or half-gap, and the
/// output there (the relay's level, the saturation's limit, the quantiser's step); 0 for a
/// homogeneous element (square law, cubic) that has neither. A custom element's input scale is
/// its largest kink or jump, its output scale the largest finite $|f|$ at $0$ and at $\pm$ that.
pub fn element_scales(e: &Element) -> (f64, f64) {
    match e {
        Element::Saturation { slope, breakpoint } => (*breakpoint, slope * breakpoint),
        Element::DeadZone { slope, half_width } => (*half_width, slope * half_width),
        Element::Relay { output, deadzone, hysteresis } => (deadzone + hysteresis, *output),
        Element::Backlash { slope, gap } => (0.5 * gap, 0.5 * slope * gap),
        Element::Coulomb { force, .. } => (0.0, *force),
        Element::Quantizer { step } => (0.5 * step, *step),
        Element::SquareLaw { .. } | Element::Cubic { .. } => (0.0, 0.0),
        Element::Custom(c) => {
            let xin = c.jumps().iter().chain(c.kinks()).fold(0.0f64, |m, v| m.max(v.abs()));
            let out = [0.0, xin, -xin]
                .iter()
                .map(|x| e.characteristic(*x).abs())
                .filter(|v| v.is_finite())
                .fold(0.0f64, f64::max);
            (xin, out)
        }
    }
}

/// The amplitude scale $S$ of the loop's error $e$, the size that the simulator's tolerances,
/// its divergence bound and the measures of its traces are relative to:
/// $$S = \max\big(|y_0|,\ |r|,\ s_{in},\ s_{out}\\,|G|_\rho\big),$$
/// with $s_{in}$, $s_{out}$ the element's scales ([`element_scales`]) and $|G|_\rho$ the
/// median of $|G(j\omega)|$ at five frequencies around the plant's frequency scale $\rho$
/// (omitted when $\rho = 0$, pure integrators). When all of these vanish, $s_{out}$, or 1.
/// Scaling the amplitudes of a problem by $b$ ($y_0$, $r$, the element's breakpoints and
/// levels) scales $S$ by $b$; rescaling time leaves it unchanged.
pub fn error_scale(g: &Tf, e: &Element, y0: f64, r: f64) -> f64 {
    let (s_in, s_out) = element_scales(e);
    let mut s = y0.abs().max(r.abs()).max(s_in);
    if let Ok(rho) = g.frequency_scale() {
        if rho > 0.0 && rho.is_finite() {
            if let Some(gain) = crate::switched::median_gain(rho, |w| g.freq(w).norm()) {
                s = s.max(s_out * gain);
            }
        }
    }
    if !(s > 0.0 && s.is_finite()) {
        s = if s_out > 0.0 && s_out.is_finite() { s_out } else { 1.0 };
    }
    s
}

impl Loop<'_> {
    /// The error $e = r - Cx$.
    pub fn err(&self, x: &[f64]) -> f64 {
        self.r - (0..x.len()).map(|i| self.ss.c[i] * x[i]).sum::<f64>()
    }

    /// A representative input of region `k`.
    fn region_point(&self, k: usize) -> f64 {
        let m = self.bps.len();
        if m == 0 {
            0.0
        } else if k == 0 {
            self.bps[0] - 1.0 - self.bps[0].abs()
        } else if k == m {
            self.bps[m - 1] + 1.0 + self.bps[m - 1].abs()
        } else {
            0.5 * (self.bps[k - 1] + self.bps[k])
        }
    }

    /// The region of a memoryless element's input `e` (between which breakpoints), a point on
    /// a breakpoint counting to the region the motion enters (`rising` or not).
    pub fn region_of(&self, e: f64, rising: bool) -> usize {
        // Points on a breakpoint belong to the region the motion enters.
        self.bps.iter().filter(|b| if rising { **b <= e } else { **b < e }).count()
    }

    /// The element's output in `mode` at the plant state `x`.
    pub fn u(&self, mode: &Mode, x: &[f64]) -> f64 {
        let e = self.err(x);
        match mode {
            Mode::Region(k) => {
                if self.bps.is_empty() {
                    self.e.characteristic(e)
                } else {
                    self.e.branch(self.region_point(*k), e)
                }
            }
            Mode::Memory(s) => self.e.output(s, e),
            Mode::Sliding(_) => self.u_eq(x),
        }
    }

    /// $\dot e = -C(Ax + Bu)$.
    pub fn edot(&self, x: &[f64], u: f64) -> f64 {
        -output_rate(&self.ss.a, &self.ss.b, |i| self.ss.c[i], x, u)
    }

    fn cb(&self) -> f64 {
        (0..self.ss.order()).map(|i| self.ss.c[i] * self.ss.b[i]).sum()
    }

    fn u_eq(&self, x: &[f64]) -> f64 {
        // edot = -C A x - C B u = 0.
        let cax = -self.edot(x, 0.0);
        -cax / self.cb()
    }

    /// The mode's vector field $\dot x = Ax + Bu$ into `dx`.
    pub fn rhs(&self, mode: &Mode, x: &[f64], dx: &mut [f64]) {
        let u = self.u(mode, x);
        linear_rate(&self.ss.a, &self.ss.b, x, u, dx);
    }

    /// Guards of a mode and their directions.
    pub fn guard_spec(&self, mode: &Mode) -> Vec<(GuardKind, Crossing)> {
        match mode {
            Mode::Region(k) => {
                let mut g = Vec::new();
                if *k > 0 {
                    g.push((GuardKind::Level(self.bps[k - 1]), Crossing::Falling));
                }
                if *k < self.bps.len() {
                    g.push((GuardKind::Level(self.bps[*k]), Crossing::Rising));
                }
                g
            }
            Mode::Memory(s) => self
                .e
                .guards(s)
                .into_iter()
                .map(|gd| match gd {
                    Guard::Level { level, direction } => (
                        GuardKind::Level(level),
                        if direction == Direction::Rising { Crossing::Rising } else { Crossing::Falling },
                    ),
                    Guard::Reversal { from } => (
                        GuardKind::Reversal,
                        if from == Direction::Rising { Crossing::Falling } else { Crossing::Rising },
                    ),
                })
                .collect(),
            Mode::Sliding(k) => {
                let lo = self.e.branch(self.region_point(*k), self.bps[*k]);
                let hi = self.e.branch(self.region_point(*k + 1), self.bps[*k]);
                vec![(GuardKind::Ueq(lo.min(hi)), Crossing::Falling), (GuardKind::Ueq(lo.max(hi)), Crossing::Rising)]
            }
        }
    }

    /// The value of guard `kind` of `mode` at `x` (its zero is the switching surface).
    pub fn guard_value(&self, kind: &GuardKind, mode: &Mode, x: &[f64]) -> f64 {
        match kind {
            GuardKind::Level(l) => self.err(x) - l,
            GuardKind::Reversal => self.edot(x, self.u(mode, x)),
            GuardKind::Ueq(b) => self.u_eq(x) - b,
        }
    }
}

/// What a guard of the loop watches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GuardKind {
    /// $e$ reaching a level.
    Level(f64),
    /// $\dot e$ changing sign (an input reversal of backlash in contact).
    Reversal,
    /// The equivalent control of a sliding motion reaching a bound.
    Ueq(f64),
}

/// The plant state with $y = y_0$ and $y^{(k)} = 0$ for $k \ge 1$ (unforced): solves
/// $\mathcal{O}x = (y_0, 0, \dots, 0)$ with the observability matrix $\mathcal{O}$.
///
/// # Errors
/// [`PlantError::Unobservable`].
pub fn initial_state(ss: &StateSpace, y0: f64) -> Result<Vec<f64>, SimError> {
    let n = ss.order();
    if n == 0 {
        return Ok(Vec::new());
    }
    let mut o = DMatrix::<f64>::zeros(n, n);
    let mut row = ss.c.clone();
    for i in 0..n {
        o.set_row(i, &row);
        row = &row * &ss.a;
    }
    let mut rhs = DVector::<f64>::zeros(n);
    rhs[0] = y0;
    o.lu().solve(&rhs).map(|v| v.iter().copied().collect()).ok_or(SimError::Plant(PlantError::Unobservable))
}

/// Simulates the loop with the given options.
///
/// A plant with dead time is simulated by [`crate::simulate_delayed`] (memoryless elements,
/// and two-level relays with hysteresis).
///
/// # Errors
/// Invalid options; a direct feed-through (an algebraic loop); dead time with an element with
/// memory other than a two-level relay; divergence; Zeno behaviour; the integrator's errors.
pub fn simulate(g: &Tf, e: &Element, opts: &SimOptions) -> Result<Trace, SimError> {
    if !(opts.t_end.is_finite() && opts.t_end > 0.0) {
        return Err(SimError::InvalidOption { field: "t_end", requirement: "a finite number > 0", value: opts.t_end });
    }
    let dt = opts.dt.unwrap_or(opts.t_end / 2000.0);
    if !(dt.is_finite() && dt > 0.0) {
        return Err(SimError::InvalidOption { field: "dt", requirement: "a finite number > 0", value: dt });
    }
    if opts.t_end / dt > 2e7 {
        return Err(SimError::InvalidOption { field: "dt", requirement: "at least t_end / 2e7", value: dt });
    }
    for (field, v) in [("y0", opts.y0), ("reference", opts.reference)] {
        if !v.is_finite() {
            return Err(SimError::InvalidOption { field, requirement: "finite", value: v });
        }
    }
    opts.ode.validate()?;
    if !g.is_rational() {
        return crate::delay::simulate_delayed(g, e, opts);
    }
    let lp = Loop::balanced(g, e, opts.reference, opts.y0)?;
    let mut x = initial_state(&lp.ss, opts.y0)?;
    simulate_from(&lp, &mut x, opts, dt)
}

/// Simulates the loop from a given plant state `x0` (in the controllable canonical
/// realisation of [`Tf::to_state_space`]) instead of from an initial output.
///
/// # Errors
/// [`SimError::Dimension`] when `x0` does not have one entry per state, a non-finite entry,
/// and everything [`simulate`] reports.
pub fn simulate_from_state(g: &Tf, e: &Element, x0: &[f64], opts: &SimOptions) -> Result<Trace, SimError> {
    let mut lp = Loop::balanced(g, e, opts.reference, 0.0)?;
    if x0.len() != lp.ss.order() {
        return Err(SimError::Dimension { field: "x0", expected: lp.ss.order(), got: x0.len() });
    }
    if let Some(v) = x0.iter().find(|v| !v.is_finite()) {
        return Err(SimError::InvalidOption { field: "x0", requirement: "finite", value: *v });
    }
    if !(opts.t_end.is_finite() && opts.t_end > 0.0) {
        return Err(SimError::InvalidOption { field: "t_end", requirement: "a finite number > 0", value: opts.t_end });
    }
    opts.ode.validate()?;
    let dt = opts.dt.unwrap_or(opts.t_end / 2000.0);
    if !(dt.is_finite() && dt > 0.0 && opts.t_end / dt <= 2e7) {
        return Err(SimError::InvalidOption {
            field: "dt",
            requirement: "a finite number > 0, at least t_end / 2e7",
            value: dt,
        });
    }
    let mut x: Vec<f64> = x0.iter().zip(&lp.d).map(|(v, d)| v / d).collect();
    lp.scale = lp.scale.max((lp.r - lp.err(&x)).abs());
    simulate_from(&lp, &mut x, opts, dt)
}

/// The hybrid state of the loop between events, as the event engine ([`lure_ode::drive`])
/// carries it: the element's mode and the guards that hold in it.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopState {
    /// The element's mode.
    pub mode: Mode,
    /// The guards of the current segment and their directions ([`Loop::guard_spec`], possibly
    /// with others before them, such as a Poincaré section).
    pub spec: Vec<(GuardKind, Crossing)>,
}

impl LoopState {
    /// The state in `mode`, its guards not yet set (the next segment sets them).
    pub fn new(mode: Mode) -> Self {
        LoopState { mode, spec: Vec::new() }
    }

    /// The guards' directions.
    pub fn directions(&self) -> Vec<Crossing> {
        self.spec.iter().map(|s| s.1).collect()
    }
}

impl Loop<'_> {
    /// The field of the loop in state `st` (for [`lure_ode::drive`]).
    pub fn state_rhs(&self, st: &LoopState, x: &[f64], dx: &mut [f64]) {
        self.rhs(&st.mode, x, dx);
    }

    /// The values of the guards of state `st` at `x` (for [`lure_ode::drive`]).
    pub fn state_guards(&self, st: &LoopState, x: &[f64], gv: &mut [f64]) {
        for (k, s) in st.spec.iter().enumerate() {
            gv[k] = self.guard_value(&s.0, &st.mode, x);
        }
    }
}

/// What [`simulate`] records while the engine drives the loop: samples every `dt` and at
/// every event, the switching instants for the Zeno test.
struct Recorder<'l, 'a> {
    lp: &'l Loop<'a>,
    tr: Trace,
    t_end: f64,
    dt: f64,
    n_samples: u64,
    next_k: u64,
    recent: std::collections::VecDeque<f64>,
}

impl Recorder<'_, '_> {
    /// Sample k at t = k dt (not accumulated, so the last sample lands on t_end).
    fn sample_time(&self, k: u64) -> f64 {
        if k >= self.n_samples {
            self.t_end
        } else {
            k as f64 * self.dt
        }
    }

    fn sample(&mut self, mode: &Mode, t: f64, x: &[f64]) {
        let e = self.lp.err(x);
        self.tr.t.push(t);
        self.tr.e.push(e);
        self.tr.u.push(self.lp.u(mode, x));
        self.tr.y.push(self.lp.r - e);
    }
}

impl lure_ode::Control<LoopState> for Recorder<'_, '_> {
    type Error = SimError;

    fn segment(&mut self, st: &mut LoopState, t: f64, _x: &[f64]) -> Result<Option<Segment>, SimError> {
        if !(t < self.t_end) {
            return Ok(None);
        }
        st.spec = self.lp.guard_spec(&st.mode);
        Ok(Some(Segment { t_end: self.t_end, directions: st.directions() }))
    }

    fn step(&mut self, st: &LoopState, step: &Step) {
        while self.next_k <= self.n_samples.max(1) && self.sample_time(self.next_k) <= step.t1 + 1e-12 * self.dt {
            let ts = self.sample_time(self.next_k);
            let mut xs = vec![0.0; step.r_len()];
            step.eval(ts.min(step.t1), &mut xs);
            self.sample(&st.mode, ts, &xs);
            self.next_k += 1;
        }
    }

    fn event(&mut self, st: &mut LoopState, t: f64, x: &mut Vec<f64>, stop: &Stop) -> Result<Action, SimError> {
        let Stop::Event { index, .. } = *stop else { return Ok(Action::Stop) };
        let lp = self.lp;
        let kind = st.spec[index].0;
        st.mode = maybe_slide(lp, switch(lp, st.mode, kind, x), x);
        if let Mode::Sliding(_) = st.mode {
            self.tr.sliding_starts.push(t);
        }
        self.tr.switches += 1;
        self.sample(&st.mode, t, x);
        self.recent.push_back(t);
        if self.recent.len() > crate::switched::ACCUMULATION_WINDOW {
            self.recent.pop_front();
        }
        if let Some(err) = crate::switched::accumulation(self.recent.make_contiguous(), self.t_end) {
            return Err(err);
        }
        Ok(Action::Continue)
    }
}

fn simulate_from(lp: &Loop<'_>, x: &mut Vec<f64>, opts: &SimOptions, dt: f64) -> Result<Trace, SimError> {
    let e0 = lp.err(x);
    let mode = if lp.e.has_memory() {
        Mode::Memory(lp.e.initial_state(e0))
    } else {
        Mode::Region(lp.region_of(e0, lp.edot(x, lp.e.characteristic(e0)) >= 0.0))
    };
    let mut rec = Recorder {
        lp,
        tr: Trace::default(),
        t_end: opts.t_end,
        dt,
        n_samples: (opts.t_end / dt * (1.0 + 1e-12)).floor() as u64,
        next_k: 1,
        recent: std::collections::VecDeque::new(),
    };
    // Tolerances relative to the size of the (balanced) state: the largest of its initial size
    // and the error scale seen through the output map.
    let cmax = lp.ss.c.amax();
    let zmax = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut size = if cmax > 0.0 { zmax.max(lp.scale / cmax) } else { zmax };
    if !(size.is_finite() && size > 0.0) {
        size = 1.0;
    }
    let mut ode = opts.ode;
    ode.atol = opts.ode.atol * size;
    ode.divergence_bound = opts.ode.divergence_bound * size;
    rec.sample(&mode, 0.0, x);
    // A small initial-time check for sliding at the start.
    let mut st = LoopState::new(maybe_slide(lp, mode, x));
    let run = drive(
        &mut st,
        (0.0, std::mem::take(x)),
        &ode,
        opts.max_switches,
        &mut |st, _, xx, dx| lp.state_rhs(st, xx, dx),
        &mut |st, _, xx, gv| lp.state_guards(st, xx, gv),
        &mut rec,
    )?;
    *x = run.x;
    if run.ending == Ending::Budget {
        return Err(SimError::TooManySwitches { max_switches: opts.max_switches, time: run.t });
    }
    let mut tr = rec.tr;
    tr.final_state = x.iter().zip(&lp.d).map(|(v, d)| v * d).collect();
    Ok(tr)
}

/// The mode after guard `kind` of `mode` fired at `x`.
pub fn switch(lp: &Loop<'_>, mode: Mode, kind: GuardKind, x: &[f64]) -> Mode {
    match (mode, kind) {
        (Mode::Region(k), GuardKind::Level(l)) => {
            if k < lp.bps.len() && l == lp.bps[k] {
                Mode::Region(k + 1)
            } else {
                Mode::Region(k.saturating_sub(1))
            }
        }
        (Mode::Memory(mut s), GuardKind::Level(_)) => {
            let dirs = lp.e.guards(&s);
            // Which direction fired: the level guard of the matching level.
            let e = lp.err(x);
            let dir = dirs
                .iter()
                .filter_map(|g| match g {
                    Guard::Level { level, direction } => Some(((e - level).abs(), *direction)),
                    _ => None,
                })
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .map(|v| v.1)
                .unwrap_or(Direction::Rising);
            lp.e.cross(&mut s, dir);
            Mode::Memory(s)
        }
        (Mode::Memory(mut s), GuardKind::Reversal) => {
            lp.e.reverse(&mut s, lp.err(x));
            Mode::Memory(s)
        }
        (Mode::Sliding(k), GuardKind::Ueq(_)) => {
            // Leave on the side the field now points to.
            let u_lo = lp.e.branch(lp.region_point(k), lp.bps[k]);
            let u_hi = lp.e.branch(lp.region_point(k + 1), lp.bps[k]);
            let up = lp.edot(x, u_hi) > 0.0 || lp.edot(x, u_lo) > 0.0;
            Mode::Region(if up { k + 1 } else { k })
        }
        (m, _) => m,
    }
}

/// Enters a sliding motion when the breakpoint the state sits on attracts from both sides.
pub fn maybe_slide(lp: &Loop<'_>, mode: Mode, x: &[f64]) -> Mode {
    let Mode::Region(k) = mode else { return mode };
    let e = lp.err(x);
    // On breakpoint j between regions j and j+1?
    let Some(j) = lp.bps.iter().position(|b| (e - b).abs() <= 1e-12 * (lp.scale + b.abs())) else { return mode };
    if lp.cb() == 0.0 {
        return mode;
    }
    let below = lp.edot(x, lp.e.branch(lp.region_point(j), e));
    let above = lp.edot(x, lp.e.branch(lp.region_point(j + 1), e));
    if below > 0.0 && above < 0.0 && (k == j || k == j + 1) {
        Mode::Sliding(j)
    } else {
        mode
    }
}
