//! `lure equilibria`: every equilibrium of an $n$-state system in its window, certified, with
//! its eigenvalues and kind.

use crate::error::{Error, Result};
use crate::fmt::{fmt_complex, fmt_num};
use crate::io::StateSystemFile;
use lure_system::{EquilibriumOptions, Kind, SetShape, SystemError};
use std::fmt;

/// The default work budget of `lure equilibria` (boxes examined).
pub const DEFAULT_EQUILIBRIUM_BOXES: usize = 50_000;

/// The equilibria of a system file in its window.
#[derive(Debug, Clone)]
pub struct EquilibriaReport {
    /// $\dot x_k$ as written.
    pub states: Vec<String>,
    /// The parameters substituted.
    pub parameters: Vec<(String, f64)>,
    /// The nominal inputs the equilibria are computed at.
    pub inputs: Vec<f64>,
    /// The window searched.
    pub window: Vec<(f64, f64)>,
    /// The search's answer (every equilibrium certified by the Krawczyk operator).
    pub result: lure_system::EquilibriaReport,
}

/// Every equilibrium of the file's system (at its nominal inputs) in its window, within
/// `max_boxes` boxes (default: the file's `[equilibria] max_boxes`, else
/// [`DEFAULT_EQUILIBRIUM_BOXES`]); see [`lure_system::System::equilibria`].
///
/// ```
/// let f = lure::io::state_system_text("[system]\nx1 = \"x1 - x1^3\"\n[window]\nx1 = [-2, 3]\n", "s.toml")?;
/// let r = lure::equilibria(&f, None)?;
/// assert!(r.result.complete);
/// assert_eq!(r.result.equilibria.len(), 3);
/// # Ok::<(), lure::Error>(())
/// ```
///
/// # Errors
/// A right-hand side that uses `t` (input); an eigenvalue iteration that did not converge
/// (internal).
pub fn equilibria(file: &StateSystemFile, max_boxes: Option<usize>) -> Result<EquilibriaReport> {
    let options = EquilibriumOptions {
        max_boxes: max_boxes.or(file.max_boxes).unwrap_or(DEFAULT_EQUILIBRIUM_BOXES),
        ..EquilibriumOptions::default()
    };
    let result = file.system.equilibria(&file.window, &options).map_err(|e| match e {
        SystemError::TimeDependent { ref field } => {
            Error::input(format!("system.{field}: depends on the time t; equilibria need an autonomous system"))
        }
        SystemError::ZeroBudget | SystemError::WrongCount { .. } => Error::input(e),
        other => Error::internal(other),
    })?;
    // What is printed is checked: every point lies in its certified enclosure, its
    // eigenvalues are finite and the unstable dimension is their count in Re > 0.
    for (i, e) in result.equilibria.iter().enumerate() {
        let inside = e.x.iter().zip(&e.enclosure).all(|(v, b)| b.lo <= *v && *v <= b.hi);
        let finite = e.eigenvalues.iter().all(|z| z.re.is_finite() && z.im.is_finite());
        let count = e.eigenvalues.iter().filter(|z| z.re > 0.0).count();
        if !inside || !finite || (e.kind != Kind::NonHyperbolic && count != e.unstable_dimension) {
            return Err(Error::internal(format!("internal error: equilibrium {} failed its consistency check", i + 1)));
        }
    }
    Ok(EquilibriaReport {
        states: file.states.clone(),
        parameters: file.parameters.clone(),
        inputs: file.inputs.clone(),
        window: file.window_sides.clone(),
        result,
    })
}

fn plural(boxes: usize) -> String {
    if boxes == 1 {
        "1 box".into()
    } else {
        format!("{boxes} boxes")
    }
}

fn point(x: &[f64]) -> String {
    let v: Vec<String> = x.iter().map(|&v| fmt_num(v + 0.0)).collect();
    format!("({})", v.join(", "))
}

fn hull(h: &[lure_system::Interval]) -> String {
    let v: Vec<String> = h.iter().map(|s| format!("[{}, {}]", fmt_num(s.lo + 0.0), fmt_num(s.hi + 0.0))).collect();
    v.join(" x ")
}

/// The header lines shared by `lure equilibria` and `lure linearise`: the equations, the
/// parameters and the inputs.
pub(crate) fn write_system(f: &mut fmt::Formatter<'_>, states: &[String], parameters: &[(String, f64)]) -> fmt::Result {
    for (i, s) in states.iter().enumerate() {
        writeln!(f, "  x{}' = {s}", i + 1)?;
    }
    if !parameters.is_empty() {
        let p: Vec<String> = parameters.iter().map(|(k, v)| format!("{k} = {v}")).collect();
        writeln!(f, "  parameters: {}", p.join(", "))?;
    }
    Ok(())
}

impl fmt::Display for EquilibriaReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let r = &self.result;
        let n = self.states.len();
        let sides: Vec<String> =
            self.window.iter().enumerate().map(|(i, (lo, hi))| format!("x{} in [{lo}, {hi}]", i + 1)).collect();
        writeln!(f, "Equilibria of a {n}-state system in the window {}", sides.join(", "))?;
        write_system(f, &self.states, &self.parameters)?;
        if !self.inputs.is_empty() {
            let u: Vec<String> = self.inputs.iter().enumerate().map(|(k, v)| format!("u{} = {v}", k + 1)).collect();
            writeln!(f, "  inputs at their nominal values: {}", u.join(", "))?;
        }
        match r.equilibria.len() {
            0 => writeln!(f, "no isolated equilibrium certified")?,
            1 => writeln!(
                f,
                "1 equilibrium, proved to exist and to be unique in its enclosure (Krawczyk operator, interval arithmetic)"
            )?,
            k => writeln!(
                f,
                "{k} equilibria, each proved to exist and to be unique in its enclosure (Krawczyk operator, interval arithmetic)"
            )?,
        }
        for (i, e) in r.equilibria.iter().enumerate() {
            writeln!(
                f,
                "  {}. x = {}{}",
                i + 1,
                point(&e.x),
                if e.on_boundary { " (on the window's boundary)" } else { "" }
            )?;
            let ev: Vec<String> = e.eigenvalues.iter().map(|z| fmt_complex(*z)).collect();
            writeln!(f, "     eigenvalues: {}", ev.join(", "))?;
            match e.kind {
                Kind::NonHyperbolic => {
                    writeln!(f, "     non_hyperbolic: {}", e.reason.as_deref().unwrap_or("linearisation inconclusive"))?
                }
                k => {
                    write!(f, "     {}, unstable dimension {}", k.as_str(), e.unstable_dimension)?;
                    match e.hyperbolicity_margin {
                        Some(m) => writeln!(f, " (no eigenvalue within {m:.3e} of the imaginary axis, proved)")?,
                        None => writeln!(f, " (hyperbolicity proved)")?,
                    }
                }
            }
        }
        if r.complete {
            writeln!(
                f,
                "complete: every part of the window was excluded or holds a listed equilibrium ({} boxes of a budget of {})",
                r.boxes, r.max_boxes
            )?;
        } else {
            writeln!(
                f,
                "incomplete: {} undecided after {} of a budget of {} boxes; equilibria may be missing there",
                plural(r.undecided.count),
                r.boxes,
                r.max_boxes
            )?;
            if let Some(h) = &r.undecided.hull {
                writeln!(f, "  undecided region: {}", hull(h))?;
            }
            for (i, s) in r.undecided.sets.iter().enumerate().take(8) {
                let shape = match (s.shape, s.dimension_estimate) {
                    (SetShape::Manifold, Some(d)) => {
                        format!("a set of non-isolated equilibria (dimension about {d}), not points")
                    }
                    (SetShape::Manifold, None) => "a set of non-isolated equilibria, not points".to_string(),
                    (SetShape::Cluster, _) => {
                        "a compact cluster (a degenerate equilibrium, a tight group, or a kink of f)".to_string()
                    }
                };
                writeln!(f, "  set {}: {}, {shape}; max |f| there {:.3e}", i + 1, plural(s.boxes), s.max_residual)?;
                writeln!(f, "    hull {}", hull(&s.hull))?;
            }
            if r.undecided.sets.len() > 8 {
                writeln!(f, "  ... and {} more sets", r.undecided.sets.len() - 8)?;
            }
        }
        for note in &r.notes {
            writeln!(f, "note: {note}")?;
        }
        Ok(())
    }
}

impl EquilibriaReport {
    /// The JSON object of `lure equilibria --json` (CLI.md), with the enclosures, the
    /// undecided sets and the search's counts.
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    #[cfg(feature = "serde")]
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{arr, complex, num, obj, opt_num};
        use serde_json::Value;
        let r = &self.result;
        let boxes = |h: &[lure_system::Interval], what: &str| -> Result<Value> {
            Ok(Value::Array(
                h.iter().map(|s| Ok(Value::Array(vec![num(s.lo, what)?, num(s.hi, what)?]))).collect::<Result<_>>()?,
            ))
        };
        let matrix = |m: &Option<crate::nalgebra::DMatrix<f64>>, what: &str| -> Result<Value> {
            match m {
                None => Ok(Value::Null),
                Some(m) => Ok(Value::Array(
                    m.row_iter()
                        .map(|row| arr(&row.iter().copied().collect::<Vec<_>>(), what))
                        .collect::<Result<_>>()?,
                )),
            }
        };
        let eqs = r
            .equilibria
            .iter()
            .map(|e| {
                Ok(obj(vec![
                    ("x", arr(&e.x, "an equilibrium")?),
                    (
                        "eigenvalues",
                        Value::Array(
                            e.eigenvalues.iter().map(|z| complex(*z, "an eigenvalue")).collect::<Result<_>>()?,
                        ),
                    ),
                    ("kind", Value::from(e.kind.as_str())),
                    ("unstable_dimension", Value::from(e.unstable_dimension)),
                    ("enclosure", boxes(&e.enclosure, "an enclosure")?),
                    ("on_boundary", Value::Bool(e.on_boundary)),
                    ("hyperbolicity_margin", opt_num(e.hyperbolicity_margin, "a hyperbolicity margin")?),
                    ("reason", e.reason.clone().map_or(Value::Null, Value::from)),
                    ("stable_basis", matrix(&e.stable_basis, "a stable basis")?),
                    ("unstable_basis", matrix(&e.unstable_basis, "an unstable basis")?),
                ]))
            })
            .collect::<Result<Vec<_>>>()?;
        let sets = r
            .undecided
            .sets
            .iter()
            .map(|s| {
                Ok(obj(vec![
                    ("shape", Value::from(if s.shape == SetShape::Manifold { "manifold" } else { "cluster" })),
                    ("boxes", Value::from(s.boxes)),
                    ("hull", boxes(&s.hull, "a hull")?),
                    ("dimension_estimate", s.dimension_estimate.map_or(Value::Null, Value::from)),
                    ("points", Value::Array(s.points.iter().map(|p| arr(p, "a point")).collect::<Result<_>>()?)),
                    ("max_residual", num(s.max_residual, "a residual")?),
                ]))
            })
            .collect::<Result<Vec<_>>>()?;
        let undecided = obj(vec![
            ("count", Value::from(r.undecided.count)),
            ("hull", r.undecided.hull.as_ref().map(|h| boxes(h, "a hull")).transpose()?.unwrap_or(Value::Null)),
            ("sets", Value::Array(sets)),
        ]);
        let window: Vec<lure_system::Interval> =
            self.window.iter().map(|&(lo, hi)| lure_system::Interval { lo, hi }).collect();
        Ok(obj(vec![
            ("equilibria", Value::Array(eqs)),
            ("complete", Value::Bool(r.complete)),
            ("undecided", undecided),
            ("boxes", Value::from(r.boxes)),
            ("max_boxes", Value::from(r.max_boxes)),
            ("window", boxes(&window, "the window")?),
            ("notes", Value::Array(r.notes.iter().map(|s| Value::from(s.as_str())).collect())),
        ]))
    }
}
