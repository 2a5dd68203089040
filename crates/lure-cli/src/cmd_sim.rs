//! `lure simulate`.

use crate::fail::{Failure, Outcome};
use crate::input;
use crate::json::{num, obj, print};
use lure_sim::{simulate, SimError, SimOptions};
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
        ]));
        return Ok(());
    }
    println!("Closed-loop response of {} with r = 0, y(0) = {y0}, 0 <= t <= {t_end} s", e.kind().name());
    println!("  {} samples, {} switching events", tr.t.len(), tr.switches);
    if !tr.sliding_starts.is_empty() {
        println!(
            "  sliding motion begins at t = {}",
            tr.sliding_starts.iter().map(|t| format!("{t:.9}")).collect::<Vec<_>>().join(", ")
        );
    }
    match tr.oscillation(0.25) {
        Some(o) => println!("  steady oscillation over the last quarter: amplitude {:.6} (half peak-to-peak of e), frequency {:.6} rad/s", o.amplitude, o.frequency),
        None => println!("  no sustained oscillation over the last quarter of the run"),
    }
    if let (Some(t), Some(ev)) = (tr.t.last(), tr.e.last()) {
        println!("  final: t = {t:.6}, e = {ev:.9}");
    }
    Ok(())
}
