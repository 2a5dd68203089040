//! `lure vdot` and `lure roa`.

use crate::cmd_lyap::fmt9;
use crate::fail::{Failure, Outcome};
use crate::input::read_system;
use crate::json::{num, obj, print};
use lure_expr::Function;
use lure_lyapunov::{check_negative, roa, vdot, vdot_exact, LyapunovError};
use serde_json::Value;
use std::path::Path;

/// Runs `lure vdot`.
pub fn run_vdot(file: &Path, v: &str, as_json: bool) -> Outcome<()> {
    let sf = read_system(file)?;
    let vf = Function::parse(v, &["x1", "x2", "t"]).map_err(|e| Failure::input(format!("--v: {e}")))?;
    let fs = sf.system.functions();
    let shown = vdot(&vf, [&fs[0], &fs[1]]);
    let vd = vdot_exact(&vf, [&fs[0], &fs[1]]);
    let w = sf.window;
    let s = check_negative(&vd, w.x1, w.x2).map_err(|e| Failure::input(e.to_string()))?;
    if !s.max_vdot.is_finite() && s.counterexample.is_none() && !s.certified {
        return Err(Failure::input("dV/dt is not finite on the window"));
    }
    if as_json {
        let ce = match s.counterexample {
            Some(p) => Value::Array(vec![num(p[0], "a counterexample")?, num(p[1], "a counterexample")?]),
            None => Value::Null,
        };
        print(&obj(vec![
            ("vdot", Value::from(shown.to_string())),
            ("negative_definite", Value::Bool(s.negative_definite)),
            ("counterexample", ce),
            ("certified", Value::Bool(s.certified)),
            ("method", Value::from(s.method.as_str())),
        ]));
        return Ok(());
    }
    println!("dV/dt for V = {v} along x1' = {}, x2' = {}:", sf.x1, sf.x2);
    println!("  dV/dt = {shown}");
    match (s.negative_definite, s.counterexample) {
        (true, _) => println!("  negative at every x != 0 of the window: {}", s.method),
        (false, Some(p)) => println!(
            "  not negative definite: dV/dt({}, {}) = {:.6e} >= 0 (the sign proved by interval evaluation)",
            fmt9(p[0]),
            fmt9(p[1]),
            vd.eval(&[p[0], p[1], 0.0])
        ),
        (false, None) => {
            println!("  {}", s.method);
            match s.uncertain_point {
                Some(p) => println!(
                    "  (in floating point dV/dt({}, {}) = {:.6e} >= 0, but its sign there is not certain)",
                    fmt9(p[0]),
                    fmt9(p[1]),
                    vd.eval(&[p[0], p[1], 0.0])
                ),
                None => println!("  (every sample had dV/dt < 0, max {:.3e}: evidence, not a proof)", s.max_vdot),
            }
        }
    }
    Ok(())
}

fn read_p(sf: &crate::input::SystemFile) -> Outcome<Option<[[f64; 2]; 2]>> {
    let Some(l) = sf.doc.get("lyapunov") else { return Ok(None) };
    let Some(p) = l.get("p") else { return Ok(None) };
    let bad = || Failure::input("lyapunov.p must be [[p11, p12], [p21, p22]] (numbers)");
    let rows = p.as_array().ok_or_else(bad)?;
    if rows.len() != 2 {
        return Err(bad());
    }
    let mut m = [[0.0; 2]; 2];
    for (i, r) in rows.iter().enumerate() {
        let r = r.as_array().ok_or_else(bad)?;
        if r.len() != 2 {
            return Err(bad());
        }
        for (j, v) in r.iter().enumerate() {
            m[i][j] = v.as_float().or_else(|| v.as_integer().map(|x| x as f64)).ok_or_else(bad)?;
            if !m[i][j].is_finite() {
                return Err(Failure::input(format!("lyapunov.p[{i}][{j}] is not finite")));
            }
        }
    }
    Ok(Some(m))
}

/// Runs `lure roa`.
pub fn run_roa(file: &Path, as_json: bool) -> Outcome<()> {
    let sf = read_system(file)?;
    let p = read_p(&sf)?;
    let fs = sf.system.functions();
    let w = sf.window;
    let est = roa([&fs[0], &fs[1]], p, w.x1, w.x2).map_err(|e| match e {
        LyapunovError::Invalid { .. } => Failure::input(e.to_string()),
        other => Failure::internal(other.to_string()),
    })?;
    if as_json {
        let pj = Value::Array(
            est.p
                .iter()
                .map(|r| Ok(Value::Array(vec![num(r[0], "P")?, num(r[1], "P")?])))
                .collect::<Outcome<Vec<_>>>()?,
        );
        print(&obj(vec![
            ("p", pj),
            ("c", num(est.c, "c")?),
            ("limited_by", Value::from(est.limited_by.name())),
            ("certified", Value::Bool(est.certified)),
            ("method", Value::from(est.method.as_str())),
            ("candidate", num(est.candidate.min(f64::MAX), "the candidate")?),
            ("window_c", num(est.window_c, "the window bound")?),
        ]));
        return Ok(());
    }
    println!("Region of attraction of the origin of x1' = {}, x2' = {}", sf.x1, sf.x2);
    println!(
        "  V = x'Px with P = [[{}, {}], [{}, {}]]",
        fmt9(est.p[0][0]),
        fmt9(est.p[0][1]),
        fmt9(est.p[1][0]),
        fmt9(est.p[1][1])
    );
    println!(
        "  {{V <= {}}} is inside the window and inside {{dV/dt < 0}} (limited by {})",
        fmt9(est.c),
        est.limited_by.name()
    );
    println!("  {}", if est.certified { "certified by interval arithmetic" } else { "not certified (sampled only)" });
    println!("  {}", est.method);
    Ok(())
}
