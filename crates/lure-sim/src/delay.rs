//! Simulation of a loop whose plant has dead time, $G(s) = \frac{N(s)}{D(s)}e^{-sT}$.
//!
//! A two-level relay with hysteresis: its output is piecewise constant, so the plant sees each
//! switch exactly $T$ later, [`crate::switched`] schedules it and stops the integration there,
//! and the loop is simulated event-exactly without a history buffer. Every other element: the
//! method of steps ([`run_delayed_from`]) on the stored dense output, each breakpoint crossing of
//! $e$ located and the segment that begins $T$ later starting exactly there.

use crate::error::SimError;
use crate::linear::{linear_rate, strictly_proper_part};
use crate::switched::{SwitchedLoop, SwitchedOptions};
use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_nonlinearities::{Direction, Guard, State};
use lure_ode::{drive, Action, Crossing, Segment, Step, Stop};

/// A simulation of a loop with dead time by the method of steps, with the instants where $e$
/// crosses zero (located events).
pub struct DelayedRun {
    /// The sampled response (every `dt` and every located crossing).
    pub trace: crate::Trace,
    /// Plant states at the samples.
    pub states: Vec<Vec<f64>>,
    /// Located crossings of $e$ through zero (or the start's level), both directions, ascending.
    pub zero_crossings: Vec<f64>,
    /// Times where the applied input jumps (a discontinuous element's breakpoint crossing, $T$
    /// later).
    pub input_jumps: Vec<f64>,
}

/// The error before $t = 0$: `past(s, false)` is $e(s)$, `past(s, true)` is $\dot e(s)$, $s \le 0$.
pub type PastError<'a> = &'a dyn Fn(f64, bool) -> f64;

/// How a run of the method of steps begins.
pub struct Start<'a> {
    /// The plant state at $t = 0$.
    pub x0: Vec<f64>,
    /// The error over $[-T, 0]$.
    pub past: PastError<'a>,
    /// The element's state for the input at $-T$ (the one applied at $t = 0$).
    pub state: State,
    /// The element's state changes over $(-T, 0)$: (input time, new state).
    pub switches: Vec<(f64, State)>,
    /// Where $e$ crosses a breakpoint of a memoryless element over $(-T, 0)$.
    pub crossings: Vec<f64>,
    /// The level whose crossings by $e$ are located (the orbit's mean; 0 for a symmetric one).
    pub level: f64,
}

/// The delayed error $e(t - T)$ from the stored dense output (from `past` before 0).
fn delayed_error(history: &[Step], c: &[f64], past: PastError<'_>, s: f64, buf: &mut [f64]) -> f64 {
    if s < 0.0 || !lure_ode::eval_steps(history, s, false, buf) {
        return past(s.min(0.0), false);
    }
    -c.iter().zip(buf.iter()).map(|(ci, xi)| ci * xi).sum::<f64>()
}

/// $\dot e(s)$ from the stored dense output (from `past` before 0).
fn delayed_error_rate(history: &[Step], c: &[f64], past: PastError<'_>, s: f64, buf: &mut [f64]) -> f64 {
    if s < 0.0 || !lure_ode::eval_steps(history, s, true, buf) {
        return past(s.min(0.0), true);
    }
    -c.iter().zip(buf.iter()).map(|(ci, xi)| ci * xi).sum::<f64>()
}

/// The first switching event of an element with memory in its (delayed) input over the input
/// times $(a, b]$: the earliest guard of `guards` met on the stored dense output, located by
/// bisection. Levels are met travelling in their direction, reversals where $\dot e$ changes
/// sign from the stated direction.
fn first_element_event(
    history: &[Step],
    c: &[f64],
    past: PastError<'_>,
    a: f64,
    b: f64,
    guards: &[Guard],
    buf: &mut [f64],
) -> Option<(f64, Guard)> {
    let lo = a.max(0.0);
    if !(b > lo) || history.is_empty() {
        return None;
    }
    // phi > 0 before the event, <= 0 at it.
    let phi = |g: &Guard, s: f64, buf: &mut [f64]| -> f64 {
        match *g {
            Guard::Level { level, direction: Direction::Rising } => level - delayed_error(history, c, past, s, buf),
            Guard::Level { level, direction: Direction::Falling } => delayed_error(history, c, past, s, buf) - level,
            Guard::Reversal { from: Direction::Rising } => delayed_error_rate(history, c, past, s, buf),
            Guard::Reversal { from: Direction::Falling } => -delayed_error_rate(history, c, past, s, buf),
        }
    };
    let k0 = history.partition_point(|st| st.t1 <= lo);
    let mut best: Option<(f64, Guard)> = None;
    for st in history.iter().skip(k0) {
        if st.t0 >= b {
            break;
        }
        let (sa, sb) = (st.t0.max(lo), st.t1.min(b));
        if !(sb > sa) {
            continue;
        }
        for g in guards {
            let mut prev = (sa, phi(g, sa, buf));
            for j in 1..=8 {
                let s = sa + (sb - sa) * j as f64 / 8.0;
                let v = phi(g, s, buf);
                if prev.1 > 0.0 && v <= 0.0 {
                    let (mut l, mut r) = (prev.0, s);
                    for _ in 0..100 {
                        let m = 0.5 * (l + r);
                        if m <= l || m >= r {
                            break;
                        }
                        if phi(g, m, buf) > 0.0 {
                            l = m;
                        } else {
                            r = m;
                        }
                    }
                    if best.is_none_or(|(bt, _)| r < bt) {
                        best = Some((r, *g));
                    }
                    break;
                }
                prev = (s, v);
            }
        }
        if best.is_some() {
            return best;
        }
    }
    best
}

/// The method of steps for $\dot x = Ax + Bf(e(t - T))$, $e = -Cx$: segments at most $T$ long,
/// so that the delayed argument always lies in the stored past; each crossing of a breakpoint
/// of $f$ by $e$ is located and the segment that begins $T$ later starts exactly there (the
/// applied input has a kink or a jump at that instant), and within a segment the element is
/// evaluated on the smooth piece of its region ([`Element::branch`]).
fn run_delayed(g: &Tf, e: &Element, y0: f64, t_end: f64, dt: f64) -> Result<DelayedRun, SimError> {
    // The integrator's absolute tolerance and divergence bound relative to the loop's scale
    // (crate::error_scale seen through the output map), so that the run does not depend on
    // the units of the problem.
    let scale = crate::lure_loop::error_scale(g, e, y0, 0.0);
    let cmax = strictly_proper_part(g)?.to_state_space().map_or(1.0, |ss| ss.c.amax());
    let size = if cmax > 0.0 && (scale / cmax).is_finite() { scale / cmax } else { scale };
    run_delayed_scaled(g, e, (y0, None), (t_end, dt), f64::INFINITY, Some(size))
}

/// The method of steps for $\dot x = Ax + Bf(e(t - T))$, $e = -Cx$, from rest at $y = y_0$
/// (`start: (y0, None)`) or from a given past (`start: (_, Some(past))`), over
/// `times: (t_end, dt)` sampled every `dt`: segments at most $T$ long, so that the delayed
/// argument always lies in the stored past; each crossing of a breakpoint of $f$ by $e$ is
/// located and the segment that begins $T$ later starts exactly there. Stops with the
/// divergence error ([`SimError::diverged`]) when $|e|$ exceeds `e_bound` (the orbit searches: a
/// loop that grows past a thousand times the orbit's size has left it, and each breakpoint
/// crossing of an element with many, like the quantiser, costs an event); the integrator's
/// tolerances are absolute.
///
/// # Errors
/// A plant that is not strictly proper; `t_end` beyond $10^6$ dead times; a start state of
/// the wrong length; divergence; the integrator's errors.
pub fn run_delayed_from(
    g: &Tf,
    e: &Element,
    start: (f64, Option<&Start<'_>>),
    times: (f64, f64),
    e_bound: f64,
) -> Result<DelayedRun, SimError> {
    run_delayed_scaled(g, e, start, times, e_bound, None)
}

/// The method of steps, with the integrator's absolute tolerance and divergence bound relative
/// to the size of the plant's state when `state_size` is given (the larger of it and the initial
/// state's size), absolute otherwise.
fn run_delayed_scaled(
    g: &Tf,
    e: &Element,
    (y0, start): (f64, Option<&Start<'_>>),
    (t_end, dt): (f64, f64),
    e_bound: f64,
    state_size: Option<f64>,
) -> Result<DelayedRun, SimError> {
    let tau = g.delay();
    let rational = strictly_proper_part(g)?;
    if t_end / tau > 1e6 {
        return Err(SimError::InvalidOption {
            field: "t_end",
            requirement: "at most 1e6 times the dead time (the method of steps takes one segment per delay)",
            value: t_end,
        });
    }
    let ss = rational.to_state_space()?;
    let n = ss.order();
    let c: Vec<f64> = ss.c.iter().copied().collect();
    let e0 = -y0;
    let rest = move |_s: f64, rate: bool| if rate { 0.0 } else { e0 };
    let level = start.map_or(0.0, |st| st.level);
    let (x, past, estate): (Vec<f64>, PastError<'_>, State) = match start {
        None => (crate::lure_loop::initial_state(&ss, y0)?, &rest, e.initial_state(e0)),
        Some(st) => {
            if st.x0.len() != n {
                return Err(SimError::Dimension { field: "x0", expected: n, got: st.x0.len() });
            }
            (st.x0.clone(), st.past, st.state)
        }
    };
    let size = x.iter().fold(y0.abs(), |a, v| a.max(v.abs()));
    // The breakpoints within `reach` of zero, extended when e goes beyond a quarter of it; each
    // segment watches only the nearest one below and above e (e meets one of them first).
    let reach = 100.0 * (1.0 + size + e.threshold().abs());
    let bps = e.breakpoints(reach);
    let discontinuous = e.is_discontinuous();
    let memory = e.has_memory();
    // The past's own switches and breakpoint crossings take effect one delay later.
    let mut pending: std::collections::VecDeque<(f64, State)> = start.map_or_else(Default::default, |st| {
        st.switches.iter().map(|(s, q)| (s + tau, *q)).filter(|(t, _)| *t > 0.0).collect()
    });
    pending.make_contiguous().sort_by(|a, b| a.0.total_cmp(&b.0));
    let defaults = lure_ode::Options::default();
    let unit = state_size.map_or(1.0, |s| if s.max(size) > 0.0 && s.max(size).is_finite() { s.max(size) } else { 1.0 });
    let ode = lure_ode::Options {
        max_step: tau,
        atol: defaults.atol * unit,
        divergence_bound: defaults.divergence_bound * unit,
        ..defaults
    };
    let kinks: std::collections::VecDeque<f64> = start.map_or_else(Default::default, |st| {
        let mut k: Vec<f64> = st.crossings.iter().map(|s| s + tau).filter(|t| *t > 0.0).collect();
        k.sort_by(f64::total_cmp);
        k.into()
    });
    let mut ctl = Steps {
        e,
        c: &c,
        past,
        tau,
        level,
        t_end,
        dt,
        e_bound,
        memory,
        discontinuous,
        reach,
        bps,
        estate,
        pending,
        kinks,
        run: DelayedRun {
            trace: crate::Trace::default(),
            states: Vec::new(),
            zero_crossings: Vec::new(),
            input_jumps: Vec::new(),
        },
        buf: vec![0.0; n],
        next_k: 0,
        n_samples: (t_end / dt).floor() as u64,
        segments: 0,
        element_event: None,
        new_steps: Vec::new(),
        samples: Vec::new(),
    };
    let mut st = Segmented { history: Vec::new(), at: 0.0, state: estate, near: Vec::new() };
    let mut hbuf = vec![0.0; n];
    let done = drive(
        &mut st,
        (0.0, x),
        &ode,
        usize::MAX,
        &mut |st, tt, xx, dx| {
            let ed = delayed_error(&st.history, &c, past, tt - tau, &mut hbuf);
            let u = element_output(e, memory, &st.state, st.at, ed);
            linear_rate(&ss.a, &ss.b, xx, u, dx);
        },
        &mut |st, _tt, xx, out| {
            let ev = error_of(&c, xx);
            out[0] = ev - level;
            for (k, b) in st.near.iter().enumerate() {
                out[k + 1] = ev - b;
            }
        },
        &mut ctl,
    )?;
    let mut run = ctl.run;
    run.trace.final_state = done.x;
    run.input_jumps.sort_by(f64::total_cmp);
    Ok(run)
}

/// $e = -Cx$.
fn error_of(c: &[f64], x: &[f64]) -> f64 {
    -c.iter().zip(x).map(|(ci, xi)| ci * xi).sum::<f64>()
}

/// The element's output for the delayed input `ed`: in its state for an element with memory,
/// on the smooth piece of the region of `at` for a memoryless one.
fn element_output(e: &Element, memory: bool, state: &State, at: f64, ed: f64) -> f64 {
    if memory {
        e.output(state, ed)
    } else {
        e.branch(at, ed)
    }
}

/// The state of the method of steps between segments: the stored dense output (the delayed
/// input's source), the element's region (`at`, a delayed input inside the segment) and state,
/// and the breakpoints watched.
struct Segmented {
    history: Vec<Step>,
    at: f64,
    state: State,
    near: Vec<f64>,
}

/// The control of the method of steps: where each segment ends (one delay, the next kink of
/// the applied input, the next switch of the past or of the element), what happens there.
struct Steps<'a, 'p> {
    e: &'a Element,
    c: &'a [f64],
    past: PastError<'p>,
    tau: f64,
    level: f64,
    t_end: f64,
    dt: f64,
    e_bound: f64,
    memory: bool,
    discontinuous: bool,
    reach: f64,
    bps: Vec<f64>,
    estate: State,
    pending: std::collections::VecDeque<(f64, State)>,
    kinks: std::collections::VecDeque<f64>,
    run: DelayedRun,
    buf: Vec<f64>,
    next_k: u64,
    n_samples: u64,
    segments: usize,
    element_event: Option<(f64, Guard)>,
    new_steps: Vec<Step>,
    samples: Vec<(f64, Vec<f64>)>,
}

/// Most breakpoints an element may have within the reach of the run.
const MAX_BREAKPOINTS: usize = 1_000_000;

impl lure_ode::Control<Segmented> for Steps<'_, '_> {
    type Error = SimError;

    fn segment(&mut self, st: &mut Segmented, t: f64, x: &[f64]) -> Result<Option<Segment>, SimError> {
        if !(t < self.t_end) {
            return Ok(None);
        }
        let (e, c, past, tau) = (self.e, self.c, self.past, self.tau);
        self.segments += 1;
        if self.segments > 20_000_000 {
            return Err(SimError::TooManySwitches { max_switches: 20_000_000, time: t });
        }
        while self.kinks.front().is_some_and(|&k| k <= t) {
            self.kinks.pop_front();
        }
        let mut seg_end = (t + tau)
            .min(self.kinks.front().copied().unwrap_or(f64::INFINITY))
            .min(self.pending.front().map_or(f64::INFINITY, |p| p.0))
            .min(self.t_end);
        // An element with memory switches when its delayed input meets a guard: the segment
        // ends there (one delay after the input did), and the switch is applied then.
        self.element_event = None;
        if self.memory {
            let gs = e.guards(&self.estate);
            if let Some((s_ev, gd)) =
                first_element_event(&st.history, c, past, t - tau, seg_end - tau, &gs, &mut self.buf)
            {
                if s_ev + tau < seg_end {
                    seg_end = (s_ev + tau).max(t);
                }
                if s_ev + tau <= seg_end {
                    self.element_event = Some((s_ev, gd));
                }
            }
        }
        // The element's region for this segment, from the delayed input at its midpoint.
        st.at = delayed_error(&st.history, c, past, 0.5 * (t + seg_end) - tau, &mut self.buf);
        st.state = self.estate;
        let mut dirs = vec![Crossing::Both];
        let e_now = error_of(c, x);
        if e_now.abs() > self.e_bound {
            return Err(SimError::diverged(t, self.e_bound));
        }
        if e_now.abs() > 0.25 * self.reach {
            self.reach = 4.0 * e_now.abs();
            self.bps = e.breakpoints(self.reach);
        }
        if self.bps.len() > MAX_BREAKPOINTS {
            return Err(SimError::diverged(t, self.reach));
        }
        let i_up = self.bps.partition_point(|b| *b <= e_now);
        st.near = self.bps[i_up.saturating_sub(2)..(i_up + 1).min(self.bps.len())].to_vec();
        dirs.extend(std::iter::repeat_n(Crossing::Both, st.near.len()));
        self.new_steps.clear();
        self.samples.clear();
        Ok(Some(Segment { t_end: seg_end, directions: dirs }))
    }

    fn step(&mut self, _st: &Segmented, s: &Step) {
        self.new_steps.push(s.clone());
        let mut b = vec![0.0; s.r_len()];
        while self.next_k <= self.n_samples && (self.next_k as f64) * self.dt <= s.t1 {
            let ts = (self.next_k as f64) * self.dt;
            s.eval(ts.max(s.t0), &mut b);
            self.samples.push((ts, b.clone()));
            self.next_k += 1;
        }
    }

    fn event(&mut self, st: &mut Segmented, t: f64, x: &mut Vec<f64>, stop: &Stop) -> Result<Action, SimError> {
        let (e, c, past, tau) = (self.e, self.c, self.past, self.tau);
        let (memory, discontinuous) = (self.memory, self.discontinuous);
        st.history.append(&mut self.new_steps);
        let run = &mut self.run;
        for (ts, xs) in std::mem::take(&mut self.samples) {
            let ev = error_of(c, &xs);
            let ed = delayed_error(&st.history, c, past, ts - tau, &mut self.buf);
            run.trace.t.push(ts);
            run.trace.e.push(ev);
            run.trace.u.push(element_output(e, memory, &st.state, st.at, ed));
            run.trace.y.push(-ev);
            run.states.push(xs);
        }
        if let Stop::Event { index, .. } = *stop {
            if index == 0 {
                run.zero_crossings.push(t);
            }
            // Zero may also be a breakpoint (a relay's): then it is both.
            let ev = error_of(c, x);
            if index > 0
                || (self.level == 0.0 && st.near.iter().any(|b| *b == 0.0 && ev.abs() <= 1e-12 * (1.0 + ev.abs())))
            {
                let kt = t + tau;
                let pos = self.kinks.partition_point(|k| *k < kt);
                self.kinks.insert(pos, kt);
                run.trace.switches += 1;
                if discontinuous {
                    run.input_jumps.push(kt);
                }
            }
            // Sample the event itself.
            run.trace.t.push(t);
            run.trace.e.push(ev);
            let ed = delayed_error(&st.history, c, past, t - tau, &mut self.buf);
            run.trace.u.push(element_output(e, memory, &st.state, st.at, ed));
            run.trace.y.push(-ev);
            run.states.push(x.clone());
        }
        // The element's switch, when the segment ran to it.
        if let (Stop::End, Some((s_ev, gd))) = (stop, self.element_event) {
            if t >= s_ev + tau {
                match gd {
                    Guard::Level { direction, .. } => e.cross(&mut self.estate, direction),
                    Guard::Reversal { .. } => {
                        let xv = delayed_error(&st.history, c, past, s_ev, &mut self.buf);
                        e.reverse(&mut self.estate, xv);
                    }
                }
                run.trace.switches += 1;
                if discontinuous {
                    run.input_jumps.push(t);
                }
            }
        }
        // A switch of the past's, when the segment ran to it.
        if self.pending.front().is_some_and(|p| t >= p.0) {
            if let Some((_, q)) = self.pending.pop_front() {
                self.estate = q;
                run.trace.switches += 1;
                if discontinuous {
                    run.input_jumps.push(t);
                }
            }
        }
        // Keep the history to the last delay (plus a margin of steps).
        let keep_from = t - 2.0 * tau;
        let drop = st.history.partition_point(|s| s.t1 < keep_from);
        if drop > 4096 {
            st.history.drain(..drop);
        }
        Ok(Action::Continue)
    }
}

/// Simulates a loop whose plant has dead time ([`crate::simulate`] dispatches here): a
/// two-level relay with hysteresis by scheduled switches, every other element by the method of
/// steps (an element with memory switching where its delayed input meets a guard, located on
/// the stored dense output). Before $t = 0$ the loop is taken to rest at $y = y_0$.
///
/// # Errors
/// Invalid options; a biproper plant; divergence; the integrator's errors.
pub fn simulate_delayed(g: &Tf, e: &Element, opts: &crate::SimOptions) -> Result<crate::Trace, SimError> {
    if let Element::Relay { output, deadzone, hysteresis } = *e {
        if deadzone == 0.0 && hysteresis > 0.0 {
            return simulate_delayed_relay(g, output, hysteresis, opts);
        }
    }
    if opts.reference != 0.0 {
        return Err(SimError::InvalidOption {
            field: "reference",
            requirement: "0 with dead time",
            value: opts.reference,
        });
    }
    let dt = opts.dt.unwrap_or(opts.t_end / 2000.0);
    Ok(run_delayed(g, e, opts.y0, opts.t_end, dt)?.trace)
}

/// A two-level relay with hysteresis and dead time: scheduled switches ([`crate::switched`]).
fn simulate_delayed_relay(
    g: &Tf,
    output: f64,
    hysteresis: f64,
    opts: &crate::SimOptions,
) -> Result<crate::Trace, SimError> {
    if opts.reference != 0.0 {
        return Err(SimError::InvalidOption {
            field: "reference",
            requirement: "0 with dead time",
            value: opts.reference,
        });
    }
    let (lp, _) = SwitchedLoop::relay_feedback(g, output, hysteresis)?;
    let ss = lure_lti::StateSpace { a: lp.a.clone(), b: lp.b.clone(), c: lp.k.transpose(), d: 0.0 };
    let mut so = SwitchedOptions::new(opts.t_end);
    so.dt = opts.dt.unwrap_or(opts.t_end / 2000.0);
    so.ode = opts.ode;
    so.max_switches = opts.max_switches;
    let x0 = crate::lure_loop::initial_state(&ss, opts.y0)?;
    let st = lp.simulate(&x0, &so)?;
    Ok(crate::Trace {
        e: st.sigma.iter().map(|s| -s).collect(),
        y: st.sigma.clone(),
        u: st.u.clone(),
        switches: st.switch_times.len(),
        sliding_starts: Vec::new(),
        final_state: st.x.last().cloned().unwrap_or_default(),
        t: st.t,
    })
}
