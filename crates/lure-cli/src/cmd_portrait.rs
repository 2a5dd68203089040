//! `lure portrait`, and reading planar-system files.

use crate::fail::{Failure, Outcome};
use crate::input::read_toml;
use crate::json::{complex, num, obj, print};
use lure_phaseplane::{portrait, ExprSystem, PortraitOptions, Window};
use serde_json::Value;
use std::path::Path;
use toml::Table;

/// A planar system file: the expressions, the window, and the raw document.
pub struct SystemFile {
    /// $\dot x_1$ source.
    pub x1: String,
    /// $\dot x_2$ source.
    pub x2: String,
    /// The parsed system.
    pub system: ExprSystem,
    /// The window (default $[-5, 5]^2$).
    pub window: Window,
    /// The document (for optional tables such as `[lyapunov]`).
    pub doc: Table,
}

fn range(t: &Table, key: &str) -> Outcome<Option<[f64; 2]>> {
    let field = format!("window.{key}");
    match t.get(key) {
        None => Ok(None),
        Some(toml::Value::Array(a)) if a.len() == 2 => {
            let mut r = [0.0; 2];
            for (i, v) in a.iter().enumerate() {
                r[i] = match v {
                    toml::Value::Float(x) => *x,
                    toml::Value::Integer(x) => *x as f64,
                    _ => return Err(Failure::input(format!("{field}[{i}] must be a number"))),
                };
            }
            Ok(Some(r))
        }
        Some(_) => Err(Failure::input(format!("{field} must be [min, max]"))),
    }
}

/// Reads a `[system]` file.
pub fn read_system(path: &Path) -> Outcome<SystemFile> {
    let doc = read_toml(path)?;
    for k in doc.keys() {
        if !["system", "window", "lyapunov"].contains(&k.as_str()) {
            return Err(Failure::input(format!("{k}: unknown table (allowed: system, window, lyapunov)")));
        }
    }
    let Some(toml::Value::Table(sys)) = doc.get("system") else {
        return Err(Failure::input("missing [system] table with x1 = \"...\" and x2 = \"...\""));
    };
    for k in sys.keys() {
        if k != "x1" && k != "x2" {
            return Err(Failure::input(format!("system.{k}: unknown field (allowed: x1, x2)")));
        }
    }
    let get = |k: &str| -> Outcome<String> {
        match sys.get(k) {
            Some(toml::Value::String(s)) => Ok(s.clone()),
            Some(_) => Err(Failure::input(format!("system.{k} must be a string expression"))),
            None => Err(Failure::input(format!("system.{k}: missing"))),
        }
    };
    let (x1, x2) = (get("x1")?, get("x2")?);
    let system = ExprSystem::parse(&x1, &x2).map_err(|e| Failure::input(e.to_string()))?;
    let (r1, r2) = match doc.get("window") {
        None => (None, None),
        Some(toml::Value::Table(w)) => {
            for k in w.keys() {
                if k != "x1" && k != "x2" {
                    return Err(Failure::input(format!("window.{k}: unknown field (allowed: x1, x2)")));
                }
            }
            (range(w, "x1")?, range(w, "x2")?)
        }
        Some(_) => return Err(Failure::input("[window] must be a table")),
    };
    let window =
        Window::new(r1.unwrap_or([-5.0, 5.0]), r2.unwrap_or([-5.0, 5.0])).map_err(|e| Failure::input(e.to_string()))?;
    Ok(SystemFile { x1, x2, system, window, doc })
}

/// Runs `lure portrait`.
pub fn run(file: &Path, as_json: bool, plot: Option<&Path>, trajectories: usize) -> Outcome<()> {
    let sf = read_system(file)?;
    if trajectories > 100_000 {
        return Err(Failure::input(format!("--trajectories must be at most 100000 (got {trajectories})")));
    }
    let opts = PortraitOptions { trajectories, ..Default::default() };
    let p = portrait(&sf.system, &sf.window, &opts).map_err(|e| match e {
        lure_phaseplane::PhaseError::NotFinite { .. } => Failure::input(e.to_string()),
        other => Failure::internal(other.to_string()),
    })?;
    if let Some(path) = plot {
        crate::plot::write(path, &lure_plot::phase_portrait(&p).to_svg())?;
    }
    if as_json {
        let eq = p
            .equilibria
            .points
            .iter()
            .map(|e| {
                Ok(obj(vec![
                    ("x", Value::Array(vec![num(e.x[0], "an equilibrium")?, num(e.x[1], "an equilibrium")?])),
                    (
                        "eigenvalues",
                        Value::Array(vec![
                            complex(e.eigenvalues[0], "an eigenvalue")?,
                            complex(e.eigenvalues[1], "an eigenvalue")?,
                        ]),
                    ),
                    ("kind", Value::from(e.kind.name())),
                    ("residual", num(e.residual, "a residual")?),
                ]))
            })
            .collect::<Outcome<Vec<_>>>()?;
        let curves = p
            .equilibria
            .curves
            .iter()
            .map(|c| {
                c.iter()
                    .map(|q| Ok(Value::Array(vec![num(q[0], "a curve point")?, num(q[1], "a curve point")?])))
                    .collect::<Outcome<Vec<_>>>()
                    .map(Value::Array)
            })
            .collect::<Outcome<Vec<_>>>()?;
        let cycles = p
            .limit_cycles
            .iter()
            .map(|c| {
                Ok(obj(vec![
                    ("period", num(c.period, "a period")?),
                    ("stable", Value::Bool(c.stable)),
                    (
                        "amplitude",
                        Value::Array(vec![num(c.amplitude[0], "an amplitude")?, num(c.amplitude[1], "an amplitude")?]),
                    ),
                    ("multiplier", num(c.multiplier, "a multiplier")?),
                ]))
            })
            .collect::<Outcome<Vec<_>>>()?;
        print(&obj(vec![
            ("equilibria", Value::Array(eq)),
            ("equilibrium_curves", Value::Array(curves)),
            ("limit_cycles", Value::Array(cycles)),
        ]));
        return Ok(());
    }
    let w = sf.window;
    println!(
        "Phase portrait of x1' = {}, x2' = {} on [{}, {}] x [{}, {}]",
        sf.x1, sf.x2, w.x1[0], w.x1[1], w.x2[0], w.x2[1]
    );
    if p.equilibria.points.is_empty() && p.equilibria.curves.is_empty() {
        println!("  no equilibrium in the window");
    }
    for e in &p.equilibria.points {
        let note = match e.kind {
            lure_phaseplane::Kind::Centre => " (linearisation inconclusive)",
            lure_phaseplane::Kind::Degenerate => " (zero eigenvalue: linearisation inconclusive)",
            _ => "",
        };
        println!(
            "  equilibrium ({:.9}, {:.9}): {}{note}, eigenvalues {}, {}",
            e.x[0],
            e.x[1],
            e.kind.name().replace('_', " "),
            crate::cmd_plant::fmt_complex(e.eigenvalues[0]),
            crate::cmd_plant::fmt_complex(e.eigenvalues[1])
        );
    }
    for c in &p.equilibria.curves {
        println!(
            "  a curve of equilibria through {} points from ({:.4}, {:.4}) to ({:.4}, {:.4})",
            c.len(),
            c[0][0],
            c[0][1],
            c[c.len() - 1][0],
            c[c.len() - 1][1]
        );
    }
    for c in &p.limit_cycles {
        println!(
            "  limit cycle: period {:.9} s, {} (Floquet multiplier {:.6}), half-ranges x1 {:.6}, x2 {:.6}",
            c.period,
            if c.stable { "stable" } else { "unstable" },
            c.multiplier,
            c.amplitude[0],
            c.amplitude[1]
        );
    }
    println!("  {} trajectories, {} separatrix branches", p.trajectories.len(), p.separatrices.len());
    Ok(())
}
