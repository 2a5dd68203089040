//! `lure lyap`: the Lyapunov equation $A^TP + PA = -Q$ with a certificate.

use crate::error::{Error, Result};
use crate::fmt::fmt9;
use crate::nalgebra::DMatrix;
use lure_lyapunov::certify::not_hurwitz_certificate;
use lure_lyapunov::{definiteness, solve_continuous_certified, CertifiedSolution, Definiteness, LyapunovError};
use std::fmt;

/// Largest order of $A$: the certified solution (refined residual, interval LDLᵀ) is O(n³)
/// and takes about 2 s at this order.
pub const MAX_ORDER: usize = 200;

/// Refuses $A$ of order above [`MAX_ORDER`] (naming `--a`).
///
/// # Errors
/// The order is above the limit.
pub fn check_order(a: &DMatrix<f64>) -> Result<()> {
    if a.nrows() > MAX_ORDER {
        return Err(Error::input(format!(
            "--a: order {}, more than the limit of {MAX_ORDER} (the certified solve costs about 2 s at the limit)",
            a.nrows()
        )));
    }
    Ok(())
}

/// The solution of the Lyapunov equation and what it proves, or why there is none.
#[derive(Debug, Clone, PartialEq)]
pub enum LyapReport {
    /// The equation has a unique solution.
    Solved {
        /// The order of $A$.
        order: usize,
        /// The solution and its certificate.
        solved: Box<CertifiedSolution>,
        /// Sylvester's test of $P$.
        definiteness: Definiteness,
        /// The conclusion in one sentence.
        note: String,
        /// The error bound of $P$ (rigorous when `bound_certified`).
        error_bound: f64,
        /// Whether `error_bound` is rigorous (else a first-order estimate).
        bound_certified: bool,
    },
    /// No unique solution: two eigenvalues of $A$ satisfy $\lambda_i + \lambda_j = 0$.
    Singular {
        /// Whether $A$ is proved not Hurwitz.
        decided: bool,
        /// The explanation.
        note: String,
    },
}

/// Solves $A^TP + PA = -Q$ (`q` default the identity) and tests $P$.
///
/// # Errors
/// $A$ of order above [`MAX_ORDER`], $Q$ of another size, not symmetric or not finite, or a
/// failed computation.
pub fn lyap(a: &DMatrix<f64>, q: Option<&DMatrix<f64>>) -> Result<LyapReport> {
    check_order(a)?;
    let identity;
    let q = match q {
        Some(q) => q,
        None => {
            identity = DMatrix::identity(a.nrows(), a.nrows());
            &identity
        }
    };
    if q.nrows() != a.nrows() {
        return Err(Error::input(format!(
            "--q must be {}x{} like --a (got {}x{})",
            a.nrows(),
            a.nrows(),
            q.nrows(),
            q.ncols()
        )));
    }
    match solve_continuous_certified(a, q) {
        Ok(cs) => {
            let s = &cs.solution;
            let c = &cs.certificate;
            let d = definiteness(&s.p).map_err(Error::internal)?;
            let note = match (c.hurwitz, c.positive_definite) {
                (Some(true), Some(true)) => {
                    "P is positive definite: A is Hurwitz and V = x'Px is a Lyapunov function".to_string()
                }
                (Some(true), Some(false)) => {
                    "A is Hurwitz, but P is not positive definite (Q is not): V = x'Px is not a strict Lyapunov function"
                        .to_string()
                }
                (Some(true), None) => {
                    "A is Hurwitz; whether P is positive definite is undecided within its error bound".to_string()
                }
                (Some(false), _) => {
                    "A is not Hurwitz (an eigenvalue has real part >= 0): P is not a Lyapunov function".to_string()
                }
                (None, _) => "undecided: the computed P could not be certified, so neither its definiteness nor whether A is Hurwitz is decided".to_string(),
            };
            let (error_bound, bound_certified) = match c.error_bound {
                Some(e) => (e, true),
                None => (s.error_bound, false),
            };
            Ok(LyapReport::Solved {
                order: a.nrows(),
                solved: Box::new(cs),
                definiteness: d,
                note,
                error_bound,
                bound_certified,
            })
        }
        Err(LyapunovError::Singular { lambda_i, lambda_j, relation, distance }) => {
            let proof = not_hurwitz_certificate(a);
            let note = format!(
                "no unique solution: eigenvalues {lambda_i} and {lambda_j} of A satisfy {relation} to within their accuracy (|distance| = {distance:.3e}); {}",
                match &proof {
                    Some(why) => format!("{why}, so A is not asymptotically stable"),
                    None => "whether A is Hurwitz is not decided".to_string(),
                }
            );
            Ok(LyapReport::Singular { decided: proof.is_some(), note })
        }
        Err(
            e @ (LyapunovError::NotSymmetric { .. }
            | LyapunovError::NonFinite { .. }
            | LyapunovError::Shape { .. }
            | LyapunovError::Empty { .. }),
        ) => Err(Error::input(format!("--{e}"))),
        Err(e) => Err(Error::internal(e)),
    }
}

impl LyapReport {
    /// The JSON object of `lure lyap --json`.
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    #[cfg(feature = "serde")]
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{num, obj};
        use serde_json::Value;
        match self {
            LyapReport::Solved { solved, definiteness: d, note, error_bound, bound_certified, .. } => {
                let (s, c) = (&solved.solution, &solved.certificate);
                let p = &s.p;
                let matrix = (0..p.nrows())
                    .map(|i| {
                        (0..p.ncols())
                            .map(|j| num(p[(i, j)], "an entry of P"))
                            .collect::<Result<Vec<_>>>()
                            .map(Value::Array)
                    })
                    .collect::<Result<Vec<_>>>()
                    .map(Value::Array)?;
                Ok(obj(vec![
                    ("p", matrix),
                    ("positive_definite", Value::Bool(c.positive_definite == Some(true))),
                    ("definiteness_decided", Value::Bool(c.positive_definite.is_some())),
                    (
                        "leading_minors",
                        Value::Array(
                            d.leading_minors.iter().map(|m| num(*m, "a leading minor")).collect::<Result<_>>()?,
                        ),
                    ),
                    ("residual", num(s.residual, "the residual")?),
                    ("sep", num(s.sep, "sep")?),
                    ("error_bound", num(*error_bound, "the error bound")?),
                    ("error_bound_certified", Value::Bool(*bound_certified)),
                    ("asymptotically_stable", Value::Bool(c.hurwitz == Some(true))),
                    ("stability_decided", Value::Bool(c.hurwitz.is_some())),
                    ("min_eigenvalue", num(d.min_eigenvalue, "an eigenvalue of P")?),
                    ("max_eigenvalue", num(d.max_eigenvalue, "an eigenvalue of P")?),
                    ("certificate", Value::from(c.method.as_str())),
                    ("note", Value::from(note.as_str())),
                ]))
            }
            LyapReport::Singular { decided, note } => Ok(obj(vec![
                ("p", Value::Null),
                ("positive_definite", Value::Bool(false)),
                ("definiteness_decided", Value::Bool(false)),
                ("leading_minors", Value::Array(vec![])),
                ("residual", Value::Null),
                ("sep", num(0.0, "sep")?),
                ("asymptotically_stable", Value::Bool(false)),
                ("stability_decided", Value::Bool(*decided)),
                ("note", Value::from(note.as_str())),
            ])),
        }
    }
}

impl fmt::Display for LyapReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LyapReport::Solved { order, solved, definiteness: d, note, error_bound, bound_certified } => {
                let (s, c) = (&solved.solution, &solved.certificate);
                writeln!(f, "Lyapunov equation A'P + PA = -Q ({order}x{order})")?;
                writeln!(f, "  P =")?;
                for i in 0..s.p.nrows() {
                    writeln!(
                        f,
                        "    [{}]",
                        (0..s.p.ncols()).map(|j| format!("{:>14}", fmt9(s.p[(i, j)]))).collect::<Vec<_>>().join(" ")
                    )?;
                }
                writeln!(
                    f,
                    "  leading principal minors: {}",
                    d.leading_minors.iter().map(|m| fmt9(*m)).collect::<Vec<_>>().join(", ")
                )?;
                writeln!(
                    f,
                    "  positive definite: {}",
                    match c.positive_definite {
                        Some(v) => format!("{v} (proved)"),
                        None => "undecided".to_string(),
                    }
                )?;
                writeln!(f, "  eigenvalues of P in [{:.6e}, {:.6e}]", d.min_eigenvalue, d.max_eigenvalue)?;
                writeln!(
                    f,
                    "  normalised residual {:.3e}, sep estimate {:.3e}, error bound {:.3e} ({})",
                    s.residual,
                    s.sep,
                    error_bound,
                    if *bound_certified { "rigorous" } else { "first-order estimate" }
                )?;
                writeln!(f, "  certificate: {}", c.method)?;
                writeln!(f, "  {note}")
            }
            LyapReport::Singular { note, .. } => writeln!(f, "Lyapunov equation A'P + PA = -Q: {note}"),
        }
    }
}
