//! `lure design antiwindup FILE`.

use crate::fail::Outcome;
use std::path::Path;

/// Runs `lure design antiwindup`.
pub fn run(file: &Path, as_json: bool, plot: Option<&Path>) -> Outcome<()> {
    let d = lure::io::read_antiwindup(file)?;
    let r = lure::antiwindup(&d)?;
    crate::output::figures(plot, || Ok(r.figures()))?;
    crate::output::print(&r, as_json)
}
