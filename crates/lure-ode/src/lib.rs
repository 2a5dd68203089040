//! Event-exact ODE integration for lure: Dormand–Prince 5(4) with dense output and
//! directional events, and one hybrid event engine that every mode-switching simulation of
//! the workspace drives.
//!
//! **Invariant.** All time stepping goes through [`integrate`]; the engine [`drive`] only
//! sequences its segments, so a loop over [`integrate`] and the same loop on [`drive`] make
//! the same floating-point steps.
//!
//! | item | what |
//! |---|---|
//! | [`integrate`] | Dormand–Prince 5(4) from $t_0$ to $t_{end}$ (either direction), stopping at the first guard crossing, located by Brent's method on the dense output |
//! | [`Options`] | tolerances, largest step, step budget, divergence bound ([`Options::validate`]) |
//! | [`Crossing`] | a guard's crossing direction (rising, falling, both) |
//! | [`Step`] | one accepted step's dense output ([`Step::eval`], [`Step::eval_derivative`], [`Step::end`]) |
//! | [`eval_steps`] | a stored sequence of steps evaluated at any time of its span |
//! | [`Outcome`], [`Stop`] | where an integration ended and why (end time, or guard $k$ at $t$) |
//! | [`VectorFn`] | the right-hand-side and guard signature `(t, x, out)` |
//! | [`drive`] | the hybrid engine: mode-dependent field and guards, events handled by a [`Control`] (switch mode, reset state, stop), an event budget |
//! | [`Control`], [`Segment`], [`Action`] | the caller's side of [`drive`]: each segment's end and guard directions, each step, each event |
//! | [`Run`], [`Ending`] | where a hybrid run ended and why (stopped, finished, budget) |
//! | [`ModeFn`] | the mode-dependent field and guard signature `(state, t, x, out)` |
//! | [`OdeError`] | invalid options, step size below the time resolution, step budget, divergence |

pub mod dopri;
pub mod error;
pub mod hybrid;

pub use dopri::{eval_steps, integrate, Crossing, Options, Outcome, Step, Stop, VectorFn};
pub use error::OdeError;
pub use hybrid::{drive, Action, Control, Ending, ModeFn, Run, Segment};
