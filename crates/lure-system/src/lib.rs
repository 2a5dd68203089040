//! Systems with any number of states for lure: $\dot x = f(x, u, t)$, $y = h(x, u, t)$ with
//! $x \in \mathbb{R}^n$ ($n \le$ [`MAX_STATES`]), inputs $u \in \mathbb{R}^m$ and outputs
//! $y \in \mathbb{R}^p$, written as expressions in `x1 ... xn`, `u1 ... um`, `t` and named
//! parameters.
//!
//! | entry point | what it answers |
//! |---|---|
//! | [`System::parse`], [`System::new`] with [`SystemSpec`] | the system, its exact symbolic Jacobians $\partial f/\partial x$, $\partial f/\partial u$, $\partial h/\partial x$, $\partial h/\partial u$ |
//! | [`Window`] | the box $\prod_i [a_i, b_i]$ searched |
//! | [`System::equilibria`] → [`EquilibriaReport`] | every equilibrium of $f(x, u^0) = 0$ in the box, each certified unique by the Krawczyk operator, with its eigenvalues, [`Kind`], unstable dimension and stable/unstable subspaces; `complete`; the undecided sets ([`EquilibriumSet`]: a curve/manifold of equilibria, a degenerate cluster) |
//! | [`System::linearise`] → [`Linearisation`] | $A, B, C, D$ at $(x^*, u^*)$, eigenvalues, controllability/observability ([`RankTest`]), Eising's distances ([`Distance`]), $G(s)$ for one input and one output, whether the point is an equilibrium |
//! | [`System::simulate`] → [`Trajectory`] | the response from $x_0$ with $u = u^0$, event-exact at every `sgn`, `abs`, `sat` switch, Filippov sliding on one surface ([`simulate`]) |
//! | [`System::vector_field`] | $f(\cdot, u^0)$ as [`lure_expr::Function`]s of exactly $x_1, \dots, x_n$ (for Lyapunov and Krasovskii analyses) |
//! | [`spectrum::eigenvalues`], [`spectrum::hyperbolicity`], [`spectrum::invariant_subspaces`] | balanced QR eigenvalues; a proof that no eigenvalue of a matrix set is on the imaginary axis; the stable and unstable subspaces by the matrix sign function |
//! | [`linear::rank`], [`linear::distance_to_uncontrollability`], [`linear::transfer_function`] | the linear-algebra steps of [`System::linearise`] |
//!
//! ```
//! use lure_system::{EquilibriumOptions, Kind, System, Window};
//! // The Lorenz system (sigma = 10, rho = 28, beta = 8/3): the origin and C+, C-.
//! let lorenz = System::parse(&["10*(x2 - x1)", "x1*(28 - x3) - x2", "x1*x2 - 8/3*x3"])?;
//! let window = Window::new(&[(-20.0, 20.0), (-20.0, 20.0), (-5.0, 40.0)])?;
//! let r = lorenz.equilibria(&window, &EquilibriumOptions::default())?;
//! assert!(r.complete);
//! assert_eq!(r.equilibria.len(), 3);
//! assert_eq!(r.equilibria[1].kind, Kind::Saddle); // the origin: one unstable direction
//! assert_eq!(r.equilibria[1].unstable_dimension, 1);
//! # Ok::<(), lure_system::SystemError>(())
//! ```
//!
//! **Invariant.** Every equilibrium listed was proved to exist and to be the only one in its
//! enclosure (interval arithmetic with outward rounding, see `rigor` below); `complete` is
//! true only when every part of the window was either proved free of equilibria or holds a
//! listed one; every kind other than `non_hyperbolic` was proved for every Jacobian the
//! enclosure allows. What could not be decided is reported as such, never as a point.
//!
//! **Rounding.** The interval type of `lure-expr` widens every operation by one ulp outward,
//! which covers round-to-nearest, except that a bound which overflows stays infinite on the
//! wrong side ($[+\infty, \dots]$ for a finite value beyond `f64::MAX`); this crate's
//! evaluator repairs that at every node (the bound becomes $\pm$`f64::MAX`). Derivative trees
//! fold constants only when the result is exact.

pub mod equilibria;
pub mod error;
pub mod linear;
mod rigor;
pub mod simulate;
pub mod spectrum;
mod svd;
pub mod system;

pub use equilibria::{EquilibriaReport, Equilibrium, EquilibriumOptions, EquilibriumSet, Kind, SetShape, Undecided};
pub use error::SystemError;
pub use linear::{Distance, Linearisation, RankTest};
pub use lure_expr::Interval;
pub use simulate::{SimulationOptions, Trajectory};
pub use system::{Smoothness, System, SystemSpec, Window, MAX_INPUTS, MAX_OUTPUTS, MAX_STATES};
