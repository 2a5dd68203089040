//! Reading loop, system and design files (TOML) and the inline forms of elements, number lists
//! and matrices (the formats of CLI.md, "Input files").
//!
//! This is the only module of the workspace that reads files: [`read_toml`] reads at most
//! [`MAX_FILE_BYTES`]. Every refusal is an [`IoError`] whose message (one line) names the
//! field at fault.
//!
//! ```
//! let lp = lure::io::loop_text("[plant]\nnum = [1]\nden = [1, 1]\n[nonlinearity]\nkind = \"relay\"\noutput = 1\n", "loop.toml")?;
//! assert_eq!(lp.plant.order(), 1);
//! assert!(lp.element.is_some());
//! let bad = lure::io::loop_text("[plant]\nnum = [1]\n", "loop.toml").unwrap_err();
//! assert_eq!(bad.to_string(), "plant.den: missing (num needs den)");
//! # Ok::<(), lure::io::IoError>(())
//! ```

use crate::nalgebra::DMatrix;
use lure_design::antiwindup::Pid;
use lure_design::autotune::RelayTest;
use lure_design::sliding::{SlidingMode, Surface};
use lure_design::DesignError;
use lure_expr::Function;
use lure_lti::{Complex64, Tf};
use lure_nonlinearities::{Element, ParamValue};
use lure_phaseplane::{ExprSystem, Window};
use lure_sim::switched::Actuator;
use std::path::Path;
use thiserror::Error;
use toml::{Table, Value};

/// Largest input file read, in bytes (a loop or system file is a few hundred bytes; the
/// bound keeps `lure analyze /dev/zero` from reading without end).
pub const MAX_FILE_BYTES: u64 = 16 << 20;

/// Largest expression accepted in a file or on the command line, in nodes (numbers, names and
/// operations). Every analysis evaluates its expressions millions of times; at this size the
/// slowest command (a phase portrait) still finishes in about two seconds.
pub const MAX_EXPRESSION_NODES: usize = 2000;

/// Why an input was refused. The message is one line and names the field (or the file).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IoError {
    /// The file cannot be read (`reason` from the operating system, or not UTF-8).
    #[error("cannot read {path}: {reason}")]
    Read {
        /// The file.
        path: String,
        /// What went wrong.
        reason: String,
    },
    /// The file is larger than [`MAX_FILE_BYTES`].
    #[error("{path}: the file is larger than {limit_mib} MiB, the limit for an input file")]
    TooLarge {
        /// The file.
        path: String,
        /// The limit in MiB.
        limit_mib: u64,
    },
    /// The text is not TOML.
    #[error("{name} is not valid TOML: {first} {detail}")]
    Toml {
        /// The file.
        name: String,
        /// The parser's first line.
        first: String,
        /// The parser's last non-empty line (where it failed).
        detail: String,
    },
    /// A field of the wrong type or out of its range: "`field` must be `want`".
    #[error("{field} must be {want}")]
    MustBe {
        /// The field, e.g. `plant.num[2]`.
        field: String,
        /// What it must be (and what it was).
        want: String,
    },
    /// A key no table of this kind has.
    #[error("{field}: unknown field (allowed: {allowed})")]
    UnknownField {
        /// The key with its table, e.g. `plant.nm`.
        field: String,
        /// The keys allowed there.
        allowed: String,
    },
    /// A top-level table no file of this kind has.
    #[error("{name}: unknown table (allowed: {allowed})")]
    UnknownTable {
        /// The table.
        name: String,
        /// The tables allowed.
        allowed: String,
    },
    /// A required table is absent.
    #[error("missing [{name}] table{hint}")]
    MissingTable {
        /// The table.
        name: String,
        /// What it must hold or who needs it (empty, or starting with a space).
        hint: String,
    },
    /// A field with a problem other than its type: "`field`: `problem`" (missing, inconsistent
    /// with another field, out of range).
    #[error("{field}: {problem}")]
    Field {
        /// The field (or table).
        field: String,
        /// What is wrong.
        problem: String,
    },
    /// A number that is not finite.
    #[error("{field} is not finite")]
    NotFinite {
        /// The field.
        field: String,
    },
    /// An expression larger than [`MAX_EXPRESSION_NODES`].
    #[error("{field}: the expression has {nodes} terms and operations, more than the limit of {limit}")]
    TooComplex {
        /// The field.
        field: String,
        /// Its size.
        nodes: usize,
        /// The limit.
        limit: usize,
    },
    /// The `[system]` expressions or the `[window]` are refused by the phase-plane crate.
    #[error(transparent)]
    System(#[from] lure_phaseplane::PhaseError),
    /// A signal level outside the range where the analysis keeps double precision.
    #[error("{field} = {value:e} is outside [1e-150, 1e150], where the analysis keeps double precision (rescale the loop's units)")]
    OutOfRange {
        /// The field.
        field: String,
        /// Its value.
        value: f64,
    },
    /// `sliding.coefficients` refused by the design crate (which names its argument).
    #[error("sliding.{source}")]
    SlidingArgument {
        /// The refusal.
        source: DesignError,
    },
    /// A design table refused by the design crate (`context` names the method).
    #[error("{context}: {source}")]
    Design {
        /// The method, e.g. `sliding`.
        context: String,
        /// The refusal.
        source: DesignError,
    },
}

impl IoError {
    /// Whether the input is at fault (every variant but a design computation that failed).
    pub fn is_input(&self) -> bool {
        match self {
            IoError::Design { source, .. } => design_is_input(source),
            _ => true,
        }
    }
}

/// Whether a design error is a refusal of the input (else an internal failure).
pub(crate) fn design_is_input(e: &DesignError) -> bool {
    matches!(
        e,
        DesignError::InvalidParameter { .. }
            | DesignError::Dimension { .. }
            | DesignError::Plant(_)
            | DesignError::Unsupported(_)
            | DesignError::Expression { .. }
            | DesignError::Horizon { .. }
            | DesignError::NoOscillation(_)
            | DesignError::Lti(_)
            | DesignError::NoEquilibrium { .. }
    )
}

fn field(field: impl Into<String>, problem: impl Into<String>) -> IoError {
    IoError::Field { field: field.into(), problem: problem.into() }
}

fn must_be(field: impl Into<String>, want: impl Into<String>) -> IoError {
    IoError::MustBe { field: field.into(), want: want.into() }
}

/// Result of reading an input.
pub type IoResult<T> = Result<T, IoError>;

/// Checks the size of the expression `text` (in the variables `vars`) given for `field`.
///
/// A text that does not parse passes here: its own parser reports the syntax error.
///
/// # Errors
/// [`IoError::TooComplex`].
pub fn expression_budget(text: &str, vars: &[&str], field: &str) -> IoResult<()> {
    if let Ok(f) = Function::parse(text, vars) {
        let n = f.expr().size();
        if n > MAX_EXPRESSION_NODES {
            return Err(IoError::TooComplex { field: field.into(), nodes: n, limit: MAX_EXPRESSION_NODES });
        }
    }
    Ok(())
}

/// Reads and parses a TOML file (at most [`MAX_FILE_BYTES`]).
///
/// # Errors
/// [`IoError::Read`], [`IoError::TooLarge`], [`IoError::Toml`].
pub fn read_toml(path: &Path) -> IoResult<Table> {
    use std::io::Read as _;
    let cannot = |e: std::io::Error| IoError::Read { path: path.display().to_string(), reason: e.to_string() };
    let file = std::fs::File::open(path).map_err(cannot)?;
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes).map_err(cannot)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(IoError::TooLarge { path: path.display().to_string(), limit_mib: MAX_FILE_BYTES >> 20 });
    }
    let text = String::from_utf8(bytes)
        .map_err(|e| IoError::Read { path: path.display().to_string(), reason: format!("not UTF-8 text ({e})") })?;
    parse_toml(&text, &path.display().to_string())
}

/// Parses TOML text (`name` for the message).
///
/// # Errors
/// [`IoError::Toml`].
pub fn parse_toml(text: &str, name: &str) -> IoResult<Table> {
    text.parse::<Table>().map_err(|e| {
        let msg = e.to_string();
        let first = msg.lines().next().unwrap_or("invalid TOML").to_string();
        let detail = msg.lines().rfind(|l| !l.trim().is_empty()).unwrap_or("").to_string();
        IoError::Toml { name: name.into(), first, detail }
    })
}

/// A number (float or integer) for `field`.
///
/// # Errors
/// [`IoError::MustBe`] for any other value.
pub fn number(v: &Value, field: &str) -> IoResult<f64> {
    match v {
        Value::Float(x) => Ok(*x),
        Value::Integer(i) => Ok(*i as f64),
        other => Err(must_be(field, format!("a number (got {})", other.type_str()))),
    }
}

/// An array of numbers for `field`.
///
/// # Errors
/// [`IoError::MustBe`], naming the entry at fault.
pub fn numbers(v: &Value, field: &str) -> IoResult<Vec<f64>> {
    let Value::Array(a) = v else {
        return Err(must_be(field, "an array of numbers"));
    };
    a.iter().enumerate().map(|(i, x)| number(x, &format!("{field}[{i}]"))).collect()
}

/// A list of roots, each a number or a pair `[re, im]` (which stands for the conjugate pair).
///
/// # Errors
/// [`IoError::MustBe`], naming the entry at fault.
pub fn roots_list(v: &Value, field: &str) -> IoResult<Vec<Complex64>> {
    let Value::Array(a) = v else {
        return Err(must_be(field, "an array"));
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
            Value::Array(_) => return Err(must_be(f, "a number or a pair [re, im]")),
            other => out.push(Complex64::new(number(other, &f)?, 0.0)),
        }
    }
    Ok(out)
}

/// Refuses a key of table `section` that is not in `allowed`.
///
/// # Errors
/// [`IoError::UnknownField`].
pub fn check_keys(t: &Table, section: &str, allowed: &[&str]) -> IoResult<()> {
    for k in t.keys() {
        if !allowed.contains(&k.as_str()) {
            return Err(IoError::UnknownField { field: format!("{section}.{k}"), allowed: allowed.join(", ") });
        }
    }
    Ok(())
}

/// Refuses a top-level key of a file that is not in `allowed` (the message names the key alone).
fn check_file_keys(doc: &Table, allowed: &[&str]) -> IoResult<()> {
    check_keys(doc, "file", allowed).map_err(|e| match e {
        IoError::UnknownField { field, allowed } => {
            IoError::UnknownField { field: field.replace("file.", ""), allowed: allowed.replace("file.", "") }
        }
        other => other,
    })
}

/// Table `name` of `doc`, if present.
///
/// # Errors
/// [`IoError::MustBe`] when `name` is not a table.
pub fn section<'a>(doc: &'a Table, name: &str) -> IoResult<Option<&'a Table>> {
    match doc.get(name) {
        None => Ok(None),
        Some(Value::Table(t)) => Ok(Some(t)),
        Some(_) => Err(must_be(format!("[{name}]"), "a table")),
    }
}

fn table<'a>(doc: &'a Table, name: &str) -> IoResult<&'a Table> {
    section(doc, name)?.ok_or_else(|| IoError::MissingTable { name: name.into(), hint: String::new() })
}

fn opt_number(t: &Table, section: &str, key: &str) -> IoResult<Option<f64>> {
    t.get(key).map(|v| number(v, &format!("{section}.{key}"))).transpose()
}

fn req_number(t: &Table, section: &str, key: &str) -> IoResult<f64> {
    opt_number(t, section, key)?.ok_or_else(|| field(format!("{section}.{key}"), "missing"))
}

/// A plant given by its zeros, poles and gain (kept for analyses that use the factors).
#[derive(Debug, Clone, PartialEq)]
pub struct Factors {
    /// Zeros (conjugates included).
    pub zeros: Vec<Complex64>,
    /// Poles (conjugates included).
    pub poles: Vec<Complex64>,
    /// Gain.
    pub gain: f64,
}

fn plant_with_factors(doc: &Table) -> IoResult<(Tf, Option<Factors>)> {
    let t = table(doc, "plant")?;
    check_keys(t, "plant", &["num", "den", "zeros", "poles", "gain", "delay"])?;
    let lti = |e: lure_lti::LtiError| field("plant", e.to_string());
    let (g, factors) = match (t.get("num"), t.get("den"), t.get("poles")) {
        (Some(n), Some(d), None) => {
            if t.contains_key("zeros") || t.contains_key("gain") {
                return Err(field("plant", "give either num/den or zeros/poles/gain, not both"));
            }
            (Tf::new(&numbers(n, "plant.num")?, &numbers(d, "plant.den")?).map_err(lti)?, None)
        }
        (None, None, Some(p)) => {
            let zeros = match t.get("zeros") {
                Some(z) => roots_list(z, "plant.zeros")?,
                None => Vec::new(),
            };
            let gain = match t.get("gain") {
                Some(k) => number(k, "plant.gain")?,
                None => 1.0,
            };
            let poles = roots_list(p, "plant.poles")?;
            let g = Tf::from_zpk(&zeros, &poles, gain).map_err(lti)?;
            (g, Some(Factors { zeros, poles, gain }))
        }
        (Some(_), None, _) => return Err(field("plant.den", "missing (num needs den)")),
        (None, Some(_), _) => return Err(field("plant.num", "missing (den needs num)")),
        _ => return Err(field("plant", "give num and den, or poles (with optional zeros and gain)")),
    };
    match t.get("delay") {
        Some(d) => {
            let g = g.with_delay(number(d, "plant.delay")?).map_err(|e| field("plant.delay", e.to_string()))?;
            Ok((g, factors))
        }
        None => Ok((g, factors)),
    }
}

/// The `[plant]` table of a parsed document: `num`/`den` or `zeros`/`poles`/`gain`, and `delay`.
///
/// # Errors
/// The first field at fault.
pub fn plant(doc: &Table) -> IoResult<Tf> {
    plant_with_factors(doc).map(|(g, _)| g)
}

/// The `[nonlinearity]` table of a parsed document, if present.
///
/// # Errors
/// The first field at fault.
pub fn element(doc: &Table) -> IoResult<Option<Element>> {
    let Some(t) = section(doc, "nonlinearity")? else { return Ok(None) };
    let kind = match t.get("kind") {
        Some(Value::String(s)) => s.clone(),
        Some(_) => return Err(must_be("nonlinearity.kind", "a string")),
        None => return Err(field("nonlinearity.kind", "missing")),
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
    Element::from_params(&kind, &params).map(Some).map_err(|e| field("nonlinearity", e.to_string()))
}

/// Defaults for a simulation from the file's `[simulation]` table: `t_end`, `y0` and `dt`
/// (each optional). Any other key is an error.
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
///
/// # Errors
/// The first field at fault.
pub fn simulation_defaults(doc: &Table) -> IoResult<SimulationDefaults> {
    let Some(t) = section(doc, "simulation")? else { return Ok(SimulationDefaults::default()) };
    check_keys(t, "simulation", &["t_end", "y0", "dt"])?;
    let get = |k: &str, positive: bool| -> IoResult<Option<f64>> {
        let Some(v) = t.get(k) else { return Ok(None) };
        let name = format!("simulation.{k}");
        let x = number(v, &name)?;
        if !x.is_finite() || (positive && !(x > 0.0)) {
            let want = if positive { "a finite number > 0" } else { "a finite number" };
            return Err(must_be(name, format!("{want} (got {x})")));
        }
        Ok(Some(x))
    };
    Ok(SimulationDefaults { t_end: get("t_end", true)?, y0: get("y0", false)?, dt: get("dt", true)? })
}

/// A loop file: `[plant]`, optional `[nonlinearity]` and `[simulation]`.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopFile {
    /// The plant $G$.
    pub plant: Tf,
    /// Its zeros, poles and gain when the file gives them (exact for the sector analysis).
    pub factors: Option<Factors>,
    /// The element $f$, if the file has one.
    pub element: Option<Element>,
    /// The `[simulation]` table.
    pub simulation: SimulationDefaults,
}

impl LoopFile {
    /// The element, or [`IoError::MissingTable`] saying which command (`who`) needs it.
    ///
    /// # Errors
    /// When the file has no `[nonlinearity]` table.
    pub fn require_element(&self, who: &str) -> IoResult<&Element> {
        self.element.as_ref().ok_or_else(|| IoError::MissingTable {
            name: "nonlinearity".into(),
            hint: format!(" ({who} needs the loop's element)"),
        })
    }
}

/// Reads a loop file.
///
/// # Errors
/// The file cannot be read, or the first field at fault.
pub fn read_loop(path: &Path) -> IoResult<LoopFile> {
    loop_doc(&read_toml(path)?)
}

/// A loop from TOML text (`name` for the messages).
///
/// # Errors
/// As [`read_loop`].
pub fn loop_text(text: &str, name: &str) -> IoResult<LoopFile> {
    loop_doc(&parse_toml(text, name)?)
}

/// A loop from a parsed document.
///
/// # Errors
/// The first field at fault.
pub fn loop_doc(doc: &Table) -> IoResult<LoopFile> {
    check_file_keys(doc, &["plant", "nonlinearity", "simulation"])?;
    let simulation = simulation_defaults(doc)?;
    let (plant, factors) = plant_with_factors(doc)?;
    Ok(LoopFile { plant, factors, element: element(doc)?, simulation })
}

/// An element from its inline form, e.g. `relay(output=1, hysteresis=0.2)`.
///
/// # Errors
/// [`IoError::Field`] naming `ELEMENT`, or [`IoError::TooComplex`].
pub fn inline_element(text: &str) -> IoResult<Element> {
    if let Ok(Element::Custom(c)) = Element::from_inline(text) {
        let n = c.function().expr().size();
        if n > MAX_EXPRESSION_NODES {
            return Err(IoError::TooComplex { field: "ELEMENT".into(), nodes: n, limit: MAX_EXPRESSION_NODES });
        }
    }
    Element::from_inline(text).map_err(|e| field("ELEMENT", e.to_string()))
}

/// A comma-separated list of numbers for option `name`.
///
/// # Errors
/// [`IoError::Field`] quoting the entry that is not a number.
pub fn number_list(text: &str, name: &str) -> IoResult<Vec<f64>> {
    text.split(',')
        .map(|s| {
            let s = s.trim();
            s.parse::<f64>().map_err(|_| field(name, format!("`{s}` is not a number")))
        })
        .collect()
}

/// A square matrix by rows, `'0,1;-2,-3'` (rows separated by `;`), for option `name`.
///
/// # Errors
/// [`IoError::Field`]: an entry that is not a finite number, a ragged or non-square matrix.
pub fn matrix(text: &str, name: &str) -> IoResult<DMatrix<f64>> {
    let rows: Vec<Vec<f64>> = text
        .split(';')
        .enumerate()
        .map(|(i, r)| {
            r.split(',')
                .enumerate()
                .map(|(j, s)| {
                    let s = s.trim();
                    match s.parse::<f64>() {
                        Ok(v) if v.is_finite() => Ok(v),
                        Ok(v) => Err(field(name, format!("entry ({}, {}) is not finite ({v})", i + 1, j + 1))),
                        Err(_) => Err(field(name, format!("entry ({}, {}) `{s}` is not a number", i + 1, j + 1))),
                    }
                })
                .collect::<IoResult<Vec<f64>>>()
        })
        .collect::<IoResult<_>>()?;
    let n = rows.len();
    for (i, r) in rows.iter().enumerate() {
        if r.len() != rows[0].len() {
            return Err(field(
                name,
                format!("row {} has {} entries but row 1 has {} (ragged matrix)", i + 1, r.len(), rows[0].len()),
            ));
        }
    }
    let m = rows[0].len();
    if n != m {
        return Err(field(name, format!("the matrix must be square (got {n}x{m})")));
    }
    Ok(DMatrix::from_fn(n, n, |i, j| rows[i][j]))
}

/// A sector `K1,K2` for option `--sector` (`inf` for an unbounded `K2`).
///
/// # Errors
/// [`IoError::MustBe`] or [`IoError::Field`].
pub fn sector_bounds(text: &str) -> IoResult<(f64, f64)> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 2 {
        return Err(must_be("--sector", format!("K1,K2 (got `{text}`)")));
    }
    let p = |s: &str, name: &str| -> IoResult<f64> {
        match s {
            "inf" | "+inf" | "infinity" => Ok(f64::INFINITY),
            _ => s.parse::<f64>().map_err(|_| field("--sector", format!("{name} `{s}` is not a number"))),
        }
    };
    Ok((p(parts[0], "K1")?, p(parts[1], "K2")?))
}

/// A planar system file: `[system]` with `x1`, `x2`, optional `[window]` and `[lyapunov]`.
#[derive(Debug, Clone)]
pub struct SystemFile {
    /// $\dot x_1$ source.
    pub x1: String,
    /// $\dot x_2$ source.
    pub x2: String,
    /// The parsed system.
    pub system: ExprSystem,
    /// The window (default $[-5, 5]^2$).
    pub window: Window,
    /// The `[lyapunov]` table, read by [`SystemFile::lyapunov_p`].
    lyapunov: Option<Table>,
    /// The `[forcing]` table of a periodically forced system (one whose expressions use `t`).
    pub forcing: Option<Forcing>,
    /// The `[parameters]` (allowed with `[forcing]`), substituted into the expressions.
    pub parameters: Vec<(String, f64)>,
}

/// The `[forcing]` table: `frequency` $\omega$ (required when an expression uses `t`) and
/// `periods` (orbits of period $k \cdot 2\pi/\omega$ for $k = 1, \dots$, `periods`; default 3).
///
/// lure cannot prove that an expression in `t` has the period $2\pi/\omega$: it takes the
/// stated $\omega$ as the forcing frequency (and refuses the file when a sampled check of
/// $f(t + T, x) = f(t, x)$ fails, in `lure portrait`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Forcing {
    /// $\omega$ in rad/s.
    pub frequency: f64,
    /// The largest $k$.
    pub periods: usize,
}

/// Reserved names a parameter may not take.
const RESERVED: [&str; 15] =
    ["x1", "x2", "t", "pi", "e", "sin", "cos", "tan", "exp", "ln", "sqrt", "abs", "sgn", "sat", "satslope"];

fn forcing_table(doc: &Table, uses_t: bool) -> IoResult<Option<Forcing>> {
    let f = match doc.get("forcing") {
        None if uses_t => {
            return Err(field(
                "forcing.frequency",
                "missing: the system uses t, so give [forcing] frequency = omega (rad/s); lure takes 2*pi/omega as the period of the forcing",
            ))
        }
        None => return Ok(None),
        Some(Value::Table(f)) => f,
        Some(_) => return Err(must_be("[forcing]", "a table with frequency = omega")),
    };
    check_keys(f, "forcing", &["frequency", "periods"])?;
    if !uses_t {
        return Err(field("[forcing]", "the system does not use t: an autonomous system has no forcing"));
    }
    let omega = f.get("frequency").ok_or_else(|| field("forcing.frequency", "missing"))?;
    let omega = number(omega, "forcing.frequency")?;
    if !(omega.is_finite() && omega > 0.0) {
        return Err(must_be("forcing.frequency", "a finite number > 0 (rad/s)"));
    }
    let periods = match f.get("periods") {
        None => 3,
        Some(Value::Integer(k)) if (1..=lure_phaseplane::forced::MAX_K as i64).contains(k) => *k as usize,
        Some(_) => {
            return Err(must_be("forcing.periods", format!("an integer from 1 to {}", lure_phaseplane::forced::MAX_K)))
        }
    };
    Ok(Some(Forcing { frequency: omega, periods }))
}

fn parameters_table(doc: &Table) -> IoResult<Vec<(String, f64)>> {
    let mut out = Vec::new();
    let Some(p) = section(doc, "parameters")? else { return Ok(out) };
    for (k, v) in p {
        let name = format!("parameters.{k}");
        let ident = k.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !ident || RESERVED.contains(&k.as_str()) {
            return Err(field(
                name,
                "a parameter is a name (letters, digits, _) other than x1, x2, t, pi, e and the functions",
            ));
        }
        let x = number(v, &name)?;
        if !x.is_finite() {
            return Err(IoError::NotFinite { field: name });
        }
        out.push((k.clone(), x));
    }
    Ok(out)
}

impl SystemFile {
    /// The matrix `lyapunov.p = [[p11, p12], [p21, p22]]`, if the file gives one.
    ///
    /// # Errors
    /// [`IoError::MustBe`] or [`IoError::Field`] for a malformed or non-finite matrix.
    pub fn lyapunov_p(&self) -> IoResult<Option<[[f64; 2]; 2]>> {
        let Some(l) = &self.lyapunov else { return Ok(None) };
        let Some(p) = l.get("p") else { return Ok(None) };
        let bad = || must_be("lyapunov.p", "[[p11, p12], [p21, p22]] (numbers)");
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
                    return Err(IoError::NotFinite { field: format!("lyapunov.p[{i}][{j}]") });
                }
            }
        }
        Ok(Some(m))
    }
}

fn range(t: &Table, key: &str) -> IoResult<Option<[f64; 2]>> {
    let name = format!("window.{key}");
    match t.get(key) {
        None => Ok(None),
        Some(Value::Array(a)) if a.len() == 2 => {
            let mut r = [0.0; 2];
            for (i, v) in a.iter().enumerate() {
                r[i] = match v {
                    Value::Float(x) => *x,
                    Value::Integer(x) => *x as f64,
                    _ => return Err(must_be(format!("{name}[{i}]"), "a number")),
                };
            }
            Ok(Some(r))
        }
        Some(_) => Err(must_be(name, "[min, max]")),
    }
}

/// Reads a planar system file.
///
/// # Errors
/// The file cannot be read, or the first field at fault.
pub fn read_system(path: &Path) -> IoResult<SystemFile> {
    system_doc(read_toml(path)?)
}

/// A planar system from TOML text (`name` for the messages).
///
/// # Errors
/// As [`read_system`].
pub fn system_text(text: &str, name: &str) -> IoResult<SystemFile> {
    system_doc(parse_toml(text, name)?)
}

/// A planar system from a parsed document.
///
/// # Errors
/// The first field at fault.
pub fn system_doc(doc: Table) -> IoResult<SystemFile> {
    for k in doc.keys() {
        if !["system", "window", "lyapunov", "forcing", "parameters"].contains(&k.as_str()) {
            return Err(IoError::UnknownTable {
                name: k.clone(),
                allowed: "system, window, lyapunov, forcing, parameters".into(),
            });
        }
    }
    if doc.contains_key("parameters") && !doc.contains_key("forcing") {
        return Err(field("[parameters]", "a planar file takes [parameters] together with [forcing] only"));
    }
    let parameters = parameters_table(&doc)?;
    let lyapunov = match doc.get("lyapunov") {
        None => None,
        Some(Value::Table(l)) => {
            check_keys(l, "lyapunov", &["p"])?;
            Some(l.clone())
        }
        Some(_) => return Err(must_be("[lyapunov]", "a table with p = [[p11, p12], [p21, p22]]")),
    };
    let Some(Value::Table(sys)) = doc.get("system") else {
        return Err(IoError::MissingTable {
            name: "system".into(),
            hint: " with x1 = \"...\" and x2 = \"...\"".into(),
        });
    };
    for k in sys.keys() {
        if k != "x1" && k != "x2" {
            return Err(IoError::UnknownField { field: format!("system.{k}"), allowed: "x1, x2".into() });
        }
    }
    let get = |k: &str| -> IoResult<String> {
        match sys.get(k) {
            Some(Value::String(s)) => Ok(s.clone()),
            Some(_) => Err(must_be(format!("system.{k}"), "a string expression")),
            None => Err(field(format!("system.{k}"), "missing")),
        }
    };
    let (x1, x2) = (get("x1")?, get("x2")?);
    let mut vars = vec!["x1", "x2", "t"];
    vars.extend(parameters.iter().map(|(k, _)| k.as_str()));
    expression_budget(&x1, &vars, "system.x1")?;
    expression_budget(&x2, &vars, "system.x2")?;
    let system = ExprSystem::parse_with_parameters(&x1, &x2, &parameters)?;
    let uses_t = system.functions().iter().any(|f| f.uses(2));
    let forcing = forcing_table(&doc, uses_t)?;
    let (r1, r2) = match doc.get("window") {
        None => (None, None),
        Some(Value::Table(w)) => {
            for k in w.keys() {
                if k != "x1" && k != "x2" {
                    return Err(IoError::UnknownField { field: format!("window.{k}"), allowed: "x1, x2".into() });
                }
            }
            (range(w, "x1")?, range(w, "x2")?)
        }
        Some(_) => return Err(must_be("[window]", "a table")),
    };
    let window = Window::new(r1.unwrap_or([-5.0, 5.0]), r2.unwrap_or([-5.0, 5.0]))?;
    Ok(SystemFile { x1, x2, system, window, lyapunov, forcing, parameters })
}

/// A sliding-mode design file: `[plant]` and `[sliding]`.
#[derive(Debug, Clone)]
pub struct SlidingFile {
    /// The plant $b_0/P(s)$.
    pub plant: Tf,
    /// The controller (surface, amplitude, boundary layer, actuator).
    pub mode: SlidingMode,
    /// The relay amplitude $M$.
    pub amplitude: f64,
    /// The boundary layer $\phi$ of `sat(s/phi)`, if any.
    pub boundary_layer: Option<f64>,
    /// The actuator between the relay and the plant.
    pub actuator: Actuator,
    /// The initial state (default $x_1 = 1$, the rest 0).
    pub x0: Vec<f64>,
    /// The end of the run, s (default 10).
    pub t_end: f64,
    /// A matched disturbance $d(t)$, if any.
    pub disturbance: Option<Function>,
}

fn design(context: &str) -> impl Fn(DesignError) -> IoError + '_ {
    move |e| IoError::Design { context: context.into(), source: e }
}

/// Reads a sliding-mode design file.
///
/// # Errors
/// The file cannot be read, or the first field at fault.
pub fn read_sliding(path: &Path) -> IoResult<SlidingFile> {
    sliding_doc(&read_toml(path)?)
}

/// A sliding-mode design from a parsed document.
///
/// # Errors
/// The first field at fault (fields are checked in the order of CLI.md).
pub fn sliding_doc(doc: &Table) -> IoResult<SlidingFile> {
    check_file_keys(doc, &["plant", "sliding"])?;
    let g = plant(doc)?;
    let t = table(doc, "sliding")?;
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
    let fail = design("sliding");
    let surface = match (t.get("coefficients"), opt_number(t, "sliding", "lambda")?) {
        (Some(c), None) => Surface::from_coefficients(&numbers(c, "sliding.coefficients")?).map_err(|e| match e {
            // The library names its argument; the file's field is sliding.coefficients.
            DesignError::InvalidParameter { .. } | DesignError::Dimension { .. } => {
                IoError::SlidingArgument { source: e }
            }
            other => design("sliding")(other),
        })?,
        (None, Some(l)) => {
            let form = match t.get("form") {
                None => "rate".to_string(),
                Some(Value::String(s)) => s.clone(),
                Some(_) => return Err(must_be("sliding.form", "\"rate\" or \"position\"")),
            };
            match form.as_str() {
                "rate" => Surface::rate(n, l).map_err(&fail)?,
                "position" => Surface::position(n, l).map_err(&fail)?,
                other => {
                    return Err(field(
                        "sliding.form",
                        format!("`{other}` is not \"rate\" (s = x' + lambda x) or \"position\" (s = x + lambda x')"),
                    ))
                }
            }
        }
        (Some(_), Some(_)) => return Err(field("sliding", "give lambda or coefficients, not both")),
        (None, None) => return Err(field("sliding.lambda", "missing (or give sliding.coefficients)")),
    };
    let amplitude = req_number(t, "sliding", "amplitude")?;
    let phi = opt_number(t, "sliding", "boundary_layer")?;
    let lag_order = match opt_number(t, "sliding", "actuator_lag_order")? {
        None => 1,
        Some(q) if (1.0..=8.0).contains(&q) && q.fract() == 0.0 => q as usize,
        Some(q) => return Err(must_be("sliding.actuator_lag_order", format!("an integer 1..8 (got {q})"))),
    };
    let actuator = Actuator {
        delay: opt_number(t, "sliding", "actuator_delay")?.unwrap_or(0.0),
        lag: opt_number(t, "sliding", "actuator_lag")?.unwrap_or(0.0),
        lag_order,
    };
    let mode = SlidingMode::new(&g, surface, amplitude, phi, actuator).map_err(&fail)?;
    let x0 = match t.get("x0") {
        Some(v) => numbers(v, "sliding.x0")?,
        None => {
            let mut x = vec![0.0; n];
            x[0] = 1.0;
            x
        }
    };
    let t_end = opt_number(t, "sliding", "t_end")?.unwrap_or(10.0);
    let disturbance = match t.get("disturbance") {
        None => None,
        Some(Value::String(s)) => {
            Some(Function::parse(s, &["t"]).map_err(|e| field("sliding.disturbance", e.to_string()))?)
        }
        Some(_) => return Err(must_be("sliding.disturbance", "a string (an expression in t)")),
    };
    Ok(SlidingFile { plant: g, mode, amplitude, boundary_layer: phi, actuator, x0, t_end, disturbance })
}

/// An anti-windup design file: `[plant]`, `[controller]`, `[actuator]`, optional `[antiwindup]`.
#[derive(Debug, Clone, PartialEq)]
pub struct AntiwindupFile {
    /// The plant.
    pub plant: Tf,
    /// The PI(D) controller.
    pub pid: Pid,
    /// The actuator's limits (min, max).
    pub limits: (f64, f64),
    /// The reference step (default 1).
    pub step: f64,
    /// The end of the runs, s (default 50).
    pub t_end: f64,
    /// The back-calculation tracking time, if given.
    pub tracking_time: Option<f64>,
}

/// Reads an anti-windup design file.
///
/// # Errors
/// The file cannot be read, or the first field at fault.
pub fn read_antiwindup(path: &Path) -> IoResult<AntiwindupFile> {
    antiwindup_doc(&read_toml(path)?)
}

/// An anti-windup design from a parsed document.
///
/// # Errors
/// The first field at fault.
pub fn antiwindup_doc(doc: &Table) -> IoResult<AntiwindupFile> {
    check_file_keys(doc, &["plant", "controller", "actuator", "antiwindup"])?;
    let g = plant(doc)?;
    let c = table(doc, "controller")?;
    check_keys(c, "controller", &["kp", "ti", "td", "n"])?;
    let pid = Pid {
        kp: req_number(c, "controller", "kp")?,
        ti: req_number(c, "controller", "ti")?,
        td: opt_number(c, "controller", "td")?.unwrap_or(0.0),
        n: opt_number(c, "controller", "n")?.unwrap_or(10.0),
    };
    let a = table(doc, "actuator")?;
    check_keys(a, "actuator", &["min", "max"])?;
    let limits = (req_number(a, "actuator", "min")?, req_number(a, "actuator", "max")?);
    let (step, t_end, tracking_time) = match section(doc, "antiwindup")? {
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
    Ok(AntiwindupFile { plant: g, pid, limits, step, t_end, tracking_time })
}

/// A relay-autotuning design file: `[plant]` (dead time allowed) and optional `[relay]`.
#[derive(Debug, Clone, PartialEq)]
pub struct AutotuneFile {
    /// The plant.
    pub plant: Tf,
    /// The relay experiment (default: output 1, no hysteresis).
    pub test: RelayTest,
}

/// Reads a relay-autotuning design file.
///
/// # Errors
/// The file cannot be read, or the first field at fault.
pub fn read_autotune(path: &Path) -> IoResult<AutotuneFile> {
    autotune_doc(&read_toml(path)?)
}

/// A relay-autotuning design from a parsed document.
///
/// # Errors
/// The first field at fault; a relay amplitude outside $[10^{-150}, 10^{150}]$.
pub fn autotune_doc(doc: &Table) -> IoResult<AutotuneFile> {
    check_file_keys(doc, &["plant", "relay"])?;
    let g = plant(doc)?;
    let test = match section(doc, "relay")? {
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
        return Err(IoError::OutOfRange { field: "relay.amplitude".into(), value: test.amplitude });
    }
    Ok(AutotuneFile { plant: g, test })
}

/// A describing-function compensation file: `[plant]`, `[nonlinearity]`, optional
/// `[compensate] margin`.
#[derive(Debug, Clone, PartialEq)]
pub struct CompensateFile {
    /// The plant.
    pub plant: Tf,
    /// The element.
    pub element: Element,
    /// The gain margin required of the compensated loop (default 2).
    pub margin: f64,
}

/// Reads a compensation file.
///
/// # Errors
/// The file cannot be read, or the first field at fault.
pub fn read_compensate(path: &Path) -> IoResult<CompensateFile> {
    compensate_doc(&read_toml(path)?)
}

/// A compensation design from a parsed document.
///
/// # Errors
/// The first field at fault.
pub fn compensate_doc(doc: &Table) -> IoResult<CompensateFile> {
    check_file_keys(doc, &["plant", "nonlinearity", "compensate"])?;
    let g = plant(doc)?;
    let e = element(doc)?.ok_or_else(|| IoError::MissingTable { name: "nonlinearity".into(), hint: String::new() })?;
    let margin = match section(doc, "compensate")? {
        Some(t) => {
            check_keys(t, "compensate", &["margin"])?;
            opt_number(t, "compensate", "margin")?.unwrap_or(2.0)
        }
        None => 2.0,
    };
    Ok(CompensateFile { plant: g, element: e, margin })
}

/// A gain-scheduling design file (`lure design schedule`): an $n$-state plant with one input
/// and one output ([`state_system_doc`]: `[system]`, `[parameters]`, `[inputs]` u1,
/// `[outputs]` y1, `[window]`), a `[schedule]` table and an optional `[actuator]`:
///
/// ```toml
/// [schedule]
/// range = [0.5, 5.0]   # the set points of y1 covered (the scheduling variable)
/// points = 10          # operating points, 2 ... 100
/// method = "pi"        # "pi" (bandwidth, or wn and zeta) or "state_feedback" (poles)
/// bandwidth = 0.5      # pi: the zero cancels the local pole, closed loop wc/(s + wc)
/// from = 0.5           # the transition simulated: set point from -> to
/// to = 5.0
/// t_end = 60.0
/// [actuator]           # optional limits of u1
/// min = 0.0
/// ```
///
/// ```
/// let text = concat!(
///     "[system]\nx1 = \"(u1 - k*sqrt(x1))/a\"\n[parameters]\na = 2.0\nk = 0.5\n[inputs]\nu1 = 0.5\n",
///     "[outputs]\ny1 = \"x1\"\n[window]\nx1 = [0.01, 10.0]\n",
///     "[schedule]\nrange = [0.5, 5.0]\npoints = 4\nmethod = \"pi\"\nwn = 0.2\nzeta = 0.7\nfrom = 0.5\nto = 5.0\nt_end = 60.0\n",
/// );
/// let f = lure::io::schedule_text(text, "tank.toml")?;
/// assert_eq!((f.schedule.points, f.schedule.method.name()), (4, "pi"));
/// let bad = lure::io::schedule_text(&text.replace("\"pi\"", "\"lqr\""), "tank.toml").unwrap_err();
/// assert_eq!(bad.to_string(), "schedule.method: `lqr` is not \"pi\" or \"state_feedback\"");
/// # Ok::<(), lure::io::IoError>(())
/// ```
#[derive(Debug, Clone)]
pub struct ScheduleFile {
    /// The plant.
    pub system: StateSystemFile,
    /// The schedule, the transition and the actuator's limits.
    pub schedule: lure_design::schedule::Schedule,
}

/// Reads a gain-scheduling design file.
///
/// # Errors
/// The file cannot be read, or the first field at fault.
pub fn read_schedule(path: &Path) -> IoResult<ScheduleFile> {
    schedule_doc(&read_toml(path)?)
}

/// A gain-scheduling design from TOML text (`name` for the messages).
///
/// # Errors
/// As [`read_schedule`].
pub fn schedule_text(text: &str, name: &str) -> IoResult<ScheduleFile> {
    schedule_doc(&parse_toml(text, name)?)
}

/// A gain-scheduling design from a parsed document.
///
/// # Errors
/// The first field at fault: the plant's (as [`state_system_doc`]), a missing `[schedule]`, an
/// unknown key, a `range` that is not two numbers, `points` not an integer from 2 to
/// [`lure_design::schedule::MAX_OPERATING_POINTS`], an unknown method or a parameter of
/// another method, a missing or non-finite number, actuator limits with `min >= max`.
/// (Ranges, signs and the plant's structure are checked by the design itself.)
pub fn schedule_doc(doc: &Table) -> IoResult<ScheduleFile> {
    use lure_design::schedule::{Method, Schedule, MAX_OPERATING_POINTS};
    let mut plant = doc.clone();
    let t = match plant.remove("schedule") {
        Some(Value::Table(t)) => t,
        Some(_) => return Err(must_be("schedule", "a table")),
        None => {
            return Err(IoError::MissingTable {
                name: "schedule".into(),
                hint: " with range, points, method, from, to, t_end".into(),
            })
        }
    };
    let actuator = match plant.remove("actuator") {
        Some(Value::Table(a)) => Some(a),
        Some(_) => return Err(must_be("actuator", "a table")),
        None => None,
    };
    for k in plant.keys() {
        if ["equilibria", "lyapunov"].contains(&k.as_str()) {
            return Err(IoError::UnknownTable {
                name: k.clone(),
                allowed: "system, parameters, inputs, outputs, window, schedule, actuator".into(),
            });
        }
    }
    let system = state_system_doc(&plant)?;
    if system.inputs.len() != 1 {
        return Err(field(
            "inputs.u1",
            format!("gain scheduling needs exactly one input (the file has {})", system.inputs.len()),
        ));
    }
    if system.outputs.len() != 1 {
        return Err(field(
            "outputs.y1",
            format!("gain scheduling needs exactly one output (the file has {})", system.outputs.len()),
        ));
    }
    check_keys(
        &t,
        "schedule",
        &["range", "points", "method", "bandwidth", "wn", "zeta", "poles", "from", "to", "t_end"],
    )?;
    let finite_number = |key: &str| -> IoResult<f64> {
        let name = format!("schedule.{key}");
        let v = t.get(key).ok_or_else(|| field(name.clone(), "missing"))?;
        let x = number(v, &name)?;
        if x.is_finite() {
            Ok(x)
        } else {
            Err(IoError::NotFinite { field: name })
        }
    };
    let range = match t.get("range") {
        Some(v) => {
            let r = numbers(v, "schedule.range")?;
            let [lo, hi] = r[..] else {
                return Err(must_be("schedule.range", "[lo, hi]"));
            };
            if !lo.is_finite() || !hi.is_finite() {
                return Err(IoError::NotFinite { field: "schedule.range".into() });
            }
            if !(lo < hi) {
                return Err(field("schedule.range", format!("needs lo < hi (got [{lo}, {hi}])")));
            }
            (lo, hi)
        }
        None => return Err(field("schedule.range", "missing ([lo, hi]: the set points of y1 covered)")),
    };
    let points = match t.get("points") {
        Some(Value::Integer(k)) if *k >= 2 && *k <= MAX_OPERATING_POINTS as i64 => *k as usize,
        Some(_) => return Err(must_be("schedule.points", format!("an integer from 2 to {MAX_OPERATING_POINTS}"))),
        None => return Err(field("schedule.points", "missing")),
    };
    let method_name = match t.get("method") {
        Some(Value::String(s)) => s.clone(),
        Some(_) => return Err(must_be("schedule.method", "\"pi\" or \"state_feedback\"")),
        None => return Err(field("schedule.method", "missing (\"pi\" or \"state_feedback\")")),
    };
    let refuse = |keys: &[&str], method: &str| -> IoResult<()> {
        match keys.iter().find(|k| t.contains_key(**k)) {
            Some(k) => Err(field(format!("schedule.{k}"), format!("is not a parameter of method {method}"))),
            None => Ok(()),
        }
    };
    let method = match method_name.as_str() {
        "pi" => {
            refuse(&["poles"], "pi")?;
            match (t.contains_key("bandwidth"), t.contains_key("wn") || t.contains_key("zeta")) {
                (true, false) => Method::PiBandwidth { bandwidth: finite_number("bandwidth")? },
                (false, true) => Method::PiPoles { wn: finite_number("wn")?, zeta: finite_number("zeta")? },
                (true, true) => return Err(field("schedule", "pi: give bandwidth, or wn and zeta, not both")),
                (false, false) => {
                    return Err(field("schedule.bandwidth", "missing (pi: give bandwidth, or wn and zeta)"))
                }
            }
        }
        "state_feedback" => {
            refuse(&["bandwidth", "wn", "zeta"], "state_feedback")?;
            let v = t.get("poles").ok_or_else(|| field("schedule.poles", "missing (the n + 1 closed-loop poles)"))?;
            let poles = roots_list(v, "schedule.poles")?;
            if poles.iter().any(|p| !p.re.is_finite() || !p.im.is_finite()) {
                return Err(IoError::NotFinite { field: "schedule.poles".into() });
            }
            Method::StateFeedback { poles }
        }
        other => return Err(field("schedule.method", format!("`{other}` is not \"pi\" or \"state_feedback\""))),
    };
    let (u_min, u_max) = match &actuator {
        Some(a) => {
            check_keys(a, "actuator", &["min", "max"])?;
            let limit = |key: &str| -> IoResult<Option<f64>> {
                match a.get(key) {
                    None => Ok(None),
                    Some(v) => {
                        let name = format!("actuator.{key}");
                        let x = number(v, &name)?;
                        if x.is_finite() {
                            Ok(Some(x))
                        } else {
                            Err(IoError::NotFinite { field: name })
                        }
                    }
                }
            };
            let (lo, hi) = (limit("min")?, limit("max")?);
            if let (Some(lo), Some(hi)) = (lo, hi) {
                if !(lo < hi) {
                    return Err(field("actuator", format!("needs min < max (got {lo}, {hi})")));
                }
            }
            (lo, hi)
        }
        None => (None, None),
    };
    let schedule = Schedule {
        range,
        points,
        method,
        from: finite_number("from")?,
        to: finite_number("to")?,
        t_end: finite_number("t_end")?,
        u_min,
        u_max,
    };
    Ok(ScheduleFile { system, schedule })
}

/// Largest `[equilibria] max_boxes` (or `--max-boxes`) accepted: each box costs one interval
/// evaluation of $f$ and of its Jacobian and an $n \times n$ inverse, so this bounds the
/// search of a four-state system to about a second (the cart-pendulum file, whose manifolds of
/// equilibria spend the whole budget, takes 1.2 s at 200 000 boxes).
pub const MAX_EQUILIBRIUM_BOXES: usize = 200_000;

/// An $n$-state system file (CLI.md, `lure equilibria` and `lure linearise`):
///
/// ```toml
/// [system]                 # x1 ... xn, contiguous: dxk/dt, in x1..xn, u1..um, t and parameters
/// x1 = "sigma*(x2 - x1)"
/// x2 = "x1*(rho - x3) - x2 + u1"
/// x3 = "x1*x2 - beta*x3"
/// [parameters]             # optional named constants
/// sigma = 10.0
/// rho = 28.0
/// beta = 2.6666666666666665
/// [inputs]                 # optional: u1 ... um, contiguous, their nominal values
/// u1 = 0.0
/// [outputs]                # optional: y1 ... yp, contiguous, expressions like the states'
/// y1 = "x1"
/// [window]                 # optional: one [lo, hi] per state (default [-5, 5])
/// x1 = [-30.0, 30.0]
/// x2 = [-30.0, 30.0]
/// x3 = [-10.0, 50.0]
/// [equilibria]             # optional: the search's work budget
/// max_boxes = 50000
/// [lyapunov]               # optional: P of V = x'Px for lure roa (n x n, by rows)
/// p = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
/// ```
///
/// A planar file (`[system]` with `x1`, `x2`, `[window]`, `[lyapunov]`) is one too.
#[derive(Debug, Clone)]
pub struct StateSystemFile {
    /// $\dot x_1, \dots, \dot x_n$ as written.
    pub states: Vec<String>,
    /// The parameters, in the file's order.
    pub parameters: Vec<(String, f64)>,
    /// The nominal inputs $u^0_1, \dots, u^0_m$.
    pub inputs: Vec<f64>,
    /// $y_1, \dots, y_p$ as written.
    pub outputs: Vec<String>,
    /// The window's sides $[a_k, b_k]$.
    pub window_sides: Vec<(f64, f64)>,
    /// `[equilibria] max_boxes`, if given.
    pub max_boxes: Option<usize>,
    /// `[lyapunov] p`, an $n \times n$ matrix by rows (for `lure roa`), if given; its symmetry
    /// and definiteness are checked where it is used.
    pub lyapunov_p: Option<Vec<Vec<f64>>>,
    /// The parsed system.
    pub system: lure_system::System,
    /// The window as the equilibrium search takes it.
    pub window: lure_system::Window,
}

impl StateSystemFile {
    /// The number of states $n$.
    pub fn states(&self) -> usize {
        self.states.len()
    }
}

/// The index $k$ of a key `prefix` followed by $k \ge 1$ (no leading zero), e.g. `x3` → 3.
fn indexed(key: &str, prefix: char) -> Option<usize> {
    let rest = key.strip_prefix(prefix)?;
    if rest.is_empty() || rest.starts_with('0') || !rest.bytes().all(|b| b.is_ascii_digit()) || rest.len() > 6 {
        return None;
    }
    rest.parse().ok()
}

/// The entries `p1 ... pk` of table `name` (`p` = `prefix`), contiguous, in order.
fn indexed_entries<'a>(t: &'a Table, name: &str, prefix: char, max: usize) -> IoResult<Vec<&'a Value>> {
    let mut top = 0;
    for k in t.keys() {
        match indexed(k, prefix) {
            Some(i) if i <= max => top = top.max(i),
            Some(_) => {
                let what = match prefix {
                    'x' => "states",
                    'u' => "inputs",
                    _ => "outputs",
                };
                return Err(field(format!("{name}.{k}"), format!("at most {max} {what} are supported")));
            }
            None => {
                return Err(IoError::UnknownField {
                    field: format!("{name}.{k}"),
                    allowed: format!("{prefix}1, {prefix}2, ... (contiguous)"),
                })
            }
        }
    }
    (1..=top)
        .map(|i| {
            t.get(&format!("{prefix}{i}")).ok_or_else(|| {
                field(
                    format!("{name}.{prefix}{i}"),
                    format!("missing ({prefix}1 ... {prefix}{top} must all be given, {prefix}{top} is)"),
                )
            })
        })
        .collect()
}

fn system_error(e: lure_system::SystemError) -> IoError {
    use lure_system::SystemError as S;
    match e {
        S::Expression { field: f, source } => {
            let table = if f.starts_with('y') { "outputs" } else { "system" };
            field(format!("{table}.{f}"), source.to_string())
        }
        S::BadParameter { name, reason } => field(format!("parameters.{name}"), reason),
        S::NonFinite { field: f, .. } => {
            let table = if indexed(&f, 'u').is_some() { "inputs" } else { "parameters" };
            IoError::NotFinite { field: format!("{table}.{f}") }
        }
        S::EmptyWindow { field: f, lo, hi } => {
            field(format!("window.{f}"), format!("needs lo < hi (got [{lo}, {hi}])"))
        }
        other => field("system", other.to_string()),
    }
}

/// Reads an $n$-state system file.
///
/// # Errors
/// The file cannot be read, or the first field at fault.
pub fn read_state_system(path: &Path) -> IoResult<StateSystemFile> {
    state_system_doc(&read_toml(path)?)
}

/// An $n$-state system from TOML text (`name` for the messages).
///
/// ```
/// let f = lure::io::state_system_text("[system]\nx1 = \"-k*x1 + u1\"\n[parameters]\nk = 2\n[inputs]\nu1 = 1\n", "tank.toml")?;
/// assert_eq!((f.states(), f.inputs.len()), (1, 1));
/// let gap = lure::io::state_system_text("[system]\nx1 = \"x3\"\nx3 = \"-x1\"\n", "gap.toml").unwrap_err();
/// assert_eq!(gap.to_string(), "system.x2: missing (x1 ... x3 must all be given, x3 is)");
/// # Ok::<(), lure::io::IoError>(())
/// ```
///
/// # Errors
/// As [`read_state_system`].
pub fn state_system_text(text: &str, name: &str) -> IoResult<StateSystemFile> {
    state_system_doc(&parse_toml(text, name)?)
}

/// An $n$-state system from a parsed document.
///
/// # Errors
/// The first field at fault: an unknown table or key, a gap in `x1 ... xn`, `u1 ... um` or
/// `y1 ... yp`, a value of the wrong type, a non-finite number, an expression that does not
/// parse or names an unknown variable, a window side with `lo >= hi`, a `max_boxes` outside
/// $1 \dots$ [`MAX_EQUILIBRIUM_BOXES`].
pub fn state_system_doc(doc: &Table) -> IoResult<StateSystemFile> {
    const TABLES: [&str; 7] = ["system", "parameters", "inputs", "outputs", "window", "equilibria", "lyapunov"];
    for k in doc.keys() {
        if !TABLES.contains(&k.as_str()) {
            return Err(IoError::UnknownTable { name: k.clone(), allowed: TABLES.join(", ") });
        }
    }
    let sys = section(doc, "system")?.ok_or_else(|| IoError::MissingTable {
        name: "system".into(),
        hint: " with x1 = \"...\" (and x2, x3, ...)".into(),
    })?;
    let string = |v: &Value, name: String| -> IoResult<String> {
        match v {
            Value::String(s) => Ok(s.clone()),
            _ => Err(must_be(name, "a string expression")),
        }
    };
    let states: Vec<String> = indexed_entries(sys, "system", 'x', lure_system::MAX_STATES)?
        .into_iter()
        .enumerate()
        .map(|(i, v)| string(v, format!("system.x{}", i + 1)))
        .collect::<IoResult<_>>()?;
    if states.is_empty() {
        return Err(field("system.x1", "missing"));
    }
    let n = states.len();
    let mut parameters = Vec::new();
    if let Some(p) = section(doc, "parameters")? {
        for (k, v) in p {
            let name = format!("parameters.{k}");
            if ['x', 'u', 'y'].iter().any(|&c| indexed(k, c).is_some()) {
                return Err(field(name, "the names x1.., u1.., y1.. are the states, inputs and outputs"));
            }
            let x = number(v, &name)?;
            if !x.is_finite() {
                return Err(IoError::NotFinite { field: name });
            }
            parameters.push((k.clone(), x));
        }
    }
    let inputs: Vec<f64> = match section(doc, "inputs")? {
        Some(t) => indexed_entries(t, "inputs", 'u', lure_system::MAX_INPUTS)?
            .into_iter()
            .enumerate()
            .map(|(i, v)| {
                let name = format!("inputs.u{}", i + 1);
                let x = number(v, &name)?;
                if x.is_finite() {
                    Ok(x)
                } else {
                    Err(IoError::NotFinite { field: name })
                }
            })
            .collect::<IoResult<_>>()?,
        None => Vec::new(),
    };
    let outputs: Vec<String> = match section(doc, "outputs")? {
        Some(t) => indexed_entries(t, "outputs", 'y', lure_system::MAX_OUTPUTS)?
            .into_iter()
            .enumerate()
            .map(|(i, v)| string(v, format!("outputs.y{}", i + 1)))
            .collect::<IoResult<_>>()?,
        None => Vec::new(),
    };
    let mut vars: Vec<String> = (1..=n).map(|i| format!("x{i}")).collect();
    vars.extend((1..=inputs.len()).map(|k| format!("u{k}")));
    vars.push("t".into());
    vars.extend(parameters.iter().map(|(k, _)| k.clone()));
    let var_refs: Vec<&str> = vars.iter().map(String::as_str).collect();
    for (i, s) in states.iter().enumerate() {
        expression_budget(s, &var_refs, &format!("system.x{}", i + 1))?;
    }
    for (j, s) in outputs.iter().enumerate() {
        expression_budget(s, &var_refs, &format!("outputs.y{}", j + 1))?;
    }
    let mut window_sides = vec![(-5.0, 5.0); n];
    if let Some(w) = section(doc, "window")? {
        let allowed: Vec<String> = (1..=n).map(|i| format!("x{i}")).collect();
        for k in w.keys() {
            if !allowed.contains(k) {
                return Err(IoError::UnknownField { field: format!("window.{k}"), allowed: allowed.join(", ") });
            }
        }
        for (i, side) in window_sides.iter_mut().enumerate() {
            let key = format!("x{}", i + 1);
            if let Some([lo, hi]) = range(w, &key)? {
                for v in [lo, hi] {
                    if !v.is_finite() {
                        return Err(IoError::NotFinite { field: format!("window.{key}") });
                    }
                }
                if !(lo < hi) {
                    return Err(field(format!("window.{key}"), format!("needs lo < hi (got [{lo}, {hi}])")));
                }
                *side = (lo, hi);
            }
        }
    }
    let max_boxes = match section(doc, "equilibria")? {
        Some(t) => {
            check_keys(t, "equilibria", &["max_boxes"])?;
            match t.get("max_boxes") {
                None => None,
                Some(v) => Some(max_boxes_value(v, "equilibria.max_boxes")?),
            }
        }
        None => None,
    };
    let lyapunov_p = match section(doc, "lyapunov")? {
        Some(l) => {
            check_keys(l, "lyapunov", &["p"])?;
            match l.get("p") {
                Some(p) => Some(square_matrix(p, n, "lyapunov.p")?),
                None => None,
            }
        }
        None => None,
    };
    let state_refs: Vec<&str> = states.iter().map(String::as_str).collect();
    let output_refs: Vec<&str> = outputs.iter().map(String::as_str).collect();
    let param_refs: Vec<(&str, f64)> = parameters.iter().map(|(k, v)| (k.as_str(), *v)).collect();
    let system = lure_system::System::new(&lure_system::SystemSpec {
        states: &state_refs,
        inputs: &inputs,
        outputs: &output_refs,
        parameters: &param_refs,
    })
    .map_err(system_error)?;
    let window = lure_system::Window::new(&window_sides).map_err(system_error)?;
    Ok(StateSystemFile { states, parameters, inputs, outputs, window_sides, max_boxes, lyapunov_p, system, window })
}

/// An $n \times n$ matrix of finite numbers, by rows (`name` for the messages).
fn square_matrix(v: &Value, n: usize, name: &str) -> IoResult<Vec<Vec<f64>>> {
    let bad = || must_be(name, format!("a {n}x{n} matrix [[..], ..] of numbers (one row per state)"));
    let rows = v.as_array().ok_or_else(bad)?;
    if rows.len() != n {
        return Err(bad());
    }
    let mut m = vec![vec![0.0; n]; n];
    for (i, r) in rows.iter().enumerate() {
        let r = r.as_array().ok_or_else(bad)?;
        if r.len() != n {
            return Err(bad());
        }
        for (j, x) in r.iter().enumerate() {
            m[i][j] = x.as_float().or_else(|| x.as_integer().map(|k| k as f64)).ok_or_else(bad)?;
            if !m[i][j].is_finite() {
                return Err(IoError::NotFinite { field: format!("{name}[{i}][{j}]") });
            }
        }
    }
    Ok(m)
}

fn max_boxes_value(v: &Value, name: &str) -> IoResult<usize> {
    match v {
        Value::Integer(k) if *k >= 1 && (*k as u64) <= MAX_EQUILIBRIUM_BOXES as u64 => Ok(*k as usize),
        _ => Err(must_be(name, format!("an integer from 1 to {MAX_EQUILIBRIUM_BOXES}"))),
    }
}

/// The value of `--max-boxes` (an integer from 1 to [`MAX_EQUILIBRIUM_BOXES`]).
///
/// # Errors
/// [`IoError::MustBe`] naming `--max-boxes`.
pub fn max_boxes(k: u64) -> IoResult<usize> {
    if k >= 1 && k <= MAX_EQUILIBRIUM_BOXES as u64 {
        Ok(k as usize)
    } else {
        Err(must_be("--max-boxes", format!("an integer from 1 to {MAX_EQUILIBRIUM_BOXES} (got {k})")))
    }
}

/// The point of `--at x1=..,x2=..[,u1=..]` for the file's system: every state $x_k$ must be
/// given once; inputs not given take their nominal values.
///
/// ```
/// let f = lure::io::state_system_text("[system]\nx1 = \"x2\"\nx2 = \"u1 - x1\"\n[inputs]\nu1 = 0.5\n", "s.toml")?;
/// assert_eq!(lure::io::operating_point("x2=1, x1=-2", &f)?, (vec![-2.0, 1.0], vec![0.5]));
/// assert_eq!(lure::io::operating_point("x1=0", &f).unwrap_err().to_string(), "--at: x2 missing (give every state: x1, x2)");
/// # Ok::<(), lure::io::IoError>(())
/// ```
///
/// # Errors
/// [`IoError::Field`] naming `--at`: an entry that is not `name=value`, an unknown or repeated
/// name, a value that is not a finite number, a missing state.
pub fn operating_point(text: &str, file: &StateSystemFile) -> IoResult<(Vec<f64>, Vec<f64>)> {
    let (n, m) = (file.states(), file.inputs.len());
    let mut x: Vec<Option<f64>> = vec![None; n];
    let mut u: Vec<Option<f64>> = vec![None; m];
    let list = |c: char, k: usize| match k {
        1 => format!("{c}1"),
        2 => format!("{c}1, {c}2"),
        _ => format!("{c}1 ... {c}{k}"),
    };
    let names = if m > 0 { format!("{}, {}", list('x', n), list('u', m)) } else { list('x', n) };
    for entry in text.split(',') {
        let entry = entry.trim();
        let Some((name, value)) = entry.split_once('=') else {
            return Err(field("--at", format!("`{entry}` is not name=value")));
        };
        let (name, value) = (name.trim(), value.trim());
        let slot = match (indexed(name, 'x'), indexed(name, 'u')) {
            (Some(k), _) if k <= n => &mut x[k - 1],
            (_, Some(k)) if k <= m => &mut u[k - 1],
            _ => return Err(field("--at", format!("unknown name `{name}` (the file has {names})"))),
        };
        let v: f64 = value.parse().map_err(|_| field("--at", format!("{name} = `{value}` is not a number")))?;
        if !v.is_finite() {
            return Err(field("--at", format!("{name} = {value} is not finite")));
        }
        if slot.replace(v).is_some() {
            return Err(field("--at", format!("{name} is given twice")));
        }
    }
    let x = x
        .iter()
        .enumerate()
        .map(|(i, v)| {
            v.ok_or_else(|| field("--at", format!("x{} missing (give every state: {})", i + 1, list('x', n))))
        })
        .collect::<IoResult<Vec<f64>>>()?;
    let u = u.iter().zip(&file.inputs).map(|(v, nominal)| v.unwrap_or(*nominal)).collect();
    Ok((x, u))
}

/// A system file of either kind, as [`read_any_system`] tells them apart.
#[derive(Debug, Clone)]
pub enum AnySystem {
    /// A planar file read by [`system_doc`] (exactly as [`read_system`]).
    Planar(Box<SystemFile>),
    /// An $n$-state file read by [`state_system_doc`].
    States(Box<StateSystemFile>),
}

/// Whether a parsed document is an $n$-state file (a state beyond `x2`, or an $n$-state
/// table), and the first $n$-state table it has.
fn n_state_kind(doc: &Table) -> (bool, Option<&'static str>) {
    if doc.contains_key("forcing") {
        // A periodically forced planar file (its [parameters] are the planar format's).
        return (false, None);
    }
    let extra = ["parameters", "inputs", "outputs", "equilibria"].into_iter().find(|t| doc.contains_key(*t));
    let more_states = match doc.get("system") {
        Some(Value::Table(s)) => s.keys().any(|k| indexed(k, 'x').is_some_and(|i| i > 2)),
        _ => false,
    };
    (extra.is_some() || more_states, extra)
}

/// Reads a system file: one with a state beyond `x2`, or with `[parameters]`, `[inputs]`,
/// `[outputs]` or `[equilibria]`, as an $n$-state file; any other as a planar file, exactly as
/// [`read_system`] (so a file with `x1` alone is refused with `system.x2: missing`).
///
/// # Errors
/// The file cannot be read, or the first field at fault.
pub fn read_any_system(path: &Path) -> IoResult<AnySystem> {
    read_any_system_for(path, "vdot")
}

/// [`read_any_system`] for the autonomous analysis `command` (`vdot`, `roa`, `simulate`),
/// which names itself when it refuses a periodically forced planar file.
///
/// # Errors
/// As [`read_any_system`].
pub fn read_any_system_for(path: &Path, command: &str) -> IoResult<AnySystem> {
    let doc = read_toml(path)?;
    if n_state_kind(&doc).0 {
        Ok(AnySystem::States(Box::new(state_system_doc(&doc)?)))
    } else {
        let f = system_doc(doc)?;
        if f.forcing.is_some() {
            return Err(forced_refusal(command));
        }
        Ok(AnySystem::Planar(Box::new(f)))
    }
}

/// The refusal of an autonomous analysis (`vdot`, `roa`) on a periodically forced file.
fn forced_refusal(command: &str) -> IoError {
    field(
        "[forcing]",
        format!("{command} analyses autonomous systems; this system is periodically forced (its periodic orbits and Poincaré section: lure portrait)"),
    )
}

/// Reads a planar system file for `command` (`portrait`, `roa`): as [`read_system`], except
/// that a file [`read_any_system`] reads as an $n$-state file is refused with the number of
/// its states (or, when it has two, naming its $n$-state table).
///
/// # Errors
/// As [`read_system`]; [`IoError::Field`] naming `[system]` or the table.
pub fn read_planar(path: &Path, command: &str) -> IoResult<SystemFile> {
    let doc = read_toml(path)?;
    let (n_state, extra) = n_state_kind(&doc);
    if !n_state {
        let f = system_doc(doc)?;
        if f.forcing.is_some() && command != "portrait" {
            return Err(forced_refusal(command));
        }
        return Ok(f);
    }
    let f = state_system_doc(&doc)?;
    if f.states() != 2 {
        return Err(field(
            "[system]",
            format!("{command} needs a planar system (2 states), this file has {}", f.states()),
        ));
    }
    let t = extra.unwrap_or("system");
    Err(field(
        format!("[{t}]"),
        format!("{command} reads planar files with [system] x1, x2, [window] and [lyapunov] only ([{t}] is for lure equilibria and lure linearise)"),
    ))
}
