//! Simulation of the Lur'e loop for lure: $\dot x = Ax + Bu,\ e = r - Cx,\ u = f(e)$ with
//! switches only at located events, sliding motions, Zeno detection, plants with dead time,
//! and the switched (sliding-mode, relay-feedback) loops of `lure-design`.
//!
//! **Invariant.** The element switches only at events located by the integrator of
//! [`lure_ode`]; tolerances, the divergence bound and the measures of a trace are relative to
//! the loop's own scale ([`error_scale`]), so a verdict does not depend on the units.
//!
//! | item | what |
//! |---|---|
//! | [`simulate`] | the loop from $y(0) = y_0$ over $[0, T]$ ([`SimOptions`]), Filippov sliding, Zeno detection; dead time dispatched to [`simulate_delayed`] |
//! | [`simulate_from_state`] | the same from a given plant state |
//! | [`simulate_delayed`] | a plant with dead time: scheduled relay switches, or the method of steps |
//! | [`run_delayed_from`], [`Start`], [`DelayedRun`], [`PastError`] | the method of steps from a given past, with the located zero crossings of $e$ (the delay-orbit solvers' simulator) |
//! | [`Trace`] | a simulated response; [`Trace::tail`] classifies its end ([`Tail`]), [`Trace::oscillation`] measures a steady oscillation ([`Oscillation`]) |
//! | [`error_scale`], [`element_scales`] | the amplitude scale every tolerance is relative to |
//! | [`Loop`], [`LoopState`], [`Mode`], [`GuardKind`], [`switch`], [`maybe_slide`], [`initial_state`] | the loop as a hybrid system for the event engine [`lure_ode::drive`]: mode-dependent field and guards, the mode after an event, entering a sliding motion, the state with a given initial output |
//! | [`switched::SwitchedLoop`] | a plant under a switching law on $\sigma = k^Tx - \sigma_0$ (relay with hysteresis, boundary layer), actuator delay and lags, matched disturbance ([`switched`] module: [`switched::Law`], [`switched::Actuator`], [`switched::SwitchedOptions`], [`switched::SwitchedTrace`], [`switched::RelayHistory`]) |
//! | [`switched::companion_balance`], [`switched::median_gain`] | the diagonal balance of a companion realisation, the size of a frequency response near a frequency |
//! | [`linear_rate`], [`output_rate`] | $Ax + bu$ and $c^T(Ax + bu)$, the one evaluation of the plant's rate |
//! | [`strictly_proper_part`] | the rational part of a plant with dead time, checked strictly proper |
//! | [`positive`], [`non_negative`] | option checks returning the typed error naming the option |
//! | [`SimError`], [`PlantError`] | what can go wrong (the integrator's [`lure_ode::OdeError`] wrapped) |

pub mod delay;
pub mod error;
pub mod linear;
pub mod lure_loop;
pub mod switched;

pub use delay::{run_delayed_from, simulate_delayed, DelayedRun, PastError, Start};
pub use error::{non_negative, positive, PlantError, SimError};
pub use linear::{linear_rate, output_rate, strictly_proper_part};
pub use lure_loop::{
    element_scales, error_scale, initial_state, maybe_slide, simulate, simulate_from_state, switch, GuardKind, Loop,
    LoopState, Mode, Oscillation, SimOptions, Tail, Trace,
};
