//! `lure plant`: the linear part alone.

use crate::error::{Error, Result};
use crate::fmt::fmt_complex;
use crate::io::LoopFile;
use lure_lti::{Complex64, Crossings, Tf};
use std::fmt;

/// The plant's poles, zeros, right-half-plane count and real-axis crossings, with notes where
/// the data do not determine them accurately.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantReport {
    /// The plant.
    pub plant: Tf,
    /// Upper frequency of the crossing search, rad/s.
    pub max_frequency: f64,
    /// Poles.
    pub poles: Vec<Complex64>,
    /// Zeros.
    pub zeros: Vec<Complex64>,
    /// Error bound of each pole.
    pub pole_error_bounds: Vec<f64>,
    /// Error bound of each zero.
    pub zero_error_bounds: Vec<f64>,
    /// The crossings of the real axis by $G(j\omega)$, $0 < \omega \le$ `max_frequency`.
    pub crossings: Crossings,
    /// The number of right-half-plane poles, or why the data do not settle it.
    pub rhp_poles: std::result::Result<usize, String>,
    /// Why the poles are inaccurate, if they are.
    pub pole_note: Option<String>,
    /// Why the zeros are inaccurate, if they are.
    pub zero_note: Option<String>,
    /// Where $G(j\omega)$ is inaccurate (crossings there may be missing), if anywhere.
    pub crossing_note: Option<String>,
}

/// The frequency bound: `given` or the plant's default.
///
/// # Errors
/// A bound that is not a finite number > 0.
pub fn max_frequency(g: &Tf, given: Option<f64>) -> Result<f64> {
    match given {
        Some(w) if w.is_finite() && w > 0.0 => Ok(w),
        Some(w) => Err(Error::input(format!("--max-frequency must be a finite number > 0 (got {w})"))),
        None => g.default_max_frequency().map_err(Error::internal),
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

/// The plant report of a loop file (`max_frequency`: the crossing search's bound, default the
/// plant's own).
///
/// # Errors
/// A bad bound, too many crossings below it, or a failed computation.
pub fn plant(file: &LoopFile, max_frequency_given: Option<f64>) -> Result<PlantReport> {
    let g = &file.plant;
    let wmax = max_frequency(g, max_frequency_given)?;
    let internal = |e: lure_lti::LtiError| Error::internal(e);
    let poles = g.poles().map_err(internal)?;
    let zeros = g.zeros().map_err(internal)?;
    let pole_bounds = g.pole_error_bounds().map_err(internal)?;
    let zero_bounds = g.zero_error_bounds().map_err(internal)?;
    let all = g.real_axis_crossings(wmax).map_err(|e| match e {
        lure_lti::LtiError::TooManyCrossings { .. } => {
            Error::input(format!("--max-frequency: {e} (the default is {wmax:e} rad/s)"))
        }
        other => internal(other),
    })?;
    // The right-half-plane count, or why the data does not settle it.
    let rhp = match g.rhp_poles() {
        Ok(n) => Ok(n),
        Err(e @ lure_lti::LtiError::StabilityUndetermined { .. }) => Err(e.to_string()),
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
    Ok(PlantReport {
        plant: g.clone(),
        max_frequency: wmax,
        poles,
        zeros,
        pole_error_bounds: pole_bounds,
        zero_error_bounds: zero_bounds,
        crossings: all,
        rhp_poles: rhp,
        pole_note,
        zero_note,
        crossing_note,
    })
}

#[cfg(feature = "serde")]
impl PlantReport {
    /// The JSON object of `lure plant --json`.
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{complex, num, obj};
        use serde_json::Value;
        let crossings_json = |list: &[lure_lti::Crossing]| -> Result<Value> {
            Ok(Value::Array(
                list.iter()
                    .map(|c| {
                        Ok(obj(vec![
                            ("frequency", num(c.frequency, "a crossing frequency")?),
                            ("g", complex(c.g, "G at a crossing")?),
                        ]))
                    })
                    .collect::<Result<Vec<_>>>()?,
            ))
        };
        let roots_json = |list: &[Complex64], what: &str| -> Result<Value> {
            Ok(Value::Array(list.iter().map(|z| complex(*z, what)).collect::<Result<Vec<_>>>()?))
        };
        let g = &self.plant;
        let rhp_note = self.rhp_poles.as_ref().err();
        let notes: Vec<Value> =
            [self.pole_note.as_ref(), self.zero_note.as_ref(), rhp_note, self.crossing_note.as_ref()]
                .into_iter()
                .flatten()
                .map(|s| Value::from(s.as_str()))
                .collect();
        let bounds = |b: &[f64], what: &str| -> Result<Value> {
            Ok(Value::Array(b.iter().map(|r| num(*r, what)).collect::<Result<Vec<_>>>()?))
        };
        Ok(obj(vec![
            ("poles", roots_json(&self.poles, "a pole")?),
            ("zeros", roots_json(&self.zeros, "a zero")?),
            ("phase_crossovers", crossings_json(&self.crossings.negative_real())?),
            ("real_axis_crossings", crossings_json(&self.crossings.crossings)?),
            ("real_axis_degenerate", Value::Bool(self.crossings.degenerate)),
            ("delay", num(g.delay(), "the delay")?),
            ("rhp_poles", self.rhp_poles.as_ref().ok().map_or(Value::Null, |n| Value::from(*n))),
            ("max_frequency", num(self.max_frequency, "the frequency bound")?),
            ("form", Value::from(if g.factors().is_some() { "zpk" } else { "coefficients" })),
            ("pole_error_bounds", bounds(&self.pole_error_bounds, "a pole error bound")?),
            ("zero_error_bounds", bounds(&self.zero_error_bounds, "a zero error bound")?),
            ("poles_accurate", Value::Bool(self.pole_note.is_none())),
            ("zeros_accurate", Value::Bool(self.zero_note.is_none())),
            ("crossings_accurate", Value::Bool(self.crossing_note.is_none())),
            ("notes", Value::Array(notes)),
        ]))
    }
}

impl fmt::Display for PlantReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (g, poles, zeros, all, wmax) = (&self.plant, &self.poles, &self.zeros, &self.crossings, self.max_frequency);
        writeln!(
            f,
            "Plant G(s) of order {}{}",
            g.order(),
            if g.delay() > 0.0 { format!(" with dead time {} s", g.delay()) } else { String::new() }
        )?;
        let list = |v: &[Complex64]| {
            if v.is_empty() {
                "none".into()
            } else {
                v.iter().map(|z| fmt_complex(*z)).collect::<Vec<_>>().join(", ")
            }
        };
        writeln!(f, "  poles: {}", list(poles))?;
        if let Some(n) = &self.pole_note {
            writeln!(f, "    note: {n}")?;
        }
        writeln!(f, "  zeros: {}", list(zeros))?;
        if let Some(n) = &self.zero_note {
            writeln!(f, "    note: {n}")?;
        }
        match &self.rhp_poles {
            Ok(n) => writeln!(f, "  right-half-plane poles: {n}")?,
            Err(why) => writeln!(f, "  right-half-plane poles: undetermined ({why})")?,
        }
        if let Some(n) = &self.crossing_note {
            writeln!(f, "  note: {n}")?;
        }
        if all.degenerate {
            writeln!(f, "  Im G(jw) vanishes identically: G(jw) is real at every frequency (no isolated crossings).")?;
        } else if all.crossings.is_empty() {
            writeln!(f, "  G(jw) does not cross the real axis for 0 < w <= {wmax:.6} rad/s.")?;
        } else {
            writeln!(f, "  real-axis crossings (0 < w <= {wmax:.6} rad/s):")?;
            for c in &all.crossings {
                let tag = if c.g.re < 0.0 { "phase crossover" } else { "positive real axis" };
                writeln!(f, "    w = {:.9} rad/s   G = {:.9}   ({tag})", c.frequency, c.g.re)?;
            }
        }
        Ok(())
    }
}
