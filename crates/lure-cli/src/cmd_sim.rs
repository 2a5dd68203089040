//! `lure simulate`.

use crate::cmd_design::sig;
use crate::fail::{Failure, Outcome};
use crate::input;
use crate::json::{num, obj, print};
use lure_sim::{simulate, SimError, SimOptions, Tail};
use serde_json::Value;
use std::path::Path;

/// Most samples a run may hold (t_end/dt, besides one per switching instant): 1 000 000
/// samples are 32 MB in memory and about 80 MB of JSON.
pub const MAX_SAMPLES: f64 = 1e6;

/// Most switching instants a run may cross (each is a sample too): about 3 s of work on
/// the machine of docs/PERFORMANCE.md; beyond it the run stops with "switch budget exhausted".
pub const MAX_SWITCHES: usize = 100_000;

/// Runs `lure simulate`. Options not given on the command line come from the file's
/// `[simulation]` table, then from the defaults (t_end 50, y0 0.1, dt t_end/2000).
pub fn run(
    file: &Path,
    t_end: Option<f64>,
    y0: Option<f64>,
    dt: Option<f64>,
    as_json: bool,
    plot: Option<&Path>,
) -> Outcome<()> {
    let doc = input::read_toml(file)?;
    let (g, e) = input::loop_doc(&doc)?;
    let defaults = input::simulation_defaults(&doc)?;
    let e = e.ok_or_else(|| Failure::input("missing [nonlinearity] table (lure simulate needs the loop's element)"))?;
    let (t_end_flag, dt_flag) = (if t_end.is_some() { "--t-end" } else { "simulation.t_end" }, dt.is_some());
    let t_end = t_end.or(defaults.t_end).unwrap_or(50.0);
    let y0 = y0.or(defaults.y0).unwrap_or(0.1);
    let dt_name = if dt_flag { "--dt" } else { "simulation.dt" };
    let dt = dt.or(defaults.dt);
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(Failure::input(format!("{t_end_flag} must be a finite number > 0 (got {t_end})")));
    }
    if dt.is_none() && !(t_end / 2000.0).is_normal() {
        return Err(Failure::input(format!(
            "{t_end_flag} = {t_end:e} is too small to sample: its default spacing t_end/2000 is not a normal number"
        )));
    }
    if let Some(d) = dt {
        if !(d.is_finite() && d > 0.0) {
            return Err(Failure::input(format!("{dt_name} must be a finite number > 0 (got {d})")));
        }
        let samples = t_end / d;
        if samples > MAX_SAMPLES {
            return Err(Failure::input(format!(
                "{dt_name}: t_end/dt = {samples:.3e} samples, more than the limit of {MAX_SAMPLES:.0e} (raise {dt_name} or lower the end time)"
            )));
        }
    }
    if !y0.is_finite() {
        return Err(Failure::input(format!("--y0 must be finite (got {y0})")));
    }
    let opts = SimOptions { t_end, dt, y0, max_switches: MAX_SWITCHES, ..Default::default() };
    let tr = simulate(&g, &e, &opts).map_err(|err| match err {
        SimError::InvalidOption { .. } | SimError::Plant(_) => Failure::input(format!("simulate: {err}")),
        other => Failure::internal(format!("simulate: {other}")),
    })?;
    if let Some(p) = plot {
        crate::plot::write(p, &lure_plot::time_response(&tr).to_svg())?;
    }
    let tail = tr.tail(0.25);
    if as_json {
        let arr = |v: &[f64], what: &str| -> Outcome<Value> {
            Ok(Value::Array(v.iter().map(|x| num(*x, what)).collect::<Outcome<_>>()?))
        };
        print(&obj(vec![
            ("t", arr(&tr.t, "a time")?),
            ("e", arr(&tr.e, "e")?),
            ("u", arr(&tr.u, "u")?),
            ("y", arr(&tr.y, "y")?),
            ("switches", Value::from(tr.switches)),
            ("sliding_starts", arr(&tr.sliding_starts, "a sliding start")?),
            ("tail", Value::from(tail_kind(&tail))),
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
        ]));
        return Ok(());
    }
    println!("Closed-loop response of {} with r = 0, y(0) = {y0:?}, 0 <= t <= {t_end} s", e.kind().name());
    println!("  {} samples, {} switching events", tr.t.len(), tr.switches);
    if !tr.sliding_starts.is_empty() {
        println!(
            "  sliding motion begins at t = {}",
            tr.sliding_starts.iter().map(|t| sig(*t, 9)).collect::<Vec<_>>().join(", ")
        );
    }
    match tail {
        tail @ Tail::Oscillating { oscillation: o, first, last } => {
            if tail.steady().is_some() {
                println!(
                    "  steady oscillation over the last quarter: amplitude {} (half peak-to-peak of e), frequency {} rad/s",
                    sig(o.amplitude, 6),
                    sig(o.frequency, 6)
                );
            } else {
                println!(
                    "  the oscillation over the last quarter is not steady: half peak-to-peak of e {} in its first period, {} in its last ({}), frequency {} rad/s",
                    sig(first, 6),
                    sig(last, 6),
                    if last < first { "decaying" } else { "growing" },
                    sig(o.frequency, 6)
                );
            }
        }
        Tail::Short { amplitude } => println!(
            "  e still varies over the last quarter (half peak-to-peak {}) but completes fewer than two periods there: lengthen --t-end to judge the oscillation",
            sig(amplitude, 6)
        ),
        Tail::Monotone { from, to } => println!(
            "  no oscillation over the last quarter: e moves monotonically from {} to {}",
            sig(from, 9),
            sig(to, 9)
        ),
        Tail::Constant { spread } => println!(
            "  no sustained oscillation over the last quarter of the run ({})",
            if spread == 0.0 {
                "e is constant there".to_string()
            } else {
                format!(
                    "e varies there by at most {:.1e} of its largest size",
                    spread / tr.e.iter().fold(0.0f64, |m, v| m.max(v.abs()))
                )
            }
        ),
    }
    if let (Some(t), Some(ev)) = (tr.t.last(), tr.e.last()) {
        println!("  final: t = {}, e = {}", sig(*t, 6), sig(*ev, 9));
    }
    Ok(())
}

/// The name of a [`Tail`] in the JSON report.
fn tail_kind(t: &Tail) -> &'static str {
    match t {
        Tail::Constant { .. } => "constant",
        Tail::Monotone { .. } => "monotone",
        Tail::Short { .. } => "short",
        Tail::Oscillating { .. } if t.steady().is_some() => "steady",
        Tail::Oscillating { .. } => "changing",
    }
}
