//! `lure sector FILE [--sector K1,K2]`.

use crate::fail::Outcome;
use std::path::Path;

/// Runs `lure sector`.
pub fn run(file: &Path, sector: Option<&str>, as_json: bool, plot: Option<&Path>) -> Outcome<()> {
    let lp = lure::io::read_loop(file)?;
    let bounds = sector.map(lure::io::sector_bounds).transpose()?;
    let r = lure::absolute_stability(&lp, bounds)?;
    crate::output::figures(plot, || r.figures())?;
    crate::output::print(&r, as_json)
}
