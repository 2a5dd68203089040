//! Linear time-invariant plants for lure.
//!
//! | item | defining relation |
//! |---|---|
//! | [`Poly`] | $p(s) = \sum_k c_k s^k$; roots by companion-matrix eigenvalues ([`roots`]) |
//! | [`Tf`] | $G(s) = \dfrac{N(s)}{D(s)}\,e^{-sT}$, $\deg N \le \deg D$, $T \ge 0$ |
//! | [`StateSpace`] | $\dot x = Ax + Bu,\ y = Cx + Du$ (controllable canonical form) |
//! | [`Crossings`] | $\{\omega > 0 : \operatorname{Im} G(j\omega) = c\}$, exact for rational $G$ |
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

pub mod crossings;
pub mod error;
pub mod nyquist;
pub mod poly;
pub mod roots;
pub mod schur;
pub mod ss;
pub mod tf;

pub use crossings::{Crossing, Crossings};
pub use error::LtiError;
pub use num_complex::Complex64;
pub use nyquist::{NyquistOptions, NyquistPoint};
pub use poly::Poly;
pub use ss::StateSpace;
pub use tf::Tf;
