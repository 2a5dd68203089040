//! Nonlinear design with lure: the methods that use a nonlinearity on purpose.
//!
//! | module | what |
//! |---|---|
//! | [`sliding`] | sliding-mode control $u = -M\operatorname{sgn}(s)$ on a Hurwitz surface, boundary layer, chattering |
//! | [`antiwindup`] | PI(D) with a saturated actuator: clamping and back-calculation |
//! | [`autotune`] | Åström–Hägglund relay autotuning, Ziegler–Nichols and Tyreus–Luyben settings |
//! | [`compensate`] | the smallest gain change or lag/lead compensator that stops a predicted limit cycle |
//! | [`optimal`] | time-optimal (bang-bang) control of the double integrator |
//! | [`linearise`] | feedback linearisation of the pendulum |

pub mod antiwindup;
pub mod autotune;
pub mod compensate;
pub mod error;
pub mod linearise;
pub mod optimal;
pub mod sliding;

pub use error::DesignError;
