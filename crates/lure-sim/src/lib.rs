//! Simulation for lure: event-exact integration, hybrid Lur'e loops, periodic orbits.
//!
//! | item | what |
//! |---|---|
//! | [`dopri::integrate`] | Dormand–Prince 5(4), dense output, directional events located by Brent's method |
//! | [`simulate`] | $\dot x = Ax + Bu,\ e = r - Cx,\ u = f(e)$ with switches only at events, Filippov sliding, Zeno detection |
//! | [`find_orbit`] | the exact periodic orbit near a describing-function prediction, with its Floquet multipliers |
//! | [`continue_prediction`] | the exact orbit that continues a predicted cycle (same stability, nearest, isolated), or why there is none |
//! | [`relay_orbit`] | exact symmetric relay oscillations from matrix exponentials (two- and three-level, with hysteresis) |
//! | [`Trace::oscillation`] | the steady oscillation's amplitude (half peak-to-peak of $e$) and frequency |

pub mod delay;
pub mod delay_relay;
pub mod dopri;
pub mod error;
pub mod harmonic;
pub mod lure_loop;
pub mod orbit;
pub mod relay;
pub mod switched;

pub use delay::{delayed_orbit, delayed_relay_orbit, exact_orbit, simulate_delayed};
pub use delay_relay::{delayed_relay_conditions, delayed_three_level_conditions};
pub use dopri::{integrate, Crossing, Options, Stop};
pub use error::SimError;
pub use harmonic::{harmonic_balance, harmonic_balance_biased, run_from_balance, BalancedOrbit};
pub use lure_loop::{error_scale, simulate, simulate_from_state, Oscillation, SimOptions, Tail, Trace};
pub use orbit::{
    budget_note, continue_prediction, continue_prediction_within_budget, exact_from_guess, find_orbit, Continuation,
    ExactOrbit, OrbitErrors, PeriodicOrbit, Predicted, MAX_DELAY_PERIODS, MAX_EXACT_ORBITS,
};
pub use relay::{relay_orbit, RelayOrbit};
