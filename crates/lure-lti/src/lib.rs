//! Linear time-invariant plants for lure.
//!
//! | item | defining relation |
//! |---|---|
//! | [`Poly`] | $p(s) = \sum_k c_k s^k$; roots by companion-matrix eigenvalues ([`roots`]) |
//! | [`Tf`] | $G(s) = \dfrac{N(s)}{D(s)}\\,e^{-sT}$, $\deg N \le \deg D$, $T \ge 0$ |
//! | [`Factors`] | $k\prod(s - z_i)/\prod(s - p_i)$, kept by a plant given in that form |
//! | [`roots::RootDisc`] | a disc holding a known number of roots of every nearby polynomial (Pellet) |
//! | [`StateSpace`] | $\dot x = Ax + Bu,\ y = Cx + Du$ (controllable canonical form) |
//! | [`Crossings`] | $\\{\omega > 0 : \operatorname{Im} G(j\omega) = c\\}$, exact for rational $G$ |
//! | [`NyquistPoint`] | samples of $G(j\omega)$ refined where the plot bends |
//! | [`schur::RealSchur`] | $A = UTU^T$, $U$ orthogonal, $T$ quasi-triangular (multishift QR) |
//!
//! ```
//! use lure_lti::Tf;
//! // The chapter's Example 3: G(s) = 12 / (s (s+1) (s+2)).
//! let g = Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0])?;
//! let pc = g.phase_crossovers(100.0)?;
//! assert!((pc[0].frequency - 2f64.sqrt()).abs() < 1e-12);
//! assert!((pc[0].g.re + 2.0).abs() < 1e-12);
//! # Ok::<(), lure_lti::LtiError>(())
//! ```
//!
//! Every computation works on the non-dimensional problem $s = \omega_0\sigma$ with $\omega_0$
//! the plant's [characteristic frequency](Tf::characteristic_frequency), tolerances relative to
//! the scaled data, answers mapped back; a plant keeps the form it was given in (see [`tf`]).
//!
//! ```
//! use lure_lti::{Complex64, Tf};
//! // The same plant with time scaled by 1e7, and 110 poles at -1 kept as given.
//! let g = Tf::new(&[1.2e22], &[1.0, 3e7, 2e14, 0.0])?;
//! let pc = g.phase_crossovers(g.default_max_frequency()?)?;
//! assert!((pc[0].frequency / (2f64.sqrt() * 1e7) - 1.0).abs() < 1e-12);
//! let h = Tf::from_zpk(&[], &vec![Complex64::new(-1.0, 0.0); 110], 1.0)?;
//! assert!(h.is_hurwitz()?);
//! # Ok::<(), lure_lti::LtiError>(())
//! ```

pub mod crossings;
pub mod error;
pub mod nyquist;
mod phase;
pub mod poly;
pub mod roots;
pub mod ss;
pub mod tf;

pub use crossings::{Crossing, Crossings};
pub use error::LtiError;
/// The real Schur form, from lure-numerics (kept here so that `lure_lti::schur` paths stay valid).
pub use lure_numerics::schur;
pub use num_complex::Complex64;
pub use nyquist::{NyquistOptions, NyquistPoint};
pub use poly::Poly;
pub use ss::StateSpace;
pub use tf::{Factors, Tf};
