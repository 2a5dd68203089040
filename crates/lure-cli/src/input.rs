//! Reading loop and system files (CLI.md, "Input files").

use crate::fail::{Failure, Outcome};
use lure_lti::{Complex64, Tf};
use lure_nonlinearities::{Element, ParamValue};
use lure_phaseplane::{ExprSystem, Window};
use std::path::Path;
use toml::{Table, Value};

/// Largest input file read, in bytes (a loop or system file is a few hundred bytes; the
/// bound keeps `lure analyze /dev/zero` from reading without end).
pub const MAX_FILE_BYTES: u64 = 16 << 20;

/// Largest expression accepted in a file or on the command line, in nodes (numbers, names and
/// operations). Every analysis evaluates its expressions millions of times; at this size the
/// slowest command (a phase portrait) still finishes in about two seconds.
pub const MAX_EXPRESSION_NODES: usize = 2000;

/// Checks the size of the expression `text` (in the variables `vars`) given for `field`.
///
/// A text that does not parse passes here: its own parser reports the syntax error.
pub fn expression_budget(text: &str, vars: &[&str], field: &str) -> Outcome<()> {
    if let Ok(f) = lure_expr::Function::parse(text, vars) {
        let n = f.expr().size();
        if n > MAX_EXPRESSION_NODES {
            return Err(Failure::input(format!(
                "{field}: the expression has {n} terms and operations, more than the limit of {MAX_EXPRESSION_NODES}"
            )));
        }
    }
    Ok(())
}

/// Reads and parses a TOML file (at most [`MAX_FILE_BYTES`]).
pub fn read_toml(path: &Path) -> Outcome<Table> {
    use std::io::Read;
    let cannot = |e: std::io::Error| Failure::input(format!("cannot read {}: {e}", path.display()));
    let file = std::fs::File::open(path).map_err(cannot)?;
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes).map_err(cannot)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(Failure::input(format!(
            "{}: the file is larger than {} MiB, the limit for an input file",
            path.display(),
            MAX_FILE_BYTES >> 20
        )));
    }
    let text = String::from_utf8(bytes)
        .map_err(|e| Failure::input(format!("cannot read {}: not UTF-8 text ({e})", path.display())))?;
    parse_toml(&text, &path.display().to_string())
}

/// Parses TOML text (`name` for the message).
pub fn parse_toml(text: &str, name: &str) -> Outcome<Table> {
    text.parse::<Table>().map_err(|e| {
        let msg = e.to_string();
        let first = msg.lines().next().unwrap_or("invalid TOML").to_string();
        let detail = msg.lines().rfind(|l| !l.trim().is_empty()).unwrap_or("").to_string();
        Failure::input(format!("{name} is not valid TOML: {first} {detail}"))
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
            Value::String(s) => {
                expression_budget(s, &["x"], &format!("nonlinearity.{k}"))?;
                ParamValue::Text(s.clone())
            }
            other => ParamValue::Number(number(other, &format!("nonlinearity.{k}"))?),
        };
        params.push((k.clone(), pv));
    }
    Element::from_params(&kind, &params).map(Some).map_err(|e| Failure::input(format!("nonlinearity: {e}")))
}

/// A loop file: plant and (optional) element.
pub fn read_loop(path: &Path) -> Outcome<(Tf, Option<Element>)> {
    loop_doc(&read_toml(path)?)
}

/// A loop from a parsed document.
pub fn loop_doc(doc: &Table) -> Outcome<(Tf, Option<Element>)> {
    check_keys(doc, "file", &["plant", "nonlinearity", "simulation"])
        .map_err(|f| Failure::input(f.message.replace("file.", "")))?;
    simulation_defaults(doc)?;
    Ok((plant(doc)?, element(doc)?))
}

/// Defaults for `lure simulate` from the file's `[simulation]` table: `t_end`, `y0` and `dt`
/// (each optional; the command line overrides them). Any other key is an error.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SimulationDefaults {
    /// Final time, s (> 0).
    pub t_end: Option<f64>,
    /// Initial plant output.
    pub y0: Option<f64>,
    /// Sample spacing, s (> 0).
    pub dt: Option<f64>,
}

/// Reads and checks `[simulation]`.
pub fn simulation_defaults(doc: &Table) -> Outcome<SimulationDefaults> {
    let Some(t) = section(doc, "simulation")? else { return Ok(SimulationDefaults::default()) };
    check_keys(t, "simulation", &["t_end", "y0", "dt"])?;
    let get = |k: &str, positive: bool| -> Outcome<Option<f64>> {
        let Some(v) = t.get(k) else { return Ok(None) };
        let field = format!("simulation.{k}");
        let x = number(v, &field)?;
        if !x.is_finite() || (positive && !(x > 0.0)) {
            let want = if positive { "a finite number > 0" } else { "a finite number" };
            return Err(Failure::input(format!("{field} must be {want} (got {x})")));
        }
        Ok(Some(x))
    };
    Ok(SimulationDefaults { t_end: get("t_end", true)?, y0: get("y0", false)?, dt: get("dt", true)? })
}

/// An element from its inline form.
pub fn inline_element(text: &str) -> Outcome<Element> {
    if let Ok(Element::Custom(c)) = Element::from_inline(text) {
        let n = c.function().expr().size();
        if n > MAX_EXPRESSION_NODES {
            return Err(Failure::input(format!(
                "ELEMENT: the expression has {n} terms and operations, more than the limit of {MAX_EXPRESSION_NODES}"
            )));
        }
    }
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

/// A planar system file: the expressions, the window, and the raw document.
pub struct SystemFile {
    /// $\dot x_1$ source.
    pub x1: String,
    /// $\dot x_2$ source.
    pub x2: String,
    /// The parsed system.
    pub system: ExprSystem,
    /// The window (default $[-5, 5]^2$).
    pub window: Window,
    /// The document (for optional tables such as `[lyapunov]`).
    pub doc: Table,
}

fn range(t: &Table, key: &str) -> Outcome<Option<[f64; 2]>> {
    let field = format!("window.{key}");
    match t.get(key) {
        None => Ok(None),
        Some(toml::Value::Array(a)) if a.len() == 2 => {
            let mut r = [0.0; 2];
            for (i, v) in a.iter().enumerate() {
                r[i] = match v {
                    toml::Value::Float(x) => *x,
                    toml::Value::Integer(x) => *x as f64,
                    _ => return Err(Failure::input(format!("{field}[{i}] must be a number"))),
                };
            }
            Ok(Some(r))
        }
        Some(_) => Err(Failure::input(format!("{field} must be [min, max]"))),
    }
}

/// Reads a `[system]` file.
pub fn read_system(path: &Path) -> Outcome<SystemFile> {
    system(read_toml(path)?)
}

/// A planar system from a parsed document.
pub fn system(doc: Table) -> Outcome<SystemFile> {
    for k in doc.keys() {
        if !["system", "window", "lyapunov"].contains(&k.as_str()) {
            return Err(Failure::input(format!("{k}: unknown table (allowed: system, window, lyapunov)")));
        }
    }
    match doc.get("lyapunov") {
        None => {}
        Some(toml::Value::Table(l)) => check_keys(l, "lyapunov", &["p"])?,
        Some(_) => return Err(Failure::input("[lyapunov] must be a table with p = [[p11, p12], [p21, p22]]")),
    }
    let Some(toml::Value::Table(sys)) = doc.get("system") else {
        return Err(Failure::input("missing [system] table with x1 = \"...\" and x2 = \"...\""));
    };
    for k in sys.keys() {
        if k != "x1" && k != "x2" {
            return Err(Failure::input(format!("system.{k}: unknown field (allowed: x1, x2)")));
        }
    }
    let get = |k: &str| -> Outcome<String> {
        match sys.get(k) {
            Some(toml::Value::String(s)) => Ok(s.clone()),
            Some(_) => Err(Failure::input(format!("system.{k} must be a string expression"))),
            None => Err(Failure::input(format!("system.{k}: missing"))),
        }
    };
    let (x1, x2) = (get("x1")?, get("x2")?);
    expression_budget(&x1, &["x1", "x2"], "system.x1")?;
    expression_budget(&x2, &["x1", "x2"], "system.x2")?;
    let system = ExprSystem::parse(&x1, &x2).map_err(|e| Failure::input(e.to_string()))?;
    let (r1, r2) = match doc.get("window") {
        None => (None, None),
        Some(toml::Value::Table(w)) => {
            for k in w.keys() {
                if k != "x1" && k != "x2" {
                    return Err(Failure::input(format!("window.{k}: unknown field (allowed: x1, x2)")));
                }
            }
            (range(w, "x1")?, range(w, "x2")?)
        }
        Some(_) => return Err(Failure::input("[window] must be a table")),
    };
    let window =
        Window::new(r1.unwrap_or([-5.0, 5.0]), r2.unwrap_or([-5.0, 5.0])).map_err(|e| Failure::input(e.to_string()))?;
    Ok(SystemFile { x1, x2, system, window, doc })
}
