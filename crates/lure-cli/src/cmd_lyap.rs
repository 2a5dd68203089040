//! `lure lyap`.

use crate::fail::{Failure, Outcome};
use crate::json::{num, obj, print};
use lure_lyapunov::certify::not_hurwitz_certificate;
use lure_lyapunov::{definiteness, solve_continuous_certified, LyapunovError};
use nalgebra::DMatrix;
use serde_json::Value;

/// Parses `'0,1;-2,-3'` (rows separated by `;`) for option `name`.
pub fn parse_rows(text: &str, name: &str) -> Outcome<DMatrix<f64>> {
    let rows: Vec<Vec<f64>> = text
        .split(';')
        .enumerate()
        .map(|(i, r)| {
            r.split(',')
                .enumerate()
                .map(|(j, s)| {
                    let s = s.trim();
                    match s.parse::<f64>() {
                        Ok(v) if v.is_finite() => Ok(v),
                        Ok(v) => {
                            Err(Failure::input(format!("{name}: entry ({}, {}) is not finite ({v})", i + 1, j + 1)))
                        }
                        Err(_) => {
                            Err(Failure::input(format!("{name}: entry ({}, {}) `{s}` is not a number", i + 1, j + 1)))
                        }
                    }
                })
                .collect::<Outcome<Vec<f64>>>()
        })
        .collect::<Outcome<_>>()?;
    let n = rows.len();
    for (i, r) in rows.iter().enumerate() {
        if r.len() != rows[0].len() {
            return Err(Failure::input(format!(
                "{name}: row {} has {} entries but row 1 has {} (ragged matrix)",
                i + 1,
                r.len(),
                rows[0].len()
            )));
        }
    }
    let m = rows[0].len();
    if n != m {
        return Err(Failure::input(format!("{name}: the matrix must be square (got {n}x{m})")));
    }
    Ok(DMatrix::from_fn(n, n, |i, j| rows[i][j]))
}

fn matrix_json(p: &DMatrix<f64>) -> Outcome<Value> {
    (0..p.nrows())
        .map(|i| (0..p.ncols()).map(|j| num(p[(i, j)], "an entry of P")).collect::<Outcome<Vec<_>>>().map(Value::Array))
        .collect::<Outcome<Vec<_>>>()
        .map(Value::Array)
}

/// A number with 9 decimals, in exponent form outside $[10^{-3}, 10^7)$ so that no scale is
/// printed as 0 or as a run of digits.
pub fn fmt9(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-3..1e7).contains(&a) {
        format!("{x:.9}")
    } else {
        format!("{x:.9e}")
    }
}

/// Largest order of `--a`: the certified solution (refined residual, interval LDLᵀ) is
/// O(n³) and takes about 2 s at this order.
pub const MAX_ORDER: usize = 200;

/// Runs `lure lyap`.
pub fn run(a: &str, q: Option<&str>, as_json: bool) -> Outcome<()> {
    let a = parse_rows(a, "--a")?;
    if a.nrows() > MAX_ORDER {
        return Err(Failure::input(format!(
            "--a: order {}, more than the limit of {MAX_ORDER} (the certified solve costs about 2 s at the limit)",
            a.nrows()
        )));
    }
    let q = match q {
        Some(q) => parse_rows(q, "--q")?,
        None => DMatrix::identity(a.nrows(), a.nrows()),
    };
    if q.nrows() != a.nrows() {
        return Err(Failure::input(format!(
            "--q must be {}x{} like --a (got {}x{})",
            a.nrows(),
            a.nrows(),
            q.nrows(),
            q.ncols()
        )));
    }
    match solve_continuous_certified(&a, &q) {
        Ok(cs) => {
            let s = &cs.solution;
            let c = &cs.certificate;
            let d = definiteness(&s.p).map_err(|e| Failure::internal(e.to_string()))?;
            let stable = c.hurwitz == Some(true);
            let pd = c.positive_definite == Some(true);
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
            if as_json {
                print(&obj(vec![
                    ("p", matrix_json(&s.p)?),
                    ("positive_definite", Value::Bool(pd)),
                    ("definiteness_decided", Value::Bool(c.positive_definite.is_some())),
                    (
                        "leading_minors",
                        Value::Array(
                            d.leading_minors.iter().map(|m| num(*m, "a leading minor")).collect::<Outcome<_>>()?,
                        ),
                    ),
                    ("residual", num(s.residual, "the residual")?),
                    ("sep", num(s.sep, "sep")?),
                    ("error_bound", num(error_bound, "the error bound")?),
                    ("error_bound_certified", Value::Bool(bound_certified)),
                    ("asymptotically_stable", Value::Bool(stable)),
                    ("stability_decided", Value::Bool(c.hurwitz.is_some())),
                    ("min_eigenvalue", num(d.min_eigenvalue, "an eigenvalue of P")?),
                    ("max_eigenvalue", num(d.max_eigenvalue, "an eigenvalue of P")?),
                    ("certificate", Value::from(c.method.as_str())),
                    ("note", Value::from(note)),
                ]));
            } else {
                println!("Lyapunov equation A'P + PA = -Q ({}x{})", a.nrows(), a.nrows());
                println!("  P =");
                for i in 0..s.p.nrows() {
                    println!(
                        "    [{}]",
                        (0..s.p.ncols()).map(|j| format!("{:>14}", fmt9(s.p[(i, j)]))).collect::<Vec<_>>().join(" ")
                    );
                }
                println!(
                    "  leading principal minors: {}",
                    d.leading_minors.iter().map(|m| fmt9(*m)).collect::<Vec<_>>().join(", ")
                );
                println!(
                    "  positive definite: {}",
                    match c.positive_definite {
                        Some(v) => format!("{v} (proved)"),
                        None => "undecided".to_string(),
                    }
                );
                println!("  eigenvalues of P in [{:.6e}, {:.6e}]", d.min_eigenvalue, d.max_eigenvalue);
                println!(
                    "  normalised residual {:.3e}, sep estimate {:.3e}, error bound {:.3e} ({})",
                    s.residual,
                    s.sep,
                    error_bound,
                    if bound_certified { "rigorous" } else { "first-order estimate" }
                );
                println!("  certificate: {}", c.method);
                println!("  {note}");
            }
            Ok(())
        }
        Err(LyapunovError::Singular { lambda_i, lambda_j, relation, distance }) => {
            let proof = not_hurwitz_certificate(&a);
            let note = format!(
                "no unique solution: eigenvalues {lambda_i} and {lambda_j} of A satisfy {relation} to within their accuracy (|distance| = {distance:.3e}); {}",
                match &proof {
                    Some(why) => format!("{why}, so A is not asymptotically stable"),
                    None => "whether A is Hurwitz is not decided".to_string(),
                }
            );
            if as_json {
                print(&obj(vec![
                    ("p", Value::Null),
                    ("positive_definite", Value::Bool(false)),
                    ("definiteness_decided", Value::Bool(false)),
                    ("leading_minors", Value::Array(vec![])),
                    ("residual", Value::Null),
                    ("sep", num(0.0, "sep")?),
                    ("asymptotically_stable", Value::Bool(false)),
                    ("stability_decided", Value::Bool(proof.is_some())),
                    ("note", Value::from(note)),
                ]));
            } else {
                println!("Lyapunov equation A'P + PA = -Q: {note}");
            }
            Ok(())
        }
        Err(
            e @ (LyapunovError::NotSymmetric { .. }
            | LyapunovError::NonFinite { .. }
            | LyapunovError::Shape { .. }
            | LyapunovError::Empty { .. }),
        ) => Err(Failure::input(format!("--{e}"))),
        Err(e) => Err(Failure::internal(e.to_string())),
    }
}
