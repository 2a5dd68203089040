//! Python bindings of **lure** (the native module `lure._lure`).
//!
//! This file is the only one that calls the library: every path `lure::…` used by the
//! bindings is in it, so that a move inside the facade is a mechanical edit here. The Python
//! package `lure` (python/lure/__init__.py) turns plants and elements into the plain values
//! these functions take, and their results (dicts of numbers, lists and strings, with the
//! field names of the command-line JSON reports) into NumPy arrays and frozen objects.
//!
//! The computations are the facade's report functions, the same ones the `lure` command
//! prints: [`lure::analyze`] (each predicted cycle paired with its exact orbit, or the reason
//! there is none), [`lure::plant`], [`lure::df`], [`lure::simulate`], [`lure::portrait`],
//! [`lure::vdot`], [`lure::roa`], [`lure::lyap`], [`lure::absolute_stability`],
//! [`lure::sliding`], [`lure::antiwindup`], [`lure::autotune`] and [`lure::compensate`]. A loop
//! or design is given to them as the file structure the facade reads ([`LoopFile`],
//! `lure::io::SlidingFile`, ...), built here from the Python arguments; a planar system as the
//! text of its system file (`lure::io::system_text`), since a `SystemFile` cannot be built in
//! code. What stays here: checks that name the Python arguments (an amplitude's index, a
//! matrix entry), the conversion of a state-space plant to a transfer function (the facade
//! has none), the uncertified Lyapunov solve (`certify=False`; the facade's report is the
//! certified one), $G(j\omega)$ at given frequencies, and the element's characteristic.
//!
//! Every function runs its computation inside [`guard`] or [`guard_big_stack`]: a panic is
//! caught and becomes `LureError`, never a Python-level `PanicException`. Bad input is a
//! `ValueError` whose message names the field; a numerical failure is `LureError`.

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};

use lure::descfn::{default_method, Harmonics};
use lure::io::{Factors, LoopFile};
use lure::lti::{Complex64, Poly, Tf};
use lure::nalgebra::DMatrix;
use lure::nonlinearities::{Element, ParamValue};

create_exception!(
    _lure,
    LureError,
    PyRuntimeError,
    "A numerical failure inside lure (a bounded iteration that did not converge, a non-finite intermediate value, an internal error)."
);

// ---------------------------------------------------------------------------------------------
// Failures and values

/// A failure: bad input (ValueError) or a numerical failure (LureError).
enum Fail {
    Input(String),
    Internal(String),
}

type Out<T> = Result<T, Fail>;

fn input<T>(msg: impl Into<String>) -> Out<T> {
    Err(Fail::Input(msg.into()))
}

impl From<Fail> for PyErr {
    fn from(f: Fail) -> PyErr {
        match f {
            Fail::Input(m) => PyValueError::new_err(m),
            Fail::Internal(m) => LureError::new_err(m),
        }
    }
}

/// A result value, built without the interpreter and converted at the end ([`to_py`]).
enum V {
    Null,
    Bool(bool),
    Int(i64),
    Num(f64),
    Str(String),
    List(Vec<V>),
    Dict(Vec<(&'static str, V)>),
}

/// A finite number (a non-finite one where a finite answer was expected is a failure).
fn num(x: f64, what: &str) -> Out<V> {
    if x.is_finite() {
        Ok(V::Num(x))
    } else {
        Err(Fail::Internal(format!("{what} is not finite ({x})")))
    }
}

/// A number that may be $\pm\infty$ (unbounded), never NaN.
fn num_inf(x: f64, what: &str) -> Out<V> {
    if x.is_nan() {
        Err(Fail::Internal(format!("{what} is NaN")))
    } else {
        Ok(V::Num(x))
    }
}

fn opt_num(x: Option<f64>, what: &str) -> Out<V> {
    x.map_or(Ok(V::Null), |x| num(x, what))
}

fn complex(z: Complex64, what: &str) -> Out<V> {
    Ok(V::Dict(vec![("re", num(z.re, what)?), ("im", num(z.im, what)?)]))
}

fn nums(v: &[f64], what: &str) -> Out<V> {
    Ok(V::List(v.iter().map(|x| num(*x, what)).collect::<Out<_>>()?))
}

fn complexes(v: &[Complex64], what: &str) -> Out<V> {
    Ok(V::List(v.iter().map(|z| complex(*z, what)).collect::<Out<_>>()?))
}

fn pair(a: [f64; 2], what: &str) -> Out<V> {
    Ok(V::List(vec![num(a[0], what)?, num(a[1], what)?]))
}

fn opt_bool(b: Option<bool>) -> V {
    b.map_or(V::Null, V::Bool)
}

fn opt_str(s: Option<&str>) -> V {
    s.map_or(V::Null, |s| V::Str(s.to_string()))
}

fn to_py(py: Python<'_>, v: V) -> PyResult<PyObject> {
    Ok(match v {
        V::Null => py.None(),
        V::Bool(b) => b.into_pyobject(py)?.to_owned().into_any().unbind(),
        V::Int(i) => i.into_pyobject(py)?.into_any().unbind(),
        V::Num(x) => x.into_pyobject(py)?.into_any().unbind(),
        V::Str(s) => s.into_pyobject(py)?.into_any().unbind(),
        V::List(items) => {
            let l = PyList::empty(py);
            for it in items {
                l.append(to_py(py, it)?)?;
            }
            l.into_any().unbind()
        }
        V::Dict(pairs) => {
            let d = PyDict::new(py);
            for (k, it) in pairs {
                d.set_item(k, to_py(py, it)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// The message of a caught panic.
fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<String>().cloned().or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string())).unwrap_or_default()
}

/// Runs `f` without the interpreter lock; a panic becomes a failure.
fn guard<T: Send>(py: Python<'_>, f: impl FnOnce() -> Out<T> + Send) -> PyResult<T> {
    py.allow_threads(|| match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => Err(Fail::Internal(format!("internal error: {}", panic_message(p.as_ref())))),
    })
    .map_err(PyErr::from)
}

/// Stack of the thread that evaluates expressions: recursion over expression trees is
/// bounded by the parser's depth limit, and this leaves a wide margin for it (as the `lure`
/// command does).
const WORK_STACK_BYTES: usize = 64 << 20;

/// Like [`guard`], on a thread with a large stack (for work that recurses over expressions).
fn guard_big_stack<T: Send + 'static>(py: Python<'_>, f: impl FnOnce() -> Out<T> + Send + 'static) -> PyResult<T> {
    py.allow_threads(move || {
        let h = std::thread::Builder::new().name("lure".into()).stack_size(WORK_STACK_BYTES).spawn(move || {
            match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
                Ok(r) => r,
                Err(p) => Err(Fail::Internal(format!("internal error: {}", panic_message(p.as_ref())))),
            }
        });
        match h {
            Ok(h) => {
                h.join().unwrap_or_else(|_| Err(Fail::Internal("internal error: the worker thread failed".into())))
            }
            Err(e) => Err(Fail::Internal(format!("cannot start the worker thread: {e}"))),
        }
    })
    .map_err(PyErr::from)
}

/// A failure of a facade report function: refused input (ValueError) or a failed computation
/// (LureError). The facade's messages name the command line's options (`--t-end`, `--a`,
/// `ELEMENT`); here they name the Python arguments (`t_end`, `A`, `element`).
fn facade(e: lure::Error) -> Fail {
    let msg = python_names(&e.to_string());
    if e.is_input() {
        Fail::Input(msg)
    } else {
        Fail::Internal(msg)
    }
}

/// `msg` with each option `--name` (at the start, or after a space, a parenthesis or a
/// backquote) written as the Python argument, and a leading `ELEMENT` as `element`.
fn python_names(msg: &str) -> String {
    let msg = match msg.strip_prefix("ELEMENT") {
        Some(rest) => format!("element{rest}"),
        None => msg.to_string(),
    };
    let bytes = msg.as_bytes();
    let mut out = String::with_capacity(msg.len());
    let mut i = 0;
    while i < msg.len() {
        let starts_option = msg[i..].starts_with("--")
            && (i == 0 || matches!(bytes[i - 1], b' ' | b'(' | b'`'))
            && bytes.get(i + 2).is_some_and(|c| c.is_ascii_lowercase());
        if starts_option {
            let name_len =
                msg[i + 2..].bytes().take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == b'-').count();
            let name = &msg[i + 2..i + 2 + name_len];
            match name {
                "a" => out.push('A'),
                "q" => out.push('Q'),
                other => out.push_str(&other.replace('-', "_")),
            }
            i += 2 + name_len;
        } else {
            let c = msg[i..].chars().next().unwrap_or(' ');
            out.push(c);
            i += c.len_utf8();
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Inputs

/// Largest expression accepted, in nodes (the `lure` command's limit).
const MAX_EXPRESSION_NODES: usize = 2000;

fn expression_budget(text: &str, vars: &[&str], field: &str) -> Out<()> {
    if let Ok(f) = lure::expr::Function::parse(text, vars) {
        let n = f.expr().size();
        if n > MAX_EXPRESSION_NODES {
            return input(format!(
                "{field}: the expression has {n} terms and operations, more than the limit of {MAX_EXPRESSION_NODES}"
            ));
        }
    }
    Ok(())
}

/// An element as the Python side gives it: an inline text, or a kind and its parameters.
#[derive(FromPyObject)]
enum ElementSpec {
    Text(String),
    Params(String, Vec<(String, ParamSpec)>),
}

#[derive(FromPyObject)]
enum ParamSpec {
    Number(f64),
    Text(String),
}

fn element(spec: ElementSpec) -> Out<Element> {
    match spec {
        ElementSpec::Text(t) => {
            if let Ok(Element::Custom(c)) = Element::from_inline(&t) {
                let n = c.function().expr().size();
                if n > MAX_EXPRESSION_NODES {
                    return input(format!(
                        "element: the expression has {n} terms and operations, more than the limit of {MAX_EXPRESSION_NODES}"
                    ));
                }
            }
            Element::from_inline(&t).map_err(|e| Fail::Input(format!("element: {e}")))
        }
        ElementSpec::Params(kind, params) => {
            let mut ps = Vec::new();
            for (k, v) in params {
                ps.push(match v {
                    ParamSpec::Number(x) => (k, ParamValue::Number(x)),
                    ParamSpec::Text(s) => {
                        expression_budget(&s, &["x"], &format!("element.{k}"))?;
                        (k, ParamValue::Text(s))
                    }
                });
            }
            Element::from_params(&kind, &ps).map_err(|e| Fail::Input(format!("element: {e}")))
        }
    }
}

/// A plant as the Python side gives it (exactly one of the forms, `delay` optional).
#[derive(FromPyObject)]
struct PlantSpec {
    #[pyo3(item)]
    form: String,
    #[pyo3(item)]
    num: Option<Vec<f64>>,
    #[pyo3(item)]
    den: Option<Vec<f64>>,
    #[pyo3(item)]
    zeros: Option<Vec<(f64, f64)>>,
    #[pyo3(item)]
    poles: Option<Vec<(f64, f64)>>,
    #[pyo3(item)]
    gain: Option<f64>,
    #[pyo3(item)]
    a: Option<Vec<Vec<f64>>>,
    #[pyo3(item)]
    b: Option<Vec<f64>>,
    #[pyo3(item)]
    c: Option<Vec<f64>>,
    #[pyo3(item)]
    d: Option<f64>,
    #[pyo3(item)]
    delay: Option<f64>,
}

/// A plant: the transfer function, and its factored form when given as zeros/poles/gain
/// (the sector criteria keep the factors).
struct Plant {
    tf: Tf,
    zpk: Option<(Vec<Complex64>, Vec<Complex64>, f64)>,
}

fn roots(v: &[(f64, f64)], field: &str) -> Out<Vec<Complex64>> {
    let mut out = Vec::new();
    for (i, &(re, im)) in v.iter().enumerate() {
        if !(re.is_finite() && im.is_finite()) {
            return input(format!("{field}[{i}] is not a finite number ({re}, {im})"));
        }
        out.push(Complex64::new(re, im));
    }
    Ok(out)
}

/// A square matrix from rows.
fn square(rows: &[Vec<f64>], field: &str) -> Out<DMatrix<f64>> {
    let n = rows.len();
    if n == 0 {
        return input(format!("{field} is empty"));
    }
    for (i, r) in rows.iter().enumerate() {
        if r.len() != n {
            return input(format!("{field}: row {} has {} entries, the matrix must be {n}x{n}", i + 1, r.len()));
        }
        for (j, x) in r.iter().enumerate() {
            if !x.is_finite() {
                return input(format!("{field}: entry ({}, {}) is not finite ({x})", i + 1, j + 1));
            }
        }
    }
    Ok(DMatrix::from_fn(n, n, |i, j| rows[i][j]))
}

/// The monic characteristic polynomial $\det(sI - M)$ from the eigenvalues of $M$ (real Schur
/// form), coefficients in descending powers.
fn charpoly(m: &DMatrix<f64>, field: &str) -> Out<Vec<f64>> {
    let ev = lure::lti::schur::eigenvalues_of(m).map_err(|e| Fail::Internal(format!("{field}: {e}")))?;
    Ok(Poly::from_roots(&ev).coeffs_descending())
}

fn plant(spec: PlantSpec) -> Out<Plant> {
    let lti = |e: lure::lti::LtiError| Fail::Input(format!("plant: {e}"));
    let (tf, zpk) = match spec.form.as_str() {
        "tf" => {
            let (Some(n), Some(d)) = (spec.num, spec.den) else { return input("plant: num and den are both needed") };
            (Tf::new(&n, &d).map_err(lti)?, None)
        }
        "zpk" => {
            let z = roots(&spec.zeros.unwrap_or_default(), "plant.zeros")?;
            let Some(p) = spec.poles else { return input("plant.poles: missing") };
            let p = roots(&p, "plant.poles")?;
            let k = spec.gain.unwrap_or(1.0);
            (Tf::from_zpk(&z, &p, k).map_err(lti)?, Some((z, p, k)))
        }
        "ss" => {
            // G(s) = C (sI - A)^{-1} B + D for a single input and output: with
            // det(sI - A + BC) = det(sI - A) (1 + C (sI - A)^{-1} B) (the matrix determinant
            // lemma), N(s) = det(sI - A + BC) + (D - 1) det(sI - A).
            let (Some(a), Some(b), Some(c)) = (spec.a, spec.b, spec.c) else {
                return input("plant: a state-space plant needs A, B, C (and optional D)");
            };
            let a = square(&a, "plant.A")?;
            let n = a.nrows();
            if b.len() != n {
                return input(format!("plant.B must have {n} entries (one input), got {}", b.len()));
            }
            if c.len() != n {
                return input(format!("plant.C must have {n} entries (one output), got {}", c.len()));
            }
            for (name, v) in [("plant.B", &b), ("plant.C", &c)] {
                if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                    return input(format!("{name}[{i}] is not finite ({x})"));
                }
            }
            let d = spec.d.unwrap_or(0.0);
            if !d.is_finite() {
                return input(format!("plant.D is not finite ({d})"));
            }
            let abc = DMatrix::from_fn(n, n, |i, j| a[(i, j)] - b[i] * c[j]);
            let den = charpoly(&a, "plant.A")?;
            let closed = charpoly(&abc, "plant.A")?;
            let num: Vec<f64> = closed.iter().zip(&den).map(|(x, y)| x + (d - 1.0) * y).collect();
            (Tf::new(&num, &den).map_err(lti)?, None)
        }
        other => return input(format!("plant: unknown form `{other}`")),
    };
    let tf = match spec.delay {
        Some(t) if t != 0.0 => tf.with_delay(t).map_err(|e| Fail::Input(format!("plant.delay: {e}")))?,
        Some(t) if t.is_nan() => return input("plant.delay: not a number"),
        _ => tf,
    };
    let zpk = if tf.is_rational() { zpk } else { None };
    Ok(Plant { tf, zpk })
}

/// The loop as the facade's report functions take it (the file form, built in code).
fn loop_file(p: Plant, element: Option<Element>) -> LoopFile {
    LoopFile {
        plant: p.tf,
        factors: p.zpk.map(|(zeros, poles, gain)| Factors { zeros, poles, gain }),
        element,
        simulation: Default::default(),
    }
}

// ---------------------------------------------------------------------------------------------
// Elements and describing functions

/// What an element is: kind, memory, symmetry, sector.
#[pyfunction]
fn element_info(py: Python<'_>, spec: ElementSpec) -> PyResult<PyObject> {
    let v = guard(py, move || {
        let e = element(spec)?;
        let sector = match e.sector() {
            None => V::Null,
            Some(s) => V::Dict(vec![("k1", num_inf(s.k1, "k1")?), ("k2", num_inf(s.k2, "k2")?)]),
        };
        Ok(V::Dict(vec![
            ("kind", V::Str(e.kind().name().to_string())),
            ("has_memory", V::Bool(e.has_memory())),
            ("odd", V::Bool(e.is_odd())),
            ("sector", sector),
            ("sector_exact", V::Bool(e.sector_is_exact())),
            ("method", V::Str(default_method(&e).name().to_string())),
        ]))
    })?;
    to_py(py, v)
}

/// The element's static characteristic $f(x)$ (NaN where it has memory and no single value).
#[pyfunction]
fn element_eval(py: Python<'_>, spec: ElementSpec, x: Vec<f64>) -> PyResult<Vec<f64>> {
    guard(py, move || {
        let e = element(spec)?;
        Ok(x.iter().map(|&x| e.eval(x).unwrap_or(f64::NAN)).collect())
    })
}

/// Refuses an amplitude that is not finite and > 0, naming its index.
fn check_amplitudes(amplitudes: &[f64]) -> Out<()> {
    for (i, a) in amplitudes.iter().enumerate() {
        if !(a.is_finite() && *a > 0.0) {
            return input(format!("amplitudes[{i}]: every amplitude must be a finite number > 0 (got {a})"));
        }
    }
    Ok(())
}

/// $N(A)$ at every amplitude: real parts, imaginary parts, and the output's mean for an
/// element that is not odd (else None); with `bias`, the dual-input describing function
/// (`lure df`).
#[pyfunction]
#[pyo3(signature = (spec, amplitudes, method=None, bias=None))]
#[allow(clippy::type_complexity)]
fn describing_function(
    py: Python<'_>,
    spec: ElementSpec,
    amplitudes: Vec<f64>,
    method: Option<String>,
    bias: Option<f64>,
) -> PyResult<(Vec<f64>, Vec<f64>, Option<Vec<f64>>)> {
    guard_big_stack(py, move || {
        let e = element(spec)?;
        check_amplitudes(&amplitudes)?;
        Ok(match lure::df(&e, &amplitudes, method.as_deref(), bias).map_err(facade)? {
            lure::DfReport::Sinusoidal { points, .. } => {
                let mean = points.iter().map(|p| p.mean).collect::<Option<Vec<f64>>>();
                (points.iter().map(|p| p.n.re).collect(), points.iter().map(|p| p.n.im).collect(), mean)
            }
            lure::DfReport::DualInput { points, .. } => (
                points.iter().map(|(_, d)| d.n1).collect(),
                vec![0.0; points.len()],
                Some(points.iter().map(|(_, d)| d.mean).collect()),
            ),
        })
    })
}

/// [`describing_function`] for a contiguous array: the amplitudes as native-endian `f64`
/// bytes in, $N(A)$ as interleaved (re, im) `f64` bytes out (NumPy's `complex128` layout), so
/// that an array of any size costs one copy each way.
#[pyfunction]
#[pyo3(signature = (spec, amplitudes, method=None))]
fn describing_function_bytes(
    py: Python<'_>,
    spec: ElementSpec,
    amplitudes: &[u8],
    method: Option<String>,
) -> PyResult<Py<PyBytes>> {
    if !amplitudes.len().is_multiple_of(8) {
        return Err(PyValueError::new_err("amplitudes: the buffer is not a whole number of float64 values"));
    }
    let amps: Vec<f64> = amplitudes
        .chunks_exact(8)
        .map(|c| f64::from_ne_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
        .collect();
    // Expressions (custom elements) recurse: their evaluation runs on a large stack.
    let custom = match &spec {
        ElementSpec::Text(t) => t.trim_start().starts_with("custom"),
        ElementSpec::Params(k, _) => k.trim() == "custom",
    };
    let work = move || -> Out<Vec<u8>> {
        let e = element(spec)?;
        check_amplitudes(&amps)?;
        let lure::DfReport::Sinusoidal { points, .. } = lure::df(&e, &amps, method.as_deref(), None).map_err(facade)?
        else {
            return Err(Fail::Internal(
                "internal error: a describing function without bias came back dual-input".into(),
            ));
        };
        let mut out = Vec::with_capacity(16 * points.len());
        for p in &points {
            out.extend_from_slice(&p.n.re.to_ne_bytes());
            out.extend_from_slice(&p.n.im.to_ne_bytes());
        }
        Ok(out)
    };
    let bytes = if custom { guard_big_stack(py, work)? } else { guard(py, work)? };
    Ok(PyBytes::new(py, &bytes).unbind())
}

// ---------------------------------------------------------------------------------------------
// Plant

/// Poles, zeros and real-axis crossings of the plant (`lure plant`).
#[pyfunction]
#[pyo3(signature = (spec, max_frequency=None))]
fn plant_info(py: Python<'_>, spec: PlantSpec, max_frequency: Option<f64>) -> PyResult<PyObject> {
    let v = guard(py, move || {
        let r = lure::plant(&loop_file(plant(spec)?, None), max_frequency).map_err(facade)?;
        let (g, wmax, poles, zeros, all) = (&r.plant, r.max_frequency, &r.poles, &r.zeros, &r.crossings);
        let cross = |list: &[lure::lti::Crossing]| -> Out<V> {
            Ok(V::List(
                list.iter()
                    .map(|c| {
                        Ok(V::Dict(vec![("frequency", num(c.frequency, "a frequency")?), ("g", complex(c.g, "G")?)]))
                    })
                    .collect::<Out<_>>()?,
            ))
        };
        Ok(V::Dict(vec![
            ("poles", complexes(poles, "a pole")?),
            ("zeros", complexes(zeros, "a zero")?),
            ("phase_crossovers", cross(&all.negative_real())?),
            ("real_axis_crossings", cross(&all.crossings)?),
            ("real_axis_degenerate", V::Bool(all.degenerate)),
            ("max_frequency", num(wmax, "the frequency bound")?),
            ("delay", num(g.delay(), "the delay")?),
        ]))
    })?;
    to_py(py, v)
}

/// $G(j\omega)$ at every frequency: real and imaginary parts.
#[pyfunction]
fn frequency_response(py: Python<'_>, spec: PlantSpec, omega: Vec<f64>) -> PyResult<(Vec<f64>, Vec<f64>)> {
    guard(py, move || {
        let p = plant(spec)?;
        for (i, w) in omega.iter().enumerate() {
            if !w.is_finite() {
                return input(format!("omega[{i}] is not finite ({w})"));
            }
        }
        let g: Vec<Complex64> = omega.iter().map(|&w| p.tf.eval(Complex64::new(0.0, w))).collect();
        Ok((g.iter().map(|z| z.re).collect(), g.iter().map(|z| z.im).collect()))
    })
}

// ---------------------------------------------------------------------------------------------
// analyze

fn exact_v(o: &lure::orbit::ExactOrbit) -> Out<V> {
    let orbit = &o.orbit;
    let errors = match o.errors {
        None => V::Null,
        Some(e) => V::Dict(vec![
            ("amplitude", num(e.amplitude, "an error estimate")?),
            ("fundamental_amplitude", num(e.fundamental, "an error estimate")?),
            ("frequency", num(e.frequency, "an error estimate")?),
            ("bias", num(e.bias, "an error estimate")?),
            ("floquet", num_inf(e.floquet, "an error estimate")?),
        ]),
    };
    Ok(V::Dict(vec![
        ("amplitude", num(orbit.amplitude, "the exact amplitude")?),
        ("fundamental_amplitude", num(orbit.fundamental_amplitude, "the exact fundamental")?),
        ("frequency", num(orbit.frequency, "the exact frequency")?),
        ("period", num(orbit.period, "the exact period")?),
        ("bias", opt_num(o.bias, "the exact bias")?),
        ("stable", V::Bool(orbit.stable)),
        ("floquet", complexes(&orbit.floquet, "a Floquet multiplier")?),
        ("errors", errors),
        ("method", V::Str(o.method.to_string())),
    ]))
}

/// How an orbit with dead time was found, and what it lacks (the `lure analyze` note).
const DELAY_NOTE: &str = "with the dead time: exact switching conditions (relays), event-exact simulation or harmonic balance checked by it (other elements), stability from a simulated perturbation; a delay loop's Floquet multipliers are not computed";

fn prediction_v(r: &lure::AnalyzeReport) -> Out<V> {
    let (p, e, rational) = (&r.prediction, &r.element, r.plant.is_rational());
    let mut cycles = Vec::new();
    for c in &r.cycles {
        let lc = &c.predicted;
        let (exact_json, note, missing) = match (c.paired(), c.missing_reason()) {
            (Some(o), _) => (exact_v(o)?, if rational { V::Null } else { V::Str(DELAY_NOTE.into()) }, V::Null),
            (None, why) => (V::Null, opt_str(why), opt_str(why)),
        };
        cycles.push(V::Dict(vec![
            ("amplitude", num(lc.amplitude, "a limit-cycle amplitude")?),
            ("bias", num(lc.bias, "a limit-cycle bias")?),
            ("frequency", num(lc.frequency, "a limit-cycle frequency")?),
            ("stable", V::Bool(lc.stable)),
            ("stability_undecided", opt_str(lc.undecided.as_deref())),
            ("harmonic_ratio", num(lc.harmonic_ratio, "a harmonic ratio")?),
            ("harmonics", V::List(lc.harmonics.numbers().iter().map(|n| V::Int(*n as i64)).collect())),
            ("odd_harmonics_only", V::Bool(lc.harmonics != Harmonics::All)),
            ("n", complex(lc.n, "N(A)")?),
            ("g", complex(lc.g, "G(jw)")?),
            ("loeb", num(lc.loeb, "Loeb's determinant")?),
            ("other_roots_stable", opt_bool(lc.other_roots_stable)),
            ("bias_loop_stable", opt_bool(lc.bias_loop_stable)),
            ("exact", exact_json),
            ("exact_note", note),
            ("exact_missing_reason", missing),
        ]));
    }
    let sector = match p.sector {
        None => V::Null,
        Some(s) => V::Dict(vec![("k1", num_inf(s.k1, "k1")?), ("k2", num_inf(s.k2, "k2")?)]),
    };
    let hunting = p
        .hunting_range
        .iter()
        .map(|i| {
            Ok(V::Dict(vec![
                ("from", num(i.from, "a hunting-range end")?),
                ("to", opt_num(i.to, "a hunting-range end")?),
            ]))
        })
        .collect::<Out<Vec<_>>>()?;
    Ok(V::Dict(vec![
        ("kind", V::Str(e.kind().name().to_string())),
        ("sector", sector),
        ("sector_estimated", V::Bool(!e.sector_is_exact())),
        ("limit_cycles", V::List(cycles)),
        ("critical_gain", opt_num(p.critical_gain, "the critical gain")?),
        ("hunting_range", V::List(hunting)),
        (
            "amplitude_search",
            V::Dict(vec![
                ("low", num(p.search.low, "the amplitude search")?),
                ("high", num(p.search.high, "the amplitude search")?),
                ("exhaustive", V::Bool(p.search.exhaustive)),
                ("bias", opt_str(p.search.bias_note.as_deref())),
                ("max_frequency", num(p.search.max_frequency, "the frequency search")?),
            ]),
        ),
        ("warnings", V::List(p.warnings.iter().map(|w| V::Str(w.clone())).collect())),
    ]))
}

/// Describing-function analysis of a loop with the exact orbit of each predicted cycle
/// (`lure analyze`).
#[pyfunction]
fn analyze(py: Python<'_>, plant_spec: PlantSpec, element_spec: ElementSpec) -> PyResult<PyObject> {
    let v = guard_big_stack(py, move || {
        let file = loop_file(plant(plant_spec)?, Some(element(element_spec)?));
        // Each predicted cycle with its exact orbit, or the reason there is none.
        prediction_v(&lure::analyze(&file).map_err(facade)?)
    })?;
    to_py(py, v)
}

// ---------------------------------------------------------------------------------------------
// simulate

/// Closed-loop response with $r = 0$ (`lure simulate`).
#[pyfunction]
#[pyo3(signature = (plant_spec, element_spec, t_end=50.0, y0=0.1, dt=None))]
fn simulate(
    py: Python<'_>,
    plant_spec: PlantSpec,
    element_spec: ElementSpec,
    t_end: f64,
    y0: f64,
    dt: Option<f64>,
) -> PyResult<PyObject> {
    let v = guard_big_stack(py, move || {
        let file = loop_file(plant(plant_spec)?, Some(element(element_spec)?));
        let r = lure::simulate(&file, Some(t_end), Some(y0), dt).map_err(facade)?;
        let (tr, tail) = (&r.trace, &r.tail);
        let kind = match tail {
            lure::sim::Tail::Constant { .. } => "constant",
            lure::sim::Tail::Monotone { .. } => "monotone",
            lure::sim::Tail::Short { .. } => "short",
            lure::sim::Tail::Oscillating { .. } if tail.steady().is_some() => "steady",
            lure::sim::Tail::Oscillating { .. } => "changing",
        };
        Ok(V::Dict(vec![
            ("t", nums(&tr.t, "a time")?),
            ("e", nums(&tr.e, "e")?),
            ("u", nums(&tr.u, "u")?),
            ("y", nums(&tr.y, "y")?),
            ("switches", V::Int(tr.switches as i64)),
            ("sliding_starts", nums(&tr.sliding_starts, "a sliding start")?),
            ("tail", V::Str(kind.into())),
            (
                "oscillation",
                match tail.steady() {
                    None => V::Null,
                    Some(o) => V::Dict(vec![
                        ("amplitude", num(o.amplitude, "oscillation amplitude")?),
                        ("frequency", num(o.frequency, "oscillation frequency")?),
                        ("mean", num(o.mean, "oscillation mean")?),
                    ]),
                },
            ),
        ]))
    })?;
    to_py(py, v)
}

// ---------------------------------------------------------------------------------------------
// Planar systems: portrait, vdot, roa

/// A TOML basic string holding `text` exactly.
fn toml_string(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + 2);
    out.push('"');
    for c in text.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => out.push_str(&format!("\\u{:04X}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// A TOML number holding `x` exactly (`{:?}` prints the shortest text that reads back as `x`).
fn toml_number(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{x:?}")
    }
}

/// The planar system as the facade's report functions take it: the system file that says
/// the same (`[system]`, `[window]`, `[lyapunov] p`), read by `lure::io::system_text`, which
/// checks it as it checks a file.
fn system_file(
    x1: &str,
    x2: &str,
    window: Option<([f64; 2], [f64; 2])>,
    p: Option<[[f64; 2]; 2]>,
) -> Out<lure::io::SystemFile> {
    let mut text = format!("[system]\nx1 = {}\nx2 = {}\n", toml_string(x1), toml_string(x2));
    if let Some((w1, w2)) = window {
        let range = |r: [f64; 2]| format!("[{}, {}]", toml_number(r[0]), toml_number(r[1]));
        text.push_str(&format!("[window]\nx1 = {}\nx2 = {}\n", range(w1), range(w2)));
    }
    if let Some(p) = p {
        let row = |r: [f64; 2]| format!("[{}, {}]", toml_number(r[0]), toml_number(r[1]));
        text.push_str(&format!("[lyapunov]\np = [{}, {}]\n", row(p[0]), row(p[1])));
    }
    lure::io::system_text(&text, "the system").map_err(|e| facade(e.into()))
}

fn trajectory_v(t: &lure::phaseplane::Trajectory) -> Out<V> {
    let x1: Vec<f64> = t.x.iter().map(|x| x[0]).collect();
    let x2: Vec<f64> = t.x.iter().map(|x| x[1]).collect();
    Ok(V::Dict(vec![("t", nums(&t.t, "a time")?), ("x1", nums(&x1, "x1")?), ("x2", nums(&x2, "x2")?)]))
}

/// Phase-plane analysis (`lure portrait`).
#[pyfunction]
#[pyo3(signature = (x1, x2, window=None, trajectories=64))]
fn portrait(
    py: Python<'_>,
    x1: String,
    x2: String,
    window: Option<([f64; 2], [f64; 2])>,
    trajectories: usize,
) -> PyResult<PyObject> {
    use lure::phaseplane::Nature;
    let v = guard_big_stack(py, move || {
        let r = lure::portrait(&system_file(&x1, &x2, window, None)?, trajectories).map_err(facade)?;
        let (p, switching) = (&r.portrait, &r.switching);
        let mut eq = Vec::new();
        for e in &p.equilibria.points {
            let linearisation = match (&e.nature, e.kind.is_hyperbolic()) {
                (Nature::Smooth, true) => "decides",
                (Nature::Smooth, false) => "inconclusive",
                _ => "not_applicable",
            };
            let mut pairs = vec![
                ("x", pair(e.x, "an equilibrium")?),
                (
                    "eigenvalues",
                    if e.nature == Nature::Smooth {
                        complexes(&e.eigenvalues, "an eigenvalue")?
                    } else {
                        V::List(vec![])
                    },
                ),
                ("kind", V::Str(e.kind.name().into())),
                ("residual", num(e.residual, "a residual")?),
                ("nature", V::Str(e.nature.name().into())),
                ("linearisation", V::Str(linearisation.into())),
                ("filippov", V::Bool(matches!(e.nature, Nature::Filippov { .. }))),
            ];
            if let Nature::Filippov { switching: k, sliding } = &e.nature {
                pairs.push((
                    "switching",
                    V::List(k.iter().map(|&i| V::Str(switching.get(i).cloned().unwrap_or_default())).collect()),
                ));
                pairs.push(("sliding", V::Str(sliding.name().into())));
            }
            eq.push(V::Dict(pairs));
        }
        let polyline = |c: &Vec<[f64; 2]>| -> Out<V> {
            Ok(V::List(c.iter().map(|q| pair(*q, "a curve point")).collect::<Out<_>>()?))
        };
        let curves =
            p.equilibria.curves.iter().chain(&p.equilibria.filippov_curves).map(polyline).collect::<Out<Vec<_>>>()?;
        let cycles = p
            .limit_cycles
            .iter()
            .map(|c| {
                Ok(V::Dict(vec![
                    ("period", num(c.period, "a period")?),
                    ("stable", V::Bool(c.stable)),
                    ("amplitude", pair(c.amplitude, "an amplitude")?),
                    ("multiplier", num(c.multiplier, "a multiplier")?),
                    ("log_multiplier", num(c.log_multiplier, "a multiplier")?),
                    ("log_multiplier_error", num(c.log_multiplier_error, "a multiplier error")?),
                ]))
            })
            .collect::<Out<Vec<_>>>()?;
        let families = p
            .families
            .iter()
            .map(|f| {
                Ok(V::Dict(vec![
                    ("centre", f.centre.map_or(Ok(V::Null), |c| pair(c, "a centre"))?),
                    ("period_range", pair(f.period_range, "a period")?),
                    ("orbits", V::Int(f.orbits.len() as i64)),
                ]))
            })
            .collect::<Out<Vec<_>>>()?;
        let unverified = p
            .unverified_orbits
            .iter()
            .map(|u| {
                Ok(V::Dict(vec![
                    ("period", num(u.period, "a period")?),
                    ("amplitude", pair(u.amplitude, "an amplitude")?),
                    ("reason", V::Str(u.reason.to_string())),
                ]))
            })
            .collect::<Out<Vec<_>>>()?;
        Ok(V::Dict(vec![
            ("equilibria", V::List(eq)),
            ("equilibrium_curves", V::List(curves)),
            ("limit_cycles", V::List(cycles)),
            ("closed_orbit_families", V::List(families)),
            ("unverified_orbits", V::List(unverified)),
            ("field_vanishes", V::Bool(p.equilibria.field_vanishes)),
            ("time_scale", num(p.time_scale, "the time scale")?),
            ("trajectories", V::List(p.trajectories.iter().map(trajectory_v).collect::<Out<_>>()?)),
            ("separatrices", V::List(p.separatrices.iter().map(trajectory_v).collect::<Out<_>>()?)),
        ]))
    })?;
    to_py(py, v)
}

/// $\dot V = \nabla V \cdot f$ along a planar system and its sign on the window (`lure vdot`).
#[pyfunction]
#[pyo3(signature = (x1, x2, v, window=None))]
fn vdot(py: Python<'_>, x1: String, x2: String, v: String, window: Option<([f64; 2], [f64; 2])>) -> PyResult<PyObject> {
    let out = guard_big_stack(py, move || {
        expression_budget(&v, &["x1", "x2", "t"], "v")?;
        let r = lure::vdot(&system_file(&x1, &x2, window, None)?, &v).map_err(facade)?;
        let (shown, s) = (&r.vdot, &r.check);
        Ok(V::Dict(vec![
            ("vdot", V::Str(shown.to_string())),
            ("negative_definite", V::Bool(s.negative_definite)),
            ("counterexample", s.counterexample.map_or(Ok(V::Null), |p| pair(p, "a counterexample"))?),
            ("certified", V::Bool(s.certified)),
            ("method", V::Str(s.method.clone())),
        ]))
    })?;
    to_py(py, out)
}

/// Certified region-of-attraction estimate $\{x^TPx \le c\}$ of the origin (`lure roa`).
#[pyfunction]
#[pyo3(signature = (x1, x2, window=None, p=None))]
fn roa(
    py: Python<'_>,
    x1: String,
    x2: String,
    window: Option<([f64; 2], [f64; 2])>,
    p: Option<[[f64; 2]; 2]>,
) -> PyResult<PyObject> {
    let out = guard_big_stack(py, move || {
        if let Some(p) = p {
            for (i, r) in p.iter().enumerate() {
                for (j, x) in r.iter().enumerate() {
                    if !x.is_finite() {
                        return input(format!("p[{i}][{j}] is not finite"));
                    }
                }
            }
        }
        let r = lure::roa(&system_file(&x1, &x2, window, p)?).map_err(facade)?;
        let est = &r.estimate;
        Ok(V::Dict(vec![
            ("p", V::List(vec![pair(est.p[0], "P")?, pair(est.p[1], "P")?])),
            ("c", num(est.c, "c")?),
            ("limited_by", V::Str(est.limited_by.name().into())),
            ("certified", V::Bool(est.certified)),
            ("method", V::Str(est.method.clone())),
            ("candidate", num(est.candidate.min(f64::MAX), "the candidate")?),
            ("window_c", num(est.window_c, "the window bound")?),
        ]))
    })?;
    to_py(py, out)
}

// ---------------------------------------------------------------------------------------------
// lyap

fn matrix_v(p: &DMatrix<f64>, what: &str) -> Out<V> {
    Ok(V::List(
        (0..p.nrows())
            .map(|i| Ok(V::List((0..p.ncols()).map(|j| num(p[(i, j)], what)).collect::<Out<_>>()?)))
            .collect::<Out<_>>()?,
    ))
}

/// Solves $A^TP + PA = -Q$ with a certificate (`lure lyap`).
#[pyfunction]
#[pyo3(signature = (a, q=None, certify=true))]
fn lyap(py: Python<'_>, a: Vec<Vec<f64>>, q: Option<Vec<Vec<f64>>>, certify: bool) -> PyResult<PyObject> {
    use lure::lyapunov::LyapunovError;
    let out = guard(py, move || {
        let a = square(&a, "A")?;
        lure::check_order(&a).map_err(facade)?;
        let q = match q {
            Some(q) => square(&q, "Q")?,
            None => DMatrix::identity(a.nrows(), a.nrows()),
        };
        if q.nrows() != a.nrows() {
            return input(format!("Q must be {0}x{0} like A (got {1}x{1})", a.nrows(), q.nrows()));
        }
        if !certify {
            return match lure::lyapunov::solve_continuous(&a, &q) {
                Ok(s) => {
                    // Not certified: a floating-point Cholesky factorisation says whether P is
                    // numerically positive definite (the certified path proves it).
                    let pd = s.p.clone().cholesky().is_some();
                    Ok(V::Dict(vec![
                        ("p", matrix_v(&s.p, "an entry of P")?),
                        ("positive_definite", V::Bool(pd)),
                        ("definiteness_decided", V::Bool(false)),
                        ("residual", num(s.residual, "the residual")?),
                        ("sep", num(s.sep, "sep")?),
                        ("error_bound", num(s.error_bound, "the error bound")?),
                        ("error_bound_certified", V::Bool(false)),
                        ("asymptotically_stable", V::Null),
                        ("stability_decided", V::Bool(false)),
                        ("certificate", V::Null),
                        ("note", V::Str("not certified (certify=False): P from Bartels-Stewart with a first-order error estimate; positive_definite from a floating-point Cholesky factorisation; whether A is Hurwitz is not decided".into())),
                    ]))
                }
                Err(e @ lure::lyapunov::LyapunovError::Singular { .. }) => Ok(V::Dict(vec![
                    ("p", V::Null),
                    ("positive_definite", V::Bool(false)),
                    ("definiteness_decided", V::Bool(false)),
                    ("leading_minors", V::List(vec![])),
                    ("residual", V::Null),
                    ("sep", V::Num(0.0)),
                    ("asymptotically_stable", V::Null),
                    ("stability_decided", V::Bool(false)),
                    ("note", V::Str(format!("no unique solution: {e}"))),
                ])),
                Err(
                    e @ (LyapunovError::NotSymmetric { .. }
                    | LyapunovError::NonFinite { .. }
                    | LyapunovError::Shape { .. }
                    | LyapunovError::Empty { .. }),
                ) => input(e.to_string()),
                Err(e) => Err(Fail::Internal(e.to_string())),
            };
        }
        match lure::lyap(&a, Some(&q)).map_err(facade)? {
            lure::LyapReport::Solved { solved, definiteness: d, note, error_bound, bound_certified, .. } => {
                let (s, c) = (&solved.solution, &solved.certificate);
                Ok(V::Dict(vec![
                    ("p", matrix_v(&s.p, "an entry of P")?),
                    ("positive_definite", V::Bool(c.positive_definite == Some(true))),
                    ("definiteness_decided", V::Bool(c.positive_definite.is_some())),
                    ("leading_minors", nums(&d.leading_minors, "a leading minor")?),
                    ("residual", num(s.residual, "the residual")?),
                    ("sep", num(s.sep, "sep")?),
                    ("error_bound", num(error_bound, "the error bound")?),
                    ("error_bound_certified", V::Bool(bound_certified)),
                    ("asymptotically_stable", V::Bool(c.hurwitz == Some(true))),
                    ("stability_decided", V::Bool(c.hurwitz.is_some())),
                    ("min_eigenvalue", num(d.min_eigenvalue, "an eigenvalue of P")?),
                    ("max_eigenvalue", num(d.max_eigenvalue, "an eigenvalue of P")?),
                    ("certificate", V::Str(c.method.clone())),
                    ("note", V::Str(note)),
                ]))
            }
            lure::LyapReport::Singular { decided, note } => Ok(V::Dict(vec![
                ("p", V::Null),
                ("positive_definite", V::Bool(false)),
                ("definiteness_decided", V::Bool(false)),
                ("leading_minors", V::List(vec![])),
                ("residual", V::Null),
                ("sep", V::Num(0.0)),
                ("asymptotically_stable", V::Bool(false)),
                ("stability_decided", V::Bool(decided)),
                ("note", V::Str(note)),
            ])),
        }
    })?;
    to_py(py, out)
}

// ---------------------------------------------------------------------------------------------
// sector

/// Circle and Popov criteria for the sector $[k_1, k_2]$ and the Hurwitz sector (`lure sector`).
#[pyfunction]
fn sector(py: Python<'_>, plant_spec: PlantSpec, k1: f64, k2: f64) -> PyResult<PyObject> {
    let out = guard(py, move || {
        let p = plant(plant_spec)?;
        let report = lure::absolute_stability(&loop_file(p, None), Some((k1, k2))).map_err(facade)?;
        let r = &report.report;
        let (c, po, h) = (&r.circle, &r.popov, &r.hurwitz);
        let interval = |i: &lure::sector::GainInterval, what: &str| -> Out<V> {
            Ok(V::Dict(vec![("k1", num_inf(i.k1, what)?), ("k2", num_inf(i.k2, what)?)]))
        };
        Ok(V::Dict(vec![
            ("sector", V::Dict(vec![("k1", num(k1, "k1")?), ("k2", num_inf(k2, "k2")?)])),
            (
                "circle",
                V::Dict(vec![
                    ("applicable", V::Bool(c.applicable)),
                    ("proved", V::Bool(c.proved)),
                    ("max_k2", num_inf(c.max_k2, "the circle max_k2")?),
                    ("decided", V::Bool(c.decided)),
                    ("falsified_by", opt_num(c.falsified_by, "falsified_by")?),
                    ("note", V::Str(c.note.clone())),
                ]),
            ),
            (
                "popov",
                V::Dict(vec![
                    ("applicable", V::Bool(po.applicable)),
                    ("proved", V::Bool(po.proved)),
                    ("q", opt_num(po.q, "q")?),
                    ("max_k2", num_inf(po.max_k2, "the Popov max_k2")?),
                    ("decided", V::Bool(po.decided)),
                    ("falsified_by", opt_num(po.falsified_by, "falsified_by")?),
                    ("note", V::Str(po.note.clone())),
                ]),
            ),
            ("hurwitz_k", num_inf(h.k, "the Hurwitz sector")?),
            ("hurwitz_sector", h.interval.as_ref().map_or(Ok(V::Null), |i| interval(i, "hurwitz_sector"))?),
            ("plant_hurwitz", opt_bool(h.plant_hurwitz)),
            (
                "stabilising_gains",
                V::List(h.stabilising.iter().map(|i| interval(i, "stabilising_gains")).collect::<Out<_>>()?),
            ),
            ("hurwitz_resolved", V::Bool(h.resolved)),
            ("hurwitz_note", V::Str(h.note.clone())),
        ]))
    })?;
    to_py(py, out)
}

// ---------------------------------------------------------------------------------------------
// design

fn design_failure(context: &str, e: lure::design::DesignError) -> Fail {
    use lure::design::DesignError as D;
    match e {
        D::InvalidParameter { .. }
        | D::Dimension { .. }
        | D::Plant(_)
        | D::Unsupported(_)
        | D::Expression { .. }
        | D::NoOscillation(_)
        | D::Lti(_) => Fail::Input(format!("{context}: {e}")),
        other => Fail::Internal(format!("{context}: {other}")),
    }
}

/// Sliding-mode control $u = -M\,\mathrm{sgn}(s)$ or $-M\,\mathrm{sat}(s/\phi)$ (`lure design sliding`).
#[pyfunction]
#[pyo3(signature = (plant_spec, amplitude, lam=None, form=None, coefficients=None, boundary_layer=None,
    actuator_delay=0.0, actuator_lag=0.0, actuator_lag_order=1, disturbance=None, x0=None, t_end=10.0))]
#[allow(clippy::too_many_arguments)]
fn design_sliding(
    py: Python<'_>,
    plant_spec: PlantSpec,
    amplitude: f64,
    lam: Option<f64>,
    form: Option<String>,
    coefficients: Option<Vec<f64>>,
    boundary_layer: Option<f64>,
    actuator_delay: f64,
    actuator_lag: f64,
    actuator_lag_order: usize,
    disturbance: Option<String>,
    x0: Option<Vec<f64>>,
    t_end: f64,
) -> PyResult<PyObject> {
    use lure::design::sliding::{SlidingMode, Surface};
    use lure::design::DesignError;
    let out = guard_big_stack(py, move || {
        let p = plant(plant_spec)?;
        let g = &p.tf;
        let n = g.order();
        let fail = |e| design_failure("sliding", e);
        let surface = match (coefficients, lam) {
            (Some(c), None) => Surface::from_coefficients(&c).map_err(|e| match e {
                DesignError::InvalidParameter { .. } | DesignError::Dimension { .. } => {
                    Fail::Input(format!("sliding.{e}"))
                }
                other => design_failure("sliding", other),
            })?,
            (None, Some(l)) => match form.as_deref().unwrap_or("rate") {
                "rate" => Surface::rate(n, l).map_err(fail)?,
                "position" => Surface::position(n, l).map_err(fail)?,
                other => {
                    return input(format!(
                        "form: '{other}' is not 'rate' (s = x' + lambda x) or 'position' (s = x + lambda x')"
                    ))
                }
            },
            (Some(_), Some(_)) => return input("sliding: give lam or coefficients, not both"),
            (None, None) => return input("lam: missing (or give coefficients)"),
        };
        if !(1..=8).contains(&actuator_lag_order) {
            return input(format!("actuator_lag_order must be an integer 1..8 (got {actuator_lag_order})"));
        }
        let actuator =
            lure::sim::switched::Actuator { delay: actuator_delay, lag: actuator_lag, lag_order: actuator_lag_order };
        let sm = SlidingMode::new(g, surface, amplitude, boundary_layer, actuator).map_err(fail)?;
        let x0 = x0.unwrap_or_else(|| {
            let mut x = vec![0.0; n];
            if n > 0 {
                x[0] = 1.0;
            }
            x
        });
        let dist = match &disturbance {
            None => None,
            Some(s) => {
                expression_budget(s, &["t"], "disturbance")?;
                Some(lure::expr::Function::parse(s, &["t"]).map_err(|e| Fail::Input(format!("disturbance: {e}")))?)
            }
        };
        let file = lure::io::SlidingFile {
            plant: g.clone(),
            mode: sm,
            amplitude,
            boundary_layer,
            actuator,
            x0,
            t_end,
            disturbance: dist,
        };
        let (sm, r) = match lure::sliding(&file).map_err(facade)? {
            lure::SlidingReport::Ran { file, run } => (file.mode, run),
            lure::SlidingReport::Stopped { stop, note, .. } => {
                let (key, fields) = match stop {
                    lure::SlidingStop::Zeno { time, .. } => ("zeno", vec![("time", num(time, "Zeno time")?)]),
                    lure::SlidingStop::SwitchBudget { max_switches, time } => (
                        "switch_budget",
                        vec![("max_switches", V::Int(max_switches as i64)), ("time", num(time, "budget time")?)],
                    ),
                };
                return Ok(V::Dict(vec![(key, V::Dict(fields)), ("note", V::Str(note))]));
            }
        };
        let ch = match &r.chattering {
            None => V::Null,
            Some(c) => V::Dict(vec![
                ("amplitude_s", num(c.amplitude_s, "chattering amplitude")?),
                ("amplitude_y", num(c.amplitude_y, "chattering amplitude")?),
                ("frequency", num(c.frequency, "chattering frequency")?),
                (
                    "predicted",
                    match c.predicted {
                        None => V::Null,
                        Some((a, w)) => V::Dict(vec![
                            ("amplitude_s", num(a, "predicted amplitude")?),
                            ("frequency", num(w, "predicted frequency")?),
                        ]),
                    },
                ),
            ]),
        };
        let y: Vec<f64> = r.trace.x.iter().map(|x| x.first().copied().unwrap_or(0.0)).collect();
        Ok(V::Dict(vec![
            ("surface", V::Str(sm.surface.description.clone())),
            ("coefficients", nums(sm.surface.coefficients(), "a surface coefficient")?),
            ("time_constants", nums(&r.time_constants, "a time constant")?),
            ("s0", num(r.s0, "s0")?),
            ("reaching_time", opt_num(r.reaching_time, "reaching time")?),
            ("reaching_point", r.reaching_point.as_deref().map_or(Ok(V::Null), |p| nums(p, "reaching point"))?),
            ("eta", opt_num(r.eta, "eta")?),
            ("sliding_start", opt_num(r.sliding_start, "sliding start")?),
            ("sliding_deviation", opt_num(r.sliding_deviation, "sliding deviation")?),
            ("sliding_deviation_abs", opt_num(r.sliding_deviation_abs, "sliding deviation")?),
            ("deviation_scale", opt_num(r.deviation_scale, "deviation scale")?),
            ("equivalent_control_margin", opt_num(r.equivalent_control_margin, "margin")?),
            ("max_s_after_reaching", opt_num(r.max_s_after_reaching, "max s")?),
            ("layer_output_bound", opt_num(r.layer_output_bound, "layer bound")?),
            ("chattering", ch),
            ("stays_in_stable_layer", opt_bool(r.stays_in_stable_layer)),
            ("switches", V::Int(r.trace.switch_times.len() as i64)),
            ("final_abs_y", num(r.final_abs_y, "final y")?),
            ("t", nums(&r.trace.t, "a time")?),
            ("s", nums(&r.trace.sigma, "s")?),
            ("u", nums(&r.trace.u, "u")?),
            ("y", nums(&y, "y")?),
        ]))
    })?;
    to_py(py, out)
}

/// PI(D) step response through a saturated actuator: none, clamping, back-calculation
/// (`lure design antiwindup`).
#[pyfunction]
#[pyo3(signature = (plant_spec, kp, ti, u_min, u_max, td=0.0, n=10.0, step=1.0, t_end=50.0, tracking_time=None))]
#[allow(clippy::too_many_arguments)]
fn design_antiwindup(
    py: Python<'_>,
    plant_spec: PlantSpec,
    kp: f64,
    ti: f64,
    u_min: f64,
    u_max: f64,
    td: f64,
    n: f64,
    step: f64,
    t_end: f64,
    tracking_time: Option<f64>,
) -> PyResult<PyObject> {
    use lure::design::antiwindup::{AntiWindup, Pid};
    let out = guard_big_stack(py, move || {
        let file = lure::io::AntiwindupFile {
            plant: plant(plant_spec)?.tf,
            pid: Pid { kp, ti, td, n },
            limits: (u_min, u_max),
            step,
            t_end,
            tracking_time,
        };
        let runs = lure::antiwindup(&file).map_err(facade)?.runs;
        let mut rows = Vec::new();
        for r in &runs {
            let m = &r.metrics;
            rows.push(V::Dict(vec![
                ("rule", V::Str(r.rule.name().into())),
                (
                    "tracking_time",
                    match r.rule {
                        AntiWindup::BackCalculation { tracking_time } => num(tracking_time, "tracking time")?,
                        _ => V::Null,
                    },
                ),
                ("overshoot_percent", num(m.overshoot_percent, "overshoot")?),
                ("peak_time", num(m.peak_time, "peak time")?),
                ("rise_time", opt_num(m.rise_time, "rise time")?),
                ("settling_time", opt_num(m.settling_time, "settling time")?),
                ("iae", num(m.iae, "IAE")?),
                ("saturated_fraction", num(m.saturated_fraction, "saturated fraction")?),
                ("max_integral", num(m.max_integral, "max integral")?),
                ("t", nums(&r.t, "a time")?),
                ("y", nums(&r.y, "y")?),
                ("u", nums(&r.u, "u")?),
            ]));
        }
        Ok(V::Dict(vec![("step", num(step, "step")?), ("responses", V::List(rows))]))
    })?;
    to_py(py, out)
}

/// Relay-feedback autotuning: $K_u$, $T_u$ estimated and exact, PID settings
/// (`lure design autotune`).
#[pyfunction]
#[pyo3(signature = (plant_spec, amplitude=1.0, hysteresis=0.0, t_end=None))]
fn design_autotune(
    py: Python<'_>,
    plant_spec: PlantSpec,
    amplitude: f64,
    hysteresis: f64,
    t_end: Option<f64>,
) -> PyResult<PyObject> {
    use lure::design::autotune::{RelayTest, Tuning, Ultimate};
    let out = guard_big_stack(py, move || {
        let p = plant(plant_spec)?;
        if amplitude.abs() < 1e-150 || amplitude.abs() > 1e150 {
            return input(format!(
                "amplitude = {amplitude:e} is outside [1e-150, 1e150], where the analysis keeps double precision (rescale the loop's units)"
            ));
        }
        let file = lure::io::AutotuneFile { plant: p.tf, test: RelayTest { amplitude, hysteresis, t_end } };
        let r = lure::autotune(&file).map_err(facade)?.result;
        let ult = |u: &Ultimate| -> Out<V> {
            Ok(V::Dict(vec![
                ("gain", num(u.gain, "ultimate gain")?),
                ("frequency", num(u.frequency, "ultimate frequency")?),
                ("period", num(u.period, "ultimate period")?),
            ]))
        };
        let tunings = |ts: &[Tuning]| -> Out<V> {
            Ok(V::List(
                ts.iter()
                    .map(|t| {
                        Ok(V::Dict(vec![
                            ("rule", V::Str(t.rule.to_string())),
                            ("kp", num(t.kp, "kp")?),
                            ("ti", opt_num(t.ti, "ti")?),
                            ("td", opt_num(t.td, "td")?),
                        ]))
                    })
                    .collect::<Out<_>>()?,
            ))
        };
        let margins = r
            .margins
            .iter()
            .map(|m| {
                Ok(V::Dict(vec![
                    ("crossover", opt_num(m.crossover, "crossover")?),
                    ("phase_margin_deg", opt_num(m.phase_margin, "phase margin")?),
                    ("phase_crossover", opt_num(m.phase_crossover, "phase crossover")?),
                    ("gain_margin", opt_num(m.gain_margin, "gain margin")?),
                ]))
            })
            .collect::<Out<Vec<_>>>()?;
        Ok(V::Dict(vec![
            ("amplitude", num(r.amplitude, "amplitude")?),
            ("period", num(r.period, "period")?),
            ("estimate", ult(&r.estimate)?),
            ("exact", r.exact.as_ref().map_or(Ok(V::Null), ult)?),
            (
                "predicted",
                match r.predicted {
                    None => V::Null,
                    Some((a, w)) => V::Dict(vec![
                        ("amplitude", num(a, "predicted amplitude")?),
                        ("frequency", num(w, "predicted frequency")?),
                    ]),
                },
            ),
            ("gain_error", opt_num(r.gain_error, "gain error")?),
            ("period_error", opt_num(r.period_error, "period error")?),
            ("tunings", tunings(&r.tunings)?),
            ("margins", V::List(margins)),
            ("exact_tunings", tunings(&r.exact_tunings)?),
        ]))
    })?;
    to_py(py, out)
}

/// The smallest gain, lag or lead change that stops a predicted limit cycle, verified by
/// simulation (`lure design compensate`).
#[pyfunction]
#[pyo3(signature = (plant_spec, element_spec, margin=2.0))]
fn design_compensate(
    py: Python<'_>,
    plant_spec: PlantSpec,
    element_spec: ElementSpec,
    margin: f64,
) -> PyResult<PyObject> {
    use lure::design::compensate::{Candidate, Compensator};
    let out = guard_big_stack(py, move || {
        let file = lure::io::CompensateFile { plant: plant(plant_spec)?.tf, element: element(element_spec)?, margin };
        let c = lure::compensate(&file).map_err(facade)?.result;
        let verification = |v: Option<lure::design::compensate::Verification>| -> Out<V> {
            Ok(match v {
                None => V::Null,
                Some(v) => V::Dict(vec![
                    ("final_amplitude", num(v.final_amplitude, "final amplitude")?),
                    ("hunting_stops", V::Bool(v.hunting_stops)),
                    ("decaying", V::Bool(v.decaying)),
                ]),
            })
        };
        let candidate = |c: &Option<Candidate>| -> Out<V> {
            let Some(c) = c else { return Ok(V::Null) };
            let (kind, params) = match c.compensator {
                Compensator::Gain(k) => ("gain", V::Dict(vec![("k", num(k, "gain")?)])),
                Compensator::Lag { wz, wp } => {
                    ("lag", V::Dict(vec![("wz", num(wz, "zero")?), ("wp", num(wp, "pole")?)]))
                }
                Compensator::Lead { wz, wp } => {
                    ("lead", V::Dict(vec![("wz", num(wz, "zero")?), ("wp", num(wp, "pole")?)]))
                }
            };
            Ok(V::Dict(vec![
                ("kind", V::Str(kind.into())),
                ("parameters", params),
                ("description", V::Str(c.compensator.describe())),
                ("critical_gain", opt_num(c.critical_gain, "critical gain")?),
                ("meets_margin", V::Bool(c.meets_margin)),
                ("remaining_cycles", V::Int(c.remaining_cycles as i64)),
                ("verification", verification(c.verification)?),
            ]))
        };
        let hunt = c.before.limit_cycles.iter().filter(|l| l.stable).max_by(|a, b| a.amplitude.total_cmp(&b.amplitude));
        Ok(V::Dict(vec![
            ("margin", num(margin, "margin")?),
            ("critical_gain", opt_num(c.before.critical_gain, "critical gain")?),
            (
                "hunting",
                match hunt {
                    None => V::Null,
                    Some(l) => V::Dict(vec![
                        ("amplitude", num(l.amplitude, "amplitude")?),
                        ("frequency", num(l.frequency, "frequency")?),
                    ]),
                },
            ),
            ("before_verification", verification(c.before_verification)?),
            ("gain", candidate(&c.gain)?),
            ("lag", candidate(&c.lag)?),
            ("lead", candidate(&c.lead)?),
            ("notes", V::List(c.notes.iter().map(|n| V::Str(n.clone())).collect())),
        ]))
    })?;
    to_py(py, out)
}

// ---------------------------------------------------------------------------------------------
// n-state systems: equilibria, linearise

/// The $n$-state system as the facade's report functions take it: the system file that says
/// the same (`[system]`, `[parameters]`, `[inputs]`, `[outputs]`, `[window]`), read by
/// `lure::io::state_system_text`, which checks it as it checks a file.
fn state_system_file(
    states: &[String],
    window: Option<&[(f64, f64)]>,
    inputs: &[f64],
    outputs: &[String],
    parameters: &[(String, f64)],
) -> Out<lure::io::StateSystemFile> {
    let mut text = String::from("[system]\n");
    for (i, s) in states.iter().enumerate() {
        text.push_str(&format!("x{} = {}\n", i + 1, toml_string(s)));
    }
    if !parameters.is_empty() {
        text.push_str("[parameters]\n");
        for (k, v) in parameters {
            text.push_str(&format!("{} = {}\n", toml_string(k), toml_number(*v)));
        }
    }
    if !inputs.is_empty() {
        text.push_str("[inputs]\n");
        for (i, v) in inputs.iter().enumerate() {
            text.push_str(&format!("u{} = {}\n", i + 1, toml_number(*v)));
        }
    }
    if !outputs.is_empty() {
        text.push_str("[outputs]\n");
        for (i, s) in outputs.iter().enumerate() {
            text.push_str(&format!("y{} = {}\n", i + 1, toml_string(s)));
        }
    }
    if let Some(w) = window {
        text.push_str("[window]\n");
        for (i, (lo, hi)) in w.iter().enumerate() {
            text.push_str(&format!("x{} = [{}, {}]\n", i + 1, toml_number(*lo), toml_number(*hi)));
        }
    }
    lure::io::state_system_text(&text, "the system").map_err(|e| facade(e.into()))
}

fn rows_v(m: &DMatrix<f64>, what: &str) -> Out<V> {
    Ok(V::List(m.row_iter().map(|r| nums(&r.iter().copied().collect::<Vec<_>>(), what)).collect::<Out<_>>()?))
}

fn opt_matrix_v(m: &Option<DMatrix<f64>>, what: &str) -> Out<V> {
    m.as_ref().map_or(Ok(V::Null), |m| rows_v(m, what))
}

/// Every equilibrium of an $n$-state system in a window, certified (`lure equilibria`).
#[pyfunction]
#[pyo3(signature = (states, window, inputs=None, parameters=None, max_boxes=None))]
fn equilibria(
    py: Python<'_>,
    states: Vec<String>,
    window: Option<Vec<(f64, f64)>>,
    inputs: Option<Vec<f64>>,
    parameters: Option<Vec<(String, f64)>>,
    max_boxes: Option<u64>,
) -> PyResult<PyObject> {
    let v = guard_big_stack(py, move || {
        if let Some(w) = &window {
            if w.len() != states.len() {
                return input(format!(
                    "window: {} sides for {} states (give one [lo, hi] per state)",
                    w.len(),
                    states.len()
                ));
            }
        }
        let budget = max_boxes.map(lure::io::max_boxes).transpose().map_err(|e| facade(e.into()))?;
        let file = state_system_file(
            &states,
            window.as_deref(),
            &inputs.unwrap_or_default(),
            &[],
            &parameters.unwrap_or_default(),
        )?;
        let r = lure::equilibria(&file, budget).map_err(facade)?;
        let res = &r.result;
        let eqs = res
            .equilibria
            .iter()
            .map(|e| {
                Ok(V::Dict(vec![
                    ("x", nums(&e.x, "an equilibrium")?),
                    ("eigenvalues", complexes(&e.eigenvalues, "an eigenvalue")?),
                    ("kind", V::Str(e.kind.as_str().into())),
                    ("unstable_dimension", V::Int(e.unstable_dimension as i64)),
                    (
                        "enclosure",
                        V::List(e.enclosure.iter().map(|b| pair([b.lo, b.hi], "an enclosure")).collect::<Out<_>>()?),
                    ),
                    ("on_boundary", V::Bool(e.on_boundary)),
                    ("hyperbolicity_margin", opt_num(e.hyperbolicity_margin, "a hyperbolicity margin")?),
                    ("reason", opt_str(e.reason.as_deref())),
                    ("stable_basis", opt_matrix_v(&e.stable_basis, "a stable basis")?),
                    ("unstable_basis", opt_matrix_v(&e.unstable_basis, "an unstable basis")?),
                ]))
            })
            .collect::<Out<Vec<_>>>()?;
        let hull = |h: &[lure::system::Interval], what: &str| -> Out<V> {
            Ok(V::List(h.iter().map(|b| pair([b.lo, b.hi], what)).collect::<Out<_>>()?))
        };
        let sets = res
            .undecided
            .sets
            .iter()
            .map(|st| {
                Ok(V::Dict(vec![
                    (
                        "shape",
                        V::Str(
                            if st.shape == lure::system::SetShape::Manifold { "manifold" } else { "cluster" }.into(),
                        ),
                    ),
                    ("boxes", V::Int(st.boxes as i64)),
                    ("hull", hull(&st.hull, "a hull")?),
                    ("dimension_estimate", st.dimension_estimate.map_or(V::Null, |d| V::Int(d as i64))),
                    ("points", V::List(st.points.iter().map(|q| nums(q, "a point")).collect::<Out<_>>()?)),
                    ("max_residual", num(st.max_residual, "a residual")?),
                ]))
            })
            .collect::<Out<Vec<_>>>()?;
        let undecided = V::Dict(vec![
            ("count", V::Int(res.undecided.count as i64)),
            ("hull", res.undecided.hull.as_ref().map_or(Ok(V::Null), |h| hull(h, "a hull"))?),
            ("sets", V::List(sets)),
        ]);
        let sides = V::List(r.window.iter().map(|&(lo, hi)| pair([lo, hi], "the window")).collect::<Out<_>>()?);
        Ok(V::Dict(vec![
            ("equilibria", V::List(eqs)),
            ("complete", V::Bool(res.complete)),
            ("undecided", undecided),
            ("boxes", V::Int(res.boxes as i64)),
            ("max_boxes", V::Int(res.max_boxes as i64)),
            ("window", sides),
            ("notes", V::List(res.notes.iter().map(|s| V::Str(s.clone())).collect())),
        ]))
    })?;
    to_py(py, v)
}

/// $A, B, C, D$ of an $n$-state system at a point, eigenvalues, rank tests (`lure linearise`).
#[pyfunction]
#[pyo3(signature = (states, x, u=None, inputs=None, outputs=None, parameters=None))]
fn linearise(
    py: Python<'_>,
    states: Vec<String>,
    x: Vec<f64>,
    u: Option<Vec<f64>>,
    inputs: Option<Vec<f64>>,
    outputs: Option<Vec<String>>,
    parameters: Option<Vec<(String, f64)>>,
) -> PyResult<PyObject> {
    let v = guard_big_stack(py, move || {
        let inputs = inputs.unwrap_or_default();
        let outputs = outputs.unwrap_or_default();
        if x.len() != states.len() {
            return input(format!("at: {} state values for {} states", x.len(), states.len()));
        }
        let u = u.unwrap_or_else(|| inputs.clone());
        if u.len() != inputs.len() {
            return input(format!("at: {} input values for {} inputs", u.len(), inputs.len()));
        }
        for (i, v) in x.iter().chain(&u).enumerate() {
            if !v.is_finite() {
                return input(format!("at[{i}] is not finite ({v})"));
            }
        }
        let file = state_system_file(&states, None, &inputs, &outputs, &parameters.unwrap_or_default())?;
        let r = lure::linearise(&file, &x, &u).map_err(facade)?;
        let l = &r.result;
        let rank = |t: Option<&lure::system::RankTest>| -> Out<V> {
            t.map_or(Ok(V::Null), |t| {
                Ok(V::Dict(vec![
                    ("rank", V::Int(t.rank as i64)),
                    ("tolerance", num(t.tolerance, "a rank tolerance")?),
                    ("singular_values", nums(&t.singular_values, "a singular value")?),
                ]))
            })
        };
        let distance = |d: Option<&lure::system::Distance>| -> Out<V> {
            d.map_or(Ok(V::Null), |d| {
                Ok(V::Dict(vec![("value", num(d.value, "a distance")?), ("at", complex(d.at, "a minimiser")?)]))
            })
        };
        let tf = match &l.transfer_function {
            None => V::Null,
            Some(g) => V::Dict(vec![
                ("num", nums(&g.num().coeffs_descending(), "a numerator coefficient")?),
                ("den", nums(&g.den().coeffs_descending(), "a denominator coefficient")?),
            ]),
        };
        Ok(V::Dict(vec![
            ("x", nums(&l.x, "the point")?),
            ("u", nums(&l.u, "the inputs")?),
            ("a", rows_v(&l.a, "A")?),
            ("b", opt_matrix_v(&l.b, "B")?),
            ("c", opt_matrix_v(&l.c, "C")?),
            ("d", opt_matrix_v(&l.d, "D")?),
            ("eigenvalues", complexes(&l.eigenvalues, "an eigenvalue")?),
            ("controllable", opt_bool(l.controllable)),
            ("observable", opt_bool(l.observable)),
            ("controllability", rank(l.controllability.as_ref())?),
            ("observability", rank(l.observability.as_ref())?),
            ("distance_to_uncontrollability", distance(l.distance_to_uncontrollability.as_ref())?),
            ("distance_to_unobservability", distance(l.distance_to_unobservability.as_ref())?),
            ("transfer_function", tf),
            ("is_equilibrium", V::Bool(l.is_equilibrium)),
            ("residual", num(l.residual, "the residual")?),
        ]))
    })?;
    to_py(py, v)
}

// ---------------------------------------------------------------------------------------------
// Describing-function forced response and gain branches

fn forced_failure(e: lure::descfn::ForcedError) -> Fail {
    match e {
        lure::descfn::ForcedError::InvalidInput { .. } => Fail::Input(e.to_string()),
        other => Fail::Internal(other.to_string()),
    }
}

/// The describing-function forced response (the one call to switch to a facade report).
fn forced_computation(
    p: &Plant,
    e: &Element,
    amplitude: f64,
    w1: f64,
    w2: f64,
    n: usize,
) -> Out<lure::descfn::ForcedResponse> {
    lure::descfn::forced_response(&p.tf, e, amplitude, w1, w2, n).map_err(forced_failure)
}

/// The cycles over a grid of gains (the one call to switch to a facade report).
fn branch_computation(p: &Plant, e: &Element, k1: f64, k2: f64, n: usize) -> Out<lure::descfn::GainBranches> {
    lure::descfn::gain_branches(&p.tf, e, k1, k2, n).map_err(forced_failure)
}

/// Forced response to $r = R\sin\omega t$ by the describing function (`lure forced`).
#[pyfunction]
fn forced(
    py: Python<'_>,
    plant_spec: PlantSpec,
    element_spec: ElementSpec,
    amplitude: f64,
    w1: f64,
    w2: f64,
    n: usize,
) -> PyResult<PyObject> {
    let v = guard_big_stack(py, move || {
        let (p, e) = (plant(plant_spec)?, element(element_spec)?);
        let r = forced_computation(&p, &e, amplitude, w1, w2, n)?;
        let response = r
            .response
            .iter()
            .map(|fp| {
                let sols = fp
                    .solutions
                    .iter()
                    .map(|s| {
                        Ok(V::Dict(vec![
                            ("error_amplitude", num(s.error_amplitude, "an error amplitude")?),
                            ("output_amplitude", num(s.output_amplitude, "an output amplitude")?),
                            ("output_phase", num(s.output_phase, "an output phase")?),
                            ("stable", V::Bool(s.stable)),
                            ("slope", num(s.slope, "a slope")?),
                        ]))
                    })
                    .collect::<Out<Vec<_>>>()?;
                Ok(V::Dict(vec![
                    ("frequency", num(fp.frequency, "a frequency")?),
                    ("solutions", V::List(sols)),
                    ("complete", V::Bool(fp.complete)),
                ]))
            })
            .collect::<Out<Vec<_>>>()?;
        let jumps = r
            .jumps
            .iter()
            .map(|j| {
                Ok(V::Dict(vec![
                    ("frequency", num(j.frequency, "a jump frequency")?),
                    ("sweep", V::Str(j.sweep.name().into())),
                    ("error_amplitude", num(j.error_amplitude, "an error amplitude")?),
                    ("from_output_amplitude", num(j.from_output_amplitude, "an output amplitude")?),
                    ("to_output_amplitude", opt_num(j.to_output_amplitude, "an output amplitude")?),
                    ("to_error_amplitude", opt_num(j.to_error_amplitude, "an error amplitude")?),
                ]))
            })
            .collect::<Out<Vec<_>>>()?;
        let bands = r
            .three_solution_bands
            .iter()
            .map(|b| {
                Ok(V::Dict(vec![
                    ("from", num(b.from, "a band end")?),
                    ("to", num(b.to, "a band end")?),
                    ("from_is_fold", V::Bool(b.from_is_fold)),
                    ("to_is_fold", V::Bool(b.to_is_fold)),
                    ("solutions", V::Int(b.solutions as i64)),
                ]))
            })
            .collect::<Out<Vec<_>>>()?;
        Ok(V::Dict(vec![
            ("input_amplitude", num(r.input_amplitude, "the input amplitude")?),
            ("response", V::List(response)),
            ("jumps", V::List(jumps)),
            ("three_solution_bands", V::List(bands)),
            ("exhaustive", V::Bool(r.exhaustive)),
            ("warnings", V::List(r.warnings.iter().map(|s| V::Str(s.clone())).collect())),
        ]))
    })?;
    to_py(py, v)
}

/// Limit cycles of the loop with the plant scaled by $K$ over a grid of gains (`lure branch`).
#[pyfunction]
fn branch(
    py: Python<'_>,
    plant_spec: PlantSpec,
    element_spec: ElementSpec,
    k1: f64,
    k2: f64,
    n: usize,
) -> PyResult<PyObject> {
    let v = guard_big_stack(py, move || {
        let (p, e) = (plant(plant_spec)?, element(element_spec)?);
        let r = branch_computation(&p, &e, k1, k2, n)?;
        let df =
            r.df.iter()
                .map(|g| {
                    let cycles = g
                        .cycles
                        .iter()
                        .map(|c| {
                            Ok(V::Dict(vec![
                                ("amplitude", num(c.amplitude, "an amplitude")?),
                                ("frequency", num(c.frequency, "a frequency")?),
                                ("stable", V::Bool(c.stable)),
                            ]))
                        })
                        .collect::<Out<Vec<_>>>()?;
                    Ok(V::Dict(vec![("gain", num(g.gain, "a gain")?), ("cycles", V::List(cycles))]))
                })
                .collect::<Out<Vec<_>>>()?;
        let folds = r
            .folds
            .iter()
            .map(|f| {
                Ok(V::Dict(vec![
                    ("gain", num(f.gain, "a fold gain")?),
                    ("amplitude", num(f.amplitude, "a fold amplitude")?),
                    ("frequency", num(f.frequency, "a fold frequency")?),
                    ("source", V::Str("df".into())),
                ]))
            })
            .collect::<Out<Vec<_>>>()?;
        Ok(V::Dict(vec![
            ("df", V::List(df)),
            ("folds", V::List(folds)),
            ("critical_gain", opt_num(r.critical_gain, "the critical gain")?),
            ("warnings", V::List(r.warnings.iter().map(|s| V::Str(s.clone())).collect())),
        ]))
    })?;
    to_py(py, v)
}

/// A deliberate panic inside a guarded call (tests that no panic reaches Python).
#[pyfunction]
fn _panic_for_test(py: Python<'_>) -> PyResult<()> {
    guard(py, || -> Out<()> { std::panic::panic_any("deliberate panic".to_string()) })?;
    Ok(())
}

/// The native module.
#[pymodule]
fn _lure(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("LureError", m.py().get_type::<LureError>())?;
    m.add_function(wrap_pyfunction!(element_info, m)?)?;
    m.add_function(wrap_pyfunction!(element_eval, m)?)?;
    m.add_function(wrap_pyfunction!(describing_function, m)?)?;
    m.add_function(wrap_pyfunction!(describing_function_bytes, m)?)?;
    m.add_function(wrap_pyfunction!(plant_info, m)?)?;
    m.add_function(wrap_pyfunction!(frequency_response, m)?)?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(portrait, m)?)?;
    m.add_function(wrap_pyfunction!(vdot, m)?)?;
    m.add_function(wrap_pyfunction!(roa, m)?)?;
    m.add_function(wrap_pyfunction!(lyap, m)?)?;
    m.add_function(wrap_pyfunction!(sector, m)?)?;
    m.add_function(wrap_pyfunction!(design_sliding, m)?)?;
    m.add_function(wrap_pyfunction!(design_antiwindup, m)?)?;
    m.add_function(wrap_pyfunction!(design_autotune, m)?)?;
    m.add_function(wrap_pyfunction!(design_compensate, m)?)?;
    m.add_function(wrap_pyfunction!(equilibria, m)?)?;
    m.add_function(wrap_pyfunction!(linearise, m)?)?;
    m.add_function(wrap_pyfunction!(forced, m)?)?;
    m.add_function(wrap_pyfunction!(branch, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
