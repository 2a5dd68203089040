//! Numerical kernels for lure with no control-theory meaning: dense eigenvalue problems,
//! scalar root finding and quadrature, shared by the analysis crates.
//!
//! | item | defining relation |
//! |---|---|
//! | [`schur::RealSchur`] | $A = UTU^T$, $U$ orthogonal, $T$ quasi-triangular (Francis multishift QR with aggressive early deflation) |
//! | [`schur::eigenvalues_of`], [`schur::eigenvalues`] | the spectrum of $A$ from the diagonal blocks of $T$ |
//! | [`schur::iteration_bound`] | the QR iteration's bound, $30\max(10, n)$ sweeps |
//! | [`roots::brent`], [`roots::brent_bracket`] | $x \in [a, b]$ with $f(x) = 0$ to a [`roots::Tolerance`] on the bracket width, $f(a)f(b) \le 0$ (Brent 1973) |
//! | [`quadrature::GL8`], [`quadrature::GaussLegendre`] | $\int_{-1}^1 f \approx \sum_i w_i f(x_i)$, exact for degree $2n - 1$ |
//! | [`quadrature::adaptive`] | $\int_a^b f$ by bisection until the 12- and 24-point rules agree |
//! | [`harmonic::FirstHarmonic`], [`harmonic::gauss_legendre`] | $a_1 = \frac2T\int_0^T v\cos\omega t$, $b_1 = \frac2T\int_0^T v\sin\omega t$: the first harmonic of a periodic signal from any quadrature's nodes |
//! | [`quadrature::GK15_NODES`] | the 15-point Gauss–Kronrod rule with its embedded 7-point Gauss rule (QUADPACK) |
//!
//! Invariant: every iteration has an explicit bound, and reaching it is reported (an error, or
//! a flag on the result), never a hang; invalid input is a typed error ([`schur::SchurError`],
//! [`roots::RootError`]), never a panic. The crate does no I/O.
//!
//! The Schur form is behind the default feature `schur` (nalgebra); without it the crate has
//! no dependency but thiserror.
//!
//! ```
//! use lure_numerics::{quadrature::GL8, roots, schur};
//! use nalgebra::DMatrix;
//! // The rotation generator [[0, 2], [-2, 0]] has the eigenvalues +-2j.
//! let ev = schur::eigenvalues_of(&DMatrix::from_row_slice(2, 2, &[0.0, 2.0, -2.0, 0.0]))?;
//! assert!(ev.iter().all(|z| z.re.abs() < 1e-15 && (z.im.abs() - 2.0).abs() < 1e-15));
//! // cos x = x at 0.739085133215160641655312 (the Dottie number).
//! let r = roots::brent_bracket(&mut |x| x.cos() - x, 0.0, 1.0, roots::Tolerance::LAST_PLACE)?;
//! assert!((r.x - 0.739_085_133_215_160_6).abs() < 1e-15);
//! // The integral of e^x over [-1, 1] is e - 1/e.
//! let q: f64 = GL8.iter().map(|&(x, w)| w * x.exp()).sum();
//! assert!((q - (1f64.exp() - (-1f64).exp())).abs() < 1e-14);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod harmonic;
pub mod quadrature;
pub mod roots;
#[cfg(feature = "schur")]
pub mod schur;
