//! `lure design autotune`: relay-feedback autotuning (Åström–Hägglund): $K_u$ and $T_u$
//! estimated and exact, PID settings and their margins.

use super::{design_failure, fx, plant_text};
use crate::error::Result;
use crate::fmt::sig;
use crate::io::AutotuneFile;
use crate::report::Figure;
use lure_design::autotune::{autotune as run_autotune, Autotune};
#[cfg(feature = "serde")]
use lure_design::autotune::{Tuning, Ultimate};
use lure_plot::{lines, Series};
use std::fmt;

/// A relay experiment on a plant and the PID settings from it.
#[derive(Debug, Clone, PartialEq)]
pub struct AutotuneReport {
    /// The design.
    pub file: AutotuneFile,
    /// The experiment's results.
    pub result: Autotune,
}

/// Runs a relay autotuning experiment.
///
/// # Errors
/// A refused design or a failed run.
pub fn autotune(file: &AutotuneFile) -> Result<AutotuneReport> {
    let result = run_autotune(&file.plant, &file.test).map_err(|e| design_failure("autotune", e))?;
    Ok(AutotuneReport { file: file.clone(), result })
}

#[cfg(feature = "serde")]
fn ultimate_json(u: &Ultimate) -> Result<serde_json::Value> {
    use crate::report::json::{num, obj};
    Ok(obj(vec![
        ("gain", num(u.gain, "ultimate gain")?),
        ("frequency", num(u.frequency, "ultimate frequency")?),
        ("period", num(u.period, "ultimate period")?),
    ]))
}

#[cfg(feature = "serde")]
fn tunings_json(ts: &[Tuning]) -> Result<serde_json::Value> {
    use crate::report::json::{num, obj, opt_num};
    use serde_json::Value;
    let mut v = Vec::new();
    for t in ts {
        v.push(obj(vec![
            ("rule", Value::from(t.rule)),
            ("kp", num(t.kp, "kp")?),
            ("ti", opt_num(t.ti, "ti")?),
            ("td", opt_num(t.td, "td")?),
        ]));
    }
    Ok(Value::Array(v))
}

impl AutotuneReport {
    /// The figure `autotune.svg`: the experiment's first eight periods.
    pub fn figures(&self) -> Vec<Figure> {
        let r = &self.result;
        let mut out = Vec::new();
        // The first eight periods, thinned to about 4000 points.
        let end = r.trace.t.iter().position(|t| *t > 8.0 * r.period).unwrap_or(r.trace.t.len());
        let stride = (end / 4000).max(1);
        let keep: Vec<usize> =
            (0..end).filter(|i| i % stride == 0 || r.trace.input_jumps.contains(&r.trace.t[*i])).collect();
        let pick = |v: &[f64]| keep.iter().map(|&i| v[i]).collect::<Vec<f64>>();
        let (t, y, u) = (pick(&r.trace.t), pick(&r.trace.sigma), pick(&r.trace.u));
        let f = lines(
            "Relay-feedback experiment (first eight periods)",
            "t (s)",
            "signal",
            &[
                Series { label: "y".into(), x: &t, y: &y, dashed: false },
                Series { label: "u (at the plant)".into(), x: &t, y: &u, dashed: true },
            ],
        );
        out.push(Figure::new("autotune.svg", &f));
        out
    }

    /// The JSON object of `lure design autotune --json`.
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    #[cfg(feature = "serde")]
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{num, obj, opt_num};
        use serde_json::Value;
        let r = &self.result;
        Ok(obj(vec![
            ("amplitude", num(r.amplitude, "amplitude")?),
            ("period", num(r.period, "period")?),
            ("estimate", ultimate_json(&r.estimate)?),
            ("exact", r.exact.as_ref().map_or(Ok(Value::Null), ultimate_json)?),
            (
                "predicted",
                match r.predicted {
                    None => Value::Null,
                    Some((a, w)) => obj(vec![
                        ("amplitude", num(a, "predicted amplitude")?),
                        ("frequency", num(w, "predicted frequency")?),
                    ]),
                },
            ),
            ("gain_error", opt_num(r.gain_error, "gain error")?),
            ("period_error", opt_num(r.period_error, "period error")?),
            ("tunings", tunings_json(&r.tunings)?),
            (
                "margins",
                Value::Array(
                    r.margins
                        .iter()
                        .map(|m| {
                            Ok(obj(vec![
                                ("crossover", opt_num(m.crossover, "crossover")?),
                                ("phase_margin_deg", opt_num(m.phase_margin, "phase margin")?),
                                ("phase_crossover", opt_num(m.phase_crossover, "phase crossover")?),
                                ("gain_margin", opt_num(m.gain_margin, "gain margin")?),
                            ]))
                        })
                        .collect::<Result<Vec<_>>>()?,
                ),
            ),
            ("exact_tunings", tunings_json(&r.exact_tunings)?),
        ]))
    }
}

impl fmt::Display for AutotuneReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        macro_rules! writeln {
            ($($t:tt)*) => { std::writeln!($($t)*)? };
        }
        let (g, test, r) = (&self.file.plant, &self.file.test, &self.result);
        writeln!(
            f,
            "Relay autotuning of {} (relay output {}, hysteresis {})",
            plant_text(g),
            test.amplitude,
            test.hysteresis
        );
        if g.delay() > 0.0 {
            writeln!(
                f,
                "  dead time {} s (simulated exactly: each switch reaches the plant {} s later)",
                g.delay(),
                g.delay()
            );
        }
        writeln!(
            f,
            "  measured oscillation of y: amplitude a = {}, period T = {} s",
            sig(r.amplitude, 9),
            sig(r.period, 9)
        );
        writeln!(f,
        "  estimate (describing function of the relay): Ku = 4h/(pi sqrt(a^2 - eps^2)) = {}, Tu = {} s (wu = {} rad/s)",
        sig(r.estimate.gain, 6),
        sig(r.estimate.period, 6),
        sig(r.estimate.frequency, 6)
    );
        match r.exact {
        Some(u) => writeln!(f,
            "  exact (phase crossover of G): Ku = {}, Tu = {} s (wu = {} rad/s); estimate error {:+.2}% in Ku, {:+.2}% in Tu",
            sig(u.gain, 6),
            sig(u.period, 6),
            sig(u.frequency, 6),
            100.0 * r.gain_error.unwrap_or(0.0),
            100.0 * r.period_error.unwrap_or(0.0)
        ),
        None => writeln!(f, "  G has no phase crossover: there is no exact ultimate point to compare with"),
    }
        writeln!(f,
        "  {:<22} {:>9} {:>9} {:>9} {:>9} {:>7}   (settings from the estimate, margins on the true plant; settings from the exact point)",
        "rule", "Kp", "Ti", "Td", "PM (deg)", "GM"
    );
        for (k, t) in r.tunings.iter().enumerate() {
            let opt = |x: Option<f64>| x.map_or("-".to_string(), |v| fx(v, 4));
            let m = r.margins.get(k);
            let pm = m.and_then(|m| m.phase_margin).map_or("-".to_string(), |v| fx(v, 1));
            let gm = m.and_then(|m| m.gain_margin).map_or("-".to_string(), |v| fx(v, 2));
            let exact = r
                .exact_tunings
                .get(k)
                .map_or(String::new(), |e| format!("   ({}, {}, {})", fx(e.kp, 4), opt(e.ti), opt(e.td)));
            writeln!(
                f,
                "  {:<22} {:>9} {:>9} {:>9} {:>9} {:>7}{exact}",
                t.rule,
                fx(t.kp, 4),
                opt(t.ti),
                opt(t.td),
                pm,
                gm
            );
        }
        Ok(())
    }
}
