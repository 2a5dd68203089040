//! `lure df` and `lure analyze`.

use crate::cmd_plant::fmt_complex;
use crate::fail::{Failure, Outcome};
use crate::input;
use crate::json::{complex, num, num_or_unbounded, obj, print};
use lure_descfn::{default_method, describing_function, predict, Method, Prediction};
use lure_nonlinearities::Element;
use lure_sim::PeriodicOrbit;
use rayon::prelude::*;
use serde_json::Value;
use std::path::Path;

/// Runs `lure df`.
pub fn df(element: &str, amplitudes: &str, method: Option<&str>, as_json: bool) -> Outcome<()> {
    let e = input::inline_element(element)?;
    let amps = input::number_list(amplitudes, "--amplitudes")?;
    for a in &amps {
        if !(a.is_finite() && *a > 0.0) {
            return Err(Failure::input(format!("--amplitudes: every amplitude must be a finite number > 0 (got {a})")));
        }
    }
    let m = match method {
        None => default_method(&e),
        Some("analytic") => Method::Analytic,
        Some("numeric") => Method::Numeric,
        Some(other) => return Err(Failure::input(format!("--method must be analytic or numeric (got `{other}`)"))),
    };
    let mut points = Vec::new();
    for &a in &amps {
        let n = describing_function(&e, a, m).map_err(|err| match err {
            lure_descfn::DfError::NoClosedForm(_) | lure_descfn::DfError::InvalidAmplitude(_) => {
                Failure::input(format!("--method: {err}"))
            }
            lure_descfn::DfError::NotConverged { .. } => Failure::input(format!("ELEMENT: {err}")),
            other => Failure::internal(other.to_string()),
        })?;
        points.push((a, n));
    }
    if as_json {
        let pts = points
            .iter()
            .map(|(a, n)| Ok(obj(vec![("amplitude", num(*a, "an amplitude")?), ("n", complex(*n, "N(A)")?)])))
            .collect::<Outcome<Vec<_>>>()?;
        print(&obj(vec![
            ("kind", Value::from(e.kind().name())),
            ("method", Value::from(m.name())),
            ("points", Value::Array(pts)),
        ]));
        return Ok(());
    }
    println!("Describing function of {} ({} method)", e.kind().name(), m.name());
    println!("  {:>14}  {:>22}  {:>14}  {:>12}", "A", "N(A)", "|N|", "phase (deg)");
    for (a, n) in points {
        println!("  {:>14.9}  {:>22}  {:>14.9}  {:>12.6}", a, fmt_complex(n), n.norm(), n.arg().to_degrees());
    }
    Ok(())
}

fn sector_json(p: &Prediction) -> Outcome<Value> {
    Ok(match p.sector {
        None => Value::Null,
        Some(s) => obj(vec![("k1", num(s.k1, "the sector's k1")?), ("k2", num_or_unbounded(s.k2, "the sector's k2")?)]),
    })
}

/// How an orbit with dead time was found, and what it lacks.
const DELAY_NOTE: &str = "with the dead time: exact switching conditions (relays), event-exact simulation or harmonic balance checked by it (other elements), stability from a simulated perturbation; a delay loop's Floquet multipliers are not computed";

/// Runs `lure analyze`.
pub fn analyze(file: &Path, as_json: bool, plot: Option<&Path>) -> Outcome<()> {
    let (g, e) = input::read_loop(file)?;
    let e: Element =
        e.ok_or_else(|| Failure::input("missing [nonlinearity] table (lure analyze needs the loop's element)"))?;
    let p = predict(&g, &e).map_err(|err| Failure::internal(err.to_string()))?;
    // The cycles' orbits are independent: one per thread.
    let exact: Vec<Result<Option<PeriodicOrbit>, String>> = p
        .limit_cycles
        .par_iter()
        .map(|lc| {
            lure_sim::exact_orbit(&g, &e, lc.amplitude, lc.frequency, lc.n, lc.stable).map_err(|err| err.to_string())
        })
        .collect();
    if let Some(dir) = plot {
        crate::plot::dir(dir)?;
        crate::plot::write(&dir.join("nyquist.svg"), &lure_plot::nyquist_with_locus(&g, &e, &p).to_svg())?;
    }
    if as_json {
        let cycles = p
            .limit_cycles
            .iter()
            .zip(&exact)
            .map(|(lc, ex)| {
                let (exact_json, note) = match ex {
                    Ok(Some(o)) => (
                        obj(vec![
                            ("amplitude", num(o.amplitude, "the exact amplitude")?),
                            ("fundamental_amplitude", num(o.fundamental_amplitude, "the exact fundamental")?),
                            ("frequency", num(o.frequency, "the exact frequency")?),
                            ("period", num(o.period, "the exact period")?),
                            ("stable", Value::Bool(o.stable)),
                            (
                                "floquet",
                                Value::Array(
                                    o.floquet
                                        .iter()
                                        .map(|m| complex(*m, "a Floquet multiplier"))
                                        .collect::<Outcome<Vec<_>>>()?,
                                ),
                            ),
                        ]),
                        if g.is_rational() { Value::Null } else { Value::from(DELAY_NOTE) },
                    ),
                    Ok(None) => (Value::Null, Value::from("no periodic orbit found near the prediction")),
                    Err(why) => (Value::Null, Value::from(why.as_str())),
                };
                Ok(obj(vec![
                    ("amplitude", num(lc.amplitude, "a limit-cycle amplitude")?),
                    ("frequency", num(lc.frequency, "a limit-cycle frequency")?),
                    ("stable", Value::Bool(lc.stable)),
                    ("harmonic_ratio", num(lc.harmonic_ratio, "a harmonic ratio")?),
                    ("n", complex(lc.n, "N(A)")?),
                    ("loeb", num(lc.loeb, "Loeb's determinant")?),
                    ("other_roots_stable", lc.other_roots_stable.map_or(Value::Null, Value::Bool)),
                    ("exact", exact_json),
                    ("exact_note", note),
                ]))
            })
            .collect::<Outcome<Vec<_>>>()?;
        let v = obj(vec![
            ("sector", sector_json(&p)?),
            ("sector_estimated", Value::Bool(!e.sector_is_exact())),
            ("limit_cycles", Value::Array(cycles)),
            (
                "critical_gain",
                match p.critical_gain {
                    Some(k) => num(k, "the critical gain")?,
                    None => Value::Null,
                },
            ),
            ("warnings", Value::Array(p.warnings.iter().map(|w| Value::from(w.as_str())).collect())),
        ]);
        print(&v);
        return Ok(());
    }
    println!("Describing-function analysis: {} before G(s) of order {}", e.kind().name(), g.order());
    match p.sector {
        Some(s) => println!(
            "  sector of the element: [{}, {}]{}",
            s.k1,
            if s.k2.is_infinite() { "inf".to_string() } else { s.k2.to_string() },
            if e.sector_is_exact() { "" } else { " (estimated by sampling f(x)/x on 1e-6 <= |x| <= 1e6)" }
        ),
        None => println!("  the element has memory: no sector, N(A) is complex"),
    }
    if p.limit_cycles.is_empty() {
        println!("  no limit cycle predicted: G(jw) does not meet the -1/N(A) locus");
    }
    for (i, (lc, ex)) in p.limit_cycles.iter().zip(&exact).enumerate() {
        println!(
            "  limit cycle {}: A = {:.9}, w = {:.9} rad/s (period {:.6} s), {}",
            i + 1,
            lc.amplitude,
            lc.frequency,
            2.0 * std::f64::consts::PI / lc.frequency,
            if lc.stable { "stable" } else { "unstable" }
        );
        println!(
            "    N(A) = {}, Loeb determinant {:.4e}, harmonic ratio {:.4}",
            fmt_complex(lc.n),
            lc.loeb,
            lc.harmonic_ratio
        );
        match ex {
            Ok(Some(o)) => {
                if g.is_rational() {
                    println!(
                        "    exact periodic orbit: A = {:.9} (fundamental {:.9}), w = {:.9} rad/s, {} (Floquet multipliers {})",
                        o.amplitude,
                        o.fundamental_amplitude,
                        o.frequency,
                        if o.stable { "stable" } else { "unstable" },
                        o.floquet.iter().map(|m| fmt_complex(*m)).collect::<Vec<_>>().join(", ")
                    );
                } else {
                    println!(
                        "    exact periodic orbit: A = {:.9} (fundamental {:.9}), w = {:.9} rad/s, {} ({DELAY_NOTE})",
                        o.amplitude,
                        o.fundamental_amplitude,
                        o.frequency,
                        if o.stable { "stable" } else { "unstable" }
                    );
                }
                println!(
                    "    describing function vs exact: amplitude {:+.3} %, frequency {:+.3} %",
                    100.0 * (lc.amplitude - o.amplitude) / o.amplitude,
                    100.0 * (lc.frequency - o.frequency) / o.frequency
                );
            }
            Ok(None) => {
                println!("    exact periodic orbit: none found near the prediction (the prediction may be spurious)")
            }
            Err(why) => println!("    exact periodic orbit: {why}"),
        }
    }
    match p.critical_gain {
        Some(k) => println!("  critical gain: {k:.9} (the smallest loop-gain multiplier at which kG meets the locus)"),
        None => println!("  critical gain: none (no multiple of G meets the locus)"),
    }
    for w in &p.warnings {
        println!("  warning: {w}");
    }
    Ok(())
}
