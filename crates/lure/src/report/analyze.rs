//! `lure analyze`: describing-function analysis of a loop, each prediction checked against the
//! exact periodic orbit that continues it.

use crate::error::{Error, Result};
use crate::fmt::{fmt_complex, fmt_measured, fmt_num, fmt_sig};
use crate::io::LoopFile;
use crate::report::Figure;
use lure_descfn::{predict, GainInterval, Harmonics, LimitCycle, Prediction};
use lure_lti::{Complex64, Tf};
use lure_nonlinearities::Element;
use lure_orbit::{Continuation, Predicted};
use std::fmt;

/// A predicted limit cycle and the exact periodic orbit that continues it, or why there is none.
#[derive(Debug, Clone, PartialEq)]
pub struct Cycle {
    /// The describing-function prediction.
    pub predicted: LimitCycle,
    /// The exact orbit paired with it (same stability type, the nearest, isolated), or the
    /// reason there is none.
    pub exact: Continuation,
}

impl Cycle {
    /// The exact orbit, if one is paired.
    pub fn paired(&self) -> Option<&lure_orbit::ExactOrbit> {
        match &self.exact {
            Continuation::Paired(o) => Some(o),
            Continuation::Missing(_) => None,
        }
    }

    /// Why no exact orbit is paired, if none is.
    pub fn missing_reason(&self) -> Option<&str> {
        match &self.exact {
            Continuation::Paired(_) => None,
            Continuation::Missing(why) => Some(why),
        }
    }
}

/// The prediction of `g` with `e`, each predicted cycle paired with its exact orbit (computed
/// one per thread). A cycle whose orbit cannot be computed carries the reason.
///
/// Returns the prediction with its `limit_cycles` moved into the cycles.
pub fn predict_with_orbits(g: &Tf, e: &Element, mut prediction: Prediction) -> (Prediction, Vec<Cycle>) {
    use rayon::prelude::*;
    let preds: Vec<Predicted> = prediction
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
            lure_orbit::continue_prediction_within_budget(g, e, &preds, i)
                .unwrap_or_else(|err| Continuation::Missing(err.to_string()))
        })
        .collect();
    let cycles = std::mem::take(&mut prediction.limit_cycles)
        .into_iter()
        .zip(exact)
        .map(|(predicted, exact)| Cycle { predicted, exact })
        .collect();
    (prediction, cycles)
}

/// The describing-function analysis of a loop.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalyzeReport {
    /// The plant.
    pub plant: Tf,
    /// The element.
    pub element: Element,
    /// The prediction (critical gain, hunting range, search, warnings); its `limit_cycles` are
    /// in [`AnalyzeReport::cycles`].
    pub prediction: Prediction,
    /// Each predicted limit cycle with its exact orbit or the reason there is none.
    pub cycles: Vec<Cycle>,
}

/// The describing-function analysis of a loop file (which must have an element).
///
/// # Errors
/// No `[nonlinearity]`, or a failed prediction.
pub fn analyze(file: &LoopFile) -> Result<AnalyzeReport> {
    let g = &file.plant;
    let e = file.require_element("lure analyze")?;
    let p = predict(g, e).map_err(|err| match err {
        // A budget refusal (the dead time puts more crossings below the frequency range than
        // the search examines): the input is refused, naming plant.delay.
        lure_descfn::DfError::Lti(lure_lti::LtiError::TooManyCrossings { .. }) => Error::input(err.to_string()),
        other => Error::internal(other),
    })?;
    let (prediction, cycles) = predict_with_orbits(g, e, p);
    Ok(AnalyzeReport { plant: g.clone(), element: e.clone(), prediction, cycles })
}

/// How an orbit with dead time was found, and what it lacks.
const DELAY_NOTE: &str = "with the dead time: exact switching conditions (relays), event-exact simulation or harmonic balance checked by it (other elements), stability from a simulated perturbation; a delay loop's Floquet multipliers are not computed";

impl AnalyzeReport {
    /// The prediction with its limit cycles (as [`lure_descfn::predict()`] returns it).
    pub fn full_prediction(&self) -> Prediction {
        let mut p = self.prediction.clone();
        p.limit_cycles = self.cycles.iter().map(|c| c.predicted.clone()).collect();
        p
    }

    /// The figure: `nyquist.svg`, $G(j\omega)$ with the $-1/N(A)$ locus and the predictions.
    pub fn figures(&self) -> Vec<Figure> {
        let fig = lure_plot::nyquist_with_locus(&self.plant, &self.element, &self.full_prediction());
        vec![Figure::new("nyquist.svg", &fig)]
    }
}

/// $N$ as the reports print it: six decimals for moderate magnitudes, seven significant digits
/// otherwise.
fn fmt_n(n: Complex64) -> String {
    let m = n.norm();
    if m == 0.0 || (1e-2..1e6).contains(&m) {
        fmt_complex(n)
    } else {
        let n = Complex64::new(n.re + 0.0, n.im + 0.0);
        if n.im == 0.0 {
            format!("{:.6e}", n.re)
        } else {
            format!("{:.6e} {} {:.6e}j", n.re, if n.im < 0.0 { "-" } else { "+" }, n.im.abs())
        }
    }
}

/// A Floquet multiplier with the decimals its error estimate guarantees (at most six).
fn fmt_multiplier(m: Complex64, err: Option<f64>) -> String {
    let decimals = match err {
        Some(e) if e.is_finite() && e > 0.0 => (-e.log10()).floor().clamp(1.0, 6.0) as usize,
        Some(_) => 1,
        None => 4,
    };
    let m = Complex64::new(m.re + 0.0, m.im + 0.0);
    if m.im == 0.0 {
        format!("{:.*}", decimals, m.re)
    } else {
        format!("{:.*} {} {:.*}j", decimals, m.re, if m.im < 0.0 { "-" } else { "+" }, decimals, m.im.abs())
    }
}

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

#[cfg(feature = "serde")]
impl AnalyzeReport {
    /// The JSON object of `lure analyze --json`.
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{complex, num, num_or_unbounded, obj};
        use serde_json::Value;
        let (g, e, p) = (&self.plant, &self.element, &self.prediction);
        let interval_json = |i: &GainInterval| -> Result<Value> {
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
        };
        let exact_json = |o: &lure_orbit::ExactOrbit| -> Result<Value> {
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
                        orbit
                            .floquet
                            .iter()
                            .map(|m| complex(*m, "a Floquet multiplier"))
                            .collect::<Result<Vec<_>>>()?,
                    ),
                ),
                ("errors", errors),
                ("method", Value::from(o.method)),
            ]))
        };
        let cycles = self
            .cycles
            .iter()
            .map(|c| {
                let lc = &c.predicted;
                let (exact, note, missing) = match &c.exact {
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
                    ("exact", exact),
                    ("exact_note", note),
                    ("exact_missing_reason", missing),
                ]))
            })
            .collect::<Result<Vec<_>>>()?;
        let sector = match p.sector {
            None => Value::Null,
            Some(s) => {
                obj(vec![("k1", num(s.k1, "the sector's k1")?), ("k2", num_or_unbounded(s.k2, "the sector's k2")?)])
            }
        };
        Ok(obj(vec![
            ("sector", sector),
            ("sector_estimated", Value::Bool(!e.sector_is_exact())),
            ("limit_cycles", Value::Array(cycles)),
            (
                "critical_gain",
                match p.critical_gain {
                    Some(k) => num(k, "the critical gain")?,
                    None => Value::Null,
                },
            ),
            ("hunting_range", Value::Array(p.hunting_range.iter().map(interval_json).collect::<Result<Vec<_>>>()?)),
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
        ]))
    }
}

impl fmt::Display for AnalyzeReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (g, e, p) = (&self.plant, &self.element, &self.prediction);
        writeln!(f, "Describing-function analysis: {} before G(s) of order {}", e.kind().name(), g.order())?;
        match p.sector {
            Some(s) => writeln!(
                f,
                "  sector of the element: [{}, {}]{}",
                s.k1,
                if s.k2.is_infinite() { "inf".to_string() } else { s.k2.to_string() },
                if e.sector_is_exact() { "" } else { " (estimated by sampling f(x)/x on 1e-6 <= |x| <= 1e6)" }
            )?,
            None => writeln!(f, "  the element has memory: no sector, N(A) is complex")?,
        }
        if !e.is_odd() {
            writeln!(
                f,
                "  the element is not odd: its input is B + A sin(wt) with a bias B, balanced through G(0) (dual-input describing function)"
            )?;
            if let Some(note) = &p.search.bias_note {
                writeln!(f, "    {note}")?;
            }
        }
        if !g.is_rational() {
            writeln!(
                f,
                "  with the dead time G(jw) crosses the real axis without end: the crossings up to w = {} rad/s are examined",
                fmt_sig(p.search.max_frequency, 4)
            )?;
        }
        if self.cycles.is_empty() {
            if p.search.exhaustive {
                writeln!(f, "  no limit cycle predicted: G(jw) does not meet the -1/N(A) locus")?;
            } else {
                writeln!(
                    f,
                    "  no limit cycle predicted for amplitudes from {} to {} (the search of a custom element covers only these)",
                    fmt_sig(p.search.low, 4),
                    fmt_sig(p.search.high, 4)
                )?;
            }
        }
        for (i, c) in self.cycles.iter().enumerate() {
            let lc = &c.predicted;
            let verdict = match &lc.undecided {
                Some(_) => "stability not decided",
                None if lc.stable => "stable",
                None => "unstable",
            };
            let bias =
                if lc.harmonics == Harmonics::All { format!(", bias B = {}", fmt_num(lc.bias)) } else { String::new() };
            let period = 2.0 * std::f64::consts::PI / lc.frequency;
            let period = if (1e-3..1e6).contains(&period) { format!("{period:.6}") } else { format!("{period:.6e}") };
            writeln!(
                f,
                "  limit cycle {}: A = {}{bias}, w = {} rad/s (period {period} s), {verdict}",
                i + 1,
                fmt_num(lc.amplitude),
                fmt_num(lc.frequency),
            )?;
            if lc.harmonics == Harmonics::All {
                writeln!(
                    f,
                    "    N1(A, B) = {}, Loeb determinant {:.4e} (the bias following A), harmonic ratio {:.4} (n = 2..5: the element is not odd)",
                    fmt_n(lc.n),
                    lc.loeb,
                    lc.harmonic_ratio
                )?;
                if let Some(b) = lc.bias_loop_stable {
                    writeln!(
                        f,
                        "    averaged bias (through G's DC gain, dF0/dB): {}",
                        if b { "stable on its own" } else { "unstable: the bias runs away" }
                    )?;
                }
                if let Some(why) = &lc.undecided {
                    writeln!(f, "    stability not decided: {why}")?;
                }
            } else {
                writeln!(
                    f,
                    "    N(A) = {}, Loeb determinant {:.4e}, harmonic ratio {:.4}",
                    fmt_n(lc.n),
                    lc.loeb,
                    lc.harmonic_ratio
                )?;
            }
            match &c.exact {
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
                        writeln!(
                            f,
                            "    exact periodic orbit: A = {a} (fundamental {a1}){b}, w = {w} rad/s, {kind} (Floquet multipliers {})",
                            orbit.floquet.iter().map(|m| fmt_multiplier(*m, er.map(|e| e.floquet))).collect::<Vec<_>>().join(", ")
                        )?;
                    } else {
                        writeln!(
                            f,
                            "    exact periodic orbit: A = {a} (fundamental {a1}){b}, w = {w} rad/s, {kind} ({DELAY_NOTE})"
                        )?;
                    }
                    if er.is_none() {
                        writeln!(
                            f,
                            "      (no error estimate for this orbit ({}): four significant digits)",
                            o.method
                        )?;
                    }
                    writeln!(
                        f,
                        "    describing function vs exact: amplitude {:+.3} %, frequency {:+.3} %",
                        100.0 * (lc.amplitude - orbit.amplitude) / orbit.amplitude,
                        100.0 * (lc.frequency - orbit.frequency) / orbit.frequency
                    )?;
                }
                Continuation::Missing(why) => {
                    writeln!(f, "    exact periodic orbit: none paired with this prediction: {why}")?
                }
            }
        }
        match p.critical_gain {
            Some(0.0) => writeln!(
                f,
                "  critical gain: 0 (the infimum, not attained: the locus reaches the origin or the direction in which G(jw) runs off, so arbitrarily small gains meet it)"
            )?,
            Some(k) => writeln!(
                f,
                "  critical gain: {} (the smallest loop-gain multiplier at which kG meets the locus)",
                fmt_num(k)
            )?,
            None => writeln!(f, "  critical gain: none (no multiple of G meets the locus)")?,
        }
        writeln!(f, "  hunting range: {}", hunting_text(p))?;
        for w in &p.warnings {
            writeln!(f, "  warning: {w}")?;
        }
        Ok(())
    }
}
