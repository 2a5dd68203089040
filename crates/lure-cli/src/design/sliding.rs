//! `lure design sliding FILE`.

use crate::fail::Outcome;
use std::path::Path;

/// Runs `lure design sliding`.
pub fn run(file: &Path, as_json: bool, plot: Option<&Path>) -> Outcome<()> {
    let d = lure::io::read_sliding(file)?;
    let r = lure::sliding(&d)?;
    crate::output::figures(plot, || Ok(r.figures()))?;
    crate::output::print(&r, as_json)
}
