//! `lure vdot FILE --v V`.

use crate::fail::Outcome;
use lure::io::AnySystem;
use std::path::Path;

/// Runs `lure vdot`: a planar file as before, an n-state file through the n-dimensional check.
pub fn run(file: &Path, v: &str, as_json: bool) -> Outcome<()> {
    match lure::io::read_any_system(file)? {
        AnySystem::Planar(sf) => crate::output::print(&lure::vdot(&sf, v)?, as_json),
        AnySystem::States(sf) => crate::output::print(&lure::vdot_states(&sf, v)?, as_json),
    }
}
