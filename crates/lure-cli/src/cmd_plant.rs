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

/// Relative accuracy of $G(j\omega)$ below which crossings from expanded coefficients are
/// flagged (the crossing polish accepts a residual of $10^{-9}$).
const EVALUATION_TOLERANCE: f64 = 1e-9;

/// How well the expanded coefficients determine a list of roots: `None` when they are exact
/// (given, or exact zeros) or accurate to [`lure_lti::tf::ROOT_ACCURACY`], else the largest
/// absolute and relative error bound.
fn inaccuracy(roots: &[Complex64], bounds: &[f64]) -> Option<(f64, f64)> {
    let mut worst = (0.0f64, 0.0f64);
    for (z, r) in roots.iter().zip(bounds) {
        if *r > 0.0 {
            worst.0 = worst.0.max(*r);
            worst.1 = worst.1.max(r / z.norm());
        }
    }
    (worst.1 > lure_lti::tf::ROOT_ACCURACY).then_some(worst)
}

fn inaccuracy_note(what: &str, field: &str, w: (f64, f64)) -> String {
    format!(
        "the expanded {field} coefficients determine these {what} only to within {:.2e} (relative {:.1e}; multiple or clustered roots are that sensitive to the rounding of the coefficients); give the plant as zeros/poles/gain to keep them exact",
        w.0, w.1
    )
}

/// Runs `lure plant`.
pub fn run(file: &Path, wmax: Option<f64>, as_json: bool) -> Outcome<()> {
    let (g, _) = input::read_loop(file)?;
    let wmax = max_frequency(&g, wmax)?;
    let internal = |e: lure_lti::LtiError| Failure::internal(e.to_string());
    let poles = g.poles().map_err(internal)?;
    let zeros = g.zeros().map_err(internal)?;
    let pole_bounds = g.pole_error_bounds().map_err(internal)?;
    let zero_bounds = g.zero_error_bounds().map_err(internal)?;
    let all = g.real_axis_crossings(wmax).map_err(|e| match e {
        lure_lti::LtiError::TooManyCrossings { .. } => {
            Failure::input(format!("--max-frequency: {e} (the default is {wmax:e} rad/s)"))
        }
        other => internal(other),
    })?;
    let pc = all.negative_real();
    // The right-half-plane count, or why the data does not settle it.
    let (rhp, rhp_note) = match g.rhp_poles() {
        Ok(n) => (Some(n), None),
        Err(e @ lure_lti::LtiError::StabilityUndetermined { .. }) => (None, Some(e.to_string())),
        Err(e) => return Err(internal(e)),
    };
    let pole_note = inaccuracy(&poles, &pole_bounds).map(|w| inaccuracy_note("poles", "den", w));
    let zero_note = inaccuracy(&zeros, &zero_bounds).map(|w| inaccuracy_note("zeros", "num", w));
    let band = g.evaluation_error_band(wmax, EVALUATION_TOLERANCE).map_err(internal)?;
    let crossing_note = band.map(|(a, b)| {
        format!(
            "from the expanded coefficients G(jw) is accurate only to more than {EVALUATION_TOLERANCE:.0e} for {a:.3e} <= w <= {b:.3e} rad/s: crossings there may be missing or inaccurate; give the plant as zeros/poles/gain"
        )
    });
    if as_json {
        let notes: Vec<Value> = [&pole_note, &zero_note, &rhp_note, &crossing_note]
            .into_iter()
            .flatten()
            .map(|s| Value::from(s.as_str()))
            .collect();
        let bounds = |b: &[f64], what: &str| -> Outcome<Value> {
            Ok(Value::Array(b.iter().map(|r| num(*r, what)).collect::<Outcome<Vec<_>>>()?))
        };
        let v = obj(vec![
            ("poles", roots_json(&poles, "a pole")?),
            ("zeros", roots_json(&zeros, "a zero")?),
            ("phase_crossovers", crossings_json(&pc)?),
            ("real_axis_crossings", crossings_json(&all.crossings)?),
            ("real_axis_degenerate", Value::Bool(all.degenerate)),
            ("delay", num(g.delay(), "the delay")?),
            ("rhp_poles", rhp.map_or(Value::Null, Value::from)),
            ("max_frequency", num(wmax, "the frequency bound")?),
            ("form", Value::from(if g.factors().is_some() { "zpk" } else { "coefficients" })),
            ("pole_error_bounds", bounds(&pole_bounds, "a pole error bound")?),
            ("zero_error_bounds", bounds(&zero_bounds, "a zero error bound")?),
            ("poles_accurate", Value::Bool(pole_note.is_none())),
            ("zeros_accurate", Value::Bool(zero_note.is_none())),
            ("crossings_accurate", Value::Bool(crossing_note.is_none())),
            ("notes", Value::Array(notes)),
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
    if let Some(n) = &pole_note {
        println!("    note: {n}");
    }
    println!(
        "  zeros: {}",
        if zeros.is_empty() {
            "none".into()
        } else {
            zeros.iter().map(|z| fmt_complex(*z)).collect::<Vec<_>>().join(", ")
        }
    );
    if let Some(n) = &zero_note {
        println!("    note: {n}");
    }
    match (rhp, &rhp_note) {
        (Some(n), _) => println!("  right-half-plane poles: {n}"),
        (None, Some(why)) => println!("  right-half-plane poles: undetermined ({why})"),
        (None, None) => println!("  right-half-plane poles: undetermined"),
    }
    if let Some(n) = &crossing_note {
        println!("  note: {n}");
    }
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
