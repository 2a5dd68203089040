//! `lure df` and `lure analyze`.

use crate::cmd_plant::fmt_complex;
use crate::fail::{Failure, Outcome};
use crate::input;
use crate::json::{complex, num, num_or_unbounded, obj, print};
use lure_descfn::{
    default_method, describing_function, dual_input, predict, GainInterval, Harmonics, Method, Prediction,
};
use lure_nonlinearities::Element;
use lure_orbit::{Continuation, ExactOrbit, Predicted};
use rayon::prelude::*;
use serde_json::Value;
use std::path::Path;

/// A number as the reports print it: nine decimals for moderate magnitudes (every digit of a
/// double there), ten significant digits in scientific notation for very large or small ones.
pub fn fmt_num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-3..1e6).contains(&a) {
        format!("{x:.9}")
    } else {
        format!("{x:.9e}")
    }
}

/// A measured value with the digits its error estimate guarantees: rounded at the decimal
/// place of the error, so that the printed value is within one unit of its last digit.
pub fn fmt_measured(x: f64, err: Option<f64>) -> String {
    let Some(err) = err.filter(|e| e.is_finite() && *e > 0.0) else {
        // No estimate: four significant digits.
        return fmt_sig(x, 4);
    };
    if x == 0.0 {
        return format!("0 (± {err:.0e})");
    }
    let digits = (x.abs().log10().floor() - err.log10().floor()) as i32 + 1;
    fmt_sig(x, digits.clamp(1, 16) as usize)
}

/// $N$ as the reports print it: six decimals for moderate magnitudes, seven significant digits
/// otherwise.
fn fmt_n(n: lure_lti::Complex64) -> String {
    let m = n.norm();
    if m == 0.0 || (1e-2..1e6).contains(&m) {
        fmt_complex(n)
    } else {
        let n = lure_lti::Complex64::new(n.re + 0.0, n.im + 0.0);
        if n.im == 0.0 {
            format!("{:.6e}", n.re)
        } else {
            format!("{:.6e} {} {:.6e}j", n.re, if n.im < 0.0 { "-" } else { "+" }, n.im.abs())
        }
    }
}

/// A Floquet multiplier with the decimals its error estimate guarantees (at most six).
fn fmt_multiplier(m: lure_lti::Complex64, err: Option<f64>) -> String {
    let decimals = match err {
        Some(e) if e.is_finite() && e > 0.0 => (-e.log10()).floor().clamp(1.0, 6.0) as usize,
        Some(_) => 1,
        None => 4,
    };
    let m = lure_lti::Complex64::new(m.re + 0.0, m.im + 0.0);
    if m.im == 0.0 {
        format!("{:.*}", decimals, m.re)
    } else {
        format!("{:.*} {} {:.*}j", decimals, m.re, if m.im < 0.0 { "-" } else { "+" }, decimals, m.im.abs())
    }
}

/// `x` to `sig` significant digits (fixed notation for moderate magnitudes).
fn fmt_sig(x: f64, sig: usize) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let mag = x.abs().log10().floor() as i32;
    if (-3..6).contains(&mag) {
        let decimals = (sig as i32 - 1 - mag).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{:.*e}", sig.saturating_sub(1), x)
    }
}

/// Runs `lure df`.
pub fn df(element: &str, amplitudes: &str, method: Option<&str>, bias: Option<f64>, as_json: bool) -> Outcome<()> {
    let e = input::inline_element(element)?;
    let amps = input::number_list(amplitudes, "--amplitudes")?;
    for a in &amps {
        if !(a.is_finite() && *a > 0.0) {
            return Err(Failure::input(format!("--amplitudes: every amplitude must be a finite number > 0 (got {a})")));
        }
    }
    if let Some(b) = bias {
        if !b.is_finite() {
            return Err(Failure::input(format!("--bias must be a finite number (got {b})")));
        }
        if e.has_memory() {
            return Err(Failure::input(
                "--bias: the dual-input describing function needs a memoryless element (this one has memory)",
            ));
        }
        return df_biased(&e, &amps, b, as_json);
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
        // An element without odd symmetry: the output's mean, which the describing function
        // alone does not show.
        let mean = if !e.is_odd() && !e.has_memory() { Some(dual(&e, a, 0.0)?.mean) } else { None };
        points.push((a, n, mean));
    }
    if as_json {
        let pts = points
            .iter()
            .map(|(a, n, mean)| {
                let mut v = vec![("amplitude", num(*a, "an amplitude")?), ("n", complex(*n, "N(A)")?)];
                if let Some(m) = mean {
                    v.push(("mean", num(*m, "the mean output")?));
                }
                Ok(obj(v))
            })
            .collect::<Outcome<Vec<_>>>()?;
        print(&obj(vec![
            ("kind", Value::from(e.kind().name())),
            ("method", Value::from(m.name())),
            ("points", Value::Array(pts)),
        ]));
        return Ok(());
    }
    println!("Describing function of {} ({} method)", e.kind().name(), m.name());
    let with_mean = points.iter().any(|p| p.2.is_some());
    println!(
        "  {:>14}  {:>22}  {:>14}  {:>12}{}",
        "A",
        "N(A)",
        "|N|",
        "phase (deg)",
        if with_mean { format!("  {:>14}", "mean output") } else { String::new() }
    );
    for (a, n, mean) in &points {
        // Values of any magnitude keep their significant digits (N of a saturation at
        // A = 1e155 is 1.27e-155, not 0.000000).
        let m = n.re.abs().max(n.im.abs());
        let n_text = if m == 0.0 || (1e-3..1e6).contains(&m) {
            fmt_complex(*n)
        } else if n.im == 0.0 {
            format!("{:.6e}", n.re)
        } else {
            format!("{:.6e} {} {:.6e}j", n.re, if n.im > 0.0 { "+" } else { "-" }, n.im.abs())
        };
        println!(
            "  {:>14}  {:>22}  {:>14}  {:>12.6}{}",
            fmt_num(*a),
            n_text,
            fmt_num(n.norm()),
            n.arg().to_degrees(),
            mean.map_or(String::new(), |m| format!("  {:>14}", fmt_num(m)))
        );
    }
    if with_mean {
        println!("  the element is not odd: a sinusoid alone gives an output with a mean; in a loop the input has a bias (see --bias)");
    }
    Ok(())
}

fn dual(e: &Element, a: f64, b: f64) -> Outcome<lure_descfn::DualInput> {
    dual_input(e, a, b).map_err(|err| match err {
        lure_descfn::DfError::NotConverged { .. } => Failure::input(format!("ELEMENT: {err}")),
        other => Failure::internal(other.to_string()),
    })
}

/// `lure df --bias B`: the dual-input describing function $F_0(A, B)$, $N_1(A, B)$.
fn df_biased(e: &Element, amps: &[f64], b: f64, as_json: bool) -> Outcome<()> {
    let mut points = Vec::new();
    for &a in amps {
        points.push((a, dual(e, a, b)?));
    }
    if as_json {
        let pts = points
            .iter()
            .map(|(a, d)| {
                Ok(obj(vec![
                    ("amplitude", num(*a, "an amplitude")?),
                    ("bias", num(b, "the bias")?),
                    ("n", complex(lure_lti::Complex64::new(d.n1, 0.0), "N1(A, B)")?),
                    ("mean", num(d.mean, "the mean output")?),
                ]))
            })
            .collect::<Outcome<Vec<_>>>()?;
        print(&obj(vec![
            ("kind", Value::from(e.kind().name())),
            ("method", Value::from("dual-input")),
            ("points", Value::Array(pts)),
        ]));
        return Ok(());
    }
    println!("Dual-input describing function of {} for the input B + A sin(wt), B = {}", e.kind().name(), fmt_num(b));
    println!("  {:>14}  {:>16}  {:>16}", "A", "N1(A, B)", "mean F0(A, B)");
    for (a, d) in points {
        println!("  {:>14.9}  {:>16.9}  {:>16.9}", a, d.n1, d.mean);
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

/// The hunting range as a sentence.
fn hunting_text(p: &Prediction) -> String {
    let within = if p.search.exhaustive {
        String::new()
    } else {
        format!(
            " (within the amplitudes searched, A from {} to {})",
            fmt_sig(p.search.low, 4),
            fmt_sig(p.search.high, 4)
        )
    };
    let one = |i: &GainInterval| match i.to {
        None if i.from == 0.0 => "every gain k > 0".to_string(),
        None => format!("every gain from k = {} up", fmt_num(i.from)),
        Some(t) if t == i.from => format!("k = {}", fmt_num(t)),
        Some(t) => format!("k from {} to {}", fmt_num(i.from), fmt_num(t)),
    };
    if p.hunting_range.is_empty() {
        format!("no gain: no multiple kG meets the locus{within}")
    } else {
        format!("{}{within}", p.hunting_range.iter().map(one).collect::<Vec<_>>().join(", and "))
    }
}

fn interval_json(i: &GainInterval) -> Outcome<Value> {
    Ok(obj(vec![
        ("from", num(i.from, "a hunting-range end")?),
        (
            "to",
            match i.to {
                Some(t) => num(t, "a hunting-range end")?,
                None => Value::Null,
            },
        ),
    ]))
}

fn exact_json(o: &ExactOrbit) -> Outcome<Value> {
    let orbit = &o.orbit;
    let errors = match o.errors {
        None => Value::Null,
        Some(e) => obj(vec![
            ("amplitude", num(e.amplitude, "an error estimate")?),
            ("fundamental_amplitude", num(e.fundamental, "an error estimate")?),
            ("frequency", num(e.frequency, "an error estimate")?),
            ("bias", num(e.bias, "an error estimate")?),
            ("floquet", num_or_unbounded(e.floquet, "an error estimate")?),
        ]),
    };
    Ok(obj(vec![
        ("amplitude", num(orbit.amplitude, "the exact amplitude")?),
        ("fundamental_amplitude", num(orbit.fundamental_amplitude, "the exact fundamental")?),
        ("frequency", num(orbit.frequency, "the exact frequency")?),
        ("period", num(orbit.period, "the exact period")?),
        (
            "bias",
            match o.bias {
                Some(b) => num(b, "the exact bias")?,
                None => Value::Null,
            },
        ),
        ("stable", Value::Bool(orbit.stable)),
        (
            "floquet",
            Value::Array(
                orbit.floquet.iter().map(|m| complex(*m, "a Floquet multiplier")).collect::<Outcome<Vec<_>>>()?,
            ),
        ),
        ("errors", errors),
        ("method", Value::from(o.method)),
    ]))
}

/// Runs `lure analyze`.
pub fn analyze(file: &Path, as_json: bool, plot: Option<&Path>) -> Outcome<()> {
    let (g, e) = input::read_loop(file)?;
    let e: Element =
        e.ok_or_else(|| Failure::input("missing [nonlinearity] table (lure analyze needs the loop's element)"))?;
    let p = predict(&g, &e).map_err(|err| Failure::internal(err.to_string()))?;
    let preds: Vec<Predicted> = p
        .limit_cycles
        .iter()
        .map(|lc| Predicted {
            amplitude: lc.amplitude,
            frequency: lc.frequency,
            n: lc.n,
            bias: lc.bias,
            stable: lc.stable,
        })
        .collect();
    // The cycles' orbits are independent: one per thread.
    let exact: Vec<Continuation> = (0..preds.len())
        .into_par_iter()
        .map(|i| {
            lure_orbit::continue_prediction_within_budget(&g, &e, &preds, i)
                .unwrap_or_else(|err| Continuation::Missing(err.to_string()))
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
                let (exact_json, note, missing) = match ex {
                    Continuation::Paired(o) => (
                        exact_json(o)?,
                        if g.is_rational() { Value::Null } else { Value::from(DELAY_NOTE) },
                        Value::Null,
                    ),
                    Continuation::Missing(why) => (Value::Null, Value::from(why.as_str()), Value::from(why.as_str())),
                };
                Ok(obj(vec![
                    ("amplitude", num(lc.amplitude, "a limit-cycle amplitude")?),
                    ("bias", num(lc.bias, "a limit-cycle bias")?),
                    ("frequency", num(lc.frequency, "a limit-cycle frequency")?),
                    ("stable", Value::Bool(lc.stable)),
                    ("stability_undecided", lc.undecided.as_deref().map_or(Value::Null, Value::from)),
                    ("harmonic_ratio", num(lc.harmonic_ratio, "a harmonic ratio")?),
                    ("harmonics", Value::Array(lc.harmonics.numbers().iter().map(|n| Value::from(*n)).collect())),
                    ("n", complex(lc.n, "N(A)")?),
                    ("loeb", num(lc.loeb, "Loeb's determinant")?),
                    ("other_roots_stable", lc.other_roots_stable.map_or(Value::Null, Value::Bool)),
                    ("bias_loop_stable", lc.bias_loop_stable.map_or(Value::Null, Value::Bool)),
                    ("exact", exact_json),
                    ("exact_note", note),
                    ("exact_missing_reason", missing),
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
            ("hunting_range", Value::Array(p.hunting_range.iter().map(interval_json).collect::<Outcome<Vec<_>>>()?)),
            (
                "amplitude_search",
                obj(vec![
                    ("low", num(p.search.low, "the amplitude search")?),
                    ("high", num(p.search.high, "the amplitude search")?),
                    ("exhaustive", Value::Bool(p.search.exhaustive)),
                    ("bias", p.search.bias_note.as_deref().map_or(Value::Null, Value::from)),
                    ("max_frequency", num(p.search.max_frequency, "the frequency search")?),
                ]),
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
    if !e.is_odd() {
        println!(
            "  the element is not odd: its input is B + A sin(wt) with a bias B, balanced through G(0) (dual-input describing function)"
        );
        if let Some(note) = &p.search.bias_note {
            println!("    {note}");
        }
    }
    if !g.is_rational() {
        println!(
            "  with the dead time G(jw) crosses the real axis without end: the crossings up to w = {} rad/s are examined",
            fmt_sig(p.search.max_frequency, 4)
        );
    }
    if p.limit_cycles.is_empty() {
        if p.search.exhaustive {
            println!("  no limit cycle predicted: G(jw) does not meet the -1/N(A) locus");
        } else {
            println!(
                "  no limit cycle predicted for amplitudes from {} to {} (the search of a custom element covers only these)",
                fmt_sig(p.search.low, 4),
                fmt_sig(p.search.high, 4)
            );
        }
    }
    for (i, (lc, ex)) in p.limit_cycles.iter().zip(&exact).enumerate() {
        let verdict = match &lc.undecided {
            Some(_) => "stability not decided",
            None if lc.stable => "stable",
            None => "unstable",
        };
        let bias =
            if lc.harmonics == Harmonics::All { format!(", bias B = {}", fmt_num(lc.bias)) } else { String::new() };
        let period = 2.0 * std::f64::consts::PI / lc.frequency;
        let period = if (1e-3..1e6).contains(&period) { format!("{period:.6}") } else { format!("{period:.6e}") };
        println!(
            "  limit cycle {}: A = {}{bias}, w = {} rad/s (period {period} s), {verdict}",
            i + 1,
            fmt_num(lc.amplitude),
            fmt_num(lc.frequency),
        );
        if lc.harmonics == Harmonics::All {
            println!(
                "    N1(A, B) = {}, Loeb determinant {:.4e} (the bias following A), harmonic ratio {:.4} (n = 2..5: the element is not odd)",
                fmt_n(lc.n),
                lc.loeb,
                lc.harmonic_ratio
            );
            if let Some(b) = lc.bias_loop_stable {
                println!(
                    "    averaged bias (through G's DC gain, dF0/dB): {}",
                    if b { "stable on its own" } else { "unstable: the bias runs away" }
                );
            }
            if let Some(why) = &lc.undecided {
                println!("    stability not decided: {why}");
            }
        } else {
            println!(
                "    N(A) = {}, Loeb determinant {:.4e}, harmonic ratio {:.4}",
                fmt_n(lc.n),
                lc.loeb,
                lc.harmonic_ratio
            );
        }
        match ex {
            Continuation::Paired(o) => {
                let orbit = &o.orbit;
                let er = o.errors;
                let a = fmt_measured(orbit.amplitude, er.map(|e| e.amplitude));
                let a1 = fmt_measured(orbit.fundamental_amplitude, er.map(|e| e.fundamental));
                let w = fmt_measured(orbit.frequency, er.map(|e| e.frequency));
                let b = match (lc.harmonics, o.bias) {
                    (Harmonics::All, Some(b)) => format!(", bias {}", fmt_measured(b, er.map(|e| e.bias))),
                    _ => String::new(),
                };
                let kind = if orbit.stable { "stable" } else { "unstable" };
                if g.is_rational() {
                    println!(
                        "    exact periodic orbit: A = {a} (fundamental {a1}){b}, w = {w} rad/s, {kind} (Floquet multipliers {})",
                        orbit.floquet.iter().map(|m| fmt_multiplier(*m, er.map(|e| e.floquet))).collect::<Vec<_>>().join(", ")
                    );
                } else {
                    println!(
                        "    exact periodic orbit: A = {a} (fundamental {a1}){b}, w = {w} rad/s, {kind} ({DELAY_NOTE})"
                    );
                }
                if er.is_none() {
                    println!("      (no error estimate for this orbit ({}): four significant digits)", o.method);
                }
                println!(
                    "    describing function vs exact: amplitude {:+.3} %, frequency {:+.3} %",
                    100.0 * (lc.amplitude - orbit.amplitude) / orbit.amplitude,
                    100.0 * (lc.frequency - orbit.frequency) / orbit.frequency
                );
            }
            Continuation::Missing(why) => println!("    exact periodic orbit: none paired with this prediction: {why}"),
        }
    }
    match p.critical_gain {
        Some(0.0) => println!(
            "  critical gain: 0 (the infimum, not attained: the locus reaches the origin or the direction in which G(jw) runs off, so arbitrarily small gains meet it)"
        ),
        Some(k) => println!("  critical gain: {} (the smallest loop-gain multiplier at which kG meets the locus)", fmt_num(k)),
        None => println!("  critical gain: none (no multiple of G meets the locus)"),
    }
    println!("  hunting range: {}", hunting_text(&p));
    for w in &p.warnings {
        println!("  warning: {w}");
    }
    Ok(())
}
