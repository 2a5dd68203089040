//! Periodic orbits of loops whose plant has dead time by simulation, and their stability:
//! the true oscillation of a two-level relay loop whose plant has dead time,
//! $G(s) = \frac{N(s)}{D(s)}e^{-sT}$.
//!
//! The relay's output is piecewise constant, so the plant sees each switch exactly $T$ later:
//! [`lure_sim::switched`] schedules it and stops the integration there, and the loop is simulated
//! event-exactly without a history buffer. From rest, with the relay at $+M$, the simulation
//! runs until the switching instants repeat to $10^{-9}$ of a period and the plant state at the
//! switches to $10^{-7}$; the orbit is then measured on the dense output (half peak-to-peak of
//! $e$, its first Fourier harmonic, the period from the located switches).
//!
//! What this does not give: Floquet multipliers. The state of a delay loop includes the input
//! history over the last $T$ seconds, so its monodromy is an operator on a function space, not a
//! matrix; the orbit is reported as stable because the simulation converges to it (it
//! attracts from rest), and an unstable cycle, which no simulation converges to, is not found.

use crate::error::{positive, NotComputed, OrbitError};
use crate::periodic::PeriodicOrbit;
use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_sim::switched::{SwitchedLoop, SwitchedOptions, SwitchedTrace};
use lure_sim::{run_delayed_from, Start};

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
) -> Result<Option<PeriodicOrbit>, OrbitError> {
    let Element::Relay { output, deadzone, hysteresis } = *e else {
        return Err(NotComputed::DelayNeedsRelay.into());
    };
    if deadzone != 0.0 {
        return Err(NotComputed::DelayNeedsNoDeadZone.into());
    }
    positive("frequency_guess", frequency_guess)?;
    if !(max_periods.is_finite() && max_periods >= 20.0) {
        return Err(OrbitError::InvalidOption {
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
        Err(e) if e.is_divergence() => return Ok(None),
        Err(e) => return Err(e.into()),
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
    let mut first = lure_numerics::harmonic::FirstHarmonic::new(w);
    let pts: Vec<(f64, f64)> =
        tr.t.iter().zip(&tr.sigma).filter(|(t, _)| **t >= ta && **t <= tb).map(|(t, s)| (*t, -*s)).collect();
    for k in 1..pts.len() {
        let ((t0, e0), (t1, e1)) = (pts[k - 1], pts[k]);
        let h = t1 - t0;
        first.add(t0, 0.5 * h, e0);
        first.add(t1, 0.5 * h, e1);
    }
    Some(PeriodicOrbit {
        period,
        frequency: 2.0 * std::f64::consts::PI / period,
        amplitude,
        fundamental_amplitude: first.amplitude(tb - ta),
        floquet: Vec::new(),
        stable: true,
        state: x1.clone(),
        residual,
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
) -> Result<Option<PeriodicOrbit>, OrbitError> {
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
        Err(err) if err.is_divergence() => return Ok(None),
        Err(err) => return Err(err.into()),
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

/// How many times $e(t)$ crosses `level` over one `period`, counted on `grid` samples (at
/// least 2).
pub(crate) fn crossings_per_period(e: impl Fn(f64) -> f64, period: f64, level: f64, grid: usize) -> usize {
    // Each sample once (the end of one interval is the start of the next).
    let samples: Vec<f64> = (0..=grid).map(|k| e(period * k as f64 / grid as f64) - level).collect();
    samples.windows(2).filter(|ab| (ab[0] < 0.0) != (ab[1] < 0.0)).count().max(2)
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
) -> Result<bool, OrbitError> {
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
            Err(err) if err.is_divergence() => return Ok(false),
            Err(err) => return Err(err.into()),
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
