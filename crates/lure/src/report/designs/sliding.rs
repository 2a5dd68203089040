//! `lure design sliding`: sliding-mode control $u = -M\\,\mathrm{sgn}(s)$ (or
//! $\mathrm{sat}(s/\phi)$) of a plant $b_0/P(s)$.

use super::{design_failure, plant_text};
use crate::error::Result;
use crate::fmt::sig;
use crate::io::SlidingFile;
use crate::report::Figure;
use lure_design::sliding::{SlidingOptions, SlidingReport as Run};
use lure_design::DesignError;
use lure_plot::{lines, Series};
use lure_sim::{SimError, Tail};
use std::fmt;

/// Why a sliding-mode run stopped before its end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SlidingStop {
    /// The switching instants accumulate near `time` (Zeno behaviour).
    Zeno {
        /// Where they accumulate, s.
        time: f64,
        /// How many switches the geometric shrinking was seen over.
        count: usize,
    },
    /// The relay switched more than `max_switches` times before `time`.
    SwitchBudget {
        /// The budget.
        max_switches: usize,
        /// The time reached, s.
        time: f64,
    },
}

/// A sliding-mode design run: reaching, sliding, chattering — or why the run had to stop.
#[derive(Debug, Clone)]
pub enum SlidingReport {
    /// The run reached its end.
    Ran {
        /// The design.
        file: Box<SlidingFile>,
        /// What the run shows.
        run: Box<Run>,
    },
    /// The run stopped (switches accumulating, or the switch budget spent): what happened, and
    /// why the relay cannot settle, from checked facts.
    Stopped {
        /// The design.
        file: Box<SlidingFile>,
        /// What stopped the run.
        stop: SlidingStop,
        /// What happened and why, in one sentence.
        note: String,
    },
}

/// Runs a sliding-mode design.
///
/// # Errors
/// A refused design or a failed run (other than the stops of [`SlidingReport::Stopped`]).
pub fn sliding(file: &SlidingFile) -> Result<SlidingReport> {
    let sm = &file.mode;
    let fail = |e| design_failure("sliding", e);
    let dfun = file.disturbance.as_ref().map(|f| move |tt: f64| f.eval(&[tt]));
    let dref: Option<&dyn Fn(f64) -> f64> = dfun.as_ref().map(|f| f as &dyn Fn(f64) -> f64);
    let t_end = file.t_end;
    let opts = SlidingOptions { x0: file.x0.clone(), t_end, dt: None, disturbance: dref };
    let (stop, head) = match sm.simulate(&opts) {
        Ok(run) => return Ok(SlidingReport::Ran { file: Box::new(file.clone()), run: Box::new(run) }),
        Err(DesignError::Sim(SimError::Zeno { time, count, .. })) => (
            SlidingStop::Zeno { time, count },
            format!(
                "the switching instants accumulate near t = {} (the intervals between the last {count} switches shrink geometrically): Zeno behaviour",
                sig(time, 9)
            ),
        ),
        Err(DesignError::Sim(SimError::TooManySwitches { max_switches, time })) => (
            SlidingStop::SwitchBudget { max_switches, time },
            format!(
                "switch budget exhausted: the relay switched more than {max_switches} times before t = {} (of {t_end} s)",
                sig(time, 9)
            ),
        ),
        Err(e) => return Err(fail(e)),
    };
    let sl = sm.switching_loop().map_err(fail)?;
    let predicted = sm.predicted_chattering().map_err(fail)?;
    let why = if sl.is_rational() && sl.relative_degree() == 2 && predicted.is_none() {
        "the loop from u to s has relative degree two and the describing function predicts no chattering cycle, so the relay's switching frequency keeps rising as the oscillation shrinks; add a boundary layer or model the actuator more completely"
    } else {
        "the relay does not settle into a chattering cycle the run can follow"
    };
    Ok(SlidingReport::Stopped { file: Box::new(file.clone()), stop, note: format!("{head}; {why}") })
}

/// A vector with each entry as [`sig`] writes it.
fn vec_text(v: &[f64], decimals: usize) -> String {
    format!("[{}]", v.iter().map(|x| sig(*x, decimals)).collect::<Vec<_>>().join(", "))
}

impl SlidingReport {
    /// The figures of a run that reached its end: `sliding-time.svg` ($s$, $y$, $u$ against
    /// time) and, for plants of order two or more, `sliding-phase.svg`.
    pub fn figures(&self) -> Vec<Figure> {
        let SlidingReport::Ran { file, run: r } = self else { return Vec::new() };
        let (sm, n) = (&file.mode, file.plant.order());
        let mut out = Vec::new();
        let y: Vec<f64> = r.trace.x.iter().map(|x| x[0]).collect();
        let f = lines(
            "Sliding-mode control: s, y and u against time",
            "t (s)",
            "signal",
            &[
                Series { label: "s".into(), x: &r.trace.t, y: &r.trace.sigma, dashed: false },
                Series { label: "y".into(), x: &r.trace.t, y: &y, dashed: false },
                Series { label: "u (applied)".into(), x: &r.trace.t, y: &r.trace.u, dashed: true },
            ],
        );
        out.push(Figure::new("sliding-time.svg", &f));
        if n >= 2 {
            let yd: Vec<f64> = r.trace.x.iter().map(|x| x[1]).collect();
            let c = sm.surface.coefficients();
            let mut series = vec![Series { label: "trajectory".into(), x: &y, y: &yd, dashed: false }];
            // The surface line y' = -(c0/c1) y (second order).
            let (lo, hi) = y.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| (a.0.min(*v), a.1.max(*v)));
            let sx = [lo, hi];
            let sy: Vec<f64> = sx.iter().map(|v| -c[0] / c[1] * v).collect();
            if n == 2 {
                series.push(Series { label: "s = 0".into(), x: &sx, y: &sy, dashed: true });
            }
            let f = lines("Sliding-mode control: phase plane", "y", "y'", &series);
            out.push(Figure::new("sliding-phase.svg", &f));
        }
        out
    }

    /// The JSON object of `lure design sliding --json`.
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    #[cfg(feature = "serde")]
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{arr, num, obj, opt_num};
        use serde_json::Value;
        let (file, r) = match self {
            SlidingReport::Ran { file, run } => (file, run),
            SlidingReport::Stopped { stop, note, .. } => {
                let (key, fields) = match *stop {
                    SlidingStop::Zeno { time, .. } => ("zeno", vec![("time", num(time, "Zeno time")?)]),
                    SlidingStop::SwitchBudget { max_switches, time } => (
                        "switch_budget",
                        vec![("max_switches", Value::from(max_switches)), ("time", num(time, "budget time")?)],
                    ),
                };
                return Ok(obj(vec![(key, obj(fields)), ("note", Value::from(note.as_str()))]));
            }
        };
        let sm = &file.mode;
        let ch = match &r.chattering {
            None => Value::Null,
            Some(c) => obj(vec![
                ("amplitude_s", num(c.amplitude_s, "chattering amplitude")?),
                ("amplitude_y", num(c.amplitude_y, "chattering amplitude")?),
                ("frequency", num(c.frequency, "chattering frequency")?),
                (
                    "predicted",
                    match c.predicted {
                        None => Value::Null,
                        Some((a, w)) => obj(vec![
                            ("amplitude_s", num(a, "predicted amplitude")?),
                            ("frequency", num(w, "predicted frequency")?),
                        ]),
                    },
                ),
            ]),
        };
        Ok(obj(vec![
            ("surface", Value::from(sm.surface.description.clone())),
            ("coefficients", arr(sm.surface.coefficients(), "a surface coefficient")?),
            ("time_constants", arr(&r.time_constants, "a time constant")?),
            ("s0", num(r.s0, "s0")?),
            ("reaching_time", opt_num(r.reaching_time, "reaching time")?),
            ("reaching_point", r.reaching_point.as_deref().map_or(Ok(Value::Null), |p| arr(p, "reaching point"))?),
            ("eta", opt_num(r.eta, "eta")?),
            ("sliding_start", opt_num(r.sliding_start, "sliding start")?),
            ("sliding_deviation", opt_num(r.sliding_deviation, "sliding deviation")?),
            ("sliding_deviation_abs", opt_num(r.sliding_deviation_abs, "sliding deviation")?),
            ("deviation_scale", opt_num(r.deviation_scale, "deviation scale")?),
            ("equivalent_control_margin", opt_num(r.equivalent_control_margin, "margin")?),
            ("max_s_after_reaching", opt_num(r.max_s_after_reaching, "max s")?),
            ("layer_output_bound", opt_num(r.layer_output_bound, "layer bound")?),
            ("chattering", ch),
            ("stays_in_stable_layer", r.stays_in_stable_layer.map_or(Value::Null, Value::Bool)),
            ("switches", Value::from(r.trace.switch_times.len())),
            ("final_abs_y", num(r.final_abs_y, "final y")?),
        ]))
    }
}

impl fmt::Display for SlidingReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        macro_rules! writeln {
            ($($t:tt)*) => { std::writeln!($($t)*)? };
        }
        let (file, r) = match self {
            SlidingReport::Ran { file, run } => (file, run),
            SlidingReport::Stopped { file, note, .. } => {
                writeln!(f, "Sliding-mode control of {} ({})", plant_text(&file.plant), file.mode.surface.description);
                writeln!(f, "  {note}");
                return Ok(());
            }
        };
        let (g, sm, amplitude, phi, actuator, x0, t_end, dist) = (
            &file.plant,
            &file.mode,
            file.amplitude,
            file.boundary_layer,
            file.actuator,
            &file.x0,
            file.t_end,
            &file.disturbance,
        );
        writeln!(f, "Sliding-mode control of {} ({})", plant_text(g), sm.surface.description);
        let tcs: Vec<String> = r.time_constants.iter().map(|t| sig(*t, 6)).collect();
        writeln!(
            f,
            "  motion on s = 0: time constants {} s (independent of the plant and of matched disturbances)",
            tcs.join(", ")
        );
        writeln!(
            f,
            "  control: u = -{amplitude} {}{}",
            match phi {
                Some(p) => format!("sat(s/{p})"),
                None => "sgn(s)".into(),
            },
            match (actuator.delay > 0.0, actuator.states()) {
                (false, 0) => String::new(),
                (true, 0) => format!(" through an actuator delay of {} s", actuator.delay),
                (d, q) => format!(
                    " through an actuator 1/({} s + 1)^{q}{}",
                    actuator.lag,
                    if d { format!(" with delay {} s", actuator.delay) } else { String::new() }
                ),
            }
        );
        writeln!(f, "  x(0) = {x0:?}, s(0) = {}", sig(r.s0, 6));
        match (r.reaching_time, &r.reaching_point) {
            (Some(t), Some(p)) => {
                let what = if phi.is_some() { "enters the layer |s| <= phi" } else { "reaches s = 0" };
                writeln!(f, "  reaching: {what} at t = {}, x = {}", sig(t, 9), vec_text(p, 9));
                if let Some(eta) = r.eta {
                    if eta > 0.0 {
                        writeln!(f,
                        "  reaching condition s s' <= -eta |s| holds along the reaching phase with eta = {} (bound |s0|/eta = {} s)",
                        sig(eta, 6),
                        sig(r.s0.abs() / eta, 6)
                    );
                    } else {
                        writeln!(f,
                        "  reaching condition s s' <= -eta |s| fails somewhere on the reaching phase (min -s' sgn s = {})",
                        sig(eta, 6)
                    );
                    }
                }
            }
            _ => writeln!(f, "  the state does not reach the surface within {t_end} s"),
        }
        match (r.sliding_start, r.sliding_deviation_abs) {
            (Some(ts), Some(abs)) => {
                let rel = match (r.sliding_deviation, r.deviation_scale) {
                    (Some(d), Some(sc)) => {
                        format!("{d:.3e} relative to the largest state size up to then, {}", sig(sc, 6))
                    }
                    _ => "the motion is at rest throughout".to_string(),
                };
                let margin = r
                    .equivalent_control_margin
                    .map_or(String::new(), |m| format!("; equivalent-control margin {}", sig(m, 6)));
                writeln!(
                    f,
                    "  sliding from t = {}; largest deviation from the surface dynamics {abs:.3e} ({rel}){margin}",
                    sig(ts, 9)
                );
            }
            _ if phi.is_none() => writeln!(f, "  no ideal sliding motion"),
            _ => {}
        }
        if let (Some(ms), Some(phi)) = (r.max_s_after_reaching, phi) {
            writeln!(f, "  after reaching: max |s| = {} (layer phi = {phi})", sig(ms, 6));
            if let Some(b) = r.layer_output_bound {
                writeln!(f, "  so |y| is bounded by phi*||h||_1 = {} once inside the layer", sig(b, 6));
            }
        }
        match (&r.chattering, r.last_quarter) {
        (Some(c), _) => {
            writeln!(f,
                "  chattering: |s| amplitude {}, |y| amplitude {}, frequency {} rad/s",
                sig(c.amplitude_s, 6),
                sig(c.amplitude_y, 6),
                sig(c.frequency, 6)
            );
            if let Some((a, w)) = c.predicted {
                writeln!(f, "  describing-function prediction: |s| amplitude {}, frequency {} rad/s", sig(a, 6), sig(w, 6));
            }
        }
        (None, tail) if r.stays_in_stable_layer == Some(true) => writeln!(f,
            "  no chattering: after reaching, |s| <= phi to the end, where the loop is linear with its poles in the left half-plane{}",
            match tail {
                Tail::Constant { .. } | Tail::Monotone { .. } => String::new(),
                Tail::Short { amplitude } | Tail::Oscillating { oscillation: lure_sim::Oscillation { amplitude, .. }, .. } =>
                    format!(
                        " (what s still does there, half peak-to-peak {} over the last quarter, is {})",
                        sig(amplitude, 6),
                        if dist.is_some() { "the response to the disturbance" } else { "a decaying transient" }
                    ),
            }
        ),
        (None, Tail::Oscillating { first, last, oscillation }) if !r.ends_sliding => writeln!(f,
            "  s oscillates over the last quarter but not steadily: half peak-to-peak {} in its first period, {} in its last, frequency {} rad/s",
            sig(first, 6),
            sig(last, 6),
            sig(oscillation.frequency, 6)
        ),
        (None, Tail::Short { amplitude }) if !r.ends_sliding => writeln!(f,
            "  s still varies over the last quarter (half peak-to-peak {}) but completes fewer than two periods there: lengthen t_end to judge the chattering",
            sig(amplitude, 6)
        ),
        _ => writeln!(f, "  no chattering over the last quarter of the run"),
    }
        writeln!(f, "  {} switches; |y({t_end})| = {:.3e}", r.trace.switch_times.len(), r.final_abs_y);
        Ok(())
    }
}
