//! `lure design compensate FILE`.

use crate::fail::Outcome;
use std::path::Path;

/// Runs `lure design compensate`.
pub fn run(file: &Path, as_json: bool, plot: Option<&Path>) -> Outcome<()> {
    let d = lure::io::read_compensate(file)?;
    let r = lure::compensate(&d)?;
    crate::output::figures(plot, || r.figures())?;
    crate::output::print(&r, as_json)
}
