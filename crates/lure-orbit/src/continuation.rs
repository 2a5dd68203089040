//! An exact orbit belongs to a predicted cycle only if it is
//! that prediction's continuation: the same stability type, amplitude and frequency within a
//! factor of 2 (and the bias within half the amplitude), no other prediction closer, and — the
//! falsifier of an isolated orbit — no nontrivial multiplier within $10^{-4}$ of 1. Newton's
//! method is started from the describing-function state; if what it finds does not pair, from
//! the exact switching conditions of a relay, from a harmonic balance continued from the
//! prediction, and from the prediction scaled in amplitude and frequency. When nothing pairs the
//! reason is reported instead of an orbit.

use crate::error::OrbitError;
use crate::periodic::{Continuation, ExactOrbit, OrbitErrors, PeriodicOrbit, Predicted};
use crate::shooting::{exact_from_guess, exact_from_state};
use lure_lti::Tf;
use lure_nonlinearities::Element;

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
) -> Result<Continuation, OrbitError> {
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
fn relay_start(g: &Tf, e: &Element, p: &Predicted) -> Result<Option<(Vec<f64>, f64)>, OrbitError> {
    let (m, d, h) = match *e {
        Element::Relay { output, deadzone, hysteresis } => (output, deadzone, hysteresis),
        Element::Quantizer { step } if p.amplitude < 1.5 * step => (step, 0.5 * step, 0.0),
        _ => return Ok(None),
    };
    let relay = Element::relay(m, d, h)?;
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
pub fn continue_prediction(g: &Tf, e: &Element, all: &[Predicted], i: usize) -> Result<Continuation, OrbitError> {
    let Some(p) = all.get(i).copied() else {
        return Err(OrbitError::NoSuchPrediction);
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
    let consider = |o: Result<Option<ExactOrbit>, OrbitError>, reasons: &mut Vec<String>| -> Option<ExactOrbit> {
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

/// An orbit of a loop with dead time from one of the methods of [`crate::delay_orbit`],
/// [`crate::delay_relay`] and [`crate::harmonic`], with the errors they can estimate.
fn delayed_candidate(g: &Tf, e: &Element, p: &Predicted) -> Result<Result<ExactOrbit, String>, OrbitError> {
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
                    crate::delay_orbit::delayed_relay_orbit(g, e, p.frequency, 300.0)?
                } else {
                    crate::delay_orbit::delayed_orbit(g, e, p.amplitude, p.frequency, 300.0)?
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
                if let Some(o) = crate::delay_orbit::delayed_orbit(g, e, p.amplitude, p.frequency, 300.0)? {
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
fn continue_delayed(g: &Tf, e: &Element, all: &[Predicted], i: usize) -> Result<Continuation, OrbitError> {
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
    use num_complex::Complex64;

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
