//! The true oscillation of a two-level relay loop whose plant has dead time,
//! $G(s) = \frac{N(s)}{D(s)}e^{-sT}$.
//!
//! The relay's output is piecewise constant, so the plant sees each switch exactly $T$ later:
//! [`crate::switched`] schedules it and stops the integration there, and the loop is simulated
//! event-exactly without a history buffer. From rest, with the relay at $+M$, the simulation
//! runs until the switching instants repeat to $10^{-9}$ of a period and the plant state at the
//! switches to $10^{-7}$; the orbit is then measured on the dense output (half peak-to-peak of
//! $e$, its first Fourier harmonic, the period from the located switches).
//!
//! What this does not give: Floquet multipliers. The state of a delay loop includes the input
//! history over the last $T$ seconds, so its monodromy is an operator on a function space, not a
//! matrix; the orbit is reported as stable because the simulation converges to it (it
//! attracts from rest), and an unstable cycle, which no simulation converges to, is not found.

use crate::delay_relay::{delayed_relay_conditions, delayed_three_level_conditions};
use crate::dopri::Crossing;
use crate::error::SimError;
use crate::orbit::PeriodicOrbit;
use crate::switched::{positive, SwitchedLoop, SwitchedOptions, SwitchedTrace};
use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_nonlinearities::{Direction, Guard, State};

/// The attracting oscillation of the relay loop $G$ with dead time, simulated from rest over
/// `max_periods` periods of `frequency_guess` (the describing-function prediction).
/// `Ok(None)` when the simulation does not settle into a periodic oscillation, or settles into
/// one whose frequency is not within 50 % of the guess.
///
/// # Errors
/// An element other than a two-level relay (with or without hysteresis); a plant that is not
/// strictly proper; non-positive guesses; the simulator's errors.
pub fn delayed_relay_orbit(
    g: &Tf,
    e: &Element,
    frequency_guess: f64,
    max_periods: f64,
) -> Result<Option<PeriodicOrbit>, SimError> {
    let Element::Relay { output, deadzone, hysteresis } = *e else {
        return Err(SimError::Plant("exact orbits with dead time are computed for two-level relays only".into()));
    };
    if deadzone != 0.0 {
        return Err(SimError::Plant(
            "exact orbits with dead time are computed for two-level relays only (no dead zone)".into(),
        ));
    }
    positive("frequency_guess", frequency_guess)?;
    if !(max_periods.is_finite() && max_periods >= 20.0) {
        return Err(SimError::InvalidOption {
            field: "max_periods",
            requirement: "a finite number >= 20",
            value: max_periods,
        });
    }
    let (lp, n) = SwitchedLoop::relay_feedback(g, output, hysteresis)?;
    let period_guess = 2.0 * std::f64::consts::PI / frequency_guess;
    let t_end = max_periods * period_guess;
    let mut opts = SwitchedOptions::new(t_end);
    opts.dt = period_guess / 1000.0;
    let tr = match lp.simulate(&vec![0.0; n], &opts) {
        Ok(tr) => tr,
        Err(SimError::Diverged { .. }) => return Ok(None),
        Err(e) => return Err(e),
    };
    Ok(measure_orbit(&tr, frequency_guess, 1e-9))
}

/// The periodic orbit a simulation of a delay loop has settled into, measured on its trace
/// (`switch_times`: a relay's switches, or the zero crossings of $e$, so that every second one
/// closes a period). `None` unless the last ten periods agree to `period_tol` and the plant
/// state one period apart to 1e-7 of its size, and the period is within 50 % of the guess.
fn measure_orbit(tr: &SwitchedTrace, frequency_guess: f64, period_tol: f64) -> Option<PeriodicOrbit> {
    let sw = &tr.switch_times;
    if sw.len() < 12 {
        return None;
    }
    let m = sw.len();
    let periods: Vec<f64> = (m - 10..m).map(|i| sw[i] - sw[i - 2]).collect();
    let p_mean = periods.iter().sum::<f64>() / periods.len() as f64;
    if periods.iter().any(|p| (p - p_mean).abs() > period_tol * p_mean) {
        return None;
    }
    let state_at = |t: f64| tr.t.iter().position(|s| *s >= t).map(|i| &tr.x[i]);
    let (x1, x0) = (state_at(sw[m - 1])?, state_at(sw[m - 3])?);
    // Scale: the state's size over the last period (at a switch the output may be near 0).
    let scale =
        tr.t.iter()
            .zip(&tr.x)
            .filter(|(t, _)| **t >= sw[m - 3])
            .flat_map(|(_, x)| x.iter())
            .fold(0.0f64, |a, v| a.max(v.abs()))
            .max(f64::MIN_POSITIVE);
    let residual = x1.iter().zip(x0).fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
    if residual > 1e-7 * scale {
        return None;
    }
    let (amplitude, period) = tr.steady_oscillation(sw[m - 7])?;
    // The oscillation the loop settles into must be the one asked about (a delay plant has
    // many describing-function solutions, most of them spurious).
    if (period * frequency_guess / (2.0 * std::f64::consts::PI) - 1.0).abs() > 0.5 {
        return None;
    }
    // First harmonic of e = -sigma over the last full period (trapezoidal: spectrally accurate
    // for the smooth pieces, second order at the kinks).
    let (ta, tb) = (sw[m - 3], sw[m - 1]);
    let w = 2.0 * std::f64::consts::PI / (tb - ta);
    let (mut a1, mut b1) = (0.0, 0.0);
    let pts: Vec<(f64, f64)> =
        tr.t.iter().zip(&tr.sigma).filter(|(t, _)| **t >= ta && **t <= tb).map(|(t, s)| (*t, -*s)).collect();
    for k in 1..pts.len() {
        let ((t0, e0), (t1, e1)) = (pts[k - 1], pts[k]);
        let h = t1 - t0;
        a1 += 0.5 * h * (e0 * (w * t0).cos() + e1 * (w * t1).cos());
        b1 += 0.5 * h * (e0 * (w * t0).sin() + e1 * (w * t1).sin());
    }
    Some(PeriodicOrbit {
        period,
        frequency: 2.0 * std::f64::consts::PI / period,
        amplitude,
        fundamental_amplitude: 2.0 / (tb - ta) * a1.hypot(b1),
        floquet: Vec::new(),
        stable: true,
        state: x1.clone(),
        residual,
    })
}

/// The true orbit near a describing-function prediction $(A, \omega, N)$, by whichever method
/// applies: shooting with Floquet multipliers ([`crate::find_orbit`]) for a rational strictly
/// proper plant; for a plant with dead time and a relay, the exact switching conditions of
/// [`delayed_relay_conditions`] (two-level) or [`delayed_three_level_conditions`] (dead zone),
/// stable or unstable orbits, with the simulation of [`delayed_relay_orbit`] or
/// [`delayed_orbit`] as the fallback; for other elements with dead time harmonic balance
/// ([`crate::harmonic_balance`], memoryless elements and backlash), stable or not, with the
/// method of steps of [`delayed_orbit`] as the fallback for a predicted-stable cycle.
/// `Ok(None)`: no orbit near the prediction.
///
/// # Errors
/// [`SimError::Plant`] naming why the orbit is not computed (a biproper plant; with dead time,
/// the bias of an element without odd symmetry around an integrating plant); the
/// methods' errors.
pub fn exact_orbit(
    g: &Tf,
    e: &Element,
    amplitude: f64,
    frequency: f64,
    n: num_complex::Complex64,
    predicted_stable: bool,
) -> Result<Option<PeriodicOrbit>, SimError> {
    if g.relative_degree() == 0 {
        return Err(SimError::Plant("not computed for a biproper plant (algebraic loop)".into()));
    }
    if g.is_rational() {
        return crate::find_orbit(g, e, amplitude, frequency, n);
    }
    match e {
        Element::Relay { deadzone, .. } if *deadzone == 0.0 => match delayed_relay_conditions(g, e, frequency)? {
            Some(o) => Ok(Some(o)),
            None if predicted_stable => delayed_relay_orbit(g, e, frequency, 300.0),
            None => Ok(None),
        },
        Element::Relay { .. } => match delayed_three_level_conditions(g, e, amplitude, frequency)? {
            Some(o) => Ok(Some(o)),
            None if predicted_stable => delayed_orbit(g, e, amplitude, frequency, 300.0),
            None => Ok(None),
        },
        _ => {
            let balanced = !e.has_memory() || matches!(e, Element::Backlash { .. });
            // Harmonic balance first (stable or not, a fraction of a second); a predicted-stable
            // cycle it does not find is looked for by simulation from rest.
            if balanced {
                if let Some(b) = crate::harmonic::harmonic_balance(g, e, amplitude, frequency)? {
                    return Ok(Some(b.orbit));
                }
            }
            if predicted_stable {
                delayed_orbit(g, e, amplitude, frequency, 300.0)
            } else if balanced {
                Ok(None)
            } else {
                Err(SimError::Plant(
                    "an unstable cycle of a loop with dead time and an element with memory other than a relay \
                     or backlash is not reached by simulation or harmonic balance: not computed"
                        .into(),
                ))
            }
        }
    }
}

/// A simulation of a loop with dead time by the method of steps, with the instants where $e$
/// crosses zero (located events).
pub(crate) struct DelayedRun {
    pub(crate) trace: crate::Trace,
    /// Plant states at the samples.
    pub(crate) states: Vec<Vec<f64>>,
    /// Located crossings of $e$ through zero (or the start's level), both directions, ascending.
    pub(crate) zero_crossings: Vec<f64>,
    /// Times where the applied input jumps (a discontinuous element's breakpoint crossing, $T$
    /// later).
    pub(crate) input_jumps: Vec<f64>,
}

/// The error before $t = 0$: `past(s, false)` is $e(s)$, `past(s, true)` is $\dot e(s)$, $s \le 0$.
pub(crate) type PastError<'a> = &'a dyn Fn(f64, bool) -> f64;

/// How a run of the method of steps begins.
pub(crate) struct Start<'a> {
    /// The plant state at $t = 0$.
    pub(crate) x0: Vec<f64>,
    /// The error over $[-T, 0]$.
    pub(crate) past: PastError<'a>,
    /// The element's state for the input at $-T$ (the one applied at $t = 0$).
    pub(crate) state: State,
    /// The element's state changes over $(-T, 0)$: (input time, new state).
    pub(crate) switches: Vec<(f64, State)>,
    /// Where $e$ crosses a breakpoint of a memoryless element over $(-T, 0)$.
    pub(crate) crossings: Vec<f64>,
    /// The level whose crossings by $e$ are located (the orbit's mean; 0 for a symmetric one).
    pub(crate) level: f64,
}

/// The delayed error $e(t - T)$ from the stored dense output (from `past` before 0).
fn delayed_error(history: &[crate::dopri::Step], c: &[f64], past: PastError<'_>, s: f64, buf: &mut [f64]) -> f64 {
    if s < 0.0 || !crate::dopri::eval_steps(history, s, false, buf) {
        return past(s.min(0.0), false);
    }
    -c.iter().zip(buf.iter()).map(|(ci, xi)| ci * xi).sum::<f64>()
}

/// $\dot e(s)$ from the stored dense output (from `past` before 0).
fn delayed_error_rate(history: &[crate::dopri::Step], c: &[f64], past: PastError<'_>, s: f64, buf: &mut [f64]) -> f64 {
    if s < 0.0 || !crate::dopri::eval_steps(history, s, true, buf) {
        return past(s.min(0.0), true);
    }
    -c.iter().zip(buf.iter()).map(|(ci, xi)| ci * xi).sum::<f64>()
}

/// The first switching event of an element with memory in its (delayed) input over the input
/// times $(a, b]$: the earliest guard of `guards` met on the stored dense output, located by
/// bisection. Levels are met travelling in their direction, reversals where $\dot e$ changes
/// sign from the stated direction.
fn first_element_event(
    history: &[crate::dopri::Step],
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

/// [`run_delayed`] from rest at $y = y_0$ (`start: None`) or from a given past, stopping with
/// [`SimError::Diverged`] when $|e|$ exceeds `e_bound` (the orbit searches: a loop that grows
/// past a thousand times the orbit's size has left it, and each breakpoint crossing of an
/// element with many, like the quantiser, costs an event).
pub(crate) fn run_delayed_from(
    g: &Tf,
    e: &Element,
    start: (f64, Option<&Start<'_>>),
    times: (f64, f64),
    e_bound: f64,
) -> Result<DelayedRun, SimError> {
    run_delayed_scaled(g, e, start, times, e_bound, None)
}

/// [`run_delayed_from`], with the integrator's absolute tolerance and divergence bound relative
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
    let ss = rational.to_state_space().map_err(|err| SimError::Plant(err.to_string()))?;
    let n = ss.order();
    let c: Vec<f64> = ss.c.iter().copied().collect();
    let e0 = -y0;
    let rest = move |_s: f64, rate: bool| if rate { 0.0 } else { e0 };
    let level = start.map_or(0.0, |st| st.level);
    let (mut x, past, mut estate): (Vec<f64>, PastError<'_>, State) = match start {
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
    let mut reach = 100.0 * (1.0 + size + e.threshold().abs());
    let mut bps = e.breakpoints(reach);
    const MAX_BREAKPOINTS: usize = 1_000_000;
    let discontinuous = e.is_discontinuous();
    let memory = e.has_memory();
    // The past's own switches and breakpoint crossings take effect one delay later.
    let mut pending: std::collections::VecDeque<(f64, State)> = start.map_or_else(Default::default, |st| {
        st.switches.iter().map(|(s, q)| (s + tau, *q)).filter(|(t, _)| *t > 0.0).collect()
    });
    pending.make_contiguous().sort_by(|a, b| a.0.total_cmp(&b.0));
    let defaults = crate::Options::default();
    let unit = state_size.map_or(1.0, |s| if s.max(size) > 0.0 && s.max(size).is_finite() { s.max(size) } else { 1.0 });
    let ode = crate::Options {
        max_step: tau,
        atol: defaults.atol * unit,
        divergence_bound: defaults.divergence_bound * unit,
        ..defaults
    };
    let mut history: Vec<crate::dopri::Step> = Vec::new();
    let mut kinks: std::collections::VecDeque<f64> = start.map_or_else(Default::default, |st| {
        let mut k: Vec<f64> = st.crossings.iter().map(|s| s + tau).filter(|t| *t > 0.0).collect();
        k.sort_by(f64::total_cmp);
        k.into()
    });
    let mut run = DelayedRun {
        trace: crate::Trace::default(),
        states: Vec::new(),
        zero_crossings: Vec::new(),
        input_jumps: Vec::new(),
    };
    let err_of = |x: &[f64]| -c.iter().zip(x).map(|(ci, xi)| ci * xi).sum::<f64>();
    let mut buf = vec![0.0; n];
    let mut t = 0.0;
    let mut next_k = 0u64;
    let n_samples = (t_end / dt).floor() as u64;
    let mut segments = 0usize;
    while t < t_end {
        segments += 1;
        if segments > 20_000_000 {
            return Err(SimError::TooManySwitches { max_switches: 20_000_000, time: t });
        }
        while kinks.front().is_some_and(|&k| k <= t) {
            kinks.pop_front();
        }
        let mut seg_end = (t + tau)
            .min(kinks.front().copied().unwrap_or(f64::INFINITY))
            .min(pending.front().map_or(f64::INFINITY, |p| p.0))
            .min(t_end);
        // An element with memory switches when its delayed input meets a guard: the segment
        // ends there (one delay after the input did), and the switch is applied then.
        let mut element_event: Option<(f64, Guard)> = None;
        if memory {
            let gs = e.guards(&estate);
            if let Some((s_ev, gd)) = first_element_event(&history, &c, past, t - tau, seg_end - tau, &gs, &mut buf) {
                if s_ev + tau < seg_end {
                    seg_end = (s_ev + tau).max(t);
                }
                if s_ev + tau <= seg_end {
                    element_event = Some((s_ev, gd));
                }
            }
        }
        // The element's region for this segment, from the delayed input at its midpoint.
        let at = delayed_error(&history, &c, past, 0.5 * (t + seg_end) - tau, &mut buf);
        let hist = &history;
        let mut hbuf = vec![0.0; n];
        let seg_state = estate;
        let out_of = |at: f64, ed: f64| if memory { e.output(&seg_state, ed) } else { e.branch(at, ed) };
        let mut f = |tt: f64, xx: &[f64], dx: &mut [f64]| {
            let ed = delayed_error(hist, &c, past, tt - tau, &mut hbuf);
            let u = out_of(at, ed);
            for i in 0..n {
                let mut v = ss.b[i] * u;
                for j in 0..n {
                    v += ss.a[(i, j)] * xx[j];
                }
                dx[i] = v;
            }
        };
        let mut dirs = vec![Crossing::Both];
        let e_now = err_of(&x);
        if e_now.abs() > e_bound {
            return Err(SimError::Diverged { time: t, bound: e_bound });
        }
        if e_now.abs() > 0.25 * reach {
            reach = 4.0 * e_now.abs();
            bps = e.breakpoints(reach);
        }
        if bps.len() > MAX_BREAKPOINTS {
            return Err(SimError::Diverged { time: t, bound: reach });
        }
        let i_up = bps.partition_point(|b| *b <= e_now);
        let near: Vec<f64> = bps[i_up.saturating_sub(2)..(i_up + 1).min(bps.len())].to_vec();
        dirs.extend(std::iter::repeat_n(Crossing::Both, near.len()));
        let mut guards = |_tt: f64, xx: &[f64], out: &mut [f64]| {
            let ev = err_of(xx);
            out[0] = ev - level;
            for (k, b) in near.iter().enumerate() {
                out[k + 1] = ev - b;
            }
        };
        let mut new_steps: Vec<crate::dopri::Step> = Vec::new();
        let mut samples: Vec<(f64, Vec<f64>)> = Vec::new();
        let mut on_step = |s: &crate::dopri::Step| {
            new_steps.push(s.clone());
            let mut b = vec![0.0; n];
            while next_k <= n_samples && (next_k as f64) * dt <= s.t1 {
                let ts = (next_k as f64) * dt;
                s.eval(ts.max(s.t0), &mut b);
                samples.push((ts, b.clone()));
                next_k += 1;
            }
        };
        let out = crate::integrate(&mut f, t, &x, seg_end, &ode, &dirs, &mut guards, &mut on_step)?;
        history.append(&mut new_steps);
        for (ts, xs) in samples {
            let ev = err_of(&xs);
            let ed = delayed_error(&history, &c, past, ts - tau, &mut buf);
            run.trace.t.push(ts);
            run.trace.e.push(ev);
            run.trace.u.push(out_of(at, ed));
            run.trace.y.push(-ev);
            run.states.push(xs);
        }
        t = out.t;
        x = out.x;
        if let crate::Stop::Event { index, .. } = out.stop {
            if index == 0 {
                run.zero_crossings.push(t);
            }
            // Zero may also be a breakpoint (a relay's): then it is both.
            let ev = err_of(&x);
            if index > 0 || (level == 0.0 && near.iter().any(|b| *b == 0.0 && ev.abs() <= 1e-12 * (1.0 + ev.abs()))) {
                let kt = t + tau;
                let pos = kinks.partition_point(|k| *k < kt);
                kinks.insert(pos, kt);
                run.trace.switches += 1;
                if discontinuous {
                    run.input_jumps.push(kt);
                }
            }
            // Sample the event itself.
            run.trace.t.push(t);
            run.trace.e.push(ev);
            run.trace.u.push(out_of(at, delayed_error(&history, &c, past, t - tau, &mut buf)));
            run.trace.y.push(-ev);
            run.states.push(x.clone());
        }
        // The element's switch, when the segment ran to it.
        if let (crate::Stop::End, Some((s_ev, gd))) = (&out.stop, element_event) {
            if t >= s_ev + tau {
                match gd {
                    Guard::Level { direction, .. } => e.cross(&mut estate, direction),
                    Guard::Reversal { .. } => {
                        let xv = delayed_error(&history, &c, past, s_ev, &mut buf);
                        e.reverse(&mut estate, xv);
                    }
                }
                run.trace.switches += 1;
                if discontinuous {
                    run.input_jumps.push(t);
                }
            }
        }
        // A switch of the past's, when the segment ran to it.
        if pending.front().is_some_and(|p| t >= p.0) {
            if let Some((_, q)) = pending.pop_front() {
                estate = q;
                run.trace.switches += 1;
                if discontinuous {
                    run.input_jumps.push(t);
                }
            }
        }
        // Keep the history to the last delay (plus a margin of steps).
        let keep_from = t - 2.0 * tau;
        let drop = history.partition_point(|st| st.t1 < keep_from);
        if drop > 4096 {
            history.drain(..drop);
        }
    }
    run.trace.final_state = x;
    run.input_jumps.sort_by(f64::total_cmp);
    Ok(run)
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

/// The attracting oscillation of a loop with dead time and any element other than the two-level
/// relay (saturation, dead zone, a relay with dead zone, backlash, ...), simulated by the method
/// of steps from
/// $y = A$ (the predicted amplitude) over `max_periods` periods of the predicted frequency, and
/// measured as in [`delayed_relay_orbit`]. `Ok(None)` when it does not settle into a periodic
/// oscillation within 50 % of the predicted frequency.
///
/// # Errors
/// Non-positive guesses; the simulator's errors other than divergence.
pub fn delayed_orbit(
    g: &Tf,
    e: &Element,
    amplitude_guess: f64,
    frequency_guess: f64,
    max_periods: f64,
) -> Result<Option<PeriodicOrbit>, SimError> {
    positive("amplitude_guess", amplitude_guess)?;
    positive("frequency_guess", frequency_guess)?;
    let period_guess = 2.0 * std::f64::consts::PI / frequency_guess;
    let bound = 1e3 * (1.0 + amplitude_guess + e.threshold().abs());
    let run = match run_delayed_from(
        g,
        e,
        (amplitude_guess, None),
        (max_periods * period_guess, period_guess / 1000.0),
        bound,
    ) {
        Ok(r) => r,
        Err(SimError::Diverged { .. }) => return Ok(None),
        Err(err) => return Err(err),
    };
    if run.zero_crossings.len() < 24 {
        return Ok(None);
    }
    let st = SwitchedTrace {
        t: run.trace.t,
        x: run.states,
        sigma: run.trace.y,
        u: run.trace.u,
        switch_times: run.zero_crossings,
        sliding: Vec::new(),
        input_jumps: run.input_jumps,
    };
    Ok(measure_orbit(&st, frequency_guess, 1e-8))
}

/// The rational part $N/D$ of $G = (N/D)e^{-sL}$, which must be strictly proper.
pub(crate) fn strictly_proper_part(g: &Tf) -> Result<Tf, SimError> {
    let rational = Tf::from_polys(g.num().clone(), g.den().clone()).map_err(|err| SimError::Plant(err.to_string()))?;
    if rational.relative_degree() == 0 {
        return Err(SimError::Plant("the plant must be strictly proper".into()));
    }
    Ok(rational)
}

/// How many times $e(t)$ crosses `level` over one `period`, counted on `grid` samples (at
/// least 2).
pub(crate) fn crossings_per_period(e: impl Fn(f64) -> f64, period: f64, level: f64, grid: usize) -> usize {
    (0..grid)
        .filter(|&k| {
            let a = e(period * k as f64 / grid as f64) - level;
            let b = e(period * (k + 1) as f64 / grid as f64) - level;
            (a < 0.0) != (b < 0.0)
        })
        .count()
        .max(2)
}

/// Whether a periodic orbit of a delay loop of period `period` (and amplitude `amplitude`)
/// attracts, from a run of the method of steps that starts on it (`exact`: its past over
/// $[-L, 0]$ and its plant state at 0, which is perturbed here by about $10^{-7}$ of its size),
/// over 40 and then 400 periods, and at least 8 and then 40
/// delays, after the first delay (until then the plant is driven by the past alone, open loop;
/// after it, a perturbation returns once per delay). The deviation from the period
/// of the time between zero crossings of $e$ one period (`per_period` crossings) apart
/// shrinking by half means stable; doubling, or the loop leaving the oscillation (dying out,
/// diverging), unstable; neither over 400 periods (a multiplier within about 0.2 % of the unit
/// circle) is called stable, since the loop does not depart.
pub(crate) fn attracts(
    g: &Tf,
    e: &Element,
    exact: &Start<'_>,
    (period, amplitude): (f64, f64),
    per_period: usize,
) -> Result<bool, SimError> {
    let size = exact.x0.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(f64::MIN_POSITIVE);
    let start = &Start {
        x0: exact.x0.iter().enumerate().map(|(i, v)| v + 1e-7 * size * (1.0 + 0.37 * i as f64)).collect(),
        past: exact.past,
        state: exact.state,
        switches: exact.switches.clone(),
        crossings: exact.crossings.clone(),
        level: exact.level,
    };
    let bound = 1e3 * (1.0 + amplitude + e.threshold().abs());
    // Over the first delay the plant is driven by the (exact) past alone: the loop closes at
    // t = L, so the deviation is compared from then on.
    let closed = g.delay();
    // A perturbation comes back once per delay: the run spans at least 8 (then 40) of them.
    for (periods, rounds) in [(40.0, 8.0), (400.0, 40.0)] {
        let t_end = closed + (periods * period).max(rounds * closed);
        let run = match run_delayed_from(g, e, (0.0, Some(start)), (t_end, period / 20.0), bound) {
            Ok(r) => r,
            Err(SimError::Diverged { .. }) => return Ok(false),
            Err(err) => return Err(err),
        };
        let z0 = run.zero_crossings.partition_point(|t| *t < closed);
        let z = &run.zero_crossings[z0..];
        if z.len() < 4 * per_period + 4 || z[z.len() - 1] < t_end - 0.1 * (t_end - closed) {
            return Ok(false);
        }
        let dev = |i: usize| ((z[i + per_period] - z[i]) - period).abs();
        let first = (0..2 * per_period).map(dev).fold(0.0f64, f64::max);
        let last = (z.len() - 3 * per_period..z.len() - per_period).map(dev).fold(0.0f64, f64::max);
        if last > 2.0 * first.max(1e-12 * period) {
            return Ok(false);
        }
        if last < 0.5 * first {
            return Ok(true);
        }
    }
    Ok(true)
}
