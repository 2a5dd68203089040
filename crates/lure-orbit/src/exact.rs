//! The one entry point to the exact orbit near a describing-function prediction: it
//! dispatches to the method that applies to the loop.

use crate::delay_orbit::{delayed_orbit, delayed_relay_orbit};
use crate::delay_relay::{delayed_relay_conditions, delayed_three_level_conditions};
use crate::error::{NotComputed, OrbitError};
use crate::harmonic::harmonic_balance;
use crate::periodic::PeriodicOrbit;
use lure_lti::Tf;
use lure_nonlinearities::Element;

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
/// [`OrbitError::is_not_computed`] errors naming why the orbit is not computed (a biproper plant; with dead time,
/// the bias of an element without odd symmetry around an integrating plant); the
/// methods' errors.
pub fn exact_orbit(
    g: &Tf,
    e: &Element,
    amplitude: f64,
    frequency: f64,
    n: num_complex::Complex64,
    predicted_stable: bool,
) -> Result<Option<PeriodicOrbit>, OrbitError> {
    if g.relative_degree() == 0 {
        return Err(NotComputed::Biproper.into());
    }
    if g.is_rational() {
        return crate::shooting::find_orbit(g, e, amplitude, frequency, n);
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
                if let Some(b) = harmonic_balance(g, e, amplitude, frequency)? {
                    return Ok(Some(b.orbit));
                }
            }
            if predicted_stable {
                delayed_orbit(g, e, amplitude, frequency, 300.0)
            } else if balanced {
                Ok(None)
            } else {
                Err(NotComputed::UnreachableUnstableCycle.into())
            }
        }
    }
}
