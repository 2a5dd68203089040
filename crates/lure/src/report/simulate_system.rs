//! `lure simulate SYSTEM.toml --x0 ...`: the time response of an $n$-state (or planar) system
//! file, event-exact at every `sgn`, `abs` and `sat` switch.

use crate::error::{Error, Result};
use crate::fmt::sig;
use crate::io::AnySystem;
use crate::report::Figure;
use lure_system::simulate::{Ending, SimulationOptions, Trajectory};
use lure_system::{System, SystemError};
use std::fmt;

/// Most numbers a run may hold: (samples) × (1 + states + outputs) ≤ 4 000 000, i.e. 32 MB
/// in memory and about 80 MB of JSON (800 000 samples of a 3-state system with one output).
pub const MAX_SYSTEM_VALUES: f64 = 4e6;

/// Most integration steps of one run: 0.6 s of CPU for the Lorenz system on the machine of
/// docs/PERFORMANCE.md; beyond it the run stops and says so.
pub const MAX_SYSTEM_STEPS: usize = 1_000_000;

/// The response of a system file from $x_0$ with the inputs at their nominal values.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulateSystemReport {
    /// $\dot x_k$ as written.
    pub states: Vec<String>,
    /// The initial state.
    pub x0: Vec<f64>,
    /// The nominal inputs held during the run.
    pub inputs: Vec<f64>,
    /// The end time, s.
    pub t_end: f64,
    /// The sampling interval, s.
    pub dt: f64,
    /// The samples, switches and ending.
    pub trajectory: Trajectory,
}

/// The values of `--x0 X1,X2,...` for a system with `n` states.
///
/// ```
/// assert_eq!(lure::initial_state("1, -2.5,0", 3)?, vec![1.0, -2.5, 0.0]);
/// assert_eq!(lure::initial_state("1,2", 3).unwrap_err().to_string(), "--x0: 2 values given, the system has 3 states (x1 ... x3)");
/// # Ok::<(), lure::Error>(())
/// ```
///
/// # Errors
/// [`Error::Input`] naming `--x0`: a value that is not a number or not finite, a count other
/// than `n`.
pub fn initial_state(text: &str, n: usize) -> Result<Vec<f64>> {
    let names = if n == 1 { "x1".to_string() } else { format!("x1 ... x{n}") };
    let mut x = Vec::new();
    for (i, v) in text.split(',').enumerate() {
        let v = v.trim();
        let value: f64 =
            v.parse().map_err(|_| Error::input(format!("--x0: `{v}` (value {}) is not a number", i + 1)))?;
        if !value.is_finite() {
            return Err(Error::input(format!("--x0: value {} ({v}) is not finite", i + 1)));
        }
        x.push(value);
    }
    if x.len() != n {
        return Err(Error::input(format!(
            "--x0: {} value{} given, the system has {n} state{} ({names})",
            x.len(),
            if x.len() == 1 { "" } else { "s" },
            if n == 1 { "" } else { "s" }
        )));
    }
    Ok(x)
}

/// The response of a system file's system from `x0` (the text of `--x0`) on
/// $0 \le t \le t_{end}$ (default 50 s), sampled every `dt` (default $t_{end}/2000$), the
/// inputs at their nominal values.
///
/// ```
/// let f = lure::io::AnySystem::States(Box::new(lure::io::state_system_text(
///     "[system]\nx1 = \"-sat(x1)\"\n", "s.toml")?));
/// let r = lure::simulate_system(&f, "3", Some(5.0), Some(0.5))?;
/// assert_eq!(r.trajectory.switches, 1); // x1 = 1 at t = 2
/// assert!((r.trajectory.switch_times[0] - 2.0).abs() < 1e-10);
/// # Ok::<(), lure::Error>(())
/// ```
///
/// # Errors
/// `--x0`, `--t-end` or `--dt` out of range (naming the flag), more than
/// [`MAX_SYSTEM_VALUES`] numbers to hold, a failed integration (input: the field is not finite
/// on the way, or the solution diverges).
pub fn simulate_system(
    file: &AnySystem,
    x0: &str,
    t_end: Option<f64>,
    dt: Option<f64>,
) -> Result<SimulateSystemReport> {
    let planar;
    let (system, states): (&System, Vec<String>) = match file {
        AnySystem::States(f) => (&f.system, f.states.clone()),
        AnySystem::Planar(f) => {
            planar =
                System::parse(&[f.x1.as_str(), f.x2.as_str()]).map_err(|e| Error::input(format!("system: {e}")))?;
            (&planar, vec![f.x1.clone(), f.x2.clone()])
        }
    };
    let n = system.states();
    let x0 = initial_state(x0, n)?;
    let t_end_given = t_end.is_some();
    let t_end = t_end.unwrap_or(50.0);
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(Error::input(format!("--t-end must be a finite number > 0 (got {t_end})")));
    }
    let dt_name = if dt.is_some() || !t_end_given { "--dt" } else { "--t-end" };
    let dt = dt.unwrap_or(t_end / 2000.0);
    if !(dt.is_finite() && dt > 0.0 && dt.is_normal()) {
        return Err(Error::input(format!("{dt_name}: the sampling interval must be a finite number > 0 (got {dt:e})")));
    }
    let per_sample = (1 + n + system.outputs()) as f64;
    let values = (t_end / dt + 1.0) * per_sample;
    if values > MAX_SYSTEM_VALUES {
        return Err(Error::input(format!(
            "{dt_name}: t_end/dt = {:.3e} samples of {per_sample} numbers each, more than the limit of {MAX_SYSTEM_VALUES:.0e} numbers (raise --dt or lower --t-end)",
            t_end / dt
        )));
    }
    let opts = SimulationOptions {
        t_end,
        dt,
        max_switches: crate::report::MAX_SWITCHES,
        max_steps: MAX_SYSTEM_STEPS,
        ..Default::default()
    };
    let trajectory = system.simulate(&x0, &opts).map_err(|e| match e {
        SystemError::Integration(err) => Error::input(format!("simulate: the integration failed: {err}")),
        SystemError::WrongCount { .. } | SystemError::NonFinite { .. } | SystemError::InvalidOption { .. } => {
            Error::input(format!("simulate: {e}"))
        }
        other => Error::internal(format!("simulate: {other}")),
    })?;
    // Checked before reporting: the samples are finite and increasing, one column per state.
    let ok = trajectory.x.len() == n
        && trajectory.t.windows(2).all(|w| w[0] < w[1])
        && trajectory.x.iter().all(|c| c.len() == trajectory.t.len() && c.iter().all(|v| v.is_finite()));
    if !ok {
        return Err(Error::internal("internal error: the simulated samples failed their consistency check"));
    }
    Ok(SimulateSystemReport { states, x0, inputs: system.nominal_inputs().to_vec(), t_end, dt, trajectory })
}

/// The name of an [`Ending`] in the JSON report.
#[cfg(feature = "serde")]
fn ending_name(e: &Ending) -> &'static str {
    match e {
        Ending::Finished => "finished",
        Ending::Budget { .. } => "switch_budget",
        Ending::Steps { .. } => "step_budget",
        Ending::Sliding { .. } => "sliding_undetermined",
    }
}

/// `v` at `digits` significant digits without trailing zeros (`50`, `2.00000000009`).
fn short(v: f64, digits: usize) -> String {
    let s = sig(v, digits);
    if s.contains('.') && !s.contains(['e', 'E']) {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// `(a, b, ...)` with each value at `digits` significant digits, or as given (`None`: the
/// shortest text that reads back to the same number).
fn tuple(v: &[f64], digits: Option<usize>) -> String {
    let one = |a: f64| match digits {
        Some(d) => short(a, d),
        None => format!("{a}"),
    };
    format!("({})", v.iter().map(|a| one(*a)).collect::<Vec<_>>().join(", "))
}

impl SimulateSystemReport {
    /// The figure: every state against time, and the projections on $(x_1, x_2)$,
    /// $(x_1, x_3)$, $(x_2, x_3)$.
    pub fn figure(&self) -> Figure {
        Figure { name: "response.svg", svg: lure_plot::state_response_svg(&self.trajectory.t, &self.trajectory.x) }
    }

    /// The time at which the run ended.
    pub fn ended_at(&self) -> f64 {
        match self.trajectory.ending {
            Ending::Finished => self.t_end,
            Ending::Budget { t } | Ending::Steps { t } | Ending::Sliding { t, .. } => t,
        }
    }

    /// The JSON object of `lure simulate SYSTEM --x0 ... --json`: `t`, `x` (one array per
    /// state), `y` (one array per output, when the file has outputs), `switches`,
    /// `switch_times`, `sliding_starts`, `ending`, `ended_at`.
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    #[cfg(feature = "serde")]
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{arr, num, obj};
        use serde_json::Value;
        let tr = &self.trajectory;
        let mut fields = vec![
            ("t", arr(&tr.t, "a time")?),
            ("x", Value::Array(tr.x.iter().map(|c| arr(c, "a state")).collect::<Result<_>>()?)),
        ];
        if !tr.y.is_empty() {
            fields.push(("y", Value::Array(tr.y.iter().map(|c| arr(c, "an output")).collect::<Result<_>>()?)));
        }
        fields.extend([
            ("switches", Value::from(tr.switches)),
            ("switch_times", arr(&tr.switch_times, "a switching time")?),
            ("sliding_starts", arr(&tr.sliding_starts, "a sliding start")?),
            ("ending", Value::from(ending_name(&tr.ending))),
            ("ended_at", num(self.ended_at(), "the end time")?),
        ]);
        Ok(obj(fields))
    }
}

impl fmt::Display for SimulateSystemReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let tr = &self.trajectory;
        let n = self.states.len();
        let inputs = if self.inputs.is_empty() {
            String::new()
        } else {
            format!(", u = {} (nominal)", tuple(&self.inputs, None))
        };
        writeln!(
            f,
            "Response of the {n}-state system from x(0) = {}{inputs}, 0 <= t <= {} s",
            tuple(&self.x0, None),
            self.t_end
        )?;
        writeln!(
            f,
            "  {} samples (every {} s and at each switch), {} switching events",
            tr.t.len(),
            self.dt,
            tr.switches
        )?;
        if !tr.switch_times.is_empty() {
            let shown: Vec<String> = tr.switch_times.iter().take(5).map(|t| short(*t, 12)).collect();
            let more = if tr.switch_times.len() > 5 {
                format!(", ... ({} in all)", tr.switch_times.len())
            } else {
                String::new()
            };
            writeln!(f, "  switches at t = {}{more}", shown.join(", "))?;
        }
        if !tr.sliding_starts.is_empty() {
            let shown: Vec<String> = tr.sliding_starts.iter().take(5).map(|t| short(*t, 12)).collect();
            writeln!(f, "  sliding motion (Filippov) begins at t = {}", shown.join(", "))?;
        }
        match tr.ending {
            Ending::Finished => {}
            Ending::Budget { t } => writeln!(
                f,
                "  the run stops at t = {}: switch budget exhausted ({} switches; the switches may accumulate there)",
                short(t, 12),
                crate::report::MAX_SWITCHES
            )?,
            Ending::Steps { t } => writeln!(
                f,
                "  the run stops at t = {}: step budget exhausted ({MAX_SYSTEM_STEPS} steps; lower --t-end)",
                short(t, 12)
            )?,
            Ending::Sliding { t, reason } => writeln!(
                f,
                "  the run stops at t = {}: {reason}, so the sliding motion is not determined beyond it",
                short(t, 12)
            )?,
        }
        if let Some(&tl) = tr.t.last() {
            let last: Vec<f64> = tr.x.iter().map(|c| c[c.len() - 1]).collect();
            writeln!(f, "  final: t = {}, x = {}", short(tl, 12), tuple(&last, Some(9)))?;
        }
        for (i, c) in tr.x.iter().enumerate() {
            let (lo, hi) = c.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| (a.0.min(v), a.1.max(v)));
            writeln!(f, "  x{} over the samples: min {}, max {}", i + 1, short(lo, 6), short(hi, 6))?;
        }
        Ok(())
    }
}
