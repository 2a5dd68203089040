//! `lure design autotune FILE`.

use crate::fail::Outcome;
use std::path::Path;

/// Runs `lure design autotune`.
pub fn run(file: &Path, as_json: bool, plot: Option<&Path>) -> Outcome<()> {
    let d = lure::io::read_autotune(file)?;
    let r = lure::autotune(&d)?;
    crate::output::figures(plot, || Ok(r.figures()))?;
    crate::output::print(&r, as_json)
}
