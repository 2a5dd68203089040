//! JSON values that never contain a non-finite number (CLI.md: NaN is an internal failure).

use crate::error::{Error, Result};
use lure_lti::Complex64;
use serde_json::{Map, Value};

/// A finite number, or an internal failure naming `what`.
pub(crate) fn num(x: f64, what: &str) -> Result<Value> {
    if x.is_finite() {
        Ok(Value::from(x))
    } else {
        Err(Error::internal(format!("internal error: {what} is not finite ({x})")))
    }
}

/// A number where infinity means "unbounded" and is written as `null`.
pub(crate) fn num_or_unbounded(x: f64, what: &str) -> Result<Value> {
    if x == f64::INFINITY {
        Ok(Value::Null)
    } else {
        num(x, what)
    }
}

/// `{"re": x, "im": y}`.
pub(crate) fn complex(z: Complex64, what: &str) -> Result<Value> {
    let mut m = Map::new();
    m.insert("re".into(), num(z.re, what)?);
    m.insert("im".into(), num(z.im, what)?);
    Ok(Value::Object(m))
}

/// An object from key–value pairs.
pub(crate) fn obj(pairs: Vec<(&str, Value)>) -> Value {
    Value::Object(pairs.into_iter().map(|(k, v)| (k.to_string(), v)).collect())
}

/// An optional number (`null` when absent).
pub(crate) fn opt_num(x: Option<f64>, what: &str) -> Result<Value> {
    x.map_or(Ok(Value::Null), |v| num(v, what))
}

/// An array of finite numbers.
pub(crate) fn arr(v: &[f64], what: &str) -> Result<Value> {
    Ok(Value::Array(v.iter().map(|x| num(*x, what)).collect::<Result<_>>()?))
}
