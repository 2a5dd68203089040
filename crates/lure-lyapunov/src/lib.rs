//! Lyapunov's direct method for lure.
//!
//! | item | defining relation |
//! |---|---|
//! | [`solve_continuous`] | $A^TP + PA = -Q$ (Bartels–Stewart on the real Schur form) |
//! | [`solve_discrete`] | $A^TPA - P = -Q$ |
//! | [`solve_continuous_certified`] | the same, with proved verdicts: $A$ Hurwitz, the exact $P \succ 0$, a rigorous error bound |
//! | [`definiteness`] | interval $LDL^T$ (proved $P \succ 0$ or not, else undecided); Sylvester's minors $\det P_{1:k,1:k}$ |
//! | [`vdot()`] | $\dot V = \nabla V\cdot f$ and its sign on a region: certified counterexamples, interval proofs |
//! | [`krasovskii()`] | $V = f^TPf$: $J^TP + PJ \prec 0$ on a region, proved by interval arithmetic |
//! | [`krasovskii_n()`] | the same in $n$ dimensions: $J^TP + PJ \prec 0$ on a box, or a certified counterexample |
//! | [`roa_n()`] | the region-of-attraction estimate for $n \le 4$ states, by best-first interval branch and bound |
//! | [`roa()`] | the largest $c$ with $\\{V \le c\\} \subset \\{\dot V < 0\\}\cup\\{0\\}$, proved by interval arithmetic |

//!
//! ```
//! use lure_lyapunov::{definiteness, solve_continuous};
//! use nalgebra::DMatrix;
//! // The chapter's Example 6.
//! let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -2.0, -3.0]);
//! let s = solve_continuous(&a, &DMatrix::identity(2, 2))?;
//! assert!((s.p[(0, 0)] - 1.25).abs() < 1e-14 && (s.p[(0, 1)] - 0.25).abs() < 1e-14);
//! let d = definiteness(&s.p)?;
//! assert!(d.positive_definite && (d.leading_minors[1] - 0.25).abs() < 1e-14);
//! # Ok::<(), lure_lyapunov::LyapunovError>(())
//! ```

pub mod certify;
pub mod definite;
pub mod equation;
pub mod error;
pub mod krasovskii;
pub mod prover;
pub mod rigor;
pub mod roa;
pub mod roa_n;
pub mod vdot;
pub mod vdot_n;

pub use certify::{solve_continuous_certified, Certificate, CertifiedSolution};
pub use definite::{certify_pd, definiteness, Definiteness};
pub use equation::{solve, solve_continuous, solve_discrete, Kind, LyapunovSolution};
pub use error::LyapunovError;
pub use krasovskii::{krasovskii, krasovskii_n, KrasovskiiVerdict, KrasovskiiVerdictN};
pub use roa::{roa, LimitedBy, RoaEstimate};
pub use roa_n::{roa_n, QuadraticForm, RoaEstimateN, MAX_ROA_STATES};
pub use vdot::{check_negative, vdot, vdot_exact, SignCheck};
pub use vdot_n::{check_negative_n, vdot_exact_n, vdot_n, SignCheckN};

/// nalgebra, as used by the Lyapunov solvers (matrices in and out).
pub use nalgebra as nalgebra_reexport;
