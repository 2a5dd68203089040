//! Simulation for lure: event-exact integration, hybrid Lur'e loops, periodic orbits.
//!
//! | item | what |
//! |---|---|
//! | [`dopri::integrate`] | Dormand–Prince 5(4), dense output, directional events located by Brent's method |
//! | [`simulate`] | $\dot x = Ax + Bu,\ e = r - Cx,\ u = f(e)$ with switches only at events, Filippov sliding, Zeno detection |
//! | [`Trace::oscillation`] | the steady oscillation's amplitude (half peak-to-peak of $e$) and frequency |

pub mod dopri;
pub mod error;
pub mod lure_loop;

pub use dopri::{integrate, Crossing, Options, Stop};
pub use error::SimError;
pub use lure_loop::{simulate, Oscillation, SimOptions, Trace};
