//! Phase-plane analysis of planar systems for lure.
//!
//! | item | what |
//! |---|---|
//! | [`ExprSystem`] | $\dot x_1 = f_1(x_1, x_2, t)$, $\dot x_2 = f_2(x_1, x_2, t)$ from expressions, exact Jacobian |
//! | [`equilibria()`] | all $x^*$ with $f(x^*) = 0$ in a window (and Filippov equilibria of discontinuous fields), each once, classified from the eigenvalues of $\partial f/\partial x$ only where they decide |
//! | [`trajectory()`] | forward/backward integration with Filippov sliding on `sgn` switching curves |
//! | [`closed_orbits()`] | isolated closed orbits (limit cycles, falsified before they are reported) and families of closed orbits around centres, with periods and Floquet multipliers |
//! | [`nullclines()`] | the curves $f_1 = 0$, $f_2 = 0$ (and isoclines $f_2 = m f_1$) |
//! | [`forced_portrait()`] | a periodically forced system $f(t + T, x) = f(t, x)$: its periodic orbits of period $kT$ (fixed points of the stroboscopic map $P^k$ by shooting, with Floquet multipliers, falsified) and the Poincaré section of long simulations |
//! | [`portrait()`] | all of the above for one window, trajectories in parallel, horizons from the field's [`time_scale()`] |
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
pub mod forced;
pub mod nullclines;
pub mod portrait;
pub mod system;
pub mod trajectory;

pub use cycles::{closed_orbits, limit_cycles, ClosedOrbits, LimitCycle, OrbitFamily, UnverifiedOrbit};
pub use equilibria::{classify, equilibria, Equilibria, Equilibrium, Kind, Nature, Sliding};
pub use error::PhaseError;
pub use forced::{check_periodic, forced_portrait, ForcedOptions, ForcedOrbit, ForcedPortrait, ForcedStability};
pub use nullclines::{isocline, nullclines, vector_field};
pub use portrait::{portrait, time_scale, Portrait, PortraitOptions};
pub use system::{ClosureSystem, ExprSystem, Field, Window};
pub use trajectory::{trajectory, End, Trajectory, TrajectoryOptions};
