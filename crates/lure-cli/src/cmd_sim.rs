//! `lure simulate`.

use crate::cmd_design::sig;
use crate::fail::{Failure, Outcome};
use crate::input;
use crate::json::{num, obj, print};
use lure_sim::{simulate, SimError, SimOptions, Tail};
use serde_json::Value;
use std::path::Path;

/// Runs `lure simulate`.
pub fn run(file: &Path, t_end: f64, y0: f64, dt: Option<f64>, as_json: bool, plot: Option<&Path>) -> Outcome<()> {
    let (g, e) = input::read_loop(file)?;
    let e = e.ok_or_else(|| Failure::input("missing [nonlinearity] table (lure simulate needs the loop's element)"))?;
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(Failure::input(format!("--t-end must be a finite number > 0 (got {t_end})")));
    }
    if !y0.is_finite() {
        return Err(Failure::input(format!("--y0 must be finite (got {y0})")));
    }
    if let Some(d) = dt {
        if !(d.is_finite() && d > 0.0) {
            return Err(Failure::input(format!("--dt must be a finite number > 0 (got {d})")));
        }
    }
    let opts = SimOptions { t_end, dt, y0, ..Default::default() };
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
