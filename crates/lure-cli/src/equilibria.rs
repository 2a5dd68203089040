//! `lure equilibria FILE`.

use crate::fail::Outcome;
use std::path::Path;

/// Runs `lure equilibria`.
pub fn run(file: &Path, max_boxes: Option<u64>, as_json: bool) -> Outcome<()> {
    let budget = max_boxes.map(lure::io::max_boxes).transpose()?;
    let sf = lure::io::read_state_system(file)?;
    let r = lure::equilibria(&sf, budget)?;
    crate::output::print(&r, as_json)
}
