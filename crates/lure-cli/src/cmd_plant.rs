//! `lure plant`.

use crate::fail::{Failure, Outcome};
use crate::input;
use crate::json::{complex, num, obj, print};
use lure_lti::{Complex64, Crossing, Tf};
use serde_json::Value;
use std::path::Path;

/// The frequency bound: `--max-frequency` or the plant's default.
pub fn max_frequency(g: &Tf, given: Option<f64>) -> Outcome<f64> {
    match given {
        Some(w) if w.is_finite() && w > 0.0 => Ok(w),
        Some(w) => Err(Failure::input(format!("--max-frequency must be a finite number > 0 (got {w})"))),
        None => g.default_max_frequency().map_err(|e| Failure::internal(e.to_string())),
    }
}

fn crossings_json(list: &[Crossing]) -> Outcome<Value> {
    Ok(Value::Array(
        list.iter()
            .map(|c| {
                Ok(obj(vec![
                    ("frequency", num(c.frequency, "a crossing frequency")?),
                    ("g", complex(c.g, "G at a crossing")?),
                ]))
            })
            .collect::<Outcome<Vec<_>>>()?,
    ))
}

fn roots_json(list: &[Complex64], what: &str) -> Outcome<Value> {
    Ok(Value::Array(list.iter().map(|z| complex(*z, what)).collect::<Outcome<Vec<_>>>()?))
}

/// Formats a complex number for text reports.
pub fn fmt_complex(z: Complex64) -> String {
    // Normalise negative zeros so that they print as 0.
    let z = Complex64::new(z.re + 0.0, z.im + 0.0);
    if z.im == 0.0 {
        format!("{:.6}", z.re)
    } else if z.im > 0.0 {
        format!("{:.6} + {:.6}j", z.re, z.im)
    } else {
        format!("{:.6} - {:.6}j", z.re, -z.im)
    }
}

/// Runs `lure plant`.
pub fn run(file: &Path, wmax: Option<f64>, as_json: bool) -> Outcome<()> {
    let (g, _) = input::read_loop(file)?;
    let wmax = max_frequency(&g, wmax)?;
    let internal = |e: lure_lti::LtiError| Failure::internal(e.to_string());
    let poles = g.poles().map_err(internal)?;
    let zeros = g.zeros().map_err(internal)?;
    let all = g.real_axis_crossings(wmax).map_err(internal)?;
    let pc = all.negative_real();
    if as_json {
        let v = obj(vec![
            ("poles", roots_json(&poles, "a pole")?),
            ("zeros", roots_json(&zeros, "a zero")?),
            ("phase_crossovers", crossings_json(&pc)?),
            ("real_axis_crossings", crossings_json(&all.crossings)?),
            ("real_axis_degenerate", Value::Bool(all.degenerate)),
            ("delay", num(g.delay(), "the delay")?),
            ("rhp_poles", Value::from(g.rhp_poles().map_err(internal)?)),
            ("max_frequency", num(wmax, "the frequency bound")?),
        ]);
        print(&v);
        return Ok(());
    }
    println!(
        "Plant G(s) of order {}{}",
        g.order(),
        if g.delay() > 0.0 { format!(" with dead time {} s", g.delay()) } else { String::new() }
    );
    println!(
        "  poles: {}",
        if poles.is_empty() {
            "none".into()
        } else {
            poles.iter().map(|z| fmt_complex(*z)).collect::<Vec<_>>().join(", ")
        }
    );
    println!(
        "  zeros: {}",
        if zeros.is_empty() {
            "none".into()
        } else {
            zeros.iter().map(|z| fmt_complex(*z)).collect::<Vec<_>>().join(", ")
        }
    );
    println!("  right-half-plane poles: {}", g.rhp_poles().map_err(internal)?);
    if all.degenerate {
        println!("  Im G(jw) vanishes identically: G(jw) is real at every frequency (no isolated crossings).");
    } else if all.crossings.is_empty() {
        println!("  G(jw) does not cross the real axis for 0 < w <= {wmax:.6} rad/s.");
    } else {
        println!("  real-axis crossings (0 < w <= {wmax:.6} rad/s):");
        for c in &all.crossings {
            let tag = if c.g.re < 0.0 { "phase crossover" } else { "positive real axis" };
            println!("    w = {:.9} rad/s   G = {:.9}   ({tag})", c.frequency, c.g.re);
        }
    }
    Ok(())
}
