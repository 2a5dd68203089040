//! `lure design ...`: sliding mode, anti-windup, relay autotuning, describing-function
//! compensation, gain scheduling.

mod antiwindup;
mod autotune;
mod compensate;
mod schedule;
mod sliding;

pub use antiwindup::{antiwindup, AntiwindupReport};
pub use autotune::{autotune, AutotuneReport};
pub use compensate::{compensate, CompensateReport};
pub use schedule::{schedule, ScheduleReport, WARNING as SCHEDULE_WARNING};
pub use sliding::{sliding, SlidingReport, SlidingStop};

use crate::error::Error;
use lure_design::DesignError;

/// A design error as the reports give it: `context: message`, bad input or internal.
pub(crate) fn design_failure(context: &str, e: DesignError) -> Error {
    if crate::io::design_is_input(&e) {
        Error::Input(format!("{context}: {e}"))
    } else {
        Error::Internal(format!("{context}: {e}"))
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
