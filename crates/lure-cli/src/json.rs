//! JSON output that never contains a non-finite number (CLI.md: NaN is an internal failure).

use crate::fail::{Failure, Outcome};
use lure_lti::Complex64;
use serde_json::{Map, Value};

/// A finite number, or an internal failure naming `what`.
pub fn num(x: f64, what: &str) -> Outcome<Value> {
    if x.is_finite() {
        Ok(Value::from(x))
    } else {
        Err(Failure::internal(format!("internal error: {what} is not finite ({x})")))
    }
}

/// A number where infinity means "unbounded" and is written as `null`.
pub fn num_or_unbounded(x: f64, what: &str) -> Outcome<Value> {
    if x == f64::INFINITY {
        Ok(Value::Null)
    } else {
        num(x, what)
    }
}

/// `{"re": x, "im": y}`.
pub fn complex(z: Complex64, what: &str) -> Outcome<Value> {
    let mut m = Map::new();
    m.insert("re".into(), num(z.re, what)?);
    m.insert("im".into(), num(z.im, what)?);
    Ok(Value::Object(m))
}

/// An object from key–value pairs.
pub fn obj(pairs: Vec<(&str, Value)>) -> Value {
    Value::Object(pairs.into_iter().map(|(k, v)| (k.to_string(), v)).collect())
}

/// Prints a JSON value as one line.
pub fn print(v: &Value) {
    println!("{v}");
}
