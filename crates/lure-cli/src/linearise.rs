//! `lure linearise FILE --at x1=..,..[,u1=..]`.

use crate::fail::Outcome;
use std::path::Path;

/// Runs `lure linearise`.
pub fn run(file: &Path, at: &str, as_json: bool) -> Outcome<()> {
    let sf = lure::io::read_state_system(file)?;
    let (x, u) = lure::io::operating_point(at, &sf)?;
    let r = lure::linearise(&sf, &x, &u)?;
    crate::output::print(&r, as_json)
}
