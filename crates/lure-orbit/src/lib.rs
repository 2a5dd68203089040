//! Exact periodic orbits of the Lur'e loop for lure: the true oscillation near each
//! describing-function prediction, with the evidence of its stability, by the method that
//! applies to the loop.
//!
//! **Invariant.** An orbit is reported only as found and checked: the shooting method's
//! Newton residual and Floquet multipliers, the exact switching conditions' residuals, a
//! simulation that settles into it, or a run of the delay loop from the orbit's own past; an
//! orbit that cannot be computed for a loop says why ([`OrbitError::is_not_computed`]) instead.
//!
//! | item | what |
//! |---|---|
//! | [`exact_orbit`] | **the entry point**: the exact orbit near a prediction $(A, \omega, N)$, dispatched to the method that applies (below) |
//! | [`find_orbit`] | shooting on a Poincaré section with Floquet multipliers (rational strictly proper plants) |
//! | [`exact_from_guess`] | the same from a prediction with bias, with the error estimates of the measures |
//! | [`relay_orbit`] | exact symmetric relay oscillations from matrix exponentials (two- and three-level, hysteresis), with the monodromy's multipliers |
//! | [`delayed_relay_conditions`], [`delayed_three_level_conditions`] | exact switching conditions of relay loops with dead time, stable or not |
//! | [`delayed_relay_orbit`], [`delayed_orbit`] | the attracting oscillation of a loop with dead time, by simulation from rest |
//! | [`harmonic_balance`], [`harmonic_balance_biased`] | many-harmonic balance for loops with dead time (memoryless elements and backlash), checked by the method of steps |
//! | [`run_from_balance`] | the loop run by the method of steps from a balanced orbit's own past |
//! | [`continue_prediction`], [`continue_prediction_within_budget`] | the exact orbit that continues a predicted cycle (same stability, nearest, isolated), or why there is none |
//! | [`forced::exact_forced`], [`forced::exact_gain_branches`], [`forced::sweep::simulate_sweep`] | the loop driven by $r = R\sin\omega t$: exact forced orbits continued in $\omega$ through the folds (Floquet multipliers, exact folds, period doubling); exact cycles of $KG$ over a gain range; slow simulated frequency sweeps |
//! | [`budget_note`], [`MAX_EXACT_ORBITS`], [`MAX_DELAY_PERIODS`] | the work budget of an analysis and the reason given beyond it |
//! | [`PeriodicOrbit`], [`ExactOrbit`], [`OrbitErrors`] | an orbit, with its method, bias, error estimates and stability evidence |
//! | [`Predicted`], [`Continuation`] | a predicted cycle as the pairing sees it; the paired orbit or the reason for none |
//! | [`BalancedOrbit`], [`RelayOrbit`] | the harmonic balance's and the relay conditions' own results |
//! | [`OrbitError`], [`NotComputed`], [`positive`] | what can go wrong (the simulator's and the integrator's errors wrapped), the option check |

pub mod continuation;
pub mod delay_orbit;
pub mod delay_relay;
pub mod error;
pub mod exact;
pub mod forced;
pub mod harmonic;
pub mod periodic;
pub mod relay;
pub mod shooting;

pub use continuation::{
    budget_note, continue_prediction, continue_prediction_within_budget, MAX_DELAY_PERIODS, MAX_EXACT_ORBITS,
};
pub use delay_orbit::{delayed_orbit, delayed_relay_orbit};
pub use delay_relay::{delayed_relay_conditions, delayed_three_level_conditions};
pub use error::{positive, NotComputed, OrbitError};
pub use exact::exact_orbit;
pub use harmonic::{harmonic_balance, harmonic_balance_biased, run_from_balance, BalancedOrbit};
pub use periodic::{Continuation, ExactOrbit, OrbitErrors, PeriodicOrbit, Predicted};
pub use relay::{relay_orbit, RelayOrbit};
pub use shooting::{exact_from_guess, find_orbit};
