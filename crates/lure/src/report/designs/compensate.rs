//! `lure design compensate`: the smallest gain, lag or lead change that stops a predicted
//! limit cycle, each verified by simulation.

use super::{design_failure, plant_text};
use crate::error::Result;
use crate::fmt::sig;
use crate::io::CompensateFile;
use crate::report::Figure;
#[cfg(feature = "serde")]
use lure_design::compensate::Candidate;
use lure_design::compensate::{compensate as run_compensate, compensated, Compensation};
use lure_design::DesignError;
use std::fmt;

/// The compensators that stop a loop's predicted hunting, and their verification.
#[derive(Debug, Clone, PartialEq)]
pub struct CompensateReport {
    /// The design.
    pub file: CompensateFile,
    /// The candidates (gain reduction, lag, lead) and the loop before compensation.
    pub result: Compensation,
}

/// Designs the compensators of a loop.
///
/// # Errors
/// A loop without predicted oscillation, a refused design or a failed computation.
pub fn compensate(file: &CompensateFile) -> Result<CompensateReport> {
    let c = run_compensate(&file.plant, &file.element, file.margin).map_err(|err| match err {
        DesignError::NoOscillation(m) => crate::Error::Input(format!("compensate: {m}")),
        other => design_failure("compensate", other),
    })?;
    Ok(CompensateReport { file: file.clone(), result: c })
}

#[cfg(feature = "serde")]
fn candidate_json(c: &Option<Candidate>) -> Result<serde_json::Value> {
    use crate::report::json::{num, obj, opt_num};
    use serde_json::Value;
    let Some(c) = c else { return Ok(Value::Null) };
    let (kind, params) = match c.compensator {
        lure_design::compensate::Compensator::Gain(k) => ("gain", obj(vec![("k", num(k, "gain")?)])),
        lure_design::compensate::Compensator::Lag { wz, wp } => {
            ("lag", obj(vec![("wz", num(wz, "zero")?), ("wp", num(wp, "pole")?)]))
        }
        lure_design::compensate::Compensator::Lead { wz, wp } => {
            ("lead", obj(vec![("wz", num(wz, "zero")?), ("wp", num(wp, "pole")?)]))
        }
    };
    Ok(obj(vec![
        ("kind", Value::from(kind)),
        ("parameters", params),
        ("description", Value::from(c.compensator.describe())),
        ("critical_gain", opt_num(c.critical_gain, "critical gain")?),
        ("meets_margin", Value::Bool(c.meets_margin)),
        ("remaining_cycles", Value::from(c.remaining_cycles)),
        (
            "verification",
            match c.verification {
                None => Value::Null,
                Some(v) => obj(vec![
                    ("final_amplitude", num(v.final_amplitude, "final amplitude")?),
                    ("hunting_stops", Value::Bool(v.hunting_stops)),
                    ("decaying", Value::Bool(v.decaying)),
                ]),
            },
        ),
    ]))
}

impl CompensateReport {
    /// The figure `compensate.svg`: the Nyquist plots of $G$ and of each $CG$ with the
    /// $-1/N(A)$ locus.
    ///
    /// # Errors
    /// A compensated plant that cannot be formed.
    pub fn figures(&self) -> Result<Vec<Figure>> {
        let (g, e, c) = (&self.file.plant, &self.file.element, &self.result);
        let mut out = Vec::new();
        let mut curves = Vec::new();
        for cand in [&c.gain, &c.lag, &c.lead].into_iter().flatten() {
            let cg = compensated(g, &cand.compensator).map_err(|e| design_failure("compensate", e))?;
            curves.push((format!("C G, {}", cand.compensator.describe()), cg));
        }
        let f = lure_plot::nyquist_compensated(g, e, &c.before, &curves);
        out.push(Figure::new("compensate.svg", &f));
        Ok(out)
    }

    /// The JSON object of `lure design compensate --json`.
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    #[cfg(feature = "serde")]
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{num, obj, opt_num};
        use serde_json::Value;
        let (c, margin) = (&self.result, self.file.margin);
        let hunt = c.before.limit_cycles.iter().filter(|l| l.stable).max_by(|a, b| a.amplitude.total_cmp(&b.amplitude));
        Ok(obj(vec![
            ("margin", num(margin, "margin")?),
            ("critical_gain", opt_num(c.before.critical_gain, "critical gain")?),
            (
                "hunting",
                match hunt {
                    None => Value::Null,
                    Some(l) => obj(vec![
                        ("amplitude", num(l.amplitude, "amplitude")?),
                        ("frequency", num(l.frequency, "frequency")?),
                    ]),
                },
            ),
            (
                "before_verification",
                match c.before_verification {
                    None => Value::Null,
                    Some(v) => obj(vec![
                        ("final_amplitude", num(v.final_amplitude, "final amplitude")?),
                        ("hunting_stops", Value::Bool(v.hunting_stops)),
                        ("decaying", Value::Bool(v.decaying)),
                    ]),
                },
            ),
            ("gain", candidate_json(&c.gain)?),
            ("lag", candidate_json(&c.lag)?),
            ("lead", candidate_json(&c.lead)?),
            ("notes", Value::Array(c.notes.iter().map(|n| Value::from(n.clone())).collect())),
        ]))
    }
}

impl fmt::Display for CompensateReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        macro_rules! writeln {
            ($($t:tt)*) => { std::writeln!($($t)*)? };
        }
        let (g, e, c, margin) = (&self.file.plant, &self.file.element, &self.result, self.file.margin);
        writeln!(f, "Describing-function compensation of {} with {} (margin {margin}: C G may be multiplied by {margin} without meeting -1/N)", plant_text(g), e.kind().name());
        if let Some(l) =
            c.before.limit_cycles.iter().filter(|l| l.stable).max_by(|a, b| a.amplitude.total_cmp(&b.amplitude))
        {
            writeln!(
                f,
                "  predicted hunting: A = {}, w = {} rad/s; critical gain {}",
                sig(l.amplitude, 6),
                sig(l.frequency, 6),
                c.before.critical_gain.map_or("none".into(), |k| sig(k, 6))
            );
        }
        if let Some(v) = c.before_verification {
            writeln!(
                f,
                "  simulated without compensation: oscillation amplitude {} at the end of the run",
                sig(v.final_amplitude, 6)
            );
        }
        let a0 = c.before.limit_cycles.iter().filter(|l| l.stable).fold(0.0f64, |m, l| m.max(l.amplitude));
        for (name, cand) in [("gain reduction", &c.gain), ("lag", &c.lag), ("lead", &c.lead)] {
            match cand {
                None => writeln!(f, "  {name}: none in the family meets the margin"),
                Some(cd) => {
                    let ver = match cd.verification {
                    Some(v) if v.hunting_stops && v.final_amplitude <= 1e-9 * a0 => {
                        "simulation: hunting stops (final amplitude below 1e-9 of the start, the simulation's resolution)"
                            .to_string()
                    }
                    Some(v) if v.hunting_stops => {
                        format!("simulation: hunting stops (final amplitude {:.3e})", v.final_amplitude)
                    }
                    Some(v) if v.decaying => format!(
                        "simulation: the hunting decays but is still at amplitude {} (above 1 % of the start) after 80 periods",
                        sig(v.final_amplitude, 6)
                    ),
                    Some(v) => format!(
                        "simulation: STILL HUNTS (final amplitude {}) despite the describing function",
                        sig(v.final_amplitude, 6)
                    ),
                    None => "not verified by simulation".into(),
                };
                    writeln!(
                        f,
                        "  {name}: {}; critical gain of C G {}; {}",
                        cd.compensator.describe(),
                        cd.critical_gain.map_or("none (never meets the locus)".into(), |k| sig(k, 6)),
                        ver
                    );
                }
            }
        }
        for n in &c.notes {
            writeln!(f, "  note: {n}");
        }
        Ok(())
    }
}
