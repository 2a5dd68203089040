//! `lure simulate FILE`.

use crate::fail::Outcome;
use std::path::Path;

/// Runs `lure simulate`. Options not given come from the file's `[simulation]` table, then
/// from the defaults.
pub fn run(
    file: &Path,
    t_end: Option<f64>,
    y0: Option<f64>,
    dt: Option<f64>,
    as_json: bool,
    plot: Option<&Path>,
) -> Outcome<()> {
    let lp = lure::io::read_loop(file)?;
    let r = lure::simulate(&lp, t_end, y0, dt)?;
    if let Some(path) = plot {
        crate::output::write(path, &r.figure().svg)?;
    }
    crate::output::print(&r, as_json)
}
