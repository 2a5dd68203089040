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

use crate::error::SimError;
use crate::orbit::PeriodicOrbit;
use crate::switched::{Actuator, Law, SwitchedLoop, SwitchedOptions};
use lure_lti::Tf;
use lure_nonlinearities::Element;
use nalgebra::DVector;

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
    if !(frequency_guess.is_finite() && frequency_guess > 0.0) {
        return Err(SimError::InvalidOption {
            field: "frequency_guess",
            requirement: "a finite number > 0",
            value: frequency_guess,
        });
    }
    if !(max_periods.is_finite() && max_periods >= 20.0) {
        return Err(SimError::InvalidOption {
            field: "max_periods",
            requirement: "a finite number >= 20",
            value: max_periods,
        });
    }
    let rational = Tf::from_polys(g.num().clone(), g.den().clone()).map_err(|e| SimError::Plant(e.to_string()))?;
    if rational.relative_degree() == 0 {
        return Err(SimError::Plant("the plant must be strictly proper".into()));
    }
    let ss = rational.to_state_space().map_err(|e| SimError::Plant(e.to_string()))?;
    let n = ss.order();
    // sigma = y, u = -M sgn(y) = M sgn(e) with e = -y.
    let lp = SwitchedLoop {
        a: ss.a.clone(),
        b: ss.b.clone(),
        k: DVector::from_iterator(n, ss.c.iter().copied()),
        offset: 0.0,
        law: Law::Relay { amplitude: output, hysteresis },
        actuator: Actuator { delay: g.delay(), ..Actuator::default() },
        disturbance: None,
    };
    let period_guess = 2.0 * std::f64::consts::PI / frequency_guess;
    let t_end = max_periods * period_guess;
    let mut opts = SwitchedOptions::new(t_end);
    opts.dt = period_guess / 1000.0;
    let tr = match lp.simulate(&vec![0.0; n], &opts) {
        Ok(tr) => tr,
        Err(SimError::Diverged { .. }) => return Ok(None),
        Err(e) => return Err(e),
    };
    // Convergence: the last switches (every second one is a full period) repeat.
    let sw = &tr.switch_times;
    if sw.len() < 12 {
        return Ok(None);
    }
    let m = sw.len();
    let periods: Vec<f64> = (m - 10..m).map(|i| sw[i] - sw[i - 2]).collect();
    let p_mean = periods.iter().sum::<f64>() / periods.len() as f64;
    if periods.iter().any(|p| (p - p_mean).abs() > 1e-9 * p_mean) {
        return Ok(None);
    }
    let state_at = |t: f64| tr.t.iter().position(|s| *s >= t).map(|i| &tr.x[i]);
    let (Some(x1), Some(x0)) = (state_at(sw[m - 1]), state_at(sw[m - 3])) else { return Ok(None) };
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
        return Ok(None);
    }
    let from = sw[m - 7];
    let Some((amplitude, period)) = tr.steady_oscillation(from) else { return Ok(None) };
    // The oscillation the loop settles into must be the one asked about (a delay plant has
    // many describing-function solutions, most of them spurious).
    if (period * frequency_guess / (2.0 * std::f64::consts::PI) - 1.0).abs() > 0.5 {
        return Ok(None);
    }
    // First harmonic of e = -sigma over the last full period (trapezoidal: spectrally accurate
    // for the smooth pieces, second order at the kinks).
    let (ta, tb) = (sw[m - 3], sw[m - 1]);
    let w = 2.0 * std::f64::consts::PI / (tb - ta);
    let (mut a1, mut b1) = (0.0, 0.0);
    let pts: Vec<(f64, f64)> =
        tr.t.iter().zip(&tr.sigma).filter(|(t, _)| **t >= ta && **t <= tb).map(|(t, s)| (*t, -*s)).collect();
    for k in 1..pts.len() {
        let (t0, e0) = pts[k - 1];
        let (t1, e1) = pts[k];
        let h = t1 - t0;
        a1 += 0.5 * h * (e0 * (w * t0).cos() + e1 * (w * t1).cos());
        b1 += 0.5 * h * (e0 * (w * t0).sin() + e1 * (w * t1).sin());
    }
    let scale = 2.0 / (tb - ta);
    Ok(Some(PeriodicOrbit {
        period,
        frequency: 2.0 * std::f64::consts::PI / period,
        amplitude,
        fundamental_amplitude: scale * a1.hypot(b1),
        floquet: Vec::new(),
        stable: true,
        state: x1.clone(),
        residual,
    }))
}

/// The true orbit near a describing-function prediction $(A, \omega, N)$, by whichever method
/// applies: shooting with Floquet multipliers ([`crate::find_orbit`]) for a rational strictly
/// proper plant; for a plant with dead time and a two-level relay, the simulation of
/// [`delayed_relay_orbit`] (for a predicted-stable cycle only: an unstable one is not reached
/// by simulation). `Ok(None)`: no orbit near the prediction.
///
/// # Errors
/// [`SimError::Plant`] naming why the orbit is not computed (dead time with another element,
/// an unstable prediction with dead time, a biproper plant); the methods' errors.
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
        Element::Relay { deadzone, .. } if *deadzone == 0.0 => {
            if predicted_stable {
                delayed_relay_orbit(g, e, frequency, 300.0)
            } else {
                Err(SimError::Plant(
                    "an unstable cycle of a loop with dead time is not reached by simulation: not computed".into(),
                ))
            }
        }
        _ => Err(SimError::Plant("not computed for a plant with dead time (only for two-level relays)".into())),
    }
}
