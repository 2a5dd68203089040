//! Reading elements from a parameter table (the TOML `[nonlinearity]` table) or from the
//! inline form `kind(name=value, ...)`; both go through the same validation.

use crate::element::{Element, Kind};
use crate::error::NlError;

/// A parameter value as written in a file: a number or a string.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// A number.
    Number(f64),
    /// A string (the `expr` of a custom element).
    Text(String),
}

fn known(kind: Kind) -> &'static str {
    match kind {
        Kind::Saturation => "slope, breakpoint, output_limit",
        Kind::DeadZone => "slope, half_width",
        Kind::Relay => "output, deadzone, hysteresis",
        Kind::Backlash => "slope, gap",
        Kind::Coulomb => "force, viscous",
        Kind::Quantizer => "step",
        Kind::SquareLaw | Kind::Cubic => "gain",
        Kind::Custom => "expr",
    }
}

struct Table<'a> {
    kind: Kind,
    params: &'a [(String, ParamValue)],
}

impl Table<'_> {
    fn number(&self, name: &'static str) -> Result<Option<f64>, NlError> {
        let mut found = None;
        for (k, v) in self.params {
            if k == name {
                if found.is_some() {
                    return Err(NlError::Conflict { kind: self.kind.name(), first: name, second: name.to_string() });
                }
                found = Some(match v {
                    ParamValue::Number(x) => *x,
                    ParamValue::Text(t) => t.trim().parse::<f64>().map_err(|_| NlError::WrongType {
                        kind: self.kind.name(),
                        param: name.to_string(),
                        expected: "a number",
                        got: t.clone(),
                    })?,
                });
            }
        }
        Ok(found)
    }

    fn or(&self, name: &'static str, default: f64) -> Result<f64, NlError> {
        Ok(self.number(name)?.unwrap_or(default))
    }

    fn required(&self, name: &'static str) -> Result<f64, NlError> {
        self.number(name)?.ok_or(NlError::MissingParameter { kind: self.kind.name(), param: name })
    }
}

impl Element {
    /// Builds an element from its kind name and a parameter list, with the defaults and
    /// validation of lure's file format.
    ///
    /// # Errors
    /// Unknown kind or parameter, a missing or conflicting parameter, or an invalid value; the
    /// error names the parameter.
    pub fn from_params(kind: &str, params: &[(String, ParamValue)]) -> Result<Self, NlError> {
        let k = Kind::from_name(kind).ok_or_else(|| NlError::UnknownKind(kind.to_string()))?;
        let allowed: Vec<&str> = known(k).split(", ").collect();
        for (name, _) in params {
            if !allowed.contains(&name.as_str()) {
                return Err(NlError::UnknownParameter { kind: k.name(), param: name.clone(), known: known(k) });
            }
        }
        let t = Table { kind: k, params };
        match k {
            Kind::Saturation => {
                let slope = t.or("slope", 1.0)?;
                match (t.number("breakpoint")?, t.number("output_limit")?) {
                    (Some(_), Some(_)) => Err(NlError::Conflict {
                        kind: "saturation",
                        first: "breakpoint",
                        second: "output_limit".into(),
                    }),
                    (None, None) => Err(NlError::MissingParameter { kind: "saturation", param: "breakpoint" }),
                    (Some(s), None) => Element::saturation(slope, s),
                    (None, Some(l)) => {
                        if !(l.is_finite() && l > 0.0) {
                            return Err(NlError::InvalidValue {
                                kind: "saturation",
                                param: "output_limit",
                                requirement: "a finite number > 0",
                                value: l,
                            });
                        }
                        // Validate the slope first so that the breakpoint error cannot mask it.
                        Element::saturation(slope, 1.0)?;
                        Element::saturation(slope, l / slope)
                    }
                }
            }
            Kind::DeadZone => Element::deadzone(t.or("slope", 1.0)?, t.required("half_width")?),
            Kind::Relay => Element::relay(t.or("output", 1.0)?, t.or("deadzone", 0.0)?, t.or("hysteresis", 0.0)?),
            Kind::Backlash => Element::backlash(t.or("slope", 1.0)?, t.required("gap")?),
            Kind::Coulomb => Element::coulomb(t.or("force", 1.0)?, t.or("viscous", 0.0)?),
            Kind::Quantizer => Element::quantizer(t.required("step")?),
            Kind::SquareLaw => Element::square_law(t.or("gain", 1.0)?),
            Kind::Cubic => Element::cubic(t.or("gain", 1.0)?),
            Kind::Custom => {
                let mut expr = None;
                for (name, v) in params {
                    if name == "expr" {
                        if expr.is_some() {
                            return Err(NlError::Conflict { kind: "custom", first: "expr", second: "expr".into() });
                        }
                        expr = Some(match v {
                            ParamValue::Text(s) => s.clone(),
                            ParamValue::Number(x) => {
                                return Err(NlError::WrongType {
                                    kind: "custom",
                                    param: "expr".into(),
                                    expected: "a string",
                                    got: x.to_string(),
                                })
                            }
                        });
                    }
                }
                Element::custom(&expr.ok_or(NlError::MissingParameter { kind: "custom", param: "expr" })?)
            }
        }
    }

    /// Parses the inline form `kind(name=value, ...)` (or a bare `kind`), e.g.
    /// `saturation(slope=2, breakpoint=1.5)` or `custom(expr="x - x^3/3")`.
    ///
    /// # Errors
    /// A malformed text, or anything [`Element::from_params`] rejects.
    pub fn from_inline(text: &str) -> Result<Self, NlError> {
        let bad = |reason| NlError::Inline { text: text.to_string(), reason };
        let s = text.trim();
        let (kind, args) = match s.find('(') {
            None => (s, ""),
            Some(i) => {
                if !s.ends_with(')') {
                    return Err(bad("expected `)` at the end"));
                }
                (s[..i].trim(), &s[i + 1..s.len() - 1])
            }
        };
        if kind.is_empty() {
            return Err(bad("missing the kind before `(`"));
        }
        let mut params = Vec::new();
        for part in split_top_level(args) {
            let part = part.trim();
            if part.is_empty() {
                continue;
            }
            let Some((name, value)) = part.split_once('=') else {
                return Err(bad("each parameter must be written name=value"));
            };
            let (name, value) = (name.trim(), value.trim());
            if name.is_empty() {
                return Err(bad("a parameter has no name"));
            }
            let v = if let Some(q) = value.strip_prefix('"').and_then(|v| v.strip_suffix('"')) {
                ParamValue::Text(q.to_string())
            } else if let Some(q) = value.strip_prefix('\'').and_then(|v| v.strip_suffix('\'')) {
                ParamValue::Text(q.to_string())
            } else if let Ok(x) = value.parse::<f64>() {
                ParamValue::Number(x)
            } else {
                ParamValue::Text(value.to_string())
            };
            params.push((name.to_string(), v));
        }
        Element::from_params(kind, &params)
    }
}

/// Splits at commas outside parentheses and quotes.
fn split_top_level(s: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut depth = 0i32;
    let mut quote: Option<char> = None;
    let mut start = 0;
    for (i, c) in s.char_indices() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '(') => depth += 1,
            (None, ')') => depth -= 1,
            (None, ',') if depth == 0 => {
                out.push(&s[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(&s[start..]);
    out
}
