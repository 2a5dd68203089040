//! `lure simulate`: the closed loop's time response with event-exact switching.

use crate::error::{Error, Result};
use crate::fmt::sig;
use crate::io::LoopFile;
use crate::report::Figure;
use lure_sim::{simulate as run_loop, SimError, SimOptions, Tail, Trace};
use std::fmt;

/// Most samples a run may hold (t_end/dt, besides one per switching instant): 1 000 000
/// samples are 32 MB in memory and about 80 MB of JSON.
pub const MAX_SAMPLES: f64 = 1e6;

/// Most switching instants a run may cross (each is a sample too): about 3 s of work on
/// the machine of docs/PERFORMANCE.md; beyond it the run stops with "switch budget exhausted".
pub const MAX_SWITCHES: usize = 100_000;

/// The closed-loop response ($r = 0$) and what its last quarter shows.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulateReport {
    /// The element's kind name.
    pub kind: &'static str,
    /// The initial plant output (derivatives 0).
    pub y0: f64,
    /// The end time, s.
    pub t_end: f64,
    /// The samples.
    pub trace: Trace,
    /// The last quarter of the run.
    pub tail: Tail,
}

/// The response of a loop file's loop. Options not given (`None`) come from the file's
/// `[simulation]` table, then from the defaults (t_end 50, y0 0.1, dt t_end/2000).
///
/// # Errors
/// No element, an option out of range (naming `--t-end`, `--dt`, `--y0` or the file's field),
/// more than [`MAX_SAMPLES`] samples, or a failed run.
pub fn simulate(file: &LoopFile, t_end: Option<f64>, y0: Option<f64>, dt: Option<f64>) -> Result<SimulateReport> {
    let (g, defaults) = (&file.plant, file.simulation);
    let e = file.require_element("lure simulate")?;
    let (t_end_flag, dt_flag) = (if t_end.is_some() { "--t-end" } else { "simulation.t_end" }, dt.is_some());
    let t_end = t_end.or(defaults.t_end).unwrap_or(50.0);
    let y0 = y0.or(defaults.y0).unwrap_or(0.1);
    let dt_name = if dt_flag { "--dt" } else { "simulation.dt" };
    let dt = dt.or(defaults.dt);
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(Error::input(format!("{t_end_flag} must be a finite number > 0 (got {t_end})")));
    }
    if dt.is_none() && !(t_end / 2000.0).is_normal() {
        return Err(Error::input(format!(
            "{t_end_flag} = {t_end:e} is too small to sample: its default spacing t_end/2000 is not a normal number"
        )));
    }
    if let Some(d) = dt {
        if !(d.is_finite() && d > 0.0) {
            return Err(Error::input(format!("{dt_name} must be a finite number > 0 (got {d})")));
        }
        let samples = t_end / d;
        if samples > MAX_SAMPLES {
            return Err(Error::input(format!(
                "{dt_name}: t_end/dt = {samples:.3e} samples, more than the limit of {MAX_SAMPLES:.0e} (raise {dt_name} or lower the end time)"
            )));
        }
    }
    if !y0.is_finite() {
        return Err(Error::input(format!("--y0 must be finite (got {y0})")));
    }
    // A discontinuous element switches at least twice per period of the oscillation the loop
    // settles on: a horizon whose predicted stable cycle alone needs more switches than the
    // budget is refused before simulating (the prediction is the describing function's; when
    // there is none, the budget decides during the run).
    if e.is_discontinuous() {
        if let Ok(p) = lure_descfn::predict(g, e) {
            let fastest = p.limit_cycles.iter().filter(|c| c.stable).map(|c| c.frequency).fold(0.0f64, f64::max);
            let expected = 2.0 * t_end * fastest / (2.0 * std::f64::consts::PI);
            if fastest > 0.0 && expected > MAX_SWITCHES as f64 {
                let period = 2.0 * std::f64::consts::PI / fastest;
                return Err(Error::input(format!(
                    "{t_end_flag} = {t_end:e} s holds about {expected:.3e} switches of the predicted oscillation (period {period:.4e} s, two switches a period), more than the switch budget of {MAX_SWITCHES}: give at most {:.3e} s",
                    0.5 * MAX_SWITCHES as f64 * period
                )));
            }
        }
    }
    let opts = SimOptions { t_end, dt, y0, max_switches: MAX_SWITCHES, ..Default::default() };
    let trace = run_loop(g, e, &opts).map_err(|err| match err {
        SimError::InvalidOption { .. } | SimError::Plant(_) => Error::input(format!("simulate: {err}")),
        other => Error::internal(format!("simulate: {other}")),
    })?;
    let tail = trace.tail(0.25);
    Ok(SimulateReport { kind: e.kind().name(), y0, t_end, trace, tail })
}

/// The name of a [`Tail`] in the JSON report.
#[cfg(feature = "serde")]
fn tail_kind(t: &Tail) -> &'static str {
    match t {
        Tail::Constant { .. } => "constant",
        Tail::Monotone { .. } => "monotone",
        Tail::Short { .. } => "short",
        Tail::Oscillating { .. } if t.steady().is_some() => "steady",
        Tail::Oscillating { .. } => "changing",
    }
}

impl SimulateReport {
    /// The response figure (`e`, `u`, `y` against time).
    pub fn figure(&self) -> Figure {
        Figure::new("response.svg", &lure_plot::time_response(&self.trace))
    }

    /// The JSON object of `lure simulate --json`.
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    #[cfg(feature = "serde")]
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{arr, num, obj};
        use serde_json::Value;
        let (tr, tail) = (&self.trace, &self.tail);
        Ok(obj(vec![
            ("t", arr(&tr.t, "a time")?),
            ("e", arr(&tr.e, "e")?),
            ("u", arr(&tr.u, "u")?),
            ("y", arr(&tr.y, "y")?),
            ("switches", Value::from(tr.switches)),
            ("sliding_starts", arr(&tr.sliding_starts, "a sliding start")?),
            ("tail", Value::from(tail_kind(tail))),
            (
                "oscillation",
                match tail.steady() {
                    None => Value::Null,
                    Some(o) => obj(vec![
                        ("amplitude", num(o.amplitude, "oscillation amplitude")?),
                        ("frequency", num(o.frequency, "oscillation frequency")?),
                        ("mean", num(o.mean, "oscillation mean")?),
                    ]),
                },
            ),
        ]))
    }
}

impl fmt::Display for SimulateReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (tr, y0, t_end) = (&self.trace, self.y0, self.t_end);
        writeln!(f, "Closed-loop response of {} with r = 0, y(0) = {y0:?}, 0 <= t <= {t_end} s", self.kind)?;
        writeln!(f, "  {} samples, {} switching events", tr.t.len(), tr.switches)?;
        if !tr.sliding_starts.is_empty() {
            writeln!(
                f,
                "  sliding motion begins at t = {}",
                tr.sliding_starts.iter().map(|t| sig(*t, 9)).collect::<Vec<_>>().join(", ")
            )?;
        }
        match self.tail {
            tail @ Tail::Oscillating { oscillation: o, first, last } => {
                if tail.steady().is_some() {
                    writeln!(
                        f,
                        "  steady oscillation over the last quarter: amplitude {} (half peak-to-peak of e), frequency {} rad/s",
                        sig(o.amplitude, 6),
                        sig(o.frequency, 6)
                    )?;
                } else {
                    writeln!(
                        f,
                        "  the oscillation over the last quarter is not steady: half peak-to-peak of e {} in its first period, {} in its last ({}), frequency {} rad/s",
                        sig(first, 6),
                        sig(last, 6),
                        if last < first { "decaying" } else { "growing" },
                        sig(o.frequency, 6)
                    )?;
                }
            }
            Tail::Short { amplitude } => writeln!(
                f,
                "  e still varies over the last quarter (half peak-to-peak {}) but completes fewer than two periods there: lengthen --t-end to judge the oscillation",
                sig(amplitude, 6)
            )?,
            Tail::Monotone { from, to } => writeln!(
                f,
                "  no oscillation over the last quarter: e moves monotonically from {} to {}",
                sig(from, 9),
                sig(to, 9)
            )?,
            Tail::Constant { spread } => writeln!(
                f,
                "  no sustained oscillation over the last quarter of the run ({})",
                if spread == 0.0 {
                    "e is constant there".to_string()
                } else {
                    format!(
                        "e varies there by at most {:.1e} of its largest size",
                        spread / tr.e.iter().fold(0.0f64, |m, v| m.max(v.abs()))
                    )
                }
            )?,
        }
        if let (Some(t), Some(ev)) = (tr.t.last(), tr.e.last()) {
            writeln!(f, "  final: t = {}, e = {}", sig(*t, 6), sig(*ev, 9))?;
        }
        Ok(())
    }
}
