//! `lure portrait FILE`.

use crate::fail::Outcome;
use std::path::Path;

/// Runs `lure portrait`.
pub fn run(file: &Path, as_json: bool, plot: Option<&Path>, trajectories: usize) -> Outcome<()> {
    lure::check_trajectories(trajectories)?;
    let sf = lure::io::read_planar(file, "portrait")?;
    let r = lure::portrait(&sf, trajectories)?;
    if let Some(path) = plot {
        crate::output::write(path, &r.figure().svg)?;
    }
    crate::output::print(&r, as_json)
}
