//! Phase-plane analysis of planar systems for lure.
//!
//! | item | what |
//! |---|---|
//! | [`ExprSystem`] | $\dot x_1 = f_1(x_1, x_2, t)$, $\dot x_2 = f_2(x_1, x_2, t)$ from expressions, exact Jacobian |
//! | [`equilibria()`] | all $x^*$ with $f(x^*) = 0$ in a window, classified from the eigenvalues of $\partial f/\partial x$ |
//! | [`trajectory()`] | forward/backward integration with Filippov sliding on `sgn` switching curves |
//! | [`limit_cycles()`] | isolated closed orbits with period and Floquet multiplier |
//! | [`nullclines()`] | the curves $f_1 = 0$, $f_2 = 0$ (and isoclines $f_2 = m f_1$) |
//! | [`portrait()`] | all of the above for one window, trajectories in parallel |
//!
//! ```
//! use lure_phaseplane::{equilibria, ExprSystem, Window, Kind};
//! // The chapter's Example 1: a damped pendulum.
//! let sys = ExprSystem::parse("x2", "-x2 - 10*sin(x1)")?;
//! let w = Window::new([-7.0, 7.0], [-6.0, 6.0])?;
//! let eq = equilibria(&sys, &w)?;
//! assert_eq!(eq.points.len(), 5);
//! assert_eq!(eq.points[2].kind, Kind::StableFocus);
//! assert_eq!(eq.points[1].kind, Kind::Saddle);
//! # Ok::<(), lure_phaseplane::PhaseError>(())
//! ```

pub mod cycles;
pub mod equilibria;
pub mod error;
pub mod nullclines;
pub mod portrait;
pub mod system;
pub mod trajectory;

pub use cycles::{limit_cycles, LimitCycle};
pub use equilibria::{classify, equilibria, Equilibria, Equilibrium, Kind};
pub use error::PhaseError;
pub use nullclines::{isocline, nullclines, vector_field};
pub use portrait::{portrait, Portrait, PortraitOptions};
pub use system::{ClosureSystem, ExprSystem, Field, Window};
pub use trajectory::{trajectory, End, Trajectory, TrajectoryOptions};
