//! `lure df ELEMENT --amplitudes A,...`.

use crate::fail::Outcome;

/// Runs `lure df`.
pub fn run(element: &str, amplitudes: &str, method: Option<&str>, bias: Option<f64>, as_json: bool) -> Outcome<()> {
    let e = lure::io::inline_element(element)?;
    let amps = lure::io::number_list(amplitudes, "--amplitudes")?;
    let r = lure::df(&e, &amps, method, bias)?;
    crate::output::print(&r, as_json)
}
