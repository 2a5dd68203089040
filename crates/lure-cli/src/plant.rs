//! `lure plant FILE`.

use crate::fail::Outcome;
use std::path::Path;

/// Runs `lure plant`.
pub fn run(file: &Path, max_frequency: Option<f64>, as_json: bool) -> Outcome<()> {
    let lp = lure::io::read_loop(file)?;
    let r = lure::plant(&lp, max_frequency)?;
    crate::output::print(&r, as_json)
}
