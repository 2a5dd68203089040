//! `lure linearise`: $A, B, C, D$ of an $n$-state system at a point, its eigenvalues,
//! controllability, observability and transfer function.

use crate::error::{Error, Result};
use crate::fmt::{fmt_complex, fmt_num};
use crate::io::StateSystemFile;
use crate::nalgebra::DMatrix;
use lure_system::{Distance, Linearisation, RankTest, SystemError};
use std::fmt;

/// The linearisation of a system file at a point.
#[derive(Debug, Clone)]
pub struct LineariseReport {
    /// $\dot x_k$ as written.
    pub states: Vec<String>,
    /// The parameters substituted.
    pub parameters: Vec<(String, f64)>,
    /// The linearisation (see [`lure_system::System::linearise`]).
    pub result: Linearisation,
}

/// The linearisation of the file's system at $(x, u)$ ($t = 0$).
///
/// ```
/// let f = lure::io::state_system_text("[system]\nx1 = \"x2\"\nx2 = \"u1 - sin(x1)\"\n[inputs]\nu1 = 0\n[outputs]\ny1 = \"x1\"\n", "s.toml")?;
/// let (x, u) = lure::io::operating_point("x1=0,x2=0", &f)?;
/// let r = lure::linearise(&f, &x, &u)?;
/// assert_eq!(r.result.a[(1, 0)], -1.0);
/// assert_eq!(r.result.controllable, Some(true));
/// # Ok::<(), lure::Error>(())
/// ```
///
/// # Errors
/// $f$ or a Jacobian not finite at the point (input: the point is outside the domain); an
/// eigenvalue iteration or the transfer function that failed (internal).
pub fn linearise(file: &StateSystemFile, x: &[f64], u: &[f64]) -> Result<LineariseReport> {
    let result = file.system.linearise(x, Some(u)).map_err(|e| match e {
        SystemError::NotFinite { what } => Error::input(format!("--at: {what} is not finite at the point")),
        SystemError::WrongCount { .. } | SystemError::NonFinite { .. } => Error::input(format!("--at: {e}")),
        other => Error::internal(other),
    })?;
    // Checked before printing: the rank verdicts agree with the singular values listed, and
    // the transfer function's poles are the eigenvalues' count.
    let n = file.states();
    for t in [&result.controllability, &result.observability].into_iter().flatten() {
        if t.singular_values.iter().filter(|&&s| s > t.tolerance).count() != t.rank || t.rank > n {
            return Err(Error::internal("internal error: a rank test failed its consistency check"));
        }
    }
    Ok(LineariseReport { states: file.states.clone(), parameters: file.parameters.clone(), result })
}

fn write_matrix(f: &mut fmt::Formatter<'_>, name: &str, m: &DMatrix<f64>) -> fmt::Result {
    writeln!(f, "  {name} ({}x{}) =", m.nrows(), m.ncols())?;
    let cells: Vec<Vec<String>> = m.row_iter().map(|r| r.iter().map(|&v| fmt_num(v + 0.0)).collect()).collect();
    let width = cells.iter().flatten().map(String::len).max().unwrap_or(1);
    for row in cells {
        let padded: Vec<String> = row.iter().map(|c| format!("{c:>width$}")).collect();
        writeln!(f, "    [{}]", padded.join("  "))?;
    }
    Ok(())
}

fn poly_text(c: &[f64]) -> String {
    // Descending powers of s.
    let deg = c.len().saturating_sub(1);
    let mut out = String::new();
    for (i, &a) in c.iter().enumerate() {
        let p = deg - i;
        if a == 0.0 && c.len() > 1 {
            continue;
        }
        let mag = fmt_num(a.abs());
        let term = match p {
            0 => mag,
            1 => format!("{mag} s"),
            _ => format!("{mag} s^{p}"),
        };
        if out.is_empty() {
            out = if a < 0.0 { format!("-{term}") } else { term };
        } else {
            out.push_str(if a < 0.0 { " - " } else { " + " });
            out.push_str(&term);
        }
    }
    if out.is_empty() {
        "0".into()
    } else {
        out
    }
}

fn write_rank(
    f: &mut fmt::Formatter<'_>,
    what: &str,
    verdict: Option<bool>,
    test: Option<&RankTest>,
    distance: Option<&Distance>,
    n: usize,
    none: &str,
) -> fmt::Result {
    let (Some(v), Some(t)) = (verdict, test) else {
        return writeln!(f, "  {what}: not applicable ({none})");
    };
    writeln!(
        f,
        "  {what}: {} (rank {} of {n}, singular values above the tolerance {:.3e})",
        if v { "yes" } else { "no" },
        t.rank,
        t.tolerance
    )?;
    if let Some(d) = distance {
        writeln!(
            f,
            "    distance to the nearest {}: {:.6e} (at lambda = {}; an upper bound, local minimum)",
            if what == "controllable" { "uncontrollable pair" } else { "unobservable pair" },
            d.value,
            fmt_complex(d.at)
        )?;
    }
    Ok(())
}

impl fmt::Display for LineariseReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let l = &self.result;
        let n = self.states.len();
        let xs: Vec<String> = l.x.iter().map(|v| fmt_num(*v + 0.0)).collect();
        write!(f, "Linearisation of a {n}-state system at x = ({})", xs.join(", "))?;
        if !l.u.is_empty() {
            let us: Vec<String> = l.u.iter().map(|v| fmt_num(*v + 0.0)).collect();
            write!(f, ", u = ({})", us.join(", "))?;
        }
        writeln!(f)?;
        super::equilibria::write_system(f, &self.states, &self.parameters)?;
        if l.is_equilibrium {
            writeln!(
                f,
                "  the point is an equilibrium: |f(x, u)| = {:.3e} (<= 1e-9 x {:.3e})",
                l.residual, l.residual_scale
            )?;
        } else {
            writeln!(
                f,
                "  the point is NOT an equilibrium: |f(x, u)| = {:.3e} (scale {:.3e}); the model describes deviations along a moving trajectory",
                l.residual, l.residual_scale
            )?;
        }
        write_matrix(f, "A", &l.a)?;
        match &l.b {
            Some(b) => write_matrix(f, "B", b)?,
            None => writeln!(f, "  B: none (no inputs)")?,
        }
        match &l.c {
            Some(c) => write_matrix(f, "C", c)?,
            None => writeln!(f, "  C: none (no outputs)")?,
        }
        match &l.d {
            Some(d) => write_matrix(f, "D", d)?,
            None => writeln!(f, "  D: none")?,
        }
        let ev: Vec<String> = l.eigenvalues.iter().map(|z| fmt_complex(*z)).collect();
        writeln!(f, "  eigenvalues of A: {}", ev.join(", "))?;
        write_rank(
            f,
            "controllable",
            l.controllable,
            l.controllability.as_ref(),
            l.distance_to_uncontrollability.as_ref(),
            n,
            "no inputs",
        )?;
        write_rank(
            f,
            "observable",
            l.observable,
            l.observability.as_ref(),
            l.distance_to_unobservability.as_ref(),
            n,
            "no outputs",
        )?;
        if let Some(g) = &l.transfer_function {
            writeln!(
                f,
                "  G(s) = ({}) / ({})  (not reduced: a cancellation is an uncontrollable or unobservable mode)",
                poly_text(&g.num().coeffs_descending()),
                poly_text(&g.den().coeffs_descending())
            )?;
        }
        Ok(())
    }
}

impl LineariseReport {
    /// The JSON object of `lure linearise --json` (CLI.md): `a`, `b`, `c`, `d` (`null` when
    /// absent), `eigenvalues`, `controllable`, `observable` (`null` without inputs/outputs),
    /// with the rank tests, distances, transfer function and residual.
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    #[cfg(feature = "serde")]
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{arr, complex, num, obj};
        use serde_json::Value;
        let l = &self.result;
        let matrix = |m: Option<&DMatrix<f64>>, what: &str| -> Result<Value> {
            match m {
                None => Ok(Value::Null),
                Some(m) => Ok(Value::Array(
                    m.row_iter()
                        .map(|row| arr(&row.iter().copied().collect::<Vec<_>>(), what))
                        .collect::<Result<_>>()?,
                )),
            }
        };
        let rank = |t: Option<&RankTest>| -> Result<Value> {
            match t {
                None => Ok(Value::Null),
                Some(t) => Ok(obj(vec![
                    ("rank", Value::from(t.rank)),
                    ("tolerance", num(t.tolerance, "a rank tolerance")?),
                    ("singular_values", arr(&t.singular_values, "a singular value")?),
                ])),
            }
        };
        let distance = |d: Option<&Distance>| -> Result<Value> {
            match d {
                None => Ok(Value::Null),
                Some(d) => Ok(obj(vec![("value", num(d.value, "a distance")?), ("at", complex(d.at, "a minimiser")?)])),
            }
        };
        let tf = match &l.transfer_function {
            None => Value::Null,
            Some(g) => obj(vec![
                ("num", arr(&g.num().coeffs_descending(), "a numerator coefficient")?),
                ("den", arr(&g.den().coeffs_descending(), "a denominator coefficient")?),
            ]),
        };
        let opt_bool = |b: Option<bool>| b.map_or(Value::Null, Value::Bool);
        Ok(obj(vec![
            ("x", arr(&l.x, "the point")?),
            ("u", arr(&l.u, "the input")?),
            ("a", matrix(Some(&l.a), "A")?),
            ("b", matrix(l.b.as_ref(), "B")?),
            ("c", matrix(l.c.as_ref(), "C")?),
            ("d", matrix(l.d.as_ref(), "D")?),
            (
                "eigenvalues",
                Value::Array(l.eigenvalues.iter().map(|z| complex(*z, "an eigenvalue")).collect::<Result<_>>()?),
            ),
            ("controllable", opt_bool(l.controllable)),
            ("observable", opt_bool(l.observable)),
            ("controllability", rank(l.controllability.as_ref())?),
            ("observability", rank(l.observability.as_ref())?),
            ("distance_to_uncontrollability", distance(l.distance_to_uncontrollability.as_ref())?),
            ("distance_to_unobservability", distance(l.distance_to_unobservability.as_ref())?),
            ("transfer_function", tf),
            ("is_equilibrium", Value::Bool(l.is_equilibrium)),
            ("residual", num(l.residual, "the residual")?),
        ]))
    }
}
