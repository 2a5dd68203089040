//! `lure df`: the describing function of one element.

use crate::error::{Error, Result};
use crate::fmt::{fmt_complex, fmt_num, write_fixed};
use lure_descfn::{default_method, describing_function, dual_input, DualInput, Method};
use lure_lti::Complex64;
use lure_nonlinearities::Element;
use std::fmt;

/// $N(A)$ at one amplitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DfPoint {
    /// The amplitude $A$.
    pub amplitude: f64,
    /// $N(A)$.
    pub n: Complex64,
    /// The output's mean for the input $A\sin\omega t$ (elements without odd symmetry).
    pub mean: Option<f64>,
}

/// The describing function of an element at a list of amplitudes, or its dual-input form
/// for a biased input.
#[derive(Debug, Clone, PartialEq)]
pub enum DfReport {
    /// $N(A)$ for the input $A\sin\omega t$.
    Sinusoidal {
        /// The element's kind name.
        kind: &'static str,
        /// The method used.
        method: Method,
        /// One point per amplitude.
        points: Vec<DfPoint>,
    },
    /// $F_0(A, B)$ and $N_1(A, B)$ for the input $B + A\sin\omega t$.
    DualInput {
        /// The element's kind name.
        kind: &'static str,
        /// The bias $B$.
        bias: f64,
        /// One point per amplitude.
        points: Vec<(f64, DualInput)>,
    },
}

fn dual(e: &Element, a: f64, b: f64) -> Result<DualInput> {
    dual_input(e, a, b).map_err(|err| match err {
        lure_descfn::DfError::NotConverged { .. } => Error::input(format!("ELEMENT: {err}")),
        other => Error::internal(other),
    })
}

/// The describing function of `element` at `amplitudes` (each finite and > 0): with `bias`,
/// the dual-input describing function (memoryless elements); else by `method` (`analytic` or
/// `numeric`, default the element's own).
///
/// # Errors
/// Refused options (naming `--amplitudes`, `--bias`, `--method`), or a failed computation.
pub fn df(element: &Element, amplitudes: &[f64], method: Option<&str>, bias: Option<f64>) -> Result<DfReport> {
    let e = element;
    for a in amplitudes {
        if !(a.is_finite() && *a > 0.0) {
            return Err(Error::input(format!("--amplitudes: every amplitude must be a finite number > 0 (got {a})")));
        }
    }
    if let Some(b) = bias {
        if !b.is_finite() {
            return Err(Error::input(format!("--bias must be a finite number (got {b})")));
        }
        if e.has_memory() {
            return Err(Error::input(
                "--bias: the dual-input describing function needs a memoryless element (this one has memory)",
            ));
        }
        let points = amplitudes.iter().map(|&a| Ok((a, dual(e, a, b)?))).collect::<Result<Vec<_>>>()?;
        return Ok(DfReport::DualInput { kind: e.kind().name(), bias: b, points });
    }
    let m = match method {
        None => default_method(e),
        Some("analytic") => Method::Analytic,
        Some("numeric") => Method::Numeric,
        Some(other) => return Err(Error::input(format!("--method must be analytic or numeric (got `{other}`)"))),
    };
    let mut points = Vec::new();
    for &a in amplitudes {
        let n = describing_function(e, a, m).map_err(|err| match err {
            lure_descfn::DfError::NoClosedForm(_) | lure_descfn::DfError::InvalidAmplitude(_) => {
                Error::input(format!("--method: {err}"))
            }
            lure_descfn::DfError::NotConverged { .. } => Error::input(format!("ELEMENT: {err}")),
            other => Error::internal(other),
        })?;
        // An element without odd symmetry: the output's mean, which the describing function
        // alone does not show.
        let mean = if !e.is_odd() && !e.has_memory() { Some(dual(e, a, 0.0)?.mean) } else { None };
        points.push(DfPoint { amplitude: a, n, mean });
    }
    Ok(DfReport::Sinusoidal { kind: e.kind().name(), method: m, points })
}

#[cfg(feature = "serde")]
impl DfReport {
    /// The JSON object of `lure df --json`.
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{complex, num, obj};
        use serde_json::Value;
        match self {
            DfReport::Sinusoidal { kind, method, points } => {
                let pts = points
                    .iter()
                    .map(|p| {
                        let mut v =
                            vec![("amplitude", num(p.amplitude, "an amplitude")?), ("n", complex(p.n, "N(A)")?)];
                        if let Some(m) = p.mean {
                            v.push(("mean", num(m, "the mean output")?));
                        }
                        Ok(obj(v))
                    })
                    .collect::<Result<Vec<_>>>()?;
                Ok(obj(vec![
                    ("kind", Value::from(*kind)),
                    ("method", Value::from(method.name())),
                    ("points", Value::Array(pts)),
                ]))
            }
            DfReport::DualInput { kind, bias, points } => {
                let pts = points
                    .iter()
                    .map(|(a, d)| {
                        Ok(obj(vec![
                            ("amplitude", num(*a, "an amplitude")?),
                            ("bias", num(*bias, "the bias")?),
                            ("n", complex(Complex64::new(d.n1, 0.0), "N1(A, B)")?),
                            ("mean", num(d.mean, "the mean output")?),
                        ]))
                    })
                    .collect::<Result<Vec<_>>>()?;
                Ok(obj(vec![
                    ("kind", Value::from(*kind)),
                    ("method", Value::from("dual-input")),
                    ("points", Value::Array(pts)),
                ]))
            }
        }
    }
}

impl fmt::Display for DfReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DfReport::Sinusoidal { kind, method, points } => {
                writeln!(f, "Describing function of {kind} ({} method)", method.name())?;
                let with_mean = points.iter().any(|p| p.mean.is_some());
                writeln!(
                    f,
                    "  {:>14}  {:>22}  {:>14}  {:>12}{}",
                    "A",
                    "N(A)",
                    "|N|",
                    "phase (deg)",
                    if with_mean { format!("  {:>14}", "mean output") } else { String::new() }
                )?;
                // One line per amplitude, written straight into the formatter (the same text
                // as padding `fmt_num`'s and `fmt_complex`'s strings, without allocating them).
                let num14 = |f: &mut fmt::Formatter<'_>, x: f64| {
                    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) {
                        write_fixed(f, x, 9, 14)
                    } else {
                        write!(f, "{x:>14.9e}")
                    }
                };
                for p in points {
                    let n = p.n;
                    // Values of any magnitude keep their significant digits (N of a saturation
                    // at A = 1e155 is 1.27e-155, not 0.000000).
                    let m = n.re.abs().max(n.im.abs());
                    f.write_str("  ")?;
                    num14(f, p.amplitude)?;
                    f.write_str("  ")?;
                    if m == 0.0 || (1e-3..1e6).contains(&m) {
                        if n.im + 0.0 == 0.0 {
                            write_fixed(f, n.re + 0.0, 6, 22)?;
                        } else {
                            write!(f, "{:>22}", fmt_complex(n))?;
                        }
                    } else if n.im == 0.0 {
                        write!(f, "{:>22.6e}", n.re)?;
                    } else {
                        let text = format!("{:.6e} {} {:.6e}j", n.re, if n.im > 0.0 { "+" } else { "-" }, n.im.abs());
                        write!(f, "{text:>22}")?;
                    }
                    f.write_str("  ")?;
                    num14(f, n.norm())?;
                    f.write_str("  ")?;
                    write_fixed(f, n.arg().to_degrees(), 6, 12)?;
                    if let Some(mean) = p.mean {
                        f.write_str("  ")?;
                        num14(f, mean)?;
                    }
                    f.write_str("\n")?;
                }
                if with_mean {
                    writeln!(f, "  the element is not odd: a sinusoid alone gives an output with a mean; in a loop the input has a bias (see --bias)")?;
                }
            }
            DfReport::DualInput { kind, bias, points } => {
                writeln!(
                    f,
                    "Dual-input describing function of {kind} for the input B + A sin(wt), B = {}",
                    fmt_num(*bias)
                )?;
                writeln!(f, "  {:>14}  {:>16}  {:>16}", "A", "N1(A, B)", "mean F0(A, B)")?;
                for (a, d) in points {
                    writeln!(f, "  {:>14.9}  {:>16.9}  {:>16.9}", a, d.n1, d.mean)?;
                }
            }
        }
        Ok(())
    }
}
