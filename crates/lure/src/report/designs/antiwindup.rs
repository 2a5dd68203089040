//! `lure design antiwindup`: a PI(D) step response through a saturated actuator, without
//! anti-windup, with clamping and with back-calculation.

use super::{design_failure, fx};
use crate::error::Result;
use crate::io::AntiwindupFile;
use crate::report::Figure;
use lure_design::antiwindup::{Experiment, StepResponse};
use lure_plot::{lines, Series};
use std::fmt;

/// The step responses of one controller through a saturated actuator, one per anti-windup rule.
#[derive(Debug, Clone, PartialEq)]
pub struct AntiwindupReport {
    /// The design.
    pub file: AntiwindupFile,
    /// One response per rule: none, clamping, back-calculation.
    pub runs: Vec<StepResponse>,
}

/// Runs an anti-windup comparison.
///
/// # Errors
/// A refused design or a failed run.
pub fn antiwindup(file: &AntiwindupFile) -> Result<AntiwindupReport> {
    let fail = |e| design_failure("antiwindup", e);
    let ex = Experiment::new(&file.plant, file.pid, file.limits, file.step, file.t_end).map_err(fail)?;
    let runs = ex.compare(file.tracking_time).map_err(fail)?;
    Ok(AntiwindupReport { file: file.clone(), runs })
}

impl AntiwindupReport {
    /// The figures: `antiwindup.svg` (outputs) and `antiwindup-u.svg` (actuator outputs).
    pub fn figures(&self) -> Vec<Figure> {
        let (runs, step, t_end) = (&self.runs, self.file.step, self.file.t_end);
        let mut out = Vec::new();
        let refl = [step, step];
        let tl = [0.0, t_end];
        let mut series: Vec<Series<'_>> = runs
            .iter()
            .map(|r| Series { label: format!("y, {}", r.rule.name()), x: &r.t, y: &r.y, dashed: false })
            .collect();
        series.push(Series { label: "r".into(), x: &tl, y: &refl, dashed: true });
        let f = lines("Saturated step response with and without anti-windup", "t (s)", "y", &series);
        out.push(Figure::new("antiwindup.svg", &f));
        let series: Vec<Series<'_>> = runs
            .iter()
            .map(|r| Series { label: format!("u, {}", r.rule.name()), x: &r.t, y: &r.u, dashed: false })
            .collect();
        let f = lines("Actuator output", "t (s)", "u", &series);
        out.push(Figure::new("antiwindup-u.svg", &f));
        out
    }

    /// The JSON object of `lure design antiwindup --json`.
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    #[cfg(feature = "serde")]
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{num, obj, opt_num};
        use serde_json::Value;
        let (runs, step) = (&self.runs, self.file.step);
        let mut rows = Vec::new();
        for r in runs.iter() {
            let m = &r.metrics;
            rows.push(obj(vec![
                ("rule", Value::from(r.rule.name())),
                (
                    "tracking_time",
                    match r.rule {
                        lure_design::antiwindup::AntiWindup::BackCalculation { tracking_time } => {
                            num(tracking_time, "tracking time")?
                        }
                        _ => Value::Null,
                    },
                ),
                ("overshoot_percent", num(m.overshoot_percent, "overshoot")?),
                ("peak_time", num(m.peak_time, "peak time")?),
                ("rise_time", opt_num(m.rise_time, "rise time")?),
                ("settling_time", opt_num(m.settling_time, "settling time")?),
                ("iae", num(m.iae, "IAE")?),
                ("saturated_fraction", num(m.saturated_fraction, "saturated fraction")?),
                ("max_integral", num(m.max_integral, "max integral")?),
            ]));
        }
        Ok(obj(vec![("step", num(step, "step")?), ("responses", Value::Array(rows))]))
    }
}

impl fmt::Display for AntiwindupReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        macro_rules! writeln {
            ($($t:tt)*) => { std::writeln!($($t)*)? };
        }
        let (runs, step, limits, pid) = (&self.runs, self.file.step, self.file.limits, self.file.pid);
        writeln!(
            f,
            "Step r = {step} through an actuator limited to [{}, {}], PI{} kp = {}, ti = {}{}",
            limits.0,
            limits.1,
            if pid.td > 0.0 { "D" } else { "" },
            pid.kp,
            pid.ti,
            if pid.td > 0.0 { format!(", td = {}, N = {}", pid.td, pid.n) } else { String::new() }
        );
        writeln!(
            f,
            "  {:<18} {:>10} {:>10} {:>10} {:>10} {:>10} {:>12}",
            "anti-windup", "overshoot", "peak t", "rise t", "settle 2%", "IAE", "max |I|"
        );
        for r in runs.iter() {
            let m = &r.metrics;
            let opt = |x: Option<f64>| x.map_or("-".to_string(), |v| fx(v, 3));
            let label = match r.rule {
                lure_design::antiwindup::AntiWindup::BackCalculation { tracking_time } => {
                    format!("back-calc Tt={}", fx(tracking_time, 3))
                }
                other => other.name().to_string(),
            };
            writeln!(
                f,
                "  {:<18} {:>9}% {:>10} {:>10} {:>10} {:>10} {:>12}",
                label,
                fx(m.overshoot_percent, 2),
                fx(m.peak_time, 3),
                opt(m.rise_time),
                opt(m.settling_time),
                fx(m.iae, 4),
                fx(m.max_integral, 4)
            );
        }
        Ok(())
    }
}
