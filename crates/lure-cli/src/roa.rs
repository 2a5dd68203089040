//! `lure roa FILE`.

use crate::fail::Outcome;
use std::path::Path;

/// Runs `lure roa`.
pub fn run(file: &Path, as_json: bool) -> Outcome<()> {
    let sf = lure::io::read_planar(file, "roa")?;
    let r = lure::roa(&sf)?;
    crate::output::print(&r, as_json)
}
