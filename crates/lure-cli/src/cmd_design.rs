//! `lure design sliding|antiwindup|autotune|compensate FILE.toml`.

use crate::fail::{Failure, Outcome};
use crate::input::{self, check_keys, number, numbers, section};
use crate::json::{num, obj, print};
use lure_design::antiwindup::{Experiment, Pid};
use lure_design::autotune::{autotune, RelayTest, Tuning, Ultimate};
use lure_design::compensate::{compensate, compensated, Candidate};
use lure_design::sliding::{SlidingMode, SlidingOptions, Surface};
use lure_design::DesignError;
use lure_expr::Function;
use lure_plot::{lines, Series};
use lure_sim::switched::Actuator;
use lure_sim::{SimError, Tail};
use serde_json::Value;
use std::path::Path;
use toml::Table;

/// `x` with `decimals` decimals when its magnitude is between 1e-3 and 1e9 (or it is 0), else
/// in scientific notation with six significant digits: reports read the same at every scale.
pub(crate) fn sig(x: f64, decimals: usize) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-3..1e9).contains(&a) {
        format!("{x:.decimals$}")
    } else {
        format!("{x:.5e}")
    }
}

/// A table entry: `decimals` decimals while that leaves at least two significant digits (and
/// below 1e6), else scientific notation with four.
fn fx(x: f64, decimals: usize) -> String {
    let lo = 10f64.powi(1 - decimals as i32);
    if x == 0.0 || (lo..1e6).contains(&x.abs()) {
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}

fn design_failure(context: &str, e: DesignError) -> Failure {
    match e {
        DesignError::InvalidParameter { .. }
        | DesignError::Dimension { .. }
        | DesignError::Plant(_)
        | DesignError::Unsupported(_)
        | DesignError::Expression { .. }
        | DesignError::Horizon { .. }
        | DesignError::NoOscillation(_)
        | DesignError::Lti(_) => Failure::input(format!("{context}: {e}")),
        other => Failure::internal(format!("{context}: {other}")),
    }
}

fn table<'a>(doc: &'a Table, name: &str) -> Outcome<&'a Table> {
    section(doc, name)?.ok_or_else(|| Failure::input(format!("missing [{name}] table")))
}

fn opt_number(t: &Table, section: &str, key: &str) -> Outcome<Option<f64>> {
    t.get(key).map(|v| number(v, &format!("{section}.{key}"))).transpose()
}

fn req_number(t: &Table, section: &str, key: &str) -> Outcome<f64> {
    opt_number(t, section, key)?.ok_or_else(|| Failure::input(format!("{section}.{key}: missing")))
}

fn opt_num(x: Option<f64>, what: &str) -> Outcome<Value> {
    x.map_or(Ok(Value::Null), |v| num(v, what))
}

fn arr(v: &[f64], what: &str) -> Outcome<Value> {
    Ok(Value::Array(v.iter().map(|x| num(*x, what)).collect::<Outcome<_>>()?))
}

/// `lure design sliding`.
pub fn sliding(file: &Path, as_json: bool, plot: Option<&Path>) -> Outcome<()> {
    let doc = input::read_toml(file)?;
    check_keys(&doc, "file", &["plant", "sliding"]).map_err(|f| Failure::input(f.message.replace("file.", "")))?;
    let g = input::plant(&doc)?;
    let t = table(&doc, "sliding")?;
    check_keys(
        t,
        "sliding",
        &[
            "lambda",
            "form",
            "coefficients",
            "amplitude",
            "boundary_layer",
            "actuator_delay",
            "actuator_lag",
            "actuator_lag_order",
            "disturbance",
            "x0",
            "t_end",
        ],
    )?;
    let n = g.order();
    let fail = |e| design_failure("sliding", e);
    let surface = match (t.get("coefficients"), opt_number(t, "sliding", "lambda")?) {
        (Some(c), None) => Surface::from_coefficients(&numbers(c, "sliding.coefficients")?).map_err(|e| match e {
            // The library names its argument; the file's field is sliding.coefficients.
            DesignError::InvalidParameter { .. } | DesignError::Dimension { .. } => {
                Failure::input(format!("sliding.{e}"))
            }
            other => design_failure("sliding", other),
        })?,
        (None, Some(l)) => {
            let form = match t.get("form") {
                None => "rate".to_string(),
                Some(toml::Value::String(s)) => s.clone(),
                Some(_) => return Err(Failure::input("sliding.form must be \"rate\" or \"position\"")),
            };
            match form.as_str() {
                "rate" => Surface::rate(n, l).map_err(fail)?,
                "position" => Surface::position(n, l).map_err(fail)?,
                other => {
                    return Err(Failure::input(format!(
                    "sliding.form: `{other}` is not \"rate\" (s = x' + lambda x) or \"position\" (s = x + lambda x')"
                )))
                }
            }
        }
        (Some(_), Some(_)) => return Err(Failure::input("sliding: give lambda or coefficients, not both")),
        (None, None) => return Err(Failure::input("sliding.lambda: missing (or give sliding.coefficients)")),
    };
    let amplitude = req_number(t, "sliding", "amplitude")?;
    let phi = opt_number(t, "sliding", "boundary_layer")?;
    let lag_order = match opt_number(t, "sliding", "actuator_lag_order")? {
        None => 1,
        Some(q) if (1.0..=8.0).contains(&q) && q.fract() == 0.0 => q as usize,
        Some(q) => return Err(Failure::input(format!("sliding.actuator_lag_order must be an integer 1..8 (got {q})"))),
    };
    let actuator = Actuator {
        delay: opt_number(t, "sliding", "actuator_delay")?.unwrap_or(0.0),
        lag: opt_number(t, "sliding", "actuator_lag")?.unwrap_or(0.0),
        lag_order,
    };
    let sm = SlidingMode::new(&g, surface, amplitude, phi, actuator).map_err(fail)?;
    let x0 = match t.get("x0") {
        Some(v) => numbers(v, "sliding.x0")?,
        None => {
            let mut x = vec![0.0; n];
            x[0] = 1.0;
            x
        }
    };
    let t_end = opt_number(t, "sliding", "t_end")?.unwrap_or(10.0);
    let dist = match t.get("disturbance") {
        None => None,
        Some(toml::Value::String(s)) => {
            Some(Function::parse(s, &["t"]).map_err(|e| Failure::input(format!("sliding.disturbance: {e}")))?)
        }
        Some(_) => return Err(Failure::input("sliding.disturbance must be a string (an expression in t)")),
    };
    let dfun = dist.as_ref().map(|f| move |tt: f64| f.eval(&[tt]));
    let dref: Option<&dyn Fn(f64) -> f64> = dfun.as_ref().map(|f| f as &dyn Fn(f64) -> f64);
    let r = match sm.simulate(&SlidingOptions { x0: x0.clone(), t_end, dt: None, disturbance: dref }) {
        Ok(r) => r,
        Err(DesignError::Sim(SimError::Zeno { time, count, .. })) => {
            let head = format!(
                "the switching instants accumulate near t = {} (the intervals between the last {count} switches shrink geometrically): Zeno behaviour",
                sig(time, 9)
            );
            return sliding_stopped(&sm, &g, as_json, &head, "zeno", vec![("time", num(time, "Zeno time")?)]);
        }
        Err(DesignError::Sim(SimError::TooManySwitches { max_switches, time })) => {
            let head = format!(
                "switch budget exhausted: the relay switched more than {max_switches} times before t = {} (of {t_end} s)",
                sig(time, 9)
            );
            let fields = vec![("max_switches", Value::from(max_switches)), ("time", num(time, "budget time")?)];
            return sliding_stopped(&sm, &g, as_json, &head, "switch_budget", fields);
        }
        Err(e) => return Err(fail(e)),
    };
    if let Some(dir) = plot {
        crate::plot::dir(dir)?;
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
        crate::plot::write(&dir.join("sliding-time.svg"), &f.to_svg())?;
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
            crate::plot::write(&dir.join("sliding-phase.svg"), &f.to_svg())?;
        }
    }
    if as_json {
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
        print(&obj(vec![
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
        ]));
        return Ok(());
    }
    println!("Sliding-mode control of {} ({})", plant_text(&g), sm.surface.description);
    let tcs: Vec<String> = r.time_constants.iter().map(|t| sig(*t, 6)).collect();
    println!(
        "  motion on s = 0: time constants {} s (independent of the plant and of matched disturbances)",
        tcs.join(", ")
    );
    println!(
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
    println!("  x(0) = {x0:?}, s(0) = {}", sig(r.s0, 6));
    match (r.reaching_time, &r.reaching_point) {
        (Some(t), Some(p)) => {
            let what = if phi.is_some() { "enters the layer |s| <= phi" } else { "reaches s = 0" };
            println!("  reaching: {what} at t = {}, x = {}", sig(t, 9), vec_text(p, 9));
            if let Some(eta) = r.eta {
                if eta > 0.0 {
                    println!(
                        "  reaching condition s s' <= -eta |s| holds along the reaching phase with eta = {} (bound |s0|/eta = {} s)",
                        sig(eta, 6),
                        sig(r.s0.abs() / eta, 6)
                    );
                } else {
                    println!(
                        "  reaching condition s s' <= -eta |s| fails somewhere on the reaching phase (min -s' sgn s = {})",
                        sig(eta, 6)
                    );
                }
            }
        }
        _ => println!("  the state does not reach the surface within {t_end} s"),
    }
    match (r.sliding_start, r.sliding_deviation_abs) {
        (Some(ts), Some(abs)) => {
            let rel = match (r.sliding_deviation, r.deviation_scale) {
                (Some(d), Some(sc)) => format!("{d:.3e} relative to the largest state size up to then, {}", sig(sc, 6)),
                _ => "the motion is at rest throughout".to_string(),
            };
            let margin = r
                .equivalent_control_margin
                .map_or(String::new(), |m| format!("; equivalent-control margin {}", sig(m, 6)));
            println!(
                "  sliding from t = {}; largest deviation from the surface dynamics {abs:.3e} ({rel}){margin}",
                sig(ts, 9)
            );
        }
        _ if phi.is_none() => println!("  no ideal sliding motion"),
        _ => {}
    }
    if let (Some(ms), Some(phi)) = (r.max_s_after_reaching, phi) {
        println!("  after reaching: max |s| = {} (layer phi = {phi})", sig(ms, 6));
        if let Some(b) = r.layer_output_bound {
            println!("  so |y| is bounded by phi*||h||_1 = {} once inside the layer", sig(b, 6));
        }
    }
    match (&r.chattering, r.last_quarter) {
        (Some(c), _) => {
            println!(
                "  chattering: |s| amplitude {}, |y| amplitude {}, frequency {} rad/s",
                sig(c.amplitude_s, 6),
                sig(c.amplitude_y, 6),
                sig(c.frequency, 6)
            );
            if let Some((a, w)) = c.predicted {
                println!("  describing-function prediction: |s| amplitude {}, frequency {} rad/s", sig(a, 6), sig(w, 6));
            }
        }
        (None, tail) if r.stays_in_stable_layer == Some(true) => println!(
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
        (None, Tail::Oscillating { first, last, oscillation }) if !r.ends_sliding => println!(
            "  s oscillates over the last quarter but not steadily: half peak-to-peak {} in its first period, {} in its last, frequency {} rad/s",
            sig(first, 6),
            sig(last, 6),
            sig(oscillation.frequency, 6)
        ),
        (None, Tail::Short { amplitude }) if !r.ends_sliding => println!(
            "  s still varies over the last quarter (half peak-to-peak {}) but completes fewer than two periods there: lengthen t_end to judge the chattering",
            sig(amplitude, 6)
        ),
        _ => println!("  no chattering over the last quarter of the run"),
    }
    println!("  {} switches; |y({t_end})| = {:.3e}", r.trace.switch_times.len(), r.final_abs_y);
    Ok(())
}

/// A vector with each entry as [`sig`] writes it.
fn vec_text(v: &[f64], decimals: usize) -> String {
    format!("[{}]", v.iter().map(|x| sig(*x, decimals)).collect::<Vec<_>>().join(", "))
}

/// The report of a sliding-mode run the simulation had to stop (switches accumulating, or the
/// switch budget spent): what happened, and why the relay cannot settle, from checked facts.
fn sliding_stopped(
    sm: &SlidingMode,
    g: &lure_lti::Tf,
    as_json: bool,
    head: &str,
    key: &str,
    fields: Vec<(&str, Value)>,
) -> Outcome<()> {
    let fail = |e| design_failure("sliding", e);
    let sl = sm.switching_loop().map_err(fail)?;
    let predicted = sm.predicted_chattering().map_err(fail)?;
    let why = if sl.is_rational() && sl.relative_degree() == 2 && predicted.is_none() {
        "the loop from u to s has relative degree two and the describing function predicts no chattering cycle, so the relay's switching frequency keeps rising as the oscillation shrinks; add a boundary layer or model the actuator more completely"
    } else {
        "the relay does not settle into a chattering cycle the run can follow"
    };
    let note = format!("{head}; {why}");
    if as_json {
        print(&obj(vec![(key, obj(fields)), ("note", Value::from(note))]));
    } else {
        println!("Sliding-mode control of {} ({})", plant_text(g), sm.surface.description);
        println!("  {note}");
    }
    Ok(())
}

/// A polynomial in s, highest power first, e.g. `s^3 + 3 s^2 + 2 s`.
fn poly_text(p: &lure_lti::Poly) -> String {
    let c = p.coeffs();
    let mut out = String::new();
    for k in (0..c.len()).rev() {
        let a = c[k];
        if a == 0.0 {
            continue;
        }
        let mag = a.abs();
        let sign = if a < 0.0 { "-" } else { "+" };
        if out.is_empty() {
            if a < 0.0 {
                out.push('-');
            }
        } else {
            out.push_str(&format!(" {sign} "));
        }
        let power = match k {
            0 => String::new(),
            1 => "s".into(),
            _ => format!("s^{k}"),
        };
        if mag != 1.0 || k == 0 {
            out.push_str(&format!("{mag}"));
            if k > 0 {
                out.push(' ');
            }
        }
        out.push_str(&power);
    }
    if out.is_empty() {
        "0".into()
    } else {
        out
    }
}

fn plant_text(g: &lure_lti::Tf) -> String {
    let delay = if g.delay() > 0.0 { format!(" e^(-{} s)", g.delay()) } else { String::new() };
    format!("G(s) = ({})/({}){delay}", poly_text(g.num()), poly_text(g.den()))
}

/// `lure design antiwindup`.
pub fn antiwindup(file: &Path, as_json: bool, plot: Option<&Path>) -> Outcome<()> {
    let doc = input::read_toml(file)?;
    check_keys(&doc, "file", &["plant", "controller", "actuator", "antiwindup"])
        .map_err(|f| Failure::input(f.message.replace("file.", "")))?;
    let g = input::plant(&doc)?;
    let c = table(&doc, "controller")?;
    check_keys(c, "controller", &["kp", "ti", "td", "n"])?;
    let pid = Pid {
        kp: req_number(c, "controller", "kp")?,
        ti: req_number(c, "controller", "ti")?,
        td: opt_number(c, "controller", "td")?.unwrap_or(0.0),
        n: opt_number(c, "controller", "n")?.unwrap_or(10.0),
    };
    let a = table(&doc, "actuator")?;
    check_keys(a, "actuator", &["min", "max"])?;
    let limits = (req_number(a, "actuator", "min")?, req_number(a, "actuator", "max")?);
    let (step, t_end, tt) = match section(&doc, "antiwindup")? {
        Some(t) => {
            check_keys(t, "antiwindup", &["step", "t_end", "tracking_time"])?;
            (
                opt_number(t, "antiwindup", "step")?.unwrap_or(1.0),
                opt_number(t, "antiwindup", "t_end")?.unwrap_or(50.0),
                opt_number(t, "antiwindup", "tracking_time")?,
            )
        }
        None => (1.0, 50.0, None),
    };
    let fail = |e| design_failure("antiwindup", e);
    let ex = Experiment::new(&g, pid, limits, step, t_end).map_err(fail)?;
    let runs = ex.compare(tt).map_err(fail)?;
    if let Some(dir) = plot {
        crate::plot::dir(dir)?;
        let refl = [step, step];
        let tl = [0.0, t_end];
        let mut series: Vec<Series<'_>> = runs
            .iter()
            .map(|r| Series { label: format!("y, {}", r.rule.name()), x: &r.t, y: &r.y, dashed: false })
            .collect();
        series.push(Series { label: "r".into(), x: &tl, y: &refl, dashed: true });
        let f = lines("Saturated step response with and without anti-windup", "t (s)", "y", &series);
        crate::plot::write(&dir.join("antiwindup.svg"), &f.to_svg())?;
        let series: Vec<Series<'_>> = runs
            .iter()
            .map(|r| Series { label: format!("u, {}", r.rule.name()), x: &r.t, y: &r.u, dashed: false })
            .collect();
        let f = lines("Actuator output", "t (s)", "u", &series);
        crate::plot::write(&dir.join("antiwindup-u.svg"), &f.to_svg())?;
    }
    if as_json {
        let mut rows = Vec::new();
        for r in &runs {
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
        print(&obj(vec![("step", num(step, "step")?), ("responses", Value::Array(rows))]));
        return Ok(());
    }
    println!(
        "Step r = {step} through an actuator limited to [{}, {}], PI{} kp = {}, ti = {}{}",
        limits.0,
        limits.1,
        if pid.td > 0.0 { "D" } else { "" },
        pid.kp,
        pid.ti,
        if pid.td > 0.0 { format!(", td = {}, N = {}", pid.td, pid.n) } else { String::new() }
    );
    println!(
        "  {:<18} {:>10} {:>10} {:>10} {:>10} {:>10} {:>12}",
        "anti-windup", "overshoot", "peak t", "rise t", "settle 2%", "IAE", "max |I|"
    );
    for r in &runs {
        let m = &r.metrics;
        let f = |x: Option<f64>| x.map_or("-".to_string(), |v| fx(v, 3));
        let label = match r.rule {
            lure_design::antiwindup::AntiWindup::BackCalculation { tracking_time } => {
                format!("back-calc Tt={}", fx(tracking_time, 3))
            }
            other => other.name().to_string(),
        };
        println!(
            "  {:<18} {:>9}% {:>10} {:>10} {:>10} {:>10} {:>12}",
            label,
            fx(m.overshoot_percent, 2),
            fx(m.peak_time, 3),
            f(m.rise_time),
            f(m.settling_time),
            fx(m.iae, 4),
            fx(m.max_integral, 4)
        );
    }
    Ok(())
}

fn ultimate_json(u: &Ultimate) -> Outcome<Value> {
    Ok(obj(vec![
        ("gain", num(u.gain, "ultimate gain")?),
        ("frequency", num(u.frequency, "ultimate frequency")?),
        ("period", num(u.period, "ultimate period")?),
    ]))
}

fn tunings_json(ts: &[Tuning]) -> Outcome<Value> {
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

/// `lure design autotune`.
pub fn autotune_cmd(file: &Path, as_json: bool, plot: Option<&Path>) -> Outcome<()> {
    let doc = input::read_toml(file)?;
    check_keys(&doc, "file", &["plant", "relay"]).map_err(|f| Failure::input(f.message.replace("file.", "")))?;
    let g = input::plant(&doc)?;
    let test = match section(&doc, "relay")? {
        Some(t) => {
            check_keys(t, "relay", &["amplitude", "hysteresis", "t_end"])?;
            RelayTest {
                amplitude: opt_number(t, "relay", "amplitude")?.unwrap_or(1.0),
                hysteresis: opt_number(t, "relay", "hysteresis")?.unwrap_or(0.0),
                t_end: opt_number(t, "relay", "t_end")?,
            }
        }
        None => RelayTest { amplitude: 1.0, hysteresis: 0.0, t_end: None },
    };
    // Signal levels are squared on the way (describing functions, energies): below about
    // 1e-150 their squares leave the normal range of doubles and every answer loses its digits.
    if test.amplitude.abs() < 1e-150 || test.amplitude.abs() > 1e150 {
        return Err(Failure::input(format!(
            "relay.amplitude = {:e} is outside [1e-150, 1e150], where the analysis keeps double precision (rescale the loop's units)",
            test.amplitude
        )));
    }
    let r = autotune(&g, &test).map_err(|e| design_failure("autotune", e))?;
    if let Some(dir) = plot {
        crate::plot::dir(dir)?;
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
        crate::plot::write(&dir.join("autotune.svg"), &f.to_svg())?;
    }
    if as_json {
        print(&obj(vec![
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
                        .collect::<Outcome<Vec<_>>>()?,
                ),
            ),
            ("exact_tunings", tunings_json(&r.exact_tunings)?),
        ]));
        return Ok(());
    }
    println!(
        "Relay autotuning of {} (relay output {}, hysteresis {})",
        plant_text(&g),
        test.amplitude,
        test.hysteresis
    );
    if g.delay() > 0.0 {
        println!(
            "  dead time {} s (simulated exactly: each switch reaches the plant {} s later)",
            g.delay(),
            g.delay()
        );
    }
    println!("  measured oscillation of y: amplitude a = {}, period T = {} s", sig(r.amplitude, 9), sig(r.period, 9));
    println!(
        "  estimate (describing function of the relay): Ku = 4h/(pi sqrt(a^2 - eps^2)) = {}, Tu = {} s (wu = {} rad/s)",
        sig(r.estimate.gain, 6),
        sig(r.estimate.period, 6),
        sig(r.estimate.frequency, 6)
    );
    match r.exact {
        Some(u) => println!(
            "  exact (phase crossover of G): Ku = {}, Tu = {} s (wu = {} rad/s); estimate error {:+.2}% in Ku, {:+.2}% in Tu",
            sig(u.gain, 6),
            sig(u.period, 6),
            sig(u.frequency, 6),
            100.0 * r.gain_error.unwrap_or(0.0),
            100.0 * r.period_error.unwrap_or(0.0)
        ),
        None => println!("  G has no phase crossover: there is no exact ultimate point to compare with"),
    }
    println!(
        "  {:<22} {:>9} {:>9} {:>9} {:>9} {:>7}   (settings from the estimate, margins on the true plant; settings from the exact point)",
        "rule", "Kp", "Ti", "Td", "PM (deg)", "GM"
    );
    for (k, t) in r.tunings.iter().enumerate() {
        let f = |x: Option<f64>| x.map_or("-".to_string(), |v| fx(v, 4));
        let m = r.margins.get(k);
        let pm = m.and_then(|m| m.phase_margin).map_or("-".to_string(), |v| fx(v, 1));
        let gm = m.and_then(|m| m.gain_margin).map_or("-".to_string(), |v| fx(v, 2));
        let exact =
            r.exact_tunings.get(k).map_or(String::new(), |e| format!("   ({}, {}, {})", fx(e.kp, 4), f(e.ti), f(e.td)));
        println!("  {:<22} {:>9} {:>9} {:>9} {:>9} {:>7}{exact}", t.rule, fx(t.kp, 4), f(t.ti), f(t.td), pm, gm);
    }
    Ok(())
}

fn candidate_json(c: &Option<Candidate>) -> Outcome<Value> {
    let Some(c) = c else { return Ok(Value::Null) };
    let (kind, params) = match c.compensator {
        lure_design::compensate::Compensator::Gain(k) => ("gain", obj(vec![("k", num(k, "gain")?)])),
        lure_design::compensate::Compensator::Lag { wz, wp } => {
            ("lag", obj(vec![("wz", num(wz, "zero")?), ("wp", num(wp, "pole")?)]))
        }
        lure_design::compensate::Compensator::Lead { wz, wp } => {
            ("lead", obj(vec![("wz", num(wz, "zero")?), ("wp", num(wp, "pole")?)]))
        }
    };
    Ok(obj(vec![
        ("kind", Value::from(kind)),
        ("parameters", params),
        ("description", Value::from(c.compensator.describe())),
        ("critical_gain", opt_num(c.critical_gain, "critical gain")?),
        ("meets_margin", Value::Bool(c.meets_margin)),
        ("remaining_cycles", Value::from(c.remaining_cycles)),
        (
            "verification",
            match c.verification {
                None => Value::Null,
                Some(v) => obj(vec![
                    ("final_amplitude", num(v.final_amplitude, "final amplitude")?),
                    ("hunting_stops", Value::Bool(v.hunting_stops)),
                    ("decaying", Value::Bool(v.decaying)),
                ]),
            },
        ),
    ]))
}

/// `lure design compensate`.
pub fn compensate_cmd(file: &Path, as_json: bool, plot: Option<&Path>) -> Outcome<()> {
    let doc = input::read_toml(file)?;
    check_keys(&doc, "file", &["plant", "nonlinearity", "compensate"])
        .map_err(|f| Failure::input(f.message.replace("file.", "")))?;
    let g = input::plant(&doc)?;
    let e = input::element(&doc)?.ok_or_else(|| Failure::input("missing [nonlinearity] table"))?;
    let margin = match section(&doc, "compensate")? {
        Some(t) => {
            check_keys(t, "compensate", &["margin"])?;
            opt_number(t, "compensate", "margin")?.unwrap_or(2.0)
        }
        None => 2.0,
    };
    let c = compensate(&g, &e, margin).map_err(|err| match err {
        DesignError::NoOscillation(m) => Failure::input(format!("compensate: {m}")),
        other => design_failure("compensate", other),
    })?;
    if let Some(dir) = plot {
        crate::plot::dir(dir)?;
        let mut curves = Vec::new();
        for cand in [&c.gain, &c.lag, &c.lead].into_iter().flatten() {
            let cg = compensated(&g, &cand.compensator).map_err(|e| design_failure("compensate", e))?;
            curves.push((format!("C G, {}", cand.compensator.describe()), cg));
        }
        let f = lure_plot::nyquist_compensated(&g, &e, &c.before, &curves);
        crate::plot::write(&dir.join("compensate.svg"), &f.to_svg())?;
    }
    if as_json {
        let hunt = c.before.limit_cycles.iter().filter(|l| l.stable).max_by(|a, b| a.amplitude.total_cmp(&b.amplitude));
        print(&obj(vec![
            ("margin", num(margin, "margin")?),
            ("critical_gain", opt_num(c.before.critical_gain, "critical gain")?),
            (
                "hunting",
                match hunt {
                    None => Value::Null,
                    Some(l) => obj(vec![
                        ("amplitude", num(l.amplitude, "amplitude")?),
                        ("frequency", num(l.frequency, "frequency")?),
                    ]),
                },
            ),
            (
                "before_verification",
                match c.before_verification {
                    None => Value::Null,
                    Some(v) => obj(vec![
                        ("final_amplitude", num(v.final_amplitude, "final amplitude")?),
                        ("hunting_stops", Value::Bool(v.hunting_stops)),
                        ("decaying", Value::Bool(v.decaying)),
                    ]),
                },
            ),
            ("gain", candidate_json(&c.gain)?),
            ("lag", candidate_json(&c.lag)?),
            ("lead", candidate_json(&c.lead)?),
            ("notes", Value::Array(c.notes.iter().map(|n| Value::from(n.clone())).collect())),
        ]));
        return Ok(());
    }
    println!("Describing-function compensation of {} with {} (margin {margin}: C G may be multiplied by {margin} without meeting -1/N)", plant_text(&g), e.kind().name());
    if let Some(l) =
        c.before.limit_cycles.iter().filter(|l| l.stable).max_by(|a, b| a.amplitude.total_cmp(&b.amplitude))
    {
        println!(
            "  predicted hunting: A = {}, w = {} rad/s; critical gain {}",
            sig(l.amplitude, 6),
            sig(l.frequency, 6),
            c.before.critical_gain.map_or("none".into(), |k| sig(k, 6))
        );
    }
    if let Some(v) = c.before_verification {
        println!(
            "  simulated without compensation: oscillation amplitude {} at the end of the run",
            sig(v.final_amplitude, 6)
        );
    }
    let a0 = c.before.limit_cycles.iter().filter(|l| l.stable).fold(0.0f64, |m, l| m.max(l.amplitude));
    for (name, cand) in [("gain reduction", &c.gain), ("lag", &c.lag), ("lead", &c.lead)] {
        match cand {
            None => println!("  {name}: none in the family meets the margin"),
            Some(cd) => {
                let ver = match cd.verification {
                    Some(v) if v.hunting_stops && v.final_amplitude <= 1e-9 * a0 => {
                        "simulation: hunting stops (final amplitude below 1e-9 of the start, the simulation's resolution)"
                            .to_string()
                    }
                    Some(v) if v.hunting_stops => {
                        format!("simulation: hunting stops (final amplitude {:.3e})", v.final_amplitude)
                    }
                    Some(v) if v.decaying => format!(
                        "simulation: the hunting decays but is still at amplitude {} (above 1 % of the start) after 80 periods",
                        sig(v.final_amplitude, 6)
                    ),
                    Some(v) => format!(
                        "simulation: STILL HUNTS (final amplitude {}) despite the describing function",
                        sig(v.final_amplitude, 6)
                    ),
                    None => "not verified by simulation".into(),
                };
                println!(
                    "  {name}: {}; critical gain of C G {}; {}",
                    cd.compensator.describe(),
                    cd.critical_gain.map_or("none (never meets the locus)".into(), |k| sig(k, 6)),
                    ver
                );
            }
        }
    }
    for n in &c.notes {
        println!("  note: {n}");
    }
    Ok(())
}
