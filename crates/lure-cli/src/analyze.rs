//! `lure analyze FILE`.

use crate::fail::Outcome;
use std::path::Path;

/// Runs `lure analyze`.
pub fn run(file: &Path, as_json: bool, plot: Option<&Path>) -> Outcome<()> {
    let lp = lure::io::read_loop(file)?;
    let r = lure::analyze(&lp)?;
    crate::output::figures(plot, || Ok(r.figures()))?;
    crate::output::print(&r, as_json)
}
