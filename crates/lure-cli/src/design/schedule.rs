//! `lure design schedule FILE`.

use crate::fail::Outcome;
use std::path::Path;

/// Runs `lure design schedule`.
pub fn run(file: &Path, as_json: bool, plot: Option<&Path>) -> Outcome<()> {
    let d = lure::io::read_schedule(file)?;
    let r = lure::schedule(&d)?;
    crate::output::figures(plot, || Ok(r.figures()))?;
    crate::output::print(&r, as_json)
}
