//! `lure vdot FILE --v V`.

use crate::fail::Outcome;
use std::path::Path;

/// Runs `lure vdot`.
pub fn run(file: &Path, v: &str, as_json: bool) -> Outcome<()> {
    let sf = lure::io::read_planar(file, "vdot")?;
    let r = lure::vdot(&sf, v)?;
    crate::output::print(&r, as_json)
}
