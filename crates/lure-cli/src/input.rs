//! Reading loop and system files (CLI.md, "Input files").

use crate::fail::{Failure, Outcome};
use lure_lti::{Complex64, Tf};
use lure_nonlinearities::{Element, ParamValue};
use std::path::Path;
use toml::{Table, Value};

/// Reads and parses a TOML file.
pub fn read_toml(path: &Path) -> Outcome<Table> {
    let text =
        std::fs::read_to_string(path).map_err(|e| Failure::input(format!("cannot read {}: {e}", path.display())))?;
    text.parse::<Table>().map_err(|e| {
        let msg = e.to_string();
        let first = msg.lines().next().unwrap_or("invalid TOML").to_string();
        let detail = msg.lines().rfind(|l| !l.trim().is_empty()).unwrap_or("").to_string();
        Failure::input(format!("{} is not valid TOML: {first} {detail}", path.display()))
    })
}

pub fn number(v: &Value, field: &str) -> Outcome<f64> {
    match v {
        Value::Float(x) => Ok(*x),
        Value::Integer(i) => Ok(*i as f64),
        other => Err(Failure::input(format!("{field} must be a number (got {})", other.type_str()))),
    }
}

pub fn numbers(v: &Value, field: &str) -> Outcome<Vec<f64>> {
    let Value::Array(a) = v else {
        return Err(Failure::input(format!("{field} must be an array of numbers")));
    };
    a.iter().enumerate().map(|(i, x)| number(x, &format!("{field}[{i}]"))).collect()
}

fn roots_list(v: &Value, field: &str) -> Outcome<Vec<Complex64>> {
    let Value::Array(a) = v else {
        return Err(Failure::input(format!("{field} must be an array")));
    };
    let mut out = Vec::new();
    for (i, x) in a.iter().enumerate() {
        let f = format!("{field}[{i}]");
        match x {
            Value::Array(pair) if pair.len() == 2 => {
                let z = Complex64::new(number(&pair[0], &f)?, number(&pair[1], &f)?);
                out.push(z);
                if z.im != 0.0 {
                    out.push(z.conj());
                }
            }
            Value::Array(_) => return Err(Failure::input(format!("{f} must be a number or a pair [re, im]"))),
            other => out.push(Complex64::new(number(other, &f)?, 0.0)),
        }
    }
    Ok(out)
}

pub fn check_keys(t: &Table, section: &str, allowed: &[&str]) -> Outcome<()> {
    for k in t.keys() {
        if !allowed.contains(&k.as_str()) {
            return Err(Failure::input(format!("{section}.{k}: unknown field (allowed: {})", allowed.join(", "))));
        }
    }
    Ok(())
}

pub fn section<'a>(doc: &'a Table, name: &str) -> Outcome<Option<&'a Table>> {
    match doc.get(name) {
        None => Ok(None),
        Some(Value::Table(t)) => Ok(Some(t)),
        Some(_) => Err(Failure::input(format!("[{name}] must be a table"))),
    }
}

/// The `[plant]` table.
pub fn plant(doc: &Table) -> Outcome<Tf> {
    let t = section(doc, "plant")?.ok_or_else(|| Failure::input("missing [plant] table"))?;
    check_keys(t, "plant", &["num", "den", "zeros", "poles", "gain", "delay"])?;
    let lti = |e: lure_lti::LtiError| Failure::input(format!("plant: {e}"));
    let g = match (t.get("num"), t.get("den"), t.get("poles")) {
        (Some(n), Some(d), None) => {
            if t.contains_key("zeros") || t.contains_key("gain") {
                return Err(Failure::input("plant: give either num/den or zeros/poles/gain, not both"));
            }
            Tf::new(&numbers(n, "plant.num")?, &numbers(d, "plant.den")?).map_err(lti)?
        }
        (None, None, Some(p)) => {
            let z = match t.get("zeros") {
                Some(z) => roots_list(z, "plant.zeros")?,
                None => Vec::new(),
            };
            let k = match t.get("gain") {
                Some(k) => number(k, "plant.gain")?,
                None => 1.0,
            };
            Tf::from_zpk(&z, &roots_list(p, "plant.poles")?, k).map_err(lti)?
        }
        (Some(_), None, _) => return Err(Failure::input("plant.den: missing (num needs den)")),
        (None, Some(_), _) => return Err(Failure::input("plant.num: missing (den needs num)")),
        _ => return Err(Failure::input("plant: give num and den, or poles (with optional zeros and gain)")),
    };
    match t.get("delay") {
        Some(d) => g.with_delay(number(d, "plant.delay")?).map_err(|e| Failure::input(format!("plant.delay: {e}"))),
        None => Ok(g),
    }
}

/// The `[nonlinearity]` table, if present.
pub fn element(doc: &Table) -> Outcome<Option<Element>> {
    let Some(t) = section(doc, "nonlinearity")? else { return Ok(None) };
    let kind = match t.get("kind") {
        Some(Value::String(s)) => s.clone(),
        Some(_) => return Err(Failure::input("nonlinearity.kind must be a string")),
        None => return Err(Failure::input("nonlinearity.kind: missing")),
    };
    let mut params = Vec::new();
    for (k, v) in t {
        if k == "kind" {
            continue;
        }
        let pv = match v {
            Value::String(s) => ParamValue::Text(s.clone()),
            other => ParamValue::Number(number(other, &format!("nonlinearity.{k}"))?),
        };
        params.push((k.clone(), pv));
    }
    Element::from_params(&kind, &params).map(Some).map_err(|e| Failure::input(format!("nonlinearity: {e}")))
}

/// A loop file: plant and (optional) element.
pub fn read_loop(path: &Path) -> Outcome<(Tf, Option<Element>)> {
    let doc = read_toml(path)?;
    check_keys(&doc, "file", &["plant", "nonlinearity", "simulation"])
        .map_err(|f| Failure::input(f.message.replace("file.", "")))?;
    Ok((plant(&doc)?, element(&doc)?))
}

/// An element from its inline form.
pub fn inline_element(text: &str) -> Outcome<Element> {
    Element::from_inline(text).map_err(|e| Failure::input(format!("ELEMENT: {e}")))
}

/// A comma-separated list of numbers for option `name`.
pub fn number_list(text: &str, name: &str) -> Outcome<Vec<f64>> {
    text.split(',')
        .map(|s| {
            let s = s.trim();
            s.parse::<f64>().map_err(|_| Failure::input(format!("{name}: `{s}` is not a number")))
        })
        .collect()
}
