//! `lure design schedule`: gain scheduling on the output's set point — the family of
//! equilibria, the local designs, the scheduled and the best fixed-gain loop on a large
//! transition, the frozen closed-loop poles and the slow-variation check.

use super::{design_failure, fx};
use crate::error::Result;
use crate::fmt::{fmt_sig, sig};
use crate::io::ScheduleFile;
use crate::report::Figure;
use lure_design::schedule::{schedule as run_schedule, Method, Run, ScheduleResult, SlowVerdict, SETTLING_BAND};
use lure_lti::Complex64;
use lure_plot::{lines, Series};
use std::fmt;

/// The chapter's warning, printed with every schedule.
pub const WARNING: &str =
    "no global guarantee: the design is checked only by linearisation at frozen operating points and by this simulation";

/// A gain schedule, its check by simulation and its slow-variation test.
#[derive(Debug, Clone)]
pub struct ScheduleReport {
    /// The design file.
    pub file: ScheduleFile,
    /// The design's results.
    pub result: ScheduleResult,
}

/// Designs and checks a gain schedule.
///
/// # Errors
/// A refused design (no operating point in the range, a local model the method cannot
/// handle) or a failed simulation.
pub fn schedule(file: &ScheduleFile) -> Result<ScheduleReport> {
    let f = &file.system;
    let result = run_schedule(&f.system, &f.window_sides, &file.schedule).map_err(|e| design_failure("schedule", e))?;
    Ok(ScheduleReport { file: file.clone(), result })
}

fn poles_text(p: &[Complex64]) -> String {
    let mut out = Vec::new();
    let mut k = 0;
    while k < p.len() {
        let z = p[k];
        if z.im != 0.0 && k + 1 < p.len() && p[k + 1] == z.conj() {
            out.push(format!("{} ± {}j", fmt_sig(z.re, 4), fmt_sig(z.im.abs(), 4)));
            k += 2;
        } else {
            out.push(fmt_sig(z.re, 4));
            k += 1;
        }
    }
    out.join(", ")
}

fn settling(t: Option<f64>) -> String {
    t.map_or("not settled by t_end".into(), |t| format!("{} s", sig(t, 2)))
}

impl ScheduleReport {
    /// The relative IAE improvement of scheduling over the best fixed design,
    /// $1 - \mathrm{IAE}_{sched}/\mathrm{IAE}_{fixed}$ (negative when the fixed design is better).
    pub fn iae_improvement(&self) -> f64 {
        1.0 - self.result.scheduled.iae / self.result.best_fixed_run.iae
    }

    /// The figures `schedule.svg` (y1 against time, scheduled and best fixed, with the set
    /// point) and `schedule-poles.svg` (the real parts of the frozen closed-loop poles along
    /// the family).
    pub fn figures(&self) -> Vec<Figure> {
        let r = &self.result;
        let s = &self.file.schedule;
        let sp: Vec<f64> = r.scheduled.t.iter().map(|_| s.to).collect();
        let best = r.points[r.best_fixed].sigma;
        let f = lines(
            &format!("Set-point step {} -> {}: scheduled and fixed gains", s.from, s.to),
            "t (s)",
            "y1",
            &[
                Series { label: "scheduled".into(), x: &r.scheduled.t, y: &r.scheduled.y, dashed: false },
                Series {
                    label: format!("fixed (gains of y1 = {})", fmt_sig(best, 4)),
                    x: &r.best_fixed_run.t,
                    y: &r.best_fixed_run.y,
                    dashed: false,
                },
                Series { label: "set point".into(), x: &r.scheduled.t, y: &sp, dashed: true },
            ],
        );
        let mut out = vec![Figure::new("schedule.svg", &f)];
        let sigma: Vec<f64> = r.frozen.iter().map(|p| p.sigma).collect();
        let m = r.frozen.first().map_or(0, |p| p.scheduled.len());
        let mut cols: Vec<(String, Vec<f64>, bool)> = Vec::new();
        for k in 0..m {
            cols.push((
                format!("scheduled, Re p{}", k + 1),
                r.frozen.iter().map(|p| p.scheduled[k].re).collect(),
                false,
            ));
        }
        for k in 0..m {
            cols.push((format!("fixed, Re p{}", k + 1), r.frozen.iter().map(|p| p.fixed[k].re).collect(), true));
        }
        let series: Vec<Series<'_>> =
            cols.iter().map(|(l, y, d)| Series { label: l.clone(), x: &sigma, y, dashed: *d }).collect();
        let g = lines("Frozen closed-loop poles along the family", "operating point y1*", "Re(pole) (1/s)", &series);
        out.push(Figure::new("schedule-poles.svg", &g));
        out
    }

    /// The JSON object of `lure design schedule --json`.
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    #[cfg(feature = "serde")]
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{arr, complex, num, obj, opt_num};
        use serde_json::Value;
        let r = &self.result;
        let s = &self.file.schedule;
        let cs = |p: &[Complex64], what: &str| -> Result<Value> {
            Ok(Value::Array(p.iter().map(|z| complex(*z, what)).collect::<Result<_>>()?))
        };
        let run = |run: &Run| -> Result<Value> {
            Ok(obj(vec![
                ("iae", num(run.iae, "IAE")?),
                ("ise", num(run.ise, "ISE")?),
                ("settling_time", opt_num(run.settling_time, "settling time")?),
                ("saturated_samples", Value::from(run.saturated_samples)),
            ]))
        };
        let method = match &s.method {
            Method::PiBandwidth { bandwidth } => {
                obj(vec![("name", "pi".into()), ("bandwidth", num(*bandwidth, "bandwidth")?)])
            }
            Method::PiPoles { wn, zeta } => {
                obj(vec![("name", "pi".into()), ("wn", num(*wn, "wn")?), ("zeta", num(*zeta, "zeta")?)])
            }
            Method::StateFeedback { poles } => {
                obj(vec![("name", "state_feedback".into()), ("poles", cs(poles, "pole")?)])
            }
        };
        let points = r
            .points
            .iter()
            .map(|p| {
                Ok(obj(vec![
                    ("sigma", num(p.sigma, "sigma")?),
                    ("x", arr(&p.x, "x*")?),
                    ("u", num(p.u, "u*")?),
                    ("open_loop_poles", cs(&p.open_loop_poles, "open-loop pole")?),
                    ("kp", num(p.gains.kp, "kp")?),
                    ("ki", num(p.gains.ki, "ki")?),
                    ("k", arr(&p.gains.k, "K")?),
                    ("closed_loop_poles", cs(&p.closed_loop_poles, "closed-loop pole")?),
                ]))
            })
            .collect::<Result<Vec<_>>>()?;
        let frozen = r
            .frozen
            .iter()
            .map(|p| {
                Ok(obj(vec![
                    ("sigma", num(p.sigma, "sigma")?),
                    ("scheduled", cs(&p.scheduled, "frozen pole")?),
                    ("fixed", cs(&p.fixed, "frozen pole")?),
                ]))
            })
            .collect::<Result<Vec<_>>>()?;
        let fixed = r
            .fixed
            .iter()
            .zip(&r.points)
            .map(|((iae, ise, t), p)| {
                Ok(obj(vec![
                    ("sigma", num(p.sigma, "sigma")?),
                    ("iae", num(*iae, "IAE")?),
                    ("ise", num(*ise, "ISE")?),
                    ("settling_time", opt_num(*t, "settling time")?),
                ]))
            })
            .collect::<Result<Vec<_>>>()?;
        let sv = &r.slow;
        let verdict = match sv.verdict {
            SlowVerdict::Slow => "slow",
            SlowVerdict::Fast => "fast",
            SlowVerdict::Unstable(_) => "unstable_frozen_loop",
        };
        Ok(obj(vec![
            ("scheduled_on", "measured output y1, clamped to the range".into()),
            ("range", arr(&[s.range.0, s.range.1], "range")?),
            ("method", method),
            ("u_min", opt_num(s.u_min, "u_min")?),
            ("u_max", opt_num(s.u_max, "u_max")?),
            ("points", Value::Array(points)),
            ("frozen", Value::Array(frozen)),
            ("from", num(s.from, "from")?),
            ("to", num(s.to, "to")?),
            ("t_end", num(s.t_end, "t_end")?),
            ("scheduled", run(&r.scheduled)?),
            ("best_fixed", {
                let mut v = run(&r.best_fixed_run)?;
                v["sigma"] = num(r.points[r.best_fixed].sigma, "sigma")?;
                v
            }),
            ("iae_improvement", num(self.iae_improvement(), "IAE improvement")?),
            ("fixed", Value::Array(fixed)),
            (
                "slow_variation",
                obj(vec![
                    ("max_rate", num(sv.max_rate, "max rate")?),
                    ("max_rate_time", num(sv.max_rate_time, "time")?),
                    ("max_rate_sigma", num(sv.max_rate_sigma, "sigma")?),
                    ("bandwidth_at_max_rate", num(sv.bandwidth_at_max_rate, "bandwidth")?),
                    ("min_bandwidth", num(sv.min_bandwidth, "bandwidth")?),
                    ("max_p_dot", opt_num(sv.max_p_dot, "max ||dP/dt||")?),
                    ("max_p_dot_time", num(sv.max_p_dot_time, "time")?),
                    ("verdict", verdict.into()),
                ]),
            ),
            ("warning", WARNING.into()),
        ]))
    }
}

impl fmt::Display for ScheduleReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        macro_rules! writeln {
            ($($t:tt)*) => { std::writeln!($($t)*)? };
        }
        let (s, r, sys) = (&self.file.schedule, &self.result, &self.file.system);
        writeln!(
            f,
            "Gain scheduling of y1 = {} over set points [{}, {}] ({} operating points)",
            sys.outputs[0], s.range.0, s.range.1, s.points
        );
        let eqs: Vec<String> = sys.states.iter().enumerate().map(|(i, e)| format!("x{}' = {e}", i + 1)).collect();
        let params: Vec<String> = sys.parameters.iter().map(|(k, v)| format!("{k} = {v}")).collect();
        writeln!(
            f,
            "  plant: {}{}",
            eqs.join(", "),
            if params.is_empty() { String::new() } else { format!(" ({})", params.join(", ")) }
        );
        let method = match &s.method {
            Method::PiBandwidth { bandwidth } => format!(
                "pi, bandwidth wc = {bandwidth} rad/s (the PI zero cancels the local pole: local loop wc/(s + wc))"
            ),
            Method::PiPoles { wn, zeta } => {
                format!("pi, local closed loop s^2 + 2 zeta wn s + wn^2 with wn = {wn} rad/s, zeta = {zeta}")
            }
            Method::StateFeedback { poles } => {
                format!("state_feedback with integral action (Ackermann), poles {}", poles_text(poles))
            }
        };
        writeln!(f, "  local design: {method}");
        if matches!(s.method, Method::StateFeedback { .. }) {
            writeln!(f, "  gains scheduled on the measured output y1 (clamped to the range), the equilibrium (x*, u*) on the set point; both interpolated linearly between operating points");
        } else {
            writeln!(f, "  scheduled on the measured output y1 (clamped to the range); gains interpolated linearly between operating points");
        }
        let sat_run = |run: &Run| {
            if run.saturated_samples > 0 {
                format!(", actuator saturated on {} of {} samples", run.saturated_samples, run.t.len())
            } else {
                String::new()
            }
        };
        match (s.u_min, s.u_max) {
            (None, None) => writeln!(f, "  actuator: no limits"),
            (lo, hi) => writeln!(
                f,
                "  actuator: u1 saturated to [{}, {}], the integrator clamped while saturated (saturated on {} of {} samples of the scheduled run, {} of the best fixed run)",
                lo.map_or("-inf".into(), |v| v.to_string()),
                hi.map_or("inf".into(), |v| v.to_string()),
                r.scheduled.saturated_samples,
                r.scheduled.t.len(),
                r.best_fixed_run.saturated_samples
            ),
        }
        writeln!(
            f,
            "  operating points (equilibria f(x*, u*) = 0, y1 = set point, by Newton; local model by linearisation):"
        );
        let n = sys.states();
        let gain_head = if matches!(s.method, Method::StateFeedback { .. }) { "K, ki" } else { "kp, ki" };
        writeln!(
            f,
            "    {:>10} {:>22} {:>10}   {:<26} {:<24} closed-loop poles",
            "y1*", "x*", "u1*", "open-loop poles", gain_head
        );
        for p in &r.points {
            let x: Vec<String> = p.x.iter().map(|v| fmt_sig(*v, 6)).collect();
            let gains = if n > 0 && !p.gains.k.is_empty() {
                let k: Vec<String> = p.gains.k.iter().map(|v| fmt_sig(*v, 4)).collect();
                format!("[{}], {}", k.join(", "), fmt_sig(p.gains.ki, 4))
            } else {
                format!("{}, {}", fmt_sig(p.gains.kp, 5), fmt_sig(p.gains.ki, 5))
            };
            writeln!(
                f,
                "    {:>10} {:>22} {:>10}   {:<26} {:<24} {}",
                fmt_sig(p.sigma, 6),
                x.join(", "),
                fmt_sig(p.u, 6),
                poles_text(&p.open_loop_poles),
                gains,
                poles_text(&p.closed_loop_poles)
            );
        }
        let best = r.points[r.best_fixed].sigma;
        writeln!(
            f,
            "  frozen closed-loop poles at the operating points and midway (scheduled: interpolated gains; fixed: the gains of y1* = {}):",
            fmt_sig(best, 6)
        );
        for p in &r.frozen {
            writeln!(
                f,
                "    y1 = {:>10}   scheduled {:<34} fixed {}",
                fmt_sig(p.sigma, 6),
                poles_text(&p.scheduled),
                poles_text(&p.fixed)
            );
        }
        writeln!(
            f,
            "  transition: set point {} -> {} at t = 0 from rest, simulated to t = {} s",
            s.from, s.to, s.t_end
        );
        let line = |run: &Run| {
            format!(
                "IAE = {}, ISE = {}, settles ({} % band) at {}{}",
                fx(run.iae, 6),
                fx(run.ise, 6),
                100.0 * SETTLING_BAND,
                settling(run.settling_time),
                sat_run(run)
            )
        };
        writeln!(f, "    scheduled gains: {}", line(&r.scheduled));
        writeln!(f, "    best fixed gains (those of y1* = {}): {}", fmt_sig(best, 4), line(&r.best_fixed_run));
        let all: Vec<String> = r
            .fixed
            .iter()
            .zip(&r.points)
            .map(|((iae, _, _), p)| format!("{}: {}", fmt_sig(p.sigma, 4), fx(*iae, 4)))
            .collect();
        writeln!(f, "    IAE with the fixed gains of each operating point (the best is the least): {}", all.join(", "));
        let gain = self.iae_improvement();
        if gain > 0.0 {
            writeln!(
                f,
                "    gain scheduling lowers the IAE by {:.2} % from the best fixed-gain design's",
                100.0 * gain
            );
        } else {
            writeln!(
                f,
                "    gain scheduling does not beat the best fixed-gain design here: its IAE is {:.2} % higher",
                -100.0 * gain / (1.0 - gain)
            );
        }
        let sv = &r.slow;
        writeln!(
            f,
            "  slow variation: max |dy1/dt| = {} at t = {} s (y1 = {}); slowest frozen closed-loop pole there |p| = {} 1/s (least over the range {} 1/s)",
            fmt_sig(sv.max_rate, 4),
            sig(sv.max_rate_time, 2),
            fmt_sig(sv.max_rate_sigma, 4),
            fmt_sig(sv.bandwidth_at_max_rate, 4),
            fmt_sig(sv.min_bandwidth, 4)
        );
        match (&sv.verdict, sv.max_p_dot) {
            (SlowVerdict::Slow, Some(p)) => writeln!(
                f,
                "    frozen-time Lyapunov test (P A_cl + A_cl' P = -I): max ||dP/dt|| = {} < 1 at t = {} s: slow enough, the linearised loop is stable along this run",
                fmt_sig(p, 4),
                sig(sv.max_p_dot_time, 2)
            ),
            (SlowVerdict::Fast, Some(p)) => writeln!(
                f,
                "    frozen-time Lyapunov test (P A_cl + A_cl' P = -I): max ||dP/dt|| = {} >= 1 at t = {} s: too fast for the frozen-time argument (only the simulation speaks for this run)",
                fmt_sig(p, 4),
                sig(sv.max_p_dot_time, 2)
            ),
            (SlowVerdict::Unstable(sigma), _) => writeln!(
                f,
                "    frozen-time Lyapunov test not possible: the frozen scheduled loop is not stable at y1 = {}",
                fmt_sig(*sigma, 6)
            ),
            _ => writeln!(f, "    frozen-time Lyapunov test not possible"),
        }
        writeln!(f, "  {WARNING}");
        Ok(())
    }
}
