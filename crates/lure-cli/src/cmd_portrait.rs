//! `lure portrait`, and reading planar-system files.

use crate::fail::{Failure, Outcome};
use crate::input::read_system;
use crate::json::{complex, num, obj, print};
use lure_phaseplane::{portrait, PortraitOptions};
use serde_json::Value;
use std::path::Path;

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
